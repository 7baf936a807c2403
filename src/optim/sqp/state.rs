//! The SQP's state, grouped as in Clarabel: the problem `Data`, the iterates (`Points`), the
//! `Multipliers`, the `Merit` weights, the `Hessian`, the QP `Workspace`, the counters (`Info`),
//! and the evaluation and vector helpers the phases share.

use super::*;

/// Values (and derivatives) at one point.
#[derive(Clone)]
pub(super) struct Point {
    pub(super) x: Vec<f64>,
    pub(super) f: f64,
    pub(super) c: Vec<f64>,
    pub(super) h: Vec<f64>,
    pub(super) g: Vec<f64>,
    pub(super) jc: Vec<f64>,
    pub(super) jh: Vec<f64>,
}

impl Point {
    pub(super) fn new(n: usize, m: usize, q: usize) -> Self {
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
pub(super) struct Data {
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) q: usize,
    pub(super) lo: Vec<f64>,
    pub(super) hi: Vec<f64>,
    /// `max(1, ‖∇f(x₀)‖∞)`.
    pub(super) scale: f64,
}

impl Data {
    /// Scaled KKT error at `pt` with multipliers `y` (NW Theorem 12.1): projected
    /// stationarity and complementarity / dual infeasibility, each divided by `scale`.
    pub(super) fn kkt_error(&self, pt: &Point, y: &Multipliers) -> (f64, f64) {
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
pub(super) struct Points {
    pub(super) cur: Point,
    pub(super) new: Point,
    pub(super) trial: Point,
}

impl Points {
    /// trial.x = clamp(cur.x + α·step) to the bounds.
    pub(super) fn set_trial(&mut self, data: &Data, step: &[f64], alpha: f64) {
        for k in 0..data.n {
            self.trial.x[k] = (self.cur.x[k] + alpha * step[k]).clamp(data.lo[k], data.hi[k]);
        }
    }
}

/// Lagrange multipliers of L = f + λᵀc + νᵀh.
pub(super) struct Multipliers {
    /// Of c(x) ≤ 0 (≥ 0), all rows.
    pub(super) lam: Vec<f64>,
    /// Of h(x) = 0.
    pub(super) nu: Vec<f64>,
}

/// The ℓ1 merit function `φ = f + Σμ_i max(0,c_i) + Σν_j|h_j|` and the elastic penalty.
pub(super) struct Merit {
    pub(super) mu: Vec<f64>,
    pub(super) nu: Vec<f64>,
    /// The weights of the previous iteration (Powell's rule starts from them).
    pub(super) mu_prev: Vec<f64>,
    pub(super) nu_prev: Vec<f64>,
    /// Penalty of the elastic QP's slacks.
    pub(super) elastic: f64,
}

impl Merit {
    /// φ(f, c, h) with the current weights.
    pub(super) fn value(&self, f: f64, c: &[f64], h: &[f64]) -> f64 {
        let pc: f64 = c.iter().zip(&self.mu).map(|(v, w)| w * v.max(0.0)).sum();
        let ph: f64 = h.iter().zip(&self.nu).map(|(v, w)| w * v.abs()).sum();
        f + pc + ph
    }

    /// Powell's rule `μ_i ← max(|λ_i|, ½(μ_i + |λ_i|))` from the previous iteration's weights
    /// (so a re-solve in the same iteration does not apply it twice).
    pub(super) fn powell_update(&mut self, y: &Multipliers) {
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
    pub(super) fn directional_derivative(&self, cur: &Point, d: &[f64]) -> f64 {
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
    pub(super) fn raise(&mut self, cur: &Point, d: &[f64], need: f64) {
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
pub(super) struct Hessian {
    pub(super) n: usize,
    pub(super) bfgs: DampedBfgs,
    /// The problem provides C(x) ([`Problem::objective_hessian`]).
    pub(super) structured: bool,
    /// C at the current point and at the new point (n×n in the structured mode).
    pub(super) c_cur: Vec<f64>,
    pub(super) c_new: Vec<f64>,
    /// C + δI at a reset (n×n in the structured mode).
    pub(super) reset_buf: Vec<f64>,
    /// Secant pair s = x₊ − x, y = ∇ₓL(x₊, λ₊) − ∇ₓL(x, λ₊).
    pub(super) s: Vec<f64>,
    pub(super) y: Vec<f64>,
}

impl Hessian {
    pub(super) fn new(n: usize) -> Self {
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
    pub(super) fn init<P: Problem + ?Sized>(&mut self, p: &mut P) {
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
    pub(super) fn reset(&mut self) {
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
    pub(super) fn secant_pair(&mut self, cur: &Point, new: &Point, y_new: &Multipliers) {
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
    pub(super) fn move_gauss_newton<P: Problem + ?Sized>(&mut self, p: &mut P) {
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
    pub(super) fn update<P: Problem + ?Sized>(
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
pub(super) struct Workspace {
    /// Rows in this iteration's QP.
    pub(super) in_qp: Vec<bool>,
    /// Rows active at the last QP (kept in the next working set).
    pub(super) active_last: Vec<bool>,
    /// Indices of the rows in the QP.
    pub(super) rows: Vec<usize>,
    /// Step box: bounds ∩ trust region.
    pub(super) d_lo: Vec<f64>,
    pub(super) d_hi: Vec<f64>,
    /// Right-hand side of the second-order correction.
    pub(super) c_soc: Vec<f64>,
    pub(super) h_soc: Vec<f64>,
    /// The line search's direction (the QP step or its second-order correction).
    pub(super) step: Vec<f64>,
    /// Trial values of the plain step while the corrected step is tried.
    pub(super) saved_c: Vec<f64>,
    pub(super) saved_h: Vec<f64>,
    /// The last QP's active set: the next QP is first solved on it
    /// ([`solve_on_active_set`]).
    pub(super) guess: ActiveSet,
}

impl Workspace {
    pub(super) fn new(n: usize, m: usize, q: usize) -> Self {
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
            guess: ActiveSet::default(),
        }
    }
}

/// Counters, the KKT error at the current point, the progress tests' state and the log.
pub(super) struct Info {
    pub(super) start: Instant,
    pub(super) iterations: usize,
    pub(super) evals: usize,
    pub(super) deriv_evals: usize,
    pub(super) qp_solves: usize,
    pub(super) qp_active_set: usize,
    /// Scaled stationarity and complementarity errors, and their maximum.
    pub(super) stat: f64,
    pub(super) comp: f64,
    pub(super) kkt: f64,
    /// Null steps in a row.
    pub(super) tiny_steps: usize,
    /// Iterations in a row at a stationary point of the violation without reducing it.
    pub(super) infeasible_stalls: usize,
    /// x₀ was evaluated.
    pub(super) started: bool,
    pub(super) log: Vec<IterationLog>,
}

/// State of one iteration across its attempts (an attempt is a QP step and a line search).
pub(super) struct Iteration {
    /// `max(c_i⁺, |h_j|)` and the ℓ1 violation at x_k.
    pub(super) viol: f64,
    pub(super) theta: f64,
    /// B resets this iteration.
    pub(super) resets: usize,
    /// Re-solves after screened-out rows were violated at the trial point.
    pub(super) reinclusions: usize,
    /// Elastic mode found x_k stationary for the violation (with the message).
    pub(super) stuck: Option<String>,
}

/// Right-hand side of a QP.
#[derive(Clone, Copy)]
pub(super) enum Rhs {
    /// c(x_k), h(x_k).
    Current,
    /// The second-order correction's `c(x+d) − Jd`, `h(x+d) − J_h d`.
    Corrected,
}

/// Values at `pt.x` into `pt` (f, c, h); checks finiteness.
pub(super) fn eval_values<P: Problem + ?Sized>(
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
pub(super) fn eval_derivatives<P: Problem + ?Sized>(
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

/// `max(c_i⁺, |h_j|)`.
pub(super) fn violation(c: &[f64], h: &[f64]) -> f64 {
    let vc = c.iter().fold(0.0f64, |a, &v| a.max(v));
    h.iter().fold(vc, |a, &v| a.max(v.abs()))
}

/// `Σc_i⁺ + Σ|h_j|`.
pub(super) fn violation_l1(c: &[f64], h: &[f64]) -> f64 {
    c.iter().map(|v| v.max(0.0)).sum::<f64>() + h.iter().map(|v| v.abs()).sum::<f64>()
}

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// dᵀBd for row-major B.
pub(super) fn quad(b: &[f64], d: &[f64]) -> f64 {
    let n = d.len();
    (0..n).map(|i| d[i] * dot(&b[i * n..(i + 1) * n], d)).sum()
}
