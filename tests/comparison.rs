//! The comparison sees what it is shown: the simulated side of a real replay is doctored in a
//! known way and every metric must move by the amount the doctoring implies, computed here from
//! the doctoring alone (and the clean run's own value as the bound on the rest).
//!
//! These are the checks a verdict cannot give: a comparison that compares norms instead of
//! vectors, skips samples or impacts, or takes a "measured" quantity from the model passes every
//! clean scenario (its errors only get smaller) and most known-bad ones (a scaled error keeps
//! its direction). Here
//!
//! * a reversal keeps every norm and changes every vector: a norm comparison reports ≈ 0
//!   where the vector one reports twice the quantity;
//! * an offset in one record must reach the measurement whole (no record of a window skipped);
//! * a change of the simulated side must reach the metric at all (nothing taken from the model).
//!
//! The bound used throughout is Minkowski's inequality: if the doctoring adds `d_n` to every
//! per-step error `e_n`, then |RMS(e + d) − RMS(d)| ≤ RMS(e), the clean metric.

use gaitlab::dynamics::impact_map_moving;
use gaitlab::model::{Robot, NJ};
use gaitlab::plan::reference::PlannedGait;
use gaitlab::plan::{optimize, PlanRequest};
use gaitlab::sim::measure::StepRecord;
use gaitlab::sim::replay::ReplayResult;
use gaitlab::sim::world::foot_index;
use gaitlab::sim::{replay, SimSettings};
use gaitlab::validate::compare::Comparison;
use gaitlab::validate::impact::compare_impact;
use gaitlab::validate::{compare, Metrics};
use nalgebra::Vector3;
use std::sync::OnceLock;

struct Run {
    gait: PlannedGait,
    settings: SimSettings,
    replay: ReplayResult,
    clean: Comparison,
}

/// The default gait, four half steps at the default settings (1 ms, fine impact windows).
fn run() -> &'static Run {
    static R: OnceLock<Run> = OnceLock::new();
    R.get_or_init(|| {
        let robot = Robot::spejbl();
        let plan = optimize(&robot, &PlanRequest::default(), &mut |_| {}).unwrap();
        let gait = PlannedGait::from_plan(&robot, &plan);
        let settings = SimSettings {
            half_steps: 4,
            ..SimSettings::default()
        };
        let replay = replay(&gait.robot, &gait, &settings, &mut |_, _| {}).unwrap();
        let clean = compare_records(&gait, &settings, &replay, &replay.records);
        assert!(clean.impacts.len() >= 3, "{} impacts", clean.impacts.len());
        Run {
            gait,
            settings,
            replay,
            clean,
        }
    })
}

fn compare_records(
    gait: &PlannedGait,
    settings: &SimSettings,
    replay: &ReplayResult,
    records: &[StepRecord],
) -> Comparison {
    compare(
        &gait.robot,
        gait,
        settings,
        records,
        &replay.touchdowns,
        &gait.robot,
    )
}

/// The comparison of the replay's records after `doctor` changed them.
fn doctored(doctor: impl Fn(usize, &mut StepRecord)) -> Metrics {
    let r = run();
    let mut records = r.replay.records.clone();
    for (n, rec) in records.iter_mut().enumerate() {
        doctor(n, rec);
    }
    compare_records(&r.gait, &r.settings, &r.replay, &records).metrics
}

/// The stance sole's normal (world) at a record: the model frame's x axis.
fn stance_normal(rec: &StepRecord) -> Vector3<f64> {
    rec.model_frame().vector_to_world(&Vector3::x())
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    assert!(n > 0);
    (s / n as f64).sqrt()
}

/// Asserts |value − expected| ≤ clean (+ a rounding margin): Minkowski's bound.
fn within(what: &str, value: Option<f64>, expected: f64, clean: Option<f64>) {
    let (v, c) = (value.unwrap(), clean.unwrap());
    assert!(
        (v - expected).abs() <= c + 1e-9 * expected.abs().max(1.0),
        "{what}: {v}, expected {expected} within the clean {c}"
    );
    // A comparison of norms would report at most the clean value (|a| − |b| ≤ |a − b|): the
    // interval above must lie clear of [0, clean].
    assert!(
        expected > 2.5 * c,
        "{what}: the doctoring ({expected}) must stand well above the clean value ({c})"
    );
}

