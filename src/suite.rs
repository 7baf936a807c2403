//! The validation suite, `gaitlab validate` as a library call: every scenario and report
//! location checked before any work, each scenario run ([`run_scenario`]) and its report
//! written, the scenario pages and the index over them, the baseline saved or compared.
//!
//! [`run_all`] does the work and hands each event to a [`SuiteSink`] (the command line prints
//! them; `()` ignores them); what it returns, a [`SuiteOutcome`], holds every scenario's result,
//! the baseline's changes and whether everything went as expected.

use crate::io::{OutputDir, WriteError};
use crate::report::scenario::write_report;
use crate::report::{write_index, write_scenario_pages, ReportError, ScenarioRun, Site};
use crate::validate::baseline::{Baseline, BaselineError, Change, BASELINE_FILE};
use crate::validate::run::{
    check_inputs, run_scenario, PlanStore, ScenarioOutcome, ScenarioProgress, ValidateError,
};
use crate::validate::scenario::{check_unique_names, Expect, Scenario, ScenarioError};
use std::path::{Path, PathBuf};

/// The single files [`run_all`] writes into its report root.
pub const ROOT_FILES: [&str; 2] = ["index.html", "summary.md"];

/// What a suite run does with baselines.
#[derive(Debug, Clone)]
pub struct Baselines {
    /// Store this run's metrics here.
    pub save: Option<PathBuf>,
    /// Compare this run's metrics with the baseline stored here.
    pub compare: Option<PathBuf>,
    /// A metric is worse when it grew by more than this fraction.
    pub worse_by: f64,
}

impl Default for Baselines {
    fn default() -> Self {
        Baselines {
            save: None,
            compare: None,
            worse_by: crate::validate::baseline::DEFAULT_WORSE_BY,
        }
    }
}

/// How [`run_all`] runs.
#[derive(Debug, Clone)]
pub struct SuiteOptions {
    /// The report root: a directory per scenario, `index.html` and `summary.md`; `None` runs
    /// and judges without writing anything.
    pub output: Option<PathBuf>,
    pub baselines: Baselines,
    /// Replace report directories and root files gaitlab did not write.
    pub force: bool,
    /// The command shown on the index page.
    pub command: String,
}

/// One scenario's result.
#[derive(Debug)]
pub enum ScenarioResult {
    /// It ran and was judged.
    Ran {
        outcome: Box<ScenarioOutcome>,
        /// Its report directory (in its final place), if reports are written.
        report: Option<PathBuf>,
    },
    /// It could not run (its gait cannot be planned, the simulation failed): a failure.
    Failed {
        name: String,
        error: ValidateError,
        /// What the scenario expects.
        expect: Expect,
        /// Whether failing is what the scenario's `expect` says.
        as_expected: bool,
    },
}

impl ScenarioResult {
    /// The scenario's name.
    pub fn name(&self) -> &str {
        match self {
            ScenarioResult::Ran { outcome, .. } => &outcome.name,
            ScenarioResult::Failed { name, .. } => name,
        }
    }

    /// Whether the verdict is the one the scenario's `expect` says.
    pub fn as_expected(&self) -> bool {
        match self {
            ScenarioResult::Ran { outcome, .. } => outcome.as_expected,
            ScenarioResult::Failed { as_expected, .. } => *as_expected,
        }
    }
}

/// What a suite run gave.
#[derive(Debug)]
pub struct SuiteOutcome {
    /// Every scenario's result, in the order given.
    pub scenarios: Vec<ScenarioResult>,
    /// The report root, if reports were written.
    pub output: Option<PathBuf>,
    /// Where the baseline was saved.
    pub baseline_saved: Option<PathBuf>,
    /// Against the baseline compared with: every metric's change.
    pub changes: Option<Vec<Change>>,
    /// The scenarios that baseline does not hold (not compared).
    pub not_in_baseline: Vec<String>,
}

