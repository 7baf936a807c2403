//! Impacts: the simulated joint-velocity jump, base-twist jump and impulse (force and moment)
//! across each touchdown against the impact map (eq. 11–13) applied to the simulated pre-impact
//! state, and against the plan.
//!
//! rapier's contact is compliant: a touchdown is a force pulse of a few milliseconds (sometimes
//! after a corner grazes the ground), during which the finite forces — gravity, the
//! feed-forward, the new stance foot starting to carry the weight — act too. The rigid model's
//! jump is instantaneous, so the measurement separates the two:
//!
//! * Records: `c` = the first step with a normal impulse on the landing foot, `p = c − 1` (its
//!   end state is the pre-impact state), the window `c ..= p+w` found by
//!   [`window_steps`](crate::sim::impact_window::window_steps) (through the last step of the force pulse, a grazing
//!   corner before it included).
//! * Impact instant `t_c`: the normal-impulse-weighted mean time of the window's steps.
//! * Steps are counted as durations (`impact_window_steps · dt`, `impact_fit_steps · dt`) over
//!   the records' own step lengths: inside an impact window the replay steps finer
//!   ([`SimSettings::impact_dt`]), before and after it at `dt`.
//! * With `f = impact_fit_steps ≥ 2`: the joint rates and the old stance foot's twist over
//!   `p−f+1 ..= p` and over `p+w ..= p+w+f−1`, and the landing foot's cumulative impulse over the
//!   latter, are fitted with straight lines (least squares) and evaluated at `t_c` — what the
//!   motion would be if the same impulse had acted at one instant (the finite forces' share over
//!   the window's duration is removed). The map is evaluated at `q(t_c)` with the fitted
//!   pre-impact rates and base twist ([`impact_map_moving`](crate::dynamics::impact_map_moving)).
//! * With `f < 2` (raw): the rates at the end of `p` and of `p+w`, the window's summed impulse.
//!
//! The replay keeps its controller passive over the window and the post-impact fit, so nothing
//! in these steps comes from the model's predicted post-impact state. The impulse is reduced at
//! the landing sole origin (O13) of record `p`; the base twist is the old stance foot's (R0's
//! origin velocity, angular velocity). Everything is in the model convention of the half step
//! that ends (before relabelling). The old stance foot is assumed by the model to leave the
//! ground without impulse; its impulsive part (same extrapolation, minus its pre-impact force)
//! is reported.

use super::model_dynamics::ModelDynamics;
use crate::dynamics::{crba_full, Impact, Wrench};
use crate::kinematics::{dh_transform, Frame};
use crate::model::{Robot, NJ};
use crate::sim::frame::Side;
use crate::sim::impact_window::window_steps_within;
use crate::sim::measure::StepRecord;
use crate::sim::replay::Touchdown;
use crate::sim::world::{foot_index, foot_link};
use crate::sim::{Reference, SimSettings};
use nalgebra::{SVector, Vector3};

/// What the simulator did across one impact (model convention of the ending half step).
#[derive(Debug, Clone, Copy)]
pub struct MeasuredImpact {
    /// Index of the last record before the first contact.
    pub pre_record: usize,
    /// Window length in steps (first contact ..= last impulsive step).
    pub window_steps: usize,
    /// Impact instant `t_c` after the pre-impact record's end (s).
    pub t_impact: f64,
    /// Configuration at the impact instant, joint rates just before and after.
    pub q: [f64; NJ],
    pub dq_minus: [f64; NJ],
    pub dq_plus: [f64; NJ],
    /// The old stance foot's twist (velocity of R0's origin, angular velocity; R0 axes) just
    /// before and after.
    pub base_minus: [Vector3<f64>; 2],
    pub base_plus: [Vector3<f64>; 2],
    /// The landing sole's twist (velocity of O13, angular velocity; R0 axes) just after: the map
    /// has it 0 (the foot stops); the simulator's foot may slide, spin or bounce instead.
    pub landing_plus: [Vector3<f64>; 2],
    /// Speed of the landing sole's origin just before the impact (m/s): the scale of the
    /// base-twist errors.
    pub landing_speed: f64,
    /// Ground on landing foot (N·s; moment about O13), R0 axes.
    pub impulse: Wrench<f64>,
    /// Impulsive part of the ground's action on the old stance foot (N·s; moment about R0's
    /// origin; R0 axes): its cumulative impulse extrapolated to `t_c` like the landing foot's
    /// (raw: summed over the window), minus the pre-impact force times that time. The model
    /// assumes 0 (it lifts off without impulse); negative = it unloaded faster than instantly.
    pub old_stance_impulse: Wrench<f64>,
    /// Raw window values: rates at the end of the pre-impact record and of the window, summed
    /// impulse.
    pub raw_q: [f64; NJ],
    pub raw_dq_minus: [f64; NJ],
    pub raw_dq_plus: [f64; NJ],
    pub raw_impulse: Wrench<f64>,
}

