//! The report of a scenario: `summary.md` (readable on its own), `summary.json` (stable keys),
//! `timeseries.csv` (the replay, one row per step) and the figures.

use super::floor::{Floors, MetricFloor, Resolution};
use super::run::{ScenarioOutcome, CENTRAL_METRIC};
use crate::io::{write_atomic, WriteError};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The verdict table as text (for the terminal).
pub fn verdict_table(o: &ScenarioOutcome) -> String {
    let mut s = String::new();
    let verdict = if o.passed { "PASS" } else { "FAIL" };
    let expect = if o.as_expected {
        "as expected"
    } else {
        "NOT AS EXPECTED"
    };
    let _ = writeln!(
        s,
        "scenario {}: {verdict} (expected {:?}: {expect})",
        o.name, o.expect
    );
    if o.fell {
        let _ = writeln!(
            s,
            "  fell: {}",
            o.fall_reason.as_deref().unwrap_or("unknown")
        );
    }
    let _ = writeln!(
        s,
        "  half steps completed {}/{}, dt {} s, μ {:.3} (plan needs {:.3})",
        o.half_steps_completed, o.half_steps, o.dt, o.friction, o.plan_friction_ratio
    );
    let _ = writeln!(
        s,
        "  {:<40} {:>12} {:>12}  {}",
        "metric", "value", "tolerance", "verdict"
    );
    for v in &o.verdicts {
        let val = v.value.map_or("—".to_string(), |x| format!("{x:.5}"));
        let _ = writeln!(
            s,
            "  {:<40} {:>12} {:>12.5}  {}",
            v.metric,
            val,
            v.tolerance,
            if v.pass { "pass" } else { "FAIL" }
        );
    }
    if let Some(f) = &o.floors {
        let resolved: Vec<&str> = f
            .metrics
            .iter()
            .filter(|m| m.resolution == Resolution::Resolved)
            .map(|m| m.metric.as_str())
            .collect();
        let _ = writeln!(
            s,
            "  simulator's floor: {} of {} metrics within it; model error resolved above it (> {}× the floor): {}",
            f.metrics.len() - resolved.len(),
            f.metrics.len(),
            f.resolve_factor,
            if resolved.is_empty() { "none".to_string() } else { resolved.join(", ") }
        );
    }
    if let Some(c) = &o.convergence {
        let _ = writeln!(
            s,
            "  time-step convergence of {CENTRAL_METRIC}: {}",
            if c.monotone {
                "shrinks at every halving (pass)"
            } else {
                "does NOT shrink at every halving (FAIL)"
            }
        );
        for r in &c.rows {
            let v = r.value(CENTRAL_METRIC);
            let _ = writeln!(
                s,
                "    dt {:>9.6} s  {}",
                r.dt,
                v.map_or("—".into(), |x| format!("{x:.6}"))
            );
        }
        let _ = writeln!(
            s,
            "    observed order {}; {}",
            c.observed_order.map_or("—".into(), |p| format!("{p:.2}")),
            c.note
        );
        let _ = writeln!(
            s,
            "  impact errors {}: {}",
            if c.impacts_converge {
                "converge (pass)"
            } else {
                "do NOT converge (FAIL)"
            },
            c.impact_note
        );
    }
    if let Some(d) = &o.detection {
        let _ = writeln!(s, "  mass-error detection ({}):", d.link);
        for r in &d.rows {
            let _ = writeln!(
                s,
                "    ×{:<6} {}  {}",
                r.factor,
                if r.detected {
                    "detected"
                } else {
                    "not detected"
                },
                r.failing.join(", ")
            );
        }
        let _ = writeln!(
            s,
            "    smallest detected mass error: {}",
            d.smallest_detected
                .map_or("none".into(), |x| format!("{:.1} %", 100.0 * x))
        );
    }
    if let Some(r) = &o.recovery {
        let _ = writeln!(s, "  push recovery: {}", r.note);
    }
    if let Some(d) = &o.drop_test {
        let _ = writeln!(s, "  drop test: {}", d.summary_line());
    }
    if let Some(t) = &o.sensitivity {
        let (head, rows) = t.table();
        let _ = writeln!(
            s,
            "  detection table (smallest model error caught, first failing metric):"
        );
        let _ = writeln!(
            s,
            "    {:<22} {:<40} {:<40} {}",
            head[0], head[1], head[2], head[3]
        );
        for r in rows {
            let _ = writeln!(s, "    {:<22} {:<40} {:<40} {}", r[0], r[1], r[2], r[3]);
        }
    }
    s
}

fn md_table(o: &ScenarioOutcome) -> String {
    let mut s = String::from("| metric | value | tolerance | verdict |\n|---|---|---|---|\n");
    for v in &o.verdicts {
        let val = v.value.map_or("—".to_string(), |x| format!("{x:.5}"));
        let _ = writeln!(
            s,
            "| `{}` | {val} | {:.5} | {} |",
            v.metric,
            v.tolerance,
            if v.pass { "pass" } else { "**FAIL**" }
        );
    }
    s
}

