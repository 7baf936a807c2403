//! A study's figures (PNG + SVG): a grid of one variable as lines of J, d and v against it
//! (infeasible final iterates and falls marked); a grid of two as heat maps with the infeasible
//! points marked; one at a time as a line per variable of the relative change of d, v and J; a
//! sampled study as the failure and fall rates against each input, binned.

use super::apply::Value;
use super::points::Design;
use super::run_point::PointResult;
use super::table::StudyOutput;
use crate::plot::{save, save_grid, Figure, LineStyle, PlotError, Series};
use std::path::{Path, PathBuf};

/// An output of a plan, for the figures.
struct Output {
    key: &'static str,
    label: &'static str,
    get: fn(&PointResult) -> Option<f64>,
}

const OUTPUTS: [Output; 3] = [
    Output {
        key: "criterion",
        label: "J (N²·m·s)",
        get: |p| p.plan.as_ref().and_then(|o| o.criterion),
    },
    Output {
        key: "step_length",
        label: "d (m)",
        get: |p| p.plan.as_ref().and_then(|o| o.step_length),
    },
    Output {
        key: "speed",
        label: "v (m/s)",
        get: |p| p.plan.as_ref().and_then(|o| o.speed),
    },
];

const HALF_STEPS: Output = Output {
    key: "half_steps",
    label: "half steps walked",
    get: |p| p.replay.as_ref().map(|r| r.half_steps_completed as f64),
};

/// Writes the study's figures into `dir`; returns the files written. A study with nothing to
/// draw (no feasible point, a grid of three or more variables) writes none.
pub fn write(o: &StudyOutput, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let has_plans = o.points.iter().any(|p| p.plan.is_some());
    let r = match (o.design, o.variables.len()) {
        (Design::Grid, 1) if has_plans => line_1d(o, dir),
        (Design::Grid, 2) => heat_maps(o, dir),
        (Design::OneAtATime, _) if has_plans => one_at_a_time(o, dir),
        (Design::Random, _) => rates(o, dir),
        _ => Ok(Vec::new()),
    };
    match r {
        Err(PlotError::EmptyData(_)) => Ok(Vec::new()),
        other => other,
    }
}

fn x_of(p: &PointResult, i: usize) -> Option<f64> {
    p.values.get(i).and_then(Value::num)
}

fn line_1d(o: &StudyOutput, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let var = &o.variables[0];
    let replayed = o.points.iter().any(|p| p.replay.is_some());
    let mut figs: Vec<Figure> = Vec::new();
    for out in OUTPUTS.iter().chain(replayed.then_some(&HALF_STEPS)) {
        let pick = |keep: &dyn Fn(&PointResult) -> bool| -> (Vec<f64>, Vec<f64>) {
            o.points
                .iter()
                .filter(|p| keep(p))
                .filter_map(|p| Some((x_of(p, 0)?, (out.get)(p)?)))
                .unzip()
        };
        let (fx, fy) = pick(&|p| p.feasible());
        let (ix, iy) = pick(&|p| !p.feasible());
        let (dx, dy) = pick(&|p| p.replay.as_ref().is_some_and(|r| r.fell));
        let mut fig = Figure::new(out.label, axis_label(var), out.label)
            .series(Series::new("feasible", fx, fy, LineStyle::SolidWithPoints).with_color(0));
        if !ix.is_empty() {
            fig = fig.series(
                Series::new("infeasible (final iterate)", ix, iy, LineStyle::Points).with_color(3),
            );
        }
        if !dx.is_empty() {
            fig =
                fig.series(Series::new("fell in rapier", dx, dy, LineStyle::Points).with_color(1));
        }
        figs.push(fig);
    }
    let cols = if figs.len() == 4 { 2 } else { 3 };
    save_grid(
        &figs,
        cols,
        &format!("{}: the optimum against {}", o.name, var.name),
        &dir.join("study"),
    )
}

