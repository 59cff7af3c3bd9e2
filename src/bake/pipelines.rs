//! The bake's compute pipelines, each created the first time a bake needs it, and the bind
//! groups of each pass: group 0 the atmosphere, group 1 the step's layout (a dynamic offset
//! into the bake's layout buffer), group 2 the tables the pass samples (a placeholder in the
//! slot of a table it writes or does not read), group 3 the pass's outputs. The publish pass has
//! a group of its own (source and published texture).

use crate::gpu::profiler::Profiler;
use crate::gpu::uniforms::AtmosphereBuffers;
use crate::gpu::{self, GpuError, TablePassLayouts};
use crate::scene::Precision;

/// The bake passes, each one WGSL file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    Transmittance,
    SingleScattering,
    IncidentRadiance,
    ScatteringDensity,
    IndirectIrradiance,
    MultipleScattering,
    MultipleScatteringTransfer,
    GeometricTail,
}

/// The label of the publish pass, which copies a final table into its published texture.
pub const PUBLISH_PASS: &str = "publish";

/// One binding of a pass's own group (group 3, in binding order): what it writes, and a texture
/// it reads that is no table of group 2 (a texture rather than a storage buffer: lavapipe reads a
/// storage buffer lane by lane, and the density pass's reads of the incident field from one took
/// most of its time, docs/bench/speed/incident-texture.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Output {
    Texture2d,
    Texture3d,
    Buffer,
    ReadTexture2d,
    ReadTexture3d,
}

impl Pass {
    /// The pass's name in reports and plans, and its shader file.
    pub fn name(&self) -> &'static str {
        match self {
            Pass::Transmittance => "transmittance",
            Pass::SingleScattering => "single_scattering",
            Pass::IncidentRadiance => "incident_radiance",
            Pass::ScatteringDensity => "scattering_density",
            Pass::IndirectIrradiance => "indirect_irradiance",
            Pass::MultipleScattering => "multiple_scattering",
            Pass::MultipleScatteringTransfer => "multiple_scattering_transfer",
            Pass::GeometricTail => "geometric_tail",
        }
    }

    fn outputs(&self) -> &'static [Output] {
        match self {
            Pass::Transmittance => &[Output::Texture2d],
            Pass::SingleScattering => &[Output::Texture3d, Output::Texture3d],
            Pass::IncidentRadiance => &[Output::Texture3d],
            Pass::ScatteringDensity => &[Output::Texture3d, Output::ReadTexture3d],
            Pass::IndirectIrradiance => &[Output::Texture2d, Output::Buffer],
            Pass::MultipleScattering => &[Output::Texture3d, Output::Buffer, Output::Buffer],
            Pass::MultipleScatteringTransfer => &[Output::Buffer],
            Pass::GeometricTail => &[
                Output::ReadTexture3d,
                Output::ReadTexture2d,
                Output::Buffer,
                Output::Buffer,
            ],
        }
    }
}

/// What a pass reads and writes: the tables of group 2 (None: the placeholder) and its own group
/// 3 (its textures, then its buffers, in binding order: `textures_out` are those it writes and,
/// for the density pass, the incident field it reads).
#[derive(Clone, Default)]
pub struct PassBindings<'a> {
    pub transmittance: Option<&'a wgpu::TextureView>,
    pub delta_irradiance: Option<&'a wgpu::TextureView>,
    pub single_a: Option<&'a wgpu::TextureView>,
    pub single_b: Option<&'a wgpu::TextureView>,
    pub delta_multiple: Option<&'a wgpu::TextureView>,
    pub density: Option<&'a wgpu::TextureView>,
    pub textures_out: Vec<&'a wgpu::TextureView>,
    pub buffers: Vec<&'a wgpu::Buffer>,
}

