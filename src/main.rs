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

use anyhow::Result;
use clap::{Parser, Subcommand};
use scenes::runner::FrameRenderer;
use scenes::{Scene, SceneFile};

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

fn main() -> ExitCode {
    let cli = Cli::parse();
    quiet_mesa_runtime_dir_warning();
    match dispatch(cli.command) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("mechlab: error: {e:#}");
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
        Some(Command::Compare(args)) => compare(&args).map(|()| 0),
        Some(Command::Eval(args)) => match eval::run(&args) {
            Ok(json) => {
                println!("{}", serde_json::to_string_pretty(&json).expect("JSON value serialises"));
                Ok(0)
            }
            Err(e) => {
                eprintln!("mechlab eval: error: {e:#}");
                Ok(2)
            }
        },
    }
}

/// `mechlab compare`: prints the Markdown table and where the files are.
fn compare(args: &CompareArgs) -> Result<()> {
    let scene = Scene::load(&args.scene)?;
    let mut renderer = FrameRenderer::default();
    let (table, dir) = scenes::compare::compare(&scene, &args.controllers, &args.out, !args.no_frames, &mut renderer, &mut |_, _| {})?;
    print!("{}", scenes::compare::table_md(&table));
    println!("→ {}", dir.display());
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
