//! The sagittal mirror behind the leg exchange E (eq. 14–15).
//!
//! Seen from the swing sole R13 turned upright (x flipped, a reflection), the robot must look
//! like the mirror image of itself seen from R0: joint k of the relabelled chain is joint 13 − k
//! of the old one, with a sign `s_k`. The signs follow from the joint axes at q = 0 (where the
//! relabelled configuration is also 0, whatever the signs): s_k = +1 when the relabelled axis is
//! the mirrored axis, −1 when it is its opposite. For SPEJBL this gives + for the roll and yaw
//! joints and − for the pitch joints (ankle, knee, hip): reversing the chain flips every axis,
//! and the mirror flips the roll and yaw axes back.

use super::{chain_frames, forward_kinematics, Frame};
use crate::model::{exchange, Dh, Joint, Robot, NJ, NL};
use nalgebra::{Matrix3, Vector3};

/// A robot that is not left–right symmetric: the field (as the robot file names it) and the
/// problem. The loader adds the file name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct MirrorError {
    pub field: String,
    pub problem: String,
}

/// The reflection that turns the swing sole frame R13 into the stance frame of the next half
/// step: x (which points into the ground at R13) flips.
fn flip() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0))
}

/// Maps a vector given in R0 (configuration q) into the relabelled R0'.
fn relabel_dir(f13: &Frame<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    flip() * f13.rot.transpose() * v
}

fn relabel_point(f13: &Frame<f64>, p: &Vector3<f64>) -> Vector3<f64> {
    flip() * f13.rot.transpose() * (p - f13.pos)
}

/// Derives the exchange signs from the geometry (see module doc): the joints' DH rows and the
/// swing sole frame 13, before the robot is built.
pub fn exchange_signs(joints: &[Joint; NJ], frame13: &Dh) -> Result<[f64; NJ], MirrorError> {
    let rows: [&Dh; NL] = std::array::from_fn(|j| if j < NJ { &joints[j].dh } else { frame13 });
    let f = chain_frames(rows, &[0.0; NJ]);
    let mut s = [0.0; NJ];
    for k in 0..NJ {
        let mirrored = relabel_dir(&f[NL], &f[k + 1].rot.column(2).into_owned());
        let other = f[NJ - k].rot.column(2).into_owned();
        let dot = mirrored.dot(&other);
        if (dot.abs() - 1.0).abs() > 1e-9 {
            return Err(MirrorError {
                field: format!("joint[{k}] ({})", joints[k].name),
                problem: format!(
                    "the robot is not left–right symmetric: at q = 0 the axis of joint {} is not \
                     the mirror image of the axis of joint {} (cosine {dot:.6}); the cyclic gait \
                     relabels the legs after each impact and needs a symmetric robot",
                    k + 1,
                    NJ - k
                ),
            });
        }
        s[k] = dot.signum();
    }
    Ok(s)
}

