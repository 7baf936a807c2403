//! Running one study point: its inputs built from the base and the point's values, the plan
//! (warm-started from the start the scheduler chose, again from the built-in initial guess if
//! that start fails), and the replay in rapier of the planned or the given gait, with the
//! point's friction, gains, model mismatch and push.

use super::apply::{MismatchSpec, PushSpec, Value};
use super::file::{Action, Study};
use super::plans::{BlockPlans, Made};
use super::points::Point;
use super::rng::{Rng, Stream};
use crate::gait::evaluation::FEASIBILITY_TOL;
use crate::gait::{Family, GaitSettings, NP};
use crate::kinematics::size::Size;
use crate::model::{Robot, NJ};
use crate::plan::reference::PlannedGait;
use crate::plan::sweep::active_families;
use crate::plan::{optimize, Plan, PlanError, PlanRequest};
use crate::robot_file::ModelError;
use crate::validate::experiment::{
    failing, mismatched, model_view, plan_friction_ratio, Judged, Run,
};
use crate::validate::scenario::{LinkRef, Mismatch, SimSpec, MAX_PUSH, MISMATCH_FACTOR_RANGE};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Where a plan started.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WarmStart {
    /// The built-in initial guess (no solved point was available, or the warm start failed).
    InitialGuess,
    /// The base plan.
    Base,
    /// The plan of this (earlier) point.
    Point(usize),
}

impl std::fmt::Display for WarmStart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WarmStart::InitialGuess => f.write_str("initial_guess"),
            WarmStart::Base => f.write_str("base"),
            WarmStart::Point(i) => write!(f, "{i}"),
        }
    }
}

/// What a plan gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanOutcome {
    /// The solver's status.
    pub status: String,
    /// Optimal, and every row within the feasibility tolerance.
    pub feasible: bool,
    /// J (N²·m·s), d (m), v (m/s) and the worst scaled row at the final point.
    pub criterion: Option<f64>,
    pub step_length: Option<f64>,
    pub speed: Option<f64>,
    pub max_violation: Option<f64>,
    /// The worst path-constraint value of the dense check between the grid points.
    pub dense_max_violation: Option<f64>,
    /// SQP iterations, over all refinement rounds, and those of the rounds after the first
    /// solve (the warm start carries the parameters, not the refinement rows: each point finds
    /// its own).
    pub iterations: usize,
    pub refinement_iterations: usize,
    pub warm_start: WarmStart,
    /// The plan of `warm_start` taken as it is: this point's plan inputs (robot, gait settings,
    /// speed) are the same as its ([`super::plans`]); nothing was solved.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub reused: bool,
    /// The warm-started solve failed and the plan was solved again from the initial guess.
    pub retried_cold: bool,
    /// Then: how the warm-started solve ended.
    pub warm_status: Option<String>,
    /// Constraint families with an active row at the final point, by total multiplier.
    pub active: Vec<String>,
    /// At an optimum: the family with the largest multiplier; otherwise the most violated one.
    pub limiting: Option<String>,
    /// The 43 parameters of the final point.
    pub params: Vec<f64>,
    /// Wall time of the plan (s).
    pub seconds: f64,
}

impl PlanOutcome {
    /// Where the plan came from, as the study table's `warm_start` column says it: the start
    /// (`initial_guess`, `base` or a point's index), or `same_as_` it when that plan was reused.
    pub fn start_label(&self) -> String {
        if self.reused {
            format!("same_as_{}", self.warm_start)
        } else {
            self.warm_start.to_string()
        }
    }
}

/// What a replay gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayOutcome {
    pub fell: bool,
    pub fall_reason: Option<String>,
    pub half_steps: usize,
    pub half_steps_completed: usize,
    /// Every half step completed without a fall.
    pub walked: bool,
    /// With `[tolerances]`: walked and every tolerance met.
    pub passed: Option<bool>,
    /// The metrics over their tolerance.
    pub failing: Vec<String>,
    /// Ground friction of the replay.
    pub friction: f64,
    /// The push added to the initial joint rates (rad/s), model labelling.
    pub push: Option<Vec<f64>>,
    pub metrics: BTreeMap<String, Option<f64>>,
}

/// One point's record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointResult {
    pub index: usize,
    pub block: usize,
    /// One per variable, as the study file gives it (a value or a factor).
    pub values: Vec<Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub varied: Option<usize>,
    /// The value at each single-valued path the study varies (a factor's result).
    pub absolute: BTreeMap<String, f64>,
    pub plan: Option<PlanOutcome>,
    pub replay: Option<ReplayOutcome>,
    /// Why the point could not be run to its end.
    pub error: Option<String>,
    /// Wall time of the point (s).
    pub seconds: f64,
}

