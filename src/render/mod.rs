//! The light pass and the frame it makes: sky, sun, terrain and aerial perspective in one
//! compute pass over the pixels (`shaders/render.wgsl`, a ray-marched height field), then tone
//! mapping (`shaders/tonemap.wgsl`); headless, into buffers that a caller reads back or copies
//! to a window. The same passes serve `skylut render` and the viewer.

/// One frame's camera, sun, effects and tone mapping, and their GPU mirror.
pub mod frame;
/// A whole frame without a window, written to PNG or EXR.
pub mod headless;
/// The tone-mapped frame drawn onto a window's or a canvas's surface.
pub mod present;
/// Where a frame's tables come from: the one way to obtain them.
pub mod source;
/// Tone mapping on the CPU.
pub mod tonemap;

use crate::atmosphere::Atmosphere;
use crate::bake::tables::{format_of, PublishedViews};
use crate::bake::Baker;
use crate::gpu::pipeline::{ComputePassPipeline, Extent};
use crate::gpu::profiler::{PassTiming, Profiler};
use crate::gpu::reflect::Resource;
use crate::gpu::uniforms::{self, AtmosphereBuffers, AtmosphereGpu, LutLayoutGpu};
use crate::gpu::{half, readback, GpuContext, GpuError};
use crate::lut::LutData;
use crate::terrain::TerrainSurface;
use frame::{FrameGpu, FrameSettings};
use glam::Vec3;
use wgpu::util::DeviceExt;

/// The final tables on the GPU as the render pass reads them, wherever they came from: the
/// published textures of a bake, or those of an imported set.
pub struct GpuTables<'a> {
    /// The atmosphere uniform the tables were baked for (group 0).
    pub atmosphere: &'a AtmosphereBuffers,
    /// The tables' sizes and options (group 1).
    pub layout: LutLayoutGpu,
    /// The final tables' texture views (group 2).
    pub views: PublishedViews<'a>,
}

impl<'a> GpuTables<'a> {
    /// The tables of a baker's last bake.
    pub fn from_baker(baker: &'a Baker) -> Result<GpuTables<'a>, GpuError> {
        let tables = baker.tables().ok_or(GpuError::NotBaked)?;
        Ok(GpuTables {
            atmosphere: baker.atmosphere_buffers().ok_or(GpuError::NotBaked)?,
            layout: baker.layout().ok_or(GpuError::NotBaked)?,
            views: tables.published(),
        })
    }

    /// Groups 0–2 of a frame pass by their WGSL names: the atmosphere, the layout uniform
    /// `lut` (`layout_buffer`, which holds `self.layout`), and [`GpuTables::table_resources`].
    pub fn resources<'r>(
        &'r self,
        layout_buffer: &'r wgpu::Buffer,
        sampler: &'r wgpu::Sampler,
    ) -> Vec<(&'static str, Resource<'r>)> {
        let mut resources = vec![
            ("atmosphere", Resource::Buffer(&self.atmosphere.params)),
            ("lut", Resource::Buffer(layout_buffer)),
        ];
        resources.extend(self.table_resources(sampler));
        resources
    }

    /// Group 2 by its WGSL names (`shaders/common/published_table_bindings.wgsl`): each
    /// published table and the tables' sampler.
    pub fn table_resources<'r>(
        &'r self,
        sampler: &'r wgpu::Sampler,
    ) -> [(&'static str, Resource<'r>); 7] {
        [
            (
                "transmittance_table",
                Resource::Texture(self.views.transmittance),
            ),
            ("irradiance_table", Resource::Texture(self.views.irradiance)),
            ("scattering_table", Resource::Texture(self.views.scattering)),
            ("single_mie_table", Resource::Texture(self.views.single_mie)),
            ("multiple_table", Resource::Texture(self.views.multiple)),
            ("table_sampler", Resource::Sampler(sampler)),
            (
                "multiple_density_table",
                Resource::Texture(self.views.multiple_density),
            ),
        ]
    }

    /// Bind group 2 of a host's pass ([`crate::gpu::TablePassLayouts`]'s `tables`), each
    /// binding by its WGSL name ([`crate::gpu::table_pass_interface`]).
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        sampler: &wgpu::Sampler,
    ) -> Result<wgpu::BindGroup, GpuError> {
        crate::gpu::table_pass_interface(device).bind_group(
            device,
            "tables",
            2,
            layout,
            &self.table_resources(sampler),
        )
    }
}

/// Tables uploaded from the CPU (an imported table set), each in the precision its set names.
pub struct UploadedTables {
    /// The set's atmosphere as a uniform.
    pub atmosphere: AtmosphereBuffers,
    /// The set's sizes and options.
    pub layout: LutLayoutGpu,
    views: [wgpu::TextureView; 6],
}

