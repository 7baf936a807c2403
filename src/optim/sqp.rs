//! Line-search SQP with Clarabel QP steps (NW Algorithm 18.3, with Powell's penalty
//! weights, second-order correction, an elastic mode and row screening).
//!
//! Per iteration k:
//! 1. **QP** (NW eq. (18.11)) `min ½dᵀBd + ∇fᵀd s.t. c_W + J_W d ≤ 0, h + J_h d = 0,
//!    l ≤ x + d ≤ u, |d_i| ≤ Δ·max(1,|x_i|)` where W holds the rows with `c_i ≥ −screen_margin`
//!    and the rows active at the previous QP (row screening; rows whose linearisation the
//!    step violates, or that are violated at the trial point, are added and the QP re-solved).
//! 2. **Elastic mode** (NW §18.3, eq. (18.52); Fletcher's Sℓ1QP): if the QP is infeasible
//!    (or Clarabel fails), ℓ1-penalised slacks make it feasible; the penalty grows ×10 while the
//!    slacks stay non-zero. If at the largest penalty the step cannot reduce the linearised
//!    ℓ1 violation, x is a stationary point of the violation: `LocallyInfeasible`.
//! 3. **Merit** `φ = f + Σμ_i max(0,c_i) + Σν_j|h_j|` with Powell's weights
//!    `μ_i ← max(|λ_i|, ½(μ_i + |λ_i|))`; Armijo backtracking on the exact directional
//!    derivative, with quadratic interpolation; evaluation errors shrink the step ×¼.
//! 4. **Second-order correction** (NW §15.6, eq. (15.36), Maratos effect): when the full step is
//!    rejected and the violation grew, the QP is re-solved with `c ← c(x+d) − Jd` and `x + d̂`
//!    tried once.
//! 5. **Hessian**: dense damped BFGS of ∇ₓL (NW Procedure 18.2), reset on line-search failure
//!    or when cond(B) > 1e10.
//! 6. **Stop** on the first-order KKT conditions (NW Theorem 12.1), scaled by
//!    `max(1, ‖∇f(x₀)‖∞)`.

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
    /// Evaluation at x₀ failed, the QP could not be solved, or the line search stalled.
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
/// `progress` is called once per iteration.
pub fn solve<P: Problem + ?Sized>(
    p: &mut P,
    x0: Option<&[f64]>,
    settings: &SqpSettings,
    progress: &mut dyn FnMut(&IterationLog),
) -> SqpResult {
    let start = Instant::now();
    let mut s = Sqp::new(p, settings, start);
    let outcome = s.run(p, x0, progress);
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

/// Current iterate: values and derivatives.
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

/// Solver workspace (allocated once per solve).
struct Sqp<'s> {
    set: &'s SqpSettings,
    start: Instant,
    n: usize,
    m: usize,
    q: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
    cur: Point,
    new: Point,
    /// Trial point values (x, f, c, h only).
    trial: Point,
    lam: Vec<f64>,
    nu: Vec<f64>,
    lam_new: Vec<f64>,
    nu_new: Vec<f64>,
    mu_w: Vec<f64>,
    nu_w: Vec<f64>,
    mu_w_prev: Vec<f64>,
    nu_w_prev: Vec<f64>,
    in_qp: Vec<bool>,
    active_last: Vec<bool>,
    rows: Vec<usize>,
    d_lo: Vec<f64>,
    d_hi: Vec<f64>,
    c_soc: Vec<f64>,
    h_soc: Vec<f64>,
    sv: Vec<f64>,
    yv: Vec<f64>,
    bfgs: DampedBfgs,
    /// Structured quasi-Newton: the problem provides C(x) ≈ ∇²f (Gauss–Newton), B = C + A.
    structured: bool,
    /// C at the current point and at the new point.
    c_cur: Vec<f64>,
    c_new: Vec<f64>,
    scale: f64,
    mu_elastic: f64,
    kkt: f64,
    iterations: usize,
    evals: usize,
    deriv_evals: usize,
    qp_solves: usize,
    log: Vec<IterationLog>,
    started: bool,
}