impl PointResult {
    /// The plan is optimal and feasible (or the point does not plan).
    pub fn feasible(&self) -> bool {
        self.error.is_none() && self.plan.as_ref().is_none_or(|p| p.feasible)
    }

    /// Infeasible, an error, or (when replayed) the robot did not walk every half step.
    pub fn failed(&self) -> bool {
        !self.feasible()
            || self
                .replay
                .as_ref()
                .is_some_and(|r| !r.walked || r.passed == Some(false))
    }
}

/// A point's inputs, built and checked.
#[derive(Debug, Clone)]
pub struct Built {
    pub robot: Robot,
    pub settings: GaitSettings,
    pub speed: Option<f64>,
    pub sim: SimSpec,
    pub mismatch: Option<MismatchSpec>,
    pub push: Option<PushSpec>,
    pub absolute: BTreeMap<String, f64>,
}

impl Study {
    /// Builds a point's robot, settings and replay inputs, checking each as its loader would.
    /// Errors are (field, problem), the problem naming the point.
    pub fn build(&self, point: &Point) -> Result<Built, (String, String)> {
        let shown: Vec<String> = self
            .variables
            .iter()
            .zip(&point.values)
            .map(|(v, x)| format!("{} = {x}", v.name))
            .collect();
        let at = |p: String| format!("at point {} ({}): {p}", point.index, shown.join(", "));
        let c = self.config(&point.values).map_err(|(f, p)| (f, at(p)))?;
        let robot = c
            .robot
            .clone()
            .into_robot(&self.robot_label)
            .map_err(|e| match e {
                ModelError::Invalid { field, problem, .. } => {
                    (format!("robot {field}"), at(problem))
                }
                other => ("robot".into(), at(other.to_string())),
            })?;
        // The planner's defaults follow the point's robot (gaps scale with its hip width); the
        // settings the study gives or varies stay.
        let settings =
            super::apply::pin(&GaitSettings::for_robot(&robot), &c.settings, &self.pinned);
        settings
            .validate()
            .map_err(|e| (format!("gait.{}", e.field), at(e.problem)))?;
        if let Some(v) = c.speed {
            crate::plan::check_speed(v).map_err(|p| ("gait.speed".to_string(), at(p)))?;
        }
        c.sim
            .settings(1.0, &Size::of(&robot))
            .validate()
            .map_err(|e| match e {
                crate::sim::SimError::Settings { field, problem } => {
                    (format!("sim.{field}"), at(problem))
                }
                other => ("sim".into(), at(other.to_string())),
            })?;
        if let Some(m) = &c.mismatch {
            let (lo, hi) = MISMATCH_FACTOR_RANGE;
            for (k, v) in [("mass", m.mass), ("inertia", m.inertia), ("com", m.com)] {
                if !(v.is_finite() && (lo..=hi).contains(&v)) {
                    return Err((
                        format!("mismatch.{k}"),
                        at(format!("scale factor must be in [{lo}, {hi}], got {v}")),
                    ));
                }
            }
        }
        if let Some(p) = &c.push {
            check_push(p, self.random_push).map_err(|(f, p)| (f, at(p)))?;
        }
        let mut absolute = BTreeMap::new();
        for v in &self.variables {
            for (t, path) in v.targets.iter().zip(&v.paths) {
                if let (true, Ok(Value::Num(x))) = (t.is_single(), t.get(&c)) {
                    absolute.insert(path.clone(), x);
                }
            }
        }
        Ok(Built {
            robot,
            settings,
            speed: c.speed,
            sim: c.sim,
            mismatch: c.mismatch,
            push: c.push,
            absolute,
        })
    }
}

fn check_push(p: &PushSpec, random: bool) -> Result<(), (String, String)> {
    if let Some(s) = p.size {
        if !(s.is_finite() && (0.0..=MAX_PUSH).contains(&s)) {
            return Err((
                "perturbation.size".into(),
                format!("must be in [0, {MAX_PUSH}] rad/s, got {s}"),
            ));
        }
    }
    if random && p.size.is_none() {
        return Err((
            "perturbation.size".into(),
            "a random direction needs a size (rad/s)".into(),
        ));
    }
    if let Some(v) = &p.joint_velocity {
        if let Some((k, x)) = v
            .iter()
            .enumerate()
            .find(|(_, x)| !(x.is_finite() && x.abs() <= MAX_PUSH))
        {
            return Err((
                format!("perturbation.joint_velocity[{k}]"),
                format!("{x} is not a finite rate within ±{MAX_PUSH} rad/s"),
            ));
        }
        if p.size.is_some() && v.iter().all(|x| *x == 0.0) {
            return Err((
                "perturbation.joint_velocity".into(),
                "a zero push has no direction to give a size".into(),
            ));
        }
    }
    Ok(())
}

