//! `gaitlab calibrate`, the fine impact windows and the floors, end to end on short SPEJBL runs.

use gaitlab::model::Robot;
use gaitlab::plan::reference::PlannedGait;
use gaitlab::plan::{optimize, PlanRequest};
use gaitlab::sim::SimSettings;
use gaitlab::validate::replay_and_compare;
use std::path::Path;

mod support;
use support::{gaitlab, scratch};

/// A clean three-half-step SPEJBL scenario naming its calibration, and the torso +10 % model
/// mismatch judged with it.
fn write_scenarios(dir: &Path) {
    std::fs::write(
        dir.join("short.toml"),
        "name = \"short\"\nexpect = \"pass\"\ncalibration = \"calibration/short.toml\"\n[gait]\nts = 0.58\n[sim]\nhalf_steps = 3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("torso.toml"),
        "name = \"torso\"\nexpect = \"fail\"\ncalibration = \"calibration/short.toml\"\n[gait]\nts = 0.58\n[sim]\nhalf_steps = 3\n[mismatch]\nside = \"model\"\nlink = \"torso\"\nmass = 1.10\n",
    )
    .unwrap();
}

/// At the default settings (1 ms, impact windows at 0.05 ms) the walk's impact errors come
/// within 2× of a replay at a fixed 0.05 ms, and far below the fixed 1 ms replay's (the
/// property item 1 of issue 19 asks for; 1 ms fixed gives ≈ 20 % on SPEJBL).
#[test]
fn fine_impact_windows_match_the_fine_fixed_step() {
    let robot = Robot::spejbl();
    let plan = optimize(&robot, &PlanRequest::default(), &mut |_| {}).expect("plan");
    let gait = PlannedGait::from_plan(&robot, &plan);
    let base = SimSettings {
        half_steps: 2,
        ..SimSettings::default()
    };
    let run = |s: &SimSettings| {
        let v = replay_and_compare(&robot, &robot, &gait, s, &mut |_, _| {}).expect("replay");
        assert_eq!(v.replay.half_steps_completed, 2);
        let m = v.comparison.metrics;
        (
            m.impact_velocity_jump_rel_err.expect("jump"),
            m.impact_impulse_rel_err.expect("impulse"),
        )
    };
    let fine = run(&base);
    let fixed_coarse = run(&base.clone().fixed_step());
    let fixed_fine = run(&base.clone().with_dt(5e-5).fixed_step());
    assert!(
        fine.0 <= 2.0 * fixed_fine.0 && fine.1 <= 2.0 * fixed_fine.1,
        "fine windows {fine:?} vs fixed 0.05 ms {fixed_fine:?}"
    );
    assert!(
        fixed_coarse.0 > 4.0 * fine.0,
        "the fixed 1 ms step {fixed_coarse:?} should be far worse than {fine:?}"
    );
}

/// calibrate writes a file (with its header) that the clean scenario passes and the torso
/// +10 % mismatch fails; on the clean model the moving-base errors (all simulator: the model is
/// exact) are classified within the floor and the mismatch's resolved; the check mode finds the
/// file current; and a second validate without the file prints the calibrate hint.
#[test]
fn calibrate_then_validate_clean_and_mismatch() {
    let dir = scratch("roundtrip");
    write_scenarios(&dir);
    let out = gaitlab()
        .current_dir(&dir)
        .args(["calibrate", "short.toml", "torso.toml"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("calibration/short.toml")).unwrap();
    assert!(
        text.starts_with(gaitlab::validate::calibrate::HEADER),
        "{text}"
    );
    assert!(text.contains("mb_normal_force_rms_frac_weight"));
    let check = gaitlab()
        .current_dir(&dir)
        .args(["calibrate", "--check", "short.toml"])
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stdout)
    );
    let v = gaitlab()
        .current_dir(&dir)
        .args(["-q", "validate", "short.toml", "torso.toml", "-o", "rep"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&v.stdout);
    assert!(v.status.success(), "{stdout}");
    assert!(
        stdout.contains("scenario short: PASS") && stdout.contains("scenario torso: FAIL"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("rep/short/summary.json")).unwrap())
            .unwrap();
    let floors = json["floors"]["metrics"].as_array().expect("floors");
    // On the clean model the moving-base errors are the simulator's alone: within the floor.
    for key in ["mb_normal_force_rms_frac_weight", "mb_torque_rms_nm"] {
        let m = floors.iter().find(|m| m["metric"] == key).expect("floor");
        assert_eq!(m["resolution"], "within_floor", "{m}");
    }
    // The torso error is resolved above the floor in the mismatch run.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("rep/torso/summary.json")).unwrap())
            .unwrap();
    assert!(
        json["floors"]["metrics"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m["resolution"] == "resolved"),
        "{}",
        json["floors"]
    );
    // Without the file: not judged, and the hint says how to calibrate.
    std::fs::remove_file(dir.join("calibration/short.toml")).unwrap();
    let v = gaitlab()
        .current_dir(&dir)
        .args(["-q", "validate", "short.toml", "-o", "rep2"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&v.stdout);
    assert_eq!(v.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains("gaitlab calibrate short.toml"), "{stdout}");
}

/// calibrate never overwrites a file it did not write (exit 2, the file unchanged, nothing run).
#[test]
fn calibrate_refuses_a_foreign_file() {
    let dir = scratch("foreign");
    write_scenarios(&dir);
    std::fs::create_dir_all(dir.join("calibration")).unwrap();
    let mine = "# my own notes\n[tolerances]\ncop_rms_mm = 1.0\n";
    std::fs::write(dir.join("calibration/short.toml"), mine).unwrap();
    let out = gaitlab()
        .current_dir(&dir)
        .args(["calibrate", "short.toml"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("calibration/short.toml") && err.contains("gaitlab"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("calibration/short.toml")).unwrap(),
        mine
    );
}
