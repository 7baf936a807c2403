//! gaitlab: optimal cyclic gaits for a 3D flat-footed biped (paper: Tlalolini, Aoustin,
//! Chevallereau, "Modeling and optimal trajectory planning of a biped robot using Newton–Euler
//! formulation") and their validation in an independent physics engine (rapier).
//!
//! # Embedding gaitlab
//!
//! Load a robot, plan its optimal gait, replay it in rapier and compare it with the model; the
//! names come from [`prelude`]:
//!
//! ```no_run
//! use gaitlab::prelude::*;
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let robot = Robot::load_or_default(None)?; // or Robot::load(path): a robot file (TOML)
//! let plan = optimize(&robot, &PlanRequest::default(), &mut |_iteration| {})?;
//! println!("J = {}, v = {} m/s", plan.evaluation.criterion, plan.evaluation.speed);
//! let gait = PlannedGait::from_plan(&robot, &plan); // the simulator's reference
//! let v = replay_and_compare(&robot, &robot, &gait, &SimSettings::default(), &mut |_, _| {})?;
//! println!("normal force error {:?} of the weight", v.comparison.metrics.normal_force_rms_frac_weight);
//! # Ok(()) }
//! ```
//!
//! The dynamics alone: [`dynamics::inverse_dynamics`] (Newton–Euler: torques and the stance
//! reaction), [`dynamics::crba()`] (the joint-space mass matrix), [`dynamics::impact_map`].
//! `examples/plan_and_validate.rs` and `examples/dynamics.rs` are both, complete.
//! Robots are plain data ([`model::Robot`]); every algorithm is a function of a robot and a
//! state, generic over the scalar ([`scalar::Real`]: `f64` or dual numbers).
//!
//! # Layers
//!
//! Each module uses only the ones above it in this list (no cycles):
//!
//! 1. [`model`] — what a robot is: the modified-DH chain, link inertias, the sole, limits.
//! 2. [`kinematics`] — frames, Jacobians, centre of mass, the legs' inverse kinematics, the
//!    mirror behind the leg exchange.
//!    [`shapes`] — each link's shape in its link frame (the simulator's foot boxes, a capsule
//!    per bone), and their signed distances (parry3d).
//! 3. [`robot_file`] — robot files (TOML): loading and validation, the embedded SPEJBL, URDF.
//! 4. [`dynamics`] — Newton–Euler with the stance reaction, Lagrange form, CRBA, impact map.
//! 5. [`gait`] — the 43 parameters → a cyclic half step; its criterion, constraints, the NLP;
//!    [`sim`] — the rapier replay harness: world, PD + feed-forward, contact measurement.
//!    Neither knows the other.
//! 6. [`plan`] — the planner (SQP on the gait NLP), the speed sweep, a planned gait as the
//!    simulator's reference.
//! 7. [`validate`] — the analytic model against the simulation: comparison, metrics,
//!    scenarios, verdicts, reports.
//! 8. [`report`] — what the runs say: a scenario's outcome as one document rendered to the
//!    terminal, `summary.md` and its page; the report site (HTML pages with the walk player,
//!    the index, stick diagrams); the gait's constraint report.
//! 9. [`suite`] — `gaitlab validate` as a library call ([`suite::run_all`]): scenarios
//!    checked, run and reported, the index, the baselines.
//! 10. [`study`] — design and robustness studies: many plans and replays over a grid, one value
//!     at a time, or seeded samples; warm starts, threads, shards and their merge.
//!
//! Below them, with no gaitlab dependencies but [`seeded`]: [`scalar`] (f64 or dual numbers), [`optim`]
//! (a generic SQP on Clarabel), [`plot`] (figures), [`io`] (atomic file writes), [`fingerprint`]
//! (a portable content hash), [`parallel`] (the ordered parallel map of the validation studies), [`seeded`]
//! (a portable seeded random stream). [`batch`]
//! evaluates the dynamics over CSV files for the command line, [`bench`](mod@bench) times them.

/// The names an embedding program needs (`use gaitlab::prelude::*;`): a robot, a plan and the
/// simulator's reference made from it, a replay and its comparison with the model, a scenario
/// run, a study.
pub mod prelude {
    pub use crate::model::Robot;
    pub use crate::plan::{optimize, reference::PlannedGait, Plan, PlanRequest};
    pub use crate::sim::{replay, SimSettings};
    pub use crate::study::Study;
    pub use crate::suite::{run_all, SuiteOptions};
    pub use crate::validate::run::{run_scenario, PlanStore};
    pub use crate::validate::scenario::Scenario;
    pub use crate::validate::{replay_and_compare, Validation};
}

pub mod batch;
pub mod bench;
pub mod dynamics;
pub mod fingerprint;
pub mod gait;
pub mod io;
pub mod kinematics;
pub mod model;
pub mod optim;
pub mod parallel;
pub mod plan;
pub mod plot;
pub mod report;
pub mod robot_file;
pub mod scalar;
pub mod seeded;
pub mod shapes;
pub mod sim;
pub mod study;
pub mod suite;
pub mod validate;
