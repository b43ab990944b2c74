//! Crash-safe, exclusive scene folders under `--out`.
//!
//! A run of scene `<name>`:
//! 1. takes an advisory lock on `<out>/.locks/<name>.lock` (its pid written
//!    inside) for the whole run; a second run of the same name into the same
//!    `--out` is refused with a message naming the process that holds it;
//! 2. names (on stderr) and removes the staging and aside folders that killed
//!    runs of `<name>` left behind — only those whose process is gone;
//! 3. writes into its own `<out>/<name>.partial-<pid>-<nonce>/`;
//! 4. commits by rename-swap: the old `<name>/` → `<name>.old-<pid>-<nonce>`,
//!    the new folder → `<name>/`, then the aside is removed. A kill at any
//!    moment leaves the complete old folder or the complete new one (as the
//!    aside, between the two renames: the next run moves it back);
//! 5. on an error or a panic, keeps what it wrote as `<out>/<name>.failed/`
//!    (log up to the failure, frames so far) with a `summary.json` holding
//!    the error.
//!
//! Nothing else is ever deleted: only folders this run created, the old
//! `<name>/` it replaces, and leftovers of `<name>` named above — never
//! `--out` itself (scene names are one safe path component,
//! [`crate::error::check_name`]).
//!
//! Test hook: `MECHLAB_FAULT=after_aside` (or `after_stage`, `after_commit`)
//! aborts the process at that point of the commit, to prove the kill
//! property; `MECHLAB_FAULT=sleep_after_lock` holds the lock 3 s longer.

use std::cell::RefCell;
use std::fs::File;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use crate::error::SceneError;

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SceneError + '_ {
    move |source| SceneError::Io { path: path.into(), source }
}

/// Folder of the lock files, inside `--out`.
pub const LOCK_DIR: &str = ".locks";

thread_local! {
    /// The scene file this thread is running (for the CLI's panic report).
    static CURRENT_SCENE: RefCell<Option<PathBuf>> = const { RefCell::new(None) };
    /// The `.failed` folder the last dropped, uncommitted [`Staging`] of this
    /// thread left (read by [`keep_failure`]).
    static LAST_FAILED: RefCell<Option<PathBuf>> = const { RefCell::new(None) };
}

/// Version of the `summary.json` layout shared by every scene kind
/// ([`Staging::finish`]; 2: `schema_version` and `units` added; 3: `title`).
pub const SUMMARY_SCHEMA_VERSION: u32 = 3;

/// A scene's output folder under construction (see the module docs).
pub(crate) struct Staging {
    /// The staging folder the run writes into.
    pub(crate) dir: PathBuf,
    root: PathBuf,
    name: String,
    tag: String,
    committed: bool,
    /// Animate `frames/` into `animation.gif` at [`Staging::finish`].
    gif: Option<renders::GifOptions>,
    /// Held (locked) for the whole run; released when dropped.
    _lock: File,
}

/// Aborts the process when `MECHLAB_FAULT` names `point` (test hook);
/// `MECHLAB_FAULT=sleep_after_lock` instead pauses 3 s once the lock is held.
fn fault(point: &str) {
    match std::env::var("MECHLAB_FAULT") {
        Ok(v) if v == point && point == "sleep_after_lock" => std::thread::sleep(std::time::Duration::from_secs(3)),
        Ok(v) if v == point => {
            eprintln!("mechlab: MECHLAB_FAULT={point}: aborting here (test hook)");
            std::process::abort();
        }
        _ => {}
    }
}

/// True when a process with id `pid` runs on this machine (Linux: `/proc`;
/// elsewhere assumed running, so leftovers are kept).
fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    if cfg!(target_os = "linux") {
        Path::new("/proc").join(pid.to_string()).exists()
    } else {
        true
    }
}

/// A per-run unique tag `<pid>-<nonce>` (nonce: time and a process-wide counter).
fn run_tag() -> String {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    let k = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("{}-{:08x}{k}", std::process::id(), nanos)
}

/// The pid of a leftover `<name><suffix><pid>-<nonce>` entry, if `entry` is one.
fn leftover_pid(entry: &str, name: &str, suffix: &str) -> Option<u32> {
    let rest = entry.strip_prefix(name)?.strip_prefix(suffix)?;
    rest.split('-').next()?.parse().ok()
}

