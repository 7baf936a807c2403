//! The plans a block of study points has made, which each next point of the block reuses or
//! starts from ([`super::schedule`]).
//!
//! A point whose plan inputs — the robot, the gait settings and the speed — equal those of the
//! base's feasible plan or of a feasible plan of an earlier point of its block takes that plan as
//! it is, without solving: solved again from another start it would reach the same optimum to the
//! solver's tolerance, or another local optimum, and the points' replays would then differ by more
//! than the replay settings they vary. (So a study that varies a replay setting, the friction say,
//! beside a plan input makes each feasible plan once per block.) An infeasible plan is not taken
//! over: from its own start the next point may find a feasible one. Any other point starts from the
//! nearest feasible plan (normalised input distance, [`distance`]) among the base's and those of
//! the earlier points of its block; ties go to the earlier one, the base first. Nothing here
//! depends on the other blocks, so a point's result is the same with any number of threads and in
//! any shard.

use super::apply::Value;
use super::file::Study;
use super::points::{distance, Point};
use super::run_point::{Built, PlanOutcome, WarmStart};
use crate::gait::{GaitSettings, NP};
use crate::model::Robot;
use crate::plan::reference::PlannedGait;

/// One plan made: its inputs, where it sits among the study's points, what it gave.
#[derive(Debug, Clone)]
pub struct Made {
    /// The base plan or the plan of point i.
    pub(super) source: WarmStart,
    values: Vec<Value>,
    robot: Robot,
    settings: GaitSettings,
    speed: Option<f64>,
    pub(super) outcome: PlanOutcome,
    /// The planned gait, when the plan is feasible.
    pub(super) gait: Option<PlannedGait>,
}

impl Made {
    /// The plan `source` (the base, or point i at `values`) made from `built`'s inputs.
    pub(super) fn new(
        source: WarmStart,
        values: &[Value],
        built: &Built,
        outcome: PlanOutcome,
        gait: Option<PlannedGait>,
    ) -> Self {
        Made {
            source,
            values: values.to_vec(),
            robot: built.robot.clone(),
            settings: built.settings.clone(),
            speed: built.speed,
            outcome,
            gait,
        }
    }

    /// What the plan gave.
    pub fn outcome(&self) -> &PlanOutcome {
        &self.outcome
    }

    /// Whether `built` asks the planner for exactly this plan.
    fn answers(&self, built: &Built) -> bool {
        self.speed == built.speed && self.settings == built.settings && self.robot == built.robot
    }

    /// The parameters of a feasible plan (a warm start).
    fn start(&self) -> Option<[f64; NP]> {
        (self.outcome.feasible && self.outcome.params.len() == NP)
            .then(|| std::array::from_fn(|k| self.outcome.params[k]))
    }

    /// This plan taken over by point `index` (at `values`): the same outcome and gait, marked
    /// as reused, with no iterations and no time of its own.
    pub(super) fn reused_by(&self, index: usize, values: &[Value]) -> Made {
        Made {
            source: WarmStart::Point(index),
            values: values.to_vec(),
            outcome: PlanOutcome {
                warm_start: self.source,
                reused: true,
                iterations: 0,
                refinement_iterations: 0,
                retried_cold: false,
                warm_status: None,
                seconds: 0.0,
                ..self.outcome.clone()
            },
            ..self.clone()
        }
    }
}

/// The base plan and the plans the earlier points of one block made, in order.
#[derive(Debug, Clone, Default)]
pub struct BlockPlans<'a> {
    base: Option<&'a Made>,
    made: Vec<Made>,
}

impl<'a> BlockPlans<'a> {
    pub fn new(base: Option<&'a Made>) -> Self {
        BlockPlans {
            base,
            made: Vec::new(),
        }
    }

    fn all(&self) -> impl Iterator<Item = &Made> {
        self.base.into_iter().chain(&self.made)
    }

    /// The feasible plan made from the same inputs as `built`, the base's first.
    pub fn same(&self, built: &Built) -> Option<&Made> {
        self.all().find(|m| m.outcome.feasible && m.answers(built))
    }

    /// The start of point `p`'s plan: the nearest feasible plan; ties go to the earlier one,
    /// the base first.
    pub fn warm_start(&self, study: &Study, p: &Point) -> Option<(WarmStart, [f64; NP])> {
        let mut best: Option<(f64, WarmStart, [f64; NP])> = None;
        for m in self.all() {
            let Some(x) = m.start() else { continue };
            let d = distance(&study.variables, &p.values, &m.values);
            let d = if d.is_nan() { f64::INFINITY } else { d };
            if best.as_ref().is_none_or(|b| d < b.0) {
                best = Some((d, m.source, x));
            }
        }
        best.map(|(_, w, x)| (w, x))
    }

    pub fn push(&mut self, made: Made) {
        self.made.push(made);
    }
}
