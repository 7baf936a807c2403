//! Hock–Schittkowski test problems (W. Hock, K. Schittkowski, "Test Examples for Nonlinear
//! Programming Codes", LNEMS 187, Springer 1981), written from their published definitions
//! with exact analytic derivatives. Each test checks the derivatives against central
//! differences at x₀, then requires the SQP to reach the published optimum f*:
//! `|f − f*| ≤ tol·max(1, |f*|)` and `max violation ≤ 1e-6`.
//!
//! H&S state inequalities as g(x) ≥ 0; here they are written as c = −g ≤ 0.

use gaitlab::optim::{
    check_derivatives, solve, EvalError, Problem, SqpResult, SqpSettings, SqpStatus,
};

const INF: f64 = f64::INFINITY;

type Fun = fn(&[f64]) -> f64;
type VecFun = fn(&[f64], &mut [f64]);

/// A test problem given by plain functions. Jacobians are row-major and zeroed before the call.
struct Hs {
    name: &'static str,
    n: usize,
    m: usize,
    q: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
    x0: Vec<f64>,
    f: Fun,
    grad: VecFun,
    c: VecFun,
    jc: VecFun,
    h: VecFun,
    jh: VecFun,
}

fn none(_: &[f64], _: &mut [f64]) {}

impl Problem for Hs {
    fn num_vars(&self) -> usize {
        self.n
    }
    fn num_ineq(&self) -> usize {
        self.m
    }
    fn num_eq(&self) -> usize {
        self.q
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.lo);
        upper.copy_from_slice(&self.hi);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x0);
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], h: &mut [f64]) -> Result<f64, EvalError> {
        (self.c)(x, c);
        (self.h)(x, h);
        Ok((self.f)(x))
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
        jc.iter_mut().for_each(|v| *v = 0.0);
        jh.iter_mut().for_each(|v| *v = 0.0);
        (self.grad)(x, grad);
        (self.jc)(x, jc);
        (self.jh)(x, jh);
        self.eval(x, c, h)
    }
}

/// `GAITLAB_SQP_VERBOSE=1` prints the iteration logs.
fn verbose() -> bool {
    std::env::var_os("GAITLAB_SQP_VERBOSE").is_some()
}

/// Checks derivatives, solves, prints a table row, asserts the published optimum.
fn run(mut p: Hs, f_star: f64, tol: f64) -> SqpResult {
    let x0 = p.x0.clone();
    let chk = check_derivatives(&mut p, &x0, 1e-6).expect("evaluation at x0");
    assert!(
        chk.max_rel_error < 1e-5,
        "{}: derivative error {:?}",
        p.name,
        chk
    );
    let settings = SqpSettings {
        verbose: verbose(),
        ..Default::default()
    };
    let r = solve(&mut p, None, &settings, &mut |_| {});
    let err = (r.f - f_star).abs() / f_star.abs().max(1.0);
    println!(
        "| {} | {:.10} | {:.10} | {:.1e} | {} | {} | {} | {} | {:.2} ms | {} |",
        p.name,
        r.f,
        f_star,
        err,
        r.iterations,
        r.evaluations,
        r.derivative_evaluations,
        r.qp_solves,
        1e3 * r.seconds,
        r.status
    );
    assert_eq!(
        r.status,
        SqpStatus::Optimal,
        "{}: {} ({})",
        p.name,
        r.status,
        r.message
    );
    assert!(
        err <= tol,
        "{}: f = {} vs f* = {f_star} (rel err {err:.2e})",
        p.name,
        r.f
    );
    assert!(
        r.max_violation <= 1e-6,
        "{}: violation {}",
        p.name,
        r.max_violation
    );
    r
}

