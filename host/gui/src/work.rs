//! Work off the UI thread — detection, a full render, a whole chain —
//! through the host's own [`Plan::run`], with the window's [`Frontend`]:
//! progress and log lines into shared state the window draws, and a cancel
//! flag its button (or a newer edit) sets.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::sync::{Arc, Mutex};

use restyle_host::pipeline::Plan;
use restyle_host::registry::Registry;
use restyle_host::services::{Frontend, Services, level};
use restyle_sdk::Document;

/// What running work has reported so far.
#[derive(Clone, Debug, Default)]
pub struct Progress {
    /// 0..=1 of the current step.
    pub fraction: f32,
    /// The step and what it is doing.
    pub message: String,
    /// Log lines `(level, text)`.
    pub lines: Vec<(u8, String)>,
}

/// The window's frontend: shared progress, a cancel flag, and a repaint
/// request so the window shows progress as it comes.
pub struct WindowFrontend {
    progress: Arc<Mutex<Progress>>,
    cancel: Arc<AtomicBool>,
    repaint: Option<egui::Context>,
}

impl Frontend for WindowFrontend {
    fn progress(&self, label: &str, fraction: f32, message: &str) {
        if let Ok(mut p) = self.progress.lock() {
            p.fraction = fraction;
            p.message = format!("{label}: {message}");
        }
        if let Some(c) = &self.repaint {
            c.request_repaint();
        }
    }

    fn log(&self, label: &str, lvl: u8, message: &str) {
        if lvl > level::INFO {
            return;
        }
        if let Ok(mut p) = self.progress.lock() {
            p.lines.push((lvl, format!("{label}: {message}")));
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// What a piece of work is for, so the window knows what to do with it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Purpose {
    /// `detect`: its curves replace the window's.
    Detect,
    /// The exact warp of the current edit.
    Render,
    /// The whole chain, for the result view.
    Chain,
}

/// Work running on its own thread.
pub struct Job {
    /// What it is for.
    pub purpose: Purpose,
    /// The edit generation it was started for (a newer edit makes it stale).
    pub generation: u64,
    progress: Arc<Mutex<Progress>>,
    cancel: Arc<AtomicBool>,
    done: Receiver<Result<Document, String>>,
}

impl Job {
    /// Run `plan` on `doc` with the host's pipeline code.
    pub fn spawn(
        registry: Arc<Registry>,
        plan: Plan,
        doc: Document,
        purpose: Purpose,
        generation: u64,
        repaint: Option<egui::Context>,
    ) -> Self {
        let progress = Arc::new(Mutex::new(Progress::default()));
        let cancel = Arc::new(AtomicBool::new(false));
        let (tx, done) = channel();
        let frontend: Arc<dyn Frontend> = Arc::new(WindowFrontend {
            progress: progress.clone(),
            cancel: cancel.clone(),
            repaint: repaint.clone(),
        });
        std::thread::Builder::new()
            .name(format!("restyle {purpose:?}"))
            .spawn(move || {
                let make = |label: &str| Services::new(label, frontend.clone());
                // A host bug must not take the window (and the user's
                // work) down: it becomes an error like any other.
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    plan.run(&registry, doc, "picture", &make)
                }));
                let r = match r {
                    Ok(r) => r.map_err(|e| e.to_string()),
                    Err(_) => Err("internal error (panic) while running the chain".to_owned()),
                };
                let _ = tx.send(r);
                if let Some(c) = repaint {
                    c.request_repaint();
                }
            })
            .expect("a thread starts");
        Self {
            purpose,
            generation,
            progress,
            cancel,
            done,
        }
    }

    /// Ask it to stop (it does at the filter's next check).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Whether it was asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// What it reported so far.
    pub fn progress(&self) -> Progress {
        self.progress.lock().map(|p| p.clone()).unwrap_or_default()
    }

    /// Its result once it ended.
    pub fn poll(&self) -> Option<Result<Document, String>> {
        match self.done.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err("the work thread ended".into())),
        }
    }

    /// Wait for the result (tests and scripts).
    pub fn wait(&self) -> Result<Document, String> {
        self.done
            .recv()
            .unwrap_or_else(|_| Err("the work thread ended".into()))
    }
}
