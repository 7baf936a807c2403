//! `gaitlab validate`, `replay` and the main job: the planned gait in rapier against the model.

use super::gait::plan_gait;
use super::progress::Progress;
use super::{committed, file_list, inputs_outside, output_dir};
use anyhow::{Context, Result};
use gaitlab::kinematics::size::Size;
use gaitlab::model::Robot;
use gaitlab::plan::reference::PlannedGait;
use gaitlab::plan::PlanRequest;
use gaitlab::report::scenario::{terminal_summary, write_report};
use gaitlab::report::{write_site, GaitRun, ScenarioRun, Site};
use gaitlab::sim::SimSettings;
use gaitlab::suite::{run_loaded, Baselines, ScenarioResult, SuiteOptions, SuiteSink};
use gaitlab::validate::baseline::change_table;
use gaitlab::validate::replay_and_compare;
use gaitlab::validate::run::{run_scenario, PlanSpec, PlanStore, ScenarioProgress};
use gaitlab::validate::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `gaitlab validate`: every scenario, its verdict table and report directory; exit 0 when
/// every scenario's verdict is the one its `expect` says (and, against a baseline, no metric got
/// worse by more than the stated amount), 1 when any is not.
pub fn validate(
    scenarios: &[PathBuf],
    output: &Path,
    baselines: &Baselines,
    quiet: bool,
) -> Result<ExitCode> {
    let loaded = Scenario::load_all(scenarios)?;
    let command = std::iter::once("gaitlab validate".to_string())
        .chain(scenarios.iter().map(|p| p.display().to_string()))
        .collect::<Vec<_>>()
        .join(" ");
    validate_loaded(loaded, command, output, baselines, quiet)
}

/// `gaitlab validate --robot ROBOT.toml`: the robot's in-memory scenarios
/// ([`gaitlab::validate::run::robot_scenarios`]) through the same runner.
pub fn validate_robot(
    robot: &Path,
    ts: Option<f64>,
    output: &Path,
    baselines: &Baselines,
    quiet: bool,
) -> Result<ExitCode> {
    if let Some(t) = ts {
        if !(t.is_finite() && t > 0.0) {
            anyhow::bail!("--ts: must be a positive number of seconds, got {t}");
        }
    }
    let loaded = gaitlab::validate::run::robot_scenarios(robot, ts)?;
    let command = format!("gaitlab validate --robot {}", robot.display())
        + &ts.map(|t| format!(" --ts {t}")).unwrap_or_default();
    validate_loaded(loaded, command, output, baselines, quiet)
}

/// The command line's [`SuiteSink`]: progress on stderr, each scenario's verdict table on
/// stdout as it ends.
struct Printer {
    progress: Progress,
    quiet: bool,
}

impl SuiteSink for Printer {
    fn note(&mut self, text: &str) {
        if !self.quiet {
            eprintln!("{text}");
        }
    }

    fn scenario_start(&mut self, scn: &Scenario) {
        self.progress.line(&format!(
            "scenario {} ({})",
            scn.spec.name,
            scn.path.display()
        ));
    }

    fn scenario_event(&mut self, name: &str, event: ScenarioProgress) {
        self.progress.scenario_event(name, event);
    }

    fn scenario_end(&mut self, result: &ScenarioResult) {
        self.progress.finish();
        match result {
            ScenarioResult::Ran { outcome, report } => {
                print!("{}", terminal_summary(outcome));
                if let Some(hint) = &outcome.calibrate_hint {
                    println!("  NOT JUDGED: {hint}");
                }
                if let Some(report) = report {
                    println!(
                        "  report: {0}/index.html, {0}/summary.md\n",
                        report.display()
                    );
                }
            }
            ScenarioResult::Failed {
                name,
                error,
                expect,
                as_expected,
            } => {
                let verdict = if *as_expected {
                    "as expected"
                } else {
                    "NOT AS EXPECTED"
                };
                println!("scenario {name}: FAIL (expected {expect:?}: {verdict}): {error}\n");
            }
        }
    }
}

