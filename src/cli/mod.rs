//! The command line: argument parsing and one function per command, each calling the library.
//! Exit status: 0 success, 1 a validation verdict failed, 2 bad input (file, field and problem
//! are named), 3–6 the solver did not reach an optimum (3 locally infeasible, 4 iteration limit,
//! 5 time limit, 6 numerical failure).

mod calibrate;
mod gait;
mod import;
mod model;
mod progress;
mod study;
mod validate;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use gaitlab::gait::{ConstraintSet, GaitSettings, ParamFile, NP};
use gaitlab::io::write_atomic;
use gaitlab::model::Robot;
use gaitlab::sim::SimSettings;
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
    /// Replace an output directory (or overwrite a report index) that holds files gaitlab did
    /// not write; without it such a directory is refused (exit 2). Never the home directory, a
    /// repository root or `.`.
    #[arg(long, global = true)]
    force: bool,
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
    /// The robot as MJCF (MuJoCo): free stance foot above a floor, or welded in R0.
    Mjcf {
        #[arg(long)]
        robot: Option<PathBuf>,
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Weld the stance foot to the world in gaitlab's frame R0 (x0 up), no floor: for
        /// dynamics checks.
        #[arg(long)]
        fixed_base: bool,
        /// Ground friction coefficient μ.
        #[arg(long, default_value_t = 0.7, allow_hyphen_values = true)]
        friction: f64,
        /// MuJoCo's time step (s).
        #[arg(long, default_value_t = 5e-5, allow_hyphen_values = true)]
        timestep: f64,
    },
    /// Import a biped from its URDF: writes a gaitlab robot file.
    Import {
        /// The URDF file.
        urdf: PathBuf,
        /// The right foot's link (gaitlab's link 0, the stance foot).
        #[arg(long)]
        right_foot: String,
        /// The left foot's link (link 12).
        #[arg(long)]
        left_foot: String,
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Lock a joint at a value (rad or m): NAME=VALUE; off-path joints default to 0.
        #[arg(long = "lock", value_name = "NAME=VALUE")]
        locks: Vec<String>,
        /// The sole rectangle (m): WIDTH,LENGTH[,OFFSET_Y,OFFSET_Z[,DEPTH]], centred OFFSET_Y
        /// outward and OFFSET_Z forward of the foot link's origin, DEPTH below it (default 0).
        #[arg(long)]
        sole: Option<String>,
        /// Joint limits overriding the URDF's: TOML, one [JOINT] table with q_min, q_max,
        /// dq_max, tau_max.
        #[arg(long = "limits", value_name = "FILE")]
        limits_file: Option<PathBuf>,
        /// One limit overriding the URDF's: JOINT.FIELD=VALUE (q_min, q_max, dq_max, tau_max).
        #[arg(long = "limit", value_name = "JOINT.FIELD=VALUE")]
        limit: Vec<String>,
        /// Average each link and joint with its mirror image (an asymmetric robot is rejected
        /// otherwise).
        #[arg(long)]
        symmetrize: bool,
    },
    /// Time Newton–Euler, the CRBA, the mass matrix by unit accelerations and the impact map.
    Bench {
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Timed batches per computation (after a warm-up batch).
        #[arg(long, default_value_t = 15)]
        repeats: usize,
        /// Approximate duration of one batch (s).
        #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
        batch: f64,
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
        #[arg(long, default_value_t = 0.58, allow_hyphen_values = true, value_parser = parse_ts)]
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
        #[arg(long, default_value_t = 0.58, allow_hyphen_values = true, value_parser = parse_ts)]
        ts: f64,
        /// Constraint set whose families the table and the dense check cover: full or paper.
        #[arg(long, default_value = "full")]
        constraints: String,
        #[arg(short, long, default_value = "gait")]
        output: PathBuf,
    },
    /// Plan the optimal gait by SQP; writes the gait directory and figures.
    Optimize {
        #[command(flatten)]
        planner: PlannerOptions,
        /// Largest number of dense-check refinement rounds (0: the uniform grid only).
        #[arg(long, default_value_t = gaitlab::plan::REFINEMENT_ROUNDS)]
        refinement_rounds: usize,
        /// Impose this average speed (m/s).
        #[arg(long, allow_hyphen_values = true, value_parser = parse_speed)]
        speed: Option<f64>,
        /// Start from a parameter file (TOML) or a gait directory / gait.json.
        #[arg(long)]
        from: Option<PathBuf>,
        #[arg(short, long, default_value = "gait")]
        output: PathBuf,
    },
    /// Optimal gaits at imposed speeds (paper Fig. 6): J against v, and the top speed.
    Sweep {
        #[command(flatten)]
        planner: PlannerOptions,
        /// Speeds as FROM:TO:STEP (inclusive) or a comma-separated list (m/s).
        #[arg(long, default_value = "0.30:0.75:0.05", allow_hyphen_values = true)]
        speeds: String,
        #[arg(short, long, default_value = "sweep")]
        output: PathBuf,
    },
    /// Run validation scenarios; writes a report directory per scenario.
    Validate {
        /// Scenario files (scenarios/*.toml).
        #[arg(required_unless_present = "robot", conflicts_with = "robot")]
        scenarios: Vec<PathBuf>,
        /// No scenario file: plan this robot's gait, measure the floors, calibrate from the
        /// clean run, run the drop test and the detection table.
        #[arg(long, value_name = "ROBOT.toml")]
        robot: Option<PathBuf>,
        /// With --robot: the half-step duration (s; default SPEJBL's 0.58 s × √(length ratio)).
        #[arg(long, requires = "robot")]
        ts: Option<f64>,
        /// Report root: each scenario writes into <DIR>/<name>/.
        #[arg(short, long, default_value = "report")]
        output: PathBuf,
        /// Store every metric of this run in DIR/baseline.json.
        #[arg(long, value_name = "DIR")]
        save_baseline: Option<PathBuf>,
        /// Compare every metric with DIR/baseline.json: print each change, flag (and exit 1 on)
        /// those worse by more than --worse-by.
        #[arg(long, value_name = "DIR")]
        baseline: Option<PathBuf>,
        /// Relative amount by which a metric may get worse against --baseline (0.1 = 10 %;
        /// default 0.1). Only with --baseline.
        #[arg(long, requires = "baseline", allow_hyphen_values = true, value_parser = parse_fraction)]
        worse_by: Option<f64>,
        /// Worker threads for the scenarios and their replays (default: the machine's cores);
        /// the outputs do not depend on it.
        #[arg(long, allow_hyphen_values = true, value_parser = parse_threads)]
        threads: Option<usize>,
    },
    /// Derive tolerances from the simulator's floor and the clean model's error: writes the
    /// calibration file each clean scenario names.
    Calibrate {
        /// Scenario files (scenarios/*.toml).
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
        /// Write the calibration files into DIR instead of where the scenarios name them.
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Write nothing: exit 1, with a diff, when a file differs from what would be written.
        #[arg(long)]
        check: bool,
    },
    /// Run a study (plans and replays over a grid, one value at a time, or seeded samples);
    /// `study merge DIR...` combines shard outputs.
    Study(StudyArgs),
    /// Replay a planned gait in rapier and compare it with the analytic model.
    Replay {
        /// Gait directory (or gait.json).
        #[arg(long)]
        gait: PathBuf,
        /// Half steps to walk.
        #[arg(long, default_value_t = 10, allow_hyphen_values = true, value_parser = parse_steps)]
        steps: usize,
        /// Simulator time step (s).
        #[arg(long, allow_hyphen_values = true, value_parser = parse_dt)]
        dt: Option<f64>,
        #[arg(short, long, default_value = "replay")]
        output: PathBuf,
    },
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct StudyArgs {
    #[command(subcommand)]
    merge: Option<StudyCommand>,
    /// The study file (studies/*.toml).
    #[arg(required = true)]
    file: Option<PathBuf>,
    /// Output directory (default: study/<name>, or study/<name>.shard-K-of-N).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Run shard K of N: the blocks b with b mod N = K − 1 (merge the shards with `study merge`).
    #[arg(long, value_parser = parse_shard)]
    shard: Option<gaitlab::study::Shard>,
    /// Worker threads (default: the machine's cores); the results do not depend on it.
    #[arg(long, allow_hyphen_values = true, value_parser = parse_threads)]
    threads: Option<usize>,
}

