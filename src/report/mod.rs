//! The report site of a run: `index.html` (verdicts of every scenario, the planned gait's
//! headline numbers, the walk player, every figure), one page per scenario
//! (`<scenario>/index.html`), `summary.md` (the same index as text) and the stick diagrams. The
//! pages open from the file system with no network and no server: style, script and data are
//! inline, figures are the PNGs beside them. This is the top library layer: it reads what
//! [`crate::plan`] and [`crate::validate`] produced.
//!
//! * [`body`] — the robot as drawn (skeleton nodes, foot boxes, torso box) from the robot file.
//! * [`player_data`] — the motion data of the player: plan (chained half steps) and simulation.
//! * [`stick`] — stick diagrams of one half step (PNG + SVG).
//! * [`html`] — the page skeleton and its builders; `player.js` and `report.css` beside it.
//! * [`gait`] — the text report of an evaluated gait (headline figures, the constraint table).
//! * [`document`] — the document model (headings, paragraphs, tables, figures) and its three
//!   renderers: terminal, Markdown, HTML.
//! * [`scenario`] — a scenario's outcome as one document; its report directory (`summary.md`,
//!   `summary.json`, `timeseries.csv`, the figures).
//! * [`scenario_page`] — a scenario's page.
//! * [`index`] — `index.html` and `summary.md`.

pub mod body;
pub mod document;
pub mod gait;
pub mod gait_figures;
pub mod html;
pub mod index;
pub mod player_data;
pub mod scenario;
pub mod scenario_page;
pub mod stick;

use crate::io::{write_atomic, WriteError};
use crate::plan::reference::PlannedGait;
use crate::plan::Plan;
use crate::plot::PlotError;
use crate::sim::Reference;
use crate::validate::run::ScenarioOutcome;
use std::path::{Path, PathBuf};

/// A report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Write(#[from] WriteError),
    #[error("{}: cannot draw the figure: {source}", path.display())]
    Figure {
        path: PathBuf,
        #[source]
        source: PlotError,
    },
}

/// The gait a run planned itself (the main job): the plan and the gait directory it wrote.
pub struct GaitRun<'a> {
    pub plan: &'a Plan,
    /// The gait directory as it is being written (it may be a temporary directory).
    pub dir: PathBuf,
    /// Where that directory is relative to the report root once in place (e.g. `gait`).
    pub href: PathBuf,
    /// The files written in `dir`.
    pub files: Vec<PathBuf>,
}

/// A scenario that ran, and its report directory.
pub struct ScenarioRun<'a> {
    pub outcome: &'a ScenarioOutcome,
    /// The scenario's report directory as it is being written (it may be temporary): its page
    /// and stick diagrams are written there.
    pub dir: PathBuf,
    /// Where that directory is relative to the report root once in place (e.g. `nominal`).
    pub href: PathBuf,
    /// The files [`scenario::write_report`] wrote in `dir`.
    pub files: Vec<PathBuf>,
}

/// Everything a report site shows.
pub struct Site<'a> {
    /// The command that produced the run, shown on the index (e.g. `gaitlab`).
    pub command: String,
    pub gait: Option<GaitRun<'a>>,
    pub scenarios: Vec<ScenarioRun<'a>>,
}

/// T_s, d, v and J of a planned half step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitNumbers {
    pub ts: f64,
    pub step_length: f64,
    pub speed: f64,
    /// J = (1/d)∫ΓᵀΓ dt (eq. 27) as the planner evaluated it (`gait.json`'s `criterion`; not
    /// recomputed here, so that every page quotes the one value).
    pub criterion: f64,
}

impl GaitNumbers {
    pub fn of(g: &PlannedGait) -> GaitNumbers {
        let hs = &g.half_step;
        let ts = g.ts();
        GaitNumbers {
            ts,
            step_length: hs.step_length,
            speed: hs.step_length / ts,
            criterion: g.criterion,
        }
    }

    /// The numbers of a plan, from its final evaluation (what `gait.json` records).
    pub fn of_plan(p: &Plan) -> GaitNumbers {
        let ev = &p.evaluation;
        GaitNumbers {
            ts: ev.half_step.spline.duration(),
            step_length: ev.step_length,
            speed: ev.speed,
            criterion: ev.criterion,
        }
    }
}

/// The SQP iterations of a plan, all solves counted (as `gait.json`'s `solver.iterations`),
/// with the share of the dense-check refinement rounds: "42 iterations (7 in 1 refinement
/// round)".
pub fn iterations_text(p: &Plan) -> String {
    if p.refinement_rounds == 0 {
        format!("{} iterations", p.iterations)
    } else {
        format!(
            "{} iterations ({} in {} refinement round{})",
            p.iterations,
            p.refinement_iterations,
            p.refinement_rounds,
            if p.refinement_rounds == 1 { "" } else { "s" }
        )
    }
}

