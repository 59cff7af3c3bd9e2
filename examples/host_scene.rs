//! A renderer of its own that takes skylut's sky: a few spheres standing on the planet's ground,
//! drawn by this program's own fragment shader, which calls skylut's WGSL lookups for the sky
//! behind them, the sun and sky light on them and the air between them and the camera. The
//! device is this program's; skylut bakes its tables there and hands over three bind groups.
//!
//! ```sh
//! cargo run --release --example host_scene                              # a window; Esc closes it
//! cargo run --release --example host_scene -- --headless frame.exr      # one frame, no window
//! cargo run --release --example host_scene -- --headless frame.exr --quality fast
//! ```
//!
//! Headless, the frame is written linear: radiance in R, G, B (the solar irradiance unit per
//! steradian) and in A 1 where a surface (a sphere or the ground) was hit, 0 for the sky.
//! `tests/suite/examples.rs` holds its sky pixels to skylut's own render of the same camera.

use anyhow::{bail, Context};
use skylut::gpu::{AdapterSummary, GpuContext};
use skylut::host::Sky;
use skylut::wgpu;
use std::sync::Arc;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, KeyEvent, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

/// The camera and the sun, in the planet's frame (z up at the camera, azimuth from +x).
pub const CAMERA_ALTITUDE_M: f64 = 300.0;
pub const VIEW_ZENITH_DEG: f64 = 84.0;
pub const VIEW_AZIMUTH_DEG: f64 = 0.0;
pub const SUN_ZENITH_DEG: f64 = 72.0;
pub const SUN_AZIMUTH_DEG: f64 = 35.0;
pub const FOV_DEG: f64 = 60.0;
/// The headless frame's size.
const HEADLESS_SIZE: (u32, u32) = (192, 108);

/// This program's own part of the shader: its camera (group 3), a full-screen triangle, spheres
/// and the ground sphere traced per pixel, lit with skylut's functions.
const SCENE_WGSL: &str = r#"
struct Camera {
    position_km: vec3<f32>,
    tan_half_fov: f32,
    right: vec3<f32>,
    aspect: f32,
    up: vec3<f32>,
    exposure: f32,
    forward: vec3<f32>,
    // 1: exposure and a tone curve for a window; 0: linear radiance, A = 1 on surfaces.
    display: f32,
    sun: vec3<f32>,
    _padding: f32,
    size: vec2<f32>,
    _padding2: vec2<f32>,
}
@group(3) @binding(0) var<uniform> camera: Camera;

@vertex
fn vertex(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(corner * 2.0 - 1.0, 0.0, 1.0);
}

// Nearest positive distance along `direction` to a sphere, or -1.
fn hit_sphere(origin: vec3<f32>, direction: vec3<f32>, centre: vec3<f32>, radius: f32) -> f32 {
    let offset = origin - centre;
    let b = dot(offset, direction);
    let c = dot(offset, offset) - radius * radius;
    let discriminant = b * b - c;
    if (discriminant < 0.0) {
        return -1.0;
    }
    let root = sqrt(discriminant);
    if (-b - root > 0.0) {
        return -b - root;
    }
    if (-b + root > 0.0) {
        return -b + root;
    }
    return -1.0;
}

