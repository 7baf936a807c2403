//! Line-search SQP with Clarabel QP steps (NW Algorithm 18.3, with Powell's penalty
//! weights, second-order correction, an elastic mode and row screening).
//!
//! [`solve`] checks the settings ([`SqpSettings::validate`]), then the **evaluate** phase
//! (`Sqp::evaluate_start`) checks the bounds and x₀ and evaluates values and derivatives at
//! x₀. Per iteration k the loop (`Sqp::run`) goes through named phases, in the manner of
//! Clarabel's solve loop:
//! 1. **Stopping test** (`Sqp::stopping_test`): the first-order KKT conditions (NW Theorem
//!    12.1), scaled by `max(1, ‖∇f(x₀)‖∞)`, then the iteration, evaluation and time limits.
//!    Then `Sqp::begin_iteration` builds the working set and the step box.
//! 2. **QP step** (`Sqp::qp_step`, returns a `QpStep`; NW eq. (18.11))
//!    `min ½dᵀBd + ∇fᵀd s.t. c_W + J_W d ≤ 0, h + J_h d = 0, l ≤ x + d ≤ u,
//!    |d_i| ≤ Δ·max(1,|x_i|)` where W holds the rows with `c_i ≥ −screen_margin` and the rows
//!    active at the previous QP (row screening; rows whose linearisation the step violates, or
//!    that are violated at the trial point, are added and the QP re-solved: `QpStep::Retry`,
//!    `LineSearch::ReincludeRows`).
//! 3. **Elastic mode** (`Sqp::solve_subproblem`; NW §18.3, eq. (18.52); Fletcher's Sℓ1QP): if
//!    the QP is infeasible (or Clarabel fails), ℓ1-penalised slacks make it feasible; the
//!    penalty grows ×10 while the slacks stay non-zero. If at the largest penalty the step
//!    cannot reduce the linearised ℓ1 violation (`Sqp::violation_stationarity`), x is a
//!    stationary point of the violation: `LocallyInfeasible`.
//! 4. **Merit** `φ = f + Σμ_i max(0,c_i) + Σν_j|h_j|` (`Merit`) with Powell's weights
//!    `μ_i ← max(|λ_i|, ½(μ_i + |λ_i|))` (`Sqp::update_merit_weights`); **line search**
//!    (`Sqp::line_search`, returns a `LineSearch`): Armijo backtracking (`Sqp::backtrack`) on
//!    the exact directional derivative, with quadratic interpolation; evaluation errors shrink
//!    the step ×¼.
//! 5. **Second-order correction** (`Sqp::second_order_correction`; NW §15.6, eq. (15.36),
//!    Maratos effect): when the full step is rejected and the violation grew, the QP is
//!    re-solved with `c ← c(x+d) − Jd` and `x + d̂` tried once.
//! 6. **Give up** (`Sqp::give_up`): a step that is not a descent direction, or a failed line
//!    search, resets B and retries (at most twice per iteration), else ends the solve
//!    (locally infeasible in elastic mode, a numerical failure otherwise).
//! 7. **Hessian update** (`Sqp::update_hessian`): dense damped BFGS of ∇ₓL (NW Procedure
//!    18.2), on top of the problem's Gauss–Newton part when it provides one (B = C(x) + A);
//!    reset when the QP fails (once per iteration), by `Sqp::give_up`, or when
//!    cond(B) > 1e10 (1e14 with a Gauss–Newton part).
//! 8. **Progress test** (`Sqp::progress_test`): three null steps in a row, or no reduction of
//!    the violation at a stationary point of it, twice in a row; then **reporting**
//!    (`Sqp::report_step`).
//!
//! The state is grouped as in Clarabel: the problem `Data`, the iterates (`Points`), the
//! `Multipliers`, the `Merit` weights, the `Hessian`, the QP `Workspace` (all allocated once
//! per solve) and the counters and log (`Info`).

use std::fmt;
use std::time::Instant;

use serde::Serialize;

use super::bfgs::DampedBfgs;
use super::problem::Problem;
use super::qp::{solve_qp, QpData, QpSolution, QpStatus};

/// Settings of [`solve`]; plain data with defaults, Clarabel style.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SqpSettings {
    /// Stationarity tolerance on `‖∇f + Jᵀλ + J_hᵀν‖∞` (bound multipliers projected out),
    /// relative to `max(1, ‖∇f(x₀)‖∞)`.
    pub tol_stationarity: f64,
    /// Feasibility tolerance on `max(c_i⁺, |h_j|)`, absolute (rows should be scaled).
    pub tol_feasibility: f64,
    /// Complementarity tolerance on `max|λ_i c_i|`, relative to `max(1, ‖∇f(x₀)‖∞)`.
    pub tol_complementarity: f64,
    /// Maximum number of SQP iterations.
    pub max_iter: usize,
    /// Maximum number of problem evaluations (values plus derivatives); reaching it
    /// reports [`SqpStatus::IterationLimit`].
    pub max_evals: usize,
    /// Wall-clock limit in seconds.
    pub time_limit: f64,
    /// Rows with `c_i < −screen_margin` (and not active at the last QP) are left out of the
    /// QP. `f64::INFINITY` disables screening.
    pub screen_margin: f64,
    /// Trust box of the QP: `|d_i| ≤ trust_radius · max(1, |x_i|)`.
    pub trust_radius: f64,
    /// Try a second-order correction when the full step is rejected.
    pub second_order_correction: bool,
    /// First elastic penalty, relative to `max(1, ‖∇f(x₀)‖∞)` (it is also at least 10‖λ‖∞).
    pub elastic_penalty_init: f64,
    /// Largest elastic penalty, relative to `max(1, ‖∇f(x₀)‖∞)`.
    pub elastic_penalty_max: f64,
    /// Interior-point iteration cap for each QP.
    pub qp_max_iter: u32,
    /// Print one line per iteration on stderr.
    pub verbose: bool,
}

impl Default for SqpSettings {
    fn default() -> Self {
        SqpSettings {
            tol_stationarity: 1e-6,
            tol_feasibility: 1e-6,
            tol_complementarity: 1e-6,
            max_iter: 400,
            max_evals: 20_000,
            time_limit: f64::INFINITY,
            screen_margin: 0.5,
            trust_radius: 10.0,
            second_order_correction: true,
            elastic_penalty_init: 10.0,
            elastic_penalty_max: 1e6,
            qp_max_iter: 200,
            verbose: false,
        }
    }
}

/// A bad SQP setting: the field of [`SqpSettings`] and what is wrong with it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("SQP setting {field}: {problem}")]
pub struct SqpSettingsError {
    /// Name of the field.
    pub field: &'static str,
    /// What is wrong, with the value.
    pub problem: String,
}

impl SqpSettings {
    /// Checks the settings, like [`crate::gait::GaitSettings::validate`]: the tolerances and the
    /// elastic penalties finite (tolerances ≥ 0, penalties > 0 with
    /// `elastic_penalty_init ≤ elastic_penalty_max`), the iteration and evaluation caps at
    /// least 1, `time_limit` and `screen_margin` ≥ 0 (∞ allowed: no limit, no screening) and
    /// `trust_radius` positive and finite. NaN is rejected everywhere. [`solve`] calls it first.
    pub fn validate(&self) -> Result<(), SqpSettingsError> {
        let bad = |field, problem: String| Err(SqpSettingsError { field, problem });
        for (field, v) in [
            ("tol_stationarity", self.tol_stationarity),
            ("tol_feasibility", self.tol_feasibility),
            ("tol_complementarity", self.tol_complementarity),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("tolerance must be finite and ≥ 0, got {v}"));
            }
        }
        for (field, v) in [
            ("max_iter", self.max_iter),
            ("max_evals", self.max_evals),
            ("qp_max_iter", self.qp_max_iter as usize),
        ] {
            if v == 0 {
                return bad(field, "must be at least 1, got 0".into());
            }
        }
        for (field, v) in [
            ("time_limit", self.time_limit),
            ("screen_margin", self.screen_margin),
        ] {
            if !(v >= 0.0) {
                return bad(field, format!("must be ≥ 0 (∞ allowed), got {v}"));
            }
        }
        if !(self.trust_radius.is_finite() && self.trust_radius > 0.0) {
            return bad(
                "trust_radius",
                format!("must be positive and finite, got {}", self.trust_radius),
            );
        }
        let (init, max) = (self.elastic_penalty_init, self.elastic_penalty_max);
        if !(init.is_finite() && init > 0.0) {
            return bad(
                "elastic_penalty_init",
                format!("must be positive and finite, got {init}"),
            );
        }
        if !(max.is_finite() && max >= init) {
            return bad(
                "elastic_penalty_max",
                format!("must be finite and ≥ elastic_penalty_init = {init}, got {max}"),
            );
        }
        Ok(())
    }
}

