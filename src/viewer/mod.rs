//! The interactive viewer: a winit window showing the rendered scene with egui controls over
//! it. Edits go to the scene file's sections and are resolved as a scene file would be; a
//! change of the atmosphere or the bake settings prepares a bake that runs one step (one node or
//! one scattering order) per frame, while the window keeps rendering with the tables it has.

mod baking;
mod input;
pub mod panel;

use crate::bake::{BakeSettings, Baker};
use crate::gpu::uniforms::table_scattering;
use crate::gpu::{GpuContext, GpuError};
use crate::render::frame::FrameSettings;
use crate::render::source::{self, ObtainedTables};
use crate::render::{present, GpuTables, Renderer};
use crate::scene::Scene;
use crate::terrain::{TerrainGenerator, TerrainParamsGpu, TerrainSurface, HEIGHTMAP_SIZE};
use anyhow::Context as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

/// How `skylut view` was asked to run.
#[derive(Clone, Debug, Default)]
pub struct ViewOptions {
    pub scene: Option<PathBuf>,
    /// A quality preset's `[bake]` instead of the scene's.
    pub quality: Option<crate::scene::Quality>,
    /// Scripted mode: render this many frames, then exit.
    pub frames: Option<u32>,
    /// Scripted mode: write the last frame here (PNG or EXR).
    pub screenshot: Option<PathBuf>,
    /// Scripted mode: change the Mie scattering scale every frame (as a dragged slider would)
    /// and print the frame times.
    pub stress: bool,
}

/// Whether a window system this build can open seems reachable: X11 (`DISPLAY`, which a
/// Wayland desktop's XWayland also sets), and Wayland with the `wayland` feature.
pub fn display_available() -> bool {
    let variables: &[&str] = if cfg!(feature = "wayland") {
        &["DISPLAY", "WAYLAND_DISPLAY"]
    } else {
        &["DISPLAY"]
    };
    variables
        .iter()
        .any(|name| std::env::var_os(name).is_some_and(|value| !value.is_empty()))
}

/// Opens the window and runs until it closes (or, scripted, after its frames).
pub fn run(options: ViewOptions) -> anyhow::Result<()> {
    let scene = crate::scene::load_with_quality(options.scene.as_deref(), options.quality)?;
    let event_loop = EventLoop::new().context("cannot open the window system (is DISPLAY set?)")?;
    let mut app = App {
        options,
        scene: Some(scene),
        viewer: None,
        recoveries: 0,
        result: Ok(()),
    };
    event_loop
        .run_app(&mut app)
        .context("the window's event loop failed")?;
    app.result
}

struct App {
    options: ViewOptions,
    scene: Option<Scene>,
    viewer: Option<Viewer>,
    /// How many times the viewer was made again on a new device after losing its own.
    recoveries: u32,
    result: anyhow::Result<()>,
}

/// How many lost devices in one session the viewer recovers from before it gives up.
const MAX_DEVICE_RECOVERIES: u32 = 3;

/// The test hook that destroys the viewer's device at a frame (`SKYLUT_TEST_DESTROY_DEVICE_AT_FRAME`
/// = N, counted as the scripted mode counts them), as a driver reset would, once a session.
pub const DESTROY_DEVICE_ENV: &str = "SKYLUT_TEST_DESTROY_DEVICE_AT_FRAME";

