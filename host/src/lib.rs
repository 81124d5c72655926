//! # restyle-host
//!
//! The Restyle host: finds and loads plugins through the stable ABI of
//! `restyle-sdk`, reads images and curves files, runs filter chains, and
//! offers all of it as the `restyle` command line. The window
//! (`restyle-gui`) is the second front end on the same library.
//!
//! ## Two halves
//! Everything but [`cli`] and [`terminal`] is front-end neutral: it reports
//! progress, log lines and asks about cancellation only through
//! [`services::Frontend`], which each front end implements (the terminal's
//! bars and stderr, the window's status line and log panel). So the CLI and
//! the window run the very same registry, pipeline and job code.
//!
//! ## How the parts fit
//! - [`search_path`] says where plugins and templates are looked for;
//!   [`registry`] loads the plugin libraries found there (refusing
//!   incompatible ones with a reason) and dispatches filter calls, turning a
//!   plugin's error or panic into an [`Error`].
//! - [`imageio`] and [`curves_file`] read and write the document's two
//!   halves; every write goes through [`files`] (atomic, never over an input).
//!   [`inputs`] reads the extra inputs filters declare (a sketch and its
//!   curves) the same way, into each step's `doc.aux`.
//! - [`pipeline`] checks `key=value` arguments and pipeline files against the
//!   filters' descriptors into a [`pipeline::Plan`] before any work starts;
//!   [`job`] runs a plan on one file or, in parallel, on many.
//! - [`services`] are the progress, cancellation and log calls a filter
//!   makes back into the host, routed to a [`services::Frontend`];
//!   [`help`] and [`templates`] produce listings.
//! - [`worker`] runs filter calls in worker processes (`restyle worker`)
//!   when the registry is told to isolate them: `batch` and the window do,
//!   `apply` and `run` with `--isolate`.
//! - [`terminal`] is the command line's frontend; [`cli`] ties it together.

pub mod cli;
pub mod curves_file;
pub mod density;
pub mod error;
pub mod files;
pub mod help;
pub mod imageio;
pub mod inputs;
pub mod job;
pub mod pipeline;
pub mod registry;
pub mod search_path;
pub mod services;
pub mod templates;
pub mod terminal;
pub mod worker;

pub use error::{Error, Result};
