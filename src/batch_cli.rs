//! `mechlab run` / `check` / `list` / `merge`: scene selection, the batch
//! with progress, and the run's results (`results.json`, JUnit, `report.md`).
//! The work is in `scenes::{catalog, batch, shard, results}`; this module
//! parses flags and prints.

use std::collections::BTreeMap;
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Instant, SystemTime};

use anyhow::{bail, ensure, Context, Result};
use scenes::batch::{BatchOptions, Event, WorkItem};
use scenes::catalog::AnyScene;
use scenes::results::{check_line, RunResults, SceneOutcome, Verdict, SCHEMA_VERSION};
use scenes::shard::Shard;

/// Which scenes: names, globs, files and folders, tags, the catalog.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct Selection {
    /// Scene files, folders of scene files, catalog scene names or globs
    /// over them (`'rr_*'`); default: every scene in the catalog.
    pub scenes: Vec<String>,
    /// Keep only scenes with this tag (repeatable: any of them).
    #[arg(long = "tag")]
    pub tags: Vec<String>,
    /// Catalog folder for names, globs and the default selection
    /// (default: $MECHLAB_CATALOG, else the catalog embedded in the binary).
    #[arg(long)]
    pub catalog: Option<PathBuf>,
}

/// Flags of `run` and `check`.
#[derive(clap::Args, Debug, Clone)]
pub struct BatchArgs {
    #[command(flatten)]
    pub select: Selection,
    /// Scenes run in parallel (default: the number of cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Stop starting scenes after the first failed check or error.
    #[arg(long)]
    pub fail_fast: bool,
    /// Also write the run as JUnit XML to FILE (one test case per check).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Run only slice K of N of the work list (default from SLURM_ARRAY_TASK_*,
    /// JOB_COMPLETION_INDEX or CI_NODE_INDEX/CI_NODE_TOTAL when set).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Number of shards when the index comes from JOB_COMPLETION_INDEX
    /// (Kubernetes Indexed Job; else $MECHLAB_SHARD_COUNT).
    #[arg(long, value_name = "N")]
    pub shard_count: Option<usize>,
    /// A previous results.json: balance shards by its wall times.
    #[arg(long, value_name = "FILE")]
    pub timings: Option<PathBuf>,
    /// No progress on stderr.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

/// `mechlab run`.
#[derive(clap::Args, Debug, Clone)]
pub struct RunArgs {
    #[command(flatten)]
    pub batch: BatchArgs,
    /// Output root folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Skip rendering frames (no GPU adapter needed).
    #[arg(long)]
    pub no_frames: bool,
}

/// `mechlab check`: no frames; writes nothing unless `--out` is given.
#[derive(clap::Args, Debug, Clone)]
pub struct CheckArgs {
    #[command(flatten)]
    pub batch: BatchArgs,
    /// Write results.json, report.md and each scene's summary.json here
    /// (default: write nothing).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `mechlab list`.
#[derive(clap::Args, Debug, Clone)]
pub struct ListArgs {
    #[command(flatten)]
    pub select: Selection,
    /// One JSON array of {name, file, kind, description, tags} on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `mechlab merge`.
#[derive(clap::Args, Debug, Clone)]
pub struct MergeArgs {
    /// Shard output folders (each with a results.json).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Merged output root: scene folders, results.json, report.md.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the merged run as JUnit XML to FILE.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
}

/// Whether a selection needs the catalog (no scenes, or a name or glob).
fn needs_catalog(sel: &Selection) -> bool {
    sel.scenes.is_empty() || sel.scenes.iter().any(|s| !Path::new(s).exists())
}

/// The one scene file that `scene` (a file, a catalog name or a glob that
/// matches one name) selects, for the commands that take one scene
/// (`command`: `sweep`, `compare`).
pub fn one_scene(command: &str, scene: &str, catalog: Option<&Path>) -> Result<PathBuf> {
    let sel = Selection { scenes: vec![scene.to_string()], tags: vec![], catalog: catalog.map(Path::to_path_buf) };
    let catalog = if needs_catalog(&sel) { scenes::catalog::locate(sel.catalog.as_deref())? } else { PathBuf::new() };
    let mut files = scenes::catalog::select(&sel.scenes, &catalog)?;
    ensure!(files.len() == 1, "{command} takes one scene; `{scene}` selects {}", files.len());
    Ok(files.remove(0))
}

/// The selected scenes, loaded and validated (bad input fails here, before
/// anything runs or is written), filtered by tag.
pub fn load_selection(sel: &Selection) -> Result<Vec<AnyScene>> {
    let catalog = if needs_catalog(sel) {
        scenes::catalog::locate(sel.catalog.as_deref()).context("locating the scene catalog")?
    } else {
        PathBuf::new()
    };
    let files = scenes::catalog::select(&sel.scenes, &catalog)?;
    ensure!(!files.is_empty(), "no scene selected (the catalog {} holds no *.toml)", catalog.display());
    let scenes: Vec<AnyScene> = files.iter().map(|f| AnyScene::load(f)).collect::<Result<_, _>>()?;
    let mut names = BTreeMap::new();
    for s in &scenes {
        if let Some(other) = names.insert(s.name().to_string(), s.path().to_path_buf()) {
            bail!(
                "two selected scenes are called `{}` ({} and {}): they would write the same folder; rename one",
                s.name(),
                scenes::catalog::display_path(&other),
                scenes::catalog::display_path(s.path())
            );
        }
    }
    let kept: Vec<AnyScene> = if sel.tags.is_empty() {
        scenes
    } else {
        scenes.into_iter().filter(|s| s.tags().iter().any(|t| sel.tags.contains(t))).collect()
    };
    ensure!(!kept.is_empty(), "no selected scene has any of the tags {}", sel.tags.join(", "));
    Ok(kept)
}

/// Hash of the scene files (in work-list order) and the mechlab version.
fn fingerprint(scenes: &[AnyScene]) -> Result<String> {
    let mut bytes = format!("mechlab {}\n", env!("CARGO_PKG_VERSION")).into_bytes();
    for s in scenes {
        let text = std::fs::read(s.path()).with_context(|| format!("reading {}", s.path().display()))?;
        bytes.extend_from_slice(s.name().as_bytes());
        bytes.push(0);
        bytes.extend_from_slice(&text);
        bytes.push(0);
    }
    Ok(scenes::results::fnv1a64(&bytes))
}

/// `mechlab list [--json]`.
pub fn list(args: &ListArgs) -> Result<u8> {
    let scenes = load_selection(&args.select)?;
    if args.json {
        let v: Vec<serde_json::Value> = scenes
            .iter()
            .map(|s| {
                serde_json::json!({
                    "name": s.name(),
                    "file": scenes::catalog::display_path(s.path()),
                    "kind": scenes::batch::kind(s),
                    "description": s.description(),
                    "tags": s.tags(),
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&v).expect("JSON value serialises"));
    } else {
        for s in &scenes {
            println!("{:<28} {}", s.name(), s.description());
        }
    }
    Ok(0)
}

/// `mechlab run`.
pub fn run(args: &RunArgs) -> Result<u8> {
    let results = run_batch(&args.batch, &args.out, !args.no_frames)?;
    finish(&results, &args.out, args.batch.junit.as_deref(), Report::Full)
}

/// `mechlab check`: the batch without frames in a scratch folder; with
/// `--out`, copies each scene's summary.json there and writes the run's files.
pub fn check(args: &CheckArgs) -> Result<u8> {
    let scratch = tempfile::tempdir().context("creating a scratch folder")?;
    let mut results = run_batch(&args.batch, scratch.path(), false)?;
    for s in &mut results.scenes {
        s.outputs.retain(|f| f == "summary.json");
        if let (Some(out), Some(dir)) = (&args.out, &s.out_dir) {
            let to = out.join(dir);
            std::fs::create_dir_all(&to).with_context(|| format!("creating {}", to.display()))?;
            let from = scratch.path().join(dir).join("summary.json");
            std::fs::copy(&from, to.join("summary.json")).with_context(|| format!("writing {}", to.display()))?;
        }
    }
    match &args.out {
        Some(out) => finish(&results, out, args.batch.junit.as_deref(), Report::Text),
        None => {
            if let Some(j) = &args.batch.junit {
                write_junit(&results, j)?;
            }
            Ok(results.exit_code())
        }
    }
}

/// Which reports a command writes beside results.json.
#[derive(Clone, Copy, PartialEq)]
enum Report {
    /// report.md only (`check`: the scene folders hold only summary.json).
    Text,
    /// report.md and the HTML report (index.html, a page per scene).
    Full,
}

/// Writes results.json, the reports and the JUnit file; the exit status.
fn finish(results: &RunResults, out: &Path, junit: Option<&Path>, report: Report) -> Result<u8> {
    results.write(out)?;
    scenes::results::write_report(out, Some(results))?;
    if report == Report::Full {
        scenes::html::write_html_report(out)?;
    }
    if let Some(j) = junit {
        write_junit(results, j)?;
    }
    Ok(results.exit_code())
}

fn write_junit(results: &RunResults, path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    scenes::output::write_atomic(path, results.junit().as_bytes())?;
    Ok(())
}

/// Loads the selection, takes the shard, runs it into `out`.
fn run_batch(args: &BatchArgs, out: &Path, frames: bool) -> Result<RunResults> {
    let started_at = scenes::results::rfc3339_utc(
        SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map_or(0, |d| d.as_secs()),
    );
    let clock = Instant::now();
    let all = load_selection(&args.select)?;
    let input_fingerprint = fingerprint(&all)?;
    let shard = match args.shard {
        Some(s) => Some(s),
        None => Shard::from_env(&|k| std::env::var(k).ok(), args.shard_count).map_err(anyhow::Error::msg)?,
    };
    let work_list_len = all.len();
    let mut items: Vec<WorkItem> = all.into_iter().enumerate().map(|(position, scene)| WorkItem { scene, position }).collect();
    if let Some(s) = shard {
        let previous = match &args.timings {
            Some(p) => scenes::shard::timings(&RunResults::read(p)?),
            None => BTreeMap::new(),
        };
        let costs: Vec<Option<f64>> = items.iter().map(|i| previous.get(i.scene.name()).copied()).collect();
        let mine = s.select(&costs);
        items.retain(|i| mine.binary_search(&i.position).is_ok());
    }
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    ensure!(jobs >= 1, "--jobs 0: give at least 1");
    let opts = BatchOptions { out: out.to_path_buf(), frames, jobs, fail_fast: args.fail_fast };
    let progress = Progress::new(items.len(), args.quiet);
    let outcomes = scenes::batch::run_batch(&items, &opts, &|e| progress.event(e));
    progress.done();
    Ok(run_results(started_at, clock, input_fingerprint, work_list_len, shard.map(|s| scenes::results::ShardId { index: s.index, count: s.count }), outcomes))
}

/// `results.json` of a finished batch or sweep: this binary's version,
/// commit and host, the run's start and wall time, its input fingerprint,
/// work-list length and shard, and the outcomes with their totals.
fn run_results(
    started_at: String,
    clock: std::time::Instant,
    input_fingerprint: String,
    work_list_len: usize,
    shard: Option<scenes::results::ShardId>,
    outcomes: Vec<scenes::results::SceneOutcome>,
) -> RunResults {
    RunResults {
        schema_version: SCHEMA_VERSION,
        mechlab_version: env!("CARGO_PKG_VERSION").into(),
        git_commit: option_env!("MECHLAB_GIT_COMMIT").map(str::to_string),
        host: host_name(),
        started_at,
        wall_time_s: clock.elapsed().as_secs_f64(),
        input_fingerprint,
        work_list_len,
        shard,
        totals: RunResults::totals(&outcomes),
        scenes: outcomes,
    }
}

/// The machine's host name (Linux), else `$HOSTNAME`.
fn host_name() -> Option<String> {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok().filter(|s| !s.is_empty()))
}

/// Progress on stderr: under a terminal an overall bar and one bar per
/// running scene; otherwise one `[k/n] scene (file)` line per scene start.
/// Results (verdict and checks) go to stdout, one block per scene.
struct Progress {
    quiet: bool,
    /// Print each scene's verdict and checks on stdout (off for sweeps,
    /// which print one table).
    print: bool,
    bars: Option<(indicatif::MultiProgress, indicatif::ProgressBar)>,
    running: Mutex<BTreeMap<String, indicatif::ProgressBar>>,
    /// Without a terminal: a line every few seconds per long scene.
    lines: Mutex<BTreeMap<String, scenes::output::ProgressLine>>,
}

impl Progress {
    fn new(total: usize, quiet: bool) -> Progress {
        let bars = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let multi = indicatif::MultiProgress::new();
            let overall = multi.add(indicatif::ProgressBar::new(total as u64));
            overall.set_style(
                indicatif::ProgressStyle::with_template("[{pos}/{len}] {bar:40} {elapsed} scenes").expect("valid template"),
            );
            (multi, overall)
        });
        Progress { quiet, print: true, bars, running: Mutex::new(BTreeMap::new()), lines: Mutex::new(BTreeMap::new()) }
    }

