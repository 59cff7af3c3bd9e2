//! The GPU self-test: vertical optical depths of every constituent computed by a compute pass
//! (`shaders/column_optical_depth.wgsl`), for checking the GPU path end to end against closed
//! forms and the f64 reference.

use super::profiler::{PassTiming, Profiler};
use super::uniforms::{AtmosphereBuffers, AtmosphereGpu};
use super::{readback, GpuContext, GpuError};
use crate::atmosphere::Atmosphere;
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// WGSL: `ColumnParams` in `column_optical_depth.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ColumnParamsGpu {
    column_count: u32,
    intervals_per_layer: u32,
    _padding: [u32; 2],
}

/// Vertical optical depths from the GPU.
#[derive(Clone, Debug)]
pub struct ColumnOpticalDepths {
    /// `optical_depth[column][constituent][channel]` for the first four channels
    /// (dimensionless).
    pub optical_depth: Vec<Vec<[f32; 4]>>,
    /// The pass's time.
    pub timings: Vec<PassTiming>,
}

/// Computes on the GPU the optical depth of each constituent from the ground up to each altitude
/// of `tops_m` (metres), with `intervals_per_layer` Simpson intervals per layer segment.
pub fn column_optical_depths(
    context: &GpuContext,
    atmosphere: &Atmosphere,
    tops_m: &[f64],
    intervals_per_layer: u32,
) -> Result<ColumnOpticalDepths, GpuError> {
    let device = &context.device;
    let gpu_atmosphere = AtmosphereGpu::new(atmosphere, 0);
    let constituent_count = atmosphere.constituents.len().max(1);
    let module = super::shader::create_module(device, "column_optical_depth.wgsl")?;
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("column optical depth"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let atmosphere_buffers = AtmosphereBuffers::new(device, &gpu_atmosphere);
    let params = ColumnParamsGpu {
        column_count: tops_m.len() as u32,
        intervals_per_layer: intervals_per_layer.max(2) & !1,
        _padding: [0; 2],
    };
    let params_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("column params"),
        contents: bytemuck::bytes_of(&params),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let tops_km: Vec<f32> = tops_m
        .iter()
        .map(|&top| crate::units::km_from_m(top) as f32)
        .collect();
    let tops_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("column tops"),
        contents: bytemuck::cast_slice(&tops_km),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("column optical depths"),
        size: (tops_m.len() * constituent_count * 16) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let group0 = atmosphere_buffers.bind_group(device, &pipeline.get_bind_group_layout(0));
    let group1 = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("column"),
        layout: &pipeline.get_bind_group_layout(1),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: params_buffer.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: tops_buffer.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 2,
                resource: output.as_entire_binding(),
            },
        ],
    });
    let mut profiler = Profiler::new(context, 1);
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("column optical depth"),
    });
    {
        let mut pass = profiler.compute_pass(&mut encoder, "column_optical_depth");
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group0, &[]);
        pass.set_bind_group(1, &group1, &[]);
        pass.dispatch_workgroups((tops_m.len() as u32).div_ceil(64), 1, 1);
    }
    let timings = profiler.submit_and_time(context, encoder)?;
    let values: Vec<[f32; 4]> = readback::read_buffer(context, &output)?;
    let optical_depth = values
        .chunks(constituent_count)
        .map(|column| column[..atmosphere.constituents.len()].to_vec())
        .collect();
    Ok(ColumnOpticalDepths {
        optical_depth,
        timings,
    })
}
