//! Left–right symmetry of the imported biped, in the robot frame W where the sagittal mirror S
//! is y → −y: joint k against the mirror image of joint 13 − k, link k against the mirror image
//! of link 12 − k (the pelvis against its own), the right sole against the mirrored left one.
//! [`compare`] gives the largest differences; [`symmetrize`] replaces each pair by its average
//! (each spatial inertia — mass, first moment, rotational inertia about one point — by the mean
//! of itself and its mirror image; each axis line by the mean line; limits by the range both
//! joints allow) and reports how far each value moved.

use super::biped::{Axis, Biped};
use super::inertia::SpatialInertia;
use super::sole::Sole;
use crate::model::{Limits, NJ, NL};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

/// The sagittal mirror in W.
fn s() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0))
}

/// The largest value of one kind of difference, and where it is.
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct Worst {
    pub value: f64,
    pub at: String,
}

impl Worst {
    fn see(&mut self, v: f64, at: impl FnOnce() -> String) {
        if v > self.value {
            self.value = v;
            self.at = at();
        }
    }
}

/// Left–right differences (or, after [`symmetrize`], how far values moved).
#[derive(Debug, Clone, Default, Serialize, PartialEq)]
pub struct SymmetryReport {
    /// Joint axes, soles and centres of mass (m).
    pub position_m: Worst,
    /// Joint axis and sole directions (rad).
    pub direction_rad: Worst,
    /// Link masses (kg).
    pub mass_kg: Worst,
    /// Rotational inertia about the centre of mass, largest entry (kg·m²).
    pub inertia_kgm2: Worst,
    /// Joint limits (rad, rad/s, N·m).
    pub limits: Worst,
}

impl SymmetryReport {
    /// Whether every difference is round-off (the loader's mirror check tolerance, 1e-9
    /// relative, with `length` and `mass` the robot's scales).
    pub fn is_symmetric(&self, length: f64, mass: f64, inertia: f64) -> bool {
        self.position_m.value <= 1e-9 * length
            && self.direction_rad.value <= 1e-9
            && self.mass_kg.value <= 1e-9 * mass
            && self.inertia_kgm2.value <= 1e-9 * inertia
            && self.limits.value <= 1e-9
    }

    /// One line per kind.
    pub fn lines(&self) -> Vec<String> {
        let l = |name: &str, unit: &str, w: &Worst| {
            format!(
                "{name}: {:.3e} {unit}{}",
                w.value,
                if w.at.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", w.at)
                }
            )
        };
        vec![
            l("position", "m", &self.position_m),
            l("direction", "rad", &self.direction_rad),
            l("mass", "kg", &self.mass_kg),
            l("inertia", "kg·m²", &self.inertia_kgm2),
            l("limits", "(rad, rad/s, N·m)", &self.limits),
        ]
    }
}

fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Distance of a point from a line.
fn off_line(p: &Vector3<f64>, q: &Vector3<f64>, u: &Vector3<f64>) -> f64 {
    let d = p - q;
    (d - u * d.dot(u)).norm()
}

