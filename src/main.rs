//! `mechlab` — the command line: parses arguments, calls the crates, prints.
//!
//! With no arguments it runs every scene of the catalog (`scenes/catalog/`)
//! headless and writes `out/<scene>/{frames/, log.csv, summary.json}` plus
//! `out/report.md`. Exit status: 0 when every check passed, 1 when a check
//! failed, 2 on bad input or an error.

mod eval;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use scenes::catalog::AnyScene;
use scenes::runner::FrameRenderer;
use scenes::{RunOptions, Scene, SceneFile, SceneSummary};

#[derive(Parser)]
#[command(name = "mechlab", version, about = "Robot-mechanics testbed: analytic models driving a rapier simulation, rendered headless")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run scenes (default: the whole catalog) and write frames, logs and summaries.
    Run(RunArgs),
    /// Run scenes without frames and fail (exit 1) if any check fails (for CI).
    Check(RunArgs),
    /// List the catalog scenes.
    List,
    /// Evaluate a model at given joint values and print JSON.
    Eval(eval::EvalArgs),
    /// Run one contact scene with several controllers; write a comparison table, plots and frame strips.
    Compare(CompareArgs),
}

#[derive(clap::Args)]
struct CompareArgs {
    /// Contact scene file (TOML, with a `[task]`).
    scene: PathBuf,
    /// Controllers to compare, comma-separated (e.g. force,hybrid,impedance,stiffness,restoring_force).
    #[arg(long, value_delimiter = ',', required = true)]
    controllers: Vec<String>,
    /// Output root folder; the comparison goes to `<out>/<scene>/compare/`.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Skip the frame strips (no GPU adapter needed).
    #[arg(long)]
    no_frames: bool,
}

#[derive(clap::Args, Default)]
struct RunArgs {
    /// Scene files (TOML); default: every scene in the catalog.
    files: Vec<PathBuf>,
    /// Output root folder.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Skip rendering frames (no GPU adapter needed).
    #[arg(long)]
    no_frames: bool,
}

/// Runs the command; a panic anywhere (which is a bug) is caught, reported
/// as "internal error, please report" with the scene being run, and exits 2.
fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        let scene = scenes::output::current_scene().map_or(String::new(), |p| format!(" (while running the scene {})", p.display()));
        eprintln!("mechlab: internal error, please report{scene}: {info}");
    }));
    std::panic::catch_unwind(run_command).unwrap_or(ExitCode::from(2))
}

/// The error `e` and its causes, each printed once: a cause whose text the
/// message already contains (a typed error that prints its source) is skipped.
fn error_chain(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !text.contains(&c) {
            text.push_str(": ");
            text.push_str(&c);
        }
    }
    text
}

fn run_command() -> ExitCode {
    let cli = Cli::parse();
    quiet_mesa_runtime_dir_warning();
    let result = match cli.command {
        None => run(&RunArgs { out: "out".into(), ..RunArgs::default() }, true),
        Some(Command::Run(args)) => run(&args, !args.no_frames),
        Some(Command::Check(args)) => run(&args, false),
        Some(Command::List) => list().map(|()| true),
        Some(Command::Compare(args)) => compare(&args),
        Some(Command::Eval(args)) => match eval::run(&args) {
            Ok(json) => {
                println!("{}", serde_json::to_string_pretty(&json).expect("JSON value serialises"));
                Ok(true)
            }
            Err(e) => {
                eprintln!("mechlab eval: error: {}", error_chain(&e));
                return ExitCode::from(2);
            }
        },
    };
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("mechlab: error: {}", error_chain(&e));
            ExitCode::from(2)
        }
    }
}

fn scene_files(files: &[PathBuf]) -> Result<Vec<PathBuf>> {
    if !files.is_empty() {
        return Ok(files.to_vec());
    }
    let local = Path::new("scenes/catalog");
    let dir = if local.is_dir() { local.to_path_buf() } else { scenes::catalog::default_dir() };
    let files = scenes::catalog::scene_files(&dir).with_context(|| format!("reading the catalog {}", dir.display()))?;
    anyhow::ensure!(!files.is_empty(), "the catalog {} holds no *.toml scene", dir.display());
    Ok(files)
}

