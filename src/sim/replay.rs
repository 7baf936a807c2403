//! The replay: walks a [`Reference`] in the rapier world for N half steps with PD +
//! feed-forward torques, exchanging the legs at each touchdown, measuring every step, and
//! stopping cleanly on a fall.
//!
//! * Start: the stance foot flat on the ground at the world origin, q(0) and q̇(0) of the
//!   reference, the pelvis velocity that keeps the stance foot at rest.
//! * Each step the targets are the reference at the END of the step (the implicit spring acts
//!   on the end state); physical targets are `E ·` model targets during a left-foot stance.
//! * Touchdown: the swing foot's Σ normal impulse over a step becomes positive (a rising edge)
//!   at `t ≥ T_s − touchdown_early`; a foot already in contact (double support) ends the half
//!   step at `T_s`. After `T_s` the final posture is held with gravity-compensating
//!   feed-forward; no touchdown by `T_s + touchdown_timeout` stops the run.
//! * After the last touchdown the run continues for [`SimSettings::impact_record_steps`] steps
//!   (same labelling) so that the last impact can be measured like the others: the targets are
//!   the planned post-impact motion (`q(T_s) + q̇⁺·t`, `q̇⁺` of [`Reference::impact`]) — what
//!   the next half step of a cyclic gait would track — with the hold's gravity compensation.
//!   (Holding the final posture with `q̇_d = 0` instead made the PD brake the post-impact
//!   motion inside the impact window: 0.74 relative error on the last touchdown against 0.08
//!   on the others.)
//! * Over the `impact_window_steps` steps after each touchdown the PD gains are multiplied by
//!   `impact_gain_scale`.
//! * Fall: non-finite state, pelvis below `fall_height_frac` of its initial height, the pelvis
//!   axis that was vertical tilted beyond `fall_tilt_deg`, or a joint origin or centre of mass
//!   of a non-foot link within `fall_clearance` of the ground.
//! * `max_time` (if set) ends the run normally once that much time is simulated.

use super::frame::{relabel, Side};
use super::measure::{slip_and_tilt, StepRecord};
use super::reference::{PlannedImpact, RefSample, Reference};
use super::settings::SimSettings;
use super::world::{foot_index, foot_link, SimWorld, LEFT, RIGHT};
use super::SimError;
use crate::dynamics::{inverse_dynamics, InverseDynamics, Wrench};
use crate::kinematics::Frame;
use crate::model::{Robot, NJ, NL};
use nalgebra::Vector3;

/// A touchdown detected in the replay.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Touchdown {
    /// Half step that ended.
    pub half_step: usize,
    /// Index (into the records) of the first step with a positive impulse on the landing foot.
    pub record: usize,
    /// Time of the half step at that step's end (s).
    pub t_half: f64,
    /// Later than `T_s + touchdown_late`.
    pub late: bool,
    /// The landing foot was already in contact (double support): the half step ended at T_s.
    pub double_support: bool,
}

/// Everything a replay produced.
#[derive(Debug, Clone)]
pub struct ReplayResult {
    pub settings: SimSettings,
    /// Half-step duration of the reference (s).
    pub ts: f64,
    /// Robot weight m·g (N).
    pub weight: f64,
    pub records: Vec<StepRecord>,
    pub touchdowns: Vec<Touchdown>,
    pub half_steps_completed: usize,
    pub fell: bool,
    pub fall_reason: Option<String>,
}

/// Replays `reference` on the simulated `robot` for `settings.half_steps` half steps. `progress`
/// is called after every step with the half-step index and the time within it. The result holds
/// only what the simulator measured; comparing it with a model is [`crate::validate`]'s job.
pub fn replay(
    robot: &Robot,
    reference: &dyn Reference,
    settings: &SimSettings,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<ReplayResult, SimError> {
    let mut walk = Walk::start(robot, reference, settings)?;
    let fall_reason = loop {
        let targets = walk.targets()?;
        let rec = walk.advance(&targets);
        if !rec.is_finite() {
            break Some(format!("non-finite state at t = {:.4} s", rec.t));
        }
        walk.records.push(rec);
        progress(walk.half, rec.t_half);
        if let Next::Stop(reason) = walk.after(&rec) {
            break reason;
        }
    };
    Ok(ReplayResult {
        settings: settings.clone(),
        ts: walk.clock.ts,
        weight: robot.weight(),
        half_steps_completed: walk.touchdowns.len(),
        fell: fall_reason.is_some(),
        fall_reason,
        records: walk.records,
        touchdowns: walk.touchdowns,
    })
}

/// The half-step schedule in steps of `dt`.
struct Clock {
    dt: f64,
    ts: f64,
    ts_steps: usize,
    early_steps: usize,
    late_steps: usize,
    timeout_steps: usize,
}

impl Clock {
    fn new(ts: f64, settings: &SimSettings) -> Clock {
        let dt = settings.dt;
        Clock {
            dt,
            ts,
            ts_steps: (ts / dt).round().max(1.0) as usize,
            early_steps: (settings.touchdown_early / dt).round() as usize,
            late_steps: (settings.touchdown_late / dt).round() as usize,
            timeout_steps: (settings.touchdown_timeout / dt).round() as usize,
        }
    }
}

/// The fall rules' references, taken at the start.
struct FallRule {
    up: Vector3<f64>,
    /// Initial pelvis height.
    h0: f64,
    /// The pelvis-fixed axis that was vertical at the start.
    pelvis_axis: Vector3<f64>,
    cos_tilt_max: f64,
}

/// What the replay does in the current step.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Tracking the reference of the current half step (holding its final posture after T_s).
    Walking,
    /// After the last touchdown: `done` steps recorded so far, `left` steps still to record so
    /// that the last impact can be measured like the others.
    Tail { left: usize, done: usize },
}

