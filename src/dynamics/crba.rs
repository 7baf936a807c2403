//! Composite-rigid-body algorithm (Walker–Orin method 3, Featherstone's CRBA) for the serial
//! chain: the efficient alternative to D_s by unit accelerations.
//!
//! A backward pass accumulates, for each i, the composite body of links i..12 as (mass m, first
//! moment h about O_i, rotational inertia I about O_i) in frame i. A unit acceleration of joint i
//! asks that composite for the wrench (z × h, I z) at O_i; carrying it down the chain gives the
//! column D_{·,i} (and, down to R0, the coupling with the stance foot's six coordinates).

use super::{FullMassMatrix, MassMatrix};
use crate::kinematics::{dh_rot, hat, lift, DhRot, Lever, Twist};
use crate::model::{Robot, NJ, NL};
use crate::scalar::Real;
use nalgebra::{Matrix3, Vector3};

/// A symmetric 3×3 matrix by its six entries.
#[derive(Clone, Copy)]
struct Sym3<T: Real> {
    xx: T,
    yy: T,
    zz: T,
    xy: T,
    xz: T,
    yz: T,
}

impl<T: Real> Sym3<T> {
    /// `Rot_x(α) · Rot_z(θ) · S · (Rot_x(α) · Rot_z(θ))ᵀ` as two plane rotations of S:
    /// about z by θ (the xy block turns by 2θ, the (xz, yz) column by θ), then about x by α.
    #[inline(always)]
    fn rotate(&self, r: &DhRot<T>) -> Sym3<T> {
        let (xx, yy, xy, xz, yz) = plane(self.xx, self.yy, self.xy, self.xz, self.yz, r.ct, r.st);
        let zz = self.zz;
        let (yy, zz, yz, xy, xz) = match r.twist {
            Twist::Zero => (yy, zz, yz, xy, xz),
            // Rot_x(±π/2): y ← ∓z, z ← ±y.
            Twist::PlusHalfPi => (zz, yy, -yz, -xz, xy),
            Twist::MinusHalfPi => (zz, yy, -yz, xz, -xy),
            Twist::General => plane(yy, zz, yz, xy, xz, r.ca, r.sa),
        };
        Sym3 {
            xx,
            yy,
            zz,
            xy,
            xz,
            yz,
        }
    }

    /// S · e_z, the third column.
    #[inline(always)]
    fn col_z(&self) -> Vector3<T> {
        Vector3::new(self.xz, self.yz, self.zz)
    }
}

/// Rotates the 2×2 block [[a, b], [b, d]] of a symmetric matrix by the plane rotation
/// Q = [[c, −s], [s, c]] (Q S Qᵀ), and the off-block column (u, v) by Q. Returns
/// (a', d', b', u', v').
#[inline(always)]
fn plane<T: Real>(a: T, d: T, b: T, u: T, v: T, c: T, s: T) -> (T, T, T, T, T) {
    let half = T::c(0.5);
    let c2 = c * c - s * s;
    let s2 = (s * c) * T::c(2.0);
    let mean = (a + d) * half;
    let diff = (a - d) * half;
    let t = c2 * diff - s2 * b;
    (
        mean + t,
        mean - t,
        s2 * diff + c2 * b,
        c * u - s * v,
        s * u + c * v,
    )
}

/// A composite body: mass m, first moment h about O_i and rotational inertia I about O_i, in
/// frame i.
struct Composite<T: Real> {
    m: T,
    h: Vector3<T>,
    i: Sym3<T>,
}

/// Link k's own (m, h, I about O_k) in frame k: I_O = I_c + m (|c|² 1 − c cᵀ).
fn link_body<T: Real>(robot: &Robot, k: usize) -> Composite<T> {
    let l = &robot.links[k];
    let (c, ic, m) = (&l.com, &l.inertia, l.mass);
    let e = |i: usize, j: usize| T::c(0.5 * (ic[(i, j)] + ic[(j, i)]));
    let cc = |a: f64, b: f64| T::c(m * a * b);
    Composite {
        m: T::c(m),
        h: lift(&(c * m)),
        i: Sym3 {
            xx: e(0, 0) + cc(c.y, c.y) + cc(c.z, c.z),
            yy: e(1, 1) + cc(c.x, c.x) + cc(c.z, c.z),
            zz: e(2, 2) + cc(c.x, c.x) + cc(c.y, c.y),
            xy: e(0, 1) - cc(c.x, c.y),
            xz: e(0, 2) - cc(c.x, c.z),
            yz: e(1, 2) - cc(c.y, c.z),
        },
    }
}

