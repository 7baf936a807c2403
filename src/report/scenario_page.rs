//! A scenario's page, `<scenario>/index.html`: verdict, headline numbers, the walk player,
//! the verdict table, the stick diagrams and every figure, the studies, all metrics, and links
//! to the scenario's data files and back to the index.

use super::html::{badge, esc, figure, headline, href, num, page, player_section, table};
use super::{GaitNumbers, ScenarioRun};
use crate::validate::run::{ScenarioOutcome, CENTRAL_METRIC};
use crate::validate::scenario::Expect;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// What a figure shows, by its file stem.
pub fn caption(stem: &str) -> String {
    match stem {
        "stance_normal_reaction" => "planned stance normal reaction (paper Fig. 3)",
        "joint_trajectories" => "planned joint trajectories over the half step (Fig. 4)",
        "cop_in_foot" => "planned CoP path in the stance sole (Fig. 5)",
        "torques" => "planned joint torques and their limits",
        "normal_force" => {
            "stance normal force: simulated, the model on the simulated motion, the plan"
        }
        "moments" => "stance-foot moments: simulated against predicted",
        "cop_paths" => "CoP in the stance sole over all half steps: simulated and planned",
        "impact_velocity_jumps" => {
            "joint velocity jump at the first touchdown: simulated and impact map"
        }
        "tracking_error" => "joint tracking error over the run",
        "convergence" => "model error against the simulator's time step",
        "stick_plan" => "stick diagram of the planned half step (sagittal and frontal)",
        "stick_simulation" => "stick diagram of a simulated half step (sagittal and frontal)",
        other => other,
    }
    .to_string()
}

/// The PNG figures among `files`, in order.
pub fn pngs(files: &[PathBuf]) -> Vec<&Path> {
    files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
        .map(PathBuf::as_path)
        .collect()
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned()
}

/// The headline error metrics: key, what, scale to the shown unit.
const KEY_METRICS: [(&str, &str, f64, usize); 9] = [
    (
        CENTRAL_METRIC,
        "normal force RMS, model on the simulated motion (% m·g)",
        100.0,
        2,
    ),
    (
        "normal_force_rms_frac_weight",
        "the same, rigid stance foot (% m·g)",
        100.0,
        2,
    ),
    (
        "plan_normal_force_rms_frac_weight",
        "normal force RMS, plan vs simulation (% m·g)",
        100.0,
        2,
    ),
    ("cop_rms_mm", "CoP RMS, model vs simulation (mm)", 1.0, 2),
    (
        "plan_cop_rms_mm",
        "CoP RMS, plan vs simulation (mm)",
        1.0,
        2,
    ),
    (
        "impact_velocity_jump_rel_err",
        "impact velocity jump, rel. error",
        1.0,
        3,
    ),
    (
        "impact_impulse_rel_err",
        "impact impulse, rel. error",
        1.0,
        3,
    ),
    ("tracking_rms_rad", "tracking RMS (mrad)", 1e3, 2),
    ("stance_slip_max_mm", "stance slip, max (mm)", 1.0, 2),
];

/// Headline cards of a scenario: the gait (with `gait`) and the errors.
pub fn scenario_headline(o: &ScenarioOutcome, gait: bool) -> String {
    let mut items = Vec::new();
    if let Some(g) = o.planned.as_ref().filter(|_| gait) {
        let n = GaitNumbers::of(g);
        items.push((
            format!("{} s", num(Some(n.ts), 2)),
            "half-step duration T_s".into(),
        ));
        items.push((
            format!("{} m", num(Some(n.step_length), 3)),
            "half-step length d".into(),
        ));
        items.push((
            format!("{} m/s", num(Some(n.speed), 3)),
            "speed v = d/T_s".into(),
        ));
        items.push((num(Some(n.criterion), 3), "J (N²·m·s), eq. 27".into()));
    }
    items.push((
        format!("{}/{}", o.half_steps_completed, o.half_steps),
        "half steps completed".into(),
    ));
    for (key, what, scale, digits) in KEY_METRICS {
        if let Some(v) = o.metrics.get(key).copied().flatten() {
            // With the floor measured, the card says whether this is the model's error (resolved
            // above the simulator's floor) or the simulator's own.
            let what = match o.floors.as_ref().and_then(|f| f.get(key)) {
                Some(m) => format!(
                    "{what}: {}",
                    crate::validate::report::resolution_text(m, scale)
                ),
                None => what.to_string(),
            };
            items.push((num(Some(v * scale), digits), what));
        }
    }
    headline(&items)
}