// ---------------------------------------------------------------------------------------
// HS013: min (x1−2)² + x2²  s.t. (1−x1)³ − x2 ≥ 0, x ≥ 0. x₀ = (−2, −2), f* = 1 at (1, 0).
// x* is a cusp where LICQ (and MFCQ) fails: no KKT multipliers exist, so the KKT test can
// never be met: the run ends on the iteration limit or, once the QP's multiplier
// λ = 2/(3(1−x1)²) passes 10⁶ and its step is no longer a descent direction of the merit, on
// a numerical failure (which of the two depends on rounding in the QP solutions: with every
// QP sent to Clarabel it is the limit after 400 iterations at x1 = 1.0003, with the steps
// certified on the active set a failure after 21 at x1 = 0.9994). The linearisation of the
// cusp gives only linear convergence (rate 2/3) from the feasible side; once x1 ≈ 1 an ℓ1
// penalty weight μ makes the merit's minimiser sit at x1 = 1 + δ with 3μδ² = 2 (f = 1 − 2δ),
// and with μ ≈ |λ| growing as 1/(1−x1)² the iterates stay within |x1 − 1| ≲ 1e-3 while the
// violation stays ≤ 1e-10. Hence the tolerance 1e-3 on x1 (2e-3 on f, f = (x1 − 2)² near
// x1 = 1), the violation bound 1e-6 as for the others, and no claim of optimality.
fn hs013() -> Hs {
    Hs {
        name: "HS013",
        n: 2,
        m: 1,
        q: 0,
        lo: vec![0.0, 0.0],
        hi: vec![INF, INF],
        x0: vec![-2.0, -2.0],
        f: |x| (x[0] - 2.0).powi(2) + x[1] * x[1],
        grad: |x, g| {
            g[0] = 2.0 * (x[0] - 2.0);
            g[1] = 2.0 * x[1];
        },
        c: |x, c| c[0] = x[1] - (1.0 - x[0]).powi(3),
        jc: |x, j| {
            j[0] = 3.0 * (1.0 - x[0]).powi(2);
            j[1] = 1.0;
        },
        h: none,
        jh: none,
    }
}

#[test]
fn hs013_cusp() {
    let mut p = hs013();
    let x0 = p.x0.clone();
    // x0 lies outside the bounds (the solver clamps it); check derivatives at the clamped start.
    let chk = check_derivatives(&mut p, &[0.0, 0.0], 1e-6).unwrap();
    assert!(chk.max_rel_error < 1e-5, "{chk:?}");
    let settings = SqpSettings {
        verbose: verbose(),
        ..Default::default()
    };
    let r = solve(&mut p, Some(&x0), &settings, &mut |_| {});
    let err = (r.f - 1.0).abs();
    println!(
        "| HS013 | {:.10} | 1.0 | {:.1e} | {} | {} | {} | {} | {:.2} ms | {} |",
        r.f,
        err,
        r.iterations,
        r.evaluations,
        r.derivative_evaluations,
        r.qp_solves,
        1e3 * r.seconds,
        r.status,
    );
    let ends = [
        SqpStatus::Optimal,
        SqpStatus::IterationLimit,
        SqpStatus::NumericalFailure,
    ];
    assert!(ends.contains(&r.status), "{}: {}", r.status, r.message);
    assert!(r.max_violation <= 1e-6, "violation {}", r.max_violation);
    let (dx1, x2) = ((r.x[0] - 1.0).abs(), r.x[1]);
    assert!(
        dx1 <= 1e-3 && x2.abs() <= 1e-6,
        "x = {:?}, f = {} ({}: {})",
        r.x,
        r.f,
        r.status,
        r.message
    );
}

// HS035: convex QP. f* = 1/9 at (4/3, 7/9, 4/9).
#[test]
fn hs035() {
    run(
        Hs {
            name: "HS035",
            n: 3,
            m: 1,
            q: 0,
            lo: vec![0.0; 3],
            hi: vec![INF; 3],
            x0: vec![0.5; 3],
            f: |x| {
                9.0 - 8.0 * x[0] - 6.0 * x[1] - 4.0 * x[2]
                    + 2.0 * x[0] * x[0]
                    + 2.0 * x[1] * x[1]
                    + x[2] * x[2]
                    + 2.0 * x[0] * x[1]
                    + 2.0 * x[0] * x[2]
            },
            grad: |x, g| {
                g[0] = -8.0 + 4.0 * x[0] + 2.0 * x[1] + 2.0 * x[2];
                g[1] = -6.0 + 4.0 * x[1] + 2.0 * x[0];
                g[2] = -4.0 + 2.0 * x[2] + 2.0 * x[0];
            },
            c: |x, c| c[0] = x[0] + x[1] + 2.0 * x[2] - 3.0,
            jc: |_, j| {
                j[0] = 1.0;
                j[1] = 1.0;
                j[2] = 2.0;
            },
            h: none,
            jh: none,
        },
        1.0 / 9.0,
        1e-6,
    );
}

