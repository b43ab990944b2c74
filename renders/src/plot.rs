//! Figures with `plotters`: time series (with model-vs-physics overlays and
//! log-scale error plots) and bar charts comparing controllers, as PNG
//! (bitmap backend) or SVG, all set in the bundled DejaVu Sans font (no
//! system fonts) and coloured from [`Color::PALETTE`].
//!
//! Data are validated before anything is drawn: an empty series, a NaN or
//! infinite value or mismatched lengths give a [`PlotError`] and no file.
//! Files are written atomically (temporary file + rename).

use crate::png::write_atomic;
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

/// Plot notation split into runs of normal and subscript text, after
/// [`plot_text`]: `_` followed by `{…}` subscripts the braces' content
/// (`q_{ref}`); `_` followed by Latin or Greek letters or digits subscripts
/// that run (`F_n`, `q″_model`, `J_t`, `θ_1`); `\_` is a literal underscore
/// (ids such as `force_rms_error`). Each run is `(text, is_subscript)`.
pub fn text_runs(s: &str) -> Vec<(String, bool)> {
    let subscriptable = |c: char| c.is_ascii_alphanumeric() || ('α'..='ω').contains(&c) || ('Α'..='Ω').contains(&c);
    let chars: Vec<char> = plot_text(s).chars().collect();
    let mut runs: Vec<(String, bool)> = Vec::new();
    let mut push = |c: char, sub: bool| match runs.last_mut() {
        Some((t, s)) if *s == sub => t.push(c),
        _ => runs.push((c.to_string(), sub)),
    };
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c == '\\' && chars.get(i + 1) == Some(&'_') {
            push('_', false);
            i += 2;
            continue;
        }
        if c == '_' && chars.get(i + 1) == Some(&'{') {
            if let Some(len) = chars[i + 2..].iter().position(|&c| c == '}') {
                chars[i + 2..i + 2 + len].iter().for_each(|&c| push(c, true));
                i += len + 3;
                continue;
            }
        }
        if c == '_' && chars.get(i + 1).is_some_and(|&c| subscriptable(c)) {
            i += 1;
            while i < chars.len() && subscriptable(chars[i]) {
                push(chars[i], true);
                i += 1;
            }
            continue;
        }
        push(c, false);
        i += 1;
    }
    runs
}

/// `s` with every `_` escaped (`\_`), so that [`text_runs`] sets it as
/// written: for ids such as `task.force_ramp` in plot text.
pub fn literal(s: &str) -> String {
    s.replace('_', "\\_")
}

/// Subscripts are set at this fraction of the text size …
const SUB_SIZE: f64 = 0.72;
/// … with their top this fraction of the text size below the text's top.
const SUB_DROP: f64 = 0.42;

fn text_style(size: u32, color: &RGBColor) -> TextStyle<'static> {
    font(size).color(color).pos(Pos::new(HPos::Left, VPos::Top))
}

/// The runs of plot notation `s` ([`text_runs`]) set at `size` px, each
/// with its font size, drop below the text's top (subscripts) and width, px.
fn measured_runs<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &str, size: u32) -> Result<Vec<(String, u32, i32, i32)>, PlotError> {
    let sub = ((size as f64 * SUB_SIZE).round() as u32).max(1);
    let drop = (size as f64 * SUB_DROP).round() as i32;
    text_runs(s)
        .into_iter()
        .map(|(t, is_sub)| {
            let (px, dy) = if is_sub { (sub, drop) } else { (size, 0) };
            let w = root.estimate_text_size(&t, &text_style(px, &BLACK)).map_err(draw_err)?.0 as i32;
            Ok((t, px, dy, w))
        })
        .collect()
}

/// The width (px) of plot notation `s` ([`text_runs`]) set at `size` px.
fn rich_width<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &str, size: u32) -> Result<i32, PlotError> {
    Ok(measured_runs(root, s, size)?.iter().map(|r| r.3).sum())
}

/// Draws plot notation `s` ([`text_runs`], subscripts lowered and smaller)
/// at `size` px with its top at `pos.1` and its left edge, centre or right
/// edge (`h`) at `pos.0`; returns the line height, px.
fn draw_rich<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, s: &str, size: u32, pos: (i32, i32), h: HPos, color: &RGBColor) -> Result<i32, PlotError> {
    let runs = measured_runs(root, s, size)?;
    let width: i32 = runs.iter().map(|r| r.3).sum();
    let mut x = match h {
        HPos::Left => pos.0,
        HPos::Center => pos.0 - width / 2,
        HPos::Right => pos.0 - width,
    };
    for (t, px, dy, w) in runs {
        let style = text_style(px, color);
        // SVG viewers drop a text element's leading spaces: advance past them instead.
        let body = t.trim_start();
        let lead = &t[..t.len() - body.len()];
        let indent = if lead.is_empty() { 0 } else { root.estimate_text_size(lead, &style).map_err(draw_err)?.0 as i32 };
        if !body.is_empty() {
            root.draw(&Text::new(body.to_string(), (x + indent, pos.1 + dy), style)).map_err(draw_err)?;
        }
        x += w;
    }
    Ok((size as f64 * 1.3).round() as i32)
}

/// A legend entry's sample: a line (colour, pattern, width px) or a filled
/// box (bars).
#[derive(Clone, Copy)]
enum Swatch {
    Line(RGBColor, LineStyle, u32),
    Box(RGBColor),
}

/// Draws `swatch` `len` px long with its left end at (`x`, `y`).
fn draw_swatch<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, swatch: Swatch, x: i32, y: i32, len: i32, s: f64) -> Result<(), PlotError> {
    let px = |v: f64| ((v * s).round() as i32).max(1);
    match swatch {
        Swatch::Box(c) => root.draw(&Rectangle::new([(x, y - px(8.0)), (x + px(16.0), y + px(8.0))], c.filled())).map_err(draw_err),
        Swatch::Line(c, LineStyle::Points, w) => root.draw(&Circle::new((x + len / 2, y), (w as i32).max(px(4.0)), c.filled())).map_err(draw_err),
        Swatch::Line(c, style, w) => {
            let (dash, gap) = dash_pattern(style, w, s);
            let stroke = c.stroke_width(w);
            let mut a = x;
            while a < x + len {
                let b = if dash == 0 { x + len } else { (a + dash).min(x + len) };
                root.draw(&PathElement::new(vec![(a, y), (b, y)], stroke)).map_err(draw_err)?;
                a = b + gap;
            }
            Ok(())
        }
    }
}

