//! The end of an iteration of [`super::Sqp::run`]: the damped BFGS update (NW Procedure 18.2),
//! the multipliers, the progress test, the report and the result.

use super::*;

impl<'s> Sqp<'s> {
    /// Hessian update phase after an accepted step ([`Hessian::update`]).
    pub(super) fn update_hessian<P: Problem + ?Sized>(&mut self, p: &mut P) {
        self.hess.update(
            p,
            &self.pts.cur,
            &self.pts.new,
            &self.mult_qp,
            self.set.verbose,
        );
    }

    /// λ_{k+1} = λ_QP (NW eq. (18.11)'s multipliers) and the KKT error at the current point.
    pub(super) fn take_qp_multipliers(&mut self) {
        std::mem::swap(&mut self.mult, &mut self.mult_qp);
        self.update_kkt();
    }

    /// Progress test after the step: three null steps in a row without convergence are a
    /// numerical failure; a stationary point of the violation ([`Sqp::violation_stationarity`])
    /// whose step, twice in a row, does not reduce the violation is local infeasibility.
    pub(super) fn progress_test(&mut self, it: &Iteration) -> Option<Outcome> {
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
    pub(super) fn keep_active_rows(&mut self) {
        let lam = &self.mult.lam;
        let lmax = lam.iter().fold(1.0f64, |a, v| a.max(*v));
        for i in 0..self.data.m {
            self.work.active_last[i] = self.work.in_qp[i]
                && (lam[i] > 1e-8 * lmax || self.pts.cur.c[i] >= -1e-6 * (1.0 + lmax));
        }
    }

    /// Reporting phase, iteration 0: the starting point.
    pub(super) fn report_start(&mut self, progress: &mut dyn FnMut(&IterationLog)) {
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
    pub(super) fn report_step(
        &mut self,
        alpha: f64,
        qp_rows: usize,
        progress: &mut dyn FnMut(&IterationLog),
    ) {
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
    pub(super) fn report(&mut self, entry: IterationLog, progress: &mut dyn FnMut(&IterationLog)) {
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
    pub(super) fn finish(self, out: Outcome) -> SqpResult {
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
            qp_active_set: self.info.qp_active_set,
            seconds: self.info.start.elapsed().as_secs_f64(),
            log: self.info.log,
            hessian: self.hess.bfgs.matrix().to_vec(),
        }
    }
}
