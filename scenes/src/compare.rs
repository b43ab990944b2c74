//! `mechlab compare`: one §9 contact task, several controllers, one fair
//! table (issue 7 item 6). Every controller runs the same scene — same arm,
//! environment, sensors, task and force target — with its gains from the
//! scene's `[controller.<kind>]` table over the mechanism's preset
//! ([`crate::controllers`]). A position-only law (no force feedback, no
//! stiffness set-point: `ik_joint_pd`, `resolved_acceleration`) holds the
//! touching point and cannot produce the target force; its row is marked
//! (`force_capable: false`, † in `table.md`). Writes `<out>/<scene>/compare/`:
//! `table.{md,csv,json}` (a row per controller: normal-force RMS error, peak
//! overshoot, 2 % settling time, tangential RMS/max, impact peak, time out of
//! contact after first contact, effort ∫τᵀτ dt, abnormal stops, steady force
//! error), overlaid `force_vs_time.{png,svg}` and `tracking_error.{png,svg}`,
//! and `strip_<controller>.png` (4 frames side by side at t = 0, T/3, 2T/3, T).
//! Deterministic: the same build gives the same table (no wall-clock figures).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use renders::image::{imageops, Rgba, RgbaImage};
use serde::Serialize;

use crate::contact::{simulate, write_plots, ContactFigures, ContactLog};
use crate::error::SceneError;
use crate::output::{write_atomic, Staging};
use crate::runner::FrameRenderer;
use crate::scene::Scene;

/// Frames per strip.
pub const STRIP_FRAMES: usize = 4;

/// The comparison (`table.json`).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CompareTable {
    /// Scene name.
    pub scene: String,
    /// Task kind.
    pub task: String,
    /// Normal-force target F_d \[N\].
    pub force_target: f64,
    /// One row per controller, in the order asked.
    pub rows: Vec<ContactFigures>,
}

