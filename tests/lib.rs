//! Native integration tests, compiled as one binary (one module per concern).
#![cfg(not(target_arch = "wasm32"))]

mod cli;
mod determinism;
mod frame;
mod inputs;
mod property;
mod relax;
mod scenario;
mod shader;
mod smooth;
mod topology;
