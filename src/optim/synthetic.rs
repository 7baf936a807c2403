//! A synthetic dense NLP shaped like the gait problem (43 variables, 400 smooth nonconvex
//! inequality rows, |x| ≤ 2, x₀ = 0), for benchmarks and solver tests.
//!
//! ```text
//! f(x)   = Σ_k (x_k − t_k)² + 0.6 Σ_k cos(2 x_k)
//! c_i(x) = a_iᵀx + b_iᵀ sin(x) + 0.05 xᵀx − r_i ≤ 0
//! ```
//! with coefficients drawn from a fixed-seed SplitMix64 stream: t_k ∈ [−3, 3],
//! a_ik ∈ [−1, 1], b_ik ∈ [−0.5, 0.5], r_i ∈ [1, 2]. Every row is inactive at x₀ = 0
//! (c_i(0) = −r_i), and the unconstrained minimiser lies outside the feasible set, so a few
//! dozen rows end up active.

use super::problem::{EvalError, Problem};

/// The synthetic problem; see the module docs.
#[derive(Debug, Clone)]
pub struct DenseNonconvex {
    n: usize,
    m: usize,
    t: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    r: Vec<f64>,
    sin: Vec<f64>,
    cos: Vec<f64>,
}
use crate::seeded::SplitMix64;

impl DenseNonconvex {
    /// `n` variables, `m` rows, coefficients from `seed`. The benchmark uses (43, 400, 1).
    pub fn new(n: usize, m: usize, seed: u64) -> Self {
        let mut g = SplitMix64(seed);
        let t = (0..n).map(|_| g.uniform(-3.0, 3.0)).collect();
        let a = (0..m * n).map(|_| g.uniform(-1.0, 1.0)).collect();
        let b = (0..m * n).map(|_| g.uniform(-0.5, 0.5)).collect();
        let r = (0..m).map(|_| g.uniform(1.0, 2.0)).collect();
        DenseNonconvex {
            n,
            m,
            t,
            a,
            b,
            r,
            sin: vec![0.0; n],
            cos: vec![0.0; n],
        }
    }

    fn values(&mut self, x: &[f64], c: &mut [f64]) -> f64 {
        let n = self.n;
        for k in 0..n {
            self.sin[k] = x[k].sin();
            self.cos[k] = x[k].cos();
        }
        let xx: f64 = x.iter().map(|v| v * v).sum();
        for (i, ci) in c.iter_mut().enumerate() {
            let (a, b) = (&self.a[i * n..(i + 1) * n], &self.b[i * n..(i + 1) * n]);
            let mut v = 0.05 * xx - self.r[i];
            for k in 0..n {
                v += a[k] * x[k] + b[k] * self.sin[k];
            }
            *ci = v;
        }
        (0..n)
            .map(|k| (x[k] - self.t[k]).powi(2) + 0.6 * (2.0 * x[k]).cos())
            .sum()
    }
}

impl Problem for DenseNonconvex {
    fn num_vars(&self) -> usize {
        self.n
    }
    fn num_ineq(&self) -> usize {
        self.m
    }
    fn num_eq(&self) -> usize {
        0
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(-2.0);
        upper.fill(2.0);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.fill(0.0);
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], _h: &mut [f64]) -> Result<f64, EvalError> {
        Ok(self.values(x, c))
    }
    fn eval_with_derivatives(
        &mut self,
        x: &[f64],
        c: &mut [f64],
        _h: &mut [f64],
        grad: &mut [f64],
        jc: &mut [f64],
        _jh: &mut [f64],
    ) -> Result<f64, EvalError> {
        let n = self.n;
        let f = self.values(x, c);
        for k in 0..n {
            grad[k] = 2.0 * (x[k] - self.t[k]) - 1.2 * (2.0 * x[k]).sin();
        }
        for i in 0..self.m {
            let row = &mut jc[i * n..(i + 1) * n];
            for k in 0..n {
                row[k] = self.a[i * n + k] + self.b[i * n + k] * self.cos[k] + 0.1 * x[k];
            }
        }
        Ok(f)
    }
}
