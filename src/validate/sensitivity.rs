//! The detection table: for every link, the smallest error of its mass, inertia and centre of
//! mass in the analytic model that the scenario's verdicts catch.
//!
//! Each error is put into the model only (the simulated robot stays true): the model's view of
//! the planned gait is rebuilt with it (its torques, hence the feed-forward, and its impact
//! map), the gait is replayed, and the scenario's tolerances judge the metrics. The errors are
//! tried from the smallest up, and the first one that fails a tolerance (or makes the robot
//! fall) is the link's detection threshold for that quantity. Mass and inertia errors are
//! relative (+1 % = ×1.01, the whole inertia tensor for the inertia); a centre-of-mass error is
//! a shift of the link's centre of mass (mm) along the axis of its frame that the gait sees
//! best ([`com_visibility`]: the axis along which a shift moves the model's torques and
//! reaction's CoP most, measured against the scenario's tolerances). Along a vertical axis of a
//! link at rest a shift changes nothing (gravity is parallel to it), so a fixed axis would
//! report such links as unseen for no other reason.
//!
//! Links are named in the model's labelling, in which link 0 (`right_foot` in SPEJBL's file) is
//! the stance foot of every half step and link 12 (`left_foot`) the swing foot: the model
//! relabels the legs at each impact (eq. 14). The stance foot does not move in the model, so
//! its inertia never enters the dynamics, and no error of it can be detected.

use crate::kinematics::forward_kinematics;
use crate::model::{Robot, NJ, NL};
use crate::sim::Reference;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// What the detection table shows, for the reports that print it.
pub const TABLE_NOTE: &str = "The smallest error of each link's mass, inertia and centre of mass \
(shift along the axis of the link's frame the gait sees best) in the model that fails a verdict, \
and the first metric that fails. Links in the model's labelling: link 0 is the stance foot of \
every half step, link 12 the swing foot.";

/// The `[sensitivity]` section of a scenario: the errors to try, smallest first.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivitySpec {
    /// Relative mass errors (0.01 = +1 %).
    #[serde(default)]
    pub mass: Vec<f64>,
    /// Relative inertia-tensor errors.
    #[serde(default)]
    pub inertia: Vec<f64>,
    /// Centre-of-mass shifts (mm), along each link's best-seen axis ([`com_visibility`]).
    #[serde(default)]
    pub com_mm: Vec<f64>,
}

/// The quantity a row is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    Mass,
    Inertia,
    Com,
}

