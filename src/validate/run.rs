//! Running a validation scenario: plan or load the gait, build the simulated and the analytic
//! robot (one of them perturbed by the scenario's model mismatch), replay, compare, and judge
//! every metric against its tolerance. Also the studies some scenarios ask for: the time-step
//! convergence of the model error, the smallest detectable mass error, and push recovery.

use super::{replay_and_compare, Validation};
use crate::gait::half_step::HalfStep;
use crate::gait::ConstraintSet;
use crate::model::{Robot, NJ};
use crate::plan::reference::PlannedGait;
use crate::plan::{optimize, PlanRequest};
use crate::sim::reference::{PlannedImpact, RefSample, Reference};
use crate::sim::settings::SimSettings;
use crate::validate::scenario::{Expect, MismatchSide, Scenario, ScenarioError};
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
    pub half_steps_completed: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct Convergence {
    pub rows: Vec<ConvergenceRow>,
    /// Least-squares slope of log(error) against log(dt) for [`CENTRAL_METRIC`].
    pub observed_order: Option<f64>,
    /// Whether the error shrinks at every halving of the step.
    pub monotone: bool,
    pub note: String,
}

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
    #[serde(skip)]
    pub replay: Option<Validation>,
    #[serde(skip)]
    pub planned: Option<PlannedGait>,
}

#[derive(Debug, thiserror::Error)]
pub enum ValidateError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Robot(#[from] crate::robot_file::ModelError),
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
    #[error("{file}: simulation: {source}")]
    Sim {
        file: String,
        #[source]
        source: crate::sim::SimError,
    },
}

/// Plans are reused across the scenarios of one run (keyed by robot, T_s and speed).
#[derive(Default)]
pub struct PlanCache {
    plans: BTreeMap<String, PlannedGait>,
}

impl PlanCache {
    fn get(
        &mut self,
        robot: &Robot,
        (ts, speed, constraints): (f64, Option<f64>, ConstraintSet),
        file: &str,
        quiet: bool,
    ) -> Result<PlannedGait, ValidateError> {
        let key = Self::key(robot, ts, speed, constraints);
        if let Some(p) = self.plans.get(&key) {
            return Ok(p.clone());
        }
        if !quiet {
            eprintln!(
                "  planning the {} gait (T_s = {ts} s{}, constraint set {constraints})",
                robot.name,
                speed.map(|v| format!(", {v} m/s")).unwrap_or_default()
            );
        }
        let mut req = PlanRequest {
            speed,
            ..PlanRequest::default()
        };
        req.settings.ts = ts;
        req.settings.constraints = constraints;
        let plan = optimize(robot, &req, &mut |_| {}).map_err(|source| ValidateError::Plan {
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

    /// The whole robot description, T_s, the speed and the constraint set identify a plan.
    fn key(robot: &Robot, ts: f64, speed: Option<f64>, constraints: ConstraintSet) -> String {
        format!("{}|{ts}|{speed:?}|{constraints}", robot.to_toml())
    }

    /// Seeds the cache with an already planned gait (the main job plans once, with progress).
    pub fn insert(
        &mut self,
        robot: &Robot,
        ts: f64,
        speed: Option<f64>,
        constraints: ConstraintSet,
        planned: PlannedGait,
    ) {
        self.plans
            .insert(Self::key(robot, ts, speed, constraints), planned);
    }
}

/// A reference whose initial joint rates are perturbed (the targets are not).
struct Perturbed<'a> {
    inner: &'a dyn Reference,
    dq: [f64; NJ],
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

fn judge(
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
                pass: value.is_some_and(|v| v <= *tol),
            }
        })
        .collect()
}

