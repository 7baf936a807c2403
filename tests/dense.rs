//! The dense check in time (issue 10): it finds the continuous maximum of every path
//! constraint, checked against an independent recomputation sampled every 20 µs; and the
//! planner's refinement removes a violation between the grid points (the paper's constraint
//! set at T_s = 0.58 s, where a landing corner dips below the ground before the impact).

use gaitlab::dynamics::inverse_dynamics;
use gaitlab::gait::dense::dense_check;
use gaitlab::gait::initial::initial_guess;
use gaitlab::gait::{ConstraintSet, Family, GaitSettings, HalfStep};
use gaitlab::kinematics::{forward_kinematics, swing_sole_corners};
use gaitlab::model::{Robot, NJ};
use gaitlab::plan::{optimize, PlanRequest, PlanStatus};

/// Every path family's scaled value at time t, written out from the constraint definitions of
/// the README (eq. 16–18, 20, 21, 23, 25, the clearances) with the dynamics and kinematics
/// functions directly, not through the planner's row code.
fn direct(robot: &Robot, s: &GaitSettings, hs: &HalfStep<f64>, t: f64) -> Vec<(Family, f64)> {
    let st = hs.spline.eval(t);
    let id = inverse_dynamics(robot, &st.q, &st.dq, &st.ddq);
    let f = forward_kinematics(robot, &st.q);
    let w = robot.weight();
    let mut out = Vec::new();
    for j in 0..NJ {
        let l = &robot.joints[j].limits;
        out.push((Family::Torque, (id.tau[j] / l.tau_max).powi(2) - 1.0));
        out.push((Family::JointVelocity, (st.dq[j] / l.dq_max).powi(2) - 1.0));
        let (c, h) = (0.5 * (l.q_max + l.q_min), 0.5 * (l.q_max - l.q_min));
        out.push((Family::JointPosition, ((st.q[j] - c) / h).powi(2) - 1.0));
    }
    let r = &id.reaction;
    let (fx, fy, fz) = (r.force.x, r.force.y, r.force.z);
    out.push((
        Family::StanceFriction,
        ((fy * fy + fz * fz + 1e-6 * w * w).sqrt() - s.friction * fx) / w,
    ));
    out.push((Family::StanceUnilateral, -fx / w));
    let (cy, cz) = r.cop();
    let foot = &robot.foot;
    for (v, c, h) in [
        (cy, foot.center[0], 0.5 * foot.width),
        (cz, foot.center[1], 0.5 * foot.length),
    ] {
        out.push((
            Family::CenterOfPressure,
            (((v - c) * fx).powi(2) - (h * fx).powi(2)) / (h * w).powi(2),
        ));
    }
    let edge = foot.center[0] - 0.5 * foot.width - s.foot_gap;
    for c in swing_sole_corners(robot, &f) {
        out.push((Family::LateralClearance, (c.y - edge) / 0.05));
        out.push((Family::SwingClearance, -c.x / 0.01));
    }
    for (swing, stance) in [(10, 3), (11, 1)] {
        out.push((
            Family::LegClearance,
            (f[swing].pos.y - f[stance].pos.y + s.leg_gap) / 0.05,
        ));
    }
    out
}

/// The largest direct value of each family over the times `ts`.
fn direct_max(
    robot: &Robot,
    s: &GaitSettings,
    hs: &HalfStep<f64>,
    times: &[f64],
) -> Vec<(Family, f64, f64)> {
    let mut best: Vec<(Family, f64, f64)> = Vec::new();
    for &t in times {
        for (fam, v) in direct(robot, s, hs, t) {
            match best.iter_mut().find(|b| b.0 == fam) {
                Some(b) if v > b.1 => *b = (fam, v, t),
                Some(_) => {}
                None => best.push((fam, v, t)),
            }
        }
    }
    best
}

/// Every 20 µs over the half step, plus the spline knots (where the torques have kinks).
fn fine_times(hs: &HalfStep<f64>) -> Vec<f64> {
    let ts = hs.spline.duration();
    let n = (ts / 2e-5).round() as usize;
    let mut t: Vec<f64> = (0..=n).map(|k| ts * k as f64 / n as f64).collect();
    t.extend_from_slice(&hs.spline.knots);
    t
}

#[test]
fn dense_check_finds_the_continuous_maximum_of_every_family() {
    let robot = Robot::spejbl();
    let settings = GaitSettings::default();
    // The initial guess, and the default optimum on the 25-point grid alone: its active rows
    // bulge past their limits between the grid points.
    let grid_only = optimize(
        &robot,
        &PlanRequest {
            refinement_rounds: 0,
            ..PlanRequest::default()
        },
        &mut |_| {},
    )
    .unwrap()
    .evaluation
    .params;
    let mut near_limit = 0;
    for p in [initial_guess(&robot, &settings).unwrap(), grid_only] {
        near_limit += check_against_direct(&robot, &settings, &p);
    }
    assert!(near_limit >= 4, "{near_limit}");
}

