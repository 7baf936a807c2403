//! The half-step model (issue: cyclic gait): inverse kinematics, periodicity, the momentum
//! balance of the stance reaction, constraint values against direct recomputation, the
//! criterion's quadrature error, exact derivatives against finite differences, and infeasible
//! parameters reported in the right family.

use gaitlab::dynamics::inverse_dynamics;
use gaitlab::gait::constraints::{Family, Instant};
use gaitlab::gait::criterion::{nodes, torque_integral};
use gaitlab::gait::evaluation::{evaluate, GaitModel};
use gaitlab::gait::initial::initial_guess;
use gaitlab::gait::params::{posture, POSTURE};
use gaitlab::gait::{GaitSettings, HalfStep, NP};
use gaitlab::kinematics::ik::{solve_posture, targets, IkError, Posture};
use gaitlab::kinematics::{center_of_mass, forward_kinematics, swing_sole_corners};
use gaitlab::model::{exchange, Robot, NJ, NL};
use nalgebra::Vector3;

fn setup() -> (Robot, GaitSettings, [f64; NP]) {
    let robot = Robot::spejbl();
    let settings = GaitSettings::default();
    let p = initial_guess(&robot, &settings).unwrap();
    (robot, settings, p)
}

#[test]
fn ik_reproduces_the_posture_with_both_feet_flat() {
    let robot = Robot::spejbl();
    let cases = [
        Posture {
            y_lf: -0.14,
            z_lf: -0.06,
            phi_lf: 0.0,
            x_h: 0.25,
            y_h: -0.035,
            z_h: -0.03,
            theta_h: 0.0,
        },
        Posture {
            y_lf: -0.16,
            z_lf: -0.15,
            phi_lf: 0.2,
            x_h: 0.23,
            y_h: -0.05,
            z_h: -0.08,
            theta_h: 0.15,
        },
        Posture {
            y_lf: -0.12,
            z_lf: -0.20,
            phi_lf: -0.15,
            x_h: 0.21,
            y_h: -0.02,
            z_h: -0.12,
            theta_h: -0.1,
        },
    ];
    for p in &cases {
        let q = solve_posture(&robot, p).unwrap();
        let f = forward_kinematics(&robot, &q);
        let (pelvis, sole) = targets(&robot, p);
        // Pelvis frame and left sole frame reached.
        assert!((f[6].pos - pelvis.pos).norm() < 1e-12 && (f[6].rot - pelvis.rot).amax() < 1e-12);
        assert!((f[NL].pos - sole.pos).norm() < 1e-12 && (f[NL].rot - sole.rot).amax() < 1e-12);
        // Middle of the hips where asked.
        let mid = (f[6].pos + f[7].pos) * 0.5;
        assert!((mid - nalgebra::Vector3::new(p.x_h, p.y_h, p.z_h)).norm() < 1e-12);
        // Both feet flat: the swing sole's corners are on the ground, its x axis points down.
        for c in swing_sole_corners(&robot, &f) {
            assert!(c.x.abs() < 1e-12);
        }
        assert!((f[NL].rot.column(0) + nalgebra::Vector3::x()).norm() < 1e-12);
    }
}

#[test]
fn unreachable_posture_reports_the_miss_distance() {
    let robot = Robot::spejbl();
    let p = Posture {
        y_lf: -0.14,
        z_lf: -0.06,
        phi_lf: 0.0,
        x_h: 0.40,
        y_h: -0.07,
        z_h: -0.03,
        theta_h: 0.0,
    };
    match solve_posture(&robot, &p) {
        Err(IkError::Unreachable { miss, .. }) => {
            // Right hip centre at (0.40, 0, −0.03), ankle at (0.042, 0, 0): 0.35925 m apart, for a
            // straight leg of d3 + d4 = 0.24 m.
            let expect = (0.358f64.powi(2) + 0.03f64.powi(2)).sqrt() - 0.24;
            assert!((miss - expect).abs() < 1e-9, "{miss} vs {expect}");
        }
        other => panic!("expected unreachable, got {other:?}"),
    }
}