#[derive(Subcommand)]
pub enum StudyCommand {
    /// Combine shard output directories into the whole study's (the files an unsharded run writes).
    Merge {
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory (default: study/<name>).
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
}

/// `--shard K/N`.
fn parse_shard(s: &str) -> Result<gaitlab::study::Shard, String> {
    gaitlab::study::Shard::parse(s)
}

/// `--threads`: 1 to 1024.
fn parse_threads(s: &str) -> Result<usize, String> {
    match s.trim().parse::<i64>() {
        Ok(n) if (1..=1024).contains(&n) => Ok(n as usize),
        Ok(n) => Err(format!(
            "the number of threads must be in 1..=1024, got {n}"
        )),
        Err(_) => Err(format!("`{s}` is not a whole number")),
    }
}

/// A number option: finite (`nan`, `inf` are bad input).
fn number(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("must be a finite number, got {v}"))
    }
}

/// `--ts`: a half-step duration within the planner's bounds.
fn parse_ts(s: &str) -> Result<f64, String> {
    let ts = number(s)?;
    GaitSettings {
        ts,
        ..GaitSettings::default()
    }
    .validate()
    .map_err(|e| e.problem)?;
    Ok(ts)
}

/// `--speed`: an average speed within the planner's bounds.
fn parse_speed(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    gaitlab::plan::check_speed(v)?;
    Ok(v)
}