    fn event(&self, e: Event) {
        match e {
            Event::Started { scene, number, total } => match &self.bars {
                Some((multi, _)) => {
                    let b = multi.add(indicatif::ProgressBar::new(1000));
                    // Arm and contact runners report their fraction done; the
                    // others show a spinner and the elapsed time.
                    let reports = matches!(scenes::batch::kind(scene), "arm" | "contact");
                    let template = if reports { "{msg:28} [{bar:40}] {percent:>3}% {elapsed}" } else { "{msg:28} {spinner} {elapsed}" };
                    b.set_style(indicatif::ProgressStyle::with_template(template).expect("valid template"));
                    if !reports {
                        b.enable_steady_tick(std::time::Duration::from_millis(200));
                    }
                    b.set_message(scene.name().to_string());
                    self.running.lock().expect("progress lock").insert(scene.name().to_string(), b);
                }
                None if !self.quiet => {
                    eprintln!("[{number}/{total}] {} ({})", scene.name(), scenes::catalog::display_path(scene.path()));
                    self.lines.lock().expect("progress lock").insert(scene.name().to_string(), scenes::output::ProgressLine::new(scene.name()));
                }
                None => {}
            },
            Event::Progress { scene, fraction } => {
                if let Some(b) = self.running.lock().expect("progress lock").get(scene.name()) {
                    b.set_position((fraction * 1000.0) as u64);
                }
                if let Some(l) = self.lines.lock().expect("progress lock").get_mut(scene.name()) {
                    l.update(fraction);
                }
            }
            Event::Finished { outcome, .. } => {
                if let Some(b) = self.running.lock().expect("progress lock").remove(&outcome.name) {
                    b.finish_and_clear();
                }
                self.lines.lock().expect("progress lock").remove(&outcome.name);
                let text = if self.print { outcome_text(outcome) } else { String::new() };
                if let Some(e) = &outcome.error {
                    // Errors go to stderr even with --quiet.
                    eprintln!("mechlab: error: scene {}: {e}", outcome.name);
                }
                match &self.bars {
                    Some((multi, overall)) => {
                        multi.suspend(|| print!("{text}"));
                        overall.inc(1);
                    }
                    None => {
                        let mut out = std::io::stdout().lock();
                        let _ = out.write_all(text.as_bytes());
                        let _ = out.flush();
                    }
                }
            }
        }
    }

