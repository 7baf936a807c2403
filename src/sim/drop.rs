//! A drop test: the robot in flight, landing on one foot with a passive controller, recorded so
//! that the impact can be measured alone — the impact map's check without a gait around it.
//!
//! The robot starts with its right sole (R0) `gap` above the ground, at the given joint rates
//! and base twist (the caller chooses them so that the left sole lands flat, and the right one
//! rises). No joint torque acts (PD off, no feed-forward). The run stops
//! [`SimSettings::impact_record_steps`] steps after the first contact, or after `max_time`
//! without one.
//!
//! **A flat landing.** Released flat, the landing sole does not arrive flat: in flight the
//! passive joints' coupling turns it (on the humanoid 2–7 mrad after 24 ms), so a corner
//! touches 0.4–1.9 ms before the rest of the sole and takes up to 44 % of the impulse — a
//! corner impact followed by a flat one, not the flat-foot impact of eq. 11–13. With
//! [`DropState::level`] the whole robot is turned at release so that the sole meets the ground
//! flat ([`level_release`]): in uniform gravity the motion relative to the centre of mass does
//! not depend on the orientation, so turning the release state (poses and velocities) by R
//! turns the landing sole's pose at every later instant by R; a trial flight gives the tilt at
//! touchdown, and R undoes it.

use super::frame::{Side, WorldFrame};
use super::measure::{record_step, StepContext, StepRecord};
use super::world::{foot_index, SimWorld};
use super::{SimError, SimSettings};
use crate::dynamics::Wrench;
use crate::kinematics::Frame;
use crate::model::{Robot, NJ};
use nalgebra::{Matrix3, Vector3};

/// The state a drop starts from (model convention: right foot = R0, left foot lands).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DropState {
    pub q: [f64; NJ],
    pub dq: [f64; NJ],
    /// Velocity of R0's origin and angular velocity of link 0, R0 axes.
    pub v0: Vector3<f64>,
    pub w0: Vector3<f64>,
    /// Height of R0 above the ground at the start (m).
    pub gap: f64,
    /// Turn the release so that the landing sole meets the ground flat ([`level_release`]);
    /// `false` releases R0 flat.
    pub level: bool,
}

/// A recorded drop.
#[derive(Debug, Clone)]
pub struct Drop {
    pub records: Vec<StepRecord>,
    /// Index of the first record with a normal impulse on the landing (left) foot.
    pub first_contact: Option<usize>,
}

/// Drops the robot from `state` (see the module doc); gives up after `max_time` seconds
/// without a landing.
pub fn drop(
    robot: &Robot,
    state: &DropState,
    settings: &SimSettings,
    max_time: f64,
) -> Result<Drop, SimError> {
    settings.validate()?;
    let flat = flat_release(robot, state);
    let release = if state.level {
        level_release(robot, state, settings, max_time, &flat)?
    } else {
        flat
    };
    fly(
        robot,
        state,
        settings,
        max_time,
        &release,
        settings.impact_record_steps(),
    )
}

/// R0's sole at release when it starts flat, `gap` above the ground.
fn flat_release(robot: &Robot, state: &DropState) -> Frame<f64> {
    let frame = WorldFrame::new(robot.gravity);
    Frame {
        rot: frame.sole_rotation(Side::Right),
        pos: frame.up() * state.gap,
    }
}

