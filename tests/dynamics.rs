//! Physics invariants of the dynamics core (design.md, "How to know it is right"). None of these
//! compares the code with its own earlier output: each checks an identity that holds for any
//! correct rigid-body model, on random states. The largest residual of each test is printed
//! (`cargo test --release --test dynamics -- --nocapture`).

use gaitlab::dynamics::lagrange::{
    bias_newton_euler, contact_matrix_jacobian, contact_matrix_newton_euler,
    full_mass_matrix_newton_euler, mass_matrix_newton_euler,
};
use gaitlab::dynamics::{
    crba, crba_full, impact_map, inverse_dynamics, newton_euler, BaseMotion, Wrench,
};
use gaitlab::kinematics::{
    center_of_mass, forward_kinematics, jacobian_12_r0, jacobian_12_r12, link_coms,
};
use gaitlab::model::{exchange, exchange_matrix, Robot, NJ, NL};
use nalgebra::{SVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rng() -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(20261213)
}

fn random_vec(r: &mut ChaCha8Rng, scale: f64) -> [f64; NJ] {
    std::array::from_fn(|_| r.random_range(-scale..scale))
}

fn rel(a: f64, scale: f64) -> f64 {
    a.abs() / scale.max(1e-300)
}

#[test]
fn newton_euler_equals_lagrange_form_with_both_mass_matrices() {
    let robot = Robot::spejbl();
    let mut r = rng();
    let mut worst = 0.0f64;
    for _ in 0..200 {
        let q = random_vec(&mut r, 1.2);
        let dq = random_vec(&mut r, 4.0);
        let ddq = random_vec(&mut r, 30.0);
        let tau = inverse_dynamics(&robot, &q, &dq, &ddq).tau;
        let h = bias_newton_euler(&robot, &q, &dq);
        let ddq_v = SVector::<f64, NJ>::from_column_slice(&ddq);
        let h_v = SVector::<f64, NJ>::from_column_slice(&h);
        let tau_v = SVector::<f64, NJ>::from_column_slice(&tau);
        let scale = tau_v.amax().max(1e-3);
        for d in [mass_matrix_newton_euler(&robot, &q), crba(&robot, &q)] {
            let res = (d * ddq_v + h_v - tau_v).amax();
            worst = worst.max(rel(res, scale));
        }
    }
    println!("NE vs D_s q̈ + H_s: worst relative residual {worst:.2e}");
    assert!(worst < 1e-10, "{worst}");
}

#[test]
fn mass_matrices_agree_and_are_symmetric_positive_definite() {
    let robot = Robot::spejbl();
    let mut r = rng();
    let (mut worst_ds, mut worst_d, mut worst_sym) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..100 {
        let q = random_vec(&mut r, 1.5);
        let a = mass_matrix_newton_euler(&robot, &q);
        let b = crba(&robot, &q);
        worst_ds = worst_ds.max((a - b).amax() / b.amax());
        let da = full_mass_matrix_newton_euler(&robot, &q);
        let db = crba_full(&robot, &q);
        worst_d = worst_d.max((da - db).amax() / db.amax());
        worst_sym = worst_sym.max((da - da.transpose()).amax() / da.amax());
        // D_s is the joint block of D.
        assert!((db.fixed_view::<12, 12>(6, 6) - b).amax() < 1e-14);
        assert!(da.cholesky().is_some(), "D not positive definite");
        let ev = nalgebra::SymmetricEigen::new(db).eigenvalues;
        assert!(ev.min() > 0.0);
        // Top-left block is the total mass.
        assert!((db[(0, 0)] - robot.total_mass()).abs() < 1e-12);
    }
    println!("D_s NE vs CRBA {worst_ds:.2e}; D NE vs CRBA {worst_d:.2e}; asymmetry of NE D {worst_sym:.2e}");
    assert!(worst_ds < 1e-12 && worst_d < 1e-12 && worst_sym < 1e-12);
}

