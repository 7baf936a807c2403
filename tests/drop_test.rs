//! The drop test of the impact map (scenario `impact_drop`): rapier's impacts of a passive robot
//! landing flat against the impact map on the measured pre-impact state.
//!
//! * the shipped scenario passes, with at least 20 seeded states, every one measured;
//! * the states are what they say: the landing speed rapier measures just before contact is the
//!   asked approach and sideways speed plus the free fall over the flight (the joint rates were
//!   built from the model's Jacobian; rapier's sole velocity is an independent check of them);
//! * a wrong impact map fails: the model's landing-foot mass 20 % off moves the impulse error
//!   far beyond its tolerance while the simulation is unchanged;
//! * a rise speed that free fall would cancel is bad input naming `drop.rise_speed`;
//! * the humanoid's landings meet the ground flat (released flat, they arrive tilted by
//!   milliradians), and its worst landing is within the 3 % goal.

use gaitlab::validate::run::{run_scenario, PlanStore, ScenarioOutcome};
use gaitlab::validate::scenario::Scenario;
use std::path::Path;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/impact_drop.toml");

fn run(text: &str, plans: &mut PlanStore) -> ScenarioOutcome {
    let scn = Scenario::parse(text, Path::new(FILE)).unwrap();
    run_scenario(&scn, plans, &mut |_| {}).unwrap()
}

#[test]
fn the_drop_test_agrees_with_the_impact_map_and_a_wrong_map_fails() {
    let text = std::fs::read_to_string(FILE).unwrap();
    let mut plans = PlanStore::default();
    let clean = run(&text, &mut plans);
    let d = clean.drop_test.as_ref().unwrap();
    assert!(d.rows.len() >= 20 && d.all_measured(), "{d:?}");
    assert!(clean.passed, "{:?}", clean.verdicts);
    let flight = 0.012;
    for r in &d.rows {
        let down = r.approach_speed + 9.81 * flight;
        let expected = down.hypot(r.tangential_speed);
        let measured = r.landing_speed.unwrap();
        assert!(
            (measured - expected).abs() < 0.05 * expected,
            "state {}: landing speed {measured} against {expected}",
            r.state
        );
    }
    // The median metrics are the middle of the per-state errors (24 states: the mean of the
    // 12th and 13th), and the worst metrics their largest.
    for (metric, worst, field) in [
        (
            "drop_velocity_jump_rel_err_median",
            "drop_velocity_jump_rel_err",
            (|r: &gaitlab::validate::drop::DropRow| r.velocity_jump_rel_err)
                as fn(&gaitlab::validate::drop::DropRow) -> Option<f64>,
        ),
        ("drop_impulse_rel_err_median", "drop_impulse_rel_err", |r| {
            r.impulse_rel_err
        }),
    ] {
        let mut v: Vec<f64> = d.rows.iter().map(|r| field(r).unwrap()).collect();
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(v.len(), 24);
        let median = clean.metrics[metric].unwrap();
        assert_eq!(median, 0.5 * (v[11] + v[12]), "{metric}");
        assert_eq!(clean.metrics[worst].unwrap(), v[23], "{worst}");
    }
    let tol = |k: &str| {
        clean
            .verdicts
            .iter()
            .find(|v| v.metric == k)
            .unwrap()
            .tolerance
    };
    let wrong = run(
        &format!("{text}\n[mismatch]\nside = \"model\"\nlink = 12\nmass = 1.2\n"),
        &mut plans,
    );
    let err = |o: &ScenarioOutcome| o.metrics["drop_impulse_rel_err"].unwrap();
    assert!(!wrong.passed);
    assert!(
        err(&wrong) > 2.0 * tol("drop_impulse_rel_err") && err(&wrong) > 4.0 * err(&clean),
        "impulse error {} (clean {})",
        err(&wrong),
        err(&clean)
    );
    // A wrong landing-foot mass moves every landing's impulse, so the median landing fails too.
    let median = wrong.metrics["drop_impulse_rel_err_median"].unwrap();
    assert!(
        median > 2.0 * tol("drop_impulse_rel_err_median"),
        "median impulse error {median}"
    );
}

#[test]
fn a_rise_speed_that_free_fall_cancels_is_bad_input() {
    let text = std::fs::read_to_string(FILE)
        .unwrap()
        .replace("rise_speed = [0.2, 0.5]", "rise_speed = [0.1, 0.5]");
    let e = Scenario::parse(&text, Path::new(FILE))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("impact_drop.toml") && e.contains("drop.rise_speed"),
        "{e}"
    );
}

