//! What the replay follows: a half-step reference in the model's convention (right foot in
//! stance), and two simple references (a held posture and a sway about it) used by the tests
//! and the benchmark. The planner implements [`Reference`] for the optimal gait.

use crate::dynamics::{impact_map, inverse_dynamics, Wrench};
use crate::model::{Robot, NJ};

/// The reference at one instant of a half step, model convention (right foot in stance).
#[derive(Debug, Clone, Copy)]
pub struct RefSample {
    pub q: [f64; NJ],
    pub dq: [f64; NJ],
    pub ddq: [f64; NJ],
    /// Planned feed-forward torques Γ (N·m).
    pub tau: [f64; NJ],
    /// Planned ground reaction on the stance foot (R0 axes, moment about R0's origin).
    pub reaction: Wrench<f64>,
}

/// The planned impact at the end of the half step (t = T_s), before relabelling.
#[derive(Debug, Clone, Copy)]
pub struct PlannedImpact {
    pub dq_minus: [f64; NJ],
    pub dq_plus: [f64; NJ],
    /// Impulse of the ground on the landing foot (N·s): R0 axes, moment about O13.
    pub impulse: Wrench<f64>,
}

/// A half-step reference. The replay samples it at t ∈ [0, T_s] and exchanges the legs after
/// each touchdown (the physical targets of a left-stance half step are E · model targets).
pub trait Reference {
    /// Half-step duration T_s (s).
    fn ts(&self) -> f64;
    /// The reference at `t` ∈ [0, T_s].
    fn sample(&self, t: f64) -> RefSample;
    /// The planned impact at t = T_s.
    fn impact(&self) -> PlannedImpact;
    /// The state the replay starts from (model convention): the reference at t = 0 unless a
    /// scenario perturbs it.
    fn initial_state(&self) -> ([f64; NJ], [f64; NJ]) {
        let s = self.sample(0.0);
        (s.q, s.dq)
    }
}

/// Feed-forward and planned reaction of a motion from the model's inverse dynamics (single
/// support on the right foot).
pub fn sample_from_motion(robot: &Robot, q: [f64; NJ], dq: [f64; NJ], ddq: [f64; NJ]) -> RefSample {
    let id = inverse_dynamics(robot, &q, &dq, &ddq);
    RefSample {
        q,
        dq,
        ddq,
        tau: id.tau,
        reaction: id.reaction,
    }
}

fn impact_of(robot: &Robot, q: &[f64; NJ], dq: &[f64; NJ]) -> PlannedImpact {
    match impact_map(robot, q, dq) {
        Ok(i) => PlannedImpact {
            dq_minus: *dq,
            dq_plus: i.dq_plus,
            impulse: i.impulse,
        },
        Err(_) => PlannedImpact {
            dq_minus: *dq,
            dq_plus: *dq,
            impulse: Wrench::zero(),
        },
    }
}

/// Holds one posture for T_s with the gravity-compensating feed-forward of `inverse_dynamics`
/// (single support on the right foot, whatever the left foot does).
#[derive(Debug, Clone)]
pub struct HoldPosture {
    sample: RefSample,
    ts: f64,
    impact: PlannedImpact,
}

impl HoldPosture {
    pub fn new(robot: &Robot, q: [f64; NJ], ts: f64) -> Self {
        let sample = sample_from_motion(robot, q, [0.0; NJ], [0.0; NJ]);
        HoldPosture {
            sample,
            ts,
            impact: impact_of(robot, &q, &[0.0; NJ]),
        }
    }
}

impl Reference for HoldPosture {
    fn ts(&self) -> f64 {
        self.ts
    }
    fn sample(&self, _t: f64) -> RefSample {
        self.sample
    }
    fn impact(&self) -> PlannedImpact {
        self.impact
    }
}

/// A smooth sway about a posture: `q(t) = q₀ + a · (1 − cos(2π t / T_s)) / 2`, so q, and q̇ are
/// the same at both ends of the half step (q̇ = 0 there); feed-forward from inverse dynamics.
#[derive(Debug, Clone)]
pub struct Sway {
    robot: Robot,
    q0: [f64; NJ],
    amplitude: [f64; NJ],
    ts: f64,
}

impl Sway {
    pub fn new(robot: &Robot, q0: [f64; NJ], amplitude: [f64; NJ], ts: f64) -> Self {
        Sway {
            robot: robot.clone(),
            q0,
            amplitude,
            ts,
        }
    }
}

impl Reference for Sway {
    fn ts(&self) -> f64 {
        self.ts
    }
    fn sample(&self, t: f64) -> RefSample {
        let w = 2.0 * std::f64::consts::PI / self.ts;
        let (s, c) = (w * t).sin_cos();
        let q = std::array::from_fn(|j| self.q0[j] + self.amplitude[j] * 0.5 * (1.0 - c));
        let dq = std::array::from_fn(|j| self.amplitude[j] * 0.5 * w * s);
        let ddq = std::array::from_fn(|j| self.amplitude[j] * 0.5 * w * w * c);
        sample_from_motion(&self.robot, q, dq, ddq)
    }
    fn impact(&self) -> PlannedImpact {
        impact_of(&self.robot, &self.q0, &[0.0; NJ])
    }
}
