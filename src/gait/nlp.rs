//! The gait as an NLP (eq. 28): minimise J(p) subject to g(p) ≤ 0, optionally with the average
//! speed as an equality (the paper's "optimal motion for a given velocity"). Implements
//! [`crate::optim::Problem`], so any solver driving that trait can plan a gait.
//!
//! Scaling: variables are the parameters divided by a unit (0.1 m for positions, 1 for angles
//! and rates), the criterion is divided by its value at the starting point, the speed equality
//! is in units of 0.1 m/s; the constraint rows are already of order one.
//!
//! The criterion is a sum of squares (J = (1/d) Σ w_k ‖Γ(t_k)‖², eq. 27 by quadrature), so the
//! problem also hands the SQP its Gauss–Newton matrix ([`Problem::objective_hessian`]): the SQP
//! then runs a structured quasi-Newton method, B = C_GN(x) + A. With a plain BFGS from B₀ = γI
//! the planner crawled (300 iterations, KKT stalled near 1e-4: the swing-leg q̇⁻ directions are
//! nearly flat and BFGS learns their curvature only a factor per iteration); with the
//! Gauss–Newton part it converges in about 40 iterations.

use super::evaluation::{copy_derivatives, GaitModel, CHUNK};
use super::half_step::GaitError;
use super::params::{name, DQ_MINUS, NP, POSTURE, Q_INT1, Q_INT2};
use crate::dynamics::newton_euler::inverse_dynamics;
use crate::kinematics::ik::leg_reach;
use crate::kinematics::{dh_transform, forward_kinematics};
use crate::model::NJ;
use crate::optim::{EvalError, Problem};

/// Speed unit of the equality row (m/s).
const SPEED_UNIT: f64 = 0.1;

/// The gait NLP.
pub struct GaitProblem {
    pub model: GaitModel,
    /// Average speed to impose (m/s), if any.
    pub speed: Option<f64>,
    start: [f64; NP],
    unit: [f64; NP],
    f_scale: f64,
    lower: [f64; NP],
    upper: [f64; NP],
    p: [f64; NP],
    /// Criterion residuals r = √w Γ(t_k) at the quadrature nodes and their Jacobian
    /// (row-major, residuals × NP), at the last derivative evaluation.
    resid: Vec<f64>,
    resid_jac: Vec<f64>,
    /// Workspace of the Gauss–Newton matrix (allocated once).
    gn_work: Vec<f64>,
    /// Step length and its gradient at the last derivative evaluation.
    d: f64,
    grad_d: [f64; NP],
    /// Whether `resid*` hold the last derivative evaluation.
    have_gn: bool,
}

impl GaitProblem {
    /// The problem started from `start` (parameters, not scaled).
    pub fn new(model: GaitModel, speed: Option<f64>, start: [f64; NP]) -> Self {
        let mut unit = [1.0; NP];
        for k in [0, 1, 3, 4, 5] {
            unit[POSTURE + k] = 0.1;
        }
        let (lower, upper) = parameter_bounds(&model);
        let mut g = vec![0.0; model.rows()];
        let f_scale = match model.values(&start, &mut g) {
            Ok((j, _)) if j.is_finite() && j > 0.0 => j,
            _ => 1.0,
        };
        let nres = model.nodes.len() * NJ;
        GaitProblem {
            model,
            speed,
            start,
            unit,
            f_scale,
            lower,
            upper,
            p: [0.0; NP],
            resid: vec![0.0; nres],
            resid_jac: vec![0.0; nres * NP],
            gn_work: vec![0.0; nres * NP],
            d: 1.0,
            grad_d: [0.0; NP],
            have_gn: false,
        }
    }

    /// Parameters from scaled variables.
    pub fn params(&self, x: &[f64]) -> [f64; NP] {
        std::array::from_fn(|k| x[k] * self.unit[k])
    }

    fn load(&mut self, x: &[f64]) {
        for k in 0..NP {
            self.p[k] = x[k] * self.unit[k];
        }
    }

    /// g, its Jacobian, the criterion residuals and their Jacobian, d and ∇d (parameters, not
    /// scaled), by forward-mode duals in chunks of [`CHUNK`] directions. Returns J.
    fn derivatives(&mut self, g: &mut [f64], jac: &mut [f64]) -> Result<f64, GaitError> {
        let p = self.p;
        let nres = self.resid.len();
        for start in (0..NP).step_by(CHUNK) {
            let width = CHUNK.min(NP - start);
            let model = &self.model;
            let hs = model.rows_chunk(&p, start, g, jac)?;
            // Criterion residuals √w Γ at the nodes (eq. 27 by Gauss–Legendre quadrature).
            let mut r = 0;
            for &(t, w) in &model.nodes {
                let s = hs.spline.eval(t);
                let tau = inverse_dynamics(&model.robot, &s.q, &s.dq, &s.ddq).tau;
                let sw = w.sqrt();
                for v in tau {
                    self.resid[r] = sw * v.re;
                    copy_derivatives(
                        &v,
                        sw,
                        &mut self.resid_jac[r * NP + start..r * NP + start + width],
                    );
                    r += 1;
                }
            }
            debug_assert_eq!(r, nres);
            self.d = hs.step_length.re;
            copy_derivatives(&hs.step_length, 1.0, &mut self.grad_d[start..start + width]);
        }
        let s: f64 = self.resid.iter().map(|v| v * v).sum();
        Ok(s / self.d)
    }

    fn check(&self, g: &[f64]) -> Result<(), EvalError> {
        match g.iter().position(|v| !v.is_finite()) {
            Some(i) => Err(EvalError(format!(
                "constraint {} is not finite",
                self.model.layout.rows[i].describe()
            ))),
            None => Ok(()),
        }
    }
}

