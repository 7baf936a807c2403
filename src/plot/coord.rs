//! The plotters coordinate of one axis, linear or logarithmic, built from an [`Axis`].
//!
//! A single type for both scales keeps the renderer non-generic, and owning the log-scale tick
//! choice avoids plotters' `LogCoord` pitfalls (duplicated decade ticks, no tick at all on
//! sub-decade ranges, runaway loops on huge ranges).

use std::ops::Range;

use plotters::coord::ranged1d::{
    KeyPointHint, KeyPointWeight, NoDefaultFormatting, Ranged, ValueFormatter,
};
use plotters::coord::types::RangedCoordf64;

use super::axis::Axis;

/// Mantissas of log-axis ticks when a few decades need subdividing.
const SUBDIVISIONS: [&[f64]; 3] = [
    &[1.0],
    &[1.0, 2.0, 5.0],
    &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0],
];

/// A plotters coordinate for one [`Axis`] (values in data units).
#[derive(Debug, Clone, Copy)]
pub(crate) struct AxisCoord(pub Axis);

impl Ranged for AxisCoord {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let a = self.0;
        let t = if a.log {
            if *value > 0.0 {
                value.log10()
            } else {
                a.t0
            }
        } else {
            *value
        };
        let frac = (t - a.t0) / (a.t1 - a.t0);
        let px = f64::from(limit.0) + frac * f64::from(limit.1 - limit.0);
        // Saturating conversion; clipped geometry never gets far outside anyway.
        px.clamp(-1e7, 1e7).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        let a = self.0;
        if !a.log {
            return RangedCoordf64::from(a.t0..a.t1).key_points(hint);
        }
        let max = hint.max_num_points().max(1);
        let light = matches!(hint.weight(), KeyPointWeight::Any);
        log_ticks(a.t0, a.t1, max, light)
    }

    fn range(&self) -> Range<f64> {
        self.0.lo()..self.0.hi()
    }
}

impl ValueFormatter<f64> for AxisCoord {
    fn format(value: &f64) -> String {
        format!("{value}")
    }
}

/// Ticks of a log axis spanning `10^t0 ..= 10^t1`: decades (every n-th one when there are
/// many), subdivided with 2 and 5 (bold) or all of 2–9 (light lines) when there are few.
fn log_ticks(t0: f64, t1: f64, max: usize, light: bool) -> Vec<f64> {
    let (k0, k1) = (t0.floor() as i64, t1.ceil() as i64);
    let decades = (k1 - k0).max(1) as usize;
    let in_range = |v: f64| {
        let t = v.log10();
        t >= t0 - 1e-9 && t <= t1 + 1e-9
    };
    let levels: &[usize] = if light { &[2, 1, 0] } else { &[1, 0] };
    for &level in levels {
        let mantissas = SUBDIVISIONS[level];
        if level > 0 && decades * mantissas.len() > 3 * max {
            continue;
        }
        let ticks: Vec<f64> = (k0..=k1)
            .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k as i32)))
            .filter(|&v| in_range(v))
            .collect();
        if ticks.len() <= max && (ticks.len() >= 3 || level == 0) {
            return ticks;
        }
    }
    // Many decades: every `stride`-th one.
    let stride = decades.div_ceil(max.saturating_sub(1).max(1)).max(1) as i64;
    (k0..=k1)
        .filter(|k| k.rem_euclid(stride) == 0)
        .map(|k| 10f64.powi(k as i32))
        .filter(|&v| in_range(v))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_are_sane() {
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x / y - 1.0).abs() < 1e-12)
        };
        let t = log_ticks(-2.0, 0.0, 10, false);
        assert!(close(&t, &[0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0]), "{t:?}");
        assert!(close(&log_ticks(0.2, 1.2, 10, false), &[2.0, 5.0, 10.0]));
        assert_eq!(log_ticks(-6.0, 6.0, 10, false).len(), 7);
        let wide = log_ticks(-250.0, 0.0, 10, false);
        assert!(!wide.is_empty() && wide.len() <= 10);
        let light = log_ticks(0.0, 2.0, 100, true);
        assert_eq!(light.len(), 19);
    }
}
