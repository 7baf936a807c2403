//! Forward kinematics of frames 0–13, centres of mass, the Jacobian of link 12 (eq. 7–8) and the
//! transform T of eq. (9). Generic over the scalar so the gait can be differentiated exactly.
//!
//! * [`ik`] — the legs' inverse kinematics: double-support postures from seven parameters (§3.1).
//! * [`mirror`] — the sagittal mirror behind the leg exchange E (eq. 14–15): its signs from the
//!   geometry, and the symmetry check.
//! * [`size`] — the robot's size relative to SPEJBL, for the size-dependent defaults.

pub mod ik;
pub mod mirror;
pub mod size;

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
    let (ca, sa) = (T::c(dh.ca()), T::c(dh.sa()));
    let z = T::zero();
    Frame {
        rot: Matrix3::new(ct, -st, z, ca * st, ca * ct, -sa, sa * st, sa * ct, ca),
        pos: Vector3::new(T::c(dh.d), T::c(-dh.sa() * dh.r), T::c(dh.ca() * dh.r)),
    }
}

/// How Rot_x(α) of a DH row is applied: SPEJBL's rows (like most robots') have α = 0 or
/// ±π/2, where the rotation is the identity or a signed swap of y and z (cos α = 6e-17 in
/// `f64` is taken as the exact 0 it stands for).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Twist {
    Zero,
    PlusHalfPi,
    MinusHalfPi,
    General,
}

impl Twist {
    #[inline(always)]
    pub fn of(dh: &Dh) -> Twist {
        if dh.sa() == 0.0 && dh.ca() == 1.0 {
            Twist::Zero
        } else if dh.ca().abs() < 1e-15 && dh.sa() == 1.0 {
            Twist::PlusHalfPi
        } else if dh.ca().abs() < 1e-15 && dh.sa() == -1.0 {
            Twist::MinusHalfPi
        } else {
            Twist::General
        }
    }
}

/// The rotation ^{j−1}R_j = Rot_x(α) · Rot_z(θ) of one DH row, kept as its sines and cosines
/// so that a product with a vector is two plane rotations (4 multiplications when α is 0 or
/// ±π/2, 8 otherwise) and the matrix is never formed (the hot loops of Newton–Euler and the
/// CRBA).
#[derive(Debug, Clone, Copy)]
pub(crate) struct DhRot<T: Real> {
    pub ct: T,
    pub st: T,
    pub ca: T,
    pub sa: T,
    pub twist: Twist,
}

impl<T: Real> DhRot<T> {
    pub fn identity() -> Self {
        DhRot {
            ct: T::one(),
            st: T::zero(),
            ca: T::one(),
            sa: T::zero(),
            twist: Twist::Zero,
        }
    }

    /// `R v` (child-frame vector expressed in the parent frame).
    #[inline(always)]
    pub fn mul(&self, v: &Vector3<T>) -> Vector3<T> {
        let ux = self.ct * v.x - self.st * v.y;
        let uy = self.st * v.x + self.ct * v.y;
        match self.twist {
            Twist::Zero => Vector3::new(ux, uy, v.z),
            Twist::PlusHalfPi => Vector3::new(ux, -v.z, uy),
            Twist::MinusHalfPi => Vector3::new(ux, v.z, -uy),
            Twist::General => Vector3::new(
                ux,
                self.ca * uy - self.sa * v.z,
                self.sa * uy + self.ca * v.z,
            ),
        }
    }

    /// `Rᵀ v` (parent-frame vector expressed in the child frame).
    #[inline(always)]
    pub fn tmul(&self, v: &Vector3<T>) -> Vector3<T> {
        let (uy, uz) = match self.twist {
            Twist::Zero => (v.y, v.z),
            Twist::PlusHalfPi => (v.z, -v.y),
            Twist::MinusHalfPi => (-v.z, v.y),
            Twist::General => (self.ca * v.y + self.sa * v.z, self.ca * v.z - self.sa * v.y),
        };
        Vector3::new(
            self.ct * v.x + self.st * uy,
            self.ct * uy - self.st * v.x,
            uz,
        )
    }

    /// The matrix R (the entries of [`dh_transform`]).
    pub fn matrix(&self) -> Matrix3<T> {
        let (ct, st, ca, sa) = (self.ct, self.st, self.ca, self.sa);
        Matrix3::new(
            ct,
            -st,
            T::zero(),
            ca * st,
            ca * ct,
            -sa,
            sa * st,
            sa * ct,
            ca,
        )
    }
}

/// The origin ^{j−1}P_j = (d, −r sin α, r cos α) of one DH row; `on_x` when r = 0 (the
/// usual case), where `p × v` costs two multiplications.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lever<T: Real> {
    pub p: Vector3<T>,
    pub on_x: bool,
}

impl<T: Real> Lever<T> {
    pub fn zero() -> Self {
        Lever {
            p: Vector3::zeros(),
            on_x: true,
        }
    }

    /// `p × v`.
    #[inline(always)]
    pub fn cross(&self, v: &Vector3<T>) -> Vector3<T> {
        if self.on_x {
            let d = self.p.x;
            Vector3::new(T::zero(), -(d * v.z), d * v.y)
        } else {
            cross(&self.p, v)
        }
    }
}

/// The DH transform of one row as ([`DhRot`], [`Lever`]).
#[inline(always)]
pub(crate) fn dh_rot<T: Real>(dh: &Dh, q: T) -> (DhRot<T>, Lever<T>) {
    let (st, ct) = (q + T::c(dh.theta_offset)).sin_cos();
    (
        DhRot {
            ct,
            st,
            ca: T::c(dh.ca()),
            sa: T::c(dh.sa()),
            twist: Twist::of(dh),
        },
        Lever {
            p: Vector3::new(T::c(dh.d), T::c(-dh.sa() * dh.r), T::c(dh.ca() * dh.r)),
            on_x: dh.r == 0.0,
        },
    )
}

/// `a × b` written out (what the hot loops use).
#[inline(always)]
pub(crate) fn cross<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

/// `M v` for a constant (f64) matrix and a generic vector, without converting M first.
#[inline(always)]
pub(crate) fn mat_vec<T: Real>(m: &Matrix3<f64>, v: &Vector3<T>) -> Vector3<T> {
    let e = |i: usize, j: usize| T::c(m[(i, j)]);
    Vector3::new(
        v.x * e(0, 0) + v.y * e(0, 1) + v.z * e(0, 2),
        v.x * e(1, 0) + v.y * e(1, 1) + v.z * e(1, 2),
        v.x * e(2, 0) + v.y * e(2, 1) + v.z * e(2, 2),
    )
}

/// A constant (f64) vector lifted to the scalar T.
#[inline(always)]
pub(crate) fn lift<T: Real>(v: &Vector3<f64>) -> Vector3<T> {
    Vector3::new(T::c(v.x), T::c(v.y), T::c(v.z))
}

/// Frames 0..13 in R0 (frame 0 is the identity; frame 13 is the swing sole).
pub fn forward_kinematics<T: Real>(robot: &Robot, q: &[T; NJ]) -> [Frame<T>; NL + 1] {
    chain_frames(std::array::from_fn(|j| robot.dh(j)), q)
}

/// Frames 0..13 in R0 of the chain given by its DH rows (joints 1..12, then frame 13).
pub fn chain_frames<T: Real>(rows: [&Dh; NL], q: &[T; NJ]) -> [Frame<T>; NL + 1] {
    let mut f = [Frame::identity(); NL + 1];
    for j in 0..NL {
        let qj = if j < NJ { q[j] } else { T::zero() };
        f[j + 1] = f[j].compose(&dh_transform(rows[j], qj));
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
