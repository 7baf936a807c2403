//! The detection table: for every link, the smallest error of its mass, inertia and centre of
//! mass in the analytic model that the scenario's verdicts catch.
//!
//! Each error is put into the model only (the simulated robot stays true): the model's view of
//! the planned gait is rebuilt with it (its torques, hence the feed-forward, and its impact
//! map), the gait is replayed, and the scenario's tolerances judge the metrics. The errors are
//! tried from the smallest up, and the first one that fails a tolerance (or makes the robot
//! fall) is the link's detection threshold for that quantity. Mass and inertia errors are
//! relative (+1 % = ×1.01, the whole inertia tensor for the inertia); a centre-of-mass error is
//! a shift of the link's centre of mass along its frame's x axis (mm).
//!
//! Links are named in the model's labelling, in which link 0 (`right_foot` in SPEJBL's file) is
//! the stance foot of every half step and link 12 (`left_foot`) the swing foot: the model
//! relabels the legs at each impact (eq. 14). The stance foot does not move in the model, so
//! its inertia never enters the dynamics, and no error of it can be detected.

use crate::model::Robot;
use serde::{Deserialize, Serialize};

/// What the detection table shows, for the reports that print it.
pub const TABLE_NOTE: &str = "The smallest error of each link's mass, inertia and centre of mass \
(shift along the link's x axis) in the model that fails a verdict, and the first metric that \
fails. Links in the model's labelling: link 0 is the stance foot of every half step, link 12 the \
swing foot.";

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
    /// Centre-of-mass shifts along the link's x axis (mm).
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
            Quantity::Com => format!("{e} mm"),
            _ => format!("+{} %", 100.0 * e),
        }
    }

    /// The robot with `link`'s quantity off by `e`.
    pub fn apply(self, robot: &Robot, link: usize, e: f64) -> Robot {
        let mut r = robot.clone();
        let l = &mut r.links[link];
        match self {
            Quantity::Mass => l.mass *= 1.0 + e,
            Quantity::Inertia => l.inertia *= 1.0 + e,
            Quantity::Com => l.com.x += e * 1e-3,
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
}

/// The table.
#[derive(Debug, Clone, Serialize)]
pub struct Sensitivity {
    pub rows: Vec<SensitivityRow>,
}

impl Sensitivity {
    /// Rows as text cells: link, then the smallest detected mass, inertia and centre-of-mass
    /// errors (with the first failing metric).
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
                        "{} ({})",
                        q.format(e),
                        r.failing.first().map(String::as_str).unwrap_or("fell")
                    ),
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
