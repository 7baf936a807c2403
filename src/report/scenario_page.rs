//! A scenario's page, `<scenario>/index.html`: verdict, headline numbers, the walk player,
//! the verdict table, the stick diagrams and every figure, the studies, all metrics, and links
//! to the scenario's data files and back to the index.

use super::document::{Block, Document, Figure};
use super::html::{badge, headline, href, num, page, player_section};
use super::scenario::{scenario_document, Detail};
use super::{GaitNumbers, ScenarioRun};
use crate::validate::run::{ScenarioOutcome, CENTRAL_METRIC};
use crate::validate::scenario::Expect;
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
        "drop_landings" => {
            "each landing's joint-jump error against the foot's speed after the impact: the map given the foot's exit and with the foot at rest"
        }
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

pub(crate) fn stem(p: &Path) -> String {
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
    let (count, what) = super::scenario::run_count(o);
    items.push((count, what.into()));
    for (key, what, scale, digits) in KEY_METRICS {
        if let Some(v) = o.metrics.get(key).copied().flatten() {
            // With the floor measured, the card says whether this is the model's error (resolved
            // above the simulator's floor) or the simulator's own.
            let what = match o.floors.as_ref().and_then(|f| f.get(key)) {
                Some(m) => format!("{what}: {}", super::scenario::resolution_text(m, scale)),
                None => what.to_string(),
            };
            items.push((num(Some(v * scale), digits), what));
        }
    }
    headline(&items)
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

/// The page's HTML: the scenario's document (see [`super::scenario`]) with the headline cards
/// and the walk player after its opening facts, its figures the stick diagrams `sticks` written
/// beside it and the report's figures; `player` is the player's JSON.
pub fn scenario_page(run: &ScenarioRun, sticks: &[PathBuf], player: Option<&str>) -> String {
    let o = run.outcome;
    let figures = pngs(sticks)
        .into_iter()
        .chain(pngs(&run.files))
        .map(|p| Figure {
            href: href(&super::relative(&run.dir, p)),
            name: stem(p),
            caption: caption(&stem(p)),
        })
        .collect();
    let doc = scenario_document(o, figures, Detail::Full);
    let data_links: Vec<String> = ["summary.md", "summary.json", "timeseries.csv"]
        .iter()
        .filter(|n| {
            run.files
                .iter()
                .any(|f| f.file_name().is_some_and(|x| x == **n))
        })
        .map(|n| format!("<a href=\"{n}\">{n}</a>"))
        .collect();
    let mut b = format!(
        "<header class=\"top\"><h1>{}</h1><nav class=\"crumbs\"><a href=\"../index.html\">← report index</a>{}</nav></header>\n",
        doc.title.html(),
        data_links.join(" ")
    );
    // The opening facts (everything before the first heading), then the cards and the player.
    let split = doc
        .blocks
        .iter()
        .position(|b| matches!(b, Block::Heading(_)))
        .unwrap_or(doc.blocks.len());
    let (intro, rest) = doc.blocks.split_at(split);
    let part = |blocks: &[Block]| {
        Document {
            blocks: blocks.to_vec(),
            ..Document::default()
        }
        .html()
    };
    b.push_str(&part(intro));
    b.push_str(&scenario_headline(o, true));
    if player.is_some() {
        b.push_str("<h2>The walk</h2>\n<p class=\"lead\">The simulated robot (solid) and the plan chained over the same half steps (orange wireframe), both from the stance sole at the world origin. Arrows: the ground reaction on each loaded foot at its centre of pressure.</p>\n");
        b.push_str(&player_section(&[
            ("simulation", "simulation"),
            ("plan", "plan"),
        ]));
    }
    b.push_str(&part(rest));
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