/// R0's sole at release such that the landing sole meets the ground flat (see the module doc).
///
/// A trial flight from `release` ends at the first contact; from its last free record (time
/// T, landing sole origin at height h moving down at v) the flat contact comes ΔT = h / v
/// later, with the sole turned further by its angular velocity ω over ΔT. R takes that sole's
/// normal to the vertical, about the point o = x(T + ΔT) + ½ g (T + ΔT)² (up): turning the
/// release by R about o leaves the landing sole origin where it was at T + ΔT, flat. The
/// residual tilt is of order ω̇ ΔT² (below 3·10⁻⁵ rad on the humanoid's 24 landings).
pub fn level_release(
    robot: &Robot,
    state: &DropState,
    settings: &SimSettings,
    max_time: f64,
    release: &Frame<f64>,
) -> Result<Frame<f64>, SimError> {
    let trial = fly(robot, state, settings, max_time, release, 0)?;
    let landing = foot_index(Side::Left);
    let up = WorldFrame::new(robot.gravity).up();
    // No landing, or one in the first two steps: nothing to measure the tilt on.
    let Some(c) = trial.first_contact else {
        return Ok(*release);
    };
    let [.., before, last] = &trial.records[..c] else {
        return Ok(*release);
    };
    let sole = &last.soles[landing];
    let v = (sole.pos - before.soles[landing].pos) / last.dt;
    let down = -v.dot(&up);
    let wait = if down > 0.0 {
        (sole.pos.dot(&up) / down).max(0.0)
    } else {
        0.0
    };
    let turned = nalgebra::Rotation3::new(last.foot_twists[landing].1 * wait).matrix() * sole.rot;
    let (t, g) = (last.t + wait, robot.gravity);
    let pivot = sole.pos + v * wait + up * (0.5 * g * (t * t - wait * wait));
    let Some(r) = nalgebra::Rotation3::rotation_between(&sole_normal(&turned), &up) else {
        return Ok(*release);
    };
    let r = r.into_inner();
    Ok(Frame {
        rot: r * release.rot,
        pos: pivot + r * (release.pos - pivot),
    })
}

/// The landing (left) sole's outward normal, world, from its physical frame (x down when flat).
fn sole_normal(rot: &Matrix3<f64>) -> Vector3<f64> {
    -rot.column(0).into_owned()
}

/// The landing sole's tilt from the ground plane in a record (rad).
pub fn landing_tilt(robot: &Robot, rec: &StepRecord) -> f64 {
    let up = WorldFrame::new(robot.gravity).up();
    sole_normal(&rec.soles[foot_index(Side::Left)].rot).angle(&up)
}

/// The flight from `release` until `after_contact` steps after the first contact.
fn fly(
    robot: &Robot,
    state: &DropState,
    settings: &SimSettings,
    max_time: f64,
    release: &Frame<f64>,
    after_contact: usize,
) -> Result<Drop, SimError> {
    let mut sim = SimWorld::new(robot, settings)?;
    sim.set_state_moving(
        Side::Right,
        &state.q,
        &state.dq,
        release,
        (&state.v0, &state.w0),
    )?;
    sim.set_gain_scale(0.0);
    let dt = settings.dt;
    let max_steps = (max_time / dt).ceil() as usize;
    let (mut q_prev, mut dq_prev) = sim.joint_state();
    let stance_start = sim.sole_frame(Side::Right).pos;
    let mut records = Vec::new();
    let mut first_contact = None;
    for n in 1..=max_steps {
        // Zero torque: the spring's rest angle is the current angle, no feed-forward.
        let rest = sim.set_targets(&q_prev, &[0.0; NJ], &[0.0; NJ]);
        sim.step();
        let rec = record_step(
            &sim,
            &rest,
            (&q_prev, &dq_prev),
            StepContext {
                t: n as f64 * dt,
                half_step: 0,
                t_half: n as f64 * dt,
                stance: Side::Right,
                stance_start,
                holding: false,
                passive: true,
                tau_ff: [0.0; NJ],
                q_ref: q_prev,
                dq_ref: [0.0; NJ],
                plan_reaction: Wrench::zero(),
            },
        );
        if !rec.is_finite() {
            return Err(SimError::Reference(format!(
                "the drop gave a non-finite state at t = {:.4} s",
                rec.t
            )));
        }
        (q_prev, dq_prev) = (rec.q, rec.dq);
        records.push(rec);
        if first_contact.is_none() && rec.feet[foot_index(Side::Left)].touching() {
            first_contact = Some(records.len() - 1);
        }
        if first_contact.is_some_and(|c| records.len() > c + after_contact) {
            break;
        }
    }
    Ok(Drop {
        records,
        first_contact,
    })
}
