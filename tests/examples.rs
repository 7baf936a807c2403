//! The two examples in `examples/` run as part of the suite (each returns an error when its own
//! check fails: the plan must walk in rapier, the two mass matrices must agree).

#[allow(dead_code)]
#[path = "../examples/dynamics.rs"]
mod dynamics;
#[allow(dead_code)]
#[path = "../examples/plan_and_validate.rs"]
mod plan_and_validate;

#[test]
fn the_dynamics_example_runs() {
    dynamics::run(None).expect("examples/dynamics.rs");
}

#[test]
fn the_plan_and_validate_example_runs() {
    plan_and_validate::run(None).expect("examples/plan_and_validate.rs");
}
