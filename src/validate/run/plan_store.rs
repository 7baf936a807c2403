//! Plans reused across the scenarios of one run, and what a scenario asks the planner for.

use super::*;
use crate::fingerprint::Fingerprint;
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

/// Plans are reused across the scenarios of one run: a plan is stored under the content hash
/// ([`Fingerprint`]) of the whole robot description and the spec (T_s, speed, swing clearance,
/// constraint set), and found again only by an equal robot and spec (a hash collision plans
/// anew). Shared by scenarios running on several threads: the first to ask for a plan plans it,
/// the others asking for the same one wait for it. An infeasible answer is kept too (the
/// planner is deterministic: the next scenario asking reports it under its own file without
/// planning again); a planner error is not (the next one tries again and reports its own).
#[derive(Default)]
pub struct PlanStore {
    plans: Mutex<BTreeMap<u64, Vec<Stored>>>,
}

/// The planner's answer: the planned gait, or its status and worst violation when the plan
/// is not feasible.
type Answer = Result<PlannedGait, (String, f64)>;

/// One stored plan (or the slot of one being planned) and what it answers.
struct Stored {
    robot: Robot,
    spec: PlanSpec,
    plan: Arc<Mutex<Option<Answer>>>,
}

impl PlanStore {
    pub(super) fn get(
        &self,
        robot: &Robot,
        spec: PlanSpec,
        file: &str,
        progress: &mut dyn FnMut(ScenarioProgress),
    ) -> Result<PlannedGait, ValidateError> {
        let PlanSpec { ts, speed, .. } = spec;
        let slot = self.slot(robot, &spec);
        let mut slot = slot.lock().unwrap_or_else(|e| e.into_inner());
        let infeasible = |(status, violation): (String, f64)| ValidateError::Infeasible {
            file: file.into(),
            status,
            violation,
        };
        if let Some(answer) = &*slot {
            return answer.clone().map_err(infeasible);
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
        let answer = if plan.evaluation.is_feasible() {
            Ok(PlannedGait::from_plan(robot, &plan))
        } else {
            Err((
                plan.status.to_string(),
                plan.evaluation
                    .max_violation
                    .max(plan.evaluation.dense.max_violation),
            ))
        };
        *slot = Some(answer.clone());
        answer.map_err(infeasible)
    }

    /// The content hash of a robot and a plan's spec.
    fn key(robot: &Robot, spec: &PlanSpec) -> u64 {
        let mut h = Fingerprint::new();
        h.add(robot.to_toml().as_bytes());
        h.add(
            format!(
                "{:?}",
                (spec.ts, spec.speed, spec.clearance, spec.constraints)
            )
            .as_bytes(),
        );
        h.value()
    }

    /// Stores an already planned gait (the main job plans once, with progress).
    pub fn insert(&self, robot: &Robot, spec: PlanSpec, planned: PlannedGait) {
        let slot = self.slot(robot, &spec);
        *slot.lock().unwrap_or_else(|e| e.into_inner()) = Some(Ok(planned));
    }

    /// The slot of the plan of `robot` and `spec`, made empty if new.
    fn slot(&self, robot: &Robot, spec: &PlanSpec) -> Arc<Mutex<Option<Answer>>> {
        let mut plans = self.plans.lock().unwrap_or_else(|e| e.into_inner());
        let same = plans.entry(Self::key(robot, spec)).or_default();
        match same.iter().find(|s| s.robot == *robot && s.spec == *spec) {
            Some(s) => s.plan.clone(),
            None => {
                let plan = Arc::<Mutex<Option<Answer>>>::default();
                same.push(Stored {
                    robot: robot.clone(),
                    spec: *spec,
                    plan: plan.clone(),
                });
                plan
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_is_found_by_an_equal_robot_and_spec_only() {
        let a = Robot::load_or_default(None).unwrap();
        let b = a.scaled(6, 1.01, 1.0, 1.0);
        let spec = PlanSpec {
            ts: 0.58,
            speed: None,
            clearance: None,
            constraints: ConstraintSet::default(),
        };
        let other = PlanSpec { ts: 0.6, ..spec };
        let store = PlanStore::default();
        let s = store.slot(&a, &spec);
        assert!(Arc::ptr_eq(&s, &store.slot(&a.clone(), &spec)));
        assert!(!Arc::ptr_eq(&s, &store.slot(&b, &spec)));
        assert!(!Arc::ptr_eq(&s, &store.slot(&a, &other)));
        assert_ne!(PlanStore::key(&a, &spec), PlanStore::key(&b, &spec));
        // A hash collision: b's plan stored under a's hash is not a's.
        let collided = PlanStore::default();
        let planted = collided.slot(&b, &spec);
        let moved = collided
            .plans
            .lock()
            .unwrap()
            .remove(&PlanStore::key(&b, &spec))
            .unwrap();
        collided
            .plans
            .lock()
            .unwrap()
            .insert(PlanStore::key(&a, &spec), moved);
        assert!(!Arc::ptr_eq(&planted, &collided.slot(&a, &spec)));
        assert!(Arc::ptr_eq(
            &planted,
            &collided.plans.lock().unwrap()[&PlanStore::key(&a, &spec)][0].plan
        ));
    }

    /// An infeasible answer stays in the store: the next scenario asking gets it under its own
    /// file without planning (a plan of this feasible spec would succeed if it planned).
    #[test]
    fn an_infeasible_answer_is_reported_again_without_planning() {
        let robot = Robot::load_or_default(None).unwrap();
        let spec = PlanSpec {
            ts: 0.58,
            speed: None,
            clearance: None,
            constraints: ConstraintSet::default(),
        };
        let store = PlanStore::default();
        *store.slot(&robot, &spec).lock().unwrap() = Some(Err(("numerical failure".into(), 3.0)));
        let mut events = 0;
        match store.get(&robot, spec, "b.toml", &mut |_| events += 1) {
            Err(ValidateError::Infeasible {
                file,
                status,
                violation,
            }) => {
                assert_eq!(
                    (file.as_str(), status.as_str(), violation),
                    ("b.toml", "numerical failure", 3.0)
                );
            }
            other => panic!("{:?}", other.map(|_| ())),
        }
        assert_eq!(events, 0, "it planned");
    }
}
