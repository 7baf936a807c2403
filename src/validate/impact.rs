//! Impacts: the simulated joint-velocity jump and impulse across each touchdown against the
//! impact map (eq. 11–13) applied to the simulated pre-impact state, and against the plan.
//!
//! The pre-impact state is the record just before the first step with a positive impulse on the
//! landing foot; the post-impact state is `impact_window_steps` steps later (rapier spreads an
//! impact over 1–3 steps). The simulated impulse is the landing foot's impulse summed over the
//! same steps, reduced at the landing sole origin (O13) of the pre-impact record. Everything is
//! in the model convention of the half step that ends (before relabelling).

use crate::dynamics::{impact_map, Wrench};
use crate::model::{Robot, NJ};
use crate::sim::measure::StepRecord;
use crate::sim::replay::Touchdown;
use crate::sim::world::foot_index;
use crate::sim::{Reference, SimSettings};
use nalgebra::{SVector, Vector3};

/// One touchdown.
#[derive(Debug, Clone, Copy)]
pub struct ImpactComparison {
    pub half_step: usize,
    pub q_minus: [f64; NJ],
    pub dq_minus: [f64; NJ],
    /// Simulated joint rates `impact_window_steps` after the first contact step.
    pub dq_plus_sim: [f64; NJ],
    /// `impact_map` on (q_minus, dq_minus).
    pub dq_plus_pred: Option<[f64; NJ]>,
    /// Ground on landing foot, summed over the window (N·s; moment about O13), R0 axes.
    pub impulse_sim: Wrench<f64>,
    pub impulse_pred: Option<Wrench<f64>>,
    pub velocity_jump_rel_err: Option<f64>,
    pub impulse_rel_err: Option<f64>,
    pub plan_velocity_jump_rel_err: Option<f64>,
    pub plan_impulse_rel_err: Option<f64>,
}

fn rel(a: &[f64; NJ], b: &[f64; NJ]) -> Option<f64> {
    let (a, b) = (SVector::<f64, NJ>::from(*a), SVector::<f64, NJ>::from(*b));
    let s = b.norm();
    (s > 1e-12).then(|| (a - b).norm() / s)
}

fn rel3(a: &Vector3<f64>, b: &Vector3<f64>) -> Option<f64> {
    let s = b.norm();
    (s > 1e-12).then(|| (a - b).norm() / s)
}

/// Compares every touchdown whose window lies inside the records.
pub fn compare_impacts(
    robot: &Robot,
    reference: &dyn Reference,
    settings: &SimSettings,
    records: &[StepRecord],
    touchdowns: &[Touchdown],
    min_normal: f64,
) -> Vec<ImpactComparison> {
    let plan = reference.impact();
    let w = settings.impact_window_steps;
    let mut out = Vec::with_capacity(touchdowns.len());
    for td in touchdowns {
        if td.record == 0 || td.record - 1 + w >= records.len() || td.double_support {
            continue;
        }
        let pre = &records[td.record - 1];
        let post = &records[td.record - 1 + w];
        let side = pre.stance;
        let vpre = pre.view(robot, side, min_normal);
        let vpost = post.view(robot, side, min_normal);
        let mf = pre.model_frame_for(side);
        let landing = foot_index(side.other());
        let o13 = pre.soles[landing].pos;
        let (mut f, mut m) = (Vector3::zeros(), Vector3::zeros());
        for r in &records[td.record..=td.record - 1 + w] {
            let c = &r.feet[landing];
            f += c.force * settings.dt;
            m += (c.moment + (c.point - o13).cross(&c.force)) * settings.dt;
        }
        let impulse_sim = Wrench {
            force: mf.vector(&f),
            moment: mf.pseudo(&m),
        };
        let jump_sim: [f64; NJ] = std::array::from_fn(|j| vpost.dq[j] - vpre.dq[j]);
        let pred = impact_map(robot, &vpre.q, &vpre.dq).ok();
        let (dq_plus_pred, impulse_pred, vj, ie) = match &pred {
            Some(p) => {
                let jump_pred: [f64; NJ] = std::array::from_fn(|j| p.dq_plus[j] - vpre.dq[j]);
                (
                    Some(p.dq_plus),
                    Some(p.impulse),
                    rel(&jump_sim, &jump_pred),
                    rel3(&impulse_sim.force, &p.impulse.force),
                )
            }
            None => (None, None, None, None),
        };
        let plan_jump: [f64; NJ] = std::array::from_fn(|j| plan.dq_plus[j] - plan.dq_minus[j]);
        out.push(ImpactComparison {
            half_step: td.half_step,
            q_minus: vpre.q,
            dq_minus: vpre.dq,
            dq_plus_sim: vpost.dq,
            dq_plus_pred,
            impulse_sim,
            impulse_pred,
            velocity_jump_rel_err: vj,
            impulse_rel_err: ie,
            plan_velocity_jump_rel_err: rel(&jump_sim, &plan_jump),
            plan_impulse_rel_err: rel3(&impulse_sim.force, &plan.impulse.force),
        });
    }
    out
}