/// One touchdown: the measurement, the impact map on the measured pre-impact state, the errors.
#[derive(Debug, Clone, Copy)]
pub struct ImpactComparison {
    pub half_step: usize,
    pub measured: MeasuredImpact,
    /// [`impact_map_moving`](crate::dynamics::impact_map_moving) on the measured pre-impact state.
    pub predicted: Option<Impact<f64>>,
    /// |Δq̇_sim − Δq̇_map| / |Δq̇_map|.
    pub velocity_jump_rel_err: Option<f64>,
    /// The old stance foot's jump in velocity (of R0's origin) against the map's, as a fraction
    /// of the landing foot's approach speed (the velocity the impact stops); and its jump in
    /// angular velocity, times the sole length, as the same fraction.
    pub base_velocity_jump_err_frac: Option<f64>,
    pub base_angular_jump_err_frac: Option<f64>,
    /// |I_sim − I_map| / |I_map| on the impulse force.
    pub impulse_rel_err: Option<f64>,
    /// |M_sim − M_map| / |I_map| on the impulse's moment about O13 (mm): the distance by which
    /// the measured impulse acts away from where the map puts it.
    pub impulse_moment_err_mm: Option<f64>,
    /// The joint jump and impulse force from the raw window values (no extrapolation).
    pub velocity_jump_rel_err_raw: Option<f64>,
    pub impulse_rel_err_raw: Option<f64>,
    /// The same two against the plan's impact.
    pub plan_velocity_jump_rel_err: Option<f64>,
    pub plan_impulse_rel_err: Option<f64>,
}

fn rel<const N: usize>(a: &[f64; N], b: &[f64; N]) -> Option<f64> {
    let (a, b) = (SVector::<f64, N>::from(*a), SVector::<f64, N>::from(*b));
    let s = b.norm();
    (s > 1e-12).then(|| (a - b).norm() / s)
}

fn rel3(a: &Vector3<f64>, b: &Vector3<f64>) -> Option<f64> {
    let s = b.norm();
    (s > 1e-12).then(|| (a - b).norm() / s)
}

fn diff<const N: usize>(a: &[f64; N], b: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|j| a[j] - b[j])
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

fn wrench(a: &[f64; 6]) -> Wrench<f64> {
    Wrench {
        force: Vector3::new(a[0], a[1], a[2]),
        moment: Vector3::new(a[3], a[4], a[5]),
    }
}

fn twist6(t: &[Vector3<f64>; 2]) -> [f64; 6] {
    [t[0].x, t[0].y, t[0].z, t[1].x, t[1].y, t[1].z]
}

fn twist_of(a: &[f64; 6]) -> [Vector3<f64>; 2] {
    [
        Vector3::new(a[0], a[1], a[2]),
        Vector3::new(a[3], a[4], a[5]),
    ]
}

/// The twist of foot `side`'s sole origin (velocity of the origin, angular velocity) at a record,
/// in the model frame `mf` (R0 of the half step whose stance foot is `side`).
fn sole_twist(
    robot: &Robot,
    rec: &StepRecord,
    side: Side,
    mf: &crate::sim::ModelFrame,
) -> [f64; 6] {
    let i = foot_index(side);
    let sole_in_link = if i == 0 {
        Frame::identity()
    } else {
        dh_transform(robot.dh(NJ), 0.0)
    };
    let com = &robot.links[foot_link(side)].com;
    let c_sole = sole_in_link.rot.transpose() * (com - sole_in_link.pos);
    let (vc, w) = rec.foot_twists[i];
    let sole = &rec.soles[i];
    let v = vc + w.cross(&(sole.pos - sole.apply(&c_sole)));
    twist6(&[mf.vector(&v), mf.pseudo(&w)])
}