/// The simulator's floor per metric (see [`crate::validate::floor`]).
fn floor_section(o: &ScenarioOutcome) -> String {
    use crate::validate::report::{fmt_value, resolution_text};
    let Some(f) = &o.floors else {
        return String::new();
    };
    let rows: Vec<Vec<String>> = f
        .metrics
        .iter()
        .map(|m| {
            vec![
                format!("<code>{}</code>", esc(&m.metric)),
                fmt_value(m.value),
                m.extrapolated.map_or("—".into(), fmt_value),
                m.observed_order.map_or("—".into(), |p| format!("{p:.2}")),
                fmt_value(m.floor),
                esc(&resolution_text(m, 1.0)),
            ]
        })
        .collect();
    format!(
        "<h2>The simulator's floor</h2>\n<p class=\"lead\">Extra replays: {}. Floor = max(|value − extrapolated to a zero step|, |value − value with the contact ×2|); the model's error is resolved when the value exceeds {} floors.</p>\n{}",
        esc(&f.jobs.join(", ")),
        f.resolve_factor,
        table(
            &["metric", "value", "extrapolated", "order", "floor", "model's error"],
            &rows
        )
    )
}

fn verdict_rows(o: &ScenarioOutcome) -> Vec<Vec<String>> {
    o.verdicts
        .iter()
        .map(|v| {
            vec![
                format!("<code>{}</code>", esc(&v.metric)),
                num(v.value, 5),
                num(Some(v.tolerance), 5),
                if v.pass {
                    "<span class=\"pass\">pass</span>".into()
                } else {
                    "<span class=\"fail\">FAIL</span>".into()
                },
            ]
        })
        .collect()
}

/// The verdict line: PASS/FAIL and whether that is what the scenario expects.
pub fn verdict_line(o: &ScenarioOutcome) -> String {
    let expect = match o.expect {
        Expect::Pass => "pass",
        Expect::Fail => "fail",
        Expect::Report => "report",
    };
    format!(
        "{} expected: {expect} — {}",
        badge(o.passed),
        if o.as_expected {
            "<span class=\"pass\">as expected</span>"
        } else {
            "<span class=\"fail\">NOT as expected</span>"
        }
    )
}

