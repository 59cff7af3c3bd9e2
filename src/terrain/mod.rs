//! The procedural terrain: a heightmap of fractal noise made on the GPU in a compute pass, the
//! surface table (normal and height per texel) derived from it in a second pass, and the same
//! noise on the CPU (`noise`) for tests and for placing the camera. Lengths in kilometres on
//! the GPU, metres in the scene file.

/// The same noise on the CPU.
pub mod noise;

use crate::gpu::pipeline::{ComputePassPipeline, Extent};
use crate::gpu::profiler::{PassTiming, Profiler};
use crate::gpu::reflect::Resource;
use crate::gpu::{readback, GpuContext, GpuError};
use crate::scene::{NoiseKind, Terrain};
use bytemuck::{Pod, Zeroable};

/// Texels per side of the heightmap.
pub const HEIGHTMAP_SIZE: u32 = 1024;

/// The terrain's parameters on the GPU. WGSL: `TerrainParams` (shaders/common/terrain.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TerrainParamsGpu {
    /// Where the noise field is sampled from (its animation slides it), km.
    pub noise_offset_km: [f32; 2],
    /// Side of the square terrain, km.
    pub extent_km: f32,
    /// Height of the first octave, km.
    pub amplitude_km: f32,
    /// Frequency of the first octave, cycles per km.
    pub frequency_per_km: f32,
    /// Frequency ratio between octaves.
    pub lacunarity: f32,
    /// Amplitude ratio between octaves.
    pub gain: f32,
    /// The octaves' amplitudes summed: no point of the terrain is higher, km.
    pub max_height_km: f32,
    /// Number of octaves.
    pub octaves: u32,
    /// The noise's seed.
    pub seed: u32,
    /// [`noise::NOISE_SIMPLEX`], [`noise::NOISE_VALUE`], [`noise::NOISE_RIDGED`] or
    /// [`noise::NOISE_WARPED`].
    pub noise_kind: u32,
    /// Texels per side of the heightmap.
    pub heightmap_size: u32,
}

impl TerrainParamsGpu {
    /// The scene's terrain at time `time_s` of its animation (the noise field slides by
    /// `animation_speed` first-octave cycles per second along x).
    pub fn new(terrain: &Terrain, time_s: f64, heightmap_size: u32) -> TerrainParamsGpu {
        let amplitude_km = crate::units::km_from_m(terrain.amplitude_m);
        let max_height_km: f64 = (0..terrain.octaves)
            .map(|octave| amplitude_km * terrain.gain.powi(octave as i32))
            .sum();
        let slide_km = if terrain.frequency_per_km > 0.0 {
            time_s * terrain.animation_speed / terrain.frequency_per_km
        } else {
            0.0
        };
        TerrainParamsGpu {
            noise_offset_km: [slide_km as f32, 0.0],
            extent_km: crate::units::km_from_m(terrain.extent_m) as f32,
            amplitude_km: amplitude_km as f32,
            frequency_per_km: terrain.frequency_per_km as f32,
            lacunarity: terrain.lacunarity as f32,
            gain: terrain.gain as f32,
            max_height_km: max_height_km as f32,
            octaves: terrain.octaves,
            seed: terrain.seed,
            noise_kind: match terrain.noise {
                NoiseKind::Simplex => noise::NOISE_SIMPLEX,
                NoiseKind::Value => noise::NOISE_VALUE,
                NoiseKind::Ridged => noise::NOISE_RIDGED,
                NoiseKind::Warped => noise::NOISE_WARPED,
            },
            heightmap_size,
        }
    }

    /// Distance between two heightmap texels, km.
    pub fn spacing_km(&self) -> f32 {
        self.extent_km / self.heightmap_size as f32
    }
}

