//! Independent check of the URDF export: the URDF that `to_urdf` writes is parsed here by a
//! minimal XML scanner, turned into a spatial-vector model (Featherstone's 6D motion/force
//! vectors, Plücker transforms built from `<origin xyz rpy>`, spatial inertias from
//! `<inertial>`), and Featherstone's recursive Newton–Euler algorithm (RNEA, as in spatial_v2's
//! `ID.m`) is run on it with gravity (−9.81, 0, 0) in the root frame. Nothing of gaitlab but
//! the URDF text is used to build this second model: its joint torques must equal
//! `gaitlab::dynamics::inverse_dynamics(..).tau` and the root's spatial force must equal the
//! stance-foot reaction `.reaction` (force; moment about the root origin) to round-off.

mod common;

use common::*;
use gaitlab::dynamics::inverse_dynamics;
use gaitlab::kinematics::forward_kinematics;
use gaitlab::model::{Robot, NJ};
use gaitlab::robot_file::urdf::to_urdf;
use nalgebra::{Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;

fn random_vec(r: &mut ChaCha8Rng, scale: f64) -> [f64; NJ] {
    std::array::from_fn(|_| r.random_range(-scale..scale))
}

#[test]
fn urdf_model_structure_matches_the_robot() {
    let robot = Robot::spejbl();
    let model = build_model(&to_urdf(&robot));
    assert_eq!(
        model.names[0], robot.links[0].name,
        "root is the stance foot"
    );
    assert_eq!(model.total_mass, robot.total_mass());
    let revolute: Vec<&Body> = model.bodies.iter().filter(|b| b.axis.is_some()).collect();
    assert_eq!(revolute.len(), NJ);
    for (j, b) in revolute.iter().enumerate() {
        let jt = &robot.joints[j];
        assert_eq!(b.joint_name, jt.name, "chain order");
        assert_eq!(model.names[b.parent], robot.links[j].name);
        assert_eq!(b.lower, jt.limits.q_min);
        assert_eq!(b.upper, jt.limits.q_max);
        assert_eq!(b.velocity, jt.limits.dq_max);
        assert_eq!(b.effort, jt.limits.tau_max);
    }
    assert_eq!(model.names.last().unwrap(), "sole13");
}

#[test]
fn urdf_rnea_reproduces_gaitlab_torques_and_reaction() {
    let robot = Robot::spejbl();
    let urdf = to_urdf(&robot);
    let model = build_model(&urdf);
    let gravity = Vector3::new(-9.81, 0.0, 0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut worst_tau, mut worst_force, mut worst_moment, mut worst_frame) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for trial in 0..200 {
        let q = random_vec(&mut rng, 1.0);
        let (dq, ddq) = if trial == 0 {
            ([0.0; NJ], [0.0; NJ])
        } else {
            (random_vec(&mut rng, 3.0), random_vec(&mut rng, 20.0))
        };
        let by_name: HashMap<String, (f64, f64, f64)> = robot
            .joints
            .iter()
            .enumerate()
            .map(|(j, jt)| (jt.name.clone(), (q[j], dq[j], ddq[j])))
            .collect();
        let (tau, root, frames) = rnea(&model, &by_name, &gravity);
        let id = inverse_dynamics(&robot, &q, &dq, &ddq);

        let tau_scale = id.tau.iter().fold(1e-3f64, |m, t| m.max(t.abs()));
        for (j, jt) in robot.joints.iter().enumerate() {
            worst_tau = worst_tau.max((tau[&jt.name] - id.tau[j]).abs() / tau_scale);
        }
        let force = Vector3::new(root[3], root[4], root[5]);
        let moment = Vector3::new(root[0], root[1], root[2]);
        worst_force = worst_force
            .max((force - id.reaction.force).norm() / id.reaction.force.norm().max(1e-3));
        worst_moment = worst_moment
            .max((moment - id.reaction.moment).norm() / id.reaction.moment.norm().max(1e-3));

        // Frames from the URDF tree (joint frames are the link frames) against gaitlab's FK.
        let fk = forward_kinematics(&robot, &q);
        for (i, name) in model.names.iter().enumerate() {
            let k = if name == "sole13" {
                NJ + 1
            } else {
                robot.links.iter().position(|l| &l.name == name).unwrap()
            };
            let (r, p) = frames[i];
            worst_frame = worst_frame
                .max((r - fk[k].rot).abs().max())
                .max((p - fk[k].pos).abs().max());
        }
    }
    println!(
        "URDF RNEA vs gaitlab: torques {worst_tau:.2e}, reaction force {worst_force:.2e}, \
         reaction moment {worst_moment:.2e} (relative); frames {worst_frame:.2e}"
    );
    assert!(worst_tau < 1e-10, "torques differ: {worst_tau:e}");
    assert!(
        worst_force < 1e-10,
        "reaction force differs: {worst_force:e}"
    );
    assert!(
        worst_moment < 1e-10,
        "reaction moment differs: {worst_moment:e}"
    );
    assert!(worst_frame < 1e-12, "frames differ: {worst_frame:e}");
}

#[test]
fn urdf_of_a_modified_robot_follows_the_modification() {
    // Off-diagonal inertia, general twists and r ≠ 0 (Trans_z along the joint axis): the export
    // must carry them all (the URDF writer takes any Robot, symmetric or not).
    let robot = general_robot();
    let model = build_model(&to_urdf(&robot));
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut worst = 0.0f64;
    for _ in 0..50 {
        let q = random_vec(&mut rng, 1.0);
        let dq = random_vec(&mut rng, 3.0);
        let ddq = random_vec(&mut rng, 20.0);
        let by_name: HashMap<String, (f64, f64, f64)> = robot
            .joints
            .iter()
            .enumerate()
            .map(|(j, jt)| (jt.name.clone(), (q[j], dq[j], ddq[j])))
            .collect();
        let (tau, root, _) = rnea(&model, &by_name, &Vector3::new(-9.81, 0.0, 0.0));
        let id = inverse_dynamics(&robot, &q, &dq, &ddq);
        let scale = id.tau.iter().fold(1e-3f64, |m, t| m.max(t.abs()));
        for (j, jt) in robot.joints.iter().enumerate() {
            worst = worst.max((tau[&jt.name] - id.tau[j]).abs() / scale);
        }
        let w = id.reaction.to_array();
        let got = [root[3], root[4], root[5], root[0], root[1], root[2]];
        let wscale = w.iter().fold(1e-3f64, |m, t| m.max(t.abs()));
        for k in 0..6 {
            worst = worst.max((got[k] - w[k]).abs() / wscale);
        }
    }
    println!("modified robot: URDF RNEA vs gaitlab worst relative residual {worst:.2e}");
    assert!(worst < 1e-10, "{worst:e}");
}

/// A robot that uses every branch of the DH steps: general twists α, r ≠ 0, off-diagonal
/// inertia and a centre of mass off the link axes.
fn general_robot() -> Robot {
    let mut robot = Robot::spejbl();
    robot.links[6].inertia[(0, 1)] = 1.0e-5;
    robot.links[6].inertia[(1, 0)] = 1.0e-5;
    robot.links[6].inertia[(1, 2)] = -2.0e-5;
    robot.links[6].inertia[(2, 1)] = -2.0e-5;
    robot.links[3].com = Vector3::new(0.05, 0.004, -0.003);
    robot.joints[3].dh = gaitlab::model::Dh::new(0.3, 0.2, 0.015, 0.12);
    robot.joints[8].dh = gaitlab::model::Dh::new(-1.2, -0.4, -0.01, 0.01);
    robot.joints[0].dh = gaitlab::model::Dh::new(0.0, 0.1, 0.02, 0.042);
    robot
}

/// The 18×18 D of eq. (4) from the URDF model: column k is [root force; root moment; τ] for a
/// unit acceleration of coordinate k of [⁰V̇₀, ⁰ω̇₀, q̈], at rest, without gravity.
#[test]
fn urdf_mass_matrix_matches_crba() {
    for robot in [Robot::spejbl(), general_robot()] {
        let model = build_model(&to_urdf(&robot));
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let mut worst = 0.0f64;
        for _ in 0..20 {
            let q = random_vec(&mut rng, 1.0);
            let d = gaitlab::dynamics::crba_full(&robot, &q);
            let ds = gaitlab::dynamics::crba(&robot, &q);
            let scale = d.abs().max();
            for k in 0..18 {
                let mut a_root = Vector6::zeros();
                let mut ddq = [0.0; NJ];
                match k {
                    0..=2 => a_root[3 + k] = 1.0,
                    3..=5 => a_root[k - 3] = 1.0,
                    _ => ddq[k - 6] = 1.0,
                }
                let by_name: HashMap<String, (f64, f64, f64)> = robot
                    .joints
                    .iter()
                    .enumerate()
                    .map(|(j, jt)| (jt.name.clone(), (q[j], 0.0, ddq[j])))
                    .collect();
                let (tau, root, _) = rnea_moving_root(&model, &by_name, &Vector3::zeros(), &a_root);
                let mut col = [0.0; 18];
                col[..3].copy_from_slice(&[root[3], root[4], root[5]]);
                col[3..6].copy_from_slice(&[root[0], root[1], root[2]]);
                for (j, jt) in robot.joints.iter().enumerate() {
                    col[6 + j] = tau[&jt.name];
                }
                for r in 0..18 {
                    worst = worst.max((col[r] - d[(r, k)]).abs() / scale);
                    if r >= 6 && k >= 6 {
                        worst = worst.max((col[r] - ds[(r - 6, k - 6)]).abs() / scale);
                    }
                }
            }
        }
        println!(
            "{}: URDF mass matrix vs crba_full: worst relative {worst:.2e}",
            robot.name
        );
        assert!(worst < 1e-10, "{worst:e}");
    }
}

/// Writes the fixture that `tests/pinocchio_check.py` reads: the URDF and a few random states
/// with gaitlab's torques, reaction and mass matrix. Not part of the default suite:
/// `cargo test --release --test urdf -- --ignored write_pinocchio_fixture`.
#[test]
#[ignore]
fn write_pinocchio_fixture() {
    let dir = std::env::var("GAITLAB_PINOCCHIO_DIR")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/target/pinocchio-check").into());
    std::fs::create_dir_all(&dir).unwrap();
    let robot = Robot::spejbl();
    std::fs::write(format!("{dir}/spejbl.urdf"), to_urdf(&robot)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut cases = vec![];
    for _ in 0..20 {
        let q = random_vec(&mut rng, 1.0);
        let dq = random_vec(&mut rng, 3.0);
        let ddq = random_vec(&mut rng, 20.0);
        let id = inverse_dynamics(&robot, &q, &dq, &ddq);
        let d = gaitlab::dynamics::crba(&robot, &q);
        let m: Vec<Vec<f64>> = (0..NJ)
            .map(|r| (0..NJ).map(|c| d[(r, c)]).collect())
            .collect();
        cases.push(serde_json::json!({
            "q": q, "dq": dq, "ddq": ddq, "tau": id.tau,
            "reaction_force": [id.reaction.force.x, id.reaction.force.y, id.reaction.force.z],
            "reaction_moment": [id.reaction.moment.x, id.reaction.moment.y, id.reaction.moment.z],
            "mass_matrix": m,
        }));
    }
    let joints: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
    let doc = serde_json::json!({ "gravity": [-robot.gravity, 0.0, 0.0], "joints": joints, "cases": cases });
    std::fs::write(
        format!("{dir}/cases.json"),
        serde_json::to_string_pretty(&doc).unwrap(),
    )
    .unwrap();
    println!("wrote {dir}/spejbl.urdf and {dir}/cases.json");
}
