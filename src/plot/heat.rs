//! Heat maps: filled cells coloured by value (a perceptually uniform map, viridis), each with an
//! optional short text, cells without a value in grey, and a colour bar beside the plot.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::error::PlotError;
use super::render::text;
use super::style::{self, Layout};

/// One cell of a heat map, in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Abscissa range (x0, x1).
    pub x: (f64, f64),
    /// Ordinate range (y0, y1).
    pub y: (f64, f64),
    /// The coloured value; `None` (or non-finite) is drawn grey.
    pub value: Option<f64>,
    /// Written at the cell's centre (e.g. the value, or "×" for an infeasible point).
    pub text: String,
}

/// Colour of cells without a value.
pub(crate) const NO_VALUE: RGBColor = RGBColor(200, 200, 200);
/// Width of the colour bar band, in pixels.
pub(crate) const BAR_BAND: u32 = 150;

/// Viridis at a few anchors (Smith & van der Walt, matplotlib), linearly interpolated.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of `t` in [0, 1] (clamped).
pub(crate) fn color(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Black or white, whichever reads better on `c`.
pub(crate) fn ink(c: RGBColor) -> &'static RGBColor {
    let luma = 0.299 * f64::from(c.0) + 0.587 * f64::from(c.1) + 0.114 * f64::from(c.2);
    if luma > 140.0 {
        &BLACK
    } else {
        &WHITE
    }
}

/// The value range of the cells (widened when they are all equal); `None` without values.
pub(crate) fn value_range(cells: &[Cell]) -> Option<(f64, f64)> {
    let vals = cells
        .iter()
        .filter_map(|c| c.value)
        .filter(|v| v.is_finite());
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if lo > hi {
        return None;
    }
    if hi - lo <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let h = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        return Some((lo - h, hi + h));
    }
    Some((lo, hi))
}

/// The fill of a cell given the value range.
pub(crate) fn fill(cell: &Cell, range: Option<(f64, f64)>) -> RGBColor {
    match (cell.value.filter(|v| v.is_finite()), range) {
        (Some(v), Some((lo, hi))) => color((v - lo) / (hi - lo)),
        _ => NO_VALUE,
    }
}

/// Draws the colour bar for `range` in `area` (the band to the right of the plot), labelled
/// `label`, its top and bottom aligned with the plotting area's (`top`, `bottom` pixels).
pub(crate) fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    range: (f64, f64),
    label: &str,
    (top, bottom): (i32, i32),
    layout: &Layout,
) -> Result<(), PlotError> {
    let (x0, x1) = (10, 34);
    let n = 64;
    let h = (bottom - top).max(n);
    for k in 0..n {
        let ya = bottom - h * k / n;
        let yb = bottom - h * (k + 1) / n;
        let c = color((k as f64 + 0.5) / n as f64);
        area.draw(&Rectangle::new([(x0, yb), (x1, ya)], c.filled()))
            .map_err(PlotError::render)?;
    }
    area.draw(&Rectangle::new(
        [(x0, top), (x1, bottom)],
        style::TEXT.stroke_width(1),
    ))
    .map_err(PlotError::render)?;
    let (lo, hi) = range;
    let tick = text(layout.tick_px, &style::TEXT).pos(Pos::new(HPos::Left, VPos::Center));
    for k in 0..=4 {
        let v = lo + (hi - lo) * k as f64 / 4.0;
        let y = bottom - (bottom - top) * k / 4;
        area.draw(&PathElement::new(vec![(x1, y), (x1 + 5, y)], style::TEXT))
            .map_err(PlotError::render)?;
        area.draw_text(&short(v, hi - lo), &tick, (x1 + 8, y))
            .map_err(PlotError::render)?;
    }
    if !label.is_empty() {
        let style = text(layout.annot_px, &style::TEXT).pos(Pos::new(HPos::Left, VPos::Bottom));
        area.draw_text(label, &style, (4, top - 8))
            .map_err(PlotError::render)?;
    }
    Ok(())
}

/// A value with as many decimals as the span needs.
fn short(v: f64, span: f64) -> String {
    let decimals = (2.0 - (span.abs().max(1e-300)).log10().floor()).clamp(0.0, 8.0) as usize;
    if v.abs() >= 1e5 || (v != 0.0 && v.abs() < 1e-4) {
        format!("{v:.2e}")
    } else {
        format!("{v:.decimals$}")
    }
}

/// Text of a cell centred at pixel `(x, y)` in ink readable on `fill`.
pub(crate) fn cell_text_style(px: u32, fill: RGBColor) -> TextStyle<'static> {
    text(px, ink(fill)).pos(Pos::new(HPos::Center, VPos::Center))
}