/// Runs loaded scenarios through [`gaitlab::suite::run_loaded`] and prints the index, the
/// baseline's changes and the summary; exit 1 when a verdict or a baseline comparison is not
/// as expected.
fn validate_loaded(
    loaded: Vec<Scenario>,
    command: String,
    output: &Path,
    baselines: &Baselines,
    quiet: bool,
) -> Result<ExitCode> {
    let options = SuiteOptions {
        output: Some(output.to_path_buf()),
        baselines: baselines.clone(),
        force: super::force(),
        command,
    };
    let mut printer = Printer {
        progress: Progress::new(quiet),
        quiet,
    };
    let suite = run_loaded(loaded, &options, &mut printer)?;
    println!(
        "report index: {0}/index.html, {0}/summary.md",
        output.display()
    );
    if let Some(path) = &suite.baseline_saved {
        println!("baseline saved: {}", path.display());
    }
    if let Some(changes) = &suite.changes {
        print!("{}", change_table(changes, baselines.worse_by));
    }
    let unexpected = suite.unexpected();
    let n = suite.scenarios.len();
    if unexpected.is_empty() {
        println!("{n} scenario(s): every verdict as expected");
    } else {
        println!(
            "{n} scenario(s): NOT as expected: {}",
            unexpected.join(", ")
        );
    }
    if let Some(dir) = &baselines.compare {
        let list: Vec<String> = suite
            .worse()
            .iter()
            .map(|c| format!("{}.{}", c.scenario, c.metric))
            .collect();
        println!(
            "against the baseline {}: {}",
            dir.display(),
            if list.is_empty() {
                format!(
                    "no metric worse by more than {:.0} %",
                    100.0 * baselines.worse_by
                )
            } else {
                format!(
                    "{} metric(s) worse by more than {:.0} %: {}",
                    list.len(),
                    100.0 * baselines.worse_by,
                    list.join(", ")
                )
            }
        );
        if !suite.not_in_baseline.is_empty() {
            println!(
                "not in the baseline (not compared): {}",
                suite.not_in_baseline.join(", ")
            );
        }
    }
    Ok(if suite.succeeded() {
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
        ..SimSettings::default().scaled(&Size::of(&planned.robot))
    };
    if let Some(dt) = dt {
        settings = settings.with_dt(dt);
    }
    settings.validate().context("--steps/--dt")?;
    inputs_outside(output, &[gait])?;
    let out = output_dir(output, "replay")?;
    let mut progress = Progress::new(quiet);
    progress.replay_start(
        "replaying",
        steps,
        planned.half_step.spline.duration(),
        settings.dt,
    );
    let result = replay_and_compare(
        &planned.robot,
        &planned.robot,
        &planned,
        &settings,
        &mut progress.half_steps(),
    )
    .with_context(|| format!("{}: simulation", gait.display()))?;
    progress.replay_end(result.replay.half_steps_completed, result.replay.fell);
    let csv = result.timeseries_csv();
    if let Err((line, column)) = gaitlab::io::check_csv_finite(&csv) {
        anyhow::bail!(
            "{}: the simulation diverged (timeseries.csv line {line}, column {column} is not finite)",
            gait.display()
        );
    }
    let files = vec![
        out.path().join("timeseries.csv"),
        out.path().join("summary.json"),
    ];
    gaitlab::io::write_atomic(&files[0], csv.as_bytes())?;
    result.write_summary_json(&files[1])?;
    print!("{}", result.summary_text());
    let files = committed(out, files)?;
    progress.line(&format!("wrote {}", file_list(&files)));
    Ok(())
}

/// The nominal scenario, embedded so the main job runs from any directory.
const NOMINAL: &str = include_str!("../../scenarios/nominal.toml");
/// Its calibration file (`gaitlab calibrate scenarios/nominal.toml`).
const NOMINAL_CALIBRATION: &str = include_str!("../../scenarios/calibration/nominal.toml");

/// The main job: plan the default SPEJBL gait, validate it (nominal scenario), write `report/`.
pub fn main_job(quiet: bool) -> Result<ExitCode> {
    let started = std::time::Instant::now();
    let r = Robot::spejbl();
    let req = PlanRequest::for_robot(&r);
    let root = Path::new("report");
    let out = output_dir(root, "")?;
    let mut progress = Progress::new(quiet);
    let gait_dir = out.path().join("gait");
    let (plan, code, gait_files) = plan_gait(&r, &req, &gait_dir, &mut progress)?;
    let mut scn = Scenario::parse(NOMINAL, Path::new("scenarios/nominal.toml"))?;
    // Its calibration, embedded too (the file beside the scenario when run from the repository).
    if scn.calibration.is_none() {
        scn.calibration = Some(gaitlab::validate::calibrate::Calibration::parse(
            NOMINAL_CALIBRATION,
            "scenarios/calibration/nominal.toml",
        )?);
    }
    let plans = PlanStore::default();
    plans.insert(
        &r,
        PlanSpec {
            ts: req.settings.ts,
            speed: None,
            clearance: None,
            constraints: req.settings.constraints,
        },
        PlannedGait::from_plan(&r, &plan),
    );
    progress.line(&format!("validating in rapier: scenario {}", scn.spec.name));
    let outcome = run_scenario(&scn, &plans, &mut progress.scenario(&scn.spec.name))?;
    progress.finish();
    let dir = root.join(&outcome.name);
    let scn_dir = out.path().join(&outcome.name);
    let files = write_report(&scn_dir, &outcome)?;
    let site = Site {
        command: "gaitlab (the main job, cargo run --release)".into(),
        gait: Some(GaitRun {
            plan: &plan,
            dir: gait_dir,
            href: PathBuf::from("gait"),
            files: gait_files,
        }),
        scenarios: vec![ScenarioRun {
            outcome: &outcome,
            dir: scn_dir,
            href: PathBuf::from(&outcome.name),
            files,
        }],
    };
    write_site(out.path(), &site)?;
    out.commit()?;
    print!("\n{}", terminal_summary(&outcome));
    println!("\nfigures and data: {}/ (gait: stance_normal_reaction, joint_trajectories, cop_in_foot, torques)", root.join("gait").display());
    println!("validation report: {}/summary.md (normal_force, moments, cop_paths, impact_velocity_jumps, tracking_error, stick_plan, stick_simulation)", dir.display());
    println!(
        "report: {0}/index.html (the walk player and every figure), {0}/summary.md",
        root.display()
    );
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
