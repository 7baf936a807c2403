//! `gaitlab validate`, `replay` and the main job: the planned gait in rapier against the model.

use super::gait::plan_gait;
use super::progress::Progress;
use super::{committed, file_list, inputs_outside, output_dir};
use anyhow::{Context, Result};
use gaitlab::kinematics::size::Size;
use gaitlab::model::Robot;
use gaitlab::plan::reference::PlannedGait;
use gaitlab::plan::PlanRequest;
use gaitlab::report::{write_index, write_scenario_pages, write_site, GaitRun, ScenarioRun, Site};
use gaitlab::sim::SimSettings;
use gaitlab::validate::baseline::{change_table, Baseline, BASELINE_FILE};
use gaitlab::validate::replay_and_compare;
use gaitlab::validate::report::{verdict_table, write_report};
use gaitlab::validate::run::{check_inputs, run_scenario, PlanCache, PlanSpec};
use gaitlab::validate::scenario::{check_unique_names, Scenario};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// What `validate` does with baselines.
pub struct Baselines {
    /// Store this run's metrics here.
    pub save: Option<PathBuf>,
    /// Compare this run's metrics with the baseline stored here.
    pub compare: Option<PathBuf>,
    pub worse_by: f64,
}

/// The single files `validate` writes into its report root.
const ROOT_FILES: [&str; 2] = ["index.html", "summary.md"];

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

/// The baselines, before anything runs: the one to compare with, read (with the scenarios run
/// that it does not hold; none of them is bad input), and the location to save one checked (a
/// `baseline.json` there that is not a gaitlab baseline is overwritten only with `--force`).
fn check_baselines(
    loaded: &[Scenario],
    baselines: &Baselines,
    quiet: bool,
) -> Result<(Option<Baseline>, Vec<String>)> {
    // A baseline to compare with is read before anything runs.
    let old = baselines
        .compare
        .as_deref()
        .map(Baseline::load)
        .transpose()?;
    // The baseline to write is checked before the work too: a location that cannot take it,
    // or a baseline.json there that is not a gaitlab baseline (gaitlab overwrites only its own).
    if let Some(dir) = &baselines.save {
        let file = dir.join(BASELINE_FILE);
        gaitlab::io::check_output_file(&file)?;
        if file.exists() && !super::force() && Baseline::load(&file).is_err() {
            anyhow::bail!(
                "{}: --save-baseline would overwrite this file, which is not a gaitlab baseline: \
                 choose another directory, or pass --force to overwrite it",
                file.display()
            );
        }
    }
    // Against a baseline: the scenarios it does not hold are listed now; with none of them
    // there is nothing to compare (bad input).
    let mut not_in_baseline: Vec<String> = Vec::new();
    if let (Some(old), Some(dir)) = (&old, &baselines.compare) {
        not_in_baseline = loaded
            .iter()
            .map(|s| s.spec.name.clone())
            .filter(|n| !old.scenarios.contains_key(n))
            .collect();
        if not_in_baseline.len() == loaded.len() {
            anyhow::bail!(
                "{}: the baseline holds none of the scenarios run ({}); it holds: {}",
                dir.display(),
                not_in_baseline.join(", "),
                if old.scenarios.is_empty() {
                    "no scenario".to_string()
                } else {
                    old.scenarios.keys().cloned().collect::<Vec<_>>().join(", ")
                }
            );
        }
        if !not_in_baseline.is_empty() && !quiet {
            eprintln!(
                "note: the baseline {} holds no scenario {}: not compared (exit status 1)",
                dir.display(),
                not_in_baseline.join(", ")
            );
        }
    }
    Ok((old, not_in_baseline))
}

