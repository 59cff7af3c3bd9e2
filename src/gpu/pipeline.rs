//! A compute pass compiled with the interface its shader declares: the pipeline, its bind group
//! layouts made from [`ShaderInterface`], and recording by named resources and by an extent of
//! invocations or workgroups. A pass is then its WGSL file, its entry point and what it binds:
//! no binding index, layout entry or workgroup size written in Rust.

use super::reflect::{Resource, ShaderInterface};
use super::shader::{self, Composition};
use super::GpuError;

/// How much work a dispatch covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extent {
    /// One invocation per element: the workgroups are this divided by `@workgroup_size`,
    /// rounded up, on each axis.
    Invocations([u32; 3]),
    /// Exactly these workgroups (a pass that maps its workgroup id to its work itself).
    Workgroups([u32; 3]),
}

/// What a compute pass is compiled from: its shader file in `shaders/`, its entry point, the
/// module choices and generated modules it is composed with, and its uniforms bound at a
/// dynamic offset.
#[derive(Clone, Copy, Debug)]
pub struct PassSource<'a> {
    /// The WGSL file, in `shaders/`.
    pub file: &'a str,
    /// The entry point.
    pub entry_point: &'a str,
    /// Module choices ([`Composition`]).
    pub composition: Composition,
    /// Files composed from text made at run time: (file, text).
    pub generated: &'a [(&'a str, &'a str)],
    /// The uniforms (WGSL names) bound at a dynamic offset.
    pub dynamic: &'a [&'a str],
    /// WGSL `override` constants set for this pipeline (booleans as 0 or 1).
    pub constants: &'a [(&'a str, f64)],
}

/// A compiled compute pass.
pub struct ComputePassPipeline {
    /// What its shader declares.
    pub interface: ShaderInterface,
    label: String,
    layouts: Vec<wgpu::BindGroupLayout>,
    pipeline: wgpu::ComputePipeline,
}

impl ComputePassPipeline {
    /// Composes, validates and compiles `source` on `device`, its layouts read from the
    /// composed module.
    pub fn new(device: &wgpu::Device, source: PassSource) -> Result<ComputePassPipeline, GpuError> {
        let composed =
            shader::compose_generated(source.file, source.composition, source.generated)?;
        let (module, info) = composed.validate_with_info()?;
        let interface = ShaderInterface::of(
            &module,
            &info,
            source.entry_point,
            wgpu::ShaderStages::COMPUTE,
            source.dynamic,
        )?;
        let label = format!("{}:{}", source.file, source.entry_point);
        let layouts = interface.create_layouts(device, &label);
        let layout_refs: Vec<Option<&wgpu::BindGroupLayout>> = layouts.iter().map(Some).collect();
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(&label),
            bind_group_layouts: &layout_refs,
            immediate_size: 0,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(source.file),
            source: wgpu::ShaderSource::Wgsl(composed.source.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(&label),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some(source.entry_point),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: source.constants,
                ..Default::default()
            },
            cache: None,
        });
        Ok(ComputePassPipeline {
            interface,
            label,
            layouts,
            pipeline,
        })
    }

    /// The pass of entry point `main` of `shaders/NAME`, composed for the device (the published
    /// tables, the device's filtering), with `constants` for its `override`s.
    pub fn main_of(
        device: &wgpu::Device,
        name: &str,
        constants: &[(&str, f64)],
    ) -> Result<ComputePassPipeline, GpuError> {
        Self::main_composed(device, name, constants, Composition::for_device(device))
    }

    /// [`ComputePassPipeline::main_of`] composed as a frame pass
    /// ([`Composition::for_frame_pass`]: the atmosphere in a storage buffer).
    pub fn frame_pass_of(
        device: &wgpu::Device,
        name: &str,
        constants: &[(&str, f64)],
    ) -> Result<ComputePassPipeline, GpuError> {
        Self::main_composed(device, name, constants, Composition::for_frame_pass(device))
    }

    fn main_composed(
        device: &wgpu::Device,
        name: &str,
        constants: &[(&str, f64)],
        composition: Composition,
    ) -> Result<ComputePassPipeline, GpuError> {
        ComputePassPipeline::new(
            device,
            PassSource {
                file: name,
                entry_point: "main",
                composition,
                generated: &[],
                dynamic: &[],
                constants,
            },
        )
    }

    /// The workgroups of a dispatch over `extent`.
    pub fn workgroups(&self, extent: Extent) -> [u32; 3] {
        match extent {
            Extent::Invocations(invocations) => self.interface.workgroups_for(invocations),
            Extent::Workgroups(workgroups) => workgroups,
        }
    }

    /// Records one dispatch into `compute`: each binding takes the resource of its WGSL name in
    /// `resources`, each dynamic uniform the offset of its name in `dynamic_offsets` (0 where
    /// none is given).
    pub fn dispatch(
        &self,
        device: &wgpu::Device,
        compute: &mut wgpu::ComputePass,
        resources: &[(&str, Resource)],
        dynamic_offsets: &[(&str, u32)],
        extent: Extent,
    ) -> Result<(), GpuError> {
        let groups = self
            .interface
            .bind_groups(device, &self.label, &self.layouts, resources)?;
        compute.set_pipeline(&self.pipeline);
        for (index, group) in groups.iter().enumerate() {
            let offsets: Vec<u32> = self
                .interface
                .groups
                .get(&(index as u32))
                .into_iter()
                .flatten()
                .filter(|binding| {
                    matches!(
                        binding.entry.ty,
                        wgpu::BindingType::Buffer {
                            has_dynamic_offset: true,
                            ..
                        }
                    )
                })
                .map(|binding| {
                    dynamic_offsets
                        .iter()
                        .find(|(name, _)| *name == binding.name)
                        .map_or(0, |(_, offset)| *offset)
                })
                .collect();
            compute.set_bind_group(index as u32, group, &offsets);
        }
        let [x, y, z] = self.workgroups(extent);
        compute.dispatch_workgroups(x, y, z);
        Ok(())
    }
}
