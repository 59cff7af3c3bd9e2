//! The cloud layer: its parameters on the GPU (`CloudLayerGpu`, WGSL `CloudLayer` in
//! shaders/common/cloud_layer.wgsl), the noise volume its shapes are cut from (made once per
//! resolution by the cloud_noise pass), and the same noise and density on the CPU (`noise`) for
//! the tests and the reference. The march itself is a frame pass (shaders/render_clouds.wgsl,
//! run by `render::Renderer`). Lengths in kilometres on the GPU, metres in the scene file.

/// The same noise and density on the CPU.
pub mod noise;

use crate::gpu::pipeline::{ComputePassPipeline, Extent};
use crate::gpu::profiler::{PassTiming, Profiler};
use crate::gpu::reflect::Resource;
use crate::gpu::{GpuContext, GpuError};
use crate::scene::{CloudKind, Clouds};
use bytemuck::{Pod, Zeroable};

/// `CloudLayerGpu::kind` of cumulus heaps (WGSL `CLOUD_CUMULUS`).
pub const CLOUD_CUMULUS: u32 = 0;
/// `CloudLayerGpu::kind` of a homogeneous slab (WGSL `CLOUD_SLAB`).
pub const CLOUD_SLAB: u32 = 1;

/// The threshold coverage the density field is cut at (`CloudLayerGpu::coverage`, which the
/// weather map then moves per column) for the scene's coverage 0, 0.1, …, 1, linear between:
/// the shares of vertical columns with an optical depth over 0.1 that the CPU field
/// (`noise::CloudField`, default shape and weather) gives at thresholds 0.1, 0.2, …, 1.6,
/// inverted (tests/suite/clouds.rs prints them; docs/clouds.md, "Coverage"). With it, `coverage`
/// is the share of the sky the layer covers (the test holds it within 0.1). Above 1 the weather
/// map's clear fields close too.
pub const COVERAGE_CALIBRATION: [f64; 11] = [
    0.0, 0.161, 0.314, 0.429, 0.531, 0.628, 0.732, 0.838, 0.960, 1.123, 1.6,
];

/// The threshold coverage for a scene's `coverage` (0–1), from [`COVERAGE_CALIBRATION`].
pub fn threshold_coverage(coverage: f64) -> f64 {
    let position = coverage.clamp(0.0, 1.0) * 10.0;
    let index = (position.floor() as usize).min(9);
    let fraction = position - index as f64;
    COVERAGE_CALIBRATION[index] * (1.0 - fraction) + COVERAGE_CALIBRATION[index + 1] * fraction
}

/// The cloud layer on the GPU. WGSL: `CloudLayer` (shaders/common/cloud_layer.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CloudLayerGpu {
    /// Offset of the field (wind), km east and north.
    pub wind_offset_km: [f32; 2],
    /// Radius of the layer's base, km.
    pub bottom_radius_km: f32,
    /// Radius of its top, km.
    pub top_radius_km: f32,
    /// Extinction at full density, per km.
    pub extinction_per_km: f32,
    /// Scattering over extinction.
    pub single_scattering_albedo: f32,
    /// The threshold coverage the density is cut at, 0–1.6 ([`threshold_coverage`] of the
    /// scene's).
    pub coverage: f32,
    /// Side of a shape-noise tile, km.
    pub shape_scale_km: f32,
    /// Side of a detail-noise tile, km.
    pub detail_scale_km: f32,
    /// Erosion by the detail noise, 0–1.
    pub detail_strength: f32,
    /// Wavelength of the weather field, km.
    pub weather_scale_km: f32,
    /// Forward lobe's asymmetry.
    pub forward_g: f32,
    /// Backward lobe's asymmetry.
    pub backward_g: f32,
    /// Forward lobe's weight.
    pub forward_weight: f32,
    /// Reach of the march toward the sun, km.
    pub light_distance_km: f32,
    /// Reach of the view march, km.
    pub max_distance_km: f32,
    /// Samples of a view ray.
    pub march_steps: u32,
    /// Samples of a sun ray.
    pub light_steps: u32,
    /// Multiple-scattering octaves.
    pub octaves: u32,
    /// [`CLOUD_CUMULUS`] or [`CLOUD_SLAB`].
    pub kind: u32,
    /// 1: the sky's light scatters in the cloud.
    pub ambient: u32,
    /// Seed of the weather map's placement.
    pub seed: u32,
    /// Texels per side of the noise volume.
    pub noise_resolution: u32,
    /// The octaves' factor of the scattering, a.
    pub octave_scattering: f32,
    /// Their factor of the optical depth toward the sun, b.
    pub octave_extinction: f32,
    /// Their factor of the phase's asymmetry, c.
    pub octave_asymmetry: f32,
    /// Pixels per side of the block one view ray is marched for.
    pub march_scale: u32,
    /// Padding.
    pub _pad: u32,
}

