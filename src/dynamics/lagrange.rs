//! The Lagrange form of the model computed by Newton–Euler, as the paper does (Walker–Orin):
//! columns of D by unit accelerations (eq. 2–4) and D_f by unit wrenches (eq. 5, 10).

use super::newton_euler::{newton_euler, BaseMotion, Wrench};
use super::{ContactMatrix, FullMassMatrix, MassMatrix, NV};
use crate::kinematics::{forward_kinematics, jacobian_12_r12, transform_t};
use crate::model::{Robot, NJ};
use nalgebra::Vector3;

/// D_s(q) of eq. (2): column i is Γ for q̇ = 0, g = 0, q̈ = e_i, F_t = 0.
pub fn mass_matrix_newton_euler(robot: &Robot, q: &[f64; NJ]) -> MassMatrix {
    let mut d = MassMatrix::zeros();
    let zero = [0.0; NJ];
    for i in 0..NJ {
        let mut e = [0.0; NJ];
        e[i] = 1.0;
        let r = newton_euler(robot, q, &zero, &e, &BaseMotion::at_rest(), false, None);
        for (k, t) in r.tau.iter().enumerate() {
            d[(k, i)] = *t;
        }
    }
    d
}

/// H_s(q, q̇) = C_s + G_s of eq. (3): Γ for q̈ = 0.
pub fn bias_newton_euler(robot: &Robot, q: &[f64; NJ], dq: &[f64; NJ]) -> [f64; NJ] {
    newton_euler(robot, q, dq, &[0.0; NJ], &BaseMotion::at_rest(), true, None).tau
}

/// The 18×18 D of eq. (4) by Newton–Euler: column k is [R_FR; Γ] for V = 0, g = 0, V̇ = e_k,
/// with V̇ = [⁰V̇₀, ⁰ω̇₀, q̈].
pub fn full_mass_matrix_newton_euler(robot: &Robot, q: &[f64; NJ]) -> FullMassMatrix {
    let mut d = FullMassMatrix::zeros();
    let zero = [0.0; NJ];
    for k in 0..NV {
        let mut base = BaseMotion::at_rest();
        let mut ddq = [0.0; NJ];
        match k {
            0..=2 => base.dv[k] = 1.0,
            3..=5 => base.domega[k - 3] = 1.0,
            _ => ddq[k - 6] = 1.0,
        }
        let r = newton_euler(robot, q, &zero, &ddq, &base, false, None);
        let col = stack(&r.reaction, &r.tau);
        d.set_column(k, &nalgebra::SVector::<f64, NV>::from_column_slice(&col));
    }
    d
}

fn stack(w: &Wrench<f64>, tau: &[f64; NJ]) -> [f64; NV] {
    let mut c = [0.0; NV];
    c[..6].copy_from_slice(&w.to_array());
    c[6..].copy_from_slice(tau);
    c
}

/// D_f = [T | ¹²J₁₂]ᵀ of eq. (5)–(10) from the Jacobian and the transform T of eq. (9):
/// `[¹²V₁₂; ¹²ω₁₂] = D_fᵀ V`. Its columns map the wrench R_f exerted by the swing foot on the
/// ground (R12 axes, moment about O₁₂) to generalized forces.
pub fn contact_matrix_jacobian<T: crate::scalar::Real>(
    robot: &Robot,
    q: &[T; NJ],
) -> ContactMatrix<T> {
    let t = transform_t(robot, q);
    let j = jacobian_12_r12(robot, q);
    let mut df = ContactMatrix::<T>::zeros();
    df.fixed_view_mut::<6, 6>(0, 0).copy_from(&t.transpose());
    df.fixed_view_mut::<NJ, 6>(6, 0).copy_from(&j.transpose());
    df
}

/// D_f by Newton–Euler (end of §2.4): column i is [R_FR; Γ] for V = 0, V̇ = 0, g = 0 and
/// R_f = e_i.
pub fn contact_matrix_newton_euler(robot: &Robot, q: &[f64; NJ]) -> ContactMatrix {
    let f = forward_kinematics(robot, q);
    let (r12, o12, o13) = (f[NJ].rot, f[NJ].pos, f[NJ + 1].pos);
    let zero = [0.0; NJ];
    let mut df = ContactMatrix::zeros();
    for i in 0..6 {
        let mut e = [0.0; 6];
        e[i] = 1.0;
        // The ground's wrench on the foot is −R_f; express it in R0 axes about O₁₃.
        let force = -(r12 * Vector3::new(e[0], e[1], e[2]));
        let m12 = -(r12 * Vector3::new(e[3], e[4], e[5]));
        let ext = Wrench {
            force,
            moment: m12 + (o12 - o13).cross(&force),
        };
        let r = newton_euler(
            robot,
            q,
            &zero,
            &zero,
            &BaseMotion::at_rest(),
            false,
            Some(&ext),
        );
        let col = stack(&r.reaction, &r.tau);
        df.set_column(i, &nalgebra::SVector::<f64, NV>::from_column_slice(&col));
    }
    df
}