/// `--worse-by`: a relative amount in [0, 10].
fn parse_fraction(s: &str) -> Result<f64, String> {
    let x = number(s)?;
    if !(0.0..=10.0).contains(&x) {
        return Err(format!(
            "need a relative amount in [0, 10] (0.1 = 10 %), got {x}"
        ));
    }
    Ok(x)
}

/// `--dt`: a simulator time step the replay accepts.
fn parse_dt(s: &str) -> Result<f64, String> {
    let dt = number(s)?;
    let (min, max) = (
        gaitlab::sim::settings::MIN_DT,
        gaitlab::sim::settings::MAX_CONTACT_DT,
    );
    if !(dt >= min && dt <= max) {
        return Err(format!(
            "the time step must be in [{min:e}, {max}] s (coarser steps let the feet bounce), got {dt}"
        ));
    }
    SimSettings::default()
        .with_dt(dt)
        .validate()
        .map_err(|e| match e {
            gaitlab::sim::SimError::Settings { problem, .. } => problem,
            other => other.to_string(),
        })?;
    Ok(dt)
}

/// `--steps`: 1 to the replay's largest number of half steps.
fn parse_steps(s: &str) -> Result<usize, String> {
    let max = gaitlab::sim::settings::MAX_HALF_STEPS;
    match s.trim().parse::<i64>() {
        Ok(n) if n >= 1 && n as u64 <= max as u64 => Ok(n as usize),
        Ok(n) => Err(format!(
            "the number of half steps must be in 1..={max}, got {n}"
        )),
        Err(_) => Err(format!("`{s}` is not a whole number")),
    }
}

/// Prints an error and its causes on one line, each cause once: a cause whose text the message
/// already holds is left out (error types that show their source in their own message would
/// otherwise repeat it).
pub fn report_error(e: &anyhow::Error) {
    let mut msg = String::new();
    let mut last = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if msg.contains(&c) {
            continue;
        }
        if !last.is_empty() && c.contains(&last) {
            // The cause repeats the message before it and adds to it: keep the fuller text.
            let keep = msg.len() - last.len();
            msg.truncate(keep);
            msg.push_str(&c);
        } else {
            if !msg.is_empty() {
                msg.push_str(": ");
            }
            msg.push_str(&c);
        }
        last = c;
    }
    eprintln!("error: {}", shorten_numbers(&msg));
}

