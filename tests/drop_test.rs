//! The drop test of the impact map (scenario `impact_drop`): rapier's impacts of a passive robot
//! landing flat against the impact map on the measured pre-impact state.
//!
//! * the shipped scenario passes, with at least 20 seeded states, every one measured;
//! * the states are what they say: the landing speed rapier measures just before contact is the
//!   asked approach and sideways speed plus the free fall over the flight (the joint rates were
//!   built from the model's Jacobian; rapier's sole velocity is an independent check of them);
//! * a wrong impact map fails: the model's landing-foot mass 20 % off moves the impulse error
//!   far beyond its tolerance while the simulation is unchanged;
//! * a rise speed that free fall would cancel is bad input naming `drop.rise_speed`.

use gaitlab::validate::run::{run_scenario, PlanCache, ScenarioOutcome};
use gaitlab::validate::scenario::Scenario;
use std::path::Path;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/impact_drop.toml");

fn run(text: &str, plans: &mut PlanCache) -> ScenarioOutcome {
    let scn = Scenario::parse(text, Path::new(FILE)).unwrap();
    run_scenario(&scn, plans, &mut |_| {}).unwrap()
}

#[test]
fn the_drop_test_agrees_with_the_impact_map_and_a_wrong_map_fails() {
    let text = std::fs::read_to_string(FILE).unwrap();
    let mut plans = PlanCache::default();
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