/// How [`solve`] ended. Match on it: only `Optimal` means the KKT conditions hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum SqpStatus {
    /// First-order KKT point within tolerances.
    Optimal,
    /// Converged to a stationary point of the constraint violation with the violation
    /// above tolerance: the problem is (locally) infeasible from this start.
    LocallyInfeasible,
    /// Iteration or evaluation limit reached.
    IterationLimit,
    /// Wall-clock limit reached.
    TimeLimit,
    /// Invalid input (settings, bounds or x₀), evaluation at x₀ failed, the QP could not be
    /// solved, or the line search stalled.
    NumericalFailure,
}

impl SqpStatus {
    /// Process exit code: 0 for `Optimal`, distinct non-zero codes otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            SqpStatus::Optimal => 0,
            SqpStatus::LocallyInfeasible => 3,
            SqpStatus::IterationLimit => 4,
            SqpStatus::TimeLimit => 5,
            SqpStatus::NumericalFailure => 6,
        }
    }
}

impl fmt::Display for SqpStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            SqpStatus::Optimal => "optimal",
            SqpStatus::LocallyInfeasible => "locally infeasible",
            SqpStatus::IterationLimit => "iteration limit",
            SqpStatus::TimeLimit => "time limit",
            SqpStatus::NumericalFailure => "numerical failure",
        })
    }
}

/// One SQP iteration, reported to the progress callback and kept in [`SqpResult::log`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IterationLog {
    /// Iteration number (1-based; 0 is the starting point).
    pub iter: usize,
    /// Objective after the step.
    pub f: f64,
    /// `max(c_i⁺, |h_j|)` after the step.
    pub violation: f64,
    /// `‖x_{k+1} − x_k‖∞`.
    pub step_norm: f64,
    /// Scaled KKT error (stationarity and complementarity) after the step.
    pub kkt: f64,
    /// Accepted step length (1 for a full or second-order-corrected step).
    pub alpha: f64,
    /// Inequality rows in the QP this iteration.
    pub qp_rows: usize,
    /// ℓ1 merit after the step (weights of this iteration).
    pub merit: f64,
}

/// Outcome of [`solve`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SqpResult {
    pub status: SqpStatus,
    /// Human-readable detail (why it stopped).
    pub message: String,
    /// Final (best) point.
    pub x: Vec<f64>,
    pub f: f64,
    /// `max(c_i⁺, |h_j|)` at x.
    pub max_violation: f64,
    /// Scaled KKT error at x (stationarity, complementarity).
    pub kkt_error: f64,
    /// Multipliers of c(x) ≤ 0 (≥ 0), of L = f + λᵀc + νᵀh.
    pub lambda_ineq: Vec<f64>,
    /// Multipliers of h(x) = 0.
    pub lambda_eq: Vec<f64>,
    pub iterations: usize,
    /// Value-only evaluations.
    pub evaluations: usize,
    /// Evaluations with derivatives.
    pub derivative_evaluations: usize,
    /// Number of QP subproblems solved.
    pub qp_solves: usize,
    pub seconds: f64,
    pub log: Vec<IterationLog>,
    /// The final quasi-Newton matrix B (row-major n×n), to warm-start a related solve
    /// ([`solve_warm`]).
    #[serde(skip)]
    pub hessian: Vec<f64>,
}

impl SqpResult {
    /// Name and value of the most violated row (`None` if nothing is violated).
    pub fn worst_row<P: Problem + ?Sized>(&self, p: &mut P) -> Option<(String, f64)> {
        let (m, q) = (p.num_ineq(), p.num_eq());
        let (mut c, mut h) = (vec![0.0; m], vec![0.0; q]);
        p.eval(&self.x, &mut c, &mut h).ok()?;
        let mut worst: Option<(String, f64)> = None;
        for (i, &v) in c.iter().enumerate() {
            if v > 0.0 && worst.as_ref().is_none_or(|w| v > w.1) {
                worst = Some((p.ineq_name(i), v));
            }
        }
        for (j, &v) in h.iter().enumerate() {
            if v != 0.0 && worst.as_ref().is_none_or(|w| v.abs() > w.1) {
                worst = Some((p.eq_name(j), v.abs()));
            }
        }
        worst
    }
}

/// Solves `min f(x) s.t. c(x) ≤ 0, h(x) = 0, l ≤ x ≤ u` from `x0` (or the problem's initial
/// point) by the SQP described in the module docs. Never panics; deterministic.
///
/// Invalid settings ([`SqpSettings::validate`]) end the solve before any evaluation, with
/// [`SqpStatus::NumericalFailure`] and the error (naming the field) as the message, like the
/// other invalid inputs (inconsistent bounds, a wrong or non-finite x₀).
///
/// `progress` is called once per iteration.
pub fn solve<P: Problem + ?Sized>(
    p: &mut P,
    x0: Option<&[f64]>,
    settings: &SqpSettings,
    progress: &mut dyn FnMut(&IterationLog),
) -> SqpResult {
    solve_warm(p, x0, None, settings, progress)
}

/// [`solve`] with the quasi-Newton matrix started at `b0` (row-major n×n, e.g. the
/// [`SqpResult::hessian`] of a solve of the same variables with fewer rows) instead of the
/// initial approximation; ignored unless it is n×n, finite and positive definite.
pub fn solve_warm<P: Problem + ?Sized>(
    p: &mut P,
    x0: Option<&[f64]>,
    b0: Option<&[f64]>,
    settings: &SqpSettings,
    progress: &mut dyn FnMut(&IterationLog),
) -> SqpResult {
    let start = Instant::now();
    let mut s = Sqp::new(p, settings, start);
    s.warm_hessian = b0
        .filter(|b| b.len() == p.num_vars() * p.num_vars())
        .map(|b| b.to_vec());
    let outcome = match settings.validate() {
        Ok(()) => s.run(p, x0, progress),
        Err(e) => outcome(SqpStatus::NumericalFailure, e.to_string()),
    };
    s.finish(outcome)
}

/// Why the main loop ended.
struct Outcome {
    status: SqpStatus,
    message: String,
}

fn outcome(status: SqpStatus, message: impl Into<String>) -> Outcome {
    Outcome {
        status,
        message: message.into(),
    }
}

/// Result of the QP step phase ([`Sqp::qp_step`]).
enum QpStep {
    /// A step for the line search.
    Step(Step),
    /// Rows were added to the working set or B was reset: solve the QP again.
    Retry,
    /// The solve ends.
    GiveUp(Outcome),
}

/// A QP step and what the line search needs of it.
struct Step {
    d: Vec<f64>,
    /// From the elastic QP.
    elastic: bool,
    /// Directional derivative Dφ of the merit along d, with this iteration's weights.
    dphi: f64,
}

/// Result of the line-search phase ([`Sqp::line_search`]).
enum LineSearch {
    /// x + α d (or the corrected step) accepted, its derivatives evaluated into `Points::new`.
    Accepted { alpha: f64 },
    /// No move: x is a QP-KKT point (or a round-off step that raises the merit).
    NullStep,
    /// Screened-out rows are violated at the full step and now in the working set: re-solve.
    ReincludeRows,
    /// No acceptable step: see [`Sqp::give_up`].
    Failed(Failure),
    /// An evaluation or time limit was reached.
    Stop(Outcome),
}

/// Why a QP step could not be used.
enum Failure {
    /// Dφ ≥ 0 even after raising the weights.
    NotDescent { dphi: f64 },
    /// Backtracking ran out (α < 1e-12 or 60 backtracks).
    LineSearch { dnorm: f64, dphi: f64 },
}

