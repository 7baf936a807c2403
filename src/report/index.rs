//! The report's front pages: `index.html` (the verdicts of every scenario that ran, the
//! planned gait's headline numbers, the walk player of the first scenario and every figure of
//! the run, linked to the scenario pages and data files) and `summary.md`, the same index as
//! text for a terminal or a code forge.

use super::html::{badge, esc, figure, headline, href, num, page, player_section, table};
use super::scenario_page::{caption, pngs, scenario_headline, verdict_line};
use super::{iterations_text, link, GaitNumbers, ScenarioPages, Site};
use crate::validate::experiment::failing;
use std::fmt::Write;
use std::path::{Path, PathBuf};

fn stem(p: &Path) -> String {
    p.file_stem()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned()
}

/// A walk's half steps completed of those asked, or a drop test's landings measured.
fn run_cell(o: &crate::validate::run::ScenarioOutcome) -> String {
    let (count, _) = super::scenario::run_count(o);
    match o.drop_test {
        Some(_) => format!("{count} landings"),
        None => count,
    }
}

/// Verdict, expected, half steps, T_s, d, v, J and the failing metrics of each scenario.
fn verdict_rows(site: &Site, extras: &[ScenarioPages]) -> Vec<Vec<String>> {
    site.scenarios
        .iter()
        .zip(extras)
        .map(|(run, x)| {
            let o = run.outcome;
            let g = o.planned.as_ref().map(GaitNumbers::of);
            let failing: Vec<String> = failing(&o.verdicts)
                .map(|m| format!("<code>{}</code>", esc(m)))
                .collect();
            vec![
                format!(
                    "<a href=\"{}\">{}</a>",
                    href(&link(site, &x.page)),
                    esc(&o.name)
                ),
                verdict_line(o),
                run_cell(o),
                num(g.map(|g| g.ts), 2),
                num(g.map(|g| g.step_length), 3),
                num(g.map(|g| g.speed), 3),
                num(g.map(|g| g.criterion), 3),
                if o.fell {
                    format!("fell: {}", esc(o.fall_reason.as_deref().unwrap_or("")))
                } else {
                    failing.join(", ")
                },
            ]
        })
        .collect()
}

const VERDICT_HEAD: [&str; 8] = [
    "scenario",
    "verdict",
    "half steps (landings)",
    "T_s (s)",
    "d (m)",
    "v (m/s)",
    "J (N²·m·s)",
    "failing",
];

fn gait_section(site: &Site) -> String {
    let Some(gr) = &site.gait else {
        return String::new();
    };
    let ev = &gr.plan.evaluation;
    let n = GaitNumbers::of_plan(gr.plan);
    let mut s = String::from("<h2>The planned gait</h2>\n");
    s.push_str(&headline(&[
        (
            format!("{} s", num(Some(n.ts), 2)),
            "half-step duration T_s".into(),
        ),
        (
            format!("{} m", num(Some(n.step_length), 3)),
            "half-step length d".into(),
        ),
        (
            format!("{} m/s", num(Some(n.speed), 3)),
            "speed v = d/T_s".into(),
        ),
        (num(Some(n.criterion), 3), "J (N²·m·s), eq. 27".into()),
        (
            format!("{:.1e}", ev.max_violation),
            "max scaled violation (≤ 0 feasible)".into(),
        ),
        (
            format!("{}", gr.plan.status),
            format!("SQP, {}", iterations_text(gr.plan)),
        ),
    ]));
    let links: Vec<String> = gr
        .files
        .iter()
        .filter(|f| f.extension().is_none_or(|e| e != "png" && e != "svg"))
        .map(|f| {
            let rel = link(site, f);
            format!(
                "<a href=\"{}\">{}</a>",
                href(&rel),
                esc(&rel.display().to_string())
            )
        })
        .collect();
    if let Some(c) = &gr.plan.record.shape_clearance {
        let (l, g) = (&c.swing_to_stance, &c.swing_to_ground);
        let _ = writeln!(s, "<p>Link shapes (negative: overlap): swing to stance leg {:.1} mm ({} – {}, t = {:.3} s); swing leg to ground {:.1} mm ({}, t = {:.3} s).</p>", l.distance * 1e3, esc(&l.links[0]), esc(&l.links[1]), l.time, g.distance * 1e3, esc(&g.links[0]), g.time);
    }
    let _ = writeln!(s, "<p>Gait files: {}.</p>", links.join(", "));
    s
}

fn gallery(site: &Site, files: &[&Path]) -> String {
    let mut s = String::from("<div class=\"gallery\">\n");
    for p in files {
        s.push_str(&figure(&href(&link(site, p)), &caption(&stem(p))));
    }
    s.push_str("</div>\n");
    s
}