impl CloudLayerGpu {
    /// The scene's cloud layer over a planet whose ground sphere has radius `bottom_radius_m`.
    pub fn new(clouds: &Clouds, bottom_radius_m: f64) -> CloudLayerGpu {
        let km = |m: f64| crate::units::km_from_m(m) as f32;
        CloudLayerGpu {
            wind_offset_km: clouds.wind_offset_m.map(km),
            // Radii in f64 first: a km-sized layer on a 6360 km planet keeps its thickness.
            bottom_radius_km: km(bottom_radius_m + clouds.bottom_m),
            top_radius_km: km(bottom_radius_m + clouds.top_m),
            extinction_per_km: crate::units::per_km_from_per_m(clouds.extinction_per_m) as f32,
            single_scattering_albedo: clouds.single_scattering_albedo as f32,
            coverage: threshold_coverage(clouds.coverage) as f32,
            shape_scale_km: km(clouds.shape_scale_m),
            detail_scale_km: km(clouds.detail_scale_m),
            detail_strength: clouds.detail_strength as f32,
            weather_scale_km: km(clouds.weather_scale_m),
            forward_g: clouds.forward_g as f32,
            backward_g: clouds.backward_g as f32,
            forward_weight: clouds.forward_weight as f32,
            light_distance_km: km(clouds.light_distance_m),
            max_distance_km: km(clouds.max_distance_m),
            march_steps: clouds.march_steps,
            light_steps: clouds.light_steps,
            octaves: clouds.octaves,
            kind: match clouds.kind {
                CloudKind::Cumulus => CLOUD_CUMULUS,
                CloudKind::Slab => CLOUD_SLAB,
            },
            ambient: clouds.ambient as u32,
            seed: clouds.seed,
            noise_resolution: clouds.noise_resolution,
            octave_scattering: clouds.octave_scattering as f32,
            octave_extinction: clouds.octave_extinction as f32,
            octave_asymmetry: clouds.octave_asymmetry as f32,
            march_scale: clouds.march_scale,
            _pad: 0,
        }
    }
}

/// Henyey–Greenstein phase (per steradian) of asymmetry `g` at scattering-angle cosine `nu`.
pub fn henyey_greenstein(g: f64, nu: f64) -> f64 {
    let base = (1.0 + g * g - 2.0 * g * nu).max(1e-12);
    (1.0 - g * g) / (4.0 * std::f64::consts::PI * base * base.sqrt())
}

/// The cloud's two-lobe phase function with both asymmetries scaled by `scale` (WGSL
/// `cloud_phase`), per steradian.
pub fn cloud_phase(clouds: &Clouds, scale: f64, nu: f64) -> f64 {
    let w = clouds.forward_weight;
    w * henyey_greenstein(scale * clouds.forward_g, nu)
        + (1.0 - w) * henyey_greenstein(scale * clouds.backward_g, nu)
}

/// Member offsets of [`CloudLayerGpu`], for the layout test against naga.
pub fn mirrored_layout() -> (&'static str, usize, Vec<(&'static str, usize)>) {
    use std::mem::{offset_of, size_of};
    macro_rules! members {
        ($($name:ident => $wgsl:literal),* $(,)?) => {
            vec![$(($wgsl, offset_of!(CloudLayerGpu, $name))),*]
        };
    }
    (
        "CloudLayer",
        size_of::<CloudLayerGpu>(),
        members![
            wind_offset_km => "wind_offset_km",
            bottom_radius_km => "bottom_radius_km",
            top_radius_km => "top_radius_km",
            extinction_per_km => "extinction_per_km",
            single_scattering_albedo => "single_scattering_albedo",
            coverage => "coverage",
            shape_scale_km => "shape_scale_km",
            detail_scale_km => "detail_scale_km",
            detail_strength => "detail_strength",
            weather_scale_km => "weather_scale_km",
            forward_g => "forward_g",
            backward_g => "backward_g",
            forward_weight => "forward_weight",
            light_distance_km => "light_distance_km",
            max_distance_km => "max_distance_km",
            march_steps => "march_steps",
            light_steps => "light_steps",
            octaves => "octaves",
            kind => "kind",
            ambient => "ambient",
            seed => "seed",
            noise_resolution => "noise_resolution",
            octave_scattering => "octave_scattering",
            octave_extinction => "octave_extinction",
            octave_asymmetry => "octave_asymmetry",
            march_scale => "march_scale",
        ],
    )
}