/// How the iteration moved.
enum Move {
    /// Step of length α to `Points::new`.
    Step(f64),
    /// No move; only the multipliers change.
    Null,
}

/// Values (and derivatives) at one point.
#[derive(Clone)]
struct Point {
    x: Vec<f64>,
    f: f64,
    c: Vec<f64>,
    h: Vec<f64>,
    g: Vec<f64>,
    jc: Vec<f64>,
    jh: Vec<f64>,
}

impl Point {
    fn new(n: usize, m: usize, q: usize) -> Self {
        Point {
            x: vec![0.0; n],
            f: f64::NAN,
            c: vec![0.0; m],
            h: vec![0.0; q],
            g: vec![0.0; n],
            jc: vec![0.0; m * n],
            jh: vec![0.0; q * n],
        }
    }
}

/// Problem data fixed once the solve has started: dimensions, bounds and the KKT scale.
struct Data {
    n: usize,
    m: usize,
    q: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// `max(1, ‖∇f(x₀)‖∞)`.
    scale: f64,
}

impl Data {
    /// Scaled KKT error at `pt` with multipliers `y` (NW Theorem 12.1): projected
    /// stationarity and complementarity / dual infeasibility, each divided by `scale`.
    fn kkt_error(&self, pt: &Point, y: &Multipliers) -> (f64, f64) {
        let n = self.n;
        let mut stat = 0.0f64;
        for k in 0..n {
            let mut r = pt.g[k];
            for (i, &l) in y.lam.iter().enumerate() {
                if l != 0.0 {
                    r += l * pt.jc[i * n + k];
                }
            }
            for (j, &v) in y.nu.iter().enumerate() {
                r += v * pt.jh[j * n + k];
            }
            // Bound multipliers: r = z_l − z_u with z ≥ 0 and z·slack small.
            let e = if r > 0.0 && self.lo[k].is_finite() {
                r.min(r * (pt.x[k] - self.lo[k]))
            } else if r < 0.0 && self.hi[k].is_finite() {
                (-r).min(-r * (self.hi[k] - pt.x[k]))
            } else {
                r.abs()
            };
            stat = stat.max(e);
        }
        let mut comp = 0.0f64;
        for (i, &l) in y.lam.iter().enumerate() {
            comp = comp.max((l * pt.c[i]).abs()).max(-l);
        }
        (stat / self.scale, comp / self.scale)
    }
}

/// The iterates: x_k, the accepted x_{k+1} (values and derivatives) and the line search's
/// trial point (values only).
struct Points {
    cur: Point,
    new: Point,
    trial: Point,
}

impl Points {
    /// trial.x = clamp(cur.x + α·step) to the bounds.
    fn set_trial(&mut self, data: &Data, step: &[f64], alpha: f64) {
        for k in 0..data.n {
            self.trial.x[k] = (self.cur.x[k] + alpha * step[k]).clamp(data.lo[k], data.hi[k]);
        }
    }
}

/// Lagrange multipliers of L = f + λᵀc + νᵀh.
struct Multipliers {
    /// Of c(x) ≤ 0 (≥ 0), all rows.
    lam: Vec<f64>,
    /// Of h(x) = 0.
    nu: Vec<f64>,
}

/// The ℓ1 merit function `φ = f + Σμ_i max(0,c_i) + Σν_j|h_j|` and the elastic penalty.
struct Merit {
    mu: Vec<f64>,
    nu: Vec<f64>,
    /// The weights of the previous iteration (Powell's rule starts from them).
    mu_prev: Vec<f64>,
    nu_prev: Vec<f64>,
    /// Penalty of the elastic QP's slacks.
    elastic: f64,
}

impl Merit {
    /// φ(f, c, h) with the current weights.
    fn value(&self, f: f64, c: &[f64], h: &[f64]) -> f64 {
        let pc: f64 = c.iter().zip(&self.mu).map(|(v, w)| w * v.max(0.0)).sum();
        let ph: f64 = h.iter().zip(&self.nu).map(|(v, w)| w * v.abs()).sum();
        f + pc + ph
    }

    /// Powell's rule `μ_i ← max(|λ_i|, ½(μ_i + |λ_i|))` from the previous iteration's weights
    /// (so a re-solve in the same iteration does not apply it twice).
    fn powell_update(&mut self, y: &Multipliers) {
        for i in 0..self.mu.len() {
            let l = y.lam[i].abs();
            self.mu[i] = l.max(0.5 * (self.mu_prev[i] + l));
        }
        for j in 0..self.nu.len() {
            let l = y.nu[j].abs();
            self.nu[j] = l.max(0.5 * (self.nu_prev[j] + l));
        }
    }

    /// Exact directional derivative of φ at `cur` along d.
    fn directional_derivative(&self, cur: &Point, d: &[f64]) -> f64 {
        let n = d.len();
        let mut dphi = dot(&cur.g, d);
        for i in 0..self.mu.len() {
            if self.mu[i] == 0.0 || cur.c[i] < 0.0 {
                continue;
            }
            let jd = dot(&cur.jc[i * n..(i + 1) * n], d);
            dphi += self.mu[i] * if cur.c[i] > 0.0 { jd } else { jd.max(0.0) };
        }
        for j in 0..self.nu.len() {
            let jd = dot(&cur.jh[j * n..(j + 1) * n], d);
            let hj = cur.h[j];
            let dv = if hj > 0.0 {
                jd
            } else if hj < 0.0 {
                -jd
            } else {
                jd.abs()
            };
            dphi += self.nu[j] * dv;
        }
        dphi
    }

    /// Raises the weights of rows whose violation decreases along d so that Dφ drops by
    /// `need` (NW eq. (18.36) applied row-wise).
    fn raise(&mut self, cur: &Point, d: &[f64], need: f64) {
        let n = d.len();
        let mut total = 0.0;
        for i in 0..self.mu.len() {
            if cur.c[i] > 0.0 {
                let jd = dot(&cur.jc[i * n..(i + 1) * n], d);
                if jd < 0.0 {
                    total -= jd;
                }
            }
        }
        for j in 0..self.nu.len() {
            let jd = dot(&cur.jh[j * n..(j + 1) * n], d);
            let dv = cur.h[j].signum() * jd;
            if cur.h[j] != 0.0 && dv < 0.0 {
                total -= dv;
            }
        }
        if !(total > 0.0) || !need.is_finite() {
            return;
        }
        let delta = 1.01 * need / total;
        for i in 0..self.mu.len() {
            if cur.c[i] > 0.0 && dot(&cur.jc[i * n..(i + 1) * n], d) < 0.0 {
                self.mu[i] += delta;
            }
        }
        for j in 0..self.nu.len() {
            let dv = cur.h[j].signum() * dot(&cur.jh[j * n..(j + 1) * n], d);
            if cur.h[j] != 0.0 && dv < 0.0 {
                self.nu[j] += delta;
            }
        }
    }
}

/// The quasi-Newton approximation B ≈ ∇²ₓₓL: damped BFGS, or in the structured mode
/// B = C(x) + A with the problem's Gauss–Newton part C ≈ ∇²f and a BFGS correction A.
struct Hessian {
    n: usize,
    bfgs: DampedBfgs,
    /// The problem provides C(x) ([`Problem::objective_hessian`]).
    structured: bool,
    /// C at the current point and at the new point (n×n in the structured mode).
    c_cur: Vec<f64>,
    c_new: Vec<f64>,
    /// C + δI at a reset (n×n in the structured mode).
    reset_buf: Vec<f64>,
    /// Secant pair s = x₊ − x, y = ∇ₓL(x₊, λ₊) − ∇ₓL(x, λ₊).
    s: Vec<f64>,
    y: Vec<f64>,
}

impl Hessian {
    fn new(n: usize) -> Self {
        Hessian {
            n,
            bfgs: DampedBfgs::new(n),
            structured: false,
            c_cur: Vec::new(),
            c_new: Vec::new(),
            reset_buf: Vec::new(),
            s: vec![0.0; n],
            y: vec![0.0; n],
        }
    }

