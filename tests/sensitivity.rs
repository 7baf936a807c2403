//! The sensitivity scenario (dt 0.1 ms, tolerances 1.5x its own errors) catches model errors
//! that the nominal scenario (dt 1 ms, tolerances 2x) lets through: a 1 % torso mass error in the
//! model fails the first and passes the second. The clean gait passes both.

use gaitlab::validate::run::{run_scenario_with, PlanCache, RunOptions, ScenarioOutcome};
use gaitlab::validate::scenario::Scenario;
use std::path::Path;

fn run(name: &str, extra: &str, plans: &mut PlanCache) -> ScenarioOutcome {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"));
    let text = std::fs::read_to_string(&path).unwrap() + extra;
    let scn = Scenario::parse(&text, &path).unwrap();
    // The verdicts judge with the calibration file; neither the detection table (minutes of
    // replays) nor the floor estimate's replays (at dt/2, dt/4 and the contact variants) change
    // them.
    let options = RunOptions {
        studies: false,
        floors: false,
    };
    run_scenario_with(&scn, plans, options, &mut |_| {}).unwrap()
}

#[test]
fn the_sensitivity_scenario_catches_what_the_nominal_one_misses() {
    let mut plans = PlanCache::default();
    let torso = "\n[mismatch]\nside = \"model\"\nlink = \"torso\"\nmass = 1.01\n";
    let clean = run("sensitivity", "", &mut plans);
    assert!(clean.passed, "{:?}", clean.verdicts);
    let caught = run("sensitivity", torso, &mut plans);
    assert!(
        !caught.passed,
        "a 1 % torso mass error passed the sensitivity scenario"
    );
    let nominal = run("nominal", torso, &mut plans);
    assert!(
        nominal.passed,
        "the nominal scenario caught a 1 % torso mass error: the comparison would need another example"
    );
}

/// The detection table's explanation of an unseen inertia error (`inertia_visibility`: the
/// Euler term e·(Iω̇ + ω×Iω) carried to the joints and the reaction) against Newton–Euler run
/// twice, with the link's inertia tensor true and off by e: the RMS torque, reaction-moment and
/// centre-of-pressure changes agree for every link, and the stance foot, which the model holds at rest, neither
/// turns nor changes anything.
#[test]
fn the_inertia_visibility_is_what_newton_euler_says_an_inertia_error_changes() {
    use gaitlab::dynamics::inverse_dynamics;
    use gaitlab::model::{Robot, NJ, NL};
    use gaitlab::plan::reference::PlannedGait;
    use gaitlab::plan::{optimize, PlanRequest};
    use gaitlab::sim::Reference;
    use gaitlab::validate::sensitivity::inertia_visibility;
    let robot = Robot::spejbl();
    let plan = optimize(&robot, &PlanRequest::default(), &mut |_| {}).unwrap();
    let gait = PlannedGait::from_plan(&robot, &plan);
    let (e, n) = (0.5, 40);
    let vis = inertia_visibility(&robot, &gait, e, n);
    assert_eq!(vis.len(), NL);
    assert_eq!(vis[0].peak_rate, 0.0);
    assert_eq!(vis[0].torque_change_rms, 0.0);
    for (k, v) in vis.iter().enumerate().skip(1) {
        let mut wrong = robot.clone();
        wrong.links[k].inertia *= 1.0 + e;
        let (mut t2, mut m2, mut c2) = (0.0, 0.0, 0.0);
        for s in 0..n {
            let r = gait.sample(gait.ts() * (s as f64 + 0.5) / n as f64);
            let a = inverse_dynamics(&robot, &r.q, &r.dq, &r.ddq);
            let b = inverse_dynamics(&wrong, &r.q, &r.dq, &r.ddq);
            t2 += (0..NJ).map(|j| (a.tau[j] - b.tau[j]).powi(2)).sum::<f64>();
            m2 += (a.reaction.moment - b.reaction.moment).norm_squared();
            let (ca, cb) = (a.reaction.cop(), b.reaction.cop());
            c2 += ((ca.0 - cb.0).powi(2) + (ca.1 - cb.1).powi(2)) * 1e6;
        }
        let torque = (t2 / (n * NJ) as f64).sqrt();
        let moment = (m2 / n as f64).sqrt();
        let cop = (c2 / n as f64).sqrt();
        assert!(
            (v.cop_change_rms_mm - cop).abs() <= 1e-9 * cop.max(1e-12),
            "{}: CoP {} mm vs Newton–Euler {cop} mm",
            v.link,
            v.cop_change_rms_mm
        );
        assert!(v.peak_rate > 0.0, "{}", v.link);
        assert!(
            (v.torque_change_rms - torque).abs() <= 1e-9 * torque.max(1e-12),
            "{}: torques {} vs Newton–Euler {torque}",
            v.link,
            v.torque_change_rms
        );
        assert!(
            (v.moment_change_rms - moment).abs() <= 1e-9 * moment.max(1e-12),
            "{}: reaction moment {} vs Newton–Euler {moment}",
            v.link,
            v.moment_change_rms
        );
    }
}

/// The detection table's centre-of-mass shifts go along the axis the gait sees best
/// (`com_visibility`). Checked on the one link with a closed form: the stance foot rests on the
/// ground, so a shift δ of its centre of mass changes no joint torque and moves the reaction's
/// CoP by exactly m₀|g|δ/F_x (the gravity moment of its own weight, eq. 4); along its x, the
/// sole normal, parallel to gravity, it changes nothing, and that axis is never the one chosen.
#[test]
fn a_stance_foot_shift_moves_the_cop_by_its_weights_moment() {
    use gaitlab::model::{Robot, NL};
    use gaitlab::plan::reference::PlannedGait;
    use gaitlab::plan::{optimize, PlanRequest};
    use gaitlab::sim::Reference;
    use gaitlab::validate::sensitivity::com_visibility;
    let robot = Robot::spejbl();
    let plan = optimize(&robot, &PlanRequest::default(), &mut |_| {}).unwrap();
    let gait = PlannedGait::from_plan(&robot, &plan);
    let n = 40;
    let vis = com_visibility(&robot, &gait, n, Some(9.3e-4), Some(0.078));
    assert_eq!(vis.len(), NL);
    let foot = &vis[0];
    let weight = robot.links[0].mass * robot.gravity.abs();
    let mut c2 = 0.0;
    for s in 0..n {
        let fx = gait
            .sample(gait.ts() * (s as f64 + 0.5) / n as f64)
            .reaction
            .force
            .x;
        assert!(
            fx > 0.0,
            "the stance foot carries the robot at every sample"
        );
        c2 += (weight * 1e-3 / fx * 1e3).powi(2);
    }
    let expected = (c2 / n as f64).sqrt();
    assert_eq!(foot.torque_per_mm, [0.0; 3], "{}", foot.link);
    assert!(
        foot.cop_per_mm[0].abs() <= 1e-9 * expected,
        "{:?}",
        foot.cop_per_mm
    );
    for a in 1..3 {
        assert!(
            (foot.cop_per_mm[a] - expected).abs() <= 1e-6 * expected,
            "axis {a}: {} mm per mm against m₀|g|/F_x = {expected}",
            foot.cop_per_mm[a]
        );
    }
    assert_ne!(foot.axis, 0, "the vertical axis was chosen");
    // Every other link moves something along its chosen axis.
    for v in &vis[1..] {
        assert!(
            v.torque_per_mm[v.axis] > 0.0 || v.cop_per_mm[v.axis] > 0.0,
            "{}",
            v.link
        );
    }
}
