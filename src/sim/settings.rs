//! Settings of the replay: time step, solver, friction, PD gains, the half-step schedule, the
//! touchdown and fall rules, and the windows the comparison leaves out.

use super::frame::Side;
use super::SimError;
use crate::model::NJ;

/// Most half steps one replay walks (a bound on run time and memory: ≈ 30 ms and 2 MB each).
pub const MAX_HALF_STEPS: usize = 1000;
/// Smallest time step accepted (s): 58 000 steps per SPEJBL half step already.
pub const MIN_DT: f64 = 1e-5;
/// Largest time step a contact replay is run at (s): coarser steps let the feet bounce.
pub const MAX_CONTACT_DT: f64 = 0.01;
/// Most simulator steps one replay may take (bounds run time and memory).
pub const MAX_STEPS: usize = 2_000_000;
/// Largest ground friction coefficient accepted (real contacts stay far below 10).
pub const MAX_FRICTION: f64 = 10.0;
/// Largest PD gains accepted (N·m/rad, N·m·s/rad): far above what keeps the implicit PD step of
/// a 1 ms replay meaningful, small enough that the torques stay finite.
pub const MAX_KP: f64 = 1e6;
pub const MAX_KD: f64 = 1e4;

/// Settings of a replay. `Default` gives the values the harness was tuned with.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// Time step (s).
    pub dt: f64,
    /// Time step inside each impact window (s): from the start of the passive window before a
    /// touchdown (see `passive_lead`) to the end of the post-impact fit the replay takes steps
    /// of `min(impact_dt, dt)`, and `dt` elsewhere; rapier's integration parameters (its
    /// contact spring and the joints' implicit springs are discretised per step) follow the
    /// step. Default 0.05 ms: rapier spreads an impact over a few steps of its compliant
    /// contact, so at 1 ms the measured jump is mostly the step's (22 % joint-jump error at a
    /// fixed 1 ms, 0.7 % at 0.05 ms on SPEJBL). `impact_dt = dt` is the fixed-step replay.
    /// Only with `passive_impacts` (a replay tracking through impacts has no passive window).
    pub impact_dt: f64,
    /// rapier's `num_solver_iterations` (the number of substeps per step). Default 1: measured
    /// on SPEJBL, one substep is both faster (0.58 s in ≈ 29 ms vs ≈ 89 ms for 4, contended
    /// 2-core VM) and closer to the model (standing: model-vs-sim normal force 2·10⁻⁷ W vs
    /// 2·10⁻⁵ W, torque 6·10⁻⁶ vs 1·10⁻⁴ N·m — with one substep the implicit spring's torque is
    /// reconstructed exactly; landing test: impulse error 6% vs 46%).
    pub solver_iterations: usize,
    /// Foot–ground friction coefficient μ (the ground's; the feet use 1 with the `Min` rule, so
    /// μ is the effective coefficient).
    pub friction: f64,
    /// Natural frequency (Hz) and damping ratio of rapier's soft contacts (both the dynamic
    /// and the static contact softness); `None` keeps rapier's defaults (30/60 Hz, ζ = 10).
    /// Default (240 Hz, ζ = 1): with rapier's defaults the standing stance foot rocks in a
    /// slowly decaying ~300 Hz mode (±1% of the weight for 0.1 s, ±50 mm swings of the
    /// fixed-foot model's CoP); at 240 Hz, ζ = 1 the normal force is within 2·10⁻⁴ of the
    /// weight after 50 ms. rapier's notes report more rebound at impacts with stiffer contacts.
    pub contact_softness: Option<(f64, f64)>,
    /// Proportional gain of each joint (N·m/rad), physical joint order; must be > 0 (the
    /// feed-forward is folded into the implicit spring's rest angle).
    pub kp: [f64; NJ],
    /// Derivative gain of each joint (N·m·s/rad), physical joint order; ≥ 0.
    pub kd: [f64; NJ],
    /// Number of half steps to walk.
    pub half_steps: usize,
    /// Which physical foot is in stance during the first half step (the reference is always
    /// written for a right-foot stance; `Left` replays it mirrored through E).
    pub first_stance: Side,
    /// A touchdown is accepted from `T_s − touchdown_early` on (s).
    pub touchdown_early: f64,
    /// After `T_s` the final posture is held (gravity-compensated) until the swing foot lands; a
    /// touchdown later than `T_s + touchdown_late` is reported as late (s).
    pub touchdown_late: f64,
    /// If the swing foot has not landed by `T_s + touchdown_timeout` the run stops with
    /// `fell = true` and a reason (s).
    pub touchdown_timeout: f64,
    /// The most steps an impact window may span (see [`super::impact_window`]): it opens at the
    /// first step with a normal impulse on the landing foot and closes when the force is back
    /// below `impact_settle_frac` × the weight after exceeding it, or after this many steps.
    pub impact_window_steps: usize,
    /// Number of steps on each side of the impact window over which the joint rates (before) and
    /// the joint rates and the landing foot's cumulative impulse (after) are fitted with straight
    /// lines, extrapolated to the impact instant, so that the finite forces (gravity, PD,
    /// feed-forward, the new stance foot's weight support) acting during the compliant impact
    /// are removed from the jump and the impulse. 0 disables the fit (raw window values).
    pub impact_fit_steps: usize,
    /// The landing foot's normal force, as a multiple of the weight, that separates the impact's
    /// force pulse from the finite force the foot carries afterwards.
    pub impact_settle_frac: f64,
    /// Impacts with a passive controller: from shortly before each touchdown (see
    /// `passive_lead`) until `impact_record_steps()` steps after it (the longest impact window
    /// and the post-impact fit), the PD is off and the joints get only open-loop feed-forward:
    /// the ending half step's until the landing foot takes the impact's force pulse, then the
    /// next half step's. No feedback acts over an impact, so the measured jump is the
    /// simulator's own — the PD targets, where the model's predicted post-impact rates live,
    /// are not used (tested: a reference with a 1.3× wrong impact map leaves the first measured
    /// jump bit-identical). Then tracking resumes from the simulated post-impact state (see
    /// `resume_blend`). `false` tracks the next half step's reference straight through the
    /// impact: a PD pulling towards the planned post-impact rates, which biases the measured
    /// jump towards the impact map under test (with the 1.3× wrong map the first jump moves by
    /// 129 %; measured on SPEJBL, a dropped parallel-axis term in D then matched the buggy map
    /// better than the correct one).
    pub passive_impacts: bool,
    /// The controller goes passive once the swing sole's lowest corner would reach the ground
    /// within this time at its current approach speed (s).
    pub passive_lead: f64,
    /// After the passive window the targets start at the simulated state and blend into the
    /// reference over about this long (s): the difference (value and rate) decays like a
    /// critically damped pair with time constant `resume_blend / 4`.
    pub resume_blend: f64,
    /// Continuous-phase metrics leave out this long before each touchdown (s).
    pub exclude_before_impact: f64,
    /// … and this long after each touchdown (s). 60 ms: the passive impact window and the
    /// return to tracking that follows it (measured on SPEJBL: the rigid-foot normal-force error
    /// is back to its continuous-phase level about 60 ms after a passive touchdown).
    pub exclude_after_impact: f64,
    /// … and this long at the start of the run (contact settling) (s).
    pub exclude_start: f64,
    /// The centre of pressure is compared only while the stance normal force exceeds this
    /// fraction of the weight.
    pub cop_min_normal_frac: f64,
    /// Stop the run (normally, not a fall) once this much time has been simulated (s).
    pub max_time: Option<f64>,
    /// Fall: pelvis origin lower than this fraction of its initial height.
    pub fall_height_frac: f64,
    /// Fall: the pelvis axis that was vertical at the start tilts more than this (deg).
    pub fall_tilt_deg: f64,
    /// Fall: a joint origin of a non-foot link comes closer to the ground than this (m).
    pub fall_clearance: f64,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            dt: 1e-3,
            impact_dt: 5e-5,
            solver_iterations: 1,
            friction: 0.7,
            contact_softness: Some((240.0, 1.0)),
            kp: [100.0; NJ],
            kd: [2.0; NJ],
            half_steps: 10,
            first_stance: Side::Right,
            touchdown_early: 0.05,
            touchdown_late: 0.15,
            touchdown_timeout: 1.0,
            impact_window_steps: 6,
            impact_fit_steps: 10,
            impact_settle_frac: 2.0,
            passive_impacts: true,
            passive_lead: 0.002,
            resume_blend: 0.02,
            exclude_before_impact: 0.005,
            exclude_after_impact: 0.06,
            exclude_start: 0.02,
            cop_min_normal_frac: 0.05,
            max_time: None,
            fall_height_frac: 0.5,
            fall_tilt_deg: 45.0,
            fall_clearance: 0.005,
        }
    }
}

