//! The QP step phase and elastic mode of [`super::Sqp::run`] (NW eq. (18.11), §18.3 eq. (18.52)):
//! the working set, the step box, the subproblem, the rows re-included and Powell's weights.

use super::*;

/// Result of the QP step phase ([`Sqp::qp_step`]).
pub(super) enum QpStep {
    /// A step for the line search.
    Step(Step),
    /// Rows were added to the working set or B was reset: solve the QP again.
    Retry,
    /// The solve ends.
    GiveUp(Outcome),
}

/// A QP step and what the line search needs of it.
pub(super) struct Step {
    pub(super) d: Vec<f64>,
    /// From the elastic QP.
    pub(super) elastic: bool,
    /// Directional derivative Dφ of the merit along d, with this iteration's weights.
    pub(super) dphi: f64,
}

impl<'s> Sqp<'s> {
    /// Starts iteration k: the working set (row screening: rows with `c_i ≥ −screen_margin`
    /// and those active at the last QP), the step box (bounds ∩ trust region
    /// `|d_i| ≤ Δ·max(1,|x_i|)`) and the weights Powell's rule starts from.
    pub(super) fn begin_iteration(&mut self, viol: f64) -> Iteration {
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
    pub(super) fn find_step<P: Problem + ?Sized>(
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
    pub(super) fn qp_step(&mut self, it: &mut Iteration) -> QpStep {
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
    pub(super) fn solve_subproblem(&mut self) -> Result<(QpSolution, bool), String> {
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
    pub(super) fn qp(&mut self, rhs: Rhs, elastic: Option<f64>) -> QpSolution {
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
        let warm = self
            .set
            .qp_active_set
            .then(|| solve_on_active_set(&data, &work.guess));
        let sol = match warm.flatten() {
            Some(sol) => {
                self.info.qp_active_set += 1;
                sol
            }
            None => solve_qp(&data),
        };
        if sol.status == QpStatus::Solved && elastic.is_none() {
            self.work.guess = sol.active.clone();
        }
        sol
    }

    /// Constraint generation: adds the screened-out rows whose linearisation the step d
    /// violates; true if any was added.
    pub(super) fn add_violated_linearisations(&mut self, d: &[f64]) -> bool {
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
    pub(super) fn reinclude_violated_rows(&mut self) -> bool {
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
    pub(super) fn set_qp_multipliers(&mut self, sol: &QpSolution) {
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
    pub(super) fn violation_stationarity(&self, d: &[f64], theta: f64) -> Option<String> {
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
    pub(super) fn update_merit_weights(&mut self, d: &[f64]) -> f64 {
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
}
