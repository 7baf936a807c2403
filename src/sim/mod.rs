//! The rapier replay harness: the robot in an independent physics engine, walking a planned
//! half-step reference with PD + feed-forward torques, with its ground reactions, centres of
//! pressure, joint states and impacts measured at every step.
//!
//! * [`frame`] — the model's R0 (x up) in rapier's world (y up), gravity, the mirrored frame of
//!   a left-foot stance: written once.
//! * [`world`] — the rapier world built from a [`Robot`](crate::model::Robot).
//! * [`contact`] — a foot's ground wrench from the contact impulses.
//! * [`impact_window`] — the steps an impact spans, found the same way online and offline.
//! * [`measure`] — what is recorded per step and its view in the model convention.
//! * [`reference`](mod@reference) — the [`Reference`] trait the planner implements, and simple references.
//! * [`replay`](mod@replay) — the walking loop: touchdown detection, leg exchange, falls.
//! * [`drop`](mod@drop) — a drop test: the robot in flight landing on one foot, passive.
//!
//! The simulator knows nothing of the analytic model: [`replay()`] returns the records and the
//! touchdowns, and [`crate::validate`] compares them with the model.

pub mod contact;
pub mod drop;
pub mod frame;
pub mod impact_window;
pub mod measure;
pub mod reference;
pub mod replay;
pub mod settings;
pub mod world;

pub use frame::{ModelFrame, Side, WorldFrame};
pub use reference::{HoldPosture, PlannedImpact, RefSample, Reference, Sway};
pub use replay::{replay, ReplayResult, Touchdown};
pub use settings::SimSettings;
pub use world::SimWorld;

/// Errors of the harness. A fall is not an error: it is reported in [`ReplayResult`].
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("invalid simulation setting `{field}`: {problem}")]
    Settings { field: String, problem: String },
    #[error("cannot build the rapier world: {0}")]
    Build(String),
    #[error("invalid reference: {0}")]
    Reference(String),
    #[error("{path}: cannot write: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
}