/// Takes the exclusive lock of scene `name` under `root`, or says which
/// process holds it.
fn lock(root: &Path, name: &str) -> Result<File, SceneError> {
    let dir = root.join(LOCK_DIR);
    std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
    let path = dir.join(format!("{name}.lock"));
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(io_err(&path))?;
    match fs4::FileExt::try_lock(&file) {
        Ok(()) => {}
        Err(fs4::TryLockError::WouldBlock) => {
            let mut holder = String::new();
            let _ = file.read_to_string(&mut holder);
            let holder = holder.trim();
            let who = if holder.is_empty() { "another process".to_string() } else { format!("process {holder}") };
            return Err(SceneError::Busy {
                path: root.join(name),
                message: format!(
                    "{who} is running scene {name:?} into this output folder (lock {}); wait for it to finish or pass another --out",
                    path.display()
                ),
            });
        }
        Err(fs4::TryLockError::Error(e)) => return Err(io_err(&path)(e)),
    }
    let record = |f: &mut File| -> std::io::Result<()> {
        f.set_len(0)?;
        f.rewind()?;
        writeln!(f, "{}", std::process::id())?;
        f.flush()
    };
    record(&mut file).map_err(io_err(&path))?;
    Ok(file)
}

/// Under the lock of `name`: restores an old folder a kill left aside, and
/// removes staging/aside folders of dead runs, naming each on stderr.
fn clean_leftovers(root: &Path, name: &str) -> Result<(), SceneError> {
    let final_dir = root.join(name);
    let Ok(entries) = std::fs::read_dir(root) else { return Ok(()) };
    let mut entries: Vec<String> = entries.filter_map(|e| e.ok()?.file_name().into_string().ok()).collect();
    entries.sort();
    for entry in entries {
        let path = root.join(&entry);
        let (pid, kind) = if let Some(pid) = leftover_pid(&entry, name, ".partial-") {
            (pid, "staging folder")
        } else if let Some(pid) = leftover_pid(&entry, name, ".old-") {
            (pid, "set-aside old folder")
        } else {
            continue;
        };
        if process_alive(pid) {
            eprintln!("mechlab: leaving {} ({kind} of running process {pid})", path.display());
            continue;
        }
        if kind == "set-aside old folder" && !final_dir.exists() {
            eprintln!(
                "mechlab: {} is the complete previous output, set aside by process {pid} which was killed before committing; restoring it as {}",
                path.display(),
                final_dir.display()
            );
            std::fs::rename(&path, &final_dir).map_err(io_err(&final_dir))?;
            continue;
        }
        eprintln!("mechlab: removing {} ({kind} left by process {pid}, no longer running)", path.display());
        std::fs::remove_dir_all(&path).map_err(io_err(&path))?;
    }
    Ok(())
}

/// Replaces `final_dir` by `new` by rename-swap (old → `aside`, new → final,
/// remove aside), so the complete old or the complete new folder always exists.
fn swap_in(new: &Path, final_dir: &Path, aside: &Path) -> Result<(), SceneError> {
    let had_old = final_dir.exists();
    if had_old {
        std::fs::rename(final_dir, aside).map_err(io_err(final_dir))?;
        fault("after_aside");
    }
    std::fs::rename(new, final_dir).map_err(io_err(final_dir))?;
    fault("after_commit");
    if had_old {
        std::fs::remove_dir_all(aside).map_err(io_err(aside))?;
    }
    Ok(())
}

impl Staging {
    /// Locks scene `name` under `root`, cleans leftovers of killed runs and
    /// creates this run's empty staging folder (with `frames/`).
    pub(crate) fn new(root: &Path, name: &str, with_frames: bool) -> Result<Staging, SceneError> {
        crate::error::check_name(Path::new(name), name)?;
        std::fs::create_dir_all(root).map_err(io_err(root))?;
        let lock = lock(root, name)?;
        fault("sleep_after_lock");
        clean_leftovers(root, name)?;
        let tag = run_tag();
        let dir = root.join(format!("{name}.partial-{tag}"));
        std::fs::create_dir(&dir).map_err(io_err(&dir))?;
        let staging = Staging { dir, root: root.into(), name: name.into(), tag, committed: false, gif: None, _lock: lock };
        if with_frames {
            let f = staging.dir.join("frames");
            std::fs::create_dir_all(&f).map_err(io_err(&f))?;
        }
        Ok(staging)
    }

    /// With `[output] gif = true`, [`Staging::finish`] also writes
    /// `animation.gif` from the frames, in real time: `frame_rate` fps, or
    /// every k-th frame at `frame_rate / k` ≤ 50 fps (GIF delays are whole
    /// centiseconds, ≥ 2 cs).
    pub(crate) fn animated(mut self, output: &crate::scene::Output) -> Staging {
        if output.gif && output.frame_rate > 0.0 {
            let step = (output.frame_rate / 50.0).ceil().max(1.0) as usize;
            self.gif = Some(renders::GifOptions { fps: output.frame_rate / step as f64, frame_step: step, ..Default::default() });
        }
        self
    }

