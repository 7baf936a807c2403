//! The shipped scenario suite gives the verdicts it promises (issue: validation harness part 2):
//! nominal passes, the torso mass mismatch is caught (and the smallest caught error is small),
//! low friction fails on slip, the push recovers (and a harder one fails), the second robot passes, and the
//! model-on-simulated-motion error shrinks with the time step. Also: the same run twice gives
//! the same report, and malformed scenarios are rejected with the file, key and reason.

use gaitlab::report::scenario::summary_markdown;
use gaitlab::validate::run::{
    run_scenario, run_scenario_with, PlanStore, RunOptions, ScenarioOutcome,
};
use gaitlab::validate::scenario::{Expect, Scenario};
use std::path::Path;
use std::sync::{Mutex, OnceLock};

fn cache() -> &'static Mutex<PlanStore> {
    static C: OnceLock<Mutex<PlanStore>> = OnceLock::new();
    C.get_or_init(|| Mutex::new(PlanStore::default()))
}

/// A shipped scenario's verdicts, without the floor estimate's extra replays: the verdicts
/// judge with the scenario's calibration file, which the floors do not change (the floors are
/// tested in `tests/calibrate.rs`, and in `same_scenario_twice_gives_the_same_report`).
fn run(name: &str) -> ScenarioOutcome {
    run_with(
        name,
        RunOptions {
            floors: false,
            ..RunOptions::default()
        },
    )
}

fn run_with(name: &str, options: RunOptions) -> ScenarioOutcome {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(format!("{name}.toml"));
    let scn = Scenario::load(&path).unwrap();
    let plans = cache().lock().unwrap_or_else(|e| e.into_inner());
    run_scenario_with(&scn, &plans, options, &mut |_| {}).unwrap()
}

#[test]
fn nominal_passes() {
    let o = run("nominal");
    assert!(o.passed && o.as_expected, "{:?}", o.verdicts);
    assert_eq!(o.half_steps_completed, 10);
    assert!(!o.verdicts.is_empty());
}

#[test]
fn the_paper_set_optimum_passes_when_dense_feasible() {
    // The shipped scenario's verdict is a measurement (see its file): the paper-set optimum,
    // planned feasible between the grid points, replays within the nominal tolerances.
    let o = run("paper_constraints");
    assert_eq!(o.expect, Expect::Pass);
    assert!(o.passed && o.as_expected, "{:?}", o.verdicts);
    assert!(o.gait.contains("constraint set paper"), "{}", o.gait);
    assert_eq!(o.half_steps_completed, 10);
}

#[test]
fn torso_mass_error_is_detected() {
    let o = run("torso_mass_plus_10pct");
    assert_eq!(o.expect, Expect::Fail);
    assert!(
        !o.passed && o.as_expected,
        "a 10 % torso mass error went unnoticed: {:?}",
        o.verdicts
    );
    let failing: Vec<&str> = o
        .verdicts
        .iter()
        .filter(|v| !v.pass)
        .map(|v| v.metric.as_str())
        .collect();
    assert!(
        failing.iter().any(|m| m.contains("normal_force")),
        "{failing:?}"
    );
    let d = o.detection.as_ref().unwrap();
    let smallest = d.smallest_detected.expect("some factor is detected");
    // 1 % of the torso (0.397 of SPEJBL's 2.14 kg) moves the force the simulated momentum
    // needs by 1.9e-3 of the weight, twice the nominal tolerance (8.6e-4): caught at 1 % or less
    // (measured 0.3 %).
    assert!(
        smallest <= 0.01,
        "smallest detected torso mass error {smallest}"
    );
    // Detection is monotone: every factor beyond the smallest detected one is detected too.
    for r in &d.rows {
        if (r.factor - 1.0).abs() >= smallest {
            assert!(
                r.detected,
                "×{} not detected though ×{} is",
                r.factor,
                1.0 + smallest
            );
        }
    }
}

