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
use super::reference::Reference;
use super::settings::SimSettings;
use super::world::{foot_index, foot_link, SimWorld, LEFT, RIGHT};
use super::SimError;
use crate::dynamics::inverse_dynamics;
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
    settings.validate()?;
    let ts = reference.ts();
    if !(ts.is_finite() && ts > 0.0) {
        return Err(SimError::Reference(format!("T_s must be > 0, got {ts}")));
    }
    let dt = settings.dt;
    let ts_steps = (ts / dt).round().max(1.0) as usize;
    let early_steps = (settings.touchdown_early / dt).round() as usize;
    let late_steps = (settings.touchdown_late / dt).round() as usize;
    let timeout_steps = (settings.touchdown_timeout / dt).round() as usize;

    let mut sim = SimWorld::new(robot, settings)?;
    let up = sim.frame.up();
    let mut side = settings.first_stance;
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

    // Hold posture used after T_s: final q, gravity compensation.
    let s_end = reference.sample(ts);
    check_finite("sample(T_s)", &[&s_end.q, &s_end.dq, &s_end.tau])?;
    let hold = inverse_dynamics(robot, &s_end.q, &[0.0; NJ], &[0.0; NJ]);

    let pelvis0 = sim.link_frame(6);
    let h0 = pelvis0.pos.dot(&up);
    let pelvis_axis = pelvis0.rot.transpose() * up; // pelvis-fixed axis vertical at start
    let cos_tilt_max = settings.fall_tilt_deg.to_radians().cos();

    let planned_steps = settings.half_steps.saturating_mul(ts_steps + late_steps);
    if planned_steps > super::settings::MAX_STEPS {
        return Err(SimError::Settings {
            field: "half_steps".into(),
            problem: format!(
                "{} half steps of {ts} s at dt = {dt} s are {planned_steps} steps, more than {}",
                settings.half_steps,
                super::settings::MAX_STEPS
            ),
        });
    }
    let total_steps_est = match settings.max_time {
        Some(t) => (t / dt).ceil() as usize + 2,
        None => settings.half_steps * (ts_steps + late_steps) + settings.impact_record_steps() + 8,
    };
    let mut records: Vec<StepRecord> = Vec::with_capacity(total_steps_est);
    let mut touchdowns = Vec::with_capacity(settings.half_steps);
    let (mut q_prev, mut dq_prev) = sim.joint_state();
    let mut stance_start = sim.sole_frame(side).pos;
    let mut half = 0usize;
    let mut k = 0usize; // steps done in this half step
    let mut n = 0usize; // steps done in the run
    let mut prev_swing_touching = false;
    let mut tail: Option<usize> = None; // steps left after the last touchdown
    let mut fall_reason: Option<String> = None;
    let mut window_left = 0usize; // impact-window steps left (gain scale applies)
    let mut tail_steps: Option<usize> = None; // steps done after the last touchdown
    let planned = reference.impact();
    check_finite("impact().dq_plus", &[&planned.dq_plus])?;

    loop {
        // Targets for the end of the coming step.
        let kk = k + 1;
        let holding = kk > ts_steps || tail.is_some();
        let (q_d, dq_d, tau_ff, plan) = if let Some(j) = tail_steps {
            // After the last touchdown: the planned post-impact motion, what the next half
            // step would track (same labelling), with the hold's gravity compensation.
            let t = (j + 1) as f64 * dt;
            (
                std::array::from_fn(|i| s_end.q[i] + planned.dq_plus[i] * t),
                planned.dq_plus,
                hold.tau,
                hold.reaction,
            )
        } else if holding {
            (s_end.q, [0.0; NJ], hold.tau, hold.reaction)
        } else {
            let t = if kk == ts_steps { ts } else { kk as f64 * dt };
            let s = reference.sample(t);
            check_finite("sample", &[&s.q, &s.dq, &s.tau])?;
            (s.q, s.dq, s.tau, s.reaction)
        };
        let q_dp = relabel(robot, side, &q_d);
        let dq_dp = relabel(robot, side, &dq_d);
        let tau_p = relabel(robot, side, &tau_ff);
        sim.set_gain_scale(if window_left > 0 {
            settings.impact_gain_scale
        } else {
            1.0
        });
        window_left = window_left.saturating_sub(1);
        let rest = sim.set_targets(&q_dp, &dq_dp, &tau_p);

        sim.step();
        k += 1;
        n += 1;

        let (q, dq) = sim.joint_state();
        let tau = sim.applied_torque(&rest, &q_prev, &dq_prev, &q, &dq);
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
        let st = &soles[foot_index(side)];
        let normal = match side {
            Side::Right => st.rot.column(0).into_owned(),
            Side::Left => -st.rot.column(0).into_owned(),
        };
        let (stance_slip, stance_tilt) = slip_and_tilt(&stance_start, &st.pos, &normal, &up);
        let rec = StepRecord {
            t: n as f64 * dt,
            half_step: half,
            t_half: k as f64 * dt,
            stance: side,
            holding,
            q,
            dq,
            tau,
            tau_ff: tau_p,
            q_ref: q_dp,
            dq_ref: dq_dp,
            plan_reaction: plan,
            feet,
            soles,
            foot_twists,
            momentum,
            com,
            stance_slip,
            stance_tilt,
        };
        q_prev = q;
        dq_prev = dq;
        if !rec.is_finite() {
            fall_reason = Some(format!("non-finite state at t = {:.4} s", rec.t));
            break;
        }
        records.push(rec);
        progress(half, rec.t_half);

        if let Some(reason) = fall_check(&sim, h0, &pelvis_axis, cos_tilt_max, settings, &up) {
            fall_reason = Some(format!("{reason} at t = {:.4} s (half step {half})", rec.t));
            break;
        }
        if settings.max_time.is_some_and(|tm| rec.t >= tm - 0.5 * dt) {
            break;
        }
        if let Some(left) = tail.as_mut() {
            *left -= 1;
            tail_steps = tail_steps.map(|j| j + 1);
            if *left == 0 {
                break;
            }
            continue;
        }

        // Touchdown.
        let swing = foot_index(side.other());
        let touching = rec.feet[swing].touching();
        let in_window = k + early_steps >= ts_steps;
        let rising = touching && !prev_swing_touching;
        let double = touching && prev_swing_touching && k >= ts_steps;
        if in_window && (rising || double) {
            touchdowns.push(Touchdown {
                half_step: half,
                record: records.len() - 1,
                t_half: rec.t_half,
                late: k > ts_steps + late_steps,
                double_support: double,
            });
            window_left = settings.impact_window_steps;
            if half + 1 == settings.half_steps {
                // Last touchdown: hold the final posture of this half step while the impact is
                // measured; there is no next half step to start.
                tail = Some(settings.impact_record_steps());
                tail_steps = Some(0);
                continue;
            }
            half += 1;
            side = side.other();
            k = 0;
            stance_start = sim.sole_frame(side).pos;
            prev_swing_touching = rec.feet[foot_index(side.other())].touching();
            continue;
        }
        prev_swing_touching = touching;
        if k > ts_steps + timeout_steps {
            fall_reason = Some(format!(
                "no touchdown of the swing foot by T_s + {:.3} s (half step {half})",
                settings.touchdown_timeout
            ));
            break;
        }
    }

    Ok(ReplayResult {
        settings: settings.clone(),
        ts,
        weight: robot.weight(),
        half_steps_completed: touchdowns.len(),
        fell: fall_reason.is_some(),
        fall_reason,
        records,
        touchdowns,
    })
}

fn check_finite(what: &str, arrays: &[&[f64; NJ]]) -> Result<(), SimError> {
    if arrays.iter().all(|a| a.iter().all(|x| x.is_finite())) {
        Ok(())
    } else {
        Err(SimError::Reference(format!("{what} is not finite")))
    }
}

/// The fall rules (see the module doc). Returns the reason, if any.
fn fall_check(
    sim: &SimWorld,
    h0: f64,
    pelvis_axis: &Vector3<f64>,
    cos_tilt_max: f64,
    settings: &SimSettings,
    up: &Vector3<f64>,
) -> Option<String> {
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
    let c = (pelvis.rot * pelvis_axis).dot(up);
    if c < cos_tilt_max {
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