/// Rewrites numbers of more than 15 digits (`1e300` printed in full) in scientific notation.
fn shorten_numbers(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        out.push_str(&rest[..start]);
        let tail = &rest[start..];
        let len = tail
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap_or(tail.len());
        let (num, after) = tail.split_at(len);
        let digits = num.bytes().filter(u8::is_ascii_digit).count();
        // A number standing alone, not part of a name or a path.
        let word = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || "/_.\\".contains(c));
        let alone = !word(out.chars().next_back()) && !word(after.chars().next());
        match num.parse::<f64>() {
            Ok(v) if digits > 15 && alone && !num.ends_with('.') => out.push_str(&format!("{v:e}")),
            _ => out.push_str(num),
        }
        rest = after;
    }
    out.push_str(rest);
    out
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<ExitCode> {
    // An interrupted run removes its temporary outputs (exit status `io::INTERRUPTED`).
    let _ = gaitlab::io::remove_on_interrupt();
    let quiet = cli.quiet;
    FORCE.store(cli.force, std::sync::atomic::Ordering::Relaxed);
    let Some(command) = cli.command else {
        return validate::main_job(quiet);
    };
    match command {
        Command::Model { robot, write } => model::model(&robot, write.as_deref(), quiet)?,
        Command::Urdf { robot, output } => model::urdf(&robot, &output)?,
        Command::Mjcf {
            robot,
            output,
            fixed_base,
            friction,
            timestep,
        } => model::mjcf(&robot, &output, fixed_base, friction, timestep)?,
        Command::Import {
            urdf,
            right_foot,
            left_foot,
            output,
            locks,
            sole,
            limits_file,
            limit,
            symmetrize,
        } => import::import(&import::Args {
            urdf: &urdf,
            right_foot: &right_foot,
            left_foot: &left_foot,
            output: &output,
            locks: &locks,
            sole: sole.as_deref(),
            limits_file: limits_file.as_deref(),
            limits: &limit,
            symmetrize,
            quiet,
        })?,
        Command::Bench {
            robot,
            repeats,
            batch,
        } => model::bench(&robot, repeats, batch)?,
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
            planner,
            refinement_rounds,
            speed,
            from,
            output,
        } => {
            return gait::optimize(
                &planner,
                (speed, refinement_rounds),
                from.as_deref(),
                &output,
                quiet,
            );
        }
        Command::Sweep {
            planner,
            speeds,
            output,
        } => gait::sweep(&planner, &speeds, &output, quiet)?,
        Command::Validate {
            scenarios,
            robot,
            ts,
            output,
            save_baseline,
            baseline,
            worse_by,
            threads,
        } => {
            gaitlab::parallel::set_threads(threads.unwrap_or(0));
            let baselines = gaitlab::suite::Baselines {
                save: save_baseline,
                compare: baseline,
                worse_by: worse_by.unwrap_or(gaitlab::validate::baseline::DEFAULT_WORSE_BY),
            };
            if let Some(robot) = robot {
                return validate::validate_robot(&robot, ts, &output, &baselines, quiet);
            }
            return validate::validate(&scenarios, &output, &baselines, quiet);
        }
        Command::Calibrate {
            scenarios,
            output,
            check,
        } => return calibrate::calibrate(&scenarios, output.as_deref(), check, quiet),
        Command::Study(a) => match a.merge {
            Some(StudyCommand::Merge { dirs, output }) => {
                study::merge_shards(&dirs, output.as_deref(), quiet)?
            }
            None => {
                let file = a.file.expect("clap requires the study file");
                study::study(&file, a.output.as_deref(), a.shard, a.threads, quiet)?
            }
        },
        Command::Replay {
            gait,
            steps,
            dt,
            output,
        } => validate::replay(&gait, steps, dt, &output, quiet)?,
    }
    Ok(ExitCode::SUCCESS)
}

/// `--force`, set once from the parsed command line (read by [`output_dir`]).
static FORCE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether `--force` was given.
fn force() -> bool {
    FORCE.load(std::sync::atomic::Ordering::Relaxed)
}

/// Begins the output directory `target` of `command` (checked before the work: see
/// [`gaitlab::io::OutputDir::begin_as`]; `--force` lets it replace a directory holding files
/// gaitlab did not write).
fn output_dir(target: &Path, command: &str) -> Result<gaitlab::io::OutputDir> {
    Ok(gaitlab::io::OutputDir::begin_as(target, command, force())?)
}

/// The robot file given with `--robot`, or the embedded SPEJBL.
fn robot(path: &Option<PathBuf>) -> Result<Robot> {
    Ok(Robot::load_or_default(path.as_deref())?)
}

/// The default gait settings for `robot` at half-step duration `ts`, validated.
fn settings(robot: &Robot, ts: f64) -> Result<GaitSettings> {
    let s = GaitSettings {
        ts,
        ..GaitSettings::for_robot(robot)
    };
    s.validate()?;
    Ok(s)
}

/// Default bounds of a free T_s (s).
const TS_BOUNDS: (f64, f64) = (0.3, 1.0);

