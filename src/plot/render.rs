//! Drawing one [`Figure`] onto a plotters drawing area (any backend): title, axes with
//! grid, outlines, reference lines, series and legend.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axis::{axes, equalize, Axis};
use super::clip::Frame;
use super::coord::AxisCoord;
use super::error::PlotError;
use super::figure::{Figure, LineStyle};
use super::font::FAMILY;
use super::heat;
use super::style::{self, Layout};
use super::ticks;

/// Dash length and gap, in pixels.
const DASH: (u32, u32) = (10, 6);

/// Text style of the embedded font.
pub(crate) fn text(px: u32, color: &'static RGBColor) -> TextStyle<'static> {
    TextStyle::from((FAMILY, px).into_font()).color(color)
}

/// Splits off a title band of the area and draws `title` centred in it; returns the rest.
pub(crate) fn title_band<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    px: u32,
) -> Result<DrawingArea<DB, Shift>, PlotError> {
    if title.is_empty() {
        return Ok(area.clone());
    }
    let band = (px * 2).min(area.dim_in_pixel().1 / 2);
    let (top, rest) = area.split_vertically(band);
    let (w, h) = top.dim_in_pixel();
    let style = text(px, &style::TEXT).pos(Pos::new(HPos::Center, VPos::Center));
    top.draw_text(title, &style, ((w / 2) as i32, (h / 2) as i32))
        .map_err(PlotError::render)?;
    Ok(rest)
}

/// Draws `fig` filling `area`. Errors with [`PlotError::EmptyData`] (before drawing anything)
/// if the figure has no drawable data.
pub(crate) fn draw_figure<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    layout: &Layout,
) -> Result<(), PlotError> {
    let (mut x, mut y) = axes(fig)?;
    let area = title_band(area, &fig.title, layout.title_px)?;
    let range = heat::value_range(&fig.cells);
    let (area, bar) = match range {
        Some(_) => {
            let w = area.dim_in_pixel().0;
            let (a, b) = area.split_horizontally(w.saturating_sub(heat::BAR_BAND));
            (a, Some(b))
        }
        None => (area, None),
    };
    if fig.equal_aspect {
        equalize(&mut x, &mut y, plot_dims(&area, layout)?);
    }
    let rows = draw_in(&area, fig, layout, &Frame { x, y })?;
    if let (Some(bar), Some(r)) = (bar, range) {
        let base = bar.get_base_pixel().1;
        heat::draw_colorbar(
            &bar,
            r,
            &fig.color_label,
            (rows.start - base, rows.end - base),
            layout,
        )?;
    }
    Ok(())
}

/// Draws a figure that has no data: its title and a "no data" note (grid cells).
pub(crate) fn draw_placeholder<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    layout: &Layout,
) -> Result<(), PlotError> {
    let area = title_band(area, &fig.title, layout.title_px)?;
    let (w, h) = area.dim_in_pixel();
    let style = text(layout.label_px, &style::REFERENCE).pos(Pos::new(HPos::Center, VPos::Center));
    area.draw_text("(no data)", &style, ((w / 2) as i32, (h / 2) as i32))
        .map_err(PlotError::render)
}

fn builder<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    layout: &Layout,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.margin(layout.margin)
        .margin_top(layout.margin / 2)
        .x_label_area_size(layout.x_label_area)
        .y_label_area_size(layout.y_label_area);
    b
}

/// Size in pixels of the plotting area (inside the axes) that `draw_in` will use.
fn plot_dims<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    layout: &Layout,
) -> Result<(u32, u32), PlotError> {
    let chart = builder(area, layout)
        .build_cartesian_2d(0f64..1f64, 0f64..1f64)
        .map_err(PlotError::render)?;
    Ok(chart.plotting_area().dim_in_pixel())
}

