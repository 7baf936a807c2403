//! Plan the optimal SPEJBL gait and validate it in rapier: the library's main path in a page.
//!
//! `cargo run --release --example plan_and_validate [ROBOT.toml]`

use gaitlab::model::Robot;
use gaitlab::plan::reference::PlannedGait;
use gaitlab::plan::{optimize, PlanRequest};
use gaitlab::sim::SimSettings;
use gaitlab::validate::replay_and_compare;
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    run(std::env::args().nth(1).map(PathBuf::from).as_deref())
}

/// Plans, replays and compares; an error if the gait does not walk.
pub fn run(path: Option<&Path>) -> Result<(), Box<dyn std::error::Error>> {
    // 1. A robot: a robot file, or the embedded SPEJBL.
    let robot = Robot::load_or_default(path)?;

    // 2. Plan: the optimal half step at the default T_s = 0.58 s (SQP on the gait NLP), with
    //    the gait defaults for the robot's size.
    let plan = optimize(&robot, &PlanRequest::for_robot(&robot), &mut |_| {})?;
    let ev = &plan.evaluation;
    println!(
        "{}: {} after {} iterations; J = {:.4} N²·m·s, d = {:.3} m, v = {:.3} m/s, max violation {:.1e}",
        robot.name,
        plan.result.status,
        plan.result.iterations,
        ev.criterion,
        ev.step_length,
        ev.speed,
        ev.max_violation
    );

    // 3. Replay it in rapier for four half steps and compare with the analytic model.
    let gait = PlannedGait::from_plan(&robot, &plan);
    let settings = SimSettings {
        half_steps: 4,
        // The harness's defaults scaled to the robot's size (exactly the defaults for SPEJBL).
        ..SimSettings::default().scaled(&gaitlab::kinematics::size::Size::of(&robot))
    };
    let v = replay_and_compare(&robot, &robot, &gait, &settings, &mut |_, _| {})?;
    let m = &v.comparison.metrics;
    println!(
        "rapier: {} of {} half steps{}",
        v.replay.half_steps_completed,
        settings.half_steps,
        if v.replay.fell { " (fell)" } else { "" }
    );
    for (name, value) in [
        ("normal force RMS / weight", m.normal_force_rms_frac_weight),
        (
            "same, measured foot motion",
            m.mb_normal_force_rms_frac_weight,
        ),
        ("impact velocity jump, rel.", m.impact_velocity_jump_rel_err),
        ("tracking RMS (rad)", m.tracking_rms_rad),
    ] {
        println!(
            "  {name:<28} {}",
            value.map_or("—".into(), |x| format!("{x:.5}"))
        );
    }
    if v.replay.fell || v.replay.half_steps_completed < settings.half_steps {
        return Err("the planned gait did not walk its half steps in rapier".into());
    }
    Ok(())
}
