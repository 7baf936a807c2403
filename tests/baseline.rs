//! `gaitlab validate --save-baseline DIR` / `--baseline DIR`: every metric stored, each change
//! printed, a metric worse by more than `--worse-by` flagged with exit status 1.

use std::path::Path;
use std::process::{Command, Output};

mod support;
use support::scratch;

fn validate(dir: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .arg("-q")
        .arg("validate")
        .arg(dir.join("one.toml"))
        .arg("-o")
        .arg(dir.join("out"))
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn a_baseline_shows_every_change_and_flags_the_worse_ones() {
    let dir = std::env::temp_dir().join(format!("gaitlab-baseline-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("one.toml"),
        "name = \"one\"\nexpect = \"pass\"\n[gait]\nts = 0.58\n[sim]\nhalf_steps = 2\n\
         [tolerances]\ntracking_rms_rad = 1.0\n",
    )
    .unwrap();
    let base = dir.join("base");
    let saved = validate(&dir, &["--save-baseline", base.to_str().unwrap()]);
    assert_eq!(saved.status.code(), Some(0));
    let file = base.join("baseline.json");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let stored = &json["scenarios"]["one"];
    let names = gaitlab::validate::metrics::metric_names();
    assert_eq!(stored.as_object().unwrap().len(), names.len());
    let normal = stored["normal_force_rms_frac_weight"].as_f64().unwrap();
    assert!(normal > 0.0);

    // The same code against its own baseline: nothing worse (the runs are bit-identical).
    let same = validate(&dir, &["--baseline", base.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&same.stdout);
    assert_eq!(same.status.code(), Some(0), "{text}");
    assert!(text.contains("no metric worse"), "{text}");
    assert!(!text.contains("WORSE"), "{text}");

    // A baseline in which the normal-force error was half what it is now: that metric is
    // flagged (+100 %), the run exits 1, and the others stay unflagged.
    let mut edited = json.clone();
    edited["scenarios"]["one"]["normal_force_rms_frac_weight"] = (normal / 2.0).into();
    std::fs::write(&file, serde_json::to_string(&edited).unwrap()).unwrap();
    let worse = validate(
        &dir,
        &["--baseline", base.to_str().unwrap(), "--worse-by", "0.5"],
    );
    let text = String::from_utf8_lossy(&worse.stdout);
    assert_eq!(worse.status.code(), Some(1), "{text}");
    let flagged: Vec<&str> = text.lines().filter(|l| l.contains("WORSE")).collect();
    assert_eq!(flagged.len(), 1, "{text}");
    assert!(flagged[0].contains("normal_force_rms_frac_weight") && flagged[0].contains("+100.0 %"));

    // A file that is not a baseline is bad input (exit 2), named.
    std::fs::write(&file, "{\"scenarios\": 3}").unwrap();
    let bad = validate(&dir, &["--baseline", base.to_str().unwrap()]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("baseline.json"));
    let _ = std::fs::remove_dir_all(&dir);
}

fn scenario(dir: &Path, name: &str) {
    std::fs::write(
        dir.join(format!("{name}.toml")),
        format!(
            "name = \"{name}\"\nexpect = \"pass\"\n[gait]\nts = 0.58\n[sim]\nhalf_steps = 2\n\
             [tolerances]\ntracking_rms_rad = 1.0\n"
        ),
    )
    .unwrap();
}

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .current_dir(dir)
        .arg("-q")
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn save_baseline_into_a_file_is_refused_before_the_work() {
    let dir = scratch("save-file");
    scenario(&dir, "one");
    std::fs::write(dir.join("F"), "mine").unwrap();
    let started = std::time::Instant::now();
    let out = run(
        &dir,
        &["validate", "one.toml", "-o", "out", "--save-baseline", "F"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("F/baseline.json") && err.contains("F is an existing file"),
        "{err}"
    );
    // Nothing ran (a plan and a replay take seconds) and nothing was written.
    assert!(started.elapsed() < std::time::Duration::from_secs(1));
    assert!(!dir.join("out").exists());
    assert_eq!(std::fs::read_to_string(dir.join("F")).unwrap(), "mine");
    // A baseline.json that is not a baseline is not overwritten either.
    std::fs::create_dir(dir.join("b")).unwrap();
    std::fs::write(dir.join("b/baseline.json"), "my notes").unwrap();
    let out = run(
        &dir,
        &["validate", "one.toml", "-o", "out", "--save-baseline", "b"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("b/baseline.json") && err.contains("not a gaitlab baseline"),
        "{err}"
    );
    assert!(!dir.join("out").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_baseline_must_hold_the_scenarios_run() {
    let dir = scratch("missing");
    scenario(&dir, "one");
    scenario(&dir, "two");
    // A baseline of another scenario only: nothing to compare, refused before the work.
    std::fs::create_dir(dir.join("other")).unwrap();
    std::fs::write(
        dir.join("other/baseline.json"),
        "{\"gaitlab\": \"0.1.0\", \"scenarios\": {\"three\": {\"cop_rms_mm\": 1.0}}}",
    )
    .unwrap();
    let out = run(
        &dir,
        &["validate", "one.toml", "-o", "out", "--baseline", "other"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("holds none of the scenarios run (one)") && err.contains("three"),
        "{err}"
    );
    assert!(!dir.join("out").exists());
    // A baseline of `one` used for `one` and `two`: `one` compared (unchanged), `two` listed as
    // not compared, exit 1.
    let saved = run(
        &dir,
        &[
            "validate",
            "one.toml",
            "-o",
            "out",
            "--save-baseline",
            "base",
        ],
    );
    assert_eq!(saved.status.code(), Some(0));
    let out = run(
        &dir,
        &[
            "validate",
            "one.toml",
            "two.toml",
            "-o",
            "out",
            "--baseline",
            "base",
        ],
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("no metric worse"), "{text}");
    assert!(
        text.contains("not in the baseline (not compared): two"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn worse_by_needs_a_baseline() {
    let dir = scratch("worse-by");
    scenario(&dir, "one");
    let out = run(
        &dir,
        &["validate", "one.toml", "-o", "out", "--worse-by", "0.2"],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--worse-by") && err.contains("--baseline"),
        "{err}"
    );
    assert!(!dir.join("out").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_suite_runs_from_the_library_and_writes_nothing_without_an_output() {
    use gaitlab::suite::{run_all, Baselines, ScenarioResult, SuiteError, SuiteOptions};
    let dir = scratch("library");
    scenario(&dir, "one");
    // The same walk with a tracking tolerance it cannot meet: judged, not as expected.
    std::fs::write(
        dir.join("two.toml"),
        "name = \"two\"\nexpect = \"pass\"\n[gait]\nts = 0.58\n[sim]\nhalf_steps = 2\n\
         [tolerances]\ntracking_rms_rad = 1e-12\n",
    )
    .unwrap();
    let paths = [dir.join("one.toml"), dir.join("two.toml")];
    let options = SuiteOptions {
        output: None,
        baselines: Baselines::default(),
        force: false,
        command: "test".into(),
    };
    let suite = run_all(&paths, &options, &mut ()).unwrap();
    assert_eq!(suite.scenarios.len(), 2);
    match &suite.scenarios[0] {
        ScenarioResult::Ran { outcome, report } => {
            assert!(outcome.passed && outcome.as_expected && report.is_none());
        }
        ScenarioResult::Failed { error, .. } => panic!("{error}"),
    }
    assert_eq!(suite.unexpected(), vec!["two"]);
    assert!(!suite.succeeded());
    let mut left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        ["one.toml", "two.toml"],
        "nothing written without an output"
    );

    // A baseline that cannot be read is a typed error before any work.
    let missing = SuiteOptions {
        baselines: Baselines {
            compare: Some(dir.join("no-such-baseline")),
            ..Baselines::default()
        },
        ..options
    };
    let err = run_all(&paths, &missing, &mut ()).unwrap_err();
    assert!(matches!(err, SuiteError::Baseline(_)), "{err}");
    assert!(err.to_string().contains("no-such-baseline"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
