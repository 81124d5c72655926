//! The host services a running filter reaches through the ABI — progress,
//! cancellation and logging — behind a [`Frontend`] each front end supplies.
//!
//! The command line's frontend is [`crate::terminal::Terminal`] (indicatif
//! bars, stderr); the window supplies its own (a progress bar in the status
//! line, a log panel, a cancel button). Registry, pipeline and jobs only see
//! [`Services`], so neither front end re-implements a step.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use abi_stable::std_types::RStr;
use restyle_sdk::ffi::HostApi;

/// Log levels as the ABI numbers them (`0` error … `3` debug).
pub mod level {
    /// Something failed.
    pub const ERROR: u8 = 0;
    /// Worth the user's attention; work went on.
    pub const WARNING: u8 = 1;
    /// What was done.
    pub const INFO: u8 = 2;
    /// For whoever debugs a filter.
    pub const DEBUG: u8 = 3;

    /// The level's name, as log lines print it.
    pub fn name(level: u8) -> &'static str {
        match level {
            ERROR => "error",
            WARNING => "warning",
            INFO => "info",
            _ => "debug",
        }
    }
}

/// What a front end offers running work: where progress and log lines go,
/// and whether the user asked to stop. Called from worker threads.
pub trait Frontend: Send + Sync {
    /// `label` (file and filter) is `fraction` (0..=1) done, now at `message`.
    fn progress(&self, label: &str, fraction: f32, message: &str);
    /// A log line at a [`level`].
    fn log(&self, label: &str, level: u8, message: &str);
    /// Whether the user asked to stop.
    fn cancelled(&self) -> bool;
}

/// A frontend that shows nothing and stops when its flag is set: for tests,
/// scripts and background work whose result is all that matters. Log lines
/// are kept, so a caller can show them afterwards.
#[derive(Default)]
pub struct Quiet {
    cancel: Arc<AtomicBool>,
    lines: std::sync::Mutex<Vec<(u8, String)>>,
}

impl Quiet {
    /// Stopped when `cancel` is set.
    pub fn with_cancel(cancel: Arc<AtomicBool>) -> Self {
        Self {
            cancel,
            lines: Default::default(),
        }
    }

    /// The log lines so far, with their level, as `label: message`.
    pub fn lines(&self) -> Vec<(u8, String)> {
        self.lines.lock().map(|l| l.clone()).unwrap_or_default()
    }
}

impl Frontend for Quiet {
    fn progress(&self, _: &str, _: f32, _: &str) {}

    fn log(&self, label: &str, level: u8, message: &str) {
        if let Ok(mut l) = self.lines.lock() {
            l.push((level, format!("{label}: {message}")));
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// Services for one filter call: a label (file and filter) and the
/// frontend its calls go to.
#[derive(Clone)]
pub struct Services {
    label: String,
    frontend: Arc<dyn Frontend>,
}

impl Services {
    /// Services whose progress and log lines carry `label`.
    pub fn new(label: impl Into<String>, frontend: Arc<dyn Frontend>) -> Self {
        Self {
            label: label.into(),
            frontend,
        }
    }

    /// Whether the user asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.frontend.cancelled()
    }

    /// Progress in `0..=1` with a short message.
    pub fn progress(&self, fraction: f32, message: &str) {
        self.frontend
            .progress(&self.label, fraction.clamp(0.0, 1.0), message);
    }

    /// A log line at a [`level`] from the host itself.
    pub fn print(&self, level: u8, message: &str) {
        self.frontend.log(&self.label, level, message);
    }
}

impl HostApi for Services {
    fn progress(&self, fraction: f32, message: RStr<'_>) {
        self.frontend
            .progress(&self.label, fraction.clamp(0.0, 1.0), message.as_str());
    }

    fn cancelled(&self) -> bool {
        self.is_cancelled()
    }

    fn log(&self, level: u8, message: RStr<'_>) {
        self.print(level, message.as_str());
    }
}
