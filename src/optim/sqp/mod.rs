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

use super::active_set::{solve_on_active_set, ActiveSet};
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
    /// Solve each QP first from the last one's active set (`optim::active_set`), keeping the
    /// step only when its KKT conditions certify it; `false` sends every QP to Clarabel.
    pub qp_active_set: bool,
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
            qp_active_set: true,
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
    /// Of those, the ones certified on the last QP's active set (`optim::active_set`); the
    /// others went to Clarabel.
    pub qp_active_set: usize,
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

mod iteration_end;
mod line_search;
mod qp_step;
mod state;

use line_search::*;
use qp_step::Step;
use state::*;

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
                qp_active_set: 0,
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
}