#[test]
fn the_gait_is_periodic_after_impact_and_exchange() {
    let (robot, settings, p) = setup();
    let hs = HalfStep::build(&robot, &settings, &p).unwrap();
    // End of the half step: q(T) = q_f, q̇(T) = q̇⁻; impact; relabelling gives the start state.
    let end = hs.spline.eval(settings.ts);
    let imp = gaitlab::dynamics::impact_map(&robot, &end.q, &end.dq).unwrap();
    let q_next = exchange(&robot, &end.q);
    let dq_next = exchange(&robot, &imp.dq_plus);
    let start = hs.spline.eval(0.0);
    for j in 0..NJ {
        assert!((q_next[j] - start.q[j]).abs() < 1e-12, "q{j}");
        assert!((dq_next[j] - start.dq[j]).abs() < 1e-12, "dq{j}");
    }
    // And the landing foot was flat on the ground at touchdown.
    let f = forward_kinematics(&robot, &end.q);
    for c in swing_sole_corners(&robot, &f) {
        assert!(c.x.abs() < 1e-12);
    }
}

#[test]
fn mean_vertical_reaction_equals_weight_plus_momentum_change() {
    // ∫ (F_x − m g) dt = m (ċ_x(T) − ċ_x(0)), with ċ from forward kinematics (independent of NE).
    let (robot, settings, p) = setup();
    let hs = HalfStep::build(&robot, &settings, &p).unwrap();
    let m = robot.total_mass();
    let com_rate = |t: f64| {
        let s = hs.spline.eval(t);
        let h = 1e-6;
        let qp: [f64; NJ] = std::array::from_fn(|i| s.q[i] + h * s.dq[i]);
        let qm: [f64; NJ] = std::array::from_fn(|i| s.q[i] - h * s.dq[i]);
        (center_of_mass(&robot, &qp).x - center_of_mass(&robot, &qm).x) / (2.0 * h)
    };
    let nodes = nodes(&hs.spline.knots, 10);
    let integral: f64 = nodes
        .iter()
        .map(|&(t, w)| {
            let s = hs.spline.eval(t);
            w * (inverse_dynamics(&robot, &s.q, &s.dq, &s.ddq)
                .reaction
                .force
                .x
                - robot.weight())
        })
        .sum();
    let change = m * (com_rate(settings.ts) - com_rate(0.0));
    println!("∫(Fx − mg)dt = {integral:.9} N·s, m Δċx = {change:.9} N·s");
    assert!((integral - change).abs() < 1e-7, "{integral} vs {change}");
}

#[test]
fn constraint_values_match_a_direct_recomputation() {
    let (robot, settings, p) = setup();
    let model = GaitModel::new(robot.clone(), settings.clone());
    let ev = evaluate(&model, &p).unwrap();
    let hs = &ev.half_step;
    let mut checked = 0;
    for (row, g) in ev.layout.rows.iter().zip(&ev.g) {
        let Some(t) = row.time else { continue };
        if (t - 0.29).abs() > 0.02 && t != 0.0 {
            continue;
        }
        let s = hs.spline.eval(t);
        let res = inverse_dynamics(&robot, &s.q, &s.dq, &s.ddq);
        let j = row.index - 1;
        let expect = match row.family {
            Family::Torque => (res.tau[j] / robot.joints[j].limits.tau_max).powi(2) - 1.0,
            Family::JointVelocity => (s.dq[j] / robot.joints[j].limits.dq_max).powi(2) - 1.0,
            Family::JointPosition => {
                let l = &robot.joints[j].limits;
                ((s.q[j] - 0.5 * (l.q_min + l.q_max)) / (0.5 * (l.q_max - l.q_min))).powi(2) - 1.0
            }
            Family::StanceUnilateral => -res.reaction.force.x / robot.weight(),
            Family::CenterOfPressure => {
                // Inside ⟺ value ≤ 0; on the value's scale: ((cop − c)² − h²)·F²/(h W)².
                let (cy, cz) = res.reaction.cop();
                let fx = res.reaction.force.x;
                let (c, h, v) = if row.index == 1 {
                    (robot.foot.center[0], 0.5 * robot.foot.width, cy)
                } else {
                    (robot.foot.center[1], 0.5 * robot.foot.length, cz)
                };
                (((v - c) * fx).powi(2) - (h * fx).powi(2)) / (h * robot.weight()).powi(2)
            }
            Family::SwingClearance => {
                let f = forward_kinematics(&robot, &s.q);
                -swing_sole_corners(&robot, &f)[j].x / 0.01
            }
            _ => continue,
        };
        assert!(
            (g - expect).abs() < 1e-10 * (1.0 + expect.abs()),
            "{}: {g} vs {expect}",
            row.describe()
        );
        checked += 1;
    }
    assert!(checked > 70, "{checked}");
}

