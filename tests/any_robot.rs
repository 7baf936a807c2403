//! A robot gaitlab has never seen, from its URDF to a judged report in two commands (issue 19:
//! `gaitlab import`, then `gaitlab validate --robot` with no scenario file): the shipped
//! humanoid's URDF scaled to 0.6 of its size at equal density and equal Froude number (lengths
//! ×L, masses ×L³, inertias ×L⁵, torques ×L⁴, joint rates ÷√L), so its T_s, its drop speeds and
//! its tolerances all come from gaitlab's own scaling and calibration, none from a file.

mod support;

use std::path::Path;
use support::{gaitlab, scratch};

/// Multiplies every number inside the attribute that follows each `prefix` (e.g. `<mass
/// value="`) by `factor`.
fn scale_attr(text: &str, prefix: &str, factor: f64) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find(prefix) {
        let start = i + prefix.len();
        out.push_str(&rest[..start]);
        let end = start + rest[start..].find('"').expect("closing quote");
        let scaled: Vec<String> = rest[start..end]
            .split_whitespace()
            .map(|x| format!("{}", x.parse::<f64>().expect("a number") * factor))
            .collect();
        out.push_str(&scaled.join(" "));
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// The humanoid's URDF at `l` times its size (see the module doc).
fn scaled_humanoid(l: f64) -> String {
    let urdf = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/humanoid.urdf"),
    )
    .unwrap();
    let (m, i) = (l.powi(3), l.powi(5));
    let mut s = urdf.replace("<robot name=\"humanoid\">", "<robot name=\"child\">");
    for (prefix, f) in [
        ("<origin xyz=\"", l),
        ("<box size=\"", l),
        ("<mass value=\"", m),
        ("ixx=\"", i),
        ("iyy=\"", i),
        ("izz=\"", i),
        ("ixy=\"", i),
        ("ixz=\"", i),
        ("iyz=\"", i),
        ("effort=\"", m * l),
        ("velocity=\"", 1.0 / l.sqrt()),
    ] {
        s = scale_attr(&s, prefix, f);
    }
    assert_ne!(s, urdf);
    s
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn a_new_robot_from_its_urdf_to_a_judged_report() {
    let dir = scratch("child");
    std::fs::write(dir.join("child.urdf"), scaled_humanoid(0.6)).unwrap();
    let run = |args: &[&str]| {
        let o = gaitlab().args(args).current_dir(&dir).output().unwrap();
        assert!(
            o.status.success(),
            "gaitlab {args:?}: {}\n{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
    };
    run(&[
        "import",
        "child.urdf",
        "--right-foot",
        "r_foot",
        "--left-foot",
        "l_foot",
        "--symmetrize",
        "-o",
        "child.toml",
    ]);
    run(&["-q", "validate", "--robot", "child.toml", "-o", "rep"]);
    // T_s from the robot's size (0.58 s × √(its leg reach over SPEJBL's), to a multiple of
    // 0.05 s), printed as that short number (k/20, not k·0.05 with its last-bit error).
    let walk = json(&dir.join("rep/child_walk/summary.json"));
    let gait = walk["gait"].as_str().unwrap();
    let ts: f64 = gait
        .split("T_s = ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (ts * 20.0 - (ts * 20.0).round()).abs() < 1e-12 && format!("{ts}").len() <= 4,
        "{gait}"
    );
    // Each clean scenario is calibrated in memory on its own run and passes, as expected.
    for name in ["child_walk", "child_drop", "child_sensitivity"] {
        let s = json(&dir.join(format!("rep/{name}/summary.json")));
        assert_eq!(s["passed"], true, "{name}");
        assert_eq!(s["as_expected"], true, "{name}");
        assert_eq!(
            s["tolerances_from"], "calibrated in memory from this run",
            "{name}"
        );
        assert!(!s["verdicts"].as_array().unwrap().is_empty(), "{name}");
    }
    // The walk completes its half steps and measures its floors.
    assert_eq!(walk["half_steps_completed"], walk["half_steps"]);
    assert!(!walk["floors"]["metrics"].as_array().unwrap().is_empty());
    // Every drop state lands and is measured.
    let drop = json(&dir.join("rep/child_drop/summary.json"));
    let rows = drop["drop_test"]["rows"].as_array().unwrap();
    assert!(rows.len() >= 10);
    assert!(rows.iter().all(|r| r["note"].is_null()), "{rows:?}");
    // The detection table judges wrong models against the clean run's calibration: a 5 % mass
    // error on any link, and 1 % on the heaviest (the trunk: the pelvis with the upper body,
    // 58 % of the mass, so 0.58 % of the weight in the stance force, over ten times the
    // normal-force tolerance) are seen.
    let table = json(&dir.join("rep/child_sensitivity/summary.json"));
    let mass: Vec<_> = table["sensitivity"]["rows"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["quantity"] == "mass")
        .collect();
    assert_eq!(mass.len(), 13);
    for r in &mass {
        let e = r["smallest_detected"].as_f64();
        assert!(e.is_some_and(|e| e <= 0.05 + 1e-12), "{r}");
    }
    let trunk = mass.iter().find(|r| r["link"] == "pelvis").unwrap();
    assert_eq!(trunk["smallest_detected"].as_f64(), Some(0.01), "{trunk}");
    // The report's index names the three scenarios.
    let index = std::fs::read_to_string(dir.join("rep/index.html")).unwrap();
    for name in ["child_walk", "child_drop", "child_sensitivity"] {
        assert!(index.contains(name), "index.html: {name}");
    }
}

/// A robot the planner finds no feasible gait for still gets its drop test: the impact map
/// needs only a double-support posture, and without a plan the drop test takes the initial
/// guess's, says so where the gait is named, and claims no friction ratio of a plan. The robot:
/// SPEJBL with every joint's velocity limit a hundredth of its own (0.06 rad/s against
/// the several rad/s a step needs): the planner ends locally infeasible.
#[test]
fn a_robot_without_a_feasible_gait_still_gets_its_drop_test() {
    let dir = scratch("weak");
    let mut weak = gaitlab::model::Robot::spejbl();
    weak.name = "weak".into();
    for j in &mut weak.joints {
        j.limits.dq_max *= 0.01;
    }
    std::fs::write(dir.join("weak.toml"), weak.to_toml()).unwrap();
    let o = gaitlab()
        .args(["-q", "validate", "--robot", "weak.toml", "-o", "rep"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    // The walk and the detection table need the gait: they fail and say why (exit 1).
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert_eq!(
        stdout
            .matches("the planner did not find a feasible gait")
            .count(),
        2,
        "the walk and the detection table, named by their error:\n{stdout}"
    );
    let drop = json(&dir.join("rep/weak_drop/summary.json"));
    assert_eq!(drop["passed"], true, "{drop}");
    assert_eq!(drop["as_expected"], true);
    let gait = drop["gait"].as_str().unwrap();
    assert!(
        gait.starts_with("not planned: the initial guess's posture")
            && gait.contains("no feasible gait"),
        "{gait}"
    );
    assert!(drop["plan_friction_ratio"].is_null(), "{drop}");
    let rows = drop["drop_test"]["rows"].as_array().unwrap();
    assert!(
        rows.len() >= 10 && rows.iter().all(|r| r["note"].is_null()),
        "{rows:?}"
    );
    // The drop is unpowered: the slow joints do not matter, the impact map holds as on SPEJBL
    // (its shipped drop test: worst joint jump 0.31 %, impulse 0.37 %), within the 3 %.
    for m in ["drop_velocity_jump_rel_err", "drop_impulse_rel_err"] {
        let v = drop["metrics"][m].as_f64().unwrap();
        assert!(v <= 0.03, "{m}: {v}");
    }
    let page = std::fs::read_to_string(dir.join("rep/weak_drop/summary.md")).unwrap();
    assert!(!page.contains("plan needs"), "{page}");
}

/// A real robot whose hip axes do not meet in one point: Unitree G1's legs
/// (`tests/fixtures/pinocchio/g1.toml`, imported from its URDF, arms and waist locked; the hip
/// yaw axis 2.5 cm from the pitch joint, 6 cm wide soles, feet 0.24 m apart). Its gait is
/// planned (the reach and eq. 19 measured to the hip joint next to the pelvis: measured to
/// frame 4, the IK refused postures the leg reaches, q = 0 among them, and no T_s from 0.58 to
/// 1.2 s planned), and the walk, the drop test and the detection table pass on their own
/// calibration.
#[test]
fn a_robot_whose_hip_axes_do_not_meet_is_planned_and_judged() {
    let dir = scratch("g1");
    let g1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/pinocchio/g1.toml");
    let robot = gaitlab::model::Robot::load(&g1).unwrap();
    // The straight leg at q = 0 is within its own reach: the IK solves the posture it has.
    let f = gaitlab::kinematics::forward_kinematics::<f64>(&robot, &[0.0; 12]);
    let reach = gaitlab::kinematics::ik::leg_reach(&robot);
    assert!(((f[6].pos - f[1].pos).norm() - reach).abs() < 1e-12);
    assert!(
        (f[4].pos - f[6].pos).norm() > 0.02,
        "the hip axes meet: not the case tested"
    );
    let o = gaitlab()
        .args(["-q", "validate", "--robot"])
        .arg(&g1)
        .args(["-o", "rep"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}");
    for name in ["walk", "drop", "sensitivity"] {
        let s = json(&dir.join(format!("rep/g1_29dof_rev_1_0_{name}/summary.json")));
        assert_eq!(s["passed"], true, "{name}");
        assert!(
            s["gait"].as_str().unwrap().starts_with("planned"),
            "{name}: {}",
            s["gait"]
        );
    }
    let walk = json(&dir.join("rep/g1_29dof_rev_1_0_walk/summary.json"));
    assert_eq!(walk["half_steps_completed"], walk["half_steps"]);
}