/// Targets of one step (physical labelling) and the plan's stance reaction at that instant.
struct Targets {
    q: [f64; NJ],
    dq: [f64; NJ],
    tau: [f64; NJ],
    plan: Wrench<f64>,
    holding: bool,
}

/// What follows a recorded step.
enum Next {
    Continue,
    /// End of the run, with the reason if it is a fall.
    Stop(Option<String>),
}

/// The replay's state between steps.
struct Walk<'a> {
    robot: &'a Robot,
    reference: &'a dyn Reference,
    settings: &'a SimSettings,
    sim: SimWorld,
    clock: Clock,
    fall: FallRule,
    /// The reference at T_s (the posture held after T_s).
    s_end: RefSample,
    /// Gravity compensation of that posture.
    hold: InverseDynamics<f64>,
    planned: PlannedImpact,
    side: Side,
    phase: Phase,
    /// Half step (0-based), steps done in it, steps done in the run.
    half: usize,
    k: usize,
    n: usize,
    prev_swing_touching: bool,
    /// Impact-window steps left (the gain scale applies).
    window_left: usize,
    stance_start: Vector3<f64>,
    q_prev: [f64; NJ],
    dq_prev: [f64; NJ],
    records: Vec<StepRecord>,
    touchdowns: Vec<Touchdown>,
}