impl<'a> PassBindings<'a> {
    /// A pass that reads no table and writes `textures`.
    pub fn writing(textures: &[&'a wgpu::TextureView]) -> PassBindings<'a> {
        PassBindings {
            textures_out: textures.to_vec(),
            ..Default::default()
        }
    }
}

/// Where a published table comes from.
pub enum PublishSource<'a> {
    Texture2d(&'a wgpu::TextureView),
    /// A 3D texture, and with Mie in alpha the texture whose first channel becomes alpha.
    Texture3d {
        texture: &'a wgpu::TextureView,
        alpha: Option<&'a wgpu::TextureView>,
    },
    /// A buffer the orders accumulated in (2D or 3D as the published table).
    Buffer(&'a wgpu::Buffer),
}

/// WGSL: `PublishParams` in `publish.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct PublishParamsGpu {
    size: [u32; 3],
    from_buffer: u32,
    second_alpha: u32,
    first_slice: u32,
    _padding: [u32; 2],
}

pub struct BakePipelines {
    atmosphere_layout: wgpu::BindGroupLayout,
    lut_layout: wgpu::BindGroupLayout,
    tables_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    passes: Vec<(Pass, wgpu::BindGroupLayout, wgpu::ComputePipeline)>,
    /// The publish pipelines made so far: (3D, precision) → layout and pipeline.
    publish: Vec<(
        (bool, Precision),
        wgpu::BindGroupLayout,
        wgpu::ComputePipeline,
    )>,
    placeholder_2d: wgpu::TextureView,
    placeholder_3d: wgpu::TextureView,
    placeholder_buffer: wgpu::Buffer,
    /// The extinction module the transmittance pass is composed with
    /// (`specialise::extinction_module` of the atmosphere being baked; empty: the general
    /// form of `shaders/common/extinction_of_atmosphere.wgsl`).
    extinction_module: String,
    /// The scattering module the single-scattering pass is composed with
    /// (`specialise::scattering_module`; empty: the general form of
    /// `shaders/common/scattering_of_atmosphere.wgsl`).
    scattering_module: String,
    /// Whether the single-scattering pass is compiled with its phase ratios' loop
    /// (`AtmosphereGpu::has_phase_ratios` of the atmosphere being baked).
    phase_ratios: bool,
    /// How the single- and multiple-scattering passes cover a ν·μs row of the table being baked.
    row_split: RowSplit,
    /// Whether both scattering passes integrate by the exponential Simpson's rule
    /// (`BakeSettings::exponential_quadrature_for`).
    exponential_quadrature: bool,
}

/// How the single- and multiple-scattering passes cover one ν·μs row of the scattering table (the
/// texels of one view ray): workgroups of [`SCATTERING_INVOCATIONS`] invocations, each adding up
/// `texels_per_invocation` texels (`TEXELS_PER_INVOCATION` of the generated
/// `common/scattering_variant.wgsl`, 1 to 4) over the ray's samples, which it evaluates once for
/// all of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowSplit {
    /// Workgroups per row.
    pub workgroups: u32,
    /// Texels per invocation.
    pub texels_per_invocation: u32,
}

/// Invocations of a single- or multiple-scattering workgroup (`INVOCATIONS` of the generated
/// `common/scattering_variant.wgsl`).
pub const SCATTERING_INVOCATIONS: u32 = 64;

/// The most texels an invocation of those passes adds up: more measured slower on lavapipe
/// (eight over 32 invocations, sixteen over 16: docs/bench/speed/scattering-passes.md).
pub const MAX_TEXELS_PER_INVOCATION: u32 = 4;

impl RowSplit {
    /// The fewest workgroups of at most four texels an invocation that cover `row` texels, with
    /// the texels per invocation then as few as cover it: 256 → 1 × 4, 128 → 1 × 2, 512 → 2 × 4,
    /// 320 → 2 × 3.
    pub fn of_row(row: u32) -> RowSplit {
        let workgroups = row
            .div_ceil(SCATTERING_INVOCATIONS * MAX_TEXELS_PER_INVOCATION)
            .max(1);
        RowSplit {
            workgroups,
            texels_per_invocation: row
                .div_ceil(SCATTERING_INVOCATIONS * workgroups)
                .clamp(1, MAX_TEXELS_PER_INVOCATION),
        }
    }
}

impl BakePipelines {
    pub fn new(device: &wgpu::Device) -> BakePipelines {
        let TablePassLayouts {
            atmosphere: atmosphere_layout,
            tables: tables_layout,
            ..
        } = TablePassLayouts::new(device);
        // The bake binds each step's layout at its offset in one buffer.
        let lut_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("bake layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<
                        crate::gpu::uniforms::LutLayoutGpu,
                    >() as u64),
                },
                count: None,
            }],
        });
        let placeholder_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("placeholder buffer"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        BakePipelines {
            atmosphere_layout,
            lut_layout,
            tables_layout,
            sampler: gpu::table_sampler(device),
            passes: Vec::new(),
            publish: Vec::new(),
            placeholder_2d: gpu::placeholder_texture(device, wgpu::TextureDimension::D2),
            placeholder_3d: gpu::placeholder_texture(device, wgpu::TextureDimension::D3),
            placeholder_buffer,
            extinction_module: String::new(),
            scattering_module: String::new(),
            phase_ratios: false,
            row_split: RowSplit::of_row(256),
            exponential_quadrature: false,
        }
    }

    /// Compiles the single-scattering pass with the phase ratios of its constituents whose phase
    /// is not their table's, or without (`WITH_PHASE_RATIOS`), and both scattering
    /// passes for rows of `row` texels ([`RowSplit::of_row`]) and with the exponential
    /// Simpson's rule or Simpson's (`EXPONENTIAL_QUADRATURE`); a pipeline is made again when
    /// what it was compiled for changed.
    pub fn set_scattering_variant(
        &mut self,
        phase_ratios: bool,
        row: u32,
        exponential_quadrature: bool,
    ) {
        let row_split = RowSplit::of_row(row);
        if row_split != self.row_split || exponential_quadrature != self.exponential_quadrature {
            self.exponential_quadrature = exponential_quadrature;
            self.passes.retain(|(pass, _, _)| {
                !matches!(pass, Pass::SingleScattering | Pass::MultipleScattering)
            });
            self.row_split = row_split;
        }
        if phase_ratios != self.phase_ratios {
            self.passes
                .retain(|(pass, _, _)| *pass != Pass::SingleScattering);
            self.phase_ratios = phase_ratios;
        }
    }

    /// How the scattering passes compiled now cover a row.
    pub fn row_split(&self) -> RowSplit {
        self.row_split
    }

    /// Composes the transmittance pass with `extinction` and the single-scattering pass with
    /// `scattering` from now on (`specialise::extinction_module` and
    /// `specialise::scattering_module`; empty: the general files); a pipeline is made again when
    /// its text changed.
    pub fn set_atmosphere_modules(&mut self, extinction: String, scattering: String) {
        if extinction != self.extinction_module {
            self.passes
                .retain(|(pass, _, _)| *pass != Pass::Transmittance);
            self.extinction_module = extinction;
        }
        if scattering != self.scattering_module {
            self.passes
                .retain(|(pass, _, _)| *pass != Pass::SingleScattering);
            self.scattering_module = scattering;
        }
    }

    /// Number of pipelines created so far.
    pub fn count(&self) -> usize {
        self.passes.len() + self.publish.len()
    }

    fn pass_pipeline(&mut self, device: &wgpu::Device, pass: Pass) -> Result<usize, GpuError> {
        if let Some(index) = self
            .passes
            .iter()
            .position(|(candidate, _, _)| *candidate == pass)
        {
            return Ok(index);
        }
        let entries: Vec<wgpu::BindGroupLayoutEntry> = pass
            .outputs()
            .iter()
            .enumerate()
            .map(|(binding, output)| match output {
                Output::Texture2d => gpu::storage_texture_entry(
                    binding as u32,
                    wgpu::TextureFormat::Rgba32Float,
                    wgpu::TextureViewDimension::D2,
                ),
                Output::Texture3d => gpu::storage_texture_entry(
                    binding as u32,
                    wgpu::TextureFormat::Rgba32Float,
                    wgpu::TextureViewDimension::D3,
                ),
                Output::Buffer => gpu::storage_entry(binding as u32, false),
                Output::ReadTexture2d => {
                    gpu::loaded_texture_entry(binding as u32, wgpu::TextureViewDimension::D2)
                }
                Output::ReadTexture3d => {
                    gpu::loaded_texture_entry(binding as u32, wgpu::TextureViewDimension::D3)
                }
            })
            .collect();
        let outputs = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(pass.name()),
            entries: &entries,
        });
        let layouts = [
            &self.atmosphere_layout,
            &self.lut_layout,
            &self.tables_layout,
            &outputs,
        ];
        let name = format!("{}.wgsl", pass.name());
        let variant = super::specialise::scattering_variant_module(
            self.row_split.texels_per_invocation,
            self.phase_ratios,
            self.exponential_quadrature,
        );
        let mut generated: Vec<(&str, &str)> = Vec::new();
        if pass == Pass::Transmittance && !self.extinction_module.is_empty() {
            generated.push((
                super::specialise::EXTINCTION_FILE,
                self.extinction_module.as_str(),
            ));
        }
        if pass == Pass::SingleScattering && !self.scattering_module.is_empty() {
            generated.push((
                super::specialise::SCATTERING_FILE,
                self.scattering_module.as_str(),
            ));
        }
        if matches!(pass, Pass::SingleScattering | Pass::MultipleScattering) {
            generated.push((super::specialise::SCATTERING_VARIANT_FILE, variant.as_str()));
        }
        let pipeline = gpu::compute_pipeline_composed(
            device,
            &name,
            "main",
            &layouts,
            &[],
            gpu::shader::Composition::for_device(device),
            &generated,
        )?;
        self.passes.push((pass, outputs, pipeline));
        Ok(self.passes.len() - 1)
    }

    /// Records `pass` into `encoder` as one compute pass of `groups` workgroups, timed by
    /// `profiler` when given; the step's layout is at `layout_offset` in `layout_buffer`.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        profiler: Option<&mut Profiler>,
        pass: Pass,
        groups: (u32, u32, u32),
        atmosphere: &AtmosphereBuffers,
        layout_buffer: &wgpu::Buffer,
        layout_offset: u32,
        bindings: &PassBindings,
    ) -> Result<(), GpuError> {
        let index = self.pass_pipeline(device, pass)?;
        let (_, outputs_layout, pipeline) = &self.passes[index];
        fn texture<'t>(
            view: Option<&'t wgpu::TextureView>,
            placeholder: &'t wgpu::TextureView,
        ) -> wgpu::BindingResource<'t> {
            wgpu::BindingResource::TextureView(view.unwrap_or(placeholder))
        }
        let table_entries = [
            texture(bindings.transmittance, &self.placeholder_2d),
            texture(bindings.delta_irradiance, &self.placeholder_2d),
            texture(bindings.single_a, &self.placeholder_3d),
            texture(bindings.single_b, &self.placeholder_3d),
            texture(bindings.delta_multiple, &self.placeholder_3d),
            texture(bindings.density, &self.placeholder_3d),
            wgpu::BindingResource::Sampler(&self.sampler),
        ];
        let entries: Vec<wgpu::BindGroupEntry> = table_entries
            .into_iter()
            .enumerate()
            .map(|(binding, resource)| wgpu::BindGroupEntry {
                binding: binding as u32,
                resource,
            })
            .collect();
        let tables = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tables"),
            layout: &self.tables_layout,
            entries: &entries,
        });
        let output_resources: Vec<wgpu::BindingResource> = bindings
            .textures_out
            .iter()
            .map(|view| wgpu::BindingResource::TextureView(view))
            .chain(
                bindings
                    .buffers
                    .iter()
                    .map(|buffer| buffer.as_entire_binding()),
            )
            .collect();
        assert_eq!(
            output_resources.len(),
            pass.outputs().len(),
            "{}: the outputs its shader declares",
            pass.name()
        );
        let output_entries: Vec<wgpu::BindGroupEntry> = output_resources
            .into_iter()
            .enumerate()
            .map(|(binding, resource)| wgpu::BindGroupEntry {
                binding: binding as u32,
                resource,
            })
            .collect();
        let outputs = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("outputs"),
            layout: outputs_layout,
            entries: &output_entries,
        });
        let atmosphere_group = atmosphere.bind_group(device, &self.atmosphere_layout);
        let lut_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("bake layout"),
            layout: &self.lut_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: layout_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<
                        crate::gpu::uniforms::LutLayoutGpu,
                    >() as u64),
                }),
            }],
        });
        let mut compute = begin_pass(encoder, profiler, pass.name());
        compute.set_pipeline(pipeline);
        compute.set_bind_group(0, &atmosphere_group, &[]);
        compute.set_bind_group(1, &lut_group, &[layout_offset]);
        compute.set_bind_group(2, &tables, &[]);
        compute.set_bind_group(3, &outputs, &[]);
        compute.dispatch_workgroups(groups.0, groups.1, groups.2);
        Ok(())
    }

    fn publish_pipeline(
        &mut self,
        device: &wgpu::Device,
        three_d: bool,
        precision: Precision,
    ) -> Result<usize, GpuError> {
        if let Some(index) = self
            .publish
            .iter()
            .position(|(key, _, _)| *key == (three_d, precision))
        {
            return Ok(index);
        }
        let format = super::tables::format_of(precision);
        let mut entries = vec![gpu::uniform_entry(0), gpu::storage_entry(4, true)];
        if three_d {
            entries.push(gpu::loaded_texture_entry(2, wgpu::TextureViewDimension::D3));
            entries.push(gpu::loaded_texture_entry(3, wgpu::TextureViewDimension::D3));
            entries.push(gpu::storage_texture_entry(
                6,
                format,
                wgpu::TextureViewDimension::D3,
            ));
        } else {
            entries.push(gpu::loaded_texture_entry(1, wgpu::TextureViewDimension::D2));
            entries.push(gpu::storage_texture_entry(
                5,
                format,
                wgpu::TextureViewDimension::D2,
            ));
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(PUBLISH_PASS),
            entries: &entries,
        });
        let composition = crate::gpu::shader::Composition {
            published: precision,
            ..crate::gpu::shader::Composition::for_device(device)
        };
        let entry_point = if three_d { "publish_3d" } else { "publish_2d" };
        let pipeline = gpu::compute_pipeline_composed(
            device,
            "publish.wgsl",
            entry_point,
            &[&layout],
            &[],
            composition,
            &[],
        )?;
        self.publish.push(((three_d, precision), layout, pipeline));
        Ok(self.publish.len() - 1)
    }

    /// Records the copy of `source` into the published texture `target` (`extent` texels from
    /// z slice `first_slice`, stored at `precision`) as one pass named `publish`.
    #[allow(clippy::too_many_arguments)]
    pub fn record_publish(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        profiler: Option<&mut Profiler>,
        source: &PublishSource,
        target: &wgpu::TextureView,
        extent: [u32; 3],
        first_slice: u32,
        three_d: bool,
        precision: Precision,
    ) -> Result<(), GpuError> {
        let index = self.publish_pipeline(device, three_d, precision)?;
        let (_, layout, pipeline) = &self.publish[index];
        let (from_buffer, second_alpha) = match source {
            PublishSource::Buffer(_) => (1, 0),
            PublishSource::Texture3d { alpha: Some(_), .. } => (0, 1),
            _ => (0, 0),
        };
        use wgpu::util::DeviceExt;
        let params = PublishParamsGpu {
            size: extent,
            from_buffer,
            second_alpha,
            first_slice,
            _padding: [0; 2],
        };
        let params_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("publish params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let source_buffer = match source {
            PublishSource::Buffer(buffer) => buffer,
            _ => &self.placeholder_buffer,
        };
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: params_buffer.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 4,
                resource: source_buffer.as_entire_binding(),
            },
        ];
        if three_d {
            let (texture, alpha) = match source {
                PublishSource::Texture3d { texture, alpha } => {
                    (*texture, alpha.unwrap_or(&self.placeholder_3d))
                }
                _ => (&self.placeholder_3d, &self.placeholder_3d),
            };
            entries.push(wgpu::BindGroupEntry {
                binding: 2,
                resource: wgpu::BindingResource::TextureView(texture),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::TextureView(alpha),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: 6,
                resource: wgpu::BindingResource::TextureView(target),
            });
        } else {
            let texture = match source {
                PublishSource::Texture2d(texture) => *texture,
                _ => &self.placeholder_2d,
            };
            entries.push(wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(texture),
            });
            entries.push(wgpu::BindGroupEntry {
                binding: 5,
                resource: wgpu::BindingResource::TextureView(target),
            });
        }
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(PUBLISH_PASS),
            layout,
            entries: &entries,
        });
        let mut compute = begin_pass(encoder, profiler, PUBLISH_PASS);
        compute.set_pipeline(pipeline);
        compute.set_bind_group(0, &group, &[]);
        compute.dispatch_workgroups(extent[0].div_ceil(8), extent[1].div_ceil(8), extent[2]);
        Ok(())
    }
}

/// A compute pass named `label`, with timestamps where `profiler` takes them.
fn begin_pass<'encoder>(
    encoder: &'encoder mut wgpu::CommandEncoder,
    profiler: Option<&mut Profiler>,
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