/// The push of point `index` (rad/s): the given vector (rescaled to `size`), or `size` along a
/// direction drawn uniformly on the sphere from the study's seed and the point's index.
pub fn push_vector(p: &PushSpec, seed: u64, index: usize) -> [f64; NJ] {
    let norm = |v: &[f64; NJ]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let dir = match p.joint_velocity {
        Some(v) => v,
        None => {
            let mut rng = Rng::for_point(seed, Stream::PushDirection, index);
            std::array::from_fn(|_| rng.normal())
        }
    };
    match p.size {
        Some(s) => {
            let n = norm(&dir);
            if n > 0.0 {
                dir.map(|x| s * x / n)
            } else {
                [0.0; NJ]
            }
        }
        None => dir,
    }
}

/// Plans a point from `start` (the scheduler's warm start); a start that does not define a
/// half step on this robot, or a solve from it that is not optimal and feasible, is retried
/// from the built-in initial guess.
pub fn plan_point(
    study: &Study,
    built: &Built,
    start: Option<(WarmStart, [f64; NP])>,
) -> Result<(PlanOutcome, Plan), PlanError> {
    let t = std::time::Instant::now();
    let mut req = PlanRequest {
        settings: built.settings.clone(),
        speed: built.speed,
        start: start.map(|s| s.1),
        ..PlanRequest::default()
    };
    req.sqp.max_iter = study.max_iter;
    req.sqp.time_limit = f64::INFINITY; // an iteration cap only: reproducible
    let from = start.map_or(WarmStart::InitialGuess, |s| s.0);
    let first = optimize(&built.robot, &req, &mut |_| {});
    let warm = match (start, first) {
        (None, r) => return r.map(|plan| (outcome(&plan, from, None, t), plan)),
        (Some(_), Ok(plan)) if is_feasible(&plan) => {
            return Ok((outcome(&plan, from, None, t), plan))
        }
        (Some(_), r) => r,
    };
    let warm_status = Some(match &warm {
        Ok(w) if w.status.is_feasible() => format!(
            "{}, max violation {:.1e}",
            w.status, w.evaluation.max_violation
        ),
        Ok(w) => format!("{} ({})", w.status, w.result.message),
        Err(e) => e.to_string(),
    });
    req.start = None;
    let cold = optimize(&built.robot, &req, &mut |_| {});
    match (cold, warm.ok()) {
        (Ok(c), Some(w)) if !is_feasible(&c) => Ok((outcome(&w, from, warm_status, t), w)),
        (Ok(c), _) => Ok((outcome(&c, WarmStart::InitialGuess, warm_status, t), c)),
        (Err(_), Some(w)) => Ok((outcome(&w, from, warm_status, t), w)),
        (Err(e), None) => Err(e),
    }
}

/// Optimal (or near-optimal at the solver's noise floor) and feasible on the rows and on the
/// dense check between them ([`crate::plan::PlanStatus`]).
fn is_feasible(plan: &Plan) -> bool {
    plan.status.is_feasible() && plan.evaluation.max_violation <= FEASIBILITY_TOL
}

/// At a feasible plan, the family with the largest multiplier (the first of `active`);
/// otherwise the most violated family, on the rows or on the dense check.
fn limiting_family(plan: &Plan, active: &[Family]) -> Option<Family> {
    if is_feasible(plan) {
        return active.first().copied();
    }
    let ev = &plan.evaluation;
    let rows = ev.worst.iter().map(|w| (w.family, w.value));
    let dense = ev
        .dense
        .worst
        .iter()
        .map(|w| (w.family, w.value - ev.dense.tolerance));
    rows.chain(dense)
        .filter(|(_, v)| *v > 0.0)
        .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|(f, _)| f)
}

fn outcome(
    plan: &Plan,
    from: WarmStart,
    warm_status: Option<String>,
    t: std::time::Instant,
) -> PlanOutcome {
    let ev = &plan.evaluation;
    let finite = |x: f64| x.is_finite().then_some(x);
    let active = active_families(plan);
    let limiting = limiting_family(plan, &active);
    PlanOutcome {
        status: plan.status.to_string(),
        feasible: is_feasible(plan),
        criterion: finite(ev.criterion),
        step_length: finite(ev.step_length),
        speed: finite(ev.speed),
        max_violation: finite(ev.max_violation),
        dense_max_violation: finite(ev.dense.max_violation),
        iterations: plan.iterations,
        refinement_iterations: plan.refinement_iterations,
        warm_start: from,
        reused: false,
        retried_cold: warm_status.is_some(),
        warm_status,
        active: active.iter().map(|f| f.key().to_string()).collect(),
        limiting: limiting.map(|f| f.key().to_string()),
        params: ev.params.to_vec(),
        seconds: t.elapsed().as_secs_f64(),
    }
}