/// Runs `scene`'s contact task once per controller in `controllers` and
/// writes the comparison under `<out>/<scene>/compare/` (staged in its own
/// `compare.partial-<pid>-<nonce>/` under the lock of `compare`, swapped in
/// when complete: [`crate::output`]). `strips`: render the frame
/// strips (needs a wgpu adapter). Returns the table and the folder.
pub fn compare(
    scene: &Scene,
    controllers: &[String],
    out: &Path,
    strips: bool,
    frames: &mut FrameRenderer,
    progress: &mut dyn FnMut(&str, f64),
) -> Result<(CompareTable, PathBuf), SceneError> {
    if scene.task.is_none() {
        return Err(scene.error("task", "missing", "compare needs a contact scene (with a [task])"));
    }
    let available = crate::controllers::names_for(true).join(", ");
    if controllers.is_empty() {
        return Err(scene.error("--controllers", "[]", format!("name one or more of: {available}")));
    }
    for (i, c) in controllers.iter().enumerate() {
        if !crate::controllers::find(c).is_some_and(|e| e.contact) {
            return Err(scene.error("--controllers", format!("{c:?}"), format!("unknown controller; available: {available}")));
        }
        if controllers[..i].contains(c) {
            return Err(scene.error("--controllers", format!("{c:?}"), "listed twice"));
        }
    }
    let name = scene.name.clone();
    let render_err = |source| SceneError::Render { scene: name.clone(), source };
    let root = out.join(&scene.name);
    let staging = Staging::new(&root, "compare", false)?;
    let stage = staging.dir.clone();
    let (w, h) = ((scene.output.width / 2).max(16), (scene.output.height / 2).max(16));
    let mut rows = Vec::new();
    let mut logs: Vec<(String, ContactLog)> = Vec::new();
    for kind in controllers {
        let mut tiles: Vec<RgbaImage> = Vec::new();
        let log_path = stage.join(format!("log_{kind}.csv"));
        let run = simulate(
            scene,
            kind,
            &|tick, ticks| strips && (0..STRIP_FRAMES).any(|k| tick == k * ticks / (STRIP_FRAMES - 1)),
            &mut |ctx, list, _t| {
                let renderer = frames.get(w, h).map_err(render_err)?;
                tiles.push(renderer.render(&list, ctx.camera()).map_err(render_err)?);
                Ok(())
            },
            &mut |f| progress(kind, f),
            Some(&log_path),
        )?;
        if strips {
            let strip = tile_grid(std::slice::from_ref(&tiles), w, h);
            let p = stage.join(format!("strip_{kind}.png"));
            renders::save_png_atomic(&strip, &p).map_err(render_err)?;
        }
        rows.push(run.figures);
        logs.push((kind.clone(), run.log));
    }
    let task = scene.task.as_ref().expect("checked");
    let table = CompareTable { scene: scene.name.clone(), task: task.kind.clone(), force_target: task.force, rows };
    let runs: Vec<(&str, &ContactLog)> = logs.iter().map(|(k, l)| (k.as_str(), l)).collect();
    write_plots(&runs, &stage, &scene.name, &crate::draw::title_of(&scene.name, &scene.title), " — controller comparison")?;
    let json = serde_json::to_string_pretty(&table).expect("table serialises");
    write_atomic(&stage.join("table.json"), format!("{json}\n").as_bytes())?;
    write_atomic(&stage.join("table.csv"), table_csv(&table).as_bytes())?;
    write_atomic(&stage.join("table.md"), table_md(&table).as_bytes())?;
    let final_dir = staging.commit()?;
    Ok((table, final_dir))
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

/// Column headers (with units) and the row values of the table.
const COLUMNS: [&str; 11] = [
    "controller",
    "force RMS error [N]",
    "steady force error [N]",
    "overshoot [N]",
    "settling 2 % [s]",
    "tangential RMS [m]",
    "tangential max [m]",
    "impact peak [N]",
    "out of contact [s]",
    "effort ∫τᵀτ dt [N²m²s]",
    "abnormal stops",
];

fn cells(r: &ContactFigures) -> Vec<String> {
    let opt = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{:.4}", x + 0.0));
    vec![
        if r.force_capable { r.controller.clone() } else { format!("{} †", r.controller) },
        format!("{:.4}", r.force_rms_error),
        format!("{:.4}", r.force_steady_error),
        format!("{:.4}", r.force_overshoot),
        opt(r.settling_time),
        format!("{:.3e}", r.tangential_rms),
        format!("{:.3e}", r.tangential_max),
        opt(r.impact_peak),
        format!("{:.4}", r.time_out_of_contact + 0.0),
        format!("{:.4e}", r.effort),
        r.abnormal_stops.to_string(),
    ]
}

/// `table.md`: a Markdown table, one row per controller.
pub fn table_md(t: &CompareTable) -> String {
    let rows: Vec<Vec<String>> = t.rows.iter().map(cells).collect();
    let mut md = format!("# {} — {} at F_d = {} N: controller comparison\n\n", t.scene, t.task, t.force_target)
        + &markdown_table(&COLUMNS, &rows);
    if t.rows.iter().any(|r| !r.force_capable) {
        md.push_str("\n† position-only law: no force feedback and no stiffness set-point, it holds the touching point and cannot produce the target force.\n");
    }
    md
}

/// `table.csv`: the same figures, full precision, one row per controller.
pub fn table_csv(t: &CompareTable) -> String {
    let mut s = String::from("controller,force_rms_error_N,force_steady_error_N,force_overshoot_N,settling_time_s,tangential_rms_m,tangential_max_m,impact_peak_N,time_out_of_contact_s,effort_N2m2s,abnormal_stops,force_capable\n");
    let o = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for r in &t.rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            r.controller,
            r.force_rms_error,
            r.force_steady_error,
            r.force_overshoot,
            o(r.settling_time),
            r.tangential_rms,
            r.tangential_max,
            o(r.impact_peak),
            r.time_out_of_contact,
            r.effort,
            r.abnormal_stops,
            r.force_capable
        );
    }
    s
}
