//! Running a validation scenario: plan or load the gait, build the simulated and the analytic
//! robot (one of them perturbed by the scenario's model mismatch), replay, compare, and judge
//! every metric against its tolerance. Also the studies some scenarios ask for: the time-step
//! convergence of the model error, the smallest detectable mass error, and push recovery.

use super::calibrate::Calibration;
use super::drop::{drop_test, DropError, DropTest};
pub use super::experiment::Verdict;
use super::experiment::{
    failing, judge, metric_map, mismatched, model_view, plan_friction_ratio, Judged, Run,
};
use super::floor::{floor_jobs, floors, FloorJob, Floors};
use super::sensitivity::{
    com_visibility, inertia_visibility, Quantity, Sensitivity, SensitivityRow, VisibilityTolerances,
};
use super::Validation;
use crate::gait::ConstraintSet;
use crate::model::{Robot, NJ};
use crate::optim::IterationLog;
use crate::plan::reference::PlannedGait;
use crate::plan::{initial_gait, optimize, PlanRequest};
use crate::sim::reference::Reference;
use crate::sim::settings::SimSettings;
use crate::validate::scenario::{DropSpec, Expect, Scenario, ScenarioError};
use serde::Serialize;
use std::collections::BTreeMap;

mod plan_store;
mod replays;
mod robot_scenarios;
mod substudies;

pub use plan_store::{plan_request, plan_spec, PlanSpec, PlanStore};
use replays::{ReplayJob, Replays};
pub use robot_scenarios::robot_scenarios;
use substudies::*;

/// The metric the convergence study watches: the normal-force error of Newton–Euler on the
/// simulated motion, stance foot included (its measured motion as the base motion of eq. 4).
/// The rigid-foot variant (`normal_force_rms_frac_weight`, the planner's assumption) adds the
/// stance foot's rocking in the compliant contact, which is not a property of the dynamics.
pub const CENTRAL_METRIC: &str = "mb_normal_force_rms_frac_weight";

/// One time step of the convergence study.
#[derive(Debug, Clone, Serialize)]
pub struct ConvergenceRow {
    pub dt: f64,
    pub metrics: BTreeMap<String, Option<f64>>,
    /// The impact metrics ([`IMPACT_METRICS`]) of the same replay at a fixed step (`impact_dt =
    /// dt`, the replay before the fine impact windows), when the row's replay steps finer
    /// inside them.
    pub fixed_step: Option<BTreeMap<String, Option<f64>>>,
    pub half_steps_completed: usize,
}

