//! The summary metrics of a replay. Field names are the JSON keys and carry their units; a
//! metric with nothing to measure (no impact, no loaded CoP) is `None` (JSON `null`), never NaN.
//!
//! Unprefixed force/moment/CoP/torque metrics compare the simulation with the model evaluated on
//! the simulated motion; `plan_` ones compare it with the reference's planned reaction. Both
//! cover the continuous phase only (see [`super::compare`](mod@super::compare) for the excluded windows). Impact
//! metrics are the worst over the touchdowns.

use serde::Serialize;

/// Summary metrics (see the module doc).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Metrics {
    /// RMS of (simulated − predicted) stance normal force, as a fraction of the weight.
    pub normal_force_rms_frac_weight: Option<f64>,
    /// Largest |simulated − predicted| stance normal force / weight.
    pub normal_force_max_frac_weight: Option<f64>,
    /// RMS of the tangential force difference / weight.
    pub tangential_force_rms_frac_weight: Option<f64>,
    /// RMS of |ΔM| about R0's origin (N·m).
    pub moment_rms_nm: Option<f64>,
    /// RMS and largest CoP distance (mm), over steps where both carry load: the simulated CoP
    /// from rapier's contact points against the model's CoP of its predicted wrench.
    pub cop_rms_mm: Option<f64>,
    pub cop_max_mm: Option<f64>,
    /// RMS distance (mm) between the simulated CoP from the contact points and the CoP of the
    /// simulated wrench by the model's formula (y, z) = (−M_z/F_x, M_y/F_x): a check of the
    /// measurement's reduction and of that formula, independent of the dynamics.
    pub cop_points_vs_wrench_rms_mm: Option<f64>,
    /// RMS and largest (applied − predicted) joint torque (N·m).
    pub torque_rms_nm: Option<f64>,
    pub torque_max_nm: Option<f64>,
    /// The same three with the model given the stance foot's measured motion (`mb_` = moving
    /// base): what remains is the model, not its fixed-foot assumption.
    pub mb_normal_force_rms_frac_weight: Option<f64>,
    pub mb_cop_rms_mm: Option<f64>,
    pub mb_torque_rms_nm: Option<f64>,
    pub plan_normal_force_rms_frac_weight: Option<f64>,
    pub plan_normal_force_max_frac_weight: Option<f64>,
    pub plan_tangential_force_rms_frac_weight: Option<f64>,
    pub plan_moment_rms_nm: Option<f64>,
    pub plan_cop_rms_mm: Option<f64>,
    pub plan_cop_max_mm: Option<f64>,
    /// |Δq̇_sim − Δq̇_pred| / |Δq̇_pred| with `impact_map` on the simulated pre-impact state.
    pub impact_velocity_jump_rel_err: Option<f64>,
    /// |I_sim − I_pred| / |I_pred| on the impulse force (N·s), over the impact window.
    pub impact_impulse_rel_err: Option<f64>,
    /// |M_sim − M_pred| / |I_pred| of the impulse's moment about the landing sole origin O13
    /// (mm): how far from the map's line of action the measured impulse acts.
    pub impact_impulse_moment_err_mm: Option<f64>,
    /// The old stance foot's jump in velocity (of R0's origin) against the map's, and its jump
    /// in angular velocity times the sole length, as fractions of the landing foot's approach
    /// speed.
    pub impact_base_velocity_jump_err_frac: Option<f64>,
    pub impact_base_angular_jump_err_frac: Option<f64>,
    /// The same two from the raw window (rates `impact_window_steps` after the last contact-free
    /// step, impulse summed over the window, no extrapolation to the impact instant).
    pub impact_velocity_jump_rel_err_raw: Option<f64>,
    pub impact_impulse_rel_err_raw: Option<f64>,
    /// Impulsive normal impulse on the old stance foot (see `ImpactComparison::
    /// old_stance_impulse`) / predicted normal impulse, largest magnitude (signed) over the
    /// touchdowns (the model assumes 0: the old stance foot lifts off without impulse).
    pub impact_old_stance_normal_frac: Option<f64>,
    /// The same against the planned impact.
    pub plan_impact_velocity_jump_rel_err: Option<f64>,
    pub plan_impact_impulse_rel_err: Option<f64>,
    /// RMS of q_ref − q over joints and steps (rad).
    pub tracking_rms_rad: Option<f64>,
    /// The same over the last half step only: whether the tracking is back to normal at the end
    /// of the run (push recovery).
    pub last_half_step_tracking_rms_rad: Option<f64>,
    /// ‖τ − τ_ff‖ / ‖τ‖ over the continuous phase.
    pub pd_torque_share: Option<f64>,
    /// Largest tangential displacement of the stance sole origin within a half step (mm).
    pub stance_slip_max_mm: Option<f64>,
    /// Largest angle between the stance sole normal and the vertical (deg).
    pub stance_tilt_max_deg: Option<f64>,
    pub half_steps_completed: Option<f64>,
    /// Number of steps in the continuous-phase metrics.
    pub compared_steps: Option<f64>,
    /// Drop test ([`super::drop`]): the worst over its states of the impact errors above (joint
    /// jump, base velocity and angular jumps, impulse force, impulse moment about O13), and the
    /// number of states measured.
    pub drop_velocity_jump_rel_err: Option<f64>,
    pub drop_base_velocity_jump_err_frac: Option<f64>,
    pub drop_base_angular_jump_err_frac: Option<f64>,
    pub drop_impulse_rel_err: Option<f64>,
    pub drop_impulse_moment_err_mm: Option<f64>,
    pub drop_states_measured: Option<f64>,
    /// The links' shapes over the replay ([`crate::sim::measure::link_contacts`]): the smallest
    /// signed distance (mm) between the swing and the stance leg and between the swing leg's
    /// non-foot links and the ground (worse when smaller, see [`LOWER_BOUNDS`]); the number of
    /// steps in which a link touched another leg's link or a non-foot link touched the ground,
    /// and the time of the first (s).
    pub shape_clearance_min_mm: Option<f64>,
    pub link_contacts: Option<f64>,
    pub link_contact_first_s: Option<f64>,
}

