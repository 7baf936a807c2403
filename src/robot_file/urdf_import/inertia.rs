//! Spatial inertia of a rigid body about the origin of the frame it is written in: mass m, first
//! moment of mass h = m c and rotational inertia I_O about the origin. Sums and averages of
//! bodies written in one frame are sums and averages of these three (that is what lumping and
//! symmetrising do); moving a body to another frame and mirroring it are exact.

use crate::kinematics::{hat, Frame};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// (m, h, I_O) of a rigid body in some frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialInertia {
    pub mass: f64,
    /// First moment of mass about the origin, m·c (kg·m).
    pub h: Vector3<f64>,
    /// Rotational inertia about the origin (kg·m²).
    pub i: Matrix3<f64>,
}

impl SpatialInertia {
    pub fn zero() -> Self {
        SpatialInertia {
            mass: 0.0,
            h: Vector3::zeros(),
            i: Matrix3::zeros(),
        }
    }

    /// From the mass, the centre of mass and the inertia about the centre of mass (parallel-axis
    /// theorem: I_O = I_c + m (|c|² 1 − c cᵀ)).
    pub fn from_com(mass: f64, com: &Vector3<f64>, i_c: &Matrix3<f64>) -> Self {
        let cx = hat(com);
        SpatialInertia {
            mass,
            h: com * mass,
            i: i_c - cx * cx * mass,
        }
    }

    /// Centre of mass (the origin for a massless body).
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// Rotational inertia about the centre of mass.
    pub fn inertia_at_com(&self) -> Matrix3<f64> {
        let cx = hat(&self.com());
        let i = self.i + cx * cx * self.mass;
        0.5 * (i + i.transpose())
    }

    /// The same body written in the parent frame of `f` (f places this body's frame in the
    /// parent): `h' = R h + m p`, `I' = R I Rᵀ − ([Rh]×[p]× + [p]×[Rh]×) − m [p]×²`.
    pub fn transformed(&self, f: &Frame<f64>) -> Self {
        let rh = f.rot * self.h;
        let (px, rhx) = (hat(&f.pos), hat(&rh));
        let i = f.rot * self.i * f.rot.transpose() - (rhx * px + px * rhx) - px * px * self.mass;
        SpatialInertia {
            mass: self.mass,
            h: rh + f.pos * self.mass,
            i: 0.5 * (i + i.transpose()),
        }
    }

    /// The mirror image through a reflection `s` (orthogonal, det −1) about the origin:
    /// h' = S h, I' = S I Sᵀ.
    pub fn mirrored(&self, s: &Matrix3<f64>) -> Self {
        SpatialInertia {
            mass: self.mass,
            h: s * self.h,
            i: s * self.i * s.transpose(),
        }
    }

    pub fn add(&self, o: &SpatialInertia) -> Self {
        SpatialInertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            i: self.i + o.i,
        }
    }

    /// (self + o) / 2.
    pub fn average(&self, o: &SpatialInertia) -> Self {
        SpatialInertia {
            mass: 0.5 * (self.mass + o.mass),
            h: 0.5 * (self.h + o.h),
            i: 0.5 * (self.i + o.i),
        }
    }
}

/// Why a rotational inertia is not that of a rigid body, or `None` when it is: principal moments
/// (of the symmetric part) must be ≥ 0 and each at most the sum of the other two. Tolerances
/// are relative to the largest moment (`rel`).
pub fn unphysical(i: &Matrix3<f64>, rel: f64) -> Option<String> {
    if i.iter().any(|x| !x.is_finite()) {
        return Some("inertia has a non-finite entry".into());
    }
    let ev = SymmetricEigen::new(0.5 * (i + i.transpose())).eigenvalues;
    let scale = ev.abs().max();
    let tol = rel * scale;
    if ev.min() < -tol {
        return Some(format!(
            "principal moments {:.4e}, {:.4e}, {:.4e}: a negative moment of inertia",
            ev[0], ev[1], ev[2]
        ));
    }
    for k in 0..3 {
        let others = ev[(k + 1) % 3] + ev[(k + 2) % 3];
        if ev[k] > others + tol {
            return Some(format!(
                "principal moments {:.4e}, {:.4e}, {:.4e} violate the triangle inequality \
                 ({:.4e} > {:.4e} + {:.4e}): no rigid body has this inertia",
                ev[0],
                ev[1],
                ev[2],
                ev[k],
                ev[(k + 1) % 3],
                ev[(k + 2) % 3]
            ));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    fn body() -> SpatialInertia {
        let ic = Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.25, 0.03, -0.02, 0.03, 0.2);
        SpatialInertia::from_com(2.5, &Vector3::new(0.1, -0.2, 0.05), &ic)
    }

    #[test]
    fn transform_matches_point_masses() {
        // Eight point masses at the corners of a box: their inertia computed directly in the
        // parent frame must equal the transformed body's.
        let pts: Vec<(f64, Vector3<f64>)> = (0..8)
            .map(|k| {
                let s = |b: usize| if k & b != 0 { 1.0 } else { -1.0 };
                (
                    0.5 + 0.1 * k as f64,
                    Vector3::new(0.3 * s(1), 0.2 * s(2) + 0.1, 0.1 * s(4)),
                )
            })
            .collect();
        let about = |pts: &[(f64, Vector3<f64>)]| {
            let mut b = SpatialInertia::zero();
            for (m, r) in pts {
                b = b.add(&SpatialInertia::from_com(*m, r, &Matrix3::zeros()));
            }
            b
        };
        let f = Frame {
            rot: Rotation3::from_euler_angles(0.3, -1.1, 2.0).into_inner(),
            pos: Vector3::new(0.5, -0.7, 1.2),
        };
        let direct = about(
            &pts.iter()
                .map(|(m, r)| (*m, f.apply(r)))
                .collect::<Vec<_>>(),
        );
        let moved = about(&pts).transformed(&f);
        assert!((direct.h - moved.h).norm() < 1e-14);
        assert!((direct.i - moved.i).abs().max() < 1e-14);
        // And the COM form round-trips.
        let b = body();
        let back = SpatialInertia::from_com(b.mass, &b.com(), &b.inertia_at_com());
        assert!((back.i - b.i).abs().max() < 1e-15);
    }

    #[test]
    fn mirror_is_an_involution_and_keeps_the_com_inertia_physical() {
        let s = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
        let b = body();
        let m = b.mirrored(&s);
        assert_eq!(m.mirrored(&s), b);
        assert!(unphysical(&m.inertia_at_com(), 1e-12).is_none());
        assert!((m.com() - s * b.com()).norm() < 1e-15);
    }

    #[test]
    fn unphysical_inertias_are_named() {
        let neg = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -0.1));
        assert!(unphysical(&neg, 1e-9).unwrap().contains("negative"));
        let tri = Matrix3::from_diagonal(&Vector3::new(1.0, 0.2, 0.3));
        assert!(unphysical(&tri, 1e-9).unwrap().contains("triangle"));
        assert!(unphysical(&Matrix3::identity(), 1e-9).is_none());
    }
}