/// Checks that relabelling maps the robot onto itself: the soles, joint axes, link centres of mass,
/// masses, inertia tensors and joint limits, at a few configurations away from q = 0.
pub fn check_symmetry(robot: &Robot) -> Result<(), MirrorError> {
    let err = |field: String, problem: String| MirrorError {
        field,
        problem: format!(
            "{problem}; the cyclic gait relabels the legs after each impact and needs a \
             left–right symmetric robot"
        ),
    };
    let scale = robot
        .joints
        .iter()
        .map(|j| j.dh.d.abs() + j.dh.r.abs())
        .fold(1e-3, f64::max);
    for k in 0..NJ {
        let (a, b) = (&robot.joints[k].limits, &robot.joints[NJ - 1 - k].limits);
        let s = robot.exchange_signs[k];
        let (lo, hi) = if s > 0.0 {
            (b.q_min, b.q_max)
        } else {
            (-b.q_max, -b.q_min)
        };
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * (1.0 + x.abs());
        if !(close(a.q_min, lo)
            && close(a.q_max, hi)
            && close(a.dq_max, b.dq_max)
            && close(a.tau_max, b.tau_max))
        {
            return Err(err(
                format!("joint[{k}] ({})", robot.joints[k].name),
                format!(
                    "limits [{}, {}], {} rad/s, {} N·m do not mirror those of joint {} \
                     (expected [{lo}, {hi}], {} rad/s, {} N·m)",
                    a.q_min,
                    a.q_max,
                    a.dq_max,
                    a.tau_max,
                    NJ - k,
                    b.dq_max,
                    b.tau_max
                ),
            ));
        }
    }
    for k in 0..NL {
        let (a, b) = (&robot.links[k], &robot.links[NL - 1 - k]);
        if (a.mass - b.mass).abs() > 1e-9 * a.mass {
            return Err(err(
                format!("link[{k}] ({}).mass", a.name),
                format!(
                    "mass {} differs from its mirror link {} ({})",
                    a.mass,
                    NL - 1 - k,
                    b.mass
                ),
            ));
        }
    }
    let probes: [[f64; NJ]; 2] = [
        [
            0.1, -0.2, 0.3, -0.15, 0.05, 0.12, -0.07, 0.21, -0.33, 0.4, -0.11, 0.06,
        ],
        [
            -0.3, 0.25, 0.9, -0.5, 0.2, -0.1, 0.3, -0.22, 0.45, -1.1, 0.35, -0.18,
        ],
    ];
    for q in &probes {
        let qe = exchange(robot, q);
        let f = forward_kinematics(robot, q);
        let g = forward_kinematics(robot, &qe);
        // The soles (frames 0 and 13) must mirror each other point for point; a joint axis only
        // as a line (its DH origin is where the common normal to the next axis meets it, and
        // the mirrored chain's next axis is the previous one, so r ≠ 0 moves it along the line).
        for j in 0..=NL {
            let want = relabel_point(&f[NL], &f[j].pos);
            let other = &g[NL - j];
            let off = if j == 0 || j == NL {
                (other.pos - want).norm()
            } else {
                let z = other.rot.column(2).into_owned();
                let d = want - other.pos;
                let dir = relabel_dir(&f[NL], &f[j].rot.column(2).into_owned());
                (d - z * d.dot(&z)).norm() + z.cross(&dir).norm() * scale
            };
            if off > 1e-9 * scale {
                return Err(err(
                    format!("joint[{}]", j.min(NJ).saturating_sub(1)),
                    if j == 0 || j == NL {
                        format!(
                            "the origin of frame {j} does not mirror the origin of frame {} \
                             (off by {off:.3e} m): the DH rows are not symmetric",
                            NL - j
                        )
                    } else {
                        format!(
                            "the axis of joint {j} does not mirror the axis of joint {} (off \
                             by {off:.3e} m): the DH rows are not symmetric",
                            NL - j
                        )
                    },
                ));
            }
        }
        for k in 0..NL {
            let (a, m) = (&robot.links[k], NL - 1 - k);
            let ca = relabel_point(&f[NL], &f[k].apply(&a.com));
            let cb = g[m].apply(&robot.links[m].com);
            if (ca - cb).norm() > 1e-9 * scale {
                return Err(err(
                    format!("link[{m}] ({}).com", robot.links[m].name),
                    format!(
                        "centre of mass is {:.3e} m away from the mirror image of link {k}'s",
                        (ca - cb).norm()
                    ),
                ));
            }
            let r = flip() * f[NL].rot.transpose() * f[k].rot;
            let ia = r * a.inertia * r.transpose();
            let ib = g[m].rot * robot.links[m].inertia * g[m].rot.transpose();
            let tol = 1e-9 * a.inertia.abs().max();
            if (ia - ib).abs().max() > tol {
                return Err(err(
                    format!("link[{m}] ({}).inertia", robot.links[m].name),
                    format!("inertia tensor is not the mirror image of link {k}'s"),
                ));
            }
        }
    }
    Ok(())
}
