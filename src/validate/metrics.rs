//! The summary metrics of a replay. Field names are the JSON keys and carry their units; a
//! metric with nothing to measure (no impact, no loaded CoP) is `None` (JSON `null`), never NaN.
//!
//! Unprefixed force/moment/CoP/torque metrics compare the simulation with the model evaluated on
//! the simulated motion; `plan_` ones compare it with the reference's planned reaction. Both
//! cover the continuous phase only (see [`super::compare`](mod@super::compare) for the excluded windows). Impact
//! metrics are the worst over the touchdowns.

use super::metric_table::{Group, MetricInfo, Worse, K_BEHAVIOUR, K_ERROR};
use serde::Serialize;

/// The one list of metrics: each row is a field of [`Metrics`] (its JSON key, with its doc) and
/// its facts in [`METRICS`] (unit, label, the direction that is worse, group, whether a floor
/// applies, calibration factor k; see [`super::metric_table`]). Adding a metric is one row here
/// plus its computation.
macro_rules! metrics {
    ($(
        $(#[$meta:meta])*
        $name:ident: $unit:literal, $label:literal, $worse:ident, $group:ident, floor $floor:literal, k $k:expr;
    )*) => {
        /// Summary metrics (see the module doc).
        #[derive(Debug, Clone, Default, PartialEq, Serialize)]
        pub struct Metrics {
            $( $(#[$meta])* pub $name: Option<f64>, )*
        }

        /// Every metric's facts, in the order of [`Metrics`]' fields.
        pub const METRICS: &[MetricInfo] = &[
            $( MetricInfo {
                name: stringify!($name),
                unit: $unit,
                label: $label,
                worse: Worse::$worse,
                group: Group::$group,
                floor: $floor,
                k: $k,
            }, )*
        ];

        impl Metrics {
            /// Looks a metric up by name (`None` also for an unknown name).
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $( stringify!($name) => self.$name, )*
                    _ => None,
                }
            }

            /// (name, value) pairs in declaration order.
            pub fn pairs(&self) -> Vec<(String, Option<f64>)> {
                vec![ $( (stringify!($name).to_string(), self.$name), )* ]
            }
        }
    };
}

const E: Option<f64> = Some(K_ERROR);
const B: Option<f64> = Some(K_BEHAVIOUR);

metrics! {
    /// RMS of (simulated − predicted) stance normal force, as a fraction of the weight.
    normal_force_rms_frac_weight: "of the weight", "normal force RMS, rigid foot", Higher, RigidFoot, floor true, k E;
    /// Largest |simulated − predicted| stance normal force / weight.
    normal_force_max_frac_weight: "of the weight", "normal force max, rigid foot", Higher, RigidFoot, floor true, k E;
    /// RMS of the tangential force difference / weight.
    tangential_force_rms_frac_weight: "of the weight", "tangential force RMS, rigid foot", Higher, RigidFoot, floor true, k E;
    /// RMS of |ΔM| about R0's origin (N·m).
    moment_rms_nm: "N·m", "moment RMS, rigid foot", Higher, RigidFoot, floor true, k E;
    /// RMS and largest CoP distance (mm), over steps where both carry load: the simulated CoP
    /// from rapier's contact points against the model's CoP of its predicted wrench.
    cop_rms_mm: "mm", "CoP RMS, rigid foot", Higher, RigidFoot, floor true, k E;
    cop_max_mm: "mm", "CoP max, rigid foot", Higher, RigidFoot, floor true, k None;
    /// RMS distance (mm) between the simulated CoP from the contact points and the CoP of the
    /// simulated wrench by the model's formula (y, z) = (−M_z/F_x, M_y/F_x): a check of the
    /// measurement's reduction and of that formula, independent of the dynamics.
    cop_points_vs_wrench_rms_mm: "mm", "CoP of the contact points vs of the wrench", Higher, Measurement, floor true, k E;
    /// RMS and largest (applied − predicted) joint torque (N·m).
    torque_rms_nm: "N·m", "joint torque RMS, rigid foot", Higher, RigidFoot, floor true, k E;
    torque_max_nm: "N·m", "joint torque max, rigid foot", Higher, RigidFoot, floor true, k None;
    /// The same three with the model given the stance foot's measured motion (`mb_` = moving
    /// base): what remains is the model, not its fixed-foot assumption.
    mb_normal_force_rms_frac_weight: "of the weight", "normal force RMS, measured foot motion", Higher, MovingBase, floor true, k E;
    /// RMS of |F_p − F̂| / weight: the stance reaction the simulated momentum needs
    /// ([`Measured::momentum_force`](super::compare::Measured::momentum_force)) against the
    /// moving-base model's. The model's masses against the simulator's, through the motion alone:
    /// no contact force enters it, so the simulator's contact-force bookkeeping does not either.
    mb_momentum_force_rms_frac_weight: "of the weight", "force RMS against the simulated momentum, measured foot motion", Higher, MovingBase, floor true, k E;
    mb_cop_rms_mm: "mm", "CoP RMS, measured foot motion", Higher, MovingBase, floor true, k E;
    /// Largest CoP distance (mm) of the moving-base model.
    mb_cop_max_mm: "mm", "CoP max, measured foot motion", Higher, MovingBase, floor true, k None;
    mb_torque_rms_nm: "N·m", "joint torque RMS, measured foot motion", Higher, MovingBase, floor true, k E;
    /// The worst joint's torque bias: max over joints j of |mean(τ_j − τ̂_j)| / RMS(τ_j), the
    /// mean over the continuous phase of the applied minus the moving-base model's torque,
    /// relative to the torque the joint carries (`None` when no joint carries any). A wrong
    /// mass or centre of mass of link k changes the gravity moment m_k g × δ that every joint
    /// between the stance foot and link k carries, a persistent offset that the mean keeps while
    /// the simulator's step-to-step error averages out; the RMS over all joints
    /// (`mb_torque_rms_nm`) dilutes a change at one joint by √12 and adds it to that noise.
    mb_torque_bias_max_frac: "of the joint's RMS torque", "worst joint's torque bias, measured foot motion", Higher, MovingBase, floor true, k E;
    plan_normal_force_rms_frac_weight: "of the weight", "plan: normal force RMS", Higher, Plan, floor true, k E;
    plan_normal_force_max_frac_weight: "of the weight", "plan: normal force max", Higher, Plan, floor true, k None;
    plan_tangential_force_rms_frac_weight: "of the weight", "plan: tangential force RMS", Higher, Plan, floor true, k E;
    plan_moment_rms_nm: "N·m", "plan: moment RMS", Higher, Plan, floor true, k E;
    plan_cop_rms_mm: "mm", "plan: CoP RMS", Higher, Plan, floor true, k E;
    plan_cop_max_mm: "mm", "plan: CoP max", Higher, Plan, floor true, k None;
    /// |Δq̇_sim − Δq̇_pred| / |Δq̇_pred| with `impact_map` on the simulated pre-impact state.
    impact_velocity_jump_rel_err: "relative", "impact joint-velocity jump", Higher, Impact, floor true, k E;
    /// |I_sim − I_pred| / |I_pred| on the impulse force (N·s), over the impact window.
    impact_impulse_rel_err: "relative", "impact impulse force", Higher, Impact, floor true, k E;
    /// |M_sim − M_pred| / |I_pred| of the impulse's moment about the landing sole origin O13
    /// (mm): how far from the map's line of action the measured impulse acts.
    impact_impulse_moment_err_mm: "mm", "impact impulse moment about O13", Higher, Impact, floor true, k E;
    /// The old stance foot's jump in velocity (of R0's origin) against the map's, and its jump
    /// in angular velocity times the sole length, as fractions of the landing foot's approach
    /// speed.
    impact_base_velocity_jump_err_frac: "of the landing speed", "old stance foot's velocity jump", Higher, Impact, floor true, k E;
    impact_base_angular_jump_err_frac: "of the landing speed", "old stance foot's angular jump × sole length", Higher, Impact, floor true, k E;
    /// The same two from the raw window (rates `impact_window_steps` after the last contact-free
    /// step, impulse summed over the window, no extrapolation to the impact instant).
    impact_velocity_jump_rel_err_raw: "relative", "impact joint jump, raw window", Higher, Impact, floor true, k None;
    impact_impulse_rel_err_raw: "relative", "impact impulse, raw window", Higher, Impact, floor true, k None;
    /// Impulsive normal impulse on the old stance foot (see `ImpactComparison::
    /// old_stance_impulse`) / predicted normal impulse, largest magnitude (signed) over the
    /// touchdowns (the model assumes 0: the old stance foot lifts off without impulse).
    impact_old_stance_normal_frac: "of the impulse", "old stance foot's impulsive normal impulse", Higher, Impact, floor false, k None;
    /// The same against the planned impact.
    plan_impact_velocity_jump_rel_err: "relative", "plan: impact joint jump", Higher, Plan, floor true, k None;
    plan_impact_impulse_rel_err: "relative", "plan: impact impulse", Higher, Plan, floor true, k None;
    /// RMS of q_ref − q over joints and steps (rad).
    tracking_rms_rad: "rad", "tracking RMS", Higher, Behaviour, floor false, k B;
    /// The same over the last half step only: whether the tracking is back to normal at the end
    /// of the run (push recovery).
    last_half_step_tracking_rms_rad: "rad", "tracking RMS, last half step", Higher, Behaviour, floor false, k B;
    /// ‖τ − τ_ff‖ / ‖τ‖ over the continuous phase.
    pd_torque_share: "of the torque", "PD share of the torque", Higher, Behaviour, floor false, k None;
    /// Largest tangential displacement of the stance sole origin within a half step (mm).
    stance_slip_max_mm: "mm", "stance slip max", Higher, Behaviour, floor false, k B;
    /// Largest angle between the stance sole normal and the vertical (deg).
    stance_tilt_max_deg: "deg", "stance tilt max", Higher, Behaviour, floor false, k B;
    half_steps_completed: "", "half steps completed", Lower, Count, floor false, k None;
    /// Number of steps in the continuous-phase metrics.
    compared_steps: "", "steps compared", Lower, Count, floor false, k None;
    /// Drop test ([`super::drop`]): the worst over its states of the impact errors above (joint
    /// jump, base velocity and angular jumps, impulse force, impulse moment about O13), and the
    /// number of states measured.
    drop_velocity_jump_rel_err: "relative", "drop: joint-velocity jump", Higher, Drop, floor false, k E;
    drop_base_velocity_jump_err_frac: "of the landing speed", "drop: base velocity jump", Higher, Drop, floor false, k E;
    drop_base_angular_jump_err_frac: "of the landing speed", "drop: base angular jump", Higher, Drop, floor false, k E;
    drop_impulse_rel_err: "relative", "drop: impulse force", Higher, Drop, floor false, k E;
    drop_impulse_moment_err_mm: "mm", "drop: impulse moment about O13", Higher, Drop, floor false, k E;
    /// The median over the drop's measured states of the joint-jump and impulse errors: the
    /// model's error in a typical landing. The worst state is the simulator's outlier more
    /// than the model's (on the humanoid it is a different state at every time step, 4.7–8 %,
    /// while the median stays 0.4–0.8 %), so a model error too small to move the worst state
    /// moves the median.
    drop_velocity_jump_rel_err_median: "relative", "drop: joint-velocity jump, median state", Higher, Drop, floor false, k E;
    drop_impulse_rel_err_median: "relative", "drop: impulse force, median state", Higher, Drop, floor false, k E;
    drop_states_measured: "", "drop: states measured", Lower, Drop, floor false, k None;
    /// The links' shapes over the replay ([`crate::sim::measure::link_contacts`]): the smallest
    /// signed distance (mm) between the swing and the stance leg and between the swing leg's
    /// non-foot links and the ground (worse when smaller); the number of
    /// steps in which a link touched another leg's link or a non-foot link touched the ground,
    /// and the time of the first (s).
    shape_clearance_min_mm: "mm", "link shapes: least clearance", Lower, Behaviour, floor false, k None;
    link_contacts: "steps", "link contacts", Higher, Behaviour, floor false, k None;
    link_contact_first_s: "s", "first link contact", Lower, Behaviour, floor false, k None;
}

impl Metrics {
    /// The link-contact metrics of a replay.
    pub fn set_link_contacts(&mut self, c: &crate::sim::measure::LinkContacts) {
        self.shape_clearance_min_mm = c.min_clearance.is_finite().then_some(c.min_clearance * 1e3);
        self.link_contacts = Some(c.steps as f64);
        self.link_contact_first_s = c.first.as_ref().map(|f| f.0);
    }
}

/// The names of every metric (the JSON keys of [`Metrics`]), sorted.
pub fn metric_names() -> Vec<String> {
    let mut v: Vec<String> = METRICS.iter().map(|m| m.name.to_string()).collect();
    v.sort();
    v
}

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
