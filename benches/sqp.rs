//! SQP timings: HS071 and the synthetic dense 43-variable × 400-row problem.

use criterion::{criterion_group, criterion_main, Criterion};
use gaitlab::optim::synthetic::DenseNonconvex;
use gaitlab::optim::{solve, EvalError, Problem, SqpSettings};
use std::hint::black_box;

/// HS071 with exact derivatives.
struct Hs071;

impl Problem for Hs071 {
    fn num_vars(&self) -> usize {
        4
    }
    fn num_ineq(&self) -> usize {
        1
    }
    fn num_eq(&self) -> usize {
        1
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(1.0);
        upper.fill(5.0);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[1.0, 5.0, 5.0, 1.0]);
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], h: &mut [f64]) -> Result<f64, EvalError> {
        c[0] = 25.0 - x[0] * x[1] * x[2] * x[3];
        h[0] = x.iter().map(|v| v * v).sum::<f64>() - 40.0;
        Ok(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])
    }
    fn eval_with_derivatives(
        &mut self,
        x: &[f64],
        c: &mut [f64],
        h: &mut [f64],
        g: &mut [f64],
        jc: &mut [f64],
        jh: &mut [f64],
    ) -> Result<f64, EvalError> {
        g[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
        g[1] = x[0] * x[3];
        g[2] = x[0] * x[3] + 1.0;
        g[3] = x[0] * (x[0] + x[1] + x[2]);
        jc[0] = -x[1] * x[2] * x[3];
        jc[1] = -x[0] * x[2] * x[3];
        jc[2] = -x[0] * x[1] * x[3];
        jc[3] = -x[0] * x[1] * x[2];
        for k in 0..4 {
            jh[k] = 2.0 * x[k];
        }
        self.eval(x, c, h)
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("sqp");
    group.sample_size(20);
    let settings = SqpSettings::default();
    group.bench_function("hs071", |b| {
        b.iter(|| black_box(solve(&mut Hs071, None, &settings, &mut |_| {})))
    });
    let mut p = DenseNonconvex::new(43, 400, 1);
    group.bench_function("dense_43x400", |b| {
        b.iter(|| black_box(solve(&mut p, None, &settings, &mut |_| {})))
    });
    let full = SqpSettings {
        screen_margin: f64::INFINITY,
        ..SqpSettings::default()
    };
    group.bench_function("dense_43x400_no_screening", |b| {
        b.iter(|| black_box(solve(&mut p, None, &full, &mut |_| {})))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
