//! The built-in initial guess: a short, slow walk a person would draw, scaled to the robot's
//! legs (notes on finding the first feasible gait: short step, knees bent, pelvis low enough
//! that both legs reach with margin and shifted over the stance foot, intermediate postures
//! interpolated with extra flexion of the swing leg for clearance, q̇⁻ consistent with the
//! last spline piece).

use super::params::{DQ_MINUS, NP, POSTURE, Q_INT1, Q_INT2};
use super::GaitSettings;
use crate::kinematics::ik::{leg_reach, pitch_joints, solve_posture, IkError, Leg, Posture};
use crate::kinematics::{dh_transform, forward_kinematics};
use crate::model::{exchange, Robot, NJ};

/// Step length of the initial guess as a fraction of the leg's reach.
const STEP_FRACTION: f64 = 0.25;
/// Hip–ankle distance of the initial guess as a fraction of the reach (knees bent).
const LEG_EXTENSION: f64 = 0.9;
/// Knee flexion added to the swing leg at the intermediate postures (rad).
const SWING_FLEXION: f64 = 0.4;

/// The initial guess for `robot`.
pub fn initial_guess(robot: &Robot, settings: &GaitSettings) -> Result<[f64; NP], IkError> {
    let reach = leg_reach(robot);
    let zero = forward_kinematics::<f64>(robot, &[0.0; NJ]);
    let ankle = zero[1].pos;
    // Hip width: distance between the hip centres (origin of frame 7 from frame 6).
    let width = dh_transform::<f64>(robot.dh(6), 0.0).pos.norm();
    let step = STEP_FRACTION * reach;
    // Pelvis shifted toward the stance foot by a quarter of the hip width.
    let shift = 0.25 * width;
    let (dy, dz) = (0.5 * width - shift, 0.5 * step);
    let dx = ((LEG_EXTENSION * reach).powi(2) - dy * dy - dz * dz).sqrt();
    let posture = Posture {
        y_lf: ankle.y - width,
        z_lf: ankle.z - step,
        phi_lf: 0.0,
        x_h: ankle.x + dx,
        y_h: ankle.y - 0.5 * width + shift,
        z_h: ankle.z - 0.5 * step,
        theta_h: 0.0,
    };
    let q_i = solve_posture(robot, &posture)?;
    let q_f = exchange(robot, &q_i);
    let mut p = [0.0; NP];
    // Swing-leg flexion: the knee (joint 10) flexes, hip and ankle pitch share the compensation
    // so the sole stays parallel to the ground. Signs follow the knee's limits and the axes.
    let pj = pitch_joints(robot, Leg::Left);
    let flex = SWING_FLEXION * pj.knee_bend;
    let mut lift = [0.0; NJ];
    lift[pj.hip] = 0.5 * flex * pj.hip_sign;
    lift[pj.knee] = flex;
    lift[pj.ankle] = 0.5 * flex * pj.ankle_sign;
    for j in 0..NJ {
        let a = q_i[j] + (q_f[j] - q_i[j]) * settings.knots[0] + lift[j];
        let b = q_i[j] + (q_f[j] - q_i[j]) * settings.knots[1] + lift[j];
        p[Q_INT1 + j] = a;
        p[Q_INT2 + j] = b;
        p[DQ_MINUS + j] = (q_f[j] - b) / ((1.0 - settings.knots[1]) * settings.ts);
    }
    p[POSTURE..].copy_from_slice(&posture.to_array());
    Ok(p)
}
