//! Verdicts with power: on SPEJBL and on the humanoid, the shipped scenarios' verdicts catch
//! the errors a model under test could have. Each test puts one error in and fails when no
//! verdict of the named scenario catches it any more:
//!
//! * a 1 % torso-mass error in the analytic model (`[mismatch] side = "model"`);
//! * a 10 % torso-inertia error in the simulated robot (`side = "simulator"`);
//! * a 1.3× wrong impact map (velocity jump, base-twist jump and impulse all 1.3× the map's);
//! * an impact map whose Schur complement D_fᵀ D⁻¹ D_f is formed from the joint rows only (the
//!   six base rows of D_f and D⁻¹D_f left out);
//! * Newton–Euler without the gyroscopic moment ω×(Iω) of every link.
//!
//! The two code bugs are written here and reach the validation's model side through
//! [`ModelDynamics`], the seam `validate::replay_and_compare_with` and
//! `validate::drop::drop_test_with` take; the planner, the feed-forward and the simulator keep
//! the exact dynamics, so only the predictions the verdicts judge change. Every clean run must
//! pass first (the verdicts are not failing anyway).
//!
//! Scenarios: `sensitivity` and `impact_drop` (SPEJBL), `humanoid_sensitivity` and
//! `humanoid_drop` (the humanoid); their detection tables are left out here (the walk alone:
//! three half steps at dt 0.1 ms).

use gaitlab::dynamics::crba_full;
use gaitlab::dynamics::impact::ImpactError;
use gaitlab::dynamics::lagrange::contact_matrix_jacobian;
use gaitlab::dynamics::NV;
use gaitlab::dynamics::{
    impact_map_moving, newton_euler, BaseMotion, Impact, InverseDynamics, Wrench,
};
use gaitlab::kinematics::forward_kinematics;
use gaitlab::kinematics::size::Size;
use gaitlab::model::{Robot, NJ, NL};
use gaitlab::plan::reference::PlannedGait;
use gaitlab::validate::drop::drop_test_with;
use gaitlab::validate::experiment::{judge, metric_map, plan_friction_ratio};
use gaitlab::validate::model_dynamics::ModelDynamics;
use gaitlab::validate::replay_and_compare_with;
use gaitlab::validate::run::{run_scenario_with, PlanStore, RunOptions};
use gaitlab::validate::scenario::Scenario;
use nalgebra::{Matrix3, SVector, Vector3};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

fn file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

/// The scenario's text without its `[sensitivity]` table (the walk alone).
fn text_without_table(name: &str) -> String {
    let text = std::fs::read_to_string(file(name)).unwrap();
    let Some(a) = text.find("\n[sensitivity]\n") else {
        return text;
    };
    let rest = &text[a + 1..];
    match rest[1..].find("\n[") {
        Some(b) => format!("{}{}", &text[..a + 1], &rest[b + 2..]),
        None => text[..a + 1].to_string(),
    }
}

/// The verdicts judge with the scenarios' calibration files: the floor estimate's replays do
/// not change them and are left out.
const NO_FLOORS: RunOptions = RunOptions {
    studies: true,
    floors: false,
};

/// Plans shared by the tests of this file (each robot's gait is planned once).
fn plans() -> &'static Mutex<PlanStore> {
    static P: OnceLock<Mutex<PlanStore>> = OnceLock::new();
    P.get_or_init(|| Mutex::new(PlanStore::default()))
}

/// A scenario run with `extra` TOML appended: (passed, failing verdicts).
fn run_text(name: &str, extra: &str) -> (bool, Vec<String>) {
    let text = format!("{}\n{extra}", text_without_table(name));
    let scn = Scenario::parse(&text, &file(name)).unwrap();
    let plans = plans().lock().unwrap_or_else(|e| e.into_inner());
    let o = run_scenario_with(&scn, &plans, NO_FLOORS, &mut |_| {}).unwrap();
    let failing = o
        .verdicts
        .iter()
        .filter(|v| !v.pass)
        .map(|v| v.metric.clone())
        .collect();
    (o.passed, failing)
}