impl App {
    /// After an error: where the device was lost, a new viewer on a new device in the same
    /// window, with the scene as edited (the tables are baked again); else the error ends the
    /// session.
    fn recover_or_exit(&mut self, event_loop: &ActiveEventLoop, error: anyhow::Error) {
        let lost = self
            .viewer
            .as_ref()
            .is_some_and(|viewer| matches!(viewer.context.check(), Err(GpuError::DeviceLost(_))));
        if !lost || self.recoveries >= MAX_DEVICE_RECOVERIES {
            self.result = Err(error);
            event_loop.exit();
            return;
        }
        self.recoveries += 1;
        let old = self.viewer.take().expect("a viewer lost its device");
        eprintln!(
            "view: {error:#}; making the GPU state again on a new device (recovery {} of {MAX_DEVICE_RECOVERIES})",
            self.recoveries
        );
        let (window, scene) = (old.window.clone(), old.scene.clone());
        // The window's surface goes with the old viewer before the new one makes its own.
        drop(old);
        match Viewer::new(
            event_loop,
            scene,
            self.options.clone(),
            Some(window),
            self.recoveries,
        ) {
            Ok(mut viewer) => {
                viewer.log(format!(
                    "the GPU device was lost; recovered on a new one ({})",
                    viewer.context.adapter
                ));
                eprintln!("view: recovered: a new device, the scene's tables baking again");
                self.viewer = Some(viewer);
            }
            Err(error) => {
                self.result = Err(error.context("recovering from a lost GPU device"));
                event_loop.exit();
            }
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.viewer.is_some() {
            return;
        }
        let Some(scene) = self.scene.take() else {
            return;
        };
        match Viewer::new(event_loop, scene, self.options.clone(), None, 0) {
            Ok(viewer) => self.viewer = Some(viewer),
            Err(error) => {
                self.result = Err(error);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(viewer) = self.viewer.as_mut() else {
            return;
        };
        match viewer.handle(event_loop, event) {
            Ok(true) => {}
            Ok(false) => event_loop.exit(),
            Err(error) => self.recover_or_exit(event_loop, error),
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(viewer) = self.viewer.as_ref() {
            viewer.window.request_redraw();
        }
    }
}

/// Where the frame's tables come from.
enum FrameTables {
    /// Tables obtained whole ([`source`]): the cache's set, or the fast preset's tables baked
    /// at once when the cache has none (a picture in seconds), until the baker has the scene's
    /// own.
    Obtained {
        tables: Box<ObtainedTables>,
        /// The fast preset's, not the scene's own.
        quick: bool,
    },
    /// The viewer's own baker's.
    Baker,
    None,
}

/// The pixels of a surface texture (8-bit RGBA or BGRA) as an RGBA image.
fn read_surface(
    context: &GpuContext,
    texture: &wgpu::Texture,
    format: wgpu::TextureFormat,
) -> anyhow::Result<(u32, u32, Vec<u8>)> {
    let (width, height) = (texture.width(), texture.height());
    let row_bytes = width * 4;
    let padded =
        row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let staging = context.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("window capture"),
        size: padded as u64 * height as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = context
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("window capture"),
        });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        texture.size(),
    );
    context.queue.submit([encoder.finish()]);
    let bytes = crate::gpu::readback::read_mappable_buffer(context, &staging)?;
    let bgra = matches!(
        format,
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    );
    let mut pixels = Vec::with_capacity((row_bytes * height) as usize);
    for row in bytes.chunks(padded as usize).take(height as usize) {
        for texel in row[..row_bytes as usize].chunks(4) {
            pixels.extend_from_slice(&if bgra {
                [texel[2], texel[1], texel[0], 255]
            } else {
                [texel[0], texel[1], texel[2], 255]
            });
        }
    }
    Ok((width, height, pixels))
}

fn tables_of<'a>(source: &'a FrameTables, baker: &'a Baker) -> Option<GpuTables<'a>> {
    match source {
        FrameTables::Obtained { tables, .. } => tables.tables.gpu().ok(),
        FrameTables::Baker => GpuTables::from_baker(baker).ok(),
        FrameTables::None => None,
    }
}

/// Pointer state for the camera and sun drags.
#[derive(Default)]
struct Pointer {
    position: Option<(f64, f64)>,
    looking: bool,
    orbiting: bool,
    placing_sun: bool,
}

pub(crate) struct Viewer {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    context: GpuContext,
    egui_context: egui::Context,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    presenter: present::Presenter,
    renderer: Renderer,
    baker: Baker,
    tables: FrameTables,
    terrain_generator: TerrainGenerator,
    terrain: Option<TerrainSurface>,
    terrain_params: Option<TerrainParamsGpu>,
    /// What the panel edits and shows; `panel.file` is the scene file as edited.
    pub(crate) panel: panel::PanelModel,
    /// The scene resolved from `panel.file`.
    pub(crate) scene: Scene,
    pub(crate) scene_path: Option<PathBuf>,
    /// The atmosphere and bake settings of the tables now (or being) baked.
    baked_for: Option<(crate::atmosphere::Atmosphere, BakeSettings)>,
    /// Horizontal position of the camera over the terrain (km; the terrain slides under it).
    pub(crate) position_km: [f64; 2],
    pub(crate) time_s: f64,
    pointer: Pointer,
    keys_down: Vec<KeyCode>,
    /// True once the first tables exist (the scripted mode counts frames from then).
    first_tables: bool,
    /// When the window opened, and whether a frame from the quick tables was shown yet.
    opened: Instant,
    quick_frame_shown: bool,
    /// The scene changed during a bake: bake again once it finishes.
    rebake_wanted: bool,
    last_frame: Instant,
    frames: u32,
    options: ViewOptions,
    /// The frame at which the test hook destroys the device ([`DESTROY_DEVICE_ENV`]).
    destroy_device_at_frame: Option<u32>,
}

impl Viewer {
    /// A viewer of `scene` in `window` (a new window when None), on a new device; `recoveries`
    /// counts the lost devices before it (the test hook destroys only the first).
    fn new(
        event_loop: &ActiveEventLoop,
        scene: Scene,
        options: ViewOptions,
        window: Option<Arc<Window>>,
        recoveries: u32,
    ) -> anyhow::Result<Viewer> {
        let window = match window {
            Some(window) => window,
            None => Arc::new(
                event_loop
                    .create_window(
                        Window::default_attributes()
                            .with_title("skylut")
                            .with_inner_size(winit::dpi::PhysicalSize::new(1280, 720)),
                    )
                    .context("cannot create the window")?,
            ),
        };
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(event_loop.owned_display_handle()),
            ));
        let surface = instance
            .create_surface(window.clone())
            .context("cannot create a surface for the window")?;
        let adapter =
            pollster::block_on(
                instance.request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::from_env()
                        .unwrap_or(wgpu::PowerPreference::HighPerformance),
                    force_fallback_adapter: false,
                    compatible_surface: Some(&surface),
                    apply_limit_buckets: false,
                }),
            )
            .context("no GPU adapter can draw to this window")?;
        let context = pollster::block_on(GpuContext::from_adapter(&adapter))?;
        let size = window.inner_size();
        // COPY_SRC where offered, so the scripted mode can also save the window with its panel.
        let config = present::surface_configuration(
            &surface.get_capabilities(&adapter),
            [size.width, size.height],
            wgpu::TextureUsages::COPY_SRC,
        )
        .context("the window's surface offers no format")?;
        let format = config.format;
        surface.configure(&context.device, &config);
        let egui_context = egui::Context::default();
        let egui_state = egui_winit::State::new(
            egui_context.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(context.device.limits().max_texture_dimension_2d as usize),
        );
        let egui_renderer = egui_wgpu::Renderer::new(
            &context.device,
            format,
            egui_wgpu::RendererOptions::default(),
        );
        let presenter = present::Presenter::new(&context, format)?;
        let renderer = Renderer::new(&context)?;
        let mut baker = Baker::new(&context)?;
        // Short bake steps keep the window answering: one r slice of the scattering table per
        // step on a software adapter, eight on a GPU.
        baker.set_slices_per_step(Some(if context.adapter.is_software() { 1 } else { 8 }));
        // The transmittance pass reads the profiles from the uniform, as every other pass does:
        // compiled for each atmosphere, a dragged scale height would make its pipeline again in
        // the middle of a re-bake (one step of pipeline creation and JIT, over 150 ms on
        // lavapipe), where the general pass costs its steps a few milliseconds each.
        baker.set_specialised(false);
        let terrain_generator = TerrainGenerator::new(&context)?;
        let mut viewer = Viewer {
            window,
            surface,
            config,
            egui_context,
            egui_state,
            egui_renderer,
            presenter,
            renderer,
            baker,
            tables: FrameTables::None,
            terrain_generator,
            terrain: None,
            terrain_params: None,
            panel: panel::PanelModel::new(
                scene.file.clone(),
                options
                    .scene
                    .as_ref()
                    .map(|path| path.display().to_string())
                    .unwrap_or_else(|| "scene.toml".to_string()),
                if context.adapter.is_software() {
                    0.5
                } else {
                    1.0
                },
                context.adapter.to_string(),
            ),
            scene,
            scene_path: options.scene.clone(),
            baked_for: None,
            position_km: [0.0, 0.0],
            time_s: 0.0,
            pointer: Pointer::default(),
            keys_down: Vec::new(),
            first_tables: false,
            opened: Instant::now(),
            quick_frame_shown: false,
            rebake_wanted: false,
            last_frame: Instant::now(),
            frames: 0,
            options,
            context,
            destroy_device_at_frame: std::env::var(DESTROY_DEVICE_ENV)
                .ok()
                .and_then(|text| text.parse().ok())
                .filter(|_| recoveries == 0),
        };
        // Start from the table cache when it has this scene's tables: the window opens at once.
        if let Some(tables) = source::from_cache(&viewer.context, &viewer.scene) {
            let entry = match &tables.origin {
                source::Origin::Cache(entry) => entry.display().to_string(),
                _ => String::new(),
            };
            viewer.tables = FrameTables::Obtained {
                tables: Box::new(tables),
                quick: false,
            };
            viewer.baked_for = Some((
                viewer.scene.atmosphere.clone(),
                BakeSettings::from_scene(&viewer.scene),
            ));
            viewer.log(format!("tables from the cache ({entry})"));
        }
        if viewer.baked_for.is_none() {
            viewer.bake_quick_tables()?;
            viewer.prepare_bake()?;
        }
        Ok(viewer)
    }

    /// The frame the window shows now: the scene's, at the window's size times the scale.
    fn frame_settings(&self) -> FrameSettings {
        let mut scene = self.scene.clone();
        scene.render.width = ((self.config.width as f32 * self.panel.render_scale) as u32).max(1);
        scene.render.height = ((self.config.height as f32 * self.panel.render_scale) as u32).max(1);
        let terrain = if scene.effects.terrain {
            self.terrain_params.as_ref()
        } else {
            None
        };
        let mut settings = FrameSettings::from_scene(&scene, terrain);
        settings.frame_index = self.frames;
        settings
    }

    fn gpu_tables(&self) -> Option<GpuTables<'_>> {
        tables_of(&self.tables, &self.baker)
    }

    /// Advances the clock: sun animation, terrain animation, keyboard flight.
    fn advance(&mut self, dt: f64) {
        self.time_s += dt;
        if self.scene.sun.animate {
            // Sunrise and sunset: the zenith angle swings between 40° and 100°.
            let speed = self.scene.sun.animation_speed_deg_per_s;
            let phase = (self.time_s * speed / 60.0).rem_euclid(2.0);
            let zenith = 40.0
                + 60.0
                    * if phase < 1.0 {
                        1.0 - phase
                    } else {
                        phase - 1.0
                    };
            self.panel.file.sun.zenith_deg = zenith;
            self.scene.sun.zenith_deg = zenith;
        }
        let camera = &mut self.panel.file.camera;
        let speed_km_per_s = crate::units::km_from_m(camera.altitude_m.max(100.0)).min(500.0);
        let azimuth = camera.view_azimuth_deg.to_radians();
        let (forward, right) = (
            [azimuth.cos(), azimuth.sin()],
            [azimuth.sin(), -azimuth.cos()],
        );
        let mut moved = false;
        for key in &self.keys_down {
            let step = speed_km_per_s * dt;
            match key {
                KeyCode::KeyW => {
                    self.position_km = [
                        self.position_km[0] + forward[0] * step,
                        self.position_km[1] + forward[1] * step,
                    ]
                }
                KeyCode::KeyS => {
                    self.position_km = [
                        self.position_km[0] - forward[0] * step,
                        self.position_km[1] - forward[1] * step,
                    ]
                }
                KeyCode::KeyD => {
                    self.position_km = [
                        self.position_km[0] + right[0] * step,
                        self.position_km[1] + right[1] * step,
                    ]
                }
                KeyCode::KeyA => {
                    self.position_km = [
                        self.position_km[0] - right[0] * step,
                        self.position_km[1] - right[1] * step,
                    ]
                }
                KeyCode::KeyE | KeyCode::PageUp => {
                    camera.altitude_m =
                        (camera.altitude_m * (1.0 + dt) + 10.0 * dt).min(if camera.ground_bound {
                            crate::scene::GROUND_BOUND_MAX_ALTITUDE_M
                        } else {
                            1.0e9
                        })
                }
                KeyCode::KeyQ | KeyCode::PageDown => {
                    camera.altitude_m = (camera.altitude_m * (1.0 - dt)).max(1.0)
                }
                KeyCode::ArrowLeft => {
                    camera.view_azimuth_deg =
                        (camera.view_azimuth_deg + 60.0 * dt).rem_euclid(360.0)
                }
                KeyCode::ArrowRight => {
                    camera.view_azimuth_deg =
                        (camera.view_azimuth_deg - 60.0 * dt).rem_euclid(360.0)
                }
                KeyCode::ArrowUp => {
                    camera.view_zenith_deg = (camera.view_zenith_deg - 40.0 * dt).clamp(0.0, 180.0)
                }
                KeyCode::ArrowDown => {
                    camera.view_zenith_deg = (camera.view_zenith_deg + 40.0 * dt).clamp(0.0, 180.0)
                }
                _ => continue,
            }
            moved = true;
        }
        if moved {
            self.scene.camera = self.panel.file.camera.clone();
        }
    }

    /// Writes the frame now on screen as PNG and EXR, and the scene as TOML, beside the scene
    /// file (or in the current folder), or to `path` when given (scripted mode).
    fn screenshot(&mut self, path: Option<&Path>) -> anyhow::Result<PathBuf> {
        let settings = self.frame_settings();
        let (a, b) = table_scattering(&self.scene.atmosphere);
        let terrain = if self.scene.effects.terrain {
            self.terrain.as_ref()
        } else {
            None
        };
        let tables = tables_of(&self.tables, &self.baker)
            .context("no tables yet: the first bake is still running")?;
        let frame =
            self.renderer
                .render_and_read(&self.context, &tables, terrain, &settings, a, b)?;
        let base = match path {
            Some(path) => path.with_extension(""),
            None => {
                let folder = self
                    .scene_path
                    .as_ref()
                    .and_then(|path| path.parent().map(Path::to_path_buf))
                    .unwrap_or_else(|| PathBuf::from("."));
                let stem = self
                    .scene_path
                    .as_ref()
                    .and_then(|path| path.file_stem())
                    .map(|stem| stem.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "skylut".to_string());
                let stamp = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|elapsed| elapsed.as_secs())
                    .unwrap_or(0);
                folder.join(format!("{stem}-shot-{stamp}"))
            }
        };
        let png = path
            .map(Path::to_path_buf)
            .unwrap_or_else(|| base.with_extension("png"));
        crate::render::headless::write_frame(&frame, &png)?;
        let exr = base.with_extension("exr");
        if exr != png {
            crate::render::headless::write_frame(&frame, &exr)?;
        }
        // The scene that reproduces the picture with `skylut render`.
        let mut file = self.panel.file.clone();
        file.render.width = frame.width;
        file.render.height = frame.height;
        let scene = Scene::resolve(file)?;
        crate::files::write_atomically(&base.with_extension("toml"), scene.to_toml().as_bytes())?;
        Ok(png)
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<bool> {
        if self.destroy_device_at_frame == Some(self.frames) {
            self.destroy_device_at_frame = None;
            eprintln!(
                "view: {DESTROY_DEVICE_ENV}: destroying the device at frame {}",
                self.frames
            );
            self.context.device.destroy();
        }
        // A lost device is heard of when the device is polled: without a wait for the GPU in
        // most frames, a poll that does not wait asks, and the error ends this frame (the App
        // recovers on a new device).
        let _ = self.context.device.poll(wgpu::PollType::Poll);
        self.context.check()?;
        let now = Instant::now();
        let frame_time = now.duration_since(self.last_frame).as_secs_f64();
        self.last_frame = now;
        self.panel
            .numbers
            .frame_times_ms
            .push_back((frame_time * 1000.0) as f32);
        // The clock of animations and flight does not jump after a long frame.
        let dt = frame_time.min(0.25);
        if self.panel.numbers.frame_times_ms.len() > 240 {
            self.panel.numbers.frame_times_ms.pop_front();
        }
        self.advance(dt);
        self.step_bake()?;
        self.update_terrain()?;

        // The controls.
        let input = self.egui_state.take_egui_input(&self.window);
        let egui_context = self.egui_context.clone();
        let mut actions = panel::Actions::default();
        self.panel.numbers.baking = self.baker.is_baking();
        self.panel.numbers.device_mib = crate::units::mebibytes(
            BakeSettings::from_scene(&self.scene).device_bytes(&self.scene.atmosphere),
        );
        let mut output =
            egui_context.run_ui(input, |ui| panel::show(ui, &mut self.panel, &mut actions));
        self.egui_state.handle_platform_output_with_event_loop(
            &self.window,
            event_loop,
            std::mem::take(&mut output.platform_output),
        );
        // egui's texture changes are applied at once (a dropped delta is a bug egui reports).
        let mut textures = std::mem::take(&mut output.textures_delta);
        for (id, deltas) in textures.set.drain() {
            for delta in deltas {
                self.egui_renderer.update_texture(
                    &self.context.device,
                    &self.context.queue,
                    id,
                    &delta,
                );
            }
        }
        let freed: Vec<egui::TextureId> = textures.free.drain().collect();
        textures.clear();
        panel::apply(self, actions)?;

        // The scene, then the controls over it.
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame)
            | wgpu::CurrentSurfaceTexture::Suboptimal(frame) => frame,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.context.device, &self.config);
                return Ok(true);
            }
            _ => return Ok(true),
        };
        let view = frame
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        let settings = self.frame_settings();
        let (a, b) = table_scattering(&self.scene.atmosphere);
        let terrain = if self.scene.effects.terrain {
            self.terrain.as_ref()
        } else {
            None
        };
        // One frame in 30 times its passes (waiting for it); the others only submit.
        let timed = self.frames % 30 == 0;
        self.renderer.set_timed(timed);
        let render_started = Instant::now();
        let rendered = match tables_of(&self.tables, &self.baker) {
            Some(tables) => {
                Some(
                    self.renderer
                        .render(&self.context, &tables, terrain, &settings, a, b)?,
                )
            }
            None => None,
        };
        if let (Some(timings), true) = (rendered, timed) {
            self.panel.numbers.render_wall_ms = render_started.elapsed().as_secs_f64() * 1e3;
            self.panel.numbers.frame_timings = timings;
        }
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.config.width, self.config.height],
            pixels_per_point: output.pixels_per_point,
        };
        let paint_jobs = self
            .egui_context
            .tessellate(output.shapes, output.pixels_per_point);
        let mut encoder =
            self.context
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("window"),
                });
        if let Some((_, ldr)) = self
            .renderer
            .targets()
            .filter(|_| self.gpu_tables().is_some())
        {
            self.presenter.record(
                &self.context,
                &mut encoder,
                &view,
                [self.config.width, self.config.height],
                ldr,
                [settings.width, settings.height],
            );
        }
        let user_buffers = self.egui_renderer.update_buffers(
            &self.context.device,
            &self.context.queue,
            &mut encoder,
            &paint_jobs,
            &screen,
        );
        {
            let load = if self.gpu_tables().is_some() {
                wgpu::LoadOp::Load
            } else {
                wgpu::LoadOp::Clear(wgpu::Color::BLACK)
            };
            let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("controls"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.egui_renderer
                .render(&mut pass.forget_lifetime(), &paint_jobs, &screen);
        }
        self.context
            .queue
            .submit(user_buffers.into_iter().chain([encoder.finish()]));
        let last_scripted_frame = self.options.frames.is_some_and(|frames| {
            self.frames + 1 >= frames && !self.is_baking() && self.gpu_tables().is_some()
        });
        if let (true, Some(path)) = (last_scripted_frame, self.options.screenshot.clone()) {
            if self.config.usage.contains(wgpu::TextureUsages::COPY_SRC) {
                let window_path = path.with_file_name(format!(
                    "{}-window.png",
                    path.file_stem()
                        .map(|stem| stem.to_string_lossy().into_owned())
                        .unwrap_or_default()
                ));
                let (width, height, pixels) =
                    read_surface(&self.context, &frame.texture, self.config.format)?;
                let bytes = crate::files::png_bytes(
                    width,
                    height,
                    crate::files::PngChannels::Rgba,
                    &pixels,
                )?;
                crate::files::write_atomically(&window_path, &bytes)?;
                println!(
                    "wrote {} (the window, panel included)",
                    window_path.display()
                );
            }
        }
        self.window.pre_present_notify();
        self.context.queue.present(frame);
        for id in &freed {
            self.egui_renderer.free_texture(id);
        }
        self.frames += 1;

        if self.panel.screenshot_requested {
            self.panel.screenshot_requested = false;
            match self.screenshot(None) {
                Ok(path) => {
                    self.panel.status =
                        format!("screenshot: {} (with .exr and .toml)", path.display())
                }
                Err(error) => self.panel.status = format!("screenshot failed: {error:#}"),
            }
        }
        if !self.quick_frame_shown
            && matches!(self.tables, FrameTables::Obtained { quick: true, .. })
        {
            self.quick_frame_shown = true;
            println!(
                "first frame {:.1} s after the window opened, from the fast preset's tables (the scene's own bake meanwhile)",
                self.opened.elapsed().as_secs_f64()
            );
        }
        // Scripted mode: after the first bake, N frames, then the screenshot and out.
        if let Some(frames) = self.options.frames {
            if !self.first_tables {
                self.first_tables = !self.is_baking() && self.gpu_tables().is_some();
                self.frames = 0;
                self.panel.numbers.frame_times_ms.clear();
            } else if self.options.stress && self.frames < frames {
                // A slider dragged every frame: the Mie scale moves, the bake graph re-plans.
                self.panel.file.atmosphere.mie_scale =
                    Some(1.0 + 0.05 * (self.frames as f64 * 0.3).sin());
                self.apply_file()?;
            } else if self.frames >= frames {
                let mut times: Vec<f32> =
                    self.panel.numbers.frame_times_ms.iter().copied().collect();
                times.sort_by(f32::total_cmp);
                let at = |fraction: f64| {
                    times
                        .get(((times.len() as f64 - 1.0) * fraction).round() as usize)
                        .copied()
                        .unwrap_or(0.0)
                };
                println!(
                    "frame times over {} frames{}: median {:.1} ms, 95th percentile {:.1} ms, worst {:.1} ms",
                    times.len(),
                    if self.options.stress {
                        " while the Mie scale changed every frame"
                    } else {
                        ""
                    },
                    at(0.5),
                    at(0.95),
                    at(1.0)
                );
                if let Some(path) = self.options.screenshot.clone() {
                    let written = self.screenshot(Some(&path))?;
                    println!("wrote {} after {} frames", written.display(), self.frames);
                }
                return Ok(false);
            }
        }
        Ok(true)
    }
}