/// Included steps of the clean comparison (the ones every continuous-phase metric averages).
fn included() -> impl Iterator<Item = &'static gaitlab::validate::ComparedStep> {
    run().clean.steps.iter().filter(|s| s.included)
}

#[test]
fn an_offset_normal_force_reaches_the_model_plan_and_moving_base_errors_whole() {
    let r = run();
    let df = 0.05 * r.replay.weight;
    let m = doctored(|_, rec| {
        let i = foot_index(rec.stance);
        let u = stance_normal(rec);
        rec.feet[i].force += u * df;
    });
    let c = &r.clean.metrics;
    within(
        "model normal force",
        m.normal_force_rms_frac_weight,
        0.05,
        c.normal_force_rms_frac_weight,
    );
    within(
        "plan normal force",
        m.plan_normal_force_rms_frac_weight,
        0.05,
        c.plan_normal_force_rms_frac_weight,
    );
    within(
        "moving-base normal force",
        m.mb_normal_force_rms_frac_weight,
        0.05,
        c.mb_normal_force_rms_frac_weight,
    );
}

/// `mb_momentum_force_rms_frac_weight` reads the simulated momentum, not the contact forces: an
/// offset stance force (what rapier's contact bookkeeping adds) leaves it as it was, bit for
/// bit, while a steady horizontal force in the momentum's change — the momentum ramped by
/// δ·t, δ = 5 % of the weight across the vertical — reaches it whole. Across the vertical, so
/// that a comparison of the forces' norms would miss it: |F + δ| − |F| ≈ |δ|²/(2|F|), 0.13 %.
#[test]
fn the_momentum_force_reads_the_momentum_not_the_contact_forces() {
    let r = run();
    let c = &r.clean.metrics;
    let offset = doctored(|_, rec| {
        let i = foot_index(rec.stance);
        let u = stance_normal(rec);
        rec.feet[i].force += u * (0.05 * r.replay.weight);
    });
    assert!(
        offset.mb_normal_force_rms_frac_weight
            > c.mb_normal_force_rms_frac_weight.map(|x| x + 0.04)
    );
    assert_eq!(
        offset.mb_momentum_force_rms_frac_weight,
        c.mb_momentum_force_rms_frac_weight
    );
    let ramped = doctored(|_, rec| {
        // A horizontal direction of the simulator's world, whichever axis is its vertical.
        let g = rec.gravity.normalize();
        let a = if g.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let across = (a - g * a.dot(&g)).normalize();
        rec.momentum += across * (0.05 * r.replay.weight * rec.t);
    });

    within(
        "moving-base force against the momentum",
        ramped.mb_momentum_force_rms_frac_weight,
        0.05,
        c.mb_momentum_force_rms_frac_weight,
    );
    assert_eq!(
        ramped.mb_normal_force_rms_frac_weight,
        c.mb_normal_force_rms_frac_weight
    );
}

/// The tangential force reversed about the sole normal: the same size, the opposite direction.
#[test]
fn a_reversed_tangential_force_is_an_error_of_twice_its_size() {
    let r = run();
    let w = r.replay.weight;
    let m = doctored(|_, rec| {
        let i = foot_index(rec.stance);
        let u = stance_normal(rec);
        let f = rec.feet[i].force;
        rec.feet[i].force = u * (2.0 * f.dot(&u)) - f;
    });
    let expected = rms(included().map(|s| {
        let f = s.measured.unwrap().stance.force;
        2.0 * (f.y * f.y + f.z * f.z).sqrt() / w
    }));
    let c = &r.clean.metrics;
    within(
        "tangential force",
        m.tangential_force_rms_frac_weight,
        expected,
        c.tangential_force_rms_frac_weight,
    );
    within(
        "plan tangential force",
        m.plan_tangential_force_rms_frac_weight,
        expected,
        c.plan_tangential_force_rms_frac_weight,
    );
}

