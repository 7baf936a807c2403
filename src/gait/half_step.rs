//! From the 43 parameters to the half-step trajectory, with the cyclic conditions (eq. 14–15).
//!
//! q_i solves the double-support posture; q_f = E q_i (eq. 14); the impact map applied at q_f
//! with q̇⁻ gives q̇⁺, and q̇_i = E q̇⁺ (eq. 15); the spline passes through q_i, q_int1, q_int2,
//! q_f with end slopes q̇_i and q̇⁻. The gait is periodic by construction.

use super::params::{joint_block, posture, DQ_MINUS, NP, Q_INT1, Q_INT2};
use super::spline::Spline;
use super::GaitSettings;
use crate::dynamics::impact::{impact_map, Impact, ImpactError};
use crate::kinematics::forward_kinematics;
use crate::kinematics::ik::{solve_posture, IkError};
use crate::model::{exchange, Robot, NJ, NL};
use crate::scalar::Real;

/// One half step built from a parameter vector.
#[derive(Debug, Clone)]
pub struct HalfStep<T: Real> {
    pub q_i: [T; NJ],
    pub q_f: [T; NJ],
    pub dq_i: [T; NJ],
    pub dq_minus: [T; NJ],
    pub impact: Impact<T>,
    pub spline: Spline<T>,
    /// Half-step length d: forward (z0) advance of the landing sole over the half step.
    pub step_length: T,
}

/// Why a parameter vector does not define a half step.
#[derive(Debug, Clone, thiserror::Error)]
pub enum GaitError {
    #[error("parameter {name} is not finite ({value})")]
    NotFinite { name: String, value: f64 },
    #[error("the half-step duration must be positive and finite, got {0}")]
    BadDuration(f64),
    #[error("double-support posture: {0}")]
    Posture(#[from] IkError),
    #[error("impact map: {0}")]
    Impact(#[from] ImpactError),
    #[error("the half step does not advance (step length {0:.4} m): the criterion J = (1/d)∫ΓᵀΓ needs d > 0")]
    NoAdvance(f64),
}

impl<T: Real> HalfStep<T> {
    /// Builds the half step for parameters `p` (eq. 14–15, 26) with the duration of `settings`.
    pub fn build(robot: &Robot, settings: &GaitSettings, p: &[T; NP]) -> Result<Self, GaitError> {
        Self::build_with_duration(robot, settings, p, T::c(settings.ts))
    }

    /// Builds the half step for parameters `p` and duration `ts` (which may carry a derivative:
    /// T_s as an optimisation variable).
    pub fn build_with_duration(
        robot: &Robot,
        settings: &GaitSettings,
        p: &[T; NP],
        ts: T,
    ) -> Result<Self, GaitError> {
        if !(ts.re().is_finite() && ts.re() > 0.0) {
            return Err(GaitError::BadDuration(ts.re()));
        }
        for (k, v) in p.iter().enumerate() {
            if !v.re().is_finite() {
                return Err(GaitError::NotFinite {
                    name: super::params::name(k),
                    value: v.re(),
                });
            }
        }
        let q_i = solve_posture(robot, &posture(p))?;
        let q_f = exchange(robot, &q_i);
        let dq_minus = joint_block(p, DQ_MINUS);
        let impact = impact_map(robot, &q_f, &dq_minus)?;
        let dq_i = exchange(robot, &impact.dq_plus);
        let k = settings.knots;
        let spline = Spline::new(
            [0.0, k[0], k[1], 1.0],
            ts,
            [q_i, joint_block(p, Q_INT1), joint_block(p, Q_INT2), q_f],
            dq_i,
            dq_minus,
        );
        let step_length = forward_kinematics(robot, &q_f)[NL].pos.z;
        if step_length.re() <= 1e-4 {
            return Err(GaitError::NoAdvance(step_length.re()));
        }
        Ok(HalfStep {
            q_i,
            q_f,
            dq_i,
            dq_minus,
            impact,
            spline,
            step_length,
        })
    }

    /// Average speed v = d / T_s.
    pub fn speed(&self) -> T {
        self.step_length / self.spline.ts
    }
}