impl SimSettings {
    /// Checks every field; the replay refuses invalid settings instead of producing NaN.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |field: &str, problem: String| {
            Err(SimError::Settings {
                field: field.to_string(),
                problem,
            })
        };
        let pos = |x: f64| x.is_finite() && x > 0.0;
        let nonneg = |x: f64| x.is_finite() && x >= 0.0;
        if !(self.dt.is_finite() && self.dt >= MIN_DT && self.dt <= 0.05) {
            return bad(
                "dt",
                format!("must be in [{MIN_DT:e}, 0.05] s, got {}", self.dt),
            );
        }
        if !(self.impact_dt.is_finite() && self.impact_dt >= MIN_DT) {
            return bad(
                "impact_dt",
                format!("must be ≥ {MIN_DT:e} s, got {}", self.impact_dt),
            );
        }
        if self.solver_iterations == 0 || self.solver_iterations > 64 {
            return bad(
                "solver_iterations",
                format!("must be in 1..=64, got {}", self.solver_iterations),
            );
        }
        if !nonneg(self.friction) || self.friction > MAX_FRICTION {
            return bad(
                "friction",
                format!("must be in [0, {MAX_FRICTION}], got {}", self.friction),
            );
        }
        if self.half_steps == 0 || self.half_steps > MAX_HALF_STEPS {
            return bad(
                "half_steps",
                format!("must be in 1..={MAX_HALF_STEPS}, got {}", self.half_steps),
            );
        }
        if let Some((f, z)) = self.contact_softness {
            if !pos(f) || !pos(z) {
                return bad(
                    "contact_softness",
                    format!("frequency and damping ratio must be > 0, got ({f}, {z})"),
                );
            }
        }
        for j in 0..NJ {
            if !pos(self.kp[j]) || self.kp[j] > MAX_KP {
                return bad(
                    "kp",
                    format!(
                        "joint {}: must be in (0, {MAX_KP:e}] N·m/rad, got {}",
                        j + 1,
                        self.kp[j]
                    ),
                );
            }
            if !nonneg(self.kd[j]) || self.kd[j] > MAX_KD {
                return bad(
                    "kd",
                    format!(
                        "joint {}: must be in [0, {MAX_KD:e}] N·m·s/rad, got {}",
                        j + 1,
                        self.kd[j]
                    ),
                );
            }
        }
        for (name, v) in [
            ("touchdown_early", self.touchdown_early),
            ("touchdown_late", self.touchdown_late),
            ("touchdown_timeout", self.touchdown_timeout),
            ("exclude_before_impact", self.exclude_before_impact),
            ("exclude_after_impact", self.exclude_after_impact),
            ("exclude_start", self.exclude_start),
            ("cop_min_normal_frac", self.cop_min_normal_frac),
            ("fall_clearance", self.fall_clearance),
            ("passive_lead", self.passive_lead),
            ("impact_settle_frac", self.impact_settle_frac),
            ("resume_blend", self.resume_blend),
        ] {
            if !nonneg(v) {
                return bad(name, format!("must be finite and ≥ 0, got {v}"));
            }
        }
        if !(self.fall_height_frac.is_finite() && (0.0..1.0).contains(&self.fall_height_frac)) {
            return bad(
                "fall_height_frac",
                format!("must be in [0, 1), got {}", self.fall_height_frac),
            );
        }
        if !(pos(self.fall_tilt_deg) && self.fall_tilt_deg <= 180.0) {
            return bad(
                "fall_tilt_deg",
                format!("must be in (0, 180], got {}", self.fall_tilt_deg),
            );
        }
        if let Some(t) = self.max_time {
            if !pos(t) {
                return bad("max_time", format!("must be > 0, got {t}"));
            }
        }
        if self.impact_window_steps == 0 {
            return bad("impact_window_steps", "must be ≥ 1".to_string());
        }
        Ok(())
    }

    /// Steps the impact measurement needs after a touchdown (the replay runs this long after the
    /// last one).
    pub fn impact_record_steps(&self) -> usize {
        self.impact_window_steps + self.impact_fit_steps + 1
    }

    /// The step taken inside impact windows: `min(impact_dt, dt)` (s).
    pub fn fine_dt(&self) -> f64 {
        self.impact_dt.min(self.dt)
    }

    /// Whether the replay steps finer inside impact windows.
    pub fn fine_impacts(&self) -> bool {
        self.passive_impacts && self.fine_dt() < self.dt
    }

    /// The settings the impact windows run at: time step [`SimSettings::fine_dt`], the impact
    /// window and fit counted in its steps (same durations).
    pub fn impact_settings(&self) -> SimSettings {
        let fine = self.fine_dt();
        self.clone().with_dt(fine)
    }

    /// The fixed-step replay of these settings (`impact_dt = dt`): the behaviour before the
    /// fine impact windows, kept measurable in the convergence study.
    pub fn fixed_step(mut self) -> Self {
        self.impact_dt = self.dt;
        self
    }

    /// Both steps (`dt` and `impact_dt`) divided by `n`, windows keeping their durations: the
    /// refinement the floor estimate uses.
    pub fn refined(self, n: f64) -> Self {
        let (dt, impact_dt) = (self.dt / n, self.fine_dt() / n);
        let mut s = self.with_dt(dt);
        s.impact_dt = impact_dt;
        s
    }

    /// The same settings at time step `dt`, with the impact window and fit (counted in steps)
    /// rescaled to keep their duration. `impact_dt` is kept (the fine step is `min(impact_dt,
    /// dt)`).
    pub fn with_dt(mut self, dt: f64) -> Self {
        let k = self.dt / dt;
        let rescale = |n: usize, min: usize| ((n as f64 * k).round() as usize).max(min);
        self.impact_window_steps = rescale(self.impact_window_steps, 1);
        if self.impact_fit_steps >= 2 {
            self.impact_fit_steps = rescale(self.impact_fit_steps, 2);
        }
        self.dt = dt;
        self
    }

    /// The defaults (tuned on SPEJBL) for a robot of another size: PD gains scaled by the torque
    /// of gravity on the legs (k_p ∝ m·l, k_d ∝ m·l·√l: the same stiffness relative to the
    /// load and the same damping relative to the gait's time scale), the fall clearance by the
    /// leg length. `Size` ratios are exactly 1 for SPEJBL.
    pub fn scaled(mut self, size: &crate::kinematics::size::Size) -> Self {
        let (kp, kd) = (size.torque(), size.torque() * size.time());
        self.kp = self.kp.map(|k| k * kp);
        self.kd = self.kd.map(|k| k * kd);
        self.fall_clearance *= size.length;
        // The return to tracking after a passive impact takes the robot's own time scale.
        self.resume_blend *= size.time();
        self
    }

    /// Sets the same gains on every joint.
    pub fn with_gains(mut self, kp: f64, kd: f64) -> Self {
        self.kp = [kp; NJ];
        self.kd = [kd; NJ];
        self
    }
}
