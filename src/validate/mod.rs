//! The analytic model against the simulation: per-step predictions of the model on the
//! simulated motion and of the plan, the impacts, and the error metrics.
//!
//! * [`compare`](mod@compare) — the model (`newton_euler`) evaluated on the simulated q, q̇ and q̈ (central
//!   differences of the simulated q̇), and the plan, next to each simulated step.
//! * [`impact`] — simulated velocity jumps and impulses across each touchdown against
//!   `impact_map` applied to the simulated pre-impact state.
//! * [`metrics`] — the summary numbers (JSON keys with their units); [`metric_table`] — the
//!   facts about each (unit, label, worse direction, group, floor, calibration factor).
//! * [`floor`] — the simulator's own share of each metric (refined and contact-varied replays).
//! * [`calibrate`] — tolerances from the floor and the clean model's error.
//! * [`experiment`] — the engine: one run (simulated robot, the model's view of a gait,
//!   settings, push) to its replay, metrics and verdicts; every replay of a scenario, of its
//!   sub-studies and of a study point is one.
//! * [`run`] — a validation scenario: gait, simulator, model mismatch, verdicts; its plan cache,
//!   its sub-studies (convergence, detection, sensitivity, floors, recovery) and the scenarios of
//!   a robot with no scenario file.
//! * [`output`] — the time series (CSV) and summary (JSON) of a validated replay.
//! * [`scenario`] — scenario files.

pub mod baseline;
pub mod calibrate;
pub mod compare;
pub mod drop;
pub mod experiment;
pub mod figures;
pub mod floor;
pub mod impact;
pub mod metric_table;
pub mod metrics;
pub mod model_dynamics;
pub mod output;
pub mod run;
pub mod scenario;
pub mod sensitivity;

pub use compare::{compare, ComparedStep, Comparison};
pub use impact::ImpactComparison;
pub use metrics::Metrics;

use crate::model::Robot;
use crate::sim::{replay, Reference, ReplayResult, SimError, SimSettings};

/// A replay and its comparison with the analytic model.
#[derive(Debug, Clone)]
pub struct Validation {
    /// What the simulator measured.
    pub replay: ReplayResult,
    /// The model's predictions next to it, the plan and the metrics.
    pub comparison: Comparison,
    /// Contacts of the links' shapes other than the feet on the ground (its figures are also
    /// in the metrics).
    pub link_contacts: crate::sim::measure::LinkContacts,
}

/// Replays `reference` on the simulated `robot`, then compares the records with the predictions
/// of the analytic `model` (the same robot, or a different one in a model-mismatch study).
pub fn replay_and_compare(
    robot: &Robot,
    model: &Robot,
    reference: &dyn Reference,
    settings: &SimSettings,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<Validation, SimError> {
    replay_and_compare_with(
        &model_dynamics::ModelDynamics::EXACT,
        robot,
        model,
        reference,
        settings,
        progress,
    )
}

/// [`replay_and_compare`] with the model side's dynamics given (see [`model_dynamics`]).
pub fn replay_and_compare_with(
    dynamics: &model_dynamics::ModelDynamics,
    robot: &Robot,
    model: &Robot,
    reference: &dyn Reference,
    settings: &SimSettings,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<Validation, SimError> {
    let replay = replay(robot, reference, settings, progress)?;
    let mut comparison = compare::compare_with(
        dynamics,
        model,
        reference,
        settings,
        &replay.records,
        &replay.touchdowns,
        robot,
    );
    let link_contacts = crate::sim::measure::link_contacts(robot, &replay.records);
    comparison.metrics.set_link_contacts(&link_contacts);
    Ok(Validation {
        replay,
        comparison,
        link_contacts,
    })
}
