//! Status reporting of the SQP: local infeasibility, evaluation errors, limits, bad input.

use gaitlab::optim::{
    solve, EvalError, ForwardDifference, Problem, SqpSettings, SqpStatus, ValueProblem,
};

fn verbose() -> bool {
    std::env::var_os("GAITLAB_SQP_VERBOSE").is_some()
}

fn settings() -> SqpSettings {
    SqpSettings {
        verbose: verbose(),
        ..Default::default()
    }
}

/// min (x−1)² + (y−2)² s.t. x² + y² ≤ 1 and x + y ≥ 3: the disc and the half-plane are
/// disjoint. The ℓ1 violation `max(0, x²+y²−1) + max(0, 3−x−y)` is stationary at
/// x = y = 1/√2 (on the circle, where its value is 3 − √2).
struct Disjoint;

impl ValueProblem for Disjoint {
    fn num_vars(&self) -> usize {
        2
    }
    fn num_ineq(&self) -> usize {
        2
    }
    fn num_eq(&self) -> usize {
        0
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[0.0, 0.0]);
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], _h: &mut [f64]) -> Result<f64, EvalError> {
        c[0] = x[0] * x[0] + x[1] * x[1] - 1.0;
        c[1] = 3.0 - x[0] - x[1];
        Ok((x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2))
    }
}

/// Exact derivatives of [`Disjoint`].
struct DisjointExact;

impl Problem for DisjointExact {
    fn num_vars(&self) -> usize {
        2
    }
    fn num_ineq(&self) -> usize {
        2
    }
    fn num_eq(&self) -> usize {
        0
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        Disjoint.bounds(lower, upper)
    }
    fn initial_point(&self, x: &mut [f64]) {
        Disjoint.initial_point(x)
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], h: &mut [f64]) -> Result<f64, EvalError> {
        Disjoint.eval(x, c, h)
    }
    fn eval_with_derivatives(
        &mut self,
        x: &[f64],
        c: &mut [f64],
        h: &mut [f64],
        grad: &mut [f64],
        jc: &mut [f64],
        _jh: &mut [f64],
    ) -> Result<f64, EvalError> {
        grad[0] = 2.0 * (x[0] - 1.0);
        grad[1] = 2.0 * (x[1] - 2.0);
        jc.copy_from_slice(&[2.0 * x[0], 2.0 * x[1], -1.0, -1.0]);
        Disjoint.eval(x, c, h)
    }
}

#[test]
fn disjoint_constraints_are_locally_infeasible() {
    let r = solve(&mut DisjointExact, None, &settings(), &mut |_| {});
    println!(
        "{} ({}) x = {:?} after {} iterations",
        r.status, r.message, r.x, r.iterations
    );
    assert_eq!(r.status, SqpStatus::LocallyInfeasible, "{}", r.message);
    assert_ne!(r.status.exit_code(), 0);
    // It stops near the stationary point of the violation.
    let s = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (r.x[0] - s).abs() < 1e-3 && (r.x[1] - s).abs() < 1e-3,
        "x = {:?}",
        r.x
    );
    assert!(r.max_violation > 1.0);
}

#[test]
fn disjoint_constraints_with_finite_differences() {
    let mut p = ForwardDifference::new(Disjoint);
    let r = solve(&mut p, Some(&[2.0, -1.0]), &settings(), &mut |_| {});
    assert_eq!(r.status, SqpStatus::LocallyInfeasible, "{}", r.message);
}

/// min 2(x−1)² + 2(y−1)² s.t. x² + y² ≤ 4, from (−1, −1). The evaluation fails outside the
/// box |x|, |y| ≤ 1.5 ("unreachable posture"). With B₀ = I the first QP step goes to (7, 7);
/// the solver must shrink it (to α = ¼, the point (1, 1)) instead of failing.
struct Fragile {
    failures: usize,
}

impl Problem for Fragile {
    fn num_vars(&self) -> usize {
        2
    }
    fn num_ineq(&self) -> usize {
        1
    }
    fn num_eq(&self) -> usize {
        0
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[-1.0, -1.0]);
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], _h: &mut [f64]) -> Result<f64, EvalError> {
        if x[0].abs() > 1.5 || x[1].abs() > 1.5 {
            self.failures += 1;
            return Err(EvalError(format!("unreachable posture at {x:?}")));
        }
        c[0] = x[0] * x[0] + x[1] * x[1] - 4.0;
        Ok(2.0 * (x[0] - 1.0).powi(2) + 2.0 * (x[1] - 1.0).powi(2))
    }
    fn eval_with_derivatives(
        &mut self,
        x: &[f64],
        c: &mut [f64],
        h: &mut [f64],
        grad: &mut [f64],
        jc: &mut [f64],
        _jh: &mut [f64],
    ) -> Result<f64, EvalError> {
        let f = self.eval(x, c, h)?;
        grad[0] = 4.0 * (x[0] - 1.0);
        grad[1] = 4.0 * (x[1] - 1.0);
        jc.copy_from_slice(&[2.0 * x[0], 2.0 * x[1]]);
        Ok(f)
    }
}