/// Replays `gait` (planned for, or replayed on, the point's robot) with the point's replay
/// settings, mismatch and push, and judges it.
pub fn replay_point(
    study: &Study,
    built: &Built,
    gait: &PlannedGait,
    index: usize,
) -> Result<ReplayOutcome, String> {
    let gait = model_view(&built.robot, gait).map_err(|e| mismatch_error(study, e))?;
    // The harness defaults for the point's robot (gains scale with its size), `[sim]` over them.
    let settings = built
        .sim
        .settings(plan_friction_ratio(&gait), &Size::of(&built.robot));
    let (sim_robot, model_robot) = match &built.mismatch {
        Some(m) => {
            let mm = Mismatch {
                side: m.side,
                link: LinkRef::Index(m.link),
                mass: m.mass,
                inertia: m.inertia,
                com: m.com,
                detect: Vec::new(),
            };
            mismatched(&built.robot, m.link, &mm, m.mass)
        }
        None => (built.robot.clone(), built.robot.clone()),
    };
    let model_gait = model_view(&model_robot, &gait).map_err(|e| mismatch_error(study, e))?;
    let push = built
        .push
        .as_ref()
        .map(|p| push_vector(p, study.seed, index));
    let result = Run {
        sim_robot: &sim_robot,
        model_gait: &model_gait,
        settings: &settings,
        push,
    }
    .replay(&mut |_, _| {})
    .map_err(|e| format!("simulation: {e}"))?;
    let Judged { metrics, verdicts } = Judged::of(&result, &study.tolerances);
    let r = &result.replay;
    let walked = !r.fell && r.half_steps_completed >= settings.half_steps;
    Ok(ReplayOutcome {
        fell: r.fell,
        fall_reason: r.fall_reason.clone(),
        half_steps: settings.half_steps,
        half_steps_completed: r.half_steps_completed,
        walked,
        passed: (!study.tolerances.is_empty()).then(|| walked && verdicts.iter().all(|v| v.pass)),
        failing: failing(&verdicts).map(str::to_string).collect(),
        friction: settings.friction,
        push: push.map(|p| p.to_vec()),
        metrics,
    })
}

/// A model that does not define the point's half step, as the scenario runner words it.
fn mismatch_error(study: &Study, source: crate::gait::GaitError) -> String {
    crate::validate::run::ValidateError::Mismatch {
        file: study.path.display().to_string(),
        source,
    }
    .to_string()
}

/// Runs a point: the plan (if the study plans: the block's plan of the same inputs, or solved
/// from the block's warm start, [`super::plans`]; added to `plans`) and the replay (if it
/// replays, of a feasible plan or of the study's gait). Never fails: a point that cannot be run
/// records why.
pub fn run_point(
    study: &Study,
    point: &Point,
    plans: &mut BlockPlans,
    given: Option<&PlannedGait>,
) -> PointResult {
    let t = std::time::Instant::now();
    let mut r = PointResult {
        index: point.index,
        block: point.block,
        values: point.values.clone(),
        varied: point.varied,
        absolute: BTreeMap::new(),
        plan: None,
        replay: None,
        error: None,
        seconds: 0.0,
    };
    let built = match study.build(point) {
        Ok(b) => b,
        Err((f, p)) => {
            r.error = Some(format!("{f}: {p}"));
            return r;
        }
    };
    r.absolute = built.absolute.clone();
    let mut gait = given.cloned();
    if study.action.plans() {
        let made = match plans.same(&built) {
            Some(m) => Ok(m.reused_by(point.index, &point.values)),
            None => plan_point(study, &built, plans.warm_start(study, point)).map(|(o, plan)| {
                let g = o
                    .feasible
                    .then(|| PlannedGait::from_plan(&built.robot, &plan));
                let me = WarmStart::Point(point.index);
                Made::new(me, &point.values, &built, o, g)
            }),
        };
        match made {
            Ok(m) => {
                gait = m.gait.clone();
                r.plan = Some(m.outcome.clone());
                plans.push(m);
            }
            Err(e) => r.error = Some(format!("plan: {e}")),
        }
    }
    if study.action.validates() && r.error.is_none() {
        if let Some(g) = &gait {
            match replay_point(study, &built, g, point.index) {
                Ok(o) => r.replay = Some(o),
                Err(e) => r.error = Some(e),
            }
        }
    }
    debug_assert!(study.action != Action::Validate || given.is_some());
    r.seconds = t.elapsed().as_secs_f64();
    r
}
