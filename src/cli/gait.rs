//! `gaitlab params`, `evaluate`, `optimize` and `sweep`: gaits from parameters and from the
//! planner.

use super::progress::Progress;
use super::{
    check_file_output, committed, emit, file_list, inputs_outside, output_dir, plan_settings,
    robot, robot_label, settings, start_params, PlannerOptions,
};
use anyhow::{Context, Result};
use gaitlab::gait::evaluation::{evaluate as evaluate_params, GaitModel};
use gaitlab::gait::file::{write_gait_dir, GaitFile};
use gaitlab::gait::initial::initial_guess;
use gaitlab::gait::{ConstraintSet, GaitSettings, ParamFile};
use gaitlab::io::write_atomic;
use gaitlab::model::Robot;
use gaitlab::plan::speed_edge::edge_report;
use gaitlab::plan::sweep::{parse_speeds, SweepEvent, SweepPoint};
use gaitlab::plan::{optimize as plan, Plan, PlanRequest};
use gaitlab::report::gait::constraint_report;
use gaitlab::report::gait_figures::{criterion_vs_speed, gait_figures, ts_vs_speed};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `gaitlab params --initial`: the built-in initial guess as a parameter file.
pub fn params(path: &Option<PathBuf>, ts: f64, output: &Option<PathBuf>) -> Result<()> {
    check_file_output(output, &[path.as_deref()])?;
    let r = robot(path)?;
    let p = initial_guess(&r, &settings(&r, ts)?).with_context(|| {
        format!(
            "{}the built-in initial guess does not fit this robot",
            robot_label(path)
        )
    })?;
    emit(output, &ParamFile::from_vector(&p).to_toml())
}

/// `gaitlab evaluate`: J, d, v and the constraint table of a parameter file; writes the gait
/// directory.
pub fn evaluate(
    path: &Option<PathBuf>,
    params: &Path,
    ts: f64,
    constraints: &str,
    output: &Path,
    quiet: bool,
) -> Result<()> {
    let r = robot(path)?;
    let s = GaitSettings {
        constraints: ConstraintSet::parse(constraints)
            .map_err(|e| anyhow::anyhow!("--constraints: {e}"))?,
        ..settings(&r, ts)?
    };
    let p = ParamFile::load(params)?;
    let mut inputs = vec![params];
    inputs.extend(path.as_deref());
    inputs_outside(output, &inputs)?;
    let out = output_dir(output, "evaluate")?;
    let model = GaitModel::new(r.clone(), s.clone());
    let ev = evaluate_params(&model, &p).with_context(|| {
        format!(
            "{}: these parameters do not define a half step",
            params.display()
        )
    })?;
    let record = GaitFile::new(&r, &s, &ev, None);
    let mut files = write_gait_dir(out.path(), &r, &record, &ev)
        .with_context(|| format!("{}: cannot write the gait", params.display()))?;
    files.extend(gait_figures(out.path(), &r, &ev)?);
    print!("{}", constraint_report(&r, &ev));
    let files = committed(out, files)?;
    if !quiet {
        eprintln!("wrote {}", file_list(&files));
    }
    Ok(())
}

/// `gaitlab optimize`: the optimal gait; the exit status tells the solver's outcome.
pub fn optimize(
    planner: &PlannerOptions,
    (speed, refinement_rounds): (Option<f64>, usize),
    from: Option<&Path>,
    output: &Path,
    quiet: bool,
) -> Result<ExitCode> {
    let path = &planner.robot;
    let r = robot(path)?;
    let (settings, ts_bounds) = plan_settings(&r, planner)?;
    let start = from.map(start_params).transpose()?;
    // A start planned for another robot is allowed (a warm start from a similar design), but
    // said: its parameters are that robot's joint angles and rates.
    if let (Some(f), Some((_, Some(other)))) = (from, &start) {
        if *other != r {
            eprintln!(
                "warning: --from {}: the start comes from another robot ({}, not the {} planned here: {}); its parameters are that robot's",
                f.display(),
                other.name,
                r.name,
                robot_difference(other, &r)
            );
        }
    }
    let req = PlanRequest {
        settings,
        ts_bounds,
        speed,
        refinement_rounds,
        start: start.map(|(p, _)| p),
        ..PlanRequest::for_robot(&r)
    };
    let mut inputs: Vec<&Path> = path.iter().map(|p| p.as_path()).collect();
    // `--from DIR -o DIR` re-plans a gait in place: it is read before the directory is replaced.
    let own = [output.to_path_buf(), output.join("gait.json")];
    inputs.extend(from.filter(|f| !own.iter().any(|o| o == f)));
    inputs_outside(output, &inputs)?;
    let out = output_dir(output, "optimize")?;
    let label = match from {
        Some(f) => format!("{}(from {}) ", robot_label(path), f.display()),
        None => robot_label(path),
    };
    let mut progress = Progress::new(quiet);
    let (_, code, files) = plan_gait(&r, &req, out.path(), &mut progress)
        .with_context(|| format!("{label}planning failed"))?;
    let files = committed(out, files)?;
    progress.line(&format!("wrote {}", file_list(&files)));
    Ok(code)
}

