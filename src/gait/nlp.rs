//! The gait as an NLP (eq. 28): minimise J(p) subject to g(p) ≤ 0, optionally with the average
//! speed as an equality (the paper's "optimal motion for a given velocity"). Implements
//! [`crate::optim::Problem`], so any solver driving that trait can plan a gait.
//!
//! Variables: the 43 parameters, and T_s (s) as a 44th when the model has T_s bounds (the
//! derivatives in T_s are exact too: the 44th direction of the dual numbers). The same
//! constraints can instead bound the objective −v (the speed edge, [`Objective::MaxSpeed`]).
//!
//! Scaling: variables are the parameters divided by a unit (0.1 m for positions, 1 for angles,
//! rates and T_s), the criterion is divided by its value at the starting point, the speed
//! equality and −v are in units of 0.1 m/s; the constraint rows are already of order one.
//!
//! The criterion is a sum of squares (J = (1/d) Σ w_k ‖Γ(t_k)‖², eq. 27 by quadrature), so the
//! problem also hands the SQP its Gauss–Newton matrix ([`Problem::objective_hessian`]): the SQP
//! then runs a structured quasi-Newton method, B = C_GN(x) + A. With a plain BFGS from B₀ = γI
//! the planner crawled (300 iterations, KKT stalled near 1e-4: the swing-leg q̇⁻ directions are
//! nearly flat and BFGS learns their curvature only a factor per iteration); with the
//! Gauss–Newton part it converges in about 40 iterations.

use super::constraints::Family;
use super::evaluation::{copy_derivatives, ChunkDual, GaitModel, CHUNK};
use super::half_step::GaitError;
use super::params::{name, DQ_MINUS, NP, POSTURE, Q_INT1, Q_INT2};
use crate::dynamics::newton_euler::inverse_dynamics;
use crate::kinematics::ik::leg_reach;
use crate::kinematics::{dh_transform, forward_kinematics};
use crate::model::NJ;
use crate::optim::{EvalError, Problem};

/// Speed unit of the equality row and of the max-speed objective (m/s).
const SPEED_UNIT: f64 = 0.1;
/// Largest number of variables: the 43 parameters and T_s.
pub const NV: usize = NP + 1;

/// What the NLP minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    /// The criterion J of eq. (27) (the planner).
    Criterion,
    /// −v + ρ J/J₀ (ρ = [`EDGE_REGULARIZATION`]): the highest average speed the constraints
    /// allow (the speed edge). The small J term gives the quasi-Newton matrix the criterion's
    /// Gauss–Newton curvature in the directions the active constraints leave free (without it
    /// the solve crawled: 300 iterations from the free optimum) and picks, among gaits of the
    /// same top speed, the cheapest.
    MaxSpeed,
}

/// Weight ρ of J/J₀ against −v/(0.1 m/s) in the max-speed objective.
pub const EDGE_REGULARIZATION: f64 = 1e-3;

impl Objective {
    /// Weights (of J/J₀, of −v/0.1 m/s).
    fn weights(self) -> (f64, f64) {
        match self {
            Objective::Criterion => (1.0, 0.0),
            Objective::MaxSpeed => (EDGE_REGULARIZATION, 1.0),
        }
    }
}

/// The gait NLP.
pub struct GaitProblem {
    pub model: GaitModel,
    /// Average speed to impose (m/s), if any.
    pub speed: Option<f64>,
    pub objective: Objective,
    /// Number of variables: 43, or 44 when T_s is free (variable 44 = T_s in seconds).
    nv: usize,
    start: [f64; NV],
    unit: [f64; NV],
    f_scale: f64,
    lower: [f64; NV],
    upper: [f64; NV],
    p: [f64; NP],
    ts: f64,
    /// Criterion residuals r = √(w T_s) Γ(s_k) at the quadrature nodes and their Jacobian
    /// (row-major, residuals × nv), at the last derivative evaluation.
    resid: Vec<f64>,
    resid_jac: Vec<f64>,
    /// Workspace of the Gauss–Newton matrix (allocated once).
    gn_work: Vec<f64>,
    /// Step length and its gradient at the last derivative evaluation.
    d: f64,
    grad_d: [f64; NV],
    /// Whether `resid*` hold the last derivative evaluation.
    have_gn: bool,
}

impl GaitProblem {
    /// The problem started from `start` (parameters, not scaled) and, when T_s is free
    /// (`model.ts_bounds`), from the settings' T_s.
    pub fn new(model: GaitModel, speed: Option<f64>, start: [f64; NP]) -> Self {
        Self::with_objective(model, speed, start, Objective::Criterion)
    }

