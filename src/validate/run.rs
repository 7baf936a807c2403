//! Running a validation scenario: plan or load the gait, build the simulated and the analytic
//! robot (one of them perturbed by the scenario's model mismatch), replay, compare, and judge
//! every metric against its tolerance. Also the studies some scenarios ask for: the time-step
//! convergence of the model error, the smallest detectable mass error, and push recovery.

use super::calibrate::Calibration;
use super::drop::{drop_test, DropError, DropTest};
use super::floor::{floor_jobs, floors, run_jobs, Floors};
use super::sensitivity::{inertia_visibility, Quantity, Sensitivity, SensitivityRow};
use super::{replay_and_compare, Validation};
use crate::gait::half_step::HalfStep;
use crate::gait::ConstraintSet;
use crate::model::{Robot, NJ};
use crate::optim::IterationLog;
use crate::plan::reference::PlannedGait;
use crate::plan::{optimize, PlanRequest};
use crate::sim::reference::{PlannedImpact, RefSample, Reference};
use crate::sim::settings::SimSettings;
use crate::validate::scenario::{DropSpec, Expect, MismatchSide, Scenario, ScenarioError};
use serde::Serialize;
use std::collections::BTreeMap;

/// The metric the convergence study watches: the normal-force error of Newton–Euler on the
/// simulated motion, stance foot included (its measured motion as the base motion of eq. 4).
/// The rigid-foot variant (`normal_force_rms_frac_weight`, the planner's assumption) adds the
/// stance foot's rocking in the compliant contact, which is not a property of the dynamics.
pub const CENTRAL_METRIC: &str = "mb_normal_force_rms_frac_weight";

/// One metric against its tolerance.
#[derive(Debug, Clone, Serialize)]
pub struct Verdict {
    pub metric: String,
    pub value: Option<f64>,
    pub tolerance: f64,
    pub pass: bool,
}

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
    /// Largest |F_t|/F_n the plan needs (stance over the half step, and the impact impulse).
    pub plan_friction_ratio: f64,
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

/// What a scenario's `[gait]` asks to plan (beside the robot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanSpec {
    pub ts: f64,
    pub speed: Option<f64>,
    /// Swing clearance (m); `None`: the robot's default.
    pub clearance: Option<f64>,
    pub constraints: ConstraintSet,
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

/// Plans are reused across the scenarios of one run (keyed by robot, T_s, speed, swing
/// clearance and constraint set).
#[derive(Default)]
pub struct PlanCache {
    plans: BTreeMap<String, PlannedGait>,
}

impl PlanCache {
    fn get(
        &mut self,
        robot: &Robot,
        spec: PlanSpec,
        file: &str,
        progress: &mut dyn FnMut(ScenarioProgress),
    ) -> Result<PlannedGait, ValidateError> {
        let PlanSpec { ts, speed, .. } = spec;
        let key = Self::key(robot, &spec);
        if let Some(p) = self.plans.get(&key) {
            return Ok(p.clone());
        }
        progress(ScenarioProgress::Planning {
            robot: &robot.name,
            ts,
            speed,
        });
        let req = plan_request(robot, &spec);
        let limit = req.sqp.max_iter;
        let plan = optimize(robot, &req, &mut |log| {
            progress(ScenarioProgress::Iteration { log, limit })
        })
        .map_err(|source| ValidateError::Plan {
            file: file.into(),
            source,
        })?;
        if !plan.evaluation.is_feasible() {
            return Err(ValidateError::Infeasible {
                file: file.into(),
                status: plan.status.to_string(),
                violation: plan
                    .evaluation
                    .max_violation
                    .max(plan.evaluation.dense.max_violation),
            });
        }
        let planned = PlannedGait::from_plan(robot, &plan);
        self.plans.insert(key, planned.clone());
        Ok(planned)
    }

    /// The whole robot description and the plan's spec identify a plan.
    fn key(robot: &Robot, spec: &PlanSpec) -> String {
        format!(
            "{}|{}|{:?}|{:?}|{}",
            robot.to_toml(),
            spec.ts,
            spec.speed,
            spec.clearance,
            spec.constraints
        )
    }

    /// Seeds the cache with an already planned gait (the main job plans once, with progress).
    pub fn insert(&mut self, robot: &Robot, spec: PlanSpec, planned: PlannedGait) {
        self.plans.insert(Self::key(robot, &spec), planned);
    }
}

