//! gaitlab: optimal cyclic gaits for a 3D flat-footed biped (paper: Tlalolini, Aoustin,
//! Chevallereau, "Modeling and optimal trajectory planning of a biped robot using Newton–Euler
//! formulation") and their validation in an independent physics engine (rapier).
//!
//! # Layers
//!
//! Each module uses only the ones above it in this list (no cycles):
//!
//! 1. [`model`] — what a robot is: the modified-DH chain, link inertias, the sole, limits.
//! 2. [`kinematics`] — frames, Jacobians, centre of mass, the legs' inverse kinematics, the
//!    mirror behind the leg exchange.
//! 3. [`robot_file`] — robot files (TOML): loading and validation, the embedded SPEJBL, URDF.
//! 4. [`dynamics`] — Newton–Euler with the stance reaction, Lagrange form, CRBA, impact map.
//! 5. [`gait`] — the 43 parameters → a cyclic half step; its criterion, constraints, the NLP;
//!    [`sim`] — the rapier replay harness: world, PD + feed-forward, contact measurement.
//!    Neither knows the other.
//! 6. [`plan`] — the planner (SQP on the gait NLP), the speed sweep, a planned gait as the
//!    simulator's reference.
//! 7. [`validate`] — the analytic model against the simulation: comparison, metrics,
//!    scenarios, verdicts, reports.
//! 8. [`report`] — the report site: HTML pages with the walk player, `summary.md`, stick
//!    diagrams.
//!
//! Below them, with no gaitlab dependencies: [`scalar`] (f64 or dual numbers), [`optim`]
//! (a generic SQP on Clarabel), [`plot`] (figures), [`io`] (atomic file writes). [`batch`]
//! evaluates the dynamics over CSV files for the command line.

pub mod batch;
pub mod dynamics;
pub mod gait;
pub mod io;
pub mod kinematics;
pub mod model;
pub mod optim;
pub mod plan;
pub mod plot;
pub mod report;
pub mod robot_file;
pub mod scalar;
pub mod sim;
pub mod validate;