fn list() -> Result<()> {
    for f in scene_files(&[])? {
        let s = AnyScene::load(&f)?;
        println!("{:<28} {}", s.name(), s.description());
    }
    Ok(())
}

/// Runs the scenes; Ok(true) when all checks pass.
fn run(args: &RunArgs, frames: bool) -> Result<bool> {
    let files = scene_files(&args.files)?;
    // Load and validate every scene before running any: bad input fails fast.
    let scenes: Vec<AnyScene> = files.iter().map(|f| AnyScene::load(f)).collect::<Result<_, _>>()?;
    let opts = RunOptions { out: args.out.clone(), frames };
    let mut renderer = FrameRenderer::default();
    let tty = std::io::stderr().is_terminal();
    let mut rows = Vec::new();
    let mut ch7_rows = Vec::new();
    let mut red_rows = Vec::new();
    let mut all_pass = true;
    for any in &scenes {
        let started = Instant::now();
        let scene = match any {
            AnyScene::Arm(s) => s,
            AnyScene::Chapter7(_) | AnyScene::Hand(_) => {
                eprintln!("running {} ({})", any.name(), any.path().display());
                let summary = match any {
                    AnyScene::Hand(s) => scenes::hand::run_hand(s, &args.out, frames, &mut renderer)?,
                    AnyScene::Chapter7(s) => scenes::chapter7::run_chapter7(s, &args.out, frames, &mut renderer)?,
                    AnyScene::Arm(_) | AnyScene::Redundancy(_) => unreachable!("matched by their own arms"),
                };
                let secs = started.elapsed().as_secs_f64();
                print_checks(&summary.scene, summary.passed, summary.duration, summary.frames, &summary.out_dir, &summary.checks, secs);
                all_pass &= summary.passed;
                ch7_rows.push((summary, secs));
                continue;
            }
            AnyScene::Redundancy(s) => {
                eprintln!("running {} ({})", s.name, s.path.display());
                let summary = scenes::redundancy::run_redundancy(s, &args.out, frames, &mut renderer)?;
                let secs = started.elapsed().as_secs_f64();
                print_checks(&summary.scene, summary.passed, summary.duration, summary.frames, &summary.out_dir, &summary.checks, secs);
                all_pass &= summary.passed;
                red_rows.push((summary, secs));
                continue;
            }
        };
        let bar = tty.then(|| {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template("{msg:28} [{bar:40}] {percent:>3}% {elapsed}")
                    .expect("valid template"),
            );
            b.set_message(scene.name.clone());
            b
        });
        if !tty {
            eprintln!("running {} ({})", scene.name, scene.path.display());
        }
        let mut line = scenes::output::ProgressLine::new(&scene.name);
        let summary = scenes::run_scene(scene, &opts, &mut renderer, &mut |f| match &bar {
            Some(b) => b.set_position((f * 1000.0) as u64),
            None => line.update(f),
        })?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        let secs = started.elapsed().as_secs_f64();
        print_summary(&summary, secs);
        all_pass &= summary.passed;
        rows.push((summary, secs));
    }
    write_report(&args.out, &rows, &ch7_rows, &red_rows)?;
    Ok(all_pass)
}

/// `mechlab compare`: prints the Markdown table and where the files are.
fn compare(args: &CompareArgs) -> Result<bool> {
    let scene = Scene::load(&args.scene)?;
    let mut renderer = FrameRenderer::default();
    let (table, dir) = scenes::compare::compare(&scene, &args.controllers, &args.out, !args.no_frames, &mut renderer, &mut |_, _| {})?;
    print!("{}", scenes::compare::table_md(&table));
    println!("→ {}", dir.display());
    Ok(true)
}

fn print_summary(s: &SceneSummary, secs: f64) {
    print_checks(&s.scene, s.passed, s.duration, s.frames, &s.out_dir, &s.checks, secs);
}

