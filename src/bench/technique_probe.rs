//! The GPU harness of the bench's techniques ([`TechniqueProbe`]): one compute pass
//! (`shaders/bench/sky_techniques.wgsl`) that runs each technique on the bench's rays and on
//! every pixel of a frame, with the tables and volumes it reads.

use super::rays::{AerialRay, BenchRay};
use super::techniques::*;
use crate::atmosphere::Atmosphere;
use crate::bake::Baker;
use crate::gpu::pipeline::{ComputePassPipeline, Extent, PassSource};
use crate::gpu::profiler::{PassTiming, Profiler};
use crate::gpu::reflect::Resource;
use crate::gpu::shader::{Composition, TableFiltering};
use crate::gpu::{readback, GpuContext, GpuError};
use crate::render::frame::FrameGpu;
use crate::units::{km_from_m, km_from_m_vector};
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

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
    pipeline: ComputePassPipeline,
    /// The same pass with the tables filtered by hand (`TableFiltering::ByHand`).
    pipeline_by_hand: ComputePassPipeline,
    sampler: wgpu::Sampler,
}

impl TechniqueProbe {
    pub fn new(context: &GpuContext) -> Result<TechniqueProbe, GpuError> {
        let device = &context.device;
        let pipeline = |filtering: TableFiltering| {
            ComputePassPipeline::new(
                device,
                PassSource {
                    file: "bench/sky_techniques.wgsl",
                    entry_point: "main",
                    composition: Composition {
                        filtering,
                        ..Composition::for_device(device)
                    },
                    generated: &[],
                    dynamic: &[],
                    constants: &[],
                },
            )
        };
        Ok(TechniqueProbe {
            pipeline: pipeline(TableFiltering::for_device(device))?,
            pipeline_by_hand: pipeline(TableFiltering::ByHand)?,
            sampler: crate::gpu::table_sampler(device),
        })
    }

    /// The side of the pass's square workgroup, pixels (its `@workgroup_size`).
    fn workgroup_side(&self) -> u32 {
        self.pipeline.interface.workgroup_size[0]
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
        let tables = crate::render::GpuTables::from_baker(baker)?;
        // Ψ where the bake made it; the techniques that read it check it is there
        // (`require_transfer`).
        let transfer = baked
            .buffer(crate::bake::tables::TableId::Transfer)
            .unwrap_or(&placeholder);
        let mut resources = tables.resources(&layout_buffer, &self.sampler);
        resources.extend([
            ("technique", Resource::Buffer(&params_buffer)),
            ("probe_rays", Resource::Buffer(&ray_buffer)),
            ("transfer_table", Resource::Buffer(transfer)),
            ("radiance_out", Resource::Buffer(output)),
            (
                "sky_view_table",
                Resource::Buffer(built.sky_view.unwrap_or(&placeholder)),
            ),
            (
                "aerial_volume",
                Resource::Buffer(built.aerial_volume.unwrap_or(&placeholder)),
            ),
        ]);
        let mut profiler = Profiler::new(context, 1);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("sky technique"),
        });
        {
            let mut pass = profiler.compute_pass(&mut encoder, "sky_techniques");
            let pipeline = match filtering {
                TableFiltering::Sampler => &self.pipeline,
                TableFiltering::ByHand => &self.pipeline_by_hand,
            };
            pipeline.dispatch(
                device,
                &mut pass,
                &resources,
                &[],
                Extent::Invocations([invocations.0, invocations.1, invocations.2]),
            )?;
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
            let side = self.workgroup_side();
            let small = TechniqueParamsGpu {
                width: side,
                height: side,
                technique: 0,
                ..params
            };
            let output = Self::radiance_buffer(context, "warm-up radiance", (side * side) as u64);
            self.dispatch(
                context,
                baker,
                small,
                &[],
                &output,
                BuiltTables::default(),
                (side, side, 1),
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
