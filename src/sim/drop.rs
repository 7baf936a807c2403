//! A drop test: the robot in flight, landing on one foot with a passive controller, recorded so
//! that the impact can be measured alone — the impact map's check without a gait around it.
//!
//! The robot starts with its right sole (R0) `gap` above the ground, at the given joint rates
//! and base twist (the caller chooses them so that the left sole lands flat, and the right one
//! rises). No joint torque acts (PD off, no feed-forward). The run stops
//! [`SimSettings::impact_record_steps`] steps after the first contact, or after `max_time`
//! without one.

use super::frame::Side;
use super::measure::{record_step, StepContext, StepRecord};
use super::world::{foot_index, SimWorld};
use super::{SimError, SimSettings};
use crate::dynamics::Wrench;
use crate::kinematics::Frame;
use crate::model::{Robot, NJ};
use nalgebra::Vector3;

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
    let mut sim = SimWorld::new(robot, settings)?;
    let up = sim.frame.up();
    let sole0 = Frame {
        rot: sim.frame.sole_rotation(Side::Right),
        pos: up * state.gap,
    };
    sim.set_state_moving(
        Side::Right,
        &state.q,
        &state.dq,
        &sole0,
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
        if first_contact.is_some_and(|c| records.len() > c + settings.impact_record_steps()) {
            break;
        }
    }
    Ok(Drop {
        records,
        first_contact,
    })
}
