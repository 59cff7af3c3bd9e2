//! The bake's compute passes: each declared once, by its WGSL file and entry point
//! ([`Pass`]), its bind group layouts, binding order and workgroup size read from the composed
//! shader (`gpu::reflect`), its pipelines cached by what they are composed with
//! ([`PassKey`]). A step binds resources by their WGSL names: group 0 the atmosphere, group 1
//! the step's layout (at a dynamic offset into the bake's layout buffer), group 2 the tables the
//! pass samples (a one-texel placeholder in the slot of one it writes), group 3 the pass's own
//! outputs. The publish pass has a group of its own (source and published texture).

use super::specialise::RowSplit;
use crate::gpu::pipeline::{ComputePassPipeline, Extent, PassSource};
use crate::gpu::profiler::Profiler;
use crate::gpu::reflect::{Resource, ShaderInterface};
use crate::gpu::shader::{Composition, TableBindings};
use crate::gpu::uniforms::{AtmosphereBuffers, LutLayoutGpu};
use crate::gpu::{self, GpuError};
use crate::scene::Precision;

/// The bake passes, each one WGSL file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Pass {
    Transmittance,
    SingleScattering,
    IncidentRadiance,
    ScatteringDensity,
    IndirectIrradiance,
    MultipleScattering,
    MultipleScatteringTransfer,
    GeometricTail,
    /// The copy of a final table into its published texture (entry points `publish_2d`,
    /// `publish_3d`).
    Publish,
}

/// The label of the publish pass, which copies a final table into its published texture.
pub const PUBLISH_PASS: &str = "publish";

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
            Pass::Publish => PUBLISH_PASS,
        }
    }

    /// Its shader file in `shaders/`.
    pub fn file(&self) -> String {
        format!("{}.wgsl", self.name())
    }
}

/// What a pipeline is compiled from: its pass and entry point, the module choices, and the
/// generated modules composed in (the atmosphere's specialised modules, the scattering variant).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct PassKey {
    /// The pass.
    pub pass: Pass,
    /// Its entry point.
    pub entry_point: &'static str,
    /// Module choices (filtering, the publish pass's format).
    pub composition: Composition,
    /// (file, text) of each generated module.
    pub generated: Vec<(&'static str, String)>,
}

/// Variants of one pass's entry point kept compiled: a viewer that moves between a few
/// atmospheres finds theirs again, one that moves through many does not keep them all.
pub const VARIANTS_KEPT_PER_PASS: usize = 4;

/// The names of the bake's tables of group 2 (`shaders/common/bake_table_bindings.wgsl`), and
/// whether each is 2D: a pass that samples one it is not given sees a one-texel placeholder.
const TABLE_NAMES: [(&str, bool); 6] = [
    ("transmittance_table", true),
    ("delta_irradiance_table", true),
    ("single_a_table", false),
    ("single_b_table", false),
    ("delta_multiple_table", false),
    ("density_table", false),
];

/// The name of the tables' sampler (`shaders/common/bake_table_bindings.wgsl`).
const TABLE_SAMPLER: &str = "table_sampler";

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
    sampler: wgpu::Sampler,
    /// The pipelines compiled so far, the most recently used last.
    compiled: Vec<(PassKey, ComputePassPipeline)>,
    /// Pipelines compiled in all (a cached one found again is not counted).
    created: usize,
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
    /// Whether the scattering passes integrate in optical depth, with sub-steps across thin
    /// layers (`BakeSettings::exponential_quadrature_for`; shaders/common/thick_quadrature.wgsl).
    exponential_quadrature: bool,
    /// Whether the rule in optical depth looks for thin layers to cut its steps at
    /// (`BakeSettings::sub_steps_for`).
    sub_steps: bool,
}