/// Measures the impact whose first contact step is record `c` (a stance of `side` ending; the
/// other foot lands), if the window and the fits lie inside the records.
pub fn measure_impact(
    robot: &Robot,
    settings: &SimSettings,
    records: &[StepRecord],
    c: usize,
    side: Side,
    min_normal: f64,
) -> Option<MeasuredImpact> {
    // Durations, not step counts: the records of an impact window may be at the replay's fine
    // step and those before it at `dt` (each record carries its own step length). With one step
    // length throughout these select exactly `impact_fit_steps` and `impact_window_steps`
    // records.
    let f_steps = if settings.impact_fit_steps >= 2 {
        settings.impact_fit_steps
    } else {
        0
    };
    let fit_time = f_steps as f64 * settings.dt;
    let window_time = settings.impact_window_steps as f64 * settings.dt;
    let p = c.checked_sub(1)?;
    let pre = &records[p];
    let t_p = pre.t;
    // Pre-impact fit: the records within `fit_time` before the end of p (at least one).
    let first_before = if f_steps >= 2 {
        let n = records[..=p]
            .iter()
            .rev()
            .take_while(|r| t_p - r.t < fit_time - 0.5 * r.dt)
            .count();
        if n < f_steps.min(2) || (n == p + 1 && t_p - records[0].t < fit_time - 1.5 * records[0].dt)
        {
            return None;
        }
        p + 1 - n
    } else {
        p
    };
    let mf = pre.model_frame_for(side);
    let landing = foot_index(side.other());
    let old = foot_index(side);
    let up = mf.vector_to_world(&Vector3::x());
    // The window: c ..= p+w, the records within `window_time` after the end of p.
    let max_w = records[c..]
        .iter()
        .take_while(|r| r.t - t_p <= window_time + 0.5 * r.dt)
        .count();
    // The records end (a fall, the last half step) before the window: no measurement.
    if c + max_w >= records.len()
        || records[c + max_w - 1].t - t_p < window_time - 0.5 * records[c + max_w - 1].dt
    {
        return None;
    }
    let forces: Vec<f64> = records[c..c + max_w]
        .iter()
        .map(|r| r.feet[landing].force.dot(&up))
        .collect();
    let w = window_steps_within(&forces, max_w, settings, robot.weight())?;
    let t_w = records[p + w].t;
    // Post-impact fit: the records within `fit_time` from the end of the window (at least one).
    let n_after = if f_steps >= 2 {
        records[p + w..]
            .iter()
            .take_while(|r| r.t - t_w < fit_time - 0.5 * r.dt)
            .count()
    } else {
        1
    };
    let end = p + w + n_after;
    // The records end before the post-impact fit: no measurement.
    if end >= records.len() && f_steps >= 2 {
        let last = &records[records.len() - 1];
        if last.t - t_w < fit_time - 1.5 * last.dt {
            return None;
        }
    }
    if n_after < f_steps.min(2).max(1) {
        return None;
    }
    let view = |i: usize| records[i].view(robot, side, min_normal);
    // Cumulative impulses from c on: landing foot about O13, old stance foot about R0's origin.
    let o13 = pre.soles[landing].pos;
    let cumulative = |foot: usize, about: Vector3<f64>| -> Vec<[f64; 6]> {
        let (mut fs, mut ms) = (Vector3::zeros(), Vector3::zeros());
        records[c..end]
            .iter()
            .map(|r| {
                let k = &r.feet[foot];
                fs += k.force * r.dt;
                ms += (k.moment + (k.point - about).cross(&k.force)) * r.dt;
                let (fm, mm) = (mf.vector(&fs), mf.pseudo(&ms));
                [fm.x, fm.y, fm.z, mm.x, mm.y, mm.z]
            })
            .collect()
    };
    let base = |i: usize| sole_twist(robot, &records[i], side, &mf);
    let landing_twist = |i: usize| sole_twist(robot, &records[i], side.other(), &mf);
    let cum = cumulative(landing, o13);
    let cum_old = cumulative(old, mf.origin);
    // Impact instant (after the end of p): normal-impulse-weighted mean of the window steps'
    // mid-times.
    let (mut sn, mut snt) = (0.0, 0.0);
    for r in &records[c..=p + w] {
        let n = r.feet[landing].normal_impulse.max(0.0);
        sn += n;
        snt += n * (r.t - 0.5 * r.dt - t_p);
    }
    let t_c = if sn > 0.0 { snt / sn } else { 0.0 };
    let (vpre, vpost) = (view(p), view(p + w));
    let raw_impulse = wrench(&cum[w - 1]);
    let old_pre = vpre.stance.to_array();
    let t_window = t_w - t_p;
    let mut m = MeasuredImpact {
        pre_record: p,
        window_steps: w,
        t_impact: t_window,
        q: vpre.q,
        dq_minus: vpre.dq,
        dq_plus: vpost.dq,
        base_minus: twist_of(&base(p)),
        base_plus: twist_of(&base(p + w)),
        landing_plus: twist_of(&landing_twist(p + w)),
        landing_speed: twist_of(&sole_twist(robot, pre, side.other(), &mf))[0].norm(),
        impulse: raw_impulse,
        old_stance_impulse: wrench(&std::array::from_fn(|i| {
            cum_old[w - 1][i] - old_pre[i] * t_window
        })),
        raw_q: vpre.q,
        raw_dq_minus: vpre.dq,
        raw_dq_plus: vpost.dq,
        raw_impulse,
    };
    if f_steps >= 2 {
        let (before, after) = (first_before..=p, p + w..=end - 1);
        let times = |r: std::ops::RangeInclusive<usize>| {
            r.map(|i| records[i].t - t_p).collect::<Vec<f64>>()
        };
        let (tb, ta) = (times(before.clone()), times(after.clone()));
        let rates = |r: std::ops::RangeInclusive<usize>| r.map(|i| view(i).dq).collect::<Vec<_>>();
        let twists = |r: std::ops::RangeInclusive<usize>| r.map(base).collect::<Vec<_>>();
        m.t_impact = t_c;
        m.dq_minus = line_at(&tb, &rates(before.clone()), t_c);
        m.dq_plus = line_at(&ta, &rates(after.clone()), t_c);
        m.base_minus = twist_of(&line_at(&tb, &twists(before), t_c));
        m.base_plus = twist_of(&line_at(&ta, &twists(after.clone()), t_c));
        let landing: Vec<_> = after.map(landing_twist).collect();
        m.landing_plus = twist_of(&line_at(&ta, &landing, t_c));
        m.impulse = wrench(&line_at(&ta, &cum[w - 1..], t_c));
        m.q = std::array::from_fn(|j| vpre.q[j] + vpre.dq[j] * t_c);
        let old_cum = line_at(&ta, &cum_old[w - 1..], t_c);
        m.old_stance_impulse = wrench(&std::array::from_fn(|i| old_cum[i] - old_pre[i] * t_c));
    }
    Some(m)
}

