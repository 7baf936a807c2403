//! `gaitlab import` (URDF → robot file), checked three ways:
//!
//! * Round trip: `to_urdf` then `import_urdf` gives a robot whose torques, stance reaction, mass
//!   matrix and impact map equal the original's to 1e-12 (SPEJBL and LONGLEG).
//! * Against an independent computation: test URDFs built here (rooted at the pelvis, so the
//!   right leg is traversed child → parent; hip joints in G1's pitch–roll–yaw order with a tilted
//!   roll and yaw axis; a torso, arms with a mimic finger and a head locked at non-zero angles)
//!   are imported, and gaitlab's Newton–Euler and CRBA on the result are compared with the
//!   spatial RNEA of `tests/common` run on the URDF text itself, rooted at the right foot with
//!   the same joints held fixed. The expected R0 (on the sole, below the ankle) comes from the
//!   test's own geometry.
//! * Bad input: every rejection names the file, the element and the problem.

mod common;

use common::{build_model_rooted, rnea, rnea_moving_root};
use gaitlab::dynamics::{crba, crba_full, impact_map, inverse_dynamics};
use gaitlab::model::{Robot, NJ};
use gaitlab::robot_file::urdf::to_urdf;
use gaitlab::robot_file::urdf_import::{import_urdf, ImportError, ImportOptions, LimitPatch};
use nalgebra::{Matrix3, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::fmt::Write;
use std::process::Command;

fn random_vec(r: &mut ChaCha8Rng, scale: f64) -> [f64; NJ] {
    std::array::from_fn(|_| r.random_range(-scale..scale))
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1e-3f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs() / scale))
}

// ---------------------------------------------------------------------------------------------
// Round trip.

fn round_trip(robot: &Robot) -> Robot {
    let urdf = to_urdf(robot);
    let opts = ImportOptions::new(&robot.links[0].name, &robot.links[12].name);
    let imp = import_urdf(&urdf, "roundtrip.urdf", &opts).unwrap();
    // Through the written file, as a user gets it.
    Robot::from_toml_str(&imp.to_toml("roundtrip.urdf", "test"), "imported.toml").unwrap()
}

#[test]
fn export_then_import_gives_the_same_dynamics() {
    let longleg = Robot::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots/longleg.toml"),
    )
    .unwrap();
    for robot in [Robot::spejbl(), longleg] {
        let back = round_trip(&robot);
        assert_eq!(back.exchange_signs(), robot.exchange_signs());
        for (a, b) in back.joints.iter().zip(&robot.joints) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.limits, b.limits);
        }
        assert!((back.total_mass() - robot.total_mass()).abs() < 1e-14);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut worst = [0.0f64; 4];
        for _ in 0..30 {
            let q = random_vec(&mut rng, 0.8);
            let dq = random_vec(&mut rng, 3.0);
            let ddq = random_vec(&mut rng, 20.0);
            let (a, b) = (
                inverse_dynamics(&back, &q, &dq, &ddq),
                inverse_dynamics(&robot, &q, &dq, &ddq),
            );
            worst[0] = worst[0].max(rel(&a.tau, &b.tau));
            worst[1] = worst[1].max(rel(&a.reaction.to_array(), &b.reaction.to_array()));
            let (da, db) = (crba_full(&back, &q), crba_full(&robot, &q));
            worst[2] = worst[2].max(rel(da.as_slice(), db.as_slice()));
            let (ia, ib) = (
                impact_map(&back, &q, &dq).unwrap(),
                impact_map(&robot, &q, &dq).unwrap(),
            );
            let flat = |i: &gaitlab::dynamics::Impact<f64>| {
                let mut v = i.dq_plus.to_vec();
                v.extend(i.impulse.to_array());
                v.extend(i.v0.iter());
                v.extend(i.w0.iter());
                v
            };
            worst[3] = worst[3].max(rel(&flat(&ia), &flat(&ib)));
        }
        println!(
            "{}: round trip torques {:.1e}, reaction {:.1e}, mass matrix {:.1e}, impact {:.1e}",
            robot.name, worst[0], worst[1], worst[2], worst[3]
        );
        assert!(
            worst.iter().all(|w| *w < 1e-12),
            "{}: {worst:?}",
            robot.name
        );
    }
}

// ---------------------------------------------------------------------------------------------
// A humanoid URDF written here.

