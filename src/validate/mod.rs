//! The analytic model against the simulation: per-step predictions of the model on the
//! simulated motion and of the plan, the impacts, and the error metrics.
//!
//! * [`compare`] — the model (`newton_euler`) evaluated on the simulated q, q̇ and q̈ (central
//!   differences of the simulated q̇), and the plan, next to each simulated step.
//! * [`impact`] — simulated velocity jumps and impulses across each touchdown against
//!   `impact_map` applied to the simulated pre-impact state.
//! * [`metrics`] — the summary numbers (JSON keys with their units).
//! * [`run`] — a validation scenario: gait, simulator, model mismatch, verdicts and studies.
//! * [`report`] — the report directory of a scenario.

pub mod compare;
pub mod figures;
pub mod impact;
pub mod metrics;
pub mod report;
pub mod run;
pub mod scenario;

pub use compare::{compare, ComparedStep, Comparison};
pub use impact::ImpactComparison;
pub use metrics::Metrics;
