//! The gaitlab command line: parses arguments and calls the library. Exit status: 0 success,
//! 1 a validation verdict failed, 2 bad input (file, field and problem are named), 3–6 the
//! solver did not reach an optimum (3 locally infeasible, 4 iteration limit, 5 time limit,
//! 6 numerical failure).

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use gaitlab::gait::evaluation::{evaluate, GaitModel};
use gaitlab::gait::figures::gait_figures;
use gaitlab::gait::file::{write_gait_dir, GaitFile};
use gaitlab::gait::initial::initial_guess;
use gaitlab::plan::reference::PlannedGait;
use gaitlab::gait::report::constraint_report;
use gaitlab::gait::{GaitSettings, ParamFile, NP};
use gaitlab::io::write_atomic;
use gaitlab::model::Robot;
use gaitlab::plan::{optimize, PlanRequest};
use gaitlab::validate::scenario::Scenario;
use gaitlab::sim::replay::replay;
use gaitlab::sim::settings::SimSettings;
use gaitlab::validate::report::{verdict_table, write_report};
use gaitlab::validate::run::{run_scenario, PlanCache};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "gaitlab",
    version,
    about = "Optimal cyclic gaits for a 3D biped, validated in rapier.\n\nWith no command: plan the default SPEJBL gait, validate it and write report/."
)]
struct Cli {
    /// No progress output (for scripts).
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Summary of the robot: total mass, link table, limits.
    Model {
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Write the robot file (TOML) here for editing.
        #[arg(long)]
        write: Option<PathBuf>,
    },
    /// The robot as URDF (root link = stance foot, R0 its frame).
    Urdf {
        #[arg(long)]
        robot: Option<PathBuf>,
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Newton–Euler on states from CSV (q1..q12,dq1..dq12,ddq1..ddq12).
    Dynamics {
        #[arg(long)]
        robot: Option<PathBuf>,
        #[arg(long)]
        input: PathBuf,
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Impact map on pre-impact states from CSV (q1..q12,dq1..dq12).
    Impact {
        #[arg(long)]
        robot: Option<PathBuf>,
        #[arg(long)]
        input: PathBuf,
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Write gait parameters (TOML).
    Params {
        /// The built-in initial guess.
        #[arg(long, required = true)]
        initial: bool,
        #[arg(long)]
        robot: Option<PathBuf>,
        #[arg(long, default_value_t = 0.58)]
        ts: f64,
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Evaluate a parameter file: J, d, v, constraint table; writes the gait directory.
    Evaluate {
        #[arg(long)]
        robot: Option<PathBuf>,
        #[arg(long)]
        params: PathBuf,
        #[arg(long, default_value_t = 0.58)]
        ts: f64,
        #[arg(short, long, default_value = "gait")]
        output: PathBuf,
    },
    /// Plan the optimal gait by SQP; writes the gait directory and figures.
    Optimize {
        #[arg(long)]
        robot: Option<PathBuf>,
        #[arg(long, default_value_t = 0.58)]
        ts: f64,
        /// Impose this average speed (m/s).
        #[arg(long)]
        speed: Option<f64>,
        /// Start from a parameter file (TOML) or a gait directory / gait.json.
        #[arg(long)]
        from: Option<PathBuf>,
        #[arg(short, long, default_value = "gait")]
        output: PathBuf,
    },
    /// Optimal gaits at imposed speeds (paper Fig. 6): J against v, and the top speed.
    Sweep {
        #[arg(long)]
        robot: Option<PathBuf>,
        #[arg(long, default_value_t = 0.58)]
        ts: f64,
        /// Speeds as FROM:TO:STEP (inclusive) or a comma-separated list (m/s).
        #[arg(long, default_value = "0.30:0.75:0.05")]
        speeds: String,
        #[arg(short, long, default_value = "sweep")]
        output: PathBuf,
    },
    /// Run validation scenarios; writes a report directory per scenario.
    Validate {
        /// Scenario files (scenarios/*.toml).
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
        /// Report root: each scenario writes into <DIR>/<name>/.
        #[arg(short, long, default_value = "report")]
        output: PathBuf,
    },
    /// Replay a planned gait in rapier and compare it with the analytic model.
    Replay {
        /// Gait directory (or gait.json).
        #[arg(long)]
        gait: PathBuf,
        /// Half steps to walk.
        #[arg(long, default_value_t = 10)]
        steps: usize,
        /// Simulator time step (s).
        #[arg(long)]
        dt: Option<f64>,
        #[arg(short, long, default_value = "replay")]
        output: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn robot(path: &Option<PathBuf>) -> Result<Robot> {
    Ok(Robot::load_or_default(path.as_deref())?)
}

fn settings(ts: f64) -> Result<GaitSettings> {
    let s = GaitSettings {
        ts,
        ..GaitSettings::default()
    };
    s.validate()?;
    Ok(s)
}

/// Writes `text` to `path`, or stdout when `None`.
fn emit(path: &Option<PathBuf>, text: &str) -> Result<()> {
    match path {
        Some(p) => Ok(write_atomic(p, text.as_bytes())?),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

/// A batch command: robot, CSV in, CSV out (or stdout).
fn batch(
    path: &Option<PathBuf>,
    input: &Path,
    output: &Option<PathBuf>,
    run: fn(&Robot, &str, &str) -> Result<String, gaitlab::batch::CsvError>,
) -> Result<()> {
    let r = robot(path)?;
    let text = read(input)?;
    emit(output, &run(&r, &text, &input.display().to_string())?)
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))
}

/// Parameters from a TOML parameter file or a gait directory / gait.json.
fn start_params(path: &Path) -> Result<[f64; NP]> {
    if path.is_dir() || path.extension().is_some_and(|e| e == "json") {
        Ok(gaitlab::gait::file::read_gait(path)?.1)
    } else {
        Ok(ParamFile::load(path)?)
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    let quiet = cli.quiet;
    let Some(command) = cli.command else {
        return main_job(quiet);
    };
    match command {
        Command::Model { robot: path, write } => {
            let r = robot(&path)?;
            if let Some(out) = write {
                write_atomic(&out, r.to_toml().as_bytes())?;
                if !quiet {
                    eprintln!("wrote {}", out.display());
                }
            } else {
                print!("{}", r.summary());
            }
        }
        Command::Urdf {
            robot: path,
            output,
        } => {
            let r = robot(&path)?;
            emit(&output, &gaitlab::robot_file::urdf::to_urdf(&r))?;
        }
        Command::Dynamics {
            robot: path,
            input,
            output,
        } => {
            batch(&path, &input, &output, gaitlab::batch::dynamics_csv)?;
        }
        Command::Impact {
            robot: path,
            input,
            output,
        } => {
            batch(&path, &input, &output, gaitlab::batch::impact_csv)?;
        }
        Command::Params {
            initial: _,
            robot: path,
            ts,
            output,
        } => {
            let r = robot(&path)?;
            let p = initial_guess(&r, &settings(ts)?)
                .context("the built-in initial guess does not fit this robot")?;
            emit(&output, &ParamFile::from_vector(&p).to_toml())?;
        }
        Command::Evaluate {
            robot: path,
            params,
            ts,
            output,
        } => {
            let r = robot(&path)?;
            let s = settings(ts)?;
            let p = ParamFile::load(&params)?;
            let model = GaitModel::new(r.clone(), s.clone());
            let ev = evaluate(&model, &p).with_context(|| {
                format!(
                    "{}: these parameters do not define a half step",
                    params.display()
                )
            })?;
            print!("{}", constraint_report(&r, &ev));
            let record = GaitFile::new(&r, &s, &ev, None);
            let mut files = write_gait_dir(&output, &r, &record, &ev)?;
            files.extend(gait_figures(&output, &r, &ev)?);
            if !quiet {
                eprintln!(
                    "wrote {}",
                    files
                        .iter()
                        .map(|f| f.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
        }
        Command::Optimize {
            robot: path,
            ts,
            speed,
            from,
            output,
        } => {
            let r = robot(&path)?;
            let req = PlanRequest {
                settings: settings(ts)?,
                speed,
                start: from.as_deref().map(start_params).transpose()?,
                ..PlanRequest::default()
            };
            return plan_and_write(&r, &req, &output, quiet);
        }
        Command::Sweep {
            robot: path,
            ts,
            speeds,
            output,
        } => {
            let r = robot(&path)?;
            let speeds = gaitlab::plan::sweep::parse_speeds(&speeds)?;
            let req = PlanRequest {
                settings: settings(ts)?,
                ..PlanRequest::default()
            };
            if !quiet {
                eprintln!(
                    "sweeping {} speeds on {} (T_s = {ts} s, two threads)",
                    speeds.len(),
                    r.name
                );
            }
            let result = gaitlab::plan::sweep::sweep(&r, &speeds, &req, &|p| {
                if !quiet {
                    eprintln!(
                        "  v = {:.3} m/s: {} J = {:.4} ({} iterations, {:.2} s)",
                        p.speed, p.status, p.criterion, p.iterations, p.seconds
                    );
                }
            });
            write_atomic(&output.join("sweep.csv"), result.to_csv().as_bytes())?;
            write_atomic(
                &output.join("sweep.json"),
                serde_json::to_string_pretty(&result)?.as_bytes(),
            )?;
            let (ok, bad): (Vec<_>, Vec<_>) = result.points.iter().partition(|p| p.is_feasible());
            let pts = |v: &[&gaitlab::plan::sweep::SweepPoint]| {
                v.iter()
                    .filter(|p| p.criterion.is_finite())
                    .map(|p| (p.speed, p.criterion))
                    .collect::<Vec<_>>()
            };
            gaitlab::gait::figures::criterion_vs_speed(
                &output,
                &r.name,
                &pts(&ok),
                &bad.iter().map(|p| p.speed).collect::<Vec<_>>(),
            )?;
            print!("{}", result.to_csv());
            match result.max_feasible_speed {
                Some(v) => println!(
                    "highest feasible speed {v:.3} m/s, limited by {}",
                    result
                        .limiting_family
                        .map(|f| f.description())
                        .unwrap_or("no active family")
                ),
                None => println!("no speed was feasible"),
            }
            if !quiet {
                eprintln!("wrote {0}/sweep.csv, {0}/sweep.json, {0}/criterion_vs_speed.png/.svg ({1:.1} s)", output.display(), result.seconds);
            }
        }
        Command::Validate { scenarios, output } => {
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
            return Ok(if all_pass {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            });
        }
        Command::Replay {
            gait,
            steps,
            dt,
            output,
        } => {
            let (planned, _) = PlannedGait::load(&gait)?;
            let mut settings = SimSettings {
                half_steps: steps,
                ..SimSettings::default()
            };
            if let Some(dt) = dt {
                settings = settings.with_dt(dt);
            }
            let result = replay(
                &planned.robot,
                &planned,
                &settings,
                &mut replay_progress(quiet, steps),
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
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn replay_progress(quiet: bool, steps: usize) -> impl FnMut(usize, f64) {
    let mut last = usize::MAX;
    move |k, _t| {
        if !quiet && k != last {
            last = k;
            eprint!("\r  simulating half step {}/{steps}", (k + 1).min(steps));
        }
    }
}

fn progress_printer(quiet: bool) -> impl FnMut(&gaitlab::optim::IterationLog) {
    move |l| {
        if !quiet {
            eprintln!(
                "  iter {:>3}  J/J0 {:>10.6}  violation {:>9.2e}  step {:>9.2e}  KKT {:>9.2e}  QP rows {:>4}",
                l.iter, l.f, l.violation, l.step_norm, l.kkt, l.qp_rows
            );
        }
    }
}

fn plan_and_write(r: &Robot, req: &PlanRequest, output: &Path, quiet: bool) -> Result<ExitCode> {
    Ok(plan_gait(r, req, output, quiet)?.1)
}

/// Plans, writes the gait directory and its figures, prints the report.
fn plan_gait(
    r: &Robot,
    req: &PlanRequest,
    output: &Path,
    quiet: bool,
) -> Result<(gaitlab::plan::Plan, ExitCode)> {
    if !quiet {
        eprintln!(
            "planning {} gait, T_s = {} s{}",
            r.name,
            req.settings.ts,
            req.speed
                .map(|v| format!(", speed {v} m/s"))
                .unwrap_or_default()
        );
    }
    let plan = optimize(r, req, &mut progress_printer(quiet))?;
    let mut files = write_gait_dir(output, r, &plan.record, &plan.evaluation)?;
    files.extend(gait_figures(output, r, &plan.evaluation)?);
    print!("{}", constraint_report(r, &plan.evaluation));
    println!(
        "solver: {} ({}) after {} iterations, {} evaluations, {:.2} s",
        plan.result.status,
        plan.result.message,
        plan.result.iterations,
        plan.result.evaluations + plan.result.derivative_evaluations,
        plan.result.seconds
    );
    if !quiet {
        eprintln!(
            "wrote {}",
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    let code = ExitCode::from(plan.result.status.exit_code() as u8);
    Ok((plan, code))
}

/// The nominal scenario, embedded so the main job runs from any directory.
const NOMINAL: &str = include_str!("../scenarios/nominal.toml");

fn main_job(quiet: bool) -> Result<ExitCode> {
    let started = std::time::Instant::now();
    let r = Robot::spejbl();
    let req = PlanRequest::default();
    let root = Path::new("report");
    let (plan, code) = plan_gait(&r, &req, &root.join("gait"), quiet)?;
    let scn = Scenario::parse(NOMINAL, Path::new("scenarios/nominal.toml"))?;
    let mut plans = PlanCache::default();
    plans.insert(&r, req.settings.ts, None, PlannedGait::from_plan(&r, &plan));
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
