//! The planner's model of one half step (paper §3–4): parameters → splines → trajectory,
//! constraints g(p) ≤ 0 (eq. 16–25) and criterion J (eq. 27).

pub mod constraint_set;
pub mod constraints;
pub mod criterion;
pub mod dense;
pub mod evaluation;
pub mod figures;
pub mod file;
pub mod half_step;
pub mod initial;
pub mod nlp;
pub mod params;
pub mod report;
pub mod spline;

pub use constraint_set::ConstraintSet;
pub use constraints::{Family, Layout, Row};
pub use evaluation::{evaluate, Evaluation};
pub use half_step::{GaitError, HalfStep};
pub use params::{ParamFile, NP};

use serde::{Deserialize, Serialize};

/// Planner inputs other than the robot and the parameters.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GaitSettings {
    /// Half-step duration T_s (s); the paper uses 0.58 s.
    pub ts: f64,
    /// Number of intervals of the uniform constraint grid on [0, T_s] (grid has `grid + 1`
    /// points, the knots among them when `grid` is a multiple of 3).
    pub grid: usize,
    /// Gauss–Legendre points per spline piece for the criterion.
    pub quadrature: usize,
    /// Interior knots as fractions of T_s (uniform thirds).
    pub knots: [f64; 2],
    /// Friction coefficient μ of the ground (paper: 0.7).
    pub friction: f64,
    /// Lateral gap kept between the feet (m): the swing sole stays at least this far from the
    /// stance sole's inner edge (eq. 20 with a = l_p/2 + gap for a centred sole).
    pub foot_gap: f64,
    /// Lateral gap kept between the knees and between the ankles of the two legs (m).
    pub leg_gap: f64,
    /// Eq. (19): hip–ankle distance at most this fraction of the straight-leg reach.
    pub hip_reach: f64,
    /// Which constraint families the plan is subject to (`full` or `paper`).
    pub constraints: ConstraintSet,
}

impl Default for GaitSettings {
    fn default() -> Self {
        GaitSettings {
            ts: 0.58,
            grid: 24,
            quadrature: 5,
            knots: [1.0 / 3.0, 2.0 / 3.0],
            friction: 0.7,
            foot_gap: 0.01,
            leg_gap: 0.04,
            hip_reach: 0.98,
            constraints: ConstraintSet::Full,
        }
    }
}

/// A bad planner setting.
#[derive(Debug, Clone, thiserror::Error)]
#[error("gait setting {field}: {problem}")]
pub struct SettingsError {
    pub field: &'static str,
    pub problem: String,
}

impl GaitSettings {
    pub fn validate(&self) -> Result<(), SettingsError> {
        let bad = |field, problem: String| Err(SettingsError { field, problem });
        if !(self.ts.is_finite() && self.ts > 0.0) {
            return bad(
                "ts",
                format!("half-step duration must be positive, got {}", self.ts),
            );
        }
        if self.grid < 3 {
            return bad(
                "grid",
                format!("need at least 3 grid intervals, got {}", self.grid),
            );
        }
        if !(1..=12).contains(&self.quadrature) {
            return bad(
                "quadrature",
                format!("1 to 12 Gauss points per piece, got {}", self.quadrature),
            );
        }
        let [a, b] = self.knots;
        if !(a > 0.0 && a < b && b < 1.0) {
            return bad("knots", format!("need 0 < k1 < k2 < 1, got [{a}, {b}]"));
        }
        if !(self.friction.is_finite() && self.friction > 0.0) {
            return bad(
                "friction",
                format!("must be positive, got {}", self.friction),
            );
        }
        for (field, v) in [("foot_gap", self.foot_gap), ("leg_gap", self.leg_gap)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("must be ≥ 0, got {v}"));
            }
        }
        if !(self.hip_reach > 0.0 && self.hip_reach <= 1.0) {
            return bad(
                "hip_reach",
                format!("must be in (0, 1], got {}", self.hip_reach),
            );
        }
        Ok(())
    }

    /// Time of grid point k (0..=grid).
    pub fn grid_time(&self, k: usize) -> f64 {
        self.ts * k as f64 / self.grid as f64
    }
}
