//! The facts about each metric, in one table: its unit, label, which direction is worse, its
//! group, whether the simulator's floor applies to it (see [`super::floor`]) and the factor k
//! that [`super::calibrate`] multiplies the floor and the clean error by to make its tolerance.
//!
//! The names are the JSON keys of [`super::Metrics`] (a test checks that the two agree). Every
//! report, the calibration and the floor estimate read this table; nothing else states these
//! facts.

/// Which way a metric gets worse.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Worse {
    /// An error: larger is worse.
    Higher,
    /// A count of what worked (half steps walked, states measured): smaller is worse.
    Lower,
}

/// What a metric compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Group {
    /// The model on the simulated motion, rigid stance foot (the planner's assumption).
    RigidFoot,
    /// The model on the simulated motion with the stance foot's measured motion.
    MovingBase,
    /// The measurement's own consistency (independent of the dynamics).
    Measurement,
    /// The plan against the simulation.
    Plan,
    /// Impacts in the walk against the impact map.
    Impact,
    /// How the controller and the contact behaved (not a model error).
    Behaviour,
    /// Counts of a walk.
    Count,
    /// The drop test (its count of states measured included).
    Drop,
}

/// One metric's facts.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MetricInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub label: &'static str,
    pub worse: Worse,
    pub group: Group,
    /// Whether the value is an error of the model against the simulator, part of which is the
    /// simulator's own (its floor is estimated and the verdict says resolved / within floor).
    pub floor: bool,
    /// Calibration factor: tolerance = k · max(floor, clean value); `None`: not calibrated (no
    /// tolerance is written for it).
    pub k: Option<f64>,
}

/// k of the model-error metrics: 1.5 (the clean model passes with a third of its error in
/// reserve; a smaller k would fail the clean run on the noise between versions of rapier).
pub const K_ERROR: f64 = 1.5;
/// k of the behaviour metrics (tracking, slip, tilt): 2 — they are not model errors but must
/// stay near the clean run's (a wrong feed-forward tracks worse).
pub const K_BEHAVIOUR: f64 = 2.0;

pub use super::metrics::METRICS;

/// The facts of the metric `name`, if it is one.
pub fn info(name: &str) -> Option<&'static MetricInfo> {
    METRICS.iter().find(|m| m.name == name)
}

/// Whether `name` is a metric that is worse when smaller (a count, a clearance): its tolerance
/// is the least value that passes, and a baseline flags it when it shrinks.
pub fn worse_when_lower(name: &str) -> bool {
    info(name).is_some_and(|m| m.worse == Worse::Lower)
}