/// A shift in mm to three significant digits, trailing zeros dropped: 0.5, 2, 20, and a
/// robot's scaled shifts as 5.45 rather than 5.451391487589468.
fn short_mm(e: f64) -> String {
    if e == 0.0 || !e.is_finite() {
        return format!("{e}");
    }
    let digits = (2 - e.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{e:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

impl Quantity {
    pub const ALL: [Quantity; 3] = [Quantity::Mass, Quantity::Inertia, Quantity::Com];

    pub fn name(self) -> &'static str {
        match self {
            Quantity::Mass => "mass",
            Quantity::Inertia => "inertia",
            Quantity::Com => "centre of mass",
        }
    }

    /// The errors of `spec` for this quantity.
    pub fn errors(self, spec: &SensitivitySpec) -> &[f64] {
        match self {
            Quantity::Mass => &spec.mass,
            Quantity::Inertia => &spec.inertia,
            Quantity::Com => &spec.com_mm,
        }
    }

    /// An error as text: `+2 %` or `5 mm`.
    pub fn format(self, e: f64) -> String {
        match self {
            Quantity::Com => format!("{} mm", short_mm(e)),
            _ => format!("+{} %", 100.0 * e),
        }
    }

    /// The robot with `link`'s quantity off by `e`; a centre-of-mass shift along the link
    /// frame's `axis` (0, 1, 2 = x, y, z).
    pub fn apply(self, robot: &Robot, link: usize, e: f64, axis: usize) -> Robot {
        let mut r = robot.clone();
        let l = &mut r.links[link];
        match self {
            Quantity::Mass => l.mass *= 1.0 + e,
            Quantity::Inertia => l.inertia *= 1.0 + e,
            Quantity::Com => l.com[axis] += e * 1e-3,
        }
        r
    }
}

/// Bounds of a `[sensitivity]` section: (field, problem) of the first value out of them.
pub fn check(spec: &SensitivitySpec) -> Result<(), (&'static str, String)> {
    if Quantity::ALL.iter().all(|q| q.errors(spec).is_empty()) {
        return Err(("mass", "give at least one of mass, inertia, com_mm".into()));
    }
    for (key, q, max) in [
        ("mass", Quantity::Mass, 1.0),
        ("inertia", Quantity::Inertia, 1.0),
        ("com_mm", Quantity::Com, 100.0),
    ] {
        let e = q.errors(spec);
        if e.len() > 20 {
            return Err((key, format!("at most 20 values, got {}", e.len())));
        }
        if let Some(x) = e
            .iter()
            .find(|x| !(x.is_finite() && **x > 0.0 && **x <= max))
        {
            return Err((key, format!("each value must be in (0, {max}], got {x}")));
        }
        if e.windows(2).any(|w| w[1] <= w[0]) {
            return Err((
                key,
                "values must increase (they are tried smallest first)".into(),
            ));
        }
    }
    Ok(())
}

/// One link and quantity: the smallest error caught, and by which metrics.
#[derive(Debug, Clone, Serialize)]
pub struct SensitivityRow {
    pub link: String,
    pub quantity: Quantity,
    /// The smallest error tried that fails a verdict (relative for mass and inertia, mm for
    /// the centre of mass), `None` if none of them does.
    pub smallest_detected: Option<f64>,
    pub failing: Vec<String>,
    /// Replays run for this row.
    pub tried: usize,
    /// For a centre-of-mass row, the link-frame axis of the shift (`x`, `y` or `z`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axis: Option<&'static str>,
    /// The largest error tried (the last of the list when none was detected).
    #[serde(skip)]
    pub largest_tried: Option<f64>,
}

/// How a centre-of-mass shift of a link shows in the model's predictions along the plan: per
/// mm of shift along each axis of the link's frame, the RMS change of the twelve joint torques
/// (N·m, as `torque_rms_nm` averages), of the stance reaction's CoP (mm), and the worst joint's
/// mean torque change relative to its RMS torque (as `mb_torque_bias_max_frac` measures: max_j
/// |mean Δτ_j| / RMS τ_j), by Newton–Euler (eq. 1, 4) on the shifted model. All are linear in
/// the shift.
#[derive(Debug, Clone, Serialize)]
pub struct ComVisibility {
    pub link: String,
    /// Per axis x, y, z: torque change RMS (N·m per mm), CoP change RMS (mm per mm) and the
    /// worst joint's relative torque bias (per mm).
    pub torque_per_mm: [f64; 3],
    pub cop_per_mm: [f64; 3],
    pub bias_per_mm: [f64; 3],
    /// The axis the gait sees best: the largest of torque change / torque tolerance, CoP
    /// change / CoP tolerance and bias / bias tolerance (a tolerance of 1 where the scenario
    /// judges none); x on a tie.
    pub axis: usize,
}

impl ComVisibility {
    pub fn axis_name(&self) -> &'static str {
        ["x", "y", "z"][self.axis]
    }
}

/// The tolerances, when the scenario judges them, that [`com_visibility`] weighs the axes with
/// and that an undetected error is set against: the moving-base model's `mb_torque_rms_nm`
/// (N·m) and `mb_cop_rms_mm` (mm), the verdicts that catch most dynamics errors (an inertia
/// error), and `mb_torque_bias_max_frac` (a centre-of-mass shift).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct VisibilityTolerances {
    #[serde(rename = "torque_tolerance")]
    pub torque: Option<f64>,
    #[serde(rename = "cop_tolerance")]
    pub cop: Option<f64>,
    #[serde(rename = "bias_tolerance")]
    pub bias: Option<f64>,
}

