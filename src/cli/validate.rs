//! `gaitlab validate`, `replay` and the main job: the planned gait in rapier against the model.

use super::gait::plan_gait;
use super::progress;
use anyhow::Result;
use gaitlab::model::Robot;
use gaitlab::plan::reference::PlannedGait;
use gaitlab::plan::PlanRequest;
use gaitlab::sim::SimSettings;
use gaitlab::validate::replay_and_compare;
use gaitlab::validate::report::{verdict_table, write_report};
use gaitlab::validate::run::{run_scenario, PlanCache};
use gaitlab::validate::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `gaitlab validate`: every scenario, its verdict table and report directory; exit 1 when a
/// scenario does not pass.
pub fn validate(scenarios: &[PathBuf], output: &Path, quiet: bool) -> Result<ExitCode> {
    let loaded = scenarios
        .iter()
        .map(|p| Scenario::load(p))
        .collect::<Result<Vec<_>, _>>()?;
    let mut plans = PlanCache::default();
    let mut all_pass = true;
    for scn in &loaded {
        if !quiet {
            eprintln!("scenario {} ({})", scn.spec.name, scn.path.display());
        }
        let outcome = run_scenario(scn, &mut plans, quiet)?;
        let dir = output.join(&outcome.name);
        write_report(&dir, &outcome)?;
        print!("{}", verdict_table(&outcome));
        println!("  report: {}/summary.md\n", dir.display());
        all_pass &= outcome.passed;
    }
    Ok(if all_pass {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// `gaitlab replay`: a gait directory replayed in rapier and compared with the model.
pub fn replay(
    gait: &Path,
    steps: usize,
    dt: Option<f64>,
    output: &Path,
    quiet: bool,
) -> Result<()> {
    let (planned, _) = PlannedGait::load(gait)?;
    let mut settings = SimSettings {
        half_steps: steps,
        ..SimSettings::default()
    };
    if let Some(dt) = dt {
        settings = settings.with_dt(dt);
    }
    let result = replay_and_compare(
        &planned.robot,
        &planned.robot,
        &planned,
        &settings,
        &mut progress::half_steps(quiet, steps),
    )?;
    if !quiet {
        eprintln!();
    }
    result.write_timeseries_csv(&output.join("timeseries.csv"))?;
    result.write_summary_json(&output.join("summary.json"))?;
    print!("{}", result.summary_text());
    if !quiet {
        eprintln!(
            "wrote {}/timeseries.csv, {}/summary.json",
            output.display(),
            output.display()
        );
    }
    Ok(())
}

/// The nominal scenario, embedded so the main job runs from any directory.
const NOMINAL: &str = include_str!("../../scenarios/nominal.toml");

/// The main job: plan the default SPEJBL gait, validate it (nominal scenario), write `report/`.
pub fn main_job(quiet: bool) -> Result<ExitCode> {
    let started = std::time::Instant::now();
    let r = Robot::spejbl();
    let req = PlanRequest::default();
    let root = Path::new("report");
    let (plan, code) = plan_gait(&r, &req, &root.join("gait"), quiet)?;
    let scn = Scenario::parse(NOMINAL, Path::new("scenarios/nominal.toml"))?;
    let mut plans = PlanCache::default();
    plans.insert(
        &r,
        req.settings.ts,
        None,
        req.settings.constraints,
        PlannedGait::from_plan(&r, &plan),
    );
    if !quiet {
        eprintln!("validating in rapier: scenario {}", scn.spec.name);
    }
    let outcome = run_scenario(&scn, &mut plans, quiet)?;
    let dir = root.join(&outcome.name);
    write_report(&dir, &outcome)?;
    print!("\n{}", verdict_table(&outcome));
    println!("\nfigures and data: {}/ (gait: stance_normal_reaction, joint_trajectories, cop_in_foot, torques)", root.join("gait").display());
    println!("validation report: {}/summary.md (normal_force, moments, cop_paths, impact_velocity_jumps, tracking_error)", dir.display());
    println!(
        "verdict: {} ({:.1} s)",
        if outcome.passed { "PASS" } else { "FAIL" },
        started.elapsed().as_secs_f64()
    );
    if code != ExitCode::SUCCESS {
        return Ok(code);
    }
    Ok(if outcome.passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