@fragment
fn fragment(@builtin(position) position: vec4<f32>) -> @location(0) vec4<f32> {
    let ndc = position.xy / camera.size * 2.0 - vec2<f32>(1.0);
    let view = normalize(camera.forward + camera.right * (ndc.x * camera.tan_half_fov * camera.aspect) - camera.up * (ndc.y * camera.tan_half_fov));
    let origin = camera.position_km;
    let ground_km = atmosphere.bottom_radius_km;
    // Three spheres on the ground ahead (east, north offsets in km; radius in km) and an
    // albedo each; the planet's ground under them.
    var nearest = 1e30;
    var centre = vec3<f32>(0.0);
    var albedo = vec3<f32>(0.0);
    for (var index = 0u; index < 3u; index++) {
        let placement = array<vec4<f32>, 3>(
            vec4<f32>(1.2, -0.35, 0.12, 0.0),
            vec4<f32>(2.0, 0.25, 0.2, 1.0),
            vec4<f32>(4.5, -0.8, 0.45, 2.0),
        )[index];
        let colour = array<vec3<f32>, 3>(vec3<f32>(0.7, 0.15, 0.1), vec3<f32>(0.8, 0.8, 0.75), vec3<f32>(0.1, 0.3, 0.6))[index];
        let at = normalize(vec3<f32>(placement.x, placement.y, ground_km)) * (ground_km + placement.z);
        let distance = hit_sphere(origin, view, at, placement.z);
        if (distance > 0.0 && distance < nearest) {
            nearest = distance;
            centre = at;
            albedo = colour;
        }
    }
    let ground = hit_sphere(origin, view, vec3<f32>(0.0), ground_km);
    var on_ground = false;
    if (ground > 0.0 && ground < nearest) {
        nearest = ground;
        centre = vec3<f32>(0.0);
        albedo = atmosphere.ground_albedo.xyz;
        on_ground = true;
    }
    var radiance: vec3<f32>;
    var surface = 0.0;
    if (nearest < 1e29) {
        let point = origin + view * nearest;
        let normal = normalize(point - centre);
        let light = skylut_sun_and_sky_irradiance(point, normal, camera.sun);
        let reflected = albedo / 3.14159265 * (light.sun + light.sky);
        let air = skylut_sky_to_point(origin, point, camera.sun);
        radiance = reflected * air.transmittance + air.radiance;
        surface = 1.0;
    } else {
        radiance = skylut_sky(origin, view, camera.sun).radiance + skylut_sun_disc(origin, view, camera.sun);
    }
    if (camera.display > 0.5) {
        return vec4<f32>(vec3<f32>(1.0) - exp(-radiance * camera.exposure), 1.0);
    }
    return vec4<f32>(radiance, surface);
}
"#;

/// The camera uniform, as `Camera` above lays it out.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraUniform {
    position_km: [f32; 3],
    tan_half_fov: f32,
    right: [f32; 3],
    aspect: f32,
    up: [f32; 3],
    exposure: f32,
    forward: [f32; 3],
    display: f32,
    sun: [f32; 3],
    _padding: f32,
    size: [f32; 2],
    _padding2: [f32; 2],
}

/// A unit direction from its zenith angle and azimuth in this frame.
fn direction(zenith_deg: f64, azimuth_deg: f64) -> glam::DVec3 {
    let (zenith, azimuth) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
    glam::DVec3::new(
        zenith.sin() * azimuth.cos(),
        zenith.sin() * azimuth.sin(),
        zenith.cos(),
    )
}

fn camera_uniform(bottom_radius_m: f64, size: (u32, u32), display: bool) -> CameraUniform {
    let position = glam::DVec3::Z * (bottom_radius_m + CAMERA_ALTITUDE_M) / 1000.0;
    let forward = direction(VIEW_ZENITH_DEG, VIEW_AZIMUTH_DEG);
    let right = forward.cross(glam::DVec3::Z).normalize();
    let up = right.cross(forward);
    let f32s = |vector: glam::DVec3| vector.as_vec3().to_array();
    CameraUniform {
        position_km: f32s(position),
        tan_half_fov: (0.5 * FOV_DEG.to_radians()).tan() as f32,
        right: f32s(right),
        aspect: size.0 as f32 / size.1 as f32,
        up: f32s(up),
        exposure: 10.0,
        forward: f32s(forward),
        display: if display { 1.0 } else { 0.0 },
        sun: f32s(direction(SUN_ZENITH_DEG, SUN_AZIMUTH_DEG)),
        _padding: 0.0,
        size: [size.0 as f32, size.1 as f32],
        _padding2: [0.0; 2],
    }
}

/// This program's device: an adapter of its own, asking for filterable rgba32float textures
/// where offered (skylut's lookups then use the sampler).
async fn open_device(
    instance: &wgpu::Instance,
    surface: Option<&wgpu::Surface<'_>>,
) -> anyhow::Result<(wgpu::Adapter, wgpu::Device, wgpu::Queue)> {
    let adapter = instance
        .request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            apply_limit_buckets: false,
        })
        .await
        .context("no GPU adapter")?;
    let (device, queue) = adapter
        .request_device(&wgpu::DeviceDescriptor {
            label: Some("host_scene"),
            required_features: adapter.features() & wgpu::Features::FLOAT32_FILTERABLE,
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        })
        .await?;
    Ok((adapter, device, queue))
}

/// The scene's pipeline and camera, drawing into targets of `format`.
struct Scene {
    pipeline: wgpu::RenderPipeline,
    camera_buffer: wgpu::Buffer,
    camera_group: wgpu::BindGroup,
}

