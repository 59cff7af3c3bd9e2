//! The sky techniques the bench compares beside the Bruneton tables, run on the GPU by one
//! compute pass (`shaders/bench/sky_techniques.wgsl`): (a) one lookup of the 4D tables, (c) a
//! per-pixel march with the transmittance table, with or without Hillaire's Ψ for the orders
//! beyond the first, and (d) the seed's approach, nested samples and no tables. Each is run on
//! the bench's rays (to hold against the reference) and on every pixel of a 1920 × 1080 frame
//! of the scene's camera (to time it: sky only, the same harness for every technique, so the
//! frame times compare with each other and not with the renderer's whole frame). Technique (b),
//! Hillaire's sky-view table, is built per camera and sun (one per frame; for the rays, one per
//! camera altitude and sun zenith of the ray set) and then read once per pixel.
//!
//! The aerial perspective (the light between the camera and a point in the air or on a surface)
//! is measured apart ([`AerialTechnique`]), on the aerial rays of `rays::aerial_rays`: (a) the 4D
//! tables' GetSkyRadianceToPoint, as the light pass shades it; (b) Hillaire's aerial-perspective
//! volume, built per camera and sun (one per frame; for the rays, one per ray direction, the ray
//! through the volume's centre where four columns meet); (c) the march to the point.

use super::rays::{AerialRay, BenchRay};
use super::BakeTimes;
use crate::atmosphere::Atmosphere;
use crate::bake::{BakeSettings, Baker};
use crate::gpu::profiler::{PassTiming, Profiler};
use crate::gpu::shader::{Composition, TableFiltering};
use crate::gpu::{
    buffer_bind_group, compute_pipeline, readback, storage_entry, uniform_entry, GpuContext,
    GpuError, TablePassLayouts,
};
use crate::render::frame::FrameGpu;
use crate::units::{km_from_m, km_from_m_vector};
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// Rays per row of the list mode's dispatch (WGSL `RAY_ROW`).
const RAY_ROW: u32 = 256;
/// WGSL `TECHNIQUE_SKY_VIEW_BUILD` and `TECHNIQUE_SKY_VIEW`.
const SKY_VIEW_BUILD: u32 = 4;
const SKY_VIEW: u32 = 5;
/// WGSL `TECHNIQUE_TABLES_TO_POINT`, `TECHNIQUE_MARCH_TO_POINT`,
/// `TECHNIQUE_AERIAL_VOLUME_BUILD` and `TECHNIQUE_AERIAL_VOLUME`.
const TABLES_TO_POINT: u32 = 6;
const MARCH_TO_POINT: u32 = 7;
const AERIAL_VOLUME_BUILD: u32 = 8;
const AERIAL_VOLUME: u32 = 9;
/// At most this many aerial-perspective volumes are built in one dispatch for the rays (fewer
/// where they would not fit one storage binding); small, so that the quick set's eight volumes
/// already take two batches.
const VOLUMES_PER_BATCH: u64 = 4;
/// How deep Hillaire's aerial-perspective volume reaches (km; his 32 km).
pub const AERIAL_DEPTH_KM: f32 = 32.0;
const WORKGROUP: u32 = 8;

/// A way to compute the sky.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Technique {
    /// (a) Bruneton 2017's 4D in-scatter tables with N orders: one lookup per pixel, filtered
    /// by the sampler (what the light pass does where the adapter filters rgba32float).
    Tables,
    /// (a) again, its bilinear and trilinear filtering written out over `textureLoad`
    /// (`table_filtering_by_hand.wgsl`, the light pass's fallback): the sampler's lookup
    /// against the one the CPU sampler twins, in time and in error.
    TablesByHand,
    /// (c) A per-pixel march of `steps` samples with the transmittance table; single
    /// scattering, plus Hillaire 2020's σ_s Ψ_ms for the higher orders when `transfer`.
    March { steps: u32, transfer: bool },
    /// (b) Hillaire 2020's sky-view table of `size` (azimuth, zenith) texels, built for each
    /// camera and sun by the march of (c) with Ψ in `steps` samples, then one bilinear lookup
    /// per pixel.
    SkyView { size: [u32; 2], steps: u32 },
    /// (d) Nested samples, no tables (O'Neil 2005, the seed's approach): `view_steps` along the
    /// view ray, `light_steps` toward the sun at each; single scattering only.
    Nested { view_steps: u32, light_steps: u32 },
}

impl Technique {
    /// Whether it reads Hillaire's Ψ (which a bake makes only when asked:
    /// `BakeSettings::multiple_scattering_transfer`).
    pub fn reads_transfer(&self) -> bool {
        matches!(
            self,
            Technique::March { transfer: true, .. } | Technique::SkyView { .. }
        )
    }

    /// How the pass filters the tables for this technique.
    fn filtering(&self) -> TableFiltering {
        match self {
            Technique::TablesByHand => TableFiltering::ByHand,
            _ => TableFiltering::Sampler,
        }
    }