/// The noise on the device: the shape and detail volume, an rgba8unorm 3D texture of
/// `resolution`³ texels, and the weather map, rgba8unorm of [`noise::WEATHER_MAP_SIZE`]².
pub struct CloudNoise {
    /// Texels per side of the volume.
    pub resolution: u32,
    /// The volume (COPY_SRC, for the tests' readback).
    pub texture: wgpu::Texture,
    /// Its view, as the march samples it.
    pub view: wgpu::TextureView,
    /// The weather map (COPY_SRC).
    pub weather: wgpu::Texture,
    /// Its view.
    pub weather_view: wgpu::TextureView,
}

/// Texture bytes of a noise volume of `resolution`³ texels (rgba8unorm).
pub fn noise_volume_bytes(resolution: u32) -> u64 {
    (resolution as u64).pow(3) * 4
}

/// Texture bytes of the weather map (rgba8unorm).
pub fn weather_map_bytes() -> u64 {
    (noise::WEATHER_MAP_SIZE as u64).pow(2) * 4
}

fn noise_texture(
    device: &wgpu::Device,
    label: &str,
    side: u32,
    dimension: wgpu::TextureDimension,
) -> Result<wgpu::Texture, GpuError> {
    let depth = if dimension == wgpu::TextureDimension::D3 {
        side
    } else {
        1
    };
    let what = format!("the {label} ({side}² × {depth} texels)");
    let bytes = (side as u64).pow(2) * depth as u64 * 4;
    crate::gpu::allocate_scoped(device, &what, bytes, || {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: side,
                height: side,
                depth_or_array_layers: depth,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    })
}

impl CloudNoise {
    /// Makes the volume of `resolution`³ texels and the weather map with the cloud_noise and
    /// cloud_weather passes; returns them and the passes' times.
    pub fn generate(
        context: &GpuContext,
        resolution: u32,
    ) -> Result<(CloudNoise, Vec<PassTiming>), GpuError> {
        context.check()?;
        let device = &context.device;
        let noise_pipeline = ComputePassPipeline::main_of(device, "cloud_noise.wgsl", &[])?;
        let weather_pipeline = ComputePassPipeline::main_of(device, "cloud_weather.wgsl", &[])?;
        let texture = noise_texture(
            device,
            "cloud noise volume",
            resolution,
            wgpu::TextureDimension::D3,
        )?;
        let weather = noise_texture(
            device,
            "cloud weather map",
            noise::WEATHER_MAP_SIZE,
            wgpu::TextureDimension::D2,
        )?;
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let weather_view = weather.create_view(&wgpu::TextureViewDescriptor::default());
        let mut profiler = Profiler::new(context, 2);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("cloud noise"),
        });
        let side = noise::WEATHER_MAP_SIZE;
        for (label, pipeline, resources, extent) in [
            (
                "cloud_noise",
                &noise_pipeline,
                [("cloud_noise_volume", Resource::Texture(&view))],
                [resolution; 3],
            ),
            (
                "cloud_weather",
                &weather_pipeline,
                [("cloud_weather_texture", Resource::Texture(&weather_view))],
                [side, side, 1],
            ),
        ] {
            let mut pass = profiler.compute_pass(&mut encoder, label);
            pipeline.dispatch(
                device,
                &mut pass,
                &resources,
                &[],
                Extent::Invocations(extent),
            )?;
            drop(pass);
            profiler.end_pass(context, &mut encoder)?;
        }
        let timings = profiler.submit_and_time(context, encoder)?;
        Ok((
            CloudNoise {
                resolution,
                texture,
                view,
                weather,
                weather_view,
            },
            timings,
        ))
    }

    /// The volume read back, x fastest, then y, then z.
    pub fn read(&self, context: &GpuContext) -> Result<Vec<[u8; 4]>, GpuError> {
        crate::gpu::readback::read_rgba8_texture(context, &self.texture)
    }

    /// The weather map's red channel read back, x fastest.
    pub fn read_weather(&self, context: &GpuContext) -> Result<Vec<u8>, GpuError> {
        Ok(
            crate::gpu::readback::read_rgba8_texture(context, &self.weather)?
                .into_iter()
                .map(|texel| texel[0])
                .collect(),
        )
    }
}

/// A repeating trilinear sampler for the noise volume.
pub fn noise_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("cloud noise"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        address_mode_w: wgpu::AddressMode::Repeat,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        ..Default::default()
    })
}
