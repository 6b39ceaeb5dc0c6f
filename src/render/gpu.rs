//! The wgpu renderer (browser only): `new / resize / set_model / render`, after the wgpu
//! examples' framework. WebGPU when the browser offers a working adapter, WebGL2 otherwise.

use wgpu::util::DeviceExt;

use super::prep::{self, CLADDING_STRIDE};
use crate::view::OrbitCamera;

/// Which graphics API to ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// WebGPU if the browser has a working adapter, else WebGL2.
    Auto,
    /// WebGPU only (fails if unavailable).
    WebGpu,
    /// WebGL2 only.
    WebGl,
}

/// The uniform block of `frame.wgsl` (`Globals`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    viewport: [f32; 4],
    light_dir: [f32; 4],
    cladding: [f32; 4],
    section: [f32; 4],
    eye: [f32; 4],
}

struct Gpu {
    buffer: wgpu::Buffer,
    count: u32,
}

/// Bars on the GPU: their texture (see [`prep::BAR_WORDS`]) bound for the bar shader, the
/// same words on the CPU for culling (padded to the texture's size), and the quad indices
/// of the bars the frame draws ([`prep::visible_quads`], written before each frame).
struct GpuBars {
    bind_group: wgpu::BindGroup,
    count: u32,
    texels: Vec<u32>,
    indices: wgpu::Buffer,
    /// The view `indices` were last written for, and how many they are: a frame from the
    /// same view draws them again without culling or writing.
    culled: std::cell::Cell<Option<(prep::Frustum, u32)>>,
}

/// One model's GPU buffers.
#[derive(Default)]
struct GpuModel {
    bars: Option<GpuBars>,
    /// A thinned copy of `bars` for big frames (see [`prep::decimated_texels`]).
    coarse_bars: Option<GpuBars>,
    cladding: Option<(Gpu, Gpu)>,
}

/// Checks a model's arrays before upload, naming what is wrong.
fn check_model(positions: &[f32], bars: &[u32], triangles: &[u32]) -> Result<(), String> {
    if positions.len() % 3 != 0 {
        return Err(format!("positions has {} floats, not a multiple of 3", positions.len()));
    }
    if bars.len() % 2 != 0 || triangles.len() % 3 != 0 {
        return Err("bars must hold pairs and triangles triples of node indices".into());
    }
    if let Some(i) = positions.iter().position(|x| !x.is_finite()) {
        return Err(format!("node {} has a non-finite coordinate", i / 3));
    }
    let n = positions.len() / 3;
    prep::check_indices("bars", bars, n)?;
    prep::check_indices("triangles", triangles, n)
}

/// Everything the page draws.
pub struct Renderer {
    surface: wgpu::Surface<'static>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    depth: wgpu::TextureView,
    globals: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// The layout of a bar texture's bind group (group 1 of the bar pipeline).
    bar_layout: wgpu::BindGroupLayout,
    mesh_pipeline: wgpu::RenderPipeline,
    bar_pipeline: wgpu::RenderPipeline,
    /// The model on screen.
    model: GpuModel,
    /// What the model's cladding buffers were built from: its triangles and the positions
    /// they use (a new model with the same keeps them; a depth edit moves only the bottom
    /// layer).
    cladding_from: (Vec<u32>, Vec<f32>),
    /// Another model drawn beside it, in the left half (the comparison view).
    other: Option<GpuModel>,
    bounds: Option<(glam::Vec3, glam::Vec3)>,
    /// CPU copies for picking.
    pick_positions: Vec<f32>,
    pick_bars: Vec<u32>,
    /// The frame's culled quad indices ([`Self::cull`]), kept so a frame allocates nothing.
    quads: Vec<u32>,
    /// Bars the last frame drew (both models, after culling).
    drawn: u32,
    /// The camera, moved by the page's pointer handlers.
    pub camera: OrbitCamera,
    /// Bar width in physical pixels.
    pub bar_width: f32,
    /// Whether bars are drawn.
    pub show_bars: bool,
    /// While the view is moving: draw the thinned bars of a big frame.
    pub interactive: bool,
    /// Whether the cladding is drawn.
    pub show_cladding: bool,
    /// Cladding opacity, 0..1.
    pub cladding_alpha: f32,
    /// How strongly bars short on screen fade into the surface tone, 0..1 (1 for colour by
    /// type; lower when the colours carry data).
    pub bar_fade: f32,
    /// Mean bar length of the model (m), for the fade's on-screen estimate.
    typical_bar: f32,
    /// Section plane (normal xyz, offset w): what lies beyond it is not drawn.
    pub section: Option<[f32; 4]>,
    backend: &'static str,
    adapter: String,
}