impl<'s> Sqp<'s> {
    fn new<P: Problem + ?Sized>(p: &P, set: &'s SqpSettings, start: Instant) -> Self {
        let (n, m, q) = (p.num_vars(), p.num_ineq(), p.num_eq());
        Sqp {
            set,
            start,
            n,
            m,
            q,
            lo: vec![f64::NEG_INFINITY; n],
            hi: vec![f64::INFINITY; n],
            cur: Point::new(n, m, q),
            new: Point::new(n, m, q),
            trial: Point::new(n, m, q),
            lam: vec![0.0; m],
            nu: vec![0.0; q],
            lam_new: vec![0.0; m],
            nu_new: vec![0.0; q],
            mu_w: vec![0.0; m],
            nu_w: vec![0.0; q],
            mu_w_prev: vec![0.0; m],
            nu_w_prev: vec![0.0; q],
            in_qp: vec![false; m],
            active_last: vec![false; m],
            rows: Vec::with_capacity(m),
            d_lo: vec![0.0; n],
            d_hi: vec![0.0; n],
            c_soc: vec![0.0; m],
            h_soc: vec![0.0; q],
            sv: vec![0.0; n],
            yv: vec![0.0; n],
            bfgs: DampedBfgs::new(n),
            structured: false,
            c_cur: Vec::new(),
            c_new: Vec::new(),
            scale: 1.0,
            mu_elastic: 0.0,
            kkt: f64::INFINITY,
            iterations: 0,
            evals: 0,
            deriv_evals: 0,
            qp_solves: 0,
            log: Vec::new(),
            started: false,
        }
    }

    fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn violation(c: &[f64], h: &[f64]) -> f64 {
        let vc = c.iter().fold(0.0f64, |a, &v| a.max(v));
        h.iter().fold(vc, |a, &v| a.max(v.abs()))
    }

    fn violation_l1(c: &[f64], h: &[f64]) -> f64 {
        c.iter().map(|v| v.max(0.0)).sum::<f64>() + h.iter().map(|v| v.abs()).sum::<f64>()
    }

    fn merit(&self, f: f64, c: &[f64], h: &[f64]) -> f64 {
        let pc: f64 = c.iter().zip(&self.mu_w).map(|(v, w)| w * v.max(0.0)).sum();
        let ph: f64 = h.iter().zip(&self.nu_w).map(|(v, w)| w * v.abs()).sum();
        f + pc + ph
    }

    /// Values at `trial.x`; checks finiteness.
    fn eval_trial<P: Problem + ?Sized>(&mut self, p: &mut P) -> Result<f64, String> {
        self.evals += 1;
        let t = &mut self.trial;
        let f = p.eval(&t.x, &mut t.c, &mut t.h).map_err(|e| e.0)?;
        if !f.is_finite() || t.c.iter().chain(&t.h).any(|v| !v.is_finite()) {
            return Err("non-finite value".into());
        }
        t.f = f;
        Ok(f)
    }

