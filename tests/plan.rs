//! Planner acceptance tests: the default plan is optimal and feasible, obeys the vertical
//! momentum balance of a periodic half step, a speed-constrained solve hits its speed, and an
//! impossible speed is reported as not optimal (never a panic).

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
    let p = optimize(&Robot::spejbl(), &req, &mut |_| {});
    if let Ok(p) = p {
        assert_ne!(p.status(), PlanStatus::Optimal);
        assert!(p.result.max_violation > 1e-6);
    }
}