    /// WGSL `TECHNIQUE_*`.
    fn code(&self) -> u32 {
        match self {
            Technique::Tables | Technique::TablesByHand => 0,
            Technique::March { transfer: true, .. } => 1,
            Technique::March {
                transfer: false, ..
            } => 2,
            Technique::Nested { .. } => 3,
            Technique::SkyView { .. } => SKY_VIEW,
        }
    }

    /// The `technique` column of `results.csv`.
    pub fn id(&self) -> &'static str {
        match self {
            Technique::Tables => "bruneton-4d",
            Technique::TablesByHand => "bruneton-4d-by-hand",
            Technique::March { transfer: true, .. } => "march-transfer",
            Technique::March {
                transfer: false, ..
            } => "march-single",
            Technique::Nested { .. } => "nested-samples",
            Technique::SkyView { .. } => "sky-view",
        }
    }

    /// The letter for the technique.
    pub fn letter(&self) -> char {
        match self {
            Technique::Tables | Technique::TablesByHand => 'a',
            Technique::SkyView { .. } => 'b',
            Technique::March { .. } => 'c',
            Technique::Nested { .. } => 'd',
        }
    }

    pub fn name(&self) -> String {
        match self {
            Technique::Tables => "(a) 4D tables, one lookup".to_string(),
            Technique::TablesByHand => "(a) 4D tables, filtered by hand".to_string(),
            Technique::March {
                steps,
                transfer: true,
            } => format!("(c) march, {steps} steps, Ψ"),
            Technique::March {
                steps,
                transfer: false,
            } => format!("(c) march, {steps} steps, single only"),
            Technique::Nested {
                view_steps,
                light_steps,
            } => format!("(d) nested, {view_steps} × {light_steps} samples"),
            Technique::SkyView { size, steps } => {
                format!("(b) sky-view {} × {}, {steps} steps, Ψ", size[0], size[1])
            }
        }
    }

    /// Samples along the view ray and toward the sun (0 where the technique has none).
    pub fn steps(&self) -> (u32, u32) {
        match self {
            Technique::Tables | Technique::TablesByHand => (0, 0),
            Technique::March { steps, .. } | Technique::SkyView { steps, .. } => (*steps, 0),
            Technique::Nested {
                view_steps,
                light_steps,
            } => (*view_steps, *light_steps),
        }
    }

    /// The tables the technique reads per frame.
    pub fn tables(&self) -> &'static str {
        match self {
            Technique::Tables | Technique::TablesByHand => {
                "transmittance, scattering A and B, multiple"
            }
            Technique::March { transfer: true, .. } => "transmittance, Ψ",
            Technique::SkyView { .. } => "transmittance, Ψ; a sky-view table per frame",
            Technique::March {
                transfer: false, ..
            } => "transmittance",
            Technique::Nested { .. } => "none",
        }
    }

    /// Bytes of those tables (f32).
    pub fn table_bytes(&self, settings: &BakeSettings) -> u64 {
        let texel = 16u64;
        let transmittance =
            (settings.transmittance_size[0] * settings.transmittance_size[1]) as u64 * texel;
        let transfer = (settings.transfer_size[0] * settings.transfer_size[1]) as u64 * texel;
        match self {
            Technique::Tables | Technique::TablesByHand => {
                transmittance + 3 * settings.scattering_texels() * texel
            }
            Technique::March { transfer: true, .. } => transmittance + transfer,
            Technique::SkyView { size, .. } => {
                transmittance + transfer + (size[0] * size[1]) as u64 * texel
            }
            Technique::March {
                transfer: false, ..
            } => transmittance,
            Technique::Nested { .. } => 0,
        }
    }

    /// The bake time of those tables, from the passes of a whole bake (the transmittance and Ψ
    /// passes read nothing else); the sky-view table is per frame, in the frame time.
    pub fn bake_ms(&self, bake: &BakeTimes) -> f64 {
        match self {
            Technique::Tables | Technique::TablesByHand => {
                bake.transmittance + bake.single_scattering + bake.multiple_scattering
            }
            Technique::March { transfer: true, .. } | Technique::SkyView { .. } => {
                bake.transmittance + bake.transfer
            }
            Technique::March {
                transfer: false, ..
            } => bake.transmittance,
            Technique::Nested { .. } => 0.0,
        }
    }
}

