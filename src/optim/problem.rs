//! The smooth nonlinear program as a trait any solver can drive (paper eq. (28):
//! minimise J(p) subject to g_i(p) ≤ 0), plus forward-difference derivatives for
//! problems that only provide values, and a derivative checker.

/// An evaluation failed at x (NaN, unreachable posture...): the solver backtracks, never panics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct EvalError(pub String);

/// A smooth NLP: min f(x) s.t. c(x) <= 0, h(x) = 0, lower <= x <= upper.
///
/// Rows should be scaled so that a violation of 1 means the same thing in every row
/// (torque/τmax, CoP by foot half-length, ...): the solver's feasibility tolerance and its
/// row screening margin are absolute numbers in these units.
pub trait Problem {
    fn num_vars(&self) -> usize;
    fn num_ineq(&self) -> usize;
    fn num_eq(&self) -> usize;
    /// Variable bounds (may be ±f64::INFINITY).
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    fn initial_point(&self, x: &mut [f64]);
    /// Human-readable name of inequality row i (e.g. `torque[3] t=0.41s`).
    fn ineq_name(&self, i: usize) -> String {
        format!("c[{i}]")
    }
    fn eq_name(&self, j: usize) -> String {
        format!("h[{j}]")
    }
    fn var_name(&self, k: usize) -> String {
        format!("x[{k}]")
    }
    /// Values only: returns f; fills c (len num_ineq) and h (len num_eq).
    fn eval(&mut self, x: &[f64], c: &mut [f64], h: &mut [f64]) -> Result<f64, EvalError>;
    /// Values and first derivatives: grad (len n), jc (row-major num_ineq×n), jh (row-major num_eq×n).
    #[allow(clippy::too_many_arguments)]
    fn eval_with_derivatives(
        &mut self,
        x: &[f64],
        c: &mut [f64],
        h: &mut [f64],
        grad: &mut [f64],
        jc: &mut [f64],
        jh: &mut [f64],
    ) -> Result<f64, EvalError>;
    /// Optional positive semidefinite approximation of the Hessian of f at the point of the
    /// last successful [`Problem::eval_with_derivatives`] call (row-major n×n), e.g. the
    /// Gauss–Newton matrix of a least-squares objective. Returns `false` if not provided.
    ///
    /// When provided, the SQP uses a structured quasi-Newton matrix B = C(x) + A (C this matrix,
    /// A a damped-BFGS correction for the rest of the Lagrangian's curvature).
    fn objective_hessian(&mut self, _h: &mut [f64]) -> bool {
        false
    }
}

/// A problem that provides values only; wrap it in [`ForwardDifference`] to get a [`Problem`].
pub trait ValueProblem {
    fn num_vars(&self) -> usize;
    fn num_ineq(&self) -> usize;
    fn num_eq(&self) -> usize;
    /// Variable bounds (may be ±f64::INFINITY).
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    fn initial_point(&self, x: &mut [f64]);
    fn ineq_name(&self, i: usize) -> String {
        format!("c[{i}]")
    }
    fn eq_name(&self, j: usize) -> String {
        format!("h[{j}]")
    }
    fn var_name(&self, k: usize) -> String {
        format!("x[{k}]")
    }
    /// Values only: returns f; fills c (len num_ineq) and h (len num_eq).
    fn eval(&mut self, x: &[f64], c: &mut [f64], h: &mut [f64]) -> Result<f64, EvalError>;
}

/// Forward-difference derivatives of a [`ValueProblem`] (NW §8.1, eq. (8.1)):
/// `∂f/∂x_k ≈ (f(x + ε_k e_k) − f(x))/ε_k`, `ε_k = step·max(1, |x_k|)`.
///
/// Costs n + 1 value evaluations per derivative evaluation. The step is taken backwards
/// when the forward point would leave the variable bounds or fails to evaluate.
/// With the default step √ε ≈ 1.5e-8 the derivatives carry about 8 correct digits, so
/// do not ask the solver for KKT tolerances much tighter than 1e-6.
pub struct ForwardDifference<V: ValueProblem> {
    /// The wrapped value-only problem.
    pub inner: V,
    /// Relative step (default `f64::EPSILON.sqrt()`).
    pub step: f64,
    lower: Vec<f64>,
    upper: Vec<f64>,
    xp: Vec<f64>,
    cp: Vec<f64>,
    hp: Vec<f64>,
}

impl<V: ValueProblem> ForwardDifference<V> {
    /// Wraps `inner` with the default relative step √ε.
    pub fn new(inner: V) -> Self {
        let n = inner.num_vars();
        let mut lower = vec![f64::NEG_INFINITY; n];
        let mut upper = vec![f64::INFINITY; n];
        inner.bounds(&mut lower, &mut upper);
        let (m, p) = (inner.num_ineq(), inner.num_eq());
        ForwardDifference {
            inner,
            step: f64::EPSILON.sqrt(),
            lower,
            upper,
            xp: vec![0.0; n],
            cp: vec![0.0; m],
            hp: vec![0.0; p],
        }
    }
}

