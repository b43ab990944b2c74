//! Parameter sweeps: a grid of edits to one scene file, each point a full
//! run with its own folder, one table (CSV, JSON, Markdown) with a row per
//! point and the chosen metrics, and one overlaid plot per metric.
//!
//! An axis is a dotted path into the scene's TOML and its values, from
//! `mechlab sweep SCENE --set task.force=8,10,12` or from a `[sweep]` table
//! in the scene file (`"task.force" = [8.0, 10.0, 12.0]`, optional
//! `metrics = [..]`). A listed set of points instead of (or times) a grid:
//! `points = [{ "task.force" = 8.0, "environment.wall.friction" = 0.2 }, …]`
//! in `[sweep]` or `--point 'task.force=8;environment.wall.friction=0.2'`,
//! one axis ([`POINTS`]) whose values are edits made together. A path segment is a key; in an array of tables it is
//! an index (`environment.box.0.friction`) or the `name` of an element
//! (`environment.wall.friction` edits the box named `wall`). Each edit is
//! applied to the TOML before parsing, so the scene's own validation
//! checks every point. Points are the cartesian grid, first axis slowest;
//! point i runs as scene `p<iii>` into `<out>/<scene>-sweep/p<iii>/`.

use std::path::{Path, PathBuf};

use serde::Serialize;
use serde_json::Value;
use toml::{Table, Value as Toml};

use crate::catalog::AnyScene;
use crate::error::SceneError;
use crate::output::{io_err, write_atomic};
use crate::results::{SceneOutcome, Verdict};

/// One swept parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted path into the scene TOML, e.g. `controller.force.kf`.
    pub path: String,
    /// The values, in order.
    pub values: Vec<Toml>,
    /// How each value is written in tables and legends (empty: the value's
    /// own text; `mechlab compare` names its controller points by their spec).
    pub labels: Vec<String>,
}

/// The path of the axis of listed points (`[sweep] points`, `--point`):
/// each value is a table of `"dotted.path" = value` edits made together.
pub const POINTS: &str = "points";

impl Axis {
    /// Parses `path=v1,v2,…` (`--set`); each value is a TOML value
    /// (`100`, `0.5`, `"x"`, `[1.0, 2.0]`, `true`), split at top-level commas.
    pub fn parse_set(s: &str) -> Result<Axis, String> {
        let (path, list) = s.split_once('=').ok_or_else(|| format!("--set `{s}`: write PATH=V1,V2,…"))?;
        let path = path.trim();
        if path.is_empty() || path.split('.').any(str::is_empty) {
            return Err(format!("--set `{s}`: `{path}` is not a dotted path such as task.force"));
        }
        let mut values = Vec::new();
        for part in split_top_level(list) {
            values.push(parse_value(part.trim()).map_err(|e| format!("--set {path}: `{}`: {e}", part.trim()))?);
        }
        if values.is_empty() {
            return Err(format!("--set `{s}`: give at least one value"));
        }
        Ok(Axis { path: path.to_string(), values, labels: Vec::new() })
    }

    /// The axis of listed points from `--point` texts, each
    /// `PATH=V;PATH=V…` (values as in [`Axis::parse_set`]).
    pub fn parse_points(points: &[String]) -> Result<Axis, String> {
        let mut values = Vec::new();
        for p in points {
            let mut t = Table::new();
            for edit in p.split(';').map(str::trim).filter(|e| !e.is_empty()) {
                let a = Axis::parse_set(edit).map_err(|e| format!("--point `{p}`: {e}"))?;
                match <[Toml; 1]>::try_from(a.values) {
                    Ok([v]) => t.insert(a.path, v),
                    Err(_) => return Err(format!("--point `{p}`: `{edit}` gives several values; a point sets one value per path (PATH=V;PATH=V)")),
                };
            }
            if t.is_empty() {
                return Err(format!("--point `{p}`: write PATH=V;PATH=V…"));
            }
            values.push(Toml::Table(t));
        }
        Ok(Axis { path: POINTS.into(), values, labels: Vec::new() })
    }

    /// How value `i` is written in tables and legends (a listed point:
    /// `task.force = 8, environment.wall.friction = 0.2`).
    pub fn label(&self, i: usize) -> String {
        if let Some(l) = self.labels.get(i) {
            return l.clone();
        }
        match (&self.values[i], self.path == POINTS) {
            (Toml::Table(t), true) => t.iter().map(|(k, v)| format!("{k} = {}", cell(v))).collect::<Vec<_>>().join(", "),
            (v, _) => cell(v),
        }
    }
}