/// Dash and gap lengths, px, of a line pattern (0, 0: solid).
fn dash_pattern(style: LineStyle, width: u32, s: f64) -> (i32, i32) {
    let px = |v: f64| ((v * s).round() as i32).max(1);
    match style {
        LineStyle::Solid | LineStyle::Points => (0, 0),
        LineStyle::Dashed => (px(12.0), px(7.0)),
        LineStyle::Dotted => (width.max(1) as i32, px(5.0)),
    }
}

/// Draws the title (centred), the legend (rows of entries centred under
/// it, wrapping at the image width, so it never covers the data) and the y
/// axis label (left, above the axis) of a figure at scale `s`; returns the
/// y (px) where the chart area starts.
fn draw_header<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, entries: &[(String, Swatch)], y_label: &str, s: f64) -> Result<i32, PlotError> {
    let px = |v: f64| ((v * s).round() as i32).max(1);
    let (w, _) = root.dim_in_pixel();
    let w = w as i32;
    let mut y = px(12.0);
    // The title, wrapped at word boundaries to the image width.
    let mut line = String::new();
    for word in title.split(' ') {
        let candidate = if line.is_empty() { word.to_string() } else { format!("{line} {word}") };
        if !line.is_empty() && rich_width(root, &candidate, px(26.0) as u32)? > w - 2 * px(16.0) {
            y += draw_rich(root, &line, px(26.0) as u32, (w / 2, y), HPos::Center, &BLACK)?;
            line = word.to_string();
        } else {
            line = candidate;
        }
    }
    y += draw_rich(root, &line, px(26.0) as u32, (w / 2, y), HPos::Center, &BLACK)?;
    // Legend: entry = swatch, gap, text; entries separated by `space`.
    let (sample, gap, space, size) = (px(36.0), px(8.0), px(28.0), px(18.0) as u32);
    let mut widths = Vec::with_capacity(entries.len());
    for (name, _) in entries {
        widths.push(sample + gap + rich_width(root, name, size)?);
    }
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut row_w = 0;
    for (i, &ew) in widths.iter().enumerate() {
        match rows.last_mut() {
            Some(row) if row_w + space + ew <= w - 2 * px(16.0) => {
                row.push(i);
                row_w += space + ew;
            }
            _ => {
                rows.push(vec![i]);
                row_w = ew;
            }
        }
    }
    y += px(4.0);
    for row in &rows {
        let total: i32 = row.iter().map(|&i| widths[i]).sum::<i32>() + space * (row.len() as i32 - 1);
        let mut x = (w - total) / 2;
        for &i in row {
            draw_swatch(root, entries[i].1, x, y + size as i32 / 2 + px(1.0), sample, s)?;
            draw_rich(root, &entries[i].0, size, (x + sample + gap, y), HPos::Left, &BLACK)?;
            x += widths[i] + space;
        }
        y += px(28.0);
    }
    if !y_label.is_empty() {
        y += px(4.0);
        y += draw_rich(root, y_label, px(20.0) as u32, (px(16.0), y), HPos::Left, &BLACK)?;
    }
    Ok(y + px(4.0))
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
    /// Robust y limits (default on; off with `equal_aspect`): with at least
    /// 100 points, values beyond the 0.5 %–99.5 % quantiles that would more
    /// than double the y range (linear) or reach more than a decade past
    /// them (log) are left off scale, so a short impact spike does not
    /// squash the hold; each series' extreme off scale is marked at the axis
    /// edge with its value and time.
    pub robust_limits: bool,
    /// Image width, px (SVG: user units).
    pub width: u32,
    /// Image height, px.
    pub height: u32,
}