#[test]
fn evaluation_errors_shrink_the_step() {
    let mut p = Fragile { failures: 0 };
    let r = solve(&mut p, None, &settings(), &mut |_| {});
    assert_eq!(r.status, SqpStatus::Optimal, "{}", r.message);
    assert!(p.failures >= 1, "the test should exercise the error path");
    assert!(r.f.abs() <= 1e-10, "f = {}", r.f);
    assert!((r.x[0] - 1.0).abs() < 1e-6 && (r.x[1] - 1.0).abs() < 1e-6);
}

/// Rosenbrock's function with x₁² + x₂² ≤ 2.5 and |x_i| ≤ 5; the minimiser (1, 1) is interior, f* = 0.
struct RosenbrockDisc;

impl ValueProblem for RosenbrockDisc {
    fn num_vars(&self) -> usize {
        2
    }
    fn num_ineq(&self) -> usize {
        1
    }
    fn num_eq(&self) -> usize {
        0
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(-5.0);
        upper.fill(5.0);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[-1.2, 1.0]);
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], _h: &mut [f64]) -> Result<f64, EvalError> {
        c[0] = x[0] * x[0] + x[1] * x[1] - 2.5;
        Ok(100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2))
    }
}

#[test]
fn iteration_limit_is_reported() {
    let mut p = ForwardDifference::new(RosenbrockDisc);
    let s = SqpSettings {
        max_iter: 3,
        ..settings()
    };
    let mut calls = 0;
    let r = solve(&mut p, None, &s, &mut |_| calls += 1);
    assert_eq!(r.status, SqpStatus::IterationLimit, "{}", r.message);
    assert_eq!(r.status.exit_code(), 4);
    assert_eq!(r.iterations, 3);
    assert_eq!(calls, 4, "one progress call for x0 and one per iteration");
    assert_eq!(r.log.len(), 4);
}

#[test]
fn forward_differences_reach_the_rosenbrock_minimum() {
    let mut p = ForwardDifference::new(RosenbrockDisc);
    let r = solve(&mut p, None, &settings(), &mut |_| {});
    assert_eq!(r.status, SqpStatus::Optimal, "{}", r.message);
    assert!(r.f < 1e-8, "f = {}", r.f);
}

#[test]
fn evaluation_limit_is_reported() {
    let mut p = ForwardDifference::new(RosenbrockDisc);
    let s = SqpSettings {
        max_evals: 5,
        ..settings()
    };
    let r = solve(&mut p, None, &s, &mut |_| {});
    assert_eq!(r.status, SqpStatus::IterationLimit, "{}", r.message);
}

#[test]
fn time_limit_is_reported() {
    let mut p = ForwardDifference::new(RosenbrockDisc);
    let s = SqpSettings {
        time_limit: 0.0,
        ..settings()
    };
    let r = solve(&mut p, None, &s, &mut |_| {});
    assert_eq!(r.status, SqpStatus::TimeLimit, "{}", r.message);
    assert_eq!(r.status.exit_code(), 5);
}

/// NaN in c at x₀.
struct NanAtStart;

impl ValueProblem for NanAtStart {
    fn num_vars(&self) -> usize {
        1
    }
    fn num_ineq(&self) -> usize {
        1
    }
    fn num_eq(&self) -> usize {
        0
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = f64::NEG_INFINITY;
        upper[0] = f64::INFINITY;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = -1.0;
    }
    fn ineq_name(&self, _i: usize) -> String {
        "sqrt row".into()
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], _h: &mut [f64]) -> Result<f64, EvalError> {
        c[0] = x[0].sqrt() - 1.0;
        Ok(x[0] * x[0])
    }
}

#[test]
fn nan_at_x0_is_a_numerical_failure() {
    let mut p = ForwardDifference::new(NanAtStart);
    let r = solve(&mut p, None, &settings(), &mut |_| {});
    assert_eq!(r.status, SqpStatus::NumericalFailure);
    assert_eq!(r.status.exit_code(), 6);
    assert!(r.message.contains("sqrt row"), "{}", r.message);
}