/// Splits at commas outside `[..]`, `{..}` and quotes (empty parts dropped):
/// `--set` value lists and `compare --controllers` specs.
pub fn split_top_level(s: &str) -> Vec<&str> {
    let (mut depth, mut quoted, mut start, mut out) = (0i32, false, 0usize, Vec::new());
    for (i, c) in s.char_indices() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                out.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&s[start..]);
    out.into_iter().filter(|p| !p.trim().is_empty()).collect()
}

/// One TOML value from its text.
fn parse_value(text: &str) -> Result<Toml, String> {
    let t: Table = toml::from_str(&format!("v = {text}")).map_err(|e| e.message().to_string())?;
    Ok(t["v"].clone())
}

/// A sweep: the base scene text and its axes.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The scene file.
    pub path: PathBuf,
    /// The scene as a TOML table, without its `[sweep]` table.
    pub base: Table,
    /// Axes, in grid order (first slowest).
    pub axes: Vec<Axis>,
    /// Figures to tabulate and plot (dotted paths into `summary.json`,
    /// e.g. `contact.force_rms_error`, or check names); empty: every check.
    pub metrics: Vec<String>,
}

impl Sweep {
    /// Reads `path`; its `[sweep]` table (if any) gives axes and metrics,
    /// then `set` axes are added (a `set` axis replaces a file axis of the same path).
    pub fn load(path: &Path, set: &[Axis], metrics: &[String]) -> Result<Sweep, SceneError> {
        let text = crate::error::read_text(path)?;
        let mut base: Table = crate::error::parse_toml(&text, path)?;
        let mut axes = Vec::new();
        let mut file_metrics = Vec::new();
        if let Some(sweep) = base.remove("sweep") {
            let Toml::Table(t) = sweep else {
                return Err(SceneError::invalid(path, "sweep", sweep, "must be a table of \"dotted.path\" = [values]"));
            };
            for (k, v) in t {
                match (k.as_str(), v) {
                    (POINTS, Toml::Array(list)) if !list.is_empty() => {
                        for (i, p) in list.iter().enumerate() {
                            if p.as_table().is_none_or(|t| t.is_empty()) {
                                return Err(SceneError::invalid(path, &format!("sweep.points[{i}]"), p, "must be a table of \"dotted.path\" = value edits"));
                            }
                        }
                        axes.push(Axis { path: k, values: list, labels: Vec::new() });
                    }
                    ("metrics", Toml::Array(a)) => {
                        for m in a {
                            match m {
                                Toml::String(s) => file_metrics.push(s),
                                other => return Err(SceneError::invalid(path, "sweep.metrics", other, "must be a list of strings")),
                            }
                        }
                    }
                    (_, Toml::Array(values)) if !values.is_empty() => axes.push(Axis { path: k, values, labels: Vec::new() }),
                    (_, v) => {
                        return Err(SceneError::invalid(path, &format!("sweep.\"{k}\""), v, "must be a non-empty list of values"));
                    }
                }
            }
        }
        for a in set {
            axes.retain(|x| x.path != a.path);
            axes.push(a.clone());
        }
        if axes.is_empty() {
            return Err(SceneError::invalid(path, "sweep", "(none)", "give axes with --set PATH=V1,V2, listed points with --point PATH=V;PATH=V, or a [sweep] table"));
        }
        let metrics = if metrics.is_empty() { file_metrics } else { metrics.to_vec() };
        Ok(Sweep { path: path.to_path_buf(), base, axes, metrics })
    }

    /// Hash of the base scene, the axes and the mechlab version.
    pub fn fingerprint(&self) -> String {
        let text = format!("{}\n{:?}\n{}", toml::to_string(&self.base).unwrap_or_default(), self.axes, env!("CARGO_PKG_VERSION"));
        crate::results::fnv1a64(text.as_bytes())
    }

    /// Name of the base scene.
    pub fn name(&self) -> String {
        self.base.get("name").and_then(Toml::as_str).unwrap_or("scene").to_string()
    }

    /// Title of the base scene ([`crate::draw::title_of`]).
    pub fn title(&self) -> String {
        crate::draw::title_of(&self.name(), &self.base.get("title").and_then(Toml::as_str).map(String::from))
    }

