//! Plans reused across the scenarios of one run, and what a scenario asks the planner for.

use super::*;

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
/// clearance and constraint set).
#[derive(Default)]
pub struct PlanCache {
    plans: BTreeMap<String, PlannedGait>,
}

impl PlanCache {
    pub(super) fn get(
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
