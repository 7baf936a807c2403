//! The soles: where each foot touches the ground, in the URDF root frame at the zero
//! configuration. From the foot's collision boxes (the lowest face of the lowest box) or
//! spheres (the rectangle around the lowest points), or from `--sole WIDTH,LENGTH[,OFFSET_Y,
//! OFFSET_Z[,DEPTH]]`: a rectangle in the plane DEPTH below the foot link's origin (0 for a
//! sole frame link), normal to the link axis nearest the vertical. "Up" is the direction from the ankle to the hips, "forward" is
//! left × up with "left" from the right foot to the left one; the sole's axes are the box's (or
//! the foot link's) axes nearest those directions, so that they are exact.

use super::chain::FootGroup;
use super::tree::Shape;
use super::{Fail, ImportError};
use nalgebra::{Matrix3, Vector3};

/// `--sole`: the rectangle's size and its centre's offset from the foot link's origin, in the
/// sole's axes (outward from the robot's middle, forward), and the depth of its plane below
/// that origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoleSpec {
    pub width: f64,
    pub length: f64,
    pub offset_y: f64,
    pub offset_z: f64,
    pub depth: f64,
}

/// A flat rectangular sole.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sole {
    /// Centre of the rectangle (on the sole plane).
    pub centre: Vector3<f64>,
    /// Unit normal pointing into the foot (up).
    pub up: Vector3<f64>,
    /// Unit forward direction, perpendicular to `up`.
    pub forward: Vector3<f64>,
    /// Lateral size (m).
    pub width: f64,
    /// Forward size (m).
    pub length: f64,
    /// Plate thickness for the simulator's collision box (m).
    pub thickness: f64,
}

/// The largest angle between a guessed direction and the box or link axis taken for it.
const SNAP_COS: f64 = 0.866; // 30°

/// The axis (column of `rot`, signed) nearest to `dir`, among those not excluded.
fn nearest_axis(
    rot: &Matrix3<f64>,
    dir: &Vector3<f64>,
    skip: Option<usize>,
) -> (usize, Vector3<f64>, f64) {
    (0..3)
        .filter(|&k| Some(k) != skip)
        .map(|k| {
            let a = rot.column(k).into_owned();
            let c = a.dot(dir);
            (k, a * c.signum(), c.abs())
        })
        .fold(
            (0, Vector3::zeros(), -1.0),
            |b, x| if x.2 > b.2 { x } else { b },
        )
}

fn degrees(cos: f64) -> f64 {
    cos.clamp(-1.0, 1.0).acos().to_degrees()
}

/// Up and forward as exact axes of `rot`.
fn axes(
    rot: &Matrix3<f64>,
    up_guess: &Vector3<f64>,
    fwd_guess: &Vector3<f64>,
    what: &str,
    fail: &Fail,
) -> Result<((usize, Vector3<f64>), (usize, Vector3<f64>)), ImportError> {
    let (ku, up, cu) = nearest_axis(rot, up_guess, None);
    if cu < SNAP_COS {
        return Err(fail.at(
            what,
            format!(
                "no axis of its frame is near the vertical (the nearest is {:.0}° off): the \
                 sole's normal must be one of them",
                degrees(cu)
            ),
        ));
    }
    let (kf, fwd, cf) = nearest_axis(rot, fwd_guess, Some(ku));
    if cf < SNAP_COS {
        return Err(fail.at(
            what,
            format!(
                "no axis of its frame is near the forward direction (the nearest is {:.0}° off)",
                degrees(cf)
            ),
        ));
    }
    Ok(((ku, up), (kf, fwd)))
}

/// The sole of one foot. `outward` is +1 for the right foot (the sole's y points right) and −1
/// for the left.
pub fn sole(
    foot: &FootGroup,
    spec: Option<&SoleSpec>,
    up_guess: &Vector3<f64>,
    left: &Vector3<f64>,
    outward: f64,
    fail: &Fail,
) -> Result<Sole, ImportError> {
    let fwd_guess = left.cross(up_guess).normalize();
    let what = format!("link `{}`", foot.link);
    if let Some(s) = spec {
        let ((_, up), (_, forward)) = axes(&foot.frame.rot, up_guess, &fwd_guess, &what, fail)?;
        let lateral = forward.cross(&up) * outward;
        return Ok(Sole {
            centre: foot.frame.pos + lateral * s.offset_y + forward * s.offset_z - up * s.depth,
            up,
            forward,
            width: s.width,
            length: s.length,
            thickness: 0.1 * s.length,
        });
    }
    // Boxes: the lowest face of the lowest box.
    let mut best: Option<(f64, Sole)> = None;
    for sh in &foot.shapes {
        let Shape::Box { frame, size } = sh else {
            continue;
        };
        // A box turned away from the sole's axes (a toe, a bumper) is not a sole.
        let Ok(((ku, up), (kf, forward))) = axes(&frame.rot, up_guess, &fwd_guess, &what, fail)
        else {
            continue;
        };
        let kl = 3 - ku - kf;
        let centre = frame.pos - up * (0.5 * size[ku]);
        let height = centre.dot(up_guess);
        if best.as_ref().is_none_or(|b| height < b.0) {
            best = Some((
                height,
                Sole {
                    centre,
                    up,
                    forward,
                    width: size[kl],
                    length: size[kf],
                    thickness: size[ku],
                },
            ));
        }
    }
    if let Some((_, s)) = best {
        return Ok(s);
    }
    // Spheres: the rectangle around the lowest points, in the foot link's axes.
    let spheres: Vec<(Vector3<f64>, f64)> = foot
        .shapes
        .iter()
        .filter_map(|s| match s {
            Shape::Sphere { centre, radius } => Some((*centre, *radius)),
            _ => None,
        })
        .collect();
    if spheres.len() >= 3 {
        let ((_, up), (_, forward)) = axes(&foot.frame.rot, up_guess, &fwd_guess, &what, fail)?;
        let lateral = forward.cross(&up);
        let low: Vec<Vector3<f64>> = spheres.iter().map(|(c, r)| c - up * *r).collect();
        let h = low.iter().map(|p| p.dot(&up)).fold(f64::INFINITY, f64::min);
        let on: Vec<&Vector3<f64>> = low.iter().filter(|p| p.dot(&up) < h + 1e-3).collect();
        let range = |d: &Vector3<f64>| {
            on.iter()
                .map(|p| p.dot(d))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                })
        };
        let ((y0, y1), (z0, z1)) = (range(&lateral), range(&forward));
        if y1 - y0 > 1e-6 && z1 - z0 > 1e-6 {
            let length = z1 - z0;
            return Ok(Sole {
                centre: up * h + lateral * (0.5 * (y0 + y1)) + forward * (0.5 * (z0 + z1)),
                up,
                forward,
                width: y1 - y0,
                length,
                thickness: 0.1 * length,
            });
        }
    }
    Err(fail.at(
        &what,
        "the foot has no collision box (nor three or more spheres) to take the sole from \
         (meshes are not read): give --sole WIDTH,LENGTH[,OFFSET_Y,OFFSET_Z[,DEPTH]], a \
         rectangle DEPTH below this link's origin (name the foot's sole frame link if it has \
         one, with DEPTH 0)",
    ))
}