impl LinePlot {
    /// An empty 1920×1080 (16:9 slide) linear plot with robust y limits.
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
            robust_limits: true,
            width: 1920,
            height: 1080,
        }
    }

    /// Same scale on both axes (see [`LinePlot::equal_aspect`]).
    pub fn equal_aspect(mut self, on: bool) -> LinePlot {
        self.equal_aspect = on;
        self
    }

    /// Robust y limits on or off (see [`LinePlot::robust_limits`]).
    pub fn robust_limits(mut self, on: bool) -> LinePlot {
        self.robust_limits = on;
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

    /// Checks the data and returns the axis ranges and the extremes left
    /// off scale (see [`LinePlot::robust_limits`]). The y range is padded;
    /// equal aspect is applied later, once the plotting area is known.
    fn validate(&self) -> Result<DataRanges, PlotError> {
        if self.width == 0 || self.height == 0 {
            return Err(PlotError::InvalidSize(self.width, self.height));
        }
        if self.series.is_empty() {
            return Err(PlotError::NoData { plot: self.title.clone() });
        }
        let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
        // The drawn values, in axis space (log10 y on a log axis).
        let mut ys: Vec<f64> = Vec::new();
        let f = |y: f64| if self.log_y { y.log10() } else { y };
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
                ys.push(f(y));
            }
            if self.log_y && !positive {
                return Err(PlotError::NoPositiveValues { plot: self.title.clone(), series: s.name.clone() });
            }
        }
        if x1 - x0 <= 0.0 {
            (x0, x1) = (x0 - 0.5, x1 + 0.5);
        }
        ys.sort_by(f64::total_cmp);
        let (mut y0, mut y1) = (ys[0], ys[ys.len() - 1]);
        if self.robust_limits && !self.equal_aspect && ys.len() >= ROBUST_MIN_POINTS {
            let q = |p: f64| ys[(p * (ys.len() - 1) as f64).round() as usize];
            let (qlo, qhi) = (q(ROBUST_QUANTILE), q(1.0 - ROBUST_QUANTILE));
            // Outliers are cut when they would more than double the axis
            // (linear), or reach more than a decade past the bulk (log).
            let reach = if self.log_y { 1.0 } else { qhi - qlo };
            let keep = if self.log_y { 0.3 } else { 0.1 * (qhi - qlo) };
            if reach > 0.0 {
                if y1 - qhi > reach {
                    y1 = qhi + keep;
                }
                if qlo - y0 > reach {
                    y0 = qlo - keep;
                }
            }
        }
        if self.robust_limits && self.log_y {
            // A log axis shows at most LOG_DECADES below its top: values
            // floored to "zero" (1e-16) do not flatten the data.
            y0 = y0.max(y1 - LOG_DECADES);
        }
        // Padding, in axis space.
        let (a, b) = if self.log_y {
            let (a, b) = (y0 - 0.176, y1 + 0.176);
            if b - a < 1.0 { let m = 0.5 * (a + b); (m - 0.5, m + 0.5) } else { (a, b) }
        } else {
            let pad = if y1 > y0 { 0.05 * (y1 - y0) } else { 0.5 * y0.abs().max(1.0) };
            (y0 - pad, y1 + pad)
        };
        let y = if self.log_y { 10f64.powf(a)..10f64.powf(b) } else { a..b };
        let mut off_scale = Vec::new();
        for (i, s) in self.series.iter().enumerate() {
            let shown = |&(_, y): &(&f64, &f64)| !self.log_y || *y > 0.0;
            // The first point of the largest (smallest) value.
            let hi = s.x.iter().zip(&s.y).filter(shown).reduce(|a, b| if b.1 > a.1 { b } else { a });
            let lo = s.x.iter().zip(&s.y).filter(shown).reduce(|a, b| if b.1 < a.1 { b } else { a });
            if let Some((&x, &v)) = hi.filter(|p| *p.1 > y.end) {
                off_scale.push(OffScale { series: i, x, y: v, above: true });
            }
            if let Some((&x, &v)) = lo.filter(|p| *p.1 < y.start) {
                off_scale.push(OffScale { series: i, x, y: v, above: false });
            }
        }
        Ok(DataRanges { x: x0..x1, y, off_scale })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let data = self.validate()?;
        register_font();
        root.fill(&WHITE).map_err(draw_err)?;
        let s = scale(self.height);
        let px = |v: f64| ((v * s).round() as i32).max(1);
        let entries: Vec<(String, Swatch)> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, ser)| (ser.name.clone(), Swatch::Line(rgb(ser.color.unwrap_or(Color::palette(i))), ser.style, ser.width.max(1))))
            .collect();
        let top = draw_header(root, &self.title, &entries, &axis_label(&self.y_label, &self.y_unit), s)?;
        let area = root.margin(top, 0, 0, 0);
        // The plotting area (image less label areas and margins of `chart`).
        let (pw, ph) = (self.width as i32 - px(16.0) - px(32.0) - px(84.0), self.height as i32 - top - px(8.0) - px(64.0));
        let (xr, yr) = if self.equal_aspect && !self.log_y {
            equal_aspect(data.x.clone(), data.y.clone(), pw.max(1) as f64, ph.max(1) as f64)
        } else {
            (data.x.clone(), data.y.clone())
        };
        let mut builder = ChartBuilder::on(&area);
        builder.margin_left(px(16.0)).margin_right(px(32.0)).margin_bottom(px(8.0)).x_label_area_size(px(64.0)).y_label_area_size(px(84.0));
        let plot_px = if self.log_y {
            draw_curves(&mut builder, self, xr, yr.clone(), yr.log_scale(), &data.off_scale)?
        } else {
            draw_curves(&mut builder, self, xr, yr.clone(), yr, &data.off_scale)?
        };
        let (xs, ys, edges) = plot_px;
        draw_off_scale(root, self, &data.off_scale, &edges, &xs)?;
        draw_rich(root, &axis_label(&self.x_label, &self.x_unit), px(20.0) as u32, ((xs.start + xs.end) / 2, ys.end + px(32.0)), HPos::Center, &BLACK)?;
        Ok(())
    }

    outputs!("plot");
}

/// A [`LinePlot`]'s checked data: axis ranges (y padded, in data units)
/// and the extremes that fall outside the y range.
struct DataRanges {
    x: Range<f64>,
    y: Range<f64>,
    off_scale: Vec<OffScale>,
}

/// A series' extreme left off scale by robust limits: drawn as a marker
/// at the axis edge with its value ("peak 99.9 N at 0.366 s").
struct OffScale {
    series: usize,
    x: f64,
    y: f64,
    above: bool,
}

/// A log axis with robust limits spans at most this many decades.
const LOG_DECADES: f64 = 8.0;
/// Robust y limits apply to plots with at least this many points.
const ROBUST_MIN_POINTS: usize = 100;
/// Robust y limits look at the data between these quantiles (0.5 % and
/// 99.5 %): a spike shorter than 0.5 % of the points may be cut.
const ROBUST_QUANTILE: f64 = 0.005;

/// Font and line scale of a figure `height` px tall (1 at 576 px).
fn scale(height: u32) -> f64 {
    (height as f64 / 576.0).max(0.4)
}

/// Widens the shorter of the two ranges so that data per pixel is equal on
/// both axes over a `w`×`h` px plotting area.
fn equal_aspect(xr: Range<f64>, yr: Range<f64>, w: f64, h: f64) -> (Range<f64>, Range<f64>) {
    let (dx, dy) = (xr.end - xr.start, yr.end - yr.start);
    if dx / w > dy / h {
        let grow = 0.5 * (dx / w * h - dy);
        (xr, yr.start - grow..yr.end + grow)
    } else {
        let grow = 0.5 * (dy / h * w - dx);
        (xr.start - grow..xr.end + grow, yr)
    }
}