    /// At x₀: the structured mode if the problem provides a finite C(x₀), then B₀ = C + δI.
    fn init<P: Problem + ?Sized>(&mut self, p: &mut P) {
        let n = self.n;
        self.c_cur = vec![0.0; n * n];
        self.structured =
            p.objective_hessian(&mut self.c_cur) && self.c_cur.iter().all(|v| v.is_finite());
        if self.structured {
            self.c_new = vec![0.0; n * n];
            self.reset_buf = vec![0.0; n * n];
            self.reset();
        }
    }

    /// Back to the initial approximation: I (rescaled at the next update, NW eq. (6.20)), or
    /// in the structured mode C(x) + δI with δ a small fraction of C's mean diagonal.
    fn reset(&mut self) {
        if !self.structured {
            self.bfgs.reset();
            return;
        }
        let n = self.n;
        let trace: f64 = (0..n).map(|k| self.c_cur[k * n + k]).sum();
        let delta = (1e-6 * trace / n as f64).max(1e-12);
        self.reset_buf.copy_from_slice(&self.c_cur);
        for k in 0..n {
            self.reset_buf[k * n + k] += delta;
        }
        self.bfgs.set(&self.reset_buf);
        if !self.bfgs.is_positive_definite() {
            self.bfgs.reset();
        }
    }

    /// The secant pair of NW Procedure 18.2: `s = x₊ − x`, `y = ∇ₓL(x₊, λ₊) − ∇ₓL(x, λ₊)`.
    fn secant_pair(&mut self, cur: &Point, new: &Point, y_new: &Multipliers) {
        let n = self.n;
        for k in 0..n {
            self.s[k] = new.x[k] - cur.x[k];
            let mut y = new.g[k] - cur.g[k];
            for i in 0..y_new.lam.len() {
                let l = y_new.lam[i];
                if l != 0.0 {
                    y += l * (new.jc[i * n + k] - cur.jc[i * n + k]);
                }
            }
            for j in 0..y_new.nu.len() {
                y += y_new.nu[j] * (new.jh[j * n + k] - cur.jh[j * n + k]);
            }
            self.y[k] = y;
        }
    }

    /// Structured mode: B = C(x) + A; moves the known part to the new point (B += C(x₊) − C(x),
    /// C(x₊) = C(x) if the problem cannot provide it), so that the BFGS update of A then
    /// follows the secant condition on the whole Lagrangian.
    fn move_gauss_newton<P: Problem + ?Sized>(&mut self, p: &mut P) {
        if !p.objective_hessian(&mut self.c_new) || self.c_new.iter().any(|v| !v.is_finite()) {
            self.c_new.copy_from_slice(&self.c_cur);
        }
        for (a, b) in self.c_new.iter().zip(self.c_cur.iter_mut()) {
            *b = a - *b;
        }
        self.bfgs.shift(&self.c_cur);
        std::mem::swap(&mut self.c_cur, &mut self.c_new);
        if !self.bfgs.is_positive_definite() {
            self.reset();
        }
    }

    /// Hessian update (NW §18.3, Procedure 18.2) after an accepted step from `cur` to `new`
    /// with the QP multipliers `y_new`: the secant pair, the Gauss–Newton part moved to the
    /// new point (structured mode), the damped BFGS update, and a reset if B is ill
    /// conditioned (cond > 1e10; > 1e14 in the structured mode, whose Gauss–Newton part is
    /// legitimately ill-conditioned along flat directions).
    fn update<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        cur: &Point,
        new: &Point,
        y_new: &Multipliers,
        verbose: bool,
    ) {
        self.secant_pair(cur, new, y_new);
        if self.structured {
            self.move_gauss_newton(p);
        }
        self.bfgs.update(&self.s, &self.y);
        let cond_max = if self.structured { 1e14 } else { 1e10 };
        if self.bfgs.condition_number() > cond_max {
            if verbose {
                eprintln!("B reset: cond {:.1e}", self.bfgs.condition_number());
            }
            self.reset();
        }
    }
}

/// QP working set, step box and buffers.
struct Workspace {
    /// Rows in this iteration's QP.
    in_qp: Vec<bool>,
    /// Rows active at the last QP (kept in the next working set).
    active_last: Vec<bool>,
    /// Indices of the rows in the QP.
    rows: Vec<usize>,
    /// Step box: bounds ∩ trust region.
    d_lo: Vec<f64>,
    d_hi: Vec<f64>,
    /// Right-hand side of the second-order correction.
    c_soc: Vec<f64>,
    h_soc: Vec<f64>,
    /// The line search's direction (the QP step or its second-order correction).
    step: Vec<f64>,
    /// Trial values of the plain step while the corrected step is tried.
    saved_c: Vec<f64>,
    saved_h: Vec<f64>,
}

impl Workspace {
    fn new(n: usize, m: usize, q: usize) -> Self {
        Workspace {
            in_qp: vec![false; m],
            active_last: vec![false; m],
            rows: Vec::with_capacity(m),
            d_lo: vec![0.0; n],
            d_hi: vec![0.0; n],
            c_soc: vec![0.0; m],
            h_soc: vec![0.0; q],
            step: vec![0.0; n],
            saved_c: vec![0.0; m],
            saved_h: vec![0.0; q],
        }
    }
}

/// Counters, the KKT error at the current point, the progress tests' state and the log.
struct Info {
    start: Instant,
    iterations: usize,
    evals: usize,
    deriv_evals: usize,
    qp_solves: usize,
    /// Scaled stationarity and complementarity errors, and their maximum.
    stat: f64,
    comp: f64,
    kkt: f64,
    /// Null steps in a row.
    tiny_steps: usize,
    /// Iterations in a row at a stationary point of the violation without reducing it.
    infeasible_stalls: usize,
    /// x₀ was evaluated.
    started: bool,
    log: Vec<IterationLog>,
}

/// State of one iteration across its attempts (an attempt is a QP step and a line search).
struct Iteration {
    /// `max(c_i⁺, |h_j|)` and the ℓ1 violation at x_k.
    viol: f64,
    theta: f64,
    /// B resets this iteration.
    resets: usize,
    /// Re-solves after screened-out rows were violated at the trial point.
    reinclusions: usize,
    /// Elastic mode found x_k stationary for the violation (with the message).
    stuck: Option<String>,
}

/// Right-hand side of a QP.
#[derive(Clone, Copy)]
enum Rhs {
    /// c(x_k), h(x_k).
    Current,
    /// The second-order correction's `c(x+d) − Jd`, `h(x+d) − J_h d`.
    Corrected,
}

/// Solver state and workspace (allocated once per solve).
struct Sqp<'s> {
    set: &'s SqpSettings,
    data: Data,
    pts: Points,
    /// Multipliers at x_k.
    mult: Multipliers,
    /// Multipliers of the latest QP (λ_{k+1} once the step is taken).
    mult_qp: Multipliers,
    merit: Merit,
    hess: Hessian,
    work: Workspace,
    info: Info,
    /// A starting quasi-Newton matrix ([`solve_warm`]).
    warm_hessian: Option<Vec<f64>>,
}

impl<'s> Sqp<'s> {
    /// Allocates the state for `p`'s dimensions.
    fn new<P: Problem + ?Sized>(p: &P, set: &'s SqpSettings, start: Instant) -> Self {
        let (n, m, q) = (p.num_vars(), p.num_ineq(), p.num_eq());
        let zeros = || Multipliers {
            lam: vec![0.0; m],
            nu: vec![0.0; q],
        };
        Sqp {
            set,
            data: Data {
                n,
                m,
                q,
                lo: vec![f64::NEG_INFINITY; n],
                hi: vec![f64::INFINITY; n],
                scale: 1.0,
            },
            pts: Points {
                cur: Point::new(n, m, q),
                new: Point::new(n, m, q),
                trial: Point::new(n, m, q),
            },
            mult: zeros(),
            mult_qp: zeros(),
            merit: Merit {
                mu: vec![0.0; m],
                nu: vec![0.0; q],
                mu_prev: vec![0.0; m],
                nu_prev: vec![0.0; q],
                elastic: 0.0,
            },
            hess: Hessian::new(n),
            work: Workspace::new(n, m, q),
            info: Info {
                start,
                iterations: 0,
                evals: 0,
                deriv_evals: 0,
                qp_solves: 0,
                stat: f64::INFINITY,
                comp: f64::INFINITY,
                kkt: f64::INFINITY,
                tiny_steps: 0,
                infeasible_stalls: 0,
                started: false,
                log: Vec::new(),
            },
            warm_hessian: None,
        }
    }