    /// The grid: one list of values (one per axis) per point, first axis slowest.
    pub fn points(&self) -> Vec<Vec<Toml>> {
        let mut pts: Vec<Vec<Toml>> = vec![Vec::new()];
        for a in &self.axes {
            pts = pts.into_iter().flat_map(|p| a.values.iter().map(move |v| [p.clone(), vec![v.clone()]].concat())).collect();
        }
        pts
    }

    /// Point `i` as a scene: the edits applied, named `p<iii>`, parsed and
    /// validated like any scene file (errors name the path and the point).
    pub fn scene(&self, i: usize, values: &[Toml]) -> Result<AnyScene, SceneError> {
        let mut doc = self.base.clone();
        for (a, v) in self.axes.iter().zip(values) {
            match (a.path.as_str(), v) {
                (POINTS, Toml::Table(edits)) => {
                    for (p, x) in edits {
                        set_path(&mut doc, p, x.clone()).map_err(|rule| SceneError::invalid(&self.path, p, x, rule))?;
                    }
                }
                _ => set_path(&mut doc, &a.path, v.clone()).map_err(|rule| SceneError::invalid(&self.path, &a.path, v, rule))?,
            }
        }
        doc.insert("name".into(), Toml::String(point_name(i)));
        let text = toml::to_string(&doc).expect("a TOML table serialises");
        AnyScene::parse(&text, &self.path)
    }
}

/// The labels ([`Axis::label`]) of grid point `i` (first axis slowest).
pub fn grid_labels(axes: &[Axis], i: usize) -> Vec<String> {
    let mut rest = i;
    let mut out = vec![String::new(); axes.len()];
    for (j, a) in axes.iter().enumerate().rev() {
        out[j] = a.label(rest % a.values.len());
        rest /= a.values.len();
    }
    out
}

/// `p000`, `p001`, …
pub fn point_name(i: usize) -> String {
    format!("p{i:03}")
}

/// Sets the dotted `path` in `doc` to `value` (see the module doc).
fn set_path(doc: &mut Table, path: &str, value: Toml) -> Result<(), String> {
    let segs: Vec<&str> = path.split('.').collect();
    fn walk(v: &mut Toml, segs: &[&str], value: Toml) -> Result<(), String> {
        let (first, rest) = segs.split_first().expect("non-empty path");
        match v {
            Toml::Table(t) => {
                if rest.is_empty() {
                    match (t.get_mut(*first), value) {
                        // A table sets the keys it names and keeps the others.
                        (Some(Toml::Table(old)), Toml::Table(new)) => merge(old, new),
                        (_, value) => {
                            t.insert(first.to_string(), value);
                        }
                    }
                    return Ok(());
                }
                if let Some(child) = t.get_mut(*first) {
                    return walk(child, rest, value);
                }
                // `environment.wall`: the element named `wall` of an array of tables.
                for (_, child) in t.iter_mut() {
                    if let Toml::Array(a) = child {
                        if let Some(e) = a.iter_mut().find(|e| e.get("name").and_then(Toml::as_str) == Some(first)) {
                            return walk(e, rest, value);
                        }
                    }
                }
                let mut fresh = Toml::Table(Table::new());
                walk(&mut fresh, rest, value)?;
                t.insert(first.to_string(), fresh);
                Ok(())
            }
            Toml::Array(a) => {
                if let Ok(i) = first.parse::<usize>() {
                    let n = a.len();
                    let e = a.get_mut(i).ok_or_else(|| format!("index {i} is past the {n} entries"))?;
                    if rest.is_empty() {
                        *e = value;
                        return Ok(());
                    }
                    return walk(e, rest, value);
                }
                if let Some(e) = a.iter_mut().find(|e| e.get("name").and_then(Toml::as_str) == Some(first)) {
                    return if rest.is_empty() { Err(format!("`{first}` names a table; add the key to set")) } else { walk(e, rest, value) };
                }
                // `environment.box.friction`: every element of the array of tables.
                if a.iter().all(Toml::is_table) && !a.is_empty() {
                    for e in a.iter_mut() {
                        walk(e, segs, value.clone())?;
                    }
                    return Ok(());
                }
                Err(format!("`{first}` is neither an index nor the name of an element"))
            }
            other => Err(format!("`{first}` is inside `{other}`, which is not a table")),
        }
    }
    let mut root = Toml::Table(std::mem::take(doc));
    let r = walk(&mut root, &segs, value);
    if let Toml::Table(t) = root {
        *doc = t;
    }
    r
}

