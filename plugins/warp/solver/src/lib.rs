//! # restyle-warp-solver
//!
//! The curve-driven warp of the paper's §3 as a plain Rust library: it moves
//! an image's pixels so every source curve lands on its target curve, while
//! unchanged and fixed curves and the image border stay where they are. The
//! `warp` plugin wraps it as a filter; the `sketch` plugin links it to map a
//! rendering onto a sketch. It holds no plugin export, so any number of
//! plugins can link it.
//!
//! ## How the parts fit
//! 1. [`correspondence`] pairs each target-curve point with the source point
//!    it comes from (normalised arc length; the paper's eq. 1 for
//!    `solver=paper`).
//! 2. [`mesh`] lays the irregular rectilinear grid over the output image,
//!    with extra lines where curve points crowd.
//! 3. [`solve`] finds the inverse map F: output → source at the grid nodes:
//!    smooth (harmonic or bi-Laplacian) and passing through every pair, by
//!    sparse Cholesky; [`backsolve`] is its single-precision triangular
//!    solve. [`paper`] is the paper's own scheme (node-snapped
//!    constraints, banded LU), kept as the reference.
//! 4. [`resample`] evaluates F per pixel and reads the source image there,
//!    and counts fold-overs.
//! 5. [`warp`] ties them together into [`warp_document`].
//! 6. [`preview`] is the map service for live previews: the forward map,
//!    factored once for the source curves, re-solved per target edit.
//!
//! [`scene`] holds the synthetic scenes and metrics the tests and the
//! benchmark (`cargo run --release -p restyle-warp-bench`) share.

pub mod backsolve;
pub mod correspondence;
pub mod mesh;
pub mod paper;
pub mod preview;
pub mod resample;
pub mod scene;
pub mod solve;
pub mod warp;

pub use warp::{Options, Report, Solver, warp_document};