    /// Values and derivatives at `x` into `pt`; checks finiteness.
    fn eval_derivs<P: Problem + ?Sized>(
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

    /// Scaled KKT error at `pt` with multipliers (lam, nu): max of projected stationarity
    /// and complementarity / dual infeasibility, divided by `scale`. Also returns them apart.
    fn kkt_error(&self, pt: &Point, lam: &[f64], nu: &[f64]) -> (f64, f64) {
        let n = self.n;
        let mut stat = 0.0f64;
        for k in 0..n {
            let mut r = pt.g[k];
            for (i, &l) in lam.iter().enumerate() {
                if l != 0.0 {
                    r += l * pt.jc[i * n + k];
                }
            }
            for (j, &v) in nu.iter().enumerate() {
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
        for (i, &l) in lam.iter().enumerate() {
            comp = comp.max((l * pt.c[i]).abs()).max(-l);
        }
        (stat / self.scale, comp / self.scale)
    }

    fn converged(&self, stat: f64, comp: f64, viol: f64) -> bool {
        viol <= self.set.tol_feasibility
            && stat <= self.set.tol_stationarity
            && comp <= self.set.tol_complementarity
    }

    fn run<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        x0: Option<&[f64]>,
        progress: &mut dyn FnMut(&IterationLog),
    ) -> Outcome {
        let (n, m, q) = (self.n, self.m, self.q);
        // Starting point and bounds.
        p.bounds(&mut self.lo, &mut self.hi);
        for k in 0..n {
            if self.lo[k].is_nan() || self.hi[k].is_nan() || self.lo[k] > self.hi[k] {
                return outcome(
                    SqpStatus::NumericalFailure,
                    format!("inconsistent bounds on {}", p.var_name(k)),
                );
            }
        }
        match x0 {
            Some(x0) if x0.len() != n => {
                return outcome(
                    SqpStatus::NumericalFailure,
                    format!("x0 has length {}, problem has {n} variables", x0.len()),
                )
            }
            Some(x0) => self.cur.x.copy_from_slice(x0),
            None => p.initial_point(&mut self.cur.x),
        }
        if let Some(k) = self.cur.x.iter().position(|v| !v.is_finite()) {
            return outcome(
                SqpStatus::NumericalFailure,
                format!("x0: {} is not finite", p.var_name(k)),
            );
        }
        for k in 0..n {
            self.cur.x[k] = self.cur.x[k].clamp(self.lo[k], self.hi[k]);
        }
        if let Err(e) = Self::eval_derivs(p, &mut self.cur, &mut self.deriv_evals) {
            return outcome(
                SqpStatus::NumericalFailure,
                format!("evaluation at x0 failed: {e}"),
            );
        }
        self.started = true;
        self.c_cur = vec![0.0; n * n];
        self.structured =
            p.objective_hessian(&mut self.c_cur) && self.c_cur.iter().all(|v| v.is_finite());
        if self.structured {
            self.c_new = vec![0.0; n * n];
            self.reset_hessian();
        }
        self.scale = self.cur.g.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        self.mu_elastic = self.set.elastic_penalty_init * self.scale;
        let (stat, comp) = self.kkt_error(&self.cur, &self.lam, &self.nu);
        self.kkt = stat.max(comp);
        let viol0 = Self::violation(&self.cur.c, &self.cur.h);
        let log0 = IterationLog {
            iter: 0,
            f: self.cur.f,
            violation: viol0,
            step_norm: 0.0,
            kkt: self.kkt,
            alpha: 0.0,
            qp_rows: 0,
            merit: self.cur.f,
        };
        self.report(&log0, progress);
        let mut stat_comp = (stat, comp);
        let mut tiny_steps = 0usize;
        let mut infeasible_stalls = 0usize;

        loop {
            let viol = Self::violation(&self.cur.c, &self.cur.h);
            if self.converged(stat_comp.0, stat_comp.1, viol) {
                return outcome(SqpStatus::Optimal, "KKT conditions satisfied");
            }
            if self.iterations >= self.set.max_iter {
                return outcome(
                    SqpStatus::IterationLimit,
                    format!("{} iterations", self.iterations),
                );
            }
            if self.evals + self.deriv_evals >= self.set.max_evals {
                return outcome(
                    SqpStatus::IterationLimit,
                    format!("{} evaluations", self.evals + self.deriv_evals),
                );
            }
            if self.elapsed() >= self.set.time_limit {
                return outcome(SqpStatus::TimeLimit, format!("{:.3} s", self.elapsed()));
            }
            self.iterations += 1;

            // Working set (row screening) and step box.
            for i in 0..m {
                self.in_qp[i] = self.cur.c[i] >= -self.set.screen_margin || self.active_last[i];
            }
            for k in 0..n {
                let delta = self.set.trust_radius * self.cur.x[k].abs().max(1.0);
                self.d_lo[k] = (self.lo[k] - self.cur.x[k]).max(-delta).min(0.0);
                self.d_hi[k] = (self.hi[k] - self.cur.x[k]).min(delta).max(0.0);
            }

            self.mu_w_prev.copy_from_slice(&self.mu_w);
            self.nu_w_prev.copy_from_slice(&self.nu_w);
            let mut reinclusions = 0usize;
            let mut stuck = false;
            let mut stuck_msg = String::new();
            let theta_before = Self::violation_l1(&self.cur.c, &self.cur.h);
            let mut resets_this_iter = 0usize;
            // One attempt = QP + line search; re-included rows or a B reset start another.
            let accepted = 'attempt: loop {
                if self.elapsed() >= self.set.time_limit {
                    return outcome(SqpStatus::TimeLimit, format!("{:.3} s", self.elapsed()));
                }
                let (sol, elastic) = match self.step_qp() {
                    Ok(v) => v,
                    Err(msg) => {
                        if self.elapsed() >= self.set.time_limit {
                            return outcome(
                                SqpStatus::TimeLimit,
                                format!("{:.3} s (in a QP)", self.elapsed()),
                            );
                        }
                        if resets_this_iter == 0 {
                            resets_this_iter += 1;
                            self.reset_hessian();
                            continue 'attempt;
                        }
                        return outcome(SqpStatus::NumericalFailure, msg);
                    }
                };
                let d = sol.d;
                // Constraint generation: screened-out rows the linearised step violates.
                let mut added = false;
                for i in 0..m {
                    if !self.in_qp[i] {
                        let lin = self.cur.c[i] + dot(&self.cur.jc[i * n..(i + 1) * n], &d);
                        if lin > 0.0 {
                            self.in_qp[i] = true;
                            added = true;
                        }
                    }
                }
                if added {
                    continue 'attempt;
                }
                // QP multipliers on all rows.
                self.lam_new.iter_mut().for_each(|v| *v = 0.0);
                for (t, &i) in self.rows.iter().enumerate() {
                    self.lam_new[i] = sol.lam[t].max(0.0);
                }
                self.nu_new.copy_from_slice(&sol.nu);

                // Linearised ℓ1 violation: detects a stationary point of the violation.
                let theta = Self::violation_l1(&self.cur.c, &self.cur.h);
                if elastic && viol > self.set.tol_feasibility {
                    let mut lin = 0.0;
                    for i in 0..m {
                        lin += (self.cur.c[i] + dot(&self.cur.jc[i * n..(i + 1) * n], &d)).max(0.0);
                    }
                    for j in 0..q {
                        lin += (self.cur.h[j] + dot(&self.cur.jh[j * n..(j + 1) * n], &d)).abs();
                    }
                    let pred = theta - lin;
                    let at_max = self.mu_elastic >= self.set.elastic_penalty_max * self.scale;
                    // First-order stationary for the violation; confirmed below only if the
                    // step (which may still use curvature, e.g. off a local maximum of the
                    // violation) fails to reduce it.
                    stuck = at_max && pred <= 1e-6 * theta.max(1.0);
                    stuck_msg = format!(
                        "stationary point of the constraint violation \
                         (ℓ1 violation {theta:.3e}, predicted reduction {pred:.1e})"
                    );
                }

                // Powell's weights (from the previous iteration's, so a re-solve does not
                // apply the rule twice).
                for i in 0..m {
                    let l = self.lam_new[i].abs();
                    self.mu_w[i] = l.max(0.5 * (self.mu_w_prev[i] + l));
                }
                for j in 0..q {
                    let l = self.nu_new[j].abs();
                    self.nu_w[j] = l.max(0.5 * (self.nu_w_prev[j] + l));
                }
                let dbd = quad(self.bfgs.matrix(), &d);
                let mut dphi = self.directional_derivative(&d);
                if dphi > -0.5 * dbd {
                    self.raise_weights(&d, dphi + 0.5 * dbd);
                    dphi = self.directional_derivative(&d);
                }

                let dnorm = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let xnorm = self.cur.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                if dnorm <= 1e-12 * (1.0 + xnorm) {
                    // Null step: x is a QP-KKT point; take the new multipliers.
                    break 'attempt None;
                }
                // A short step whose Dφ lost its sign to the QP's round-off: accept it if the
                // merit does not rise beyond round-off, else treat it as a null step.
                let round_off_step = !(dphi < 0.0) && dnorm <= 1e-6 * (1.0 + xnorm);
                if round_off_step {
                    let phi0 = self.merit(self.cur.f, &self.cur.c, &self.cur.h);
                    self.set_trial(&d, 1.0);
                    let ok = match self.eval_trial(p) {
                        Ok(ft) => {
                            let phit = self.merit(ft, &self.trial.c, &self.trial.h);
                            phit <= phi0 + 1e-12 * (1.0 + phi0.abs())
                        }
                        Err(_) => false,
                    };
                    if !ok {
                        break 'attempt None;
                    }
                    self.new.x.copy_from_slice(&self.trial.x);
                    match Self::eval_derivs(p, &mut self.new, &mut self.deriv_evals) {
                        Ok(()) => break 'attempt Some(1.0),
                        Err(_) => break 'attempt None,
                    }
                }
                if !(dphi < 0.0) {
                    if !self.bfgs.is_fresh() && resets_this_iter < 2 {
                        resets_this_iter += 1;
                        self.reset_hessian();
                        continue 'attempt;
                    }
                    if elastic && viol > self.set.tol_feasibility {
                        return outcome(
                            SqpStatus::LocallyInfeasible,
                            "no descent direction for the violation in elastic mode",
                        );
                    }
                    return outcome(
                        SqpStatus::NumericalFailure,
                        format!("QP step is not a descent direction (Dφ = {dphi:.3e})"),
                    );
                }

                // Line search on the ℓ1 merit (Armijo, NW eq. (18.28)).
                let phi0 = self.merit(self.cur.f, &self.cur.c, &self.cur.h);
                let mut alpha = 1.0f64;
                let mut soc_tried = !self.set.second_order_correction;
                let mut step = d.clone();
                let mut first = true;
                let mut backtracks = 0usize;
                loop {
                    if self.evals + self.deriv_evals >= self.set.max_evals {
                        return outcome(
                            SqpStatus::IterationLimit,
                            format!("{} evaluations", self.evals + self.deriv_evals),
                        );
                    }
                    if self.elapsed() >= self.set.time_limit {
                        return outcome(SqpStatus::TimeLimit, format!("{:.3} s", self.elapsed()));
                    }
                    if alpha < 1e-12 || backtracks > 60 {
                        break;
                    }
                    self.set_trial(&step, alpha);
                    let ft = match self.eval_trial(p) {
                        Ok(v) => v,
                        Err(_) => {
                            first = false;
                            alpha *= 0.25;
                            backtracks += 1;
                            continue;
                        }
                    };
                    if first && reinclusions < 20 {
                        // A screened-out row violated at the full step: re-include, re-solve.
                        let mut added = false;
                        for i in 0..m {
                            if !self.in_qp[i] && self.trial.c[i] > 0.0 {
                                self.in_qp[i] = true;
                                added = true;
                            }
                        }
                        if added {
                            reinclusions += 1;
                            continue 'attempt;
                        }
                    }
                    first = false;
                    let phit = self.merit(ft, &self.trial.c, &self.trial.h);
                    let mut ok = phit <= phi0 + 1e-4 * alpha * dphi;
                    if !ok && !soc_tried && alpha == 1.0 {
                        soc_tried = true;
                        let theta_t = Self::violation_l1(&self.trial.c, &self.trial.h);
                        if theta_t > theta {
                            if let Some(dsoc) = self.soc_step(&d, elastic) {
                                let saved =
                                    (self.trial.f, self.trial.c.clone(), self.trial.h.clone());
                                self.set_trial(&dsoc, 1.0);
                                if let Ok(fs) = self.eval_trial(p) {
                                    let phis = self.merit(fs, &self.trial.c, &self.trial.h);
                                    if phis <= phi0 + 1e-4 * dphi {
                                        step.copy_from_slice(&dsoc);
                                        ok = true;
                                    }
                                }
                                if !ok {
                                    // Back to the plain step for backtracking.
                                    self.trial.f = saved.0;
                                    self.trial.c.copy_from_slice(&saved.1);
                                    self.trial.h.copy_from_slice(&saved.2);
                                }
                            }
                        }
                    }
                    if ok {
                        // Accept: derivatives at the new point.
                        self.new.x.copy_from_slice(&self.trial.x);
                        match Self::eval_derivs(p, &mut self.new, &mut self.deriv_evals) {
                            Ok(()) => break 'attempt Some(alpha),
                            Err(_) => {
                                alpha *= 0.25;
                                backtracks += 1;
                                step.copy_from_slice(&d);
                                continue;
                            }
                        }
                    }
                    // Backtrack by safeguarded quadratic interpolation.
                    let denom = 2.0 * (phit - phi0 - dphi * alpha);
                    let mut an = if denom > 0.0 {
                        -dphi * alpha * alpha / denom
                    } else {
                        0.5 * alpha
                    };
                    if !an.is_finite() {
                        an = 0.5 * alpha;
                    }
                    alpha = an.clamp(0.1 * alpha, 0.5 * alpha);
                    backtracks += 1;
                }
                // Line search failed.
                if !self.bfgs.is_fresh() && resets_this_iter < 2 {
                    resets_this_iter += 1;
                    self.reset_hessian();
                    continue 'attempt;
                }
                if elastic && viol > self.set.tol_feasibility {
                    return outcome(
                        SqpStatus::LocallyInfeasible,
                        "line search failed in elastic mode: no reduction of the violation",
                    );
                }
                return outcome(
                    SqpStatus::NumericalFailure,
                    format!("line search failed (‖d‖∞ = {dnorm:.3e}, Dφ = {dphi:.3e})"),
                );
            };

            let qp_rows = self.rows.len();
            let alpha = match accepted {
                None => {
                    if stuck {
                        return outcome(SqpStatus::LocallyInfeasible, stuck_msg);
                    }
                    tiny_steps += 1;
                    std::mem::swap(&mut self.lam, &mut self.lam_new);
                    std::mem::swap(&mut self.nu, &mut self.nu_new);
                    let (st, co) = self.kkt_error(&self.cur, &self.lam, &self.nu);
                    stat_comp = (st, co);
                    self.kkt = st.max(co);
                    if tiny_steps >= 3 {
                        return outcome(
                            SqpStatus::NumericalFailure,
                            format!("null QP steps but KKT error {:.3e}", self.kkt),
                        );
                    }
                    0.0
                }
                Some(alpha) => {
                    tiny_steps = 0;
                    // Damped BFGS with y = ∇L(x₊, λ₊) − ∇L(x, λ₊).
                    for k in 0..n {
                        self.sv[k] = self.new.x[k] - self.cur.x[k];
                        let mut y = self.new.g[k] - self.cur.g[k];
                        for i in 0..m {
                            let l = self.lam_new[i];
                            if l != 0.0 {
                                y += l * (self.new.jc[i * n + k] - self.cur.jc[i * n + k]);
                            }
                        }
                        for j in 0..q {
                            y += self.nu_new[j] * (self.new.jh[j * n + k] - self.cur.jh[j * n + k]);
                        }
                        self.yv[k] = y;
                    }
                    if self.structured {
                        // B = C(x) + A: move the known part to the new point, then update A
                        // by the secant condition on the whole Lagrangian.
                        if !p.objective_hessian(&mut self.c_new)
                            || self.c_new.iter().any(|v| !v.is_finite())
                        {
                            self.c_new.copy_from_slice(&self.c_cur);
                        }
                        for (a, b) in self.c_new.iter().zip(self.c_cur.iter_mut()) {
                            *b = a - *b;
                        }
                        self.bfgs.shift(&self.c_cur);
                        std::mem::swap(&mut self.c_cur, &mut self.c_new);
                        if !self.bfgs.is_positive_definite() {
                            self.reset_hessian();
                        }
                    }
                    self.bfgs.update(&self.sv, &self.yv);
                    // The Gauss–Newton part is legitimately ill-conditioned (flat directions):
                    // in the structured mode only a near-singular B is reset.
                    let cond_max = if self.structured { 1e14 } else { 1e10 };
                    if self.bfgs.condition_number() > cond_max {
                        if self.set.verbose {
                            eprintln!("B reset: cond {:.1e}", self.bfgs.condition_number());
                        }
                        self.reset_hessian();
                    }
                    std::mem::swap(&mut self.cur, &mut self.new);
                    std::mem::swap(&mut self.lam, &mut self.lam_new);
                    std::mem::swap(&mut self.nu, &mut self.nu_new);
                    let (st, co) = self.kkt_error(&self.cur, &self.lam, &self.nu);
                    stat_comp = (st, co);
                    self.kkt = st.max(co);
                    alpha
                }
            };
            // Local infeasibility: stationary for the violation and no actual reduction
            // of it, twice in a row.
            let theta_after = Self::violation_l1(&self.cur.c, &self.cur.h);
            if stuck && theta_after >= theta_before - 1e-6 * theta_before.max(1.0) {
                infeasible_stalls += 1;
                if infeasible_stalls >= 2 {
                    return outcome(SqpStatus::LocallyInfeasible, stuck_msg);
                }
            } else {
                infeasible_stalls = 0;
            }
            // Rows kept in the next working set.
            let lmax = self.lam.iter().fold(1.0f64, |a, v| a.max(*v));
            for i in 0..m {
                self.active_last[i] = self.in_qp[i]
                    && (self.lam[i] > 1e-8 * lmax || self.cur.c[i] >= -1e-6 * (1.0 + lmax));
            }
            let step_norm = self.sv.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let entry = IterationLog {
                iter: self.iterations,
                f: self.cur.f,
                violation: Self::violation(&self.cur.c, &self.cur.h),
                step_norm: if alpha > 0.0 { step_norm } else { 0.0 },
                kkt: self.kkt,
                alpha,
                qp_rows,
                merit: self.merit(self.cur.f, &self.cur.c, &self.cur.h),
            };
            self.report(&entry, progress);
        }
    }

    fn report(&mut self, entry: &IterationLog, progress: &mut dyn FnMut(&IterationLog)) {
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
        progress(entry);
        self.log.push(entry.clone());
    }

    /// Back to the initial Hessian approximation: I (rescaled at the next update), or in the
    /// structured mode C(x) + δI with δ a small fraction of C's mean diagonal.
    fn reset_hessian(&mut self) {
        if !self.structured {
            self.bfgs.reset();
            return;
        }
        let n = self.n;
        let trace: f64 = (0..n).map(|k| self.c_cur[k * n + k]).sum();
        let delta = (1e-6 * trace / n as f64).max(1e-12);
        let mut b = self.c_cur.clone();
        for k in 0..n {
            b[k * n + k] += delta;
        }
        self.bfgs.set(&b);
        if !self.bfgs.is_positive_definite() {
            self.bfgs.reset();
        }
    }

    /// trial.x = clamp(cur.x + α·step) to the bounds.
    fn set_trial(&mut self, step: &[f64], alpha: f64) {
        for k in 0..self.n {
            self.trial.x[k] = (self.cur.x[k] + alpha * step[k]).clamp(self.lo[k], self.hi[k]);
        }
    }

    /// Solves the QP for the current working set; falls back to the elastic QP with an
    /// increasing penalty. Returns the solution and whether it is elastic.
    fn step_qp(&mut self) -> Result<(QpSolution, bool), String> {
        self.rows.clear();
        self.rows.extend((0..self.m).filter(|&i| self.in_qp[i]));
        let sol = self.qp(&self.cur.c.clone(), &self.cur.h.clone(), None);
        let first_failure = match &sol.status {
            QpStatus::Solved => return Ok((sol, false)),
            QpStatus::Infeasible => "infeasible".to_string(),
            QpStatus::Failed(m) => m.clone(),
        };
        let lmax = self
            .lam
            .iter()
            .chain(&self.nu)
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let mu_max = self.set.elastic_penalty_max * self.scale;
        self.mu_elastic = self.mu_elastic.max(10.0 * lmax).min(mu_max);
        let tol = self.set.tol_feasibility;
        loop {
            let (c, h) = (self.cur.c.clone(), self.cur.h.clone());
            let sol = self.qp(&c, &h, Some(self.mu_elastic));
            match &sol.status {
                QpStatus::Solved => {
                    if sol.slack_sum > tol && self.mu_elastic < mu_max {
                        self.mu_elastic = (10.0 * self.mu_elastic).min(mu_max);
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

    fn qp(&mut self, c: &[f64], h: &[f64], elastic: Option<f64>) -> QpSolution {
        self.qp_solves += 1;
        let remaining = self.set.time_limit - self.elapsed();
        let data = QpData {
            n: self.n,
            hess: self.bfgs.matrix(),
            grad: &self.cur.g,
            c,
            jc: &self.cur.jc,
            rows: &self.rows,
            h,
            jh: &self.cur.jh,
            d_lo: &self.d_lo,
            d_hi: &self.d_hi,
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

    /// Second-order correction (NW eq. (15.36)): re-solve with `c ← c(x+d) − J d`.
    fn soc_step(&mut self, d: &[f64], elastic: bool) -> Option<Vec<f64>> {
        let n = self.n;
        for i in 0..self.m {
            self.c_soc[i] = self.trial.c[i] - dot(&self.cur.jc[i * n..(i + 1) * n], d);
        }
        for j in 0..self.q {
            self.h_soc[j] = self.trial.h[j] - dot(&self.cur.jh[j * n..(j + 1) * n], d);
        }
        let (c, h) = (self.c_soc.clone(), self.h_soc.clone());
        let sol = self.qp(&c, &h, if elastic { Some(self.mu_elastic) } else { None });
        match sol.status {
            QpStatus::Solved => Some(sol.d),
            _ => None,
        }
    }

    /// Exact directional derivative of the ℓ1 merit at x along d.
    fn directional_derivative(&self, d: &[f64]) -> f64 {
        let n = self.n;
        let mut dphi = dot(&self.cur.g, d);
        for i in 0..self.m {
            if self.mu_w[i] == 0.0 || self.cur.c[i] < 0.0 {
                continue;
            }
            let jd = dot(&self.cur.jc[i * n..(i + 1) * n], d);
            dphi += self.mu_w[i] * if self.cur.c[i] > 0.0 { jd } else { jd.max(0.0) };
        }
        for j in 0..self.q {
            let jd = dot(&self.cur.jh[j * n..(j + 1) * n], d);
            let hj = self.cur.h[j];
            let dv = if hj > 0.0 {
                jd
            } else if hj < 0.0 {
                -jd
            } else {
                jd.abs()
            };
            dphi += self.nu_w[j] * dv;
        }
        dphi
    }

    /// Raises the weights of rows whose violation decreases along d so that Dφ drops by
    /// `need` (NW eq. (18.36) applied row-wise).
    fn raise_weights(&mut self, d: &[f64], need: f64) {
        let n = self.n;
        let mut total = 0.0;
        for i in 0..self.m {
            if self.cur.c[i] > 0.0 {
                let jd = dot(&self.cur.jc[i * n..(i + 1) * n], d);
                if jd < 0.0 {
                    total -= jd;
                }
            }
        }
        for j in 0..self.q {
            let jd = dot(&self.cur.jh[j * n..(j + 1) * n], d);
            let dv = self.cur.h[j].signum() * jd;
            if self.cur.h[j] != 0.0 && dv < 0.0 {
                total -= dv;
            }
        }
        if !(total > 0.0) || !need.is_finite() {
            return;
        }
        let delta = 1.01 * need / total;
        for i in 0..self.m {
            if self.cur.c[i] > 0.0 && dot(&self.cur.jc[i * n..(i + 1) * n], d) < 0.0 {
                self.mu_w[i] += delta;
            }
        }
        for j in 0..self.q {
            let dv = self.cur.h[j].signum() * dot(&self.cur.jh[j * n..(j + 1) * n], d);
            if self.cur.h[j] != 0.0 && dv < 0.0 {
                self.nu_w[j] += delta;
            }
        }
    }

    fn finish(self, out: Outcome) -> SqpResult {
        let viol = if self.started {
            Self::violation(&self.cur.c, &self.cur.h)
        } else {
            f64::NAN
        };
        SqpResult {
            status: out.status,
            message: out.message,
            x: self.cur.x,
            f: self.cur.f,
            max_violation: viol,
            kkt_error: self.kkt,
            lambda_ineq: self.lam,
            lambda_eq: self.nu,
            iterations: self.iterations,
            evaluations: self.evals,
            derivative_evaluations: self.deriv_evals,
            qp_solves: self.qp_solves,
            seconds: self.start.elapsed().as_secs_f64(),
            log: self.log,
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// dᵀBd for row-major B.
fn quad(b: &[f64], d: &[f64]) -> f64 {
    let n = d.len();
    (0..n).map(|i| d[i] * dot(&b[i * n..(i + 1) * n], d)).sum()
}