/// The verdict line of one scene and one line per check.
fn print_checks(
    scene: &str,
    passed: bool,
    duration: f64,
    frames: usize,
    out_dir: &Path,
    checks: &[scenes::runner::CheckResult],
    secs: f64,
) {
    let verdict = if passed { "PASS" } else { "FAIL" };
    println!("{verdict} {scene} — {duration:.2} s simulated in {secs:.2} s, {frames} frames → {}", out_dir.display());
    for c in checks {
        println!(
            "    {} {:<22} {:.3e} (limit {:.3e})",
            if c.pass { "ok  " } else { "FAIL" },
            c.name,
            c.value,
            c.threshold
        );
    }
}

/// `out/report.md`: one row per scene with its verdict and timing.
fn write_report(
    out: &Path,
    rows: &[(SceneSummary, f64)],
    ch7: &[(scenes::chapter7::Chapter7Summary, f64)],
    red: &[(scenes::redundancy::RedundancySummary, f64)],
) -> Result<()> {
    let mut md = String::from("# mechlab run report\n\n| scene | verdict | residual RMS | tracking max [rad] | replay max [rad] | frames | wall [s] |\n|---|---|---|---|---|---|---|\n");
    let mut contact = String::new();
    for (s, secs) in rows {
        let verdict = if s.passed { "pass" } else { "FAIL" };
        if s.contact.is_none() {
            let m = &s.metrics;
            md.push_str(&format!(
                "| {} | {} | {:.3e} | {:.3e} | {:.3e} | {} | {:.2} |\n",
                s.scene, verdict, m.residual_rms, m.tracking_error_max, m.replay_error_max, s.frames, secs
            ));
        }
        if let Some(c) = &s.contact {
            contact.push_str(&format!(
                "| {} | {} | {} | {} | {:.4} | {:.4} | {:.3e} | {} | {} | {:.2} |\n",
                s.scene, verdict, c.task, c.controller, c.force_rms_error, c.force_steady_error, c.tangential_max, c.abnormal_stops, s.frames, secs
            ));
        }
    }
    if !contact.is_empty() {
        md.push_str("\n## Contact tasks (§9)\n\n| scene | verdict | task | controller | force RMS err [N] | steady force err [N] | tangential max [m] | abnormal stops | frames | wall [s] |\n|---|---|---|---|---|---|---|---|---|---|\n");
        md.push_str(&contact);
    }
    if !ch7.is_empty() {
        md.push_str("\n## Parallel and wire mechanisms (§7)\n\n| scene | verdict | figures | frames | wall [s] |\n|---|---|---|---|---|\n");
        for (s, secs) in ch7 {
            let figures: Vec<String> = s.metrics.iter().map(|(k, v)| format!("{k} = {v:.3e}")).collect();
            md.push_str(&format!(
                "| {} | {} | {} | {} | {:.2} |\n",
                s.scene,
                if s.passed { "pass" } else { "FAIL" },
                figures.join(", "),
                s.frames,
                secs
            ));
        }
    }
    if !red.is_empty() {
        md.push_str("\n## Redundancy resolutions (§8)\n\n| scene | verdict | variant | min joint margin [%] | min manipulability | max hand error [m] | min obstacle distance [m] | wall [s] |\n|---|---|---|---|---|---|---|---|\n");
        for (s, secs) in red {
            for r in &s.table.rows {
                md.push_str(&format!(
                    "| {} | {} | {} | {:.2} | {:.4e} | {:.3e} | {} | {:.2} |\n",
                    s.scene,
                    if s.passed { "pass" } else { "FAIL" },
                    r.variant,
                    100.0 * r.min_joint_margin,
                    r.min_manipulability,
                    r.max_hand_error,
                    r.min_obstacle_distance.map_or("—".to_string(), |d| format!("{d:.4}")),
                    secs
                ));
            }
        }
    }
    scenes::output::write_atomic(&out.join("report.md"), md.as_bytes())?;
    Ok(())
}

/// Mesa's EGL prints "XDG_RUNTIME_DIR is invalid or not set" on headless
/// machines; give it a private runtime folder when the session has none.
fn quiet_mesa_runtime_dir_warning() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let dir = std::env::temp_dir().join("mechlab-xdg-runtime");
        if std::fs::create_dir_all(&dir).is_ok()
            && std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).is_ok()
        {
            // Single-threaded at this point: no other thread reads the environment.
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    }
}
