//! Joint axes and soles → Khalil–Kleinfinger modified DH (paper Table 1) and link-frame
//! inertials, for any axis directions.
//!
//! Frame j (j = 1..12) has z_j on joint j's axis and x_j on the common normal of axes j and
//! j + 1, its origin where that normal meets axis j; where two axes are parallel the normal is
//! taken through the foot of the previous one (so r_j = 0), where they intersect x_j = ±z_j ×
//! z_{j+1} (the sign nearest x_{j−1}). R0 lies on the right sole directly below O1 (the point of
//! the first ankle axis nearest the second), x0 up, z0 forward; R13 on the left sole directly
//! below the foot of x11 on the last ankle axis, x13 down, z13 forward. Row 1 needs the first
//! ankle axis parallel to the sole (z1 ⊥ x0); row 13 is always representable. The rows are
//! then read off the frames and the chain is rebuilt from them to check it reproduces every
//! frame.

use super::biped::Biped;
use super::{Fail, ImportError};
use crate::kinematics::{chain_frames, Frame};
use crate::model::{Dh, NJ, NL};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::FRAC_PI_2;

/// A frame as origin and x, z axes.
#[derive(Debug, Clone, Copy)]
struct Axes {
    o: Vector3<f64>,
    x: Vector3<f64>,
    z: Vector3<f64>,
}

impl Axes {
    fn frame(&self) -> Frame<f64> {
        Frame {
            rot: Matrix3::from_columns(&[self.x, self.z.cross(&self.x), self.z]),
            pos: self.o,
        }
    }
}

/// The common normal of line (p, u) and line (q, v): the point on the first line and the unit
/// normal from it toward the second (`None` when the lines meet or are parallel and coincide).
enum Normal {
    Skew(Vector3<f64>, Vector3<f64>),
    Meet(Vector3<f64>),
    Parallel,
}

fn common_normal(
    p: &Vector3<f64>,
    u: &Vector3<f64>,
    q: &Vector3<f64>,
    v: &Vector3<f64>,
    scale: f64,
) -> Normal {
    if u.cross(v).norm() < 1e-9 {
        return Normal::Parallel;
    }
    let w = p - q;
    let b = u.dot(v);
    let den = 1.0 - b * b;
    let (d, e) = (u.dot(&w), v.dot(&w));
    let (s, t) = ((b * e - d) / den, (e - b * d) / den);
    let (a, c) = (p + u * s, q + v * t);
    let gap = c - a;
    if gap.norm() <= 1e-12 * scale {
        Normal::Meet(a)
    } else {
        Normal::Skew(a, gap.normalize())
    }
}

/// Angle from a to b about axis n (a, b ⊥ n).
fn angle_about(a: &Vector3<f64>, b: &Vector3<f64>, n: &Vector3<f64>) -> f64 {
    n.dot(&a.cross(b)).atan2(a.dot(b))
}

/// Angles within 1e-12 rad of a multiple of π/2 become exact (SPEJBL-like rows then take the
/// fast paths of Newton–Euler and the CRBA); lengths within 1e-12 m of 0 become 0.
fn snap_angle(a: f64) -> f64 {
    let k = (a / FRAC_PI_2).round();
    if (a - k * FRAC_PI_2).abs() < 1e-12 {
        match k as i64 {
            0 => 0.0,
            1 => FRAC_PI_2,
            -1 => -FRAC_PI_2,
            2 | -2 => std::f64::consts::PI.copysign(a),
            _ => a,
        }
    } else {
        a
    }
}

fn snap_len(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        0.0
    } else {
        x
    }
}

/// The modified-DH description: rows 1..12, frame 13, and every frame 0..13 at q = 0 as the rows
/// rebuild it (frame 0 = R0), in W.
pub struct Mdh {
    pub rows: Vec<Dh>,
    pub frame13: Dh,
    pub frames: Vec<Frame<f64>>,
}

