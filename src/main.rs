//! `mechlab` — the command line: parses arguments, calls the crates, prints.
//!
//! With no arguments it runs every scene of the catalog headless and writes
//! `out/<scene>/{frames/, log.csv, summary.json}`, `out/results.json` and
//! `out/report.md` (see [`batch_cli`]). Exit status: 0 when every check
//! passed, 1 when a check failed, 2 on bad input or an error.

mod batch_cli;
mod eval;

use std::path::PathBuf;
use std::process::ExitCode;

use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use scenes::runner::FrameRenderer;

#[derive(Parser)]
#[command(name = "mechlab", version, about = "Robot-mechanics testbed: analytic models driving a rapier simulation, rendered headless")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run scenes (default: the whole catalog) and write frames, logs, summaries, results.json and report.md.
    Run(batch_cli::RunArgs),
    /// Run scenes without frames and fail (exit 1) if any check fails (for CI); writes nothing unless --out is given.
    Check(batch_cli::CheckArgs),
    /// List the catalog scenes (or the selected ones).
    List(batch_cli::ListArgs),
    /// Merge the outputs of `run --shard K/N` into one results.json, report and JUnit file.
    Merge(batch_cli::MergeArgs),
    /// Run a scene over a grid of parameter values (--set PATH=V1,V2 or its [sweep] table); one table and plots.
    Sweep(batch_cli::SweepArgs),
    /// Evaluate a model at given joint values and print JSON.
    Eval(eval::EvalArgs),
    /// Run one scene with several controllers (and gain sets): a sweep over the controller, with its table, overlaid plots, strips and exit status.
    Compare(batch_cli::CompareArgs),
    /// Write the figure book: a checked figure for every section of the book, and its index.
    Figures(FiguresArgs),
}

#[derive(clap::Args)]
struct FiguresArgs {
    /// Only the figures of chapter N (e.g. 4).
    #[arg(long)]
    chapter: Option<String>,
    /// Only the figures of a section and its subsections (e.g. 4.2).
    #[arg(long)]
    section: Option<String>,
    /// Output folder: `<out>/<figure>/` and `<out>/index.html`.
    #[arg(long, default_value = "out/figures")]
    out: PathBuf,
    /// Folder of figure files (default: the book shipped with mechlab, scenes/figures/).
    #[arg(long)]
    dir: Option<PathBuf>,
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
    match dispatch(cli.command) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("mechlab: error: {}", error_chain(&e));
            ExitCode::from(2)
        }
    }
}

/// Runs one command; Ok(exit status).
fn dispatch(command: Option<Command>) -> Result<u8> {
    match command {
        None => batch_cli::run(&batch_cli::RunArgs::default_run()),
        Some(Command::Run(args)) => batch_cli::run(&args),
        Some(Command::Check(args)) => batch_cli::check(&args),
        Some(Command::List(args)) => batch_cli::list(&args),
        Some(Command::Merge(args)) => batch_cli::merge(&args),
        Some(Command::Sweep(args)) => batch_cli::sweep(&args),
        Some(Command::Compare(args)) => batch_cli::compare(&args),
        Some(Command::Figures(args)) => figures(&args).map(|ok| if ok { 0 } else { 1 }),
        Some(Command::Eval(args)) => match eval::run(&args) {
            Ok(json) => {
                println!("{}", serde_json::to_string_pretty(&json).expect("JSON value serialises"));
                Ok(0)
            }
            Err(e) => {
                eprintln!("mechlab eval: error: {}", error_chain(&e));
                Ok(2)
            }
        },
    }
}

/// `mechlab figures`: runs the selected figure files, prints one verdict line
/// each, writes the index; Ok(true) when every check passed.
fn figures(args: &FiguresArgs) -> Result<bool> {
    use scenes::figures::{book, FigureScene};
    let dir = args.dir.clone().unwrap_or_else(scenes::figures::default_dir);
    let files = scenes::figures::figure_files(&dir).with_context(|| format!("reading the figure folder {}", dir.display()))?;
    let all: Vec<FigureScene> = files.iter().map(|f| FigureScene::load(f)).collect::<Result<_, _>>()?;
    let chosen: Vec<&FigureScene> = all.iter().filter(|f| book::selected(&f.sections, args.chapter.as_deref(), args.section.as_deref())).collect();
    anyhow::ensure!(!chosen.is_empty(), "no figure matches --chapter {:?} --section {:?}", args.chapter, args.section);
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let mut renderer = FrameRenderer::default();
    let mut done = Vec::new();
    let started = Instant::now();
    let work_before = renders::work_stats();
    for (i, f) in chosen.iter().enumerate() {
        let t = Instant::now();
        let s = scenes::figures::run_figure(f, &args.out, &mut renderer)?;
        eprintln!("[{}/{}] {} {} ({}) {:.2} s", i + 1, chosen.len(), if s.passed { "PASS" } else { "FAIL" }, s.scene, s.sections.join(", "), t.elapsed().as_secs_f64());
        for c in s.checks.iter().filter(|c| !c.pass) {
            eprintln!("    FAIL {} = {:.3e} (limit {:.3e})", c.name, c.value, c.threshold);
        }
        done.push(s);
    }
    book::write_index(&args.out, &done)?;
    let failed = done.iter().filter(|s| !s.passed).count();
    let wall = started.elapsed().as_secs_f64();
    println!("{} figures ({} failed) in {:.1} s → {}", done.len(), failed, wall, args.out.join("index.html").display());
    println!("  {}", book::time_split(wall, &renders::work_stats().since(&work_before)));
    Ok(failed == 0)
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