#[test]
fn criterion_quadrature_converges_fast() {
    let (robot, settings, p) = setup();
    let hs = HalfStep::build(&robot, &settings, &p).unwrap();
    let reference = torque_integral(&robot, &hs, &nodes(&hs.spline.knots, 12));
    // Fine reference: composite midpoint rule with 20 000 points (independent of Gauss–Legendre).
    let n = 20_000;
    let dt = settings.ts / n as f64;
    let midpoint: f64 = (0..n)
        .map(|k| {
            let s = hs.spline.eval((k as f64 + 0.5) * dt);
            inverse_dynamics(&robot, &s.q, &s.dq, &s.ddq)
                .tau
                .iter()
                .map(|t| t * t)
                .sum::<f64>()
                * dt
        })
        .sum();
    assert!(
        (reference - midpoint).abs() < 1e-7 * reference,
        "{reference} vs {midpoint}"
    );
    for q in [2, 3, 4, 5, 6] {
        let v = torque_integral(&robot, &hs, &nodes(&hs.spline.knots, q));
        println!(
            "Gauss–Legendre {q} points/piece: relative error {:.2e}",
            (v - reference).abs() / reference
        );
    }
    let default = torque_integral(&robot, &hs, &nodes(&hs.spline.knots, settings.quadrature));
    assert!((default - reference).abs() < 1e-4 * reference);
}

#[test]
fn constraints_converge_as_the_grid_grows() {
    let (robot, _, p) = setup();
    let worst = |grid: usize| {
        let settings = GaitSettings {
            grid,
            ..GaitSettings::default()
        };
        let model = GaitModel::new(robot.clone(), settings);
        let ev = evaluate(&model, &p).unwrap();
        ev.worst
            .iter()
            .find(|w| w.family == Family::JointVelocity)
            .unwrap()
            .value
    };
    // The worst joint velocity sits inside the half step, between grid points.
    let (a, b, c) = (worst(6), worst(24), worst(384));
    println!("worst joint-velocity row: grid 6 {a:.6}, 24 {b:.6}, 384 {c:.6}");
    assert!((c - b).abs() < (c - a).abs());
    assert!((c - b).abs() < 1e-2);
}

#[test]
fn exact_derivatives_match_central_differences() {
    let (robot, settings, p) = setup();
    let model = GaitModel::new(robot, settings);
    let m = model.rows();
    let (mut g, mut grad, mut jac) = (vec![0.0; m], vec![0.0; NP], vec![0.0; m * NP]);
    model
        .values_and_derivatives(&p, &mut g, &mut grad, &mut jac)
        .unwrap();
    let mut worst = 0.0f64;
    // Every one of the 43 columns (each costs two evaluations, ~40 µs each).
    for k in 0..NP {
        let h = 1e-6;
        let (mut pp, mut pm) = (p, p);
        pp[k] += h;
        pm[k] -= h;
        let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
        let (jp, _) = model.values(&pp, &mut gp).unwrap();
        let (jm, _) = model.values(&pm, &mut gm).unwrap();
        worst = worst.max(((jp - jm) / (2.0 * h) - grad[k]).abs() / (1.0 + grad[k].abs()));
        for i in 0..m {
            let fd = (gp[i] - gm[i]) / (2.0 * h);
            worst = worst.max((fd - jac[i * NP + k]).abs() / (1.0 + fd.abs()));
        }
    }
    println!("dual-number derivatives vs central differences: worst relative {worst:.2e}");
    assert!(worst < 1e-5, "{worst}");
}