impl SuiteOutcome {
    /// The scenarios whose verdict is not the expected one.
    pub fn unexpected(&self) -> Vec<&str> {
        self.scenarios
            .iter()
            .filter(|s| !s.as_expected())
            .map(|s| s.name())
            .collect()
    }

    /// The metrics worse than the baseline by more than the stated amount.
    pub fn worse(&self) -> Vec<&Change> {
        self.changes.iter().flatten().filter(|c| c.worse).collect()
    }

    /// Every verdict as expected, no metric worse than the baseline, every scenario compared:
    /// `gaitlab validate`'s exit status 0.
    pub fn succeeded(&self) -> bool {
        self.unexpected().is_empty() && self.worse().is_empty() && self.not_in_baseline.is_empty()
    }
}

/// Why a suite could not run (bad input, a location that cannot be written, a scenario that
/// stopped on an error that is not a scenario failure).
#[derive(Debug, thiserror::Error)]
pub enum SuiteError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Validate(#[from] ValidateError),
    #[error(transparent)]
    Baseline(#[from] BaselineError),
    #[error(transparent)]
    Write(#[from] WriteError),
    #[error(transparent)]
    Report(#[from] ReportError),
    #[error("{}: --save-baseline would overwrite this file, which is not a gaitlab baseline: choose another directory, or pass --force to overwrite it", file.display())]
    NotABaseline { file: PathBuf },
    #[error("{}: the baseline holds none of the scenarios run ({}); it holds: {}", dir.display(), run.join(", "), if held.is_empty() { "no scenario".to_string() } else { held.join(", ") })]
    BaselineHoldsNone {
        dir: PathBuf,
        run: Vec<String>,
        held: Vec<String>,
    },
    #[error("{}: the output directory would replace the input {} (it is inside it); choose another -o", output.display(), input.display())]
    InputInsideOutput { output: PathBuf, input: PathBuf },
}

/// Where a suite run's events go, on the thread that called [`run_all`], in the order a run
/// of one scenario after the other gives them (however many run at once). Every method does
/// nothing by default; `()` is the silent sink.
pub trait SuiteSink {
    /// A remark before the work (the scenarios a baseline does not hold).
    fn note(&mut self, _text: &str) {}
    /// A scenario begins.
    fn scenario_start(&mut self, _scenario: &Scenario) {}
    /// One progress event of the scenario `name` (the one begun last).
    fn scenario_event(&mut self, _name: &str, _event: ScenarioProgress) {}
    /// A scenario has finished: judged (its report, if reports are written, in the directory
    /// of [`ScenarioResult::Ran`], put in place once every scenario has run) or failed.
    fn scenario_end(&mut self, _result: &ScenarioResult) {}
}

impl SuiteSink for () {}

/// Loads the scenario files and runs them ([`run_loaded`]).
pub fn run_all(
    paths: &[PathBuf],
    options: &SuiteOptions,
    sink: &mut dyn SuiteSink,
) -> Result<SuiteOutcome, SuiteError> {
    run_loaded(Scenario::load_all(paths)?, options, sink)
}

/// Runs loaded scenarios: the checks before any work (names, inputs, every output location,
/// the baselines), each scenario with its report, the pages and the index, the baseline saved
/// and compared. A scenario that cannot run is a failed scenario, not an error.
pub fn run_loaded(
    loaded: Vec<Scenario>,
    options: &SuiteOptions,
    sink: &mut dyn SuiteSink,
) -> Result<SuiteOutcome, SuiteError> {
    check_unique_names(&loaded)?;
    let (old, not_in_baseline) = check_baselines(&loaded, &options.baselines, options.force)?;
    if let (false, Some(dir)) = (not_in_baseline.is_empty(), &options.baselines.compare) {
        sink.note(&format!(
            "note: the baseline {} holds no scenario {}: not compared (exit status 1)",
            dir.display(),
            not_in_baseline.join(", ")
        ));
    }
    for scn in &loaded {
        check_inputs(scn)?;
    }
    let dirs = match &options.output {
        Some(output) => Some(report_dirs(&loaded, output, options.force)?),
        None => None,
    };
    // The scenarios run on the worker threads (each one's replays too); the sink sees them
    // one after the other, each one's events between its start and its end.
    let plans = PlanStore::default();
    let sink = std::cell::RefCell::new(sink);
    let runs = crate::parallel::ordered_map_with_done(
        &loaded,
        |k, scn, emit: &mut dyn FnMut(SuiteEvent)| {
            emit(SuiteEvent::Start(k));
            let out = dirs.as_ref().map(|d| &d[k]);
            let run = run_scenario(scn, &plans, &mut |e| emit(SuiteEvent::Progress(k, e)));
            scenario_result(scn, run, out)
        },
        &mut |e| match e {
            SuiteEvent::Start(k) => sink.borrow_mut().scenario_start(&loaded[k]),
            SuiteEvent::Progress(k, e) => sink.borrow_mut().scenario_event(&loaded[k].spec.name, e),
        },
        &mut |_, run| {
            if let Ok((result, _)) = run {
                sink.borrow_mut().scenario_end(result);
            }
        },
    );
    let mut results = Vec::with_capacity(loaded.len());
    let mut files = Vec::with_capacity(loaded.len());
    for run in runs {
        let (result, written) = run?;
        results.push(result);
        files.push(written);
    }
    let outcomes: Vec<&ScenarioOutcome> = results
        .iter()
        .filter_map(|r| match r {
            ScenarioResult::Ran { outcome, .. } => Some(&**outcome),
            ScenarioResult::Failed { .. } => None,
        })
        .collect();
    let now = Baseline::of(&outcomes);
    if let (Some(output), Some(dirs)) = (&options.output, dirs) {
        write_pages_and_index(&loaded, &results, dirs, files, output, &options.command)?;
    }
    let baseline_saved = match &options.baselines.save {
        Some(dir) => Some(now.save(dir)?),
        None => None,
    };
    let changes = old.map(|old| old.compare(&now, options.baselines.worse_by));
    Ok(SuiteOutcome {
        scenarios: results,
        output: options.output.clone(),
        baseline_saved,
        changes,
        not_in_baseline,
    })
}

/// A suite's progress event: scenario `k` begins, or one of its events.
enum SuiteEvent {
    Start(usize),
    Progress(usize, ScenarioProgress),
}

impl crate::parallel::Coalesce for SuiteEvent {
    fn replaced_by(&self, next: &SuiteEvent) -> bool {
        match (self, next) {
            (SuiteEvent::Progress(i, a), SuiteEvent::Progress(j, b)) => i == j && a.replaced_by(b),
            _ => false,
        }
    }
}

/// One scenario's run as the suite keeps it: judged (its report written into `out`, with the
/// files written), or failed (a page saying why); an error that is not the scenario's failure
/// stops the suite.
fn scenario_result(
    scn: &Scenario,
    run: Result<ScenarioOutcome, ValidateError>,
    out: Option<&OutputDir>,
) -> Result<(ScenarioResult, Vec<PathBuf>), SuiteError> {
    match run {
        Ok(outcome) => {
            let files = match out {
                Some(out) => write_report(out.path(), &outcome)?,
                None => Vec::new(),
            };
            let result = ScenarioResult::Ran {
                outcome: Box::new(outcome),
                report: out.map(|o| o.target().to_path_buf()),
            };
            Ok((result, files))
        }
        Err(error) if error.is_scenario_failure() => {
            if let Some(out) = out {
                let text = format!(
                    "# Scenario `{}`: FAIL\n\nThe scenario could not run: {error}\n",
                    scn.spec.name
                );
                crate::io::write_atomic(&out.path().join("summary.md"), text.as_bytes())?;
            }
            let result = ScenarioResult::Failed {
                name: scn.spec.name.clone(),
                expect: scn.spec.expect,
                as_expected: scn.spec.as_expected(false, &[]),
                error,
            };
            Ok((result, Vec::new()))
        }
        Err(e) => Err(e.into()),
    }
}

/// Every scenario's report directory begun (checked) under `output`, before any work: the
/// root's `index.html` and `summary.md` overwrite only files gaitlab wrote, a directory never
/// holds an input, and one gaitlab did not write is replaced only with `force`.
fn report_dirs(
    loaded: &[Scenario],
    output: &Path,
    force: bool,
) -> Result<Vec<OutputDir>, SuiteError> {
    crate::io::check_shared_files(output, &ROOT_FILES, force)?;
    let mut dirs = Vec::with_capacity(loaded.len());
    for scn in loaded {
        let dir = output.join(&scn.spec.name);
        let inputs = [
            Some(&scn.path),
            scn.robot_path.as_ref(),
            scn.gait_path.as_ref(),
        ];
        if let Some(input) = inputs
            .into_iter()
            .flatten()
            .find(|i| crate::io::is_within(i, &dir))
        {
            return Err(SuiteError::InputInsideOutput {
                output: dir,
                input: input.clone(),
            });
        }
        dirs.push(OutputDir::begin_as(&dir, "validate", force)?);
    }
    Ok(dirs)
}

/// The scenario pages into the report directories, the directories put in place, then the
/// index that links them (and the root's marks): [`crate::report::write_site`]'s two steps
/// with the directories committed between them.
fn write_pages_and_index(
    loaded: &[Scenario],
    results: &[ScenarioResult],
    dirs: Vec<OutputDir>,
    files: Vec<Vec<PathBuf>>,
    output: &Path,
    command: &str,
) -> Result<(), SuiteError> {
    let site = Site {
        command: command.to_string(),
        gait: None,
        scenarios: results
            .iter()
            .zip(&dirs)
            .zip(files)
            .filter_map(|((r, dir), files)| match r {
                ScenarioResult::Ran { outcome, .. } => Some(ScenarioRun {
                    outcome,
                    dir: dir.path().to_path_buf(),
                    href: PathBuf::from(&outcome.name),
                    files,
                }),
                ScenarioResult::Failed { .. } => None,
            })
            .collect(),
    };
    let pages = write_scenario_pages(&site)?;
    for out in dirs {
        out.commit()?;
    }
    write_index(output, &site, &pages)?;
    let mut names: Vec<&str> = ROOT_FILES.to_vec();
    names.extend(loaded.iter().map(|s| s.spec.name.as_str()));
    crate::io::mark_shared_files(output, &names, "validate")?;
    Ok(())
}

/// The baselines, before anything runs: the one to compare with, read (with the scenarios run
/// that it does not hold; none of them is bad input), and the location to save one checked (a
/// `baseline.json` there that is not a gaitlab baseline is overwritten only with `force`).
fn check_baselines(
    loaded: &[Scenario],
    baselines: &Baselines,
    force: bool,
) -> Result<(Option<Baseline>, Vec<String>), SuiteError> {
    let old = baselines
        .compare
        .as_deref()
        .map(Baseline::load)
        .transpose()?;
    if let Some(dir) = &baselines.save {
        let file = dir.join(BASELINE_FILE);
        crate::io::check_output_file(&file)?;
        if file.exists() && !force && Baseline::load(&file).is_err() {
            return Err(SuiteError::NotABaseline { file });
        }
    }
    let mut not_in_baseline: Vec<String> = Vec::new();
    if let (Some(old), Some(dir)) = (&old, &baselines.compare) {
        not_in_baseline = loaded
            .iter()
            .map(|s| s.spec.name.clone())
            .filter(|n| !old.scenarios.contains_key(n))
            .collect();
        if not_in_baseline.len() == loaded.len() {
            return Err(SuiteError::BaselineHoldsNone {
                dir: dir.clone(),
                run: not_in_baseline,
                held: old.scenarios.keys().cloned().collect(),
            });
        }
    }
    Ok((old, not_in_baseline))
}