/// A texture of `size` texels (x, y, z; z = 1 for a 2D table) holding `texels` at `precision`.
fn table_texture(
    context: &GpuContext,
    label: &str,
    size: [u32; 3],
    three_d: bool,
    precision: crate::scene::Precision,
    texels: &[[f32; 4]],
) -> wgpu::TextureView {
    use wgpu::util::DeviceExt;
    let format = format_of(precision);
    let packed: Vec<half::PackedTexel>;
    let contents: &[u8] = if format == wgpu::TextureFormat::Rgba16Float {
        packed = texels
            .iter()
            .map(|&texel| half::pack_texel(texel))
            .collect();
        bytemuck::cast_slice(&packed)
    } else {
        bytemuck::cast_slice(texels)
    };
    let texture = context.device.create_texture_with_data(
        &context.queue,
        &wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: size[0],
                height: size[1],
                depth_or_array_layers: size[2],
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: if three_d {
                wgpu::TextureDimension::D3
            } else {
                wgpu::TextureDimension::D2
            },
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        contents,
    );
    texture.create_view(&wgpu::TextureViewDescriptor::default())
}

impl UploadedTables {
    /// Uploads `data` (the tables of `atmosphere`) as textures in their set's precision.
    pub fn new(context: &GpuContext, data: &LutData, atmosphere: &Atmosphere) -> UploadedTables {
        let device = &context.device;
        // A table the set omits is a one-texel zero placeholder, which the lookups skip
        // (`absent_tables`).
        let placeholder = [[0.0f32; 4]];
        let mapping = &data.mapping;
        let [nu, mu_s, mu, r] = mapping.scattering_size;
        let upload =
            |label: &str, texels: &[[f32; 4]], size: [u32; 3], three_d: bool, precision| {
                if texels.is_empty() {
                    table_texture(context, label, [1, 1, 1], three_d, precision, &placeholder)
                } else {
                    table_texture(context, label, size, three_d, precision, texels)
                }
            };
        let layout = LutLayoutGpu {
            transmittance_size: mapping.transmittance_size,
            irradiance_size: mapping.irradiance_size,
            scattering_size: mapping.scattering_size,
            mu_s_min: mapping.mu_s_min as f32,
            mu_warp: mapping.mu_warp as f32,
            mie_in_alpha: data.mie_in_alpha as u32,
            phase_b_kind: data.phase_b.gpu_code(),
            phase_b_g: data.phase_b.asymmetry() as f32,
            transfer_size: data.transfer_size,
            absent_tables: [
                (&data.single_mie, uniforms::ABSENT_SINGLE_B),
                (&data.multiple, uniforms::ABSENT_MULTIPLE),
                (&data.irradiance, uniforms::ABSENT_IRRADIANCE),
                (&data.multiple_density, uniforms::ABSENT_MULTIPLE_DENSITY),
            ]
            .iter()
            .filter(|(table, _)| table.is_empty())
            .fold(0, |bits, (_, bit)| bits | bit),
            ..Default::default()
        };
        let scattering_extent = [nu * mu_s, mu, r];
        let [tw, th] = mapping.transmittance_size;
        let [iw, ih] = mapping.irradiance_size;
        let precision = data.scattering_precision;
        UploadedTables {
            atmosphere: AtmosphereBuffers::new(device, &AtmosphereGpu::new(atmosphere, 0)),
            layout,
            views: [
                upload(
                    "transmittance",
                    &data.transmittance,
                    [tw, th, 1],
                    false,
                    data.transmittance_precision,
                ),
                upload(
                    "irradiance",
                    &data.irradiance,
                    [iw, ih, 1],
                    false,
                    precision,
                ),
                upload(
                    "scattering",
                    &data.scattering,
                    scattering_extent,
                    true,
                    precision,
                ),
                upload(
                    "single mie",
                    &data.single_mie,
                    scattering_extent,
                    true,
                    precision,
                ),
                upload(
                    "multiple",
                    &data.multiple,
                    scattering_extent,
                    true,
                    precision,
                ),
                upload(
                    "multiple density",
                    &data.multiple_density,
                    scattering_extent,
                    true,
                    precision,
                ),
            ],
        }
    }

    /// The uploaded tables as the render pass reads them.
    pub fn tables(&self) -> GpuTables<'_> {
        let [transmittance, irradiance, scattering, single_mie, multiple, multiple_density] =
            &self.views;
        GpuTables {
            atmosphere: &self.atmosphere,
            layout: self.layout,
            views: PublishedViews {
                transmittance,
                irradiance,
                scattering,
                single_mie,
                multiple,
                multiple_density,
            },
        }
    }
}

/// A compute pass, timed by `profiler` when there is one.
fn begin_pass<'encoder>(
    profiler: Option<&mut Profiler>,
    encoder: &'encoder mut wgpu::CommandEncoder,
    label: &str,
) -> wgpu::ComputePass<'encoder> {
    match profiler {
        Some(profiler) => profiler.compute_pass(encoder, label),
        None => encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(label),
            timestamp_writes: None,
        }),
    }
}