/// Link twists by finite differences of forward kinematics (independent of the dynamics code).
fn kinetic_energy_sum_over_links(robot: &Robot, q: &[f64; NJ], dq: &[f64; NJ]) -> f64 {
    let h = 1e-6;
    let qp: [f64; NJ] = std::array::from_fn(|i| q[i] + h * dq[i]);
    let qm: [f64; NJ] = std::array::from_fn(|i| q[i] - h * dq[i]);
    let (fp, fm, f0) = (
        forward_kinematics(robot, &qp),
        forward_kinematics(robot, &qm),
        forward_kinematics(robot, q),
    );
    let (cp, cm) = (link_coms(robot, &fp), link_coms(robot, &fm));
    let mut ke = 0.0;
    for k in 0..NL {
        let l = &robot.links[k];
        let v = (cp[k] - cm[k]) / (2.0 * h);
        // ω̂ = Ṙ Rᵀ
        let rdot = (fp[k].rot - fm[k].rot) / (2.0 * h);
        let w_hat = rdot * f0[k].rot.transpose();
        let w = Vector3::new(w_hat[(2, 1)], w_hat[(0, 2)], w_hat[(1, 0)]);
        let i_world = f0[k].rot * l.inertia * f0[k].rot.transpose();
        ke += 0.5 * l.mass * v.norm_squared() + 0.5 * w.dot(&(i_world * w));
    }
    ke
}

#[test]
fn kinetic_energy_two_ways() {
    let robot = Robot::spejbl();
    let mut r = rng();
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let q = random_vec(&mut r, 1.2);
        let dq = random_vec(&mut r, 3.0);
        let v = SVector::<f64, NJ>::from_column_slice(&dq);
        let ke_d = 0.5 * (v.transpose() * crba(&robot, &q) * v)[0];
        let ke_links = kinetic_energy_sum_over_links(&robot, &q, &dq);
        worst = worst.max(rel(ke_d - ke_links, ke_d));
    }
    println!("½q̇ᵀDq̇ vs Σ ½mv² + ½ωᵀIω: worst relative difference {worst:.2e} (central differences, h = 1e-6)");
    assert!(worst < 1e-8, "{worst}");
}

fn potential_energy(robot: &Robot, q: &[f64; NJ]) -> f64 {
    robot.total_mass() * robot.gravity * center_of_mass(robot, q).x
}

#[test]
fn power_balance_along_a_smooth_trajectory() {
    // q(t) = a sin(ω t) + b cos(2ω t): d/dt(K + P) must equal q̇ᵀΓ.
    let robot = Robot::spejbl();
    let mut r = rng();
    let a = random_vec(&mut r, 0.5);
    let b = random_vec(&mut r, 0.3);
    let w = 5.0;
    let state = |t: f64| {
        let q: [f64; NJ] =
            std::array::from_fn(|i| a[i] * (w * t).sin() + b[i] * (2.0 * w * t).cos());
        let dq: [f64; NJ] = std::array::from_fn(|i| {
            a[i] * w * (w * t).cos() - b[i] * 2.0 * w * (2.0 * w * t).sin()
        });
        let ddq: [f64; NJ] = std::array::from_fn(|i| {
            -a[i] * w * w * (w * t).sin() - b[i] * 4.0 * w * w * (2.0 * w * t).cos()
        });
        (q, dq, ddq)
    };
    let energy = |t: f64| {
        let (q, dq, _) = state(t);
        let v = SVector::<f64, NJ>::from_column_slice(&dq);
        0.5 * (v.transpose() * crba(&robot, &q) * v)[0] + potential_energy(&robot, &q)
    };
    let mut worst = 0.0f64;
    for k in 0..40 {
        let t = 0.03 * k as f64;
        let h = 1e-5;
        let de = (energy(t + h) - energy(t - h)) / (2.0 * h);
        let (q, dq, ddq) = state(t);
        let tau = inverse_dynamics(&robot, &q, &dq, &ddq).tau;
        let p: f64 = (0..NJ).map(|i| dq[i] * tau[i]).sum();
        let scale: f64 = (0..NJ).map(|i| (dq[i] * tau[i]).abs()).sum();
        worst = worst.max(rel(de - p, scale));
    }
    println!("power balance: worst |dE/dt − q̇ᵀΓ| / Σ|q̇ᵢΓᵢ| = {worst:.2e}");
    assert!(worst < 1e-7, "{worst}");
}

#[test]
fn standing_still_reaction_is_the_weight_and_cop_is_under_the_com() {
    let robot = Robot::spejbl();
    let mut r = rng();
    for _ in 0..20 {
        let q = random_vec(&mut r, 0.4);
        let zero = [0.0; NJ];
        let res = inverse_dynamics(&robot, &q, &zero, &zero);
        let w = robot.weight();
        assert!((res.reaction.force.x - w).abs() < 1e-12 * w);
        assert!(res.reaction.force.y.abs() < 1e-12 && res.reaction.force.z.abs() < 1e-12);
        let (y, z) = res.reaction.cop();
        let c = center_of_mass(&robot, &q);
        assert!(
            (y - c.y).abs() < 1e-12 && (z - c.z).abs() < 1e-12,
            "cop ({y},{z}) vs com {c:?}"
        );
        // No moment about the vertical through the CoP either.
        assert!(res.reaction.moment.x.abs() < 1e-12);
    }
}

