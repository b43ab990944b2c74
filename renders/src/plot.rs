//! Figures with `plotters`: time series (with model-vs-physics overlays and
//! log-scale error plots) and bar charts comparing controllers, as PNG
//! (bitmap backend) or SVG, all set in the bundled DejaVu Sans font (no
//! system fonts) and coloured from [`Color::PALETTE`].
//!
//! Data are validated before anything is drawn: an empty series, a NaN or
//! infinite value or mismatched lengths give a [`PlotError`] and no file.
//! Files are written atomically (temporary file + rename).

use crate::png::{save_png_atomic, write_atomic};
use crate::scene::Color;
use crate::text::{font_bytes, FONT_FAMILY};
use crate::RenderError;
use image::RgbaImage;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::Color as _;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The three outputs of a figure type with `width`, `height` and a
/// `draw(&self, root)` method: `to_image` (opaque RGBA), `to_svg` and
/// `save` (`.png` or `.svg` by extension, atomically; on any error no file
/// is written). `$what` names the figure in the docs.
macro_rules! outputs {
    ($what:literal) => {
        #[doc = concat!("Renders the ", $what, " to an RGBA image (opaque).")]
        pub fn to_image(&self) -> Result<RgbaImage, PlotError> {
            render_bitmap(self.width, self.height, |root| self.draw(root))
        }

        #[doc = concat!("Renders the ", $what, " as an SVG document.")]
        pub fn to_svg(&self) -> Result<String, PlotError> {
            render_svg(self.width, self.height, |root| self.draw(root))
        }

        #[doc = concat!("Validates, renders and writes the ", $what, " to `path` (`.png` or `.svg`) atomically. On any error no file is written.")]
        pub fn save(&self, path: &Path) -> Result<(), PlotError> {
            save_with(path, || self.to_image(), || self.to_svg())
        }
    };
}

/// Why a plot could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The plot has no series (or a bar chart no categories).
    #[error("plot \"{plot}\" has nothing to draw (no series)")]
    NoData {
        /// Plot title.
        plot: String,
    },
    /// A series has no points.
    #[error("plot \"{plot}\": series \"{series}\" is empty")]
    EmptySeries {
        /// Plot title.
        plot: String,
        /// Series name.
        series: String,
    },
    /// A value is NaN or infinite.
    #[error("plot \"{plot}\": series \"{series}\" has a non-finite value ({value}) at index {index}")]
    NonFinite {
        /// Plot title.
        plot: String,
        /// Series name.
        series: String,
        /// Index of the first offending point.
        index: usize,
        /// The value (NaN, inf or -inf).
        value: f64,
    },
    /// x and y (or categories and values) differ in length.
    #[error("plot \"{plot}\": series \"{series}\" has {x} x values but {y} y values")]
    LengthMismatch {
        /// Plot title.
        plot: String,
        /// Series name.
        series: String,
        /// Number of x values (or categories).
        x: usize,
        /// Number of y values.
        y: usize,
    },
    /// A log-scale plot whose data has no positive value.
    #[error("plot \"{plot}\": log scale needs positive values, series \"{series}\" has none")]
    NoPositiveValues {
        /// Plot title.
        plot: String,
        /// Series name.
        series: String,
    },
    /// The file extension is neither `.png` nor `.svg`.
    #[error("unsupported plot file {0}: use .png or .svg")]
    UnsupportedFormat(PathBuf),
    /// Width or height is zero.
    #[error("plot size {0}x{1} has a zero side")]
    InvalidSize(u32, u32),
    /// plotters failed while drawing.
    #[error("drawing the plot failed: {0}")]
    Draw(String),
    /// Writing the file failed.
    #[error(transparent)]
    Output(#[from] RenderError),
}

fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, font_bytes());
    });
}

fn rgb(c: Color) -> RGBColor {
    let [r, g, b, _] = c.to_rgba8();
    RGBColor(r, g, b)
}

/// Line pattern of a [`Series`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// Continuous line (measurements, the physics body).
    #[default]
    Solid,
    /// Dashed line (models, references).
    Dashed,
    /// Dotted line.
    Dotted,
    /// No line: a filled dot at every point (scatter, e.g. sampled workspaces).
    Points,
}