/// The sign that aligns the mirror image of joint 13 − k's axis with joint k's.
fn sign(b: &Biped, k: usize) -> f64 {
    let m = s() * b.joints[NJ - 1 - k].dir;
    if b.joints[k].dir.dot(&m) >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Joint limits seen through the exchange sign.
fn mirror_limits(l: &Limits, sign: f64) -> Limits {
    if sign > 0.0 {
        *l
    } else {
        Limits {
            q_min: -l.q_max,
            q_max: -l.q_min,
            ..*l
        }
    }
}

fn limit_gap(a: &Limits, b: &Limits) -> f64 {
    [
        a.q_min - b.q_min,
        a.q_max - b.q_max,
        a.dq_max - b.dq_max,
        a.tau_max - b.tau_max,
    ]
    .iter()
    .fold(0.0, |m, x| m.max(x.abs()))
}

/// The mirror image of joint 13 − k, as joint k.
fn mirror_axis(b: &Biped, k: usize) -> Axis {
    let o = &b.joints[NJ - 1 - k];
    let sg = sign(b, k);
    Axis {
        name: o.name.clone(),
        reversed: o.reversed,
        point: s() * o.point,
        dir: s() * o.dir * sg,
        limits: mirror_limits(&o.limits, sg),
    }
}

fn mirror_sole(x: &Sole) -> Sole {
    Sole {
        centre: s() * x.centre,
        up: s() * x.up,
        forward: s() * x.forward,
        ..*x
    }
}

fn compare_bodies(r: &mut SymmetryReport, name: &str, a: &SpatialInertia, b: &SpatialInertia) {
    r.mass_kg
        .see((a.mass - b.mass).abs(), || format!("{name} mass"));
    r.position_m.see((a.com() - b.com()).norm(), || {
        format!("{name} centre of mass")
    });
    r.inertia_kgm2.see(
        (a.inertia_at_com() - b.inertia_at_com()).abs().max(),
        || format!("{name} inertia"),
    );
}

fn compare_soles(r: &mut SymmetryReport, a: &Sole, b: &Sole, what: &str) {
    r.position_m.see((a.centre - b.centre).norm(), || {
        format!("{what} sole centre")
    });
    let size = [
        a.width - b.width,
        a.length - b.length,
        a.thickness - b.thickness,
    ];
    r.position_m
        .see(size.iter().fold(0.0, |m, x| m.max(x.abs())), || {
            format!("{what} sole size")
        });
    r.direction_rad
        .see(angle(&a.up, &b.up), || format!("{what} sole normal"));
    r.direction_rad.see(angle(&a.forward, &b.forward), || {
        format!("{what} sole forward axis")
    });
}

/// Largest left–right differences of the biped.
pub fn compare(b: &Biped) -> SymmetryReport {
    let mut r = SymmetryReport::default();
    for k in 0..NJ {
        let (a, m) = (&b.joints[k], mirror_axis(b, k));
        let what = || format!("joint `{}` against mirrored `{}`", a.name, m.name);
        r.direction_rad.see(angle(&a.dir, &m.dir), what);
        r.position_m.see(off_line(&m.point, &a.point, &a.dir), what);
        r.limits.see(limit_gap(&a.limits, &m.limits), what);
    }
    for k in 0..NL {
        let (a, m) = (&b.bodies[k], &b.bodies[NL - 1 - k]);
        let name = format!("link `{}` against mirrored `{}`", a.name, m.name);
        compare_bodies(&mut r, &name, &a.inertia, &m.inertia.mirrored(&s()));
    }
    compare_soles(
        &mut r,
        &b.soles[0],
        &mirror_sole(&b.soles[1]),
        "right against mirrored left",
    );
    r
}

/// The mean of two nearly equal lines (p, u) and (q, v), u·v > 0: the mean direction through
/// the midpoint of their closest points (of a point and its projection when parallel). Swapping
/// the lines gives the same line, and mirroring both mirrors it.
fn mean_line(
    p: &Vector3<f64>,
    u: &Vector3<f64>,
    q: &Vector3<f64>,
    v: &Vector3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let dir = (u + v).normalize();
    let w = p - q;
    let b = u.dot(v);
    let den = 1.0 - b * b;
    let mid = if u.cross(v).norm() < 1e-9 {
        let on_q = q + v * w.dot(v);
        0.5 * (p + on_q)
    } else {
        let (d, e) = (u.dot(&w), v.dot(&w));
        let (sp, tq) = ((b * e - d) / den, (e - b * d) / den);
        0.5 * ((p + u * sp) + (q + v * tq))
    };
    (mid, dir)
}

fn mean_sole(a: &Sole, b: &Sole) -> Sole {
    let up = (a.up + b.up).normalize();
    let f = a.forward + b.forward;
    Sole {
        centre: 0.5 * (a.centre + b.centre),
        up,
        forward: (f - up * f.dot(&up)).normalize(),
        width: 0.5 * (a.width + b.width),
        length: 0.5 * (a.length + b.length),
        thickness: 0.5 * (a.thickness + b.thickness),
    }
}

/// The range both joints allow.
fn common_limits(a: &Limits, b: &Limits) -> Limits {
    Limits {
        q_min: a.q_min.max(b.q_min),
        q_max: a.q_max.min(b.q_max),
        dq_max: a.dq_max.min(b.dq_max),
        tau_max: a.tau_max.min(b.tau_max),
    }
}

/// The symmetric biped: each right-side value (and the pelvis) averaged with its mirror image,
/// the left side set to the exact mirror image of the result. Also returns how far each value
/// moved. The sole normal is then made exactly perpendicular to the first ankle axis when they
/// are within 1e-6 rad of it (the modified-DH row from R0 needs it).
pub fn symmetrize(b: &Biped) -> (Biped, SymmetryReport) {
    let mut out = b.clone();
    for k in 0..NJ / 2 {
        let (a, m) = (&b.joints[k], mirror_axis(b, k));
        let (point, dir) = mean_line(&a.point, &a.dir, &m.point, &m.dir);
        out.joints[k] = Axis {
            point,
            dir,
            limits: common_limits(&a.limits, &m.limits),
            ..a.clone()
        };
    }
    for k in 0..=NL / 2 {
        let m = b.bodies[NL - 1 - k].inertia.mirrored(&s());
        out.bodies[k].inertia = b.bodies[k].inertia.average(&m);
    }
    let mut right = mean_sole(&b.soles[0], &mirror_sole(&b.soles[1]));
    let z1 = out.joints[0].dir;
    let tilt = right.up.dot(&z1);
    if tilt.abs() < 1e-6 {
        right.up = (right.up - z1 * tilt).normalize();
        let f = right.forward;
        right.forward = (f - right.up * f.dot(&right.up)).normalize();
    }
    out.soles = [right, mirror_sole(&right)];
    // The left side: exact mirror images (S negates y, which is exact in floating point).
    for k in NJ / 2..NJ {
        out.joints[k] = Axis {
            name: b.joints[k].name.clone(),
            reversed: b.joints[k].reversed,
            ..mirror_axis(&out, k)
        };
    }
    for k in NL / 2 + 1..NL {
        out.bodies[k].inertia = out.bodies[NL - 1 - k].inertia.mirrored(&s());
    }
    (out.clone(), moved(b, &out))
}

/// How far each value moved between `a` and `b`.
fn moved(a: &Biped, b: &Biped) -> SymmetryReport {
    let mut r = SymmetryReport::default();
    for (x, y) in a.joints.iter().zip(&b.joints) {
        let what = || format!("joint `{}`", x.name);
        r.direction_rad.see(angle(&x.dir, &y.dir), what);
        r.position_m.see(off_line(&x.point, &y.point, &y.dir), what);
        r.limits.see(limit_gap(&x.limits, &y.limits), what);
    }
    for (x, y) in a.bodies.iter().zip(&b.bodies) {
        compare_bodies(
            &mut r,
            &format!("link `{}`", x.name),
            &x.inertia,
            &y.inertia,
        );
    }
    for (x, y, side) in [
        (&a.soles[0], &b.soles[0], "right"),
        (&a.soles[1], &b.soles[1], "left"),
    ] {
        compare_soles(&mut r, x, y, side);
    }
    r
}