/// The stance moment about R0's origin reversed.
#[test]
fn a_reversed_moment_is_an_error_of_twice_its_size() {
    let r = run();
    let m = doctored(|_, rec| {
        let i = foot_index(rec.stance);
        // About R0's origin o the measured moment is M + (p − o) × F; M' = −M − 2 (p − o) × F
        // reverses it whole.
        let k = &mut rec.feet[i];
        let o = rec.soles[i].pos;
        k.moment = -k.moment - (k.point - o).cross(&k.force) * 2.0;
    });
    let expected = rms(included().map(|s| 2.0 * s.measured.unwrap().stance.moment.norm()));
    let c = &r.clean.metrics;
    within("moment", m.moment_rms_nm, expected, c.moment_rms_nm);
    within(
        "plan moment",
        m.plan_moment_rms_nm,
        expected,
        c.plan_moment_rms_nm,
    );
}

/// The contact points' centre of pressure mirrored through the sole origin: the same distance
/// from it, on the other side.
#[test]
fn a_mirrored_centre_of_pressure_is_an_error_of_twice_its_distance() {
    let r = run();
    let m = doctored(|_, rec| {
        let i = foot_index(rec.stance);
        let k = &mut rec.feet[i];
        // The mirror of each contact point p through the sole origin o is 2o − p.
        k.normal_moment = rec.soles[i].pos * (2.0 * k.normal_impulse) - k.normal_moment;
    });
    // Steps whose measured CoP exists in both runs (the CoP of the wrench is unchanged).
    let expected = rms(included().filter_map(|s| {
        s.measured
            .unwrap()
            .stance_cop
            .map(|(y, z)| 2.0 * (y * y + z * z).sqrt() * 1e3)
    }));
    let c = &r.clean.metrics;
    within("CoP", m.cop_rms_mm, expected, c.cop_rms_mm);
    within("plan CoP", m.plan_cop_rms_mm, expected, c.plan_cop_rms_mm);
    within(
        "moving-base CoP",
        m.mb_cop_rms_mm,
        expected,
        c.mb_cop_rms_mm,
    );
    // The maxima: |max|2c + e| − max|2c|| ≤ max|e|.
    let expected_max = included()
        .filter_map(|s| {
            s.measured
                .unwrap()
                .stance_cop
                .map(|(y, z)| 2.0 * (y * y + z * z).sqrt() * 1e3)
        })
        .fold(0.0, f64::max);
    // (The rigid-foot maximum is left out: its clean value, 50 mm, is not far enough below.)
    within(
        "plan CoP max",
        m.plan_cop_max_mm,
        expected_max,
        c.plan_cop_max_mm,
    );
    within(
        "moving-base CoP max",
        m.mb_cop_max_mm,
        expected_max,
        c.mb_cop_max_mm,
    );
}

/// Every applied torque reversed: each joint's error becomes −τ − τ_model.
#[test]
fn reversed_torques_are_an_error_of_twice_their_size() {
    let r = run();
    let m = doctored(|_, rec| {
        for j in 0..NJ {
            rec.tau[j] = -rec.tau[j];
        }
    });
    let expected = rms(included().flat_map(|s| {
        let t = s.measured.unwrap().tau;
        (0..NJ).map(move |j| 2.0 * t[j])
    }));
    let c = &r.clean.metrics;
    within("torque", m.torque_rms_nm, expected, c.torque_rms_nm);
    within(
        "moving-base torque",
        m.mb_torque_rms_nm,
        expected,
        c.mb_torque_rms_nm,
    );
}

/// The targets offset by 0.05 rad on every joint: the tracking error is that offset (in either
/// sign, the labelling of a left stance mirrors some joints).
#[test]
fn an_offset_target_is_the_tracking_error() {
    let r = run();
    let m = doctored(|_, rec| {
        for j in 0..NJ {
            rec.q_ref[j] += 0.05;
        }
    });
    within(
        "tracking",
        m.tracking_rms_rad,
        0.05,
        r.clean.metrics.tracking_rms_rad,
    );
}