/// The techniques of a standard sweep.
pub fn standard_techniques(quick: bool) -> Vec<Technique> {
    let mut techniques = vec![Technique::Tables, Technique::TablesByHand];
    let steps: &[u32] = if quick {
        &[8, 32]
    } else {
        &[8, 16, 32, 64, 128]
    };
    techniques.extend(steps.iter().map(|&steps| Technique::March {
        steps,
        transfer: true,
    }));
    techniques.push(Technique::March {
        steps: 32,
        transfer: false,
    });
    let sky_views: &[([u32; 2], u32)] = if quick {
        &[([192, 108], 32)]
    } else {
        &[
            ([96, 54], 32),
            ([192, 108], 32),
            ([192, 108], 64),
            ([384, 216], 64),
        ]
    };
    techniques.extend(
        sky_views
            .iter()
            .map(|&(size, steps)| Technique::SkyView { size, steps }),
    );
    let nested: &[(u32, u32)] = if quick {
        &[(8, 8)]
    } else {
        &[(4, 4), (8, 8), (16, 16)]
    };
    techniques.extend(
        nested
            .iter()
            .map(|&(view_steps, light_steps)| Technique::Nested {
                view_steps,
                light_steps,
            }),
    );
    techniques
}

/// A way to compute the aerial perspective: the in-scattering and transmittance between the
/// camera and a point at a given distance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AerialTechnique {
    /// (a) The 4D tables, Bruneton 2017's GetSkyRadianceToPoint: two lookups of each table and
    /// the transmittance table, as the light pass does it.
    Tables,
    /// (b) Hillaire 2020's aerial-perspective volume of `size` froxels (across, down, depth
    /// slices out to [`AERIAL_DEPTH_KM`]), built per camera and sun by the march of (c) with
    /// `steps_per_slice` steps a slice; one trilinear lookup per pixel.
    Volume {
        size: [u32; 3],
        steps_per_slice: u32,
    },
    /// (c) A march of `steps` steps from the camera to the point with the transmittance table
    /// and Ψ.
    March { steps: u32 },
}

impl AerialTechnique {
    fn code(&self) -> u32 {
        match self {
            AerialTechnique::Tables => TABLES_TO_POINT,
            AerialTechnique::Volume { .. } => AERIAL_VOLUME,
            AerialTechnique::March { .. } => MARCH_TO_POINT,
        }
    }

    /// The `technique` column of `aerial.csv`.
    pub fn id(&self) -> &'static str {
        match self {
            AerialTechnique::Tables => "bruneton-4d-to-point",
            AerialTechnique::Volume { .. } => "aerial-volume",
            AerialTechnique::March { .. } => "march-to-point",
        }
    }

    pub fn name(&self) -> String {
        match self {
            AerialTechnique::Tables => "(a) 4D tables to the point".to_string(),
            AerialTechnique::Volume {
                size,
                steps_per_slice,
            } => format!(
                "(b) volume {} × {} × {}, {steps_per_slice} steps a slice, Ψ",
                size[0], size[1], size[2]
            ),
            AerialTechnique::March { steps } => format!("(c) march to the point, {steps} steps, Ψ"),
        }
    }

    /// Steps of the march (per slice for the volume).
    fn steps(&self) -> u32 {
        match self {
            AerialTechnique::Tables => 0,
            AerialTechnique::Volume {
                steps_per_slice, ..
            } => *steps_per_slice,
            AerialTechnique::March { steps } => *steps,
        }
    }

    fn volume_size(&self) -> [u32; 3] {
        match self {
            AerialTechnique::Volume { size, .. } => *size,
            _ => [0; 3],
        }
    }

    /// The sky technique whose tables this one reads (and whose bake time it shares).
    pub fn reads_as(&self) -> Technique {
        match self {
            AerialTechnique::Tables => Technique::Tables,
            AerialTechnique::Volume {
                steps_per_slice, ..
            } => Technique::March {
                steps: *steps_per_slice,
                transfer: true,
            },
            AerialTechnique::March { steps } => Technique::March {
                steps: *steps,
                transfer: true,
            },
        }
    }

    /// Bytes of the tables read per frame (f32): those of [`Self::reads_as`], and the volume's
    /// two texels a froxel.
    pub fn table_bytes(&self, settings: &BakeSettings) -> u64 {
        let [x, y, z] = self.volume_size();
        self.reads_as().table_bytes(settings) + 2 * 16 * (x * y * z) as u64
    }
}

/// The aerial-perspective techniques of a standard sweep.
pub fn standard_aerial_techniques(quick: bool) -> Vec<AerialTechnique> {
    let mut techniques = vec![AerialTechnique::Tables];
    let volumes: &[([u32; 3], u32)] = if quick {
        &[([32, 32, 32], 1)]
    } else {
        &[([16, 16, 16], 2), ([32, 32, 32], 1), ([32, 32, 32], 4)]
    };
    techniques.extend(
        volumes
            .iter()
            .map(|&(size, steps_per_slice)| AerialTechnique::Volume {
                size,
                steps_per_slice,
            }),
    );
    let marches: &[u32] = if quick { &[32] } else { &[8, 32, 128] };
    techniques.extend(
        marches
            .iter()
            .map(|&steps| AerialTechnique::March { steps }),
    );
    techniques
}

