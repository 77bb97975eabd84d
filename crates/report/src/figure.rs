//! Plain-data descriptions of figures. Nothing here knows about plotters: the analysis
//! results are turned into these structs, and [`crate::render`] draws them.

use serde::{Deserialize, Serialize};

/// Default figure width in pixels.
pub const DEFAULT_WIDTH: u32 = 1000;
/// Default figure height in pixels.
pub const DEFAULT_HEIGHT: u32 = 600;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// Scale of an axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Scale {
    /// Linear axis.
    #[default]
    Linear,
    /// Base-10 logarithmic axis. Values ≤ 0 cannot be shown: negative values are plotted
    /// by magnitude (the axis label then says so, e.g. `|ΔIx| (°/h)`), zeros are skipped
    /// (a line is broken there).
    Log,
}

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LineStyle {
    /// Continuous line.
    #[default]
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dots.
    Dotted,
}

/// One complete figure: a title, a size in pixels and what to draw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// Title drawn at the top of the figure (also the SVG's title text).
    pub title: String,
    /// Width in pixels (also the SVG's nominal width).
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The content.
    pub kind: FigureKind,
}

/// The content of a figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FigureKind {
    /// Line chart, one panel or a grid of panels.
    Line(LineChart),
    /// Grouped bar chart.
    Bar(BarChart),
    /// Heat map over a two-parameter grid.
    HeatMap(HeatMap),
    /// Scatter plot with an optional Pareto front.
    Scatter(ScatterPlot),
}

impl Figure {
    /// A figure of the default size (1000 × 600 px).
    pub fn new(title: impl Into<String>, kind: FigureKind) -> Self {
        Self {
            title: title.into(),
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
            kind,
        }
    }

    /// A line-chart figure of the default size.
    pub fn line(title: impl Into<String>, chart: LineChart) -> Self {
        Self::new(title, FigureKind::Line(chart))
    }

    /// A grouped-bar-chart figure of the default size.
    pub fn bar(title: impl Into<String>, chart: BarChart) -> Self {
        Self::new(title, FigureKind::Bar(chart))
    }

    /// A heat-map figure of the default size.
    pub fn heat_map(title: impl Into<String>, map: HeatMap) -> Self {
        Self::new(title, FigureKind::HeatMap(map))
    }

    /// A scatter-plot figure of the default size.
    pub fn scatter(title: impl Into<String>, plot: ScatterPlot) -> Self {
        Self::new(title, FigureKind::Scatter(plot))
    }

    /// Sets the size in pixels.
    pub fn with_size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = height;
        self
    }
}

// ---------------------------------------------------------------------------------------
// Line charts
// ---------------------------------------------------------------------------------------

/// A line chart: one or more panels laid out in a grid (small multiples).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineChart {
    /// The panels, in reading order (left to right, then top to bottom).
    pub panels: Vec<Panel>,
    /// Number of panel columns in the grid (at least 1).
    pub columns: usize,
    /// Which panels share one y range (default: none, each panel fits its own data).
    #[serde(default)]
    pub shared_y: SharedY,
}

/// Which panels of a [`LineChart`] share one y range, so that their curves compare by eye.
/// Panels share only with panels of the same y scale (linear or log); a panel without data
/// takes no part.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SharedY {
    /// Every panel fits its own data.
    #[default]
    None,
    /// All panels share one range.
    All,
    /// The panels of each grid row share one range.
    Rows,
    /// The panels of each grid column share one range.
    Columns,
}

impl LineChart {
    /// A chart with a single panel.
    pub fn single(panel: Panel) -> Self {
        Self {
            panels: vec![panel],
            columns: 1,
            shared_y: SharedY::None,
        }
    }

    /// A grid of panels with `columns` columns; the number of rows follows.
    pub fn grid(panels: Vec<Panel>, columns: usize) -> Self {
        Self {
            panels,
            columns,
            shared_y: SharedY::None,
        }
    }

    /// Let the panels of `groups` share one y range.
    #[must_use]
    pub fn with_shared_y(mut self, groups: SharedY) -> Self {
        self.shared_y = groups;
        self
    }
}

/// One panel of a line chart: axes, series and reference lines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Panel {
    /// Optional panel heading (e.g. "ΔIx"), drawn above the plot area.
    pub title: Option<String>,
    /// X-axis label with unit, e.g. "t (s)".
    pub x_label: String,
    /// Y-axis label with unit, e.g. "φy error (″)".
    pub y_label: String,
    /// Scale of the y axis.
    pub y_scale: Scale,
    /// The data series.
    pub series: Vec<Series>,
    /// Horizontal reference lines.
    pub reference_lines: Vec<ReferenceLine>,
}

