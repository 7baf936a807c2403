//! Impacts: the simulated joint-velocity jump and impulse across each touchdown against the
//! impact map (eq. 11–13) applied to the simulated pre-impact state, and against the plan.
//!
//! rapier's contact is compliant: a touchdown spreads over 2–3 steps (the first step usually
//! carries a small edge contact, the second most of the impulse), and the finite forces —
//! gravity, the PD and feed-forward torques, the new stance foot starting to carry the weight —
//! act during those steps too. The rigid model's jump is instantaneous, so the measurement
//! separates the two:
//!
//! * Records: `p` = the last step without impulse on the landing foot (its end state is the
//!   pre-impact state), the window `p+1 ..= p+w` (`w = impact_window_steps`).
//! * Impact instant `t_c`: the normal-impulse-weighted mean time of the window's steps.
//! * With `f = impact_fit_steps ≥ 2`: the joint rates of `p−f+1 ..= p` and of
//!   `p+w ..= p+w+f−1` and the landing foot's cumulative impulse over the latter are fitted
//!   with straight lines (least squares) and evaluated at `t_c`: `q̇⁻ = pre(t_c)`,
//!   `q̇⁺ = post(t_c)`, `I = cumulative(t_c)` — what the motion would be if the same impulse had
//!   acted at one instant (the finite forces' share over the window's duration is removed). The
//!   map is evaluated at `q(t_c)`, `q̇⁻`.
//! * With `f < 2` (raw): `q̇⁻, q̇⁺` are the rates at the end of `p` and of `p+w`, `I` the sum of
//!   the window's impulses, the map is evaluated at the end state of `p`.
//!
//! The raw values are always reported too. The impulse is reduced at the landing sole origin
//! (O13) of record `p`. Everything is in the model convention of the half step that ends
//! (before relabelling). The old stance foot is assumed by the model to leave the ground without
//! impulse; its impulsive part (same extrapolation, minus its pre-impact force) is reported.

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
    /// Impact instant `t_c` after the pre-impact record's end (s).
    pub t_impact: f64,
    /// Configuration and pre-impact rates the impact map was evaluated at (see the module doc).
    pub q_minus: [f64; NJ],
    pub dq_minus: [f64; NJ],
    /// Simulated post-impact joint rates (extrapolated to `t_c`, or raw).
    pub dq_plus_sim: [f64; NJ],
    /// `impact_map` on (q_minus, dq_minus).
    pub dq_plus_pred: Option<[f64; NJ]>,
    /// Ground on landing foot (N·s; moment about O13), R0 axes.
    pub impulse_sim: Wrench<f64>,
    pub impulse_pred: Option<Wrench<f64>>,
    /// Impulsive part of the ground's action on the old stance foot (N·s; moment about R0's
    /// origin; R0 axes): its cumulative impulse extrapolated to `t_c` like the landing foot's
    /// (raw: summed over the window), minus the pre-impact force times that time. The model
    /// assumes 0 (it lifts off without impulse); negative = it unloaded faster than instantly.
    pub old_stance_impulse: Wrench<f64>,
    pub velocity_jump_rel_err: Option<f64>,
    pub impulse_rel_err: Option<f64>,
    /// The same two from the raw window values (no extrapolation).
    pub velocity_jump_rel_err_raw: Option<f64>,
    pub impulse_rel_err_raw: Option<f64>,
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

/// Least-squares line through `(t_i, y_i)` evaluated at `t`.
fn line_at<const N: usize>(ts: &[f64], ys: &[[f64; N]], t: f64) -> [f64; N] {
    let n = ts.len() as f64;
    let tm = ts.iter().sum::<f64>() / n;
    let stt: f64 = ts.iter().map(|x| (x - tm).powi(2)).sum();
    std::array::from_fn(|j| {
        let ym = ys.iter().map(|y| y[j]).sum::<f64>() / n;
        let sty: f64 = ts.iter().zip(ys).map(|(x, y)| (x - tm) * (y[j] - ym)).sum();
        let slope = if stt > 0.0 { sty / stt } else { 0.0 };
        ym + slope * (t - tm)
    })
}

