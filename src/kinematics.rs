//! Forward kinematics of frames 0–13, centres of mass, the Jacobian of link 12 (eq. 7–8) and the
//! transform T of eq. (9). Generic over the scalar so the gait can be differentiated exactly.

use crate::model::{Dh, Robot, NJ, NL};
use crate::scalar::Real;
use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3};

/// 6×12 Jacobian: rows (linear; angular), columns q̇₁..q̇₁₂.
pub type Jacobian<T = f64> = SMatrix<T, 6, NJ>;

/// A rigid frame: ^0R_j and ^0P_j (orientation and origin in R0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame<T: Real> {
    pub rot: Matrix3<T>,
    pub pos: Vector3<T>,
}

impl<T: Real> Frame<T> {
    pub fn identity() -> Self {
        Frame {
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }
    }

    /// `self · other`.
    #[inline]
    pub fn compose(&self, other: &Frame<T>) -> Frame<T> {
        Frame {
            rot: self.rot * other.rot,
            pos: self.pos + self.rot * other.pos,
        }
    }

    /// A point given in this frame, expressed in the parent frame.
    #[inline]
    pub fn apply(&self, p: &Vector3<T>) -> Vector3<T> {
        self.pos + self.rot * p
    }
}

/// The DH transform of one row of Table 1: `Rot_x(α) · Trans_x(d) · Rot_z(θ) · Trans_z(r)` with
/// θ = q + offset. Returns (^{j−1}R_j, ^{j−1}P_j).
#[inline]
pub fn dh_transform<T: Real>(dh: &Dh, q: T) -> Frame<T> {
    let th = q + T::c(dh.theta_offset);
    let (st, ct) = th.sin_cos();
    let (ca, sa) = (T::c(dh.ca), T::c(dh.sa));
    let z = T::zero();
    Frame {
        rot: Matrix3::new(ct, -st, z, ca * st, ca * ct, -sa, sa * st, sa * ct, ca),
        pos: Vector3::new(T::c(dh.d), T::c(-dh.sa * dh.r), T::c(dh.ca * dh.r)),
    }
}

/// Frames 0..13 in R0 (frame 0 is the identity; frame 13 is the swing sole).
pub fn forward_kinematics<T: Real>(robot: &Robot, q: &[T; NJ]) -> [Frame<T>; NL + 1] {
    let mut f = [Frame::identity(); NL + 1];
    for j in 0..NL {
        let qj = if j < NJ { q[j] } else { T::zero() };
        f[j + 1] = f[j].compose(&dh_transform(robot.dh(j), qj));
    }
    f
}

/// Centre of mass of each link in R0.
pub fn link_coms<T: Real>(robot: &Robot, frames: &[Frame<T>; NL + 1]) -> [Vector3<T>; NL] {
    std::array::from_fn(|k| frames[k].apply(&robot.links[k].com.map(T::c)))
}

/// Centre of mass of the whole robot in R0.
pub fn center_of_mass<T: Real>(robot: &Robot, q: &[T; NJ]) -> Vector3<T> {
    let frames = forward_kinematics(robot, q);
    let coms = link_coms(robot, &frames);
    let mut c = Vector3::zeros();
    for (k, ck) in coms.iter().enumerate() {
        c += ck * T::c(robot.links[k].mass);
    }
    c / T::c(robot.total_mass())
}

/// Geometric Jacobian of link 12 at the origin of R12 in R0 axes (eq. 7, base at rest):
/// `[V₁₂; ω₁₂] = J₁₂ q̇`.
pub fn jacobian_12_r0<T: Real>(robot: &Robot, q: &[T; NJ]) -> Jacobian<T> {
    let f = forward_kinematics(robot, q);
    jacobian_at(&f, NJ, &f[NJ].pos)
}

/// The same Jacobian in R12 axes, ¹²J₁₂ (eq. 8).
pub fn jacobian_12_r12<T: Real>(robot: &Robot, q: &[T; NJ]) -> Jacobian<T> {
    let f = forward_kinematics(robot, q);
    let j0 = jacobian_at(&f, NJ, &f[NJ].pos);
    rotate_jacobian(&f[NJ].rot.transpose(), &j0)
}

/// Geometric Jacobian (R0 axes) of a point `p` attached to link `link` (joints 1..=link move it).
pub fn jacobian_at<T: Real>(
    frames: &[Frame<T>; NL + 1],
    link: usize,
    p: &Vector3<T>,
) -> Jacobian<T> {
    let mut j = Jacobian::zeros();
    for i in 0..link.min(NJ) {
        let fi = &frames[i + 1];
        let z = fi.rot.column(2).into_owned();
        let v = z.cross(&(p - fi.pos));
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
    }
    j
}

fn rotate_jacobian<T: Real>(r: &Matrix3<T>, j: &Jacobian<T>) -> Jacobian<T> {
    let mut out = Jacobian::zeros();
    out.fixed_view_mut::<3, NJ>(0, 0)
        .copy_from(&(r * j.fixed_view::<3, NJ>(0, 0)));
    out.fixed_view_mut::<3, NJ>(3, 0)
        .copy_from(&(r * j.fixed_view::<3, NJ>(3, 0)));
    out
}

/// Skew-symmetric matrix of the cross product, `hat(p) x = p × x`.
pub fn hat<T: Real>(p: &Vector3<T>) -> Matrix3<T> {
    let z = T::zero();
    Matrix3::new(z, -p.z, p.y, p.z, z, -p.x, -p.y, p.x, z)
}

/// The transform T of eq. (9): maps the stance-foot twist [⁰V₀; ⁰ω₀] to the contribution to the
/// twist of link 12 in R12 axes, `T = [¹²A₀, −¹²A₀ ⁰P̂₁₂; 0, ¹²A₀]`.
pub fn transform_t<T: Real>(robot: &Robot, q: &[T; NJ]) -> Matrix6<T> {
    let f = forward_kinematics(robot, q);
    let a = f[NJ].rot.transpose();
    let mut t = Matrix6::zeros();
    t.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
    t.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-a * hat(&f[NJ].pos)));
    t.fixed_view_mut::<3, 3>(3, 3).copy_from(&a);
    t
}

/// Position of every sole corner of the swing foot in R0 (the four corners of R13's rectangle).
pub fn swing_sole_corners<T: Real>(robot: &Robot, frames: &[Frame<T>; NL + 1]) -> [Vector3<T>; 4] {
    let c = robot.foot.corners();
    std::array::from_fn(|i| {
        frames[NL].apply(&Vector3::new(T::zero(), T::c(c[i][0]), T::c(c[i][1])))
    })
}