/// Bounds on the parameters: joint limits on the intermediate configurations, velocity limits on
/// q̇⁻, and a generous box on the posture scaled to the robot (the left foot behind and beside
/// the stance foot, the hips above the feet).
pub fn parameter_bounds(model: &GaitModel) -> ([f64; NP], [f64; NP]) {
    let robot = &model.robot;
    let mut lo = [0.0; NP];
    let mut hi = [0.0; NP];
    for j in 0..NJ {
        let l = &robot.joints[j].limits;
        for base in [Q_INT1, Q_INT2] {
            lo[base + j] = l.q_min;
            hi[base + j] = l.q_max;
        }
        lo[DQ_MINUS + j] = -l.dq_max;
        hi[DQ_MINUS + j] = l.dq_max;
    }
    let reach = leg_reach(robot);
    let ankle = forward_kinematics::<f64>(robot, &[0.0; NJ])[1].pos;
    let width = dh_transform::<f64>(robot.dh(6), 0.0).pos.norm();
    let posture_bounds = [
        (ankle.y - 3.0 * width, ankle.y),         // y_lf
        (ankle.z - 2.0 * reach, ankle.z - 1e-3),  // z_lf: the left foot starts behind
        (-0.6, 0.6),                              // φ_lf
        (ankle.x + 0.3 * reach, ankle.x + reach), // x_h
        (ankle.y - 2.0 * width, ankle.y + width), // y_h
        (ankle.z - reach, ankle.z + reach),       // z_h
        (-0.6, 0.6),                              // θ_h
    ];
    for (k, (a, b)) in posture_bounds.iter().enumerate() {
        lo[POSTURE + k] = *a;
        hi[POSTURE + k] = *b;
    }
    (lo, hi)
}

impl Problem for GaitProblem {
    fn num_vars(&self) -> usize {
        NP
    }
    fn num_ineq(&self) -> usize {
        self.model.rows()
    }
    fn num_eq(&self) -> usize {
        usize::from(self.speed.is_some())
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for k in 0..NP {
            lower[k] = self.lower[k] / self.unit[k];
            upper[k] = self.upper[k] / self.unit[k];
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        for k in 0..NP {
            x[k] = self.start[k] / self.unit[k];
        }
    }
    fn ineq_name(&self, i: usize) -> String {
        self.model.layout.rows[i].describe()
    }
    fn eq_name(&self, _j: usize) -> String {
        "speed".to_string()
    }
    fn var_name(&self, k: usize) -> String {
        name(k)
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], h: &mut [f64]) -> Result<f64, EvalError> {
        self.load(x);
        let (j, hs) = self
            .model
            .values(&self.p, c)
            .map_err(|e| EvalError(e.to_string()))?;
        self.check(c)?;
        if let Some(v) = self.speed {
            h[0] = (hs.speed() - v) / SPEED_UNIT;
        }
        if !j.is_finite() {
            return Err(EvalError("criterion is not finite".into()));
        }
        Ok(j / self.f_scale)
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
        self.load(x);
        self.have_gn = false;
        let j = self
            .derivatives(c, jc)
            .map_err(|e| EvalError(e.to_string()))?;
        self.check(c)?;
        // ∇J = (2 Rᵀr − J ∇d) / d.
        let nres = self.resid.len();
        for k in 0..NP {
            let mut a = 0.0;
            for r in 0..nres {
                a += self.resid[r] * self.resid_jac[r * NP + k];
            }
            grad[k] = (2.0 * a - j * self.grad_d[k]) / self.d;
        }
        self.have_gn = grad.iter().all(|v| v.is_finite());
        if !j.is_finite() || grad.iter().any(|v| !v.is_finite()) {
            return Err(EvalError("criterion or its gradient is not finite".into()));
        }
        // Chain rule for the variable units.
        for k in 0..NP {
            grad[k] *= self.unit[k] / self.f_scale;
        }
        for row in jc.chunks_mut(NP) {
            for k in 0..NP {
                row[k] *= self.unit[k];
            }
        }
        if let Some(v) = self.speed {
            // v = d / T_s; d and ∇d come with the derivative pass above.
            let ts = self.model.settings.ts;
            h[0] = (self.d / ts - v) / SPEED_UNIT;
            for k in 0..NP {
                jh[k] = self.grad_d[k] / ts * self.unit[k] / SPEED_UNIT;
            }
        }
        Ok(j / self.f_scale)
    }

    /// Gauss–Newton matrix of f = J/J₀ = ‖r̃‖²/J₀ with r̃ = r/√d (the step length d depends on
    /// the parameters too): 2 J̃ᵀJ̃/J₀, J̃ = R/√d − r ∇dᵀ/(2 d^{3/2}), in scaled variables.
    fn objective_hessian(&mut self, h: &mut [f64]) -> bool {
        if !self.have_gn || !(self.d > 0.0) {
            return false;
        }
        let nres = self.resid.len();
        let sd = self.d.sqrt();
        let mut jt = std::mem::take(&mut self.gn_work);
        jt.resize(nres * NP, 0.0);
        for r in 0..nres {
            let a = self.resid[r] / (2.0 * self.d * sd);
            for k in 0..NP {
                jt[r * NP + k] =
                    (self.resid_jac[r * NP + k] / sd - a * self.grad_d[k]) * self.unit[k];
            }
        }
        let c = 2.0 / self.f_scale;
        for i in 0..NP {
            for k in i..NP {
                let mut acc = 0.0;
                for r in 0..nres {
                    acc += jt[r * NP + i] * jt[r * NP + k];
                }
                h[i * NP + k] = c * acc;
                h[k * NP + i] = c * acc;
            }
        }
        self.gn_work = jt;
        true
    }
}
