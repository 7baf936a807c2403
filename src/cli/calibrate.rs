//! `gaitlab calibrate`: tolerances from the simulator's floor and the clean model's error,
//! written into the calibration file each clean scenario names.

use super::progress::Progress;
use anyhow::{bail, Result};
use gaitlab::validate::calibrate::{diff, write_file, Calibration, HEADER};
use gaitlab::validate::run::{check_inputs, run_scenario_with, PlanStore, RunOptions};
use gaitlab::validate::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Where a scenario's calibration goes: `-o DIR`/<stem>.toml, else the file it names, else
/// `calibration/<name>.toml` beside it.
fn target(scn: &Scenario, out: Option<&Path>) -> PathBuf {
    let named = scn.calibration_path.clone().unwrap_or_else(|| {
        scn.path
            .parent()
            .unwrap_or(Path::new("."))
            .join("calibration")
            .join(format!("{}.toml", scn.spec.name))
    });
    match out {
        Some(dir) => dir.join(named.file_name().unwrap_or_default()),
        None => named,
    }
}

/// `gaitlab calibrate SCENARIO... [-o DIR] [--check]`: exit 0 when every file was written (or,
/// with `--check`, is current), 1 when `--check` found one that is not (with its diff).
pub fn calibrate(
    scenarios: &[PathBuf],
    out: Option<&Path>,
    check: bool,
    quiet: bool,
) -> Result<ExitCode> {
    let loaded = Scenario::load_all(scenarios)?;
    // Which scenarios write a file, checked before any work: their inputs, and that no file
    // in the way was written by someone else.
    let mut jobs = Vec::new();
    for scn in &loaded {
        check_inputs(scn)?;
        if scn.calibration_path.is_some() && !scn.is_calibration_source() {
            let c = scn.calibration_path.as_ref().expect("checked");
            println!(
                "{}: judged with {} (calibrated on the clean scenario `{}`): nothing to write",
                scn.path.display(),
                c.display(),
                c.file_stem().and_then(|s| s.to_str()).unwrap_or("?")
            );
            continue;
        }
        let path = target(scn, out);
        if let Ok(text) = std::fs::read_to_string(&path) {
            if !text.starts_with(HEADER) && !check {
                bail!(gaitlab::validate::calibrate::CalibrationError::Foreign {
                    file: path.display().to_string()
                });
            }
        }
        if jobs.iter().any(|(_, p): &(&Scenario, PathBuf)| *p == path) {
            bail!(
                "{}: calibration: {} is also written by another scenario of this run",
                scn.path.display(),
                path.display()
            );
        }
        jobs.push((scn, path));
    }
    let plans = PlanStore::default();
    let mut progress = Progress::new(quiet);
    let mut stale = Vec::new();
    let options = RunOptions {
        studies: false,
        floors: true,
    };
    for (scn, path) in jobs {
        progress.line(&format!(
            "calibrating {} ({})",
            scn.spec.name,
            scn.path.display()
        ));
        let outcome =
            run_scenario_with(scn, &plans, options, &mut progress.scenario(&scn.spec.name))?;
        progress.finish();
        let file_name = scn
            .path
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let command = format!("gaitlab calibrate {file_name} (in the scenario's directory)");
        let calibration =
            Calibration::from_run(&scn.spec.name, &outcome.metrics, outcome.floors.as_ref());
        let text = calibration.to_toml(&command);
        if check {
            let old = std::fs::read_to_string(&path).unwrap_or_default();
            if old == text {
                println!("{}: current", path.display());
            } else {
                println!(
                    "{}: NOT current (regenerate with `gaitlab calibrate {}`):\n{}",
                    path.display(),
                    scn.path.display(),
                    diff(&old, &text)
                );
                stale.push(path);
            }
            continue;
        }
        write_file(&path, &text)?;
        println!(
            "{}: {} tolerances written",
            path.display(),
            calibration.tolerances.len()
        );
        if scn.calibration_path.is_none() {
            println!(
                "  add `calibration = \"calibration/{}.toml\"` to {} to judge it with them",
                scn.spec.name,
                scn.path.display()
            );
        }
    }
    Ok(if stale.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