/// One curve: `y(x)` with a legend name.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Abscissae (e.g. time, s), same length as `y`.
    pub x: Vec<f64>,
    /// Ordinates, in the plot's y unit.
    pub y: Vec<f64>,
    /// Colour; `None` takes the next palette colour (by series index).
    pub color: Option<Color>,
    /// Line pattern.
    pub style: LineStyle,
    /// Line width, px.
    pub width: u32,
}

impl Series {
    /// Solid, 2 px, palette-coloured series `name` of points (`x[i]`, `y[i]`).
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Series {
        Series { name: name.into(), x, y, color: None, style: LineStyle::Solid, width: 2 }
    }

    /// The same series drawn dashed.
    pub fn dashed(mut self) -> Series {
        self.style = LineStyle::Dashed;
        self
    }

    /// The same series drawn as dots (no line).
    pub fn points(mut self) -> Series {
        self.style = LineStyle::Points;
        self
    }

    /// The same series drawn dotted.
    pub fn dotted(mut self) -> Series {
        self.style = LineStyle::Dotted;
        self
    }

    /// The same series `w` px wide (dot radius for [`LineStyle::Points`]).
    pub fn width(mut self, w: u32) -> Series {
        self.width = w;
        self
    }

    /// The same series in colour `c`.
    pub fn color(mut self, c: Color) -> Series {
        self.color = Some(c);
        self
    }
}

/// Output format of a plot file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotFormat {
    /// Raster PNG (opaque white background).
    Png,
    /// Vector SVG (text as `<text>` in `font-family` DejaVu Sans).
    Svg,
}

impl PlotFormat {
    /// The format for `path`'s extension (`png` or `svg`, any case).
    pub fn from_path(path: &Path) -> Result<PlotFormat, PlotError> {
        match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
            Some("png") => Ok(PlotFormat::Png),
            Some("svg") => Ok(PlotFormat::Svg),
            _ => Err(PlotError::UnsupportedFormat(path.to_path_buf())),
        }
    }
}

/// Text as the plot font can set it: a combining dot (U+0307) or diaeresis
/// (U+0308) after a letter — q̇, θ̈, which the glyph rasteriser would draw
/// beside the letter — becomes a prime or double prime (q′, θ″), the other
/// common notation for time derivatives.
pub fn plot_text(s: &str) -> String {
    s.replace('\u{0307}', "′").replace('\u{0308}', "″")
}

fn axis_label(name: &str, unit: &str) -> String {
    if unit.is_empty() { name.to_string() } else { format!("{name} [{unit}]") }
}

/// A line chart of series against a common x axis (time series), with
/// axes, units, grid and legend.
#[derive(Clone, Debug, PartialEq)]
pub struct LinePlot {
    /// Title above the plot.
    pub title: String,
    /// x axis quantity, e.g. `"time"`.
    pub x_label: String,
    /// x unit, e.g. `"s"` (shown as `time \[s\]`; empty: no brackets).
    pub x_unit: String,
    /// y axis quantity, e.g. `"joint angle q1"`.
    pub y_label: String,
    /// y unit, e.g. `"rad"`.
    pub y_unit: String,
    /// The curves, drawn in order.
    pub series: Vec<Series>,
    /// Logarithmic y axis; points with y ≤ 0 are then left out.
    pub log_y: bool,
    /// Same scale on both axes (x and y in the same unit, e.g. a workspace
    /// in metres): the shorter data range is widened to the plot's aspect.
    pub equal_aspect: bool,
    /// Image width, px (SVG: user units).
    pub width: u32,
    /// Image height, px.
    pub height: u32,
}

impl LinePlot {
    /// An empty 1024×576 linear plot.
    pub fn new(title: impl Into<String>, x: (&str, &str), y: (&str, &str)) -> LinePlot {
        LinePlot {
            title: title.into(),
            x_label: x.0.into(),
            x_unit: x.1.into(),
            y_label: y.0.into(),
            y_unit: y.1.into(),
            series: Vec::new(),
            log_y: false,
            equal_aspect: false,
            width: 1024,
            height: 576,
        }
    }

    /// Same scale on both axes (see [`LinePlot::equal_aspect`]).
    pub fn equal_aspect(mut self, on: bool) -> LinePlot {
        self.equal_aspect = on;
        self
    }

    /// Adds a series.
    pub fn series(mut self, s: Series) -> LinePlot {
        self.series.push(s);
        self
    }