/// The clean scenario's gait (and that it passes).
fn clean_gait(name: &str) -> PlannedGait {
    let text = text_without_table(name);
    let scn = Scenario::parse(&text, &file(name)).unwrap();
    let plans = plans().lock().unwrap_or_else(|e| e.into_inner());
    let o = run_scenario_with(&scn, &plans, NO_FLOORS, &mut |_| {}).unwrap();
    assert!(o.passed, "{name} clean: {:?}", o.verdicts);
    o.planned.unwrap()
}

/// The scenario judged with the model side's dynamics `d`: the failing verdicts.
fn failing_with(name: &str, d: &ModelDynamics) -> Vec<String> {
    let text = text_without_table(name);
    let scn = Scenario::parse(&text, &file(name)).unwrap();
    let gait = clean_gait(name);
    let robot = gait.robot.clone();
    let settings = scn.sim_settings(plan_friction_ratio(&gait), &Size::of(&robot));
    let metrics = match &scn.spec.drop {
        Some(spec) => {
            let t = drop_test_with(d, &robot, &gait, spec, &settings, &mut |_, _| {}).unwrap();
            assert!(t.all_measured());
            t.metrics().pairs().into_iter().collect()
        }
        None => {
            let v = replay_and_compare_with(d, &robot, &robot, &gait, &settings, &mut |_, _| {})
                .unwrap();
            assert!(!v.replay.fell);
            metric_map(&v)
        }
    };
    let verdicts = judge(&scn.tolerances(), &metrics);
    let mut ratios: Vec<(f64, &str)> = verdicts
        .iter()
        .filter_map(|v| Some((v.value? / v.tolerance, v.metric.as_str())))
        .collect();
    ratios.sort_by(|a, b| b.0.total_cmp(&a.0));
    eprintln!(
        "{name}: value/tolerance, largest first: {:?}",
        &ratios[..ratios.len().min(4)]
    );
    verdicts
        .into_iter()
        .filter(|v| !v.pass)
        .map(|v| v.metric)
        .collect()
}

// ---- the buggy dynamics ----

type V3 = Vector3<f64>;

/// The impact map 1.3× wrong: every jump and the impulse scaled by 1.3.
fn map_1_3(
    robot: &Robot,
    q: &[f64; NJ],
    v0: &V3,
    w0: &V3,
    dq: &[f64; NJ],
) -> Result<Impact<f64>, ImpactError> {
    let mut i = impact_map_moving(robot, q, v0, w0, dq)?;
    let s = 1.3;
    i.dq_plus = std::array::from_fn(|j| dq[j] + s * (i.dq_plus[j] - dq[j]));
    i.v0 = v0 + (i.v0 - v0) * s;
    i.w0 = w0 + (i.w0 - w0) * s;
    i.impulse.force *= s;
    i.impulse.moment *= s;
    Ok(i)
}

/// `impact_map_moving` with one line wrong: the Schur complement from the joint rows only.
fn map_schur_joint_rows(
    robot: &Robot,
    q: &[f64; NJ],
    v0: &V3,
    w0: &V3,
    dq: &[f64; NJ],
) -> Result<Impact<f64>, ImpactError> {
    let d = crba_full(robot, q);
    let df = contact_matrix_jacobian(robot, q);
    let mut vm = SVector::<f64, NV>::zeros();
    for i in 0..3 {
        vm[i] = v0[i];
        vm[3 + i] = w0[i];
    }
    for i in 0..NJ {
        vm[6 + i] = dq[i];
    }
    let chol = d.cholesky().ok_or(ImpactError::SingularInertia)?;
    let dinv_df = chol.solve(&df);
    // The bug: rows 6.. only (the exact map uses all NV rows).
    let schur = df.rows(6, NJ).transpose() * dinv_df.rows(6, NJ);
    let rhs = df.transpose() * vm;
    let ir = schur
        .cholesky()
        .ok_or(ImpactError::SingularContact)?
        .solve(&rhs);
    let vp = vm - dinv_df * ir;
    let f = forward_kinematics(robot, q);
    let (r12, o12, o13) = (f[NJ].rot, f[NJ].pos, f[NJ + 1].pos);
    let force = -(r12 * Vector3::new(ir[0], ir[1], ir[2]));
    let m12 = -(r12 * Vector3::new(ir[3], ir[4], ir[5]));
    let e = |v: &SVector<f64, NV>| 0.5 * (v.transpose() * d * v)[0];
    Ok(Impact {
        dq_plus: std::array::from_fn(|i| vp[6 + i]),
        v0: Vector3::new(vp[0], vp[1], vp[2]),
        w0: Vector3::new(vp[3], vp[4], vp[5]),
        impulse: Wrench {
            force,
            moment: m12 + (o12 - o13).cross(&force),
        },
        impulse_r12: std::array::from_fn(|i| ir[i]),
        energy_before: e(&vm),
        energy_after: e(&vp),
    })
}

