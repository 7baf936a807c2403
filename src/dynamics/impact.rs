//! The impact map, eq. (11)–(13): instantaneous, inelastic, flat-foot impact of the swing foot.
//!
//! With V⁻ = [0, 0, q̇⁻] (eq. 13) the system D ΔV = −D_f I_Rf (eq. 11), D_fᵀ V⁺ = 0 (eq. 12) is
//! solved through the Schur complement: D is Cholesky-factored once, then
//! (D_fᵀ D⁻¹ D_f) I_Rf = D_fᵀ V⁻ gives the impulse and ΔV = −D⁻¹ D_f I_Rf the velocity jump.

use super::crba::crba_full;
use super::lagrange::contact_matrix_jacobian;
use super::newton_euler::Wrench;
use super::NV;
use crate::kinematics::forward_kinematics;
use crate::model::{Robot, NJ};
use crate::scalar::Real;
use nalgebra::{SVector, Vector3};

/// Result of the impact map.
#[derive(Debug, Clone, Copy)]
pub struct Impact<T: Real> {
    /// Joint velocities just after the impact, before any relabelling.
    pub dq_plus: [T; NJ],
    /// Twist of the former stance foot after impact: ⁰V₀⁺ (velocity of R0's origin), ⁰ω₀⁺.
    pub v0: Vector3<T>,
    pub w0: Vector3<T>,
    /// Impulse exerted by the ground on the landing foot (N·s): R0 axes, moment about O₁₃.
    pub impulse: Wrench<T>,
    /// The paper's I_Rf: impulse exerted by the foot on the ground, R12 axes, moment about O₁₂.
    pub impulse_r12: [T; 6],
    /// Kinetic energy before and after (J).
    pub energy_before: T,
    pub energy_after: T,
}

impl<T: Real> Impact<T> {
    /// Kinetic energy lost in the impact (J), ≥ 0 for a physical impact.
    pub fn energy_lost(&self) -> T {
        self.energy_before - self.energy_after
    }
}

/// Errors of the impact map.
#[derive(Debug, Clone, thiserror::Error)]
pub enum ImpactError {
    #[error("the inertia matrix D is not positive definite at this configuration")]
    SingularInertia,
    #[error("the contact matrix D_fᵀ D⁻¹ D_f is singular (the swing foot's six coordinates are not independent here)")]
    SingularContact,
}

/// Impact map, eq. (11)–(13), at touchdown configuration `q` with pre-impact joint rates `dq`
/// (stance foot at rest).
pub fn impact_map<T: Real>(
    robot: &Robot,
    q: &[T; NJ],
    dq: &[T; NJ],
) -> Result<Impact<T>, ImpactError> {
    let z = Vector3::zeros();
    impact_map_moving(robot, q, &z, &z, dq)
}

/// The impact map, eq. (11)–(12), with a moving base before the impact: V⁻ = [⁰V₀⁻, ⁰ω₀⁻, q̇⁻]
/// (the velocity of R0's origin and the angular velocity of link 0, R0 axes) instead of
/// eq. (13)'s foot at rest — a robot landing on its swing foot from any motion.
pub fn impact_map_moving<T: Real>(
    robot: &Robot,
    q: &[T; NJ],
    v0: &Vector3<T>,
    w0: &Vector3<T>,
    dq: &[T; NJ],
) -> Result<Impact<T>, ImpactError> {
    let d = crba_full(robot, q);
    let df = contact_matrix_jacobian(robot, q);
    let mut vm = SVector::<T, NV>::zeros();
    for i in 0..3 {
        vm[i] = v0[i];
        vm[3 + i] = w0[i];
    }
    for i in 0..NJ {
        vm[6 + i] = dq[i];
    }
    let chol = d.cholesky().ok_or(ImpactError::SingularInertia)?;
    let dinv_df = chol.solve(&df);
    let schur = df.transpose() * dinv_df;
    let rhs = df.transpose() * vm;
    let ir = schur
        .cholesky()
        .ok_or(ImpactError::SingularContact)?
        .solve(&rhs);
    let vp = vm - dinv_df * ir;
    let half = T::c(0.5);
    let energy_before = (vm.transpose() * d * vm)[0] * half;
    let energy_after = (vp.transpose() * d * vp)[0] * half;

    // Ground-on-foot impulse in R0 axes about O13.
    let f = forward_kinematics(robot, q);
    let (r12, o12, o13) = (f[NJ].rot, f[NJ].pos, f[NJ + 1].pos);
    let force = -(r12 * Vector3::new(ir[0], ir[1], ir[2]));
    let m12 = -(r12 * Vector3::new(ir[3], ir[4], ir[5]));
    let impulse = Wrench {
        force,
        moment: m12 + (o12 - o13).cross(&force),
    };
    Ok(Impact {
        dq_plus: std::array::from_fn(|i| vp[6 + i]),
        v0: Vector3::new(vp[0], vp[1], vp[2]),
        w0: Vector3::new(vp[3], vp[4], vp[5]),
        impulse,
        impulse_r12: std::array::from_fn(|i| ir[i]),
        energy_before,
        energy_after,
    })
}