/// The planner's request for a scenario's plan: the robot's defaults with the spec's T_s, speed,
/// clearance and constraint set.
pub fn plan_request(robot: &Robot, spec: &PlanSpec) -> PlanRequest {
    let mut req = PlanRequest {
        speed: spec.speed,
        ..PlanRequest::for_robot(robot)
    };
    req.settings.ts = spec.ts;
    req.settings.constraints = spec.constraints;
    if let Some(c) = spec.clearance {
        req.settings.swing_clearance = c;
    }
    req
}

/// What a scenario plans (`None` when it replays a gait file, or names neither: its run says
/// which).
pub fn plan_spec(scn: &Scenario) -> Option<PlanSpec> {
    match (&scn.gait_path, scn.spec.gait.ts) {
        (None, Some(ts)) => Some(PlanSpec {
            ts,
            speed: scn.spec.gait.speed,
            clearance: scn.spec.gait.swing_clearance,
            constraints: scn.spec.gait.constraints.unwrap_or_default(),
        }),
        _ => None,
    }
}

/// A reference whose initial joint rates are perturbed (the targets are not).
pub struct Perturbed<'a> {
    pub inner: &'a dyn Reference,
    /// Added to the initial joint rates (rad/s).
    pub dq: [f64; NJ],
}

impl Reference for Perturbed<'_> {
    fn ts(&self) -> f64 {
        self.inner.ts()
    }
    fn sample(&self, t: f64) -> RefSample {
        self.inner.sample(t)
    }
    fn impact(&self) -> PlannedImpact {
        self.inner.impact()
    }
    fn initial_state(&self) -> ([f64; NJ], [f64; NJ]) {
        let (q, dq) = self.inner.initial_state();
        (q, std::array::from_fn(|j| dq[j] + self.dq[j]))
    }
}

/// Largest friction ratio the plan needs: stance reaction on a fine grid, and the impulse.
pub fn plan_friction_ratio(gait: &PlannedGait) -> f64 {
    let ts = gait.ts();
    let mut worst: f64 = 0.0;
    for k in 0..=400 {
        let r = gait.sample(ts * k as f64 / 400.0).reaction.force;
        if r.x > 0.0 {
            worst = worst.max((r.y * r.y + r.z * r.z).sqrt() / r.x);
        }
    }
    let i = gait.half_step.impact.impulse.force;
    if i.x > 0.0 {
        worst = worst.max((i.y * i.y + i.z * i.z).sqrt() / i.x);
    }
    worst
}

/// Each tolerance against its metric.
pub fn judge(
    tolerances: &BTreeMap<String, f64>,
    metrics: &BTreeMap<String, Option<f64>>,
) -> Vec<Verdict> {
    tolerances
        .iter()
        .map(|(k, tol)| {
            let value = metrics.get(k).copied().flatten();
            Verdict {
                metric: k.clone(),
                value,
                tolerance: *tol,
                pass: value.is_some_and(|v| match super::metric_table::worse_when_lower(k) {
                    true => v >= *tol,
                    false => v <= *tol,
                }),
            }
        })
        .collect()
}

/// The metrics of a replay by name.
pub fn metric_map(r: &Validation) -> BTreeMap<String, Option<f64>> {
    r.comparison.metrics.pairs().into_iter().collect()
}

