//! Axis ranges: automatic from the data (5 % padding), explicit, logarithmic, and the
//! equal-aspect adjustment. All guards against degenerate ranges live here, so the drawing
//! library is only ever given finite, strictly increasing ranges.

use super::error::PlotError;
use super::figure::Figure;

/// Values beyond this magnitude are treated like non-finite ones (skipped): they would
/// overflow the range arithmetic.
const MAX_MAGNITUDE: f64 = 1e300;

/// Values below this magnitude are not drawable on a log axis (their logarithm would leave
/// the range of normal floats once padded).
const MIN_LOG_VALUE: f64 = 1e-300;

/// Largest log-axis span, in decades: plotters' log ticks divide the bounds, which must stay
/// finite (beyond this the lower part is clipped).
const MAX_DECADES: f64 = 250.0;

/// Relative span below which a range counts as a single value.
const MIN_REL_SPAN: f64 = 1e-9;

/// Absolute span below which a linear range counts as a single value (tick arithmetic on
/// subnormal steps is unreliable).
const MIN_ABS_SPAN: f64 = 1e-200;

/// Fraction of the data span added on each side of an automatic range.
const PADDING: f64 = 0.05;

/// One axis, stored in *axis space*: the value itself (linear) or its `log10` (log).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Axis {
    pub log: bool,
    /// Lower bound in axis space.
    pub t0: f64,
    /// Upper bound in axis space (`t1 > t0`, both finite).
    pub t1: f64,
}

impl Axis {
    /// Maps a data value to axis space; `None` if it cannot be drawn on this axis.
    pub(crate) fn to_axis(log: bool, v: f64) -> Option<f64> {
        if !v.is_finite() || v.abs() > MAX_MAGNITUDE {
            return None;
        }
        if log {
            (v >= MIN_LOG_VALUE).then(|| v.log10())
        } else {
            Some(v)
        }
    }

    /// Maps an axis-space value back to data.
    pub(crate) fn from_axis(&self, t: f64) -> f64 {
        if self.log {
            10f64.powf(t)
        } else {
            t
        }
    }

    /// Lower bound in data units.
    pub(crate) fn lo(&self) -> f64 {
        self.from_axis(self.t0)
    }

    /// Upper bound in data units.
    pub(crate) fn hi(&self) -> f64 {
        self.from_axis(self.t1)
    }

    /// Whether an axis-space value lies within the range.
    pub(crate) fn contains(&self, t: f64) -> bool {
        t >= self.t0 && t <= self.t1
    }

    /// Builds the axis from an explicit range (if usable) or else from the data extent
    /// `(min, max)` in axis space.
    fn build(log: bool, explicit: Option<(f64, f64)>, extent: (f64, f64)) -> Axis {
        Axis::build_raw(log, explicit, extent).limited()
    }

    /// Keeps a log axis within [`MAX_DECADES`] and normal floats.
    fn limited(mut self) -> Axis {
        if self.log {
            self.t1 = self.t1.clamp(-290.0, 300.0);
            self.t0 = self
                .t0
                .clamp(-300.0, self.t1 - 1.0)
                .max(self.t1 - MAX_DECADES);
        }
        self
    }

    fn build_raw(log: bool, explicit: Option<(f64, f64)>, extent: (f64, f64)) -> Axis {
        if let Some((a, b)) = explicit {
            if let (Some(a), Some(b)) = (Axis::to_axis(log, a), Axis::to_axis(log, b)) {
                let (t0, t1) = (a.min(b), a.max(b));
                if !is_degenerate(t0, t1) {
                    return Axis { log, t0, t1 };
                }
                return widen_degenerate(log, 0.5 * (t0 + t1));
            }
        }
        let (lo, hi) = extent;
        if is_degenerate(lo, hi) {
            return widen_degenerate(log, 0.5 * (lo + hi));
        }
        let pad = PADDING * (hi - lo);
        let (mut t0, mut t1) = (lo - pad, hi + pad);
        if log && t1 - t0 < 1.0 {
            // Less than a decade would leave the log axis without a labelled tick.
            let c = 0.5 * (t0 + t1);
            (t0, t1) = (c - 0.5, c + 0.5);
        }
        Axis { log, t0, t1 }
    }

    /// Widens the range about its centre by `factor >= 1`.
    pub(crate) fn widen(&mut self, factor: f64) {
        if factor.is_finite() && factor > 1.0 {
            let c = 0.5 * (self.t0 + self.t1);
            let h = 0.5 * (self.t1 - self.t0) * factor;
            if (c - h).is_finite() && (c + h).is_finite() {
                self.t0 = c - h;
                self.t1 = c + h;
            }
        }
    }
}

