//! The HTML run report: `<out>/index.html` (every scene folder in `<out>`
//! with its verdict, checks and a thumbnail, linked to its page) and
//! `<out>/<scene>/index.html` (verdict, every check, the plots inline as
//! SVG, the frames as a filmstrip, the GIF, and links to the log and
//! summary). Rebuilt, like `report.md` ([`crate::results::write_report`]),
//! from the `summary.json` files present, so successive or sharded runs into
//! one folder accumulate. Self-contained: relative links only, no network,
//! no script but the image-load check (the page title says whether every
//! image loaded, which the browser test reads).

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::SceneError;
use crate::output::write_atomic;

/// `s` escaped for HTML text and attribute values.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Frames shown in a filmstrip (evenly spaced over the run, first and last included).
pub const FILMSTRIP_FRAMES: usize = 8;

const STYLE: &str = "body{font-family:'DejaVu Sans',sans-serif;margin:2em auto;max-width:1280px;color:#222}\n\
h1{font-size:1.8em}h2{border-bottom:2px solid #ccc;margin-top:1.6em}\n\
table{border-collapse:collapse}td,th{border:1px solid #ddd;padding:.3em .6em;text-align:left;vertical-align:top}\n\
.pass{color:#1a7f37}.fail{color:#c62828;font-weight:bold}\n\
.strip{display:flex;flex-wrap:wrap;gap:.4em}.strip img{width:150px;border:1px solid #ddd}\n\
.plot{width:100%;max-width:1280px;border:1px solid #eee}.anim{width:100%;max-width:800px;border:1px solid #eee}.thumb{width:240px;border:1px solid #ddd}\n\
small{color:#555}\n";

/// Sets the page title to "all images loaded (N)" or "missing images: …"
/// (read by the browser test; also in the figure book's index).
pub(crate) const IMAGE_CHECK: &str = "<script>window.addEventListener('load',function(){var bad=[];document.querySelectorAll('img').forEach(function(i){if(!(i.complete&&i.naturalWidth>0))bad.push(i.getAttribute('src'));});document.title=bad.length?'missing images: '+bad.join(' '):'all images loaded ('+document.images.length+')';});</script>\n";

fn page(title: &str, body: &str) -> String {
    format!("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>\n{STYLE}</style></head><body>\n{body}{IMAGE_CHECK}</body></html>\n", esc(title))
}

/// Files in `dir` whose name ends with `ext`, sorted by name, as paths relative to `base`.
fn files(dir: &Path, ext: &str, base: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.ends_with(ext)))
        .filter_map(|p| p.strip_prefix(base).ok().map(|r| r.to_string_lossy().replace('\\', "/")))
        .collect();
    v.sort();
    v
}

/// `n` indices evenly spaced over `0..len`, first and last included.
fn spaced(len: usize, n: usize) -> Vec<usize> {
    match len {
        0 => vec![],
        _ if len <= n => (0..len).collect(),
        _ => (0..n).map(|k| k * (len - 1) / (n - 1)).collect(),
    }
}

/// One check as a table row: name, value, limit (≤ or ≥), unit, verdict.
fn check_row(c: &Value) -> String {
    let name = c["name"].as_str().unwrap_or_default();
    let num = |x: &Value| x.as_f64().map_or("NaN".to_string(), |v| format!("{v:.4e}"));
    let unit = c["unit"].as_str().filter(|u| *u != "1").unwrap_or_default();
    let bound = crate::results::bound_symbol(name);
    let pass = c["pass"].as_bool() == Some(true);
    format!(
        "<tr><td>{}</td><td>{}</td><td>{bound} {}</td><td>{}</td><td class=\"{}\">{}</td></tr>\n",
        esc(name),
        num(&c["value"]),
        num(&c["threshold"]),
        esc(unit),
        if pass { "pass" } else { "fail" },
        if pass { "pass" } else { "FAIL" }
    )
}