/// Newton–Euler without ω×(Iω): the exact result minus each link's gyroscopic moment
/// G_k = ω_k × (I_k ω_k) (R0 axes, ω_k = ω₀ + Σ_{i≤k} z_i q̇_i), a pure moment that reaches the
/// torque of every joint j ≤ k as z_j·G_k and the stance reaction's moment whole.
fn ne_without_gyroscopic(
    robot: &Robot,
    q: &[f64; NJ],
    dq: &[f64; NJ],
    ddq: &[f64; NJ],
    base: &BaseMotion<f64>,
    gravity: bool,
    swing: Option<&Wrench<f64>>,
) -> InverseDynamics<f64> {
    let mut id = newton_euler(robot, q, dq, ddq, base, gravity, swing);
    let f = forward_kinematics(robot, q);
    let mut w = base.omega;
    let mut g = [Vector3::zeros(); NL];
    for k in 0..NL {
        if k >= 1 {
            w += f[k].rot.column(2) * dq[k - 1];
        }
        let r: Matrix3<f64> = f[k].rot;
        let i0 = r * robot.links[k].inertia * r.transpose();
        g[k] = w.cross(&(i0 * w));
    }
    for j in 1..NL {
        let z = f[j].rot.column(2).into_owned();
        let sum: V3 = g[j..].iter().sum();
        id.tau[j - 1] -= z.dot(&sum);
    }
    id.reaction.moment -= g.iter().sum::<V3>();
    id
}

fn assert_caught(what: &str, scenario: &str, failing: &[String]) {
    eprintln!("{what} on {scenario}: failing {failing:?}");
    assert!(
        !failing.is_empty(),
        "{what}: no verdict of {scenario} catches it any more"
    );
}

fn caught_by_dynamics(what: &str, scenario: &str, d: ModelDynamics) {
    assert_caught(what, scenario, &failing_with(scenario, &d));
}

fn caught_by_mismatch(what: &str, scenario: &str, mismatch: &str) {
    let (passed, failing) = run_text(scenario, mismatch);
    assert!(!passed || !failing.is_empty());
    assert_caught(what, scenario, &failing);
}

const TORSO_MASS_1PCT: &str = "[mismatch]\nside = \"model\"\nlink = 6\nmass = 1.01\n";
const SIM_TORSO_INERTIA_10PCT: &str = "[mismatch]\nside = \"simulator\"\nlink = 6\ninertia = 1.1\n";
const WRONG_MAP: ModelDynamics = ModelDynamics {
    impact_map: map_1_3,
    ..ModelDynamics::EXACT
};
const SCHUR: ModelDynamics = ModelDynamics {
    impact_map: map_schur_joint_rows,
    ..ModelDynamics::EXACT
};
const NO_GYRO: ModelDynamics = ModelDynamics {
    newton_euler: ne_without_gyroscopic,
    ..ModelDynamics::EXACT
};

