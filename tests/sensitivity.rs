//! The sensitivity scenario (dt 0.1 ms, tolerances 1.5x its own errors) catches model errors
//! that the nominal scenario (dt 1 ms) lets through: a 5 % torso inertia error in the model fails
//! the first and passes the second. The clean gait passes both. Mass errors of 1 % are caught
//! by both, through the moving-base force against the simulated momentum.

use gaitlab::validate::run::{run_scenario_with, PlanStore, RunOptions, ScenarioOutcome};
use gaitlab::validate::scenario::Scenario;
use std::path::Path;

fn run(name: &str, extra: &str, plans: &mut PlanStore) -> ScenarioOutcome {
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
    let mut plans = PlanStore::default();
    let torso = "\n[mismatch]\nside = \"model\"\nlink = \"torso\"\ninertia = 1.05\n";
    let clean = run("sensitivity", "", &mut plans);
    assert!(clean.passed, "{:?}", clean.verdicts);
    let caught = run("sensitivity", torso, &mut plans);
    assert!(
        !caught.passed,
        "a 5 % torso inertia error passed the sensitivity scenario"
    );
    let nominal = run("nominal", torso, &mut plans);
    assert!(
        nominal.passed,
        "the nominal scenario caught a 5 % torso inertia error: the comparison would need another example"
    );
}

fn failed(outcome: &ScenarioOutcome, metric: &str) -> bool {
    outcome
        .verdicts
        .iter()
        .any(|v| v.metric == metric && !v.pass)
}

