//! The biped as geometry, before any frame convention: twelve joint axes (lines, with the
//! direction gaitlab turns about and their limits), thirteen lumped bodies and two soles, all in
//! the robot frame W at the zero configuration: origin between the sole centres, X forward, Y to
//! the left, Z up. The sagittal mirror is then y → −y.

use super::chain::{Body, Chain};
use super::sole::Sole;
use crate::kinematics::Frame;
use crate::model::Limits;
use nalgebra::{Matrix3, Vector3};

/// One of the twelve joints.
#[derive(Debug, Clone)]
pub struct Axis {
    pub name: String,
    pub reversed: bool,
    /// A point of the axis (the URDF joint frame's origin).
    pub point: Vector3<f64>,
    /// Unit direction gaitlab turns about.
    pub dir: Vector3<f64>,
    pub limits: Limits,
}

#[derive(Debug, Clone)]
pub struct Biped {
    pub joints: Vec<Axis>,
    pub bodies: Vec<Body>,
    /// Right (0) and left (1) sole.
    pub soles: [Sole; 2],
}

/// W in the URDF root frame, from the two soles: up is the mean sole normal, left the direction
/// from the right sole's centre to the left one's (made horizontal).
pub fn robot_frame(soles: &[Sole; 2]) -> Frame<f64> {
    let up = (soles[0].up + soles[1].up).normalize();
    let d = soles[1].centre - soles[0].centre;
    let left = (d - up * d.dot(&up)).normalize();
    let forward = left.cross(&up);
    Frame {
        rot: Matrix3::from_columns(&[forward, left, up]),
        pos: 0.5 * (soles[0].centre + soles[1].centre),
    }
}

fn sole_in(w: &Frame<f64>, s: &Sole) -> Sole {
    let rt = w.rot.transpose();
    Sole {
        centre: rt * (s.centre - w.pos),
        up: rt * s.up,
        forward: rt * s.forward,
        ..*s
    }
}

impl Biped {
    /// The chain, its soles and limits written in the robot frame W.
    pub fn new(chain: &Chain, soles: [Sole; 2], limits: Vec<Limits>) -> Biped {
        let w = robot_frame(&soles);
        let rt = w.rot.transpose();
        let to_w = Frame {
            rot: rt,
            pos: -(rt * w.pos),
        };
        Biped {
            joints: chain
                .joints
                .iter()
                .zip(limits)
                .map(|(j, limits)| Axis {
                    name: j.name.clone(),
                    reversed: j.reversed,
                    point: to_w.apply(&j.point),
                    dir: rt * j.dir,
                    limits,
                })
                .collect(),
            bodies: chain
                .bodies
                .iter()
                .map(|b| Body {
                    inertia: b.inertia.transformed(&to_w),
                    ..b.clone()
                })
                .collect(),
            soles: [sole_in(&w, &soles[0]), sole_in(&w, &soles[1])],
        }
    }

    /// Total mass (kg).
    pub fn mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }
}