impl Scene {
    fn new(device: &wgpu::Device, sky: &Sky, format: wgpu::TextureFormat) -> anyhow::Result<Scene> {
        // skylut's module first, then this program's code.
        let source = skylut::host::wgsl(device)? + SCENE_WGSL;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("host scene"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let camera_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let [atmosphere, lut, tables] = sky.bind_group_layouts();
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("host scene"),
            bind_group_layouts: &[
                Some(atmosphere),
                Some(lut),
                Some(tables),
                Some(&camera_layout),
            ],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("host scene"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vertex"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fragment"),
                compilation_options: Default::default(),
                targets: &[Some(format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let camera_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera"),
            size: std::mem::size_of::<CameraUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let camera_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera"),
            layout: &camera_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: camera_buffer.as_entire_binding(),
            }],
        });
        Ok(Scene {
            pipeline,
            camera_buffer,
            camera_group,
        })
    }

    /// Records the frame into `target`.
    fn draw(
        &self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        sky: &Sky,
        camera: CameraUniform,
        target: &wgpu::TextureView,
    ) -> anyhow::Result<()> {
        queue.write_buffer(&self.camera_buffer, 0, bytemuck::bytes_of(&camera));
        let Some(sky_groups) = sky.bind_groups() else {
            bail!("the sky is not baked");
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("host scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        for (index, group) in sky_groups.into_iter().enumerate() {
            pass.set_bind_group(index as u32, group, &[]);
        }
        pass.set_bind_group(3, &self.camera_group, &[]);
        pass.draw(0..3, 0..1);
        Ok(())
    }
}

/// skylut's tables of the default Earth on this program's device.
fn bake_sky(context: &GpuContext, quality: skylut::scene::Quality) -> anyhow::Result<Sky> {
    let mut scene = skylut::scene::Scene::default_scene();
    scene.bake = quality.apply(&scene.bake);
    let mut sky = Sky::new(context)?;
    let started = std::time::Instant::now();
    sky.bake(
        context,
        &skylut::atmosphere::earth(),
        &skylut::bake::BakeSettings::from_scene(&scene),
    )?;
    eprintln!(
        "skylut baked its tables in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    Ok(sky)
}

/// One frame into an rgba32float texture, read back and written as a linear EXR.
fn headless(path: &std::path::Path, quality: skylut::scene::Quality) -> anyhow::Result<()> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let (adapter, device, queue) = pollster::block_on(open_device(&instance, None))?;
    let context = GpuContext::from_device(
        device.clone(),
        queue.clone(),
        AdapterSummary::from(&adapter.get_info()),
    );
    let sky = bake_sky(&context, quality)?;
    let format = wgpu::TextureFormat::Rgba32Float;
    let scene = Scene::new(&device, &sky, format)?;
    let (width, height) = HEADLESS_SIZE;
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("frame"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let row_bytes = width * 16;
    let padded =
        row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("frame read-back"),
        size: padded as u64 * height as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("frame"),
    });
    let bottom_radius_m = skylut::atmosphere::earth().bottom_radius_m;
    scene.draw(
        &queue,
        &mut encoder,
        &sky,
        camera_uniform(bottom_radius_m, HEADLESS_SIZE, false),
        &target.create_view(&Default::default()),
    )?;
    encoder.copy_texture_to_buffer(
        target.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: None,
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([encoder.finish()]);
    staging.slice(..).map_async(wgpu::MapMode::Read, |_| {});
    device.poll(wgpu::PollType::wait_indefinitely())?;
    let mapped = staging.slice(..).get_mapped_range()?;
    let pixels: Vec<[f32; 4]> = (0..height as usize)
        .flat_map(|row| {
            let start = row * padded as usize;
            bytemuck::cast_slice::<u8, [f32; 4]>(&mapped[start..start + row_bytes as usize])
                .to_vec()
        })
        .collect();
    drop(mapped);
    exr::prelude::write_rgba_file(path, width as usize, height as usize, |x, y| {
        let [r, g, b, a] = pixels[x + width as usize * y];
        (r, g, b, a)
    })
    .with_context(|| format!("cannot write {}", path.display()))?;
    println!("{}", path.display());
    Ok(())
}

/// The window: the scene drawn every time the window asks.
struct App {
    instance: wgpu::Instance,
    quality: skylut::scene::Quality,
    state: Option<WindowState>,
    error: Option<anyhow::Error>,
}

struct WindowState {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
    sky: Sky,
    scene: Scene,
}