const DEPTH: wgpu::TextureFormat = wgpu::TextureFormat::Depth24Plus;

/// The adapter, device and drawing surface on the page's canvas.
struct Device {
    surface: wgpu::Surface<'static>,
    adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
    /// "WebGPU" or "WebGL2".
    backend: &'static str,
}

impl Device {
    /// The backends `choice` allows (WebGPU first), an adapter for the canvas and a device
    /// within WebGL2's limits.
    async fn open(
        canvas: web_sys::HtmlCanvasElement,
        choice: BackendChoice,
    ) -> Result<Self, String> {
        let backends = match choice {
            BackendChoice::Auto => wgpu::Backends::BROWSER_WEBGPU | wgpu::Backends::GL,
            BackendChoice::WebGpu => wgpu::Backends::BROWSER_WEBGPU,
            BackendChoice::WebGl => wgpu::Backends::GL,
        };
        let desc = wgpu::InstanceDescriptor {
            backends,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        };
        let instance = wgpu::util::new_instance_with_webgpu_detection(desc).await;
        let surface = instance
            .create_surface(wgpu::SurfaceTarget::Canvas(canvas))
            .map_err(|e| format!("cannot create a drawing surface on the canvas: {e}"))?;
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: Some(&surface),
                ..Default::default()
            })
            .await
            .map_err(|e| format!("no graphics adapter for {choice:?}: {e}"))?;
        let backend = match adapter.get_info().backend {
            wgpu::Backend::BrowserWebGpu => "WebGPU",
            wgpu::Backend::Gl => "WebGL2",
            _ => "other",
        };
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("spaceframe"),
                required_limits: wgpu::Limits::downlevel_webgl2_defaults()
                    .using_resolution(adapter.limits()),
                ..Default::default()
            })
            .await
            .map_err(|e| format!("the {backend} adapter refused a device: {e}"))?;
        Ok(Self { surface, adapter, device, queue, backend })
    }

    /// Configures the surface at `width x height` in a linear (not sRGB) format.
    fn configure(&self, width: u32, height: u32) -> Result<wgpu::SurfaceConfiguration, String> {
        let caps = self.surface.get_capabilities(&self.adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or_else(|| caps.formats.first().copied())
            .ok_or_else(|| format!("the {} surface offers no texture format", self.backend))?;
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            color_space: Default::default(),
            width: width.max(1),
            height: height.max(1),
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: caps.alpha_modes.first().copied().unwrap_or(wgpu::CompositeAlphaMode::Auto),
            view_formats: vec![],
        };
        self.surface.configure(&self.device, &config);
        Ok(config)
    }
}

/// The uniform buffer of [`Globals`], its layout and bind group.
fn globals_binding(
    device: &wgpu::Device,
) -> (wgpu::Buffer, wgpu::BindGroupLayout, wgpu::BindGroup) {
    let globals = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("globals"),
        size: std::mem::size_of::<Globals>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let layout = one_binding_layout(
        device,
        "globals",
        wgpu::ShaderStages::VERTEX_FRAGMENT,
        wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
    );
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("globals"),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: globals.as_entire_binding() }],
    });
    (globals, layout, bind_group)
}

/// The bar texture's bind group layout: one unsigned-integer texture read by the vertex
/// stage (`textureLoad`, no sampler).
fn bar_texture_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let texture = wgpu::BindingType::Texture {
        sample_type: wgpu::TextureSampleType::Uint,
        view_dimension: wgpu::TextureViewDimension::D2,
        multisampled: false,
    };
    one_binding_layout(device, "bars", wgpu::ShaderStages::VERTEX, texture)
}

/// A bind group layout of one resource at binding 0.
fn one_binding_layout(
    device: &wgpu::Device,
    label: &str,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BindingType,
) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[wgpu::BindGroupLayoutEntry { binding: 0, visibility, ty, count: None }],
    })
}