/// Merges `new` into `old`: tables key by key (recursively), any other value replaced.
fn merge(old: &mut Table, new: Table) {
    for (k, v) in new {
        match (old.get_mut(&k), v) {
            (Some(Toml::Table(o)), Toml::Table(n)) => merge(o, n),
            (_, v) => {
                old.insert(k, v);
            }
        }
    }
}

/// One row of the sweep table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Point name (`p007`), also its folder.
    pub point: String,
    /// The axis values of the point, by axis path.
    pub values: Vec<(String, Toml)>,
    /// The axis values as written in the table ([`Axis::label`]).
    pub labels: Vec<String>,
    /// pass / fail / error.
    pub verdict: Verdict,
    /// The metrics (in the sweep's order); `None` when absent or not finite.
    pub metrics: Vec<(String, Option<f64>)>,
}

/// The figure `metric` of a summary: a dotted path into `summary.json`
/// (`contact.force_rms_error`, `metrics.residual_rms`; a flag such as
/// `contact.force_capable` reads 1 or 0) or a check name.
pub fn metric(summary: &Value, metric: &str) -> Option<f64> {
    let as_number = |v: &Value| v.as_f64().or_else(|| v.as_bool().map(|b| f64::from(u8::from(b))));
    let by_path = metric.split('.').try_fold(summary, |v, k| v.get(k)).and_then(as_number);
    by_path.or_else(|| {
        summary["checks"].as_array()?.iter().find(|c| c["name"] == metric).and_then(|c| c["value"].as_f64())
    })
}

/// The table rows from the outcomes of a sweep run into `dir`: each row's
/// metrics read back from its point's `summary.json`.
pub fn rows(sweep: &Sweep, points: &[Vec<Toml>], outcomes: &[SceneOutcome], dir: &Path) -> Result<(Vec<String>, Vec<Row>), SceneError> {
    let mut metrics = sweep.metrics.clone();
    let mut out = Vec::new();
    for (i, values) in points.iter().enumerate() {
        let name = point_name(i);
        let o = outcomes.iter().find(|o| o.name == name);
        let summary: Option<Value> = match o.and_then(|o| o.out_dir.as_ref()) {
            Some(d) => {
                let p = dir.join(d).join("summary.json");
                let text = crate::error::read_text(&p)?;
                Some(serde_json::from_str(&text).map_err(|e| SceneError::Parse { path: p, message: e.to_string() })?)
            }
            None => None,
        };
        if metrics.is_empty() {
            if let Some(s) = &summary {
                metrics = s["checks"].as_array().into_iter().flatten().filter_map(|c| c["name"].as_str().map(String::from)).collect();
            }
        }
        out.push((name, values.clone(), o.map_or(Verdict::Error, |o| o.verdict), summary));
    }
    let rows = out
        .into_iter()
        .enumerate()
        .map(|(i, (point, values, verdict, summary))| Row {
            point,
            labels: grid_labels(&sweep.axes, i),
            values: sweep.axes.iter().map(|a| a.path.clone()).zip(values).collect(),
            verdict,
            metrics: metrics
                .iter()
                .map(|m| (m.clone(), summary.as_ref().and_then(|s| metric(s, m)).filter(|x| x.is_finite())))
                .collect(),
        })
        .collect();
    Ok((metrics, rows))
}