/// `index.html`. `player` is the JSON of the first scenario's player.
pub fn index_page(site: &Site, extras: &[ScenarioPages], player: Option<&str>) -> String {
    let mut b = String::new();
    let all_pass = site.scenarios.iter().all(|r| r.outcome.passed);
    let robots: Vec<String> = {
        let mut v: Vec<String> = site
            .scenarios
            .iter()
            .map(|r| r.outcome.robot.clone())
            .collect();
        v.dedup();
        v
    };
    let _ = write!(
        b,
        "<header class=\"top\"><h1>gaitlab report</h1><nav class=\"crumbs\"><a href=\"summary.md\">summary.md</a></nav></header>\n\
         <p class=\"lead\">Written by <code>{}</code>: {} scenario(s) on {}. {}</p>\n",
        esc(&site.command),
        site.scenarios.len(),
        esc(&robots.join(", ")),
        if site.scenarios.is_empty() {
            String::new()
        } else {
            format!("Overall: {}", badge(all_pass))
        }
    );
    if !site.scenarios.is_empty() {
        let _ = write!(
            b,
            "<h2>Verdicts</h2>\n{}",
            table(&VERDICT_HEAD, &verdict_rows(site, extras))
        );
    }
    b.push_str(&gait_section(site));
    if let (Some(run), Some(_)) = (site.scenarios.first(), player) {
        let _ = write!(
            b,
            "<h2>The walk: scenario <code>{}</code></h2>\n<p class=\"lead\">The simulated robot (solid) and the plan chained over the same half steps (orange wireframe). Other scenarios have their own player on their page.</p>\n",
            esc(&run.outcome.name)
        );
        b.push_str(&scenario_headline(run.outcome, site.gait.is_none()));
        b.push_str(&player_section(&[
            ("simulation", "simulation"),
            ("plan", "plan"),
        ]));
    }
    b.push_str("<h2>Figures</h2>\n");
    if let Some(gr) = &site.gait {
        b.push_str("<h3>The planned gait</h3>\n");
        b.push_str(&gallery(site, &pngs(&gr.files)));
    }
    for (run, x) in site.scenarios.iter().zip(extras) {
        let _ = writeln!(
            b,
            "<h3>Scenario <a href=\"{}\"><code>{}</code></a></h3>",
            href(&link(site, &x.page)),
            esc(&run.outcome.name)
        );
        let mut figs = pngs(&x.sticks);
        figs.extend(pngs(&run.files));
        b.push_str(&gallery(site, &figs));
    }
    page("gaitlab report", &b, player)
}

fn md_link(site: &Site, p: &Path) -> String {
    let rel = link(site, p);
    format!("[{}]({})", rel.display(), href(&rel))
}

fn gait_line(n: GaitNumbers) -> String {
    format!(
        "T_s = {} s, d = {} m, v = {} m/s, J = {} N²·m·s",
        num(Some(n.ts), 2),
        num(Some(n.step_length), 3),
        num(Some(n.speed), 3),
        num(Some(n.criterion), 3)
    )
}

/// `summary.md`: the verdicts and where every page, figure and data file is.
pub fn summary_markdown(site: &Site, extras: &[ScenarioPages]) -> String {
    let mut s = String::from("# gaitlab report\n\n");
    let _ = writeln!(
        s,
        "Written by `{}`. Open [index.html](index.html) in a browser for the walk player (no network or server needed).\n",
        site.command
    );
    if !site.scenarios.is_empty() {
        s.push_str("| scenario | verdict | expected | half steps (landings) | page | summary |\n|---|---|---|---|---|---|\n");
        for (run, x) in site.scenarios.iter().zip(extras) {
            let o = run.outcome;
            let summary = run
                .files
                .iter()
                .find(|f| f.file_name().is_some_and(|n| n == "summary.md"))
                .map(|f| md_link(site, f))
                .unwrap_or_default();
            let _ = writeln!(
                s,
                "| `{}` | {} | {:?} ({}) | {} | {} | {} |",
                o.name,
                if o.passed { "PASS" } else { "**FAIL**" },
                o.expect,
                if o.as_expected {
                    "as expected"
                } else {
                    "**not as expected**"
                },
                run_cell(o),
                md_link(site, &x.page),
                summary
            );
        }
        s.push('\n');
    }
    if let Some(gr) = &site.gait {
        let _ = writeln!(
            s,
            "## The planned gait\n\n{}; SQP {} after {}; max scaled violation {:.1e}.\n",
            gait_line(GaitNumbers::of_plan(gr.plan)),
            gr.plan.status,
            iterations_text(gr.plan),
            gr.plan.evaluation.max_violation
        );
        file_list(&mut s, site, &gr.files);
    }
    for (run, x) in site.scenarios.iter().zip(extras) {
        let o = run.outcome;
        let _ = writeln!(s, "## Scenario `{}`\n", o.name);
        if let Some(g) = &o.planned {
            let _ = writeln!(s, "Gait: {}.\n", gait_line(GaitNumbers::of(g)));
        }
        let _ = writeln!(s, "Page: {}.\n", md_link(site, &x.page));
        let mut all: Vec<PathBuf> = x.sticks.clone();
        all.extend(run.files.iter().cloned());
        file_list(&mut s, site, &all);
    }
    s
}

/// "Figures: …" (PNG, with the SVG beside) and "Data: …" lines.
fn file_list(s: &mut String, site: &Site, files: &[PathBuf]) {
    let figs: Vec<String> = pngs(files)
        .iter()
        .map(|p| format!("{} ({})", md_link(site, p), caption(&stem(p))))
        .collect();
    let data: Vec<String> = files
        .iter()
        .filter(|f| f.extension().is_none_or(|e| e != "png" && e != "svg"))
        .map(|f| md_link(site, f))
        .collect();
    if !figs.is_empty() {
        let _ = writeln!(s, "Figures (PNG; an SVG beside each):\n");
        for f in figs {
            let _ = writeln!(s, "* {f}");
        }
        s.push('\n');
    }
    if !data.is_empty() {
        let _ = writeln!(s, "Data: {}.\n", data.join(", "));
    }
}