    /// Sets the log-scale flag.
    pub fn log_y(mut self, on: bool) -> LinePlot {
        self.log_y = on;
        self
    }

    /// Sets the image size, px.
    pub fn size(mut self, width: u32, height: u32) -> LinePlot {
        self.width = width;
        self.height = height;
        self
    }

    /// Model-vs-physics overlay of one quantity: adds `"<name> physics"`
    /// (solid) and `"<name> model"` (dashed) in the same palette colour
    /// `color_index` (use the joint index so joint i has one colour
    /// everywhere), both over `t` (s).
    pub fn overlay(self, name: &str, t: &[f64], physics: &[f64], model: &[f64], color_index: usize) -> LinePlot {
        let c = Color::palette(color_index);
        self.series(Series::new(format!("{name} physics"), t.to_vec(), physics.to_vec()).color(c))
            .series(Series::new(format!("{name} model"), t.to_vec(), model.to_vec()).color(c).dashed())
    }

    /// Error plot: adds the series `name` of `|err|` over `t` (s) when
    /// `log` (and switches the y axis to log scale), or of `err` as is.
    pub fn error(mut self, name: &str, t: &[f64], err: &[f64], log: bool) -> LinePlot {
        let y = if log { err.iter().map(|e| e.abs()).collect() } else { err.to_vec() };
        let i = self.series.len();
        self.log_y |= log;
        self.series(Series::new(name, t.to_vec(), y).color(Color::palette(i)))
    }

    fn validate(&self) -> Result<(Range<f64>, Range<f64>), PlotError> {
        if self.width == 0 || self.height == 0 {
            return Err(PlotError::InvalidSize(self.width, self.height));
        }
        if self.series.is_empty() {
            return Err(PlotError::NoData { plot: self.title.clone() });
        }
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            let err = |index: usize, value: f64| PlotError::NonFinite {
                plot: self.title.clone(),
                series: s.name.clone(),
                index,
                value,
            };
            if s.x.len() != s.y.len() {
                return Err(PlotError::LengthMismatch { plot: self.title.clone(), series: s.name.clone(), x: s.x.len(), y: s.y.len() });
            }
            if s.x.is_empty() {
                return Err(PlotError::EmptySeries { plot: self.title.clone(), series: s.name.clone() });
            }
            let mut positive = false;
            for (i, (&x, &y)) in s.x.iter().zip(&s.y).enumerate() {
                if !x.is_finite() {
                    return Err(err(i, x));
                }
                if !y.is_finite() {
                    return Err(err(i, y));
                }
                if self.log_y && y <= 0.0 {
                    continue;
                }
                positive = true;
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
            if self.log_y && !positive {
                return Err(PlotError::NoPositiveValues { plot: self.title.clone(), series: s.name.clone() });
            }
        }
        if x1 - x0 <= 0.0 {
            (x0, x1) = (x0 - 0.5, x1 + 0.5);
        }
        let yr = if self.log_y {
            let (a, b) = (y0 / 1.5, y1 * 1.5);
            if b / a < 10.0 { let m = (a * b).sqrt(); m / 3.2..m * 3.2 } else { a..b }
        } else {
            let pad = if y1 > y0 { 0.05 * (y1 - y0) } else { 0.5 * y0.abs().max(1.0) };
            y0 - pad..y1 + pad
        };
        if self.equal_aspect && !self.log_y {
            // Data per pixel equal on both axes over the plotting area (the
            // image less the label areas and margins of `draw_lines`).
            let s = (self.height as f64 / 576.0).max(0.4);
            let (w, h) = (self.width as f64 - (84.0 + 32.0) * s, self.height as f64 - (56.0 + 32.0 + 40.0) * s);
            let (mut xr, mut yr) = (x0..x1, yr);
            let (dx, dy) = (xr.end - xr.start, yr.end - yr.start);
            if dx / w > dy / h {
                let grow = 0.5 * (dx / w * h - dy);
                yr = yr.start - grow..yr.end + grow;
            } else {
                let grow = 0.5 * (dy / h * w - dx);
                xr = xr.start - grow..xr.end + grow;
            }
            return Ok((xr, yr));
        }
        Ok((x0..x1, yr))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let (xr, yr) = self.validate()?;
        register_font();
        root.fill(&WHITE).map_err(draw_err)?;
        let y_span = yr.end - yr.start;
        if self.log_y {
            draw_lines(root, self, xr, yr.log_scale(), y_span)
        } else {
            draw_lines(root, self, xr, yr, y_span)
        }
    }

