//! The experiment engine: one run is a simulated robot, the analytic model's view of a gait,
//! the replay settings and an optional push on the initial joint rates; it gives the replay and
//! its comparison with the model (eqs. 4–6 on the simulated motion, the impact map of eq. 16 on
//! the simulated pre-impact state), the metrics by name and, against a set of tolerances, the
//! verdicts. A scenario's own run and the points of its sub-studies (the convergence study's
//! time steps, the floor's refined and contact-varied replays, the detection factors, the
//! detection table's cells, the unpushed run of a push recovery) and every study point are runs
//! of this engine, built from their file's inputs by [`mismatched`] and [`model_view`]; plans
//! are shared through [`super::run::PlanStore`].

use super::{replay_and_compare, Validation};
use crate::gait::half_step::HalfStep;
use crate::gait::GaitError;
use crate::model::{Robot, NJ};
use crate::plan::reference::PlannedGait;
use crate::sim::reference::{PlannedImpact, RefSample, Reference};
use crate::sim::settings::SimSettings;
use crate::sim::SimError;
use crate::validate::scenario::{Mismatch, MismatchSide};
use serde::Serialize;
use std::collections::BTreeMap;

/// One run: `sim_robot` in rapier tracking `model_gait` (the analytic model's view of the gait:
/// its robot gives the feed-forward torques and the predictions), at `settings`, the initial
/// joint rates pushed by `push`.
#[derive(Clone, Copy)]
pub struct Run<'a> {
    pub sim_robot: &'a Robot,
    pub model_gait: &'a PlannedGait,
    pub settings: &'a SimSettings,
    /// Added to the initial joint rates (rad/s, model labelling).
    pub push: Option<[f64; NJ]>,
}

impl Run<'_> {
    /// Replays and compares; `on_step(half step, time in it)` after every step.
    pub fn replay(&self, on_step: &mut dyn FnMut(usize, f64)) -> Result<Validation, SimError> {
        let model = self.model_gait;
        match self.push {
            Some(dq) => replay_and_compare(
                self.sim_robot,
                &model.robot,
                &Perturbed { inner: model, dq },
                self.settings,
                on_step,
            ),
            None => replay_and_compare(self.sim_robot, &model.robot, model, self.settings, on_step),
        }
    }
}

/// One metric against its tolerance.
#[derive(Debug, Clone, Serialize)]
pub struct Verdict {
    pub metric: String,
    pub value: Option<f64>,
    pub tolerance: f64,
    pub pass: bool,
}

/// A run's metrics by name and its verdicts against a set of tolerances.
#[derive(Debug, Clone)]
pub struct Judged {
    pub metrics: BTreeMap<String, Option<f64>>,
    pub verdicts: Vec<Verdict>,
}

impl Judged {
    /// The metrics of `run` judged against `tolerances`.
    pub fn of(run: &Validation, tolerances: &BTreeMap<String, f64>) -> Self {
        let metrics = metric_map(run);
        let verdicts = judge(tolerances, &metrics);
        Judged { metrics, verdicts }
    }

    /// The metrics over their tolerance (or missing), in the tolerances' order.
    pub fn failing(&self) -> Vec<String> {
        failing(&self.verdicts).map(str::to_string).collect()
    }
}

/// The metrics of `verdicts` that fail (over their tolerance, or missing), in their order.
pub fn failing(verdicts: &[Verdict]) -> impl Iterator<Item = &str> {
    verdicts
        .iter()
        .filter(|v| !v.pass)
        .map(|v| v.metric.as_str())
}

/// Each tolerance against its metric: a missing metric fails; the direction that is worse is
/// the metric's own ([`super::metric_table::worse_when_lower`]).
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

/// (simulated robot, analytic model) with the mismatch `m` of link `link` applied at mass
/// factor `mass` (and `m`'s inertia and centre-of-mass factors) on the side it names.
pub fn mismatched(robot: &Robot, link: usize, m: &Mismatch, mass: f64) -> (Robot, Robot) {
    let wrong = || robot.scaled(link, mass, m.inertia, m.com);
    match m.side {
        MismatchSide::Model => (robot.clone(), wrong()),
        MismatchSide::Simulator => (wrong(), robot.clone()),
    }
}

/// The planned parameters seen by another model of the robot: same postures and intermediate
/// configurations, the model's own impact map and torques.
pub fn model_view(model: &Robot, planned: &PlannedGait) -> Result<PlannedGait, GaitError> {
    if *model == planned.robot {
        return Ok(planned.clone());
    }
    let settings = crate::gait::GaitSettings {
        ts: planned.ts(),
        ..crate::gait::GaitSettings::for_robot(model)
    };
    Ok(PlannedGait {
        robot: model.clone(),
        params: planned.params,
        half_step: HalfStep::build(model, &settings, &planned.params)?,
        // The planned gait's J (gait.json's), not the other model's view of it.
        criterion: planned.criterion,
    })
}