/// A Markdown table of text cells.
fn cells_table<const N: usize>(head: &[&str; N], rows: &[[String; N]]) -> String {
    let mut s = format!("| {} |\n|{}\n", head.join(" | "), "---|".repeat(N));
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}

/// summary.md.
pub fn summary_markdown(o: &ScenarioOutcome, figures: &[PathBuf]) -> String {
    let mut s = String::new();
    let verdict = if o.passed { "PASS" } else { "FAIL" };
    let _ = writeln!(s, "# Scenario `{}`: {verdict}\n", o.name);
    if !o.description.is_empty() {
        let _ = writeln!(s, "{}\n", o.description.trim());
    }
    let _ = writeln!(
        s,
        "Expected verdict: {:?} — {}.\n",
        o.expect,
        if o.as_expected {
            "as expected"
        } else {
            "**not as expected**"
        }
    );
    let _ = writeln!(s, "* robot: {}; gait: {}", o.robot, o.gait);
    let _ = writeln!(s, "* simulator: dt = {} s, ground friction μ = {:.3} (the plan needs {:.3}), {} half steps requested, {} completed", o.dt, o.friction, o.plan_friction_ratio, o.half_steps, o.half_steps_completed);
    if o.fell {
        let _ = writeln!(
            s,
            "* **the robot fell**: {}",
            o.fall_reason.as_deref().unwrap_or("unknown")
        );
    }
    let _ = writeln!(
        s,
        "\n## Verdicts\n\nTolerances from: {}.\n\n{}",
        o.tolerances_from,
        md_table(o)
    );
    if let Some(h) = &o.calibrate_hint {
        let _ = writeln!(s, "**Not judged:** {h}.\n");
    }
    if let Some(f) = &o.floors {
        let _ = writeln!(s, "## The simulator's floor\n\n{}", floor_table_md(f));
    }
    let _ = writeln!(s, "## All metrics\n\nModel on the simulated motion (no prefix), the same with the measured stance-foot motion (`mb_`), and the plan against the simulation (`plan_`).\n");
    let _ = writeln!(s, "| metric | value |\n|---|---|");
    for (k, v) in &o.metrics {
        let _ = writeln!(
            s,
            "| `{k}` | {} |",
            v.map_or("—".into(), |x| format!("{x:.6}"))
        );
    }
    if let Some(c) = &o.convergence {
        let keys = [
            CENTRAL_METRIC,
            "mb_cop_rms_mm",
            "normal_force_rms_frac_weight",
            "stance_tilt_max_deg",
            "impact_velocity_jump_rel_err",
            "impact_impulse_rel_err",
            "impact_impulse_moment_err_mm",
        ];
        let _ = writeln!(s, "\n## Time-step convergence\n\nThe impact columns marked *fixed* are the same replay at a fixed step (`impact_dt = dt`), the others take the fine step inside the impact windows.\n");
        let fixed = super::run::IMPACT_METRICS;
        let _ = writeln!(
            s,
            "| dt (s) | {} | {} |\n|---|{}",
            keys.map(|k| format!("`{k}`")).join(" | "),
            fixed.map(|k| format!("`{k}` fixed")).join(" | "),
            "---|".repeat(keys.len() + fixed.len())
        );
        for r in &c.rows {
            let cells: Vec<String> = keys
                .iter()
                .map(|k| r.value(k).map_or("—".into(), |x| format!("{x:.6}")))
                .collect();
            let fixed_cells: Vec<String> = fixed
                .iter()
                .map(|k| {
                    r.fixed_step
                        .as_ref()
                        .unwrap_or(&r.metrics)
                        .get(*k)
                        .copied()
                        .flatten()
                        .map_or("—".into(), |x| format!("{x:.6}"))
                })
                .collect();
            let _ = writeln!(
                s,
                "| {} | {} | {} |",
                r.dt,
                cells.join(" | "),
                fixed_cells.join(" | ")
            );
        }
        let _ = writeln!(
            s,
            "\nObserved order {} (least-squares slope of log error against log dt); {}.",
            c.observed_order.map_or("—".into(), |p| format!("{p:.2}")),
            c.note
        );
        let _ = writeln!(
            s,
            "Impact errors {}: {}.",
            if c.impacts_converge {
                "converge"
            } else {
                "do not converge"
            },
            c.impact_note
        );
    }
    if let Some(d) = &o.detection {
        let _ = writeln!(s, "\n## Smallest detectable mass error ({})\n\n| mass factor | detected | failing metrics |\n|---|---|---|", d.link);
        for r in &d.rows {
            let _ = writeln!(
                s,
                "| {} | {} | {} |",
                r.factor,
                if r.detected { "yes" } else { "no" },
                r.failing.join(", ")
            );
        }
        let _ = writeln!(
            s,
            "\nSmallest detected: {}.",
            d.smallest_detected
                .map_or("none of the factors tried".into(), |x| format!(
                    "{:.1} %",
                    100.0 * x
                ))
        );
    }
    if let Some(r) = &o.recovery {
        let per: Vec<String> = r
            .tracking_rms_per_half_step
            .iter()
            .map(|x| format!("{:.2}", x * 1e3))
            .collect();
        let _ = writeln!(
            s,
            "\n## Push recovery\n\nRMS tracking error per half step (mrad): {}.\n\n{}.",
            per.join(", "),
            r.note
        );
    }
    if let Some(t) = &o.sensitivity {
        let (head, rows) = t.table();
        let _ = write!(
            s,
            "\n## Detection table\n\n{}\n\n{}",
            super::sensitivity::TABLE_NOTE,
            cells_table(&head, &rows)
        );
    }
    if let Some(d) = &o.drop_test {
        let (head, rows) = d.table();
        let _ = write!(
            s,
            "\n## Drop test\n\n{}.\n\n{}",
            d.summary_line(),
            cells_table(&head, &rows)
        );
    }
    if !figures.is_empty() {
        let _ = writeln!(s, "\n## Figures\n");
        for f in figures
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "png"))
        {
            let name = f.file_name().unwrap_or_default().to_string_lossy();
            let _ = writeln!(s, "![{name}]({name})\n");
        }
    }
    s
}