fn cell(v: &Toml) -> String {
    match v {
        Toml::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn num(x: Option<f64>) -> String {
    x.map_or(String::new(), |x| format!("{x}"))
}

/// A figure as `table.md` shows it: a whole number as it is, else 4
/// significant digits (`0.4336`, `1.850e-4`); the CSV and JSON tables keep full precision.
fn short(x: Option<f64>) -> String {
    match x {
        None => "—".into(),
        Some(x) if x.fract() == 0.0 && x.abs() < 1e9 => format!("{}", x + 0.0),
        Some(x) if (1e-3..1e4).contains(&x.abs()) => {
            let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
            format!("{x:.digits$}")
        }
        Some(x) => format!("{x:.3e}"),
    }
}

/// Writes `table.csv`, `table.json` and `table.md` into `dir`.
pub fn write_table(dir: &Path, axes: &[Axis], metrics: &[String], rows: &[Row]) -> Result<(), SceneError> {
    let verdict = |v: Verdict| match v {
        Verdict::Pass => "pass",
        Verdict::Fail => "fail",
        Verdict::Error => "error",
    };
    let quote = |s: &str| if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() };
    let header: Vec<String> = ["point".to_string()]
        .into_iter()
        .chain(axes.iter().map(|a| a.path.clone()))
        .chain(["verdict".to_string()])
        .chain(metrics.iter().cloned())
        .collect();
    let mut csv = header.iter().map(|h| quote(h)).collect::<Vec<_>>().join(",") + "\n";
    let mut md = format!("| {} |\n|{}\n", header.join(" | "), "---|".repeat(header.len()));
    let mut json = Vec::new();
    for r in rows {
        let mut cells = vec![r.point.clone()];
        cells.extend(r.labels.iter().cloned());
        cells.push(verdict(r.verdict).to_string());
        let axis_cells = cells.len();
        cells.extend(r.metrics.iter().map(|(_, x)| num(*x)));
        csv.push_str(&(cells.iter().map(|c| quote(c)).collect::<Vec<_>>().join(",") + "\n"));
        let md_cells: Vec<String> = cells[..axis_cells].iter().cloned().chain(r.metrics.iter().map(|(_, x)| short(*x))).collect();
        md.push_str(&format!("| {} |\n", md_cells.join(" | ")));
        let mut obj = serde_json::Map::new();
        obj.insert("point".into(), r.point.clone().into());
        let vals: serde_json::Map<String, Value> =
            r.values.iter().map(|(k, v)| (k.clone(), serde_json::to_value(v).expect("TOML value as JSON"))).collect();
        obj.insert("values".into(), vals.into());
        obj.insert("verdict".into(), verdict(r.verdict).into());
        let ms: serde_json::Map<String, Value> = r.metrics.iter().map(|(k, x)| (k.clone(), serde_json::json!(x))).collect();
        obj.insert("metrics".into(), ms.into());
        json.push(Value::Object(obj));
    }
    write_atomic(&dir.join("table.csv"), csv.as_bytes())?;
    write_atomic(&dir.join("table.md"), md.as_bytes())?;
    let j = serde_json::to_string_pretty(&json).expect("table serialises");
    write_atomic(&dir.join("table.json"), format!("{j}\n").as_bytes())
}

/// One plot per metric in `dir/plots/`: the metric against the first
/// numeric axis, one overlaid series per combination of the other axes.
/// `name` names the sweep in errors, `title` heads each plot.
pub fn write_plots(dir: &Path, name: &str, title: &str, axes: &[Axis], metrics: &[String], rows: &[Row]) -> Result<usize, SceneError> {
    let Some(xi) = axes.iter().position(|a| a.values.iter().all(|v| v.as_float().or(v.as_integer().map(|i| i as f64)).is_some())) else {
        return write_bars(dir, name, title, axes, metrics, rows);
    };
    let as_f = |v: &Toml| v.as_float().or(v.as_integer().map(|i| i as f64)).expect("numeric axis");
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).map_err(io_err(&plots))?;
    let mut written = 0;
    for (mi, m) in metrics.iter().enumerate() {
        // Group rows by the values of the other axes (in first-seen order).
        let mut groups: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
        for r in rows {
            let key: Vec<String> =
                r.values.iter().zip(&r.labels).enumerate().filter(|(j, _)| *j != xi).map(|(_, ((k, _), l))| format!("{k} = {l}")).collect();
            let key = if key.is_empty() { m.clone() } else { key.join(", ") };
            let Some(y) = r.metrics[mi].1 else { continue };
            match groups.iter_mut().find(|g| g.0 == key) {
                Some(g) => {
                    g.1.push(as_f(&r.values[xi].1));
                    g.2.push(y);
                }
                None => groups.push((key, vec![as_f(&r.values[xi].1)], vec![y])),
            }
        }
        if groups.is_empty() {
            continue;
        }
        let unit = crate::units::of_metric(m);
        // Metric and axis paths are ids: their underscores are literal.
        let lit = renders::plot::literal;
        let label = metric_label(m);
        let mut plot = renders::plot::LinePlot::new(format!("{title} — {label} over {}", lit(&axes[xi].path)), (&lit(&axes[xi].path), ""), (&label, unit));
        for (key, x, y) in groups {
            plot = plot.series(renders::plot::Series::new(lit(&key), x, y));
        }
        let file = m.replace(['[', ']', '.', '/'], "_");
        for ext in ["png", "svg"] {
            let p = plots.join(format!("{file}.{ext}"));
            plot.save(&p).map_err(|source| SceneError::Plot { scene: name.into(), plot: format!("{file}.{ext}"), source })?;
        }
        written += 1;
    }
    Ok(written)
}