/// Runs loaded scenarios: the checks before any work, each scenario with its report, the
/// index, the baseline saved or compared; exit 1 when a verdict or a baseline comparison is not
/// as expected.
fn validate_loaded(
    loaded: Vec<Scenario>,
    command: String,
    output: &Path,
    baselines: &Baselines,
    quiet: bool,
) -> Result<ExitCode> {
    check_unique_names(&loaded)?;
    let (old, not_in_baseline) = check_baselines(&loaded, baselines, quiet)?;
    // The root's index.html and summary.md overwrite only files gaitlab wrote.
    gaitlab::io::check_shared_files(output, &ROOT_FILES, super::force())?;
    // Every input and every report location is checked before the first simulation; the
    // reports are committed together once every scenario has run.
    let mut dirs = Vec::with_capacity(loaded.len());
    for scn in &loaded {
        check_inputs(scn)?;
        let dir = output.join(&scn.spec.name);
        let mut inputs = vec![scn.path.as_path()];
        inputs.extend(scn.robot_path.as_deref());
        inputs.extend(scn.gait_path.as_deref());
        inputs_outside(&dir, &inputs)?;
        dirs.push(output_dir(&dir, "validate")?);
    }
    let mut plans = PlanCache::default();
    let mut unexpected = Vec::new();
    let mut progress = Progress::new(quiet);
    let mut done = Vec::with_capacity(loaded.len());
    for (k, (scn, out)) in loaded.iter().zip(&dirs).enumerate() {
        progress.line(&format!(
            "scenario {} ({})",
            scn.spec.name,
            scn.path.display()
        ));
        let result = run_scenario(scn, &mut plans, &mut progress.scenario(&scn.spec.name));
        let outcome = match result {
            Ok(o) => o,
            // A scenario that cannot run (its gait cannot be planned, the simulation fails)
            // fails; the others still run.
            Err(e) if e.is_scenario_failure() => {
                progress.finish();
                let as_expected = scn.spec.as_expected(false, &[]);
                println!(
                    "scenario {}: FAIL (expected {:?}: {}): {e}\n",
                    scn.spec.name,
                    scn.spec.expect,
                    if as_expected {
                        "as expected"
                    } else {
                        "NOT AS EXPECTED"
                    }
                );
                let text = format!(
                    "# Scenario `{}`: FAIL\n\nThe scenario could not run: {e}\n",
                    scn.spec.name
                );
                gaitlab::io::write_atomic(&out.path().join("summary.md"), text.as_bytes())?;
                if !as_expected {
                    unexpected.push(scn.spec.name.clone());
                }
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        progress.finish();
        let files = write_report(out.path(), &outcome)?;
        print!("{}", verdict_table(&outcome));
        if let Some(hint) = &outcome.calibrate_hint {
            println!("  NOT JUDGED: {hint}");
        }
        println!(
            "  report: {0}/index.html, {0}/summary.md\n",
            out.target().display()
        );
        if !outcome.as_expected {
            unexpected.push(outcome.name.clone());
        }
        done.push((outcome, files, k));
    }
    // The scenario pages go into the directories before they are committed; the index, which
    // links them, after.
    let site = Site {
        command,
        gait: None,
        scenarios: done
            .iter()
            .map(|(outcome, files, k)| ScenarioRun {
                outcome,
                dir: dirs[*k].path().to_path_buf(),
                href: PathBuf::from(&outcome.name),
                files: files.clone(),
            })
            .collect(),
    };
    let pages = write_scenario_pages(&site)?;
    for out in dirs {
        out.commit()?;
    }
    write_index(output, &site, &pages)?;
    let mut names: Vec<&str> = ROOT_FILES.to_vec();
    names.extend(loaded.iter().map(|s| s.spec.name.as_str()));
    gaitlab::io::mark_shared_files(output, &names, "validate")?;
    println!(
        "report index: {0}/index.html, {0}/summary.md",
        output.display()
    );
    let now = Baseline::of(&done.iter().map(|(o, _, _)| o).collect::<Vec<_>>());
    if let Some(dir) = &baselines.save {
        let path = now.save(dir)?;
        println!("baseline saved: {}", path.display());
    }
    let mut worse = Vec::new();
    if let Some(old) = &old {
        let changes = old.compare(&now, baselines.worse_by);
        print!("{}", change_table(&changes, baselines.worse_by));
        worse = changes.into_iter().filter(|c| c.worse).collect();
    }
    if unexpected.is_empty() {
        println!("{} scenario(s): every verdict as expected", loaded.len());
    } else {
        println!(
            "{} scenario(s): NOT as expected: {}",
            loaded.len(),
            unexpected.join(", ")
        );
    }
    if let Some(dir) = &baselines.compare {
        let list: Vec<String> = worse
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
        if !not_in_baseline.is_empty() {
            println!(
                "not in the baseline (not compared): {}",
                not_in_baseline.join(", ")
            );
        }
    }
    Ok(
        if unexpected.is_empty() && worse.is_empty() && not_in_baseline.is_empty() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        },
    )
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
        &mut progress.half_steps(settings.dt),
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
    let mut plans = PlanCache::default();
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
    let outcome = run_scenario(&scn, &mut plans, &mut progress.scenario(&scn.spec.name))?;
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
    print!("\n{}", verdict_table(&outcome));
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
