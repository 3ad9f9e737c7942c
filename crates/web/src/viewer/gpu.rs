//! wgpu on one canvas: WebGPU when the browser gives an adapter, else WebGL2.
//!
//! Draws the [`Scene`] from a [`Camera`]: the surface coloured by height with directional
//! shading, the points on top. Knows nothing of input or of the page; the [`super::Viewer`]
//! opens a new one (on a new canvas) when the device is lost. A WebGPU canvas comes out
//! blank in headless screenshots, so [`Gpu::read_pixels`] renders the same frame into a
//! texture and reads it back (used by the tests). Headless Chromium on SwiftShader cannot
//! present a WebGPU canvas at all (its GPU process has no shared-image backing for the
//! swap chain and destroys the device at the first frame), so `"webgpu-offscreen"` opens
//! WebGPU with no canvas context: every frame is drawn as usual, into nothing, and the
//! read-back renders the same draw into a texture. It is for the tests of the WebGPU
//! path only; the page never chooses it by itself.

use crate::buffers::{Chunk, chunked};
use crate::camera::{Camera, frustum_keeps};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use js_sys::Reflect;
use std::cell::Cell;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use wasm_bindgen::{JsCast, JsValue};
use web_sys::HtmlCanvasElement;

/// The window event the device-lost callback sends (the callback must be `Send`, so it
/// cannot reach the viewer itself; the viewer listens and checks its own device).
pub(super) const LOST_EVENT: &str = "quarry-gpu-lost";

/// What is shown, kept on the CPU so a new device (after a loss) can show it again.
#[derive(Default)]
pub(super) struct Scene {
    /// Surface vertices, xyz f32 (origin-shifted).
    pub positions: Vec<f32>,
    /// Surface triangles.
    pub indices: Vec<u32>,
    /// Points, xyz f32.
    pub points: Vec<f32>,
    /// A path drawn as a line over everything (the leak), xyz f32.
    pub path: Vec<f32>,
    /// RGBA per surface vertex: the surface in these colours instead of the ramp
    /// (empty: the ramp).
    pub colors: Vec<u8>,
    /// Line segments drawn over everything (the skeleton, portal outlines): a line
    /// list, xyz f32, two vertices a segment.
    pub lines: Vec<f32>,
    /// RGBA per line vertex.
    pub line_colors: Vec<u8>,
    /// Draw the points over the surface (they are always drawn when there is none).
    pub show_points: bool,
    /// Lowest and highest z, for the colour ramp.
    pub heights: [f32; 2],
    /// What the surface's colour shows.
    pub color: Color,
}

/// What the surface's colour ramp shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Color {
    /// Its height, lowest to highest.
    #[default]
    Height,
    /// Its slope, flat (0 degrees) to vertical (90).
    Slope,
}

/// Surface triangles a chunk holds at most: the scan's 155,000 triangles make 128
/// chunks, few enough draws a frame, small enough that a player in the pit skips most.
const CHUNK_TRIANGLES: usize = 2048;

/// Clear colour (a dark slate), also what the tests call background.
const BACKGROUND: wgpu::Color = wgpu::Color { r: 0.07, g: 0.08, b: 0.10, a: 1.0 };
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24Plus;
/// Towards the light: high in the south-east sky.
const LIGHT: [f32; 3] = [0.45, -0.35, 0.82];

/// A vertex with its own colour (RGBA bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct ColoredVertex {
    position: [f32; 3],
    color: [u8; 4],
}

/// The shader's uniform block (see `shader.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct Uniforms {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    height: [f32; 4],
}

struct Drawable {
    vertices: wgpu::Buffer,
    indices: Option<wgpu::Buffer>,
    count: u32,
}

struct Opened {
    instance: wgpu::Instance,
    /// None for `"webgpu-offscreen"`.
    surface: Option<wgpu::Surface<'static>>,
    adapter: wgpu::Adapter,
    backend: &'static str,
}