/// Member offsets of [`TerrainParamsGpu`], for the layout test against naga.
pub fn mirrored_layout() -> (&'static str, usize, Vec<(&'static str, usize)>) {
    use std::mem::{offset_of, size_of};
    (
        "TerrainParams",
        size_of::<TerrainParamsGpu>(),
        vec![
            (
                "noise_offset_km",
                offset_of!(TerrainParamsGpu, noise_offset_km),
            ),
            ("extent_km", offset_of!(TerrainParamsGpu, extent_km)),
            ("amplitude_km", offset_of!(TerrainParamsGpu, amplitude_km)),
            (
                "frequency_per_km",
                offset_of!(TerrainParamsGpu, frequency_per_km),
            ),
            ("lacunarity", offset_of!(TerrainParamsGpu, lacunarity)),
            ("gain", offset_of!(TerrainParamsGpu, gain)),
            ("max_height_km", offset_of!(TerrainParamsGpu, max_height_km)),
            ("octaves", offset_of!(TerrainParamsGpu, octaves)),
            ("seed", offset_of!(TerrainParamsGpu, seed)),
            ("noise_kind", offset_of!(TerrainParamsGpu, noise_kind)),
            (
                "heightmap_size",
                offset_of!(TerrainParamsGpu, heightmap_size),
            ),
        ],
    )
}

/// The heightmap on the CPU (km, x fastest), as the heightmap pass computes it.
pub fn cpu_heightmap(params: &TerrainParamsGpu) -> Vec<f32> {
    let size = params.heightmap_size;
    (0..size * size)
        .map(|index| {
            noise::terrain_height_km(
                noise::heightmap_texel_position([index % size, index / size], params),
                params,
            )
        })
        .collect()
}

/// The surface table on the CPU: (normal x, y, z, height km) per texel, as the normals pass
/// computes it from `heights`.
pub fn cpu_surface(params: &TerrainParamsGpu, heights: &[f32]) -> Vec<[f32; 4]> {
    let size = params.heightmap_size as usize;
    let spacing = params.spacing_km();
    let at = |x: usize, y: usize| heights[x + size * y];
    (0..size * size)
        .map(|index| {
            let (x, y) = (index % size, index / size);
            let (x0, x1, y0, y1) = (
                x.saturating_sub(1),
                (x + 1).min(size - 1),
                y.saturating_sub(1),
                (y + 1).min(size - 1),
            );
            let slope_x = (at(x1, y) - at(x0, y)) / ((x1 - x0) as f32 * spacing);
            let slope_y = (at(x, y1) - at(x, y0)) / ((y1 - y0) as f32 * spacing);
            let normal = glam::Vec3::new(-slope_x, -slope_y, 1.0).normalize();
            [normal.x, normal.y, normal.z, at(x, y)]
        })
        .collect()
}

/// Height (km) of the surface the render pass sees at horizontal position `p_km`: bilinear
/// between the four nearest heightmap texels (clamped to the map), 0 outside the extent, with
/// the texel heights from the CPU noise. Used to stand the camera on the terrain.
pub fn surface_height_km(params: &TerrainParamsGpu, p_km: [f32; 2]) -> f32 {
    let half = 0.5 * params.extent_km;
    if p_km[0].abs() >= half || p_km[1].abs() >= half {
        return 0.0;
    }
    let size = params.heightmap_size;
    let spacing = params.spacing_km();
    let coordinate = |value: f32| ((value + half) / spacing - 0.5).clamp(0.0, (size - 1) as f32);
    let (x, y) = (coordinate(p_km[0]), coordinate(p_km[1]));
    let (x0, y0) = (x.floor() as u32, y.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(size - 1), (y0 + 1).min(size - 1));
    let (wx, wy) = (x - x0 as f32, y - y0 as f32);
    let height = |i: u32, j: u32| {
        noise::terrain_height_km(noise::heightmap_texel_position([i, j], params), params)
    };
    let bottom = height(x0, y0) * (1.0 - wx) + height(x1, y0) * wx;
    let top = height(x0, y1) * (1.0 - wx) + height(x1, y1) * wx;
    bottom * (1.0 - wy) + top * wy
}

/// The terrain on the GPU: its parameters, the heightmap and the surface table.
pub struct TerrainSurface {
    /// The parameters it was generated with.
    pub params: TerrainParamsGpu,
    /// Those parameters as a uniform.
    pub params_buffer: wgpu::Buffer,
    /// Height per texel, km (f32, x fastest).
    pub heights: wgpu::Buffer,
    /// (normal x, y, z, height km) per texel: what the render pass samples.
    pub surface: wgpu::Buffer,
}