impl WindowState {
    fn new(
        event_loop: &ActiveEventLoop,
        instance: &wgpu::Instance,
        quality: skylut::scene::Quality,
    ) -> anyhow::Result<WindowState> {
        let window = Arc::new(
            event_loop.create_window(
                Window::default_attributes()
                    .with_title("host_scene: skylut's sky in a renderer of its own"),
            )?,
        );
        let surface = instance.create_surface(window.clone())?;
        let (adapter, device, queue) = pollster::block_on(open_device(instance, Some(&surface)))?;
        let context = GpuContext::from_device(
            device.clone(),
            queue.clone(),
            AdapterSummary::from(&adapter.get_info()),
        );
        let sky = bake_sky(&context, quality)?;
        let capabilities = surface.get_capabilities(&adapter);
        // An sRGB format where offered: the shader's output is then encoded on the way out.
        let format = capabilities
            .formats
            .iter()
            .copied()
            .find(|format| format.is_srgb())
            .unwrap_or(capabilities.formats[0]);
        let size = window.inner_size();
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: capabilities.alpha_modes[0],
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&device, &config);
        let scene = Scene::new(&device, &sky, format)?;
        Ok(WindowState {
            window,
            surface,
            config,
            device,
            queue,
            sky,
            scene,
        })
    }

    fn redraw(&mut self) -> anyhow::Result<()> {
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame)
            | wgpu::CurrentSurfaceTexture::Suboptimal(frame) => frame,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.device, &self.config);
                return Ok(());
            }
            _ => return Ok(()),
        };
        let view = frame.texture.create_view(&Default::default());
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let camera = camera_uniform(
            skylut::atmosphere::earth().bottom_radius_m,
            (self.config.width, self.config.height),
            true,
        );
        self.scene
            .draw(&self.queue, &mut encoder, &self.sky, camera, &view)?;
        self.queue.submit([encoder.finish()]);
        self.queue.present(frame);
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_none() {
            match WindowState::new(event_loop, &self.instance, self.quality) {
                Ok(state) => {
                    state.window.request_redraw();
                    self.state = Some(state);
                }
                Err(error) => {
                    self.error = Some(error);
                    event_loop.exit();
                }
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(state) = self.state.as_mut() else {
            return;
        };
        match event {
            WindowEvent::CloseRequested
            | WindowEvent::KeyboardInput {
                event:
                    KeyEvent {
                        physical_key: PhysicalKey::Code(KeyCode::Escape),
                        state: ElementState::Pressed,
                        ..
                    },
                ..
            } => event_loop.exit(),
            WindowEvent::Resized(size) => {
                state.config.width = size.width.max(1);
                state.config.height = size.height.max(1);
                state.surface.configure(&state.device, &state.config);
                state.window.request_redraw();
            }
            WindowEvent::RedrawRequested => {
                if let Err(error) = state.redraw() {
                    self.error = Some(error);
                    event_loop.exit();
                }
            }
            _ => {}
        }
    }
}

fn main() -> anyhow::Result<()> {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    let mut headless_out = None;
    let mut quality = None;
    let mut rest = arguments.iter();
    while let Some(argument) = rest.next() {
        match argument.as_str() {
            "--headless" => {
                headless_out = Some(
                    rest.next()
                        .context("--headless FILE.exr: the file is missing")?,
                )
            }
            "--quality" => {
                let name = rest
                    .next()
                    .context("--quality: accepted: fast, balanced, reference-grade")?;
                quality = Some(match name.as_str() {
                    "fast" => skylut::scene::Quality::Fast,
                    "balanced" => skylut::scene::Quality::Balanced,
                    "reference-grade" => skylut::scene::Quality::ReferenceGrade,
                    other => bail!("--quality {other}: accepted: fast, balanced, reference-grade"),
                });
            }
            other => bail!(
                "{other}: accepted: --headless FILE.exr, --quality fast|balanced|reference-grade"
            ),
        }
    }
    if let Some(path) = headless_out {
        return headless(
            std::path::Path::new(path),
            quality.unwrap_or(skylut::scene::Quality::Balanced),
        );
    }
    let event_loop = EventLoop::new().context(
        "cannot open the window system (is DISPLAY set? --headless FILE.exr needs none)",
    )?;
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
        Box::new(event_loop.owned_display_handle()),
    ));
    let mut app = App {
        instance,
        quality: quality.unwrap_or(skylut::scene::Quality::Balanced),
        state: None,
        error: None,
    };
    event_loop.run_app(&mut app)?;
    match app.error {
        Some(error) => Err(error),
        None => Ok(()),
    }
}