// HS043 (Rosen–Suzuki). f* = −44 at (0, 1, 2, −1).
#[test]
fn hs043() {
    run(
        Hs {
            name: "HS043",
            n: 4,
            m: 3,
            q: 0,
            lo: vec![-INF; 4],
            hi: vec![INF; 4],
            x0: vec![0.0; 4],
            f: |x| {
                x[0] * x[0] + x[1] * x[1] + 2.0 * x[2] * x[2] + x[3] * x[3]
                    - 5.0 * x[0]
                    - 5.0 * x[1]
                    - 21.0 * x[2]
                    + 7.0 * x[3]
            },
            grad: |x, g| {
                g[0] = 2.0 * x[0] - 5.0;
                g[1] = 2.0 * x[1] - 5.0;
                g[2] = 4.0 * x[2] - 21.0;
                g[3] = 2.0 * x[3] + 7.0;
            },
            c: |x, c| {
                let s: f64 = x.iter().map(|v| v * v).sum();
                c[0] = s + x[0] - x[1] + x[2] - x[3] - 8.0;
                c[1] = x[0] * x[0] + 2.0 * x[1] * x[1] + x[2] * x[2] + 2.0 * x[3] * x[3]
                    - x[0]
                    - x[3]
                    - 10.0;
                c[2] =
                    2.0 * x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + 2.0 * x[0] - x[1] - x[3] - 5.0;
            },
            jc: |x, j| {
                j[..4].copy_from_slice(&[
                    2.0 * x[0] + 1.0,
                    2.0 * x[1] - 1.0,
                    2.0 * x[2] + 1.0,
                    2.0 * x[3] - 1.0,
                ]);
                j[4..8].copy_from_slice(&[
                    2.0 * x[0] - 1.0,
                    4.0 * x[1],
                    2.0 * x[2],
                    4.0 * x[3] - 1.0,
                ]);
                j[8..12].copy_from_slice(&[4.0 * x[0] + 2.0, 2.0 * x[1] - 1.0, 2.0 * x[2], -1.0]);
            },
            h: none,
            jh: none,
        },
        -44.0,
        1e-6,
    );
}