/// A metric as a plot names it: the last key of its dotted path (or the
/// check name) in words, `contact.force_steady_error` → "force steady
/// error", `max_residual_rms` → "max residual rms" (the table keeps the path).
pub fn metric_label(metric: &str) -> String {
    metric.rsplit('.').next().unwrap_or(metric).replace('_', " ")
}

/// How a point is named in legends and along a bar chart: its labels
/// joined; a `controller` axis value (`impedance{kd = [2000.0]}`) made
/// readable ("Impedance (kd = [2000.0])"). Underscores stay literal.
pub fn point_legend(axes: &[Axis], labels: &[String]) -> String {
    let parts: Vec<String> = axes
        .iter()
        .zip(labels)
        .map(|(a, l)| match (a.path.as_str(), l.split_once('{')) {
            ("controller", Some((law, gains))) => format!("{} ({})", crate::draw::humanise(law), gains.trim_end_matches('}')),
            ("controller", None) => crate::draw::humanise(l),
            _ if axes.len() > 1 => format!("{} = {l}", a.path),
            _ => l.clone(),
        })
        .collect();
    renders::plot::literal(&parts.join(", "))
}

/// No numeric axis (controllers, named variants): one bar chart per metric
/// in `dir/plots/`, a bar per point named by its labels.
fn write_bars(dir: &Path, name: &str, title: &str, axes: &[Axis], metrics: &[String], rows: &[Row]) -> Result<usize, SceneError> {
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).map_err(io_err(&plots))?;
    let mut written = 0;
    for (mi, m) in metrics.iter().enumerate() {
        // Points without the figure (an error, a figure that is not finite) get no bar.
        let (names, values): (Vec<String>, Vec<f64>) =
            rows.iter().filter_map(|r| r.metrics[mi].1.map(|y| (point_legend(axes, &r.labels), y))).unzip();
        if names.is_empty() {
            continue;
        }
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let label = metric_label(m);
        let chart = renders::plot::BarChart::new(format!("{title} — {label}"), (&label, crate::units::of_metric(m)), &refs).group(label.clone(), values);
        let file = m.replace(['[', ']', '.', '/'], "_");
        for ext in ["png", "svg"] {
            let p = plots.join(format!("{file}.{ext}"));
            chart.save(&p).map_err(|source| SceneError::Plot { scene: name.into(), plot: format!("{file}.{ext}"), source })?;
        }
        written += 1;
    }
    Ok(written)
}

/// What [`run_points`] produced: the outcome of every point run and the
/// table rows read back from their summaries.
pub struct PointRuns {
    /// One per point, in point order (an error is an outcome too).
    pub outcomes: Vec<SceneOutcome>,
    /// The table's metric columns.
    pub metrics: Vec<String>,
    /// One row per point.
    pub rows: Vec<Row>,
}