/// The two terrain passes, created once.
pub struct TerrainGenerator {
    heightmap_pipeline: ComputePassPipeline,
    normals_pipeline: ComputePassPipeline,
}

impl TerrainGenerator {
    /// The compute pipelines `new` creates, by pass name.
    pub const PIPELINES: [&'static str; 2] = ["terrain_heightmap", "terrain_normals"];

    /// The two pipelines on `context`'s device.
    pub fn new(context: &GpuContext) -> Result<TerrainGenerator, GpuError> {
        context.check()?;
        let device = &context.device;
        Ok(TerrainGenerator {
            heightmap_pipeline: ComputePassPipeline::main_of(
                device,
                "terrain_heightmap.wgsl",
                &[],
            )?,
            normals_pipeline: ComputePassPipeline::main_of(device, "terrain_normals.wgsl", &[])?,
        })
    }

    /// Generates the heightmap and surface table of `params`, reusing `previous`'s buffers when
    /// the size matches. Returns the surface and the two passes' times.
    pub fn generate(
        &self,
        context: &GpuContext,
        params: TerrainParamsGpu,
        previous: Option<TerrainSurface>,
    ) -> Result<(TerrainSurface, Vec<PassTiming>), GpuError> {
        context.check()?;
        let device = &context.device;
        let texels = (params.heightmap_size as u64).pow(2);
        let surface = match previous {
            Some(surface) if surface.params.heightmap_size == params.heightmap_size => {
                TerrainSurface { params, ..surface }
            }
            _ => {
                drop(previous);
                let side = params.heightmap_size;
                let create = |label: &str, bytes: u64, usage: wgpu::BufferUsages| {
                    let what = format!("the {label} buffer ({side} × {side} texels)");
                    crate::gpu::allocate_scoped(device, &what, bytes, || {
                        device.create_buffer(&wgpu::BufferDescriptor {
                            label: Some(label),
                            size: bytes,
                            usage,
                            mapped_at_creation: false,
                        })
                    })
                };
                TerrainSurface {
                    params,
                    params_buffer: create(
                        "terrain params",
                        std::mem::size_of::<TerrainParamsGpu>() as u64,
                        wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    )?,
                    heights: create(
                        "terrain heights",
                        texels * 4,
                        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                    )?,
                    surface: create(
                        "terrain surface",
                        texels * 16,
                        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                    )?,
                }
            }
        };
        context
            .queue
            .write_buffer(&surface.params_buffer, 0, bytemuck::bytes_of(&params));
        let texels = Extent::Invocations([params.heightmap_size, params.heightmap_size, 1]);
        let resources = [
            ("terrain", Resource::Buffer(&surface.params_buffer)),
            ("heights", Resource::Buffer(&surface.heights)),
            ("surface", Resource::Buffer(&surface.surface)),
        ];
        let mut profiler = Profiler::new(context, 2);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("terrain"),
        });
        for (label, pipeline) in [
            ("terrain_heightmap", &self.heightmap_pipeline),
            ("terrain_normals", &self.normals_pipeline),
        ] {
            let mut pass = profiler.compute_pass(&mut encoder, label);
            pipeline.dispatch(device, &mut pass, &resources, &[], texels)?;
            drop(pass);
            profiler.end_pass(context, &mut encoder)?;
        }
        let timings = profiler.submit_and_time(context, encoder)?;
        Ok((surface, timings))
    }
}

impl TerrainSurface {
    /// The heightmap (km), read back.
    pub fn read_heights(&self, context: &GpuContext) -> Result<Vec<f32>, GpuError> {
        readback::read_buffer(context, &self.heights)
    }

    /// The surface table, read back.
    pub fn read_surface(&self, context: &GpuContext) -> Result<Vec<[f32; 4]>, GpuError> {
        readback::read_buffer(context, &self.surface)
    }
}