#[test]
fn wrong_x0_length_is_a_numerical_failure() {
    let mut p = ForwardDifference::new(NanAtStart);
    let r = solve(&mut p, Some(&[1.0, 2.0]), &settings(), &mut |_| {});
    assert_eq!(r.status, SqpStatus::NumericalFailure);
}

#[test]
fn statuses_have_distinct_exit_codes_and_names() {
    let all = [
        SqpStatus::Optimal,
        SqpStatus::LocallyInfeasible,
        SqpStatus::IterationLimit,
        SqpStatus::TimeLimit,
        SqpStatus::NumericalFailure,
    ];
    for (i, a) in all.iter().enumerate() {
        for b in &all[i + 1..] {
            assert_ne!(a.exit_code(), b.exit_code());
            assert_ne!(a.to_string(), b.to_string());
        }
    }
    assert_eq!(SqpStatus::Optimal.exit_code(), 0);
    let json = serde_json::to_string(&SqpStatus::LocallyInfeasible).unwrap();
    assert_eq!(json, "\"LocallyInfeasible\"");
}

/// Row screening must not change the answer on a gait-sized problem (43 × 400).
#[test]
fn screening_keeps_the_optimum_of_the_dense_problem() {
    use gaitlab::optim::check_derivatives;
    use gaitlab::optim::synthetic::DenseNonconvex;
    let mut p = DenseNonconvex::new(43, 400, 1);
    let x = vec![0.3; 43];
    let chk = check_derivatives(&mut p, &x, 1e-6).unwrap();
    assert!(chk.max_rel_error < 1e-6, "{chk:?}");
    let screened = solve(&mut p, None, &settings(), &mut |_| {});
    let full = solve(
        &mut p,
        None,
        &SqpSettings {
            screen_margin: f64::INFINITY,
            ..settings()
        },
        &mut |_| {},
    );
    let rows = |r: &gaitlab::optim::SqpResult| r.log.iter().map(|l| l.qp_rows).max().unwrap_or(0);
    println!(
        "screened: f = {:.10} in {} it, {:.1} ms, max {} QP rows; full: f = {:.10} in {} it, {:.1} ms, {} rows",
        screened.f,
        screened.iterations,
        1e3 * screened.seconds,
        rows(&screened),
        full.f,
        full.iterations,
        1e3 * full.seconds,
        rows(&full)
    );
    assert_eq!(screened.status, SqpStatus::Optimal, "{}", screened.message);
    assert_eq!(full.status, SqpStatus::Optimal, "{}", full.message);
    assert!((screened.f - full.f).abs() <= 1e-6 * full.f.abs().max(1.0));
    assert!(screened.max_violation <= 1e-6);
    assert!(rows(&screened) < 400);
}

/// One-variable problem from closures: min f(x) s.t. c(x) ≤ 0, h(x) = 0 (at most one row each).
struct Scalar {
    f: fn(f64) -> (f64, f64),
    c: Option<fn(f64) -> (f64, f64)>,
    h: Option<fn(f64) -> (f64, f64)>,
    lo: f64,
    hi: f64,
    x0: f64,
}

impl Problem for Scalar {
    fn num_vars(&self) -> usize {
        1
    }
    fn num_ineq(&self) -> usize {
        self.c.is_some() as usize
    }
    fn num_eq(&self) -> usize {
        self.h.is_some() as usize
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = self.lo;
        upper[0] = self.hi;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = self.x0;
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], h: &mut [f64]) -> Result<f64, EvalError> {
        let (mut g, mut jc, mut jh) = ([0.0], [0.0], [0.0]);
        self.eval_with_derivatives(x, c, h, &mut g, &mut jc[..c.len()], &mut jh[..h.len()])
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
        if let Some(cf) = self.c {
            (c[0], jc[0]) = cf(x[0]);
        }
        if let Some(hf) = self.h {
            (h[0], jh[0]) = hf(x[0]);
        }
        let (f, g) = (self.f)(x[0]);
        grad[0] = g;
        Ok(f)
    }
}

