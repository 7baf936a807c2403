//! Per-step comparison of the simulation with the model and with the plan.
//!
//! **Model on the simulated motion.** At step n, q̈ₙ = (q̇ₙ₊₁ − q̇ₙ₋₁)/(2 dt) within one half
//! step (model labelling), and `newton_euler(q_n, q̇_n, q̈_n)` — with the stance foot at rest and
//! the measured swing-foot wrench as the external wrench (zero in single support) — predicts the
//! stance reaction and the joint torques. rapier's step n+1 uses the impulses that take q̇ₙ to
//! q̇ₙ₊₁ at the configuration qₙ, so the central difference matches the MEAN of the measured
//! wrenches (and applied torques) of steps n and n+1: that mean is what is compared.
//!
//! **Plan.** The same mean measured stance wrench against the reference's planned reaction.
//!
//! **Excluded from the continuous-phase metrics:** the first `exclude_start` seconds (contact
//! settling), `[t_td − exclude_before_impact, t_td + exclude_after_impact]` around each
//! touchdown, and the first and last step of each half step (no central difference). Only steps
//! of the scenario's `dt` count, so the continuous-phase metrics sample the motion once per
//! `dt` whatever the replay did inside its impact windows; a central difference needs its three
//! records at one step length (the fine records of an impact window are differenced at their
//! own step).

use super::impact::{compare_impacts_with, ImpactComparison};
use super::metrics::{Metrics, Stat};
use super::model_dynamics::ModelDynamics;
use crate::dynamics::{BaseMotion, InverseDynamics, Wrench};
use crate::kinematics::{dh_transform, Frame};
use crate::model::{Robot, NJ};
use crate::sim::measure::{ModelView, StepRecord};
use crate::sim::replay::Touchdown;
use crate::sim::world::{foot_index, foot_link};
use crate::sim::{Reference, SimSettings};
use nalgebra::Vector3;

/// One step: the measurement in the model convention, the model's prediction and the plan.
#[derive(Debug, Clone, Copy)]
pub struct ComparedStep {
    /// The step's own measurement in its half step's model convention.
    pub view: ModelView,
    /// Mean of steps n and n+1 (stance wrench, swing wrench, applied torque), the quantity the
    /// central-difference prediction matches; `None` at the ends of a half step.
    pub measured: Option<Measured>,
    /// The model on the simulated motion, stance foot at rest (the planner's assumption).
    pub predicted: Option<InverseDynamics<f64>>,
    /// The same with the stance foot's measured motion (ω₀, ω̇₀, V̇₀ by central differences) as
    /// the base motion: separates the model from its fixed-foot assumption.
    pub predicted_moving_base: Option<InverseDynamics<f64>>,
    /// Simulated q̈ (central difference, model labelling).
    pub ddq: Option<[f64; NJ]>,
    /// The plan's stance reaction.
    pub plan: Wrench<f64>,
    /// Whether the step counts in the continuous-phase metrics.
    pub included: bool,
}

/// Mean measured quantities over steps n and n+1, model convention of step n.
#[derive(Debug, Clone, Copy)]
pub struct Measured {
    pub stance: Wrench<f64>,
    pub swing: Wrench<f64>,
    pub tau: [f64; NJ],
    /// The stance foot's centre of pressure (y, z) in R0, from rapier's contact points weighted
    /// by their normal impulses over both steps — not from the wrench (so that the model's
    /// [`Wrench::cop`] is checked, not used on both sides); `None` below the load threshold.
    pub stance_cop: Option<(f64, f64)>,
    /// The stance reaction the simulated robot's momentum needs, R0 axes: the central
    /// difference (p_{n+1} − p_{n−1}) / (2 dt) of its total linear momentum, less its own weight
    /// M g (the simulated robot's mass, the world's gravity) and the swing foot's mean measured
    /// force. It is what moved the simulated bodies, whatever the contact solver reported: a
    /// simulator whose contact forces and momentum change disagree (rapier's walking residual,
    /// about 10⁻⁴ of the weight) biases `stance` but not this.
    pub momentum_force: Vector3<f64>,
}

