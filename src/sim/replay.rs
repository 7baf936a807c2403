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
//! * Impacts are passive ([`SimSettings::passive_impacts`], the default): once the swing sole's
//!   lowest corner would reach the ground within `passive_lead` at its approach speed, the PD is
//!   switched off and the joints get only open-loop feed-forward (the ending half step's until
//!   the landing foot takes the force pulse, then the next half step's) for
//!   [`SimSettings::impact_record_steps`] steps after the touchdown, the steps the impact
//!   measurement uses. No feedback acts over an impact — the PD targets, which carry the
//!   model's predicted post-impact rates, are not used — so the measured jump is the
//!   simulator's own. Then the next half step's tracking resumes from the simulated state: the
//!   targets (and the feed-forward) start at it and blend into the reference over
//!   `resume_blend`.
//! * After the last touchdown the run continues for [`SimSettings::impact_record_steps`] steps
//!   (same labelling, passive) so that the last impact is measured like the others. (With
//!   `passive_impacts = false`: the targets are the planned post-impact motion
//!   `q(T_s) + q̇⁺·t` with the hold's gravity compensation, and after other touchdowns the next
//!   half step's reference from its start — a PD pulling towards the planned post-impact
//!   rates.)
//! * Fall: non-finite state, pelvis below `fall_height_frac` of its initial height, the pelvis
//!   axis that was vertical tilted beyond `fall_tilt_deg`, or a joint origin or centre of mass
//!   of a non-foot link within `fall_clearance` of the ground.
//! * `max_time` (if set) ends the run normally once that much time is simulated.

use super::frame::{relabel, Side};
use super::impact_window::pulse_threshold;
use super::measure::{record_step, StepContext, StepRecord};
use super::reference::{PlannedImpact, RefSample, Reference};
use super::settings::SimSettings;
use super::world::{foot_index, foot_link, SimWorld};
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
    /// PD off: only the feed-forward acts.
    passive: bool,
}

/// The controller around a touchdown (see [`SimSettings::passive_impacts`]).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Control {
    /// PD + feed-forward tracking of the reference.
    Tracking,
    /// The swing foot is about to land: PD off, the reference's feed-forward.
    Approach,
    /// After a touchdown, over the longest impact window and the post-impact fit (`left` more
    /// steps): PD off; the pre-impact feed-forward (`pre_tau`, physical) until the landing foot
    /// takes the impact's force pulse (`loaded`), then the next half step's feed-forward.
    Limp {
        /// Foot index of the landing foot.
        landing: usize,
        left: usize,
        loaded: bool,
        pre_tau: [f64; NJ],
    },
}