    /// The problem with a chosen objective.
    pub fn with_objective(
        model: GaitModel,
        speed: Option<f64>,
        start: [f64; NP],
        objective: Objective,
    ) -> Self {
        let nv = model.nv();
        let mut unit = [1.0; NV];
        for k in [0, 1, 3, 4, 5] {
            unit[POSTURE + k] = 0.1;
        }
        let (lower, upper) = variable_bounds(&model);
        let ts = model.settings.ts;
        let mut x0 = [0.0; NV];
        x0[..NP].copy_from_slice(&start);
        x0[NP] = ts;
        let mut g = vec![0.0; model.rows()];
        let f_scale = match model.values_at(&start, ts, &mut g) {
            Ok((j, _)) if j.is_finite() && j > 0.0 => j,
            _ => 1.0,
        };
        let nres = model.nodes.len() * NJ;
        GaitProblem {
            model,
            speed,
            objective,
            nv,
            start: x0,
            unit,
            f_scale,
            lower,
            upper,
            p: [0.0; NP],
            ts,
            resid: vec![0.0; nres],
            resid_jac: vec![0.0; nres * nv],
            gn_work: vec![0.0; nres * nv],
            d: 1.0,
            grad_d: [0.0; NV],
            have_gn: false,
        }
    }

    /// The criterion's scale J₀ (f = J/J₀): the value at the starting point, unless set.
    pub fn objective_scale(&self) -> f64 {
        self.f_scale
    }

    /// Uses `scale` as J₀ (a warm re-solve keeps the first solve's objective, so its
    /// tolerances mean the same).
    pub fn set_objective_scale(&mut self, scale: f64) {
        if scale.is_finite() && scale > 0.0 {
            self.f_scale = scale;
        }
    }

    /// Parameters from scaled variables.
    pub fn params(&self, x: &[f64]) -> [f64; NP] {
        std::array::from_fn(|k| x[k] * self.unit[k])
    }

    /// Half-step duration from scaled variables (the settings' T_s when it is fixed).
    pub fn duration(&self, x: &[f64]) -> f64 {
        if self.nv > NP {
            x[NP] * self.unit[NP]
        } else {
            self.model.settings.ts
        }
    }

    fn load(&mut self, x: &[f64]) {
        for k in 0..NP {
            self.p[k] = x[k] * self.unit[k];
        }
        self.ts = self.duration(x);
    }

