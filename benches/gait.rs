//! The optimiser's inner loop: one evaluation of the criterion and all constraints at the
//! default grid (24 intervals, 1256 rows, 5 Gauss points per spline piece), and the same with
//! exact derivatives with respect to the 43 parameters (forward-mode dual numbers).

use criterion::{criterion_group, criterion_main, Criterion};
use gaitlab::gait::evaluation::GaitModel;
use gaitlab::gait::initial::initial_guess;
use gaitlab::gait::{GaitSettings, NP};
use gaitlab::model::Robot;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let robot = Robot::spejbl();
    let settings = GaitSettings::default();
    let p = initial_guess(&robot, &settings).unwrap();
    let model = GaitModel::new(robot, settings);
    let m = model.rows();
    let mut g = vec![0.0; m];
    let (mut grad, mut jac) = (vec![0.0; NP], vec![0.0; m * NP]);
    let mut group = c.benchmark_group("gait");
    group.bench_function("evaluate", |b| {
        b.iter(|| black_box(model.values(black_box(&p), &mut g).unwrap().0))
    });
    group.sample_size(20);
    group.bench_function("jacobian", |b| {
        b.iter(|| {
            black_box(
                model
                    .values_and_derivatives(black_box(&p), &mut g, &mut grad, &mut jac)
                    .unwrap(),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