/// WGSL `TechniqueParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct TechniqueParamsGpu {
    pub camera_km: [f32; 3],
    pub tan_half_fov: f32,
    pub forward: [f32; 3],
    pub aspect: f32,
    pub right: [f32; 3],
    /// Frame mode when above 0.
    pub width: u32,
    pub up: [f32; 3],
    pub height: u32,
    pub sun_direction: [f32; 3],
    pub technique: u32,
    pub ray_count: u32,
    pub view_steps: u32,
    pub light_steps: u32,
    pub _padding0: u32,
    /// Size of each sky-view table (b): azimuth, zenith.
    pub sky_view_size: [u32; 2],
    pub _padding1: [u32; 2],
    /// Froxels of each aerial-perspective volume (b): across, down, depth slices.
    pub aerial_volume_size: [u32; 3],
    /// The depth the volume's last slice reaches (km).
    pub aerial_depth_km: f32,
}

impl TechniqueParamsGpu {
    /// The frame mode's camera, sun and size from `frame`; everything else zero.
    fn for_frame(frame: &FrameGpu) -> TechniqueParamsGpu {
        TechniqueParamsGpu {
            camera_km: frame.camera_km,
            tan_half_fov: frame.tan_half_fov,
            forward: frame.forward,
            aspect: frame.aspect,
            right: frame.right,
            width: frame.size[0].max(1),
            up: frame.up,
            height: frame.size[1].max(1),
            sun_direction: frame.sun_direction,
            ..Default::default()
        }
    }
}

/// WGSL `ProbeRay`: camera (km from the planet's centre), unit view and sun directions; in the
/// `w` lanes the ray's table (b) and its point's distance (km, aerial perspective).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct ProbeRayGpu {
    pub camera_km: [f32; 4],
    pub view: [f32; 4],
    pub sun: [f32; 4],
}

/// Member offsets of the structs mirrored in `shaders/bench/sky_techniques.wgsl`, for the layout test.
pub fn mirrored_layouts() -> Vec<crate::gpu::uniforms::MirroredLayout> {
    use std::mem::{offset_of, size_of};
    vec![
        (
            "TechniqueParams",
            size_of::<TechniqueParamsGpu>(),
            vec![
                ("camera_km", offset_of!(TechniqueParamsGpu, camera_km)),
                ("tan_half_fov", offset_of!(TechniqueParamsGpu, tan_half_fov)),
                ("forward", offset_of!(TechniqueParamsGpu, forward)),
                ("aspect", offset_of!(TechniqueParamsGpu, aspect)),
                ("right", offset_of!(TechniqueParamsGpu, right)),
                ("width", offset_of!(TechniqueParamsGpu, width)),
                ("up", offset_of!(TechniqueParamsGpu, up)),
                ("height", offset_of!(TechniqueParamsGpu, height)),
                (
                    "sun_direction",
                    offset_of!(TechniqueParamsGpu, sun_direction),
                ),
                ("technique", offset_of!(TechniqueParamsGpu, technique)),
                ("ray_count", offset_of!(TechniqueParamsGpu, ray_count)),
                ("view_steps", offset_of!(TechniqueParamsGpu, view_steps)),
                ("light_steps", offset_of!(TechniqueParamsGpu, light_steps)),
                (
                    "sky_view_size",
                    offset_of!(TechniqueParamsGpu, sky_view_size),
                ),
                (
                    "aerial_volume_size",
                    offset_of!(TechniqueParamsGpu, aerial_volume_size),
                ),
                (
                    "aerial_depth_km",
                    offset_of!(TechniqueParamsGpu, aerial_depth_km),
                ),
            ],
        ),
        (
            "ProbeRay",
            size_of::<ProbeRayGpu>(),
            vec![
                ("camera_km", offset_of!(ProbeRayGpu, camera_km)),
                ("view", offset_of!(ProbeRayGpu, view)),
                ("sun", offset_of!(ProbeRayGpu, sun)),
            ],
        ),
    ]
}

/// The technique pass: its pipeline and bind group layouts.
pub struct TechniqueProbe {
    pipeline: wgpu::ComputePipeline,
    /// The same pass with the tables filtered by hand (`TableFiltering::ByHand`).
    pipeline_by_hand: wgpu::ComputePipeline,
    atmosphere_layout: wgpu::BindGroupLayout,
    lut_layout: wgpu::BindGroupLayout,
    tables_layout: wgpu::BindGroupLayout,
    probe_layout: wgpu::BindGroupLayout,
    placeholder_3d: wgpu::TextureView,
    sampler: wgpu::Sampler,
}

