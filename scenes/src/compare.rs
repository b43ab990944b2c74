//! `mechlab compare`: one scene, several controllers (and gain sets), one
//! fair table — a sweep ([`crate::sweep`]) whose first axis is the
//! controller. Each controller spec is `law` or `law{key = value, …}`: the
//! law of `[controller] kind` and keys merged over the scene's
//! `[controller.<law>]` gain table (`impedance{kp = [2000.0]}`), so one law
//! can be listed with several gain sets. Every point is a full run of the
//! scene (log, summary, checks, frames) in `<out>/<scene>-compare/p<iii>/`,
//! in any scene kind whose `[controller]` names a law; further `--set` axes
//! make a grid (controllers × frictions, say). Beside the sweep's
//! `table.{csv,json,md}`, `plots/` (a bar chart per metric) and
//! `results.json` (verdicts, the exit status), the comparison overlays each
//! point's `log.csv` over time (`plots/overlay_<signal>.{png,svg}`:
//! [`overlays`]) and tiles [`STRIP_FRAMES`] of its frames into
//! `strip_<point>.png`. A position-only law (no force feedback, no
//! stiffness set-point: `ik_joint_pd`, `resolved_acceleration`) holds the
//! touching point and cannot produce the target force: its
//! `contact.force_capable` column reads 0.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use renders::image::{imageops, Rgba, RgbaImage};
use toml::{Table, Value as Toml};

use crate::error::SceneError;
use crate::output::io_err;
use crate::sweep::{Axis, Row, Sweep};

/// Frames per strip.
pub const STRIP_FRAMES: usize = 4;

/// The figures tabulated for a contact scene (paths into `summary.json`):
/// normal-force RMS and steady error, overshoot, 2 % settling time,
/// tangential RMS/max, impact peak, time out of contact after first contact,
/// effort ∫τᵀτ dt, abnormal stops, force-capable (1/0).
pub const CONTACT_METRICS: [&str; 11] = [
    "contact.force_rms_error",
    "contact.force_steady_error",
    "contact.force_overshoot",
    "contact.settling_time",
    "contact.tangential_rms",
    "contact.tangential_max",
    "contact.impact_peak",
    "contact.time_out_of_contact",
    "contact.effort",
    "contact.abnormal_stops",
    "contact.force_capable",
];

/// The controller axis of `specs` (`law` or `law{key = value, …}`): each
/// value is the `[controller]` table edit `{kind = law, <law> = {…}}`,
/// labelled by its spec. Refuses an empty list, a malformed gain table and
/// a spec listed twice; the laws themselves are checked when each point's
/// scene is validated (the message lists the laws the scene kind takes).
pub fn controller_axis(specs: &[String]) -> Result<Axis, String> {
    if specs.is_empty() {
        return Err(format!("--controllers: name one or more laws; available: {}", crate::controllers::names_for(false).join(", ")));
    }
    let (mut values, mut labels) = (Vec::new(), Vec::new());
    for spec in specs {
        let spec = spec.trim();
        let (law, gains) = match spec.split_once('{') {
            Some((law, rest)) => {
                let body = rest.strip_suffix('}').ok_or_else(|| format!("--controllers `{spec}`: a gain set is `law{{key = value, …}}`, closed by `}}`"))?;
                let t: Table = toml::from_str(&format!("g = {{{body}}}"))
                    .map_err(|e| format!("--controllers `{spec}`: the gain set is not a TOML inline table: {}", e.message()))?;
                (law.trim(), t["g"].as_table().cloned())
            }
            None => (spec, None),
        };
        if law.is_empty() || !law.chars().all(|c| c.is_ascii_lowercase() || c == '_') {
            return Err(format!("--controllers `{spec}`: `{law}` is not a law name such as impedance"));
        }
        if labels.contains(&spec.to_string()) {
            return Err(format!("--controllers `{spec}`: listed twice"));
        }
        let mut edit = Table::new();
        edit.insert("kind".into(), Toml::String(law.into()));
        if let Some(g) = gains {
            edit.insert(law.into(), Toml::Table(g));
        }
        values.push(Toml::Table(edit));
        labels.push(spec.to_string());
    }
    Ok(Axis { path: "controller".into(), values, labels })
}