/// The drop test at any size: SPEJBL's `[drop]` values are scaled to the robot at equal Froude
/// number (`validate::drop::scaled_spec`, `drop_settings`); for SPEJBL every ratio is exactly 1
/// and nothing changes, bit for bit.
#[test]
fn the_drop_scaling_is_the_identity_on_spejbl() {
    use gaitlab::kinematics::size::Size;
    use gaitlab::validate::drop::{drop_settings, scaled_spec};
    let scn = Scenario::load(Path::new(FILE)).unwrap();
    let spec = scn.spec.drop.clone().unwrap();
    let size = Size::of(&gaitlab::model::Robot::spejbl());
    let s = scaled_spec(&spec, &size);
    assert_eq!(
        s.approach_speed.map(f64::to_bits),
        spec.approach_speed.map(f64::to_bits)
    );
    assert_eq!(
        s.rise_speed.map(f64::to_bits),
        spec.rise_speed.map(f64::to_bits)
    );
    assert_eq!(
        s.tangential_speed.to_bits(),
        spec.tangential_speed.to_bits()
    );
    assert_eq!(s.joint_rate.to_bits(), spec.joint_rate.to_bits());
    assert_eq!(s.flight.to_bits(), spec.flight.to_bits());
    let settings = scn.sim_settings(0.3, &size);
    assert_eq!(
        drop_settings(&settings, &size).impact_fit_steps,
        settings.impact_fit_steps
    );
}

/// The humanoid's drop test (scenarios/humanoid_drop.toml): every state measured, the verdicts
/// pass, the landing speeds are the scaled asked speeds plus the scaled flight's free fall (an
/// independent check of the scaling through rapier's sole velocity), and a model landing foot
/// 20 % heavier fails it.
#[test]
fn the_humanoid_drop_test_is_scaled_and_catches_a_wrong_foot_mass() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/humanoid_drop.toml");
    let text = std::fs::read_to_string(file).unwrap();
    let run = |t: &str, plans: &mut PlanStore| {
        let scn = Scenario::parse(t, Path::new(file)).unwrap();
        run_scenario(&scn, plans, &mut |_| {}).unwrap()
    };
    let mut plans = PlanStore::default();
    let clean = run(&text, &mut plans);
    let d = clean.drop_test.as_ref().unwrap();
    assert!(d.rows.len() >= 20 && d.all_measured(), "{d:?}");
    assert!(clean.passed, "{:?}", clean.verdicts);
    // The humanoid's leg reach (0.9 m against SPEJBL's 0.24 m): time and speed ratio √3.75.
    let k = gaitlab::kinematics::size::Size::of(&clean.planned.as_ref().unwrap().robot).time();
    assert!((k - 3.75f64.sqrt()).abs() < 0.01, "time ratio {k}");
    assert_eq!(d.flight, 0.012 * k);
    // Within 20 % (SPEJBL: 5 %; measured worst 15 %): the passive joints' own motion over the humanoid's 23 ms of
    // flight (velocity-product terms, no torque holds the asked rates) changes the sole's speed.
    for r in &d.rows {
        assert!(r.approach_speed >= 0.1 * k && r.approach_speed <= 0.4 * k);
        let down = r.approach_speed + 9.81 * d.flight;
        let expected = down.hypot(r.tangential_speed);
        let measured = r.landing_speed.unwrap();
        assert!(
            (measured - expected).abs() < 0.2 * expected,
            "state {}: landing speed {measured} against {expected}",
            r.state
        );
    }
    // Levelled release: every landing sole meets the ground flat (residual tilt of order
    // ω̇ ΔT², sim::drop::level_release), where released flat the passive joints' coupling turns
    // it by milliradians over the flight.
    for r in &d.rows {
        let tilt = r.landing_tilt_mrad.unwrap();
        assert!(tilt < 0.1, "state {}: landing tilt {tilt} mrad", r.state);
    }
    let flat = run(
        &text.replace("[drop]\n", "[drop]\nlevel_landing = false\n"),
        &mut plans,
    );
    let tilted = flat
        .drop_test
        .as_ref()
        .unwrap()
        .rows
        .iter()
        .filter(|r| r.landing_tilt_mrad.unwrap() > 1.0)
        .count();
    assert!(
        tilted >= 20,
        "released flat, {tilted} of 24 landings tilted over 1 mrad"
    );
    // The goal for the humanoid's drop test: worst joint jump and impulse within 3 %.
    for k in ["drop_velocity_jump_rel_err", "drop_impulse_rel_err"] {
        let v = clean.metrics[k].unwrap();
        assert!(v <= 0.03, "{k} = {v}");
    }
    let wrong = run(
        &format!("{text}\n[mismatch]\nside = \"model\"\nlink = 12\nmass = 1.2\n"),
        &mut plans,
    );
    assert!(!wrong.passed, "{:?}", wrong.verdicts);
}