#[test]
fn infeasible_parameters_are_reported_in_the_right_family() {
    let (robot, settings, mut p) = setup();
    let model = GaitModel::new(robot.clone(), settings.clone());
    // Left foot placed across the stance foot: lateral clearance (eq. 20) must be violated.
    let mut q = p;
    q[POSTURE] = -0.03;
    let ev = evaluate(&model, &q).unwrap();
    let lat = ev
        .worst
        .iter()
        .find(|w| w.family == Family::LateralClearance)
        .unwrap();
    assert!(lat.value > 0.0 && ev.max_violation > 0.0);
    // Absurd pre-impact rates: the joint velocity limit is exceeded.
    for k in 24..36 {
        p[k] *= 8.0;
    }
    let ev = evaluate(&model, &p).unwrap();
    let vel = ev
        .worst
        .iter()
        .find(|w| w.family == Family::JointVelocity)
        .unwrap();
    assert!(vel.value > 0.0, "{}", vel.value);
    // A posture out of reach is an error naming the leg, not a NaN.
    let mut r = p;
    r[POSTURE + 3] = 0.5;
    let err = evaluate(&model, &r).unwrap_err().to_string();
    assert!(err.contains("cannot reach"), "{err}");
    let _ = posture(&r);
    // NaN parameters are rejected with the parameter's name.
    let mut n = p;
    n[3] = f64::NAN;
    let err = evaluate(&model, &n).unwrap_err().to_string();
    assert!(err.contains("q_int1[4]"), "{err}");
}

/// Linear momentum P and angular momentum L about O₀ (R0 axes) of the whole robot at (q, q̇),
/// from forward kinematics alone: link velocities by central differences along q̇ (step 1e-6),
/// P = Σ m v_c, L = Σ (c × m v_c + R I Rᵀ ω) with [ω]× = Ṙ Rᵀ. Also the kinetic and potential
/// energy. Independent of Newton–Euler.
fn momentum(
    robot: &Robot,
    q: &[f64; NJ],
    dq: &[f64; NJ],
) -> (Vector3<f64>, Vector3<f64>, f64, f64) {
    let e = 1e-6;
    let qp: [f64; NJ] = std::array::from_fn(|i| q[i] + e * dq[i]);
    let qm: [f64; NJ] = std::array::from_fn(|i| q[i] - e * dq[i]);
    let (f0, fp, fm) = (
        forward_kinematics(robot, q),
        forward_kinematics(robot, &qp),
        forward_kinematics(robot, &qm),
    );
    let (mut p, mut l, mut kin, mut pot) = (Vector3::zeros(), Vector3::zeros(), 0.0, 0.0);
    for (k, link) in robot.links.iter().enumerate() {
        let c = |f: &gaitlab::kinematics::Frame<f64>| f.pos + f.rot * link.com;
        let v = (c(&fp[k]) - c(&fm[k])) / (2.0 * e);
        let w = (fp[k].rot - fm[k].rot) / (2.0 * e) * f0[k].rot.transpose();
        let omega = Vector3::new(
            w[(2, 1)] - w[(1, 2)],
            w[(0, 2)] - w[(2, 0)],
            w[(1, 0)] - w[(0, 1)],
        ) * 0.5;
        let iw = f0[k].rot * link.inertia * f0[k].rot.transpose();
        let c0 = c(&f0[k]);
        p += v * link.mass;
        l += c0.cross(&(v * link.mass)) + iw * omega;
        kin += 0.5 * (link.mass * v.norm_squared() + omega.dot(&(iw * omega)));
        pot += link.mass * robot.gravity * c0.x; // x0 is up
    }
    (p, l, kin, pot)
}

