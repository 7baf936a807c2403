//! Dynamics of the biped: Newton–Euler with the stance-foot reaction (eq. 1, 4), the Lagrange
//! form by unit accelerations (eq. 2–5, 9–10), the composite-rigid-body algorithm, and the
//! impact map (eq. 11–13).

pub mod crba;
pub mod impact;
pub mod lagrange;
pub mod newton_euler;

pub use crba::{crba, crba_full};
pub use impact::{impact_map, impact_map_moving, Impact};
pub use newton_euler::{inverse_dynamics, newton_euler, BaseMotion, InverseDynamics, Wrench};

use nalgebra::SMatrix;

/// Number of generalized coordinates with the stance foot free: [V₀, ω₀, q̇] (eq. 4).
pub const NV: usize = 18;

/// 12×12 joint-space inertia matrix D_s.
pub type MassMatrix<T = f64> = SMatrix<T, 12, 12>;
/// 18×18 inertia matrix D of eq. (4), coordinates ordered [⁰V₀, ⁰ω₀, q̇].
pub type FullMassMatrix<T = f64> = SMatrix<T, NV, NV>;
/// D_f of eq. (5): 18×6.
pub type ContactMatrix<T = f64> = SMatrix<T, NV, 6>;