#[test]
fn the_gyroscopic_variant_differs_from_the_exact_newton_euler_only_by_omega_cross_i_omega() {
    // At rest (q̇ = 0, base at rest) ω×(Iω) is zero: the variant is the exact dynamics; with
    // rates it differs. (Checks the variant itself, so the tests below test what they say.)
    let robot = Robot::spejbl();
    let q = [
        0.1, -0.2, 0.3, 0.2, -0.1, 0.05, 0.1, -0.2, 0.3, 0.2, -0.1, 0.05,
    ];
    let ddq = [0.5; NJ];
    let rest = BaseMotion::at_rest();
    let a = newton_euler(&robot, &q, &[0.0; NJ], &ddq, &rest, true, None);
    let b = ne_without_gyroscopic(&robot, &q, &[0.0; NJ], &ddq, &rest, true, None);
    assert!((0..NJ).all(|j| (a.tau[j] - b.tau[j]).abs() < 1e-12));
    // With joint 6 turning, the links beyond it spin and their ω×(Iω) is removed; the
    // reaction force (no moment term in it) is untouched.
    let mut dq = [0.0; NJ];
    dq[5] = 3.0;
    let a = newton_euler(&robot, &q, &dq, &ddq, &rest, true, None);
    let b = ne_without_gyroscopic(&robot, &q, &dq, &ddq, &rest, true, None);
    let diff: f64 = (0..NJ).map(|j| (a.tau[j] - b.tau[j]).abs()).sum();
    assert!(diff > 1e-6, "the variant removes nothing: {diff}");
    assert!((a.reaction.force - b.reaction.force).norm() < 1e-12);
}

#[test]
fn the_schur_variant_differs_from_the_exact_map() {
    let robot = Robot::spejbl();
    let q = [
        0.1, -0.2, 0.3, 0.2, -0.1, 0.05, 0.1, -0.2, 0.3, 0.2, -0.1, 0.05,
    ];
    let dq = [0.4; NJ];
    let z = Vector3::zeros();
    let a = impact_map_moving(&robot, &q, &z, &z, &dq).unwrap();
    let b = map_schur_joint_rows(&robot, &q, &z, &z, &dq).unwrap();
    assert!((a.impulse.force - b.impulse.force).norm() > 0.01 * a.impulse.force.norm());
}

// ---- SPEJBL ----

#[test]
fn spejbl_torso_mass_1pct_in_the_model() {
    caught_by_mismatch(
        "torso mass +1 % (model)",
        "sensitivity.toml",
        TORSO_MASS_1PCT,
    );
}

#[test]
fn spejbl_torso_inertia_10pct_in_the_simulator() {
    caught_by_mismatch(
        "torso inertia +10 % (simulator)",
        "sensitivity.toml",
        SIM_TORSO_INERTIA_10PCT,
    );
}

#[test]
fn spejbl_impact_map_1_3x_wrong() {
    caught_by_dynamics("impact map 1.3x", "sensitivity.toml", WRONG_MAP);
    caught_by_dynamics("impact map 1.3x", "impact_drop.toml", WRONG_MAP);
}

/// SPEJBL's light base gives the base rows a small share of the Schur complement, so the bug is
/// small: the drop test's worst joint-jump error goes from 0.65 % to 1.25 % at its dt of
/// 0.025 ms. At 0.1 ms rapier's own error there (1.37 %) hid it (1.75 %, inside the calibrated
/// 2.07 %); the scenario's step was refined for this.
#[test]
fn spejbl_schur_complement_from_the_joint_rows() {
    caught_by_dynamics("Schur from joint rows", "impact_drop.toml", SCHUR);
}

#[test]
fn spejbl_newton_euler_without_omega_cross_i_omega() {
    caught_by_dynamics("no w x (I w)", "sensitivity.toml", NO_GYRO);
}

// ---- the humanoid ----

#[test]
fn humanoid_torso_mass_1pct_in_the_model() {
    caught_by_mismatch(
        "torso mass +1 % (model)",
        "humanoid_sensitivity.toml",
        TORSO_MASS_1PCT,
    );
}

