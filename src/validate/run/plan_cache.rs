//! Plans reused across the scenarios of one run, and what a scenario asks the planner for.

use super::*;
use std::sync::{Arc, Mutex};

/// What a scenario's `[gait]` asks to plan (beside the robot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanSpec {
    pub ts: f64,
    pub speed: Option<f64>,
    /// Swing clearance (m); `None`: the robot's default.
    pub clearance: Option<f64>,
    pub constraints: ConstraintSet,
}

/// Plans are reused across the scenarios of one run (keyed by robot, T_s, speed, swing
/// clearance and constraint set). Shared by scenarios running on several threads: the first
/// to ask for a plan plans it, the others asking for the same one wait for it (a plan that
/// fails is not kept: the next scenario asking tries again and reports its own failure).
#[derive(Default)]
pub struct PlanCache {
    plans: Mutex<BTreeMap<String, Arc<Mutex<Option<PlannedGait>>>>>,
}

impl PlanCache {
    pub(super) fn get(
        &self,
        robot: &Robot,
        spec: PlanSpec,
        file: &str,
        progress: &mut dyn FnMut(ScenarioProgress),
    ) -> Result<PlannedGait, ValidateError> {
        let PlanSpec { ts, speed, .. } = spec;
        let slot = self.slot(Self::key(robot, &spec));
        let mut slot = slot.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = &*slot {
            return Ok(p.clone());
        }
        progress(ScenarioProgress::Planning {
            robot: robot.name.clone(),
            ts,
            speed,
        });
        let req = plan_request(robot, &spec);
        let limit = req.sqp.max_iter;
        let plan = optimize(robot, &req, &mut |log| {
            progress(ScenarioProgress::Iteration {
                log: Box::new(log.clone()),
                limit,
            })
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
        *slot = Some(planned.clone());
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
    pub fn insert(&self, robot: &Robot, spec: PlanSpec, planned: PlannedGait) {
        let slot = self.slot(Self::key(robot, &spec));
        *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(planned);
    }

    /// The slot of plan `key`, made empty if new.
    fn slot(&self, key: String) -> Arc<Mutex<Option<PlannedGait>>> {
        let mut plans = self.plans.lock().unwrap_or_else(|e| e.into_inner());
        plans.entry(key).or_default().clone()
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
