//! Fixed colours and sizes, so that output is deterministic and readable.

use plotters::style::RGBColor;

/// The series palette (Tableau 10); [`Series::color`](super::Series::color) indexes it modulo
/// its length.
pub const PALETTE: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// Palette colour `i` (modulo the palette length).
pub(crate) fn palette(i: usize) -> RGBColor {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Reference lines (hlines, vlines) and their labels.
pub(crate) const REFERENCE: RGBColor = RGBColor(90, 90, 90);
/// Polygon outlines.
pub(crate) const OUTLINE: RGBColor = RGBColor(30, 30, 30);
/// Major grid lines.
pub(crate) const GRID_BOLD: RGBColor = RGBColor(215, 215, 215);
/// Minor grid lines.
pub(crate) const GRID_LIGHT: RGBColor = RGBColor(238, 238, 238);
/// Text.
pub(crate) const TEXT: RGBColor = RGBColor(20, 20, 20);

/// Pixel sizes for one plot (a whole canvas or one grid cell).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    pub title_px: u32,
    pub label_px: u32,
    pub tick_px: u32,
    pub legend_px: u32,
    pub annot_px: u32,
    pub margin: u32,
    pub x_label_area: u32,
    pub y_label_area: u32,
    pub line_width: u32,
    pub marker: u32,
    pub max_ticks: usize,
}

impl Layout {
    /// A figure filling a whole canvas.
    pub(crate) const SINGLE: Layout = Layout {
        title_px: 28,
        label_px: 20,
        tick_px: 16,
        legend_px: 16,
        annot_px: 14,
        margin: 18,
        x_label_area: 60,
        y_label_area: 95,
        line_width: 2,
        marker: 4,
        max_ticks: 10,
    };

    /// One cell of a grid of small multiples.
    pub(crate) const CELL: Layout = Layout {
        title_px: 18,
        label_px: 15,
        tick_px: 13,
        legend_px: 13,
        annot_px: 12,
        margin: 10,
        x_label_area: 46,
        y_label_area: 78,
        line_width: 2,
        marker: 3,
        max_ticks: 6,
    };
}