    fn done(&self) {
        if let Some((_, overall)) = &self.bars {
            overall.finish_and_clear();
        }
    }
}

/// The verdict line of one scene and one line per check.
fn outcome_text(s: &SceneOutcome) -> String {
    let mut t = match s.verdict {
        Verdict::Error => format!("ERROR {} — after {:.2} s (the error is on stderr and in results.json)\n", s.name, s.wall_time_s),
        v => format!(
            "{} {} — {:.2} s simulated in {:.2} s, {} frames → {}\n",
            if v == Verdict::Pass { "PASS" } else { "FAIL" },
            s.name,
            s.simulated_s.unwrap_or(0.0),
            s.wall_time_s,
            s.frames,
            s.out_dir.as_deref().unwrap_or_default()
        ),
    };
    for c in &s.checks {
        t.push_str(&format!("    {} {}\n", if c.pass { "ok  " } else { "FAIL" }, check_line(c)));
    }
    t
}

/// `mechlab merge DIR… --out DIR`: one results.json, report and JUnit file
/// from shard outputs of one run; refuses shards of different inputs, a
/// scene in two shards, and an incomplete set.
pub fn merge(args: &MergeArgs) -> Result<u8> {
    let mut parts = Vec::new();
    for d in &args.dirs {
        parts.push((d.clone(), RunResults::read(d).with_context(|| format!("reading the shard {}", d.display()))?));
    }
    let (first_dir, first) = &parts[0];
    for (d, r) in &parts[1..] {
        ensure!(
            r.input_fingerprint == first.input_fingerprint && r.mechlab_version == first.mechlab_version,
            "{} and {} come from different inputs (fingerprint {} vs {}, mechlab {} vs {}): merge only shards of one run",
            first_dir.display(),
            d.display(),
            first.input_fingerprint,
            r.input_fingerprint,
            first.mechlab_version,
            r.mechlab_version
        );
    }
    let mut scenes: Vec<SceneOutcome> = Vec::new();
    let mut from: BTreeMap<String, PathBuf> = BTreeMap::new();
    for (d, r) in &parts {
        for s in &r.scenes {
            if let Some(other) = from.insert(s.name.clone(), d.clone()) {
                bail!("scene {} is in two shards ({} and {}): merge each shard once", s.name, other.display(), d.display());
            }
            scenes.push(s.clone());
        }
    }
    scenes.sort_by_key(|s| s.position);
    let missing = first.work_list_len.saturating_sub(scenes.len());
    ensure!(
        missing == 0,
        "the shards hold {} of the run's {} scenes: {missing} missing (did a shard fail before writing its results.json?)",
        scenes.len(),
        first.work_list_len
    );
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    for s in &scenes {
        let (Some(dir), Some(src_root)) = (&s.out_dir, from.get(&s.name)) else { continue };
        let (src, dst) = (src_root.join(dir), args.out.join(dir));
        if same_dir(&src, &dst) {
            continue;
        }
        copy_dir(&src, &dst).with_context(|| format!("copying {} to {}", src.display(), dst.display()))?;
    }
    let merged = RunResults {
        started_at: parts.iter().map(|(_, r)| r.started_at.clone()).min().expect("one shard at least"),
        wall_time_s: parts.iter().map(|(_, r)| r.wall_time_s).fold(0.0, f64::max),
        shard: None,
        totals: RunResults::totals(&scenes),
        scenes,
        ..first.clone()
    };
    finish(&merged, &args.out, args.junit.as_deref(), Report::Full)
}

fn same_dir(a: &Path, b: &Path) -> bool {
    matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// Replaces `dst` by a copy of the folder `src`.
fn copy_dir(src: &Path, dst: &Path) -> std::io::Result<()> {
    if dst.exists() {
        std::fs::remove_dir_all(dst)?;
    }
    std::fs::create_dir_all(dst)?;
    for e in std::fs::read_dir(src)? {
        let e = e?;
        let to = dst.join(e.file_name());
        if e.file_type()?.is_dir() {
            copy_dir(&e.path(), &to)?;
        } else {
            std::fs::copy(e.path(), to)?;
        }
    }
    Ok(())
}

impl RunArgs {
    /// `mechlab` with no arguments: `mechlab run` with its defaults.
    pub fn default_run() -> RunArgs {
        use clap::Parser as _;
        #[derive(clap::Parser)]
        struct Wrap {
            #[command(flatten)]
            run: RunArgs,
        }
        Wrap::parse_from(["mechlab"]).run
    }
}

/// Flags shared by `sweep` and `compare`: further axes, the tabulated
/// figures, and how the points run.
#[derive(clap::Args, Debug, Clone)]
pub struct PointArgs {
    /// An axis: dotted path into the scene TOML and its values
    /// (`--set task.force=8,10,12`, `--set environment.wall.friction=0.2,0.5`);
    /// repeat for a grid. Adds to (or replaces) the scene's `[sweep]` table.
    #[arg(long = "set", value_name = "PATH=V1,V2,…")]
    pub set: Vec<String>,
    /// A figure to tabulate and plot: a dotted path into summary.json
    /// (`contact.force_rms_error`) or a check name (repeatable; default:
    /// the scene's `[sweep] metrics`, else for `compare` of a contact scene
    /// the contact figures, else every check).
    #[arg(long = "metric")]
    pub metrics: Vec<String>,
    /// Output root; the points go to `<out>/<scene>-sweep/` (`-compare/`).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Skip rendering frames (and compare's strips; no GPU adapter needed).
    #[arg(long)]
    pub no_frames: bool,
    /// Points run in parallel (default: the number of cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Catalog folder for a scene name.
    #[arg(long)]
    pub catalog: Option<PathBuf>,
    /// No progress on stderr.
    #[arg(long, short = 'q')]
    pub quiet: bool,
}

impl PointArgs {
    /// The `--set` axes.
    fn axes(&self) -> Result<Vec<scenes::sweep::Axis>> {
        self.set.iter().map(|s| scenes::sweep::Axis::parse_set(s)).collect::<Result<_, _>>().map_err(anyhow::Error::msg)
    }
}

/// `mechlab sweep`.
#[derive(clap::Args, Debug, Clone)]
pub struct SweepArgs {
    /// Scene file or catalog scene name.
    pub scene: String,
    /// A listed point instead of a grid: the edits made together
    /// (`--point 'task.force=8;environment.wall.friction=0.2'`); repeat for
    /// each point. Replaces the scene's `[sweep] points`; `--set` axes multiply them.
    #[arg(long = "point", value_name = "PATH=V;PATH=V")]
    pub points: Vec<String>,
    #[command(flatten)]
    pub run: PointArgs,
}

/// `mechlab compare`: a sweep whose first axis is the controller.
#[derive(clap::Args, Debug, Clone)]
pub struct CompareArgs {
    /// Scene file or catalog scene name (any scene whose `[controller]` names a law).
    pub scene: String,
    /// Controllers, comma-separated: `law` or `law{key = value, …}` (keys
    /// merged over `[controller.<law>]`; list a law again with other gains):
    /// `force,impedance,impedance{kd = [2000.0]}`.
    #[arg(long, required = true, value_parser = clap::builder::NonEmptyStringValueParser::new())]
    pub controllers: String,
    #[command(flatten)]
    pub run: PointArgs,
}

/// `mechlab sweep SCENE --set PATH=V1,V2 …`: every grid point a full run in
/// `<out>/<scene>-sweep/p<iii>/`, then `table.{csv,json,md}`, `plots/` and
/// `results.json` there. Exit status as for `run`.
pub fn sweep(args: &SweepArgs) -> Result<u8> {
    let file = one_scene("sweep", &args.scene, args.run.catalog.as_deref())?;
    let mut axes = args.run.axes()?;
    if !args.points.is_empty() {
        axes.insert(0, scenes::sweep::Axis::parse_points(&args.points).map_err(anyhow::Error::msg)?);
    }
    let sw = scenes::sweep::Sweep::load(&file, &axes, &args.run.metrics)?;
    let dir = args.run.out.join(format!("{}-sweep", sw.name()));
    let (results, _) = run_points(&sw, &dir, &args.run, |_, _| Ok(()))?;
    Ok(results.exit_code())
}

/// `mechlab compare SCENE --controllers a,b{k = v},…`: the sweep of
/// [`scenes::compare::sweep`] in `<out>/<scene>-compare/`, plus the
/// overlays over time and the frame strips. Exit status as for `run`.
pub fn compare(args: &CompareArgs) -> Result<u8> {
    let file = one_scene("compare", &args.scene, args.run.catalog.as_deref())?;
    let specs: Vec<String> = scenes::sweep::split_top_level(&args.controllers).into_iter().map(String::from).collect();
    let sw = scenes::compare::sweep(&file, &specs, &args.run.axes()?, &args.run.metrics)?;
    let dir = args.run.out.join(format!("{}-compare", sw.name()));
    let (title, axes) = (sw.title(), sw.axes.clone());
    let (results, _) = run_points(&sw, &dir, &args.run, |dir, rows| {
        scenes::compare::overlays(dir, &title, &axes, rows)?;
        scenes::compare::strips(dir, rows)?;
        Ok(())
    })?;
    Ok(results.exit_code())
}

/// Runs every point of `sw` into `dir` (each validated before any runs),
/// then writes the table, the metric plots, what `extra` adds (given the
/// folder and the rows) and `results.json`, and prints the table.
fn run_points(
    sw: &scenes::sweep::Sweep,
    dir: &Path,
    opts: &PointArgs,
    extra: impl FnOnce(&Path, &[scenes::sweep::Row]) -> Result<(), scenes::SceneError>,
) -> Result<(RunResults, Vec<scenes::sweep::Row>)> {
    let started_at =
        scenes::results::rfc3339_utc(SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map_or(0, |d| d.as_secs()));
    let clock = Instant::now();
    let jobs = opts.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    ensure!(jobs >= 1, "--jobs 0: give at least 1");
    let mut progress = Progress::new(sw.points().len(), opts.quiet);
    progress.print = false;
    let runs = scenes::sweep::run_points(sw, dir, !opts.no_frames, jobs, &|e| progress.event(e))?;
    progress.done();
    let (outcomes, rows) = (runs.outcomes, runs.rows);
    extra(dir, &rows)?;
    let count = outcomes.len();
    let results = run_results(started_at, clock, sw.fingerprint(), count, None, outcomes);
    results.write(dir)?;
    print!("{}", std::fs::read_to_string(dir.join("table.md")).unwrap_or_default());
    println!("→ {} ({} points in {:.2} s)", dir.display(), count, results.wall_time_s);
    Ok((results, rows))
}
