//! The studio's shader (src/render/frame.wgsl) checked without a browser: it parses,
//! validates, and translates to GLSL ES 3.00 (WebGL2) for every entry point, as wgpu's GL
//! backend will do in the page.

use naga::back::glsl;
use naga::valid::{Capabilities, ValidationFlags, Validator};

#[test]
fn the_frame_shader_validates_and_translates_to_webgl2() {
    let source = include_str!("../src/render/frame.wgsl");
    let module = naga::front::wgsl::parse_str(source).expect("frame.wgsl parses");
    let info = Validator::new(ValidationFlags::all(), Capabilities::empty())
        .validate(&module)
        .expect("frame.wgsl validates");
    let options = glsl::Options {
        version: glsl::Version::Embedded { version: 300, is_webgl: true },
        ..Default::default()
    };
    for ep in &module.entry_points {
        let pipeline = glsl::PipelineOptions {
            shader_stage: ep.stage,
            entry_point: ep.name.clone(),
            multiview: None,
        };
        let mut out = String::new();
        let mut writer = glsl::Writer::new(
            &mut out,
            &module,
            &info,
            &options,
            &pipeline,
            naga::proc::BoundsCheckPolicies::default(),
        )
        .unwrap_or_else(|e| panic!("{}: {e}", ep.name));
        writer.write().unwrap_or_else(|e| panic!("{}: {e}", ep.name));
        assert!(out.contains("void main()"), "{}", ep.name);
    }
    // The CPU culls the bars the shader fades to nothing: one fade length for both.
    let fade = format!("const FADE_PX: f32 = {:.1};", spaceframe::render::prep::FADE_PX);
    assert!(source.contains(&fade), "frame.wgsl must declare {fade}");
    let names: Vec<&str> = module.entry_points.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(names, ["vs_mesh", "fs_mesh", "vs_bar", "fs_bar"]);
}