/// Formats a metric value with its table unit (3 significant digits).
pub fn fmt_value(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 0.01 && x.abs() < 1e4 {
        let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.2e}")
    }
}

/// What the floor says about a metric's model error, in words, the numbers multiplied by
/// `scale` (the display scale of the text around it: 100 for a percentage, 1 in tables).
pub fn resolution_text(m: &MetricFloor, scale: f64) -> String {
    use super::metric_table::{info, Group};
    // Who is off: the model, the plan, or (a consistency check) the measurement itself.
    let who = match info(&m.metric).map(|i| i.group) {
        Some(Group::Plan) => "the plan",
        Some(Group::Measurement) => "the measurement's consistency check",
        _ => "the model",
    };
    match m.resolution {
        Resolution::Resolved => format!(
            "resolved: {who} is off by {} (floor {})",
            fmt_value(scale * m.value),
            fmt_value(scale * m.floor)
        ),
        Resolution::WithinFloor => format!("within the floor ({})", fmt_value(scale * m.floor)),
    }
}

/// The floor table (Markdown): per metric its value, the extrapolated value at a zero step,
/// the observed order, the contact variants' changes, the floor and the verdict on the model's
/// error (see [`super::floor`]).
pub fn floor_table_md(f: &Floors) -> String {
    let mut s = format!(
        "Extra replays: {}. Floor = max(|value − extrapolated|, |value − value with the contact varied|); the model's error is *resolved* when the value exceeds {} floors (`src/validate/floor.rs`).\n\n",
        f.jobs.join(", "),
        f.resolve_factor
    );
    s += "| metric | unit | value | refined (dt/2, dt/4) | order | extrapolated | contact ×2 (freq, ζ) | floor | model's error |\n|---|---|---|---|---|---|---|---|---|\n";
    for m in &f.metrics {
        let unit = super::metric_table::info(&m.metric).map_or("", |i| i.unit);
        let refined: Vec<String> = m.refined.iter().skip(1).map(|r| fmt_value(r.1)).collect();
        let contact: Vec<String> = m.contact.iter().map(|c| fmt_value(c.1)).collect();
        let _ = writeln!(
            s,
            "| `{}` | {unit} | {} | {} | {} | {} | {} | {} | {} |",
            m.metric,
            fmt_value(m.value),
            refined.join(", "),
            m.observed_order.map_or("—".into(), |p| format!("{p:.2}")),
            m.extrapolated.map_or("—".into(), fmt_value),
            contact.join(", "),
            fmt_value(m.floor),
            resolution_text(m, 1.0)
        );
    }
    s
}

/// Writes the report directory; returns the files written.
pub fn write_report(dir: &Path, o: &ScenarioOutcome) -> Result<Vec<PathBuf>, WriteError> {
    let mut files = Vec::new();
    if let Some(r) = &o.replay {
        let p = dir.join("timeseries.csv");
        write_atomic(&p, r.timeseries_csv().as_bytes())?;
        files.push(p);
    }
    let figures = super::figures::scenario_figures(dir, o)?;
    let json = serde_json::to_string_pretty(o).expect("outcome serialises");
    let p = dir.join("summary.json");
    write_atomic(&p, (json + "\n").as_bytes())?;
    files.push(p);
    let p = dir.join("summary.md");
    write_atomic(&p, summary_markdown(o, &figures).as_bytes())?;
    files.push(p);
    files.extend(figures);
    Ok(files)
}
