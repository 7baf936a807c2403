//! Figures of a scenario: simulated against predicted normal force and moments, CoP paths in
//! the sole (simulated and planned), impact velocity jumps per joint, tracking error, and the
//! time-step convergence on log axes.

use super::run::{Convergence, ScenarioOutcome, CENTRAL_METRIC};
use super::{ImpactComparison, Validation};
use crate::io::WriteError;
use crate::model::{Robot, NJ};
use crate::plan::reference::PlannedGait;
use crate::plot::{save, save_grid, Figure, PlotError};
use std::path::{Path, PathBuf};

/// The sole outline (z, y) in mm, for CoP plots with z (forward) along the horizontal axis.
pub fn sole_outline_mm(robot: &Robot) -> Vec<(f64, f64)> {
    robot
        .foot
        .corners()
        .iter()
        .map(|[y, z]| (z * 1e3, y * 1e3))
        .collect()
}

fn to_write_error(dir: &Path, e: PlotError) -> WriteError {
    WriteError {
        path: dir.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// Writes the figures of `o` into `dir`.
pub fn scenario_figures(dir: &Path, o: &ScenarioOutcome) -> Result<Vec<PathBuf>, WriteError> {
    figures(dir, o).map_err(|e| to_write_error(dir, e))
}

fn figures(dir: &Path, o: &ScenarioOutcome) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = Vec::new();
    if let Some(d) = &o.drop_test {
        files.extend(save(&drop_landings(o, d), &dir.join("drop_landings"))?);
    }
    let Some(r) = &o.replay else { return Ok(files) };
    let s = Series::of(r);
    files.extend(save(&normal_force(o, &s), &dir.join("normal_force"))?);
    files.extend(save_grid(
        &moments(&s),
        1,
        &format!("{}: stance-foot moments, simulated vs predicted", o.name),
        &dir.join("moments"),
    )?);
    if let Some(g) = &o.planned {
        files.extend(save(&cop_paths(o, &s, g), &dir.join("cop_paths"))?);
    }
    if let Some(imp) = r.comparison.impacts.first() {
        files.extend(save(
            &impact_jumps(o, imp),
            &dir.join("impact_velocity_jumps"),
        )?);
    }
    files.extend(save(&tracking(o, &s), &dir.join("tracking_error"))?);
    if let Some(c) = &o.convergence {
        files.extend(save(&convergence(o, c), &dir.join("convergence"))?);
    }
    Ok(files)
}

/// The time series the figures draw, over the compared steps.
struct Series {
    t: Vec<f64>,
    sim_fx: Vec<f64>,
    pred_fx: Vec<f64>,
    plan_fx: Vec<f64>,
    sim_m: [Vec<f64>; 3],
    pred_m: [Vec<f64>; 3],
    /// (z, y) in mm.
    cop_sim: Vec<(f64, f64)>,
    cop_plan: Vec<(f64, f64)>,
    /// (t, RMS tracking error in mrad) at every step.
    track: Vec<(f64, f64)>,
    /// Touchdown times.
    tds: Vec<f64>,
}

impl Series {
    fn of(r: &Validation) -> Series {
        let w = r.replay.weight;
        let mut s = Series {
            t: Vec::new(),
            sim_fx: Vec::new(),
            pred_fx: Vec::new(),
            plan_fx: Vec::new(),
            sim_m: Default::default(),
            pred_m: Default::default(),
            cop_sim: Vec::new(),
            cop_plan: Vec::new(),
            track: Vec::new(),
            tds: Vec::new(),
        };
        for (rec, st) in r.replay.records.iter().zip(&r.comparison.steps) {
            let err = (0..NJ)
                .map(|j| (st.view.q[j] - st.view.q_ref[j]).powi(2))
                .sum::<f64>()
                / NJ as f64;
            s.track.push((rec.t, err.sqrt() * 1e3));
            if !st.included {
                continue;
            }
            let (Some(m), Some(p)) = (&st.measured, &st.predicted) else {
                continue;
            };
            s.t.push(rec.t);
            s.sim_fx.push(m.stance.force.x / w);
            s.pred_fx.push(p.reaction.force.x / w);
            s.plan_fx.push(st.plan.force.x / w);
            for k in 0..3 {
                s.sim_m[k].push(m.stance.moment[k]);
                s.pred_m[k].push(p.reaction.moment[k]);
            }
            if let Some((y, z)) = m.stance_cop.filter(|_| m.stance.force.x > 0.05 * w) {
                s.cop_sim.push((z * 1e3, y * 1e3));
            }
            let (y, z) = st.plan.cop();
            s.cop_plan.push((z * 1e3, y * 1e3));
        }
        s.tds = r
            .replay
            .touchdowns
            .iter()
            .filter_map(|td| r.replay.records.get(td.record).map(|x| x.t))
            .collect();
        s
    }
}

/// Stance normal force: simulated, the model on the simulated motion, the plan.
fn normal_force(o: &ScenarioOutcome, s: &Series) -> Figure {
    let mut fig = Figure::new(
        format!(
            "{}: stance normal force, simulated vs model on the simulated motion",
            o.name
        ),
        "t (s)",
        "F_x / m·g",
    )
    .line("simulated (rapier)", s.t.clone(), s.sim_fx.clone())
    .dashed(
        "model on simulated motion (Newton–Euler)",
        s.t.clone(),
        s.pred_fx.clone(),
    )
    .dashed("plan", s.t.clone(), s.plan_fx.clone());
    for td in &s.tds {
        fig = fig.vline(*td, "touchdown");
    }
    fig
}

/// The three stance moments about R0, simulated and predicted.
fn moments(s: &Series) -> Vec<Figure> {
    let names = ["M_x (about the vertical)", "M_y", "M_z"];
    (0..3)
        .map(|k| {
            Figure::new(
                format!("stance moment {} about R0", names[k]),
                "t (s)",
                "N·m",
            )
            .line("simulated", s.t.clone(), s.sim_m[k].clone())
            .dashed(
                "model on simulated motion",
                s.t.clone(),
                s.pred_m[k].clone(),
            )
        })
        .collect()
}

/// CoP paths in the stance sole, simulated and planned.
fn cop_paths(o: &ScenarioOutcome, s: &Series, g: &PlannedGait) -> Figure {
    Figure::new(
        format!(
            "{}: CoP in the stance sole (all half steps, model frame)",
            o.name
        ),
        "z, forward (mm)",
        "y, outward (mm)",
    )
    .points(
        "simulated",
        s.cop_sim.iter().map(|p| p.0).collect::<Vec<_>>(),
        s.cop_sim.iter().map(|p| p.1).collect::<Vec<_>>(),
    )
    .line(
        "planned",
        s.cop_plan.iter().map(|p| p.0).collect::<Vec<_>>(),
        s.cop_plan.iter().map(|p| p.1).collect::<Vec<_>>(),
    )
    .polygon(sole_outline_mm(&g.robot), "sole")
    .equal_aspect()
}

/// Joint velocity jumps at the first touchdown: simulated and the impact map.
fn impact_jumps(o: &ScenarioOutcome, imp: &ImpactComparison) -> Figure {
    let joints: Vec<f64> = (1..=NJ).map(|j| j as f64).collect();
    let m = &imp.measured;
    let sim: Vec<f64> = (0..NJ).map(|j| m.dq_plus[j] - m.dq_minus[j]).collect();
    let mut fig = Figure::new(
        format!("{}: joint velocity jump at the first touchdown", o.name),
        "joint",
        "Δq̇ (rad/s)",
    )
    .points("simulated (over the impact window)", joints.clone(), sim);
    if let Some(pred) = imp.predicted.map(|p| p.dq_plus) {
        fig = fig.points(
            "impact map (eq. 11–13) on the simulated pre-impact state",
            joints,
            (0..NJ).map(|j| pred[j] - m.dq_minus[j]).collect::<Vec<_>>(),
        );
    }
    fig
}

/// The drop test's landings: each one's joint-jump error against how much of its landing speed
/// the simulated foot kept after the impact, for the map given the foot's exit (what the verdict
/// judges) and the map with the foot at rest (eq. 13), and the verdict's tolerance.
fn drop_landings(o: &ScenarioOutcome, d: &super::drop::DropTest) -> Figure {
    let pct = |f: fn(&super::drop::DropRow) -> Option<f64>| -> (Vec<f64>, Vec<f64>) {
        d.rows
            .iter()
            .filter_map(|r| Some((100.0 * r.residual_speed_frac?, 100.0 * f(r)?)))
            .unzip()
    };
    let (xg, yg) = pct(|r| r.velocity_jump_rel_err);
    let (xr, yr) = pct(|r| r.velocity_jump_rel_err_stopped);
    // Room above the highest landing for the legend (top right).
    let top = yg.iter().chain(&yr).fold(0.0f64, |m, &y| m.max(y)) * 1.35;
    let mut fig = Figure::new(
        format!("{}: the landings' joint-jump errors", o.name),
        "landing foot's speed after the impact (% of its landing speed)",
        "joint-velocity jump error (%)",
    )
    .points("impact map given the foot's exit (eq. 11)", xg, yg)
    .points("impact map with the foot at rest (eq. 13)", xr, yr);
    if top > 0.0 {
        fig = fig.y_range(0.0, top);
    }
    if let Some(v) = o
        .verdicts
        .iter()
        .find(|v| v.metric == "drop_velocity_jump_rel_err")
    {
        fig = fig.hline(100.0 * v.tolerance, "tolerance (worst landing)");
    }
    fig
}

/// RMS joint tracking error against time.
fn tracking(o: &ScenarioOutcome, s: &Series) -> Figure {
    let mut fig = Figure::new(
        format!("{}: joint tracking error", o.name),
        "t (s)",
        "RMS |q − q_ref| over the joints (mrad)",
    )
    .line(
        "tracking error",
        s.track.iter().map(|p| p.0).collect::<Vec<_>>(),
        s.track.iter().map(|p| p.1).collect::<Vec<_>>(),
    );
    for td in &s.tds {
        fig = fig.vline(*td, "touchdown");
    }
    fig
}

/// The convergence study on log–log axes, with a first-order reference slope.
fn convergence(o: &ScenarioOutcome, c: &Convergence) -> Figure {
    let mut fig = Figure::new(
        format!("{}: model error against time step", o.name),
        "dt (s)",
        "error (fraction of the weight, or relative)",
    )
    .log_log();
    let labels = [
        (CENTRAL_METRIC, "normal force RMS, measured foot motion"),
        (
            "normal_force_rms_frac_weight",
            "normal force RMS, rigid foot",
        ),
        ("impact_velocity_jump_rel_err", "impact velocity jump"),
        ("impact_impulse_rel_err", "impact impulse"),
    ];
    for (key, label) in labels {
        let pts: Vec<(f64, f64)> = c
            .rows
            .iter()
            .filter_map(|r| r.value(key).map(|v| (r.dt, v)))
            .collect();
        if !pts.is_empty() {
            fig = fig.line_points(
                label,
                pts.iter().map(|p| p.0).collect::<Vec<_>>(),
                pts.iter().map(|p| p.1).collect::<Vec<_>>(),
            );
        }
    }
    // A first-order slope through the central metric's finest point, for reference.
    if let Some((dt0, e0)) = c
        .rows
        .iter()
        .filter_map(|r| r.value(CENTRAL_METRIC).map(|v| (r.dt, v)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
    {
        let dts: Vec<f64> = c.rows.iter().map(|r| r.dt).collect();
        fig = fig.dashed(
            "first order (∝ dt)",
            dts.clone(),
            dts.iter().map(|d| e0 * d / dt0).collect::<Vec<_>>(),
        );
    }
    fig
}