/// Splits the polyline `pts` into the runs inside `lo ≤ y ≤ hi`, cutting
/// every segment that crosses a bound at the crossing (interpolated in y,
/// or in log10 y when `log`; all y must then be > 0), so that nothing is
/// drawn outside the plotting area (plotters does not clip).
pub fn clip_to_band(pts: &[(f64, f64)], lo: f64, hi: f64, log: bool) -> Vec<Vec<(f64, f64)>> {
    let f = |y: f64| if log { y.log10() } else { y };
    let inv = |v: f64| if log { 10f64.powf(v) } else { v };
    let (l, h) = (f(lo), f(hi));
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    if pts.len() == 1 && (l..=h).contains(&f(pts[0].1)) {
        runs.push(pts.to_vec());
    }
    for w in pts.windows(2) {
        let ((xa, a), (xb, b)) = ((w[0].0, f(w[0].1)), (w[1].0, f(w[1].1)));
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        if a == b {
            if a < l || a > h {
                t0 = 2.0;
            }
        } else {
            let (ta, tb) = ((l - a) / (b - a), (h - a) / (b - a));
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
        }
        if t0 > t1 {
            if cur.len() > 1 {
                runs.push(std::mem::take(&mut cur));
            }
            cur.clear();
            continue;
        }
        let at = |t: f64| (xa + t * (xb - xa), inv(a + t * (b - a)));
        if t0 > 0.0 {
            if cur.len() > 1 {
                runs.push(std::mem::take(&mut cur));
            }
            cur.clear();
        }
        if cur.is_empty() {
            cur.push(if t0 > 0.0 { at(t0) } else { w[0] });
        }
        cur.push(if t1 < 1.0 { at(t1) } else { w[1] });
        if t1 < 1.0 {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if cur.len() > 1 {
        runs.push(cur);
    }
    runs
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
    crate::stats::timed(crate::stats::Work::Plot, || save_unwrapped(path, png, svg))
}

fn save_unwrapped(
    path: &Path,
    png: impl FnOnce() -> Result<RgbaImage, PlotError>,
    svg: impl FnOnce() -> Result<String, PlotError>,
) -> Result<(), PlotError> {
    match PlotFormat::from_path(path)? {
        PlotFormat::Png => {
            let img = png()?;
            crate::png::save_plot_png_atomic(&img, path)?;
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

/// Builds the chart over (`xr`, `yc`) — `yr` is the same y range in data
/// units — and draws grid, ticks and the series clipped to the y range;
/// returns the plotting area's pixel ranges and the pixel at the axis edge
/// of each of `off` (where its marker goes).
#[allow(clippy::type_complexity)]
fn draw_curves<DB, Y>(
    builder: &mut ChartBuilder<'_, '_, DB>,
    p: &LinePlot,
    xr: Range<f64>,
    yr: Range<f64>,
    yc: Y,
    off: &[OffScale],
) -> Result<(Range<i32>, Range<i32>, Vec<(i32, i32)>), PlotError>
where
    DB: DrawingBackend,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let s = scale(p.height);
    let px = |v: f64| ((v * s).round() as u32).max(1);
    let x_span = xr.end - xr.start;
    let y_span = if p.log_y { 0.0 } else { yr.end - yr.start };
    let mut chart = builder.build_cartesian_2d(xr, yc).map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_label_formatter(&|v: &f64| tick_label(*v, x_span))
        .y_label_formatter(&|v: &f64| tick_label(*v, y_span))
        .label_style(font(px(20.0)))
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(draw_err)?;
    for (i, ser) in p.series.iter().enumerate() {
        let c = rgb(ser.color.unwrap_or(Color::palette(i)));
        let w = ser.width.max(1);
        let pts: Vec<(f64, f64)> =
            ser.x.iter().zip(&ser.y).filter(|(_, &y)| !p.log_y || y > 0.0).map(|(&x, &y)| (x, y)).collect();
        if ser.style == LineStyle::Points {
            let (dot, r) = (c.filled(), w as i32);
            let inside = pts.into_iter().filter(|q| yr.start <= q.1 && q.1 <= yr.end);
            chart.draw_series(inside.map(|q| Circle::new(q, r, dot))).map_err(draw_err)?;
            continue;
        }
        let (dash, gap) = dash_pattern(ser.style, w, s);
        for run in clip_to_band(&pts, yr.start, yr.end, p.log_y) {
            if dash == 0 {
                chart.draw_series(LineSeries::new(run, c.stroke_width(w))).map_err(draw_err)?;
            } else {
                chart.draw_series(DashedLineSeries::new(run, dash as u32, gap as u32, c.stroke_width(w))).map_err(draw_err)?;
            }
        }
    }
    let edges = off.iter().map(|o| chart.backend_coord(&(o.x, if o.above { yr.end } else { yr.start }))).collect();
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    Ok((xs, ys, edges))
}

/// Marks each off-scale extreme at its axis edge (`edges`, px): a triangle
/// in the series' colour pointing off the plot and its value beside it
/// ("peak 99.9 N at 0.366 s"), stacked when several share an edge.
fn draw_off_scale<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, p: &LinePlot, off: &[OffScale], edges: &[(i32, i32)], xs: &Range<i32>) -> Result<(), PlotError> {
    let s = scale(p.height);
    let px = |v: f64| ((v * s).round() as i32).max(1);
    let (m, size) = (px(9.0), px(18.0) as u32);
    let mut stacked = [0, 0];
    for (o, &(bx, by)) in off.iter().zip(edges) {
        let c = rgb(p.series[o.series].color.unwrap_or(Color::palette(o.series)));
        let dir = if o.above { 1 } else { -1 };
        let tri = vec![(bx - m, by + dir * m * 3 / 2), (bx + m, by + dir * m * 3 / 2), (bx, by)];
        root.draw(&Polygon::new(tri, c.filled())).map_err(draw_err)?;
        let unit = |u: &str| if u.is_empty() || u == "1" { String::new() } else { format!(" {u}") };
        let text = format!(
            "{} {}{} at {}{}",
            if o.above { "peak" } else { "min" },
            cell_label(o.y, o.y.abs()),
            unit(&p.y_unit),
            cell_label(o.x, o.x.abs()),
            unit(&p.x_unit)
        );
        let k = &mut stacked[o.above as usize];
        let line = px(24.0);
        let top = if o.above { by + px(4.0) + *k * line } else { by - px(4.0) - (*k + 1) * line };
        *k += 1;
        let w = rich_width(root, &text, size)?;
        let (x, h) = if bx + m + px(6.0) + w <= xs.end { (bx + m + px(6.0), HPos::Left) } else { (bx - m - px(6.0), HPos::Right) };
        draw_rich(root, &text, size, (x, top), h, &c)?;
    }
    Ok(())
}

/// Grouped bar chart: one group of bars per category (e.g. per joint or per
/// task), one bar per entry of `groups` (e.g. per controller) with a legend
/// (none for a single group: the y label names it).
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
    /// An empty 1920×1080 (16:9 slide) linear bar chart over `categories`.
    pub fn new(title: impl Into<String>, y: (&str, &str), categories: &[&str]) -> BarChart {
        BarChart {
            title: title.into(),
            y_label: y.0.into(),
            y_unit: y.1.into(),
            categories: categories.iter().map(|c| c.to_string()).collect(),
            groups: Vec::new(),
            log_y: false,
            width: 1920,
            height: 1080,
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

/// `name` as one line, or two (split at the space nearest its middle) when
/// it is wider than `slot` px at `size` px.
fn category_lines(name: &str, size: u32, slot: f64) -> Vec<String> {
    if crate::text::text_size(name, size as f32).0 <= slot {
        return vec![name.to_string()];
    }
    let mid = name.len() / 2;
    match name.char_indices().filter(|(_, c)| *c == ' ').map(|(i, _)| i).min_by_key(|i| i.abs_diff(mid)) {
        Some(i) => vec![name[..i].to_string(), name[i + 1..].to_string()],
        None => vec![name.to_string()],
    }
}

fn draw_bars<DB, Y>(root: &DrawingArea<DB, Shift>, p: &BarChart, yr: Y) -> Result<(), PlotError>
where
    DB: DrawingBackend,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let s = scale(p.height);
    let px = |v: f64| ((v * s).round() as u32).max(1);
    let n = p.categories.len();
    // One group needs no legend: the y label names it.
    let entries: Vec<(String, Swatch)> = if p.groups.len() < 2 {
        Vec::new()
    } else {
        p.groups.iter().enumerate().map(|(gi, (name, _))| (name.clone(), Swatch::Box(rgb(Color::palette(gi))))).collect()
    };
    let top = draw_header(root, &p.title, &entries, &axis_label(&p.y_label, &p.y_unit), s)?;
    let area = root.margin(top, 0, 0, 0);
    // A category name wider than its slot goes on two lines (split at the
    // space nearest its middle), and the label area grows to hold them.
    let slot = 0.92 * (p.width as f64 - px(132.0) as f64) / n.max(1) as f64;
    let lines: Vec<Vec<String>> = p.categories.iter().map(|c| category_lines(c, px(20.0), slot)).collect();
    let rows = lines.iter().map(Vec::len).max().unwrap_or(1) as f64;
    let mut chart = ChartBuilder::on(&area)
        .margin_left(px(16.0))
        .margin_right(px(32.0))
        .margin_bottom(px(8.0))
        .x_label_area_size(px(48.0 + 26.0 * (rows - 1.0)))
        .y_label_area_size(px(84.0))
        .build_cartesian_2d(-0.5..n as f64 - 0.5, yr)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .label_style(font(px(20.0)))
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(draw_err)?;
    let g = p.groups.len() as f64;
    let bw = 0.8 / g;
    let y0 = chart.y_range().start;
    let base = if p.log_y { y0 } else { y0.max(0.0) };
    // Category names under the axis, centred on their bar groups.
    for (i, name_lines) in lines.iter().enumerate() {
        let (bx, by) = chart.backend_coord(&(i as f64, y0));
        for (k, line) in name_lines.iter().enumerate() {
            draw_rich(root, line, px(20.0), (bx, by + px(8.0 + 26.0 * k as f64) as i32), HPos::Center, &BLACK)?;
        }
    }
    for (gi, (_, vals)) in p.groups.iter().enumerate() {
        let c = rgb(Color::palette(gi));
        let x_off = -0.4 + gi as f64 * bw;
        let bars = vals.iter().enumerate().filter(|(_, &v)| !p.log_y || v > 0.0).map(move |(i, &v)| {
            let x0 = i as f64 + x_off + 0.05 * bw;
            let x1 = i as f64 + x_off + 0.95 * bw;
            Rectangle::new([(x0, base), (x1, v)], c.filled())
        });
        chart.draw_series(bars).map_err(draw_err)?;
    }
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
    /// A 1920×1080 (16:9 slide) heat map of `values` with row and column names.
    pub fn new(title: impl Into<String>, rows: Vec<String>, cols: Vec<String>, values: Vec<Vec<f64>>, unit: &str) -> HeatMap {
        HeatMap { title: title.into(), rows, cols, values, unit: unit.into(), width: 1920, height: 1080 }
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
        let s = scale(self.height);
        let px = |v: f64| ((v * s).round() as u32).max(1);
        let (nr, nc) = (self.rows.len(), self.cols.len());
        let top = draw_header(root, &self.title, &[], "", s)?;
        let titled = root.margin(top, 0, 0, 0);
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
                root.draw(&Text::new(cell_label(v, vmax), (bx, by), label.clone())).map_err(draw_err)?;
            }
            let (bx, by) = chart.backend_coord(&(0.0, y + 0.5));
            let row_font = font(px(19.0)).color(&BLACK).pos(Pos::new(HPos::Right, VPos::Center));
            root.draw(&Text::new(self.rows[r].clone(), (bx - px(10.0) as i32, by), row_font)).map_err(draw_err)?;
        }
        let col_font = font(px(19.0)).color(&BLACK).pos(Pos::new(HPos::Center, VPos::Top));
        for (c, name) in self.cols.iter().enumerate() {
            let (bx, by) = chart.backend_coord(&(c as f64 + 0.5, 0.0));
            root.draw(&Text::new(name.clone(), (bx, by + px(8.0) as i32), col_font.clone())).map_err(draw_err)?;
        }
        // Colour bar: the scale from −vmax (bottom) to +vmax (top) with 5 ticks.
        colour_bar(&bar_area, -vmax..vmax, &|v| diverging_color(v / vmax), &self.unit, s, (56.0, 90.0, 16.0, 18.0))
    }

    outputs!("heat map");
}

/// A vertical colour bar in `area`: the colours `color(v)` for v over
/// `range` (bottom to top, 100 steps), 5 tick labels and the axis label
/// `label` on the right. `sizes` = (bottom margin, label area, tick font,
/// label font) in px at scale 1 (`s` scales them).
fn colour_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, range: Range<f64>, color: &dyn Fn(f64) -> Color, label: &str, s: f64, sizes: (f64, f64, f64, f64)) -> Result<(), PlotError> {
    let px = |v: f64| ((v * s).round() as u32).max(1);
    let (bottom, label_area, tick_font, label_font) = sizes;
    let mut bar = ChartBuilder::on(area)
        .margin_top(px(16.0))
        .margin_bottom(px(bottom))
        .margin_right(px(16.0))
        .y_label_area_size(0)
        .right_y_label_area_size(px(label_area))
        .build_cartesian_2d(0.0..1.0, range.clone())
        .map_err(draw_err)?;
    let steps = 100;
    let span = range.end - range.start;
    bar.draw_series((0..steps).map(|i| {
        let (a, b) = (range.start + span * i as f64 / steps as f64, range.start + span * (i + 1) as f64 / steps as f64);
        Rectangle::new([(0.0, a), (1.0, b)], rgb(color(0.5 * (a + b))).filled())
    }))
    .map_err(draw_err)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(5)
        .y_desc(label)
        .y_label_formatter(&|v: &f64| tick_label(*v, span))
        .label_style(font(px(tick_font)))
        .axis_desc_style(font(px(label_font)))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

/// A scalar field on a regular x–y grid drawn as coloured cells with axes,
/// units, equal aspect, a colour bar and overlay curves (e.g. §7.3 a wire
/// body's wrench-feasible workspace coloured by its tension margin, with
/// the reference path). Values ≥ 0 run over the sequential scale
/// ([`crate::sequential_color`]) from 0 to their maximum; values < 0 are
/// one light red, named by `negative` in the legend; NaN cells stay white.
#[derive(Debug, Clone)]
pub struct FieldMap {
    /// Title above the map.
    pub title: String,
    /// x axis (quantity, unit).
    pub x_label: (String, String),
    /// y axis (quantity, unit).
    pub y_label: (String, String),
    /// Cell-centre x values, increasing and evenly spaced.
    pub xs: Vec<f64>,
    /// Cell-centre y values, increasing and evenly spaced.
    pub ys: Vec<f64>,
    /// Values row by row: `values[iy * xs.len() + ix]`, in `unit`.
    pub values: Vec<f64>,
    /// (quantity, unit) of the values: the colour bar's label.
    pub value_label: (String, String),
    /// Legend name of the cells < 0 (e.g. "infeasible").
    pub negative: String,
    /// Curves over the map: (legend name, x, y), drawn black, then palette colours.
    pub curves: Vec<(String, Vec<f64>, Vec<f64>)>,
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
}

/// Colour of the cells < 0 of a [`FieldMap`].
const FIELD_NEGATIVE: RGBColor = RGBColor(245, 190, 190);

impl FieldMap {
    fn validate(&self) -> Result<f64, PlotError> {
        if self.width == 0 || self.height == 0 {
            return Err(PlotError::InvalidSize(self.width, self.height));
        }
        if self.xs.len() < 2 || self.ys.len() < 2 {
            return Err(PlotError::NoData { plot: self.title.clone() });
        }
        if self.values.len() != self.xs.len() * self.ys.len() {
            return Err(PlotError::LengthMismatch { plot: self.title.clone(), series: "values".into(), x: self.xs.len() * self.ys.len(), y: self.values.len() });
        }
        for (name, x, y) in &self.curves {
            if x.len() != y.len() {
                return Err(PlotError::LengthMismatch { plot: self.title.clone(), series: name.clone(), x: x.len(), y: y.len() });
            }
        }
        let vmax = self.values.iter().copied().filter(|v| v.is_finite()).fold(0.0f64, f64::max);
        Ok(if vmax > 0.0 { vmax } else { 1.0 })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        let vmax = self.validate()?;
        register_font();
        root.fill(&WHITE).map_err(draw_err)?;
        let s = scale(self.height);
        let px = |v: f64| ((v * s).round() as u32).max(1);
        let mut entries = vec![(self.negative.clone(), Swatch::Box(FIELD_NEGATIVE))];
        let curve_color = |k: usize| if k == 0 { BLACK } else { rgb(Color::palette(k - 1)) };
        for (k, (name, _, _)) in self.curves.iter().enumerate() {
            entries.push((name.clone(), Swatch::Line(curve_color(k), LineStyle::Solid, px(3.0))));
        }
        let top = draw_header(root, &self.title, &entries, &axis_label(&self.y_label.0, &self.y_label.1), s)?;
        let titled = root.margin(top, 0, 0, 0);
        let (w, _) = titled.dim_in_pixel();
        let (map_area, bar_area) = titled.split_horizontally(w.saturating_sub(px(190.0)));
        let (nx, ny) = (self.xs.len(), self.ys.len());
        let (dx, dy) = ((self.xs[nx - 1] - self.xs[0]) / (nx - 1) as f64, (self.ys[ny - 1] - self.ys[0]) / (ny - 1) as f64);
        let (xr, yr) = (self.xs[0] - 0.5 * dx..self.xs[nx - 1] + 0.5 * dx, self.ys[0] - 0.5 * dy..self.ys[ny - 1] + 0.5 * dy);
        let (mw, mh) = map_area.dim_in_pixel();
        let (plot_w, plot_h) = (mw as f64 - px(16.0 + 16.0 + 84.0) as f64, mh as f64 - px(16.0 + 16.0 + 56.0) as f64);
        let (xr, yr) = equal_aspect(xr, yr, plot_w.max(1.0), plot_h.max(1.0));
        let mut chart = ChartBuilder::on(&map_area)
            .margin(px(16.0))
            .x_label_area_size(px(56.0))
            .y_label_area_size(px(84.0))
            .build_cartesian_2d(xr.clone(), yr.clone())
            .map_err(draw_err)?;
        let (xs, ys) = (xr.end - xr.start, yr.end - yr.start);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(axis_label(&self.x_label.0, &self.x_label.1))
            .x_label_formatter(&|v: &f64| tick_label(*v, xs))
            .y_label_formatter(&|v: &f64| tick_label(*v, ys))
            .label_style(font(px(20.0)))
            .axis_desc_style(font(px(20.0)))
            .draw()
            .map_err(draw_err)?;
        let cells = (0..ny).flat_map(|iy| (0..nx).map(move |ix| (ix, iy))).filter_map(|(ix, iy)| {
            let v = self.values[iy * nx + ix];
            let fill = if v.is_nan() {
                return None;
            } else if v < 0.0 {
                FIELD_NEGATIVE
            } else {
                rgb(crate::sequential_color((v / vmax) as f32))
            };
            let (x, y) = (self.xs[ix], self.ys[iy]);
            Some(Rectangle::new([(x - 0.5 * dx, y - 0.5 * dy), (x + 0.5 * dx, y + 0.5 * dy)], fill.filled()))
        });
        chart.draw_series(cells).map_err(draw_err)?;
        for (k, (_, x, y)) in self.curves.iter().enumerate() {
            chart.draw_series(LineSeries::new(x.iter().copied().zip(y.iter().copied()), curve_color(k).stroke_width(px(3.0)))).map_err(draw_err)?;
        }
        // Colour bar: 0 (bottom) … vmax (top).
        let label = axis_label(&self.value_label.0, &self.value_label.1);
        colour_bar(&bar_area, 0.0..vmax, &|v| crate::sequential_color((v / vmax) as f32), &label, s, (72.0, 110.0, 18.0, 20.0))
    }

    outputs!("field map");
}

#[cfg(test)]
mod category_tests {
    use super::category_lines;

    #[test]
    fn a_category_name_wider_than_its_slot_breaks_at_its_middle_space() {
        assert_eq!(category_lines("Force", 20, 200.0), vec!["Force"]);
        assert_eq!(category_lines("Resolved acceleration", 20, 150.0), vec!["Resolved", "acceleration"]);
        assert_eq!(category_lines("IK joint PD", 20, 60.0), vec!["IK", "joint PD"]); // a tie goes to the first space
        assert_eq!(category_lines("Unbreakable", 20, 10.0), vec!["Unbreakable"]);
    }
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

#[cfg(test)]
mod layout_tests {
    use super::*;

    #[test]
    fn plot_notation_sets_subscripts_and_keeps_escaped_underscores() {
        let runs = |s: &str| text_runs(s).into_iter().map(|(t, sub)| if sub { format!("[{t}]") } else { t }).collect::<String>();
        assert_eq!(runs("F_n [N]"), "F[n] [N]");
        assert_eq!(runs("‖q̈_sim − q̈_model‖"), "‖q″[sim] − q″[model]‖");
        assert_eq!(runs("w = √det(J_t J_tᵀ)"), "w = √det(J[t] J[t]ᵀ)");
        assert_eq!(runs("q_{ref,1}"), "q[ref,1]");
        assert_eq!(runs("θ_1 + θ_β"), "θ[1] + θ[β]");
        assert_eq!(runs(&literal("force_rms_error")), "force_rms_error");
        assert_eq!(runs("a _ b_ c"), "a _ b_ c");
    }

    #[test]
    fn clipped_runs_stay_in_the_band_and_cut_at_the_crossings() {
        let pts: Vec<(f64, f64)> = (0..=40).map(|i| (i as f64 * 0.1, 3.0 * (i as f64 * 0.3).sin())).collect();
        for log in [false, true] {
            let (pts, lo, hi) = if log { (pts.iter().map(|&(x, y)| (x, 10f64.powf(y))).collect(), 0.1, 100.0) } else { (pts.clone(), -1.0, 2.0) };
            let runs = clip_to_band(&pts, lo, hi, log);
            assert!(runs.len() >= 3, "log {log}: {} runs", runs.len());
            let tol = 1e-9 * hi;
            for r in &runs {
                assert!(r.len() >= 2);
                assert!(r.iter().all(|p| p.1 >= lo - tol && p.1 <= hi + tol), "log {log}: {r:?}");
                // A run that starts or ends off a data point starts or ends on a bound.
                for p in [r[0], r[r.len() - 1]] {
                    let on_data = pts.iter().any(|q| q.0 == p.0 && q.1 == p.1);
                    let on_bound = (p.1 - lo).abs() <= tol || (p.1 - hi).abs() <= tol;
                    assert!(on_data || on_bound, "log {log}: end {p:?} is neither data nor a bound");
                }
            }
            // Every data point inside the band is drawn.
            let inside = pts.iter().filter(|p| p.1 > lo && p.1 < hi).count();
            let drawn = pts.iter().filter(|p| runs.iter().any(|r| r.contains(p))).count();
            assert_eq!(drawn, inside, "log {log}");
        }
        // The crossing of a linear segment: (0, 0) → (1, 4) leaves y ≤ 1 at x = 0.25.
        assert_eq!(clip_to_band(&[(0.0, 0.0), (1.0, 4.0)], -1.0, 1.0, false), vec![vec![(0.0, 0.0), (0.25, 1.0)]]);
    }

    /// A 10 N hold over 1.5 s at 1 ms with a 3-sample 100 N impact spike.
    fn press() -> LinePlot {
        let t: Vec<f64> = (0..1500).map(|i| i as f64 * 1e-3).collect();
        let f: Vec<f64> = (0..1500).map(|i| if (400..403).contains(&i) { 100.0 } else if i > 400 { 10.0 } else { 0.0 }).collect();
        LinePlot::new("press", ("time", "s"), ("F_n", "N")).series(Series::new("F_n", t, f))
    }

    #[test]
    fn a_short_spike_is_left_off_scale_and_reported() {
        let d = press().validate().unwrap();
        assert!(d.y.end > 10.0 && d.y.end < 13.0, "y range {:?} should end just above the 10 N hold", d.y);
        assert_eq!(d.off_scale.len(), 1);
        let o = &d.off_scale[0];
        assert!(o.above && o.y == 100.0 && (o.x - 0.4).abs() < 1e-12, "peak at ({}, {})", o.x, o.y);
        // Off: the whole spike is in range, nothing is reported.
        let d = press().robust_limits(false).validate().unwrap();
        assert!(d.y.end > 100.0 && d.off_scale.is_empty());
        // A large excursion that is not short (10 % of the points) stays in range.
        let t: Vec<f64> = (0..1000).map(|i| i as f64).collect();
        let y: Vec<f64> = (0..1000).map(|i| if i < 100 { 100.0 } else { 1.0 }).collect();
        let d = LinePlot::new("decay", ("t", "s"), ("e", "m")).series(Series::new("e", t, y)).validate().unwrap();
        assert!(d.y.end > 100.0 && d.off_scale.is_empty());
    }

    #[test]
    fn a_log_axis_spans_at_most_eight_decades_below_its_top() {
        let t: Vec<f64> = (0..1000).map(|i| i as f64 * 1e-3).collect();
        // 30 % of the points are "zero" floored to 1e-16, the rest 1e-6 … 1e-3.
        let e: Vec<f64> = (0..1000).map(|i| if i < 300 { 1e-16 } else { 10f64.powf(-6.0 + 3.0 * (i - 300) as f64 / 699.0) }).collect();
        let d = LinePlot::new("err", ("time", "s"), ("e", "m")).error("e", &t, &e, true).validate().unwrap();
        let decades = (d.y.end / d.y.start).log10();
        assert!(decades <= LOG_DECADES + 0.4 && d.y.start > 1e-12, "{:?}: {decades} decades", d.y);
        assert!(d.off_scale.iter().any(|o| !o.above && o.y == 1e-16));
    }

    /// Rows of `img` that hold a pixel of colour `c` (±8 per channel).
    fn rows_with(img: &RgbaImage, c: [u8; 3]) -> Vec<u32> {
        (0..img.height()).filter(|&y| (0..img.width()).any(|x| img.get_pixel(x, y).0[..3].iter().zip(c).all(|(&a, b)| a.abs_diff(b) <= 8))).collect()
    }

    /// Height, px, of the ink (pixels darker than 128) in rows `rows` of `img`.
    fn ink_height(img: &RgbaImage, rows: Range<u32>) -> u32 {
        let inked: Vec<u32> = rows.filter(|&y| (0..img.width()).any(|x| img.get_pixel(x, y).0[..3].iter().all(|&v| v < 128))).collect();
        inked.last().map_or(0, |l| l - inked[0] + 1)
    }

    /// Ink height, px, of the topmost y tick label: the first run of inked
    /// rows left of the y axis (the darkest long column), from the axis top
    /// down (the y range is padded, so the top tick is below it).
    fn tick_digit_height(img: &RgbaImage) -> u32 {
        let dark = |x: u32, y: u32| img.get_pixel(x, y).0[..3].iter().all(|&v| v < 128);
        let axis = (100..400).max_by_key(|&x| (0..img.height()).filter(|&y| dark(x, y)).count()).unwrap();
        let top = (0..img.height()).find(|&y| dark(axis, y)).unwrap();
        let inked = |y: u32| (30..axis - 12).any(|x| dark(x, y));
        let first = (top..img.height()).find(|&y| inked(y)).expect("a tick label");
        (first..img.height()).find(|&y| !inked(y)).unwrap() - first
    }

    #[test]
    fn slide_plots_have_2_percent_text_and_the_legend_above_the_data() {
        // A curve that runs along the top right, where a legend inside the data would sit.
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| t * t).collect();
        let c = Color::rgb8(0x1f, 0x77, 0xb4);
        let img = LinePlot::new("Title Tq", ("time", "s"), ("q_1", "rad")).series(Series::new("q_1 physics", t, y).color(c)).to_image().unwrap();
        assert_eq!((img.width(), img.height()), (1920, 1080));
        let min_text = (0.02 * 1080.0_f64).ceil() as u32;
        let title = ink_height(&img, 0..60);
        assert!(title >= min_text, "title ink {title} px < 2 % of 1080");
        // The first y tick label (digits only: no descenders) in the tick column left of the axis.
        let digit = tick_digit_height(&img);
        assert!(digit >= min_text, "tick digits {digit} px < 2 % of 1080");
        let c8 = [0x1f, 0x77, 0xb4];
        let rows = rows_with(&img, c8);
        // Two groups: the legend's sample line, then the curve; the gap between them is the header.
        let gap = rows.windows(2).find(|w| w[1] > w[0] + 20).expect("legend sample and curve are apart");
        assert!(gap[0] < 150, "legend sample at row {} should be in the header", gap[0]);
    }
}

#[cfg(test)]
mod heat_map_tests {
    use super::*;

    #[test]
    fn each_cell_label_is_printed_inside_its_cell() {
        let img = HeatMap::new("M", vec!["a".into(), "b".into()], vec!["a".into(), "b".into()], vec![vec![1.0, 0.0], vec![0.0, 1.0]], "kg").to_image().unwrap();
        let red = |x: u32, y: u32| {
            let p = img.get_pixel(x, y).0;
            p[0] > 150 && p[1] < 60 && p[2] < 80
        };
        // The top-left cell (+1: full red): its top-left corner, then its extent.
        let (x0, y0) = (0..img.height()).find_map(|y| (0..img.width()).find(|&x| red(x, y)).map(|x| (x, y))).expect("a red cell");
        let x1 = (x0..img.width()).find(|&x| !red(x, y0 + 4)).unwrap();
        let y1 = (y0..img.height()).find(|&y| !red(x0 + 4, y)).unwrap();
        let dark: Vec<(u32, u32)> = (x0..x1).flat_map(|x| (y0..y1).map(move |y| (x, y))).filter(|&(x, y)| img.get_pixel(x, y).0[..3].iter().all(|&v| v < 100)).collect();
        assert!(x1 - x0 > 100 && y1 - y0 > 100, "cell {x0}..{x1} × {y0}..{y1}");
        assert!(dark.len() > 50, "no label drawn inside the cell {x0}..{x1} × {y0}..{y1} ({} dark px)", dark.len());
        // The label is centred in its cell (to 5 % of the cell size).
        let n = dark.len() as f64;
        let (cx, cy) = (dark.iter().map(|p| p.0 as f64).sum::<f64>() / n, dark.iter().map(|p| p.1 as f64).sum::<f64>() / n);
        let (mx, my) = (0.5 * (x0 + x1) as f64, 0.5 * (y0 + y1) as f64);
        assert!((cx - mx).abs() < 0.05 * (x1 - x0) as f64 && (cy - my).abs() < 0.05 * (y1 - y0) as f64, "label centre ({cx:.0}, {cy:.0}) vs cell centre ({mx:.0}, {my:.0})");
    }
}

#[cfg(test)]
mod svg_tests {
    use super::*;

    /// SVG viewers drop the leading spaces of a `<text>` element, so a run
    /// after a subscript (`F_n force` → "F", "n", " force") must not start
    /// with a space: it starts one space's width further right instead.
    #[test]
    fn no_svg_text_element_starts_with_a_space() {
        let t: Vec<f64> = (0..10).map(f64::from).collect();
        let svg = LinePlot::new("F_n over time", ("time", "s"), ("F_n", "N")).series(Series::new("F_n force", t.clone(), t)).to_svg().unwrap();
        let texts: Vec<&str> = svg.split("<text").skip(1).map(|e| e.split_once('>').unwrap().1.split("</text>").next().unwrap().trim_matches('\n')).collect();
        assert!(texts.contains(&"force"), "the run after the subscript is drawn: {texts:?}");
        assert!(texts.iter().all(|t| !t.starts_with(' ')), "a text element starts with a space: {texts:?}");
    }
}