/// The sorted distinct numeric values of variable `i`, and the cell edges around them.
/// The sorted distinct values of variable `i` and the edges of their heat-map cells, in axis
/// units: the values themselves when evenly spaced, their ranks otherwise (then the third item
/// holds the category labels), so that every cell is wide enough for its text.
fn edges(o: &StudyOutput, i: usize) -> (Vec<f64>, Vec<f64>, Vec<String>) {
    let mut xs: Vec<f64> = o.points.iter().filter_map(|p| x_of(p, i)).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let gaps: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
    let even = gaps
        .iter()
        .all(|g| (g - gaps[0]).abs() <= 1e-6 * gaps[0].abs());
    if !even {
        let e = (0..=xs.len()).map(|k| k as f64 - 0.5).collect();
        let labels = xs.iter().map(|x| format!("{x}")).collect();
        return (xs, e, labels);
    }
    let mut e = Vec::with_capacity(xs.len() + 1);
    for k in 0..=xs.len() {
        let v = match (k.checked_sub(1).map(|j| xs[j]), xs.get(k)) {
            (Some(a), Some(b)) => 0.5 * (a + b),
            (None, Some(b)) => b - 0.5 * xs.get(1).map_or(1.0, |c| c - b),
            (Some(a), None) => a + 0.5 * k.checked_sub(2).map_or(1.0, |j| a - xs[j]),
            (None, None) => 0.0,
        };
        e.push(v);
    }
    (xs, e, Vec::new())
}

fn heat_maps(o: &StudyOutput, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let (vx, vy) = (&o.variables[0], &o.variables[1]);
    let (xs, ex, cx) = edges(o, 0);
    let (ys, ey, cy) = edges(o, 1);
    if xs.is_empty() || ys.is_empty() {
        return Ok(Vec::new());
    }
    let replayed = o.points.iter().any(|p| p.replay.is_some());
    let mut files = Vec::new();
    for out in OUTPUTS.iter().chain(replayed.then_some(&HALF_STEPS)) {
        let mut fig = Figure::new(
            format!(
                "{}: {} (× infeasible{})",
                o.name,
                out.label,
                if replayed { ", F fell" } else { "" }
            ),
            axis_label(vx),
            axis_label(vy),
        )
        .x_range(ex[0], ex[xs.len()])
        .y_range(ey[0], ey[ys.len()])
        .x_categories(cx.clone())
        .y_categories(cy.clone())
        .color_label(out.label);
        for p in &o.points {
            let (Some(x), Some(y)) = (x_of(p, 0), x_of(p, 1)) else {
                continue;
            };
            let (Some(i), Some(j)) = (
                xs.iter().position(|v| *v == x),
                ys.iter().position(|v| *v == y),
            ) else {
                continue;
            };
            let fell = p.replay.as_ref().is_some_and(|r| r.fell);
            let value = if p.feasible() || out.key == HALF_STEPS.key {
                (out.get)(p)
            } else {
                None
            };
            let text = match (p.feasible(), value) {
                (false, _) => "×".to_string(),
                (true, Some(v)) if out.key == HALF_STEPS.key => {
                    format!("{v:.0}{}", if fell { " F" } else { "" })
                }
                (true, Some(v)) => format!("{}{}", short(v), if fell { " F" } else { "" }),
                (true, None) => String::new(),
            };
            fig = fig.cell((ex[i], ex[i + 1]), (ey[j], ey[j + 1]), value, text);
        }
        files.extend(save(&fig, &dir.join(format!("heat_{}", out.key)))?);
    }
    Ok(files)
}

/// Three significant digits.
fn short(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let d = (2.0 - v.abs().log10().floor()).clamp(0.0, 6.0) as usize;
    format!("{v:.d$}")
}