    fn elapsed(&self) -> f64 {
        self.info.start.elapsed().as_secs_f64()
    }

    /// The SQP loop: evaluate at x₀, then per iteration the stopping test, the step (QP step
    /// and line search), the Hessian update, the multipliers, the progress test and the
    /// report.
    fn run<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        x0: Option<&[f64]>,
        progress: &mut dyn FnMut(&IterationLog),
    ) -> Outcome {
        if let Err(out) = self.evaluate_start(p, x0) {
            return out;
        }
        self.report_start(progress);
        loop {
            let viol = violation(&self.pts.cur.c, &self.pts.cur.h);
            if let Some(out) = self.stopping_test(viol) {
                return out;
            }
            let mut it = self.begin_iteration(viol);
            let step = self.find_step(p, &mut it);
            let qp_rows = self.work.rows.len();
            let alpha = match step {
                Err(out) => return out,
                Ok(Move::Step(alpha)) => {
                    self.info.tiny_steps = 0;
                    self.update_hessian(p);
                    std::mem::swap(&mut self.pts.cur, &mut self.pts.new);
                    alpha
                }
                Ok(Move::Null) => {
                    if let Some(msg) = it.stuck.take() {
                        return outcome(SqpStatus::LocallyInfeasible, msg);
                    }
                    self.info.tiny_steps += 1;
                    0.0
                }
            };
            self.take_qp_multipliers();
            if let Some(out) = self.progress_test(&it) {
                return out;
            }
            self.keep_active_rows();
            self.report_step(alpha, qp_rows, progress);
        }
    }

    /// Evaluate phase at the start: bounds and x₀ (checked, clamped into the bounds), values
    /// and derivatives at x₀, the Hessian's initial approximation, the KKT scale
    /// `max(1, ‖∇f(x₀)‖∞)`, the first elastic penalty and the KKT error at x₀.
    fn evaluate_start<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        x0: Option<&[f64]>,
    ) -> Result<(), Outcome> {
        self.starting_point(p, x0)?;
        if let Err(e) = eval_derivatives(p, &mut self.pts.cur, &mut self.info.deriv_evals) {
            return Err(outcome(
                SqpStatus::NumericalFailure,
                format!("evaluation at x0 failed: {e}"),
            ));
        }
        self.info.started = true;
        self.hess.init(p);
        if let Some(b) = self.warm_hessian.take() {
            self.hess.bfgs.set(&b);
            if !self.hess.bfgs.is_positive_definite() {
                self.hess.reset();
            }
        }
        self.data.scale = self.pts.cur.g.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        self.merit.elastic = self.set.elastic_penalty_init * self.data.scale;
        self.update_kkt();
        Ok(())
    }

    /// Reads and checks the bounds and x₀ (given or the problem's), and clamps x₀ into the
    /// bounds.
    fn starting_point<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        x0: Option<&[f64]>,
    ) -> Result<(), Outcome> {
        let (n, data, x) = (self.data.n, &mut self.data, &mut self.pts.cur.x);
        p.bounds(&mut data.lo, &mut data.hi);
        for k in 0..n {
            if data.lo[k].is_nan() || data.hi[k].is_nan() || data.lo[k] > data.hi[k] {
                return Err(outcome(
                    SqpStatus::NumericalFailure,
                    format!("inconsistent bounds on {}", p.var_name(k)),
                ));
            }
        }
        match x0 {
            Some(x0) if x0.len() != n => {
                return Err(outcome(
                    SqpStatus::NumericalFailure,
                    format!("x0 has length {}, problem has {n} variables", x0.len()),
                ))
            }
            Some(x0) => x.copy_from_slice(x0),
            None => p.initial_point(x),
        }
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            return Err(outcome(
                SqpStatus::NumericalFailure,
                format!("x0: {} is not finite", p.var_name(k)),
            ));
        }
        for k in 0..n {
            x[k] = x[k].clamp(data.lo[k], data.hi[k]);
        }
        Ok(())
    }

    /// The KKT error at the current point with the current multipliers.
    fn update_kkt(&mut self) {
        let (stat, comp) = self.data.kkt_error(&self.pts.cur, &self.mult);
        self.info.stat = stat;
        self.info.comp = comp;
        self.info.kkt = stat.max(comp);
    }

    /// Stopping test before each iteration: the first-order KKT conditions (NW Theorem 12.1)
    /// within the tolerances at x_k (`viol` = its `max(c_i⁺, |h_j|)`), else the iteration,
    /// evaluation and time limits.
    fn stopping_test(&self, viol: f64) -> Option<Outcome> {
        let (set, info) = (self.set, &self.info);
        if viol <= set.tol_feasibility
            && info.stat <= set.tol_stationarity
            && info.comp <= set.tol_complementarity
        {
            return Some(outcome(SqpStatus::Optimal, "KKT conditions satisfied"));
        }
        if info.iterations >= set.max_iter {
            return Some(outcome(
                SqpStatus::IterationLimit,
                format!("{} iterations", info.iterations),
            ));
        }
        self.eval_limit_reached()
            .or_else(|| self.time_limit_reached(""))
    }

    /// The evaluation limit (values plus derivatives).
    fn eval_limit_reached(&self) -> Option<Outcome> {
        let evals = self.info.evals + self.info.deriv_evals;
        (evals >= self.set.max_evals)
            .then(|| outcome(SqpStatus::IterationLimit, format!("{evals} evaluations")))
    }

    /// The wall-clock limit; `context` is appended to the message.
    fn time_limit_reached(&self, context: &str) -> Option<Outcome> {
        (self.elapsed() >= self.set.time_limit).then(|| {
            outcome(
                SqpStatus::TimeLimit,
                format!("{:.3} s{context}", self.elapsed()),
            )
        })
    }

    /// Starts iteration k: the working set (row screening: rows with `c_i ≥ −screen_margin`
    /// and those active at the last QP), the step box (bounds ∩ trust region
    /// `|d_i| ≤ Δ·max(1,|x_i|)`) and the weights Powell's rule starts from.
    fn begin_iteration(&mut self, viol: f64) -> Iteration {
        self.info.iterations += 1;
        let (data, cur, work, set) = (&self.data, &self.pts.cur, &mut self.work, self.set);
        for i in 0..data.m {
            work.in_qp[i] = cur.c[i] >= -set.screen_margin || work.active_last[i];
        }
        for k in 0..data.n {
            let delta = set.trust_radius * cur.x[k].abs().max(1.0);
            work.d_lo[k] = (data.lo[k] - cur.x[k]).max(-delta).min(0.0);
            work.d_hi[k] = (data.hi[k] - cur.x[k]).min(delta).max(0.0);
        }
        self.merit.mu_prev.copy_from_slice(&self.merit.mu);
        self.merit.nu_prev.copy_from_slice(&self.merit.nu);
        Iteration {
            viol,
            theta: violation_l1(&cur.c, &cur.h),
            resets: 0,
            reinclusions: 0,
            stuck: None,
        }
    }

    /// The step of one iteration: QP step then line search, again while rows are
    /// re-included or B is reset.
    fn find_step<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        it: &mut Iteration,
    ) -> Result<Move, Outcome> {
        loop {
            let step = match self.qp_step(it) {
                QpStep::Step(step) => step,
                QpStep::Retry => continue,
                QpStep::GiveUp(out) => return Err(out),
            };
            match self.line_search(p, &step, it) {
                LineSearch::Accepted { alpha } => return Ok(Move::Step(alpha)),
                LineSearch::NullStep => return Ok(Move::Null),
                LineSearch::ReincludeRows => {}
                LineSearch::Failed(why) => {
                    if let Some(out) = self.give_up(it, step.elastic, why) {
                        return Err(out);
                    }
                }
                LineSearch::Stop(out) => return Err(out),
            }
        }
    }

    /// QP step phase (NW eq. (18.11); elastic QP eq. (18.52)): solves the QP on the working
    /// set, re-solves if its step violates the linearisation of a screened-out row, takes the
    /// QP multipliers, checks for a stationary point of the violation in elastic mode and
    /// sets the merit weights. A failed QP resets B once per iteration.
    fn qp_step(&mut self, it: &mut Iteration) -> QpStep {
        if let Some(out) = self.time_limit_reached("") {
            return QpStep::GiveUp(out);
        }
        let (sol, elastic) = match self.solve_subproblem() {
            Ok(v) => v,
            Err(msg) => {
                if let Some(out) = self.time_limit_reached(" (in a QP)") {
                    return QpStep::GiveUp(out);
                }
                if it.resets == 0 {
                    it.resets += 1;
                    self.hess.reset();
                    return QpStep::Retry;
                }
                return QpStep::GiveUp(outcome(SqpStatus::NumericalFailure, msg));
            }
        };
        if self.add_violated_linearisations(&sol.d) {
            return QpStep::Retry;
        }
        self.set_qp_multipliers(&sol);
        if elastic && it.viol > self.set.tol_feasibility {
            it.stuck = self.violation_stationarity(&sol.d, it.theta);
        }
        let dphi = self.update_merit_weights(&sol.d);
        QpStep::Step(Step {
            d: sol.d,
            elastic,
            dphi,
        })
    }

    /// Solves the QP for the current working set; falls back to the elastic QP (NW §18.3,
    /// eq. (18.52)) with a penalty of at least 10‖(λ, ν)‖∞, raised ×10 while the slacks stay
    /// non-zero, up to `elastic_penalty_max`. Returns the solution and whether it is elastic.
    fn solve_subproblem(&mut self) -> Result<(QpSolution, bool), String> {
        self.work.rows.clear();
        self.work
            .rows
            .extend((0..self.data.m).filter(|&i| self.work.in_qp[i]));
        let sol = self.qp(Rhs::Current, None);
        let first_failure = match &sol.status {
            QpStatus::Solved => return Ok((sol, false)),
            QpStatus::Infeasible => "infeasible".to_string(),
            QpStatus::Failed(m) => m.clone(),
        };
        let lmax = self
            .mult
            .lam
            .iter()
            .chain(&self.mult.nu)
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let mu_max = self.set.elastic_penalty_max * self.data.scale;
        self.merit.elastic = self.merit.elastic.max(10.0 * lmax).min(mu_max);
        let tol = self.set.tol_feasibility;
        loop {
            let sol = self.qp(Rhs::Current, Some(self.merit.elastic));
            match &sol.status {
                QpStatus::Solved => {
                    if sol.slack_sum > tol && self.merit.elastic < mu_max {
                        self.merit.elastic = (10.0 * self.merit.elastic).min(mu_max);
                        continue;
                    }
                    return Ok((sol, true));
                }
                QpStatus::Infeasible | QpStatus::Failed(_) => {
                    let msg = match &sol.status {
                        QpStatus::Failed(m) => m.clone(),
                        _ => "elastic QP reported infeasible".into(),
                    };
                    return Err(format!(
                        "QP failed ({first_failure}); elastic QP failed ({msg})"
                    ));
                }
            }
        }
    }

    /// One Clarabel QP (`qp::solve_qp`) with B, ∇f and the Jacobians at x_k, the working set,
    /// the step box and the right-hand side `rhs`; `elastic` is the slack penalty.
    fn qp(&mut self, rhs: Rhs, elastic: Option<f64>) -> QpSolution {
        self.info.qp_solves += 1;
        let remaining = self.set.time_limit - self.elapsed();
        let (cur, work) = (&self.pts.cur, &self.work);
        let (c, h) = match rhs {
            Rhs::Current => (&cur.c, &cur.h),
            Rhs::Corrected => (&work.c_soc, &work.h_soc),
        };
        let data = QpData {
            n: self.data.n,
            hess: self.hess.bfgs.matrix(),
            grad: &cur.g,
            c,
            jc: &cur.jc,
            rows: &work.rows,
            h,
            jh: &cur.jh,
            d_lo: &work.d_lo,
            d_hi: &work.d_hi,
            elastic,
            max_iter: self.set.qp_max_iter,
            time_limit: if remaining.is_finite() {
                remaining
            } else {
                f64::INFINITY
            },
        };
        solve_qp(&data)
    }

    /// Constraint generation: adds the screened-out rows whose linearisation the step d
    /// violates; true if any was added.
    fn add_violated_linearisations(&mut self, d: &[f64]) -> bool {
        let (n, cur) = (self.data.n, &self.pts.cur);
        let mut added = false;
        for i in 0..self.data.m {
            if !self.work.in_qp[i] {
                let lin = cur.c[i] + dot(&cur.jc[i * n..(i + 1) * n], d);
                if lin > 0.0 {
                    self.work.in_qp[i] = true;
                    added = true;
                }
            }
        }
        added
    }

    /// Adds the screened-out rows violated at the trial point; true if any was added.
    fn reinclude_violated_rows(&mut self) -> bool {
        let mut added = false;
        for i in 0..self.data.m {
            if !self.work.in_qp[i] && self.pts.trial.c[i] > 0.0 {
                self.work.in_qp[i] = true;
                added = true;
            }
        }
        added
    }

    /// The QP's multipliers on all rows (0 for rows outside the working set, clipped at 0).
    fn set_qp_multipliers(&mut self, sol: &QpSolution) {
        self.mult_qp.lam.iter_mut().for_each(|v| *v = 0.0);
        for (t, &i) in self.work.rows.iter().enumerate() {
            self.mult_qp.lam[i] = sol.lam[t].max(0.0);
        }
        self.mult_qp.nu.copy_from_slice(&sol.nu);
    }

    /// Elastic mode at an infeasible x_k: the predicted reduction of the linearised ℓ1
    /// violation `θ − Σ(c + Jd)⁺ − Σ|h + J_h d|`. At the largest penalty and a prediction
    /// ≤ 1e-6·max(θ, 1), x_k is first-order stationary for the violation: returns the
    /// message. Confirmed by [`Sqp::progress_test`] only if the step (which may still use
    /// curvature, e.g. off a local maximum of the violation) fails to reduce it.
    fn violation_stationarity(&self, d: &[f64], theta: f64) -> Option<String> {
        let (n, cur) = (self.data.n, &self.pts.cur);
        let mut lin = 0.0;
        for i in 0..self.data.m {
            lin += (cur.c[i] + dot(&cur.jc[i * n..(i + 1) * n], d)).max(0.0);
        }
        for j in 0..self.data.q {
            lin += (cur.h[j] + dot(&cur.jh[j * n..(j + 1) * n], d)).abs();
        }
        let pred = theta - lin;
        let at_max = self.merit.elastic >= self.set.elastic_penalty_max * self.data.scale;
        (at_max && pred <= 1e-6 * theta.max(1.0)).then(|| {
            format!(
                "stationary point of the constraint violation \
                 (ℓ1 violation {theta:.3e}, predicted reduction {pred:.1e})"
            )
        })
    }

    /// Merit weights for the step d: Powell's rule with the QP multipliers, then, if
    /// `Dφ > −½dᵀBd`, raised row-wise (NW eq. (18.36)). Returns Dφ.
    fn update_merit_weights(&mut self, d: &[f64]) -> f64 {
        self.merit.powell_update(&self.mult_qp);
        let cur = &self.pts.cur;
        let dbd = quad(self.hess.bfgs.matrix(), d);
        let mut dphi = self.merit.directional_derivative(cur, d);
        if dphi > -0.5 * dbd {
            self.merit.raise(cur, d, dphi + 0.5 * dbd);
            dphi = self.merit.directional_derivative(cur, d);
        }
        dphi
    }

    /// Line-search phase on the ℓ1 merit: a null step if d ≈ 0; a short step whose Dφ lost
    /// its sign to the QP's round-off is accepted if the merit does not rise beyond round-off;
    /// a non-descent step fails; otherwise Armijo backtracking ([`Sqp::backtrack`]).
    fn line_search<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        step: &Step,
        it: &mut Iteration,
    ) -> LineSearch {
        let d = &step.d;
        let dnorm = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let xnorm = self.pts.cur.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if dnorm <= 1e-12 * (1.0 + xnorm) {
            // Null step: x is a QP-KKT point; take the new multipliers.
            return LineSearch::NullStep;
        }
        if !(step.dphi < 0.0) && dnorm <= 1e-6 * (1.0 + xnorm) {
            return self.round_off_step(p, d);
        }
        if !(step.dphi < 0.0) {
            return LineSearch::Failed(Failure::NotDescent { dphi: step.dphi });
        }
        self.backtrack(p, step, it, dnorm)
    }

    /// A short step with `Dφ ≥ 0` from round-off: x + d accepted if
    /// `φ(x+d) ≤ φ(x) + 1e-12(1 + |φ(x)|)`, else a null step.
    fn round_off_step<P: Problem + ?Sized>(&mut self, p: &mut P, d: &[f64]) -> LineSearch {
        let cur = &self.pts.cur;
        let phi0 = self.merit.value(cur.f, &cur.c, &cur.h);
        self.pts.set_trial(&self.data, d, 1.0);
        let ok = match eval_values(p, &mut self.pts.trial, &mut self.info.evals) {
            Ok(ft) => {
                let phit = self.merit.value(ft, &self.pts.trial.c, &self.pts.trial.h);
                phit <= phi0 + 1e-12 * (1.0 + phi0.abs())
            }
            Err(_) => false,
        };
        if ok && self.accept_trial(p) {
            LineSearch::Accepted { alpha: 1.0 }
        } else {
            LineSearch::NullStep
        }
    }

    /// Armijo backtracking `φ(x+αd) ≤ φ(x) + 1e-4·α·Dφ` (NW eq. (18.28)) by safeguarded
    /// quadratic interpolation; evaluation errors shrink α ×¼; at α = 1 a second-order
    /// correction; at the first trial point, screened-out rows it violates are re-included.
    fn backtrack<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        step: &Step,
        it: &mut Iteration,
        dnorm: f64,
    ) -> LineSearch {
        let (d, dphi) = (&step.d[..], step.dphi);
        let cur = &self.pts.cur;
        let phi0 = self.merit.value(cur.f, &cur.c, &cur.h);
        let mut alpha = 1.0f64;
        let mut soc_tried = !self.set.second_order_correction;
        self.work.step.copy_from_slice(d);
        let mut first = true;
        let mut backtracks = 0usize;
        loop {
            if let Some(out) = self
                .eval_limit_reached()
                .or_else(|| self.time_limit_reached(""))
            {
                return LineSearch::Stop(out);
            }
            if alpha < 1e-12 || backtracks > 60 {
                return LineSearch::Failed(Failure::LineSearch { dnorm, dphi });
            }
            self.pts.set_trial(&self.data, &self.work.step, alpha);
            let ft = match eval_values(p, &mut self.pts.trial, &mut self.info.evals) {
                Ok(v) => v,
                Err(_) => {
                    first = false;
                    alpha *= 0.25;
                    backtracks += 1;
                    continue;
                }
            };
            if first && it.reinclusions < 20 && self.reinclude_violated_rows() {
                it.reinclusions += 1;
                return LineSearch::ReincludeRows;
            }
            first = false;
            let phit = self.merit.value(ft, &self.pts.trial.c, &self.pts.trial.h);
            let mut ok = phit <= phi0 + 1e-4 * alpha * dphi;
            if !ok && !soc_tried && alpha == 1.0 {
                soc_tried = true;
                ok = self.second_order_correction(p, step, it.theta, phi0);
            }
            if ok {
                if self.accept_trial(p) {
                    return LineSearch::Accepted { alpha };
                }
                alpha *= 0.25;
                backtracks += 1;
                self.work.step.copy_from_slice(d);
                continue;
            }
            alpha = interpolate(alpha, phi0, phit, dphi);
            backtracks += 1;
        }
    }

    /// Second-order correction (NW §15.6, eq. (15.36); Maratos effect) after the full step
    /// was rejected: if the ℓ1 violation grew beyond `theta`, re-solves the QP with
    /// `c ← c(x+d) − Jd` and tries x + d̂ once against the Armijo test at α = 1. True if
    /// accepted (then the trial point and the search direction are those of d̂); else the
    /// trial values of the plain step are restored.
    fn second_order_correction<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        step: &Step,
        theta: f64,
        phi0: f64,
    ) -> bool {
        let theta_t = violation_l1(&self.pts.trial.c, &self.pts.trial.h);
        if !(theta_t > theta) {
            return false;
        }
        let Some(dsoc) = self.soc_step(&step.d, step.elastic) else {
            return false;
        };
        let saved_f = self.pts.trial.f;
        self.work.saved_c.copy_from_slice(&self.pts.trial.c);
        self.work.saved_h.copy_from_slice(&self.pts.trial.h);
        self.pts.set_trial(&self.data, &dsoc, 1.0);
        let mut ok = false;
        if let Ok(fs) = eval_values(p, &mut self.pts.trial, &mut self.info.evals) {
            let phis = self.merit.value(fs, &self.pts.trial.c, &self.pts.trial.h);
            if phis <= phi0 + 1e-4 * step.dphi {
                self.work.step.copy_from_slice(&dsoc);
                ok = true;
            }
        }
        if !ok {
            // Back to the plain step for backtracking.
            self.pts.trial.f = saved_f;
            self.pts.trial.c.copy_from_slice(&self.work.saved_c);
            self.pts.trial.h.copy_from_slice(&self.work.saved_h);
        }
        ok
    }

    /// The corrected step d̂ (NW eq. (15.36)): the QP with `c ← c(x+d) − Jd`,
    /// `h ← h(x+d) − J_h d`; `None` unless it is solved.
    fn soc_step(&mut self, d: &[f64], elastic: bool) -> Option<Vec<f64>> {
        let (n, cur, trial) = (self.data.n, &self.pts.cur, &self.pts.trial);
        for i in 0..self.data.m {
            self.work.c_soc[i] = trial.c[i] - dot(&cur.jc[i * n..(i + 1) * n], d);
        }
        for j in 0..self.data.q {
            self.work.h_soc[j] = trial.h[j] - dot(&cur.jh[j * n..(j + 1) * n], d);
        }
        let penalty = if elastic {
            Some(self.merit.elastic)
        } else {
            None
        };
        let sol = self.qp(Rhs::Corrected, penalty);
        match sol.status {
            QpStatus::Solved => Some(sol.d),
            _ => None,
        }
    }

    /// Accepts the trial point: values and derivatives there into `Points::new`; false if
    /// the evaluation fails.
    fn accept_trial<P: Problem + ?Sized>(&mut self, p: &mut P) -> bool {
        self.pts.new.x.copy_from_slice(&self.pts.trial.x);
        eval_derivatives(p, &mut self.pts.new, &mut self.info.deriv_evals).is_ok()
    }

    /// Gives up on this attempt's step: resets B and retries (`None`; at most twice per
    /// iteration, and only if B holds updates), else ends the solve — locally infeasible in
    /// elastic mode at an infeasible x_k, a numerical failure otherwise.
    fn give_up(&mut self, it: &mut Iteration, elastic: bool, why: Failure) -> Option<Outcome> {
        if !self.hess.bfgs.is_fresh() && it.resets < 2 {
            it.resets += 1;
            self.hess.reset();
            return None;
        }
        let infeasible = elastic && it.viol > self.set.tol_feasibility;
        Some(match why {
            Failure::NotDescent { .. } if infeasible => outcome(
                SqpStatus::LocallyInfeasible,
                "no descent direction for the violation in elastic mode",
            ),
            Failure::NotDescent { dphi } => outcome(
                SqpStatus::NumericalFailure,
                format!("QP step is not a descent direction (Dφ = {dphi:.3e})"),
            ),
            Failure::LineSearch { .. } if infeasible => outcome(
                SqpStatus::LocallyInfeasible,
                "line search failed in elastic mode: no reduction of the violation",
            ),
            Failure::LineSearch { dnorm, dphi } => outcome(
                SqpStatus::NumericalFailure,
                format!("line search failed (‖d‖∞ = {dnorm:.3e}, Dφ = {dphi:.3e})"),
            ),
        })
    }

    /// Hessian update phase after an accepted step ([`Hessian::update`]).
    fn update_hessian<P: Problem + ?Sized>(&mut self, p: &mut P) {
        self.hess.update(
            p,
            &self.pts.cur,
            &self.pts.new,
            &self.mult_qp,
            self.set.verbose,
        );
    }

    /// λ_{k+1} = λ_QP (NW eq. (18.11)'s multipliers) and the KKT error at the current point.
    fn take_qp_multipliers(&mut self) {
        std::mem::swap(&mut self.mult, &mut self.mult_qp);
        self.update_kkt();
    }

    /// Progress test after the step: three null steps in a row without convergence are a
    /// numerical failure; a stationary point of the violation ([`Sqp::violation_stationarity`])
    /// whose step, twice in a row, does not reduce the violation is local infeasibility.
    fn progress_test(&mut self, it: &Iteration) -> Option<Outcome> {
        if self.info.tiny_steps >= 3 {
            return Some(outcome(
                SqpStatus::NumericalFailure,
                format!("null QP steps but KKT error {:.3e}", self.info.kkt),
            ));
        }
        let theta_after = violation_l1(&self.pts.cur.c, &self.pts.cur.h);
        match &it.stuck {
            Some(msg) if theta_after >= it.theta - 1e-6 * it.theta.max(1.0) => {
                self.info.infeasible_stalls += 1;
                if self.info.infeasible_stalls >= 2 {
                    return Some(outcome(SqpStatus::LocallyInfeasible, msg.clone()));
                }
            }
            _ => self.info.infeasible_stalls = 0,
        }
        None
    }

    /// Rows kept in the next working set: rows of this QP with a significant multiplier or
    /// nearly active at the new point.
    fn keep_active_rows(&mut self) {
        let lam = &self.mult.lam;
        let lmax = lam.iter().fold(1.0f64, |a, v| a.max(*v));
        for i in 0..self.data.m {
            self.work.active_last[i] = self.work.in_qp[i]
                && (lam[i] > 1e-8 * lmax || self.pts.cur.c[i] >= -1e-6 * (1.0 + lmax));
        }
    }

    /// Reporting phase, iteration 0: the starting point.
    fn report_start(&mut self, progress: &mut dyn FnMut(&IterationLog)) {
        let cur = &self.pts.cur;
        let entry = IterationLog {
            iter: 0,
            f: cur.f,
            violation: violation(&cur.c, &cur.h),
            step_norm: 0.0,
            kkt: self.info.kkt,
            alpha: 0.0,
            qp_rows: 0,
            merit: cur.f,
        };
        self.report(entry, progress);
    }

    /// Reporting phase, iteration k ≥ 1: the new point, the step (`alpha` = 0 for a null
    /// step) and the QP's row count.
    fn report_step(&mut self, alpha: f64, qp_rows: usize, progress: &mut dyn FnMut(&IterationLog)) {
        let cur = &self.pts.cur;
        let step_norm = self.hess.s.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let entry = IterationLog {
            iter: self.info.iterations,
            f: cur.f,
            violation: violation(&cur.c, &cur.h),
            step_norm: if alpha > 0.0 { step_norm } else { 0.0 },
            kkt: self.info.kkt,
            alpha,
            qp_rows,
            merit: self.merit.value(cur.f, &cur.c, &cur.h),
        };
        self.report(entry, progress);
    }

    /// One log line (verbose: on stderr), the progress callback and the log.
    fn report(&mut self, entry: IterationLog, progress: &mut dyn FnMut(&IterationLog)) {
        if self.set.verbose {
            if entry.iter == 0 {
                eprintln!(
                    "{:>5} {:>16} {:>10} {:>10} {:>10} {:>8} {:>5} {:>16}",
                    "iter", "f", "viol", "step", "kkt", "alpha", "rows", "merit"
                );
            }
            eprintln!(
                "{:>5} {:>16.9e} {:>10.3e} {:>10.3e} {:>10.3e} {:>8.2e} {:>5} {:>16.9e}",
                entry.iter,
                entry.f,
                entry.violation,
                entry.step_norm,
                entry.kkt,
                entry.alpha,
                entry.qp_rows,
                entry.merit
            );
        }
        progress(&entry);
        self.info.log.push(entry);
    }

    /// The result: the current point, its multipliers, the counters and the log.
    fn finish(self, out: Outcome) -> SqpResult {
        let viol = if self.info.started {
            violation(&self.pts.cur.c, &self.pts.cur.h)
        } else {
            f64::NAN
        };
        SqpResult {
            status: out.status,
            message: out.message,
            x: self.pts.cur.x,
            f: self.pts.cur.f,
            max_violation: viol,
            kkt_error: self.info.kkt,
            lambda_ineq: self.mult.lam,
            lambda_eq: self.mult.nu,
            iterations: self.info.iterations,
            evaluations: self.info.evals,
            derivative_evaluations: self.info.deriv_evals,
            qp_solves: self.info.qp_solves,
            seconds: self.info.start.elapsed().as_secs_f64(),
            log: self.info.log,
            hessian: self.hess.bfgs.matrix().to_vec(),
        }
    }
}