/// Adds `child` (in frame j+1) to `acc` (in frame j), with ^jR_{j+1} = r, ^jP_{j+1} = p:
/// I += R I_child Rᵀ + 2 (p·h) 1 − h pᵀ − p hᵀ + m (|p|² 1 − p pᵀ), h = R h_child.
#[inline(always)]
fn accumulate<T: Real>(
    acc: &mut Composite<T>,
    child: &Composite<T>,
    r: &DhRot<T>,
    lever: &Lever<T>,
) {
    let p = &lever.p;
    let h = r.mul(&child.h);
    let m = child.m;
    let ri = child.i.rotate(r);
    acc.m += m;
    if lever.on_x {
        // p = (d, 0, 0): the x moment is unchanged, y and z gain 2 d h_x + m d².
        let d = p.x;
        let hx = h.x;
        let diag = d * (hx + hx + m * d);
        acc.h += Vector3::new(hx + m * d, h.y, h.z);
        acc.i.xx += ri.xx;
        acc.i.yy += ri.yy + diag;
        acc.i.zz += ri.zz + diag;
        acc.i.xy += ri.xy - d * h.y;
        acc.i.xz += ri.xz - d * h.z;
        acc.i.yz += ri.yz;
        return;
    }
    // a = m p + h (so that −h pᵀ − p hᵀ − m p pᵀ = −a pᵀ − p hᵀ), diagonal term 2 p·h + m|p|².
    let mp = p * m;
    let a = mp + h;
    let diag = p.dot(&(h + a));
    acc.h += a;
    acc.i.xx += ri.xx + diag - (a.x * p.x + p.x * h.x);
    acc.i.yy += ri.yy + diag - (a.y * p.y + p.y * h.y);
    acc.i.zz += ri.zz + diag - (a.z * p.z + p.z * h.z);
    acc.i.xy += ri.xy - (a.x * p.y + p.x * h.y);
    acc.i.xz += ri.xz - (a.x * p.z + p.x * h.z);
    acc.i.yz += ri.yz - (a.y * p.z + p.y * h.z);
}

/// Runs the CRBA; `set(row, col, value)` receives the upper triangle of D in 18-coordinate
/// numbering (0..6 base, 6..18 joints) when `with_base`, else of D_s (0..12).
#[inline(always)]
fn crba_core<T: Real>(
    robot: &Robot,
    q: &[T; NJ],
    with_base: bool,
    mut set: impl FnMut(usize, usize, T),
) {
    let mut rot = [DhRot::identity(); NJ];
    let mut pos = [Lever::zero(); NJ];
    for j in 0..NJ {
        (rot[j], pos[j]) = dh_rot(robot.dh(j), q[j]);
    }
    let off = if with_base { 6 } else { 0 };
    // Composite bodies, built from link 12 down; column i is produced as soon as composite i is.
    let mut comp = link_body::<T>(robot, NL - 1);
    for i in (1..NL).rev() {
        if i < NL - 1 {
            let mut acc = link_body::<T>(robot, i);
            accumulate(&mut acc, &comp, &rot[i], &pos[i]);
            comp = acc;
        }
        // Unit acceleration of joint i about z_i at O_i: wrench (z × h, I z).
        let mut f = Vector3::new(-comp.h.y, comp.h.x, T::zero());
        let mut n = comp.i.col_z();
        set(off + i - 1, off + i - 1, n.z);
        for j in (1..i).rev() {
            // Carry (f, n) from frame j+1 into frame j.
            f = rot[j].mul(&f);
            n = rot[j].mul(&n) + pos[j].cross(&f);
            set(off + j - 1, off + i - 1, n.z);
        }
        if with_base {
            let f0 = rot[0].mul(&f);
            let n0 = rot[0].mul(&n) + pos[0].cross(&f0);
            for k in 0..3 {
                set(k, off + i - 1, f0[k]);
                set(3 + k, off + i - 1, n0[k]);
            }
        }
    }
    if with_base {
        let mut acc = link_body::<T>(robot, 0);
        accumulate(&mut acc, &comp, &rot[0], &pos[0]);
        let hh = hat(&acc.h);
        let ai = &acc.i;
        let inertia = Matrix3::new(
            ai.xx, ai.xy, ai.xz, ai.xy, ai.yy, ai.yz, ai.xz, ai.yz, ai.zz,
        );
        for r in 0..3 {
            set(r, r, acc.m);
            for c in 0..3 {
                set(r, 3 + c, -hh[(r, c)]);
                if c >= r {
                    set(3 + r, 3 + c, inertia[(r, c)]);
                }
            }
        }
    }
}

/// D_s(q) by the composite-rigid-body algorithm.
pub fn crba<T: Real>(robot: &Robot, q: &[T; NJ]) -> MassMatrix<T> {
    let mut d = MassMatrix::<T>::zeros();
    crba_core(robot, q, false, |r, c, v| {
        d[(r, c)] = v;
        d[(c, r)] = v;
    });
    d
}

/// The 18×18 D of eq. (4) by the composite-rigid-body algorithm.
pub fn crba_full<T: Real>(robot: &Robot, q: &[T; NJ]) -> FullMassMatrix<T> {
    let mut d = FullMassMatrix::<T>::zeros();
    crba_core(robot, q, true, |r, c, v| {
        d[(r, c)] = v;
        d[(c, r)] = v;
    });
    d
}