fn is_degenerate(lo: f64, hi: f64) -> bool {
    let span = hi - lo;
    !(span.is_finite() && span > MIN_REL_SPAN * lo.abs().max(hi.abs()) && span > MIN_ABS_SPAN)
}

/// A sensible range around a single value `c` (axis space).
fn widen_degenerate(log: bool, c: f64) -> Axis {
    let h = if log {
        0.5 // one decade
    } else if c.abs() < 1e-150 {
        1.0
    } else {
        0.1 * c.abs()
    };
    Axis {
        log,
        t0: c - h,
        t1: c + h,
    }
}

/// Running (min, max).
#[derive(Default)]
struct Extent(Option<(f64, f64)>);

impl Extent {
    fn add(&mut self, v: f64) {
        self.0 = Some(match self.0 {
            None => (v, v),
            Some((a, b)) => (a.min(v), b.max(v)),
        });
    }
}

/// Computes both axes of a figure (before any equal-aspect adjustment).
///
/// The automatic extent covers every drawable series point and polygon vertex, plus the
/// reference lines. Errors with [`PlotError::EmptyData`] if no series point or polygon vertex
/// is drawable.
pub(crate) fn axes(fig: &Figure) -> Result<(Axis, Axis), PlotError> {
    let (mut ex, mut ey) = (Extent::default(), Extent::default());
    let mut add_point = |x: f64, y: f64| {
        if let (Some(tx), Some(ty)) = (Axis::to_axis(fig.log_x, x), Axis::to_axis(fig.log_y, y)) {
            ex.add(tx);
            ey.add(ty);
        }
    };
    for s in &fig.series {
        s.points().for_each(|(x, y)| add_point(x, y));
    }
    for (vertices, _) in &fig.polygons {
        vertices.iter().for_each(|&(x, y)| add_point(x, y));
    }
    for c in &fig.cells {
        add_point(c.x.0, c.y.0);
        add_point(c.x.1, c.y.1);
    }
    let (Some(_), Some(_)) = (ex.0, ey.0) else {
        return Err(PlotError::EmptyData(format!(
            "figure {:?}: all {} series and {} polygons are empty after skipping non-finite{} values",
            fig.title,
            fig.series.len(),
            fig.polygons.len(),
            if fig.log_x || fig.log_y { " and non-positive (log axis)" } else { "" },
        )));
    };
    for &(y, _) in &fig.hlines {
        if let Some(t) = Axis::to_axis(fig.log_y, y) {
            ey.add(t);
        }
    }
    for &(x, _) in &fig.vlines {
        if let Some(t) = Axis::to_axis(fig.log_x, x) {
            ex.add(t);
        }
    }
    let x = Axis::build(fig.log_x, fig.x_range, ex.0.unwrap_or((0.0, 1.0)));
    let y = Axis::build(fig.log_y, fig.y_range, ey.0.unwrap_or((0.0, 1.0)));
    Ok((x, y))
}

/// Widens one of two linear axes so that a data unit spans as many pixels on both, given
/// the plotting area size in pixels. Log axes (or a zero-sized area) are left unchanged.
pub(crate) fn equalize(x: &mut Axis, y: &mut Axis, (w, h): (u32, u32)) {
    if x.log || y.log || w == 0 || h == 0 {
        return;
    }
    let ux = (x.t1 - x.t0) / f64::from(w);
    let uy = (y.t1 - y.t0) / f64::from(h);
    if ux > uy {
        y.widen(ux / uy);
    } else {
        x.widen(uy / ux);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_and_degenerate() {
        let a = Axis::build(false, None, (0.0, 10.0));
        assert!((a.t0 + 0.5).abs() < 1e-12 && (a.t1 - 10.5).abs() < 1e-12);
        let c = Axis::build(false, None, (3.0, 3.0));
        assert!(c.t0 < 3.0 && c.t1 > 3.0);
        let z = Axis::build(false, None, (0.0, 0.0));
        assert_eq!((z.t0, z.t1), (-1.0, 1.0));
        let l = Axis::build(true, None, (0.0, 0.1));
        assert!(l.t1 - l.t0 >= 1.0);
        let e = Axis::build(false, Some((5.0, 1.0)), (0.0, 1.0));
        assert_eq!((e.t0, e.t1), (1.0, 5.0));
        let wide = Axis::build(true, None, (-250.0, 250.0));
        assert!(wide.t1 - wide.t0 <= MAX_DECADES && wide.t0 >= -300.0);
        let tiny = Axis::build(false, None, (1e-310, 2e-310));
        assert_eq!((tiny.t0, tiny.t1), (-1.0, 1.0));
        let bad = Axis::build(true, Some((-1.0, 10.0)), (0.0, 2.0));
        assert!(bad.t0 < 0.0 && bad.t1 > 2.0);
    }
}