/// What first differs between two robots: the name, a link's mass, or "geometry or limits".
fn robot_difference(a: &Robot, b: &Robot) -> String {
    if a.name != b.name {
        return format!("named {} and {}", a.name, b.name);
    }
    match a.links.iter().zip(&b.links).position(|(x, y)| x != y) {
        Some(k) => format!("link {k} differs"),
        None => "their joints, feet or gravity differ".into(),
    }
}

/// Plans, writes the gait directory and its figures into `output` (a temporary directory the
/// caller commits), prints the report; returns the plan, the exit status and the files.
pub fn plan_gait(
    r: &Robot,
    req: &PlanRequest,
    output: &Path,
    progress: &mut Progress,
) -> Result<(Plan, ExitCode, Vec<PathBuf>)> {
    let label = format!(
        "planning the {} gait, {}, constraint set {}{}",
        r.name,
        match req.ts_bounds {
            Some((a, b)) => format!("T_s free in [{a}, {b}] s from {}", req.settings.ts),
            None => format!("T_s = {} s", req.settings.ts),
        },
        req.settings.constraints,
        req.speed
            .map(|v| format!(", speed {v} m/s"))
            .unwrap_or_default()
    );
    progress.plan_start(&label, req.sqp.max_iter);
    let plan = plan(r, req, &mut progress.iterations());
    progress.finish();
    let plan = plan?;
    let mut files = write_gait_dir(output, r, &plan.record, &plan.evaluation)?;
    files.extend(gait_figures(output, r, &plan.evaluation)?);
    print!("{}", constraint_report(r, &plan.evaluation));
    println!(
        "solver: {} ({}) after {} iterations ({} in {} dense-refinement rounds), {} evaluations, {:.2} s",
        plan.status,
        plan.result.message,
        plan.iterations,
        plan.refinement_iterations,
        plan.refinement_rounds,
        plan.evaluations,
        plan.seconds
    );
    let code = ExitCode::from(plan.status.exit_code() as u8);
    Ok((plan, code, files))
}

/// `gaitlab sweep`: optimal gaits at imposed speeds, the table, the figure and the top speed.
pub fn sweep(planner: &PlannerOptions, speeds: &str, output: &Path, quiet: bool) -> Result<()> {
    let path = &planner.robot;
    let r = robot(path)?;
    let speeds = parse_speeds(speeds)?;
    let (settings, ts_bounds) = plan_settings(&r, planner)?;
    let req = PlanRequest {
        settings,
        ts_bounds,
        ..PlanRequest::for_robot(&r)
    };
    let inputs: Vec<&Path> = path.iter().map(|p| p.as_path()).collect();
    inputs_outside(output, &inputs)?;
    let out = output_dir(output, "sweep")?;
    let mut progress = Progress::new(quiet);
    progress.line(&format!(
        "sweeping {} speeds on {} ({}, constraint set {}, two threads)",
        speeds.len(),
        r.name,
        match ts_bounds {
            Some((a, b)) => format!("T_s free in [{a}, {b}] s"),
            None => format!("T_s = {} s", req.settings.ts),
        },
        req.settings.constraints
    ));
    let bar = progress.sweep(speeds.len());
    let result = gaitlab::plan::sweep::sweep(&r, &speeds, &req, &|e| {
        if let SweepEvent::Point(p) = e {
            bar.point(p)
        }
    });
    drop(bar);
    let csv = result.to_csv();
    if let Err((line, column)) = gaitlab::io::check_csv_finite(&csv) {
        anyhow::bail!(
            "{}: sweep.csv line {line}, column {column}: refusing to write a non-finite value",
            output.display()
        );
    }
    write_atomic(&out.path().join("sweep.csv"), csv.as_bytes())?;
    write_atomic(
        &out.path().join("sweep.json"),
        serde_json::to_string_pretty(&result)?.as_bytes(),
    )?;
    let (ok, bad): (Vec<_>, Vec<_>) = result.points.iter().partition(|p| p.is_feasible());
    let pts = |v: &[&SweepPoint]| {
        v.iter()
            .filter(|p| p.criterion.is_finite())
            .map(|p| (p.speed, p.criterion))
            .collect::<Vec<_>>()
    };
    // With no feasible speed there is no curve to draw: the table says what happened.
    let feasible = pts(&ok);
    let mut files = Vec::new();
    if !feasible.is_empty() {
        files = criterion_vs_speed(
            out.path(),
            &r.name,
            &feasible,
            &bad.iter().map(|p| p.speed).collect::<Vec<_>>(),
        )?;
        if let Some((lo, hi)) = ts_bounds {
            let ts: Vec<(f64, f64)> = ok.iter().map(|p| (p.speed, p.ts)).collect();
            files.extend(ts_vs_speed(out.path(), &r.name, &ts, (lo, hi))?);
        }
    }
    let files = committed(out, files)?;
    print!("{}", result.to_csv());
    match result.max_feasible_speed {
        Some(v) => println!("highest feasible requested speed {v:.3} m/s"),
        None => println!("no requested speed was feasible"),
    }
    if let Some(e) = &result.edge {
        print!("{}", edge_report(e));
    }
    if !quiet {
        eprintln!(
            "wrote {0}/sweep.csv, {0}/sweep.json{2} ({1:.1} s)",
            output.display(),
            result.seconds,
            if feasible.is_empty() {
                String::from(" (no figure: no feasible speed)")
            } else {
                format!(", {}", file_list(&files))
            }
        );
    }
    Ok(())
}