impl ConvergenceRow {
    /// The value of metric `key` at this row's time step (`None` when not measured).
    pub fn value(&self, key: &str) -> Option<f64> {
        self.metrics.get(key).copied().flatten()
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct Convergence {
    pub rows: Vec<ConvergenceRow>,
    /// Least-squares slope of log(error) against log(dt) for [`CENTRAL_METRIC`].
    pub observed_order: Option<f64>,
    /// Whether the error shrinks at every halving of the step.
    pub monotone: bool,
    /// Whether the impact errors ([`IMPACT_METRICS`]) of the fixed-step replays converge: at
    /// the finest step each is at most half its value at the scenario's own time step, and no
    /// finer step exceeds that.
    pub impacts_converge: bool,
    pub note: String,
    /// What the impact errors do as the step shrinks.
    pub impact_note: String,
}

/// The impact errors the convergence study watches.
pub const IMPACT_METRICS: [&str; 3] = [
    "impact_velocity_jump_rel_err",
    "impact_impulse_rel_err",
    "impact_impulse_moment_err_mm",
];

#[derive(Debug, Clone, Serialize)]
pub struct DetectionRow {
    /// Mass factor of the perturbed link (1.05 = 5 % heavier).
    pub factor: f64,
    pub detected: bool,
    pub failing: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Detection {
    pub link: String,
    pub rows: Vec<DetectionRow>,
    /// Smallest |factor − 1| that fails at least one tolerance.
    pub smallest_detected: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Recovery {
    /// RMS joint tracking error of each half step (rad).
    pub tracking_rms_per_half_step: Vec<f64>,
    /// Whether the last half step tracks as well as the unperturbed run (within 10 %).
    pub recovered: bool,
    pub note: String,
}

/// Everything a scenario produced.
#[derive(Debug, Clone, Serialize)]
pub struct ScenarioOutcome {
    pub name: String,
    pub description: String,
    pub expect: Expect,
    pub robot: String,
    pub gait: String,
    pub friction: f64,
    /// Largest |F_t|/F_n the plan needs (stance over the half step, and the impact impulse);
    /// `None` when the gait was not planned (a drop test from the initial guess's posture).
    pub plan_friction_ratio: Option<f64>,
    pub dt: f64,
    pub half_steps: usize,
    pub half_steps_completed: usize,
    pub fell: bool,
    pub fall_reason: Option<String>,
    pub metrics: BTreeMap<String, Option<f64>>,
    pub verdicts: Vec<Verdict>,
    /// All verdicts pass and the robot did not fall.
    pub passed: bool,
    /// The verdict is the one the scenario expects.
    pub as_expected: bool,
    pub convergence: Option<Convergence>,
    pub detection: Option<Detection>,
    pub recovery: Option<Recovery>,
    /// The detection table (a `[sensitivity]` scenario).
    pub sensitivity: Option<Sensitivity>,
    /// The drop test's states and errors (a `[drop]` scenario).
    pub drop_test: Option<DropTest>,
    /// The simulator's floor per metric (walk scenarios; see [`super::floor`]).
    pub floors: Option<Floors>,
    /// The tolerances the verdicts used and where they came from (a calibration file, the
    /// scenario file, or calibrated in memory from this run).
    pub tolerances: BTreeMap<String, f64>,
    pub tolerances_from: String,
    /// Set when the scenario has no tolerances: how to calibrate it (it does not pass).
    pub calibrate_hint: Option<String>,
    #[serde(skip)]
    pub replay: Option<Validation>,
    #[serde(skip)]
    pub planned: Option<PlannedGait>,
}

#[derive(Debug, thiserror::Error)]
pub enum ValidateError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error("{file}: robot: {source}")]
    Robot {
        file: String,
        #[source]
        source: crate::robot_file::ModelError,
    },
    #[error("{file}: gait: {source}")]
    Gait {
        file: String,
        #[source]
        source: crate::plan::reference::LoadError,
    },
    #[error("{file}: planning the gait failed: {source}")]
    Plan {
        file: String,
        #[source]
        source: crate::plan::PlanError,
    },
    #[error("{file}: the planner did not find a feasible gait ({status}; max violation {violation:.2e})")]
    Infeasible {
        file: String,
        status: String,
        violation: f64,
    },
    #[error("{file}: the model-mismatched robot does not define the half step: {source}")]
    Mismatch {
        file: String,
        #[source]
        source: crate::gait::GaitError,
    },
    #[error("{file}: drop test: {source}")]
    Drop {
        file: String,
        #[source]
        source: DropError,
    },
    #[error("{file}: simulation: {source}")]
    Sim {
        file: String,
        #[source]
        source: crate::sim::SimError,
    },
}

impl ValidateError {
    /// The scenario ran and failed (its plan, its model-mismatched half step or its simulation),
    /// as against bad input (the scenario, robot or gait file): a dynamics regression shows
    /// this way when the planner can no longer plan the gait.
    pub fn is_scenario_failure(&self) -> bool {
        matches!(
            self,
            ValidateError::Plan { .. }
                | ValidateError::Infeasible { .. }
                | ValidateError::Mismatch { .. }
                | ValidateError::Sim { .. }
                | ValidateError::Drop { .. }
        )
    }
}

/// Checks a scenario's inputs without running it: its robot file, its gait directory (read and
/// checked whole) and its mismatch link. `gaitlab validate` calls it for every scenario before
/// the first simulation.
pub fn check_inputs(scn: &Scenario) -> Result<(), ValidateError> {
    let robot = scenario_robot(scn)?;
    if let Some(p) = &scn.gait_path {
        PlannedGait::load(p).map_err(|source| ValidateError::Gait {
            file: scn.path.display().to_string(),
            source,
        })?;
    }
    scn.mismatch_link(&robot)?;
    Ok(())
}

/// What [`run_scenario`] reports while it works; the caller renders it (the library prints
/// nothing). Owned, so that it can cross threads and be held until the events before it are
/// shown.
#[derive(Debug, Clone)]
pub enum ScenarioProgress {
    /// A gait is being planned (it was not in the cache).
    Planning {
        robot: String,
        ts: f64,
        speed: Option<f64>,
    },
    /// One SQP iteration of that plan, against the iteration limit.
    Iteration {
        log: Box<IterationLog>,
        limit: usize,
    },
    /// A replay starts: what it is for (`scenario run`, `convergence study`, `detection, mass
    /// ×1.05`, `the run without the push`), its half steps of duration `ts`, at time step `dt`.
    Replay {
        what: String,
        half_steps: usize,
        ts: f64,
        dt: f64,
    },
    /// One simulated step of that replay: the half step (0-based) and the time within it.
    Step { half_step: usize, t_half: f64 },
    /// That replay ended, after `seconds` of wall-clock time (its own: a replay whose events
    /// were held while earlier ones ran is timed where it ran).
    ReplayDone {
        half_steps_completed: usize,
        fell: bool,
        seconds: f64,
    },
    /// Drop test: `done` of its `states` dropped, at time step `dt`.
    Drops { done: usize, states: usize, dt: f64 },
}

/// A held simulated step is replaced by the next one (the bar shows only the latest).
impl crate::parallel::Coalesce for ScenarioProgress {
    fn replaced_by(&self, next: &ScenarioProgress) -> bool {
        matches!(
            (self, next),
            (ScenarioProgress::Step { .. }, ScenarioProgress::Step { .. })
        )
    }
}

/// Everything a scenario replays: the gait, the simulated robot and the analytic model's view
/// of the gait, the settings, the push.
struct Setup {
    file: String,
    robot: Robot,
    planned: PlannedGait,
    gait_desc: String,
    plan_friction_ratio: Option<f64>,
    settings: SimSettings,
    /// Link index of the scenario's model mismatch.
    link: Option<usize>,
    sim_robot: Robot,
    model_gait: PlannedGait,
    perturbation: Option<[f64; NJ]>,
}

/// What [`run_scenario_with`] runs besides the scenario's replay.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunOptions {
    /// The studies the scenario asks for (convergence, detection, the detection table, push
    /// recovery).
    pub studies: bool,
    /// The floor estimate's extra replays.
    pub floors: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            studies: true,
            floors: true,
        }
    }
}

