//! The dynamics the validation's model side evaluates: a seam through which a test can put a
//! different (for instance deliberately wrong) implementation in place of the exact one, to show
//! that a verdict catches it.
//!
//! Validation uses the model's dynamics in two places only: Newton–Euler, eq. (1) and (4), on
//! the simulated motion ([`super::compare()`]) and the impact map, eq. (11)–(12) with a moving
//! base, on the measured pre-impact state ([`super::impact`], and the drop test
//! [`super::drop`]). [`ModelDynamics::EXACT`] holds [`newton_euler()`] and [`impact_map_moving`];
//! every entry point that takes no `ModelDynamics` uses it, so the shipped tool always runs the
//! exact dynamics. The planner, the feed-forward and the simulator never go through this seam:
//! a replacement changes the model's *predictions* only, as a bug in the dynamics code under
//! test would change what it predicts about the simulated motion.
//!
//! ```
//! use gaitlab::validate::model_dynamics::ModelDynamics;
//! // A variant with the impact map's impulse 30 % too large (tests/power.rs writes such ones).
//! fn wrong(
//!     robot: &gaitlab::model::Robot,
//!     q: &[f64; 12],
//!     v0: &nalgebra::Vector3<f64>,
//!     w0: &nalgebra::Vector3<f64>,
//!     dq: &[f64; 12],
//! ) -> Result<gaitlab::dynamics::Impact<f64>, gaitlab::dynamics::impact::ImpactError> {
//!     let mut i = gaitlab::dynamics::impact_map_moving(robot, q, v0, w0, dq)?;
//!     i.impulse.force *= 1.3;
//!     Ok(i)
//! }
//! let buggy = ModelDynamics { impact_map: wrong, ..ModelDynamics::EXACT };
//! # let _ = buggy;
//! ```

use crate::dynamics::impact::ImpactError;
use crate::dynamics::{
    impact_map_moving, newton_euler, BaseMotion, Impact, InverseDynamics, Wrench,
};
use crate::model::{Robot, NJ};
use nalgebra::Vector3;

/// Newton–Euler with the signature of [`newton_euler()`]: (robot, q, q̇, q̈, base motion,
/// gravity, wrench of the ground on the swing foot) → joint torques and stance reaction.
pub type NewtonEulerFn = fn(
    &Robot,
    &[f64; NJ],
    &[f64; NJ],
    &[f64; NJ],
    &BaseMotion<f64>,
    bool,
    Option<&Wrench<f64>>,
) -> InverseDynamics<f64>;

/// The impact map with the signature of [`impact_map_moving`]: (robot, q, ⁰V₀⁻, ⁰ω₀⁻, q̇⁻).
pub type ImpactMapFn = fn(
    &Robot,
    &[f64; NJ],
    &Vector3<f64>,
    &Vector3<f64>,
    &[f64; NJ],
) -> Result<Impact<f64>, ImpactError>;

/// The model side's dynamics (see the module doc).
#[derive(Debug, Clone, Copy)]
pub struct ModelDynamics {
    /// Newton–Euler on the simulated motion, eq. (1) and (4).
    pub newton_euler: NewtonEulerFn,
    /// The impact map on the measured pre-impact state, eq. (11)–(12).
    pub impact_map: ImpactMapFn,
}

impl ModelDynamics {
    /// The exact dynamics of [`crate::dynamics`]: what `gaitlab validate` uses.
    pub const EXACT: ModelDynamics = ModelDynamics {
        newton_euler: newton_euler::<f64>,
        impact_map: impact_map_moving::<f64>,
    };
}

impl Default for ModelDynamics {
    fn default() -> Self {
        Self::EXACT
    }
}