/// The comparison of scene file `path`: the controller axis of `specs`
/// first, then the scene's `[sweep]` axes and `set`. `metrics` empty: the
/// [`CONTACT_METRICS`] for a contact scene (one with a `[task]` that is not
/// a §8 hand path), else the sweep's default (every check).
pub fn sweep(path: &Path, specs: &[String], set: &[Axis], metrics: &[String]) -> Result<Sweep, SceneError> {
    let axis = controller_axis(specs).map_err(|rule| SceneError::invalid(path, "--controllers", specs.join(","), rule))?;
    if set.iter().any(|a| a.path == "controller" || a.path == "controller.kind") {
        return Err(SceneError::invalid(path, "--set", "controller", "compare sets the controller from --controllers; --set its gains as controller.<law>.<key>"));
    }
    let mut sw = Sweep::load(path, &[std::slice::from_ref(&axis), set].concat(), metrics)?;
    if !sw.base.contains_key("controller") {
        return Err(SceneError::invalid(
            path,
            "controller",
            "(none)",
            "compare varies `[controller] kind`, which serial-arm scenes and the §7 scenes have (`scenes::chapter7::laws`); this scene names no law: add `[controller] kind`, or vary its gains with `mechlab sweep --set controller.<law>.<key>=…`",
        ));
    }
    let at = sw.axes.iter().position(|a| a.path == "controller").expect("just added");
    let c = sw.axes.remove(at);
    sw.axes.insert(0, c);
    if sw.metrics.is_empty() && is_contact(&sw.base) {
        sw.metrics = CONTACT_METRICS.iter().map(|m| m.to_string()).collect();
    }
    Ok(sw)
}

/// A §9 contact scene of a serial arm: `[mechanism] kind = "serial"` with
/// a `[task]` of kind press, slide or guarded (the 3-RRR's press has its
/// own figures, compared as checks).
fn is_contact(doc: &Table) -> bool {
    let serial = doc.get("mechanism").and_then(|m| m.get("kind")).and_then(Toml::as_str) == Some("serial");
    let kind = doc.get("task").and_then(|t| t.get("kind")).and_then(Toml::as_str);
    serial && matches!(kind, Some("press" | "slide" | "guarded"))
}

/// One signal overlaid across the points: its name, y label and unit, and
/// how it is read from a log's header and row.
struct Signal {
    file: &'static str,
    quantity: &'static str,
    unit: &'static str,
    /// Column indices it needs, from the header; `None`: this log lacks it.
    columns: fn(&[String]) -> Option<Vec<usize>>,
    /// The value from those columns of one row.
    value: fn(&[f64]) -> f64,
}

fn col(header: &[String], name: &str) -> Option<usize> {
    header.iter().position(|h| h == name)
}

/// Every `q_i` with its `q_ref_i`, in pairs.
fn joint_pairs(header: &[String]) -> Option<Vec<usize>> {
    let mut out = Vec::new();
    for i in 1.. {
        match (col(header, &format!("q_{i}")), col(header, &format!("q_ref_{i}"))) {
            (Some(a), Some(b)) => out.extend([a, b]),
            _ => break,
        }
    }
    (!out.is_empty()).then_some(out)
}

/// The signals compared over time, each drawn for the logs that have it:
/// normal force F_n and tangential error (contact), joint tracking error
/// max_i |q_ref,i − q_i| (joint space), hand error (§8 paths) and the
/// planar body's distance from its reference (3-RRR plate, wire body).
const SIGNALS: [Signal; 5] = [
    Signal { file: "normal_force", quantity: "F_n", unit: "N", columns: |h| col(h, "f_n").map(|c| vec![c]), value: |v| v[0] },
    Signal { file: "tangential_error", quantity: "tangential error", unit: "m", columns: |h| col(h, "tangential_error").map(|c| vec![c]), value: |v| v[0] },
    Signal {
        file: "tracking_error",
        quantity: "joint tracking error max_i |q_{ref,i} − q_i|",
        unit: "rad",
        columns: joint_pairs,
        value: |v| v.chunks(2).fold(0.0, |m, p| m.max((p[1] - p[0]).abs())),
    },
    Signal { file: "hand_error", quantity: "hand error", unit: "m", columns: |h| col(h, "hand_error").map(|c| vec![c]), value: |v| v[0] },
    Signal {
        file: "body_error",
        quantity: "distance from the reference",
        unit: "m",
        columns: |h| Some(vec![col(h, "x")?, col(h, "y")?, col(h, "x_ref")?, col(h, "y_ref")?]),
        value: |v| (v[0] - v[2]).hypot(v[1] - v[3]),
    },
];

/// A plotted time series: (t \[s\], value).
type TimeSeries = (Vec<f64>, Vec<f64>);

/// The header and the rows of the `log.csv` at `path` (a field that is not
/// a number reads NaN).
fn read_log(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), SceneError> {
    let bad = |e: csv::Error| SceneError::Parse { path: path.to_path_buf(), message: e.to_string() };
    let mut r = csv::Reader::from_path(path).map_err(bad)?;
    let header: Vec<String> = r.headers().map_err(bad)?.iter().map(String::from).collect();
    let mut rows = Vec::new();
    for rec in r.records() {
        rows.push(rec.map_err(bad)?.iter().map(|f| f.parse().unwrap_or(f64::NAN)).collect());
    }
    Ok((header, rows))
}

