//! skylut inside someone else's renderer: the tables baked on the host's device, bound in three
//! bind groups its own pipelines use, and the WGSL lookups its own shaders call
//! (`shaders/skylut.wgsl`: the sky, aerial perspective, the sun and sky light on a surface).
//!
//! ```no_run
//! # fn host(device: skylut::wgpu::Device, queue: skylut::wgpu::Queue, info: &skylut::wgpu::AdapterInfo) -> anyhow::Result<()> {
//! use skylut::gpu::{AdapterSummary, GpuContext};
//! let context = GpuContext::from_device(device, queue, AdapterSummary::from(info));
//! let mut sky = skylut::host::Sky::new(&context)?;
//! sky.bake(&context, &skylut::atmosphere::earth(), &skylut::bake::BakeSettings::default())?;
//! // Your shader: skylut's module first, then your code calling skylut_sky(…) and friends,
//! // your own bindings in groups 3 and up.
//! let source = skylut::host::wgsl(&context.device)? + "/* your WGSL */";
//! // Your pipeline layout: skylut's three layouts first.
//! let [atmosphere, lut, tables] = sky.bind_group_layouts();
//! // When drawing: pass.set_bind_group(0..=2, …) with sky.bind_groups().
//! # let _ = (source, atmosphere, lut, tables);
//! # Ok(()) }
//! ```
//!
//! With the `wesl` feature, the same module is a WESL package (`wesl_package`) for hosts that
//! link their shaders with the `wesl` crate: `import skylut::{skylut_sky, SkylutLight};`.
//!
//! docs/library.md describes the bindings, the functions and their units.

use crate::atmosphere::Atmosphere;
use crate::bake::{BakeProgress, BakeReport, BakeSettings, Baker};
use crate::gpu::shader::{self, Composition, ShaderError};
use crate::gpu::uniforms::LutLayoutGpu;
use crate::gpu::{buffer_bind_group, GpuContext, TablePassLayouts};
use crate::render::GpuTables;

#[cfg(feature = "wesl")]
mod wesl_package;
/// The `wesl` crate skylut's package is made for (0.4.0): link with this one, so that the
/// package type of [`wesl_package`] and the host's compiler agree.
#[cfg(feature = "wesl")]
pub use wesl;
#[cfg(feature = "wesl")]
pub use wesl_package::wesl_package;

/// The WGSL module a host's shader starts with: `shaders/skylut.wgsl` and the modules it
/// imports, composed for `device` (the tables filtered by the sampler where the device filters
/// rgba32float, by hand otherwise). It has no entry point; append your own code.
pub fn wgsl(device: &wgpu::Device) -> Result<String, ShaderError> {
    Ok(shader::compose_for("skylut.wgsl", Composition::for_device(device))?.source)
}

/// The tables of one atmosphere on the host's device, with the bind groups 0–2 that
/// [`wgsl`]'s module declares.
pub struct Sky {
    baker: Baker,
    layouts: TablePassLayouts,
    /// The tables' layout uniform (group 1).
    lut_buffer: wgpu::Buffer,
    sampler: wgpu::Sampler,
    /// Groups 0, 1, 2 of the last bake.
    groups: Option<[wgpu::BindGroup; 3]>,
}

impl Sky {
    /// No tables yet: [`Sky::bake`] makes them.
    pub fn new(context: &GpuContext) -> Result<Sky, crate::gpu::GpuError> {
        let device = &context.device;
        Ok(Sky {
            baker: Baker::new(context)?,
            layouts: TablePassLayouts::new(device),
            lut_buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("skylut lut layout"),
                size: std::mem::size_of::<LutLayoutGpu>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            sampler: crate::gpu::table_sampler(device),
            groups: None,
        })
    }

    /// Bakes `atmosphere`'s tables with `settings` (only what changed since the last bake) and
    /// makes the bind groups again; waits for the device.
    pub fn bake(
        &mut self,
        context: &GpuContext,
        atmosphere: &Atmosphere,
        settings: &BakeSettings,
    ) -> anyhow::Result<BakeReport> {
        self.bake_observed(context, atmosphere, settings, &mut |_| {})
    }

    /// [`Sky::bake`], handing `observe` each step as it finishes (a progress bar).
    pub fn bake_observed(
        &mut self,
        context: &GpuContext,
        atmosphere: &Atmosphere,
        settings: &BakeSettings,
        observe: &mut dyn FnMut(BakeProgress<'_>),
    ) -> anyhow::Result<BakeReport> {
        self.groups = None;
        let report = self
            .baker
            .bake_observed(context, atmosphere, settings, observe)?;
        let device = &context.device;
        let tables = GpuTables::from_baker(&self.baker)?;
        context
            .queue
            .write_buffer(&self.lut_buffer, 0, bytemuck::bytes_of(&tables.layout));
        self.groups = Some([
            tables
                .atmosphere
                .bind_group(device, &self.layouts.atmosphere),
            buffer_bind_group(
                device,
                "skylut lut layout",
                &self.layouts.lut,
                &[&self.lut_buffer],
            ),
            tables.bind_group(device, &self.layouts.tables, &self.sampler)?,
        ]);
        Ok(report)
    }

    /// The layouts of groups 0 (atmosphere), 1 (tables' layout) and 2 (tables and sampler),
    /// for the host's pipeline layout; visible to the vertex, fragment and compute stages.
    pub fn bind_group_layouts(&self) -> [&wgpu::BindGroupLayout; 3] {
        [
            &self.layouts.atmosphere,
            &self.layouts.lut,
            &self.layouts.tables,
        ]
    }

    /// Groups 0, 1 and 2 of the last bake, to set at those indices; None before the first
    /// bake. They borrow the `Sky`, so none can be kept across the next bake, which replaces
    /// them (with tables of another size, perhaps): the compiler refuses it.
    ///
    /// ```compile_fail
    /// # fn host(context: &skylut::gpu::GpuContext, sky: &mut skylut::host::Sky) -> anyhow::Result<()> {
    /// let groups = sky.bind_groups().unwrap();
    /// sky.bake(context, &skylut::atmosphere::earth(), &skylut::bake::BakeSettings::default())?;
    /// let _stale = groups; // error: `*sky` is borrowed by `groups`
    /// # Ok(()) }
    /// ```
    pub fn bind_groups(&self) -> Option<[&wgpu::BindGroup; 3]> {
        self.groups
            .as_ref()
            .map(|[atmosphere, lut, tables]| [atmosphere, lut, tables])
    }

    /// The baker, for its tables as textures ([`Baker::tables`]) or a read-back.
    pub fn baker(&self) -> &Baker {
        &self.baker
    }
}
