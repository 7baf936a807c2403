//! One study point, planned and replayed: the SPEJBL sole at 90 % of its size, warm-started from
//! the base plan (as the study's scheduler would), then ten half steps in rapier; and the plan
//! alone, and the replay alone.

use criterion::{criterion_group, criterion_main, Criterion};
use gaitlab::study::plans::BlockPlans;
use gaitlab::study::run_point::{plan_point, replay_point, run_point, WarmStart};
use gaitlab::study::schedule::base_start;
use gaitlab::study::Study;
use std::hint::black_box;
use std::path::Path;

const STUDY: &str = r#"
name = "bench"
action = "plan_and_validate"
[sim]
half_steps = 10
[[vary]]
path = ["foot.length", "foot.width"]
scale = [0.9]
"#;

fn bench(c: &mut Criterion) {
    let study = Study::parse(STUDY, Path::new("bench.toml")).unwrap();
    let point = study.points().unwrap().remove(0);
    let base = study.build(&point).unwrap();
    let (base_plan, _) = base_start(&study).unwrap();
    let base_params = base_plan.as_ref().unwrap().outcome().params.clone();
    let warm = Some((WarmStart::Base, std::array::from_fn(|k| base_params[k])));
    let (_, plan) = plan_point(&study, &base, warm).unwrap();
    let gait = gaitlab::plan::reference::PlannedGait::from_plan(&base.robot, &plan);
    let mut g = c.benchmark_group("study");
    g.sample_size(10);
    g.bench_function("point_plan_and_validate", |b| {
        // A fresh block each time: the point (a smaller sole) starts from the base plan.
        b.iter(|| {
            let mut plans = BlockPlans::new(base_plan.as_ref());
            black_box(run_point(&study, &point, &mut plans, None).seconds)
        })
    });
    g.bench_function("point_plan", |b| {
        b.iter(|| black_box(plan_point(&study, &base, warm).unwrap().0.iterations))
    });
    g.bench_function("point_replay", |b| {
        b.iter(|| {
            black_box(
                replay_point(&study, &base, &gait, 0)
                    .unwrap()
                    .half_steps_completed,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