    /// g, its Jacobian, the criterion residuals and their Jacobian, d and ∇d (parameters, not
    /// scaled), by forward-mode duals in chunks of [`CHUNK`] directions. Returns J.
    fn derivatives(&mut self, g: &mut [f64], jac: &mut [f64]) -> Result<f64, GaitError> {
        let (p, ts, nv) = (self.p, self.ts, self.nv);
        let nres = self.resid.len();
        let peaks = self.model.peak_fractions(&p, ts)?;
        for start in (0..nv).step_by(CHUNK) {
            let width = CHUNK.min(nv - start);
            let model = &self.model;
            let hs = model.rows_chunk(&p, ts, &peaks, start, g, jac)?;
            self.d = hs.step_length.re;
            copy_derivatives(&hs.step_length, 1.0, &mut self.grad_d[start..start + width]);
            // Criterion residuals √(w T_s) Γ at the nodes (eq. 27 by Gauss–Legendre quadrature
            // over the fractions of the half step; T_s may carry a derivative).
            let mut r = 0;
            for &(s, w) in &model.nodes {
                let st = hs.spline.eval_at(s);
                let tau = inverse_dynamics(&model.robot, &st.q, &st.dq, &st.ddq).tau;
                let sw = nalgebra::ComplexField::sqrt(hs.spline.ts * ChunkDual::from(w));
                for v in tau {
                    let rv = sw * v;
                    self.resid[r] = rv.re;
                    copy_derivatives(
                        &rv,
                        1.0,
                        &mut self.resid_jac[r * nv + start..r * nv + start + width],
                    );
                    r += 1;
                }
            }
            debug_assert_eq!(r, nres);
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
/// the stance foot, the hips above the feet). A relaxation of the `joint_position` or
/// `joint_velocity` family (`model.relax`) widens the matching bounds as it widens the rows
/// (half-range × √(1 + ε), the same limit as the row ((v − c)/h)² − 1 ≤ ε).
pub fn parameter_bounds(model: &GaitModel) -> ([f64; NP], [f64; NP]) {
    let robot = &model.robot;
    let widen = |f: Family| (1.0 + model.relax[f.ordinal()]).max(0.0).sqrt();
    let (wq, wv) = (widen(Family::JointPosition), widen(Family::JointVelocity));
    let mut lo = [0.0; NP];
    let mut hi = [0.0; NP];
    for j in 0..NJ {
        let l = &robot.joints[j].limits;
        let (c, h) = (0.5 * (l.q_max + l.q_min), 0.5 * (l.q_max - l.q_min));
        for base in [Q_INT1, Q_INT2] {
            lo[base + j] = c - h * wq;
            hi[base + j] = c + h * wq;
        }
        lo[DQ_MINUS + j] = -l.dq_max * wv;
        hi[DQ_MINUS + j] = l.dq_max * wv;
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

/// [`parameter_bounds`] and, as variable 44, the bounds of T_s (the settings' T_s when fixed).
fn variable_bounds(model: &GaitModel) -> ([f64; NV], [f64; NV]) {
    let (lp, hp) = parameter_bounds(model);
    let (mut lo, mut hi) = ([0.0; NV], [0.0; NV]);
    lo[..NP].copy_from_slice(&lp);
    hi[..NP].copy_from_slice(&hp);
    let (a, b) = model
        .ts_bounds
        .unwrap_or((model.settings.ts, model.settings.ts));
    lo[NP] = a;
    hi[NP] = b;
    (lo, hi)
}

impl Problem for GaitProblem {
    fn num_vars(&self) -> usize {
        self.nv
    }
    fn num_ineq(&self) -> usize {
        self.model.rows()
    }
    fn num_eq(&self) -> usize {
        usize::from(self.speed.is_some())
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for k in 0..self.nv {
            lower[k] = self.lower[k] / self.unit[k];
            upper[k] = self.upper[k] / self.unit[k];
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        for k in 0..self.nv {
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
        if k == NP {
            "ts".to_string()
        } else {
            name(k)
        }
    }
    fn eval(&mut self, x: &[f64], c: &mut [f64], h: &mut [f64]) -> Result<f64, EvalError> {
        self.load(x);
        let (j, hs) = self
            .model
            .values_at(&self.p, self.ts, c)
            .map_err(|e| EvalError(e.to_string()))?;
        self.check(c)?;
        let v = hs.speed();
        if let Some(target) = self.speed {
            h[0] = (v - target) / SPEED_UNIT;
        }
        if !j.is_finite() {
            return Err(EvalError("criterion is not finite".into()));
        }
        let (wj, wv) = self.objective.weights();
        Ok(wj * j / self.f_scale - wv * v / SPEED_UNIT)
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
        let nv = self.nv;
        let j = self
            .derivatives(c, jc)
            .map_err(|e| EvalError(e.to_string()))?;
        self.check(c)?;
        // ∇v = (∇d / T_s, −d / T_s²) (the last entry when T_s is a variable).
        let ts = self.ts;
        let mut grad_v = [0.0; NV];
        for k in 0..NP {
            grad_v[k] = self.grad_d[k] / ts;
        }
        if nv > NP {
            grad_v[NP] = -self.d / (ts * ts);
        }
        // ∇J = (2 Rᵀr − J ∇d) / d.
        let nres = self.resid.len();
        let (wj, wv) = self.objective.weights();
        for k in 0..nv {
            let mut a = 0.0;
            for r in 0..nres {
                a += self.resid[r] * self.resid_jac[r * nv + k];
            }
            grad[k] = (2.0 * a - j * self.grad_d[k]) / self.d;
        }
        self.have_gn = grad[..nv].iter().all(|v| v.is_finite());
        if !j.is_finite() || !self.have_gn {
            return Err(EvalError("criterion or its gradient is not finite".into()));
        }
        // f = w_J J/J₀ − w_v v/(0.1 m/s).
        for k in 0..nv {
            grad[k] = wj * grad[k] / self.f_scale - wv * grad_v[k] / SPEED_UNIT;
        }
        let f = wj * j / self.f_scale - wv * self.d / ts / SPEED_UNIT;
        // Chain rule for the variable units.
        for k in 0..nv {
            grad[k] *= self.unit[k];
        }
        for row in jc.chunks_mut(nv) {
            for k in 0..nv {
                row[k] *= self.unit[k];
            }
        }
        if let Some(v) = self.speed {
            h[0] = (self.d / ts - v) / SPEED_UNIT;
            for k in 0..nv {
                jh[k] = grad_v[k] * self.unit[k] / SPEED_UNIT;
            }
        }
        Ok(f)
    }

    /// Gauss–Newton matrix of w_J·J/J₀ = w_J‖r̃‖²/J₀ (the speed term is left to the
    /// quasi-Newton correction) with r̃ = r/√d (the step length d depends on
    /// the parameters too): 2 J̃ᵀJ̃/J₀, J̃ = R/√d − r ∇dᵀ/(2 d^{3/2}), in scaled variables.
    fn objective_hessian(&mut self, h: &mut [f64]) -> bool {
        if !self.have_gn || !(self.d > 0.0) {
            return false;
        }
        let nv = self.nv;
        let nres = self.resid.len();
        let sd = self.d.sqrt();
        let mut jt = std::mem::take(&mut self.gn_work);
        jt.resize(nres * nv, 0.0);
        for r in 0..nres {
            let a = self.resid[r] / (2.0 * self.d * sd);
            for k in 0..nv {
                jt[r * nv + k] =
                    (self.resid_jac[r * nv + k] / sd - a * self.grad_d[k]) * self.unit[k];
            }
        }
        let c = 2.0 * self.objective.weights().0 / self.f_scale;
        for i in 0..nv {
            for k in i..nv {
                let mut acc = 0.0;
                for r in 0..nres {
                    acc += jt[r * nv + i] * jt[r * nv + k];
                }
                h[i * nv + k] = c * acc;
                h[k * nv + i] = c * acc;
            }
        }
        self.gn_work = jt;
        true
    }
}
