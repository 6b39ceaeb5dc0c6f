//! Native integration tests, compiled as one binary (one module per concern).
#![cfg(not(target_arch = "wasm32"))]

mod determinism;
mod topology;