/// What [`write_scenario_pages`] added to a scenario directory.
pub struct ScenarioPages {
    /// The stick diagrams (PNG and SVG).
    pub sticks: Vec<PathBuf>,
    /// The page.
    pub page: PathBuf,
}

/// The scenario pages of a site, and the player data of the first (the index shows it).
pub struct Pages {
    pub scenarios: Vec<ScenarioPages>,
    first_player: Option<String>,
}

impl Pages {
    /// Every file written.
    pub fn files(&self) -> Vec<PathBuf> {
        self.scenarios
            .iter()
            .flat_map(|s| s.sticks.iter().chain(std::iter::once(&s.page)).cloned())
            .collect()
    }
}

/// `path` relative to `root` (unchanged when it is not under it).
pub(crate) fn relative(root: &Path, path: &Path) -> PathBuf {
    path.strip_prefix(root).unwrap_or(path).to_path_buf()
}

/// Where a file written in one of the site's run directories is, relative to the report root
/// once the directories are in place.
pub(crate) fn link(site: &Site, p: &Path) -> PathBuf {
    let dirs = site
        .gait
        .iter()
        .map(|g| (&g.dir, &g.href))
        .chain(site.scenarios.iter().map(|s| (&s.dir, &s.href)));
    for (dir, href) in dirs {
        if let Ok(rel) = p.strip_prefix(dir) {
            return href.join(rel);
        }
    }
    p.to_path_buf()
}

/// The stick diagrams of a scenario: the planned half step and a simulated one.
fn write_sticks(run: &ScenarioRun) -> Result<Vec<PathBuf>, ReportError> {
    let o = run.outcome;
    let mut files = Vec::new();
    let fig_err = |path: PathBuf| move |source| ReportError::Figure { path, source };
    if let Some(g) = &o.planned {
        let body = body::Body::new(&g.robot);
        let stem = run.dir.join("stick_plan");
        let title = format!("{} plan: one half step", g.robot.name);
        files.extend(
            stick::stick_figure(&stem, &title, &body, &stick::plan_poses(&body, g))
                .map_err(fig_err(stem.clone()))?,
        );
    }
    if let (Some(v), Some(g)) = (&o.replay, &o.planned) {
        // The simulated robot is the model's unless the scenario changes the simulator's; the
        // drawn geometry (lengths, soles) is the same either way.
        let body = body::Body::new(&g.robot);
        let k = stick::sim_half_step(&v.replay);
        if let Some(poses) = stick::sim_poses(&body, &g.robot, &v.replay, k) {
            let stem = run.dir.join("stick_simulation");
            let title = format!(
                "{} simulation: half step {} of {}",
                g.robot.name,
                k + 1,
                v.replay.half_steps_completed.max(k + 1)
            );
            files.extend(
                stick::stick_figure(&stem, &title, &body, &poses).map_err(fig_err(stem.clone()))?,
            );
        }
    }
    Ok(files)
}

/// The player's JSON for a scenario (plan and simulation).
pub(crate) fn player_json(o: &ScenarioOutcome) -> Option<String> {
    let g = o.planned.as_ref()?;
    let data = player_data::PlayerData::new(g, o.replay.as_ref().map(|v| (&g.robot, &v.replay)));
    Some(data.to_json())
}

/// Writes each scenario's stick diagrams and page into its directory.
pub fn write_scenario_pages(site: &Site) -> Result<Pages, ReportError> {
    let mut scenarios = Vec::new();
    let mut first_player = None;
    for (i, run) in site.scenarios.iter().enumerate() {
        let sticks = write_sticks(run)?;
        let json = player_json(run.outcome);
        let page = run.dir.join("index.html");
        let html = scenario_page::scenario_page(run, &sticks, json.as_deref());
        write_atomic(&page, html.as_bytes())?;
        if i == 0 {
            first_player = json;
        }
        scenarios.push(ScenarioPages { sticks, page });
    }
    Ok(Pages {
        scenarios,
        first_player,
    })
}

/// Writes `index.html` and `summary.md` into `root`; returns them.
pub fn write_index(root: &Path, site: &Site, pages: &Pages) -> Result<Vec<PathBuf>, ReportError> {
    let index = root.join("index.html");
    let html = index::index_page(site, &pages.scenarios, pages.first_player.as_deref());
    write_atomic(&index, html.as_bytes())?;
    let md = root.join("summary.md");
    write_atomic(
        &md,
        index::summary_markdown(site, &pages.scenarios).as_bytes(),
    )?;
    Ok(vec![index, md])
}

/// The whole site: the scenario pages ([`write_scenario_pages`]), then the index
/// ([`write_index`]) under `root`. Returns the files written.
pub fn write_site(root: &Path, site: &Site) -> Result<Vec<PathBuf>, ReportError> {
    let pages = write_scenario_pages(site)?;
    let mut files = pages.files();
    files.extend(write_index(root, site, &pages)?);
    Ok(files)
}