/// What a scene folder holds for its page: plots (SVG), frame filmstrips
/// (the scene's own `frames/` and each variant folder's), other images at
/// the top level (strips, workspace maps), the GIF.
struct Media {
    plots: Vec<String>,
    strips: Vec<(String, Vec<String>)>,
    images: Vec<String>,
    gif: Option<String>,
}

fn media(dir: &Path) -> Media {
    let plots = files(&dir.join("plots"), ".svg", dir);
    let mut strips = Vec::new();
    let own = files(&dir.join("frames"), ".png", dir);
    if !own.is_empty() {
        strips.push((String::new(), own));
    }
    let mut subdirs: Vec<PathBuf> = std::fs::read_dir(dir).into_iter().flatten().filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.join("frames").is_dir()).collect();
    subdirs.sort();
    for sub in subdirs {
        let f = files(&sub.join("frames"), ".png", dir);
        if !f.is_empty() {
            strips.push((sub.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default(), f));
        }
    }
    let images = files(dir, ".png", dir);
    let gif = dir.join("animation.gif").is_file().then(|| "animation.gif".to_string());
    Media { plots, strips, images, gif }
}

/// The scene's title from its summary (`title`; summaries older than
/// schema 3: its name made readable).
fn scene_title(v: &Value, name: &str) -> String {
    v["title"].as_str().map_or_else(|| crate::draw::humanise(name), String::from)
}

/// Writes `<dir>/index.html` for the scene whose summary is `v`; returns
/// the page's thumbnail (relative to `dir`): the last frame, else the first
/// plot, else the first image.
fn write_scene_page(dir: &Path, v: &Value) -> Result<Option<String>, SceneError> {
    let name = v["scene"].as_str().unwrap_or_default();
    let title = scene_title(v, name);
    let pass = v["passed"].as_bool() == Some(true);
    let m = media(dir);
    let mut b = format!(
        "<p><a href=\"../index.html\">← all scenes</a></p>\n<h1>{}</h1>\n<p><code>{}</code> — <span class=\"{}\">{}</span>",
        esc(&title),
        esc(name),
        if pass { "pass" } else { "fail" },
        if pass { "pass" } else { "FAIL" }
    );
    if let Some(e) = v["error"].as_str() {
        b.push_str(&format!(" — error: {}", esc(e)));
    }
    b.push_str("</p>\n<h2>Checks</h2>\n");
    let checks: Vec<&Value> = v["checks"].as_array().into_iter().flatten().collect();
    if checks.is_empty() {
        b.push_str("<p>none</p>\n");
    } else {
        b.push_str("<table><tr><th>check</th><th>value</th><th>limit</th><th>unit</th><th>verdict</th></tr>\n");
        checks.iter().for_each(|c| b.push_str(&check_row(c)));
        b.push_str("</table>\n");
    }
    if let Some(g) = &m.gif {
        b.push_str(&format!("<h2>Animation</h2>\n<img src=\"{}\" alt=\"animation\" class=\"anim\">\n", esc(g)));
    }
    for (label, frames) in &m.strips {
        let heading = if label.is_empty() { "Frames".to_string() } else { format!("Frames — {}", crate::draw::humanise(label)) };
        b.push_str(&format!("<h2>{}</h2>\n<div class=\"strip\">\n", esc(&heading)));
        for i in spaced(frames.len(), FILMSTRIP_FRAMES) {
            let f = esc(&frames[i]);
            b.push_str(&format!("<a href=\"{f}\"><img src=\"{f}\" alt=\"frame {i}\"></a>\n"));
        }
        b.push_str(&format!("</div>\n<p><small>{} of {} frames</small></p>\n", FILMSTRIP_FRAMES.min(frames.len()), frames.len()));
    }
    if !m.plots.is_empty() {
        b.push_str("<h2>Plots</h2>\n");
        for p in &m.plots {
            let png = p.trim_end_matches(".svg").to_string() + ".png";
            let alt = p.trim_start_matches("plots/").trim_end_matches(".svg");
            b.push_str(&format!("<p><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\" class=\"plot\"></a><br><small>{1}: <a href=\"{0}\">SVG</a>", esc(p), esc(alt)));
            if dir.join(&png).is_file() {
                b.push_str(&format!(", <a href=\"{}\">PNG</a>", esc(&png)));
            }
            b.push_str("</small></p>\n");
        }
    }
    if !m.images.is_empty() {
        b.push_str("<h2>Figures</h2>\n");
        for i in &m.images {
            b.push_str(&format!("<p><img src=\"{0}\" alt=\"{0}\" class=\"plot\"></p>\n", esc(i)));
        }
    }
    b.push_str("<h2>Files</h2>\n<ul>\n");
    for f in ["summary.json", "log.csv", "table.md", "workspace.csv"] {
        if dir.join(f).is_file() {
            b.push_str(&format!("<li><a href=\"{f}\">{f}</a></li>\n"));
        }
    }
    b.push_str("</ul>\n");
    write_atomic(&dir.join("index.html"), page(&title, &b).as_bytes())?;
    let thumb = m.strips.first().and_then(|(_, f)| f.last().cloned()).or_else(|| m.plots.first().cloned()).or_else(|| m.images.first().cloned());
    Ok(thumb)
}