impl Panel {
    /// An empty panel with the given axis labels and a linear y axis.
    pub fn new(x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: None,
            x_label: x_label.into(),
            y_label: y_label.into(),
            y_scale: Scale::Linear,
            series: Vec::new(),
            reference_lines: Vec::new(),
        }
    }

    /// Sets the panel heading.
    pub fn with_title(mut self, title: impl Into<String>) -> Self {
        self.title = Some(title.into());
        self
    }

    /// Switches the y axis to a logarithmic scale.
    pub fn log_y(mut self) -> Self {
        self.y_scale = Scale::Log;
        self
    }

    /// Adds a series.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a horizontal reference line.
    pub fn with_reference_line(mut self, y: f64, label: Option<&str>) -> Self {
        self.reference_lines.push(ReferenceLine {
            y,
            label: label.map(str::to_string),
        });
        self
    }
}

/// A named series of (x, y) points, drawn as a polyline in the order given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// The points; non-finite points are skipped (the line is broken there).
    pub points: Vec<(f64, f64)>,
    /// Stroke style.
    pub style: LineStyle,
    /// Colour; `None` picks the next colour of the palette.
    pub color: Option<Rgb>,
    /// Draw a marker at every point.
    pub markers: bool,
    /// Optional envelope (e.g. ±3σ) drawn in the series' colour.
    pub envelope: Option<Envelope>,
}

impl Series {
    /// A solid series in the next palette colour.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            style: LineStyle::Solid,
            color: None,
            markers: false,
            envelope: None,
        }
    }

    /// Builds a series from separate x and y slices (the shorter one sets the length).
    pub fn from_xy(name: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Self::new(name, x.iter().copied().zip(y.iter().copied()).collect())
    }

    /// Sets the stroke style.
    pub fn with_style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }

    /// Sets an explicit colour.
    pub fn with_color(mut self, color: Rgb) -> Self {
        self.color = Some(color);
        self
    }

    /// Draws markers at the points.
    pub fn with_markers(mut self) -> Self {
        self.markers = true;
        self
    }

    /// Attaches an envelope.
    pub fn with_envelope(mut self, envelope: Envelope) -> Self {
        self.envelope = Some(envelope);
        self
    }
}

/// How an envelope is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum EnvelopeStyle {
    /// A translucent shaded band between the lower and upper curves.
    #[default]
    Band,
    /// Two dashed curves.
    Dashed,
}

/// Lower and upper curves around a series, e.g. the filter's ±3σ bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// Legend entry, e.g. "±3σ".
    pub label: String,
    /// Points `(x, lower, upper)`; non-finite points break the envelope.
    pub points: Vec<(f64, f64, f64)>,
    /// Band or dashed curves.
    pub style: EnvelopeStyle,
}

impl Envelope {
    /// An envelope from explicit lower and upper curves.
    pub fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64, f64)>,
        style: EnvelopeStyle,
    ) -> Self {
        Self {
            label: label.into(),
            points,
            style,
        }
    }

    /// A symmetric envelope `±half_width` about zero (the usual ±3σ bound of an
    /// estimation error), from points `(x, half_width)`.
    pub fn symmetric(
        label: impl Into<String>,
        half_widths: &[(f64, f64)],
        style: EnvelopeStyle,
    ) -> Self {
        Self::new(
            label,
            half_widths
                .iter()
                .map(|&(x, w)| (x, -w.abs(), w.abs()))
                .collect(),
            style,
        )
    }
}

/// A horizontal reference line (drawn dash-dotted in dark grey, listed in the legend when
/// it has a label).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceLine {
    /// Its y value.
    pub y: f64,
    /// Optional legend entry.
    pub label: Option<String>,
}

// ---------------------------------------------------------------------------------------
// Bar charts
// ---------------------------------------------------------------------------------------

/// A grouped bar chart: one cluster of bars per category, one bar per group.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BarChart {
    /// Category names along the x axis (long names are turned vertical).
    pub categories: Vec<String>,
    /// The groups; each has one value per category.
    pub groups: Vec<BarGroup>,
    /// X-axis label (may be empty).
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// Scale of the value axis.
    pub y_scale: Scale,
}

/// One group of a bar chart (one bar in every category).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BarGroup {
    /// Legend entry.
    pub name: String,
    /// One value per category; non-finite values draw no bar.
    pub values: Vec<f64>,
    /// Colour; `None` picks the next palette colour.
    pub color: Option<Rgb>,
}

impl BarChart {
    /// A chart with the given categories and labels and no groups yet.
    pub fn new(
        categories: Vec<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            categories,
            groups: Vec::new(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            y_scale: Scale::Linear,
        }
    }

    /// Adds a group of bars (one value per category).
    pub fn with_group(mut self, name: impl Into<String>, values: Vec<f64>) -> Self {
        self.groups.push(BarGroup {
            name: name.into(),
            values,
            color: None,
        });
        self
    }