/// The cladding's pipeline (bind group 0: the globals) and the bars' (0: the globals, 1: the
/// bar texture), both from frame.wgsl.
fn pipelines(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    [globals, bars]: [&wgpu::BindGroupLayout; 2],
) -> (wgpu::RenderPipeline, wgpu::RenderPipeline) {
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("frame.wgsl"),
        source: wgpu::ShaderSource::Wgsl(include_str!("frame.wgsl").into()),
    });
    let layout_of = |groups: &[Option<&wgpu::BindGroupLayout>]| {
        device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("frame"),
            bind_group_layouts: groups,
            immediate_size: 0,
        })
    };
    let mesh = PipelineSpec {
        label: "cladding",
        entry: ("vs_mesh", "fs_mesh"),
        vertices: Some((
            CLADDING_STRIDE,
            &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
        )),
        depth_write: false,
        compare: wgpu::CompareFunction::LessEqual,
        // Push the panels back so the bars along their edges stay visible.
        bias: wgpu::DepthBiasState { constant: 4, slope_scale: 2.0, clamp: 0.0 },
    };
    let bar = PipelineSpec {
        label: "bars",
        entry: ("vs_bar", "fs_bar"),
        vertices: None,
        depth_write: true,
        compare: wgpu::CompareFunction::Less,
        bias: Default::default(),
    };
    (
        pipeline(device, &layout_of(&[Some(globals)]), &shader, format, mesh),
        pipeline(device, &layout_of(&[Some(globals), Some(bars)]), &shader, format, bar),
    )
}

/// What differs between the cladding's pipeline and the bars'.
struct PipelineSpec<'a> {
    label: &'static str,
    /// Vertex and fragment entry points in frame.wgsl.
    entry: (&'static str, &'static str),
    /// The vertex buffer's stride and attributes (none: the shader pulls its data).
    vertices: Option<(usize, &'a [wgpu::VertexAttribute])>,
    depth_write: bool,
    compare: wgpu::CompareFunction,
    bias: wgpu::DepthBiasState,
}

/// A pipeline drawing one vertex buffer with alpha blending into `format` and the depth
/// buffer, both faces of every triangle.
fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    format: wgpu::TextureFormat,
    spec: PipelineSpec,
) -> wgpu::RenderPipeline {
    let target = Some(wgpu::ColorTargetState {
        format,
        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
        write_mask: wgpu::ColorWrites::ALL,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some(spec.entry.0),
            compilation_options: Default::default(),
            buffers: &[spec.vertices.map(|(stride, attributes)| wgpu::VertexBufferLayout {
                array_stride: stride as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes,
            })],
        },
        primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH,
            depth_write_enabled: Some(spec.depth_write),
            depth_compare: Some(spec.compare),
            stencil: Default::default(),
            bias: spec.bias,
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(spec.entry.1),
            compilation_options: Default::default(),
            targets: std::slice::from_ref(&target),
        }),
        multiview_mask: None,
        cache: None,
    })
}

impl Renderer {
    /// Creates the device and pipelines on a canvas of `width x height` physical pixels.
    pub async fn new(
        canvas: web_sys::HtmlCanvasElement,
        choice: BackendChoice,
        width: u32,
        height: u32,
    ) -> Result<Self, String> {
        let gpu = Device::open(canvas, choice).await?;
        let config = gpu.configure(width, height)?;
        let Device { surface, adapter, device, queue, backend } = gpu;
        let (globals, layout, bind_group) = globals_binding(&device);
        let bar_layout = bar_texture_layout(&device);
        let (mesh_pipeline, bar_pipeline) =
            pipelines(&device, config.format, [&layout, &bar_layout]);
        let depth = Self::depth_view(&device, &config);
        Ok(Self {
            surface,
            device,
            queue,
            config,
            depth,
            globals,
            bind_group,
            bar_layout,
            mesh_pipeline,
            bar_pipeline,
            model: GpuModel::default(),
            cladding_from: (Vec::new(), Vec::new()),
            other: None,
            interactive: false,
            bounds: None,
            section: None,
            pick_positions: Vec::new(),
            pick_bars: Vec::new(),
            quads: Vec::new(),
            drawn: 0,
            camera: OrbitCamera::default(),
            bar_width: 2.0,
            show_bars: true,
            show_cladding: true,
            cladding_alpha: 0.85,
            bar_fade: 1.0,
            typical_bar: 1.0,
            backend,
            adapter: adapter.get_info().name,
        })
    }