impl<'a> Walk<'a> {
    /// The world with the stance foot flat at the origin and the reference's initial state.
    fn start(
        robot: &'a Robot,
        reference: &'a dyn Reference,
        settings: &'a SimSettings,
    ) -> Result<Walk<'a>, SimError> {
        settings.validate()?;
        let ts = reference.ts();
        if !(ts.is_finite() && ts > 0.0) {
            return Err(SimError::Reference(format!("T_s must be > 0, got {ts}")));
        }
        let clock = Clock::new(ts, settings);
        let planned_steps = settings
            .half_steps
            .saturating_mul(clock.ts_steps + clock.late_steps);
        if planned_steps > super::settings::MAX_STEPS {
            return Err(SimError::Settings {
                field: "half_steps".into(),
                problem: format!(
                    "{} half steps of {ts} s at dt = {} s are {planned_steps} steps, more than {}",
                    settings.half_steps,
                    clock.dt,
                    super::settings::MAX_STEPS
                ),
            });
        }
        let mut sim = SimWorld::new(robot, settings)?;
        let up = sim.frame.up();
        let side = settings.first_stance;
        let (q0, dq0) = reference.initial_state();
        check_finite("initial_state", &[&q0, &dq0])?;
        let sole0 = Frame {
            rot: sim.frame.sole_rotation(side),
            pos: Vector3::zeros(),
        };
        sim.set_state(
            side,
            &relabel(robot, side, &q0),
            &relabel(robot, side, &dq0),
            &sole0,
        )?;
        let s_end = reference.sample(ts);
        check_finite("sample(T_s)", &[&s_end.q, &s_end.dq, &s_end.tau])?;
        let hold = inverse_dynamics(robot, &s_end.q, &[0.0; NJ], &[0.0; NJ]);
        let pelvis0 = sim.link_frame(6);
        let fall = FallRule {
            up,
            h0: pelvis0.pos.dot(&up),
            pelvis_axis: pelvis0.rot.transpose() * up,
            cos_tilt_max: settings.fall_tilt_deg.to_radians().cos(),
        };
        let total_steps_est = match settings.max_time {
            Some(t) => (t / clock.dt).ceil() as usize + 2,
            None => {
                settings.half_steps * (clock.ts_steps + clock.late_steps)
                    + settings.impact_record_steps()
                    + 8
            }
        };
        let (q_prev, dq_prev) = sim.joint_state();
        let stance_start = sim.sole_frame(side).pos;
        let planned = reference.impact();
        check_finite("impact().dq_plus", &[&planned.dq_plus])?;
        Ok(Walk {
            robot,
            reference,
            settings,
            sim,
            clock,
            fall,
            s_end,
            hold,
            planned,
            side,
            phase: Phase::Walking,
            half: 0,
            k: 0,
            n: 0,
            prev_swing_touching: false,
            window_left: 0,
            stance_start,
            q_prev,
            dq_prev,
            records: Vec::with_capacity(total_steps_est),
            touchdowns: Vec::with_capacity(settings.half_steps),
        })
    }

    /// Targets for the end of the coming step (the implicit spring acts on the end state), in
    /// the physical labelling of the current stance.
    fn targets(&self) -> Result<Targets, SimError> {
        let c = &self.clock;
        let kk = self.k + 1;
        let (q, dq, tau, plan, holding) = match self.phase {
            Phase::Tail { done, .. } => {
                // After the last touchdown: the planned post-impact motion, what the next half
                // step would track (same labelling), with the hold's gravity compensation.
                let t = (done + 1) as f64 * c.dt;
                let dq_plus = self.planned.dq_plus;
                (
                    std::array::from_fn(|i| self.s_end.q[i] + dq_plus[i] * t),
                    dq_plus,
                    self.hold.tau,
                    self.hold.reaction,
                    true,
                )
            }
            Phase::Walking if kk > c.ts_steps => (
                self.s_end.q,
                [0.0; NJ],
                self.hold.tau,
                self.hold.reaction,
                true,
            ),
            Phase::Walking => {
                let t = if kk == c.ts_steps {
                    c.ts
                } else {
                    kk as f64 * c.dt
                };
                let s = self.reference.sample(t);
                check_finite("sample", &[&s.q, &s.dq, &s.tau])?;
                (s.q, s.dq, s.tau, s.reaction, false)
            }
        };
        let (robot, side) = (self.robot, self.side);
        Ok(Targets {
            q: relabel(robot, side, &q),
            dq: relabel(robot, side, &dq),
            tau: relabel(robot, side, &tau),
            plan,
            holding,
        })
    }

    /// Applies the targets, steps the world and measures the step.
    fn advance(&mut self, t: &Targets) -> StepRecord {
        let settings = self.settings;
        self.sim.set_gain_scale(if self.window_left > 0 {
            settings.impact_gain_scale
        } else {
            1.0
        });
        self.window_left = self.window_left.saturating_sub(1);
        let rest = self.sim.set_targets(&t.q, &t.dq, &t.tau);
        self.sim.step();
        self.k += 1;
        self.n += 1;
        let rec = self.measure(&rest, t);
        self.q_prev = rec.q;
        self.dq_prev = rec.dq;
        rec
    }

    /// The record of the step just taken.
    fn measure(&self, rest: &[f64; NJ], t: &Targets) -> StepRecord {
        let (sim, dt) = (&self.sim, self.clock.dt);
        let (q, dq) = sim.joint_state();
        let tau = sim.applied_torque(rest, &self.q_prev, &self.dq_prev, &q, &dq);
        let soles = [sim.sole_frame(Side::Right), sim.sole_frame(Side::Left)];
        let feet = [RIGHT, LEFT].map(|i| {
            super::contact::foot_contact(
                &sim.world.narrow_phase,
                &sim.world.bodies,
                sim.ground,
                sim.feet[i],
                soles[i].pos,
                dt,
            )
        });
        let (momentum, com) = sim.momentum_and_com();
        let foot_twists = [
            sim.link_twist(foot_link(Side::Right)),
            sim.link_twist(foot_link(Side::Left)),
        ];
        let st = &soles[foot_index(self.side)];
        let normal = match self.side {
            Side::Right => st.rot.column(0).into_owned(),
            Side::Left => -st.rot.column(0).into_owned(),
        };
        let (stance_slip, stance_tilt) =
            slip_and_tilt(&self.stance_start, &st.pos, &normal, &self.fall.up);
        StepRecord {
            t: self.n as f64 * dt,
            half_step: self.half,
            t_half: self.k as f64 * dt,
            stance: self.side,
            holding: t.holding,
            q,
            dq,
            tau,
            tau_ff: t.tau,
            q_ref: t.q,
            dq_ref: t.dq,
            plan_reaction: t.plan,
            feet,
            soles,
            foot_twists,
            momentum,
            com,
            stance_slip,
            stance_tilt,
        }
    }

    /// After a recorded step: falls, the time limit, the tail's countdown, touchdowns (with the
    /// leg exchange) and the touchdown timeout.
    fn after(&mut self, rec: &StepRecord) -> Next {
        let settings = self.settings;
        if let Some(reason) = fall_check(&self.sim, &self.fall, settings) {
            let half = self.half;
            return Next::Stop(Some(format!(
                "{reason} at t = {:.4} s (half step {half})",
                rec.t
            )));
        }
        if settings
            .max_time
            .is_some_and(|tm| rec.t >= tm - 0.5 * self.clock.dt)
        {
            return Next::Stop(None);
        }
        if let Phase::Tail { left, done } = self.phase {
            if left == 1 {
                return Next::Stop(None);
            }
            self.phase = Phase::Tail {
                left: left - 1,
                done: done + 1,
            };
            return Next::Continue;
        }
        if self.is_touchdown(rec) {
            self.touchdown(rec);
            return Next::Continue;
        }
        if self.k > self.clock.ts_steps + self.clock.timeout_steps {
            return Next::Stop(Some(format!(
                "no touchdown of the swing foot by T_s + {:.3} s (half step {})",
                settings.touchdown_timeout, self.half
            )));
        }
        Next::Continue
    }

    /// Touchdown: the swing foot's Σ normal impulse becomes positive (a rising edge) near the
    /// end of the half step, or it was already in contact at T_s (double support).
    fn is_touchdown(&mut self, rec: &StepRecord) -> bool {
        let c = &self.clock;
        let touching = rec.feet[foot_index(self.side.other())].touching();
        let in_window = self.k + c.early_steps >= c.ts_steps;
        let rising = touching && !self.prev_swing_touching;
        let double = touching && self.prev_swing_touching && self.k >= c.ts_steps;
        if in_window && (rising || double) {
            self.touchdowns.push(Touchdown {
                half_step: self.half,
                record: self.records.len() - 1,
                t_half: rec.t_half,
                late: self.k > c.ts_steps + c.late_steps,
                double_support: double,
            });
            return true;
        }
        self.prev_swing_touching = touching;
        false
    }

    /// After a touchdown: the leg exchange and the next half step, or the tail after the last.
    fn touchdown(&mut self, rec: &StepRecord) {
        self.window_left = self.settings.impact_window_steps;
        if self.half + 1 == self.settings.half_steps {
            // Last touchdown: hold the final posture of this half step while the impact is
            // measured; there is no next half step to start.
            self.phase = Phase::Tail {
                left: self.settings.impact_record_steps(),
                done: 0,
            };
            return;
        }
        self.half += 1;
        self.side = self.side.other();
        self.k = 0;
        self.stance_start = self.sim.sole_frame(self.side).pos;
        self.prev_swing_touching = rec.feet[foot_index(self.side.other())].touching();
    }
}

