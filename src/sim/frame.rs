//! Frames: how the model's conventions sit in rapier's world. This is the ONE place where the
//! model's R0 (x up, y to the robot's right, z forward) is mapped onto rapier's world (y up), where
//! gravity is written, and where a measured world quantity is mapped into the (possibly mirrored)
//! model frame of a half step.
//!
//! World axes: **X forward, Y up, Z to the robot's right** of the first stance frame, so that
//! model x → world Y, model y → world Z, model z → world X (a proper rotation, a cyclic
//! permutation of the axes).
//!
//! During a half step with the LEFT foot in stance the model describes the mirrored robot: its R0
//! is the left sole frame R13 with x flipped (x up, y to the robot's LEFT, z forward). That frame
//! is left-handed in the world, so a force maps as a vector, `f' = A f`, while a moment (a
//! pseudo-vector, `M = r × f`) maps as `M' = det(A) · A M = −A M`.

use crate::kinematics::Frame;
use nalgebra::{Matrix3, Vector3};
use rapier3d_f64::math::{Pose, Rotation, Vector};

/// Which physical foot is in stance during a half step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Side {
    /// Right foot (link 0) in stance: the model's labelling is the physical one.
    Right,
    /// Left foot (link 12) in stance: the model sees the mirrored robot, `q_model = E q_phys`.
    Left,
}

impl Side {
    /// The other foot.
    pub fn other(self) -> Side {
        match self {
            Side::Right => Side::Left,
            Side::Left => Side::Right,
        }
    }
}

/// Placement of the model's R0 axes in rapier's world and the gravity vector.
#[derive(Debug, Clone, Copy)]
pub struct WorldFrame {
    /// Rotation taking model R0 components to world components: `v_world = rot · v_model`.
    pub rot: Matrix3<f64>,
    /// Gravity in the world (m/s²).
    pub gravity: Vector3<f64>,
}

impl WorldFrame {
    /// Model x (up) → world Y, model y (right) → world Z, model z (forward) → world X; gravity
    /// `(−g, 0, 0)` in R0 becomes `(0, −g, 0)` in the world.
    pub fn new(gravity: f64) -> Self {
        // Columns are the images of the model axes.
        let rot = Matrix3::from_columns(&[Vector3::y(), Vector3::z(), Vector3::x()]);
        WorldFrame {
            rot,
            gravity: rot * Vector3::new(-gravity, 0.0, 0.0),
        }
    }

    /// The world's up direction.
    pub fn up(&self) -> Vector3<f64> {
        self.rot.column(0).into_owned()
    }

    /// World orientation (proper rotation) of the physical sole frame of the stance foot when
    /// that foot is flat with its model frame aligned with the model's R0 axes: R0 itself for the
    /// right foot; for the left foot R13 = (x down, y left, z forward) = `rot · diag(−1, −1, 1)`.
    pub fn sole_rotation(&self, side: Side) -> Matrix3<f64> {
        match side {
            Side::Right => self.rot,
            Side::Left => self.rot * Matrix3::from_diagonal(&Vector3::new(-1.0, -1.0, 1.0)),
        }
    }
}

/// The model frame of a half step, seen from the world: maps world vectors, moments and points
/// into the (possibly mirrored) stance frame R0 of the model.
#[derive(Debug, Clone, Copy)]
pub struct ModelFrame {
    /// World → model components (orthogonal; determinant `det`).
    pub a: Matrix3<f64>,
    /// Origin of the model's R0 (the stance sole origin) in the world.
    pub origin: Vector3<f64>,
    /// +1 (right stance) or −1 (left stance, mirrored).
    pub det: f64,
}

impl ModelFrame {
    /// The model frame of a half step whose stance foot is `side`, given the world pose of that
    /// foot's physical sole frame (R0 of link 0, or R13 of link 12).
    pub fn from_sole(side: Side, sole: &Frame<f64>) -> Self {
        match side {
            Side::Right => ModelFrame {
                a: sole.rot.transpose(),
                origin: sole.pos,
                det: 1.0,
            },
            Side::Left => ModelFrame {
                a: flip_x() * sole.rot.transpose(),
                origin: sole.pos,
                det: -1.0,
            },
        }
    }

    /// A free vector (force, velocity, impulse).
    pub fn vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.a * v
    }

    /// A pseudo-vector (moment, angular velocity).
    pub fn pseudo(&self, m: &Vector3<f64>) -> Vector3<f64> {
        self.a * m * self.det
    }

    /// A point.
    pub fn point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.a * (p - self.origin)
    }

    /// Model vector back to the world.
    pub fn vector_to_world(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.a.transpose() * v
    }

    /// Model pseudo-vector back to the world.
    pub fn pseudo_to_world(&self, m: &Vector3<f64>) -> Vector3<f64> {
        self.a.transpose() * m * self.det
    }
}

/// diag(−1, 1, 1): the reflection between R13 and the mirrored stance frame.
pub fn flip_x() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0))
}

/// nalgebra → rapier vector.
#[inline]
pub fn to_vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// rapier → nalgebra vector.
#[inline]
pub fn from_vec(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// A rigid frame (proper rotation) as a rapier pose.
pub fn to_pose(f: &Frame<f64>) -> Pose {
    let r = &f.rot;
    let m = rapier3d_f64::math::Matrix::from_cols(
        Vector::new(r[(0, 0)], r[(1, 0)], r[(2, 0)]),
        Vector::new(r[(0, 1)], r[(1, 1)], r[(2, 1)]),
        Vector::new(r[(0, 2)], r[(1, 2)], r[(2, 2)]),
    );
    Pose::from_parts(to_vec(&f.pos), Rotation::from_mat3(&m).normalize())
}

/// A rapier pose as a rigid frame.
pub fn from_pose(p: &Pose) -> Frame<f64> {
    let m = rapier3d_f64::math::Matrix::from_quat(p.rotation);
    Frame {
        rot: Matrix3::from_columns(&[from_vec(m.x_axis), from_vec(m.y_axis), from_vec(m.z_axis)]),
        pos: from_vec(p.translation),
    }
}

/// Inverse of a rigid frame.
pub fn inverse(f: &Frame<f64>) -> Frame<f64> {
    let rt = f.rot.transpose();
    Frame {
        rot: rt,
        pos: -(rt * f.pos),
    }
}

/// A pure translation.
pub fn translation(p: &Vector3<f64>) -> Frame<f64> {
    Frame {
        rot: Matrix3::identity(),
        pos: *p,
    }
}

/// Maps a joint vector (angles, rates, torques) between the physical labelling and the model's
/// labelling of a half step with `side` in stance: the identity for the right foot, the leg
/// exchange E for the left (E is an involution, so the same map goes both ways).
pub fn relabel(
    robot: &crate::model::Robot,
    side: Side,
    v: &[f64; crate::model::NJ],
) -> [f64; crate::model::NJ] {
    match side {
        Side::Right => *v,
        Side::Left => crate::model::exchange(robot, v),
    }
}