/// Runs every point of `sw` into `dir` (`<dir>/p000/`, … — each point's
/// scene is built and validated before any runs) with `frames` and `jobs`,
/// then writes the table (`table.md/csv/json`) and the metric plots
/// (`plots/`). `events` sees the batch's progress. The one law of
/// `mechlab sweep`, `mechlab compare` and the figure book's `compare` kind.
pub fn run_points(sw: &Sweep, dir: &Path, frames: bool, jobs: usize, events: &(dyn Fn(crate::batch::Event) + Sync)) -> Result<PointRuns, SceneError> {
    let points = sw.points();
    let items: Vec<crate::batch::WorkItem> =
        points.iter().enumerate().map(|(i, v)| sw.scene(i, v).map(|scene| crate::batch::WorkItem { scene, position: i })).collect::<Result<_, _>>()?;
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let batch = crate::batch::BatchOptions { out: dir.to_path_buf(), frames, jobs: jobs.max(1), fail_fast: false };
    let outcomes = crate::batch::run_batch(&items, &batch, events);
    let (metrics, rows) = rows(sw, &points, &outcomes, dir)?;
    write_table(dir, &sw.axes, &metrics, &rows)?;
    write_plots(dir, &sw.name(), &sw.title(), &sw.axes, &metrics, &rows)?;
    Ok(PointRuns { outcomes, metrics, rows })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_parses_lists_and_paths_reach_named_and_indexed_tables() {
        let a = Axis::parse_set("controller.force.kf=[0.5, 1.0],[2.0]").unwrap();
        assert_eq!(a.values.len(), 2);
        assert_eq!(a.values[1], Toml::Array(vec![Toml::Float(2.0)]));
        let b = Axis::parse_set("task.force=8,10.5,\"x,y\"").unwrap();
        assert_eq!(b.values, vec![Toml::Integer(8), Toml::Float(10.5), Toml::String("x,y".into())]);
        assert!(Axis::parse_set("task..force=1").is_err() && Axis::parse_set("task.force").is_err());

        let mut doc: Table = toml::from_str(
            "[environment]\n[[environment.box]]\nname = \"wall\"\nfriction = 0.5\n[[environment.box]]\nname = \"floor\"\nfriction = 0.1\n",
        )
        .unwrap();
        set_path(&mut doc, "environment.wall.friction", Toml::Float(0.9)).unwrap();
        set_path(&mut doc, "environment.box.1.friction", Toml::Float(0.2)).unwrap();
        set_path(&mut doc, "controller.force.kf", Toml::Float(3.0)).unwrap();
        let boxes = doc["environment"]["box"].as_array().unwrap();
        assert_eq!(boxes[0]["friction"].as_float(), Some(0.9));
        assert_eq!(boxes[1]["friction"].as_float(), Some(0.2));
        assert_eq!(doc["controller"]["force"]["kf"].as_float(), Some(3.0));
        set_path(&mut doc, "environment.box.friction", Toml::Float(0.7)).unwrap();
        assert!(doc["environment"]["box"].as_array().unwrap().iter().all(|b| b["friction"].as_float() == Some(0.7)));
        assert!(set_path(&mut doc, "environment.box.5.friction", Toml::Float(0.7)).unwrap_err().contains("past"));
        // A table value sets the keys it names and keeps the others (compare's gain sets).
        let mut doc: Table = toml::from_str("[controller]\nkind = \"force\"\n[controller.impedance]\nmd = [2.0]\nkd = [500.0]\n").unwrap();
        let edit: Table = toml::from_str("kind = \"impedance\"\nimpedance = { kd = [2000.0] }").unwrap();
        set_path(&mut doc, "controller", Toml::Table(edit)).unwrap();
        assert_eq!(doc["controller"]["kind"].as_str(), Some("impedance"));
        assert_eq!(doc["controller"]["impedance"]["kd"], Toml::Array(vec![Toml::Float(2000.0)]));
        assert_eq!(doc["controller"]["impedance"]["md"], Toml::Array(vec![Toml::Float(2.0)]), "md kept");
    }

    #[test]
    fn controller_points_read_as_laws_in_legends() {
        let axis = crate::compare::controller_axis(&["ik_joint_pd".into(), "impedance{kd = [2000.0]}".into()]).unwrap();
        assert_eq!(point_legend(std::slice::from_ref(&axis), &[axis.label(0)]), "IK joint PD");
        assert_eq!(point_legend(std::slice::from_ref(&axis), &[axis.label(1)]), "Impedance (kd = [2000.0])");
        assert!(crate::compare::controller_axis(&["force".into(), "force".into()]).unwrap_err().contains("twice"));
    }

    #[test]
    fn the_grid_is_cartesian_with_the_first_axis_slowest() {
        let s = Sweep {
            path: "x.toml".into(),
            base: Table::new(),
            axes: vec![Axis::parse_set("a=1,2").unwrap(), Axis::parse_set("b=10,20,30").unwrap()],
            metrics: vec![],
        };
        assert_eq!(grid_labels(&s.axes, 4), vec!["2", "20"]);
        let p = s.points();
        assert_eq!(p.len(), 6);
        assert_eq!(p[0], vec![Toml::Integer(1), Toml::Integer(10)]);
        assert_eq!(p[2], vec![Toml::Integer(1), Toml::Integer(30)]);
        assert_eq!(p[3], vec![Toml::Integer(2), Toml::Integer(10)]);
    }
}

