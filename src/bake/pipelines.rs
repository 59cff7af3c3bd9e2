//! The bake's compute pipelines, created once, and the bind groups of each pass: group 0 the
//! atmosphere, group 1 the layout uniform, group 2 the six read-only tables (a placeholder in
//! the slot of a table the pass writes), group 3 the pass's outputs. The f16 packing pass has
//! a group of its own (source and copy) and is built only by a bake that stores a table as f16.

use super::LutBuffers;
use crate::gpu::profiler::Profiler;
use crate::gpu::uniforms::AtmosphereBuffers;
use crate::gpu::{compute_pipeline, storage_entry, GpuContext, GpuError, TablePassLayouts};

/// The bake passes, each one WGSL file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    Transmittance,
    DirectIrradiance,
    SingleScattering,
    ScatteringDensity,
    IndirectIrradiance,
    MultipleScattering,
    MultipleScatteringTransfer,
}

impl Pass {
    pub const ALL: [Pass; 7] = [
        Pass::Transmittance,
        Pass::DirectIrradiance,
        Pass::SingleScattering,
        Pass::ScatteringDensity,
        Pass::IndirectIrradiance,
        Pass::MultipleScattering,
        Pass::MultipleScatteringTransfer,
    ];

    /// The pass's name in reports and plans, and its shader file.
    pub fn name(&self) -> &'static str {
        match self {
            Pass::Transmittance => "transmittance",
            Pass::DirectIrradiance => "direct_irradiance",
            Pass::SingleScattering => "single_scattering",
            Pass::ScatteringDensity => "scattering_density",
            Pass::IndirectIrradiance => "indirect_irradiance",
            Pass::MultipleScattering => "multiple_scattering",
            Pass::MultipleScatteringTransfer => "multiple_scattering_transfer",
        }
    }

    fn output_count(&self) -> u32 {
        match self {
            Pass::Transmittance | Pass::DirectIrradiance | Pass::ScatteringDensity | Pass::MultipleScatteringTransfer => 1,
            Pass::IndirectIrradiance | Pass::MultipleScattering => 2,
            Pass::SingleScattering => 3,
        }
    }
}

pub struct BakePipelines {
    atmosphere_layout: wgpu::BindGroupLayout,
    lut_layout: wgpu::BindGroupLayout,
    tables_layout: wgpu::BindGroupLayout,
    output_layouts: Vec<wgpu::BindGroupLayout>,
    pipelines: Vec<(Pass, wgpu::ComputePipeline)>,
    placeholder: wgpu::Buffer,
    /// `pack_f16.wgsl` and its bind group layout, once a bake needs it.
    pack: Option<(wgpu::BindGroupLayout, wgpu::ComputePipeline)>,
}

/// Invocations per workgroup of `pack_f16.wgsl`.
const PACK_WORKGROUP: u64 = 256;
/// Most workgroups along one dispatch dimension (WebGPU's default limit).
const MAX_GROUPS_PER_DIMENSION: u64 = 65535;

/// The 2D dispatch of `pack_f16.wgsl` over `texels` texels: rows of at most 65535 workgroups.
pub fn pack_f16_groups(texels: u64) -> (u32, u32) {
    let groups = texels.div_ceil(PACK_WORKGROUP).max(1);
    let columns = groups.min(MAX_GROUPS_PER_DIMENSION);
    (columns as u32, groups.div_ceil(columns) as u32)
}

