//! The default plan (T_s = 0.58 s, built-in initial guess) end to end; and the same with every
//! QP sent to Clarabel (no start from the last QP's active set), to measure that start in one
//! build.

use criterion::{criterion_group, criterion_main, Criterion};
use gaitlab::model::Robot;
use gaitlab::plan::{optimize, PlanRequest};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = Robot::spejbl();
    let req = PlanRequest::default();
    let mut g = c.benchmark_group("optimize");
    g.sample_size(10);
    g.bench_function("default", |b| {
        b.iter(|| black_box(optimize(&robot, &req, &mut |_| {}).unwrap().result.f))
    });
    let mut clarabel_only = PlanRequest::default();
    clarabel_only.sqp.qp_active_set = false;
    g.bench_function("default_clarabel_only", |b| {
        b.iter(|| {
            black_box(
                optimize(&robot, &clarabel_only, &mut |_| {})
                    .unwrap()
                    .result
                    .f,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
