//! What a scenario's outcome says, as one [`Document`] for its three readers: the terminal
//! ([`terminal_summary`]), `summary.md` ([`summary_markdown`]) and the scenario's page
//! ([`super::scenario_page`]); and the scenario's report directory ([`write_report`]:
//! `timeseries.csv`, `summary.json`, `summary.md`, the figures).

use super::document::{Block, Cell, Document, Figure, Inline};
use crate::io::{write_atomic, WriteError};
use crate::validate::floor::{Floors, MetricFloor, Resolution};
use crate::validate::metric_table::{info, Group};
use crate::validate::run::{ScenarioOutcome, CENTRAL_METRIC, IMPACT_METRICS};
use std::path::{Path, PathBuf};

/// How much of the outcome a document holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// The terminal's: the verdicts and a line or a short table per study.
    Brief,
    /// `summary.md`'s and the page's: every table, every metric, the figures.
    Full,
}

/// The convergence table's columns (the central metric first).
const CONVERGENCE_KEYS: [&str; 8] = [
    CENTRAL_METRIC,
    "mb_momentum_force_rms_frac_weight",
    "mb_cop_rms_mm",
    "normal_force_rms_frac_weight",
    "stance_tilt_max_deg",
    "impact_velocity_jump_rel_err",
    "impact_impulse_rel_err",
    "impact_impulse_moment_err_mm",
];