#[test]
fn humanoid_torso_inertia_10pct_in_the_simulator() {
    caught_by_mismatch(
        "torso inertia +10 % (simulator)",
        "humanoid_sensitivity.toml",
        SIM_TORSO_INERTIA_10PCT,
    );
}

#[test]
fn humanoid_impact_map_1_3x_wrong() {
    caught_by_dynamics("impact map 1.3x", "humanoid_sensitivity.toml", WRONG_MAP);
    caught_by_dynamics("impact map 1.3x", "humanoid_drop.toml", WRONG_MAP);
}

#[test]
fn humanoid_schur_complement_from_the_joint_rows() {
    caught_by_dynamics("Schur from joint rows", "humanoid_drop.toml", SCHUR);
}

#[test]
fn humanoid_newton_euler_without_omega_cross_i_omega() {
    caught_by_dynamics("no w x (I w)", "humanoid_sensitivity.toml", NO_GYRO);
}

#[test]
fn expect_fail_names_metrics_with_tolerances() {
    let path = file("weak_pd_gains.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = text.replace(
        "expect_fail = [\"tracking_rms_rad\"]",
        "expect_fail = [\"tracking_rms_rad\", \"tracking_rms\"]",
    );
    let e = Scenario::parse(&bad, &path).unwrap_err().to_string();
    assert!(
        e.contains("weak_pd_gains.toml")
            && e.contains("expect_fail[1]")
            && e.contains("not a metric"),
        "{e}"
    );
    let untolerated = text.replace(
        "expect_fail = [\"tracking_rms_rad\"]",
        "expect_fail = [\"pd_torque_share\"]",
    );
    let e = Scenario::parse(&untolerated, &path)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("expect_fail[0]") && e.contains("no tolerance"),
        "{e}"
    );
    let pass = text.replace("expect = \"fail\"", "expect = \"pass\"");
    let e = Scenario::parse(&pass, &path).unwrap_err().to_string();
    assert!(e.contains("expect_fail"), "{e}");
    // The expectation: every listed verdict among the failed ones.
    let scn = Scenario::parse(&text, &path).unwrap();
    assert!(scn
        .spec
        .as_expected(false, &["tracking_rms_rad", "cop_rms_mm"]));
    assert!(!scn.spec.as_expected(false, &["cop_rms_mm"]));
    assert!(!scn.spec.as_expected(true, &[]));
}

/// Each known-bad scenario fails on the verdicts its file names (a comparison that stops
/// seeing one of these errors turns it into an unexpected pass).
#[test]
fn each_known_bad_scenario_fails_on_its_named_verdicts() {
    for name in [
        "landing_thigh_inertia_plus_50pct.toml",
        "landing_foot_mass_plus_20pct.toml",
        "landing_foot_com_x1_5.toml",
        "stance_foot_mass_plus_20pct.toml",
        "swing_shin_mass_plus_10pct.toml",
        "weak_pd_gains.toml",
        "humanoid_landing_shin_mass_plus_20pct.toml",
        "humanoid_stance_foot_mass_plus_20pct.toml",
        "humanoid_swing_shin_mass_plus_10pct.toml",
        "humanoid_weak_pd_gains.toml",
        "humanoid_low_friction.toml",
        "humanoid_swing_thigh_inertia_plus_150pct.toml",
        "humanoid_landing_thigh_inertia_plus_50pct.toml",
        "humanoid_simulated_pelvis_com_x1_2.toml",
        "humanoid_landing_foot_com_x1_5.toml",
    ] {
        let scn = Scenario::load(&file(name)).unwrap();
        assert!(!scn.spec.expect_fail.is_empty(), "{name}");
        let plans = plans().lock().unwrap_or_else(|e| e.into_inner());
        let o = run_scenario_with(&scn, &plans, NO_FLOORS, &mut |_| {}).unwrap();
        assert!(o.as_expected && !o.passed, "{name}: {:?}", o.verdicts);
        for m in &scn.spec.expect_fail {
            assert!(
                o.verdicts.iter().any(|v| &v.metric == m && !v.pass),
                "{name}: {m}"
            );
        }
    }
}