/// Compares every touchdown whose window (and fits) lie inside the records.
pub fn compare_impacts(
    robot: &Robot,
    reference: &dyn Reference,
    settings: &SimSettings,
    records: &[StepRecord],
    touchdowns: &[Touchdown],
    min_normal: f64,
) -> Vec<ImpactComparison> {
    let plan = reference.impact();
    let plan_jump: [f64; NJ] = std::array::from_fn(|j| plan.dq_plus[j] - plan.dq_minus[j]);
    let (w, dt) = (settings.impact_window_steps, settings.dt);
    let f = if settings.impact_fit_steps >= 2 {
        settings.impact_fit_steps
    } else {
        0
    };
    let mut out = Vec::with_capacity(touchdowns.len());
    for td in touchdowns {
        let p = match td.record.checked_sub(1) {
            Some(p) if !td.double_support => p,
            _ => continue,
        };
        if p + 1 < f.max(1) || p + w + f.max(1) > records.len() {
            continue;
        }
        let pre = &records[p];
        let side = pre.stance;
        let views = |r: std::ops::RangeInclusive<usize>| -> Vec<_> {
            records[r]
                .iter()
                .map(|x| x.view(robot, side, min_normal))
                .collect()
        };
        let mf = pre.model_frame_for(side);
        let landing = foot_index(side.other());
        let old = foot_index(side);
        let o13 = pre.soles[landing].pos;
        // Cumulative landing-foot impulse (force, moment about O13; R0 axes) at the end of each
        // record p+1 ..= p+w+f−1, and the old stance foot's over the window.
        let mut cum = Vec::new();
        let (mut fs, mut ms) = (Vector3::zeros(), Vector3::zeros());
        for r in &records[p + 1..p + w + f.max(1)] {
            let c = &r.feet[landing];
            fs += c.force * dt;
            ms += (c.moment + (c.point - o13).cross(&c.force)) * dt;
            let (fm, mm) = (mf.vector(&fs), mf.pseudo(&ms));
            cum.push([fm.x, fm.y, fm.z, mm.x, mm.y, mm.z]);
        }
        // The same for the old stance foot (moment about R0's origin).
        let mut cum_old = Vec::new();
        let (mut fo, mut mo) = (Vector3::zeros(), Vector3::zeros());
        for r in &records[p + 1..p + w + f.max(1)] {
            let c = &r.feet[old];
            fo += c.force * dt;
            mo += (c.moment + (c.point - mf.origin).cross(&c.force)) * dt;
            let (fm, mm) = (mf.vector(&fo), mf.pseudo(&mo));
            cum_old.push([fm.x, fm.y, fm.z, mm.x, mm.y, mm.z]);
        }
        let old_pre = pre.view(robot, side, min_normal).stance.to_array();
        let wrench = |a: &[f64; 6]| Wrench {
            force: Vector3::new(a[0], a[1], a[2]),
            moment: Vector3::new(a[3], a[4], a[5]),
        };
        // Impact instant: normal-impulse-weighted mean of the window steps' mid-times.
        let (mut sn, mut snt) = (0.0, 0.0);
        for (i, r) in records[p + 1..=p + w].iter().enumerate() {
            let n = r.feet[landing].normal_impulse.max(0.0);
            sn += n;
            snt += n * (i as f64 + 0.5) * dt;
        }
        let t_c = if sn > 0.0 { snt / sn } else { 0.0 };

        let vpre = pre.view(robot, side, min_normal);
        let vpost = records[p + w].view(robot, side, min_normal);
        let raw_impulse = wrench(&cum[w - 1]);
        let (q_minus, dq_minus, dq_plus_sim, impulse_sim, old_cum, t_old) = if f >= 2 {
            let before = views(p + 1 - f..=p);
            let after = views(p + w..=p + w + f - 1);
            let tb: Vec<f64> = (0..f).map(|i| (i as f64 + 1.0 - f as f64) * dt).collect();
            let ta: Vec<f64> = (0..f).map(|i| (w + i) as f64 * dt).collect();
            let dqm = line_at(&tb, &before.iter().map(|v| v.dq).collect::<Vec<_>>(), t_c);
            let dqp = line_at(&ta, &after.iter().map(|v| v.dq).collect::<Vec<_>>(), t_c);
            let imp = line_at(&ta, &cum[w - 1..], t_c);
            let q: [f64; NJ] = std::array::from_fn(|j| vpre.q[j] + vpre.dq[j] * t_c);
            let old = line_at(&ta, &cum_old[w - 1..], t_c);
            (q, dqm, dqp, wrench(&imp), old, t_c)
        } else {
            let t_w = w as f64 * dt;
            (vpre.q, vpre.dq, vpost.dq, raw_impulse, cum_old[w - 1], t_w)
        };
        // Old stance foot: what it took beyond the finite force it carried before the impact.
        let old_stance_impulse = wrench(&std::array::from_fn(|i| old_cum[i] - old_pre[i] * t_old));
        let jump_sim: [f64; NJ] = std::array::from_fn(|j| dq_plus_sim[j] - dq_minus[j]);
        let jump_raw: [f64; NJ] = std::array::from_fn(|j| vpost.dq[j] - vpre.dq[j]);
        let pred = impact_map(robot, &q_minus, &dq_minus).ok();
        let pred_raw = impact_map(robot, &vpre.q, &vpre.dq).ok();
        let jump_of = |p: &crate::dynamics::Impact<f64>, dqm: &[f64; NJ]| -> [f64; NJ] {
            std::array::from_fn(|j| p.dq_plus[j] - dqm[j])
        };
        out.push(ImpactComparison {
            half_step: td.half_step,
            t_impact: t_c,
            q_minus,
            dq_minus,
            dq_plus_sim,
            dq_plus_pred: pred.as_ref().map(|p| p.dq_plus),
            impulse_sim,
            impulse_pred: pred.as_ref().map(|p| p.impulse),
            old_stance_impulse,
            velocity_jump_rel_err: pred
                .as_ref()
                .and_then(|p| rel(&jump_sim, &jump_of(p, &dq_minus))),
            impulse_rel_err: pred
                .as_ref()
                .and_then(|p| rel3(&impulse_sim.force, &p.impulse.force)),
            velocity_jump_rel_err_raw: pred_raw
                .as_ref()
                .and_then(|p| rel(&jump_raw, &jump_of(p, &vpre.dq))),
            impulse_rel_err_raw: pred_raw
                .as_ref()
                .and_then(|p| rel3(&raw_impulse.force, &p.impulse.force)),
            plan_velocity_jump_rel_err: rel(&jump_sim, &plan_jump),
            plan_impulse_rel_err: rel3(&impulse_sim.force, &plan.impulse.force),
        });
    }
    out
}
