//! The planner's model of one half step (paper §3–4): parameters → splines → trajectory,
//! constraints g(p) ≤ 0 (eq. 16–25) and criterion J (eq. 27).

pub mod constraint_set;
pub mod constraints;
pub mod criterion;
pub mod dense;
pub mod evaluation;
pub mod file;
pub mod half_step;
pub mod initial;
pub mod nlp;
pub mod params;
pub mod spline;

pub use constraint_set::ConstraintSet;
pub use constraints::{Family, Layout, Row};
pub use evaluation::{evaluate, Evaluation};
pub use half_step::{GaitError, HalfStep};
pub use params::{ParamFile, NP};

use serde::{Deserialize, Serialize};

/// Accepted half-step durations T_s (s): a walking half step lasts a fraction of a second to a
/// few seconds (the paper: 0.58 s); outside this range the splines' rates are absurd.
pub const TS_RANGE: (f64, f64) = (0.05, 5.0);
/// Most constraint-grid intervals (the NLP has ≈ 50 rows per interval).
pub const MAX_GRID: usize = 1000;
/// Largest ground friction coefficient the planner accepts.
pub const MAX_FRICTION: f64 = 10.0;
/// Shortest spline piece, as a fraction of T_s (shorter pieces make the rates explode).
pub const MIN_KNOT_GAP: f64 = 0.05;
/// Largest lateral gap between the feet or the legs (m).
pub const MAX_GAP: f64 = 1.0;

/// Planner inputs other than the robot and the parameters (bounds: [`GaitSettings::validate`]).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GaitSettings {
    /// Half-step duration T_s (s); the paper uses 0.58 s.
    pub ts: f64,
    /// Number of intervals of the uniform constraint grid on [0, T_s] (grid has `grid + 1`
    /// points, the knots among them when `grid` is a multiple of 3).
    pub grid: usize,
    /// Gauss–Legendre points per spline piece for the criterion.
    pub quadrature: usize,
    /// Interior knots as fractions of T_s (uniform thirds).
    pub knots: [f64; 2],
    /// Friction coefficient μ of the ground (paper: 0.7).
    pub friction: f64,
    /// Lateral gap kept between the feet (m): the swing sole stays at least this far from the
    /// stance sole's inner edge (eq. 20 with a = l_p/2 + gap for a centred sole).
    pub foot_gap: f64,
    /// Lateral gap kept between the knees and between the ankles of the two legs (m).
    pub leg_gap: f64,
    /// Eq. (19): hip–ankle distance at most this fraction of the straight-leg reach.
    pub hip_reach: f64,
    /// Which constraint families the plan is subject to (`full` or `paper`).
    pub constraints: ConstraintSet,
    /// Least height of the swing sole's corners in single support (m). 0 by default (the
    /// paper's constraint, SPEJBL's); [`GaitSettings::for_robot`] adds a margin for larger
    /// robots. Written to gait files only when not 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub swing_clearance: f64,
}

/// A planner setting by name: the fields of [`GaitSettings`] (their TOML keys), as a study
/// varies or pins them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum GaitKey {
    Ts,
    Grid,
    Quadrature,
    Knots,
    Friction,
    FootGap,
    LegGap,
    HipReach,
    Constraints,
    SwingClearance,
}

/// The value of a planner setting: a number, the constraint set's name, or the two knots.
#[derive(Debug, Clone, PartialEq)]
pub enum Setting {
    Num(f64),
    Text(String),
    Pair([f64; 2]),
}

impl GaitKey {
    /// Every key, in [`GaitSettings`]' field order.
    pub const ALL: [GaitKey; 10] = [
        GaitKey::Ts,
        GaitKey::Grid,
        GaitKey::Quadrature,
        GaitKey::Knots,
        GaitKey::Friction,
        GaitKey::FootGap,
        GaitKey::LegGap,
        GaitKey::HipReach,
        GaitKey::Constraints,
        GaitKey::SwingClearance,
    ];