/// Gait settings and T_s bounds from `--ts` (a number, or `free`), `--ts-bounds`,
/// `--constraints`, `--hip-reach` and `--swing-clearance`.
fn plan_settings(
    robot: &Robot,
    args: &PlannerOptions,
) -> Result<(GaitSettings, Option<(f64, f64)>)> {
    let ts = args.ts.as_str();
    let ts_bounds = args.ts_bounds.as_deref();
    let bounds = match ts_bounds {
        None => None,
        Some(text) => {
            let parts: Vec<&str> = text.split(':').collect();
            let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
            match (parts.as_slice(), parts.len()) {
                ([a, b], 2) => match (num(a), num(b)) {
                    (Some(a), Some(b)) if a > 0.0 && a < b => {
                        let (t0, t1) = gaitlab::gait::TS_RANGE;
                        if a < t0 || b > t1 {
                            anyhow::bail!(
                                "--ts-bounds `{text}`: the planner's half-step duration T_s is in [{t0}, {t1}] s; give bounds within it"
                            );
                        }
                        Some((a, b))
                    }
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
        let v = parse_ts(ts).map_err(|e| anyhow::anyhow!("--ts `{ts}`: {e}"))?;
        if bounds.is_some() {
            anyhow::bail!("--ts-bounds: only with --ts free");
        }
        (v, None)
    };
    let mut s = settings(robot, value)?;
    s.constraints = args.constraints;
    if let Some(r) = args.hip_reach {
        s.hip_reach = r;
    }
    if let Some(c) = args.swing_clearance {
        s.swing_clearance = c;
    }
    s.validate()?;
    Ok((s, bounds))
}

/// The planner's command-line options, shared by `optimize` and `sweep`.
#[derive(Debug, Clone, clap::Args)]
pub(crate) struct PlannerOptions {
    /// Robot file (TOML; default: the embedded SPEJBL).
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Half-step duration T_s (s), or `free` to optimise it with the parameters (at every speed
    /// of a sweep).
    #[arg(long, default_value = "0.58", allow_hyphen_values = true, value_parser = parse_ts_or_free)]
    pub ts: String,
    /// Bounds of T_s when it is free, LOWER:UPPER (s).
    #[arg(long, allow_hyphen_values = true)]
    pub ts_bounds: Option<String>,
    /// Constraint set: full (every family) or paper (eq. 16–25 as the paper lists them).
    #[arg(long, default_value = "full", value_parser = ConstraintSet::parse)]
    pub constraints: ConstraintSet,
    /// Eq. (19): hip–ankle distance in double support at most this fraction of the reach.
    #[arg(long, allow_hyphen_values = true)]
    pub hip_reach: Option<f64>,
    /// Least height of the swing sole in single support (m; default 0 for SPEJBL, 15 mm per
    /// metre of leg beyond SPEJBL's for larger robots).
    #[arg(long, allow_hyphen_values = true)]
    pub swing_clearance: Option<f64>,
}

/// `--ts` of the planner: a duration the planner accepts, or `free`.
fn parse_ts_or_free(s: &str) -> Result<String, String> {
    if s == "free" {
        return Ok(s.into());
    }
    parse_ts(s)
        .map(|_| s.into())
        .map_err(|e| format!("{e} (or `free`)"))
}

/// Checks a single-file output location before the work.
fn check_file_output(path: &Option<PathBuf>, inputs: &[Option<&Path>]) -> Result<()> {
    if let Some(p) = path {
        for i in inputs.iter().flatten() {
            if gaitlab::io::is_within(i, p) {
                anyhow::bail!(
                    "{}: the output would replace the input {}; choose another -o",
                    p.display(),
                    i.display()
                );
            }
        }
        gaitlab::io::check_new_file(p, force())?;
    }
    Ok(())
}

/// Refuses an output directory that holds (or is) one of the command's inputs: replacing it
/// would destroy the input.
fn inputs_outside(output: &Path, inputs: &[&Path]) -> Result<()> {
    for i in inputs {
        if gaitlab::io::is_within(i, output) {
            anyhow::bail!(
                "{}: the output directory would replace the input {} (it is inside it); choose another -o",
                output.display(),
                i.display()
            );
        }
    }
    Ok(())
}

/// "ROBOT: " for error messages about what a robot file leads to (empty for SPEJBL).
fn robot_label(path: &Option<PathBuf>) -> String {
    path.as_ref()
        .map(|p| format!("{}: ", p.display()))
        .unwrap_or_else(|| "<embedded SPEJBL>: ".into())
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

/// Parameters from a TOML parameter file or a gait directory / gait.json, and, for a gait,
/// the robot it was planned for.
fn start_params(path: &Path) -> Result<([f64; NP], Option<Robot>)> {
    if path.is_dir() || path.extension().is_some_and(|e| e == "json") {
        let (_, p, robot) = gaitlab::gait::file::read_gait(path)?;
        Ok((p, Some(robot)))
    } else {
        Ok((ParamFile::load(path)?, None))
    }
}

/// Commits an output directory; returns `files` (written under its temporary path) under their
/// final names.
fn committed(out: gaitlab::io::OutputDir, files: Vec<PathBuf>) -> Result<Vec<PathBuf>> {
    let tmp = out.path().to_path_buf();
    let target = out.commit()?;
    Ok(files
        .into_iter()
        .map(|f| match f.strip_prefix(&tmp) {
            Ok(rel) => target.join(rel),
            Err(_) => f,
        })
        .collect())
}

/// "a, b, c" of the files a command wrote.
fn file_list(files: &[PathBuf]) -> String {
    files
        .iter()
        .map(|f| f.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}