    /// Switches the value axis to a logarithmic scale.
    pub fn log_y(mut self) -> Self {
        self.y_scale = Scale::Log;
        self
    }
}

// ---------------------------------------------------------------------------------------
// Heat maps
// ---------------------------------------------------------------------------------------

/// Which cell of a heat map to mark as the best.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum BestCell {
    /// Mark nothing.
    #[default]
    None,
    /// Mark the cell with the largest finite value.
    Max,
    /// Mark the cell with the smallest finite value.
    Min,
}

/// A heat map of `values[j][i]` over the grid `x[i]` × `y[j]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeatMap {
    /// X-axis label with unit.
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// Colour-bar label with unit.
    pub value_label: String,
    /// Grid coordinates along x, strictly increasing.
    pub x: Vec<f64>,
    /// Grid coordinates along y, strictly increasing.
    pub y: Vec<f64>,
    /// `values[j][i]` is the value at `(x[i], y[j])`; non-finite cells are drawn grey.
    pub values: Vec<Vec<f64>>,
    /// Colour scale (log needs positive values; others are drawn grey).
    pub color_scale: Scale,
    /// The values the colour bar spans, `(low, high)`, when several maps share one scale
    /// (values outside are drawn in the end colours); `None`: the map's own extent.
    #[serde(default)]
    pub value_range: Option<(f64, f64)>,
    /// Which cell to mark.
    pub best: BestCell,
    /// Labelled points to mark on the map (e.g. a reference design), in axis coordinates;
    /// points outside the grid are skipped.
    #[serde(default)]
    pub marks: Vec<HeatMark>,
}

/// A labelled point on a heat map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeatMark {
    /// Label drawn beside the point.
    pub label: String,
    /// x coordinate.
    pub x: f64,
    /// y coordinate.
    pub y: f64,
}

// ---------------------------------------------------------------------------------------
// Scatter plots
// ---------------------------------------------------------------------------------------

/// A named set of scatter points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScatterSet {
    /// Legend entry.
    pub name: String,
    /// The points; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// Colour; `None` picks the next palette colour.
    pub color: Option<Rgb>,
}

/// A labelled reference point (e.g. the paper's scheme II profile).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferencePoint {
    /// Text drawn next to the point.
    pub label: String,
    /// X coordinate.
    pub x: f64,
    /// Y coordinate.
    pub y: f64,
}

/// A scatter plot with an optional highlighted Pareto front and labelled reference points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScatterPlot {
    /// X-axis label with unit.
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// Scale of the x axis.
    pub x_scale: Scale,
    /// Scale of the y axis.
    pub y_scale: Scale,
    /// Point sets.
    pub sets: Vec<ScatterSet>,
    /// Optional Pareto front `(legend entry, points)`, drawn as a polyline sorted by x.
    pub pareto: Option<(String, Vec<(f64, f64)>)>,
    /// Labelled reference points.
    pub references: Vec<ReferencePoint>,
}

impl ScatterPlot {
    /// An empty scatter plot with linear axes.
    pub fn new(x_label: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            sets: Vec::new(),
            pareto: None,
            references: Vec::new(),
        }
    }

    /// Adds a point set in the next palette colour.
    pub fn with_set(mut self, name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        self.sets.push(ScatterSet {
            name: name.into(),
            points,
            color: None,
        });
        self
    }

    /// Sets the Pareto front.
    pub fn with_pareto(mut self, name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        self.pareto = Some((name.into(), points));
        self
    }

    /// Adds a labelled reference point.
    pub fn with_reference(mut self, label: impl Into<String>, x: f64, y: f64) -> Self {
        self.references.push(ReferencePoint {
            label: label.into(),
            x,
            y,
        });
        self
    }
}

/// Whether an objective is to be minimised or maximised (for [`pareto_front`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Goal {
    /// Smaller is better.
    Minimize,
    /// Larger is better.
    Maximize,
}

/// The non-dominated points of `points` for objectives `(x_goal, y_goal)`, sorted by x.
///
/// Non-finite points are ignored; duplicates appear once.
pub fn pareto_front(points: &[(f64, f64)], x_goal: Goal, y_goal: Goal) -> Vec<(f64, f64)> {
    let sx = if x_goal == Goal::Minimize { 1.0 } else { -1.0 };
    let sy = if y_goal == Goal::Minimize { 1.0 } else { -1.0 };
    // Work in "minimise both" coordinates.
    let mut pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|&(x, y)| (sx * x, sy * y))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    let mut best_y = f64::INFINITY;
    for p in pts {
        if p.1 < best_y {
            front.push(p);
            best_y = p.1;
        }
    }
    let mut out: Vec<(f64, f64)> = front.into_iter().map(|(x, y)| (sx * x, sy * y)).collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}
