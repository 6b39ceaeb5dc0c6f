//! Library tests in a real browser page (wasm-pack test --headless --chrome).
#![cfg(target_arch = "wasm32")]

use spaceframe::buffers::FlatModel;
use spaceframe::render::gpu::{BackendChoice, Renderer};
use wasm_bindgen::JsCast;
use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_browser);

const GOLDEN: &str = include_str!("golden/test_surface_10_8.checksum");

#[wasm_bindgen_test]
fn test_surface_is_bit_identical_to_native() {
    let s = spaceframe::demo::test_surface(10, 8.0).unwrap();
    s.mesh.validate().unwrap();
    let flat = FlatModel::from_surface(&s);
    assert_eq!(format!("{:016x}", flat.checksum), GOLDEN.trim());
    assert_eq!(flat.bars.len() / 2, 930);
}

#[wasm_bindgen_test]
fn bad_parameters_are_errors_not_panics() {
    assert!(spaceframe::demo::test_surface(0, 1.0).is_err());
    assert!(spaceframe::demo::test_surface(3, f64::NAN).is_err());
    assert!(spaceframe::mesh::Mesh::from_triangles(3, &[[0, 1, 7]]).is_err());
}

#[wasm_bindgen_test]
async fn webgl2_renderer_draws_the_test_surface() {
    let document = web_sys::window().unwrap().document().unwrap();
    let canvas: web_sys::HtmlCanvasElement =
        document.create_element("canvas").unwrap().dyn_into().unwrap();
    canvas.set_width(320);
    canvas.set_height(240);
    document.body().unwrap().append_child(&canvas).unwrap();
    let mut r =
        Renderer::new(canvas, BackendChoice::WebGl, 320, 240).await.expect("WebGL2 renderer");
    assert_eq!(r.backend(), "WebGL2");
    let flat = FlatModel::from_surface(&spaceframe::demo::test_surface(4, 3.0).unwrap());
    let (colors, _) = spaceframe::colormap::colour_values(&flat.bar_lengths, None);
    r.set_model(&flat.positions, &flat.bars, &flat.triangles, &colors).unwrap();
    r.fit();
    r.render().unwrap();
    // Bad buffers are refused with a message naming the element.
    let err = r.set_model(&flat.positions, &[0, 9999], &[], &[]).unwrap_err();
    assert!(err.contains("bars[1] = 9999"), "{err}");
}