impl<V: ValueProblem> Problem for ForwardDifference<V> {
    fn num_vars(&self) -> usize {
        self.inner.num_vars()
    }
    fn num_ineq(&self) -> usize {
        self.inner.num_ineq()
    }
    fn num_eq(&self) -> usize {
        self.inner.num_eq()
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.inner.bounds(lower, upper)
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.inner.initial_point(x)
    }
    fn ineq_name(&self, i: usize) -> String {
        self.inner.ineq_name(i)
    }
    fn eq_name(&self, j: usize) -> String {
        self.inner.eq_name(j)
    }
    fn var_name(&self, k: usize) -> String {
        self.inner.var_name(k)
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], h: &mut [f64]) -> Result<f64, EvalError> {
        self.inner.eval(x, c, h)
    }
    fn eval_with_derivatives(
        &mut self,
        x: &[f64],
        c: &mut [f64],
        h: &mut [f64],
        grad: &mut [f64],
        jc: &mut [f64],
        jh: &mut [f64],
    ) -> Result<f64, EvalError> {
        let n = x.len();
        let f = self.inner.eval(x, c, h)?;
        self.xp.copy_from_slice(x);
        for k in 0..n {
            let eps = self.step * x[k].abs().max(1.0);
            // Forward unless that leaves the box; then backward.
            let mut e = if x[k] + eps <= self.upper[k] {
                eps
            } else {
                -eps
            };
            self.xp[k] = x[k] + e;
            let mut fp = self.inner.eval(&self.xp, &mut self.cp, &mut self.hp);
            if fp.is_err() && x[k] - e >= self.lower[k] {
                e = -e;
                self.xp[k] = x[k] + e;
                fp = self.inner.eval(&self.xp, &mut self.cp, &mut self.hp);
            }
            let fp = fp?;
            // Use the exact representable step.
            let e = self.xp[k] - x[k];
            self.xp[k] = x[k];
            grad[k] = (fp - f) / e;
            for (i, ci) in c.iter().enumerate() {
                jc[i * n + k] = (self.cp[i] - ci) / e;
            }
            for (j, hj) in h.iter().enumerate() {
                jh[j * n + k] = (self.hp[j] - hj) / e;
            }
        }
        Ok(f)
    }
}

/// Worst disagreement between a problem's derivatives and central differences.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DerivativeCheck {
    /// Largest `|analytic − numeric| / max(1, |numeric|)` over ∇f, J_c, J_h.
    pub max_rel_error: f64,
    /// Where it happened, e.g. `d c[3] / d x[7]`.
    pub location: String,
    /// Analytic value there.
    pub analytic: f64,
    /// Central-difference value there.
    pub numeric: f64,
}

/// Compares `eval_with_derivatives` against central differences (NW §8.1, eq. (8.5)) at `x`,
/// with relative step `step` (1e-6 is a good choice). Costs 2n + 1 evaluations.
pub fn check_derivatives<P: Problem + ?Sized>(
    p: &mut P,
    x: &[f64],
    step: f64,
) -> Result<DerivativeCheck, EvalError> {
    let (n, m, q) = (p.num_vars(), p.num_ineq(), p.num_eq());
    if x.len() != n {
        return Err(EvalError(format!(
            "check_derivatives: x has length {}, problem has {n} variables",
            x.len()
        )));
    }
    let (mut c, mut h) = (vec![0.0; m], vec![0.0; q]);
    let (mut g, mut jc, mut jh) = (vec![0.0; n], vec![0.0; m * n], vec![0.0; q * n]);
    p.eval_with_derivatives(x, &mut c, &mut h, &mut g, &mut jc, &mut jh)?;
    let (mut cp, mut hp, mut cm, mut hm) = (vec![0.0; m], vec![0.0; q], vec![0.0; m], vec![0.0; q]);
    let mut xp = x.to_vec();
    // (error, row kind 0=f 1=c 2=h, row, variable, analytic, numeric)
    let mut worst = (0.0f64, 0u8, 0usize, 0usize, 0.0f64, 0.0f64);
    let mut consider = |kind: u8, row: usize, k: usize, a: f64, num: f64| {
        let err = (a - num).abs() / num.abs().max(1.0);
        if err > worst.0 || (err.is_nan() && !worst.0.is_nan()) {
            worst = (err, kind, row, k, a, num);
        }
    };
    for k in 0..n {
        let e = step * x[k].abs().max(1.0);
        xp[k] = x[k] + e;
        let fp = p.eval(&xp, &mut cp, &mut hp)?;
        xp[k] = x[k] - e;
        let fm = p.eval(&xp, &mut cm, &mut hm)?;
        xp[k] = x[k];
        consider(0, 0, k, g[k], (fp - fm) / (2.0 * e));
        for i in 0..m {
            consider(1, i, k, jc[i * n + k], (cp[i] - cm[i]) / (2.0 * e));
        }
        for j in 0..q {
            consider(2, j, k, jh[j * n + k], (hp[j] - hm[j]) / (2.0 * e));
        }
    }
    let (err, kind, row, k, analytic, numeric) = worst;
    let row_name = match kind {
        0 => "f".to_string(),
        1 => p.ineq_name(row),
        _ => p.eq_name(row),
    };
    Ok(DerivativeCheck {
        max_rel_error: err,
        location: format!("d {row_name} / d {}", p.var_name(k)),
        analytic,
        numeric,
    })
}