fn metric_map(r: &Validation) -> BTreeMap<String, Option<f64>> {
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

/// Runs one scenario. `plans` caches planned gaits across scenarios.
pub fn run_scenario(
    scn: &Scenario,
    plans: &mut PlanCache,
    quiet: bool,
) -> Result<ScenarioOutcome, ValidateError> {
    let file = scn.path.display().to_string();
    let spec = &scn.spec;
    let robot = Robot::load_or_default(scn.robot_path.as_deref())?;
    let planned = match (&scn.gait_path, spec.gait.ts) {
        (Some(p), _) => {
            PlannedGait::load(p)
                .map_err(|source| ValidateError::Gait {
                    file: file.clone(),
                    source,
                })?
                .0
        }
        (None, Some(ts)) => plans.get(
            &robot,
            (ts, spec.gait.speed, spec.gait.constraints.unwrap_or_default()),
            &file,
            quiet,
        )?,
        (None, None) => {
            return Err(ScenarioError::Invalid {
                file,
                key: "gait".into(),
                problem: "give `file` (a gait directory) or `ts` (plan it)".into(),
            }
            .into())
        }
    };
    let gait_desc = match &scn.gait_path {
        Some(p) => p.display().to_string(),
        None => format!(
            "planned: T_s = {} s{}, constraint set {}",
            planned.ts(),
            spec.gait
                .speed
                .map(|v| format!(", speed {v} m/s"))
                .unwrap_or_default(),
            spec.gait.constraints.unwrap_or_default()
        ),
    };
    let ratio = plan_friction_ratio(&planned);

    // Simulator settings.
    let mut settings = SimSettings::default();
    let s = &spec.sim;
    if let Some(v) = s.dt {
        settings = settings.with_dt(v);
    }
    if let Some(v) = s.solver_iterations {
        settings.solver_iterations = v;
    }
    if let Some(v) = s.half_steps {
        settings.half_steps = v;
    }
    settings.friction = match (s.friction, s.friction_fraction_of_plan) {
        (Some(mu), _) => mu,
        (None, Some(f)) => f * ratio,
        (None, None) => settings.friction,
    };
    if s.kp.is_some() || s.kd.is_some() {
        settings = settings.clone().with_gains(
            s.kp.unwrap_or(settings.kp[0]),
            s.kd.unwrap_or(settings.kd[0]),
        );
    }

    // The simulated robot and the analytic model.
    let link = scn.mismatch_link(&robot)?;
    let (sim_robot, model_robot) = match (&spec.mismatch, link) {
        (Some(m), Some(l)) => match m.side {
            MismatchSide::Model => (robot.clone(), perturbed(&robot, l, m, m.mass)),
            MismatchSide::Simulator => (perturbed(&robot, l, m, m.mass), robot.clone()),
        },
        _ => (robot.clone(), robot.clone()),
    };
    let model_gait = model_view(&model_robot, &planned, &file)?;

    let perturbation = spec
        .perturbation
        .as_ref()
        .map(|p| std::array::from_fn(|j| p.joint_velocity[j]));
    let run = |settings: &SimSettings, model: &PlannedGait| -> Result<Validation, ValidateError> {
        let mut last = usize::MAX;
        let mut progress = |k: usize, _t: f64| {
            if !quiet && k < settings.half_steps && k != last {
                last = k;
                eprint!(
                    "\r  {}: dt {} s, half step {}/{}   ",
                    spec.name,
                    settings.dt,
                    k + 1,
                    settings.half_steps
                );
            }
        };
        // Predictions come from the analytic model, not from the simulated robot.
        let result = match perturbation {
            Some(dq) => replay_and_compare(
                &sim_robot,
                &model.robot,
                &Perturbed { inner: model, dq },
                settings,
                &mut progress,
            ),
            None => replay_and_compare(&sim_robot, &model.robot, model, settings, &mut progress),
        };
        if !quiet {
            eprint!("\r{:60}\r", "");
        }
        result.map_err(|source| ValidateError::Sim {
            file: file.clone(),
            source,
        })
    };
    let result = run(&settings, &model_gait)?;
    let metrics = metric_map(&result);
    let verdicts = judge(&spec.tolerances, &metrics);
    let passed = !result.replay.fell
        && result.replay.half_steps_completed >= settings.half_steps
        && verdicts.iter().all(|v| v.pass);

    let convergence = if spec.convergence.is_empty() {
        None
    } else {
        let mut rows = Vec::new();
        for &dt in &spec.convergence {
            let st = settings.clone().with_dt(dt);
            let r = run(&st, &model_gait)?;
            rows.push(ConvergenceRow {
                dt,
                metrics: metric_map(&r),
                half_steps_completed: r.replay.half_steps_completed,
            });
        }
        Some(convergence_summary(rows))
    };

    let detection = match (&spec.mismatch, link) {
        (Some(m), Some(l)) if !m.detect.is_empty() => {
            let mut rows = Vec::new();
            for &factor in &m.detect {
                let (sim_r, model_r) = match m.side {
                    MismatchSide::Model => (robot.clone(), perturbed(&robot, l, m, factor)),
                    MismatchSide::Simulator => (perturbed(&robot, l, m, factor), robot.clone()),
                };
                // The model drives the feed-forward as well as the predictions, so each factor
                // is simulated anew.
                let g = model_view(&model_r, &planned, &file)?;
                let r = replay_and_compare(&sim_r, &g.robot, &g, &settings, &mut |_, _| {})
                    .map_err(|source| ValidateError::Sim {
                        file: file.clone(),
                        source,
                    })?;
                let v = judge(&spec.tolerances, &metric_map(&r));
                let failing: Vec<String> = v
                    .iter()
                    .filter(|x| !x.pass)
                    .map(|x| x.metric.clone())
                    .collect();
                rows.push(DetectionRow {
                    factor,
                    detected: !failing.is_empty() || r.replay.fell,
                    failing,
                });
            }
            let smallest = rows
                .iter()
                .filter(|r| r.detected)
                .map(|r| (r.factor - 1.0).abs())
                .fold(None, |a: Option<f64>, b| Some(a.map_or(b, |a| a.min(b))));
            Some(Detection {
                link: robot.links[l].name.clone(),
                rows,
                smallest_detected: smallest,
            })
        }
        _ => None,
    };

    let recovery = match &spec.perturbation {
        Some(_) => {
            // The same run without the push sets the level the tracking must come back to.
            let unperturbed = replay_and_compare(
                &sim_robot,
                &model_gait.robot,
                &model_gait,
                &settings,
                &mut |_, _| {},
            )
            .map_err(|source| ValidateError::Sim {
                file: file.clone(),
                source,
            })?;
            Some(recovery_summary(&result, &unperturbed))
        }
        None => None,
    };
    let as_expected = match spec.expect {
        Expect::Pass => passed,
        Expect::Fail => !passed,
        Expect::Report => true,
    };
    Ok(ScenarioOutcome {
        name: spec.name.clone(),
        description: spec.description.clone(),
        expect: spec.expect,
        robot: robot.name.clone(),
        gait: gait_desc,
        friction: settings.friction,
        plan_friction_ratio: ratio,
        dt: settings.dt,
        half_steps: settings.half_steps,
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
        replay: Some(result),
        planned: Some(model_gait),
    })
}

/// The planned parameters seen by another model of the robot: same postures and intermediate
/// configurations, the model's own impact map and torques.
fn model_view(
    model: &Robot,
    planned: &PlannedGait,
    file: &str,
) -> Result<PlannedGait, ValidateError> {
    if *model == planned.robot {
        return Ok(planned.clone());
    }
    let settings = crate::gait::GaitSettings {
        ts: planned.ts(),
        ..crate::gait::GaitSettings::default()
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
    })
}

fn convergence_summary(rows: Vec<ConvergenceRow>) -> Convergence {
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
    Convergence {
        rows,
        observed_order: order,
        monotone,
        note,
    }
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