/// The comparison of a whole replay.
#[derive(Debug, Clone)]
pub struct Comparison {
    pub steps: Vec<ComparedStep>,
    pub impacts: Vec<ImpactComparison>,
    pub metrics: Metrics,
}

fn mean_wrench(a: &Wrench<f64>, b: &Wrench<f64>) -> Wrench<f64> {
    Wrench {
        force: (a.force + b.force) * 0.5,
        moment: (a.moment + b.moment) * 0.5,
    }
}

/// Compares the replay's records of the `simulated` robot with the model (`robot`) and the
/// plan and computes the metrics.
pub fn compare(
    robot: &Robot,
    reference: &dyn Reference,
    settings: &SimSettings,
    records: &[StepRecord],
    touchdowns: &[Touchdown],
    simulated: &Robot,
) -> Comparison {
    compare_with(
        &ModelDynamics::EXACT,
        robot,
        reference,
        settings,
        records,
        touchdowns,
        simulated,
    )
}

/// [`compare`] with the model's dynamics given (see [`super::model_dynamics`]).
pub fn compare_with(
    dynamics: &ModelDynamics,
    robot: &Robot,
    reference: &dyn Reference,
    settings: &SimSettings,
    records: &[StepRecord],
    touchdowns: &[Touchdown],
    simulated: &Robot,
) -> Comparison {
    let newton_euler = dynamics.newton_euler;
    let min_normal = settings.cop_min_normal_frac * simulated.weight();
    let sim_mass = simulated.total_mass();
    let views: Vec<ModelView> = records
        .iter()
        .map(|r| r.view(robot, r.stance, min_normal))
        .collect();
    let td_times: Vec<f64> = touchdowns.iter().map(|t| records[t.record].t).collect();
    let mut steps = Vec::with_capacity(records.len());
    for (n, rec) in records.iter().enumerate() {
        let same =
            |m: usize| records[m].half_step == rec.half_step && records[m].stance == rec.stance;
        let central = n >= 1
            && n + 1 < records.len()
            && same(n - 1)
            && same(n + 1)
            && records[n - 1].dt == rec.dt
            && records[n + 1].dt == rec.dt;
        let dt = rec.dt;
        let (mut measured, mut predicted, mut ddq) = (None, None, None);
        let mut predicted_moving_base = None;
        if central {
            let (a, b) = (&views[n], &views[n + 1]);
            let stance = mean_wrench(&a.stance, &b.stance);
            let swing = mean_wrench(&a.swing, &b.swing);
            let dp = (records[n + 1].momentum - records[n - 1].momentum) / (2.0 * dt);
            let m = Measured {
                stance,
                swing,
                momentum_force: records[n]
                    .model_frame()
                    .vector(&(dp - rec.gravity * sim_mass))
                    - swing.force,
                tau: std::array::from_fn(|j| 0.5 * (a.tau[j] + b.tau[j])),
                stance_cop: (stance.force.x > min_normal)
                    .then(|| stance_cop_points(records, n))
                    .flatten(),
            };
            let acc: [f64; NJ] =
                std::array::from_fn(|j| (views[n + 1].dq[j] - views[n - 1].dq[j]) / (2.0 * dt));
            let p = newton_euler(
                robot,
                &views[n].q,
                &views[n].dq,
                &acc,
                &BaseMotion::at_rest(),
                true,
                Some(&m.swing),
            );
            let base = stance_motion(robot, records, n, dt);
            predicted_moving_base = Some(newton_euler(
                robot,
                &views[n].q,
                &views[n].dq,
                &acc,
                &base,
                true,
                Some(&m.swing),
            ));
            measured = Some(m);
            predicted = Some(p);
            ddq = Some(acc);
        }
        let near_impact = td_times.iter().any(|&t| {
            rec.t >= t - settings.exclude_before_impact - 1e-12
                && rec.t <= t + settings.exclude_after_impact + 1e-12
        });
        let included =
            central && rec.dt == settings.dt && rec.t > settings.exclude_start && !near_impact;
        steps.push(ComparedStep {
            view: views[n],
            measured,
            predicted,
            predicted_moving_base,
            ddq,
            plan: rec.plan_reaction,
            included,
        });
    }
    let impacts = compare_impacts_with(
        dynamics, robot, reference, settings, records, touchdowns, min_normal,
    );
    let metrics = metrics_of(
        robot,
        records,
        &steps,
        &impacts,
        touchdowns.len(),
        min_normal,
    );
    Comparison {
        steps,
        impacts,
        metrics,
    }
}

