//! Planner acceptance tests: the default plan is optimal and feasible, obeys the vertical
//! momentum balance of a periodic half step, a speed-constrained solve hits its speed, an
//! impossible speed is reported as not optimal (never a panic), and the sweep's speed edge is
//! the highest speed and its measured family effects are consistent; the QPs solved from the
//! last one's active set reach the optimum of the QPs all solved by Clarabel.

use gaitlab::gait::file::stance_statistics;
use gaitlab::model::Robot;
use gaitlab::plan::PlanStatus;
use gaitlab::plan::{optimize, Plan, PlanRequest};

fn plan(req: &PlanRequest) -> Plan {
    optimize(&Robot::spejbl(), req, &mut |_| {}).expect("planner error")
}

#[test]
fn default_plan_is_optimal_and_feasible() {
    let p = plan(&PlanRequest::default());
    assert_eq!(p.status(), PlanStatus::Optimal, "{}", p.result.message);
    assert!(p.result.max_violation <= 1e-6, "{}", p.result.max_violation);
    assert!(p.evaluation.max_violation <= 1e-6);
    // Feasible between the grid points too (the dense check), and written as such.
    assert!(
        p.evaluation.dense.is_feasible(),
        "{}",
        p.evaluation.dense.max_violation
    );
    assert!(p.record.feasible);
    // Momentum balance over the periodic half step (vertical axis x0): the stance reaction and
    // the impact impulse carry the weight, mean R_x + I_x / T_s = m g. Exact for the model
    // (the relabelled post-impact state equals the initial one); what remains is the
    // 8-point-per-piece quadrature of a smooth reaction (≲1e-9 relative) and round-off, so
    // 1e-6 of the weight is a generous margin that still catches a sign or frame error.
    let robot = Robot::spejbl();
    let (mean_rx, _) = stance_statistics(&robot, &p.evaluation);
    let impulse = p.evaluation.half_step.impact.impulse.force.x;
    let ts = p.evaluation.half_step.spline.duration();
    let w = robot.weight();
    let balance = mean_rx + impulse / ts - w;
    assert!(
        balance.abs() <= 1e-6 * w,
        "mean R_x {mean_rx} + I_x/T_s {} − weight {w} = {balance}",
        impulse / ts
    );
}

#[test]
fn speed_constrained_plan_hits_its_speed() {
    let p = plan(&PlanRequest {
        speed: Some(0.40),
        ..PlanRequest::default()
    });
    assert_eq!(p.status(), PlanStatus::Optimal, "{}", p.result.message);
    assert!(p.result.max_violation <= 1e-6);
    assert!(
        (p.evaluation.speed - 0.40).abs() <= 1e-6,
        "{}",
        p.evaluation.speed
    );
}

#[test]
fn impossible_speed_is_not_optimal() {
    let mut req = PlanRequest {
        speed: Some(3.0),
        ..PlanRequest::default()
    };
    req.sqp.max_iter = 60;
    // The planner runs and reports an infeasible end (an error would skip every check).
    let p = optimize(&Robot::spejbl(), &req, &mut |_| {})
        .unwrap_or_else(|e| panic!("3 m/s must be planned and found infeasible, not fail: {e}"));
    println!(
        "status {:?}, max violation {:.3e}: {}",
        p.status(),
        p.result.max_violation,
        p.result.message
    );
    assert_ne!(p.status(), PlanStatus::Optimal);
    assert!(p.result.max_violation > 1e-6);
}

#[test]
fn the_sweep_measures_the_speed_edge() {
    use gaitlab::plan::sweep::sweep;
    let robot = Robot::spejbl();
    let r = sweep(&robot, &[0.50, 0.60], &PlanRequest::default(), &|_| {});
    let edge = r.edge.as_ref().expect("edge measured");
    let v_edge = edge.speed.expect("edge solved");
    println!(
        "edge {v_edge:.6} m/s, binding {:?}: {:?}",
        edge.binding,
        edge.effects
            .iter()
            .map(|e| (e.family.key(), e.measured_shift))
            .collect::<Vec<_>>()
    );
    // The edge is the highest speed: above every feasible requested speed; 0.60 lies above it
    // and is reported as not reachable, without a solve.
    assert!(r.points[0].is_feasible() && r.points[0].achieved_speed <= v_edge + 1e-9);
    assert!(!r.points[1].is_feasible() && !r.points[1].solved && 0.60 > v_edge);
    assert_eq!(r.max_feasible_speed, Some(0.50));
    // Relaxing a family cannot lower the highest speed (beyond the J term's 1e-3 weight).
    let mut measured = 0;
    for e in &edge.effects {
        if let Some(d) = e.measured_shift {
            assert!(d >= -1e-5, "{}: {d}", e.family.key());
            measured += 1;
        }
    }
    assert!(measured >= 3, "{measured}");
    // The binding family is the one whose relaxation moves the edge most.
    let top = edge
        .effects
        .iter()
        .filter_map(|e| e.measured_shift.map(|d| (d, e.family)))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .unwrap();
    assert_eq!(r.limiting_family, Some(top.1));
}

/// The QP steps certified on the last QP's active set (`optim::active_set`) lead to the
/// optimum the SQP reaches with every QP solved by Clarabel, an interior-point method that
/// needs no guess: the same J to 1e-8 relative (both stop at a KKT error of 1e-6, so J's last
/// digits follow rounding in the QP solutions: measured 4.7e-10 here, up to 8e-9 on the
/// humanoid, G1, T_s free and an imposed speed), no more iterations, and most QPs certified.
#[test]
fn qps_from_the_active_set_reach_clarabels_optimum() {
    let warm = plan(&PlanRequest::default());
    let mut req = PlanRequest::default();
    req.sqp.qp_active_set = false;
    let cold = plan(&req);
    for p in [&warm, &cold] {
        assert_eq!(p.status(), PlanStatus::Optimal, "{}", p.result.message);
    }
    let rel = (warm.result.f - cold.result.f).abs() / cold.result.f.abs();
    assert!(
        rel <= 1e-8,
        "J {} against {} ({rel:.1e})",
        warm.result.f,
        cold.result.f
    );
    assert!(
        warm.iterations <= cold.iterations,
        "{} > {}",
        warm.iterations,
        cold.iterations
    );
    assert_eq!(cold.result.qp_active_set, 0);
    assert!(
        2 * warm.result.qp_active_set > warm.result.qp_solves,
        "{} of {} QPs certified",
        warm.result.qp_active_set,
        warm.result.qp_solves
    );
}