/// [`ComVisibility`] of every link over `samples` instants of one planned half step, its best
/// axis chosen against the tolerances `tol`.
pub fn com_visibility(
    robot: &Robot,
    gait: &dyn Reference,
    samples: usize,
    tol: VisibilityTolerances,
) -> Vec<ComVisibility> {
    use crate::dynamics::newton_euler::inverse_dynamics;
    let ts = gait.ts();
    let states: Vec<_> = (0..samples)
        .map(|s| gait.sample(ts * (s as f64 + 0.5) / samples as f64))
        .collect();
    let predict = |r: &Robot| -> Vec<([f64; NJ], Option<(f64, f64)>)> {
        states
            .iter()
            .map(|st| {
                let id = inverse_dynamics(r, &st.q, &st.dq, &st.ddq);
                let loaded = id.reaction.force.x > 0.0;
                (id.tau, loaded.then(|| id.reaction.cop()))
            })
            .collect()
    };
    let base = predict(robot);
    // RMS of each joint's planned torque, the scale of `mb_torque_bias_max_frac`.
    let tau_rms: [f64; NJ] = std::array::from_fn(|j| {
        (base.iter().map(|(t, _)| t[j] * t[j]).sum::<f64>() / samples as f64).sqrt()
    });
    let (tt, ct, bt) = (
        tol.torque.unwrap_or(1.0),
        tol.cop.unwrap_or(1.0),
        tol.bias.unwrap_or(1.0),
    );
    (0..NL)
        .map(|k| {
            let (mut torque_per_mm, mut cop_per_mm, mut bias_per_mm) =
                ([0.0; 3], [0.0; 3], [0.0; 3]);
            for a in 0..3 {
                let shifted = predict(&Quantity::Com.apply(robot, k, 1.0, a));
                let (mut dt2, mut dc2, mut nc) = (0.0, 0.0, 0usize);
                let mut dsum = [0.0f64; NJ];
                for ((t0, c0), (t1, c1)) in base.iter().zip(&shifted) {
                    dt2 += t0.iter().zip(t1).map(|(x, y)| (y - x).powi(2)).sum::<f64>();
                    for j in 0..NJ {
                        dsum[j] += t1[j] - t0[j];
                    }
                    if let (Some(c0), Some(c1)) = (c0, c1) {
                        dc2 += ((c1.0 - c0.0).powi(2) + (c1.1 - c0.1).powi(2)) * 1e6;
                        nc += 1;
                    }
                }
                torque_per_mm[a] = (dt2 / (samples * NJ) as f64).sqrt();
                cop_per_mm[a] = if nc > 0 {
                    (dc2 / nc as f64).sqrt()
                } else {
                    0.0
                };
                bias_per_mm[a] = (0..NJ)
                    .filter(|&j| tau_rms[j] > 0.0)
                    .map(|j| (dsum[j] / samples as f64).abs() / tau_rms[j])
                    .fold(0.0, f64::max);
            }
            let score = |a: usize| {
                (torque_per_mm[a] / tt)
                    .max(cop_per_mm[a] / ct)
                    .max(bias_per_mm[a] / bt)
            };
            let axis = (0..3).fold(0, |best, a| if score(a) > score(best) { a } else { best });
            ComVisibility {
                link: robot.links[k].name.clone(),
                torque_per_mm,
                cop_per_mm,
                bias_per_mm,
                axis,
            }
        })
        .collect()
}

/// Why a link's inertia error can go unseen: how the link turns in the planned gait, and how
/// far an inertia error moves the model's predictions.
///
/// An inertia error enters the dynamics only through the link's inertial moment about its
/// centre of mass, M_k = I_k ω̇_k + ω_k × (I_k ω_k) (the Euler term of Newton–Euler, eq. 4):
/// the whole tensor off by e moves M_k by e·M_k, which reaches the torque of every joint j ≤ k
/// as z_j·(e·M_k) and the stance reaction's moment whole. ω_k = Σ_{i≤k} z_i q̇_i and
/// ω̇_k = Σ_{i≤k} (z_i q̈_i + ω_{i−1} × z_i q̇_i) along the plan (stance foot at rest).
#[derive(Debug, Clone, Serialize)]
pub struct InertiaVisibility {
    pub link: String,
    /// Largest |ω_k| over the half step (rad/s).
    pub peak_rate: f64,
    /// The link-frame axis (`x`, `y` or `z`) carrying the largest share of ∫|ω_k|² dt, and
    /// that share.
    pub main_axis: &'static str,
    pub main_axis_share: f64,
    /// Largest |I_k ω̇_k + ω_k × I_k ω_k| (N·m).
    pub peak_inertial_moment: f64,
    /// At the largest inertia error tried: the RMS change of the predicted joint torques (over
    /// the twelve joints and the half step, as `torque_rms_nm` averages) and of the stance
    /// reaction's moment (N·m), and the RMS shift of the reaction's centre of pressure that
    /// moment change gives at the planned normal force (mm).
    pub torque_change_rms: f64,
    pub moment_change_rms: f64,
    pub cop_change_rms_mm: f64,
    /// The error the two changes are for (relative).
    pub error: f64,
}