/// A rendered frame read back: linear radiance (rgb, the atmosphere's unit per steradian; alpha
/// the distance to the surface hit in km, 0 for the sky) and the tone-mapped sRGB pixels.
#[derive(Clone, Debug)]
pub struct RenderedFrame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Linear radiance and distance per pixel, row by row from the top.
    pub hdr: Vec<[f32; 4]>,
    /// RGBA8, row by row from the top.
    pub ldr: Vec<u8>,
    /// The frame's passes with their times.
    pub timings: Vec<PassTiming>,
    /// What the frame was rendered with.
    pub settings: FrameSettings,
}

impl RenderedFrame {
    /// The linear pixel at (x, y), y from the top.
    pub fn hdr_at(&self, x: u32, y: u32) -> [f32; 4] {
        self.hdr[(x + self.width * y) as usize]
    }

    /// The tone-mapped RGBA8 pixel at (x, y), y from the top.
    pub fn ldr_at(&self, x: u32, y: u32) -> [u8; 4] {
        let index = 4 * (x + self.width * y) as usize;
        [
            self.ldr[index],
            self.ldr[index + 1],
            self.ldr[index + 2],
            self.ldr[index + 3],
        ]
    }
}

/// The frame flags that select a variant of the shading pass: each is a WGSL `override` of
/// `shaders/render.wgsl`, compiled out of the variants that do not use it.
pub const SHADE_VARIANT_FLAGS: u32 = frame::FLAG_SKY
    | frame::FLAG_SUN_DISC
    | frame::FLAG_LIMB_DARKENING
    | frame::FLAG_AERIAL_PERSPECTIVE
    | frame::FLAG_GRID
    | frame::FLAG_LIGHT_SHAFTS
    | frame::FLAG_CLOUDS
    | frame::FLAG_FOG
    | frame::FLAG_AERIAL_VOLUME
    | frame::FLAG_TERRAIN;