/// `s` over time from a log's `header` and `rows` (every k-th row, at most
/// ~4000 points; rows where it is not finite are skipped); `None` when the
/// log lacks its columns.
fn series(s: &Signal, header: &[String], rows: &[Vec<f64>]) -> Option<TimeSeries> {
    let c = (s.columns)(header)?;
    let stride = rows.len().div_ceil(4000).max(1);
    let (mut t, mut y) = (Vec::new(), Vec::new());
    let mut vals = vec![0.0; c.len()];
    for (k, row) in rows.iter().enumerate() {
        if k % stride != 0 && k + 1 != rows.len() {
            continue;
        }
        for (v, &i) in vals.iter_mut().zip(&c) {
            *v = row[i];
        }
        let x = (s.value)(&vals);
        if x.is_finite() && row[0].is_finite() {
            t.push(row[0]);
            y.push(x);
        }
    }
    (!t.is_empty()).then_some((t, y))
}

/// The reference F_d drawn under the normal forces.
const FORCE_REFERENCE: Signal =
    Signal { file: "", quantity: "F_d", unit: "N", columns: |h| col(h, "f_n_ref").map(|c| vec![c]), value: |v| v[0] };

/// `dir/plots/overlay_<signal>.{png,svg}`: for each of [`SIGNALS`] that the
/// points' logs have, one curve per point (named by [`crate::sweep::point_legend`])
/// over time; F_n also draws the first point's reference F_d dotted. Points
/// without a log (an error) are left out. Returns the files written.
pub fn overlays(dir: &Path, title: &str, axes: &[Axis], rows: &[Row]) -> Result<Vec<PathBuf>, SceneError> {
    use renders::plot::{LinePlot, Series};
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).map_err(io_err(&plots))?;
    let mut logs = Vec::new();
    for r in rows {
        let log = dir.join(&r.point).join("log.csv");
        if log.is_file() {
            logs.push((r, read_log(&log)?));
        }
    }
    let mut written = Vec::new();
    for s in &SIGNALS {
        let mut plot = LinePlot::new(format!("{title} — {} by controller", s.quantity), ("time", "s"), (s.quantity, s.unit));
        let mut any = false;
        for (i, (r, (header, data))) in logs.iter().enumerate() {
            let Some((t, y)) = series(s, header, data) else { continue };
            let color = crate::contact::RUN_COLORS[i % crate::contact::RUN_COLORS.len()];
            plot = plot.series(Series::new(crate::sweep::point_legend(axes, &r.labels), t, y).color(color));
            any = true;
        }
        if !any {
            continue;
        }
        if s.file == "normal_force" {
            if let Some((t, y)) = logs.first().and_then(|(_, (h, d))| series(&FORCE_REFERENCE, h, d)) {
                plot = plot.series(Series::new("F_d (reference)", t, y).color(renders::Color::rgb8(51, 51, 51)).dotted());
            }
        }
        for ext in ["png", "svg"] {
            let p = plots.join(format!("overlay_{}.{ext}", s.file));
            plot.save(&p).map_err(|source| SceneError::Plot { scene: title.into(), plot: format!("overlay_{}.{ext}", s.file), source })?;
            written.push(p);
        }
    }
    Ok(written)
}

/// `dir/strip_<point>.png` for each point with frames: [`STRIP_FRAMES`]
/// of its frames (first and last included, evenly spaced) side by side.
pub fn strips(dir: &Path, rows: &[Row]) -> Result<Vec<PathBuf>, SceneError> {
    let mut written = Vec::new();
    for r in rows {
        let frames = crate::output::frame_files(&dir.join(&r.point).join("frames"));
        if frames.is_empty() {
            continue;
        }
        let pick: Vec<&PathBuf> = (0..STRIP_FRAMES).map(|k| &frames[k * (frames.len() - 1) / (STRIP_FRAMES - 1)]).collect();
        let mut tiles = Vec::new();
        for p in pick {
            let img = renders::image::open(p).map_err(|e| SceneError::Parse { path: p.clone(), message: e.to_string() })?;
            tiles.push(img.to_rgba8());
        }
        let (w, h) = (tiles[0].width(), tiles[0].height());
        let strip = tile_grid(&[tiles], w, h);
        let p = dir.join(format!("strip_{}.png", r.point));
        renders::save_png_atomic(&strip, &p).map_err(|source| SceneError::Render { scene: r.point.clone(), source })?;
        written.push(p);
    }
    Ok(written)
}

/// A white image of `rows` of `w`×`h` tiles side by side (row r, column k at
/// (k w, r h) px; short rows leave white space): the frame strips of
/// `compare` (one row) and of the §8 redundancy scenes (a row per variant).
pub fn tile_grid(rows: &[Vec<RgbaImage>], w: u32, h: u32) -> RgbaImage {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0).max(1) as u32;
    let mut grid = RgbaImage::from_pixel(w * cols, h * rows.len().max(1) as u32, Rgba([255, 255, 255, 255]));
    for (r, row) in rows.iter().enumerate() {
        for (k, tile) in row.iter().enumerate() {
            imageops::replace(&mut grid, tile, (k as u32 * w) as i64, (r as u32 * h) as i64);
        }
    }
    grid
}

/// A Markdown table: the header row `columns`, the separator, one line per
/// entry of `rows` (cells as given).
pub fn markdown_table(columns: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "| {} |", columns.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(columns.len()));
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}