/// The continuous-phase window is the one the settings state: a step counts when it and both
/// its neighbours are in one half step at the scenario's `dt`, after `exclude_start`, and
/// outside `[t_td − exclude_before_impact, t_td + exclude_after_impact]` of every touchdown.
/// Counted here from the records, and every counted step must reach the maximum: a spike on
/// the normal force of one record shows in the maximum whichever record it is.
#[test]
fn every_step_of_the_stated_window_is_compared() {
    let r = run();
    let (s, recs) = (&r.settings, &r.replay.records);
    let tds: Vec<f64> = r
        .replay
        .touchdowns
        .iter()
        .map(|t| recs[t.record].t)
        .collect();
    let counted: Vec<usize> = (1..recs.len() - 1)
        .filter(|&n| {
            let same = |m: usize| {
                recs[m].half_step == recs[n].half_step
                    && recs[m].stance == recs[n].stance
                    && recs[m].dt == s.dt
            };
            same(n - 1)
                && same(n)
                && same(n + 1)
                && recs[n].t > s.exclude_start
                && tds.iter().all(|&t| {
                    recs[n].t < t - s.exclude_before_impact - 1e-12
                        || recs[n].t > t + s.exclude_after_impact + 1e-12
                })
        })
        .collect();
    assert!(counted.len() > 500, "{} steps", counted.len());
    assert_eq!(
        r.clean.metrics.compared_steps,
        Some(counted.len() as f64),
        "compared steps"
    );
    // A spike of 2 weights on one record is a mean error of one weight in the steps n − 1 and n
    // (each compares the mean of its record and the next).
    let clean_max = r.clean.metrics.normal_force_max_frac_weight.unwrap();
    let picks = [
        0,
        1,
        counted.len() / 3,
        counted.len() / 2,
        counted.len() - 1,
    ];
    for &k in &picks {
        let spiked = counted[k];
        let m = doctored(|n, rec| {
            if n == spiked {
                let i = foot_index(rec.stance);
                let u = stance_normal(rec);
                rec.feet[i].force += u * (2.0 * r.replay.weight);
            }
        });
        let max = m.normal_force_max_frac_weight.unwrap();
        assert!(
            (max - 1.0).abs() <= clean_max + 1e-9,
            "a spike at record {spiked} (t = {}): maximum {max}",
            recs[spiked].t
        );
    }
}

/// Each impact's measurement counts every record of its window and its post-impact fit: a
/// tangential impulse added in any one window record moves the measured impulse by exactly that
/// impulse, and a rate offset on every record from the window's end on moves the measured
/// post-impact rates by exactly that offset (a line fitted to shifted points shifts). Every
/// impact then reaches the maximum the metrics report.
#[test]
fn every_record_of_every_impact_window_reaches_its_measurement() {
    let r = run();
    let recs = &r.replay.records;
    for (k, imp) in r.clean.impacts.iter().enumerate() {
        let m0 = imp.measured;
        let p = m0.pre_record;
        let mf = recs[p].model_frame_for(recs[p].stance);
        let up = mf.vector_to_world(&Vector3::x());
        let landing = foot_index(recs[p].stance.other());
        // Half the predicted impulse, sideways (tangential: the window and the impact instant,
        // found from the normal force, stay the same).
        let size = 0.5 * imp.predicted.unwrap().impulse.force.norm();
        let other = if up.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let side = up.cross(&other).normalize() * size;
        for c in p + 1..=p + m0.window_steps {
            let mut records = recs.clone();
            let dt = records[c].dt;
            records[c].feet[landing].force += side / dt;
            let cmp = compare_records(&r.gait, &r.settings, &r.replay, &records);
            let got = cmp.impacts[k].measured.impulse.force - m0.impulse.force;
            assert!(
                (got - mf.vector(&side)).norm() <= 1e-9 * size,
                "impact {k}, record {c}: the impulse moved by {got:?}, not {:?}",
                mf.vector(&side)
            );
            assert_eq!(cmp.impacts[k].measured.window_steps, m0.window_steps);
            let clean = imp.impulse_rel_err.unwrap();
            let worst = cmp.metrics.impact_impulse_rel_err.unwrap();
            assert!(
                worst >= 0.5 - clean - 1e-9,
                "impact {k}: the worst impulse error {worst} misses this impact's"
            );
        }
        let mut records = recs.clone();
        let delta = 0.2;
        for rec in records[p + m0.window_steps..].iter_mut() {
            rec.dq[3] += delta;
        }
        let cmp = compare_records(&r.gait, &r.settings, &r.replay, &records);
        let m1 = cmp.impacts[k].measured;
        let shift: Vec<f64> = (0..NJ).map(|j| m1.dq_plus[j] - m0.dq_plus[j]).collect();
        let moved: Vec<usize> = (0..NJ).filter(|&j| shift[j].abs() > 1e-9).collect();
        assert_eq!(moved.len(), 1, "impact {k}: rates moved {shift:?}");
        assert!(
            (shift[moved[0]].abs() - delta).abs() < 1e-9,
            "impact {k}: {shift:?}"
        );
        assert!((0..NJ).all(|j| m1.dq_minus[j] == m0.dq_minus[j]));
    }
}

