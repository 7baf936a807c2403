//! The line-search phase of [`super::Sqp::run`]: Armijo backtracking on the ℓ1 merit (NW
//! Algorithm 18.3), the second-order correction (NW §15.6, eq. (15.36)) and giving up.

use super::*;

/// Result of the line-search phase ([`Sqp::line_search`]).
pub(super) enum LineSearch {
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
pub(super) enum Failure {
    /// Dφ ≥ 0 even after raising the weights.
    NotDescent { dphi: f64 },
    /// Backtracking ran out (α < 1e-12 or 60 backtracks).
    LineSearch { dnorm: f64, dphi: f64 },
}

/// How the iteration moved.
pub(super) enum Move {
    /// Step of length α to `Points::new`.
    Step(f64),
    /// No move; only the multipliers change.
    Null,
}

impl<'s> Sqp<'s> {
    /// Line-search phase on the ℓ1 merit: a null step if d ≈ 0; a short step whose Dφ lost
    /// its sign to the QP's round-off is accepted if the merit does not rise beyond round-off;
    /// a non-descent step fails; otherwise Armijo backtracking ([`Sqp::backtrack`]).
    pub(super) fn line_search<P: Problem + ?Sized>(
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
    pub(super) fn round_off_step<P: Problem + ?Sized>(
        &mut self,
        p: &mut P,
        d: &[f64],
    ) -> LineSearch {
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
    pub(super) fn backtrack<P: Problem + ?Sized>(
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
    pub(super) fn second_order_correction<P: Problem + ?Sized>(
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
    pub(super) fn soc_step(&mut self, d: &[f64], elastic: bool) -> Option<Vec<f64>> {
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
    pub(super) fn accept_trial<P: Problem + ?Sized>(&mut self, p: &mut P) -> bool {
        self.pts.new.x.copy_from_slice(&self.pts.trial.x);
        eval_derivatives(p, &mut self.pts.new, &mut self.info.deriv_evals).is_ok()
    }

    /// Gives up on this attempt's step: resets B and retries (`None`; at most twice per
    /// iteration, and only if B holds updates), else ends the solve — locally infeasible in
    /// elastic mode at an infeasible x_k, a numerical failure otherwise.
    pub(super) fn give_up(
        &mut self,
        it: &mut Iteration,
        elastic: bool,
        why: Failure,
    ) -> Option<Outcome> {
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
}

/// Safeguarded quadratic interpolation for backtracking (NW §3.5): the minimiser of the
/// quadratic through φ(0), Dφ and φ(α), kept in [0.1α, 0.5α].
pub(super) fn interpolate(alpha: f64, phi0: f64, phit: f64, dphi: f64) -> f64 {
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
