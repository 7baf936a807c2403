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