/// Builds the modified-DH description of the biped.
pub fn mdh(b: &Biped, fail: &Fail) -> Result<Mdh, ImportError> {
    let j = &b.joints;
    let scale = j.iter().map(|a| a.point.norm()).fold(1e-3, f64::max);
    let (sr, sl) = (&b.soles[0], &b.soles[1]);
    // O1 first (it does not depend on R0), then R0 below it.
    let o1 = match common_normal(&j[0].point, &j[0].dir, &j[1].point, &j[1].dir, scale) {
        Normal::Skew(a, _) | Normal::Meet(a) => a,
        Normal::Parallel => project(&sr.centre, &j[0].point, &j[0].dir),
    };
    let up = sr.up;
    let tilt = j[0].dir.dot(&up);
    if tilt.abs() > 1e-9 {
        return Err(fail.at(
            &format!("joint `{}`", j[0].name),
            format!(
                "the first ankle axis is not parallel to the sole (it leaves the sole's plane by \
                 {:.3e} rad): the robot file's first row Rot_x(α)·Trans_x(d)·… from R0 (x0 \
                 normal to the sole) cannot represent it",
                tilt.asin()
            ),
        ));
    }
    let mut fr = vec![Axes {
        o: o1 - up * (o1 - sr.centre).dot(&up),
        x: up,
        z: sr.forward,
    }];
    let mut o13 = Vector3::zeros();
    for i in 1..=NJ {
        let (z, p) = (j[i - 1].dir, j[i - 1].point);
        let prev = fr[i - 1];
        // Where x_{i−1} meets axis i.
        let foot = project(&prev.o, &p, &z);
        let (q, v) = if i < NJ {
            (j[i].point, j[i].dir)
        } else {
            // R13 on the left sole, directly below that point; its z line is the next axis.
            o13 = foot - sl.up * (foot - sl.centre).dot(&sl.up);
            (o13, sl.forward)
        };
        let (o, x) = match common_normal(&foot, &z, &q, &v, scale) {
            Normal::Skew(a, n) => (a, n),
            Normal::Meet(a) => {
                let n = z.cross(&v).normalize();
                (a, if n.dot(&prev.x) < 0.0 { -n } else { n })
            }
            Normal::Parallel => {
                // Through the foot, toward the other line (along x_{i−1} made perpendicular
                // to z when the lines coincide).
                let d = q - foot;
                let n = d - z * d.dot(&z);
                let n = if n.norm() > 1e-12 * scale {
                    n
                } else {
                    prev.x - z * prev.x.dot(&z)
                };
                (foot, n.normalize())
            }
        };
        fr.push(Axes { o, x, z });
    }
    fr.push(Axes {
        o: o13,
        x: -sl.up,
        z: sl.forward,
    });
    rows_from_frames(&fr, b, fail)
}

/// The point of line (p, u) nearest to `a`.
fn project(a: &Vector3<f64>, p: &Vector3<f64>, u: &Vector3<f64>) -> Vector3<f64> {
    p + u * (a - p).dot(u)
}

/// Reads the rows off the frames and rebuilds the chain from them.
fn rows_from_frames(fr: &[Axes], b: &Biped, fail: &Fail) -> Result<Mdh, ImportError> {
    let mut rows = Vec::with_capacity(NL);
    for k in 1..=NL {
        let (a, c) = (&fr[k - 1], &fr[k]);
        let dp = c.o - a.o;
        rows.push(Dh::new(
            snap_angle(angle_about(&a.z, &c.z, &a.x)),
            snap_angle(angle_about(&a.x, &c.x, &c.z)),
            snap_len(dp.dot(&c.z)),
            snap_len(dp.dot(&a.x)),
        ));
    }
    let refs: [&Dh; NL] = std::array::from_fn(|k| &rows[k]);
    let rebuilt = chain_frames(refs, &[0.0; NJ]);
    let base = fr[0].frame();
    let scale = fr
        .iter()
        .map(|f| (f.o - fr[0].o).norm())
        .fold(1e-3, f64::max);
    let mut frames = Vec::with_capacity(NL + 1);
    for k in 0..=NL {
        let f = base.compose(&rebuilt[k]);
        let want = fr[k].frame();
        let (dr, dp) = ((f.rot - want.rot).abs().max(), (f.pos - want.pos).norm());
        if dr > 1e-9 || dp > 1e-9 * scale {
            let what = if k == 0 {
                "R0".to_string()
            } else if k <= NJ {
                format!("joint `{}`", b.joints[k - 1].name)
            } else {
                "R13 (the left sole)".to_string()
            };
            return Err(fail.at(
                &what,
                format!(
                    "the modified-DH rows do not reproduce frame {k} (off by {dr:.2e} in \
                     rotation, {dp:.2e} m): this frame cannot be represented"
                ),
            ));
        }
        frames.push(f);
    }
    let frame13 = rows.pop().expect("13 rows");
    Ok(Mdh {
        rows,
        frame13,
        frames,
    })
}