/// The impact map on a measured pre-impact state, against the measurement.
pub fn compare_impact(
    robot: &Robot,
    half_step: usize,
    m: &MeasuredImpact,
    plan: Option<&crate::sim::PlannedImpact>,
) -> ImpactComparison {
    compare_impact_with(&ModelDynamics::EXACT, robot, half_step, m, plan)
}

/// [`compare_impact`] with the model's impact map given (see [`super::model_dynamics`]).
pub fn compare_impact_with(
    dynamics: &ModelDynamics,
    robot: &Robot,
    half_step: usize,
    m: &MeasuredImpact,
    plan: Option<&crate::sim::PlannedImpact>,
) -> ImpactComparison {
    let [v0, w0] = &m.base_minus;
    let pred = (dynamics.impact_map)(robot, &m.q, v0, w0, &m.dq_minus).ok();
    comparison(dynamics, robot, half_step, m, pred, plan)
}

/// The impact map on a measured impact given the landing foot's measured exit, against the
/// measurement: eq. (11) — the velocity changes by D⁻¹ D_f ι for an impulse ι on the landing
/// foot alone — with the simulated foot's post-impact twist in place of eq. (12)–(13)'s foot at
/// rest. A compliant contact does not always stop the foot (it may slide, spin or lift off
/// after its force pulse: up to a third of the landing speed on the humanoid); the rigid map
/// then describes another impact, and its error is the foot's exit, not the dynamics.
///
/// The map is linear in the pre-impact velocity V⁻ = [⁰V₀, ⁰ω₀, q̇] (D and D_f depend on q
/// only), so with V⁺ₘ the measured post-impact velocity, `map(V⁻ − V⁺ₘ)` is the change that
/// stops the foot relative to V⁺ₘ, and `map(V⁻ − V⁺ₘ) + V⁺ₘ` is the velocity after the impulse
/// that leaves the foot with V⁺ₘ's twist; the impulse is `map(V⁻ − V⁺ₘ)`'s. A foot that
/// stopped gives the map itself. The error is what of the measured change no foot impulse can
/// produce through the model's D and D_f: D, D_f and the Schur complement are tested whether
/// or not the simulator's foot sticks. Uses the given dynamics' map, so a wrong map stays wrong.
pub fn compare_impact_given_exit(
    dynamics: &ModelDynamics,
    robot: &Robot,
    half_step: usize,
    m: &MeasuredImpact,
) -> ImpactComparison {
    let [v0, w0] = &m.base_minus;
    let [v0p, w0p] = &m.base_plus;
    let rel_dq = diff(&m.dq_minus, &m.dq_plus);
    let pred = (dynamics.impact_map)(robot, &m.q, &(v0 - v0p), &(w0 - w0p), &rel_dq)
        .ok()
        .map(|i| {
            let dq_plus = std::array::from_fn(|j| i.dq_plus[j] + m.dq_plus[j]);
            let (v0, w0) = (i.v0 + v0p, i.w0 + w0p);
            let d = crba_full(robot, &m.q);
            let energy = |v: &Vector3<f64>, w: &Vector3<f64>, dq: &[f64; NJ]| {
                let x = SVector::<f64, { NJ + 6 }>::from_iterator(
                    v.iter().chain(w.iter()).chain(dq.iter()).copied(),
                );
                0.5 * (x.transpose() * d * x)[0]
            };
            Impact {
                dq_plus,
                v0,
                w0,
                energy_before: energy(&m.base_minus[0], &m.base_minus[1], &m.dq_minus),
                energy_after: energy(&v0, &w0, &dq_plus),
                ..i
            }
        });
    comparison(dynamics, robot, half_step, m, pred, None)
}