    outputs!("plot");
}

fn render_bitmap(
    w: u32,
    h: u32,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<RgbaImage, PlotError> {
    if w == 0 || h == 0 {
        return Err(PlotError::InvalidSize(w, h));
    }
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    let mut rgba = Vec::with_capacity((w * h * 4) as usize);
    for p in buf.chunks_exact(3) {
        rgba.extend_from_slice(&[p[0], p[1], p[2], 255]);
    }
    Ok(RgbaImage::from_raw(w, h, rgba).expect("buffer size"))
}

fn render_svg(
    w: u32,
    h: u32,
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    if w == 0 || h == 0 {
        return Err(PlotError::InvalidSize(w, h));
    }
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (w, h)).into_drawing_area();
        draw(&root)?;
        root.present().map_err(draw_err)?;
    }
    Ok(s)
}

fn save_with(
    path: &Path,
    png: impl FnOnce() -> Result<RgbaImage, PlotError>,
    svg: impl FnOnce() -> Result<String, PlotError>,
) -> Result<(), PlotError> {
    match PlotFormat::from_path(path)? {
        PlotFormat::Png => {
            let img = png()?;
            save_png_atomic(&img, path)?;
        }
        PlotFormat::Svg => {
            let s = svg()?;
            write_atomic(path, |w| {
                w.write_all(s.as_bytes()).map_err(|source| RenderError::Io { path: path.to_path_buf(), source })
            })?;
        }
    }
    Ok(())
}

/// Axis tick text for a tick at `v` on an axis spanning `span` (> 0; 0 for
/// a log axis): as many decimals as the tick spacing (about span / 10)
/// needs, so neighbouring ticks never print alike; plain decimals for
/// moderate magnitudes, `2.5e-7` style for very small or large ones; a
/// value within 1e-12 × span of zero prints `0` (never `-6e-17`), and never
/// `-0`.
pub fn tick_label(v: f64, span: f64) -> String {
    if v == 0.0 || (span > 0.0 && v.abs() < 1e-12 * span) {
        return "0".into();
    }
    // Log axes: ticks are decades or 1-2-5 steps, one significant digit is enough.
    let step = if span > 0.0 { span / 10.0 } else { v.abs() };
    let mag = v.abs().max(step);
    let trim = |s: String| -> String {
        let (mantissa, exp) = match s.find('e') {
            Some(i) => (s[..i].to_string(), s[i..].to_string()),
            None => (s, String::new()),
        };
        let m = if mantissa.contains('.') { mantissa.trim_end_matches('0').trim_end_matches('.').to_string() } else { mantissa };
        let m = if m == "-0" { "0".to_string() } else { m };
        format!("{m}{exp}")
    };
    if !(1e-3..1e5).contains(&mag) {
        let digits = (mag.log10().floor() - step.log10().floor() + if span > 0.0 { 1.0 } else { 0.0 }).clamp(0.0, 12.0) as usize;
        trim(format!("{v:.digits$e}"))
    } else {
        let decimals = (-step.log10().floor() + if span > 0.0 { 1.0 } else { 0.0 }).clamp(0.0, 12.0) as usize;
        trim(format!("{v:.decimals$}"))
    }
}

fn font(size: u32) -> FontDesc<'static> {
    (FONT_FAMILY, size as f64).into_font()
}