#[test]
fn instant_reaction_equals_newton_euler() {
    // The stance reaction of the half step's instants against the momentum balance, computed
    // from forward kinematics only: F = Ṗ − M g, M_O = L̇_O − M c × g (g = (−9.81, 0, 0) in R0,
    // O₀ fixed), Ṗ and L̇ by central differences in time (h = 1e-4 s) of the momenta along the
    // spline; and the torques against the power balance Γ·q̇ = d(T + V)/dt (the stance foot at
    // rest does no work). Times at the middle of each spline piece (the spline's jerk jumps at
    // the knots). Error budget: the inner difference (1e-6 along q̇) leaves ~1e-10 in P and L,
    // divided by 2h gives ~1e-6 N; the outer one's truncation h²/6 · P⁽³⁾ is ~1e-7 N for jerks of
    // order 10² — hence 1e-5 relative to the weight (and to the weight × 1 m for moments, to the
    // peak joint power for Γ·q̇).
    let (robot, settings, p) = setup();
    let hs = HalfStep::build(&robot, &settings, &p).unwrap();
    let g = Vector3::new(-robot.gravity, 0.0, 0.0);
    let mass = robot.total_mass();
    let h = 1e-4;
    let knots = hs.spline.knots;
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for w in knots.windows(2) {
        let t = 0.5 * (w[0] + w[1]);
        let ins = Instant::at(&robot, &hs, t);
        let (sp, sm) = (hs.spline.eval(t + h), hs.spline.eval(t - h));
        let (pp, lp, kp, vp) = momentum(&robot, &sp.q, &sp.dq);
        let (pm, lm, km, vm) = momentum(&robot, &sm.q, &sm.dq);
        let force = (pp - pm) / (2.0 * h) - g * mass;
        let c = center_of_mass(&robot, &ins.state.q);
        let moment = (lp - lm) / (2.0 * h) - (c * mass).cross(&g);
        let power: f64 = (0..NJ).map(|i| ins.dynamics.tau[i] * ins.state.dq[i]).sum();
        let energy_rate = (kp + vp - km - vm) / (2.0 * h);
        let scale_p: f64 = (0..NJ)
            .map(|i| (ins.dynamics.tau[i] * ins.state.dq[i]).abs())
            .sum();
        let r = &ins.dynamics.reaction;
        println!(
            "t = {t:.4} s: force {:?} vs {:?}, moment {:?} vs {:?}, power {power:.6} vs {energy_rate:.6} W",
            r.force.as_slice(),
            force.as_slice(),
            r.moment.as_slice(),
            moment.as_slice()
        );
        worst.0 = worst.0.max((r.force - force).norm() / robot.weight());
        worst.1 = worst.1.max((r.moment - moment).norm() / robot.weight());
        worst.2 = worst.2.max((power - energy_rate).abs() / scale_p.max(1e-3));
    }
    println!(
        "momentum balance: force {:.1e}, moment {:.1e} (of the weight), power {:.1e}",
        worst.0, worst.1, worst.2
    );
    assert!(
        worst.0 < 1e-5 && worst.1 < 1e-5 && worst.2 < 1e-5,
        "{worst:?}"
    );
}

