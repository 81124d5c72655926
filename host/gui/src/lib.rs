//! # restyle-gui
//!
//! The Restyle window: open a product photo, find or load its character
//! lines, reshape them with a live preview of the warp, chain filters, and
//! get the exact result one click away.
//!
//! ## How the parts fit
//! - The window is a second front end on `restyle-host`'s library: the same
//!   [`restyle_host::registry::Registry`], [`restyle_host::pipeline::Plan`]
//!   and image and curves I/O as the command line, with its own
//!   [`restyle_host::services::Frontend`] ([`work`]) for progress, log lines
//!   and cancellation.
//! - [`edit`] holds the curve editing operations (joint-aware through the
//!   sdk's [`restyle_sdk::joints`]); [`history`] the undo stack; [`svg`]
//!   curves to and from SVG paths; [`widgets`] the descriptor → widget
//!   mapping that builds every filter's panel.
//! - [`preview`] is the spade-triangulated preview mesh the warp's map
//!   service moves; [`work`] runs detection and full renders off the UI
//!   thread; [`settings`] remembers recent files and the layout.
//! - [`app`] is the window itself (panels, canvas, keyboard), [`view`] its
//!   pan and zoom, [`files`] the built-in file chooser.

pub mod app;
pub mod edit;
pub mod files;
pub mod history;
pub mod preview;
pub mod settings;
pub mod svg;
pub mod view;
pub mod widgets;
pub mod work;

/// When the process started (set first thing in `main`), for the
/// time-to-first-frame the window logs.
pub static STARTED: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
