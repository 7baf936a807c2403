//! The command line: argument parsing and one function per command, each calling the library.
//! Exit status: 0 success, 1 a validation verdict failed, 2 bad input (file, field and problem
//! are named), 3–6 the solver did not reach an optimum (3 locally infeasible, 4 iteration limit,
//! 5 time limit, 6 numerical failure).

mod gait;
mod model;
mod progress;
mod validate;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use gaitlab::gait::{ConstraintSet, GaitSettings, ParamFile, NP};
use gaitlab::io::write_atomic;
use gaitlab::model::Robot;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "gaitlab",
    version,
    about = "Optimal cyclic gaits for a 3D biped, validated in rapier.\n\nWith no command: plan the default SPEJBL gait, validate it and write report/."
)]
pub struct Cli {
    /// No progress output (for scripts).
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
pub enum Command {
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
        /// Constraint set whose families the table and the dense check cover: full or paper.
        #[arg(long, default_value = "full")]
        constraints: String,
        #[arg(short, long, default_value = "gait")]
        output: PathBuf,
    },
    /// Plan the optimal gait by SQP; writes the gait directory and figures.
    Optimize {
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Half-step duration T_s (s), or `free` to optimise it with the parameters.
        #[arg(long, default_value = "0.58")]
        ts: String,
        /// Bounds of T_s when it is free, LOWER:UPPER (s).
        #[arg(long)]
        ts_bounds: Option<String>,
        /// Constraint set: full (every family) or paper (eq. 16–25 as the paper lists them).
        #[arg(long, default_value = "full")]
        constraints: String,
        /// Largest number of dense-check refinement rounds (0: the uniform grid only).
        #[arg(long, default_value_t = gaitlab::plan::REFINEMENT_ROUNDS)]
        refinement_rounds: usize,
        /// Eq. (19): hip–ankle distance in double support at most this fraction of the reach.
        #[arg(long)]
        hip_reach: Option<f64>,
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
        /// Half-step duration T_s (s), or `free` to optimise it at every speed.
        #[arg(long, default_value = "0.58")]
        ts: String,
        /// Bounds of T_s when it is free, LOWER:UPPER (s).
        #[arg(long)]
        ts_bounds: Option<String>,
        /// Constraint set: full or paper.
        #[arg(long, default_value = "full")]
        constraints: String,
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

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<ExitCode> {
    let quiet = cli.quiet;
    let Some(command) = cli.command else {
        return validate::main_job(quiet);
    };
    match command {
        Command::Model { robot, write } => model::model(&robot, write.as_deref(), quiet)?,
        Command::Urdf { robot, output } => model::urdf(&robot, &output)?,
        Command::Dynamics {
            robot,
            input,
            output,
        } => model::batch(&robot, &input, &output, gaitlab::batch::dynamics_csv)?,
        Command::Impact {
            robot,
            input,
            output,
        } => model::batch(&robot, &input, &output, gaitlab::batch::impact_csv)?,
        Command::Params {
            initial: _,
            robot,
            ts,
            output,
        } => gait::params(&robot, ts, &output)?,
        Command::Evaluate {
            robot,
            params,
            ts,
            constraints,
            output,
        } => gait::evaluate(&robot, &params, ts, &constraints, &output, quiet)?,
        Command::Optimize {
            robot,
            ts,
            ts_bounds,
            constraints,
            refinement_rounds,
            hip_reach,
            speed,
            from,
            output,
        } => {
            let (mut settings, ts_bounds) =
                plan_settings(&ts, ts_bounds.as_deref(), &constraints)?;
            if let Some(r) = hip_reach {
                settings.hip_reach = r;
                settings.validate()?;
            }
            let req = gaitlab::plan::PlanRequest {
                settings,
                ts_bounds,
                speed,
                refinement_rounds,
                ..Default::default()
            };
            return gait::optimize(&robot, req, from.as_deref(), &output, quiet);
        }
        Command::Sweep {
            robot,
            ts,
            ts_bounds,
            constraints,
            speeds,
            output,
        } => {
            let plan = plan_settings(&ts, ts_bounds.as_deref(), &constraints)?;
            gait::sweep(&robot, plan, &speeds, &output, quiet)?
        }
        Command::Validate { scenarios, output } => {
            return validate::validate(&scenarios, &output, quiet)
        }
        Command::Replay {
            gait,
            steps,
            dt,
            output,
        } => validate::replay(&gait, steps, dt, &output, quiet)?,
    }
    Ok(ExitCode::SUCCESS)
}

/// The robot file given with `--robot`, or the embedded SPEJBL.
fn robot(path: &Option<PathBuf>) -> Result<Robot> {
    Ok(Robot::load_or_default(path.as_deref())?)
}

/// The default gait settings at half-step duration `ts`, validated.
fn settings(ts: f64) -> Result<GaitSettings> {
    let s = GaitSettings {
        ts,
        ..GaitSettings::default()
    };
    s.validate()?;
    Ok(s)
}

/// Default bounds of a free T_s (s).
const TS_BOUNDS: (f64, f64) = (0.3, 1.0);

/// Gait settings and T_s bounds from `--ts` (a number, or `free`), `--ts-bounds` and
/// `--constraints`.
fn plan_settings(
    ts: &str,
    ts_bounds: Option<&str>,
    constraints: &str,
) -> Result<(GaitSettings, Option<(f64, f64)>)> {
    let set = ConstraintSet::parse(constraints).map_err(|e| anyhow::anyhow!("--constraints: {e}"))?;
    let bounds = match ts_bounds {
        None => None,
        Some(text) => {
            let parts: Vec<&str> = text.split(':').collect();
            let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
            match (parts.as_slice(), parts.len()) {
                ([a, b], 2) => match (num(a), num(b)) {
                    (Some(a), Some(b)) if a > 0.0 && a < b => Some((a, b)),
                    _ => anyhow::bail!(
                        "--ts-bounds `{text}`: need LOWER:UPPER with 0 < LOWER < UPPER (s)"
                    ),
                },
                _ => anyhow::bail!("--ts-bounds `{text}`: expected LOWER:UPPER (s)"),
            }
        }
    };
    let (value, bounds) = if ts == "free" {
        let b = bounds.unwrap_or(TS_BOUNDS);
        (GaitSettings::default().ts.clamp(b.0, b.1), Some(b))
    } else {
        let v: f64 = ts
            .parse()
            .map_err(|_| anyhow::anyhow!("--ts `{ts}`: a duration in seconds or `free`"))?;
        if bounds.is_some() {
            anyhow::bail!("--ts-bounds: only with --ts free");
        }
        (v, None)
    };
    let mut s = settings(value)?;
    s.constraints = set;
    Ok((s, bounds))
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

/// "a, b, c" of the files a command wrote.
fn file_list(files: &[PathBuf]) -> String {
    files
        .iter()
        .map(|f| f.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}