#[test]
fn any_parameter_vector_gets_an_answer_or_a_reason() {
    // Wild parameter vectors around the initial guess: every evaluation either gives finite
    // values (criterion and rows, derivatives too) or a typed error — never a panic or a NaN.
    use rand::{Rng, SeedableRng};
    let (robot, settings, p0) = setup();
    let model = GaitModel::new(robot, settings);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let m = model.rows();
    let (mut g, mut grad, mut jac) = (vec![0.0; m], vec![0.0; NP], vec![0.0; m * NP]);
    let (mut ok, mut err) = (0, 0);
    for trial in 0..300 {
        let scale = [0.01, 0.1, 1.0, 5.0][trial % 4];
        let p: [f64; NP] = std::array::from_fn(|k| {
            let unit = if k >= POSTURE && k != POSTURE + 2 && k != POSTURE + 6 {
                0.1
            } else {
                1.0
            };
            p0[k] + scale * unit * rng.random_range(-1.0..1.0)
        });
        match model.values(&p, &mut g) {
            Ok((j, _)) => {
                assert!(
                    j.is_finite() && g.iter().all(|v| v.is_finite()),
                    "trial {trial}: NaN passed on"
                );
                if trial % 10 == 0 {
                    let jd = model
                        .values_and_derivatives(&p, &mut g, &mut grad, &mut jac)
                        .unwrap();
                    assert!(
                        jd.is_finite() && grad.iter().chain(&jac).all(|v| v.is_finite()),
                        "trial {trial}"
                    );
                }
                ok += 1;
            }
            Err(e) => {
                assert!(!e.to_string().is_empty());
                err += 1;
            }
        }
    }
    println!("{ok} evaluated, {err} refused with a reason");
    assert!(ok > 50 && err > 10, "{ok} / {err}");
}

#[test]
fn the_verdict_uses_the_stated_tolerance() {
    // The report states that values up to 1e-6 count as satisfied; its verdict must say so for
    // a worst row of 9.98e-10 (what the optimiser leaves on an active row) and must not for
    // 2e-6.
    use gaitlab::report::gait::constraint_report;
    let (robot, settings, p) = setup();
    let model = GaitModel::new(robot.clone(), settings);
    let mut ev = evaluate(&model, &p).unwrap();
    ev.max_violation = 9.983e-10;
    let text = constraint_report(&robot, &ev);
    let line = text
        .lines()
        .find(|l| l.starts_with("max violation"))
        .unwrap();
    assert!(line.ends_with(": feasible"), "{line}");
    ev.max_violation = 2e-6;
    let text = constraint_report(&robot, &ev);
    let line = text
        .lines()
        .find(|l| l.starts_with("max violation"))
        .unwrap();
    assert!(line.ends_with(": INFEASIBLE"), "{line}");
}

#[test]
fn gait_files_are_checked_whole_and_never_written_non_finite() {
    use gaitlab::gait::file::{parse_gait, write_gait_dir, GaitFile, GaitFileError};
    let robot = gaitlab::model::Robot::spejbl();
    let settings = gaitlab::gait::GaitSettings::default();
    let p = gaitlab::gait::initial::initial_guess(&robot, &settings).unwrap();
    let model = gaitlab::gait::evaluation::GaitModel::new(robot.clone(), settings.clone());
    let ev = gaitlab::gait::evaluation::evaluate(&model, &p).unwrap();
    let record = GaitFile::new(&robot, &settings, &ev, None);
    let text = serde_json::to_string(&record).unwrap();
    let (back, q) = parse_gait(&text, "g.json", &robot).unwrap();
    assert_eq!(q, p);
    assert_eq!(back.criterion, record.criterion);
    // The derived fields must agree with the half step the parameters define.
    let mut r = record.clone();
    r.speed *= 1.001;
    let err = parse_gait(&serde_json::to_string(&r).unwrap(), "g.json", &robot)
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("g.json: speed:"), "{err}");
    // A non-finite record is refused before anything is written.
    let mut r = record.clone();
    r.criterion = f64::NAN;
    let dir = std::env::temp_dir().join(format!("gaitlab-nan-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let err = write_gait_dir(&dir, &robot, &r, &ev).unwrap_err();
    assert!(matches!(err, GaitFileError::NotFinite { .. }), "{err}");
    assert!(err.to_string().contains("criterion"));
    assert!(!dir.exists());
}
