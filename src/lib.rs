//! spaceframe: shape a mega space frame by form finding, smooth it, turn it into a
//! two-layer tetrahedral frame, check it and share it, natively and in the browser.
//!
//! The pipeline reads top to bottom, one module per stage (see ARCHITECTURE.md):
//! `topology -> shape -> relax -> smooth -> frame -> export`. Each stage is a plain
//! function from one stage's data to the next; only solvers keep state, and they are stepped
//! from outside (the Web Worker steps them between messages).
#![warn(missing_docs)]
// `!(x > 0.0)` is how the validators reject NaN along with the out-of-range values; the
// partial_cmp form the lint suggests reads worse for that.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod blend;
pub mod budget;
pub mod buffers;
pub mod clearance;
pub mod cli;
pub mod colormap;
pub mod compare;
pub mod demo;
pub mod envelope;
pub mod export;
pub mod frame;
pub mod geom;
pub mod mesh;
pub mod metrics;
pub mod obj;
pub mod pipeline;
pub mod presets;
pub mod quality;
pub mod relax;
pub mod render;
pub mod scenario;
pub mod shape;
pub mod smooth;
pub mod symmetry;
pub mod tier;
pub mod topology;
pub mod view;

#[cfg(target_arch = "wasm32")]
pub mod wasm;