fn hs071() -> Hs {
    Hs {
        name: "HS071",
        n: 4,
        m: 1,
        q: 1,
        lo: vec![1.0; 4],
        hi: vec![5.0; 4],
        x0: vec![1.0, 5.0, 5.0, 1.0],
        f: |x| x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
        grad: |x, g| {
            g[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
            g[1] = x[0] * x[3];
            g[2] = x[0] * x[3] + 1.0;
            g[3] = x[0] * (x[0] + x[1] + x[2]);
        },
        c: |x, c| c[0] = 25.0 - x[0] * x[1] * x[2] * x[3],
        jc: |x, j| {
            j[0] = -x[1] * x[2] * x[3];
            j[1] = -x[0] * x[2] * x[3];
            j[2] = -x[0] * x[1] * x[3];
            j[3] = -x[0] * x[1] * x[2];
        },
        h: |x, h| h[0] = x.iter().map(|v| v * v).sum::<f64>() - 40.0,
        jh: |x, j| {
            for k in 0..4 {
                j[k] = 2.0 * x[k];
            }
        },
    }
}

// HS071: f* = 17.0140173 at (1, 4.743, 3.821, 1.379).
#[test]
fn hs071_test() {
    run(hs071(), 17.0140173, 1e-6);
}

// HS076: convex QP with linear constraints. f* = −4.681818181 at (3/11, 23/11, 0, 6/11).
#[test]
fn hs076() {
    run(
        Hs {
            name: "HS076",
            n: 4,
            m: 3,
            q: 0,
            lo: vec![0.0; 4],
            hi: vec![INF; 4],
            x0: vec![0.5; 4],
            f: |x| {
                x[0] * x[0] + 0.5 * x[1] * x[1] + x[2] * x[2] + 0.5 * x[3] * x[3] - x[0] * x[2]
                    + x[2] * x[3]
                    - x[0]
                    - 3.0 * x[1]
                    + x[2]
                    - x[3]
            },
            grad: |x, g| {
                g[0] = 2.0 * x[0] - x[2] - 1.0;
                g[1] = x[1] - 3.0;
                g[2] = 2.0 * x[2] - x[0] + x[3] + 1.0;
                g[3] = x[3] + x[2] - 1.0;
            },
            c: |x, c| {
                c[0] = x[0] + 2.0 * x[1] + x[2] + x[3] - 5.0;
                c[1] = 3.0 * x[0] + x[1] + 2.0 * x[2] - x[3] - 4.0;
                c[2] = 1.5 - x[1] - 4.0 * x[2];
            },
            jc: |_, j| {
                j.copy_from_slice(&[
                    1.0, 2.0, 1.0, 1.0, //
                    3.0, 1.0, 2.0, -1.0, //
                    0.0, -1.0, -4.0, 0.0,
                ]);
            },
            h: none,
            jh: none,
        },
        -4.681818181,
        1e-6,
    );
}

// HS100: f* = 680.6300573.
#[test]
fn hs100() {
    run(
        Hs {
            name: "HS100",
            n: 7,
            m: 4,
            q: 0,
            lo: vec![-INF; 7],
            hi: vec![INF; 7],
            x0: vec![1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0],
            f: |x| {
                (x[0] - 10.0).powi(2)
                    + 5.0 * (x[1] - 12.0).powi(2)
                    + x[2].powi(4)
                    + 3.0 * (x[3] - 11.0).powi(2)
                    + 10.0 * x[4].powi(6)
                    + 7.0 * x[5] * x[5]
                    + x[6].powi(4)
                    - 4.0 * x[5] * x[6]
                    - 10.0 * x[5]
                    - 8.0 * x[6]
            },
            grad: |x, g| {
                g[0] = 2.0 * (x[0] - 10.0);
                g[1] = 10.0 * (x[1] - 12.0);
                g[2] = 4.0 * x[2].powi(3);
                g[3] = 6.0 * (x[3] - 11.0);
                g[4] = 60.0 * x[4].powi(5);
                g[5] = 14.0 * x[5] - 4.0 * x[6] - 10.0;
                g[6] = 4.0 * x[6].powi(3) - 4.0 * x[5] - 8.0;
            },
            c: |x, c| {
                c[0] =
                    2.0 * x[0] * x[0] + 3.0 * x[1].powi(4) + x[2] + 4.0 * x[3] * x[3] + 5.0 * x[4]
                        - 127.0;
                c[1] = 7.0 * x[0] + 3.0 * x[1] + 10.0 * x[2] * x[2] + x[3] - x[4] - 282.0;
                c[2] = 23.0 * x[0] + x[1] * x[1] + 6.0 * x[5] * x[5] - 8.0 * x[6] - 196.0;
                c[3] = 4.0 * x[0] * x[0] + x[1] * x[1] - 3.0 * x[0] * x[1]
                    + 2.0 * x[2] * x[2]
                    + 5.0 * x[5]
                    - 11.0 * x[6];
            },
            jc: |x, j| {
                let n = 7;
                j[0] = 4.0 * x[0];
                j[1] = 12.0 * x[1].powi(3);
                j[2] = 1.0;
                j[3] = 8.0 * x[3];
                j[4] = 5.0;
                j[n] = 7.0;
                j[n + 1] = 3.0;
                j[n + 2] = 20.0 * x[2];
                j[n + 3] = 1.0;
                j[n + 4] = -1.0;
                j[2 * n] = 23.0;
                j[2 * n + 1] = 2.0 * x[1];
                j[2 * n + 5] = 12.0 * x[5];
                j[2 * n + 6] = -8.0;
                j[3 * n] = 8.0 * x[0] - 3.0 * x[1];
                j[3 * n + 1] = 2.0 * x[1] - 3.0 * x[0];
                j[3 * n + 2] = 4.0 * x[2];
                j[3 * n + 5] = 5.0;
                j[3 * n + 6] = -11.0;
            },
            h: none,
            jh: none,
        },
        680.6300573,
        1e-6,
    );
}

// HS106: heat-exchanger design, badly scaled (x up to 1e4, rows up to 1e7).
// f* = 7049.24776 (the accurate optimum; H&S printed 7049.330923, 1.2e-5 higher).
// Constants as printed by H&S: 833.33252, 83333.333. Tolerance 1e-4.
#[test]
fn hs106() {
    run(
        Hs {
            name: "HS106",
            n: 8,
            m: 6,
            q: 0,
            lo: vec![100.0, 1000.0, 1000.0, 10.0, 10.0, 10.0, 10.0, 10.0],
            hi: vec![
                10000.0, 10000.0, 10000.0, 1000.0, 1000.0, 1000.0, 1000.0, 1000.0,
            ],
            x0: vec![5000.0, 5000.0, 5000.0, 200.0, 350.0, 150.0, 225.0, 425.0],
            f: |x| x[0] + x[1] + x[2],
            grad: |_, g| {
                g.iter_mut().for_each(|v| *v = 0.0);
                g[0] = 1.0;
                g[1] = 1.0;
                g[2] = 1.0;
            },
            c: |x, c| {
                c[0] = 0.0025 * (x[3] + x[5]) - 1.0;
                c[1] = 0.0025 * (x[4] + x[6] - x[3]) - 1.0;
                c[2] = 0.01 * (x[7] - x[4]) - 1.0;
                c[3] = -(x[0] * x[5] - 833.33252 * x[3] - 100.0 * x[0] + 83333.333);
                c[4] = -(x[1] * x[6] - 1250.0 * x[4] - x[1] * x[3] + 1250.0 * x[3]);
                c[5] = -(x[2] * x[7] - 1250000.0 - x[2] * x[4] + 2500.0 * x[4]);
            },
            jc: |x, j| {
                let n = 8;
                j[3] = 0.0025;
                j[5] = 0.0025;
                j[n + 3] = -0.0025;
                j[n + 4] = 0.0025;
                j[n + 6] = 0.0025;
                j[2 * n + 4] = -0.01;
                j[2 * n + 7] = 0.01;
                j[3 * n] = -(x[5] - 100.0);
                j[3 * n + 3] = 833.33252;
                j[3 * n + 5] = -x[0];
                j[4 * n + 1] = -(x[6] - x[3]);
                j[4 * n + 3] = x[1] - 1250.0;
                j[4 * n + 4] = 1250.0;
                j[4 * n + 6] = -x[1];
                j[5 * n + 2] = -(x[7] - x[4]);
                j[5 * n + 4] = x[2] - 2500.0;
                j[5 * n + 7] = -x[2];
            },
            h: none,
            jh: none,
        },
        7049.24776,
        1e-4,
    );
}

// HS113 (Wong No. 2): f* = 24.3062091.
#[test]
fn hs113() {
    run(
        Hs {
            name: "HS113",
            n: 10,
            m: 8,
            q: 0,
            lo: vec![-INF; 10],
            hi: vec![INF; 10],
            x0: vec![2.0, 3.0, 5.0, 5.0, 1.0, 2.0, 7.0, 3.0, 6.0, 10.0],
            f: |x| {
                x[0] * x[0] + x[1] * x[1] + x[0] * x[1] - 14.0 * x[0] - 16.0 * x[1]
                    + (x[2] - 10.0).powi(2)
                    + 4.0 * (x[3] - 5.0).powi(2)
                    + (x[4] - 3.0).powi(2)
                    + 2.0 * (x[5] - 1.0).powi(2)
                    + 5.0 * x[6] * x[6]
                    + 7.0 * (x[7] - 11.0).powi(2)
                    + 2.0 * (x[8] - 10.0).powi(2)
                    + (x[9] - 7.0).powi(2)
                    + 45.0
            },
            grad: |x, g| {
                g[0] = 2.0 * x[0] + x[1] - 14.0;
                g[1] = 2.0 * x[1] + x[0] - 16.0;
                g[2] = 2.0 * (x[2] - 10.0);
                g[3] = 8.0 * (x[3] - 5.0);
                g[4] = 2.0 * (x[4] - 3.0);
                g[5] = 4.0 * (x[5] - 1.0);
                g[6] = 10.0 * x[6];
                g[7] = 14.0 * (x[7] - 11.0);
                g[8] = 4.0 * (x[8] - 10.0);
                g[9] = 2.0 * (x[9] - 7.0);
            },
            c: |x, c| {
                c[0] = 4.0 * x[0] + 5.0 * x[1] - 3.0 * x[6] + 9.0 * x[7] - 105.0;
                c[1] = 10.0 * x[0] - 8.0 * x[1] - 17.0 * x[6] + 2.0 * x[7];
                c[2] = -8.0 * x[0] + 2.0 * x[1] + 5.0 * x[8] - 2.0 * x[9] - 12.0;
                c[3] = 3.0 * (x[0] - 2.0).powi(2) + 4.0 * (x[1] - 3.0).powi(2) + 2.0 * x[2] * x[2]
                    - 7.0 * x[3]
                    - 120.0;
                c[4] = 5.0 * x[0] * x[0] + 8.0 * x[1] + (x[2] - 6.0).powi(2) - 2.0 * x[3] - 40.0;
                c[5] = 0.5 * (x[0] - 8.0).powi(2) + 2.0 * (x[1] - 4.0).powi(2) + 3.0 * x[4] * x[4]
                    - x[5]
                    - 30.0;
                c[6] = x[0] * x[0] + 2.0 * (x[1] - 2.0).powi(2) - 2.0 * x[0] * x[1] + 14.0 * x[4]
                    - 6.0 * x[5];
                c[7] = -3.0 * x[0] + 6.0 * x[1] + 12.0 * (x[8] - 8.0).powi(2) - 7.0 * x[9];
            },
            jc: |x, j| {
                let n = 10;
                let mut s = |i: usize, k: usize, v: f64| j[i * n + k] = v;
                s(0, 0, 4.0);
                s(0, 1, 5.0);
                s(0, 6, -3.0);
                s(0, 7, 9.0);
                s(1, 0, 10.0);
                s(1, 1, -8.0);
                s(1, 6, -17.0);
                s(1, 7, 2.0);
                s(2, 0, -8.0);
                s(2, 1, 2.0);
                s(2, 8, 5.0);
                s(2, 9, -2.0);
                s(3, 0, 6.0 * (x[0] - 2.0));
                s(3, 1, 8.0 * (x[1] - 3.0));
                s(3, 2, 4.0 * x[2]);
                s(3, 3, -7.0);
                s(4, 0, 10.0 * x[0]);
                s(4, 1, 8.0);
                s(4, 2, 2.0 * (x[2] - 6.0));
                s(4, 3, -2.0);
                s(5, 0, x[0] - 8.0);
                s(5, 1, 4.0 * (x[1] - 4.0));
                s(5, 4, 6.0 * x[4]);
                s(5, 5, -1.0);
                s(6, 0, 2.0 * x[0] - 2.0 * x[1]);
                s(6, 1, 4.0 * (x[1] - 2.0) - 2.0 * x[0]);
                s(6, 4, 14.0);
                s(6, 5, -6.0);
                s(7, 0, -3.0);
                s(7, 1, 6.0);
                s(7, 8, 24.0 * (x[8] - 8.0));
                s(7, 9, -7.0);
            },
            h: none,
            jh: none,
        },
        24.3062091,
        1e-6,
    );
}

// HS116: 3-stage membrane separation, badly scaled. f* = 97.588409 as in the notes' table
// (casadi's transcription). The SQP finds 97.5875096, feasible to 1e-6 and 9e-6 lower, which
// is the value printed by H&S (1981) for this problem. Tolerance 1e-4.
const A116: f64 = 0.002;
const B116: f64 = 1.262626;
const C116: f64 = 1.231059;
const D116: f64 = 0.03475;
const E116: f64 = 0.975;
const F116: f64 = 0.00975;

/// The 15 rows of HS116 in H&S form g(x) ≥ 0 (0-based variables).
fn hs116_g(x: &[f64], g: &mut [f64]) {
    let (a, b, c, d, e, f) = (A116, B116, C116, D116, E116, F116);
    g[0] = x[2] - x[1];
    g[1] = x[1] - x[0];
    g[2] = 1.0 - a * x[6] + a * x[7];
    g[3] = x[10] + x[11] + x[12] - 50.0;
    g[4] = x[12] - b * x[9] + c * x[2] * x[9];
    g[5] = x[4] - d * x[1] - e * x[1] * x[4] + f * x[1] * x[1];
    g[6] = x[5] - d * x[2] - e * x[2] * x[5] + f * x[2] * x[2];
    g[7] = x[3] - d * x[0] - e * x[0] * x[3] + f * x[0] * x[0];
    g[8] = x[11] - b * x[8] + c * x[1] * x[8];
    g[9] = x[10] - b * x[7] + c * x[0] * x[7];
    g[10] = x[4] * x[6] - x[0] * x[7] - x[3] * x[6] + x[3] * x[7];
    g[11] = 1.0 - a * (x[1] * x[8] + x[4] * x[7] - x[0] * x[7] - x[5] * x[8]) - x[4] - x[5];
    g[12] = x[1] * x[8] - x[2] * x[9] - x[5] * x[8] - 500.0 * x[1] + 500.0 * x[5] + x[1] * x[9];
    g[13] = x[1] - 0.9 - a * (x[1] * x[9] - x[2] * x[9]);
    g[14] = 250.0 - x[10] - x[11] - x[12];
}

/// Jacobian of [`hs116_g`], row-major 15×13 (pre-zeroed).
fn hs116_jg(x: &[f64], j: &mut [f64]) {
    let (a, b, c, d, e, f) = (A116, B116, C116, D116, E116, F116);
    let n = 13;
    let mut s = |i: usize, k: usize, v: f64| j[i * n + k] += v;
    s(0, 2, 1.0);
    s(0, 1, -1.0);
    s(1, 1, 1.0);
    s(1, 0, -1.0);
    s(2, 6, -a);
    s(2, 7, a);
    s(3, 10, 1.0);
    s(3, 11, 1.0);
    s(3, 12, 1.0);
    s(4, 12, 1.0);
    s(4, 9, -b + c * x[2]);
    s(4, 2, c * x[9]);
    s(5, 4, 1.0 - e * x[1]);
    s(5, 1, -d - e * x[4] + 2.0 * f * x[1]);
    s(6, 5, 1.0 - e * x[2]);
    s(6, 2, -d - e * x[5] + 2.0 * f * x[2]);
    s(7, 3, 1.0 - e * x[0]);
    s(7, 0, -d - e * x[3] + 2.0 * f * x[0]);
    s(8, 11, 1.0);
    s(8, 8, -b + c * x[1]);
    s(8, 1, c * x[8]);
    s(9, 10, 1.0);
    s(9, 7, -b + c * x[0]);
    s(9, 0, c * x[7]);
    s(10, 4, x[6]);
    s(10, 6, x[4] - x[3]);
    s(10, 0, -x[7]);
    s(10, 7, -x[0] + x[3]);
    s(10, 3, -x[6] + x[7]);
    s(11, 1, -a * x[8]);
    s(11, 8, -a * (x[1] - x[5]));
    s(11, 4, -a * x[7] - 1.0);
    s(11, 7, -a * (x[4] - x[0]));
    s(11, 0, a * x[7]);
    s(11, 5, a * x[8] - 1.0);
    s(12, 1, x[8] - 500.0 + x[9]);
    s(12, 8, x[1] - x[5]);
    s(12, 2, -x[9]);
    s(12, 9, -x[2] + x[1]);
    s(12, 5, -x[8] + 500.0);
    s(13, 1, 1.0 - a * x[9]);
    s(13, 9, -a * (x[1] - x[2]));
    s(13, 2, a * x[9]);
    s(14, 10, -1.0);
    s(14, 11, -1.0);
    s(14, 12, -1.0);
}

#[test]
fn hs116() {
    run(
        Hs {
            name: "HS116",
            n: 13,
            m: 15,
            q: 0,
            lo: vec![
                0.1, 0.1, 0.1, 0.0001, 0.1, 0.1, 0.1, 0.1, 500.0, 0.1, 1.0, 0.0001, 0.0001,
            ],
            hi: vec![
                1.0, 1.0, 1.0, 0.1, 0.9, 0.9, 1000.0, 1000.0, 1000.0, 500.0, 150.0, 150.0, 150.0,
            ],
            x0: vec![
                0.5, 0.8, 0.9, 0.1, 0.14, 0.5, 489.0, 80.0, 650.0, 450.0, 150.0, 150.0, 150.0,
            ],
            f: |x| x[10] + x[11] + x[12],
            grad: |_, g| {
                g.iter_mut().for_each(|v| *v = 0.0);
                g[10] = 1.0;
                g[11] = 1.0;
                g[12] = 1.0;
            },
            c: |x, c| {
                hs116_g(x, c);
                c.iter_mut().for_each(|v| *v = -*v);
            },
            jc: |x, j| {
                hs116_jg(x, j);
                j.iter_mut().for_each(|v| *v = -*v);
            },
            h: none,
            jh: none,
        },
        97.588409,
        1e-4,
    );
}

// HS118: quadratic objective, 12 ranged + 5 linear constraints, many active bounds.
// f* = 664.8204500.
#[test]
fn hs118() {
    let mut lo = vec![8.0, 43.0, 3.0];
    let mut hi = vec![21.0, 57.0, 16.0];
    for _ in 0..4 {
        lo.extend_from_slice(&[0.0, 0.0, 0.0]);
        hi.extend_from_slice(&[90.0, 120.0, 60.0]);
    }
    let mut x0 = vec![20.0, 55.0, 15.0];
    for _ in 0..4 {
        x0.extend_from_slice(&[20.0, 60.0, 20.0]);
    }
    run(
        Hs {
            name: "HS118",
            n: 15,
            m: 29,
            q: 0,
            lo,
            hi,
            x0,
            f: |x| {
                (0..5)
                    .map(|k| {
                        let (a, b, c) = (x[3 * k], x[3 * k + 1], x[3 * k + 2]);
                        2.3 * a + 1e-4 * a * a + 1.7 * b + 1e-4 * b * b + 2.2 * c + 1.5e-4 * c * c
                    })
                    .sum()
            },
            grad: |x, g| {
                for k in 0..5 {
                    g[3 * k] = 2.3 + 2e-4 * x[3 * k];
                    g[3 * k + 1] = 1.7 + 2e-4 * x[3 * k + 1];
                    g[3 * k + 2] = 2.2 + 3e-4 * x[3 * k + 2];
                }
            },
            // Rows 0..24: ranged 0 ≤ x[3j+t] − x[3(j−1)+t] + 7 ≤ U_t as two rows each;
            // rows 24..29: Σ of block k ≥ S_k.
            c: |x, c| {
                const U: [f64; 3] = [13.0, 14.0, 13.0];
                const S: [f64; 5] = [60.0, 50.0, 70.0, 85.0, 100.0];
                let mut i = 0;
                for jb in 1..5 {
                    for t in 0..3 {
                        let r = x[3 * jb + t] - x[3 * (jb - 1) + t] + 7.0;
                        c[i] = -r;
                        c[i + 1] = r - U[t];
                        i += 2;
                    }
                }
                for k in 0..5 {
                    c[24 + k] = S[k] - x[3 * k] - x[3 * k + 1] - x[3 * k + 2];
                }
            },
            jc: |_, j| {
                let n = 15;
                let mut i = 0;
                for jb in 1..5 {
                    for t in 0..3 {
                        j[i * n + 3 * jb + t] = -1.0;
                        j[i * n + 3 * (jb - 1) + t] = 1.0;
                        j[(i + 1) * n + 3 * jb + t] = 1.0;
                        j[(i + 1) * n + 3 * (jb - 1) + t] = -1.0;
                        i += 2;
                    }
                }
                for k in 0..5 {
                    for t in 0..3 {
                        j[(24 + k) * n + 3 * k + t] = -1.0;
                    }
                }
            },
            h: none,
            jh: none,
        },
        664.8204500,
        1e-6,
    );
}

/// Same input, same output, bit for bit.
#[test]
fn deterministic() {
    let s = SqpSettings::default();
    let a = solve(&mut hs071(), None, &s, &mut |_| {});
    let b = solve(&mut hs071(), None, &s, &mut |_| {});
    assert_eq!(
        a.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        b.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(a.f.to_bits(), b.f.to_bits());
    assert_eq!(a.log, b.log);
    assert_eq!(a.lambda_ineq, b.lambda_ineq);
}

#[test]
fn warm_hessian_reaches_the_same_optimum_and_a_bad_one_is_ignored() {
    use gaitlab::optim::solve_warm;
    let s = SqpSettings::default();
    let cold = solve(&mut hs071(), None, &s, &mut |_| {});
    assert_eq!(cold.status, SqpStatus::Optimal);
    assert_eq!(cold.hessian.len(), 16);
    // Restarted from x₀ with the final quasi-Newton matrix of the cold solve: the published
    // optimum again (f* = 17.0140173).
    let warm = solve_warm(&mut hs071(), None, Some(&cold.hessian), &s, &mut |_| {});
    assert_eq!(warm.status, SqpStatus::Optimal);
    assert!(
        (warm.f - 17.0140173).abs() <= 1e-6 * 17.0140173,
        "{}",
        warm.f
    );
    // A matrix that is not positive definite, or of the wrong size, is not used: the solve is
    // the cold one, bit for bit.
    let minus_identity: Vec<f64> = (0..16)
        .map(|k| if k % 5 == 0 { -1.0 } else { 0.0 })
        .collect();
    for b in [minus_identity, vec![1.0; 9]] {
        let r = solve_warm(&mut hs071(), None, Some(&b), &s, &mut |_| {});
        assert_eq!(r.log, cold.log);
        assert_eq!(r.x, cold.x);
    }
}
