//! Pipelined frame output: render on the calling thread, read back one frame
//! behind, composite labels and encode PNGs on worker threads.

use crate::camera::Camera;
use crate::gpu::{Frame, Renderer};
use crate::png::save_png_atomic;
use crate::scene::DrawList;
use crate::RenderError;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

type Job = (Frame, PathBuf);

/// Writes many frames as PNG files at sustained throughput: each
/// [`FrameSink::render_to_file`] submits its frame to the GPU and returns
/// while the previous frame is read back and handed to a worker thread that
/// draws its labels and encodes it ([`save_png_atomic`]). At most
/// `2 × workers` encoded-but-unwritten frames are queued (back-pressure), so
/// memory stays bounded. Call [`FrameSink::finish`] to flush, join the
/// workers and learn of any error; dropping the sink also flushes but
/// discards errors.
pub struct FrameSink {
    renderer: Option<Renderer>,
    paths: VecDeque<PathBuf>,
    tx: Option<SyncSender<Job>>,
    workers: Vec<JoinHandle<()>>,
    error: Arc<Mutex<Option<RenderError>>>,
    written: Arc<Mutex<usize>>,
}

impl FrameSink {
    /// A sink with one encoding thread (right for a 2-core machine, where the
    /// software rasteriser uses the other core).
    pub fn new(renderer: Renderer) -> FrameSink {
        FrameSink::with_workers(renderer, 1)
    }

    /// A sink with `workers` (≥ 1) encoding threads.
    pub fn with_workers(renderer: Renderer, workers: usize) -> FrameSink {
        let n = workers.max(1);
        let (tx, rx) = sync_channel::<Job>(2 * n);
        let rx: Arc<Mutex<Receiver<Job>>> = Arc::new(Mutex::new(rx));
        let error = Arc::new(Mutex::new(None));
        let written = Arc::new(Mutex::new(0usize));
        let workers = (0..n)
            .map(|i| {
                let (rx, error, written) = (rx.clone(), error.clone(), written.clone());
                std::thread::Builder::new()
                    .name(format!("renders-png-{i}"))
                    .spawn(move || loop {
                        let job = rx.lock().unwrap().recv();
                        let Ok((frame, path)) = job else { break };
                        let img = frame.into_image();
                        match save_png_atomic(&img, &path) {
                            Ok(()) => *written.lock().unwrap() += 1,
                            Err(e) => {
                                let mut slot = error.lock().unwrap();
                                if slot.is_none() {
                                    *slot = Some(e);
                                }
                            }
                        }
                    })
                    .expect("spawn PNG worker")
            })
            .collect();
        FrameSink { renderer: Some(renderer), paths: VecDeque::new(), tx: Some(tx), workers, error, written }
    }

    /// The renderer (e.g. for [`Renderer::size`]). Rendering through it
    /// directly with [`Renderer::render`] is fine between sink calls.
    pub fn renderer(&mut self) -> &mut Renderer {
        self.renderer.as_mut().expect("renderer present until finish")
    }

    /// Submits `list` seen by `camera`; its PNG (with labels) will be written
    /// atomically to `path` (directory must exist) by a worker. Returns once
    /// the frame is submitted and the previous one handed to a worker.
    /// Returns the first error any earlier frame met (the frame is then not
    /// submitted).
    pub fn render_to_file(&mut self, list: &DrawList, camera: &Camera, path: impl Into<PathBuf>) -> Result<(), RenderError> {
        if let Some(e) = self.error.lock().unwrap().take() {
            return Err(e);
        }
        let prev = self.renderer().render_pipelined(list, camera)?;
        self.paths.push_back(path.into());
        if let Some(f) = prev {
            self.hand_over(f)?;
        }
        Ok(())
    }

    fn hand_over(&mut self, f: Frame) -> Result<(), RenderError> {
        let path = self.paths.pop_front().expect("one path per submitted frame");
        self.tx
            .as_ref()
            .expect("sender present until finish")
            .send((f, path))
            .map_err(|_| RenderError::Worker("PNG worker threads have stopped".into()))
    }

    /// Number of PNG files written so far.
    pub fn frames_written(&self) -> usize {
        *self.written.lock().unwrap()
    }

    fn shutdown(&mut self) -> Result<(), RenderError> {
        let mut result = Ok(());
        if let Some(r) = self.renderer.as_mut() {
            match r.flush() {
                Ok(Some(f)) => result = self.hand_over(f),
                Ok(None) => {}
                Err(e) => result = Err(e),
            }
        }
        self.tx = None; // workers drain the queue and stop
        for w in self.workers.drain(..) {
            if w.join().is_err() && result.is_ok() {
                result = Err(RenderError::Worker("a PNG worker panicked".into()));
            }
        }
        if let Some(e) = self.error.lock().unwrap().take() {
            result = result.and(Err(e));
        }
        result
    }

    /// Renders and writes the frame still in flight, waits for all files to
    /// be written, and returns the renderer and the number of files written,
    /// or the first error.
    pub fn finish(mut self) -> Result<(Renderer, usize), RenderError> {
        self.shutdown()?;
        let n = self.frames_written();
        Ok((self.renderer.take().expect("renderer present"), n))
    }
}

impl Drop for FrameSink {
    fn drop(&mut self) {
        if !self.workers.is_empty() {
            let _ = self.shutdown();
        }
    }
}