    /// `animation.gif` of the frames written so far (none: no file).
    fn write_gif(&self, opts: &renders::GifOptions) -> Result<(), SceneError> {
        let files = frame_files(&self.dir.join("frames"));
        if files.is_empty() {
            return Ok(());
        }
        renders::save_gif_from_files(&files, &self.dir.join("animation.gif"), opts)
            .map(|_| ())
            .map_err(|source| SceneError::Render { scene: self.name.clone(), source })
    }

    /// Writes `summary` as the folder's `summary.json` (pretty JSON, newline
    /// at the end) in the one summary schema of every scene kind:
    /// `schema_version` ([`SUMMARY_SCHEMA_VERSION`]) first, the scene's
    /// `title` (as its frames and plots show it, [`crate::draw::title_of`]),
    /// the kind's fields, then `units` (the unit of every numeric figure,
    /// [`crate::units::figures_of`]); then [`Staging::commit`]s the folder.
    pub(crate) fn finish<T: serde::Serialize>(self, title: &str, summary: &T) -> Result<PathBuf, SceneError> {
        #[derive(serde::Serialize)]
        struct Versioned<'a, T> {
            schema_version: u32,
            title: &'a str,
            #[serde(flatten)]
            summary: &'a T,
            units: std::collections::BTreeMap<String, &'static str>,
        }
        let units = crate::units::figures_of(&serde_json::to_value(summary).expect("summary serialises"));
        if let Some(opts) = &self.gif {
            self.write_gif(opts)?;
        }
        let versioned = Versioned { schema_version: SUMMARY_SCHEMA_VERSION, title, summary, units };
        let json = serde_json::to_string_pretty(&versioned).expect("summary serialises");
        write_atomic(&self.dir.join("summary.json"), format!("{json}\n").as_bytes())?;
        self.commit()
    }

    /// Replaces `<root>/<name>/` by the finished folder (rename-swap).
    pub(crate) fn commit(mut self) -> Result<PathBuf, SceneError> {
        fault("after_stage");
        let final_dir = self.root.join(&self.name);
        let aside = self.root.join(format!("{}.old-{}", self.name, self.tag));
        swap_in(&self.dir, &final_dir, &aside)?;
        self.committed = true;
        Ok(final_dir)
    }
}

impl Drop for Staging {
    /// An uncommitted run (error or panic) keeps its folder as `<name>.failed/`.
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let failed = self.root.join(format!("{}.failed", self.name));
        let aside = self.root.join(format!("{}.old-{}-failed", self.name, self.tag));
        let summary = serde_json::json!({
            "scene": self.name,
            "passed": false,
            "error": if std::thread::panicking() { "internal error (panic), please report" } else { "the run stopped with an error (see stderr)" },
        });
        let _ = write_atomic(&self.dir.join("summary.json"), format!("{summary:#}\n").as_bytes());
        if swap_in(&self.dir, &failed, &aside).is_ok() {
            LAST_FAILED.with(|f| *f.borrow_mut() = Some(failed));
        }
    }
}

/// Passes `result` through; on an error, writes it into the `summary.json`
/// of the `<name>.failed/` folder the run's [`Staging`] just left (if any),
/// and names that folder in the error.
pub(crate) fn keep_failure<T>(result: Result<T, SceneError>) -> Result<T, SceneError> {
    let failed = LAST_FAILED.with(|f| f.borrow_mut().take());
    let Err(error) = result else { return result };
    let Some(failed) = failed else { return Err(error) };
    let scene = failed.file_name().and_then(|n| n.to_str()).and_then(|n| n.strip_suffix(".failed")).unwrap_or("");
    let summary = serde_json::json!({ "scene": scene, "passed": false, "error": error.to_string() });
    let _ = write_atomic(&failed.join("summary.json"), format!("{summary:#}\n").as_bytes());
    Err(SceneError::Failed { kept: failed, error: Box::new(error) })
}

/// Clears the record of a `.failed` folder before a run of the scene file
/// `scene` (so [`keep_failure`] only reports the folder of the run it
/// wraps) and records `scene` as this thread's [`current_scene`].
pub(crate) fn start_run(scene: &Path) {
    LAST_FAILED.with(|f| *f.borrow_mut() = None);
    CURRENT_SCENE.with(|c| *c.borrow_mut() = Some(scene.into()));
}

/// The scene file this thread last started to load or run (named in the
/// CLI's report of an internal error).
pub fn current_scene() -> Option<PathBuf> {
    CURRENT_SCENE.with(|c| c.borrow().clone())
}