/// One of the aerial-perspective volume's three textures (rgba32float, written by its pass,
/// sampled by the shading pass; `lut::aerial_volume::size()` texels).
fn aerial_volume_texture(device: &wgpu::Device, what: &str) -> (wgpu::Texture, wgpu::TextureView) {
    let [distances, zeniths, azimuths] = crate::lut::aerial_volume::size();
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some(&format!("aerial volume, {what}")),
        size: wgpu::Extent3d {
            width: distances,
            height: zeniths,
            depth_or_array_layers: azimuths,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D3,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::STORAGE_BINDING
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    (texture, view)
}

/// Texels per side of the sun's shadow map of the light shafts (WGSL `SHAFT_MAP_SIZE`,
/// shaders/common/heightfield.wgsl): one altitude (f32, km) per texel over the terrain's extent.
pub const SHAFT_MAP_SIZE: u32 = 256;

/// The render and tone-mapping pipelines, created once, and the frame's buffers, kept while the
/// size stays.
pub struct Renderer {
    march_pipeline: ComputePassPipeline,
    /// Created by the first frame with shadows on, so a scene without them never builds it.
    shadow_pipeline: Option<ComputePassPipeline>,
    /// The light shafts' shadow-map pass and its map, created by the first frame with light
    /// shafts on (frames without them bind the placeholder).
    shaft_map: Option<(ComputePassPipeline, wgpu::Buffer)>,
    /// The sun direction, terrain and atmosphere (its parameter buffer: a new one with every
    /// bake prepared) the map was last made for: a frame with the same ones reuses it and runs
    /// no shaft-map pass.
    shaft_map_made_for: Option<([f32; 3], crate::terrain::TerrainParamsGpu, wgpu::Buffer)>,
    /// The shading pass, one variant per set of compiled-in effects ([`SHADE_VARIANT_FLAGS`]
    /// of a frame's flags), each built by the first frame that needs it.
    shade_pipelines: std::collections::BTreeMap<u32, ComputePassPipeline>,
    /// Build a variant per effect set (true) or draw every frame with the all-on variant.
    specialised: bool,
    tonemap_pipeline: ComputePassPipeline,
    frame_buffer: wgpu::Buffer,
    lut_buffer: wgpu::Buffer,
    sampler: wgpu::Sampler,
    /// Bound for the shadow map in frames without light shafts.
    shaft_placeholder: wgpu::Buffer,
    /// The cloud march, created by the first frame with clouds.
    cloud_pipeline: Option<ComputePassPipeline>,
    /// The clouds' noise volume, made by the first frame with clouds and again only when its
    /// resolution changes.
    cloud_noise: Option<crate::clouds::CloudNoise>,
    /// The frame's `CloudLayer` uniform.
    cloud_layer_buffer: wgpu::Buffer,
    /// The noise volume's repeating trilinear sampler.
    cloud_sampler: wgpu::Sampler,
    /// Bound for the noise volume and the clouds' per-pixel buffer in frames without clouds.
    cloud_placeholders: (wgpu::TextureView, [wgpu::Buffer; 2], wgpu::TextureView),
    /// The aerial-perspective volume's pass and its three textures (single scattering A and B,
    /// the higher orders), created by the first frame with `FLAG_AERIAL_VOLUME`.
    aerial_volume: Option<(ComputePassPipeline, [(wgpu::Texture, wgpu::TextureView); 3])>,
    /// The camera's radius (km), the sun's zenith cosine there and the atmosphere (its
    /// parameter buffer) the volume was last made for: all it depends on, so a frame that only
    /// turns the camera reuses it.
    aerial_volume_made_for: Option<(f32, f32, wgpu::Buffer)>,
    flat_terrain: TerrainSurface,
    targets: Option<FrameTargets>,
    /// Time the passes (timestamps, which waits for the frame); off, a frame is only submitted.
    timed: bool,
}

/// The per-pixel buffers of a frame size.
struct FrameTargets {
    width: u32,
    height: u32,
    hdr: wgpu::Buffer,
    ldr: wgpu::Buffer,
    hits: wgpu::Buffer,
    /// The cloud march's radiance and (transmittance, distance) per pixel, made by the first
    /// frame of this size with clouds.
    clouds: Option<(wgpu::Buffer, wgpu::Buffer)>,
}

impl Renderer {
    /// The pipelines for `context`'s device.
    pub fn new(context: &GpuContext) -> Result<Renderer, GpuError> {
        // Nothing is made on a lost device (wgpu's helpers would panic).
        context.check()?;
        let device = &context.device;
        let march_pipeline = ComputePassPipeline::frame_pass_of(device, "render_march.wgsl", &[])?;
        let tonemap_pipeline = ComputePassPipeline::frame_pass_of(device, "tonemap.wgsl", &[])?;
        // The frame's passes read it as storage (shaders/common/heightfield.wgsl), tone mapping
        // as a uniform.
        let uniform = |label: &str, size: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage: wgpu::BufferUsages::UNIFORM
                    | wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let shaft_placeholder = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("no shadow map"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        // Without terrain the pass still binds a surface: one flat texel, and a zero height bound.
        let flat_params = crate::terrain::TerrainParamsGpu {
            heightmap_size: 1,
            extent_km: 1.0,
            ..Default::default()
        };
        let flat_terrain = TerrainSurface {
            params: flat_params,
            params_buffer: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("flat terrain"),
                contents: bytemuck::bytes_of(&flat_params),
                usage: wgpu::BufferUsages::UNIFORM,
            }),
            heights: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("flat heights"),
                contents: bytemuck::cast_slice(&[0.0f32]),
                usage: wgpu::BufferUsages::STORAGE,
            }),
            surface: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("flat surface"),
                contents: bytemuck::cast_slice(&[[0.0f32, 0.0, 1.0, 0.0]]),
                usage: wgpu::BufferUsages::STORAGE,
            }),
        };
        let placeholder = |dimension| {
            crate::gpu::placeholder_texture_of(device, dimension, wgpu::TextureFormat::Rgba8Unorm)
        };
        let cloud_placeholders = (
            placeholder(wgpu::TextureDimension::D3),
            [16, 16].map(|size| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("no clouds"),
                    size,
                    usage: wgpu::BufferUsages::STORAGE,
                    mapped_at_creation: false,
                })
            }),
            placeholder(wgpu::TextureDimension::D2),
        );
        Ok(Renderer {
            march_pipeline,
            shadow_pipeline: None,
            shaft_map: None,
            shaft_map_made_for: None,
            shade_pipelines: std::collections::BTreeMap::new(),
            specialised: true,
            tonemap_pipeline,
            frame_buffer: uniform("frame", std::mem::size_of::<FrameGpu>()),
            lut_buffer: uniform("lut layout", std::mem::size_of::<LutLayoutGpu>()),
            sampler: crate::gpu::table_sampler(device),
            shaft_placeholder,
            cloud_pipeline: None,
            cloud_noise: None,
            cloud_layer_buffer: uniform(
                "cloud layer",
                std::mem::size_of::<crate::clouds::CloudLayerGpu>(),
            ),
            cloud_sampler: crate::clouds::noise_sampler(device),
            cloud_placeholders,
            aerial_volume: None,
            aerial_volume_made_for: None,
            flat_terrain,
            targets: None,
            timed: true,
        })
    }

    /// Names of the compute passes this renderer has built pipelines for (the clouds' noise
    /// passes and march once a frame asked for clouds, the shadow pass only once a frame asked
    /// for shadows, the shaft map once one asked for light shafts, the aerial-perspective
    /// volume once one drew from it; the shading pass once,
    /// whatever its variants).
    pub fn pipelines_created(&self) -> Vec<&'static str> {
        let mut names = Vec::new();
        if self.cloud_noise.is_some() {
            // Built for the noise it made (clouds::CloudNoise::generate).
            names.extend(["cloud_noise", "cloud_weather"]);
        }
        names.push("render_march");
        if self.shadow_pipeline.is_some() {
            names.push("render_shadow");
        }
        if self.shaft_map.is_some() {
            names.push("render_shaft_map");
        }
        if self.aerial_volume.is_some() {
            names.push("render_aerial_volume");
        }
        if self.cloud_pipeline.is_some() {
            names.push("render_clouds");
        }
        if !self.shade_pipelines.is_empty() {
            names.push("render_shade");
        }
        names.push("tonemap");
        names
    }

    /// The shading-pass variants built so far, each the set of its compiled-in effect flags.
    pub fn shade_variants(&self) -> Vec<u32> {
        self.shade_pipelines.keys().copied().collect()
    }

    /// With `false`, every frame is shaded by the all-effects variant, its effects switched by
    /// the frame's flags at run time (the reference the specialised variants are tested against).
    pub fn set_specialised(&mut self, specialised: bool) {
        self.specialised = specialised;
    }

    /// Checks a frame size against the device: the HDR target is one storage buffer.
    pub fn check_size(
        context: &GpuContext,
        width: u32,
        height: u32,
    ) -> Result<(), crate::error::FieldError> {
        let bytes = width as u64 * height as u64 * 16;
        let limit = context.capabilities.max_storage_buffer_binding_size;
        if width == 0 || height == 0 || bytes > limit {
            return Err(crate::error::FieldError::new(
                "render.width × render.height",
                format!("{width} × {height}"),
                format!("accepted: at least 1 × 1 and at most {} pixels on adapter {} (16 bytes a pixel, max_storage_buffer_binding_size)", limit / 16, context.adapter.name),
            ));
        }
        Ok(())
    }

    /// Whether later frames time their passes (the default). Timing reads the timestamps back,
    /// which waits for the frame; a viewer times only some frames so the others overlap.
    pub fn set_timed(&mut self, timed: bool) {
        self.timed = timed;
    }

    /// Records the render and tone-mapping passes of one frame into the HDR and LDR buffers
    /// (kept by the renderer until the size changes) and submits them; returns the pass times,
    /// or nothing when timing is off.
    pub fn render(
        &mut self,
        context: &GpuContext,
        tables: &GpuTables,
        terrain: Option<&TerrainSurface>,
        settings: &FrameSettings,
        scattering_a: [f64; 4],
        scattering_b: [f64; 4],
    ) -> Result<Vec<PassTiming>, GpuError> {
        context.check()?;
        let device = &context.device;
        let (width, height) = (settings.width, settings.height);
        if !matches!(&self.targets, Some(targets) if targets.width == width && targets.height == height)
        {
            // The old targets go first, so that their memory is free for the new ones; a refused
            // target leaves none, and the next frame tries again.
            self.targets = None;
            let create = |label: &str, bytes: u64| {
                let what = format!("the frame's {label} buffer ({width} × {height} pixels)");
                crate::gpu::allocate_scoped(device, &what, bytes, || {
                    device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some(label),
                        size: bytes,
                        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                        mapped_at_creation: false,
                    })
                })
            };
            let pixels = width as u64 * height as u64;
            self.targets = Some(FrameTargets {
                width,
                height,
                hdr: create("HDR", pixels * 16)?,
                ldr: create("LDR", pixels * 4)?,
                hits: create("hits", pixels * 16)?,
                clouds: None,
            });
        }
        let mut frame = settings.to_gpu(scattering_a, scattering_b);
        let cloud_layer = settings
            .clouds
            .filter(|_| frame.flags & frame::FLAG_CLOUDS != 0);
        let mut timings = Vec::new();
        match &cloud_layer {
            Some(layer) => {
                if self.cloud_noise.as_ref().map(|noise| noise.resolution)
                    != Some(layer.noise_resolution)
                {
                    self.cloud_noise = None;
                    let (noise, noise_timings) =
                        crate::clouds::CloudNoise::generate(context, layer.noise_resolution)?;
                    self.cloud_noise = Some(noise);
                    timings.extend(noise_timings);
                }
                if self.cloud_pipeline.is_none() {
                    self.cloud_pipeline = Some(ComputePassPipeline::frame_pass_of(
                        device,
                        "render_clouds.wgsl",
                        &[],
                    )?);
                }
                context
                    .queue
                    .write_buffer(&self.cloud_layer_buffer, 0, bytemuck::bytes_of(layer));
                let targets = self.targets.as_mut().expect("targets were just created");
                if targets.clouds.is_none() {
                    let pixels = width as u64 * height as u64;
                    let create = |label: &str, bytes: u64| {
                        let what =
                            format!("the frame's {label} buffer ({width} × {height} pixels)");
                        crate::gpu::allocate_scoped(device, &what, bytes, || {
                            device.create_buffer(&wgpu::BufferDescriptor {
                                label: Some(label),
                                size: bytes,
                                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                                mapped_at_creation: false,
                            })
                        })
                    };
                    targets.clouds = Some((
                        create("clouds", pixels * 16)?,
                        create("cloud transmittance", pixels * 16)?,
                    ));
                }
            }
            None => frame.flags &= !frame::FLAG_CLOUDS,
        }
        let FrameTargets {
            hdr,
            ldr,
            hits,
            clouds,
            ..
        } = self.targets.as_ref().expect("targets were just created");
        let terrain = match terrain {
            Some(surface) => surface,
            None => {
                frame.flags &= !(frame::FLAG_TERRAIN | frame::FLAG_SHADOWS);
                &self.flat_terrain
            }
        };
        // The volume answers only a camera inside the atmosphere (its rays start there) and
        // reads the orders' density, where the set marches with it (the per-pixel path of a set
        // without the density takes its tables' ends instead).
        let camera_inside = Vec3::from(frame.camera_km).length() <= tables.atmosphere.top_radius_km;
        let density_absent = tables.layout.absent_tables & uniforms::ABSENT_MULTIPLE_DENSITY != 0
            && tables.layout.absent_tables & uniforms::ABSENT_MULTIPLE == 0;
        if frame.flags & frame::FLAG_AERIAL_PERSPECTIVE == 0 || !camera_inside || density_absent {
            frame.flags &= !frame::FLAG_AERIAL_VOLUME;
        }
        context
            .queue
            .write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(&frame));
        context
            .queue
            .write_buffer(&self.lut_buffer, 0, bytemuck::bytes_of(&tables.layout));
        let shafts = frame.flags & frame::FLAG_LIGHT_SHAFTS != 0;
        if shafts && self.shaft_map.is_none() {
            let pipeline =
                ComputePassPipeline::frame_pass_of(device, "render_shaft_map.wgsl", &[])?;
            let bytes = (SHAFT_MAP_SIZE * SHAFT_MAP_SIZE) as u64 * 4;
            let map = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("sun shadow heights"),
                size: bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            self.shaft_map = Some((pipeline, map));
        }
        if frame.flags & frame::FLAG_SHADOWS != 0 && self.shadow_pipeline.is_none() {
            self.shadow_pipeline = Some(ComputePassPipeline::frame_pass_of(
                device,
                "render_shadow.wgsl",
                &[],
            )?);
        }
        let flags = if self.specialised {
            frame.flags & SHADE_VARIANT_FLAGS
        } else {
            SHADE_VARIANT_FLAGS
        };
        let variant = flags;
        if let std::collections::btree_map::Entry::Vacant(entry) =
            self.shade_pipelines.entry(variant)
        {
            let on = |flag: u32| if flags & flag != 0 { 1.0 } else { 0.0 };
            let constants = [
                ("SKY_ON", on(frame::FLAG_SKY)),
                ("SUN_DISC_ON", on(frame::FLAG_SUN_DISC)),
                ("LIMB_DARKENING_ON", on(frame::FLAG_LIMB_DARKENING)),
                ("AERIAL_PERSPECTIVE_ON", on(frame::FLAG_AERIAL_PERSPECTIVE)),
                ("GRID_ON", on(frame::FLAG_GRID)),
                ("LIGHT_SHAFTS_ON", on(frame::FLAG_LIGHT_SHAFTS)),
                ("CLOUDS_ON", on(frame::FLAG_CLOUDS)),
                ("FOG_ON", on(frame::FLAG_FOG)),
                ("AERIAL_VOLUME_ON", on(frame::FLAG_AERIAL_VOLUME)),
                ("TERRAIN_ON", on(frame::FLAG_TERRAIN)),
                // The all-on variant keeps both; a specialised one with the volume drops the
                // per-pixel march.
                (
                    "AERIAL_PER_PIXEL_ON",
                    if flags == SHADE_VARIANT_FLAGS || flags & frame::FLAG_AERIAL_VOLUME == 0 {
                        1.0
                    } else {
                        0.0
                    },
                ),
            ];
            entry.insert(ComputePassPipeline::frame_pass_of(
                device,
                "render.wgsl",
                &constants,
            )?);
        }
        let volume_on = frame.flags & frame::FLAG_AERIAL_VOLUME != 0;
        if volume_on && self.aerial_volume.is_none() {
            let pipeline =
                ComputePassPipeline::frame_pass_of(device, "render_aerial_volume.wgsl", &[])?;
            let textures = ["single A", "single B", "higher orders"]
                .map(|what| aerial_volume_texture(device, what));
            self.aerial_volume = Some((pipeline, textures));
        }
        let shadow_heights = match &self.shaft_map {
            Some((_, map)) if shafts => map,
            _ => &self.shaft_placeholder,
        };
        // Every binding of the frame's passes by its WGSL name: the tables' groups 0–2 and the
        // frame's own (shaders/common/heightfield.wgsl, tonemap.wgsl).
        let mut resources = tables.resources(&self.lut_buffer, &self.sampler);
        resources.extend([
            ("frame", Resource::Buffer(&self.frame_buffer)),
            ("terrain", Resource::Buffer(&terrain.params_buffer)),
            ("terrain_surface", Resource::Buffer(&terrain.surface)),
            ("terrain_heights", Resource::Buffer(&terrain.heights)),
            ("hdr", Resource::Buffer(hdr)),
            ("hits", Resource::Buffer(hits)),
            ("sun_shadow_heights", Resource::Buffer(shadow_heights)),
            ("ldr", Resource::Buffer(ldr)),
            ("cloud_layer", Resource::Buffer(&self.cloud_layer_buffer)),
            (
                "cloud_noise",
                Resource::Texture(match (&cloud_layer, &self.cloud_noise) {
                    (Some(_), Some(noise)) => &noise.view,
                    _ => &self.cloud_placeholders.0,
                }),
            ),
            (
                "cloud_noise_sampler",
                Resource::Sampler(&self.cloud_sampler),
            ),
            (
                "cloud_weather_map",
                Resource::Texture(match (&cloud_layer, &self.cloud_noise) {
                    (Some(_), Some(noise)) => &noise.weather_view,
                    _ => &self.cloud_placeholders.2,
                }),
            ),
            (
                "clouds",
                Resource::Buffer(match (&cloud_layer, clouds) {
                    (Some(_), Some((radiance, _))) => radiance,
                    _ => &self.cloud_placeholders.1[0],
                }),
            ),
            (
                "cloud_through",
                Resource::Buffer(match (&cloud_layer, clouds) {
                    (Some(_), Some((_, through))) => through,
                    _ => &self.cloud_placeholders.1[1],
                }),
            ),
        ]);
        let volume_textures = match &self.aerial_volume {
            Some((_, textures)) if volume_on => [&textures[0].1, &textures[1].1, &textures[2].1],
            _ => [&self.cloud_placeholders.0; 3],
        };
        for (names, texture) in [
            (
                ["aerial_volume_single_a", "aerial_volume_single_a_out"],
                volume_textures[0],
            ),
            (
                ["aerial_volume_single_b", "aerial_volume_single_b_out"],
                volume_textures[1],
            ),
            (
                ["aerial_volume_multiple", "aerial_volume_multiple_out"],
                volume_textures[2],
            ),
        ] {
            resources.extend(names.map(|name| (name, Resource::Texture(texture))));
        }
        let pixels = Extent::Invocations([width, height, 1]);
        let mut profiler = self.timed.then(|| Profiler::new(context, 7));
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("frame"),
        });
        let mut frame_passes = vec![("render_march", &self.march_pipeline, pixels)];
        if let Some(shadow) = self
            .shadow_pipeline
            .as_ref()
            .filter(|_| frame.flags & frame::FLAG_SHADOWS != 0)
        {
            frame_passes.push(("render_shadow", shadow, pixels));
        }
        let shaft_map_for = (
            frame.sun_direction,
            terrain.params,
            tables.atmosphere.params.clone(),
        );
        let make_shaft_map = shafts && self.shaft_map_made_for.as_ref() != Some(&shaft_map_for);
        if let Some((pipeline, _)) = self.shaft_map.as_ref().filter(|_| make_shaft_map) {
            frame_passes.push((
                "render_shaft_map",
                pipeline,
                Extent::Invocations([SHAFT_MAP_SIZE, SHAFT_MAP_SIZE, 1]),
            ));
        }
        let camera_radius = Vec3::from(frame.camera_km).length();
        let volume_for = (
            camera_radius,
            Vec3::from(frame.camera_km).dot(Vec3::from(frame.sun_direction)) / camera_radius,
            tables.atmosphere.params.clone(),
        );
        let make_volume = volume_on && self.aerial_volume_made_for.as_ref() != Some(&volume_for);
        if let Some((pipeline, _)) = self.aerial_volume.as_ref().filter(|_| make_volume) {
            let [_, zeniths, azimuths] = crate::lut::aerial_volume::size();
            frame_passes.push((
                "render_aerial_volume",
                pipeline,
                Extent::Invocations([zeniths, azimuths, 1]),
            ));
        }
        if let Some(pipeline) = self
            .cloud_pipeline
            .as_ref()
            .filter(|_| cloud_layer.is_some())
        {
            let scale = cloud_layer.map_or(1, |layer| layer.march_scale.max(1));
            frame_passes.push((
                "render_clouds",
                pipeline,
                Extent::Invocations([width.div_ceil(scale), height.div_ceil(scale), 1]),
            ));
        }
        frame_passes.push(("render_shade", &self.shade_pipelines[&variant], pixels));
        frame_passes.push(("tonemap", &self.tonemap_pipeline, pixels));
        let last = frame_passes.len() - 1;
        for (index, (label, pipeline, extent)) in frame_passes.into_iter().enumerate() {
            let mut pass = begin_pass(profiler.as_mut(), &mut encoder, label);
            pipeline.dispatch(device, &mut pass, &resources, &[], extent)?;
            drop(pass);
            if index < last {
                if let Some(profiler) = profiler.as_mut() {
                    profiler.end_pass(context, &mut encoder)?;
                }
            }
        }
        match profiler.as_mut() {
            Some(profiler) => timings.extend(profiler.submit_and_time(context, encoder)?),
            None => {
                context.queue.submit([encoder.finish()]);
            }
        }
        if make_shaft_map {
            // Only once the pass was submitted does the map hold what its key says.
            self.shaft_map_made_for = Some(shaft_map_for);
        }
        if make_volume {
            self.aerial_volume_made_for = Some(volume_for);
        }
        Ok(timings)
    }

    /// Renders and reads the frame back.
    pub fn render_and_read(
        &mut self,
        context: &GpuContext,
        tables: &GpuTables,
        terrain: Option<&TerrainSurface>,
        settings: &FrameSettings,
        scattering_a: [f64; 4],
        scattering_b: [f64; 4],
    ) -> Result<RenderedFrame, GpuError> {
        let timings = self.render(
            context,
            tables,
            terrain,
            settings,
            scattering_a,
            scattering_b,
        )?;
        let targets = self.targets.as_ref().expect("render() creates the targets");
        let hdr: Vec<[f32; 4]> = readback::read_buffer(context, &targets.hdr)?;
        let ldr: Vec<u8> = readback::read_buffer::<u32>(context, &targets.ldr)?
            .iter()
            .flat_map(|pixel| pixel.to_le_bytes())
            .collect();
        Ok(RenderedFrame {
            width: settings.width,
            height: settings.height,
            hdr,
            ldr,
            timings,
            settings: settings.clone(),
        })
    }

    /// The sun's shadow map of the last frame with light shafts (SHAFT_MAP_SIZE² altitudes in km,
    /// x fastest; see shaders/render_shaft_map.wgsl), read back; None before such a frame.
    pub fn read_shaft_map(&self, context: &GpuContext) -> Result<Option<Vec<f32>>, GpuError> {
        match &self.shaft_map {
            Some((_, map)) => Ok(Some(readback::read_buffer(context, map)?)),
            None => Ok(None),
        }
    }

    /// The cloud march's output of the last frame with clouds, read back (x fastest, one entry
    /// per march: per pixel, or per block of `clouds.march_scale`² pixels at the front of the
    /// buffers): the cloud's radiance, and (transmittance through the layer, mean scattering
    /// distance km, the distance the march stopped at km, 0); see
    /// shaders/render_clouds.wgsl. None before such a frame.
    #[allow(clippy::type_complexity)]
    pub fn read_clouds(
        &self,
        context: &GpuContext,
    ) -> Result<Option<(Vec<[f32; 4]>, Vec<[f32; 4]>)>, GpuError> {
        match self
            .targets
            .as_ref()
            .and_then(|targets| targets.clouds.as_ref())
        {
            Some((radiance, through)) => Ok(Some((
                readback::read_buffer(context, radiance)?,
                readback::read_buffer(context, through)?,
            ))),
            None => Ok(None),
        }
    }

    /// The aerial-perspective volume of the last frame with one, read back (x, the distance,
    /// fastest, then μ, then φ; see shaders/common/aerial_volume.wgsl): single scattering A,
    /// single scattering B and the higher orders. None before such a frame.
    pub fn read_aerial_volume(
        &self,
        context: &GpuContext,
    ) -> Result<Option<[Vec<[f32; 4]>; 3]>, GpuError> {
        let Some((_, textures)) = &self.aerial_volume else {
            return Ok(None);
        };
        Ok(Some([
            readback::read_texture(context, &textures[0].0)?,
            readback::read_texture(context, &textures[1].0)?,
            readback::read_texture(context, &textures[2].0)?,
        ]))
    }

    /// The clouds' noise volume of the last frame with clouds, read back; None before one.
    pub fn read_cloud_noise(&self, context: &GpuContext) -> Result<Option<Vec<[u8; 4]>>, GpuError> {
        match &self.cloud_noise {
            Some(noise) => Ok(Some(noise.read(context)?)),
            None => Ok(None),
        }
    }

    /// The HDR and LDR targets of the last frame (for a viewer that copies them to a window).
    pub fn targets(&self) -> Option<(&wgpu::Buffer, &wgpu::Buffer)> {
        self.targets
            .as_ref()
            .map(|targets| (&targets.hdr, &targets.ldr))
    }
}
