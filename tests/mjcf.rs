//! `gaitlab mjcf`: the MJCF holds the robot file's bodies, masses and joint limits, and bad
//! options are refused with exit 2 before anything is written. (MuJoCo itself loads it in
//! python/tests/test_mujoco_dynamics.py and reproduces gaitlab's mass matrix and torques.)

use gaitlab::model::Robot;
use std::process::Command;

fn attr(tag: &str, name: &str) -> String {
    let k = format!("{name}=\"");
    let i = tag.find(&k).unwrap_or_else(|| panic!("no {name} in {tag}")) + k.len();
    tag[i..i + tag[i..].find('"').unwrap()].to_string()
}

#[test]
fn mjcf_command_writes_the_robot_files_bodies_masses_and_limits() {
    let dir = std::env::temp_dir().join(format!("gaitlab-mjcf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("robot.xml");
    let st = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["mjcf", "-o"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let xml = std::fs::read_to_string(&out).unwrap();
    let robot = Robot::spejbl();
    let masses: Vec<f64> = xml
        .lines()
        .filter(|l| l.trim_start().starts_with("<inertial"))
        .map(|l| attr(l, "mass").parse().unwrap())
        .collect();
    assert_eq!(masses.len(), 13);
    for (m, l) in masses.iter().zip(&robot.links) {
        assert_eq!(*m, l.mass, "{}", l.name);
    }
    let joints: Vec<&str> = xml
        .lines()
        .filter(|l| l.contains("type=\"hinge\""))
        .collect();
    assert_eq!(joints.len(), 12);
    for (l, j) in joints.iter().zip(&robot.joints) {
        assert_eq!(attr(l, "name"), j.name);
        let r: Vec<f64> = attr(l, "range")
            .split(' ')
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(r, vec![j.limits.q_min, j.limits.q_max]);
    }
    assert!(xml.contains("<freejoint name=\"root\"/>") && xml.contains("name=\"floor\""));
    // Bad input: exit 2, nothing written.
    let bad = dir.join("bad.xml");
    let o = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["mjcf", "--timestep", "0", "-o"])
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--timestep"));
    assert!(!bad.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