/// The moving-base force against the simulated momentum (`mb_momentum_force_rms_frac_weight`)
/// sees a 1 % mass error of either shin in either direction at 0.1 ms, and of the torso at
/// the nominal 1 ms. The contact force it replaces for this job carries rapier's walking bias
/// (its momentum change and its contact forces disagree by 1–3·10⁻⁴ of the weight, about
/// what a shin 1 % heavier moves the reaction the other way: `mb_normal_force_rms_frac_weight`
/// passed the +1 % stance shin, the README's detection table).
#[test]
fn a_one_percent_mass_error_moves_the_force_the_momentum_needs() {
    const METRIC: &str = "mb_momentum_force_rms_frac_weight";
    let mut plans = PlanStore::default();
    let mismatch = |link: &str, mass: f64| {
        format!("\n[mismatch]\nside = \"model\"\nlink = {link}\nmass = {mass}\n")
    };
    assert!(!failed(&run("sensitivity", "", &mut plans), METRIC));
    for link in ["2", "10"] {
        for mass in [0.99, 1.01] {
            let o = run("sensitivity", &mismatch(link, mass), &mut plans);
            assert!(
                failed(&o, METRIC),
                "link {link}, mass ×{mass}: {:?}",
                o.verdicts
            );
        }
    }
    assert!(!failed(&run("nominal", "", &mut plans), METRIC));
    let o = run("nominal", &mismatch("\"torso\"", 1.01), &mut plans);
    assert!(
        failed(&o, METRIC),
        "nominal, torso mass ×1.01: {:?}",
        o.verdicts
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
    use gaitlab::validate::sensitivity::{com_visibility, VisibilityTolerances};
    let robot = Robot::spejbl();
    let plan = optimize(&robot, &PlanRequest::default(), &mut |_| {}).unwrap();
    let gait = PlannedGait::from_plan(&robot, &plan);
    let n = 40;
    let tol = VisibilityTolerances {
        torque: Some(9.3e-4),
        cop: Some(0.078),
        bias: None,
    };
    let vis = com_visibility(&robot, &gait, n, tol);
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

/// The humanoid's stance-side ankle link (`r_ankle`, link 1, 1 kg) is carried by joint 1 alone:
/// a shift δ of its centre of mass changes no other joint's torque, and joint 1's by the moment
/// of its weight about the joint axis, z₁ · (δ × m₁g) (eq. 4 with the link almost at rest: it
/// turns at most 0.38 rad/s), computed here by hand from forward kinematics at each compared
/// step's measured posture. 5 mm along the link's y moves the RMS over the twelve joints
/// (`mb_torque_rms_nm`) and the CoP (`mb_cop_rms_mm`) by less than their calibrated tolerances,
/// so they miss it; the worst joint's torque bias (`mb_torque_bias_max_frac`: the mean
/// error over the run relative to the joint's RMS torque) catches it. The feed-forward of the
/// wrong model is off by the same amount, which the PD absorbs (k_p = 15151 N·m/rad, so
/// the posture moves by 3 µrad): the applied torques stay those of the true robot.
#[test]
fn the_torque_bias_catches_a_stance_ankle_shift_the_rms_misses() {
    use gaitlab::kinematics::forward_kinematics;
    use gaitlab::model::NJ;
    use gaitlab::validate::experiment::{judge, metric_map, model_view};
    use gaitlab::validate::sensitivity::Quantity;
    use gaitlab::validate::{replay_and_compare, Validation};
    use nalgebra::Vector3;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/humanoid_sensitivity.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    // The scenario without its detection table: the clean run and its calibrated tolerances.
    let text = &text[..text.find("\n[sensitivity]").unwrap()];
    let scn = Scenario::parse(text, &path).unwrap();
    let options = RunOptions {
        studies: false,
        floors: false,
    };
    let clean = run_scenario_with(&scn, &PlanStore::default(), options, &mut |_| {}).unwrap();
    assert!(clean.passed, "{:?}", clean.verdicts);
    let (replay, planned) = (
        clean.replay.as_ref().unwrap(),
        clean.planned.as_ref().unwrap(),
    );
    let robot = &planned.robot;
    let (link, delta) = (1, 5e-3);
    assert_eq!(robot.links[link].name, "r_ankle");
    let wrong = Quantity::Com.apply(robot, link, delta * 1e3, 1);
    let gait = model_view(&wrong, planned).unwrap();
    let shifted = replay_and_compare(
        robot,
        &wrong,
        &gait,
        &replay.replay.settings,
        &mut |_, _| {},
    )
    .unwrap();

    // Mean (applied − model) torque of each joint over the compared steps, and (for the shifted
    // run) the hand-computed gravity moment of the shift about joint 1 at the same steps.
    let mean_error = |v: &Validation| {
        let (mut sum, mut hand, mut n) = ([0.0; NJ], 0.0, 0.0);
        for s in v.comparison.steps.iter().filter(|s| s.included) {
            let (m, b) = (s.measured.unwrap(), s.predicted_moving_base.unwrap());
            for (j, e) in sum.iter_mut().enumerate() {
                *e += m.tau[j] - b.tau[j];
            }
            let f = forward_kinematics(robot, &s.view.q);
            let (z1, shift) = (
                f[1].rot * Vector3::z(),
                f[1].rot * Vector3::new(0.0, delta, 0.0),
            );
            let weight = Vector3::new(-robot.gravity * robot.links[link].mass, 0.0, 0.0);
            // The model's joint 1 holds m₁g at c + δ: its torque changes by −z₁·(δ × m₁g), so
            // applied − model changes by +z₁·(δ × m₁g).
            hand += z1.dot(&shift.cross(&weight));
            n += 1.0;
        }
        (sum.map(|x| x / n), hand / n)
    };
    let (e0, _) = mean_error(replay);
    let (e1, hand) = mean_error(&shifted);
    let change: Vec<f64> = (0..NJ).map(|j| e1[j] - e0[j]).collect();
    println!(
        "joint 1's mean error: clean {} N·m, shifted {} N·m; z₁·(δ × m₁g) = {hand} N·m",
        e0[0], e1[0]
    );
    assert!(
        hand.abs() > 0.8 * robot.links[link].mass * robot.gravity * delta,
        "the shift is nearly along the axis of joint 1: {hand} N·m"
    );
    assert!(
        (change[0] - hand).abs() <= 0.05 * hand.abs(),
        "joint 1's mean error moved by {} N·m, z₁·(δ × m₁g) = {hand} N·m",
        change[0]
    );
    for (j, c) in change.iter().enumerate().skip(1) {
        assert!(
            c.abs() <= 0.01 * hand.abs(),
            "joint {} moved by {c} N·m: only joint 1 carries link 1",
            j + 1
        );
    }

    let tolerances = scn.tolerances();
    let verdicts = judge(&tolerances, &metric_map(&shifted));
    let verdict = |name: &str| verdicts.iter().find(|v| v.metric == name).unwrap().pass;
    assert!(
        verdict("mb_torque_rms_nm"),
        "the RMS over the joints caught it"
    );
    assert!(verdict("mb_cop_rms_mm"), "the CoP caught it");
    assert!(
        !verdict("mb_torque_bias_max_frac"),
        "the torque bias missed it"
    );
    // The metric is joint 1's mean error relative to its RMS applied torque there.
    let tau_rms = {
        let steps: Vec<_> = shifted
            .comparison
            .steps
            .iter()
            .filter(|s| s.included)
            .collect();
        let sum2: f64 = steps
            .iter()
            .map(|s| s.measured.unwrap().tau[0].powi(2))
            .sum();
        (sum2 / steps.len() as f64).sqrt()
    };
    let bias = shifted.comparison.metrics.mb_torque_bias_max_frac.unwrap();
    assert!(
        (bias - e1[0].abs() / tau_rms).abs() <= 1e-9 * bias,
        "{bias} against joint 1's {}",
        e1[0].abs() / tau_rms
    );
}

/// The model given the stance foot's measured motion carries gravity in the direction of the
/// sole's measured tilt (`compare::stance_motion`): what remains of its error is the
/// simulator's, and shrinks with the step. On the humanoid, halving dt from 0.1 ms takes the
/// moving-base torque error from 18 to 11 mN·m; with gravity along the tilted sole's normal it
/// grew instead (26 to 35 mN·m: the robot's weight at the wrong angle on the stance ankle, a
/// bias no step removes).
#[test]
fn the_moving_base_torque_error_shrinks_with_the_step() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/humanoid_sensitivity.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let text = &text[..text.find("\n[sensitivity]").unwrap()];
    assert!(text.contains("dt = 0.0001\n"));
    let plans = PlanStore::default();
    let options = RunOptions {
        studies: false,
        floors: false,
    };
    let error = |dt: &str| {
        let text = text.replace("dt = 0.0001\n", &format!("dt = {dt}\n"));
        let scn = Scenario::parse(&text, &path).unwrap();
        let out = run_scenario_with(&scn, &plans, options, &mut |_| {}).unwrap();
        out.metrics["mb_torque_rms_nm"].unwrap()
    };
    let (coarse, fine) = (error("0.0001"), error("0.00005"));
    println!("mb_torque_rms_nm: {coarse} N·m at 0.1 ms, {fine} N·m at 0.05 ms");
    assert!(
        fine < 0.75 * coarse,
        "halving dt took the error from {coarse} to {fine} N·m"
    );
}