#[test]
fn low_friction_fails_with_a_slip_verdict() {
    let o = run("low_friction");
    assert!(!o.passed && o.as_expected);
    assert!((o.friction - 0.5 * o.plan_friction_ratio.unwrap()).abs() < 1e-12);
    let slip = o
        .verdicts
        .iter()
        .find(|v| v.metric == "stance_slip_max_mm")
        .unwrap();
    assert!(
        !slip.pass,
        "stance slip {:?} within tolerance at μ = {}",
        slip.value, o.friction
    );
}

#[test]
fn push_recovers_and_a_harder_push_fails() {
    let o = run("push");
    assert_eq!(o.expect, Expect::Pass);
    assert!(o.passed && o.as_expected, "{:?}", o.verdicts);
    let r = o.recovery.as_ref().unwrap();
    assert!(r.tracking_rms_per_half_step.len() >= 2);
    // The push raises the first half step's tracking error above the nominal run's.
    let nominal = run("nominal");
    let nominal_first = {
        let rec = &nominal.replay.as_ref().unwrap().replay.records;
        let first: Vec<_> = rec
            .iter()
            .filter(|x| x.half_step == 0 && !x.holding)
            .collect();
        (first
            .iter()
            .map(|x| (0..12).map(|j| (x.q[j] - x.q_ref[j]).powi(2)).sum::<f64>())
            .sum::<f64>()
            / (12 * first.len()) as f64)
            .sqrt()
    };
    assert!(
        r.tracking_rms_per_half_step[0] > nominal_first,
        "{} vs {nominal_first}",
        r.tracking_rms_per_half_step[0]
    );
    // The same scenario with a push sixteen times harder: the robot falls, and the verdict
    // must say so.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/push.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("0.5, 0.5, 0.0, 0.0, 0.5", "8.0, 8.0, 0.0, 0.0, 8.0");
    let scn = Scenario::parse(&text, &path).unwrap();
    let plans = cache().lock().unwrap_or_else(|e| e.into_inner());
    let hard = run_scenario(&scn, &plans, &mut |_| {}).unwrap();
    assert!(hard.fell, "an 8 rad/s push did not topple the robot");
    assert!(!hard.passed && !hard.as_expected);
}

#[test]
fn second_robot_passes() {
    let o = run("longleg");
    assert_eq!(o.robot, "LONGLEG");
    assert!(o.passed && o.as_expected, "{:?}", o.verdicts);
}

#[test]
fn model_error_shrinks_with_the_time_step() {
    let o = run("timestep_convergence");
    let c = o.convergence.as_ref().unwrap();
    assert_eq!(c.rows.len(), 6);
    assert!(c.impacts_converge, "{}", c.impact_note);
    assert!(
        c.monotone,
        "{:?}",
        c.rows
            .iter()
            .map(|r| r.metrics.get(gaitlab::validate::run::CENTRAL_METRIC))
            .collect::<Vec<_>>()
    );
    assert!(c.observed_order.unwrap() > 0.0);
    assert!(o.passed && o.as_expected);
}

#[test]
fn same_scenario_twice_gives_the_same_report() {
    let a = run_with("nominal", RunOptions::default());
    let b = run_with("nominal", RunOptions::default());
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert_eq!(summary_markdown(&a, &[]), summary_markdown(&b, &[]));
    assert_eq!(
        a.replay.unwrap().timeseries_csv(),
        b.replay.unwrap().timeseries_csv()
    );
}

