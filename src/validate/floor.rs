//! The simulator's floor per metric: how much of a metric is the simulator's own error.
//!
//! Every walk scenario's run is repeated as a list of independent jobs ([`floor_jobs`], run on
//! the worker threads with the scenario's other replays): at `dt/2` and, where cheap, `dt/4`
//! (both the step and the impact windows' fine step refined,
//! [`crate::sim::SimSettings::refined`]), and with rapier's contact stiffer
//! (natural frequency ×2) and more damped (damping ratio ×2) — a compliant-contact error that
//! refining the step cannot see. From these, for each metric with a floor (the metric table's
//! `floor`), with v₀ the scenario's value and v₁, v₂ the values at dt/2, dt/4:
//!
//! * **Observed order** p = log₂(|v₀ − v₁| / |v₁ − v₂|) when the three converge monotonically
//!   (same sign of the differences, shrinking), clamped to [0.25, 4]; with only v₀, v₁, p = 1
//!   is assumed (rapier's semi-implicit Euler is first order).
//! * **Richardson extrapolation** v∞ = v_f + (v_f − v_c)/(2^p − 1) over the two finest
//!   values (v_c the coarser, v_f the finer): the value at a zero step. Without monotone
//!   convergence of three values there is none, and the step part is the range of the values
//!   (max − min over v₀, v₁, v₂: every pair, not only the distance from v₀).
//! * **The floor** F = max(|v₀ − v∞|, |v₀ − v(contact ×2)|, |v₀ − v(ζ ×2)|): the largest
//!   change the simulator's own discretisation or contact model makes to the metric.
//! * **Verdict on the model error:** *resolved* when v₀ > [`RESOLVE_FACTOR`] · F (the model's
//!   error stands above the simulator's by that factor: it is the model's), *within the floor*
//!   otherwise (the simulator cannot tell this much model error from its own).

use super::metric_table;
use crate::sim::SimSettings;
use serde::Serialize;
use std::collections::BTreeMap;

/// A metric is *resolved* when its value exceeds this many floors.
pub const RESOLVE_FACTOR: f64 = 2.0;
/// The `dt/4` replay runs only when it takes at most this many steps (it costs four replays).
pub const MAX_QUARTER_STEPS: f64 = 60_000.0;

/// One extra replay of the floor estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FloorJob {
    /// What differs from the scenario's run: `dt/2`, `dt/4`, `contact frequency ×2`,
    /// `contact damping ×2`.
    pub label: String,
    #[serde(skip)]
    pub settings: SimSettings,
}

/// The floor jobs of a run at `settings` of `steps` steps (dt/4 only when cheap; the contact
/// jobs only when the contact softness is set).
pub fn floor_jobs(settings: &SimSettings, steps: f64) -> Vec<FloorJob> {
    let mut jobs = vec![FloorJob {
        label: "dt/2".into(),
        settings: settings.clone().refined(2.0),
    }];
    if 4.0 * steps <= MAX_QUARTER_STEPS {
        jobs.push(FloorJob {
            label: "dt/4".into(),
            settings: settings.clone().refined(4.0),
        });
    }
    if let Some((f, z)) = settings.contact_softness {
        for (label, c) in [
            ("contact frequency ×2", (2.0 * f, z)),
            ("contact damping ×2", (f, 2.0 * z)),
        ] {
            jobs.push(FloorJob {
                label: label.into(),
                settings: SimSettings {
                    contact_softness: Some(c),
                    ..settings.clone()
                },
            });
        }
    }
    jobs
}

/// Whether the model's error stands above the simulator's floor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Resolution {
    /// value > RESOLVE_FACTOR · floor.
    Resolved,
    /// value ≤ RESOLVE_FACTOR · floor.
    WithinFloor,
}

/// The floor of one metric.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricFloor {
    pub metric: String,
    pub value: f64,
    /// (dt, value) of the refined replays, coarsest first (the scenario's own first).
    pub refined: Vec<(f64, f64)>,
    pub observed_order: Option<f64>,
    pub extrapolated: Option<f64>,
    /// |v₀ − v| for each contact variant (label, change).
    pub contact: Vec<(String, f64)>,
    pub floor: f64,
    pub resolution: Resolution,
}

/// The floors of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Floors {
    /// The extra replays, in the order they ran.
    pub jobs: Vec<String>,
    pub resolve_factor: f64,
    pub metrics: Vec<MetricFloor>,
}

impl Floors {
    /// The floor of `metric`, if estimated.
    pub fn get(&self, metric: &str) -> Option<&MetricFloor> {
        self.metrics.iter().find(|m| m.metric == metric)
    }
}

/// Observed order and Richardson extrapolation of values at steps h, h/2 (, h/4): `(p, v∞)`;
/// see the module doc. `None` for v∞ when three values do not converge monotonically.
pub fn richardson(values: &[f64]) -> (Option<f64>, Option<f64>) {
    let extrapolate =
        |coarse: f64, fine: f64, p: f64| fine + (fine - coarse) / (2f64.powf(p) - 1.0);
    match values {
        [v0, v1] => (None, Some(extrapolate(*v0, *v1, 1.0))),
        [v0, v1, v2, ..] => {
            let (d1, d2) = (v0 - v1, v1 - v2);
            if d1 != 0.0 && d2 != 0.0 && d1.signum() == d2.signum() && d2.abs() < d1.abs() {
                let p = (d1.abs() / d2.abs()).log2().clamp(0.25, 4.0);
                (Some(p), Some(extrapolate(*v1, *v2, p)))
            } else {
                (None, None)
            }
        }
        _ => (None, None),
    }
}

