//! Dynamics benchmarks for the 12-DoF SPEJBL chain on one fixed random state:
//!
//! * `newton_euler` — [`inverse_dynamics`]: joint torques and the stance-foot reaction;
//! * `crba` — the joint-space mass matrix D_s by the composite-rigid-body algorithm;
//! * `mass_matrix_newton_euler` — D_s by 12 unit-acceleration Newton–Euler calls (eq. 2);
//! * `impact` — the impact map, eq. (11)–(13).
//!
//! Run: `cargo bench --bench dynamics -- --warm-up-time 1 --measurement-time 3`.
//! On a shared 2-core machine the estimates move by ±50 % with the load (check `uptime`):
//! compare runs made under the same load only.
//! Peer figures on this kind of machine are in `shared/design.md` (Pinocchio RNEA 1.41 µs,
//! CRBA 0.75 µs, mass matrix by Newton–Euler 17.0 µs).

use criterion::{criterion_group, criterion_main, Criterion};
use gaitlab::dynamics::lagrange::mass_matrix_newton_euler;
use gaitlab::dynamics::{crba, impact_map, inverse_dynamics};
use gaitlab::model::{Robot, NJ};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn random_vec(r: &mut ChaCha8Rng, scale: f64) -> [f64; NJ] {
    std::array::from_fn(|_| r.random_range(-scale..scale))
}

fn bench_dynamics(c: &mut Criterion) {
    let robot = Robot::spejbl();
    let mut r = ChaCha8Rng::seed_from_u64(20240607);
    let q = random_vec(&mut r, 0.8);
    let dq = random_vec(&mut r, 2.0);
    let ddq = random_vec(&mut r, 10.0);

    let mut g = c.benchmark_group("dynamics");
    g.bench_function("newton_euler", |b| {
        b.iter(|| {
            inverse_dynamics(
                black_box(&robot),
                black_box(&q),
                black_box(&dq),
                black_box(&ddq),
            )
        })
    });
    g.bench_function("crba", |b| {
        b.iter(|| crba(black_box(&robot), black_box(&q)))
    });
    g.bench_function("mass_matrix_newton_euler", |b| {
        b.iter(|| mass_matrix_newton_euler(black_box(&robot), black_box(&q)))
    });
    g.bench_function("impact", |b| {
        b.iter(|| impact_map(black_box(&robot), black_box(&q), black_box(&dq)))
    });
    g.finish();
}

criterion_group!(benches, bench_dynamics);
criterion_main!(benches);