/// Metrics that are worse when smaller: a tolerance on one is the least value that passes
/// (every other tolerance is the largest).
pub const LOWER_BOUNDS: [&str; 1] = ["shape_clearance_min_mm"];

impl Metrics {
    /// (name, value) pairs in declaration order.
    pub fn pairs(&self) -> Vec<(String, Option<f64>)> {
        match serde_json::to_value(self) {
            Ok(serde_json::Value::Object(map)) => {
                // serde_json's map is sorted unless preserve_order is on; keep declaration order
                // by re-reading the field list.
                FIELDS
                    .iter()
                    .map(|k| (k.to_string(), map.get(*k).and_then(|v| v.as_f64())))
                    .collect()
            }
            _ => Vec::new(),
        }
    }

    /// The link-contact metrics of a replay.
    pub fn set_link_contacts(&mut self, c: &crate::sim::measure::LinkContacts) {
        self.shape_clearance_min_mm = c.min_clearance.is_finite().then(|| c.min_clearance * 1e3);
        self.link_contacts = Some(c.steps as f64);
        self.link_contact_first_s = c.first.as_ref().map(|f| f.0);
    }

    /// Looks a metric up by name.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.pairs()
            .into_iter()
            .find(|(k, _)| k == name)
            .and_then(|(_, v)| v)
    }
}

/// The names of every metric (the JSON keys of [`Metrics`], taken from the type itself so a new
/// field is known at once), sorted.
pub fn metric_names() -> Vec<String> {
    match serde_json::to_value(Metrics::default()) {
        Ok(serde_json::Value::Object(map)) => map.keys().cloned().collect(),
        _ => FIELDS.iter().map(|s| s.to_string()).collect(),
    }
}

/// Metric names in declaration order.
pub const FIELDS: &[&str] = &[
    "normal_force_rms_frac_weight",
    "normal_force_max_frac_weight",
    "tangential_force_rms_frac_weight",
    "moment_rms_nm",
    "cop_rms_mm",
    "cop_max_mm",
    "cop_points_vs_wrench_rms_mm",
    "torque_rms_nm",
    "torque_max_nm",
    "mb_normal_force_rms_frac_weight",
    "mb_cop_rms_mm",
    "mb_torque_rms_nm",
    "plan_normal_force_rms_frac_weight",
    "plan_normal_force_max_frac_weight",
    "plan_tangential_force_rms_frac_weight",
    "plan_moment_rms_nm",
    "plan_cop_rms_mm",
    "plan_cop_max_mm",
    "impact_velocity_jump_rel_err",
    "impact_impulse_rel_err",
    "impact_impulse_moment_err_mm",
    "impact_base_velocity_jump_err_frac",
    "impact_base_angular_jump_err_frac",
    "impact_velocity_jump_rel_err_raw",
    "impact_impulse_rel_err_raw",
    "impact_old_stance_normal_frac",
    "plan_impact_velocity_jump_rel_err",
    "plan_impact_impulse_rel_err",
    "tracking_rms_rad",
    "last_half_step_tracking_rms_rad",
    "pd_torque_share",
    "stance_slip_max_mm",
    "stance_tilt_max_deg",
    "half_steps_completed",
    "compared_steps",
    "drop_velocity_jump_rel_err",
    "drop_base_velocity_jump_err_frac",
    "drop_base_angular_jump_err_frac",
    "drop_impulse_rel_err",
    "drop_impulse_moment_err_mm",
    "drop_states_measured",
    "shape_clearance_min_mm",
    "link_contacts",
    "link_contact_first_s",
];

/// Running RMS and largest magnitude of a series.
#[derive(Debug, Clone, Copy, Default)]
pub struct Stat {
    n: usize,
    sum2: f64,
    max: f64,
}

impl Stat {
    pub fn push(&mut self, x: f64) {
        if x.is_finite() {
            self.n += 1;
            self.sum2 += x * x;
            self.max = self.max.max(x.abs());
        }
    }
    pub fn rms(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.sum2 / self.n as f64).sqrt())
    }
    pub fn max_abs(&self) -> Option<f64> {
        (self.n > 0).then_some(self.max)
    }
}
