//! The command line's [`Frontend`]: log lines on stderr filtered by
//! verbosity, progress on an indicatif bar that lines print around.

use std::io::IsTerminal;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

use crate::job::{BatchFrontend, Outcome};
use crate::services::{Frontend, Services, level};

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
    fn allows(self, lvl: u8) -> bool {
        let max = match self {
            Verbosity::Quiet => level::ERROR,
            Verbosity::Normal => level::WARNING,
            Verbosity::Verbose => level::INFO,
            Verbosity::Debug => level::DEBUG,
        };
        lvl <= max
    }
}

/// stderr and an optional progress bar.
pub struct Terminal {
    verbosity: Verbosity,
    bar: Option<ProgressBar>,
    /// Whether filter progress moves the bar (one file) or only its
    /// message (a batch, whose bar counts files).
    bar_tracks_progress: bool,
    cancel: Arc<AtomicBool>,
}

impl Terminal {
    /// Lines at `verbosity`, no bar, stopped when `cancel` is set.
    pub fn new(verbosity: Verbosity, cancel: Arc<AtomicBool>) -> Self {
        Self {
            verbosity,
            bar: None,
            bar_tracks_progress: false,
            cancel,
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
}

impl Frontend for Terminal {
    fn progress(&self, label: &str, fraction: f32, message: &str) {
        if let Some(b) = &self.bar {
            if self.bar_tracks_progress {
                b.set_position((fraction * 1000.0) as u64);
            }
            b.set_message(format!("{label}: {message}"));
        }
    }

    fn log(&self, label: &str, lvl: u8, message: &str) {
        if !self.verbosity.allows(lvl) {
            return;
        }
        let line = format!("restyle: {label}: {}: {message}", level::name(lvl));
        match &self.bar {
            Some(b) => b.suspend(|| eprintln!("{line}")),
            None => eprintln!("{line}"),
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// A bar on stderr when it is a terminal and the user wants output; hidden
/// otherwise (so pipes and logs get plain lines).
pub fn bar(verbosity: Verbosity, len: u64, template: &str, tick_ms: u64) -> ProgressBar {
    if std::io::stderr().is_terminal() && verbosity > Verbosity::Quiet {
        let b = ProgressBar::new(len);
        b.set_style(ProgressStyle::with_template(template).expect("valid template"));
        b.enable_steady_tick(Duration::from_millis(tick_ms));
        b
    } else {
        ProgressBar::hidden()
    }
}

/// A batch on the terminal: one bar counting files, filters' progress as
/// its message, failures printed as they happen.
pub struct TerminalBatch {
    verbosity: Verbosity,
    cancel: Arc<AtomicBool>,
    bar: ProgressBar,
}

impl TerminalBatch {
    /// A bar for `files` files.
    pub fn new(verbosity: Verbosity, cancel: Arc<AtomicBool>, files: usize) -> Self {
        Self {
            verbosity,
            cancel,
            bar: bar(
                verbosity,
                files as u64,
                "{bar:40.cyan/blue} {pos}/{len} {elapsed_precise} {msg}",
                200,
            ),
        }
    }

    /// Clear the bar (the summary prints after).
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl BatchFrontend for TerminalBatch {
    fn services(&self, label: &str) -> Services {
        Services::new(
            label,
            Arc::new(
                Terminal::new(self.verbosity, self.cancel.clone())
                    .with_message_bar(self.bar.clone()),
            ),
        )
    }

    fn file_done(&self, input: &Path, outcome: &Outcome) {
        // Files stopped on request are summed up at the end.
        if let Outcome::Failed(e) = outcome {
            self.bar
                .suspend(|| eprintln!("restyle: failed: {}: {e}", input.display()));
        }
        self.bar.inc(1);
    }
}
