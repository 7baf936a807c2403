//! The ground wrench on one foot, from the contact impulses rapier stored for the last step.
//!
//! rapier stores, per solver contact, the total normal impulse and the two tangent impulses of
//! the whole step (all substeps). The force direction on body 1 is `−n` (n = manifold normal),
//! the tangent basis is `t₁ = (−n).orthonormal_vector()`, `t₂ = (−n) × t₁` (the deterministic
//! basis of `compute_tangent_contact_directions`); the tangent impulses are written only with
//! the Coulomb friction model or on the multibody path (both hold here). Dividing by dt gives
//! the mean force over the step.

use super::frame::{from_vec, to_vec};
use nalgebra::Vector3;
use rapier3d_f64::dynamics::RigidBodySet;
use rapier3d_f64::geometry::{ColliderHandle, NarrowPhase};
use rapier3d_f64::utils::OrthonormalBasis;

/// Mean ground-on-foot wrench over a step, world axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootContact {
    /// Force exerted by the ground on the foot (N).
    pub force: Vector3<f64>,
    /// Moment of that force about `point` (N·m).
    pub moment: Vector3<f64>,
    /// The reduction point (the foot's sole origin), world.
    pub point: Vector3<f64>,
    /// Σ normal impulse over the step (N·s); > 0 means the foot touched.
    pub normal_impulse: f64,
    /// Σ over the contact points of (normal impulse × contact point), world (N·s·m): divided by
    /// `normal_impulse` it is the centre of pressure, from the contact points alone.
    pub normal_moment: Vector3<f64>,
    /// Number of solver contacts that carried a positive normal impulse.
    pub active_points: usize,
}

impl FootContact {
    /// No contact.
    pub fn none(point: Vector3<f64>) -> Self {
        FootContact {
            force: Vector3::zeros(),
            moment: Vector3::zeros(),
            point,
            normal_impulse: 0.0,
            normal_moment: Vector3::zeros(),
            active_points: 0,
        }
    }

    /// Whether the foot carried any normal impulse in the step.
    pub fn touching(&self) -> bool {
        self.normal_impulse > 0.0
    }

    /// Centre of pressure (world): the contact points weighted by their normal impulses.
    pub fn cop_point(&self) -> Option<Vector3<f64>> {
        self.touching()
            .then(|| self.normal_moment / self.normal_impulse)
    }
}

/// Reads the wrench the ground exerted on `foot` during the last step, reduced at `point`.
pub fn foot_contact(
    narrow_phase: &NarrowPhase,
    bodies: &RigidBodySet,
    ground: ColliderHandle,
    foot: ColliderHandle,
    point: Vector3<f64>,
    dt: f64,
) -> FootContact {
    let mut out = FootContact::none(point);
    let Some(pair) = narrow_phase.contact_pair(ground, foot) else {
        return out;
    };
    let foot_is_1 = pair.collider1 == foot;
    let r = to_vec(&point);
    let mut f = rapier3d_f64::math::Vector::ZERO;
    let mut m = rapier3d_f64::math::Vector::ZERO;
    for manifold in pair.solver_manifolds() {
        let fd1 = -manifold.data.normal;
        let t1 = fd1.orthonormal_vector();
        let t2 = fd1.cross(t1);
        for sc in &manifold.data.solver_contacts {
            let Some(p) = manifold.points.get(sc.contact_indices()[0] as usize) else {
                continue;
            };
            let d = &p.data;
            let j1 = fd1 * d.impulse + t1 * d.tangent_impulse.x + t2 * d.tangent_impulse.y;
            let j = if foot_is_1 { j1 } else { -j1 };
            let (p1, p2) = manifold.data.solver_contact_world_points(sc, bodies);
            let at = if foot_is_1 { p1 } else { p2 };
            f += j;
            m += (at - r).cross(j);
            out.normal_impulse += d.impulse;
            out.normal_moment += from_vec(at) * d.impulse;
            if d.impulse > 0.0 {
                out.active_points += 1;
            }
        }
    }
    out.force = from_vec(f) / dt;
    out.moment = from_vec(m) / dt;
    out
}