    /// The TOML key.
    pub fn name(self) -> &'static str {
        match self {
            GaitKey::Ts => "ts",
            GaitKey::Grid => "grid",
            GaitKey::Quadrature => "quadrature",
            GaitKey::Knots => "knots",
            GaitKey::Friction => "friction",
            GaitKey::FootGap => "foot_gap",
            GaitKey::LegGap => "leg_gap",
            GaitKey::HipReach => "hip_reach",
            GaitKey::Constraints => "constraints",
            GaitKey::SwingClearance => "swing_clearance",
        }
    }

    /// The key named `name`.
    pub fn parse(name: &str) -> Option<GaitKey> {
        GaitKey::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl GaitSettings {
    /// The setting `key`.
    pub fn get(&self, key: GaitKey) -> Setting {
        let n = |x: f64| Setting::Num(x);
        match key {
            GaitKey::Ts => n(self.ts),
            GaitKey::Grid => n(self.grid as f64),
            GaitKey::Quadrature => n(self.quadrature as f64),
            GaitKey::Knots => Setting::Pair(self.knots),
            GaitKey::Friction => n(self.friction),
            GaitKey::FootGap => n(self.foot_gap),
            GaitKey::LegGap => n(self.leg_gap),
            GaitKey::HipReach => n(self.hip_reach),
            GaitKey::Constraints => Setting::Text(self.constraints.key().to_string()),
            GaitKey::SwingClearance => n(self.swing_clearance),
        }
    }

    /// Sets `key` to `value` (a count must be a whole non-negative number, the constraint set
    /// one of its names); the ranges are [`GaitSettings::validate`]'s.
    pub fn set(&mut self, key: GaitKey, value: &Setting) -> Result<(), String> {
        let count = |x: f64| {
            (x.fract() == 0.0 && (0.0..9.0e15).contains(&x))
                .then_some(x as usize)
                .ok_or_else(|| format!("gait setting `{}`: {x} is not a whole number", key.name()))
        };
        match (key, value) {
            (GaitKey::Constraints, Setting::Text(t)) => {
                self.constraints = ConstraintSet::parse(t)
                    .map_err(|e| format!("gait setting `constraints`: {e}"))?
            }
            (GaitKey::Constraints, _) => {
                return Err("gait setting `constraints`: full or paper".to_string())
            }
            (GaitKey::Knots, Setting::Pair(k)) => self.knots = *k,
            (GaitKey::Knots, _) => {
                return Err("gait setting `knots`: two fractions of T_s, [a, b]".to_string())
            }
            (_, Setting::Text(t)) => {
                return Err(format!(
                    "gait setting `{}`: `{t}` is not a number",
                    key.name()
                ))
            }
            (_, Setting::Pair(p)) => {
                return Err(format!(
                    "gait setting `{}`: {p:?} is not a number",
                    key.name()
                ))
            }
            (GaitKey::Ts, Setting::Num(x)) => self.ts = *x,
            (GaitKey::Grid, Setting::Num(x)) => self.grid = count(*x)?,
            (GaitKey::Quadrature, Setting::Num(x)) => self.quadrature = count(*x)?,
            (GaitKey::Friction, Setting::Num(x)) => self.friction = *x,
            (GaitKey::FootGap, Setting::Num(x)) => self.foot_gap = *x,
            (GaitKey::LegGap, Setting::Num(x)) => self.leg_gap = *x,
            (GaitKey::HipReach, Setting::Num(x)) => self.hip_reach = *x,
            (GaitKey::SwingClearance, Setting::Num(x)) => self.swing_clearance = *x,
        }
        Ok(())
    }
}

/// Default swing clearance per metre of leg reach beyond SPEJBL's (see
/// [`GaitSettings::for_robot`]).
pub const SWING_CLEARANCE_PER_METRE: f64 = 0.015;

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Default for GaitSettings {
    fn default() -> Self {
        GaitSettings {
            ts: 0.58,
            grid: 24,
            quadrature: 5,
            knots: [1.0 / 3.0, 2.0 / 3.0],
            friction: 0.7,
            foot_gap: 0.01,
            leg_gap: 0.04,
            hip_reach: 0.98,
            constraints: ConstraintSet::Full,
            swing_clearance: 0.0,
        }
    }
}

/// A bad planner setting.
#[derive(Debug, Clone, thiserror::Error)]
#[error("gait setting {field}: {problem}")]
pub struct SettingsError {
    pub field: &'static str,
    pub problem: String,
}

impl GaitSettings {
    /// The defaults for `robot`: the lateral gaps (`foot_gap`, `leg_gap`, tuned on SPEJBL)
    /// scaled by its hip width relative to SPEJBL's, and a swing clearance of 15 mm per metre of
    /// leg reach beyond SPEJBL's (SPEJBL's 0 cannot scale by a ratio; measured in rapier, a
    /// full-size robot at zero clearance grazes the ground with its swing foot and may fall:
    /// Talos at T_s = 0.6 and 1.0 s). Exactly the defaults for SPEJBL.
    pub fn for_robot(robot: &crate::model::Robot) -> Self {
        use crate::kinematics::size::{Size, SPEJBL_REACH};
        let w = Size::of(robot).width;
        let longer = crate::kinematics::ik::leg_reach(robot) - SPEJBL_REACH;
        let d = Self::default();
        GaitSettings {
            foot_gap: d.foot_gap * w,
            leg_gap: d.leg_gap * w,
            swing_clearance: SWING_CLEARANCE_PER_METRE * longer.max(0.0),
            ..d
        }
    }

    pub fn validate(&self) -> Result<(), SettingsError> {
        let bad = |field, problem: String| Err(SettingsError { field, problem });
        let (t0, t1) = TS_RANGE;
        if !(self.ts.is_finite() && self.ts >= t0 && self.ts <= t1) {
            return bad(
                "ts",
                format!(
                    "half-step duration must be in [{t0}, {t1}] s, got {}",
                    self.ts
                ),
            );
        }
        if !(3..=MAX_GRID).contains(&self.grid) {
            return bad(
                "grid",
                format!("need 3 to {MAX_GRID} grid intervals, got {}", self.grid),
            );
        }
        if !(1..=12).contains(&self.quadrature) {
            return bad(
                "quadrature",
                format!("1 to 12 Gauss points per piece, got {}", self.quadrature),
            );
        }
        let [a, b] = self.knots;
        if !(a >= MIN_KNOT_GAP && b - a >= MIN_KNOT_GAP && 1.0 - b >= MIN_KNOT_GAP) {
            return bad(
                "knots",
                format!(
                    "need 0 < k1 < k2 < 1 with the pieces at least {MIN_KNOT_GAP} of T_s long, got [{a}, {b}]"
                ),
            );
        }
        if !(self.friction.is_finite() && self.friction > 0.0 && self.friction <= MAX_FRICTION) {
            return bad(
                "friction",
                format!("must be in (0, {MAX_FRICTION}], got {}", self.friction),
            );
        }
        for (field, v) in [
            ("foot_gap", self.foot_gap),
            ("leg_gap", self.leg_gap),
            ("swing_clearance", self.swing_clearance),
        ] {
            if !(v.is_finite() && (0.0..=MAX_GAP).contains(&v)) {
                return bad(field, format!("must be in [0, {MAX_GAP}] m, got {v}"));
            }
        }
        if !(self.hip_reach > 0.0 && self.hip_reach <= 1.0) {
            return bad(
                "hip_reach",
                format!("must be in (0, 1], got {}", self.hip_reach),
            );
        }
        Ok(())
    }

    /// Time of grid point k (0..=grid).
    pub fn grid_time(&self, k: usize) -> f64 {
        self.ts * k as f64 / self.grid as f64
    }
}