/// Runs one scenario: its gait, its replay, its floors and verdicts, and the studies it asks
/// for. `plans` caches planned gaits across scenarios.
pub fn run_scenario(
    scn: &Scenario,
    plans: &PlanStore,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<ScenarioOutcome, ValidateError> {
    run_scenario_with(scn, plans, RunOptions::default(), progress)
}

/// The tolerances a scenario is judged with and where they come from: calibrated in memory
/// from this run (`self_calibrate`), else the calibration file and the scenario's own.
fn tolerances_of(
    scn: &Scenario,
    metrics: &BTreeMap<String, Option<f64>>,
    floors: Option<&Floors>,
) -> (BTreeMap<String, f64>, String) {
    if scn.self_calibrate {
        let c = Calibration::from_run(&scn.spec.name, metrics, floors);
        return (c.tolerances, "calibrated in memory from this run".into());
    }
    let from = match (
        &scn.calibration,
        &scn.calibration_path,
        scn.spec.tolerances.is_empty(),
    ) {
        (Some(_), Some(p), true) => p.display().to_string(),
        (Some(_), Some(p), false) => format!("{} and the scenario file", p.display()),
        (_, _, false) => "the scenario file".into(),
        _ => "none".into(),
    };
    (scn.tolerances(), from)
}

/// [`run_scenario`] with a choice of what runs besides the replay.
pub fn run_scenario_with(
    scn: &Scenario,
    plans: &PlanStore,
    options: RunOptions,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<ScenarioOutcome, ValidateError> {
    let setup = Setup::new(scn, plans, progress)?;
    let spec = &scn.spec;
    if let Some(d) = &spec.drop {
        return drop_scenario(scn, setup, d, progress);
    }
    let studies = options.studies;
    // Every replay that depends on nothing but the setup, run together: the scenario's own
    // run (and the unpushed one) kept whole, the floor's and the convergence study's.
    let main = ReplayJob::new(setup.settings.clone(), "scenario run").kept();
    let unpushed = (studies && spec.perturbation.is_some()).then(|| {
        ReplayJob::new(setup.settings.clone(), "the run without the push")
            .unpushed()
            .kept()
    });
    let mut jobs: Vec<ReplayJob> = std::iter::once(main.clone())
        .chain(unpushed.clone())
        .collect();
    if options.floors {
        jobs.extend(floor_replay_jobs(&floor_jobs(
            &setup.settings,
            setup.planned_steps() as f64,
        )));
    }
    if studies {
        jobs.extend(convergence_jobs(scn, &setup));
    }
    let mut replays = Replays::default();
    replays.run(&setup, jobs, progress)?;
    let result = replays.take(&main);
    let metrics = metric_map(&result);
    let floors = if options.floors {
        Some(floor_study(
            &setup,
            &metrics,
            result.replay.records.len(),
            &mut replays,
            progress,
        )?)
    } else {
        None
    };
    let (tolerances, tolerances_from) = tolerances_of(scn, &metrics, floors.as_ref());
    let calibrate_hint = tolerances.is_empty().then(|| scn.calibrate_hint());
    let verdicts = judge(&tolerances, &metrics);
    let passed = !result.replay.fell
        && result.replay.half_steps_completed >= setup.settings.half_steps
        && !tolerances.is_empty()
        && verdicts.iter().all(|v| v.pass);
    let convergence = if studies {
        convergence_study(scn, &setup, &replays)
    } else {
        None
    };
    let passed = passed
        && convergence
            .as_ref()
            .is_none_or(|c| c.monotone && c.impacts_converge);
    let (detection, sensitivity) = if studies {
        (
            detection_study(scn, &setup, &tolerances, progress)?,
            sensitivity_study(scn, &setup, &tolerances, progress)?,
        )
    } else {
        (None, None)
    };
    let recovery = unpushed.map(|job| recovery_summary(&result, &replays.take(&job)));
    let failed: Vec<&str> = failing(&verdicts).collect();
    let as_expected = spec.as_expected(passed, &failed);
    Ok(ScenarioOutcome {
        name: spec.name.clone(),
        description: spec.description.clone(),
        expect: spec.expect,
        robot: setup.robot.name.clone(),
        gait: setup.gait_desc,
        friction: setup.settings.friction,
        plan_friction_ratio: setup.plan_friction_ratio,
        dt: setup.settings.dt,
        half_steps: setup.settings.half_steps,
        half_steps_completed: result.replay.half_steps_completed,
        fell: result.replay.fell,
        fall_reason: result.replay.fall_reason.clone(),
        metrics,
        verdicts,
        passed,
        as_expected,
        convergence,
        detection,
        recovery,
        sensitivity,
        drop_test: None,
        floors,
        tolerances,
        tolerances_from,
        calibrate_hint,
        replay: Some(result),
        planned: Some(setup.model_gait),
    })
}

/// A `[drop]` scenario: the drop test instead of a walk; its verdicts on the drop metrics, and
/// every state must land and be measured.
fn drop_scenario(
    scn: &Scenario,
    setup: Setup,
    spec: &DropSpec,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<ScenarioOutcome, ValidateError> {
    let dt = setup.settings.dt;
    let test = drop_test(
        &setup.sim_robot,
        &setup.model_gait,
        spec,
        &setup.settings,
        &mut |done, states| progress(ScenarioProgress::Drops { done, states, dt }),
    )
    .map_err(|source| ValidateError::Drop {
        file: setup.file.clone(),
        source,
    })?;
    let metrics: BTreeMap<_, _> = test.metrics().pairs().into_iter().collect();
    let (tolerances, tolerances_from) = tolerances_of(scn, &metrics, None);
    let calibrate_hint = tolerances.is_empty().then(|| scn.calibrate_hint());
    let verdicts = judge(&tolerances, &metrics);
    let passed = test.all_measured() && !tolerances.is_empty() && verdicts.iter().all(|v| v.pass);
    let failed: Vec<&str> = failing(&verdicts).collect();
    let as_expected = scn.spec.as_expected(passed, &failed);
    Ok(ScenarioOutcome {
        name: scn.spec.name.clone(),
        description: scn.spec.description.clone(),
        expect: scn.spec.expect,
        robot: setup.robot.name.clone(),
        gait: setup.gait_desc,
        friction: setup.settings.friction,
        plan_friction_ratio: setup.plan_friction_ratio,
        dt,
        half_steps: 0,
        half_steps_completed: 0,
        fell: false,
        fall_reason: None,
        metrics,
        verdicts,
        passed,
        as_expected,
        convergence: None,
        detection: None,
        recovery: None,
        sensitivity: None,
        drop_test: Some(test),
        floors: None,
        tolerances,
        tolerances_from,
        calibrate_hint,
        replay: None,
        // Not planned (the initial guess's posture): no gait numbers, no stick diagram of a plan.
        planned: setup.plan_friction_ratio.map(|_| setup.model_gait),
    })
}

impl Setup {
    /// The steps of the scenario's run at its own time step, its impact windows' finer steps
    /// left out (a lower bound, known before the run).
    fn planned_steps(&self) -> usize {
        self.settings.half_steps * (self.model_gait.ts() / self.settings.dt).round() as usize
    }

    fn new(
        scn: &Scenario,
        plans: &PlanStore,
        progress: &mut dyn FnMut(ScenarioProgress),
    ) -> Result<Setup, ValidateError> {
        let file = scn.path.display().to_string();
        let spec = &scn.spec;
        let robot = scenario_robot(scn)?;
        let (planned, unplanned) = scenario_gait(scn, &robot, plans, progress)?;
        let ratio = plan_friction_ratio(&planned);
        let planned_ratio = unplanned.is_none().then_some(ratio);
        let gait_desc = match (&scn.gait_path, unplanned) {
            (Some(p), _) => p.display().to_string(),
            (None, Some(why)) => why,
            (None, None) => format!(
                "planned: T_s = {} s{}{}, constraint set {}",
                planned.ts(),
                spec.gait
                    .speed
                    .map(|v| format!(", speed {v} m/s"))
                    .unwrap_or_default(),
                spec.gait
                    .swing_clearance
                    .map(|c| format!(", swing clearance {c} m"))
                    .unwrap_or_default(),
                spec.gait.constraints.unwrap_or_default()
            ),
        };
        let settings = scn.sim_settings(ratio, &crate::kinematics::size::Size::of(&robot));
        // The simulated robot and the analytic model.
        let link = scn.mismatch_link(&robot)?;
        let (sim_robot, model_robot) = match (&spec.mismatch, link) {
            (Some(m), Some(l)) => mismatched(&robot, l, m, m.mass),
            _ => (robot.clone(), robot.clone()),
        };
        let model_gait = model_view_in(&model_robot, &planned, &file)?;
        let perturbation = spec
            .perturbation
            .as_ref()
            .map(|p| std::array::from_fn(|j| p.joint_velocity[j]));
        Ok(Setup {
            file,
            robot,
            planned,
            gait_desc,
            plan_friction_ratio: planned_ratio,
            settings,
            link,
            sim_robot,
            model_gait,
            perturbation,
        })
    }

    /// Replays the scenario's gait at `settings` on the simulated robot (pushed if `pushed` and
    /// the scenario pushes), with predictions from the analytic model (not from the simulated
    /// robot).
    fn run(
        &self,
        settings: &SimSettings,
        pushed: bool,
        what: &str,
        progress: &mut dyn FnMut(ScenarioProgress),
    ) -> Result<Validation, ValidateError> {
        self.replay(
            &Run {
                sim_robot: &self.sim_robot,
                model_gait: &self.model_gait,
                settings,
                push: self.perturbation.filter(|_| pushed),
            },
            what,
            progress,
        )
    }

    /// Runs `run` ([`replay_with_progress`]), its failure named by the scenario's file.
    fn replay(
        &self,
        run: &Run,
        what: &str,
        progress: &mut dyn FnMut(ScenarioProgress),
    ) -> Result<Validation, ValidateError> {
        replay_with_progress(run, what, progress).map_err(|source| ValidateError::Sim {
            file: self.file.clone(),
            source,
        })
    }
}

/// The progress marks per half step at which a replay's step is reported.
const PROGRESS_MARKS: f64 = 100.0;

/// One replay, its start, steps (one per hundredth of a half step) and end reported to
/// `progress`.
fn replay_with_progress(
    run: &Run,
    what: &str,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<Validation, crate::sim::SimError> {
    let ts = run.model_gait.ts();
    progress(ScenarioProgress::Replay {
        what: what.to_string(),
        half_steps: run.settings.half_steps,
        ts,
        dt: run.settings.dt,
    });
    // A step is reported when it enters a new hundredth of its half step: the bar moves as
    // smoothly, and a replay on a worker thread sends 100 events per half step to the
    // progress thread instead of one per step (at dt 0.1 ms, 58 times fewer wake-ups).
    let mut shown = None;
    let started = std::time::Instant::now();
    let result = run.replay(&mut |k, t| {
        let mark = (k, (t / ts * PROGRESS_MARKS) as u64);
        if shown != Some(mark) {
            shown = Some(mark);
            progress(ScenarioProgress::Step {
                half_step: k,
                t_half: t,
            })
        }
    });
    if let Ok(v) = &result {
        progress(ScenarioProgress::ReplayDone {
            half_steps_completed: v.replay.half_steps_completed,
            fell: v.replay.fell,
            seconds: started.elapsed().as_secs_f64(),
        });
    }
    result
}

/// The scenario's robot (its `robot` file, or SPEJBL).
pub fn scenario_robot(scn: &Scenario) -> Result<Robot, ValidateError> {
    Robot::load_or_default(scn.robot_path.as_deref()).map_err(|source| ValidateError::Robot {
        file: scn.path.display().to_string(),
        source,
    })
}

/// The scenario's gait: a gait directory, or planned (through the cache).
fn scenario_gait(
    scn: &Scenario,
    robot: &Robot,
    plans: &PlanStore,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<(PlannedGait, Option<String>), ValidateError> {
    let file = scn.path.display().to_string();
    match (&scn.gait_path, plan_spec(scn)) {
        (Some(p), _) => Ok((
            PlannedGait::load(p)
                .map_err(|source| ValidateError::Gait { file, source })?
                .0,
            None,
        )),
        (None, Some(spec)) => match plans.get(robot, spec, &file, progress) {
            // The drop test needs only a double-support posture near the gait's: without a
            // feasible gait it drops from the initial guess's, and says so.
            Err(ValidateError::Infeasible {
                status, violation, ..
            }) if scn.spec.drop.is_some() => {
                let gait = initial_gait(robot, &plan_request(robot, &spec))
                    .map_err(|source| ValidateError::Plan { file, source })?;
                let why = format!(
                    "not planned: the initial guess's posture at T_s = {} s (the planner found no \
                     feasible gait: {status}; max violation {violation:.2e})",
                    spec.ts
                );
                Ok((gait, Some(why)))
            }
            other => other.map(|g| (g, None)),
        },
        (None, None) => Err(ScenarioError::Invalid {
            file,
            key: "gait".into(),
            problem: "give `file` (a gait directory) or `ts` (plan it)".into(),
        }
        .into()),
    }
}

/// The analytic model `model`'s view of `planned` ([`model_view`]), its failure named by the
/// scenario `file`.
fn model_view_in(
    model: &Robot,
    planned: &PlannedGait,
    file: &str,
) -> Result<PlannedGait, ValidateError> {
    model_view(model, planned).map_err(|source| ValidateError::Mismatch {
        file: file.into(),
        source,
    })
}
