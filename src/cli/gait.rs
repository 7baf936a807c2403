//! `gaitlab params`, `evaluate`, `optimize` and `sweep`: gaits from parameters and from the
//! planner.

use super::{emit, file_list, progress, robot, settings, start_params};
use anyhow::{Context, Result};
use gaitlab::gait::evaluation::{evaluate as evaluate_params, GaitModel};
use gaitlab::gait::figures::{criterion_vs_speed, gait_figures, ts_vs_speed};
use gaitlab::gait::file::{write_gait_dir, GaitFile};
use gaitlab::gait::initial::initial_guess;
use gaitlab::gait::report::constraint_report;
use gaitlab::gait::{ConstraintSet, GaitSettings, ParamFile};
use gaitlab::plan::speed_edge::edge_report;
use gaitlab::io::write_atomic;
use gaitlab::model::Robot;
use gaitlab::plan::sweep::{parse_speeds, SweepPoint};
use gaitlab::plan::{optimize as plan, Plan, PlanRequest};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `gaitlab params --initial`: the built-in initial guess as a parameter file.
pub fn params(path: &Option<PathBuf>, ts: f64, output: &Option<PathBuf>) -> Result<()> {
    let r = robot(path)?;
    let p = initial_guess(&r, &settings(ts)?)
        .context("the built-in initial guess does not fit this robot")?;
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
        ..settings(ts)?
    };
    let p = ParamFile::load(params)?;
    let model = GaitModel::new(r.clone(), s.clone());
    let ev = evaluate_params(&model, &p).with_context(|| {
        format!(
            "{}: these parameters do not define a half step",
            params.display()
        )
    })?;
    print!("{}", constraint_report(&r, &ev));
    let record = GaitFile::new(&r, &s, &ev, None);
    let mut files = write_gait_dir(output, &r, &record, &ev)?;
    files.extend(gait_figures(output, &r, &ev)?);
    if !quiet {
        eprintln!("wrote {}", file_list(&files));
    }
    Ok(())
}

/// `gaitlab optimize`: the optimal gait; the exit status tells the solver's outcome.
pub fn optimize(
    path: &Option<PathBuf>,
    req: PlanRequest,
    from: Option<&Path>,
    output: &Path,
    quiet: bool,
) -> Result<ExitCode> {
    let r = robot(path)?;
    let req = PlanRequest {
        start: from.map(start_params).transpose()?,
        ..req
    };
    Ok(plan_gait(&r, &req, output, quiet)?.1)
}

/// Plans, writes the gait directory and its figures, prints the report.
pub fn plan_gait(
    r: &Robot,
    req: &PlanRequest,
    output: &Path,
    quiet: bool,
) -> Result<(Plan, ExitCode)> {
    if !quiet {
        eprintln!(
            "planning {} gait, {}, constraint set {}{}",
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
    }
    let plan = plan(r, req, &mut progress::iterations(quiet))?;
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
    if !quiet {
        eprintln!("wrote {}", file_list(&files));
    }
    let code = ExitCode::from(plan.status.exit_code() as u8);
    Ok((plan, code))
}

/// `gaitlab sweep`: optimal gaits at imposed speeds, the table, the figure and the top speed.
pub fn sweep(
    path: &Option<PathBuf>,
    (settings, ts_bounds): (GaitSettings, Option<(f64, f64)>),
    speeds: &str,
    output: &Path,
    quiet: bool,
) -> Result<()> {
    let r = robot(path)?;
    let speeds = parse_speeds(speeds)?;
    let req = PlanRequest {
        settings,
        ts_bounds,
        ..PlanRequest::default()
    };
    if !quiet {
        eprintln!(
            "sweeping {} speeds on {} ({}, constraint set {}, two threads)",
            speeds.len(),
            r.name,
            match ts_bounds {
                Some((a, b)) => format!("T_s free in [{a}, {b}] s"),
                None => format!("T_s = {} s", req.settings.ts),
            },
            req.settings.constraints
        );
    }
    let result = gaitlab::plan::sweep::sweep(&r, &speeds, &req, &|p| {
        if !quiet {
            eprintln!(
                "  v = {:.3} m/s: {} J = {:.4} T_s = {:.3} s ({} iterations, {:.2} s)",
                p.speed, p.status, p.criterion, p.ts, p.iterations, p.seconds
            );
        }
    });
    write_atomic(&output.join("sweep.csv"), result.to_csv().as_bytes())?;
    write_atomic(
        &output.join("sweep.json"),
        serde_json::to_string_pretty(&result)?.as_bytes(),
    )?;
    let (ok, bad): (Vec<_>, Vec<_>) = result.points.iter().partition(|p| p.is_feasible());
    let pts = |v: &[&SweepPoint]| {
        v.iter()
            .filter(|p| p.criterion.is_finite())
            .map(|p| (p.speed, p.criterion))
            .collect::<Vec<_>>()
    };
    let mut files = criterion_vs_speed(
        output,
        &r.name,
        &pts(&ok),
        &bad.iter().map(|p| p.speed).collect::<Vec<_>>(),
    )?;
    if let Some((lo, hi)) = ts_bounds {
        let ts: Vec<(f64, f64)> = ok.iter().map(|p| (p.speed, p.ts)).collect();
        files.extend(ts_vs_speed(output, &r.name, &ts, (lo, hi))?);
    }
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
            "wrote {0}/sweep.csv, {0}/sweep.json, {1} ({2:.1} s)",
            output.display(),
            file_list(&files),
            result.seconds
        );
    }
    Ok(())
}