impl TechniqueProbe {
    pub fn new(context: &GpuContext) -> Result<TechniqueProbe, GpuError> {
        let device = &context.device;
        let layout = |label: &str, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        let TablePassLayouts {
            atmosphere: atmosphere_layout,
            lut: lut_layout,
            tables: tables_layout,
        } = TablePassLayouts::new(device);
        let probe_layout = layout(
            "technique",
            &[
                uniform_entry(0),
                storage_entry(1, true),
                storage_entry(2, true),
                storage_entry(3, false),
                storage_entry(4, true),
                storage_entry(5, true),
            ],
        );
        let layouts = [
            &atmosphere_layout,
            &lut_layout,
            &tables_layout,
            &probe_layout,
        ];
        let pipeline = compute_pipeline(device, "bench/sky_techniques.wgsl", &layouts)?;
        let pipeline_by_hand = crate::gpu::compute_pipeline_composed(
            device,
            "bench/sky_techniques.wgsl",
            "main",
            &layouts,
            &[],
            Composition {
                filtering: TableFiltering::ByHand,
                ..Composition::for_device(device)
            },
            &[],
        )?;
        let placeholder_3d = crate::gpu::placeholder_texture(device, wgpu::TextureDimension::D3);
        Ok(TechniqueProbe {
            pipeline,
            pipeline_by_hand,
            atmosphere_layout,
            lut_layout,
            tables_layout,
            probe_layout,
            placeholder_3d,
            sampler: crate::gpu::table_sampler(device),
        })
    }