/// A WebGPU instance and adapter, or why there is none.
async fn webgpu() -> Result<(wgpu::Instance, wgpu::Adapter), String> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::BROWSER_WEBGPU,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    match instance.request_adapter(&wgpu::RequestAdapterOptions::default()).await {
        Ok(adapter) if adapter.get_info().backend == wgpu::Backend::BrowserWebGpu => Ok((instance, adapter)),
        Ok(_) => Err("no WebGPU adapter".into()),
        Err(e) => Err(format!("no WebGPU adapter: {e}")),
    }
}

/// WebGPU first (without touching the canvas, so WebGL2 can still take it), then WebGL2.
async fn open(canvas: &HtmlCanvasElement, prefer: &str) -> Result<Opened, String> {
    let mut why = String::new();
    if prefer == "webgpu-offscreen" {
        let (instance, adapter) = webgpu().await?;
        return Ok(Opened { instance, surface: None, adapter, backend: "webgpu" });
    }
    if prefer != "webgl2" {
        match webgpu().await {
            Ok((instance, adapter)) => {
                let surface = instance
                    .create_surface(wgpu::SurfaceTarget::Canvas(canvas.clone()))
                    .map_err(|e| format!("WebGPU canvas: {e}"))?;
                return Ok(Opened { instance, surface: Some(surface), adapter, backend: "webgpu" });
            }
            Err(e) => why = e,
        }
        if prefer == "webgpu" {
            return Err(why);
        }
    }
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: wgpu::Backends::GL,
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let surface = instance
        .create_surface(wgpu::SurfaceTarget::Canvas(canvas.clone()))
        .map_err(|e| format!("WebGL2 canvas: {e} ({why})"))?;
    let adapter = instance
        .request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        })
        .await
        .map_err(|e| format!("neither WebGPU nor WebGL2 is available: {e} ({why})"))?;
    Ok(Opened { instance, surface: Some(surface), adapter, backend: "webgl2" })
}

fn depth_view(device: &wgpu::Device, width: u32, height: u32) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("depth"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&wgpu::TextureViewDescriptor::default())
}

#[expect(clippy::too_many_arguments, reason = "one pipeline's every choice, named at each call")]
fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    format: wgpu::TextureFormat,
    fragment: &str,
    topology: wgpu::PrimitiveTopology,
    on_top: bool,
    colored: bool,
) -> wgpu::RenderPipeline {
    let plain = wgpu::vertex_attr_array![0 => Float32x3];
    let with_color = wgpu::vertex_attr_array![0 => Float32x3, 1 => Unorm8x4];
    let (stride, attributes): (usize, &[wgpu::VertexAttribute]) = if colored {
        (std::mem::size_of::<ColoredVertex>(), &with_color)
    } else {
        // A plain vertex: an origin-shifted position in f32.
        (std::mem::size_of::<[f32; 3]>(), &plain)
    };
    let buffers = [Some(wgpu::VertexBufferLayout {
        array_stride: stride as wgpu::BufferAddress,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes,
    })];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(fragment),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(if colored { "vs_colored" } else { "vs_main" }),
            compilation_options: Default::default(),
            buffers: &buffers,
        },
        primitive: wgpu::PrimitiveState { topology, cull_mode: None, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(!on_top),
            depth_compare: Some(if on_top {
                wgpu::CompareFunction::Always
            } else {
                wgpu::CompareFunction::LessEqual
            }),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        }),
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fragment),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The GPU side of the view on one canvas.
pub(super) struct Gpu {
    /// Kept alive for the surface's and the device's sake.
    _instance: wgpu::Instance,
    _adapter: wgpu::Adapter,
    /// None when drawing off screen (`"webgpu-offscreen"`).
    surface: Option<wgpu::Surface<'static>>,
    device: wgpu::Device,
    queue: wgpu::Queue,
    config: wgpu::SurfaceConfiguration,
    depth: wgpu::TextureView,
    surface_pipeline: wgpu::RenderPipeline,
    points_pipeline: wgpu::RenderPipeline,
    path_pipeline: wgpu::RenderPipeline,
    colored_pipeline: wgpu::RenderPipeline,
    lines_pipeline: wgpu::RenderPipeline,
    uniforms: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    mesh: Option<Drawable>,
    points: Option<Drawable>,
    path: Option<Drawable>,
    /// The surface with its own colours (instead of `mesh`).
    colored: Option<Drawable>,
    lines: Option<Drawable>,
    /// The surface's triangles (of `mesh` or `colored`) in runs of neighbours, each
    /// drawn only when its box is in the camera's frustum.
    chunks: Vec<Chunk>,
    /// Surface triangles the last frame drew (after the frustum's cut).
    drawn: Cell<u32>,
    /// `"webgpu"` or `"webgl2"`.
    pub backend: &'static str,
    /// Set when the browser takes the device away (a driver reset, `device.destroy()`,
    /// a lost WebGL context).
    lost: Arc<AtomicBool>,
}

