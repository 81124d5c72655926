//! The host services a running filter reaches through the ABI: progress,
//! cancellation and logging.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use abi_stable::std_types::RStr;
use indicatif::ProgressBar;
use restyle_sdk::ffi::HostApi;

/// How much the host prints to stderr.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verbosity {
    /// Errors only.
    Quiet,
    /// Errors and warnings (the default).
    Normal,
    /// Plus informational lines.
    Verbose,
    /// Plus debug lines.
    Debug,
}

impl Verbosity {
    fn allows(self, level: u8) -> bool {
        let max = match self {
            Verbosity::Quiet => 0,
            Verbosity::Normal => 1,
            Verbosity::Verbose => 2,
            Verbosity::Debug => 3,
        };
        level <= max
    }
}

/// Services for one filter call.
pub struct Services {
    label: String,
    verbosity: Verbosity,
    bar: Option<ProgressBar>,
    /// Whether filter progress moves the bar (one file) or only its
    /// message (a batch, whose bar counts files).
    bar_tracks_progress: bool,
    cancel: Arc<AtomicBool>,
}

impl Services {
    /// Services whose log lines start with `label` (file and filter).
    pub fn new(label: impl Into<String>, verbosity: Verbosity) -> Self {
        Self {
            label: label.into(),
            verbosity,
            bar: None,
            bar_tracks_progress: false,
            cancel: Arc::new(AtomicBool::new(false)),
        }
    }

    /// Show the filter's progress on this bar (positions 0..=1000).
    pub fn with_bar(mut self, bar: ProgressBar) -> Self {
        self.bar = Some(bar);
        self.bar_tracks_progress = true;
        self
    }

    /// Show the filter's progress only as this bar's message (the bar's
    /// position belongs to someone else, e.g. a batch's file count).
    pub fn with_message_bar(mut self, bar: ProgressBar) -> Self {
        self.bar = Some(bar);
        self.bar_tracks_progress = false;
        self
    }

    /// Share a cancellation flag (set it to ask the filter to stop).
    pub fn with_cancel(mut self, cancel: Arc<AtomicBool>) -> Self {
        self.cancel = cancel;
        self
    }

    /// Whether the user asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Print a line at a log level, keeping any progress bar intact.
    pub fn print(&self, level: u8, message: &str) {
        if !self.verbosity.allows(level) {
            return;
        }
        let kind = match level {
            0 => "error",
            1 => "warning",
            2 => "info",
            _ => "debug",
        };
        let line = format!("restyle: {}: {kind}: {message}", self.label);
        match &self.bar {
            Some(b) => b.suspend(|| eprintln!("{line}")),
            None => eprintln!("{line}"),
        }
    }
}

impl HostApi for Services {
    fn progress(&self, fraction: f32, message: RStr<'_>) {
        if let Some(b) = &self.bar {
            if self.bar_tracks_progress {
                b.set_position((fraction.clamp(0.0, 1.0) * 1000.0) as u64);
            }
            b.set_message(format!("{}: {}", self.label, message.as_str()));
        }
    }

    fn cancelled(&self) -> bool {
        self.is_cancelled()
    }

    fn log(&self, level: u8, message: RStr<'_>) {
        self.print(level, message.as_str());
    }
}