/// The robot with the scenario's mismatch applied at `factor` on the mass (and the file's
/// inertia/COM factors).
fn perturbed(
    robot: &Robot,
    link: usize,
    m: &crate::validate::scenario::Mismatch,
    mass: f64,
) -> Robot {
    robot.scaled(link, mass, m.inertia, m.com)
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
/// nothing).
#[derive(Debug, Clone, Copy)]
pub enum ScenarioProgress<'a> {
    /// A gait is being planned (it was not in the cache).
    Planning {
        robot: &'a str,
        ts: f64,
        speed: Option<f64>,
    },
    /// One SQP iteration of that plan, against the iteration limit.
    Iteration { log: &'a IterationLog, limit: usize },
    /// A replay starts: what it is for (`scenario run`, `convergence study`, `detection, mass
    /// ×1.05`, `the run without the push`), its half steps of duration `ts`, at time step `dt`.
    Replay {
        what: &'a str,
        half_steps: usize,
        ts: f64,
        dt: f64,
    },
    /// One simulated step of that replay: the half step (0-based) and the time within it.
    Step { half_step: usize, t_half: f64 },
    /// That replay ended.
    ReplayDone {
        half_steps_completed: usize,
        fell: bool,
    },
    /// Drop test: `done` of its `states` dropped, at time step `dt`.
    Drops { done: usize, states: usize, dt: f64 },
}

/// Everything a scenario replays: the gait, the simulated robot and the analytic model's view
/// of the gait, the settings, the push.
struct Setup {
    file: String,
    robot: Robot,
    planned: PlannedGait,
    gait_desc: String,
    plan_friction_ratio: f64,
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
    plans: &mut PlanCache,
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
    plans: &mut PlanCache,
    options: RunOptions,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<ScenarioOutcome, ValidateError> {
    let setup = Setup::new(scn, plans, progress)?;
    let spec = &scn.spec;
    if let Some(d) = &spec.drop {
        return drop_scenario(scn, setup, d, progress);
    }
    let result = setup.run(&setup.settings, &setup.model_gait, "scenario run", progress)?;
    let metrics = metric_map(&result);
    let floors = if options.floors {
        Some(floor_study(
            &setup,
            &metrics,
            result.replay.records.len(),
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
    let studies = options.studies;
    let convergence = if studies {
        convergence_study(scn, &setup, progress)?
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
    let recovery = match &spec.perturbation {
        Some(_) if studies => Some(recovery_study(&setup, &result, progress)?),
        _ => None,
    };
    let failed: Vec<&str> = verdicts
        .iter()
        .filter(|v| !v.pass)
        .map(|v| v.metric.as_str())
        .collect();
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
    let failed: Vec<&str> = verdicts
        .iter()
        .filter(|v| !v.pass)
        .map(|v| v.metric.as_str())
        .collect();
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
        planned: Some(setup.model_gait),
    })
}

impl Setup {
    fn new(
        scn: &Scenario,
        plans: &mut PlanCache,
        progress: &mut dyn FnMut(ScenarioProgress),
    ) -> Result<Setup, ValidateError> {
        let file = scn.path.display().to_string();
        let spec = &scn.spec;
        let robot = scenario_robot(scn)?;
        let planned = scenario_gait(scn, &robot, plans, progress)?;
        let gait_desc = match &scn.gait_path {
            Some(p) => p.display().to_string(),
            None => format!(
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
        let ratio = plan_friction_ratio(&planned);
        let settings = scn.sim_settings(ratio, &crate::kinematics::size::Size::of(&robot));
        // The simulated robot and the analytic model.
        let link = scn.mismatch_link(&robot)?;
        let (sim_robot, model_robot) = match (&spec.mismatch, link) {
            (Some(m), Some(l)) => mismatched(&robot, l, m, m.mass),
            _ => (robot.clone(), robot.clone()),
        };
        let model_gait = model_view(&model_robot, &planned, &file)?;
        let perturbation = spec
            .perturbation
            .as_ref()
            .map(|p| std::array::from_fn(|j| p.joint_velocity[j]));
        Ok(Setup {
            file,
            robot,
            planned,
            gait_desc,
            plan_friction_ratio: ratio,
            settings,
            link,
            sim_robot,
            model_gait,
            perturbation,
        })
    }

    /// Replays the scenario's gait (pushed if the scenario says so) at `settings` on the
    /// simulated robot, with predictions from the analytic model (not from the simulated robot).
    fn run(
        &self,
        settings: &SimSettings,
        model: &PlannedGait,
        what: &str,
        progress: &mut dyn FnMut(ScenarioProgress),
    ) -> Result<Validation, ValidateError> {
        let result = match self.perturbation {
            Some(dq) => replay_with_progress(
                &self.sim_robot,
                &model.robot,
                &Perturbed { inner: model, dq },
                settings,
                what,
                progress,
            ),
            None => replay_with_progress(
                &self.sim_robot,
                &model.robot,
                model,
                settings,
                what,
                progress,
            ),
        };
        result.map_err(|source| ValidateError::Sim {
            file: self.file.clone(),
            source,
        })
    }
}

/// One replay, its start, steps and end reported to `progress`.
fn replay_with_progress(
    sim_robot: &Robot,
    model: &Robot,
    reference: &dyn Reference,
    settings: &SimSettings,
    what: &str,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<Validation, crate::sim::SimError> {
    progress(ScenarioProgress::Replay {
        what,
        half_steps: settings.half_steps,
        ts: reference.ts(),
        dt: settings.dt,
    });
    let result = replay_and_compare(sim_robot, model, reference, settings, &mut |k, t| {
        progress(ScenarioProgress::Step {
            half_step: k,
            t_half: t,
        })
    });
    if let Ok(v) = &result {
        progress(ScenarioProgress::ReplayDone {
            half_steps_completed: v.replay.half_steps_completed,
            fell: v.replay.fell,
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
    plans: &mut PlanCache,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<PlannedGait, ValidateError> {
    let file = scn.path.display().to_string();
    match (&scn.gait_path, plan_spec(scn)) {
        (Some(p), _) => Ok(PlannedGait::load(p)
            .map_err(|source| ValidateError::Gait { file, source })?
            .0),
        (None, Some(spec)) => plans.get(robot, spec, &file, progress),
        (None, None) => Err(ScenarioError::Invalid {
            file,
            key: "gait".into(),
            problem: "give `file` (a gait directory) or `ts` (plan it)".into(),
        }
        .into()),
    }
}

/// (simulated robot, analytic model) with the mismatch applied at mass factor `mass` on the
/// side the scenario names.
pub fn mismatched(
    robot: &Robot,
    link: usize,
    m: &crate::validate::scenario::Mismatch,
    mass: f64,
) -> (Robot, Robot) {
    match m.side {
        MismatchSide::Model => (robot.clone(), perturbed(robot, link, m, mass)),
        MismatchSide::Simulator => (perturbed(robot, link, m, mass), robot.clone()),
    }
}

/// The convergence study: the scenario rerun at each of its `convergence` time steps.
fn convergence_study(
    scn: &Scenario,
    setup: &Setup,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<Option<Convergence>, ValidateError> {
    if scn.spec.convergence.is_empty() {
        return Ok(None);
    }
    let rows = in_parallel(&scn.spec.convergence, progress, |&dt, progress| {
        let st = setup.settings.clone().with_dt(dt);
        let r = setup.run(&st, &setup.model_gait, "convergence study", progress)?;
        // The fixed-step column: the same replay without the fine impact windows.
        let fixed_step = if st.fine_impacts() {
            let f = setup.run(
                &st.clone().fixed_step(),
                &setup.model_gait,
                "convergence study, fixed step",
                progress,
            )?;
            let m = metric_map(&f);
            Some(
                IMPACT_METRICS
                    .iter()
                    .map(|k| (k.to_string(), m.get(*k).copied().flatten()))
                    .collect(),
            )
        } else {
            None
        };
        Ok(ConvergenceRow {
            dt,
            metrics: metric_map(&r),
            fixed_step,
            half_steps_completed: r.replay.half_steps_completed,
        })
    })?;
    Ok(Some(convergence_summary(rows, setup.settings.dt)))
}

/// The detection study: the mismatch at each `detect` factor; the smallest one that fails a
/// tolerance.
fn detection_study(
    scn: &Scenario,
    setup: &Setup,
    tolerances: &BTreeMap<String, f64>,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<Option<Detection>, ValidateError> {
    let (Some(m), Some(l)) = (&scn.spec.mismatch, setup.link) else {
        return Ok(None);
    };
    if m.detect.is_empty() {
        return Ok(None);
    }
    let rows = in_parallel(&m.detect, progress, |&factor, progress| {
        let (sim_r, model_r) = mismatched(&setup.robot, l, m, factor);
        // The model drives the feed-forward as well as the predictions, so each factor is
        // simulated anew.
        let g = model_view(&model_r, &setup.planned, &setup.file)?;
        let what = format!("detection, mass ×{factor}");
        let r = replay_with_progress(&sim_r, &g.robot, &g, &setup.settings, &what, progress)
            .map_err(|source| ValidateError::Sim {
                file: setup.file.clone(),
                source,
            })?;
        let v = judge(tolerances, &metric_map(&r));
        let failing: Vec<String> = v
            .iter()
            .filter(|x| !x.pass)
            .map(|x| x.metric.clone())
            .collect();
        Ok(DetectionRow {
            factor,
            detected: !failing.is_empty() || r.replay.fell,
            failing,
        })
    })?;
    let smallest = rows
        .iter()
        .filter(|r| r.detected)
        .map(|r| (r.factor - 1.0).abs())
        .fold(None, |a: Option<f64>, b| Some(a.map_or(b, |a| a.min(b))));
    Ok(Some(Detection {
        link: setup.robot.links[l].name.clone(),
        rows,
        smallest_detected: smallest,
    }))
}

/// The detection table: each link's mass, inertia and centre-of-mass error in the model, tried
/// smallest first until a verdict fails (see [`super::sensitivity`]).
fn sensitivity_study(
    scn: &Scenario,
    setup: &Setup,
    tolerances: &BTreeMap<String, f64>,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<Option<Sensitivity>, ValidateError> {
    let Some(spec) = &scn.spec.sensitivity else {
        return Ok(None);
    };
    // One task per (link, quantity) row: its errors are tried in order, up to the first
    // detected one.
    let cells: Vec<(usize, Quantity)> = (0..setup.robot.links.len())
        .flat_map(|l| Quantity::ALL.map(|q| (l, q)))
        .filter(|(_, q)| !q.errors(spec).is_empty())
        .collect();
    let rows = in_parallel(&cells, progress, |&(l, q), progress| {
        let link = &setup.robot.links[l];
        let errors = q.errors(spec);
        {
            let mut row = SensitivityRow {
                link: link.name.clone(),
                quantity: q,
                smallest_detected: None,
                failing: Vec::new(),
                tried: 0,
            };
            for &e in errors {
                let model_r = q.apply(&setup.robot, l, e);
                let g = model_view(&model_r, &setup.planned, &setup.file)?;
                let what = format!(
                    "detection table, {} {} {}",
                    link.name,
                    q.name(),
                    q.format(e)
                );
                let r = replay_with_progress(
                    &setup.sim_robot,
                    &g.robot,
                    &g,
                    &setup.settings,
                    &what,
                    progress,
                )
                .map_err(|source| ValidateError::Sim {
                    file: setup.file.clone(),
                    source,
                })?;
                row.tried += 1;
                let failing: Vec<String> = judge(tolerances, &metric_map(&r))
                    .into_iter()
                    .filter(|v| !v.pass)
                    .map(|v| v.metric)
                    .collect();
                if !failing.is_empty() || r.replay.fell {
                    row.smallest_detected = Some(e);
                    row.failing = failing;
                    break;
                }
            }
            Ok(row)
        }
    })?;
    let visibility = match spec.inertia.last() {
        Some(&e) => inertia_visibility(&setup.robot, &setup.planned, e, 200),
        None => Vec::new(),
    };
    Ok(Some(Sensitivity {
        rows,
        visibility,
        torque_tolerance: tolerances.get("mb_torque_rms_nm").copied(),
        cop_tolerance: tolerances.get("mb_cop_rms_mm").copied(),
    }))
}

/// `task` on every item on the worker threads ([`crate::parallel::ordered_map`]): the results
/// in the order of `items`, the first error (in that order) if any, and the progress events in
/// the order a sequential run gives them.
fn in_parallel<T: Sync, R: Send>(
    items: &[T],
    progress: &mut dyn FnMut(ScenarioProgress),
    task: impl Fn(&T, &mut dyn FnMut(ScenarioProgress)) -> Result<R, ValidateError> + Sync,
) -> Result<Vec<R>, ValidateError> {
    crate::parallel::ordered_map(
        items,
        |_, item, emit: &mut dyn FnMut(Event)| task(item, &mut |e| emit(Event::of(e))),
        &mut |e: Event| e.emit(progress),
    )
    .into_iter()
    .collect()
}

/// A replay's [`ScenarioProgress`] event, owned (to cross threads).
enum Event {
    Replay {
        what: String,
        half_steps: usize,
        ts: f64,
        dt: f64,
    },
    Step {
        half_step: usize,
        t_half: f64,
    },
    ReplayDone {
        half_steps_completed: usize,
        fell: bool,
    },
    /// Planning events do not occur inside the parallel studies; they are not forwarded.
    Other,
}

impl Event {
    fn of(e: ScenarioProgress) -> Event {
        match e {
            ScenarioProgress::Replay {
                what,
                half_steps,
                ts,
                dt,
            } => Event::Replay {
                what: what.to_string(),
                half_steps,
                ts,
                dt,
            },
            ScenarioProgress::Step { half_step, t_half } => Event::Step { half_step, t_half },
            ScenarioProgress::ReplayDone {
                half_steps_completed,
                fell,
            } => Event::ReplayDone {
                half_steps_completed,
                fell,
            },
            _ => Event::Other,
        }
    }

    fn emit(&self, progress: &mut dyn FnMut(ScenarioProgress)) {
        match self {
            Event::Replay {
                what,
                half_steps,
                ts,
                dt,
            } => progress(ScenarioProgress::Replay {
                what,
                half_steps: *half_steps,
                ts: *ts,
                dt: *dt,
            }),
            &Event::Step { half_step, t_half } => {
                progress(ScenarioProgress::Step { half_step, t_half })
            }
            &Event::ReplayDone {
                half_steps_completed,
                fell,
            } => progress(ScenarioProgress::ReplayDone {
                half_steps_completed,
                fell,
            }),
            Event::Other => {}
        }
    }
}

impl crate::parallel::Coalesce for Event {
    fn replaced_by(&self, next: &Event) -> bool {
        matches!((self, next), (Event::Step { .. }, Event::Step { .. }))
    }
}

/// The floor estimate: the scenario's run repeated at the refined steps and the contact
/// variants ([`floor_jobs`], one independent job each), then [`floors`].
fn floor_study(
    setup: &Setup,
    metrics: &BTreeMap<String, Option<f64>>,
    steps: usize,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<Floors, ValidateError> {
    let jobs = floor_jobs(&setup.settings, steps as f64);
    let results = run_jobs(jobs.clone(), |job| {
        let what = format!("floor, {}", job.label);
        setup
            .run(&job.settings, &setup.model_gait, &what, progress)
            .map(|r| metric_map(&r))
    });
    let job_metrics = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(floors(setup.settings.dt, metrics, &jobs, &job_metrics))
}

/// Push recovery: the pushed run against the same run without the push.
fn recovery_study(
    setup: &Setup,
    result: &Validation,
    progress: &mut dyn FnMut(ScenarioProgress),
) -> Result<Recovery, ValidateError> {
    // The same run without the push sets the level the tracking must come back to.
    let g = &setup.model_gait;
    let unperturbed = replay_with_progress(
        &setup.sim_robot,
        &g.robot,
        g,
        &setup.settings,
        "the run without the push",
        progress,
    )
    .map_err(|source| ValidateError::Sim {
        file: setup.file.clone(),
        source,
    })?;
    Ok(recovery_summary(result, &unperturbed))
}

/// The planned parameters seen by another model of the robot: same postures and intermediate
/// configurations, the model's own impact map and torques.
pub fn model_view(
    model: &Robot,
    planned: &PlannedGait,
    file: &str,
) -> Result<PlannedGait, ValidateError> {
    if *model == planned.robot {
        return Ok(planned.clone());
    }
    let settings = crate::gait::GaitSettings {
        ts: planned.ts(),
        ..crate::gait::GaitSettings::for_robot(model)
    };
    let half_step = HalfStep::build(model, &settings, &planned.params).map_err(|source| {
        ValidateError::Mismatch {
            file: file.into(),
            source,
        }
    })?;
    Ok(PlannedGait {
        robot: model.clone(),
        params: planned.params,
        half_step,
        // The planned gait's J (gait.json's), not the other model's view of it.
        criterion: planned.criterion,
    })
}

fn convergence_summary(rows: Vec<ConvergenceRow>, nominal_dt: f64) -> Convergence {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| {
            r.metrics
                .get(CENTRAL_METRIC)
                .copied()
                .flatten()
                .filter(|v| *v > 0.0)
                .map(|v| (r.dt.ln(), v.ln()))
        })
        .collect();
    let order = if pts.len() >= 2 {
        let n = pts.len() as f64;
        let (mx, my) = (
            pts.iter().map(|p| p.0).sum::<f64>() / n,
            pts.iter().map(|p| p.1).sum::<f64>() / n,
        );
        let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
        let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        Some(sxy / sxx)
    } else {
        None
    };
    let mut sorted: Vec<&ConvergenceRow> = rows.iter().collect();
    sorted.sort_by(|a, b| b.dt.total_cmp(&a.dt));
    let vals: Vec<Option<f64>> = sorted
        .iter()
        .map(|r| r.metrics.get(CENTRAL_METRIC).copied().flatten())
        .collect();
    let monotone = vals
        .windows(2)
        .all(|w| matches!((w[0], w[1]), (Some(a), Some(b)) if b < a));
    let last_gain = match (
        vals.len() >= 2,
        vals.last().copied().flatten(),
        vals.get(vals.len().saturating_sub(2)).copied().flatten(),
    ) {
        (true, Some(b), Some(a)) if a > 0.0 => 1.0 - b / a,
        _ => 0.0,
    };
    let note = if last_gain < 0.2 {
        format!(
            "the error plateaus (last halving of dt gained {:.0} %): what remains is not the time step but the \
             contact model — rapier's compliant contact (the stance foot rocks and sinks by a fraction of a mm, \
             which the fixed-foot model cannot see; the moving-base `mb_` metrics show how much of it that is) \
             and impacts spread over several steps instead of an instantaneous jump",
            100.0 * last_gain
        )
    } else {
        format!(
            "the error is still shrinking at the smallest step (last halving gained {:.0} %)",
            100.0 * last_gain
        )
    };
    let (impacts_converge, impact_note) = impact_convergence(&sorted, nominal_dt);
    Convergence {
        observed_order: order,
        monotone,
        impacts_converge,
        note,
        impact_note,
        rows,
    }
}

/// The impact errors across the time steps (`sorted` coarsest first): at the finest step at
/// most half their value at the scenario's own step `nominal_dt`, and at no finer step above
/// it; and where they stop improving.
fn impact_convergence(sorted: &[&ConvergenceRow], nominal_dt: f64) -> (bool, String) {
    let mut ok = sorted.len() >= 2;
    let mut parts = Vec::new();
    for key in IMPACT_METRICS {
        // The fixed-step values where the row has them: with fine impact windows the impact
        // errors are those of the fine step at every dt.
        let vals: Vec<(f64, f64)> = sorted
            .iter()
            .filter_map(|r| {
                r.fixed_step
                    .as_ref()
                    .unwrap_or(&r.metrics)
                    .get(key)
                    .copied()
                    .flatten()
                    .map(|v| (r.dt, v))
            })
            .collect();
        let reference = vals.iter().copied().min_by(|a, b| {
            (a.0 - nominal_dt)
                .abs()
                .total_cmp(&(b.0 - nominal_dt).abs())
        });
        let (Some(r), Some(last)) = (reference, vals.last()) else {
            ok = false;
            continue;
        };
        let finer: Vec<&(f64, f64)> = vals.iter().filter(|v| v.0 < r.0).collect();
        let best = vals
            .iter()
            .copied()
            .fold(r, |a, b| if b.1 < a.1 { b } else { a });
        ok &= !finer.is_empty() && last.1 <= 0.5 * r.1 && finer.iter().all(|v| v.1 <= r.1);
        parts.push(format!(
            "`{key}` {:.3} at {} s → {:.3} at {} s (smallest {:.3} at {} s)",
            r.1, r.0, last.1, last.0, best.1, best.0
        ));
    }
    (ok, parts.join("; "))
}

/// RMS joint tracking error of each half step (rad).
fn tracking_per_half_step(result: &Validation) -> Vec<f64> {
    let mut per: BTreeMap<usize, (f64, usize)> = BTreeMap::new();
    for r in &result.replay.records {
        if r.holding {
            continue;
        }
        let e = per.entry(r.half_step).or_insert((0.0, 0));
        for j in 0..NJ {
            e.0 += (r.q[j] - r.q_ref[j]).powi(2);
        }
        e.1 += NJ;
    }
    per.values().map(|(s, n)| (s / *n as f64).sqrt()).collect()
}

/// Recovered: the robot did not fall, and in the last half step the tracking error is back
/// within 10 % of the unperturbed run's.
fn recovery_summary(result: &Validation, unperturbed: &Validation) -> Recovery {
    let rms = tracking_per_half_step(result);
    let base = tracking_per_half_step(unperturbed);
    let (last, base_last) = (
        rms.last().copied(),
        base.get(rms.len().saturating_sub(1)).copied(),
    );
    let recovered = !result.replay.fell
        && matches!((last, base_last), (Some(l), Some(b)) if l <= 1.1 * b + 1e-6);
    let note = match (result.replay.fell, last, base_last) {
        (true, _, _) => format!("the robot fell: {}", result.replay.fall_reason.as_deref().unwrap_or("unknown")),
        (false, Some(l), Some(b)) => format!(
            "{}: the last half step tracks to {:.3} mrad RMS against {:.3} mrad without the push (first half step {:.3} mrad)",
            if recovered { "recovered" } else { "not recovered within the run" },
            l * 1e3,
            b * 1e3,
            rms[0] * 1e3
        ),
        _ => "not enough half steps to judge".into(),
    };
    Recovery {
        tracking_rms_per_half_step: rms,
        recovered,
        note,
    }
}

/// The scenarios `gaitlab validate --robot ROBOT.toml` runs on a robot with no scenario file,
/// each calibrated in memory from its own clean run ([`Scenario::self_calibrate`]):
///
/// * `<name>_walk`: its gait planned at T_s (`ts`, or SPEJBL's 0.58 s × √(length ratio),
///   rounded to 0.05 s and at most 1 s: the planner's own time scaling), ten half steps at the
///   harness defaults scaled by its size, with its floors;
/// * `<name>_drop`: the drop test (12 states) with SPEJBL's speeds and flight scaled by √length
///   (the same Froude number) and joint rates by 1/√length;
/// * `<name>_sensitivity`: three half steps and the detection table — each link's mass,
///   inertia and centre of mass wrong in the model, judged against the tolerances calibrated
///   on the clean run (its floors and errors), so the verdicts are not the clean run against
///   itself. Centre-of-mass shifts scale with the leg length.
pub fn robot_scenarios(
    robot_path: &std::path::Path,
    ts: Option<f64>,
) -> Result<Vec<Scenario>, ValidateError> {
    use crate::validate::scenario::{GaitSpec, ScenarioFile, SimSpec};
    let file = robot_path.display().to_string();
    let robot =
        Robot::load_or_default(Some(robot_path)).map_err(|source| ValidateError::Robot {
            file: file.clone(),
            source,
        })?;
    let size = crate::kinematics::size::Size::of(&robot);
    let ts = ts.unwrap_or_else(|| ((0.58 * size.time() / 0.05).round() * 0.05).clamp(0.4, 1.0));
    let name: String = robot
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(60)
        .collect();
    let name = if name.is_empty() {
        "robot".to_string()
    } else {
        name
    };
    let gait = GaitSpec {
        file: None,
        ts: Some(ts),
        speed: None,
        swing_clearance: None,
        constraints: None,
    };
    let base = |suffix: &str, description: String, sim: SimSpec| ScenarioFile {
        name: format!("{name}_{suffix}"),
        description,
        robot: None,
        expect: Expect::Pass,
        gait: gait.clone(),
        sim,
        mismatch: None,
        perturbation: None,
        tolerances: BTreeMap::new(),
        calibration: None,
        judge: None,
        expect_fail: Vec::new(),
        convergence: Vec::new(),
        drop: None,
        sensitivity: None,
    };
    let walk = base(
        "walk",
        format!("{} walking its own planned gait (T_s = {ts} s), ten half steps: the model's error per metric against the simulator's floor.", robot.name),
        SimSpec { half_steps: Some(10), ..SimSpec::default() },
    );
    // The drop test's values are written at SPEJBL's size; `drop_test` scales them with the
    // robot (equal Froude number, see `validate::drop`). Four substeps and a 1 % posture spread
    // are the humanoid drop test's measured settings (scenarios/humanoid_drop.toml).
    let drop = ScenarioFile {
        drop: Some(DropSpec {
            states: 12,
            seed: 9,
            approach_speed: [0.1, 0.4],
            tangential_speed: 0.1,
            rise_speed: [0.2, 0.5],
            joint_rate: 0.5,
            posture_spread: 0.01,
            flight: 0.012,
        }),
        ..base(
            "drop",
            format!("The drop test of {}'s impact map: 12 seeded landings, speeds scaled with its size.", robot.name),
            SimSpec { dt: Some(1e-4), solver_iterations: Some(4), ..SimSpec::default() },
        )
    };
    let l = size.length;
    let sensitivity = ScenarioFile {
        sensitivity: Some(crate::validate::sensitivity::SensitivitySpec {
            mass: vec![0.01, 0.05, 0.2],
            inertia: vec![0.2, 1.0],
            com_mm: vec![2.0 * l, 5.0 * l, 20.0 * l],
        }),
        ..base(
            "sensitivity",
            format!("{}: three half steps and the detection table, judged against the tolerances calibrated on the clean run.", robot.name),
            SimSpec { half_steps: Some(3), ..SimSpec::default() },
        )
    };
    Ok([walk, drop, sensitivity]
        .into_iter()
        .map(|spec| Scenario {
            path: robot_path.to_path_buf(),
            robot_path: Some(robot_path.to_path_buf()),
            gait_path: None,
            calibration_path: None,
            calibration: None,
            self_calibrate: true,
            spec,
        })
        .collect())
}