/// Compares the dense check of `p` with the direct recomputation; returns how many families
/// were within 0.01 of their limit (checked exactly).
fn check_against_direct(
    robot: &Robot,
    settings: &GaitSettings,
    p: &[f64; gaitlab::gait::NP],
) -> usize {
    let hs = HalfStep::build(robot, settings, p).unwrap();
    let d = dense_check(robot, settings, &hs);
    let reference = direct_max(robot, settings, &hs, &fine_times(&hs));
    assert_eq!(d.worst.len(), 9, "nine path families in the full set");
    let mut near = 0;
    for w in &d.worst {
        let (_, v, t) = reference.iter().find(|r| r.0 == w.family).unwrap();
        println!(
            "{:<20} dense {:+.9e} at {:.6} s, direct (20 µs) {:+.9e} at {:.6} s",
            w.family.key(),
            w.value,
            w.time,
            v,
            t
        );
        if w.value > -1e-2 {
            near += 1;
            // Within 0.01 of its limit the dense check's maximum is the continuous one: no
            // sample exceeds it, and sampling every 20 µs comes within the rows' curvature
            // times (10 µs)² of it.
            assert!(
                *v <= w.value + 1e-9,
                "{}: a sample exceeds the dense maximum",
                w.family.key()
            );
            assert!(
                w.value <= v + 2e-6,
                "{}: dense maximum not reached",
                w.family.key()
            );
        } else {
            // Farther from the limit it is the best of the samples (at most 1 ms apart).
            assert!((w.value - v).abs() <= 1e-3, "{}", w.family.key());
        }
    }
    // Its report: the sampling it used, and the verdict.
    assert!(d.grid.step <= 1e-3 && d.grid.fine_step <= 1e-5);
    assert!(d.max_violation > d.tolerance && !d.is_feasible());
    near
}

#[test]
fn refinement_removes_the_landing_corner_below_the_ground() {
    let robot = Robot::spejbl();
    let settings = GaitSettings {
        constraints: ConstraintSet::Paper,
        ..GaitSettings::default()
    };
    let grid_only = optimize(
        &robot,
        &PlanRequest {
            settings: settings.clone(),
            refinement_rounds: 0,
            ..PlanRequest::default()
        },
        &mut |_| {},
    )
    .unwrap();
    // On the grid alone the plan is optimal, but a sole corner is below the ground between the
    // last interior grid point (0.556 s) and the impact: the plan is not written as feasible.
    assert_eq!(grid_only.result.status, gaitlab::optim::SqpStatus::Optimal);
    assert!(grid_only.evaluation.max_violation <= 1e-6);
    assert_eq!(grid_only.status, PlanStatus::InfeasibleBetweenGridPoints);
    assert!(!grid_only.record.feasible);
    let hs = &grid_only.evaluation.half_step;
    let depth = |hs: &HalfStep<f64>, t: f64| {
        let f = forward_kinematics(&robot, &hs.spline.eval(t).q);
        swing_sole_corners(&robot, &f)
            .iter()
            .map(|c| -c.x)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let last: Vec<f64> = (0..=24000)
        .map(|k| 0.556 + 0.024 * k as f64 / 24000.0)
        .collect();
    let worst = last
        .iter()
        .map(|&t| depth(hs, t))
        .fold(f64::NEG_INFINITY, f64::max);
    println!(
        "grid-only plan: deepest landing corner {:.3} mm below the ground",
        worst * 1e3
    );
    assert!(worst > 1e-4, "{worst}");

    let refined = optimize(
        &robot,
        &PlanRequest {
            settings,
            ..PlanRequest::default()
        },
        &mut |_| {},
    )
    .unwrap();
    assert!(refined.status.is_feasible(), "{}", refined.status);
    assert!(refined.evaluation.dense.max_violation <= 1e-6);
    assert!(refined.record.feasible);
    let hs = &refined.evaluation.half_step;
    // Every 1 µs over the last 24 ms (and every 20 µs elsewhere): no corner deeper than the
    // dense tolerance (1e-6 of the row's 0.01 m scale, i.e. 10 nm).
    let worst = last
        .iter()
        .map(|&t| depth(hs, t))
        .fold(f64::NEG_INFINITY, f64::max);
    println!(
        "refined plan: deepest corner near the impact {:.2e} m",
        worst
    );
    assert!(worst <= 1e-8, "{worst}");
    let reference = direct_max(&robot, &refined.settings, hs, &fine_times(hs));
    for fam in ConstraintSet::Paper
        .families()
        .iter()
        .filter(|f| f.is_path())
    {
        let v = reference.iter().find(|r| r.0 == *fam).unwrap().1;
        assert!(v <= 1e-6, "{}: {v}", fam.key());
    }
}