    fn depth_view(device: &wgpu::Device, config: &wgpu::SurfaceConfiguration) -> wgpu::TextureView {
        device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("depth"),
                size: wgpu::Extent3d {
                    width: config.width,
                    height: config.height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&Default::default())
    }

    /// "WebGPU" or "WebGL2".
    pub fn backend(&self) -> &'static str {
        self.backend
    }

    /// The adapter's name as the browser reports it.
    pub fn adapter_name(&self) -> &str {
        &self.adapter
    }

    /// Follows a canvas resize (physical pixels).
    pub fn resize(&mut self, width: u32, height: u32) {
        let (width, height) = (width.clamp(1, 8192), height.clamp(1, 8192));
        if (width, height) != (self.config.width, self.config.height) {
            self.config.width = width;
            self.config.height = height;
            self.surface.configure(&self.device, &self.config);
            self.depth = Self::depth_view(&self.device, &self.config);
        }
    }

    /// The viewport height in physical pixels.
    pub fn height(&self) -> f32 {
        self.config.height as f32
    }

    /// Replaces the model: `positions` 3n floats, `bars` 2m indices, `triangles` 3k indices,
    /// `bar_colors` one RGBA8 (0xRRGGBBAA) per bar (missing ones are dark grey).
    pub fn set_model(
        &mut self,
        positions: &[f32],
        bars: &[u32],
        triangles: &[u32],
        bar_colors: &[u32],
    ) -> Result<(), String> {
        check_model(positions, bars, triangles)?;
        self.bounds = prep::bounds(positions);
        self.pick_positions = positions.to_vec();
        self.pick_bars = bars.to_vec();
        self.typical_bar = prep::mean_bar_length(positions, bars).unwrap_or(1.0);
        let used = &positions[..3 * prep::used_vertices(triangles)];
        let same = self.cladding_from.0 == triangles && self.cladding_from.1 == used;
        let kept = self.model.cladding.take().filter(|_| same);
        if kept.is_none() {
            self.cladding_from = (triangles.to_vec(), used.to_vec());
        }
        self.model = self.upload(positions, bars, triangles, bar_colors, kept);
        Ok(())
    }

    /// Shows `positions`, `bars`, `triangles` (as for [`Renderer::set_model`]) beside the
    /// model, in the left half of the view with the same camera: the side-by-side
    /// comparison with a previous variant. Picking stays on the model (right half).
    pub fn set_compare(
        &mut self,
        positions: &[f32],
        bars: &[u32],
        triangles: &[u32],
        bar_colors: &[u32],
    ) -> Result<(), String> {
        check_model(positions, bars, triangles)?;
        self.other = Some(self.upload(positions, bars, triangles, bar_colors, None));
        Ok(())
    }

    /// Back to one model filling the view.
    pub fn clear_compare(&mut self) {
        self.other = None;
    }

    /// The width of one model's viewport: half the view when comparing.
    fn model_width(&self) -> u32 {
        if self.other.is_some() {
            (self.config.width / 2).max(1)
        } else {
            self.config.width
        }
    }

    fn upload(
        &self,
        positions: &[f32],
        bars: &[u32],
        triangles: &[u32],
        bar_colors: &[u32],
        cladding: Option<(Gpu, Gpu)>,
    ) -> GpuModel {
        let texels = prep::bar_texels(positions, bars, bar_colors);
        let coarse_bars = prep::decimated_texels(&texels, prep::INTERACTIVE_BARS)
            .and_then(|(coarse, count)| self.bar_texture("bars while moving", coarse, count));
        let count = (bars.len() / 2) as u32;
        let bars = if bars.is_empty() { None } else { self.bar_texture("bars", texels, count) };
        let cladding = cladding.or_else(|| {
            let used = &positions[..3 * prep::used_vertices(triangles)];
            (!triangles.is_empty()).then(|| self.cladding(used, triangles))
        });
        GpuModel { bars, coarse_bars, cladding }
    }

    /// The cladding's vertex buffer (`used`: the positions its triangles use, with normals)
    /// and index buffer.
    fn cladding(&self, used: &[f32], triangles: &[u32]) -> (Gpu, Gpu) {
        let vertices = prep::cladding_vertices(used, triangles);
        let buffer = |label, contents: &[u8], usage| {
            self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        (
            Gpu {
                buffer: buffer(
                    "cladding vertices",
                    bytemuck::cast_slice(&vertices),
                    wgpu::BufferUsages::VERTEX,
                ),
                count: (used.len() / 3) as u32,
            },
            Gpu {
                buffer: buffer(
                    "cladding indices",
                    bytemuck::cast_slice(triangles),
                    wgpu::BufferUsages::INDEX,
                ),
                count: triangles.len() as u32,
            },
        )
    }

    /// `count` bars' words as a texture bound for the bar shader (`None` when the device's
    /// textures cannot hold that many).
    fn bar_texture(&self, label: &str, mut texels: Vec<u32>, count: u32) -> Option<GpuBars> {
        let max = self.device.limits().max_texture_dimension_2d;
        let (width, height) = prep::bar_texture_size(count as usize, max)?;
        texels.resize(4 * (width * height) as usize, 0);
        let texture = self.device.create_texture_with_data(
            &self.queue,
            &wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba32Uint,
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            bytemuck::cast_slice(&texels),
        );
        let view = texture.create_view(&Default::default());
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(label),
            layout: &self.bar_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&view),
            }],
        });
        let indices = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: 24 * u64::from(count.max(1)),
            usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Some(GpuBars { bind_group, count, texels, indices, culled: Default::default() })
    }

    /// Sets a section plane across the model's bounds: `axis` "x", "y" or "z" (anything else
    /// removes it), at `fraction` (0..1) of the bounds along that axis; keeps what is below.
    pub fn set_section(&mut self, axis: &str, fraction: f32) {
        let n = match axis {
            "x" => glam::Vec3::X,
            "y" => glam::Vec3::Y,
            "z" => glam::Vec3::Z,
            _ => {
                self.section = None;
                return;
            }
        };
        if let Some((lo, hi)) = self.bounds {
            let at = lo.dot(n) + (hi - lo).dot(n) * fraction.clamp(0.0, 1.0);
            self.section = Some([n.x, n.y, n.z, at]);
        }
    }

    /// The bar under physical pixel (x, y), if any within 6 pixels.
    pub fn pick(&self, x: f32, y: f32) -> Option<usize> {
        let (w, h) = (self.model_width() as f32, self.config.height as f32);
        // When comparing, the model is the right half.
        let x = x - (self.config.width as f32 - w);
        if x < 0.0 {
            return None;
        }
        crate::view::pick_bar(
            self.camera.view_proj(w / h.max(1.0)),
            w,
            h,
            &self.pick_positions,
            &self.pick_bars,
            x,
            y,
            6.0,
        )
    }

    /// How many bars a frame draws while the view moves (all of them for small models).
    pub fn interactive_bar_count(&self) -> u32 {
        self.model.coarse_bars.as_ref().or(self.model.bars.as_ref()).map_or(0, |b| b.count)
    }

    /// How many bars the last frame drew (those it could show: [`prep::visible_quads`]).
    pub fn drawn_bar_count(&self) -> u32 {
        self.drawn
    }

    /// Frames the whole model.
    pub fn fit(&mut self) {
        if let Some((lo, hi)) = self.bounds {
            self.camera.fit(lo, hi);
        }
    }

    /// The bars a frame of `m` draws from: the thinned copy while the view moves.
    fn bars_of<'m>(&self, m: &'m GpuModel) -> Option<&'m GpuBars> {
        if !self.show_bars {
            None
        } else if self.interactive {
            m.coarse_bars.as_ref().or(m.bars.as_ref())
        } else {
            m.bars.as_ref()
        }
    }

    /// Writes the quad indices of `m`'s bars that this frame can show (see
    /// [`prep::visible_quads`], through the scratch `quads`); returns how many indices.
    fn cull(&self, m: &GpuModel, frustum: &prep::Frustum, quads: &mut Vec<u32>) -> u32 {
        let Some(bars) = self.bars_of(m) else { return 0 };
        if let Some((_, n)) = bars.culled.get().filter(|(f, _)| f == frustum) {
            return n;
        }
        quads.clear();
        let words = &bars.texels[..bars.count as usize * prep::BAR_WORDS];
        prep::visible_quads(words, frustum, quads);
        if !quads.is_empty() {
            self.queue.write_buffer(&bars.indices, 0, bytemuck::cast_slice(quads));
        }
        bars.culled.set(Some((*frustum, quads.len() as u32)));
        quads.len() as u32
    }

    /// Opaque bars first (`quads`: the indices [`Self::cull`] wrote), then the translucent
    /// cladding over them.
    fn draw_model(&self, pass: &mut wgpu::RenderPass<'_>, m: &GpuModel, quads: u32) {
        if let (true, Some(bars)) = (quads > 0, self.bars_of(m)) {
            pass.set_pipeline(&self.bar_pipeline);
            pass.set_bind_group(1, &bars.bind_group, &[]);
            pass.set_index_buffer(bars.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..quads, 0, 0..1);
        }
        if let (true, Some((vb, ib))) = (self.show_cladding, &m.cladding) {
            pass.set_pipeline(&self.mesh_pipeline);
            pass.set_vertex_buffer(0, vb.buffer.slice(..));
            pass.set_index_buffer(ib.buffer.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..ib.count, 0, 0..1);
        }
    }

    /// The surface's next texture; `None` when there is none to draw into this time (the
    /// surface timed out, is hidden, or was just reconfigured).
    fn next_texture(&mut self) -> Result<Option<wgpu::SurfaceTexture>, String> {
        match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => Ok(Some(t)),
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                Ok(None)
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                Ok(None)
            }
            wgpu::CurrentSurfaceTexture::Validation => {
                Err("the surface texture failed validation".into())
            }
        }
    }

    /// Draws one frame.
    pub fn render(&mut self) -> Result<(), String> {
        let Some(frame) = self.next_texture()? else { return Ok(()) };
        let width = self.model_width();
        let aspect = width as f32 / self.config.height as f32;
        let frustum = prep::Frustum {
            view_proj: self.camera.view_proj(aspect),
            viewport: [width as f32, self.config.height as f32],
            bar_width: self.bar_width,
            fade: self.bar_fade,
        };
        let mut scratch = std::mem::take(&mut self.quads);
        let quads = self.cull(&self.model, &frustum, &mut scratch);
        let other_quads = self.other.as_ref().map_or(0, |o| self.cull(o, &frustum, &mut scratch));
        self.quads = scratch;
        self.drawn = (quads + other_quads) / 6;
        // A low key light (about 40 degrees up, from the south-west): slopes read by shade.
        let light = glam::Vec3::new(0.45, -0.6, 0.66).normalize();
        let globals = Globals {
            view_proj: frustum.view_proj.to_cols_array_2d(),
            viewport: [width as f32, self.config.height as f32, self.bar_width, self.bar_fade],
            light_dir: [light.x, light.y, light.z, 0.0],
            cladding: [0.72, 0.80, 0.88, self.cladding_alpha],
            section: self.section.unwrap_or([0.0; 4]),
            eye: {
                let e = self.camera.eye();
                let px_per_m = self.config.height as f32 / (2.0 * (0.5 * self.camera.fov_y).tan());
                [e.x, e.y, e.z, self.typical_bar * px_per_m]
            },
        };
        self.queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        let view = frame.texture.create_view(&Default::default());
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: 0.96,
                            g: 0.97,
                            b: 0.98,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            let (w, h) = (width as f32, self.config.height as f32);
            if let Some(other) = &self.other {
                pass.set_viewport(0.0, 0.0, w, h, 0.0, 1.0);
                self.draw_model(&mut pass, other, other_quads);
                pass.set_viewport(self.config.width as f32 - w, 0.0, w, h, 0.0, 1.0);
            }
            self.draw_model(&mut pass, &self.model, quads);
        }
        self.queue.submit([encoder.finish()]);
        self.queue.present(frame);
        Ok(())
    }
}