/// min (x − ½)² s.t. x² ≥ 1 from x₀ = 0: the linearisation `1 − 0·d ≤ 0` is inconsistent,
/// so the first step must come from the elastic QP; the nearest local minimiser is x = 1.
#[test]
fn elastic_mode_recovers_from_an_inconsistent_linearisation() {
    let mut p = Scalar {
        f: |x| ((x - 0.5).powi(2), 2.0 * (x - 0.5)),
        c: Some(|x| (1.0 - x * x, -2.0 * x)),
        h: None,
        lo: -3.0,
        hi: 3.0,
        x0: 0.0,
    };
    let r = solve(&mut p, None, &settings(), &mut |_| {});
    assert_eq!(r.status, SqpStatus::Optimal, "{}", r.message);
    assert!((r.f - 0.25).abs() <= 1e-8, "f = {}", r.f);
    assert!((r.x[0] - 1.0).abs() <= 1e-6);
    // Stationarity 2(x − ½) − 2λx = 0 at x = 1 gives λ = ½.
    assert!(
        (r.lambda_ineq[0] - 0.5).abs() <= 1e-5,
        "λ = {}",
        r.lambda_ineq[0]
    );
}

/// x² + 1 = 0 has no real solution; |x² + 1| is stationary at x = 0.
#[test]
fn impossible_equality_is_locally_infeasible() {
    let mut p = Scalar {
        f: |x| (x, 1.0),
        c: None,
        h: Some(|x| (x * x + 1.0, 2.0 * x)),
        lo: -10.0,
        hi: 10.0,
        x0: 1.0,
    };
    let r = solve(&mut p, None, &settings(), &mut |_| {});
    println!(
        "{} ({}) x = {:?} in {} iterations",
        r.status, r.message, r.x, r.iterations
    );
    assert_eq!(r.status, SqpStatus::LocallyInfeasible, "{}", r.message);
    assert!(r.x[0].abs() < 1e-3);
}

/// `SqpSettings::validate` names the bad field; the defaults and the settings used by the
/// planner, the sweep and these tests (time limit 0, no screening) are valid.
#[test]
fn settings_validation_names_the_field() {
    use gaitlab::plan::PlanRequest;
    let ok = [
        SqpSettings::default(),
        PlanRequest::default().sqp,
        SqpSettings {
            time_limit: 0.0,
            screen_margin: f64::INFINITY,
            max_iter: 1,
            max_evals: 1,
            elastic_penalty_max: 10.0,
            ..SqpSettings::default()
        },
    ];
    for s in &ok {
        assert_eq!(s.validate(), Ok(()), "{s:?}");
    }
    type Edit = fn(&mut SqpSettings);
    let bad: [(&str, Edit); 16] = [
        ("tol_stationarity", |s| s.tol_stationarity = -1e-6),
        ("tol_feasibility", |s| s.tol_feasibility = f64::NAN),
        ("tol_complementarity", |s| {
            s.tol_complementarity = f64::INFINITY
        }),
        ("max_iter", |s| s.max_iter = 0),
        ("max_evals", |s| s.max_evals = 0),
        ("qp_max_iter", |s| s.qp_max_iter = 0),
        ("time_limit", |s| s.time_limit = -1.0),
        ("time_limit", |s| s.time_limit = f64::NAN),
        ("screen_margin", |s| s.screen_margin = -0.5),
        ("trust_radius", |s| s.trust_radius = f64::INFINITY),
        ("trust_radius", |s| s.trust_radius = 0.0),
        ("elastic_penalty_init", |s| s.elastic_penalty_init = 0.0),
        ("elastic_penalty_init", |s| {
            s.elastic_penalty_init = f64::NAN
        }),
        ("elastic_penalty_max", |s| s.elastic_penalty_max = 1.0),
        ("elastic_penalty_max", |s| {
            s.elastic_penalty_max = f64::INFINITY
        }),
        ("elastic_penalty_max", |s| s.elastic_penalty_max = f64::NAN),
    ];
    for (field, edit) in bad {
        let mut s = SqpSettings::default();
        edit(&mut s);
        let e = s.validate().expect_err(field);
        assert_eq!(e.field, field, "{e}");
        let text = e.to_string();
        assert!(text.contains(field), "{text}");
    }
}

/// An invalid setting ends `solve` before any evaluation, with a message naming the field.
#[test]
fn invalid_settings_are_reported_without_evaluating() {
    let s = SqpSettings {
        elastic_penalty_max: 1.0,
        ..settings()
    };
    let mut calls = 0;
    let r = solve(&mut DisjointExact, None, &s, &mut |_| calls += 1);
    assert_eq!(r.status, SqpStatus::NumericalFailure);
    assert!(r.message.contains("elastic_penalty_max"), "{}", r.message);
    assert_eq!(
        (
            r.evaluations,
            r.derivative_evaluations,
            r.qp_solves,
            r.iterations
        ),
        (0, 0, 0, 0)
    );
    assert_eq!(calls, 0);
    assert!(r.log.is_empty());
    assert!(r.max_violation.is_nan());
}