fn draw_lines<DB, Y>(root: &DrawingArea<DB, Shift>, p: &LinePlot, xr: Range<f64>, yr: Y, y_span: f64) -> Result<(), PlotError>
where
    DB: DrawingBackend,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let s = (p.height as f64 / 576.0).max(0.4);
    let px = |v: f64| ((v * s).round() as u32).max(1);
    let x_span = xr.end - xr.start;
    let y_span = if p.log_y { 0.0 } else { y_span };
    let mut chart = ChartBuilder::on(root)
        .caption(plot_text(&p.title), font(px(26.0)))
        .margin(px(16.0))
        .x_label_area_size(px(56.0))
        .y_label_area_size(px(84.0))
        .build_cartesian_2d(xr, yr)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(plot_text(&axis_label(&p.x_label, &p.x_unit)))
        .y_desc(plot_text(&axis_label(&p.y_label, &p.y_unit)))
        .x_label_formatter(&|v: &f64| tick_label(*v, x_span))
        .y_label_formatter(&|v: &f64| tick_label(*v, y_span))
        .label_style(font(px(16.0)))
        .axis_desc_style(font(px(19.0)))
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(draw_err)?;
    for (i, ser) in p.series.iter().enumerate() {
        let c = rgb(ser.color.unwrap_or(Color::palette(i)));
        let w = ser.width.max(1);
        let style = c.stroke_width(w);
        let pts: Vec<(f64, f64)> =
            ser.x.iter().zip(&ser.y).filter(|(_, &y)| !p.log_y || y > 0.0).map(|(&x, &y)| (x, y)).collect();
        let (dash, gap) = match ser.style {
            LineStyle::Solid | LineStyle::Points => (0, 0),
            LineStyle::Dashed => (px(10.0) as i32, px(6.0) as i32),
            LineStyle::Dotted => (w as i32, px(4.0) as i32),
        };
        if ser.style == LineStyle::Points {
            let dot = c.filled();
            let r = w as i32;
            chart
                .draw_series(pts.into_iter().map(|p| Circle::new(p, r, dot)))
                .map_err(draw_err)?
                .label(plot_text(&ser.name))
                .legend(move |(x, y)| Circle::new((x + 8, y), r.max(4), dot));
            continue;
        }
        let anno = if ser.style == LineStyle::Solid {
            chart.draw_series(LineSeries::new(pts, style)).map_err(draw_err)?
        } else {
            chart.draw_series(DashedLineSeries::new(pts, dash, gap, style)).map_err(draw_err)?
        };
        let solid = ser.style == LineStyle::Solid;
        let l = px(30.0) as i32;
        anno.label(plot_text(&ser.name)).legend(move |(x, y)| {
            let gap = if solid { l * 2 / 5 } else { l * 3 / 5 };
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (l * 2 / 5, 0)], style)
                + PathElement::new(vec![(gap, 0), (l, 0)], style)
        });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font(font(px(16.0)))
        .legend_area_size(px(40.0) as i32)
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

/// Grouped bar chart: one group of bars per category (e.g. per joint or per
/// task), one bar per entry of `groups` (e.g. per controller) with a legend.
#[derive(Clone, Debug, PartialEq)]
pub struct BarChart {
    /// Title above the chart.
    pub title: String,
    /// y axis quantity, e.g. `"RMS tracking error"`.
    pub y_label: String,
    /// y unit, e.g. `"mrad"`.
    pub y_unit: String,
    /// Category names along x.
    pub categories: Vec<String>,
    /// (legend name, one value per category), coloured by palette index.
    pub groups: Vec<(String, Vec<f64>)>,
    /// Logarithmic y axis (values must then be > 0).
    pub log_y: bool,
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
}

impl BarChart {
    /// An empty 1024×576 linear bar chart over `categories`.
    pub fn new(title: impl Into<String>, y: (&str, &str), categories: &[&str]) -> BarChart {
        BarChart {
            title: title.into(),
            y_label: y.0.into(),
            y_unit: y.1.into(),
            categories: categories.iter().map(|c| c.to_string()).collect(),
            groups: Vec::new(),
            log_y: false,
            width: 1024,
            height: 576,
        }
    }

    /// Adds a group (e.g. one controller) with one value per category.
    pub fn group(mut self, name: impl Into<String>, values: Vec<f64>) -> BarChart {
        self.groups.push((name.into(), values));
        self
    }

    /// Sets the log-scale flag.
    pub fn log_y(mut self, on: bool) -> BarChart {
        self.log_y = on;
        self
    }

