//! Puts the renderer's tone-mapped frame on a surface (`shaders/present.wgsl`): the viewer's
//! window, the web page's canvas.

use crate::gpu::{shader, GpuContext, GpuError};
use bytemuck::{Pod, Zeroable};

/// WGSL `PresentParams`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
struct PresentParams {
    frame_size: [u32; 2],
    target_size: [u32; 2],
    decode_srgb: u32,
    _padding: [u32; 3],
}

/// The configuration of a surface the presenter draws on, of `size` pixels: its first format
/// that is not sRGB (the frame is encoded already; a surface with only sRGB formats gets it
/// decoded, [`Presenter::new`]), render attachment and `extra_usages` where the surface offers
/// them, vsync, its first alpha mode. None where it offers no format.
pub fn surface_configuration(
    capabilities: &wgpu::SurfaceCapabilities,
    size: [u32; 2],
    extra_usages: wgpu::TextureUsages,
) -> Option<wgpu::SurfaceConfiguration> {
    let format = capabilities
        .formats
        .iter()
        .copied()
        .find(|format| !format.is_srgb())
        .or(capabilities.formats.first().copied())?;
    Some(wgpu::SurfaceConfiguration {
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | (capabilities.usages & extra_usages),
        format,
        width: size[0].max(1),
        height: size[1].max(1),
        present_mode: wgpu::PresentMode::AutoVsync,
        desired_maximum_frame_latency: 2,
        alpha_mode: *capabilities.alpha_modes.first()?,
        view_formats: vec![],
        color_space: wgpu::SurfaceColorSpace::Auto,
    })
}

/// The pipeline that draws the renderer's LDR buffer over a surface texture, scaled to fit.
pub struct Presenter {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    decode_srgb: bool,
}

impl Presenter {
    /// The pipeline for a surface of `format` (an sRGB format gets the frame decoded, so the
    /// surface's encoding gives back the renderer's bytes).
    pub fn new(context: &GpuContext, format: wgpu::TextureFormat) -> Result<Presenter, GpuError> {
        let device = &context.device;
        // The layout as present.wgsl declares it (read from the composed module).
        let composed =
            shader::compose_for("present.wgsl", shader::Composition::for_device(device))?;
        let (naga_module, info) = composed.validate_with_info()?;
        let interface = crate::gpu::reflect::ShaderInterface::of_module(
            &naga_module,
            &info,
            "present.wgsl",
            wgpu::ShaderStages::FRAGMENT,
        )?;
        let layout = interface
            .create_layouts(device, "present")
            .into_iter()
            .next()
            .ok_or_else(|| GpuError::Interface {
                pass: "present.wgsl".into(),
                message: "declares no bind group 0".into(),
            })?;
        let module = shader::create_module(device, "present.wgsl")?;
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("present"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("present"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vertex"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fragment"),
                compilation_options: Default::default(),
                targets: &[Some(format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("present params"),
            size: std::mem::size_of::<PresentParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Presenter {
            pipeline,
            layout,
            params,
            decode_srgb: format.is_srgb(),
        })
    }

    /// Records the pass that draws `ldr` (a frame of `frame_size`) over all of `target`.
    pub fn record(
        &self,
        context: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        target_size: [u32; 2],
        ldr: &wgpu::Buffer,
        frame_size: [u32; 2],
    ) {
        let params = PresentParams {
            frame_size,
            target_size,
            decode_srgb: self.decode_srgb as u32,
            _padding: [0; 3],
        };
        context
            .queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let group = crate::gpu::buffer_bind_group(
            &context.device,
            "present",
            &self.layout,
            &[&self.params, ldr],
        );
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("present"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
    }
}