#[test]
fn momentum_balance_of_the_reaction() {
    // F_R + m g = m c̈ for any motion: the centre-of-mass acceleration by finite differences.
    let robot = Robot::spejbl();
    let mut r = rng();
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let q = random_vec(&mut r, 0.8);
        let dq = random_vec(&mut r, 2.0);
        let ddq = random_vec(&mut r, 10.0);
        let h = 1e-4;
        let at = |s: f64| {
            let qs: [f64; NJ] = std::array::from_fn(|i| q[i] + s * dq[i] + 0.5 * s * s * ddq[i]);
            center_of_mass(&robot, &qs)
        };
        let acc = (at(h) - 2.0 * at(0.0) + at(-h)) / (h * h);
        let res = inverse_dynamics(&robot, &q, &dq, &ddq);
        let expect = acc * robot.total_mass() - robot.gravity_vector() * robot.total_mass();
        worst = worst.max((res.reaction.force - expect).amax() / robot.weight());
    }
    println!("reaction vs m(c̈ − g): worst {worst:.2e} of the weight");
    assert!(worst < 1e-5, "{worst}");
}

#[test]
fn jacobian_matches_finite_differences_of_forward_kinematics() {
    let robot = Robot::spejbl();
    let mut r = rng();
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let q = random_vec(&mut r, 1.2);
        let j0 = jacobian_12_r0(&robot, &q);
        let j12 = jacobian_12_r12(&robot, &q);
        let f = forward_kinematics(&robot, &q);
        for i in 0..NJ {
            let h = 1e-6;
            let mut qp = q;
            let mut qm = q;
            qp[i] += h;
            qm[i] -= h;
            let (fp, fm) = (
                forward_kinematics(&robot, &qp),
                forward_kinematics(&robot, &qm),
            );
            let v = (fp[NJ].pos - fm[NJ].pos) / (2.0 * h);
            let rdot = (fp[NJ].rot - fm[NJ].rot) / (2.0 * h);
            let wh = rdot * f[NJ].rot.transpose();
            let w = Vector3::new(wh[(2, 1)], wh[(0, 2)], wh[(1, 0)]);
            for k in 0..3 {
                worst = worst
                    .max((j0[(k, i)] - v[k]).abs())
                    .max((j0[(3 + k, i)] - w[k]).abs());
            }
            // ¹²J = blockdiag(¹²A₀) ⁰J
            let a = f[NJ].rot.transpose();
            let v12 = a * Vector3::new(j0[(0, i)], j0[(1, i)], j0[(2, i)]);
            let w12 = a * Vector3::new(j0[(3, i)], j0[(4, i)], j0[(5, i)]);
            for k in 0..3 {
                worst = worst
                    .max((j12[(k, i)] - v12[k]).abs())
                    .max((j12[(3 + k, i)] - w12[k]).abs());
            }
        }
    }
    println!("Jacobian vs central differences: worst {worst:.2e}");
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn contact_matrix_by_jacobian_and_by_unit_wrenches_agree() {
    let robot = Robot::spejbl();
    let mut r = rng();
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let q = random_vec(&mut r, 1.2);
        let a = contact_matrix_jacobian(&robot, &q);
        let b = contact_matrix_newton_euler(&robot, &q);
        worst = worst.max((a - b).amax() / a.amax());
    }
    println!("D_f Jacobian vs Newton–Euler unit wrenches: worst relative {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn external_swing_wrench_enters_as_minus_jacobian_transpose() {
    // Static robot, no gravity: Γ = −J₁₃ᵀ w for a ground wrench w on the swing sole.
    let robot = Robot::spejbl();
    let mut r = rng();
    let q = random_vec(&mut r, 1.0);
    let f = forward_kinematics(&robot, &q);
    let w = Wrench {
        force: Vector3::new(3.0, -1.0, 0.5),
        moment: Vector3::new(0.1, 0.2, -0.3),
    };
    let zero = [0.0; NJ];
    let res = newton_euler(
        &robot,
        &q,
        &zero,
        &zero,
        &BaseMotion::at_rest(),
        false,
        Some(&w),
    );
    let j = gaitlab::kinematics::jacobian_at(&f, NJ, &f[NL].pos);
    let wv = nalgebra::Vector6::from_column_slice(&w.to_array());
    let expect = -(j.transpose() * wv);
    for i in 0..NJ {
        assert!((res.tau[i] - expect[i]).abs() < 1e-12, "joint {i}");
    }
    // And the whole robot is in equilibrium: stance reaction balances the swing wrench.
    assert!((res.reaction.force + w.force).amax() < 1e-12);
    let m_about_o0 = w.moment + f[NL].pos.cross(&w.force);
    assert!((res.reaction.moment + m_about_o0).amax() < 1e-12);
}