    /// A buffer for `texels` radiance values that the pass writes and a later pass or the CPU reads.
    fn radiance_buffer(context: &GpuContext, label: &str, texels: u64) -> wgpu::Buffer {
        context.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: texels.max(1) * 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        })
    }

    /// Runs the pass once over `invocations` (x, y, z) with `params` and the rays `rays`, writing
    /// `output` and reading the per-frame tables `built` (placeholders without), timed.
    #[allow(clippy::too_many_arguments)]
    fn dispatch(
        &self,
        context: &GpuContext,
        baker: &Baker,
        params: TechniqueParamsGpu,
        rays: &[ProbeRayGpu],
        output: &wgpu::Buffer,
        built: BuiltTables,
        invocations: (u32, u32, u32),
        filtering: TableFiltering,
    ) -> anyhow::Result<PassTiming> {
        let device = &context.device;
        let baked = baker.tables().ok_or(GpuError::NotBaked)?;
        let atmosphere = baker.atmosphere_buffers().ok_or(GpuError::NotBaked)?;
        let layout = baker.layout().ok_or(GpuError::NotBaked)?;
        if layout.mie_in_alpha != 0 {
            anyhow::bail!("the technique pass reads table B apart: bake with mie_in_alpha = false");
        }
        let uniform = |label: &str, bytes: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::UNIFORM,
            })
        };
        let layout_buffer = uniform("lut layout", bytemuck::bytes_of(&layout));
        let params_buffer = uniform("technique", bytemuck::bytes_of(&params));
        // WGSL storage arrays cannot be empty.
        let empty = [ProbeRayGpu::default()];
        let ray_bytes: &[u8] =
            bytemuck::cast_slice(if rays.is_empty() { &empty[..] } else { rays });
        let ray_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("technique rays"),
            contents: ray_bytes,
            usage: wgpu::BufferUsages::STORAGE,
        });
        let placeholder = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("placeholder table"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let atmosphere_group = atmosphere.bind_group(device, &self.atmosphere_layout);
        let lut_group =
            buffer_bind_group(device, "lut layout", &self.lut_layout, &[&layout_buffer]);
        let tables_group = crate::render::GpuTables::from_baker(baker)?.bind_group(
            device,
            &self.tables_layout,
            &self.placeholder_3d,
            &self.sampler,
        );
        // Ψ where the bake made it; the techniques that read it check it is there
        // (`require_transfer`).
        let transfer = baked
            .buffer(crate::bake::tables::TableId::Transfer)
            .unwrap_or(&placeholder);
        let probe_group = buffer_bind_group(
            device,
            "technique",
            &self.probe_layout,
            &[
                &params_buffer,
                &ray_buffer,
                transfer,
                output,
                built.sky_view.unwrap_or(&placeholder),
                built.aerial_volume.unwrap_or(&placeholder),
            ],
        );
        let mut profiler = Profiler::new(context, 1);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("sky technique"),
        });
        {
            let mut pass = profiler.compute_pass(&mut encoder, "sky_techniques");
            pass.set_pipeline(match filtering {
                TableFiltering::Sampler => &self.pipeline,
                TableFiltering::ByHand => &self.pipeline_by_hand,
            });
            pass.set_bind_group(0, &atmosphere_group, &[]);
            pass.set_bind_group(1, &lut_group, &[]);
            pass.set_bind_group(2, &tables_group, &[]);
            pass.set_bind_group(3, &probe_group, &[]);
            pass.dispatch_workgroups(
                invocations.0.div_ceil(WORKGROUP),
                invocations.1.div_ceil(WORKGROUP),
                invocations.2,
            );
        }
        profiler
            .submit_and_time(context, encoder)?
            .into_iter()
            .next()
            .ok_or_else(|| anyhow::anyhow!("the technique pass was not timed"))
    }

    /// Refuses a technique that reads Ψ on a bake that did not make it.
    fn require_transfer(baker: &Baker, technique: Technique) -> anyhow::Result<()> {
        let baked = baker.tables().ok_or(GpuError::NotBaked)?;
        if technique.reads_transfer()
            && baked
                .buffer(crate::bake::tables::TableId::Transfer)
                .is_none()
        {
            anyhow::bail!(
                "{} reads Hillaire's Ψ: bake with multiple_scattering_transfer = true",
                technique.name()
            );
        }
        Ok(())
    }

    /// Builds one sky-view table per entry of `views` (its camera and sun) into one buffer,
    /// timed.
    fn build_sky_views(
        &self,
        context: &GpuContext,
        baker: &Baker,
        size: [u32; 2],
        steps: u32,
        views: &[ProbeRayGpu],
    ) -> anyhow::Result<(wgpu::Buffer, PassTiming)> {
        let params = TechniqueParamsGpu {
            technique: SKY_VIEW_BUILD,
            ray_count: views.len() as u32,
            view_steps: steps,
            sky_view_size: size,
            ..Default::default()
        };
        let tables = Self::radiance_buffer(
            context,
            "sky-view tables",
            (size[0] * size[1]) as u64 * views.len() as u64,
        );
        let timing = self.dispatch(
            context,
            baker,
            params,
            views,
            &tables,
            BuiltTables::default(),
            (size[0], size[1], views.len() as u32),
            TableFiltering::Sampler,
        )?;
        Ok((tables, timing))
    }

    /// The sky radiance `technique` gives for each ray (the atmosphere's irradiance unit per
    /// steradian, four channels), from the tables of `baker`'s last bake.
    pub fn radiance(
        &self,
        context: &GpuContext,
        baker: &Baker,
        technique: Technique,
        rays: &[BenchRay],
        atmosphere: &Atmosphere,
    ) -> anyhow::Result<Vec<[f64; 4]>> {
        Self::require_transfer(baker, technique)?;
        let to_lanes = |v: glam::DVec3, w: f32| [v.x as f32, v.y as f32, v.z as f32, w];
        let mut probe_rays: Vec<ProbeRayGpu> = rays
            .iter()
            .map(|ray| ProbeRayGpu {
                camera_km: to_lanes(km_from_m_vector(ray.camera(atmosphere)), 0.0),
                view: to_lanes(ray.view(), 0.0),
                sun: to_lanes(ray.sun(), 0.0),
            })
            .collect();
        let (view_steps, light_steps) = technique.steps();
        let mut params = TechniqueParamsGpu {
            technique: technique.code(),
            ray_count: rays.len() as u32,
            view_steps,
            light_steps,
            ..Default::default()
        };
        // (b): a table per camera altitude and sun zenith, and each ray told its table.
        let mut sky_view_tables = None;
        if let Technique::SkyView { size, steps } = technique {
            let mut views: Vec<ProbeRayGpu> = Vec::new();
            for probe_ray in &mut probe_rays {
                let same_view = |view: &ProbeRayGpu| {
                    view.camera_km == probe_ray.camera_km && view.sun == probe_ray.sun
                };
                let table = match views.iter().position(same_view) {
                    Some(table) => table,
                    None => {
                        views.push(*probe_ray);
                        views.len() - 1
                    }
                };
                probe_ray.camera_km[3] = table as f32;
            }
            sky_view_tables = Some(self.build_sky_views(context, baker, size, steps, &views)?.0);
            params.sky_view_size = size;
        }
        let output = Self::radiance_buffer(context, "technique radiance", rays.len() as u64);
        let rows = (rays.len() as u32).div_ceil(RAY_ROW);
        self.dispatch(
            context,
            baker,
            params,
            &probe_rays,
            &output,
            BuiltTables {
                sky_view: sky_view_tables.as_ref(),
                aerial_volume: None,
            },
            (RAY_ROW, rows, 1),
            technique.filtering(),
        )?;
        let radiance: Vec<[f32; 4]> = readback::read_buffer(context, &output)?;
        Ok(radiance
            .iter()
            .take(rays.len())
            .map(|texel| texel.map(f64::from))
            .collect())
    }

    /// GPU time (ms) of `technique` over every pixel of `frame` (its camera, sun and size); for
    /// (b), the sky-view table's build and the pixels' lookups. `warm_up`: first a frame of
    /// 8 × 8 pixels, untimed (the pipeline's first dispatch may include the driver's compilation).
    pub fn frame_time(
        &self,
        context: &GpuContext,
        baker: &Baker,
        technique: Technique,
        frame: &FrameGpu,
        warm_up: bool,
    ) -> anyhow::Result<f64> {
        Self::require_transfer(baker, technique)?;
        let (view_steps, light_steps) = technique.steps();
        let params = TechniqueParamsGpu {
            technique: technique.code(),
            ray_count: 0,
            view_steps,
            light_steps,
            ..TechniqueParamsGpu::for_frame(frame)
        };
        if warm_up {
            let small = TechniqueParamsGpu {
                width: WORKGROUP,
                height: WORKGROUP,
                technique: 0,
                ..params
            };
            let output =
                Self::radiance_buffer(context, "warm-up radiance", (WORKGROUP * WORKGROUP) as u64);
            self.dispatch(
                context,
                baker,
                small,
                &[],
                &output,
                BuiltTables::default(),
                (WORKGROUP, WORKGROUP, 1),
                technique.filtering(),
            )?;
        }
        let pixels = params.width as u64 * params.height as u64;
        let output = Self::radiance_buffer(context, "technique radiance", pixels);
        let mut milliseconds = 0.0;
        let mut sky_view_tables = None;
        let mut params = params;
        if let Technique::SkyView { size, steps } = technique {
            let lanes = |v: [f32; 3]| [v[0], v[1], v[2], 0.0];
            let view = ProbeRayGpu {
                camera_km: lanes(frame.camera_km),
                view: lanes(frame.forward),
                sun: lanes(frame.sun_direction),
            };
            let (tables, build) = self.build_sky_views(context, baker, size, steps, &[view])?;
            milliseconds += build.milliseconds;
            sky_view_tables = Some(tables);
            params.sky_view_size = size;
        }
        milliseconds += self
            .dispatch(
                context,
                baker,
                params,
                &[],
                &output,
                BuiltTables {
                    sky_view: sky_view_tables.as_ref(),
                    aerial_volume: None,
                },
                (params.width, params.height, 1),
                technique.filtering(),
            )?
            .milliseconds;
        Ok(milliseconds)
    }

    /// Builds aerial-perspective volumes of `size` froxels with `steps_per_slice` steps a slice
    /// into one buffer, timed: one per entry of `views` (its camera, forward direction and sun,
    /// the frustum's shape that of `params`), or, in the frame mode of `params`, the frame's.
    fn build_aerial_volumes(
        &self,
        context: &GpuContext,
        baker: &Baker,
        params: TechniqueParamsGpu,
        size: [u32; 3],
        steps_per_slice: u32,
        views: &[ProbeRayGpu],
    ) -> anyhow::Result<(wgpu::Buffer, PassTiming)> {
        let params = TechniqueParamsGpu {
            technique: AERIAL_VOLUME_BUILD,
            ray_count: views.len() as u32,
            view_steps: steps_per_slice,
            aerial_volume_size: size,
            aerial_depth_km: AERIAL_DEPTH_KM,
            ..params
        };
        let volumes = views.len().max(1) as u64;
        let froxels = (size[0] * size[1] * size[2]) as u64;
        let buffer =
            Self::radiance_buffer(context, "aerial-perspective volumes", 2 * froxels * volumes);
        let timing = self.dispatch(
            context,
            baker,
            params,
            views,
            &buffer,
            BuiltTables::default(),
            (size[0], size[1], volumes as u32),
            TableFiltering::Sampler,
        )?;
        Ok((buffer, timing))
    }

    /// The in-scattering (the atmosphere's irradiance unit per steradian) and the transmittance
    /// `technique` gives between each ray's camera and its point, from `baker`'s tables; the
    /// volumes of (b) have `frame`'s field of view and aspect.
    pub fn aerial_light(
        &self,
        context: &GpuContext,
        baker: &Baker,
        technique: AerialTechnique,
        rays: &[AerialRay],
        atmosphere: &Atmosphere,
        frame: &FrameGpu,
    ) -> anyhow::Result<Vec<([f64; 4], [f64; 4])>> {
        Self::require_transfer(baker, technique.reads_as())?;
        let to_lanes = |v: glam::DVec3, w: f32| [v.x as f32, v.y as f32, v.z as f32, w];
        let probe_rays: Vec<ProbeRayGpu> = rays
            .iter()
            .map(|ray| ProbeRayGpu {
                camera_km: to_lanes(km_from_m_vector(ray.ray.camera(atmosphere)), 0.0),
                view: to_lanes(ray.ray.view(), km_from_m(ray.distance_m) as f32),
                sun: to_lanes(ray.ray.sun(), 0.0),
            })
            .collect();
        let shape = TechniqueParamsGpu {
            tan_half_fov: frame.tan_half_fov,
            aspect: frame.aspect,
            ..Default::default()
        };
        let params = TechniqueParamsGpu {
            technique: technique.code(),
            view_steps: technique.steps(),
            aerial_depth_km: AERIAL_DEPTH_KM,
            ..shape
        };
        let AerialTechnique::Volume {
            size,
            steps_per_slice,
        } = technique
        else {
            return self.aerial_lookup(context, baker, params, &probe_rays, None);
        };
        // A volume per camera, direction and sun: the rays to points at other distances share
        // it. The volumes are built in batches that fit one storage binding.
        let mut views: Vec<ProbeRayGpu> = Vec::new();
        let volume_of: Vec<usize> = probe_rays
            .iter()
            .map(|probe_ray| {
                let same_view = |view: &ProbeRayGpu| {
                    view.camera_km == probe_ray.camera_km
                        && view.view[..3] == probe_ray.view[..3]
                        && view.sun == probe_ray.sun
                };
                views.iter().position(same_view).unwrap_or_else(|| {
                    views.push(*probe_ray);
                    views.len() - 1
                })
            })
            .collect();
        let volume_bytes = 2 * 16 * (size[0] * size[1] * size[2]) as u64;
        let binding_limit = context.device.limits().max_storage_buffer_binding_size;
        let batch = (binding_limit / volume_bytes.max(1)).clamp(1, VOLUMES_PER_BATCH) as usize;
        let mut light = vec![([0.0; 4], [0.0; 4]); rays.len()];
        for (index, chunk) in views.chunks(batch).enumerate() {
            let first = index * batch;
            let volumes = self
                .build_aerial_volumes(context, baker, shape, size, steps_per_slice, chunk)?
                .0;
            let members: Vec<usize> = (0..rays.len())
                .filter(|&ray| (first..first + chunk.len()).contains(&volume_of[ray]))
                .collect();
            let batch_rays: Vec<ProbeRayGpu> = members
                .iter()
                .map(|&ray| {
                    let mut probe_ray = probe_rays[ray];
                    probe_ray.camera_km[3] = (volume_of[ray] - first) as f32;
                    probe_ray
                })
                .collect();
            let answers = self.aerial_lookup(
                context,
                baker,
                TechniqueParamsGpu {
                    aerial_volume_size: size,
                    ..params
                },
                &batch_rays,
                Some(&volumes),
            )?;
            for (answer, &ray) in answers.into_iter().zip(&members) {
                light[ray] = answer;
            }
        }
        Ok(light)
    }

    /// The list pass of an aerial-perspective technique over `probe_rays` (`params` without the
    /// ray count), reading `volumes`: in-scattering and transmittance per ray.
    fn aerial_lookup(
        &self,
        context: &GpuContext,
        baker: &Baker,
        params: TechniqueParamsGpu,
        probe_rays: &[ProbeRayGpu],
        volumes: Option<&wgpu::Buffer>,
    ) -> anyhow::Result<Vec<([f64; 4], [f64; 4])>> {
        let params = TechniqueParamsGpu {
            ray_count: probe_rays.len() as u32,
            ..params
        };
        let output = Self::radiance_buffer(context, "aerial light", 2 * probe_rays.len() as u64);
        let rows = (probe_rays.len() as u32).div_ceil(RAY_ROW);
        self.dispatch(
            context,
            baker,
            params,
            probe_rays,
            &output,
            BuiltTables {
                sky_view: None,
                aerial_volume: volumes,
            },
            (RAY_ROW, rows, 1),
            TableFiltering::Sampler,
        )?;
        let texels: Vec<[f32; 4]> = readback::read_buffer(context, &output)?;
        let widen = |texel: &[f32; 4]| texel.map(f64::from);
        Ok((0..probe_rays.len())
            .map(|ray| (widen(&texels[2 * ray]), widen(&texels[2 * ray + 1])))
            .collect())
    }

    /// GPU time (ms) of `technique`'s aerial perspective over every pixel of `frame`, each pixel
    /// taking the point at the volume's depth or where its ray leaves the atmosphere or meets the
    /// ground, whichever is nearer; for (b), the volume's build and the pixels' lookups.
    pub fn aerial_frame_time(
        &self,
        context: &GpuContext,
        baker: &Baker,
        technique: AerialTechnique,
        frame: &FrameGpu,
    ) -> anyhow::Result<f64> {
        Self::require_transfer(baker, technique.reads_as())?;
        let params = TechniqueParamsGpu {
            technique: technique.code(),
            view_steps: technique.steps(),
            aerial_depth_km: AERIAL_DEPTH_KM,
            ..TechniqueParamsGpu::for_frame(frame)
        };
        let output = Self::radiance_buffer(
            context,
            "aerial radiance",
            params.width as u64 * params.height as u64,
        );
        let mut milliseconds = 0.0;
        let mut params = params;
        let mut volume = None;
        if let AerialTechnique::Volume {
            size,
            steps_per_slice,
        } = technique
        {
            let (buffer, build) =
                self.build_aerial_volumes(context, baker, params, size, steps_per_slice, &[])?;
            milliseconds += build.milliseconds;
            volume = Some(buffer);
            params.aerial_volume_size = size;
        }
        milliseconds += self
            .dispatch(
                context,
                baker,
                params,
                &[],
                &output,
                BuiltTables {
                    sky_view: None,
                    aerial_volume: volume.as_ref(),
                },
                (params.width, params.height, 1),
                TableFiltering::Sampler,
            )?
            .milliseconds;
        Ok(milliseconds)
    }
}

/// The tables a technique builds per frame, for the pass that reads them.
#[derive(Clone, Copy, Default)]
struct BuiltTables<'a> {
    sky_view: Option<&'a wgpu::Buffer>,
    aerial_volume: Option<&'a wgpu::Buffer>,
}
