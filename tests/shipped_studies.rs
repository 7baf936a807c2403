//! The shipped studies' outputs (`study/NAME/`, quoted in the README's Studies section) are what
//! today's code writes: one shard of each study is run again and its points, and the base plan,
//! must be those committed, bit for bit apart from the wall-clock `seconds`. A change to the
//! planner, the harness or a metric that moves a shipped figure fails here until the study is
//! regenerated (`gaitlab study studies/NAME.toml`) and the README's sentences about it are
//! measured again.

use gaitlab::study::{run, Shard, Study};
use serde_json::Value;
use std::path::Path;

mod support;
use support::without_seconds;

/// Runs shard `1/count` of `studies/NAME.toml` and compares it with `study/NAME/study.json`.
fn shard_matches_the_shipped_output(name: &str, count: usize) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let study = Study::load(&root.join(format!("studies/{name}.toml"))).unwrap();
    let shipped: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join(format!("study/{name}/study.json"))).unwrap(),
    )
    .unwrap();
    let points = study.points().unwrap();
    let shard = Shard { index: 1, count };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let r = run(&study, &points, Some(shard), threads, &|_| {}).unwrap();
    assert!(
        !r.results.is_empty(),
        "{name}: shard 1/{count} has no points"
    );
    let base = without_seconds(serde_json::to_value(&r.base).unwrap());
    assert!(
        base == without_seconds(shipped["base"].clone()),
        "{name}: the base plan differs from study/{name}/study.json: regenerate it with \
         `gaitlab study studies/{name}.toml` and re-measure the README's figures"
    );
    let shipped_points = shipped["points"].as_array().unwrap();
    assert_eq!(
        shipped_points.len(),
        points.len(),
        "{name}: number of points"
    );
    for p in &r.results {
        let now = without_seconds(serde_json::to_value(p).unwrap());
        let then = without_seconds(shipped_points[p.index].clone());
        assert!(
            now == then,
            "{name}: point {} differs from study/{name}/study.json: regenerate it with \
             `gaitlab study studies/{name}.toml` and re-measure the README's figures\n\
             now:  {now}\nthen: {then}",
            p.index
        );
    }
}

#[test]
fn foot_size_is_what_the_code_writes() {
    // 18 blocks of 8 points (each warm-started from the one before): one block.
    shard_matches_the_shipped_output("foot_size", 18);
}

#[test]
fn open_parameters_is_what_the_code_writes() {
    shard_matches_the_shipped_output("open_parameters", 5);
}

#[test]
fn robustness_is_what_the_code_writes() {
    // 240 replays, a block each: ten of them.
    shard_matches_the_shipped_output("robustness", 24);
}