/// Writes `<out>/index.html` and one `<out>/<scene>/index.html` per scene
/// folder with a `summary.json`; returns the index's path.
pub fn write_html_report(out: &Path) -> Result<PathBuf, SceneError> {
    let summaries = crate::results::scene_summaries(out)?;
    let mut rows = String::new();
    let mut passed = 0;
    for (dir, v) in &summaries {
        let folder = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        let thumb = write_scene_page(dir, v)?;
        let pass = v["passed"].as_bool() == Some(true);
        passed += usize::from(pass);
        let checks: Vec<&Value> = v["checks"].as_array().into_iter().flatten().collect();
        let failed: Vec<String> = checks.iter().filter(|c| c["pass"].as_bool() != Some(true)).filter_map(|c| c["name"].as_str().map(esc)).collect();
        let f = esc(&folder);
        rows.push_str(&format!(
            "<tr><td>{}</td><td><a href=\"{f}/index.html\">{}</a><br><small><code>{f}</code></small></td><td class=\"{}\">{}</td><td>{} of {} pass{}</td></tr>\n",
            thumb.map_or(String::new(), |t| format!("<a href=\"{f}/index.html\"><img src=\"{f}/{}\" alt=\"{f}\" class=\"thumb\"></a>", esc(&t))),
            esc(&scene_title(v, v["scene"].as_str().unwrap_or(&folder))),
            if pass { "pass" } else { "fail" },
            if pass { "pass" } else { "FAIL" },
            checks.len() - failed.len(),
            checks.len(),
            if failed.is_empty() { String::new() } else { format!("; failed: {}", failed.join(", ")) },
        ));
    }
    let body = format!(
        "<h1>mechlab run report</h1>\n<p>{} scenes in this folder: {passed} pass, {} fail. Click a scene for its checks, plots and frames; <a href=\"report.md\">report.md</a> and <a href=\"results.json\">results.json</a> hold the same in text.</p>\n<table><tr><th></th><th>scene</th><th>verdict</th><th>checks</th></tr>\n{rows}</table>\n",
        summaries.len(),
        summaries.len() - passed
    );
    let path = out.join("index.html");
    write_atomic(&path, page("mechlab run report", &body).as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn filmstrips_space_frames_evenly_with_both_ends() {
        assert_eq!(spaced(0, 8), Vec::<usize>::new());
        assert_eq!(spaced(5, 8), vec![0, 1, 2, 3, 4]);
        assert_eq!(spaced(61, 8), vec![0, 8, 17, 25, 34, 42, 51, 60]);
        assert_eq!(esc("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
