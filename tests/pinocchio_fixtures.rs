//! gaitlab's dynamics against Pinocchio, in CI without Python: the fixtures in
//! `tests/fixtures/pinocchio/` were written by Pinocchio 4.1.0 with `tests/pinocchio_fixtures.py`
//! (the command that regenerates them is in its doc string and in the fixtures' README).
//!
//! For SPEJBL (the embedded robot), the shipped humanoid (`scenarios/robots/humanoid.toml`) and
//! a published robot's legs, Unitree G1 (`tests/fixtures/pinocchio/g1.toml`, `gaitlab import` of
//! example-robot-data's `g1_29dof_rev_1_0.urdf`, BSD-3-Clause, with `--symmetrize`; not Talos,
//! whose URDF carries a CC BY-NC-ND notice), on 50 random states each:
//!
//! * "export" route (Pinocchio on gaitlab's own URDF, free-flyer root at the stance foot):
//!   joint torques and stance reaction (eq. 1, 4) against `inverse_dynamics`, the 18×18 D of
//!   eq. (4) against `crba_full` (10 states), the impact map of eq. (11)–(13) — post-impact
//!   velocities [⁰V₀⁺, ⁰ω₀⁺, q̇⁺] and the ground's impulse on the landing foot, from a KKT solve
//!   on Pinocchio's M and sole Jacobian — against `impact_map`.
//! * "urdf" route (humanoid, G1: Pinocchio on the original URDF with the locked joints and the
//!   symmetrisation redone in Pinocchio, right sole held at rest): torques and stance reaction,
//!   which also checks `gaitlab import`.
//!
//! Tolerance 1e-9 relative (the issue's; measured differences are 1e-15–1e-12): each quantity's
//! worst absolute difference divided by the largest magnitude of its reference vector (floor
//! 1e-3, so that a vanishing reference does not divide by zero).

use gaitlab::dynamics::{crba_full, impact_map, inverse_dynamics};
use gaitlab::model::{Robot, NJ};
use serde_json::Value;
use std::path::Path;

const TOL: f64 = 1e-9;

fn dir() -> &'static Path {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/pinocchio"
    ))
}

fn fixture(name: &str) -> Value {
    let p = dir().join(format!("{name}.json"));
    let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap()
}

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn arr12(v: &Value) -> [f64; NJ] {
    vec_of(v).try_into().unwrap()
}

fn rel(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let scale = want.iter().fold(1e-3f64, |m, x| m.max(x.abs()));
    got.iter()
        .zip(want)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / scale))
}

#[derive(Default, Debug)]
struct Worst {
    tau: f64,
    reaction: f64,
    mass_matrix: f64,
    impact_velocity: f64,
    impact_impulse: f64,
    urdf_tau: f64,
    urdf_reaction: f64,
}

fn check(name: &str, robot: &Robot) -> Worst {
    let doc = fixture(name);
    let joints: Vec<&str> = doc["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j.as_str().unwrap())
        .collect();
    let ours: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        joints, ours,
        "{name}: the fixture's joints are not the robot file's"
    );
    assert_eq!(vec_of(&doc["gravity_r0"]), [-robot.gravity, 0.0, 0.0]);
    let states = doc["states"].as_array().unwrap();
    assert_eq!(states.len(), 50);
    let exp = &doc["export"];
    let mut w = Worst::default();
    for (k, s) in states.iter().enumerate() {
        let (q, dq, ddq) = (arr12(&s["q"]), arr12(&s["dq"]), arr12(&s["ddq"]));
        let id = inverse_dynamics(robot, &q, &dq, &ddq);
        w.tau = w.tau.max(rel(&id.tau, &vec_of(&exp["tau"][k])));
        let reaction = id.reaction.to_array();
        // to_array is [force; moment], Pinocchio's order (linear first).
        w.reaction = w.reaction.max(rel(&reaction, &vec_of(&exp["reaction"][k])));
        if let Some(m) = exp["mass_matrix"].get(k) {
            let d = crba_full(robot, &q);
            let want: Vec<f64> = m.as_array().unwrap().iter().flat_map(vec_of).collect();
            let got: Vec<f64> = (0..18)
                .flat_map(|r| (0..18).map(move |c| (r, c)))
                .map(|(r, c)| d[(r, c)])
                .collect();
            w.mass_matrix = w.mass_matrix.max(rel(&got, &want));
        }
        let imp = impact_map(robot, &q, &dq).unwrap();
        let want = vec_of(&exp["impact"][k]);
        let mut v = vec![imp.v0.x, imp.v0.y, imp.v0.z, imp.w0.x, imp.w0.y, imp.w0.z];
        v.extend_from_slice(&imp.dq_plus);
        w.impact_velocity = w.impact_velocity.max(rel(&v, &want[..18]));
        let i = imp.impulse.to_array();
        w.impact_impulse = w.impact_impulse.max(rel(&i, &want[18..]));
        if let Some(u) = doc.get("urdf") {
            w.urdf_tau = w.urdf_tau.max(rel(&id.tau, &vec_of(&u["tau"][k])));
            w.urdf_reaction = w
                .urdf_reaction
                .max(rel(&reaction, &vec_of(&u["reaction"][k])));
        }
    }
    assert_eq!(
        exp["mass_matrix"].as_array().unwrap().len(),
        10,
        "{name}: mass matrices"
    );
    println!(
        "{name} (Pinocchio {}), max relative difference: torques {:.1e}, reaction {:.1e}, \
         D {:.1e}, impact velocities {:.1e}, impulse {:.1e}; original URDF: torques {:.1e}, \
         reaction {:.1e}",
        doc["pinocchio"].as_str().unwrap(),
        w.tau,
        w.reaction,
        w.mass_matrix,
        w.impact_velocity,
        w.impact_impulse,
        w.urdf_tau,
        w.urdf_reaction
    );
    let all = [
        w.tau,
        w.reaction,
        w.mass_matrix,
        w.impact_velocity,
        w.impact_impulse,
        w.urdf_tau,
        w.urdf_reaction,
    ];
    assert!(all.iter().all(|x| *x < TOL), "{name}: {w:?}");
    w
}

#[test]
fn spejbl_matches_pinocchio() {
    let w = check("spejbl", &Robot::spejbl());
    assert_eq!(w.urdf_tau, 0.0, "SPEJBL has no original URDF");
}

#[test]
fn humanoid_matches_pinocchio() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/robots/humanoid.toml"
    ));
    let w = check("humanoid", &Robot::load(path).unwrap());
    assert!(w.urdf_tau > 0.0, "the URDF route was compared");
}

#[test]
fn g1_matches_pinocchio() {
    let w = check("g1", &Robot::load(&dir().join("g1.toml")).unwrap());
    assert!(w.urdf_tau > 0.0, "the URDF route was compared");
}
