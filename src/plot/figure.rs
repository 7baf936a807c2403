//! The figure description: plain data, built with chained helpers.

pub use super::heat::Cell;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// A solid polyline (isolated valid points are shown as dots).
    #[default]
    Solid,
    /// A dashed polyline (isolated valid points are shown as dots).
    Dashed,
    /// Markers only.
    Points,
    /// A solid polyline with a marker at every point.
    SolidWithPoints,
}

/// One data series. `x` and `y` are paired by index; extra values of the longer one are
/// ignored. Points with a non-finite coordinate (or a non-positive one on a log axis) are
/// skipped, and they break the line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text (the legend is shown when the figure has more than one labelled entry).
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Drawing style.
    pub style: LineStyle,
    /// Index into [`PALETTE`](super::PALETTE) (modulo its length); `None` uses the series'
    /// position in the figure.
    pub color: Option<usize>,
}

impl Series {
    /// A series with the given style and automatic colour.
    pub fn new(
        label: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        style: LineStyle,
    ) -> Self {
        Series {
            label: label.into(),
            x: x.into(),
            y: y.into(),
            style,
            color: None,
        }
    }

    /// Sets the palette index of the colour.
    pub fn with_color(mut self, palette_index: usize) -> Self {
        self.color = Some(palette_index);
        self
    }

    /// Number of (x, y) pairs.
    pub fn len(&self) -> usize {
        self.x.len().min(self.y.len())
    }

    /// Whether there are no (x, y) pairs at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The (x, y) pairs.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.x.iter().copied().zip(self.y.iter().copied())
    }
}

/// A 2-D figure: series, reference lines and outlines on one pair of axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figure {
    /// Title drawn above the plot.
    pub title: String,
    /// Abscissa label, with units, e.g. `"t (s)"`.
    pub x_label: String,
    /// Ordinate label, with units, e.g. `"τ (N·m)"`.
    pub y_label: String,
    /// Data series, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Horizontal reference lines `(y, label)`, e.g. torque limits ±τmax. Empty labels are not drawn.
    pub hlines: Vec<(f64, String)>,
    /// Vertical reference lines `(x, label)`, e.g. touchdown instants.
    pub vlines: Vec<(f64, String)>,
    /// Closed outlines `(vertices, label)`, e.g. the foot sole; a non-empty label adds a legend entry.
    pub polygons: Vec<(Vec<(f64, f64)>, String)>,
    /// Logarithmic abscissa.
    pub log_x: bool,
    /// Logarithmic ordinate.
    pub log_y: bool,
    /// Same data units per pixel on both axes (ranges are widened as needed; linear axes only).
    pub equal_aspect: bool,
    /// Explicit abscissa range (data outside is clipped); `None` = automatic.
    pub x_range: Option<(f64, f64)>,
    /// Explicit ordinate range (data outside is clipped); `None` = automatic.
    pub y_range: Option<(f64, f64)>,
    /// Heat-map cells, drawn under everything else; with any value, a colour bar is drawn
    /// beside the plot, labelled `color_label`.
    pub cells: Vec<Cell>,
    pub color_label: String,
    /// Category axes: tick k of the abscissa (ordinate) is labelled `x_categories[k]` and no
    /// other tick is labelled (heat maps of unevenly spaced values draw one column per value).
    pub x_categories: Vec<String>,
    pub y_categories: Vec<String>,
}

impl Figure {
    /// An empty figure with a title and axis labels (labels should include units).
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Figure::default()
        }
    }

    /// Adds a series.
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a solid line.
    pub fn line(
        self,
        label: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
    ) -> Self {
        self.series(Series::new(label, x, y, LineStyle::Solid))
    }

    /// Adds a dashed line.
    pub fn dashed(
        self,
        label: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
    ) -> Self {
        self.series(Series::new(label, x, y, LineStyle::Dashed))
    }

    /// Adds markers only.
    pub fn points(
        self,
        label: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
    ) -> Self {
        self.series(Series::new(label, x, y, LineStyle::Points))
    }

    /// Adds a solid line with markers.
    pub fn line_points(
        self,
        label: impl Into<String>,
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
    ) -> Self {
        self.series(Series::new(label, x, y, LineStyle::SolidWithPoints))
    }

    /// Adds a labelled horizontal reference line.
    pub fn hline(mut self, y: f64, label: impl Into<String>) -> Self {
        self.hlines.push((y, label.into()));
        self
    }

    /// Adds a labelled vertical reference line.
    pub fn vline(mut self, x: f64, label: impl Into<String>) -> Self {
        self.vlines.push((x, label.into()));
        self
    }

    /// Adds a closed outline (the closing edge is implicit).
    pub fn polygon(
        mut self,
        vertices: impl Into<Vec<(f64, f64)>>,
        label: impl Into<String>,
    ) -> Self {
        self.polygons.push((vertices.into(), label.into()));
        self
    }

    /// Logarithmic abscissa.
    pub fn log_x(mut self) -> Self {
        self.log_x = true;
        self
    }

    /// Logarithmic ordinate.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    /// Logarithmic abscissa and ordinate.
    pub fn log_log(self) -> Self {
        self.log_x().log_y()
    }

    /// Same units per pixel on both axes.
    pub fn equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }

    /// Explicit abscissa range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Explicit ordinate range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Adds a heat-map cell: the rectangle `x` × `y`, coloured by `value` (grey when `None`),
    /// with `text` at its centre.
    pub fn cell(
        mut self,
        x: (f64, f64),
        y: (f64, f64),
        value: Option<f64>,
        text: impl Into<String>,
    ) -> Self {
        self.cells.push(Cell {
            x,
            y,
            value,
            text: text.into(),
        });
        self
    }

    /// Makes the abscissa a category axis: `labels[k]` at x = k.
    pub fn x_categories(mut self, labels: Vec<String>) -> Self {
        self.x_categories = labels;
        self
    }

    /// Makes the ordinate a category axis: `labels[k]` at y = k.
    pub fn y_categories(mut self, labels: Vec<String>) -> Self {
        self.y_categories = labels;
        self
    }

    /// Labels the colour bar of the heat-map cells.
    pub fn color_label(mut self, label: impl Into<String>) -> Self {
        self.color_label = label.into();
        self
    }
}