/// The stance foot's centre of pressure over records n and n+1 from the contact points
/// (normal-impulse-weighted), in the model frame of record n: (y, z) in R0.
fn stance_cop_points(records: &[StepRecord], n: usize) -> Option<(f64, f64)> {
    let i = foot_index(records[n].stance);
    let (a, b) = (&records[n].feet[i], &records[n + 1].feet[i]);
    let total = a.normal_impulse + b.normal_impulse;
    (total > 0.0).then(|| {
        let p = records[n]
            .model_frame()
            .point(&((a.normal_moment + b.normal_moment) / total));
        (p.y, p.z)
    })
}

/// The stance foot's motion at record n (central differences over n ± 1), in the model frame
/// of record n: ω₀, ω̇₀ and the acceleration of the sole origin, with gravity in the direction
/// the foot's measured tilt gives it. Newton–Euler (eq. 1) carries gravity as the base's
/// acceleration +|g| along R0's x; on a tilted sole R0's x is not the vertical, so `dv` is
/// the sole origin's acceleration minus gravity (the robot's |g| along the simulator's down,
/// [`StepRecord::gravity`]), both in R0, less the |g| x̂ that
/// [`newton_euler`](crate::dynamics::newton_euler()) adds back. (Adding |g| x̂ whatever the
/// tilt put the weight of the whole robot at the wrong angle: on the humanoid it was half of the
/// clean stance-ankle torque error (78 mN·m RMS with it, 38 without), and an error that grew as
/// dt shrank.)
fn stance_motion(robot: &Robot, records: &[StepRecord], n: usize, dt: f64) -> BaseMotion<f64> {
    let side = records[n].stance;
    let i = foot_index(side);
    let link = foot_link(side);
    let sole_in_link = if i == 0 {
        Frame::identity()
    } else {
        dh_transform(robot.dh(NJ), 0.0)
    };
    // Foot centre of mass in the sole frame.
    let c_sole = sole_in_link.rot.transpose() * (robot.links[link].com - sole_in_link.pos);
    let origin_velocity = |r: &StepRecord| {
        let (vc, w) = r.foot_twists[i];
        let sole = &r.soles[i];
        let c = sole.apply(&c_sole);
        (vc + w.cross(&(sole.pos - c)), w)
    };
    let (va, wa) = origin_velocity(&records[n - 1]);
    let (vb, wb) = origin_velocity(&records[n + 1]);
    let mf = records[n].model_frame();
    BaseMotion {
        omega: mf.pseudo(&records[n].foot_twists[i].1),
        domega: mf.pseudo(&((wb - wa) / (2.0 * dt))),
        dv: {
            // The model's gravity — the robot's |g| — along the simulator's down (the direction
            // of its world's gravity, in the axes its records are in): a simulator whose gravity
            // is off in size is seen, one whose world is turned is read in its own axes.
            let down = records[n].gravity.try_normalize(0.0).unwrap_or_default();
            let mut dv = mf.vector(&((vb - va) / (2.0 * dt) - robot.gravity * down));
            dv.x -= robot.gravity;
            dv
        },
    }
}

