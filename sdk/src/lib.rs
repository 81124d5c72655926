//! # restyle-sdk
//!
//! Everything a Restyle plugin is built from, and the one contract between
//! the host and its plugins.
//!
//! ## How the parts fit
//! - [`plugin`]: what an author writes — implement [`Plugin`] (a plain Rust
//!   trait), then call [`export_plugin!`] once. The macro exports the root
//!   module and wraps every entry point so a panic becomes an error.
//! - [`descriptor`]: a filter described as data (id, label, doc, typed
//!   parameters with default, hard range, UI range, unit, choices). The host
//!   generates its CLI parsing, `--help` and JSON listing from it.
//! - [`document`], [`image`], [`curves`]: the document that flows through a
//!   chain — pixels (8/16-bit, gray/RGB/RGBA), labelled curves with source and
//!   target shapes, aux inputs, meta — and the curves file format.
//! - [`geometry`]: cubic Bézier chains (evaluate, derivative, arc length,
//!   sampling at an arc step, bounding box), compiled into each plugin;
//!   [`joints`]: which curve ends meet and moving them together, so every
//!   editor keeps lines that met, met.
//! - [`template`]: product templates (key points and key curves in a
//!   normalised frame, and how it anchors to an image), read and checked;
//!   [`paths`] says where plugins and templates are looked for.
//! - [`ffi`]: the ABI boundary itself (abi_stable, `#[repr(C)]`): the root
//!   module, the FFI document and the host services. Only the host and the
//!   export macro touch it.
//!
//! ## A minimal plugin
//! ```
//! use restyle_sdk::{Document, Error, FilterDescriptor, Host, Params, ParamSpec, Plugin};
//!
//! #[derive(Default)]
//! struct Nothing;
//!
//! impl Plugin for Nothing {
//!     fn filters(&self) -> Vec<FilterDescriptor> {
//!         vec![FilterDescriptor::new("acme.nothing", "Nothing", "Returns the document unchanged.")
//!             .param(ParamSpec::float("amount", "Amount", 0.5, 0.0, 1.0))]
//!     }
//!     fn apply(&self, _filter: &str, doc: Document, _p: &Params, _h: &Host<'_>) -> Result<Document, Error> {
//!         Ok(doc)
//!     }
//! }
//! restyle_sdk::export_plugin!(Nothing);
//! ```

pub mod curves;
pub mod descriptor;
pub mod document;
pub mod ffi;
pub mod geometry;
pub mod image;
pub mod joints;
pub mod paths;
pub mod plugin;
pub mod template;

#[doc(hidden)]
pub mod mutate;

pub use curves::{Curve, CurvesFile};
pub use descriptor::{
    FilterDescriptor, GivenValue, InputSpec, ParamKind, ParamSpec, Params, Requirement,
};
pub use document::{AuxInput, Document};
pub use ffi::ABI_VERSION;
pub use geometry::{BezierChain, CubicBezier, Point};
pub use image::{ColorLayout, Image, Pixels};
pub use plugin::{Error, Host, Level, Plugin};
pub use template::Template;