#[derive(Clone, Copy)]
/// One link and the joint that carries it, as written for the left side (y > 0); the right side
/// is its mirror image.
struct Seg {
    joint: &'static str,
    kind: &'static str,
    parent: &'static str,
    link: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    /// lower, upper, velocity, effort
    limit: Option<[f64; 4]>,
    mass: f64,
    com: [f64; 3],
    /// ixx, ixy, ixz, iyy, iyz, izz about the centre of mass, link axes
    inertia: [f64; 6],
    mimic: Option<(&'static str, f64)>,
}

fn v3(v: [f64; 3]) -> String {
    format!("{:?} {:?} {:?}", v[0], v[1], v[2])
}

fn link_xml(s: &mut String, name: &str, mass: f64, com: [f64; 3], i: [f64; 6], extra: &str) {
    let _ = writeln!(
        s,
        r#"  <link name="{name}"><inertial><origin xyz="{}" rpy="0 0 0"/><mass value="{mass:?}"/><inertia ixx="{:?}" ixy="{:?}" ixz="{:?}" iyy="{:?}" iyz="{:?}" izz="{:?}"/></inertial>{extra}</link>"#,
        v3(com),
        i[0],
        i[1],
        i[2],
        i[3],
        i[4],
        i[5]
    );
}

/// The mirror image (y → −y) of a rotation given as rpy: R' = S R S.
fn mirror_rpy(r: [f64; 3]) -> [f64; 3] {
    [-r[0], r[1], -r[2]]
}

/// The mirrored body's inertia tensor in its mirrored inertial frame (S R S): S I S.
fn mirror_inertia(i: [f64; 6]) -> [f64; 6] {
    [i[0], -i[1], i[2], i[3], -i[4], i[5]]
}

fn humanoid_segments() -> Vec<Seg> {
    let leg = |joint, parent, link, xyz, rpy, axis, limit: [f64; 4], mass, com, inertia| Seg {
        joint,
        kind: "revolute",
        parent,
        link,
        xyz,
        rpy,
        axis,
        limit: Some(limit),
        mass,
        com,
        inertia,
        mimic: None,
    };
    vec![
        leg(
            "l_hip_pitch",
            "pelvis",
            "l_hip_pitch_link",
            [0.0, 0.09, -0.08],
            [0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-2.0, 1.5, 8.0, 250.0],
            1.8,
            [0.0, 0.03, -0.02],
            [3e-3, 1e-4, -2e-4, 2.5e-3, 3e-4, 2e-3],
        ),
        leg(
            "l_hip_roll",
            "l_hip_pitch_link",
            "l_hip_roll_link",
            [0.0, 0.04, -0.03],
            [0.0, -0.17, 0.0],
            [1.0, 0.0, 0.0],
            [-0.4, 0.6, 8.0, 250.0],
            2.2,
            [0.01, 0.0, -0.06],
            [5e-3, 0.0, 4e-4, 6e-3, -2e-4, 3e-3],
        ),
        leg(
            "l_hip_yaw",
            "l_hip_roll_link",
            "l_thigh",
            [0.02, 0.0, -0.10],
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [-0.7, 0.7, 8.0, 150.0],
            7.0,
            [0.0, 0.01, -0.2],
            [0.12, 3e-4, -2e-3, 0.11, 1e-2, 0.03],
        ),
        leg(
            "l_knee",
            "l_thigh",
            "l_shin",
            [-0.05, 0.0, -0.38],
            [0.0, 0.17, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 2.4, 10.0, 300.0],
            3.6,
            [0.01, 0.0, -0.17],
            [0.04, 0.0, 2e-4, 0.035, -1e-3, 0.012],
        ),
        leg(
            "l_ankle_pitch",
            "l_shin",
            "l_ankle",
            [0.0, 0.0, -0.40],
            [0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 0.8, 8.0, 200.0],
            1.2,
            [0.0, 0.0, 0.01],
            [2e-3, 0.0, 0.0, 2.2e-3, 0.0, 1.5e-3],
        ),
        leg(
            "l_ankle_roll",
            "l_ankle",
            "l_foot",
            [0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [-0.5, 0.5, 8.0, 150.0],
            1.6,
            [0.03, 0.0, -0.05],
            [4e-3, 1e-5, -1e-3, 7e-3, 2e-5, 5e-3],
        ),
        Seg {
            joint: "l_shoulder",
            kind: "revolute",
            parent: "torso",
            link: "l_upper_arm",
            xyz: [0.0, 0.2, 0.35],
            rpy: [0.1, 0.0, 0.0],
            axis: [0.0, 1.0, 0.0],
            limit: Some([-3.0, 3.0, 5.0, 80.0]),
            mass: 2.5,
            com: [0.0, 0.02, -0.12],
            inertia: [0.02, 1e-4, 0.0, 0.021, 0.0, 3e-3],
            mimic: None,
        },
        Seg {
            joint: "l_elbow",
            kind: "revolute",
            parent: "l_upper_arm",
            link: "l_forearm",
            xyz: [0.0, 0.0, -0.28],
            rpy: [0.0, 0.0, 0.0],
            axis: [0.0, 1.0, 0.0],
            limit: Some([-2.5, 0.0, 5.0, 50.0]),
            mass: 1.5,
            com: [0.01, 0.0, -0.12],
            inertia: [0.01, 0.0, 1e-4, 0.01, 0.0, 1.5e-3],
            mimic: None,
        },
        Seg {
            joint: "l_finger",
            kind: "continuous",
            parent: "l_forearm",
            link: "l_hand",
            xyz: [0.0, 0.0, -0.25],
            rpy: [0.0, 0.0, 0.0],
            axis: [1.0, 0.0, 0.0],
            limit: None,
            mass: 0.4,
            com: [0.03, 0.0, -0.02],
            inertia: [4e-4, 0.0, 0.0, 5e-4, 0.0, 3e-4],
            mimic: Some(("l_elbow", 0.5)),
        },
    ]
}

/// Locked joints of the test humanoid and their values (the finger follows its mimic rule).
fn humanoid_locks() -> Vec<(&'static str, f64)> {
    vec![
        ("waist", 0.15),
        ("l_shoulder", 0.3),
        ("r_shoulder", 0.3),
        ("l_elbow", -0.5),
        ("r_elbow", -0.5),
    ]
}

/// The humanoid URDF. `tweak` may change a segment before it is written (by joint name; the
/// right side is written from the mirrored left segment, so tweaking an `r_` joint changes the
/// right side only).
fn humanoid_urdf(tweak: &dyn Fn(&str, &mut Seg)) -> String {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<robot name=\"testbot\">\n");
    link_xml(
        &mut s,
        "pelvis",
        9.0,
        [0.0, 0.0, 0.02],
        [0.08, 0.0, 1e-3, 0.05, 0.0, 0.07],
        "",
    );
    link_xml(
        &mut s,
        "torso",
        22.0,
        [0.02, 0.0, 0.2],
        [0.6, 0.0, 0.02, 0.5, 0.0, 0.3],
        "",
    );
    link_xml(
        &mut s,
        "head",
        4.0,
        [0.01, 0.0, 0.1],
        [0.02, 0.0, 0.0, 0.02, 0.0, 0.015],
        "",
    );
    let _ = writeln!(
        s,
        r#"  <joint name="waist" type="revolute"><parent link="pelvis"/><child link="torso"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="0.5" velocity="2" effort="200"/></joint>"#
    );
    let _ = writeln!(
        s,
        r#"  <joint name="neck" type="fixed"><parent link="torso"/><child link="head"/><origin xyz="0 0 0.45" rpy="0 0 0"/></joint>"#
    );
    for left in humanoid_segments() {
        for side in ["l", "r"] {
            let mut g = left;
            let rename = |n: &'static str| -> &'static str {
                if side == "l" {
                    n
                } else {
                    Box::leak(n.replacen("l_", "r_", 1).into_boxed_str())
                }
            };
            g.joint = rename(left.joint);
            g.link = rename(left.link);
            g.parent = rename(left.parent);
            if side == "r" {
                g.xyz[1] = -g.xyz[1];
                g.rpy = mirror_rpy(g.rpy);
                g.axis = [-g.axis[0], g.axis[1], -g.axis[2]];
                g.com[1] = -g.com[1];
                g.inertia = mirror_inertia(g.inertia);
                g.mimic = g.mimic.map(|(j, m)| (rename(j), m));
            }
            tweak(g.joint, &mut g);
            let foot = g.link.ends_with("_foot");
            let collision = if foot {
                r#"<collision><origin xyz="0.04 0 -0.07" rpy="0 0 0"/><geometry><box size="0.24 0.12 0.02"/></geometry></collision>"#
            } else {
                ""
            };
            // Inertial frames: rpy (0.1, −0.2, 0.3) on the left; the mirrored frame on the right.
            let rpy = if side == "l" {
                [0.1, -0.2, 0.3]
            } else {
                mirror_rpy([0.1, -0.2, 0.3])
            };
            let _ = writeln!(
                s,
                r#"  <link name="{}"><inertial><origin xyz="{}" rpy="{}"/><mass value="{:?}"/><inertia ixx="{:?}" ixy="{:?}" ixz="{:?}" iyy="{:?}" iyz="{:?}" izz="{:?}"/></inertial>{collision}</link>"#,
                g.link,
                v3(g.com),
                v3(rpy),
                g.mass,
                g.inertia[0],
                g.inertia[1],
                g.inertia[2],
                g.inertia[3],
                g.inertia[4],
                g.inertia[5]
            );
            let limit = g
                .limit
                .map(|l| {
                    format!(
                        r#"<limit lower="{:?}" upper="{:?}" velocity="{:?}" effort="{:?}"/>"#,
                        l[0], l[1], l[2], l[3]
                    )
                })
                .unwrap_or_default();
            let mimic = g
                .mimic
                .map(|(j, m)| format!(r#"<mimic joint="{j}" multiplier="{m:?}"/>"#))
                .unwrap_or_default();
            let _ = writeln!(
                s,
                r#"  <joint name="{}" type="{}"><parent link="{}"/><child link="{}"/><origin xyz="{}" rpy="{}"/><axis xyz="{}"/>{limit}{mimic}</joint>"#,
                g.joint,
                g.kind,
                g.parent,
                g.link,
                v3(g.xyz),
                v3(g.rpy),
                v3(g.axis)
            );
        }
    }
    s.push_str("</robot>\n");
    s
}

fn options() -> ImportOptions {
    let mut o = ImportOptions::new("r_foot", "l_foot");
    for (n, v) in humanoid_locks() {
        o.locks.insert(n.to_string(), v);
    }
    o
}

/// The independent model: the URDF rooted at the right foot, locked joints fixed (the fingers at
/// their mimic value 0.5 · elbow).
fn reference_model(urdf: &str) -> common::Model {
    let mut locked: HashMap<String, f64> = humanoid_locks()
        .iter()
        .map(|(n, v)| (n.to_string(), *v))
        .collect();
    locked.insert("l_finger".into(), 0.5 * -0.5);
    locked.insert("r_finger".into(), 0.5 * -0.5);
    build_model_rooted(urdf, Some("r_foot"), &locked)
}

/// Largest relative differences (torques, reaction, mass matrix) between gaitlab on `robot` and
/// the RNEA on the URDF rooted at the right foot. The foot frame has z up and x forward at q = 0
/// and the ankle axes meet at its origin; the sole is 0.08 m below it, so R0 has x0 = z_foot,
/// y0 = −y_foot, z0 = x_foot and its origin at (0, 0, −0.08).
fn compare_with_rnea(robot: &Robot, model: &common::Model, seed: u64) -> [f64; 3] {
    let r0 = Matrix3::from_columns(&[Vector3::z(), -Vector3::y(), Vector3::x()]);
    let o0 = Vector3::new(0.0, 0.0, -0.08);
    let gravity = Vector3::new(0.0, 0.0, -robot.gravity);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst = [0.0f64; 3];
    for trial in 0..40 {
        let q = random_vec(&mut rng, 0.6);
        let (dq, ddq) = if trial == 0 {
            ([0.0; NJ], [0.0; NJ])
        } else {
            (random_vec(&mut rng, 2.0), random_vec(&mut rng, 10.0))
        };
        let by_name: HashMap<String, (f64, f64, f64)> = robot
            .joints
            .iter()
            .enumerate()
            .map(|(j, jt)| (jt.name.clone(), (q[j], dq[j], ddq[j])))
            .collect();
        let (tau, root, _) = rnea(model, &by_name, &gravity);
        let id = inverse_dynamics(robot, &q, &dq, &ddq);
        let want: Vec<f64> = robot.joints.iter().map(|j| tau[&j.name]).collect();
        worst[0] = worst[0].max(rel(&id.tau, &want));
        let (n, f) = (
            Vector3::new(root[0], root[1], root[2]),
            Vector3::new(root[3], root[4], root[5]),
        );
        let force = r0.transpose() * f;
        let moment = r0.transpose() * (n - o0.cross(&f));
        let w = [force.x, force.y, force.z, moment.x, moment.y, moment.z];
        worst[1] = worst[1].max(rel(&id.reaction.to_array(), &w));
        // Mass matrix: unit accelerations, no gravity, at rest.
        let d = crba(robot, &q);
        for k in 0..NJ {
            let by_name: HashMap<String, (f64, f64, f64)> = robot
                .joints
                .iter()
                .enumerate()
                .map(|(j, jt)| (jt.name.clone(), (q[j], 0.0, if j == k { 1.0 } else { 0.0 })))
                .collect();
            let (tau, _, _) =
                rnea_moving_root(model, &by_name, &Vector3::zeros(), &Vector6::zeros());
            let col: Vec<f64> = robot.joints.iter().map(|j| tau[&j.name]).collect();
            let got: Vec<f64> = (0..NJ).map(|r| d[(r, k)]).collect();
            worst[2] = worst[2].max(rel(&got, &col));
        }
    }
    worst
}

#[test]
fn imported_humanoid_matches_an_independent_rnea_on_its_urdf() {
    let urdf = humanoid_urdf(&|_, _| {});
    let imp = import_urdf(&urdf, "testbot.urdf", &options()).unwrap();
    let robot = &imp.robot;
    // The right leg is traversed against its URDF direction, the left along it.
    assert_eq!(imp.reversed.len(), 6);
    assert!(imp.reversed.iter().all(|n| n.starts_with("r_")));
    assert_eq!(robot.joints[0].name, "r_ankle_roll");
    assert_eq!(robot.joints[11].name, "l_ankle_roll");
    // Every URDF mass is somewhere: pelvis 9, torso 22, head 4, two legs and two arms.
    let legs: f64 = humanoid_segments().iter().map(|s| s.mass).sum();
    assert!((robot.total_mass() - (35.0 + 2.0 * legs)).abs() < 1e-12);
    let urdf_text = &urdf;
    let model = reference_model(urdf_text);
    assert!((model.total_mass - robot.total_mass()).abs() < 1e-12);
    let worst = compare_with_rnea(robot, &model, 3);
    println!(
        "testbot: gaitlab vs RNEA on the URDF: torques {:.1e}, reaction {:.1e}, mass matrix {:.1e}",
        worst[0], worst[1], worst[2]
    );
    assert!(worst.iter().all(|w| *w < 1e-10), "{worst:?}");
    // Written and read back: the same robot.
    let back = Robot::from_toml_str(&imp.to_toml("testbot.urdf", "test"), "x.toml").unwrap();
    assert_eq!(&back, robot);
}

#[test]
fn asymmetric_robot_is_rejected_with_figures_and_symmetrized_on_request() {
    // The right thigh 2 % heavier than the left one.
    let heavy = |j: &str, g: &mut Seg| {
        if j == "r_hip_yaw" {
            g.mass *= 1.02;
        }
    };
    let urdf = humanoid_urdf(&heavy);
    let err = import_urdf(&urdf, "testbot.urdf", &options()).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ImportError::Asymmetric { .. }), "{msg}");
    for needle in [
        "testbot.urdf",
        "not left–right symmetric",
        "mass: 1.400e-1 kg",
        "r_thigh",
        "--symmetrize",
    ] {
        assert!(msg.contains(needle), "`{needle}` not in: {msg}");
    }
    let mut o = options();
    o.symmetrize = true;
    let imp = import_urdf(&urdf, "testbot.urdf", &o).unwrap();
    // Half the difference moved: 0.07 kg on each thigh.
    let moved = imp.moved.as_ref().unwrap();
    assert!((moved.mass_kg.value - 0.07).abs() < 1e-12, "{moved:?}");
    // The symmetrised robot is the one whose thighs both weigh the mean (same centre of mass and
    // inertia about it, so the mean spatial inertia is exactly that body's).
    let mean = |j: &str, g: &mut Seg| {
        if j.ends_with("_hip_yaw") {
            g.mass *= 1.01;
        }
    };
    let model = reference_model(&humanoid_urdf(&mean));
    let worst = compare_with_rnea(&imp.robot, &model, 4);
    assert!(worst.iter().all(|w| *w < 1e-10), "{worst:?}");
}

#[test]
fn symmetrize_averages_a_lumped_upper_body_with_its_own_mirror_image() {
    // A waist yaw of 0.2 rad turns the locked upper body (torso, arms, head) out of the sagittal
    // plane: the pelvis link is then its own asymmetric partner.
    let mut o = options();
    let yawed = humanoid_urdf(&|_, _| {}).replace(
        r#"<axis xyz="0 1 0"/><limit lower="-0.5""#,
        r#"<axis xyz="0 0 1"/><limit lower="-0.5""#,
    );
    o.locks.insert("waist".into(), 0.2);
    let err = import_urdf(&yawed, "yawed.urdf", &o)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("pelvis") && err.contains("centre of mass"),
        "{err}"
    );
    o.symmetrize = true;
    let imp = import_urdf(&yawed, "yawed.urdf", &o).unwrap();
    // The loader's own mirror check accepted it (into_robot ran); and the pelvis link's centre
    // of mass is on the sagittal plane, midway between the soles.
    let r = &imp.robot;
    let f = gaitlab::kinematics::forward_kinematics(r, &[0.0; NJ]);
    let c6 = f[6].apply(&r.links[6].com);
    let mid = 0.5 * f[13].pos.y;
    assert!((c6.y - mid).abs() < 1e-12, "{} vs {mid}", c6.y);
    // Total mass and the pelvis's mass are unchanged by averaging.
    let plain = import_urdf(&humanoid_urdf(&|_, _| {}), "t.urdf", &options()).unwrap();
    assert!((r.total_mass() - plain.robot.total_mass()).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Bad input.

fn import_err(urdf: &str, o: &ImportOptions) -> String {
    import_urdf(urdf, "bad.urdf", o).unwrap_err().to_string()
}

fn has(msg: &str, needles: &[&str]) {
    for n in needles {
        assert!(msg.contains(n), "`{n}` not in: {msg}");
    }
}

#[test]
fn a_path_without_twelve_joints_names_the_joints_it_found() {
    let urdf = humanoid_urdf(&|_, _| {});
    // From the right foot to the left hand: 6 + waist is locked… + shoulder, elbow locked.
    let mut o = options();
    o.left_foot = "l_thigh".into();
    let msg = import_err(&urdf, &o);
    has(
        &msg,
        &[
            "bad.urdf",
            "path r_foot → l_thigh",
            "has 9 revolute",
            "`r_ankle_roll`",
            "`l_hip_yaw`",
            "--lock",
        ],
    );
    // Unlocking the waist on a path through it: too many.
    let mut o = options();
    o.locks.remove("waist");
    o.left_foot = "head".into();
    let msg = import_err(&urdf, &o);
    has(&msg, &["has 7 revolute", "`waist`"]);
}

#[test]
fn missing_limits_are_named_and_can_be_given() {
    // The left knee made continuous (no position limits) and without effort.
    let urdf = humanoid_urdf(&|j, g| {
        if j == "l_knee" {
            g.kind = "continuous";
            g.limit = Some([0.0, 0.0, 10.0, 0.0]);
        }
    });
    let msg = import_err(&urdf, &options());
    has(
        &msg,
        &[
            "bad.urdf",
            "joint limits",
            "`l_knee` has no position limits",
            "continuous",
            "effort",
            "--limits",
        ],
    );
    let mut o = options();
    o.limits.insert(
        "l_knee".into(),
        LimitPatch {
            q_min: Some(0.0),
            q_max: Some(2.4),
            dq_max: None,
            tau_max: Some(300.0),
        },
    );
    let imp = import_urdf(&urdf, "bad.urdf", &o).unwrap();
    assert_eq!(imp.robot.joints[9].limits.q_max, 2.4);
    // An override for a joint that is not one of the twelve.
    o.limits.insert("waist".into(), LimitPatch::default());
    has(
        &import_err(&urdf, &o),
        &["limits of `waist`", "not one of the twelve"],
    );
}

#[test]
fn unknown_links_and_joints_are_named() {
    let urdf = humanoid_urdf(&|_, _| {});
    let mut o = options();
    o.right_foot = "r_shoe".into();
    has(
        &import_err(&urdf, &o),
        &["bad.urdf", "--right-foot r_shoe", "no link named `r_shoe`"],
    );
    let mut o = options();
    o.locks.insert("tail".into(), 0.1);
    has(
        &import_err(&urdf, &o),
        &["--lock tail=0.1", "no joint named `tail`"],
    );
    has(
        &import_err("<robot><link", &options()),
        &["bad.urdf", "not a readable URDF"],
    );
}

#[test]
fn non_physical_inertia_is_named() {
    let urdf = humanoid_urdf(&|j, g| {
        if j == "l_elbow" {
            g.inertia = [1.0, 0.0, 0.0, 0.1, 0.0, 0.1];
        }
    });
    has(
        &import_err(&urdf, &options()),
        &[
            "bad.urdf",
            "link `l_forearm` <inertial>",
            "triangle inequality",
        ],
    );
    let urdf = humanoid_urdf(&|j, g| {
        if j == "r_knee" {
            g.mass = -1.0;
        }
    });
    has(
        &import_err(&urdf, &options()),
        &["link `r_shin` <inertial>", "negative mass"],
    );
}

#[test]
fn a_first_ankle_axis_out_of_the_sole_plane_cannot_be_represented() {
    // Both ankle roll axes tilted out of the sole plane (symmetrically).
    let urdf = humanoid_urdf(&|j, g| {
        if j.ends_with("_ankle_roll") {
            g.axis = [g.axis[0], 0.0, 0.2 * g.axis[0]];
        }
    });
    has(
        &import_err(&urdf, &options()),
        &[
            "bad.urdf",
            "joint `r_ankle_roll`",
            "not parallel to the sole",
            "cannot represent",
        ],
    );
}

#[test]
fn shipped_humanoid_robot_file_is_its_urdf_imported() {
    // scenarios/robots/humanoid.toml is what `gaitlab import robots/humanoid.urdf --right-foot
    // r_foot --left-foot l_foot --symmetrize` writes; re-importing gives the same robot.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/robots");
    let urdf = std::fs::read_to_string(dir.join("humanoid.urdf")).unwrap();
    let mut o = ImportOptions::new("r_foot", "l_foot");
    // Without --symmetrize the battery on the torso's left is reported.
    let err = import_urdf(&urdf, "humanoid.urdf", &o)
        .unwrap_err()
        .to_string();
    has(
        &err,
        &["humanoid.urdf", "pelvis", "centre of mass", "--symmetrize"],
    );
    o.symmetrize = true;
    let imp = import_urdf(&urdf, "humanoid.urdf", &o).unwrap();
    let shipped = Robot::load(&dir.join("humanoid.toml")).unwrap();
    assert_eq!(imp.robot, shipped);
    // 86.4 kg: pelvis 10, torso 24, battery 0.4, head 5, arms 2 × 5.5, legs 2 × 18.
    assert!((shipped.total_mass() - 86.4).abs() < 1e-9);
    assert_eq!(imp.reversed.len(), 6);
}

// ---- issue 20, item 7: inputs accepted that should not be ----

#[test]
fn mimic_cycles_and_a_joint_mimicking_itself_are_refused_naming_the_joints() {
    // The two fingers mimic each other: neither has a value to follow (before: both locked at
    // whatever one pass of the mimic rule left, far outside any limit).
    let urdf = humanoid_urdf(&|j, g| match j {
        "l_finger" => g.mimic = Some(("r_finger", 1.0)),
        "r_finger" => g.mimic = Some(("l_finger", 1.0)),
        _ => {}
    });
    has(
        &import_err(&urdf, &options()),
        &[
            "bad.urdf",
            "`l_finger`",
            "`r_finger`",
            "cycle of mimic joints",
        ],
    );
    // A longer cycle: l_finger → r_finger → r_elbow → l_finger (r_elbow unlocked for it).
    let urdf = humanoid_urdf(&|j, g| match j {
        "l_finger" => g.mimic = Some(("r_finger", 2.0)),
        "r_finger" => g.mimic = Some(("r_elbow", 1.0)),
        "r_elbow" => g.mimic = Some(("l_finger", 1.0)),
        _ => {}
    });
    let mut o = options();
    o.locks.remove("r_elbow");
    has(
        &import_err(&urdf, &o),
        &[
            "`l_finger`",
            "`r_finger`",
            "`r_elbow`",
            "cycle of mimic joints",
        ],
    );
    // Locking one joint of the cycle breaks it: the others follow the locked value.
    let urdf = humanoid_urdf(&|j, g| match j {
        "l_finger" => g.mimic = Some(("r_finger", 1.0)),
        "r_finger" => g.mimic = Some(("l_finger", 1.0)),
        _ => {}
    });
    let mut o = options();
    o.locks.insert("r_finger".into(), 0.25);
    let imp = import_urdf(&urdf, "bad.urdf", &o).unwrap();
    let locked: HashMap<_, _> = imp.locked.iter().cloned().collect();
    assert_eq!((locked["l_finger"], locked["r_finger"]), (0.25, 0.25));
    // A joint that mimics itself.
    let urdf = humanoid_urdf(&|j, g| {
        if j == "l_finger" {
            g.mimic = Some(("l_finger", 1.0));
        }
    });
    has(
        &import_err(&urdf, &options()),
        &[
            "joint `l_finger` <mimic joint=\"l_finger\">",
            "mimics itself",
        ],
    );
}

#[test]
fn names_with_control_characters_are_refused() {
    // `&#10;` is a newline inside the attribute (a raw one would be read as a space).
    fn link_name(j: &str, g: &mut Seg) {
        if j == "l_finger" {
            g.link = "l_ha&#10;nd";
        }
    }
    fn joint_name(j: &str, g: &mut Seg) {
        if j == "l_finger" {
            g.joint = "l_fin&#9;ger";
        }
    }
    let tweaks: [(&str, &dyn Fn(&str, &mut Seg)); 2] =
        [("link", &link_name), ("joint", &joint_name)];
    for (what, tweak) in tweaks {
        let urdf = humanoid_urdf(tweak);
        let msg = import_err(&urdf, &options());
        has(&msg, &["bad.urdf", what, "control character"]);
        assert!(
            msg.contains("\"l_ha\\nnd\"") || msg.contains("\"l_fin\\tger\""),
            "the name is not quoted with its escape: {msg}"
        );
        assert!(!msg.contains('\n') && !msg.contains('\t'), "{msg:?}");
    }
}

fn cli_scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("gaitlab-import-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `gaitlab import URDF --right-foot r_foot --left-foot l_foot -o out.toml` with the test
/// humanoid's locks and `extra` arguments, in `dir`.
fn import_cli(dir: &std::path::Path, urdf: &str, extra: &[&str]) -> std::process::Output {
    let mut args: Vec<String> = vec![
        "-q".into(),
        "import".into(),
        urdf.into(),
        "--right-foot".into(),
        "r_foot".into(),
        "--left-foot".into(),
        "l_foot".into(),
        "-o".into(),
        "out.toml".into(),
    ];
    for (n, v) in humanoid_locks() {
        args.push("--lock".into());
        args.push(format!("{n}={v}"));
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    std::process::Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(&args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Exit 2, nothing written, and standard error holds every needle and none of `not`.
fn refused(dir: &std::path::Path, o: &std::process::Output, needles: &[&str], not: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    has(&err, needles);
    for n in not {
        assert!(!err.contains(n), "`{n}` in: {err}");
    }
    assert!(!dir.join("out.toml").exists(), "written on exit 2: {err}");
}

#[test]
fn non_finite_limits_and_bad_limit_files_are_refused_naming_the_option_or_file() {
    let dir = cli_scratch("limits");
    std::fs::write(dir.join("bot.urdf"), humanoid_urdf(&|_, _| {})).unwrap();
    // The URDF alone imports (so each refusal below is the option's).
    let o = import_cli(&dir, "bot.urdf", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::remove_file(dir.join("out.toml")).unwrap();
    for (arg, field) in [
        ("l_knee.dq_max=nan", "dq_max"),
        ("l_knee.tau_max=inf", "tau_max"),
        ("l_knee.q_min=-inf", "q_min"),
        ("l_knee.tau_max=-5", "tau_max"),
    ] {
        let o = import_cli(&dir, "bot.urdf", &["--limit", arg]);
        refused(&dir, &o, &[&format!("--limit {arg}"), field], &["bot.urdf"]);
    }
    // The same limit twice.
    let o = import_cli(
        &dir,
        "bot.urdf",
        &["--limit", "l_knee.q_max=2", "--limit", "l_knee.q_max=2.2"],
    );
    refused(&dir, &o, &["--limit l_knee.q_max", "twice"], &[]);
    // An override file: a NaN, an infinity, a TOML error, an unknown joint. Each names the
    // file (not the URDF) and the field.
    for (text, needles) in [
        (
            "[l_knee]\ndq_max = nan\n",
            vec!["lim.toml", "[l_knee] dq_max", "finite"],
        ),
        (
            "[r_knee]\ntau_max = inf\n",
            vec!["lim.toml", "[r_knee] tau_max", "finite"],
        ),
        (
            "[l_knee\ndq_max = 3\n",
            vec!["lim.toml", "not a valid limits file"],
        ),
        (
            "[waist]\ndq_max = 3\n",
            vec!["lim.toml", "limits of `waist`", "not one of the twelve"],
        ),
    ] {
        std::fs::write(dir.join("lim.toml"), text).unwrap();
        let o = import_cli(&dir, "bot.urdf", &["--limits", "lim.toml"]);
        refused(&dir, &o, &needles, &["bot.urdf", "not a readable URDF"]);
    }
    // An unknown joint given by --limit is named by the option.
    let o = import_cli(&dir, "bot.urdf", &["--limit", "waist.dq_max=3"]);
    refused(
        &dir,
        &o,
        &["--limit waist.dq_max=3", "limits of `waist`"],
        &["bot.urdf"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_locks_are_refused_naming_the_joint() {
    let dir = cli_scratch("locks");
    std::fs::write(dir.join("bot.urdf"), humanoid_urdf(&|_, _| {})).unwrap();
    // A leg joint: the message says which and that leg joints cannot be locked.
    let o = import_cli(&dir, "bot.urdf", &["--lock", "l_knee=0.3"]);
    refused(
        &dir,
        &o,
        &[
            "--lock l_knee=0.3",
            "`l_knee`",
            "leg joint",
            "cannot be locked",
        ],
        &[],
    );
    // Outside the joint's limits (the waist turns within ±0.5 rad).
    let o = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args([
            "-q",
            "import",
            "bot.urdf",
            "--right-foot",
            "r_foot",
            "--left-foot",
            "l_foot",
            "-o",
            "out.toml",
            "--lock",
            "waist=2",
            "--lock",
            "l_shoulder=0.3",
            "--lock",
            "r_shoulder=0.3",
            "--lock",
            "l_elbow=-0.5",
            "--lock",
            "r_elbow=-0.5",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    refused(
        &dir,
        &o,
        &["--lock waist=2", "outside the joint's limits [-0.5, 0.5]"],
        &[],
    );
    // Twice (as a repeated --sole is refused).
    let o = import_cli(&dir, "bot.urdf", &["--lock", "waist=0.2"]);
    refused(&dir, &o, &["--lock waist", "twice"], &[]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_imported_file_loads_back_whatever_its_source_is_called() {
    // A URDF whose file name holds a newline: the name is written into the robot file's
    // comments, where a raw newline would end the comment and break the file.
    let dir = cli_scratch("newline");
    let name = "my\nbot.urdf";
    std::fs::write(dir.join(name), humanoid_urdf(&|_, _| {})).unwrap();
    let o = import_cli(&dir, name, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let back = Robot::load(&dir.join("out.toml")).unwrap_or_else(|e| panic!("{e}"));
    let direct = import_urdf(&humanoid_urdf(&|_, _| {}), name, &options()).unwrap();
    assert_eq!(back, direct.robot);
    let _ = std::fs::remove_dir_all(&dir);
}