    fn validate(&self) -> Result<Range<f64>, PlotError> {
        if self.width == 0 || self.height == 0 {
            return Err(PlotError::InvalidSize(self.width, self.height));
        }
        if self.groups.is_empty() || self.categories.is_empty() {
            return Err(PlotError::NoData { plot: self.title.clone() });
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (name, v) in &self.groups {
            if v.is_empty() {
                return Err(PlotError::EmptySeries { plot: self.title.clone(), series: name.clone() });
            }
            if v.len() != self.categories.len() {
                return Err(PlotError::LengthMismatch {
                    plot: self.title.clone(),
                    series: name.clone(),
                    x: self.categories.len(),
                    y: v.len(),
                });
            }
            if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(PlotError::NonFinite { plot: self.title.clone(), series: name.clone(), index, value });
            }
            if self.log_y && v.iter().all(|&x| x <= 0.0) {
                return Err(PlotError::NoPositiveValues { plot: self.title.clone(), series: name.clone() });
            }
            for &x in v.iter().filter(|&&x| !self.log_y || x > 0.0) {
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        Ok(if self.log_y {
            lo / 3.0..hi * 2.0
        } else {
            let (a, b) = (lo.min(0.0), hi.max(0.0));
            let pad = if b > a { 0.08 * (b - a) } else { 1.0 };
            (if a < 0.0 { a - pad } else { 0.0 })..b + pad
        })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let yr = self.validate()?;
        register_font();
        root.fill(&WHITE).map_err(draw_err)?;
        if self.log_y {
            draw_bars(root, self, yr.log_scale())
        } else {
            draw_bars(root, self, yr)
        }
    }

    outputs!("chart");
}

fn draw_bars<DB, Y>(root: &DrawingArea<DB, Shift>, p: &BarChart, yr: Y) -> Result<(), PlotError>
where
    DB: DrawingBackend,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let s = (p.height as f64 / 576.0).max(0.4);
    let px = |v: f64| ((v * s).round() as u32).max(1);
    let n = p.categories.len();
    let mut chart = ChartBuilder::on(root)
        .caption(plot_text(&p.title), font(px(26.0)))
        .margin(px(16.0))
        .x_label_area_size(px(48.0))
        .y_label_area_size(px(84.0))
        .build_cartesian_2d(-0.5..n as f64 - 0.5, yr)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_desc(plot_text(&axis_label(&p.y_label, &p.y_unit)))
        .label_style(font(px(16.0)))
        .axis_desc_style(font(px(19.0)))
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(draw_err)?;
    let g = p.groups.len() as f64;
    let bw = 0.8 / g;
    let y0 = chart.y_range().start;
    let base = if p.log_y { y0 } else { y0.max(0.0) };
    // Category names under the axis, centred on their bar groups.
    let cat_font = font(px(17.0)).color(&BLACK).pos(Pos::new(HPos::Center, VPos::Top));
    for (i, name) in p.categories.iter().enumerate() {
        let (bx, by) = chart.backend_coord(&(i as f64, y0));
        root.draw(&Text::new(plot_text(name), (bx, by + px(8.0) as i32), cat_font.clone())).map_err(draw_err)?;
    }
    for (gi, (name, vals)) in p.groups.iter().enumerate() {
        let c = rgb(Color::palette(gi));
        let x_off = -0.4 + gi as f64 * bw;
        let bars = vals.iter().enumerate().filter(|(_, &v)| !p.log_y || v > 0.0).map(move |(i, &v)| {
            let x0 = i as f64 + x_off + 0.05 * bw;
            let x1 = i as f64 + x_off + 0.95 * bw;
            Rectangle::new([(x0, base), (x1, v)], c.filled())
        });
        let l = px(16.0) as i32;
        chart
            .draw_series(bars)
            .map_err(draw_err)?
            .label(plot_text(name))
            .legend(move |(x, y)| Rectangle::new([(x, y - l / 2), (x + l, y + l / 2)], c.filled()));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font(font(px(16.0)))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

/// A matrix drawn as coloured cells with each value printed in its cell and
/// a colour bar (e.g. the §6 inertia matrix M(q)): a diverging blue–white–red
/// scale symmetric about 0 (white = 0), so signs read at a glance.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatMap {
    /// Title above the matrix.
    pub title: String,
    /// Row names (top to bottom), e.g. `q₁ … q₆`.
    pub rows: Vec<String>,
    /// Column names (left to right).
    pub cols: Vec<String>,
    /// Values, `values[row][col]`, in `unit`.
    pub values: Vec<Vec<f64>>,
    /// Unit of the values (colour-bar label), e.g. `kg·m²`.
    pub unit: String,
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
}

/// A heat-map cell's value with 3 significant digits (`0.00193`, `-1.25`,
/// `2.4e-5`); `0` when it is zero to round-off (|v| < 1e-12 · `vmax`).
pub fn cell_label(v: f64, vmax: f64) -> String {
    if v == 0.0 || v.abs() < 1e-12 * vmax {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.2e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
        return format!("{m}e{e}");
    }
    let decimals = (2 - a.log10().floor() as i32).clamp(0, 8) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// Colour of `t` ∈ [−1, 1] on the diverging scale (−1 blue, 0 white, +1 red).
pub fn diverging_color(t: f64) -> Color {
    let t = t.clamp(-1.0, 1.0) as f32;
    let (blue, red) = (Color::rgb(0.13, 0.40, 0.67), Color::rgb(0.70, 0.09, 0.17));
    let mix = |a: f32, b: f32, w: f32| a + (b - a) * w;
    let end = if t < 0.0 { blue } else { red };
    let w = t.abs();
    Color::rgb(mix(1.0, end.r, w), mix(1.0, end.g, w), mix(1.0, end.b, w))
}

impl HeatMap {
    /// A 1600×1000 heat map of `values` with row and column names.
    pub fn new(title: impl Into<String>, rows: Vec<String>, cols: Vec<String>, values: Vec<Vec<f64>>, unit: &str) -> HeatMap {
        HeatMap { title: title.into(), rows, cols, values, unit: unit.into(), width: 1600, height: 1000 }
    }

    /// Sets the image size, px.
    pub fn size(mut self, width: u32, height: u32) -> HeatMap {
        self.width = width;
        self.height = height;
        self
    }

    /// The largest |value| (the colour scale runs over ±this).
    fn validate(&self) -> Result<f64, PlotError> {
        if self.width == 0 || self.height == 0 {
            return Err(PlotError::InvalidSize(self.width, self.height));
        }
        if self.values.is_empty() || self.cols.is_empty() {
            return Err(PlotError::NoData { plot: self.title.clone() });
        }
        let mut vmax: f64 = 0.0;
        for (i, row) in self.values.iter().enumerate() {
            let name = self.rows.get(i).cloned().unwrap_or_default();
            if row.len() != self.cols.len() || self.values.len() != self.rows.len() {
                return Err(PlotError::LengthMismatch { plot: self.title.clone(), series: name, x: self.cols.len(), y: row.len() });
            }
            if let Some((index, &value)) = row.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(PlotError::NonFinite { plot: self.title.clone(), series: name, index, value });
            }
            vmax = row.iter().fold(vmax, |m, v| m.max(v.abs()));
        }
        Ok(if vmax > 0.0 { vmax } else { 1.0 })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let vmax = self.validate()?;
        register_font();
        root.fill(&WHITE).map_err(draw_err)?;
        let s = (self.height as f64 / 576.0).max(0.4);
        let px = |v: f64| ((v * s).round() as u32).max(1);
        let (nr, nc) = (self.rows.len(), self.cols.len());
        let root = root.margin(px(12.0), 0, 0, 0);
        let titled = root.titled(&plot_text(&self.title), font(px(26.0))).map_err(draw_err)?;
        let (w, _) = titled.dim_in_pixel();
        let (matrix_area, bar_area) = titled.split_horizontally(w.saturating_sub(px(170.0)));
        let mut chart = ChartBuilder::on(&matrix_area)
            .margin(px(16.0))
            .x_label_area_size(px(40.0))
            .y_label_area_size(px(60.0))
            .build_cartesian_2d(0.0..nc as f64, 0.0..nr as f64)
            .map_err(draw_err)?;
        let label = font(px(18.0)).color(&BLACK).pos(Pos::new(HPos::Center, VPos::Center));
        for (r, row) in self.values.iter().enumerate() {
            let y = (nr - 1 - r) as f64;
            for (c, &v) in row.iter().enumerate() {
                let fill = rgb(diverging_color(v / vmax)).filled();
                chart
                    .draw_series(std::iter::once(Rectangle::new([(c as f64, y), (c as f64 + 1.0, y + 1.0)], fill)))
                    .map_err(draw_err)?;
                let (bx, by) = chart.backend_coord(&(c as f64 + 0.5, y + 0.5));
                matrix_area.draw(&Text::new(cell_label(v, vmax), (bx, by), label.clone())).map_err(draw_err)?;
            }
            let (bx, by) = chart.backend_coord(&(0.0, y + 0.5));
            let row_font = font(px(19.0)).color(&BLACK).pos(Pos::new(HPos::Right, VPos::Center));
            matrix_area.draw(&Text::new(self.rows[r].clone(), (bx - px(10.0) as i32, by), row_font)).map_err(draw_err)?;
        }
        let col_font = font(px(19.0)).color(&BLACK).pos(Pos::new(HPos::Center, VPos::Top));
        for (c, name) in self.cols.iter().enumerate() {
            let (bx, by) = chart.backend_coord(&(c as f64 + 0.5, 0.0));
            matrix_area.draw(&Text::new(name.clone(), (bx, by + px(8.0) as i32), col_font.clone())).map_err(draw_err)?;
        }
        // Colour bar: the scale from −vmax (bottom) to +vmax (top) with 5 ticks.
        let mut bar = ChartBuilder::on(&bar_area)
            .margin_top(px(16.0))
            .margin_bottom(px(56.0))
            .margin_right(px(16.0))
            .y_label_area_size(0)
            .right_y_label_area_size(px(90.0))
            .build_cartesian_2d(0.0..1.0, -vmax..vmax)
            .map_err(draw_err)?;
        let steps = 100;
        bar.draw_series((0..steps).map(|i| {
            let a = -vmax + 2.0 * vmax * i as f64 / steps as f64;
            let b = a + 2.0 * vmax / steps as f64;
            Rectangle::new([(0.0, a), (1.0, b)], rgb(diverging_color(0.5 * (a + b) / vmax)).filled())
        }))
        .map_err(draw_err)?;
        let unit = self.unit.clone();
        bar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_labels(5)
            .y_desc(unit)
            .y_label_formatter(&|v: &f64| tick_label(*v, 2.0 * vmax))
            .label_style(font(px(16.0)))
            .axis_desc_style(font(px(18.0)))
            .draw()
            .map_err(draw_err)?;
        Ok(())
    }

    outputs!("heat map");
}

#[cfg(test)]
mod tick_tests {
    use super::tick_label;

    /// Ticks as plotters places them: multiples of a 1-2-5 step inside [lo, hi].
    fn ticks(lo: f64, hi: f64) -> Vec<f64> {
        let raw = (hi - lo) / 10.0;
        let p = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * p).find(|&s| s >= raw).unwrap();
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        (first..=last).map(|k| k as f64 * step).collect()
    }

    #[test]
    fn tick_labels_are_distinct_and_never_rounding_artefacts() {
        for (lo, hi) in [(-6e-17, 1.0), (0.0, 2.6e-4), (-1e-9, 3e-9), (0.9999, 1.0001), (-260.0, 12.0), (0.0, 1.5e6), (-0.3, 0.3), (1.0, 1.0 + 1e-6)] {
            let t = ticks(lo, hi);
            let labels: Vec<String> = t.iter().map(|&v| tick_label(v, hi - lo)).collect();
            for i in 0..labels.len() {
                for k in i + 1..labels.len() {
                    assert_ne!(labels[i], labels[k], "range [{lo}, {hi}]: ticks {} and {} both print {:?}", t[i], t[k], labels[i]);
                }
                assert!(!labels[i].starts_with("-0") || labels[i].len() > 2 && labels[i] != "-0", "{labels:?}");
            }
        }
        // A value that is zero up to round-off prints 0, not -6e-17.
        assert_eq!(tick_label(-6e-17, 1.0), "0");
        assert_eq!(tick_label(7e-21, 2e-4), "0");
        assert_eq!(tick_label(-0.0, 1.0), "0");
        assert_eq!(tick_label(0.25, 1.0), "0.25");
        assert_eq!(tick_label(2e-4, 1e-3), "2e-4");
        assert_eq!(tick_label(2.5e-4, 1e-3), "2.5e-4");
        assert_eq!(tick_label(1e-7, 0.0), "1e-7");
        assert_eq!(super::cell_label(0.0019345, 2.7), "0.00193");
        assert_eq!(super::cell_label(-1.25, 2.7), "-1.25");
        assert_eq!(super::cell_label(2.4e-5, 2.7), "2.4e-5");
        assert_eq!(super::cell_label(3e-17, 2.7), "0");
        assert_eq!(super::plot_text("M(q) q\u{0308} + h(q, q\u{0307})"), "M(q) q″ + h(q, q′)");
    }
}