/// Values at `pt.x` into `pt` (f, c, h); checks finiteness.
fn eval_values<P: Problem + ?Sized>(
    p: &mut P,
    pt: &mut Point,
    counter: &mut usize,
) -> Result<f64, String> {
    *counter += 1;
    let f = p.eval(&pt.x, &mut pt.c, &mut pt.h).map_err(|e| e.0)?;
    if !f.is_finite() || pt.c.iter().chain(&pt.h).any(|v| !v.is_finite()) {
        return Err("non-finite value".into());
    }
    pt.f = f;
    Ok(f)
}

/// Values and derivatives at `pt.x` into `pt`; checks finiteness.
fn eval_derivatives<P: Problem + ?Sized>(
    p: &mut P,
    pt: &mut Point,
    counter: &mut usize,
) -> Result<(), String> {
    *counter += 1;
    let f = p
        .eval_with_derivatives(
            &pt.x, &mut pt.c, &mut pt.h, &mut pt.g, &mut pt.jc, &mut pt.jh,
        )
        .map_err(|e| e.0)?;
    pt.f = f;
    if !f.is_finite() {
        return Err(format!("objective is {f}"));
    }
    if let Some(i) = pt.c.iter().position(|v| !v.is_finite()) {
        return Err(format!("inequality row {} is {}", p.ineq_name(i), pt.c[i]));
    }
    if let Some(j) = pt.h.iter().position(|v| !v.is_finite()) {
        return Err(format!("equality row {} is {}", p.eq_name(j), pt.h[j]));
    }
    let all = pt.g.iter().chain(&pt.jc).chain(&pt.jh);
    if all.clone().any(|v| !v.is_finite()) {
        return Err("non-finite derivative".into());
    }
    Ok(())
}