impl BakePipelines {
    pub fn new(device: &wgpu::Device) -> Result<BakePipelines, GpuError> {
        let layout = |label: &str, entries: &[wgpu::BindGroupLayoutEntry]| device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(label), entries });
        let TablePassLayouts { atmosphere: atmosphere_layout, lut: lut_layout, tables: tables_layout } = TablePassLayouts::new(device);
        let output_layouts: Vec<wgpu::BindGroupLayout> = (1..=3).map(|count| layout("outputs", &(0..count).map(|binding| storage_entry(binding, false)).collect::<Vec<_>>())).collect();
        let mut pipelines = Vec::new();
        for pass in Pass::ALL {
            let layouts = [&atmosphere_layout, &lut_layout, &tables_layout, &output_layouts[pass.output_count() as usize - 1]];
            pipelines.push((pass, compute_pipeline(device, &format!("{}.wgsl", pass.name()), &layouts)?));
        }
        let placeholder = device.create_buffer(&wgpu::BufferDescriptor { label: Some("placeholder table"), size: 16, usage: wgpu::BufferUsages::STORAGE, mapped_at_creation: false });
        Ok(BakePipelines { atmosphere_layout, lut_layout, tables_layout, output_layouts, pipelines, placeholder, pack: None })
    }

    /// Builds the f16 packing pipeline unless it exists; true when it was built now.
    pub fn ensure_pack(&mut self, device: &wgpu::Device) -> Result<bool, GpuError> {
        if self.pack.is_some() {
            return Ok(false);
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("pack f16"), entries: &[storage_entry(0, true), storage_entry(1, false)] });
        let pipeline = compute_pipeline(device, "pack_f16.wgsl", &[&layout])?;
        self.pack = Some((layout, pipeline));
        Ok(true)
    }

    /// Records the f16 copy of `table` (f32 texels) into `half` as one timed pass.
    pub fn record_pack(&self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder, profiler: &mut Profiler, table: &wgpu::Buffer, half: &wgpu::Buffer) {
        let (layout, pipeline) = self.pack.as_ref().expect("ensure_pack() runs before a pack step");
        let group = crate::gpu::buffer_bind_group(device, "pack f16", layout, &[table, half]);
        let (columns, rows) = pack_f16_groups(table.size() / 16);
        let mut compute = profiler.compute_pass(encoder, "pack_f16");
        compute.set_pipeline(pipeline);
        compute.set_bind_group(0, &group, &[]);
        compute.dispatch_workgroups(columns, rows, 1);
    }

    pub fn count(&self) -> usize {
        self.pipelines.len()
    }

    /// Records `pass` into `encoder` as one timed compute pass of `groups` workgroups.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        context: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        profiler: &mut Profiler,
        pass: Pass,
        groups: (u32, u32, u32),
        atmosphere: &AtmosphereBuffers,
        layout_buffer: &wgpu::Buffer,
        buffers: &LutBuffers,
    ) {
        let device = &context.device;
        let outputs: Vec<&wgpu::Buffer> = match pass {
            Pass::Transmittance => vec![&buffers.transmittance],
            Pass::DirectIrradiance => vec![&buffers.delta_irradiance],
            Pass::SingleScattering => vec![&buffers.single_a, &buffers.single_b, &buffers.scattering],
            Pass::ScatteringDensity => vec![&buffers.density],
            Pass::IndirectIrradiance => vec![&buffers.delta_irradiance, &buffers.irradiance],
            Pass::MultipleScattering => vec![&buffers.delta_multiple, &buffers.multiple],
            Pass::MultipleScatteringTransfer => vec![&buffers.transfer],
        };
        let inputs = [&buffers.transmittance, &buffers.delta_irradiance, &buffers.single_a, &buffers.single_b, &buffers.delta_multiple, &buffers.density];
        let table_entries: Vec<wgpu::BindGroupEntry> = inputs
            .iter()
            .enumerate()
            .map(|(binding, buffer)| {
                let written = outputs.iter().any(|output| output == buffer);
                wgpu::BindGroupEntry { binding: binding as u32, resource: if written { self.placeholder.as_entire_binding() } else { buffer.as_entire_binding() } }
            })
            .collect();
        let tables = device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("tables"), layout: &self.tables_layout, entries: &table_entries });
        let output_entries: Vec<wgpu::BindGroupEntry> = outputs.iter().enumerate().map(|(binding, buffer)| wgpu::BindGroupEntry { binding: binding as u32, resource: buffer.as_entire_binding() }).collect();
        let output_group = device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("outputs"), layout: &self.output_layouts[outputs.len() - 1], entries: &output_entries });
        let atmosphere_group = atmosphere.bind_group(device, &self.atmosphere_layout);
        let lut_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lut layout"),
            layout: &self.lut_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: layout_buffer.as_entire_binding() }],
        });
        let pipeline = &self.pipelines.iter().find(|(candidate, _)| *candidate == pass).expect("every pass has a pipeline").1;
        let mut compute = profiler.compute_pass(encoder, pass.name());
        compute.set_pipeline(pipeline);
        compute.set_bind_group(0, &atmosphere_group, &[]);
        compute.set_bind_group(1, &lut_group, &[]);
        compute.set_bind_group(2, &tables, &[]);
        compute.set_bind_group(3, &output_group, &[]);
        compute.dispatch_workgroups(groups.0, groups.1, groups.2);
    }
}