impl Gpu {
    /// Open the GPU on `canvas`. `prefer`: `"webgpu"` (WebGPU only), `"webgl2"` (WebGL2
    /// only) or anything else (WebGPU, else WebGL2).
    ///
    /// # Errors
    /// When the browser offers neither, or the device cannot be made.
    pub async fn open(canvas: &HtmlCanvasElement, prefer: &str) -> Result<Gpu, String> {
        let Opened { instance, surface, adapter, backend } = open(canvas, prefer).await?;
        let base = if backend == "webgl2" {
            wgpu::Limits::downlevel_webgl2_defaults()
        } else {
            wgpu::Limits::downlevel_defaults()
        };
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("quarry viewer"),
                required_limits: base.using_resolution(adapter.limits()),
                ..Default::default()
            })
            .await
            .map_err(|e| e.to_string())?;
        device.on_uncaptured_error(Arc::new(|e: wgpu::Error| {
            web_sys::console::error_1(&JsValue::from_str(&format!("viewer GPU error: {e}")));
        }));
        let lost = Arc::new(AtomicBool::new(false));
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            flag.store(true, Ordering::SeqCst);
            web_sys::console::warn_1(&JsValue::from_str(&format!(
                "viewer: GPU device lost ({reason:?}): {message}"
            )));
            if let Some(window) = web_sys::window()
                && let Ok(event) = web_sys::Event::new(LOST_EVENT)
            {
                let _ = window.dispatch_event(&event);
            }
        });

        let width = canvas.width().max(1);
        let height = canvas.height().max(1);
        let config = match &surface {
            Some(surface) => {
                let mut config = surface
                    .get_default_config(&adapter, width, height)
                    .ok_or_else(|| "the canvas cannot be rendered to by this adapter".to_string())?;
                // A linear (non-sRGB) format, so both backends give the same pixel values.
                let caps = surface.get_capabilities(&adapter);
                if let Some(&f) = caps.formats.iter().find(|f| !f.is_srgb()) {
                    config.format = f;
                }
                config.view_formats.clear();
                surface.configure(&device, &config);
                config
            }
            // The format a WebGPU canvas prefers in Chromium.
            None => wgpu::SurfaceConfiguration {
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                format: wgpu::TextureFormat::Bgra8Unorm,
                color_space: wgpu::SurfaceColorSpace::Auto,
                width,
                height,
                present_mode: wgpu::PresentMode::Fifo,
                desired_maximum_frame_latency: 2,
                alpha_mode: wgpu::CompositeAlphaMode::Opaque,
                view_formats: Vec::new(),
            },
        };

        let module = device.create_shader_module(wgpu::include_wgsl!("shader.wgsl"));
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("uniforms"),
            size: std::mem::size_of::<Uniforms>() as wgpu::BufferAddress,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("uniforms"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("uniforms"),
            layout: &bind_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("viewer"),
            bind_group_layouts: &[Some(&bind_layout)],
            immediate_size: 0,
        });
        let surface_pipeline = pipeline(
            &device,
            &layout,
            &module,
            config.format,
            "fs_surface",
            wgpu::PrimitiveTopology::TriangleList,
            false,
            false,
        );
        let points_pipeline = pipeline(
            &device,
            &layout,
            &module,
            config.format,
            "fs_points",
            wgpu::PrimitiveTopology::PointList,
            false,
            false,
        );
        let path_pipeline = pipeline(
            &device,
            &layout,
            &module,
            config.format,
            "fs_path",
            wgpu::PrimitiveTopology::LineStrip,
            true,
            false,
        );
        let colored_pipeline = pipeline(
            &device,
            &layout,
            &module,
            config.format,
            "fs_colored",
            wgpu::PrimitiveTopology::TriangleList,
            false,
            true,
        );
        let lines_pipeline = pipeline(
            &device,
            &layout,
            &module,
            config.format,
            "fs_line",
            wgpu::PrimitiveTopology::LineList,
            true,
            true,
        );
        let depth = depth_view(&device, width, height);
        Ok(Gpu {
            _instance: instance,
            _adapter: adapter,
            surface,
            device,
            queue,
            config,
            depth,
            surface_pipeline,
            points_pipeline,
            path_pipeline,
            colored_pipeline,
            lines_pipeline,
            uniforms,
            bind_group,
            mesh: None,
            points: None,
            path: None,
            colored: None,
            lines: None,
            chunks: Vec::new(),
            drawn: Cell::new(0),
            backend,
            lost,
        })
    }

    /// Whether the device is gone: nothing draws any more.
    pub fn is_lost(&self) -> bool {
        self.lost.load(Ordering::SeqCst)
    }

    /// Note a loss the device itself does not report (a lost WebGL context).
    pub fn mark_lost(&self) {
        self.lost.store(true, Ordering::SeqCst);
    }

    /// Take the device away as a driver reset would (a debug hook for the tests):
    /// `device.destroy()` on WebGPU, `WEBGL_lose_context` on WebGL2.
    pub fn lose(&self, canvas: &HtmlCanvasElement) {
        if self.backend == "webgpu" {
            self.device.destroy();
            return;
        }
        let context = canvas.get_context("webgl2").ok().flatten().map(JsValue::from);
        let call = |target: &JsValue, name: &str, arg: Option<&JsValue>| -> Option<JsValue> {
            let f =
                Reflect::get(target, &JsValue::from_str(name)).ok()?.dyn_into::<js_sys::Function>().ok()?;
            match arg {
                Some(a) => f.call1(target, a).ok(),
                None => f.call0(target).ok(),
            }
        };
        let extension =
            context.and_then(|c| call(&c, "getExtension", Some(&JsValue::from_str("WEBGL_lose_context"))));
        match extension.filter(|e| !e.is_null() && !e.is_undefined()) {
            Some(e) => {
                let _ = call(&e, "loseContext", None);
            }
            // No extension: at least stop drawing, so the viewer opens a new context.
            None => self.mark_lost(),
        }
    }

    /// Upload what `scene` shows.
    pub fn show(&mut self, scene: &Scene) {
        let colored = !scene.colors.is_empty() && scene.colors.len() / 4 == scene.positions.len() / 3;
        let (indices, chunks) = chunked(&scene.positions, &scene.indices, CHUNK_TRIANGLES);
        self.chunks = chunks;
        if colored {
            self.mesh = None;
            self.colored = self.upload_colored(&scene.positions, &scene.colors, Some(&indices), "colored");
        } else {
            self.colored = None;
            self.mesh = self.upload(&scene.positions, Some(&indices), "surface");
        }
        self.points = self.upload(&scene.points, None, "points");
        self.path = self.upload(&scene.path, None, "path");
        self.lines = self.upload_colored(&scene.lines, &scene.line_colors, None, "lines");
    }

    /// Follow a new canvas size in device pixels.
    pub fn resize(&mut self, width: u32, height: u32) {
        let (width, height) = (width.max(1), height.max(1));
        if width == self.config.width && height == self.config.height {
            return;
        }
        self.config.width = width;
        self.config.height = height;
        if let Some(surface) = &self.surface {
            surface.configure(&self.device, &self.config);
        }
        self.depth = depth_view(&self.device, width, height);
    }

    /// Width and height of the render target in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// Draw a frame on the canvas.
    ///
    /// # Errors
    /// When the device is lost.
    pub fn render(&mut self, camera: &Camera, scene: &Scene) -> Result<(), String> {
        if self.is_lost() {
            return Err("the GPU device was lost".into());
        }
        // Off screen: nothing to present (the read-back draws the frame itself).
        let Some(surface) = &self.surface else { return Ok(()) };
        let frame = match surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                surface.configure(&self.device, &self.config);
                return Ok(());
            }
            _ => return Ok(()),
        };
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        self.draw(&mut encoder, &view, camera, scene);
        self.queue.submit([encoder.finish()]);
        self.queue.present(frame);
        Ok(())
    }

    /// A GPU buffer filled by `queue.write_buffer` (not mapped at creation: Chrome's
    /// WebGPU refuses mapped-at-creation buffers beyond a small size).
    fn buffer(&self, label: &str, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        let size = (bytes.len() as u64).div_ceil(wgpu::COPY_BUFFER_ALIGNMENT) * wgpu::COPY_BUFFER_ALIGNMENT;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let whole = bytes.len() - bytes.len() % wgpu::COPY_BUFFER_ALIGNMENT as usize;
        if whole > 0 {
            self.queue.write_buffer(&buffer, 0, &bytes[..whole]);
        }
        if whole < bytes.len() {
            let mut tail = [0u8; wgpu::COPY_BUFFER_ALIGNMENT as usize];
            tail[..bytes.len() - whole].copy_from_slice(&bytes[whole..]);
            self.queue.write_buffer(&buffer, whole as u64, &tail);
        }
        buffer
    }

    fn upload(&self, positions: &[f32], indices: Option<&[u32]>, label: &str) -> Option<Drawable> {
        // A plain vertex is its three floats: the positions are the vertex buffer as they are.
        self.drawable(bytemuck::cast_slice(positions), positions.len() / 3, indices, label)
    }

    fn upload_colored(
        &self,
        positions: &[f32],
        colors: &[u8],
        indices: Option<&[u32]>,
        label: &str,
    ) -> Option<Drawable> {
        if colors.len() / 4 != positions.len() / 3 {
            return None;
        }
        let vertices: Vec<ColoredVertex> = positions
            .as_chunks::<3>()
            .0
            .iter()
            .zip(colors.as_chunks::<4>().0)
            .map(|(&position, &color)| ColoredVertex { position, color })
            .collect();
        self.drawable(bytemuck::cast_slice(&vertices), vertices.len(), indices, label)
    }

    /// `count` vertices (`bytes`) and their `indices` as GPU buffers; `None` when there is
    /// nothing to draw (no vertices, or an empty index list).
    fn drawable(&self, bytes: &[u8], count: usize, indices: Option<&[u32]>, label: &str) -> Option<Drawable> {
        if count == 0 {
            return None;
        }
        let vbuf = self.buffer(label, bytes, wgpu::BufferUsages::VERTEX);
        let (ibuf, count) = match indices {
            Some(i) if !i.is_empty() => {
                (Some(self.buffer(label, bytemuck::cast_slice(i), wgpu::BufferUsages::INDEX)), i.len() as u32)
            }
            Some(_) => return None,
            None => (None, count as u32),
        };
        Some(Drawable { vertices: vbuf, indices: ibuf, count })
    }

    /// Surface triangles the last frame drew (after the frustum's cut).
    pub fn drawn(&self) -> u32 {
        self.drawn.get()
    }

    /// The runs of `chunks` whose boxes are in the frustum of `view_proj`, neighbouring
    /// ones joined into one draw: index ranges.
    fn visible(&self, view_proj: &glam::Mat4) -> Vec<std::ops::Range<u32>> {
        let mut runs: Vec<std::ops::Range<u32>> = Vec::new();
        for c in self.chunks.iter().filter(|c| frustum_keeps(view_proj, c.lo, c.hi)) {
            match runs.last_mut() {
                Some(r) if r.end == c.first => r.end += c.count,
                _ => runs.push(c.first..c.first + c.count),
            }
        }
        runs
    }

    fn draw(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        camera: &Camera,
        scene: &Scene,
    ) {
        let eye = camera.eye();
        let light = Vec3::from(LIGHT).normalize();
        let view_proj = camera.view_proj();
        let runs = self.visible(&view_proj);
        self.drawn.set(runs.iter().map(|r| (r.end - r.start) / 3).sum());
        let u = Uniforms {
            view_proj: view_proj.to_cols_array_2d(),
            eye: [eye.x, eye.y, eye.z, 1.0],
            light: [light.x, light.y, light.z, 0.0],
            height: [
                scene.heights[0],
                scene.heights[1],
                if scene.color == Color::Slope { 1.0 } else { 0.0 },
                0.0,
            ],
        };
        self.queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&u));
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("view"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(BACKGROUND), store: wgpu::StoreOp::Store },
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
        if let Some(m) = &self.mesh
            && let Some(ibuf) = &m.indices
        {
            pass.set_pipeline(&self.surface_pipeline);
            pass.set_vertex_buffer(0, m.vertices.slice(..));
            pass.set_index_buffer(ibuf.slice(..), wgpu::IndexFormat::Uint32);
            for r in &runs {
                pass.draw_indexed(r.clone(), 0, 0..1);
            }
        }
        if let Some(m) = &self.colored
            && let Some(ibuf) = &m.indices
        {
            pass.set_pipeline(&self.colored_pipeline);
            pass.set_vertex_buffer(0, m.vertices.slice(..));
            pass.set_index_buffer(ibuf.slice(..), wgpu::IndexFormat::Uint32);
            for r in &runs {
                pass.draw_indexed(r.clone(), 0, 0..1);
            }
        }
        if let Some(p) = &self.points
            && (scene.show_points || (self.mesh.is_none() && self.colored.is_none()))
        {
            pass.set_pipeline(&self.points_pipeline);
            pass.set_vertex_buffer(0, p.vertices.slice(..));
            pass.draw(0..p.count, 0..1);
        }
        if let Some(l) = &self.lines {
            pass.set_pipeline(&self.lines_pipeline);
            pass.set_vertex_buffer(0, l.vertices.slice(..));
            pass.draw(0..l.count, 0..1);
        }
        if let Some(p) = &self.path {
            pass.set_pipeline(&self.path_pipeline);
            pass.set_vertex_buffer(0, p.vertices.slice(..));
            pass.draw(0..p.count, 0..1);
        }
    }

    /// Render the view into a texture of the current size and read it back: RGBA bytes,
    /// row by row from the top (`width * height * 4`).
    pub fn read_pixels(
        &mut self,
        camera: &Camera,
        scene: &Scene,
    ) -> impl std::future::Future<Output = Result<Vec<u8>, String>> + use<> {
        let (width, height) = (self.config.width, self.config.height);
        let format = self.config.format;
        let texture = self.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("read-back"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let row = width * 4;
        let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: u64::from(padded) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder =
            self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("read-back") });
        self.draw(&mut encoder, &view, camera, scene);
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        );
        self.queue.submit([encoder.finish()]);
        let device = self.device.clone();
        let lost = self.lost.clone();
        let bgra = matches!(format, wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb);
        async move {
            if lost.load(Ordering::SeqCst) {
                return Err("the GPU device was lost".to_string());
            }
            let done: Rc<Cell<Option<Result<(), wgpu::BufferAsyncError>>>> = Rc::new(Cell::new(None));
            let flag = done.clone();
            buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| flag.set(Some(r)));
            // WebGL maps only while the device is polled.
            let mut waited = 0;
            let mapped = loop {
                let _ = device.poll(wgpu::PollType::Poll);
                if let Some(r) = done.take() {
                    break r;
                }
                if lost.load(Ordering::SeqCst) {
                    return Err("the GPU device was lost".to_string());
                }
                if waited > 20_000 {
                    return Err("read-back timed out".to_string());
                }
                gloo_timers::future::TimeoutFuture::new(4).await;
                waited += 4;
            };
            mapped.map_err(|e| {
                if lost.load(Ordering::SeqCst) {
                    "the GPU device was lost".to_string()
                } else {
                    format!("read-back: {e}")
                }
            })?;
            let mut out = Vec::with_capacity((row * height) as usize);
            {
                let data = buffer.slice(..).get_mapped_range().map_err(|e| format!("read-back: {e:?}"))?;
                for y in 0..height as usize {
                    let start = y * padded as usize;
                    out.extend_from_slice(&data[start..start + row as usize]);
                }
            }
            buffer.unmap();
            if bgra {
                for px in out.as_chunks_mut::<4>().0 {
                    px.swap(0, 2);
                }
            }
            Ok(out)
        }
    }
}