#[test]
fn impact_map_invariants() {
    let robot = Robot::spejbl();
    let mut r = rng();
    let (mut worst_twist, mut worst_res) = (0.0f64, 0.0f64);
    for _ in 0..100 {
        let q = random_vec(&mut r, 1.0);
        let dq = random_vec(&mut r, 3.0);
        let imp = impact_map(&robot, &q, &dq).unwrap();
        // Landing foot twist after impact is zero (eq. 12).
        let mut vp = SVector::<f64, 18>::zeros();
        vp.fixed_rows_mut::<3>(0).copy_from(&imp.v0);
        vp.fixed_rows_mut::<3>(3).copy_from(&imp.w0);
        for i in 0..NJ {
            vp[6 + i] = imp.dq_plus[i];
        }
        let df = contact_matrix_jacobian(&robot, &q);
        let twist = df.transpose() * vp;
        let vscale = dq.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        worst_twist = worst_twist.max(twist.amax() / vscale);
        // Energy is not gained.
        assert!(
            imp.energy_lost() >= -1e-12 * imp.energy_before,
            "energy gained"
        );
        // Eq. (11) residual: D ΔV + D_f I = 0.
        let mut vm = SVector::<f64, 18>::zeros();
        for i in 0..NJ {
            vm[6 + i] = dq[i];
        }
        let d = crba_full(&robot, &q);
        let ir = nalgebra::Vector6::from_column_slice(&imp.impulse_r12);
        let res = d * (vp - vm) + df * ir;
        worst_res = worst_res.max(res.amax() / (d * vm).amax());
    }
    println!("impact: worst landing twist {worst_twist:.2e} (relative to |q̇⁻|), eq. (11) residual {worst_res:.2e}");
    assert!(worst_twist < 1e-12 && worst_res < 1e-12);
}

#[test]
fn impact_momentum_balance() {
    // The impulse changes the robot's linear momentum: m Δċ = ground impulse on the landing foot.
    let robot = Robot::spejbl();
    let mut r = rng();
    let q = random_vec(&mut r, 0.8);
    let dq = random_vec(&mut r, 2.0);
    let imp = impact_map(&robot, &q, &dq).unwrap();
    let d = crba_full(&robot, &q);
    let mut vm = SVector::<f64, 18>::zeros();
    let mut vp = SVector::<f64, 18>::zeros();
    for i in 0..NJ {
        vm[6 + i] = dq[i];
        vp[6 + i] = imp.dq_plus[i];
    }
    vp.fixed_rows_mut::<3>(0).copy_from(&imp.v0);
    vp.fixed_rows_mut::<3>(3).copy_from(&imp.w0);
    // Linear momentum is the first three rows of D V.
    let dp = (d * (vp - vm)).fixed_rows::<3>(0).into_owned();
    assert!((dp - imp.impulse.force).amax() < 1e-12 * imp.impulse.force.amax().max(1e-9));
}

#[test]
fn leg_exchange_is_an_involution_and_a_mirror() {
    let robot = Robot::spejbl();
    let e = exchange_matrix(&robot);
    assert!((e * e - nalgebra::SMatrix::<f64, 12, 12>::identity()).amax() == 0.0);
    // The signs derived from the geometry: + for roll and yaw joints, − for pitch joints.
    let expect = [
        1.0, -1.0, -1.0, -1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0, -1.0, 1.0,
    ];
    assert_eq!(*robot.exchange_signs(), expect);
    // The posture E·q seen from the stance foot mirrors the posture q seen from the swing foot.
    let mut r = rng();
    let q = random_vec(&mut r, 1.0);
    let qe = exchange(&robot, &q);
    let f = forward_kinematics(&robot, &q);
    let g = forward_kinematics(&robot, &qe);
    let flip = nalgebra::Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0));
    for j in 0..=NL {
        let seen = flip * f[NL].rot.transpose() * (f[j].pos - f[NL].pos);
        // Sagittal mirror: the new stance frame's y axis points to the other side.
        assert!((g[NL - j].pos - seen).norm() < 1e-12, "frame {j}");
    }
}
