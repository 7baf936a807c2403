//! `gaitlab validate --save-baseline DIR` / `--baseline DIR`: every metric stored, each change
//! printed, a metric worse by more than `--worse-by` flagged with exit status 1.

use std::path::Path;
use std::process::{Command, Output};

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
