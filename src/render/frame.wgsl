// The studio's frame renderer: shaded cladding triangles and bars as screen-space-wide
// lines (instanced quads: WebGL2 and WebGPU only rasterise 1-pixel lines).

struct Globals {
    view_proj: mat4x4<f32>,
    // x, y: viewport size in physical pixels; z: bar width in pixels; w: how strongly bars
    // that are short on screen fade into the surface tone (0 = never, 1 = fully).
    viewport: vec4<f32>,
    // xyz: unit vector towards the light.
    light_dir: vec4<f32>,
    // rgb + alpha of the cladding.
    cladding: vec4<f32>,
    // Section plane: fragments with dot(xyz, p) > w are cut away; xyz = 0 turns it off.
    section: vec4<f32>,
    // xyz: the eye; w: the on-screen length in pixels of a typical bar one metre from the
    // eye (typical bar length times pixels per metre at unit distance).
    eye: vec4<f32>,
};

// Bars shorter than FADE_PX on screen are as dense as the pixels that draw them: they fade
// into the surface tone and thin out (and the cladding turns opaque there) so the form
// reads from afar; at FULL_PX and longer every bar is drawn in its own colour and width.
// render::prep::FADE_PX (tests/shader.rs checks they agree): the CPU leaves out the bars
// this fades to nothing.
const FADE_PX: f32 = 3.0;
const FULL_PX: f32 = 14.0;

fn detail(px: f32) -> f32 {
    return smoothstep(FADE_PX, FULL_PX, px);
}

// The steel tone far bars fade into.
fn tone() -> vec3<f32> {
    return vec3<f32>(0.46, 0.52, 0.60);
}

fn cut(p: vec3<f32>) -> bool {
    return dot(g.section.xyz, g.section.xyz) > 0.0 && dot(g.section.xyz, p) > g.section.w;
}

@group(0) @binding(0) var<uniform> g: Globals;

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) world: vec3<f32>,
};

@vertex
fn vs_mesh(@location(0) pos: vec3<f32>, @location(1) normal: vec3<f32>) -> MeshOut {
    var out: MeshOut;
    out.clip = g.view_proj * vec4<f32>(pos, 1.0);
    out.normal = normal;
    out.world = pos;
    return out;
}

@fragment
fn fs_mesh(in: MeshOut) -> @location(0) vec4<f32> {
    if (cut(in.world)) {
        discard;
    }
    // Facing the eye (the roof is seen from above and below), a key light, a sky/ground
    // ambient and a rim term: domes, funnels and seams read by their shading.
    var n = normalize(in.normal);
    let v = normalize(g.eye.xyz - in.world);
    if (dot(n, v) < 0.0) {
        n = -n;
    }
    let key = max(dot(n, g.light_dir.xyz), 0.0);
    // Hemisphere ambient: the sky above, a lighter ground bounce under the roof.
    let sky = 0.5 + 0.5 * n.z;
    let rim = pow(1.0 - max(dot(n, v), 0.0), 3.0);
    let rgb = g.cladding.rgb * (0.3 + 0.14 * sky + 0.72 * key) + vec3<f32>(0.06 * rim);
    // Far away the bars fade, so the surface carries the form: opaque there.
    let px = g.eye.w / max(length(g.eye.xyz - in.world), 1e-3);
    let alpha = mix(max(g.cladding.a, 0.92), g.cladding.a, detail(px) * g.viewport.w);
    return vec4<f32>(rgb, select(g.cladding.a, alpha, g.cladding.a > 0.0));
}

struct BarOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
    @location(1) world: vec3<f32>,
};

// The bars, two texels each (render::prep::BAR_WORDS): end a's bits and the colour
// (0xRRGGBBAA), end b's bits. A bar is pulled by vertex_index / 4 (its quad's four
// corners, drawn as two indexed triangles: render::prep::visible_quads writes them for
// the bars a frame can show), so a frame is one draw without instancing (which a software
// rasteriser pays per instance).
@group(1) @binding(0) var bars: texture_2d<u32>;

fn unpack_rgba(c: u32) -> vec4<f32> {
    let bytes = vec4<u32>(c >> 24u, c >> 16u, c >> 8u, c) & vec4<u32>(255u);
    return vec4<f32>(bytes) / 255.0;
}

@vertex
fn vs_bar(@builtin(vertex_index) index: u32) -> BarOut {
    let bar = index / 4u;
    let vi = index % 4u;
    let per_row = textureDimensions(bars).x / 2u;
    let at = vec2<u32>(2u * (bar % per_row), bar / per_row);
    let ta = textureLoad(bars, at, 0);
    let tb = textureLoad(bars, at + vec2<u32>(1u, 0u), 0);
    let a = bitcast<vec3<f32>>(ta.xyz);
    let b = bitcast<vec3<f32>>(tb.xyz);
    let color = unpack_rgba(ta.w);
    var out: BarOut;
    out.color = color;
    out.world = a;
    var ca = g.view_proj * vec4<f32>(a, 1.0);
    var cb = g.view_proj * vec4<f32>(b, 1.0);
    // Clip the segment against the near plane (z >= 0 in wgpu clip space) so that bars
    // passing behind the eye do not flip across the screen.
    if (ca.z < 0.0 && cb.z < 0.0) {
        out.clip = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        return out;
    }
    if (ca.z < 0.0) {
        ca = mix(ca, cb, ca.z / (ca.z - cb.z));
    } else if (cb.z < 0.0) {
        cb = mix(cb, ca, cb.z / (cb.z - ca.z));
    }
    let half_vp = 0.5 * g.viewport.xy;
    let sa = ca.xy / ca.w * half_vp;
    let sb = cb.xy / cb.w * half_vp;
    let d = sb - sa;
    let len = length(d);
    var dir = vec2<f32>(1.0, 0.0);
    if (len > 1e-6) {
        dir = d / len;
    }
    let nrm = vec2<f32>(-dir.y, dir.x);
    // Short on screen: thinner and towards the surface tone.
    let k = mix(1.0, detail(len), g.viewport.w);
    out.color = vec4<f32>(mix(tone(), color.rgb, k), color.a);
    // The quad's corners (t, s) = (0,-1) (1,-1) (1,1) (0,1).
    let t = select(0.0, 1.0, vi == 1u || vi == 2u);
    let s = select(-1.0, 1.0, vi >= 2u);
    var c = select(ca, cb, t > 0.5);
    out.world = select(a, b, t > 0.5);
    // Thinned with the fade, to nothing where bars are denser than the pixels: there the
    // shaded cladding carries the form.
    let px = (nrm * s + dir * (2.0 * t - 1.0)) * (0.5 * g.viewport.z * k);
    c = vec4<f32>(c.xy + px / half_vp * c.w, c.z, c.w);
    out.clip = c;
    return out;
}

@fragment
fn fs_bar(in: BarOut) -> @location(0) vec4<f32> {
    if (cut(in.world)) {
        discard;
    }
    return in.color;
}
