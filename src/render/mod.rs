//! Drawing the frame: buffer preparation (native, tested) and the wgpu renderer (browser).

pub mod prep;

#[cfg(target_arch = "wasm32")]
pub mod gpu;