/// [`InertiaVisibility`] of every link over `samples` instants of one planned half step, for an
/// inertia error of `error`.
pub fn inertia_visibility(
    robot: &Robot,
    gait: &dyn Reference,
    error: f64,
    samples: usize,
) -> Vec<InertiaVisibility> {
    let ts = gait.ts();
    let mut rate2 = [[0.0f64; 3]; NL];
    let mut peak = [0.0f64; NL];
    let mut peak_m = [0.0f64; NL];
    let (mut dtau2, mut dm2, mut dcop2) = ([0.0f64; NL], [0.0f64; NL], [0.0f64; NL]);
    for s in 0..samples {
        let t = ts * (s as f64 + 0.5) / samples as f64;
        let r = gait.sample(t);
        let f = forward_kinematics(robot, &r.q);
        let z: Vec<Vector3<f64>> = (0..=NJ).map(|i| f[i].rot * Vector3::z()).collect();
        let (mut w, mut dw) = (Vector3::zeros(), Vector3::zeros());
        for k in 0..NL {
            if k > 0 {
                let (zi, qd, qdd) = (z[k], r.dq[k - 1], r.ddq[k - 1]);
                dw += zi * qdd + w.cross(&zi) * qd;
                w += zi * qd;
            }
            let rot: Matrix3<f64> = f[k].rot;
            let i_w = rot * robot.links[k].inertia * rot.transpose();
            let m = i_w * dw + w.cross(&(i_w * w));
            let w_link = rot.transpose() * w;
            for a in 0..3 {
                rate2[k][a] += w_link[a] * w_link[a];
            }
            peak[k] = peak[k].max(w.norm());
            peak_m[k] = peak_m[k].max(m.norm());
            let dm = m * error;
            dm2[k] += dm.norm_squared();
            // The CoP (y, z) = (−M_z, M_y)/F_x in R0: the moment's tangential part moves it.
            let fx = r.reaction.force.x;
            if fx > 0.0 {
                dcop2[k] += (dm.y * dm.y + dm.z * dm.z) / (fx * fx) * 1e6;
            }
            dtau2[k] += (1..=k.min(NJ)).map(|j| z[j].dot(&dm).powi(2)).sum::<f64>();
        }
    }
    let n = samples as f64;
    (0..NL)
        .map(|k| {
            let total: f64 = rate2[k].iter().sum();
            let a = (0..3)
                .max_by(|&a, &b| rate2[k][a].total_cmp(&rate2[k][b]))
                .unwrap_or(0);
            InertiaVisibility {
                link: robot.links[k].name.clone(),
                peak_rate: peak[k],
                main_axis: ["x", "y", "z"][a],
                main_axis_share: if total > 0.0 {
                    rate2[k][a] / total
                } else {
                    0.0
                },
                peak_inertial_moment: peak_m[k],
                torque_change_rms: (dtau2[k] / (n * NJ as f64)).sqrt(),
                moment_change_rms: (dm2[k] / n).sqrt(),
                cop_change_rms_mm: (dcop2[k] / n).sqrt(),
                error,
            }
        })
        .collect()
}

/// The table.
#[derive(Debug, Clone, Serialize)]
pub struct Sensitivity {
    pub rows: Vec<SensitivityRow>,
    /// Per link, how visible its inertia is in this gait (empty when no inertia error was
    /// tried).
    pub visibility: Vec<InertiaVisibility>,
    /// Per link, how visible a centre-of-mass shift is, and the axis it was tried along (empty
    /// when no shift was tried).
    pub com_visibility: Vec<ComVisibility>,
    /// What an undetected error is set against.
    #[serde(flatten)]
    pub tolerances: VisibilityTolerances,
}