#[test]
fn malformed_scenarios_are_rejected_with_file_key_and_reason() {
    let path = Path::new("bad.toml");
    let base = "name = \"x\"\nexpect = \"pass\"\n[gait]\nts = 0.58\n";
    let cases = [
        (format!("{base}bogus = 1\n"), "bogus"),
        (format!("{base}[sim]\ndt = -0.001\n"), "sim.dt"),
        (format!("{base}[sim]\nfriction = nan\n"), "sim.friction"),
        (format!("{base}[sim]\nfrction = 0.5\n"), "frction"),
        (
            format!("{base}[tolerances]\ncop_rms_mm = -1.0\n"),
            "tolerances.cop_rms_mm",
        ),
        (
            "name = \"x\"\nexpect = \"pass\"\n[gait]\n".to_string(),
            "gait",
        ),
        (
            format!("{base}[perturbation]\njoint_velocity = [1.0, 2.0]\n"),
            "perturbation.joint_velocity",
        ),
        (
            format!("{base}[mismatch]\nside = \"model\"\nlink = \"torso\"\nmass = 0.0\n"),
            "mismatch.mass",
        ),
        (
            "name = \"x\"\nexpect = \"maybe\"\n[gait]\nts = 0.58\n".to_string(),
            "maybe",
        ),
    ];
    for (text, key) in cases {
        let err = Scenario::parse(&text, path).unwrap_err().to_string();
        assert!(
            err.contains("bad.toml") && err.contains(key),
            "{key}: {err}"
        );
    }
    // An unknown mismatch link is named with the available ones.
    let text = format!("{base}[mismatch]\nside = \"model\"\nlink = \"tail\"\n");
    let scn = Scenario::parse(&text, path).unwrap();
    let err = scn
        .mismatch_link(&gaitlab::model::Robot::spejbl())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("mismatch.link") && err.contains("tail") && err.contains("torso"),
        "{err}"
    );
}