/// max over joints of |Σe_j/n_j| / √(Στ_j²/n_j) (`mb_torque_bias_max_frac`) from each joint's
/// sums of errors e_j and torques² over its n_j samples, over the joints that carry a torque;
/// `None` when no joint does.
fn worst_relative_bias(
    sum_err: &[f64; NJ],
    sum_tau_sq: &[f64; NJ],
    n: &[usize; NJ],
) -> Option<f64> {
    (0..NJ)
        .filter(|&j| n[j] > 0 && sum_tau_sq[j] > 0.0)
        .map(|j| {
            let n = n[j] as f64;
            (sum_err[j] / n).abs() / (sum_tau_sq[j] / n).sqrt()
        })
        .filter(|x| x.is_finite())
        .fold(None, |a: Option<f64>, x| Some(a.map_or(x, |a| a.max(x))))
}

fn metrics_of(
    robot: &Robot,
    records: &[StepRecord],
    steps: &[ComparedStep],
    impacts: &[ImpactComparison],
    completed: usize,
    min_normal: f64,
) -> Metrics {
    let w = robot.weight();
    let mut normal = Stat::default();
    let mut tangential = Stat::default();
    let mut moment = Stat::default();
    let mut cop = Stat::default();
    let mut p_normal = Stat::default();
    let mut p_tangential = Stat::default();
    let mut p_moment = Stat::default();
    let mut p_cop = Stat::default();
    let mut torque = Stat::default();
    let (mut mb_normal, mut mb_tangential, mut mb_moment, mut mb_cop) = (
        Stat::default(),
        Stat::default(),
        Stat::default(),
        Stat::default(),
    );
    let mut mb_torque = Stat::default();
    let mut mb_momentum = Stat::default();
    // Per joint: Σ(τ − τ̂) and Σ τ² of the moving-base comparison (`mb_torque_bias_max_frac`).
    let (mut mb_bias, mut tau_sq, mut n_tau) = ([0.0f64; NJ], [0.0f64; NJ], [0usize; NJ]);
    let mut tracking = Stat::default();
    let mut last_tracking = Stat::default();
    let last_half = steps
        .iter()
        .zip(records)
        .filter(|(s, _)| s.included)
        .map(|(_, r)| r.half_step)
        .max();
    let (mut pd2, mut tau2) = (0.0, 0.0);
    let mut cop_consistency = Stat::default();
    let cop_of = |w: &Wrench<f64>| (w.force.x > min_normal).then(|| w.cop());
    let dist_mm =
        |a: (f64, f64), b: (f64, f64)| ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt() * 1e3;
    for (s, rec) in steps.iter().zip(records).filter(|(s, _)| s.included) {
        let (Some(m), Some(p), Some(b)) = (&s.measured, &s.predicted, &s.predicted_moving_base)
        else {
            continue;
        };
        let last = Some(rec.half_step) == last_half;
        if let (Some(a), Some(b)) = (m.stance_cop, cop_of(&m.stance)) {
            cop_consistency.push(dist_mm(a, b));
        }
        let against = |r: &Wrench<f64>,
                       normal: &mut Stat,
                       tangential: &mut Stat,
                       moment: &mut Stat,
                       cop: &mut Stat| {
            let df = m.stance.force - r.force;
            normal.push(df.x / w);
            tangential.push((df.y * df.y + df.z * df.z).sqrt() / w);
            moment.push((m.stance.moment - r.moment).norm());
            if let (Some(a), Some(b)) = (m.stance_cop, cop_of(r)) {
                cop.push(dist_mm(a, b));
            }
        };
        against(
            &p.reaction,
            &mut normal,
            &mut tangential,
            &mut moment,
            &mut cop,
        );
        against(
            &s.plan,
            &mut p_normal,
            &mut p_tangential,
            &mut p_moment,
            &mut p_cop,
        );
        against(
            &b.reaction,
            &mut mb_normal,
            &mut mb_tangential,
            &mut mb_moment,
            &mut mb_cop,
        );
        mb_momentum.push((m.momentum_force - b.reaction.force).norm() / w);
        for j in 0..NJ {
            torque.push(m.tau[j] - p.tau[j]);
            let mb_err = m.tau[j] - b.tau[j];
            mb_torque.push(mb_err);
            if mb_err.is_finite() {
                mb_bias[j] += mb_err;
                tau_sq[j] += m.tau[j] * m.tau[j];
                n_tau[j] += 1;
            }
            tracking.push(s.view.q_ref[j] - s.view.q[j]);
            if last {
                last_tracking.push(s.view.q_ref[j] - s.view.q[j]);
            }
            pd2 += (s.view.tau[j] - s.view.tau_ff[j]).powi(2);
            tau2 += s.view.tau[j].powi(2);
        }
    }
    let slip = records.iter().map(|r| r.stance_slip).fold(0.0, f64::max);
    let tilt = records.iter().map(|r| r.stance_tilt).fold(0.0, f64::max);
    let max_of = |f: &dyn Fn(&ImpactComparison) -> Option<f64>| {
        impacts
            .iter()
            .filter_map(f)
            .fold(None, |acc: Option<f64>, x| {
                Some(acc.map_or(x, |a| a.max(x)))
            })
    };
    Metrics {
        normal_force_rms_frac_weight: normal.rms(),
        normal_force_max_frac_weight: normal.max_abs(),
        tangential_force_rms_frac_weight: tangential.rms(),
        moment_rms_nm: moment.rms(),
        cop_rms_mm: cop.rms(),
        cop_max_mm: cop.max_abs(),
        cop_points_vs_wrench_rms_mm: cop_consistency.rms(),
        torque_rms_nm: torque.rms(),
        torque_max_nm: torque.max_abs(),
        mb_normal_force_rms_frac_weight: mb_normal.rms(),
        mb_momentum_force_rms_frac_weight: mb_momentum.rms(),
        mb_cop_rms_mm: mb_cop.rms(),
        mb_cop_max_mm: mb_cop.max_abs(),
        mb_torque_rms_nm: mb_torque.rms(),
        mb_torque_bias_max_frac: worst_relative_bias(&mb_bias, &tau_sq, &n_tau),
        plan_normal_force_rms_frac_weight: p_normal.rms(),
        plan_normal_force_max_frac_weight: p_normal.max_abs(),
        plan_tangential_force_rms_frac_weight: p_tangential.rms(),
        plan_moment_rms_nm: p_moment.rms(),
        plan_cop_rms_mm: p_cop.rms(),
        plan_cop_max_mm: p_cop.max_abs(),
        impact_velocity_jump_rel_err: max_of(&|i| i.velocity_jump_rel_err),
        impact_impulse_rel_err: max_of(&|i| i.impulse_rel_err),
        impact_impulse_moment_err_mm: max_of(&|i| i.impulse_moment_err_mm),
        impact_base_velocity_jump_err_frac: max_of(&|i| i.base_velocity_jump_err_frac),
        impact_base_angular_jump_err_frac: max_of(&|i| i.base_angular_jump_err_frac),
        impact_velocity_jump_rel_err_raw: max_of(&|i| i.velocity_jump_rel_err_raw),
        impact_impulse_rel_err_raw: max_of(&|i| i.impulse_rel_err_raw),
        impact_old_stance_normal_frac: impacts
            .iter()
            .filter_map(|i| {
                i.predicted
                    .map(|p| p.impulse)
                    .filter(|p| p.force.x > 0.0)
                    .map(|p| i.measured.old_stance_impulse.force.x / p.force.x)
            })
            .fold(None, |acc: Option<f64>, x| {
                Some(acc.map_or(x, |a| if x.abs() > a.abs() { x } else { a }))
            }),
        plan_impact_velocity_jump_rel_err: max_of(&|i| i.plan_velocity_jump_rel_err),
        plan_impact_impulse_rel_err: max_of(&|i| i.plan_impulse_rel_err),
        tracking_rms_rad: tracking.rms(),
        last_half_step_tracking_rms_rad: last_tracking.rms(),
        pd_torque_share: (tau2 > 0.0).then(|| (pd2 / tau2).sqrt()),
        stance_slip_max_mm: Some(slip * 1e3),
        stance_tilt_max_deg: Some(tilt.to_degrees()),
        half_steps_completed: Some(completed as f64),
        compared_steps: Some(steps.iter().filter(|s| s.included).count() as f64),
        ..Metrics::default()
    }
}