/// The floor of one metric from its value, its refined values (dt/2, dt/4 …) and its contact
/// variants (see the module doc).
pub fn metric_floor(
    metric: &str,
    value: f64,
    refined: &[(f64, f64)],
    contact: &[(String, f64)],
) -> MetricFloor {
    let values: Vec<f64> = refined.iter().map(|r| r.1).collect();
    let (order, extrapolated) = richardson(&values);
    let step_part = match extrapolated {
        Some(x) => (value - x).abs(),
        // Not converging yet: the range of all the values (oscillatory convergence: the
        // discretisation uncertainty is at least the spread of the solutions, Celik et al.
        // 2008, J. Fluids Eng. 130(7) 078001), not only their distance from v₀.
        None => {
            let (lo, hi) = values
                .iter()
                .fold((value, value), |(lo, hi), v| (lo.min(*v), hi.max(*v)));
            hi - lo
        }
    };
    let contact: Vec<(String, f64)> = contact
        .iter()
        .map(|(l, v)| (l.clone(), (value - v).abs()))
        .collect();
    let floor = contact.iter().map(|c| c.1).fold(step_part, f64::max);
    MetricFloor {
        metric: metric.to_string(),
        value,
        refined: refined.to_vec(),
        observed_order: order,
        extrapolated,
        contact,
        floor,
        resolution: if value > RESOLVE_FACTOR * floor {
            Resolution::Resolved
        } else {
            Resolution::WithinFloor
        },
    }
}

/// The floors of every metric with a floor, from the scenario's metrics (at `dt`) and each
/// job's (same order as `jobs`).
pub fn floors(
    dt: f64,
    metrics: &BTreeMap<String, Option<f64>>,
    jobs: &[FloorJob],
    job_metrics: &[BTreeMap<String, Option<f64>>],
) -> Floors {
    let mut out = Vec::new();
    for info in metric_table::METRICS.iter().filter(|m| m.floor) {
        let Some(value) = metrics.get(info.name).copied().flatten() else {
            continue;
        };
        let mut refined = vec![(dt, value)];
        let mut contact = Vec::new();
        let mut complete = true;
        for (job, m) in jobs.iter().zip(job_metrics) {
            match m.get(info.name).copied().flatten() {
                Some(v) if job.label.starts_with("dt/") => refined.push((job.settings.dt, v)),
                Some(v) => contact.push((job.label.clone(), v)),
                None => complete = false,
            }
        }
        if !complete || refined.len() < 2 {
            continue;
        }
        out.push(metric_floor(info.name, value, &refined, &contact));
    }
    Floors {
        jobs: jobs.iter().map(|j| j.label.clone()).collect(),
        resolve_factor: RESOLVE_FACTOR,
        metrics: out,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// v(h) = a + b·h^p at h, h/2, h/4 gives back p and a (an independent computation: the
    /// sequence is built from the known order and limit).
    #[test]
    fn richardson_recovers_a_known_order_and_limit() {
        for p in [0.77, 1.0, 2.0] {
            let (a, b, h) = (0.003, 0.7, 1e-3f64);
            let v: Vec<f64> = [h, h / 2.0, h / 4.0]
                .iter()
                .map(|x| a + b * x.powf(p))
                .collect();
            let (order, limit) = richardson(&v);
            assert!((order.unwrap() - p).abs() < 1e-9, "p = {p}: {order:?}");
            assert!((limit.unwrap() - a).abs() < 1e-12, "p = {p}: {limit:?}");
        }
        // Not converging: no extrapolation, the floor is the spread.
        assert_eq!(richardson(&[1.0, 2.0, 1.5]), (None, None));
        let f = metric_floor("x", 1.0, &[(1.0, 1.0), (0.5, 2.0), (0.25, 1.5)], &[]);
        assert_eq!(f.floor, 1.0);
        assert_eq!(f.resolution, Resolution::WithinFloor);
        // Oscillating about v₀ (the nominal walk's joint-jump error at dt 1, 0.5, 0.25 ms, impact
        // step 0.05, 0.025, 0.0125 ms: 1.08 %, 0.57 %, 1.47 %): the floor is the range, 0.90 %,
        // not the largest distance from v₀ (0.51 %, which would call 1.08 % resolved).
        let f = metric_floor(
            "x",
            0.0108,
            &[(1.0, 0.0108), (0.5, 0.0057), (0.25, 0.0147)],
            &[],
        );
        assert!((f.floor - 0.0090).abs() < 1e-12, "{f:?}");
        assert_eq!(f.resolution, Resolution::WithinFloor);
    }

    /// A metric far above what the simulator changes is resolved; one the contact variant
    /// moves by as much as its value is within the floor.
    #[test]
    fn resolution_against_the_floor() {
        let r = metric_floor("x", 0.1, &[(1.0, 0.1), (0.5, 0.099), (0.25, 0.0985)], &[]);
        assert!(
            r.floor < 0.01 && r.resolution == Resolution::Resolved,
            "{r:?}"
        );
        let w = metric_floor(
            "x",
            0.1,
            &[(1.0, 0.1), (0.5, 0.099), (0.25, 0.0985)],
            &[("contact frequency ×2".into(), 0.04)],
        );
        assert!((w.floor - 0.06).abs() < 1e-12 && w.resolution == Resolution::WithinFloor);
    }
}