fn check_finite(what: &str, arrays: &[&[f64; NJ]]) -> Result<(), SimError> {
    if arrays.iter().all(|a| a.iter().all(|x| x.is_finite())) {
        Ok(())
    } else {
        Err(SimError::Reference(format!("{what} is not finite")))
    }
}

/// The fall rules (see the module doc). Returns the reason, if any.
fn fall_check(sim: &SimWorld, rule: &FallRule, settings: &SimSettings) -> Option<String> {
    let (h0, up) = (rule.h0, &rule.up);
    let pelvis = sim.link_frame(6);
    let h = pelvis.pos.dot(up);
    if h < settings.fall_height_frac * h0 {
        return Some(format!(
            "pelvis at {:.1} mm, below {:.0}% of its initial {:.1} mm",
            h * 1e3,
            settings.fall_height_frac * 100.0,
            h0 * 1e3
        ));
    }
    let c = (pelvis.rot * rule.pelvis_axis).dot(up);
    if c < rule.cos_tilt_max {
        return Some(format!(
            "pelvis tilted {:.1}° (limit {:.1}°)",
            c.clamp(-1.0, 1.0).acos().to_degrees(),
            settings.fall_tilt_deg
        ));
    }
    for k in 1..NL - 1 {
        if k == foot_link(Side::Right) || k == foot_link(Side::Left) {
            continue;
        }
        let f = sim.link_frame(k);
        let com = f.apply(&sim.robot().links[k].com);
        let lowest = f.pos.dot(up).min(com.dot(up));
        if lowest < settings.fall_clearance {
            return Some(format!(
                "link {k} ({}) touched the ground ({:.1} mm)",
                sim.robot().links[k].name,
                lowest * 1e3
            ));
        }
    }
    None
}