/// On one measured impact: the jump reversed, the impulse turned by 90°, the impulse moved by
/// 10 mm and the measurement set equal to the map's — each error is what the vector difference
/// gives (2, √2, 10 mm, 0), not what a difference of norms would (0, 0, 0, 0).
#[test]
fn impact_errors_are_vector_differences() {
    let r = run();
    let robot = &r.gait.robot;
    let m0 = r.clean.impacts[1].measured;
    let [v0, w0] = m0.base_minus;
    let map = impact_map_moving(robot, &m0.q, &v0, &w0, &m0.dq_minus).unwrap();
    let jump: Vec<f64> = (0..NJ).map(|j| map.dq_plus[j] - m0.dq_minus[j]).collect();
    let judge = |m| compare_impact(robot, 1, &m, None);

    let mut m = m0;
    m.dq_plus = std::array::from_fn(|j| m0.dq_minus[j] - jump[j]);
    let e = judge(m).velocity_jump_rel_err.unwrap();
    assert!((e - 2.0).abs() < 1e-9, "reversed jump: {e}");

    m.dq_plus = map.dq_plus;
    m.impulse = map.impulse;
    m.base_plus = [map.v0, map.w0];
    let same = judge(m);
    for (what, e) in [
        ("jump", same.velocity_jump_rel_err),
        ("impulse", same.impulse_rel_err),
        ("impulse moment", same.impulse_moment_err_mm),
        ("base velocity", same.base_velocity_jump_err_frac),
        ("base rotation", same.base_angular_jump_err_frac),
    ] {
        assert!(e.unwrap().abs() < 1e-9, "the map itself, {what}: {e:?}");
    }

    let f = map.impulse.force;
    let axis = f.cross(&Vector3::y()).normalize();
    let turned = nalgebra::Rotation3::from_axis_angle(
        &nalgebra::Unit::new_normalize(axis),
        std::f64::consts::FRAC_PI_2,
    ) * f;
    m.impulse.force = turned;
    let e = judge(m).impulse_rel_err.unwrap();
    assert!((e - 2f64.sqrt()).abs() < 1e-9, "turned impulse: {e}");

    m.impulse = map.impulse;
    // 10 mm of lever arm about an axis perpendicular to the impulse.
    m.impulse.moment += axis * (f.norm() * 0.010);
    let e = judge(m).impulse_moment_err_mm.unwrap();
    assert!((e - 10.0).abs() < 1e-6, "moved impulse: {e} mm");

    m.impulse = map.impulse;
    let dv = map.v0 - v0;
    m.base_plus = [v0 - dv, map.w0];
    let e = judge(m).base_velocity_jump_err_frac.unwrap();
    let expected = 2.0 * dv.norm() / m0.landing_speed;
    assert!(
        (e - expected).abs() < 1e-9 * expected.max(1.0) && expected > 1e-3,
        "reversed base velocity jump: {e}, expected {expected}"
    );
}