#[test]
fn a_scenario_can_replay_a_gait_directory() {
    // Plan, write the gait directory, and point a scenario at it (relative path).
    let robot = gaitlab::model::Robot::spejbl();
    let plan = gaitlab::plan::optimize(&robot, &gaitlab::plan::PlanRequest::default(), &mut |_| {})
        .unwrap();
    let dir = std::env::temp_dir().join(format!("gaitlab-scn-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    gaitlab::gait::file::write_gait_dir(&dir.join("gait"), &robot, &plan.record, &plan.evaluation)
        .unwrap();
    let text = "name = \"from_file\"\nexpect = \"pass\"\n[gait]\nfile = \"gait\"\n[sim]\nhalf_steps = 2\n[tolerances]\nmb_normal_force_rms_frac_weight = 0.0027\n";
    let path = dir.join("from_file.toml");
    std::fs::write(&path, text).unwrap();
    let scn = Scenario::load(&path).unwrap();
    let plans = PlanStore::default();
    let o = run_scenario(&scn, &plans, &mut |_| {}).unwrap();
    assert_eq!(o.half_steps_completed, 2);
    assert!(o.passed, "{:?}", o.verdicts);
    // A missing gait directory is an error naming it.
    std::fs::remove_dir_all(dir.join("gait")).unwrap();
    let err = run_scenario(&scn, &plans, &mut |_| {})
        .unwrap_err()
        .to_string();
    assert!(err.contains("gait"), "{err}");
}

#[test]
fn scenario_names_metrics_and_bounds_are_checked() {
    let path = Path::new("bad.toml");
    let with_name = |n: &str| format!("name = \"{n}\"\nexpect = \"pass\"\n[gait]\nts = 0.58\n");
    for n in ["", "../../x", "a/b", "..", "a b", "x\\\\y", "ä"] {
        let err = Scenario::parse(&with_name(n), path)
            .unwrap_err()
            .to_string();
        assert!(err.contains("bad.toml: name:"), "{n:?}: {err}");
    }
    for n in ["nominal", "push_2", "low-friction", "A1"] {
        Scenario::parse(&with_name(n), path).unwrap();
    }
    // A misspelt metric is refused with the list of the metrics, from the Metrics type itself.
    let text = format!(
        "{}[tolerances]\nnormal_force_rms_frac_weigth = 0.02\n",
        with_name("x")
    );
    let err = Scenario::parse(&text, path).unwrap_err().to_string();
    // The names: the JSON keys of the Metrics type as serde writes them into summary.json.
    let keys = match serde_json::to_value(gaitlab::validate::Metrics::default()).unwrap() {
        serde_json::Value::Object(map) => map.keys().cloned().collect::<Vec<_>>(),
        other => panic!("{other}"),
    };
    assert!(keys.len() > 40);
    assert_eq!(keys, gaitlab::validate::metrics::metric_names());
    for m in &keys {
        assert!(err.contains(m.as_str()), "{m} missing from: {err}");
    }
    assert!(
        err.contains("tolerances.normal_force_rms_frac_weigth"),
        "{err}"
    );
    // Finite but absurd values are refused by the replay's and the planner's bounds.
    let base = with_name("x");
    for (extra, key) in [
        ("[sim]\nkp = 1e300\n", "sim.kp"),
        ("[sim]\nfriction = 1e300\n", "sim.friction"),
        ("[sim]\nhalf_steps = 100000\n", "sim.half_steps"),
        ("[sim]\ndt = 1e-9\n", "sim.dt"),
        (
            "[mismatch]\nside = \"model\"\nlink = 6\nmass = 1e300\n",
            "mismatch.mass",
        ),
        (
            "[perturbation]\njoint_velocity = [1e300, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]\n",
            "perturbation.joint_velocity[0]",
        ),
    ] {
        let err = Scenario::parse(&format!("{base}{extra}"), path)
            .unwrap_err()
            .to_string();
        assert!(err.contains(key), "{key}: {err}");
    }
    let err = Scenario::parse(&base.replace("ts = 0.58", "ts = 1e300"), path)
        .unwrap_err()
        .to_string();
    assert!(err.contains("gait.ts"), "{err}");
    // Two scenarios of one run with the same name: refused, naming both files.
    let a = Scenario::parse(&base, Path::new("a.toml")).unwrap();
    let b = Scenario::parse(&base, Path::new("b.toml")).unwrap();
    let err = gaitlab::validate::scenario::check_unique_names(&[a.clone(), b])
        .unwrap_err()
        .to_string();
    assert!(err.contains("b.toml") && err.contains("a.toml"), "{err}");
    assert!(gaitlab::validate::scenario::check_unique_names(&[a]).is_ok());
}

#[test]
fn imported_humanoid_walks_and_passes() {
    // A full-size (86 kg, 1 m legs) robot imported from its URDF, planned and replayed with the
    // defaults scaled to its size.
    let o = run("humanoid");
    assert_eq!(o.robot, "humanoid");
    assert_eq!(o.half_steps_completed, 10);
    assert!(o.passed && o.as_expected, "{:?}", o.verdicts);
}

/// A scenario judged with another scenario's calibration (a known-bad one, the friction and
/// push checks) is that clean scenario with one thing perturbed: apart from its name, its
/// expectation, its `[mismatch]`/`[perturbation]` and the gains and friction of `[sim]`, every
/// setting is the clean scenario's. Otherwise its verdicts would also measure the difference
/// (the known-bad drops ran at 0.1 ms against tolerances calibrated at 0.025 ms once).
#[test]
fn every_perturbed_scenario_keeps_its_clean_scenarios_settings() {
    const OWN: [&str; 9] = [
        "name",
        "description",
        "expect",
        "expect_fail",
        "judge",
        "mismatch",
        "perturbation",
        "sensitivity",
        "convergence",
    ];
    const OWN_SIM: [&str; 4] = ["kp", "kd", "friction", "friction_fraction_of_plan"];
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let read =
        |p: &Path| -> toml::Table { toml::from_str(&std::fs::read_to_string(p).unwrap()).unwrap() };
    let shared = |mut t: toml::Table| {
        t.retain(|k, _| !OWN.contains(&k));
        if let Some(toml::Value::Table(sim)) = t.get_mut("sim") {
            sim.retain(|k, _| !OWN_SIM.contains(&k));
        }
        t
    };
    let mut checked = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let t = read(&path);
        let Some(toml::Value::String(cal)) = t.get("calibration") else {
            continue;
        };
        let clean = Path::new(cal)
            .file_stem()
            .unwrap()
            .to_str()
            .unwrap()
            .to_owned();
        if t.get("name").and_then(|n| n.as_str()) == Some(clean.as_str()) {
            continue;
        }
        let base = read(&dir.join(format!("{clean}.toml")));
        assert_eq!(
            shared(t),
            shared(base),
            "{} differs from `{clean}.toml` beyond what it perturbs",
            path.display()
        );
        checked += 1;
    }
    assert!(checked >= 17, "{checked} perturbed scenarios");
}