/// " (tolerance T)" for a tolerance the scenario judges, else nothing.
fn against(tol: Option<f64>) -> String {
    tol.map_or(String::new(), |t| format!(" (tolerance {t:.2e})"))
}

impl Sensitivity {
    /// "not detected", and why, for an inertia error of `link` that no verdict caught.
    fn why_unseen(&self, link: &str) -> String {
        let Some(v) = self.visibility.iter().find(|v| v.link == link) else {
            return "not detected".into();
        };
        if v.peak_rate == 0.0 {
            return "not detected: the link does not turn in the model (the stance foot)".into();
        }
        format!(
            "not detected: it turns at most {:.2} rad/s, {:.0} % of it about its {} axis; \
             +{:.0} % moves the model's torques by {:.2e} N·m RMS{} and its CoP by {:.2e} mm \
             RMS{}",
            v.peak_rate,
            100.0 * v.main_axis_share,
            v.main_axis,
            100.0 * v.error,
            v.torque_change_rms,
            against(self.tolerances.torque),
            v.cop_change_rms_mm,
            against(self.tolerances.cop),
        )
    }

    /// "not detected", and how little the largest shift tried moves the model, for a
    /// centre-of-mass shift of `link` that no verdict caught.
    fn com_unseen(&self, link: &str, largest: Option<f64>) -> String {
        let (Some(v), Some(e)) = (self.com_visibility.iter().find(|v| v.link == link), largest)
        else {
            return "not detected".into();
        };
        let a = v.axis;
        let shift = Quantity::Com.format(e);
        format!(
            "not detected along {} up to {shift}: {shift} moves the model's torques by {:.2e} N·m \
             RMS{}, its CoP by {:.2e} mm RMS{} and the worst joint's torque bias by {:.2e} of \
             its RMS torque{}",
            v.axis_name(),
            v.torque_per_mm[a] * e,
            against(self.tolerances.torque),
            v.cop_per_mm[a] * e,
            against(self.tolerances.cop),
            v.bias_per_mm[a] * e,
            against(self.tolerances.bias),
        )
    }

    /// Rows as text cells: link, then the smallest detected mass, inertia and centre-of-mass
    /// errors (with the first failing metric and, for a shift, its axis; for an undetected
    /// inertia error or shift, why).
    pub fn table(&self) -> ([&'static str; 4], Vec<[String; 4]>) {
        let mut links: Vec<&str> = Vec::new();
        for r in &self.rows {
            if !links.contains(&r.link.as_str()) {
                links.push(&r.link);
            }
        }
        let cell = |link: &str, q: Quantity| {
            self.rows
                .iter()
                .find(|r| r.link == link && r.quantity == q)
                .map_or("—".to_string(), |r| match r.smallest_detected {
                    Some(e) => format!(
                        "{}{} ({})",
                        q.format(e),
                        r.axis.map_or(String::new(), |a| format!(" along {a}")),
                        r.failing.first().map(String::as_str).unwrap_or("fell")
                    ),
                    None if q == Quantity::Inertia => self.why_unseen(link),
                    None if q == Quantity::Com => self.com_unseen(link, r.largest_tried),
                    None => "not detected".into(),
                })
        };
        let rows = links
            .iter()
            .map(|l| {
                [
                    l.to_string(),
                    cell(l, Quantity::Mass),
                    cell(l, Quantity::Inertia),
                    cell(l, Quantity::Com),
                ]
            })
            .collect();
        (
            [
                "link",
                "mass error detected",
                "inertia error detected",
                "centre-of-mass shift detected",
            ],
            rows,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::short_mm;

    /// The shipped lists print as written; a robot's scaled shifts to three digits.
    #[test]
    fn shifts_print_to_three_significant_digits() {
        let cases = [
            (0.5, "0.5"),
            (2.0, "2"),
            (20.0, "20"),
            (0.05, "0.05"),
            (5.451391487589468, "5.45"),
            (54.51391487589468, "54.5"),
            (13.62847871897367, "13.6"),
        ];
        for (e, s) in cases {
            assert_eq!(short_mm(e), s, "{e}");
        }
    }
}
