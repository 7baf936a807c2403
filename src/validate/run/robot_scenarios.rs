//! The scenarios of a robot with no scenario file (`gaitlab validate --robot ROBOT.toml`).

use super::*;

/// The scenarios `gaitlab validate --robot ROBOT.toml` runs on a robot with no scenario file,
/// each calibrated in memory from its own clean run ([`Scenario::self_calibrate`]):
///
/// * `<name>_walk`: its gait planned at T_s (`ts`, or SPEJBL's 0.58 s × √(length ratio),
///   rounded to 0.05 s and at most 1 s: the planner's own time scaling), ten half steps at the
///   harness defaults scaled by its size, with its floors;
/// * `<name>_drop`: the drop test (12 states) with SPEJBL's speeds and flight scaled by √length
///   (the same Froude number) and joint rates by 1/√length;
/// * `<name>_sensitivity`: three half steps and the detection table — each link's mass,
///   inertia and centre of mass wrong in the model, judged against the tolerances calibrated
///   on the clean run (its floors and errors), so the verdicts are not the clean run against
///   itself. Centre-of-mass shifts scale with the leg length.
pub fn robot_scenarios(
    robot_path: &std::path::Path,
    ts: Option<f64>,
) -> Result<Vec<Scenario>, ValidateError> {
    use crate::validate::scenario::{GaitSpec, ScenarioFile, SimSpec};
    let file = robot_path.display().to_string();
    let robot =
        Robot::load_or_default(Some(robot_path)).map_err(|source| ValidateError::Robot {
            file: file.clone(),
            source,
        })?;
    let size = crate::kinematics::size::Size::of(&robot);
    // A multiple of 0.05 s, divided (k / 20 is the double nearest k·0.05; k·0.05 may not be).
    let ts = ts.unwrap_or_else(|| ((0.58 * size.time() / 0.05).round() / 20.0).clamp(0.4, 1.0));
    let name: String = robot
        .name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(60)
        .collect();
    let name = if name.is_empty() {
        "robot".to_string()
    } else {
        name
    };
    let gait = GaitSpec {
        file: None,
        ts: Some(ts),
        speed: None,
        swing_clearance: None,
        constraints: None,
    };
    let base = |suffix: &str, description: String, sim: SimSpec| ScenarioFile {
        name: format!("{name}_{suffix}"),
        description,
        robot: None,
        expect: Expect::Pass,
        gait: gait.clone(),
        sim,
        mismatch: None,
        perturbation: None,
        tolerances: BTreeMap::new(),
        calibration: None,
        judge: None,
        expect_fail: Vec::new(),
        convergence: Vec::new(),
        drop: None,
        sensitivity: None,
    };
    let walk = base(
        "walk",
        format!("{} walking its own planned gait (T_s = {ts} s), ten half steps: the model's error per metric against the simulator's floor.", robot.name),
        SimSpec { half_steps: Some(10), ..SimSpec::default() },
    );
    // The drop test's values are written at SPEJBL's size; `drop_test` scales them with the
    // robot (equal Froude number, see `validate::drop`). Four substeps and a 1 % posture spread
    // are the humanoid drop test's measured settings (scenarios/humanoid_drop.toml).
    let drop = ScenarioFile {
        drop: Some(DropSpec {
            states: 12,
            seed: 9,
            approach_speed: [0.1, 0.4],
            tangential_speed: 0.1,
            rise_speed: [0.2, 0.5],
            joint_rate: 0.5,
            posture_spread: 0.01,
            flight: 0.012,
            level_landing: true,
        }),
        ..base(
            "drop",
            format!("The drop test of {}'s impact map: 12 seeded landings, speeds scaled with its size.", robot.name),
            SimSpec { dt: Some(1e-4), solver_iterations: Some(4), ..SimSpec::default() },
        )
    };
    let l = size.length;
    let sensitivity = ScenarioFile {
        sensitivity: Some(crate::validate::sensitivity::SensitivitySpec {
            mass: vec![0.01, 0.05, 0.2],
            inertia: vec![0.2, 1.0],
            com_mm: vec![2.0 * l, 5.0 * l, 20.0 * l],
        }),
        ..base(
            "sensitivity",
            format!("{}: three half steps and the detection table, judged against the tolerances calibrated on the clean run.", robot.name),
            SimSpec { half_steps: Some(3), ..SimSpec::default() },
        )
    };
    Ok([walk, drop, sensitivity]
        .into_iter()
        .map(|spec| Scenario {
            path: robot_path.to_path_buf(),
            robot_path: Some(robot_path.to_path_buf()),
            gait_path: None,
            calibration_path: None,
            calibration: None,
            self_calibrate: true,
            spec,
        })
        .collect())
}