/// Records `scene` as this thread's [`current_scene`] (while loading it).
pub fn set_current_scene(scene: &Path) {
    CURRENT_SCENE.with(|c| *c.borrow_mut() = Some(scene.into()));
}

/// A progress line on stderr at most every [`ProgressLine::EVERY`] for long
/// runs when stderr is not a terminal (logs of batch jobs show the run is alive).
pub struct ProgressLine {
    scene: String,
    started: std::time::Instant,
    last: std::time::Instant,
}

impl ProgressLine {
    /// Interval between lines.
    pub const EVERY: std::time::Duration = std::time::Duration::from_secs(5);

    /// Progress of scene `scene`, starting now.
    pub fn new(scene: &str) -> ProgressLine {
        let now = std::time::Instant::now();
        ProgressLine { scene: scene.into(), started: now, last: now }
    }

    /// Reports `fraction` ∈ [0, 1] done; prints when [`ProgressLine::EVERY`] has passed.
    pub fn update(&mut self, fraction: f64) {
        if self.last.elapsed() >= Self::EVERY {
            self.last = std::time::Instant::now();
            eprintln!("  {}: {:.0} % after {:.0} s", self.scene, 100.0 * fraction, self.started.elapsed().as_secs_f64());
        }
    }
}

/// The `*.png` frames in `dir`, in order (their names are zero-padded
/// numbers); empty when `dir` does not exist.
pub fn frame_files(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(entries) => entries.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "png")).collect(),
        Err(_) => Vec::new(),
    };
    files.sort();
    files
}

/// A `log.csv` written row by row as a run goes (inside a [`Staging`]
/// folder, which makes it whole or not at all), so its memory does not grow
/// with the run's duration. Records go through the `csv` crate; every
/// number is written by [`log_number`] (the one number law of the logs).
pub struct LogFile {
    out: csv::Writer<File>,
    path: PathBuf,
    columns: usize,
}

impl LogFile {
    /// Creates (truncates) `path` and writes the header record `columns`
    /// (names in `snake_case`, one index suffix `_1`, `_2`, … per joint,
    /// [`indexed`]).
    pub fn create<S: AsRef<str>>(path: &Path, columns: &[S]) -> Result<LogFile, SceneError> {
        let file = File::create(path).map_err(io_err(path))?;
        let out = csv::WriterBuilder::new().buffer_capacity(1 << 16).from_writer(file);
        let mut log = LogFile { out, path: path.to_path_buf(), columns: columns.len() };
        log.out.write_record(columns.iter().map(|c| c.as_ref())).map_err(|e| log.err(e))?;
        Ok(log)
    }

    /// Appends one record: `values`, one per column, by [`log_number`].
    /// Allocation-free (the writer's buffer is reused).
    pub fn row(&mut self, values: &[f64]) -> Result<(), SceneError> {
        debug_assert_eq!(values.len(), self.columns, "{}: a row of {} values for {} columns", self.path.display(), values.len(), self.columns);
        let mut buf = zmij::Buffer::new();
        for &x in values {
            let r = self.out.write_field(log_number(&mut buf, x));
            r.map_err(|e| self.err(e))?;
        }
        let r = self.out.write_record(None::<&[u8]>);
        r.map_err(|e| self.err(e))
    }

    /// Flushes and closes the file.
    pub fn finish(mut self) -> Result<(), SceneError> {
        let r = self.out.flush();
        r.map_err(io_err(&self.path))
    }

    fn err(&self, e: csv::Error) -> SceneError {
        io_err(&self.path)(std::io::Error::other(e))
    }
}

/// The one number law of `log.csv`: the shortest decimal that reads back
/// to the same `f64` (Schubfach, the `zmij` crate: `8.6e-18`, not
/// `0.0000000000000000086`); integers without a fraction (`3`, not `3.0`);
/// never `-0`; `NaN`, `inf`, `-inf` for non-finite values.
pub fn log_number(buf: &mut zmij::Buffer, x: f64) -> &str {
    let x = if x == 0.0 { 0.0 } else { x };
    let s = buf.format(x);
    s.strip_suffix(".0").unwrap_or(s)
}

/// Column names `{name}_1` … `{name}_{n}`: one per joint (or wire, finger).
pub fn indexed(name: &str, n: usize) -> impl Iterator<Item = String> + '_ {
    (1..=n).map(move |i| format!("{name}_{i}"))
}

/// Writes `bytes` to `path` via a temporary sibling and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SceneError> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    std::fs::write(&tmp, bytes).map_err(io_err(&tmp))?;
    std::fs::rename(&tmp, path).map_err(io_err(path))
}