/// The map given the landing foot's exit (the drop test's comparison): on a measured impact,
/// (a) a foot that stopped — the measurement set to the map's own post-impact state — gives the
/// same prediction as the map with the foot at rest, to rounding; (b) a further impulse on the
/// landing foot alone, which leaves the foot moving, is no error of the map given the exit
/// (the foot-at-rest map is then off by what the foot kept); (c) a change of one joint's rate,
/// which no impulse on the foot produces, is an error of both. The foot-only velocity change of
/// (b) is U − map(U) for an arbitrary U: the map removes from U exactly a velocity change
/// D⁻¹ D_f ι (eq. 11), so this checks the comparison's algebra, not the map (the drop test
/// checks that against rapier).
#[test]
fn the_map_given_the_foots_exit_sees_what_no_foot_impulse_makes() {
    use gaitlab::validate::impact::compare_impact_given_exit;
    use gaitlab::validate::model_dynamics::ModelDynamics;
    let r = run();
    let robot = &r.gait.robot;
    let m0 = r.clean.impacts[1].measured;
    let [v0, w0] = m0.base_minus;
    let map = impact_map_moving(robot, &m0.q, &v0, &w0, &m0.dq_minus).unwrap();
    let given = |m| compare_impact_given_exit(&ModelDynamics::EXACT, robot, 1, &m);
    let at_rest = |m| compare_impact(robot, 1, &m, None);
    let mut m = m0;
    m.dq_plus = map.dq_plus;
    m.base_plus = [map.v0, map.w0];
    let (g, a) = (given(m), at_rest(m));
    let (pg, pa) = (g.predicted.unwrap(), a.predicted.unwrap());
    let scale = map.dq_plus.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    for j in 0..NJ {
        assert!(
            (pg.dq_plus[j] - pa.dq_plus[j]).abs() < 1e-9 * scale,
            "(a) joint {j}"
        );
    }
    assert!((pg.impulse.force - pa.impulse.force).norm() < 1e-9 * pa.impulse.force.norm());
    assert!(g.velocity_jump_rel_err.unwrap() < 1e-9);

    // (b) U: an arbitrary velocity (base twist and joint rates of the order of the landing's).
    let u_dq: [f64; NJ] = std::array::from_fn(|j| 0.3 * ((j as f64) * 1.7).sin());
    let (u_v, u_w) = (Vector3::new(0.05, -0.1, 0.08), Vector3::new(0.4, -0.2, 0.3));
    let mu = impact_map_moving(robot, &m0.q, &u_v, &u_w, &u_dq).unwrap();
    m.dq_plus = std::array::from_fn(|j| map.dq_plus[j] + u_dq[j] - mu.dq_plus[j]);
    m.base_plus = [map.v0 + u_v - mu.v0, map.w0 + u_w - mu.w0];
    let e_given = given(m).velocity_jump_rel_err.unwrap();
    let e_rest = at_rest(m).velocity_jump_rel_err.unwrap();
    assert!(
        e_given < 1e-9,
        "(b) a foot impulse read as an error: {e_given}"
    );
    assert!(
        e_rest > 0.05,
        "(b) the foot-at-rest map missed the foot's exit: {e_rest}"
    );

    // (c) One joint's rate changed after the impact: no foot impulse does that alone.
    m.dq_plus[4] += 0.2;
    let e_given = given(m).velocity_jump_rel_err.unwrap();
    assert!(
        e_given > 0.01,
        "(c) a joint-only change is not seen: {e_given}"
    );
}

/// The verdict itself: an error passes at or below its tolerance and fails above it, a
/// worse-when-lower metric (a clearance, a count) the other way round, and a metric with
/// nothing measured fails (a comparison that measured nothing cannot pass).
#[test]
fn a_verdict_fails_a_larger_error_a_smaller_clearance_and_a_missing_value() {
    use gaitlab::validate::experiment::judge;
    use std::collections::BTreeMap;
    let tol: BTreeMap<String, f64> = [
        ("normal_force_rms_frac_weight", 0.01),
        ("shape_clearance_min_mm", 5.0),
        ("half_steps_completed", 10.0),
        ("impact_impulse_rel_err", 0.1),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    let verdicts = |values: [Option<f64>; 4]| {
        let m: BTreeMap<String, Option<f64>> = tol.keys().cloned().zip(values).collect();
        judge(&tol, &m)
            .into_iter()
            .map(|v| (v.metric, v.pass))
            .collect::<BTreeMap<_, _>>()
    };
    // Keys in sorted order: half_steps_completed, impact_impulse_rel_err,
    // normal_force_rms_frac_weight, shape_clearance_min_mm.
    let at = verdicts([Some(10.0), Some(0.1), Some(0.01), Some(5.0)]);
    assert!(at.values().all(|&p| p), "{at:?}");
    let worse = verdicts([Some(9.0), Some(0.1001), Some(0.0101), Some(4.9)]);
    assert!(worse.values().all(|&p| !p), "{worse:?}");
    let better = verdicts([Some(11.0), Some(0.0), Some(-0.0), Some(50.0)]);
    assert!(better.values().all(|&p| p), "{better:?}");
    let missing = verdicts([None, None, None, None]);
    assert!(missing.values().all(|&p| !p), "{missing:?}");
}
