//! Composite-rigid-body algorithm (Walker–Orin method 3, Featherstone's CRBA) for the serial
//! chain: the efficient alternative to D_s by unit accelerations.
//!
//! A backward pass accumulates, for each i, the composite body of links i..12 as (mass m, first
//! moment h about O_i, rotational inertia I about O_i) in frame i. A unit acceleration of joint i
//! asks that composite for the wrench (z × h, I z) at O_i; carrying it down the chain gives the
//! column D_{·,i} (and, down to R0, the coupling with the stance foot's six coordinates).

use super::{FullMassMatrix, MassMatrix};
use crate::kinematics::{dh_transform, hat};
use crate::model::{Robot, NJ, NL};
use crate::scalar::Real;
use nalgebra::{Matrix3, Vector3};

struct Composite<T: Real> {
    m: T,
    h: Vector3<T>,
    i: Matrix3<T>,
}

fn chain<T: Real>(robot: &Robot, q: &[T; NJ]) -> ([Matrix3<T>; NJ], [Vector3<T>; NJ]) {
    let mut rot = [Matrix3::identity(); NJ];
    let mut pos = [Vector3::zeros(); NJ];
    for j in 0..NJ {
        let f = dh_transform(robot.dh(j), q[j]);
        rot[j] = f.rot;
        pos[j] = f.pos;
    }
    (rot, pos)
}

/// Link k's own (m, h, I about O_k) in frame k.
fn link_body<T: Real>(robot: &Robot, k: usize) -> Composite<T> {
    let l = &robot.links[k];
    let c = l.com.map(T::c);
    let m = T::c(l.mass);
    let hc = hat(&c);
    Composite {
        m,
        h: c * m,
        i: l.inertia.map(T::c) - hc * hc * m,
    }
}

/// Adds `child` (in frame j+1) to `acc` (in frame j), with ^jR_{j+1} = r, ^jP_{j+1} = p.
fn accumulate<T: Real>(
    acc: &mut Composite<T>,
    child: &Composite<T>,
    r: &Matrix3<T>,
    p: &Vector3<T>,
) {
    let rh = r * child.h;
    let hp = hat(p);
    let hh = hat(&rh);
    acc.m += child.m;
    acc.h += rh + p * child.m;
    acc.i += r * child.i * r.transpose() - hp * hh - hh * hp - hp * hp * child.m;
}

/// Runs the CRBA; `set(row, col, value)` receives the upper triangle of D in 18-coordinate
/// numbering (0..6 base, 6..18 joints) when `with_base`, else of D_s (0..12).
fn crba_core<T: Real>(
    robot: &Robot,
    q: &[T; NJ],
    with_base: bool,
    mut set: impl FnMut(usize, usize, T),
) {
    let (rot, pos) = chain(robot, q);
    let off = if with_base { 6 } else { 0 };
    // Composite bodies, built from link 12 down; column i is produced as soon as composite i is.
    let mut comp = link_body::<T>(robot, NL - 1);
    for i in (1..NL).rev() {
        if i < NL - 1 {
            let mut acc = link_body::<T>(robot, i);
            accumulate(&mut acc, &comp, &rot[i], &pos[i]);
            comp = acc;
        }
        // Unit acceleration of joint i about z_i at O_i.
        let z = Vector3::new(T::zero(), T::zero(), T::one());
        let mut f = z.cross(&comp.h);
        let mut n = comp.i * z;
        set(off + i - 1, off + i - 1, n.z);
        for j in (1..i).rev() {
            // Carry (f, n) from frame j+1 into frame j.
            f = rot[j] * f;
            n = rot[j] * n + pos[j].cross(&f);
            set(off + j - 1, off + i - 1, n.z);
        }
        if with_base {
            let f0 = rot[0] * f;
            let n0 = rot[0] * n + pos[0].cross(&f0);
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
        for r in 0..3 {
            set(r, r, acc.m);
            for c in 0..3 {
                set(r, 3 + c, -hh[(r, c)]);
                if c >= r {
                    set(3 + r, 3 + c, acc.i[(r, c)]);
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