fn one_at_a_time(o: &StudyOutput, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = Vec::new();
    let labels = [("step_length", "d"), ("speed", "v"), ("criterion", "J")];
    for (key, sym) in labels {
        let mut fig = Figure::new(
            format!(
                "{}: change of {sym} with each value (one at a time)",
                o.name
            ),
            "change of the value (%)",
            format!("change of {sym} (%)"),
        )
        .hline(0.0, "");
        let (mut lo, mut hi) = (0.0f64, 0.0f64);
        for (n, r) in o.summary.ranking.iter().enumerate() {
            let Some(vi) = o.variables.iter().position(|v| v.name == r.variable) else {
                continue;
            };
            let base = o.variables[vi].base.as_ref().and_then(Value::num);
            if base.is_none_or(|b| b == 0.0) {
                continue; // no relative change of a zero (the table has it)
            }
            let mut pts: Vec<(f64, f64)> = vec![(0.0, 0.0)];
            for row in r.rows.iter().filter(|row| row.feasible) {
                let (Some(x), Some(b)) = (row.value.num(), base) else {
                    continue;
                };
                let y = match key {
                    "step_length" => row.step_length_change,
                    "speed" => row.speed_change,
                    _ => row.criterion_change,
                };
                if let Some(y) = y {
                    pts.push((100.0 * (x / b - 1.0), 100.0 * y));
                }
            }
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (x, y): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
            let style = if n < 10 {
                LineStyle::SolidWithPoints
            } else {
                LineStyle::Dashed
            };
            lo = x.iter().copied().fold(lo, f64::min);
            hi = x.iter().copied().fold(hi, f64::max);
            fig = fig.series(Series::new(r.variable.as_str(), x, y, style).with_color(n));
        }
        // Room on the right for the legend.
        if hi > lo {
            fig = fig.x_range(lo - 0.05 * (hi - lo), hi + 0.9 * (hi - lo));
        }
        files.extend(save(&fig, &dir.join(format!("one_at_a_time_{key}")))?);
    }
    Ok(files)
}

fn rates(o: &StudyOutput, dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let replayed = o.summary.replayed > 0;
    let figs: Vec<Figure> = o
        .summary
        .rates
        .iter()
        .map(|c| {
            let mid: Vec<f64> = c.bins.iter().map(|b| 0.5 * (b.lo + b.hi)).collect();
            let rate = |k: fn(&super::summary::Bin) -> usize| -> Vec<f64> {
                c.bins
                    .iter()
                    .map(|b| {
                        if b.count > 0 {
                            k(b) as f64 / b.count as f64
                        } else {
                            f64::NAN
                        }
                    })
                    .collect()
            };
            let label = o
                .variables
                .iter()
                .find(|v| v.name == c.variable)
                .map_or(c.variable.clone(), axis_label);
            let mut fig = Figure::new(c.variable.as_str(), label, "rate").y_range(-0.02, 1.02);
            let same = c.bins.iter().all(|b| b.failed == b.fell);
            if !(replayed && same) {
                fig = fig.series(
                    Series::new(
                        "failed",
                        mid.clone(),
                        rate(|b| b.failed),
                        LineStyle::SolidWithPoints,
                    )
                    .with_color(3),
                );
            }
            if replayed {
                fig = fig.series(
                    Series::new("fell", mid, rate(|b| b.fell), LineStyle::SolidWithPoints)
                        .with_color(0),
                );
            }
            fig
        })
        .collect();
    if figs.is_empty() {
        return Ok(Vec::new());
    }
    let title = format!(
        "{}: {} rate against each input ({} samples, {} bins)",
        o.name,
        if replayed {
            "failure and fall"
        } else {
            "failure"
        },
        o.points.len(),
        super::summary::RATE_BINS
    );
    save_grid(&figs, figs.len().min(3), &title, &dir.join("rates"))
}

/// A variable's axis label: its name, and "× base" for a factor or the unit of its paths.
fn axis_label(v: &super::table::VariableInfo) -> String {
    if v.kind == super::apply::Kind::Scale {
        return format!("{} (× base)", v.name);
    }
    let p = v.paths.first().map_or("", String::as_str);
    let last = p.rsplit('.').next().unwrap_or("");
    let last = last.split('[').next().unwrap_or("");
    let unit = match (p.split('.').next().unwrap_or(""), last) {
        ("foot", _) | ("joint" | "frame13", "r" | "d") => "m",
        ("link", "mass") => "kg",
        ("link", "com") => "m",
        ("link", "inertia") => "kg·m²",
        (_, "dq_max") => "rad/s",
        (_, "tau_max") => "N·m",
        (_, "q_min" | "q_max" | "alpha" | "theta_offset") => "rad",
        ("gait", "ts") | ("sim", "dt") => "s",
        ("gait", "speed") => "m/s",
        ("gait", "foot_gap" | "leg_gap") => "m",
        ("sim", "kp") => "N·m/rad",
        ("sim", "kd") => "N·m·s/rad",
        ("perturbation", _) => "rad/s",
        ("gravity", _) => "m/s²",
        _ => "",
    };
    if unit.is_empty() || v.name.contains('(') {
        v.name.clone()
    } else {
        format!("{} ({unit})", v.name)
    }
}