/// The simulated state's difference from the reference when tracking resumes after a passive
/// window (model labelling of the half step); the targets start there and blend into the
/// reference.
#[derive(Debug, Clone, Copy)]
struct Resume {
    /// Time in the half step at which tracking resumed.
    t0: f64,
    q: [f64; NJ],
    dq: [f64; NJ],
    /// The passive window's feed-forward minus the reference's.
    tau: [f64; NJ],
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
    /// Half step (0-based); steps of `dt` (`k`) and of the fine step (`kf`) done in it, and in
    /// the run (`n`, `nf`): times are `k·dt + kf·dt_fine`, exact multiples of each step.
    half: usize,
    k: usize,
    kf: usize,
    n: usize,
    nf: usize,
    /// The step of impact windows ([`SimSettings::fine_dt`]).
    fine_dt: f64,
    /// Whether the coming step is a fine one (inside an impact window).
    fine: bool,
    /// Steps of the passive window after a touchdown, in the step it is taken at.
    limp_steps: usize,
    prev_swing_touching: bool,
    control: Control,
    resume: Option<Resume>,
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
        // Fine steps: the passive lead and the window of each impact, at the fine step.
        let fine_steps = if settings.fine_impacts() {
            let f = settings.impact_settings();
            (settings.half_steps + 1)
                * (f.impact_record_steps() + (settings.passive_lead / f.dt).ceil() as usize + 2)
        } else {
            0
        };
        let total_steps_est = match settings.max_time {
            Some(t) => (t / clock.dt).ceil() as usize + 2 + fine_steps,
            None => {
                settings.half_steps * (clock.ts_steps + clock.late_steps)
                    + settings.impact_record_steps()
                    + 8
                    + fine_steps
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
            kf: 0,
            n: 0,
            nf: 0,
            fine_dt: settings.fine_dt(),
            fine: false,
            limp_steps: if settings.fine_impacts() {
                settings.impact_settings().impact_record_steps()
            } else {
                settings.impact_record_steps()
            },
            prev_swing_touching: false,
            control: Control::Tracking,
            resume: None,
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
        let h = self.h();
        let ts_grid = c.ts_steps as f64 * c.dt;
        let te = self.t_half_end();
        let t_end = if (te - ts_grid).abs() < 0.5 * h {
            c.ts
        } else {
            te
        };
        let (mut q, mut dq, mut tau, plan, holding) = match self.phase {
            Phase::Tail { done, .. } => {
                // After the last touchdown: the planned post-impact motion, what the next half
                // step would track (same labelling), with the hold's gravity compensation.
                let t = (done + 1) as f64 * h;
                let dq_plus = self.planned.dq_plus;
                (
                    std::array::from_fn(|i| self.s_end.q[i] + dq_plus[i] * t),
                    dq_plus,
                    self.hold.tau,
                    self.hold.reaction,
                    true,
                )
            }
            Phase::Walking if te > ts_grid + 0.5 * h => (
                self.s_end.q,
                [0.0; NJ],
                self.hold.tau,
                self.hold.reaction,
                true,
            ),
            Phase::Walking => {
                let s = self.reference.sample(t_end);
                check_finite("sample", &[&s.q, &s.dq, &s.tau])?;
                (s.q, s.dq, s.tau, s.reaction, false)
            }
        };
        let (robot, side) = (self.robot, self.side);
        let passive = self.control != Control::Tracking;
        if passive {
            // PD off (the spring keeps only the feed-forward): the targets are the current
            // state; the torque is open-loop: the ending half step's feed-forward until the
            // landing foot takes the force pulse, then the next half step's.
            let tau = match (self.control, self.phase) {
                (
                    Control::Limp {
                        pre_tau,
                        loaded: false,
                        ..
                    },
                    _,
                ) => pre_tau,
                (Control::Limp { .. }, Phase::Walking) => relabel(robot, side, &tau),
                (Control::Limp { .. }, Phase::Tail { done, .. }) => {
                    // No next half step: the cyclic gait's next one is the reference again.
                    let s = self.reference.sample((done + 1) as f64 * h);
                    relabel(robot, side.other(), &s.tau)
                }
                _ => relabel(robot, side, &tau),
            };
            return Ok(Targets {
                q: self.q_prev,
                dq: [0.0; NJ],
                tau,
                plan,
                holding,
                passive,
            });
        }
        if let (Some(r), Phase::Walking) = (&self.resume, self.phase) {
            // From the simulated state into the reference: the difference decays like a
            // critically damped pair with time constant τ (value and rate continuous at t0).
            let tau_c = self.settings.resume_blend / 4.0;
            let d = t_end - r.t0;
            let decay = (-d / tau_c).exp();
            for j in 0..NJ {
                let a = r.dq[j] + r.q[j] / tau_c;
                q[j] += (r.q[j] + a * d) * decay;
                dq[j] += (r.dq[j] - a * d / tau_c) * decay;
                // The feed-forward too, so that no torque jumps when the PD comes back.
                tau[j] += r.tau[j] * decay;
            }
        }
        Ok(Targets {
            q: relabel(robot, side, &q),
            dq: relabel(robot, side, &dq),
            tau: relabel(robot, side, &tau),
            plan,
            holding,
            passive,
        })
    }

    /// Applies the targets, steps the world and measures the step.
    fn advance(&mut self, t: &Targets) -> StepRecord {
        self.sim.set_gain_scale(if t.passive { 0.0 } else { 1.0 });
        let rest = self.sim.set_targets(&t.q, &t.dq, &t.tau);
        self.sim.step();
        if self.fine {
            self.kf += 1;
            self.nf += 1;
        } else {
            self.k += 1;
            self.n += 1;
        }
        let rec = self.measure(&rest, t);
        self.q_prev = rec.q;
        self.dq_prev = rec.dq;
        rec
    }

    /// The record of the step just taken.
    fn measure(&self, rest: &[f64; NJ], t: &Targets) -> StepRecord {
        let (dt, fdt) = (self.clock.dt, self.fine_dt);
        record_step(
            &self.sim,
            rest,
            (&self.q_prev, &self.dq_prev),
            StepContext {
                t: self.n as f64 * dt + self.nf as f64 * fdt,
                half_step: self.half,
                t_half: self.t_half(),
                stance: self.side,
                stance_start: self.stance_start,
                holding: t.holding,
                passive: t.passive,
                tau_ff: t.tau,
                q_ref: t.q,
                dq_ref: t.dq,
                plan_reaction: t.plan,
            },
        )
    }

    /// The current step (s).
    fn h(&self) -> f64 {
        if self.fine {
            self.fine_dt
        } else {
            self.clock.dt
        }
    }

    /// Time in the half step at the end of the last step (s).
    fn t_half(&self) -> f64 {
        self.k as f64 * self.clock.dt + self.kf as f64 * self.fine_dt
    }

    /// Time in the half step at the end of the coming step (s).
    fn t_half_end(&self) -> f64 {
        let (k, kf) = if self.fine {
            (self.k, self.kf + 1)
        } else {
            (self.k + 1, self.kf)
        };
        k as f64 * self.clock.dt + kf as f64 * self.fine_dt
    }

    /// Whether the half step has reached `steps` steps of `dt` (its time, within half a fine
    /// step: with no fine steps exactly `k ≥ steps`).
    fn reached(&self, steps: usize) -> bool {
        self.t_half() >= steps as f64 * self.clock.dt - 0.5 * self.fine_dt
    }

    /// Whether the half step is past `steps` steps of `dt` (`k > steps` without fine steps).
    fn past(&self, steps: usize) -> bool {
        self.t_half() > steps as f64 * self.clock.dt + 0.5 * self.fine_dt
    }

    /// After a recorded step (see [`Walk::after_step`]), the step of the next one: fine while
    /// the controller is passive around an impact, `dt` otherwise.
    fn after(&mut self, rec: &StepRecord) -> Next {
        let next = self.after_step(rec);
        let fine = self.settings.fine_impacts() && self.control != Control::Tracking;
        if fine != self.fine {
            self.fine = fine;
            self.sim.set_dt(self.h());
        }
        next
    }

    /// After a recorded step: falls, the time limit, the tail's countdown, touchdowns (with the
    /// leg exchange) and the touchdown timeout.
    fn after_step(&mut self, rec: &StepRecord) -> Next {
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
        self.update_control(rec);
        if let Phase::Tail { left, done } = self.phase {
            if left == 1 || (self.settings.passive_impacts && self.control == Control::Tracking) {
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
        if self.past(self.clock.ts_steps + self.clock.timeout_steps) {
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
        let in_window = self.reached(c.ts_steps.saturating_sub(c.early_steps));
        let rising = touching && !self.prev_swing_touching;
        let double = touching && self.prev_swing_touching && self.reached(c.ts_steps);
        if in_window && (rising || double) {
            self.touchdowns.push(Touchdown {
                half_step: self.half,
                record: self.records.len() - 1,
                t_half: rec.t_half,
                late: self.past(c.ts_steps + c.late_steps),
                double_support: double,
            });
            return true;
        }
        self.prev_swing_touching = touching;
        false
    }

    /// The passive window's progress (then tracking resumes from the simulated state), and the
    /// switch to passive when the swing foot is about to land.
    fn update_control(&mut self, rec: &StepRecord) {
        match self.control {
            Control::Limp {
                landing,
                left,
                loaded,
                pre_tau,
            } if left > 1 => {
                let force = rec.feet[landing].force.dot(&self.fall.up);
                self.control = Control::Limp {
                    landing,
                    left: left - 1,
                    loaded: loaded || force >= pulse_threshold(self.settings, self.robot.weight()),
                    pre_tau,
                }
            }
            Control::Limp { .. } => {
                self.control = Control::Tracking;
                if self.phase == Phase::Walking {
                    self.resume = Some(self.resume_from(rec));
                }
            }
            Control::Tracking
                if self.settings.passive_impacts
                    && self.phase == Phase::Walking
                    && self.reached(self.clock.ts_steps.saturating_sub(self.clock.early_steps))
                    && !rec.feet[foot_index(self.side.other())].touching()
                    && self.landing_within(self.settings.passive_lead) =>
            {
                self.control = Control::Approach;
            }
            _ => {}
        }
    }

    /// Whether the swing sole's lowest corner reaches the ground within `lead` seconds at its
    /// current vertical velocity (or is already at it).
    fn landing_within(&self, lead: f64) -> bool {
        let side = self.side.other();
        let link = foot_link(side);
        let sole = self.sim.sole_frame(side);
        let (v, w) = self.sim.link_twist(link);
        let com = self.sim.link_frame(link).apply(&self.robot.links[link].com);
        let up = &self.fall.up;
        self.robot.foot.corners().iter().any(|c| {
            let p = sole.apply(&Vector3::new(0.0, c[0], c[1]));
            let vp = v + w.cross(&(p - com));
            p.dot(up) + vp.dot(up).min(0.0) * lead <= 0.0
        })
    }

    /// The simulated state's difference from the reference at the record's time (model
    /// labelling of the current half step).
    fn resume_from(&self, rec: &StepRecord) -> Resume {
        let s = self.reference.sample(rec.t_half.min(self.clock.ts));
        let q = relabel(self.robot, self.side, &rec.q);
        let dq = relabel(self.robot, self.side, &rec.dq);
        let tau = relabel(self.robot, self.side, &rec.tau_ff);
        Resume {
            t0: rec.t_half,
            q: std::array::from_fn(|j| q[j] - s.q[j]),
            dq: std::array::from_fn(|j| dq[j] - s.dq[j]),
            tau: std::array::from_fn(|j| tau[j] - s.tau[j]),
        }
    }

    /// After a touchdown: the leg exchange and the next half step, or the tail after the last.
    fn touchdown(&mut self, rec: &StepRecord) {
        if self.settings.passive_impacts {
            let landing = foot_index(self.side.other());
            let force = rec.feet[landing].force.dot(&self.fall.up);
            self.control = Control::Limp {
                landing,
                left: self.limp_steps,
                loaded: force >= pulse_threshold(self.settings, self.robot.weight()),
                pre_tau: rec.tau_ff,
            };
        }
        self.resume = None;
        if self.half + 1 == self.settings.half_steps {
            // Last touchdown: hold the final posture of this half step while the impact is
            // measured; there is no next half step to start.
            self.phase = Phase::Tail {
                left: self.limp_steps,
                done: 0,
            };
            return;
        }
        self.half += 1;
        self.side = self.side.other();
        self.k = 0;
        self.kf = 0;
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