/// The errors of a measured impact against a predicted one (`pred`, on its pre-impact state).
fn comparison(
    dynamics: &ModelDynamics,
    robot: &Robot,
    half_step: usize,
    m: &MeasuredImpact,
    pred: Option<Impact<f64>>,
    plan: Option<&crate::sim::PlannedImpact>,
) -> ImpactComparison {
    let [v0, w0] = &m.base_minus;
    let z = Vector3::zeros();
    let pred_raw = (dynamics.impact_map)(robot, &m.raw_q, &z, &z, &m.raw_dq_minus).ok();
    let jump = diff(&m.dq_plus, &m.dq_minus);
    let base_jump = [m.base_plus[0] - v0, m.base_plus[1] - w0];
    ImpactComparison {
        half_step,
        measured: *m,
        predicted: pred,
        velocity_jump_rel_err: pred
            .as_ref()
            .and_then(|p| rel(&jump, &diff(&p.dq_plus, &m.dq_minus))),
        base_velocity_jump_err_frac: pred
            .as_ref()
            .filter(|_| m.landing_speed > 1e-9)
            .map(|p| (base_jump[0] - (p.v0 - v0)).norm() / m.landing_speed),
        base_angular_jump_err_frac: pred
            .as_ref()
            .filter(|_| m.landing_speed > 1e-9)
            .map(|p| (base_jump[1] - (p.w0 - w0)).norm() * robot.foot.length / m.landing_speed),
        impulse_rel_err: pred
            .as_ref()
            .and_then(|p| rel3(&m.impulse.force, &p.impulse.force)),
        impulse_moment_err_mm: pred
            .as_ref()
            .filter(|p| p.impulse.force.norm() > 1e-12)
            .map(|p| (m.impulse.moment - p.impulse.moment).norm() / p.impulse.force.norm() * 1e3),
        velocity_jump_rel_err_raw: pred_raw.as_ref().and_then(|p| {
            rel(
                &diff(&m.raw_dq_plus, &m.raw_dq_minus),
                &diff(&p.dq_plus, &m.raw_dq_minus),
            )
        }),
        impulse_rel_err_raw: pred_raw
            .as_ref()
            .and_then(|p| rel3(&m.raw_impulse.force, &p.impulse.force)),
        plan_velocity_jump_rel_err: plan.and_then(|p| rel(&jump, &diff(&p.dq_plus, &p.dq_minus))),
        plan_impulse_rel_err: plan.and_then(|p| rel3(&m.impulse.force, &p.impulse.force)),
    }
}

/// Compares every touchdown of a replay whose window (and fits) lie inside the records.
pub fn compare_impacts(
    robot: &Robot,
    reference: &dyn Reference,
    settings: &SimSettings,
    records: &[StepRecord],
    touchdowns: &[Touchdown],
    min_normal: f64,
) -> Vec<ImpactComparison> {
    compare_impacts_with(
        &ModelDynamics::EXACT,
        robot,
        reference,
        settings,
        records,
        touchdowns,
        min_normal,
    )
}

/// [`compare_impacts`] with the model's impact map given (see [`super::model_dynamics`]).
pub fn compare_impacts_with(
    dynamics: &ModelDynamics,
    robot: &Robot,
    reference: &dyn Reference,
    settings: &SimSettings,
    records: &[StepRecord],
    touchdowns: &[Touchdown],
    min_normal: f64,
) -> Vec<ImpactComparison> {
    let plan = reference.impact();
    touchdowns
        .iter()
        .filter(|td| !td.double_support)
        .filter_map(|td| {
            let side = records[td.record.checked_sub(1)?].stance;
            let m = measure_impact(robot, settings, records, td.record, side, min_normal)?;
            Some(compare_impact_with(
                dynamics,
                robot,
                td.half_step,
                &m,
                Some(&plan),
            ))
        })
        .collect()
}
