//! Runs a list of scenes of any kind as one batch: the thin common
//! interface over today's runners ([`run_any`] → [`RunSummary`]), a pool of
//! `jobs` workers sharing one GPU device, and one [`SceneOutcome`] per scene.
//! A scene that errors is recorded as that scene's error and the batch goes
//! on (unless `fail_fast`); outputs do not depend on the number of workers
//! (each scene writes only its own folder, and outcomes are returned in
//! work-list order).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use crate::catalog::AnyScene;
use crate::error::SceneError;
use crate::results::SceneOutcome;
use crate::runner::{CheckResult, FrameRenderer, RunOptions, SharedGpu};

/// What every runner's summary has in common.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Every check.
    pub checks: Vec<CheckResult>,
    /// True when every check passed.
    pub passed: bool,
    /// Simulated time \[s\].
    pub duration: f64,
    /// PNG frames written.
    pub frames: usize,
    /// The scene folder.
    pub out_dir: PathBuf,
}

impl From<crate::runner::SceneSummary> for RunSummary {
    fn from(s: crate::runner::SceneSummary) -> RunSummary {
        RunSummary { checks: s.checks, passed: s.passed, duration: s.duration, frames: s.frames, out_dir: s.out_dir }
    }
}

impl From<crate::chapter7::Chapter7Summary> for RunSummary {
    fn from(s: crate::chapter7::Chapter7Summary) -> RunSummary {
        RunSummary { checks: s.checks, passed: s.passed, duration: s.duration, frames: s.frames, out_dir: s.out_dir }
    }
}

impl From<crate::redundancy::RedundancySummary> for RunSummary {
    fn from(s: crate::redundancy::RedundancySummary) -> RunSummary {
        RunSummary { checks: s.checks, passed: s.passed, duration: s.duration, frames: s.frames, out_dir: s.out_dir }
    }
}

/// Scene kind as `results.json` names it: `arm`, `contact`, `chapter7`, `gripper`, `redundancy`.
pub fn kind(scene: &AnyScene) -> &'static str {
    match scene {
        AnyScene::Arm(s) if s.task.is_some() => "contact",
        AnyScene::Arm(_) => "arm",
        AnyScene::Chapter7(_) => "chapter7",
        AnyScene::Gripper(_) => "gripper",
        AnyScene::Redundancy(_) => "redundancy",
    }
}

/// Runs one scene of any kind into `<out>/<name>/`; `progress` gets the
/// fraction done (0..=1) from the runners that report it (arm, contact).
pub fn run_any(
    scene: &AnyScene,
    out: &Path,
    frames: bool,
    renderer: &mut FrameRenderer,
    progress: &mut dyn FnMut(f64),
) -> Result<RunSummary, SceneError> {
    Ok(match scene {
        AnyScene::Arm(s) => {
            let opts = RunOptions { out: out.to_path_buf(), frames };
            crate::runner::run_scene(s, &opts, renderer, progress)?.into()
        }
        AnyScene::Chapter7(s) => crate::chapter7::run_chapter7(s, out, frames, renderer, progress)?.into(),
        AnyScene::Gripper(s) => crate::gripper::run_gripper(s, out, frames, renderer, progress)?.into(),
        AnyScene::Redundancy(s) => crate::redundancy::run_redundancy(s, out, frames, renderer, progress)?.into(),
    })
}

/// How to run a batch.
#[derive(Debug, Clone)]
pub struct BatchOptions {
    /// Output root; scene `s` writes `<out>/<s>/`.
    pub out: PathBuf,
    /// Render frames.
    pub frames: bool,
    /// Worker threads (at least 1).
    pub jobs: usize,
    /// Stop starting scenes after the first error or failed check.
    pub fail_fast: bool,
}

/// One scene of the work list: the scene and its position in the full
/// (unsharded) list.
#[derive(Debug, Clone)]
pub struct WorkItem {
    /// The scene.
    pub scene: AnyScene,
    /// Position in the full work list (0-based).
    pub position: usize,
}

/// What a batch tells its caller while it runs (from worker threads).
pub enum Event<'a> {
    /// Scene number `done`+1 of `total` starts.
    Started {
        /// The scene.
        scene: &'a AnyScene,
        /// 1-based number of the scene in this batch.
        number: usize,
        /// Scenes in this batch.
        total: usize,
    },
    /// Fraction done of a running scene (every kind reports it).
    Progress {
        /// The scene.
        scene: &'a AnyScene,
        /// 0..=1.
        fraction: f64,
    },
    /// A scene finished (any verdict).
    Finished {
        /// Its outcome.
        outcome: &'a SceneOutcome,
        /// Scenes finished so far, this one included.
        done: usize,
        /// Scenes in this batch.
        total: usize,
    },
}

/// Runs `items` with `opts.jobs` workers (each with its own renderer on one
/// shared GPU device) and returns one outcome per item, in `items` order;
/// items not started because of `fail_fast` are left out. `events` is
/// called from the workers.
pub fn run_batch(items: &[WorkItem], opts: &BatchOptions, events: &(dyn Fn(Event) + Sync)) -> Vec<SceneOutcome> {
    let gpu = SharedGpu::default();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let slots: Mutex<Vec<Option<SceneOutcome>>> = Mutex::new(vec![None; items.len()]);
    let total = items.len();
    let worker = || {
        let mut renderer = FrameRenderer::sharing(&gpu);
        loop {
            if stop.load(Ordering::SeqCst) {
                return;
            }
            let i = next.fetch_add(1, Ordering::SeqCst);
            let Some(item) = items.get(i) else { return };
            let scene = &item.scene;
            events(Event::Started { scene, number: i + 1, total });
            let started = Instant::now();
            // A panic in one scene is that scene's error; its renderer is not reused.
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                run_any(scene, &opts.out, opts.frames, &mut renderer, &mut |fraction| {
                    events(Event::Progress { scene, fraction })
                })
                .map_err(|e| error_chain(&e))
            }))
            .unwrap_or_else(|panic| {
                renderer = FrameRenderer::sharing(&gpu);
                let msg = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown payload".into());
                Err(format!("panicked: {msg}"))
            });
            let secs = started.elapsed().as_secs_f64();
            let (name, file, kind) = (scene.name(), scene.path(), kind(scene));
            let outcome = match result {
                Ok(run) => SceneOutcome::finished(name, file, kind, item.position, &run, &opts.out, secs),
                Err(e) => SceneOutcome::errored(name, file, kind, item.position, e, secs),
            };
            if opts.fail_fast && outcome.verdict != crate::results::Verdict::Pass {
                stop.store(true, Ordering::SeqCst);
            }
            let d = done.fetch_add(1, Ordering::SeqCst) + 1;
            events(Event::Finished { outcome: &outcome, done: d, total });
            slots.lock().unwrap_or_else(std::sync::PoisonError::into_inner)[i] = Some(outcome);
        }
    };
    let jobs = opts.jobs.clamp(1, items.len().max(1));
    std::thread::scope(|s| {
        for _ in 1..jobs {
            s.spawn(worker);
        }
        worker();
    });
    slots.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner).into_iter().flatten().collect()
}

/// `e` and its sources, `: `-separated.
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(x) = src {
        let part = x.to_string();
        if !s.contains(&part) {
            s.push_str(": ");
            s.push_str(&part);
        }
        src = x.source();
    }
    s
}