impl BakePipelines {
    pub fn new(device: &wgpu::Device) -> BakePipelines {
        let placeholder_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("placeholder buffer"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        BakePipelines {
            sampler: gpu::table_sampler(device),
            compiled: Vec::new(),
            created: 0,
            placeholder_2d: gpu::placeholder_texture(device, wgpu::TextureDimension::D2),
            placeholder_3d: gpu::placeholder_texture(device, wgpu::TextureDimension::D3),
            placeholder_buffer,
            extinction_module: String::new(),
            scattering_module: String::new(),
            phase_ratios: false,
            row_split: RowSplit::of_row(256),
            exponential_quadrature: false,
            sub_steps: false,
        }
    }

    /// Compiles the single-scattering pass with the phase ratios of its constituents whose phase
    /// is not their table's, or without (`WITH_PHASE_RATIOS`), and both scattering
    /// passes for rows of `row` texels ([`RowSplit::of_row`]) and with the exponential
    /// Simpson's rule or Simpson's (`EXPONENTIAL_QUADRATURE`) from now on: each is part of the
    /// passes' [`PassKey`].
    pub fn set_scattering_variant(
        &mut self,
        phase_ratios: bool,
        row: u32,
        exponential_quadrature: bool,
        sub_steps: bool,
    ) {
        self.row_split = RowSplit::of_row(row);
        self.exponential_quadrature = exponential_quadrature;
        self.sub_steps = sub_steps;
        self.phase_ratios = phase_ratios;
    }

    /// How the scattering passes compiled now cover a row.
    pub fn row_split(&self) -> RowSplit {
        self.row_split
    }

    /// Composes the transmittance pass with `extinction` and the single-scattering pass with
    /// `scattering` from now on (`specialise::extinction_module` and
    /// `specialise::scattering_module`; empty: the general files).
    pub fn set_atmosphere_modules(&mut self, extinction: String, scattering: String) {
        self.extinction_module = extinction;
        self.scattering_module = scattering;
    }

    /// Number of pipelines compiled so far.
    pub fn count(&self) -> usize {
        self.created
    }

    /// The key of `pass`'s `entry_point` as the bake composes it now.
    fn key(&self, device: &wgpu::Device, pass: Pass, entry_point: &'static str) -> PassKey {
        let mut generated: Vec<(&'static str, String)> = Vec::new();
        if pass == Pass::Transmittance && !self.extinction_module.is_empty() {
            generated.push((
                super::specialise::EXTINCTION_FILE,
                self.extinction_module.clone(),
            ));
        }
        let reads_scattering_module = matches!(
            pass,
            Pass::SingleScattering
                | Pass::MultipleScattering
                | Pass::ScatteringDensity
                | Pass::GeometricTail
        );
        if reads_scattering_module && !self.scattering_module.is_empty() {
            generated.push((
                super::specialise::SCATTERING_FILE,
                self.scattering_module.clone(),
            ));
        }
        if matches!(
            pass,
            Pass::SingleScattering
                | Pass::MultipleScattering
                | Pass::ScatteringDensity
                | Pass::GeometricTail
        ) {
            // The density passes store and read the density as the rule integrates it
            // (common/thick_quadrature.wgsl); only the single-scattering pass has a phase
            // ratios' loop.
            let phase_ratios = self.phase_ratios && pass == Pass::SingleScattering;
            generated.push((
                super::specialise::SCATTERING_VARIANT_FILE,
                super::specialise::scattering_variant_module(
                    self.row_split.texels_per_invocation,
                    phase_ratios,
                    self.exponential_quadrature,
                    self.sub_steps,
                ),
            ));
        }
        PassKey {
            pass,
            entry_point,
            composition: Composition {
                tables: TableBindings::Bake,
                ..Composition::for_device(device)
            },
            generated,
        }
    }

    /// The compiled pipeline of `key`: from the cache, else compiled (and the oldest variant of
    /// the same entry point dropped past [`VARIANTS_KEPT_PER_PASS`]).
    fn pipeline(
        &mut self,
        device: &wgpu::Device,
        key: PassKey,
    ) -> Result<&ComputePassPipeline, GpuError> {
        if let Some(index) = self.compiled.iter().position(|(cached, _)| *cached == key) {
            let found = self.compiled.remove(index);
            self.compiled.push(found);
        } else {
            let generated: Vec<(&str, &str)> = key
                .generated
                .iter()
                .map(|(file, text)| (*file, text.as_str()))
                .collect();
            let file = key.pass.file();
            let pipeline = ComputePassPipeline::new(
                device,
                PassSource {
                    file: &file,
                    entry_point: key.entry_point,
                    composition: key.composition,
                    generated: &generated,
                    dynamic: &["lut"],
                    constants: &[],
                },
            )?;
            self.created += 1;
            let same_entry =
                |cached: &PassKey| cached.pass == key.pass && cached.entry_point == key.entry_point;
            if self
                .compiled
                .iter()
                .filter(|(cached, _)| same_entry(cached))
                .count()
                >= VARIANTS_KEPT_PER_PASS
            {
                let oldest = self
                    .compiled
                    .iter()
                    .position(|(cached, _)| same_entry(cached))
                    .expect("counted above");
                self.compiled.remove(oldest);
            }
            self.compiled.push((key, pipeline));
        }
        Ok(&self.compiled.last().expect("pushed above").1)
    }

    /// What `pass`'s shader declares, as the bake composes it now (its workgroup size and
    /// constants give a step its extent).
    pub fn interface(
        &mut self,
        device: &wgpu::Device,
        pass: Pass,
    ) -> Result<&ShaderInterface, GpuError> {
        let key = self.key(device, pass, "main");
        Ok(&self.pipeline(device, key)?.interface)
    }

    /// Records `pass` into `encoder` as one compute pass over `extent`, timed by `profiler` when
    /// given, binding `resources` by their WGSL names: the atmosphere as `atmosphere`, the step's
    /// layout as `lut` at `layout_offset` in `layout_buffer`, the tables' sampler, and a
    /// placeholder for each table of group 2 the pass samples but is not given.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        profiler: Option<&mut Profiler>,
        pass: Pass,
        extent: Extent,
        atmosphere: &AtmosphereBuffers,
        layout_buffer: &wgpu::Buffer,
        layout_offset: u32,
        resources: &[(&str, Resource)],
    ) -> Result<(), GpuError> {
        let key = self.key(device, pass, "main");
        // Taken out of self while recording, so that the placeholders can be borrowed.
        self.pipeline(device, key)?;
        let (key, pipeline) = self.compiled.pop().expect("found or compiled above");
        let mut bound: Vec<(&str, Resource)> = resources.to_vec();
        bound.push(("atmosphere", Resource::Buffer(&atmosphere.params)));
        bound.push((
            "lut",
            Resource::BufferWindow {
                buffer: layout_buffer,
                size: std::mem::size_of::<LutLayoutGpu>() as u64,
            },
        ));
        bound.push((TABLE_SAMPLER, Resource::Sampler(&self.sampler)));
        for (name, two_d) in TABLE_NAMES {
            let placeholder = if two_d {
                &self.placeholder_2d
            } else {
                &self.placeholder_3d
            };
            bound.push((name, Resource::Texture(placeholder)));
        }
        let mut compute = begin_pass(encoder, profiler, pass.name());
        let recorded = pipeline.dispatch(
            device,
            &mut compute,
            &bound,
            &[("lut", layout_offset)],
            extent,
        );
        drop(compute);
        self.compiled.push((key, pipeline));
        recorded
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
        let entry_point = if three_d { "publish_3d" } else { "publish_2d" };
        let key = PassKey {
            composition: Composition {
                published: precision,
                ..Composition::for_device(device)
            },
            ..self.key(device, Pass::Publish, entry_point)
        };
        self.pipeline(device, key)?;
        let (key, pipeline) = self.compiled.pop().expect("found or compiled above");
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
        let (texture_2d, texture_3d, alpha) = match source {
            PublishSource::Texture2d(texture) => {
                (*texture, &self.placeholder_3d, &self.placeholder_3d)
            }
            PublishSource::Texture3d { texture, alpha } => (
                &self.placeholder_2d,
                *texture,
                alpha.unwrap_or(&self.placeholder_3d),
            ),
            PublishSource::Buffer(_) => (
                &self.placeholder_2d,
                &self.placeholder_3d,
                &self.placeholder_3d,
            ),
        };
        let resources = [
            ("publish", Resource::Buffer(&params_buffer)),
            ("source_buffer", Resource::Buffer(source_buffer)),
            ("source_2d", Resource::Texture(texture_2d)),
            ("source_3d", Resource::Texture(texture_3d)),
            ("second_3d", Resource::Texture(alpha)),
            ("published_2d", Resource::Texture(target)),
            ("published_3d", Resource::Texture(target)),
        ];
        let mut compute = begin_pass(encoder, profiler, PUBLISH_PASS);
        let recorded = pipeline.dispatch(
            device,
            &mut compute,
            &resources,
            &[],
            Extent::Invocations(extent),
        );
        drop(compute);
        self.compiled.push((key, pipeline));
        recorded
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