fn studies(o: &ScenarioOutcome) -> String {
    let mut s = String::new();
    if let Some(c) = &o.convergence {
        let keys = [
            CENTRAL_METRIC,
            "mb_cop_rms_mm",
            "normal_force_rms_frac_weight",
            "impact_velocity_jump_rel_err",
            "impact_impulse_rel_err",
        ];
        let head: Vec<String> = std::iter::once("dt (s)".to_string())
            .chain(keys.iter().map(|k| format!("<code>{k}</code>")))
            .collect();
        let rows: Vec<Vec<String>> = c
            .rows
            .iter()
            .map(|r| {
                std::iter::once(format!("{}", r.dt))
                    .chain(keys.iter().map(|k| num(r.value(k), 6)))
                    .collect()
            })
            .collect();
        let head: Vec<&str> = head.iter().map(String::as_str).collect();
        let _ = write!(
            s,
            "<h2>Time-step convergence</h2>\n{}<p>Observed order {} ({}); {}.</p>\n",
            table(&head, &rows),
            num(c.observed_order, 2),
            if c.monotone {
                "the error shrinks at every halving"
            } else {
                "the error does NOT shrink at every halving"
            },
            esc(&c.note)
        );
    }
    if let Some(d) = &o.detection {
        let rows: Vec<Vec<String>> = d
            .rows
            .iter()
            .map(|r| {
                vec![
                    format!("{}", r.factor),
                    if r.detected { "yes" } else { "no" }.into(),
                    esc(&r.failing.join(", ")),
                ]
            })
            .collect();
        let _ = write!(
            s,
            "<h2>Smallest detectable mass error ({})</h2>\n{}<p>Smallest detected: {}.</p>\n",
            esc(&d.link),
            table(&["mass factor", "detected", "failing metrics"], &rows),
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
        let _ = write!(
            s,
            "<h2>Push recovery</h2>\n<p>RMS tracking error per half step (mrad): {}.</p><p>{}.</p>\n",
            per.join(", "),
            esc(&r.note)
        );
    }
    if let Some(t) = &o.sensitivity {
        let (head, rows) = t.table();
        let _ = write!(
            s,
            "<h2>Detection table</h2>\n<p>{}</p>\n{}",
            esc(crate::validate::sensitivity::TABLE_NOTE),
            text_table(&head, &rows)
        );
    }
    if let Some(d) = &o.drop_test {
        let (head, rows) = d.table();
        let _ = write!(
            s,
            "<h2>Drop test</h2>\n<p>{}.</p>\n{}",
            esc(&d.summary_line()),
            text_table(&head, &rows)
        );
    }
    s
}

/// A table of plain-text cells (escaped here).
fn text_table<const N: usize>(head: &[&str; N], rows: &[[String; N]]) -> String {
    let rows: Vec<Vec<String>> = rows
        .iter()
        .map(|r| r.iter().map(|c| esc(c)).collect())
        .collect();
    table(head, &rows)
}

/// The page's HTML. `sticks` are the stick diagrams written beside it; `player` the player's
/// JSON.
pub fn scenario_page(run: &ScenarioRun, sticks: &[PathBuf], player: Option<&str>) -> String {
    let o = run.outcome;
    let name_in_dir = |p: &Path| href(&super::relative(&run.dir, p));
    let mut b = String::new();
    let data_links: Vec<String> = ["summary.md", "summary.json", "timeseries.csv"]
        .iter()
        .filter(|n| {
            run.files
                .iter()
                .any(|f| f.file_name().is_some_and(|x| x == **n))
        })
        .map(|n| format!("<a href=\"{n}\">{n}</a>"))
        .collect();
    let _ = write!(
        b,
        "<header class=\"top\"><h1>Scenario <code>{}</code></h1><nav class=\"crumbs\"><a href=\"../index.html\">← report index</a>{}</nav></header>\n",
        esc(&o.name),
        data_links.join(" ")
    );
    let _ = write!(b, "<p>{}</p>\n", verdict_line(o));
    if !o.description.is_empty() {
        let _ = write!(b, "<p class=\"lead\">{}</p>\n", esc(o.description.trim()));
    }
    let _ = write!(
        b,
        "<p>Robot {}; gait: {}. Simulator: dt = {} s, ground friction μ = {:.3} (the plan needs {:.3}), {} half steps requested.{}</p>\n",
        esc(&o.robot),
        esc(&o.gait),
        o.dt,
        o.friction,
        o.plan_friction_ratio,
        o.half_steps,
        if o.fell {
            format!(
                " <span class=\"fail\">The robot fell: {}.</span>",
                esc(o.fall_reason.as_deref().unwrap_or("unknown"))
            )
        } else {
            String::new()
        }
    );
    b.push_str(&scenario_headline(o, true));
    if player.is_some() {
        b.push_str("<h2>The walk</h2>\n<p class=\"lead\">The simulated robot (solid) and the plan chained over the same half steps (orange wireframe), both from the stance sole at the world origin. Arrows: the ground reaction on each loaded foot at its centre of pressure.</p>\n");
        b.push_str(&player_section(&[
            ("simulation", "simulation"),
            ("plan", "plan"),
        ]));
    }
    let _ = write!(
        b,
        "<h2>Verdicts</h2>\n{}",
        table(
            &["metric", "value", "tolerance", "verdict"],
            &verdict_rows(o)
        )
    );
    b.push_str(&floor_section(o));
    if !sticks.is_empty() {
        b.push_str("<h2>Stick diagrams</h2>\n");
        for p in pngs(sticks) {
            b.push_str(&figure(&name_in_dir(p), &caption(&stem(p))));
        }
    }
    let figs = pngs(&run.files);
    if !figs.is_empty() {
        b.push_str("<h2>Figures</h2>\n");
        for p in figs {
            b.push_str(&figure(&name_in_dir(p), &caption(&stem(p))));
        }
    }
    b.push_str(&studies(o));
    let rows: Vec<Vec<String>> = o
        .metrics
        .iter()
        .map(|(k, v)| vec![format!("<code>{}</code>", esc(k)), num(*v, 6)])
        .collect();
    let _ = write!(
        b,
        "<h2>All metrics</h2>\n<p class=\"lead\">The model on the simulated motion (no prefix), the same with the measured stance-foot motion (<code>mb_</code>), the plan against the simulation (<code>plan_</code>).</p>\n<details><summary>{} metrics</summary>\n{}</details>\n",
        rows.len(),
        table(&["metric", "value"], &rows)
    );
    page(
        &format!(
            "{}: {} — gaitlab",
            o.name,
            if o.passed { "PASS" } else { "FAIL" }
        ),
        &b,
        player,
    )
}
