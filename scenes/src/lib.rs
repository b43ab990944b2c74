//! # scenes — scene files, the catalog and the runner
//!
//! A scene is a TOML file ([`scene::Scene`]): mechanism, initial state,
//! reference, controller, simulation rates, outputs and **checks**. The
//! [`runner`] wires the three other crates together — `mechanics` controls,
//! `sim` simulates, `renders` draws — and writes `out/<scene>/` atomically.
//! A scene with a `[task]` is a §9 contact task ([`contact`]: press, slide,
//! guarded move, with environment boxes, a hand collider, a force sensor and
//! abnormal-stop limits); [`compare`] runs one task with several controllers.
//! A serial-arm scene whose `[task]` is a hand path (`kind = "line"` or
//! `"circle"`) runs it on a redundant arm with several §8 redundancy
//! resolutions side by side (`[redundancy]`, [`redundancy`]).
//! [`figures`] is the figure book: a checked, slide-ready figure for every
//! section of the book, each made by a file under `scenes/figures/`.

pub mod batch;
pub mod catalog;
pub mod chapter7;
pub mod compare;
pub mod contact;
pub mod controllers;
pub mod draw;
pub mod error;
pub mod figures;
pub mod guard;
pub mod gripper;
pub mod hardware;
pub mod html;
pub mod loops;
pub mod model_file;
pub mod output;
pub mod redundancy;
pub mod results;
pub mod runner;
pub mod scene;
pub mod schema;
pub mod shard;
pub mod sweep;
pub mod teach;
pub mod units;

pub use error::{SceneError, SceneFile};
pub use runner::{run_scene, RunOptions, SceneSummary};
pub use scene::Scene;