/// Draws the figure's axes and data; returns the plotting area's pixel rows (backend
/// coordinates).
fn draw_in<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
    layout: &Layout,
    frame: &Frame,
) -> Result<std::ops::Range<i32>, PlotError> {
    let mut chart = builder(area, layout)
        .build_cartesian_2d(AxisCoord(frame.x), AxisCoord(frame.y))
        .map_err(PlotError::render)?;
    let (x, y) = (frame.x, frame.y);
    let xfmt = |v: &f64| ticks::label(*v, &x, layout.max_ticks, &fig.x_categories);
    let yfmt = |v: &f64| ticks::label(*v, &y, layout.max_ticks, &fig.y_categories);
    let labels = |cats: &[String]| ticks::count(layout.max_ticks, cats);
    chart
        .configure_mesh()
        .x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .x_labels(labels(&fig.x_categories))
        .y_labels(labels(&fig.y_categories))
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .label_style(text(layout.tick_px, &style::TEXT))
        .axis_desc_style(text(layout.label_px, &style::TEXT))
        .bold_line_style(style::GRID_BOLD)
        .light_line_style(style::GRID_LIGHT)
        .max_light_lines(4)
        .axis_style(style::TEXT)
        .draw()
        .map_err(PlotError::render)?;

    let rows = chart.plotting_area().get_pixel_range().1;
    draw_cells(&mut chart, fig, layout)?;
    let w = layout.line_width;
    let mut legend_entries = 0usize;

    // Outlines first, so data is drawn over them.
    let outline = ShapeStyle::from(style::OUTLINE).stroke_width(w);
    for (vertices, label) in &fig.polygons {
        let geo = frame.polyline(vertices.iter().copied(), true);
        let anno = chart
            .draw_series(geo.lines.into_iter().map(|l| PathElement::new(l, outline)))
            .map_err(PlotError::render)?;
        if !label.is_empty() {
            legend_entries += 1;
            anno.label(label.as_str())
                .legend(move |(lx, ly)| PathElement::new(vec![(lx, ly), (lx + 20, ly)], outline));
        }
    }

    // Reference lines, dashed, with their labels just inside the plotting area.
    let reference = ShapeStyle::from(style::REFERENCE).stroke_width(1);
    let annot = text(layout.annot_px, &style::REFERENCE);
    for (v, label) in &fig.hlines {
        let Some(t) = Axis::to_axis(y.log, *v).filter(|t| y.contains(*t)) else {
            continue;
        };
        let yv = y.from_axis(t);
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(x.lo(), yv), (x.hi(), yv)],
                DASH.0,
                DASH.1,
                reference,
            )))
            .map_err(PlotError::render)?;
        if !label.is_empty() {
            // At the left end: the legend sits in the upper right corner.
            let style = annot.clone().pos(Pos::new(HPos::Left, VPos::Bottom));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((x.lo(), yv)) + Text::new(label.clone(), (6, -3), style),
                ))
                .map_err(PlotError::render)?;
        }
    }
    for (v, label) in &fig.vlines {
        let Some(t) = Axis::to_axis(x.log, *v).filter(|t| x.contains(*t)) else {
            continue;
        };
        let xv = x.from_axis(t);
        chart
            .draw_series(std::iter::once(DashedPathElement::new(
                vec![(xv, y.lo()), (xv, y.hi())],
                DASH.0,
                DASH.1,
                reference,
            )))
            .map_err(PlotError::render)?;
        if !label.is_empty() {
            let style = annot.clone().pos(Pos::new(HPos::Left, VPos::Top));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((xv, y.hi())) + Text::new(label.clone(), (4, 4), style),
                ))
                .map_err(PlotError::render)?;
        }
    }

    // Data series.
    let r = layout.marker;
    for (i, s) in fig.series.iter().enumerate() {
        let color = style::palette(s.color.unwrap_or(i));
        let line = ShapeStyle::from(color).stroke_width(w);
        let dot = ShapeStyle::from(color).filled();
        let markers = match s.style {
            LineStyle::Points | LineStyle::SolidWithPoints => frame.points(s.points()),
            LineStyle::Solid | LineStyle::Dashed => Vec::new(),
        };
        let geo = match s.style {
            LineStyle::Points => Default::default(),
            _ => frame.polyline(s.points(), false),
        };
        if geo.lines.is_empty() && geo.isolated.is_empty() && markers.is_empty() {
            continue; // nothing visible: no legend entry either
        }
        let anno = match s.style {
            LineStyle::Dashed => chart.draw_series(
                geo.lines
                    .into_iter()
                    .map(|l| DashedPathElement::new(l, DASH.0, DASH.1, line)),
            ),
            _ => chart.draw_series(geo.lines.into_iter().map(|l| PathElement::new(l, line))),
        }
        .map_err(PlotError::render)?;
        if !s.label.is_empty() {
            legend_entries += 1;
            let anno = anno.label(s.label.as_str());
            match s.style {
                LineStyle::Solid => {
                    anno.legend(move |(lx, ly)| {
                        PathElement::new(vec![(lx, ly), (lx + 20, ly)], line)
                    });
                }
                LineStyle::Dashed => {
                    anno.legend(move |(lx, ly)| {
                        EmptyElement::at((lx, ly))
                            + PathElement::new(vec![(0, 0), (7, 0)], line)
                            + PathElement::new(vec![(13, 0), (20, 0)], line)
                    });
                }
                LineStyle::Points => {
                    anno.legend(move |(lx, ly)| Circle::new((lx + 10, ly), r, dot));
                }
                LineStyle::SolidWithPoints => {
                    anno.legend(move |(lx, ly)| {
                        EmptyElement::at((lx + 10, ly))
                            + PathElement::new(vec![(-10, 0), (10, 0)], line)
                            + Circle::new((0, 0), r, dot)
                    });
                }
            }
        }
        let iso_r = r.max(2);
        chart
            .draw_series(
                markers
                    .into_iter()
                    .map(|p| Circle::new(p, r, dot))
                    .chain(geo.isolated.into_iter().map(|p| Circle::new(p, iso_r, dot))),
            )
            .map_err(PlotError::render)?;
    }

    if legend_entries > 1 {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .margin(8)
            .label_font(text(layout.legend_px, &style::TEXT))
            .background_style(WHITE.mix(0.85))
            .border_style(style::REFERENCE)
            .draw()
            .map_err(PlotError::render)?;
    }
    Ok(rows)
}

/// The heat-map cells and their texts.
fn draw_cells<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<AxisCoord, AxisCoord>>,
    fig: &Figure,
    layout: &Layout,
) -> Result<(), PlotError> {
    let range = heat::value_range(&fig.cells);
    for c in &fig.cells {
        let f = heat::fill(c, range);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(c.x.0, c.y.0), (c.x.1, c.y.1)],
                f.filled(),
            )))
            .map_err(PlotError::render)?;
        if !c.text.is_empty() {
            let at = (0.5 * (c.x.0 + c.x.1), 0.5 * (c.y.0 + c.y.1));
            chart
                .draw_series(std::iter::once(Text::new(
                    c.text.clone(),
                    at,
                    heat::cell_text_style(layout.legend_px, f),
                )))
                .map_err(PlotError::render)?;
        }
    }
    Ok(())
}