/// Safeguarded quadratic interpolation for backtracking (NW §3.5): the minimiser of the
/// quadratic through φ(0), Dφ and φ(α), kept in [0.1α, 0.5α].
fn interpolate(alpha: f64, phi0: f64, phit: f64, dphi: f64) -> f64 {
    let denom = 2.0 * (phit - phi0 - dphi * alpha);
    let mut an = if denom > 0.0 {
        -dphi * alpha * alpha / denom
    } else {
        0.5 * alpha
    };
    if !an.is_finite() {
        an = 0.5 * alpha;
    }
    an.clamp(0.1 * alpha, 0.5 * alpha)
}

/// `max(c_i⁺, |h_j|)`.
fn violation(c: &[f64], h: &[f64]) -> f64 {
    let vc = c.iter().fold(0.0f64, |a, &v| a.max(v));
    h.iter().fold(vc, |a, &v| a.max(v.abs()))
}

/// `Σc_i⁺ + Σ|h_j|`.
fn violation_l1(c: &[f64], h: &[f64]) -> f64 {
    c.iter().map(|v| v.max(0.0)).sum::<f64>() + h.iter().map(|v| v.abs()).sum::<f64>()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// dᵀBd for row-major B.
fn quad(b: &[f64], d: &[f64]) -> f64 {
    let n = d.len();
    (0..n).map(|i| d[i] * dot(&b[i * n..(i + 1) * n], d)).sum()
}
