//! Figures made by running a catalog scene (§1.1.2, §6, §7–§9 in motion):
//! the scene runs through its runner into the figure's own folder and the
//! outputs named in `pick` become the figure's files.

use std::path::{Path, PathBuf};


use serde::Deserialize;

use super::{Ctx, Made};
use crate::catalog::AnyScene;
use crate::error::SceneError;
use crate::output::io_err;

/// `kind = "run"`: runs `scene` (path relative to the figure file) and keeps
/// the outputs `pick` (paths in the scene's output folder, e.g.
/// `plots/force.png`; `frames/first`, `frames/middle` and `frames/last` pick
/// one rendered frame). The first pick is the main figure.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    /// The scene file, relative to the figure file.
    pub scene: PathBuf,
    /// Outputs to keep, main figure first.
    pub pick: Vec<String>,
}

impl Run {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        if self.pick.is_empty() {
            return Err(ctx.invalid("figure.pick", "[]", "name at least one output to keep, e.g. \"plots/force.png\""));
        }
        let path = ctx.scene.path.parent().unwrap_or(Path::new(".")).join(&self.scene);
        let any = AnyScene::load(&path)?;
        // Frames (and strips made of frames) need the renderer; plots alone do not.
        let frames = !self.pick.iter().all(|p| p.starts_with("plots/"));
        let work = ctx.dir.join("run");
        std::fs::create_dir_all(&work).map_err(io_err(&work))?;
        let run = crate::batch::run_any(&any, &work, frames, ctx.renderer, &mut |_| {})?;
        let (passed, out_dir) = (run.passed, run.out_dir);
        let mut made = Made::default();
        for (k, pick) in self.pick.iter().enumerate() {
            let src = match pick.as_str() {
                "frames/first" | "frames/middle" | "frames/last" => {
                    let mut all: Vec<PathBuf> = std::fs::read_dir(out_dir.join("frames"))
                        .map_err(io_err(&out_dir))?
                        .filter_map(|e| e.ok().map(|e| e.path()))
                        .filter(|p| p.extension().is_some_and(|x| x == "png"))
                        .collect();
                    all.sort();
                    let i = match pick.as_str() {
                        "frames/first" => 0,
                        "frames/middle" => all.len() / 2,
                        _ => all.len().saturating_sub(1),
                    };
                    all.get(i).cloned().ok_or_else(|| ctx.invalid("figure.pick", pick, "the scene rendered no frame"))?
                }
                other => {
                    if !stays_inside(other) {
                        return Err(ctx.invalid("figure.pick", other, "a relative path inside the scene's output folder"));
                    }
                    out_dir.join(other)
                }
            };
            if !src.is_file() {
                return Err(ctx.invalid("figure.pick", pick, format!("no such output of scene {}", any.name())));
            }
            keep(ctx, &src, k, pick, &mut made)?;
        }
        // The run folder was made by this figure, inside its own staging folder.
        std::fs::remove_dir_all(&work).map_err(io_err(&work))?;
        made.figures.insert("min_scene_pass".into(), if passed { 1.0 } else { 0.0 });
        Ok(made)
    }
}

/// Whether `pick` is a relative path that stays inside its folder (no
/// `..`, no empty component, not absolute).
fn stays_inside(pick: &str) -> bool {
    !(pick.split('/').any(|c| c == ".." || c.is_empty()) || Path::new(pick).is_absolute())
}

/// Copies the picked output `src` into the figure folder — the first pick
/// (`k` = 0) as `figure.<ext>`, the others under `pick` with `/` → `_` —
/// with its SVG twin when a PNG plot has one, and lists the files in `made`.
fn keep(ctx: &Ctx, src: &Path, k: usize, pick: &str, made: &mut Made) -> Result<(), SceneError> {
    let ext = src.extension().and_then(|e| e.to_str()).unwrap_or("png").to_string();
    let name = if k == 0 { format!("figure.{ext}") } else { pick.replace('/', "_") };
    let dst = ctx.dir.join(&name);
    std::fs::copy(src, &dst).map_err(io_err(&dst))?;
    made.files.push(name.clone());
    let svg = src.with_extension("svg");
    if ext == "png" && svg.is_file() {
        let svg_name = Path::new(&name).with_extension("svg").to_string_lossy().into_owned();
        std::fs::copy(&svg, ctx.dir.join(&svg_name)).map_err(io_err(&svg))?;
        made.files.push(svg_name);
    }
    Ok(())
}

/// `kind = "compare"` (§9): runs `scene` (relative to the figure file) once
/// per law of `controllers` (specs as `mechlab compare --controllers`:
/// `law` or `law{key = value}`), without frames, and keeps the outputs
/// `pick` of the comparison folder (`plots/overlay_normal_force.png`: every
/// law's normal force over time; `plots/contact_force_steady_error.png`:
/// bars per law; `table.md`). The first pick is the main figure.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Compare {
    /// The scene file, relative to the figure file.
    pub scene: PathBuf,
    /// The laws compared, in order.
    pub controllers: Vec<String>,
    /// Outputs to keep, main figure first.
    pub pick: Vec<String>,
}

impl Compare {
    pub(crate) fn make(&self, ctx: &mut Ctx) -> Result<Made, SceneError> {
        if self.controllers.len() < 2 {
            return Err(ctx.invalid("figure.controllers", self.controllers.len(), "name at least two laws to compare"));
        }
        if self.pick.is_empty() {
            return Err(ctx.invalid("figure.pick", "[]", "name at least one output to keep, e.g. \"plots/overlay_normal_force.png\""));
        }
        let path = ctx.scene.path.parent().unwrap_or(Path::new(".")).join(&self.scene);
        let sw = crate::compare::sweep(&path, &self.controllers, &[], &[])?;
        let work = ctx.dir.join("compare");
        let runs = crate::sweep::run_points(&sw, &work, false, 1, &|_| {})?;
        crate::compare::overlays(&work, &sw.title(), &sw.axes, &runs.rows)?;
        let mut made = Made::default();
        for (k, pick) in self.pick.iter().enumerate() {
            if !stays_inside(pick) {
                return Err(ctx.invalid("figure.pick", pick, "a relative path inside the comparison folder"));
            }
            let src = work.join(pick);
            if !src.is_file() {
                return Err(ctx.invalid("figure.pick", pick, "no such output of the comparison (plots/overlay_<signal>.png, plots/<metric>.png, table.md)"));
            }
            keep(ctx, &src, k, pick, &mut made)?;
        }
        std::fs::remove_dir_all(&work).map_err(io_err(&work))?;
        // Checks: every law ran (no error), and the force-capable ones hold
        // the target force (largest steady error among them, N).
        let ran = runs.rows.iter().filter(|r| r.verdict != crate::results::Verdict::Error).count();
        let value = |r: &crate::sweep::Row, m: &str| r.metrics.iter().find(|(k, _)| k == m).and_then(|(_, v)| *v);
        let capable_steady = runs
            .rows
            .iter()
            .filter(|r| value(r, "contact.force_capable") == Some(1.0))
            .map(|r| value(r, "contact.force_steady_error").unwrap_or(f64::INFINITY))
            .fold(0.0, f64::max);
        made.figures.insert("min_laws_run".into(), ran as f64);
        made.figures.insert("max_force_capable_steady_error".into(), capable_steady);
        Ok(made)
    }
}
