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
    /// Counts.
    Count,
    /// The drop test.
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

const fn m(
    name: &'static str,
    unit: &'static str,
    label: &'static str,
    group: Group,
    floor: bool,
    k: Option<f64>,
) -> MetricInfo {
    MetricInfo {
        name,
        unit,
        label,
        worse: Worse::Higher,
        group,
        floor,
        k,
    }
}

const E: Option<f64> = Some(K_ERROR);
const B: Option<f64> = Some(K_BEHAVIOUR);

use Group::*;

/// Every metric, in the order of [`super::Metrics`]'s fields.
pub const METRICS: &[MetricInfo] = &[
    m(
        "normal_force_rms_frac_weight",
        "of the weight",
        "normal force RMS, rigid foot",
        RigidFoot,
        true,
        E,
    ),
    m(
        "normal_force_max_frac_weight",
        "of the weight",
        "normal force max, rigid foot",
        RigidFoot,
        true,
        E,
    ),
    m(
        "tangential_force_rms_frac_weight",
        "of the weight",
        "tangential force RMS, rigid foot",
        RigidFoot,
        true,
        E,
    ),
    m(
        "moment_rms_nm",
        "N·m",
        "moment RMS, rigid foot",
        RigidFoot,
        true,
        E,
    ),
    m(
        "cop_rms_mm",
        "mm",
        "CoP RMS, rigid foot",
        RigidFoot,
        true,
        E,
    ),
    m(
        "cop_max_mm",
        "mm",
        "CoP max, rigid foot",
        RigidFoot,
        true,
        None,
    ),
    m(
        "cop_points_vs_wrench_rms_mm",
        "mm",
        "CoP of the contact points vs of the wrench",
        Measurement,
        true,
        E,
    ),
    m(
        "torque_rms_nm",
        "N·m",
        "joint torque RMS, rigid foot",
        RigidFoot,
        true,
        E,
    ),
    m(
        "torque_max_nm",
        "N·m",
        "joint torque max, rigid foot",
        RigidFoot,
        true,
        None,
    ),
    m(
        "mb_normal_force_rms_frac_weight",
        "of the weight",
        "normal force RMS, measured foot motion",
        MovingBase,
        true,
        E,
    ),
    m(
        "mb_cop_rms_mm",
        "mm",
        "CoP RMS, measured foot motion",
        MovingBase,
        true,
        E,
    ),
    m(
        "mb_torque_rms_nm",
        "N·m",
        "joint torque RMS, measured foot motion",
        MovingBase,
        true,
        E,
    ),
    m(
        "plan_normal_force_rms_frac_weight",
        "of the weight",
        "plan: normal force RMS",
        Plan,
        true,
        E,
    ),
    m(
        "plan_normal_force_max_frac_weight",
        "of the weight",
        "plan: normal force max",
        Plan,
        true,
        None,
    ),
    m(
        "plan_tangential_force_rms_frac_weight",
        "of the weight",
        "plan: tangential force RMS",
        Plan,
        true,
        E,
    ),
    m(
        "plan_moment_rms_nm",
        "N·m",
        "plan: moment RMS",
        Plan,
        true,
        E,
    ),
    m("plan_cop_rms_mm", "mm", "plan: CoP RMS", Plan, true, E),
    m("plan_cop_max_mm", "mm", "plan: CoP max", Plan, true, None),
    m(
        "impact_velocity_jump_rel_err",
        "relative",
        "impact joint-velocity jump",
        Impact,
        true,
        E,
    ),
    m(
        "impact_impulse_rel_err",
        "relative",
        "impact impulse force",
        Impact,
        true,
        E,
    ),
    m(
        "impact_impulse_moment_err_mm",
        "mm",
        "impact impulse moment about O13",
        Impact,
        true,
        E,
    ),
    m(
        "impact_base_velocity_jump_err_frac",
        "of the landing speed",
        "old stance foot's velocity jump",
        Impact,
        true,
        E,
    ),
    m(
        "impact_base_angular_jump_err_frac",
        "of the landing speed",
        "old stance foot's angular jump × sole length",
        Impact,
        true,
        E,
    ),
    m(
        "impact_velocity_jump_rel_err_raw",
        "relative",
        "impact joint jump, raw window",
        Impact,
        true,
        None,
    ),
    m(
        "impact_impulse_rel_err_raw",
        "relative",
        "impact impulse, raw window",
        Impact,
        true,
        None,
    ),
    m(
        "impact_old_stance_normal_frac",
        "of the impulse",
        "old stance foot's impulsive normal impulse",
        Impact,
        false,
        None,
    ),
    m(
        "plan_impact_velocity_jump_rel_err",
        "relative",
        "plan: impact joint jump",
        Plan,
        true,
        None,
    ),
    m(
        "plan_impact_impulse_rel_err",
        "relative",
        "plan: impact impulse",
        Plan,
        true,
        None,
    ),
    m(
        "tracking_rms_rad",
        "rad",
        "tracking RMS",
        Behaviour,
        false,
        B,
    ),
    m(
        "last_half_step_tracking_rms_rad",
        "rad",
        "tracking RMS, last half step",
        Behaviour,
        false,
        B,
    ),
    m(
        "pd_torque_share",
        "of the torque",
        "PD share of the torque",
        Behaviour,
        false,
        None,
    ),
    m(
        "stance_slip_max_mm",
        "mm",
        "stance slip max",
        Behaviour,
        false,
        B,
    ),
    m(
        "stance_tilt_max_deg",
        "deg",
        "stance tilt max",
        Behaviour,
        false,
        B,
    ),
    MetricInfo {
        worse: Worse::Lower,
        ..m(
            "half_steps_completed",
            "",
            "half steps completed",
            Count,
            false,
            None,
        )
    },
    MetricInfo {
        worse: Worse::Lower,
        ..m("compared_steps", "", "steps compared", Count, false, None)
    },
    m(
        "drop_velocity_jump_rel_err",
        "relative",
        "drop: joint-velocity jump",
        Drop,
        false,
        E,
    ),
    m(
        "drop_base_velocity_jump_err_frac",
        "of the landing speed",
        "drop: base velocity jump",
        Drop,
        false,
        E,
    ),
    m(
        "drop_base_angular_jump_err_frac",
        "of the landing speed",
        "drop: base angular jump",
        Drop,
        false,
        E,
    ),
    m(
        "drop_impulse_rel_err",
        "relative",
        "drop: impulse force",
        Drop,
        false,
        E,
    ),
    m(
        "drop_impulse_moment_err_mm",
        "mm",
        "drop: impulse moment about O13",
        Drop,
        false,
        E,
    ),
    MetricInfo {
        worse: Worse::Lower,
        ..m(
            "drop_states_measured",
            "",
            "drop: states measured",
            Count,
            false,
            None,
        )
    },
];

/// The facts of the metric `name`, if it is one.
pub fn info(name: &str) -> Option<&'static MetricInfo> {
    METRICS.iter().find(|m| m.name == name)
}