/// " (WHAT 0.527)": the friction ratio the plan needs, when the gait was planned.
fn plan_needs(o: &ScenarioOutcome, what: &str) -> String {
    o.plan_friction_ratio
        .map_or(String::new(), |r| format!(" ({what} {r:.3})"))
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

fn pass_fail(pass: bool) -> Inline {
    Inline::new().mark(pass, if pass { "pass" } else { "FAIL" })
}

/// The scenario's document. `figures` are shown in the full one (the terminal has none).
pub fn scenario_document(o: &ScenarioOutcome, figures: Vec<Figure>, detail: Detail) -> Document {
    let verdict = if o.passed { "PASS" } else { "FAIL" };
    let mut d = Document::default();
    let full = detail == Detail::Full;
    if full {
        d.title = Inline::new()
            .text("Scenario ")
            .code(&o.name)
            .text(format!(": {verdict}"));
        if !o.description.is_empty() {
            d.push(Block::Lead(o.description.trim().into()));
        }
        d.push(Block::Para(
            Inline::new()
                .text(format!("Expected verdict: {:?} — ", o.expect))
                .mark(
                    o.as_expected,
                    if o.as_expected {
                        "as expected"
                    } else {
                        "not as expected"
                    },
                )
                .text("."),
        ));
        let mut facts = vec![
            format!("robot: {}; gait: {}", o.robot, o.gait).into(),
            format!(
                "simulator: dt = {} s, ground friction μ = {:.3}{}, {}",
                o.dt,
                o.friction,
                plan_needs(o, "the plan needs"),
                match &o.drop_test {
                    Some(t) => format!(
                        "{} landings dropped, {} measured",
                        t.rows.len(),
                        t.measured()
                    ),
                    None => format!(
                        "{} half steps requested, {} completed",
                        o.half_steps, o.half_steps_completed
                    ),
                }
            )
            .into(),
        ];
        if o.fell {
            facts.push(Inline::new().mark(false, "the robot fell").text(format!(
                ": {}",
                o.fall_reason.as_deref().unwrap_or("unknown")
            )));
        }
        d.push(Block::List(facts));
        d.push(Block::Heading("Verdicts".into()));
        d.push(Block::Para(
            format!("Tolerances from: {}.", o.tolerances_from).into(),
        ));
    } else {
        d.title = Inline::new()
            .text(format!(
                "scenario {}: {verdict} (expected {:?}: ",
                o.name, o.expect
            ))
            .mark(
                o.as_expected,
                if o.as_expected {
                    "as expected"
                } else {
                    "NOT AS EXPECTED"
                },
            )
            .text(")");
        if o.fell {
            d.push(Block::Para(
                format!("fell: {}", o.fall_reason.as_deref().unwrap_or("unknown")).into(),
            ));
        }
        d.push(Block::Para(
            format!(
                "{} {}, dt {} s, μ {:.3}{}",
                run_count(o).1,
                run_count(o).0,
                o.dt,
                o.friction,
                plan_needs(o, "plan needs")
            )
            .into(),
        ));
    }
    let verdicts = o
        .verdicts
        .iter()
        .map(|v| {
            vec![
                Inline::new().code(&v.metric).into(),
                Cell::Num(v.value, 5),
                Cell::Num(Some(v.tolerance), 5),
                pass_fail(v.pass).into(),
            ]
        })
        .collect();
    d.push(Block::table(
        &["metric", "value", "tolerance", "verdict"],
        verdicts,
    ));
    if let Some(h) = o.calibrate_hint.as_ref().filter(|_| full) {
        d.push(Block::Para(
            Inline::new()
                .mark(false, "Not judged:")
                .text(format!(" {h}.")),
        ));
    }
    if let Some(f) = &o.floors {
        floor_blocks(&mut d, f, detail);
    }
    if full {
        d.push(Block::Heading("All metrics".into()));
        // A walk has no drop metric and a drop test no walk metric: each lists its own kind
        // (summary.json keeps every key).
        let drop = o.drop_test.is_some();
        let rows: Vec<_> = o
            .metrics
            .iter()
            .filter(|(k, _)| info(k).is_none_or(|m| (m.group == Group::Drop) == drop))
            .map(|(k, v)| vec![Inline::new().code(k).into(), Cell::Num(*v, 6)])
            .collect();
        let lead = if drop {
            Inline::new().text("Each landing's measured jumps and impulse against the impact map at its pre-impact state given the landing foot's measured exit (eq. 11; the per-state table also gives the foot's speed after the impact and the error with the foot at rest, eq. 13): the worst and the median landing.")
        } else {
            Inline::new()
                .text("Model on the simulated motion (no prefix), the same with the measured stance-foot motion (")
                .code("mb_")
                .text("), and the plan against the simulation (")
                .code("plan_")
                .text(").")
        };
        d.push(Block::Details {
            summary: format!("{} metrics", rows.len()),
            body: vec![Block::Lead(lead), Block::table(&["metric", "value"], rows)],
        });
    }
    study_blocks(&mut d, o, detail);
    if full && !figures.is_empty() {
        d.push(Block::Heading("Figures".into()));
        d.push(Block::Figures(figures));
    }
    d
}

/// The simulator's floor: per metric its value, the extrapolated value at a zero step, the
/// observed order, the contact variants' changes, the floor and the verdict on the model's
/// error (see [`crate::validate::floor`]); one line on the terminal.
fn floor_blocks(d: &mut Document, f: &Floors, detail: Detail) {
    if detail == Detail::Brief {
        let resolved: Vec<&str> = f
            .metrics
            .iter()
            .filter(|m| m.resolution == Resolution::Resolved)
            .map(|m| m.metric.as_str())
            .collect();
        d.push(Block::Para(format!(
            "simulator's floor: {} of {} metrics within it; model error resolved above it (> {}× the floor): {}",
            f.metrics.len() - resolved.len(),
            f.metrics.len(),
            f.resolve_factor,
            if resolved.is_empty() { "none".to_string() } else { resolved.join(", ") }
        ).into()));
        return;
    }
    d.push(Block::Heading("The simulator's floor".into()));
    d.push(Block::Para(
        Inline::new()
            .text(format!("Extra replays: {}. Floor = max(|value − extrapolated|, |value − value with the contact varied|); the model's error is ", f.jobs.join(", ")))
            .em("resolved")
            .text(format!(" when the value exceeds {} floors (", f.resolve_factor))
            .code("src/validate/floor.rs")
            .text(")."),
    ));
    let rows = f
        .metrics
        .iter()
        .map(|m| {
            let refined: Vec<String> = m.refined.iter().skip(1).map(|r| fmt_value(r.1)).collect();
            let contact: Vec<String> = m.contact.iter().map(|c| fmt_value(c.1)).collect();
            vec![
                Inline::new().code(&m.metric).into(),
                info(&m.metric).map_or("", |i| i.unit).into(),
                fmt_value(m.value).into(),
                refined.join(", ").into(),
                m.observed_order
                    .map_or("—".into(), |p| format!("{p:.2}"))
                    .into(),
                m.extrapolated.map_or("—".into(), fmt_value).into(),
                contact.join(", ").into(),
                fmt_value(m.floor).into(),
                resolution_text(m, 1.0).into(),
            ]
        })
        .collect();
    d.push(Block::table(
        &[
            "metric",
            "unit",
            "value",
            "refined (dt/2, dt/4)",
            "order",
            "extrapolated",
            "contact ×2 (freq, ζ)",
            "floor",
            "model's error",
        ],
        rows,
    ));
}

/// The scenario's studies: time-step convergence, mass-error detection, push recovery, the
/// detection table and the drop test.
fn study_blocks(d: &mut Document, o: &ScenarioOutcome, detail: Detail) {
    let full = detail == Detail::Full;
    if let Some(c) = &o.convergence {
        let order = c.observed_order.map_or("—".into(), |p| format!("{p:.2}"));
        let keys: &[&str] = if full {
            &CONVERGENCE_KEYS
        } else {
            &CONVERGENCE_KEYS[..1]
        };
        let fixed: &[&str] = if full { &IMPACT_METRICS } else { &[] };
        let head: Vec<Inline> = std::iter::once("dt (s)".into())
            .chain(keys.iter().map(|k| Inline::new().code(*k)))
            .chain(fixed.iter().map(|k| Inline::new().code(*k).text(" fixed")))
            .collect();
        let rows = c
            .rows
            .iter()
            .map(|r| {
                let fixed_metrics = r.fixed_step.as_ref().unwrap_or(&r.metrics);
                std::iter::once(Cell::from(format!("{}", r.dt)))
                    .chain(keys.iter().map(|k| Cell::Num(r.value(k), 6)))
                    .chain(
                        fixed
                            .iter()
                            .map(|k| Cell::Num(fixed_metrics.get(*k).copied().flatten(), 6)),
                    )
                    .collect()
            })
            .collect();
        if full {
            d.push(Block::Heading("Time-step convergence".into()));
            d.push(Block::Para(
                Inline::new()
                    .text("The impact columns marked ")
                    .em("fixed")
                    .text(" are the same replay at a fixed step (")
                    .code("impact_dt = dt")
                    .text("), the others take the fine step inside the impact windows."),
            ));
            d.push(Block::Table { head, rows });
            d.push(Block::Para(format!(
                "Observed order {order} (least-squares slope of log error against log dt); {}.\nImpact errors {}: {}.",
                c.note,
                if c.impacts_converge { "converge" } else { "do not converge" },
                c.impact_note
            ).into()));
        } else {
            d.push(Block::Heading(
                Inline::new()
                    .text(format!("time-step convergence of {CENTRAL_METRIC}: "))
                    .mark(
                        c.monotone,
                        if c.monotone {
                            "shrinks at every halving (pass)"
                        } else {
                            "does NOT shrink at every halving (FAIL)"
                        },
                    ),
            ));
            d.push(Block::Table { head, rows });
            d.push(Block::Para(
                format!("observed order {order}; {}", c.note).into(),
            ));
            d.push(Block::Para(
                Inline::new()
                    .text("impact errors ")
                    .mark(
                        c.impacts_converge,
                        if c.impacts_converge {
                            "converge (pass)"
                        } else {
                            "do NOT converge (FAIL)"
                        },
                    )
                    .text(format!(": {}", c.impact_note)),
            ));
        }
    }
    if let Some(det) = &o.detection {
        d.push(Block::Heading(
            format!("Smallest detectable mass error ({})", det.link).into(),
        ));
        let rows = det
            .rows
            .iter()
            .map(|r| {
                vec![
                    format!("{}", r.factor).into(),
                    if r.detected { "yes" } else { "no" }.into(),
                    r.failing.join(", ").into(),
                ]
            })
            .collect();
        d.push(Block::table(
            &["mass factor", "detected", "failing metrics"],
            rows,
        ));
        d.push(Block::Para(
            format!(
                "Smallest detected: {}.",
                det.smallest_detected
                    .map_or("none of the factors tried".into(), |x| format!(
                        "{:.1} %",
                        100.0 * x
                    ))
            )
            .into(),
        ));
    }
    if let Some(r) = &o.recovery {
        let per: Vec<String> = r
            .tracking_rms_per_half_step
            .iter()
            .map(|x| format!("{:.2}", x * 1e3))
            .collect();
        d.push(Block::Heading("Push recovery".into()));
        if full {
            d.push(Block::Para(
                format!(
                    "RMS tracking error per half step (mrad): {}.",
                    per.join(", ")
                )
                .into(),
            ));
        }
        d.push(Block::Para(format!("{}.", r.note).into()));
    }
    if let Some(t) = &o.sensitivity {
        let (head, rows) = t.table();
        d.push(Block::Heading("Detection table".into()));
        if full {
            d.push(Block::Para(crate::validate::sensitivity::TABLE_NOTE.into()));
        }
        d.push(text_table(&head, rows));
    }
    if let Some(dt) = &o.drop_test {
        d.push(Block::Heading("Drop test".into()));
        d.push(Block::Para(format!("{}.", dt.summary_line()).into()));
        if full {
            let (head, rows) = dt.table();
            d.push(text_table(&head, rows));
        }
    }
}

/// A table of plain-text cells.
fn text_table<const N: usize>(head: &[&str; N], rows: Vec<[String; N]>) -> Block {
    let rows = rows
        .into_iter()
        .map(|r| r.into_iter().map(Cell::from).collect())
        .collect();
    Block::table(head, rows)
}

/// The verdicts and the studies, for the terminal.
pub fn terminal_summary(o: &ScenarioOutcome) -> String {
    scenario_document(o, Vec::new(), Detail::Brief).text()
}

/// `summary.md`: the full document, its figures the PNGs among `figures` (beside it).
pub fn summary_markdown(o: &ScenarioOutcome, figures: &[PathBuf]) -> String {
    let figures = super::scenario_page::pngs(figures)
        .into_iter()
        .map(|p| {
            let name = p
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            Figure {
                href: name.clone(),
                caption: super::scenario_page::caption(&super::scenario_page::stem(p)),
                name,
            }
        })
        .collect();
    scenario_document(o, figures, Detail::Full).markdown()
}

/// Writes the report directory; returns the files written.
pub fn write_report(dir: &Path, o: &ScenarioOutcome) -> Result<Vec<PathBuf>, WriteError> {
    let mut files = Vec::new();
    if let Some(r) = &o.replay {
        let p = dir.join("timeseries.csv");
        write_atomic(&p, r.timeseries_csv().as_bytes())?;
        files.push(p);
    }
    let figures = crate::validate::figures::scenario_figures(dir, o)?;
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

/// How much of its run a scenario completed, as (count, what it counts): the half steps of a
/// walk, the landings of a drop test measured.
pub(crate) fn run_count(o: &ScenarioOutcome) -> (String, &'static str) {
    match &o.drop_test {
        Some(t) => (
            format!("{}/{}", t.measured(), t.rows.len()),
            "landings measured",
        ),
        None => (
            format!("{}/{}", o.half_steps_completed, o.half_steps),
            "half steps completed",
        ),
    }
}
