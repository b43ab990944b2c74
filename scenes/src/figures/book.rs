//! The figure book's table of contents and index: the book's sections
//! (`scenes/figures/SECTIONS.txt`, one `number title` per line, as in the
//! textbook), and `index.html` / `index.md` listing every figure by chapter
//! and section (self-contained: relative links only, works from the file
//! system).

use std::fmt::Write as _;
use std::path::Path;

use super::FigureSummary;
use crate::error::SceneError;

/// One section of the book.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Section {
    /// Number, e.g. `4.2.1`.
    pub number: String,
    /// Title, e.g. `RR`.
    pub title: String,
}

impl Section {
    /// Chapter number (the part before the first dot).
    pub fn chapter(&self) -> &str {
        self.number.split('.').next().unwrap_or("")
    }
}

/// The book's sections, in book order (`scenes/figures/SECTIONS.txt`).
pub fn sections() -> Vec<Section> {
    include_str!("../../figures/SECTIONS.txt")
        .lines()
        .filter_map(|l| l.trim().split_once(' '))
        .map(|(n, t)| Section { number: n.to_string(), title: t.trim().to_string() })
        .collect()
}

/// Chapter titles (SPEC's chapter map).
pub fn chapter_title(ch: &str) -> &'static str {
    match ch {
        "1" => "Robot systems",
        "2" => "Position and orientation, coordinate transformation",
        "3" => "Kinematics of position",
        "4" => "Kinematics of velocity",
        "5" => "Statics",
        "6" => "Dynamics",
        "7" => "Parallel mechanisms",
        "8" => "Redundancy",
        "9" => "Motion control",
        _ => "",
    }
}

/// Whether `s` is selected by `--chapter` / `--section` (a section selects
/// itself and its subsections).
pub fn selected(s: &[String], chapter: Option<&str>, section: Option<&str>) -> bool {
    s.iter().any(|n| {
        let ch_ok = chapter.is_none_or(|c| n.split('.').next() == Some(c));
        let sec_ok = section.is_none_or(|p| n == p || n.starts_with(&format!("{p}.")));
        ch_ok && sec_ok
    })
}

use crate::html::esc;

/// Writes `<out>/index.html` and `<out>/index.md`: every section of the book
/// with the figures that illustrate it (thumbnail, title, description,
/// checks), and the sections without a figure marked.
pub fn write_index(out: &Path, figures: &[FigureSummary]) -> Result<(), SceneError> {
    let mut html = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>mechlab figure book</title>\n<style>\nbody{font-family:'DejaVu Sans',sans-serif;margin:2em auto;max-width:1200px;color:#222}\nh1{font-size:1.8em}h2{border-bottom:2px solid #ccc;margin-top:2em}h3{margin-bottom:.3em}\n.figs{display:flex;flex-wrap:wrap;gap:1em}.fig{width:360px}.fig img{width:360px;border:1px solid #ddd}\n.pass{color:#1a7f37}.fail{color:#c62828;font-weight:bold}.missing{color:#c62828}\nsmall{color:#555}\n</style></head><body>\n<h1>mechlab figure book</h1>\n<p>One or more figures for every section of chapters 1–9. Each figure is made by a file under <code>scenes/figures/</code> and checked; click a figure for the full-size image.</p>\n",
    );
    let mut md = String::from("# mechlab figure book\n\n| section | figure | checks |\n|---|---|---|\n");
    let mut chapter = String::new();
    for s in sections() {
        if s.chapter() != chapter {
            chapter = s.chapter().to_string();
            let _ = writeln!(html, "<h2>Chapter {chapter} — {}</h2>", esc(chapter_title(&chapter)));
        }
        let here: Vec<&FigureSummary> = figures.iter().filter(|f| f.sections.contains(&s.number)).collect();
        let _ = writeln!(html, "<h3 id=\"s{}\">{} {}</h3>", esc(&s.number), esc(&s.number), esc(&s.title));
        if here.is_empty() {
            let _ = writeln!(html, "<p class=\"missing\">no figure in this run</p>");
            let _ = writeln!(md, "| {} {} | — | — |", s.number, s.title);
            continue;
        }
        html.push_str("<div class=\"figs\">\n");
        for f in here {
            let main = f.files.first().cloned().unwrap_or_default();
            let img = if main.ends_with(".png") {
                // Prefer the vector twin for plots.
                let svg = main.trim_end_matches(".png").to_string() + ".svg";
                if f.files.contains(&svg) { svg } else { main.clone() }
            } else {
                main.clone()
            };
            let verdict = if f.passed { "<span class=\"pass\">checks pass</span>" } else { "<span class=\"fail\">CHECK FAILED</span>" };
            let checks: Vec<String> = f.checks.iter().map(|c| format!("{} = {:.3e} ({} {:.1e})", c.name, c.value, if c.name.starts_with("max_") { "≤" } else { "≥" }, c.threshold)).collect();
            let others: Vec<String> = f.files.iter().skip(1).filter(|x| !x.ends_with(".svg") || !f.files.contains(&(x.trim_end_matches(".svg").to_string() + ".png"))).map(|x| format!("<a href=\"{0}/{1}\">{1}</a>", esc(&f.scene), esc(x))).collect();
            let _ = writeln!(
                html,
                "<div class=\"fig\"><a href=\"{0}/{1}\"><img src=\"{0}/{2}\" alt=\"{3}\"></a><br><b>{3}</b><br><small>{4}</small><br>{5}<br><small>{6}</small>{7}</div>",
                esc(&f.scene),
                esc(&main),
                esc(&img),
                esc(&f.title),
                esc(&f.description),
                verdict,
                esc(&checks.join("; ")),
                if others.is_empty() { String::new() } else { format!("<br><small>also: {}</small>", others.join(", ")) }
            );
            let _ = writeln!(md, "| {} {} | [{}]({}/{}) | {} |", s.number, s.title, f.title, f.scene, main, if f.passed { "pass" } else { "FAIL" });
        }
        html.push_str("</div>\n");
    }
    // Self-check for headless browsers (tests/browser.rs): the title says
    // whether every image loaded.
    html.push_str(crate::html::IMAGE_CHECK);
    html.push_str("</body></html>\n");
    crate::output::write_atomic(&out.join("index.html"), html.as_bytes())?;
    crate::output::write_atomic(&out.join("index.md"), md.as_bytes())?;
    Ok(())
}

/// The time split of a book run for its last line: `wall_s` seconds in all,
/// `work` the image work done meanwhile ([`renders::work_stats`] after minus
/// before): frames rendered (and frames/s), PNGs and GIFs encoded, plots
/// drawn, and the rest (models, simulations of the run figures, file moves),
/// wall time minus the image work (the book runs on one thread).
pub fn time_split(wall_s: f64, work: &renders::WorkStats) -> String {
    let rest = (wall_s - work.render_s - work.png_s - work.gif_s - work.plot_s).max(0.0);
    let fps = if work.render_s > 0.0 { work.frames as f64 / work.render_s } else { 0.0 };
    format!(
        "render {:.1} s ({} frames, {:.1} frames/s) · encode {:.1} s ({} PNG, {} GIF) · plots {:.1} s ({}) · models and simulation {:.1} s",
        work.render_s,
        work.frames,
        fps,
        work.png_s + work.gif_s,
        work.pngs,
        work.gifs,
        work.plot_s,
        work.plots,
        rest
    )
}
