//! Readback of GPU buffers and textures to CPU arrays.

use super::{GpuContext, GpuError};

/// Bytes per row of a texture copy must be a multiple of this (wgpu's COPY_BYTES_PER_ROW_ALIGNMENT).
const ROW_ALIGNMENT: u32 = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;

/// Maps a MAP_READ buffer and returns its bytes.
pub fn read_mappable_buffer(
    context: &GpuContext,
    buffer: &wgpu::Buffer,
) -> Result<Vec<u8>, GpuError> {
    let slice = buffer.slice(..);
    let (sender, receiver) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |result| {
        let _ = sender.send(result);
    });
    context.wait_idle()?;
    receiver
        .recv()
        .map_err(|error| GpuError::Readback(error.to_string()))?
        .map_err(|error| GpuError::Readback(error.to_string()))?;
    let bytes = slice
        .get_mapped_range()
        .map_err(|error| GpuError::Readback(error.to_string()))?
        .to_vec();
    buffer.unmap();
    Ok(bytes)
}

/// Copies a buffer (which must have COPY_SRC usage) to the CPU as an array of `T`.
pub fn read_buffer<T: bytemuck::Pod>(
    context: &GpuContext,
    buffer: &wgpu::Buffer,
) -> Result<Vec<T>, GpuError> {
    let staging = copy_to_staging(context, buffer);
    let bytes = read_mappable_buffer(context, &staging)?;
    Ok(bytemuck::pod_collect_to_vec(&bytes))
}

/// A readback that is not waited for: the copy of a buffer is submitted and its mapping
/// requested; [`PendingRead::take`] answers once the device has mapped it. A browser maps it
/// when control returns to its event loop; a native device when it is polled. What a frame
/// loop uses where it cannot block (the page's bake, `bake::Baker::advance`).
pub struct PendingRead {
    staging: wgpu::Buffer,
    mapped: std::sync::Arc<std::sync::Mutex<Option<Result<(), wgpu::BufferAsyncError>>>>,
}

impl PendingRead {
    /// Submits the copy of `buffer` (COPY_SRC) and asks for its mapping.
    pub fn start(context: &GpuContext, buffer: &wgpu::Buffer) -> PendingRead {
        let staging = copy_to_staging(context, buffer);
        let mapped: std::sync::Arc<std::sync::Mutex<_>> = Default::default();
        let slot = mapped.clone();
        staging
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |result| {
                *slot.lock().unwrap_or_else(|poisoned| poisoned.into_inner()) = Some(result);
            });
        PendingRead { staging, mapped }
    }

    /// The buffer's contents as `T`s once mapped; None while the mapping is still pending.
    pub fn take<T: bytemuck::Pod>(&self) -> Option<Result<Vec<T>, GpuError>> {
        let result = self
            .mapped
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .take()?;
        Some(
            result
                .map_err(|error| GpuError::Readback(error.to_string()))
                .and_then(|()| {
                    let bytes = self
                        .staging
                        .slice(..)
                        .get_mapped_range()
                        .map_err(|error| GpuError::Readback(error.to_string()))?
                        .to_vec();
                    self.staging.unmap();
                    Ok(bytemuck::pod_collect_to_vec(&bytes))
                }),
        )
    }
}

/// A MAP_READ copy of `buffer` (COPY_SRC), submitted.
fn copy_to_staging(context: &GpuContext, buffer: &wgpu::Buffer) -> wgpu::Buffer {
    let staging = context.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback staging"),
        size: buffer.size(),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = context
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, buffer.size());
    context.queue.submit([encoder.finish()]);
    staging
}

/// Copies a whole texture (2D or 3D, with COPY_SRC usage) of `texel_bytes` a texel to the CPU:
/// its texels' bytes in x-fastest, then y, then z order, without the rows' padding.
fn read_texture_bytes(
    context: &GpuContext,
    texture: &wgpu::Texture,
    texel_bytes: u32,
) -> Result<Vec<u8>, GpuError> {
    let size = texture.size();
    let depth = match texture.dimension() {
        wgpu::TextureDimension::D3 => size.depth_or_array_layers,
        _ => 1,
    };
    let row_bytes = size.width * texel_bytes;
    let padded_row_bytes = row_bytes.div_ceil(ROW_ALIGNMENT) * ROW_ALIGNMENT;
    let staging = context.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("texture readback staging"),
        size: padded_row_bytes as u64 * size.height as u64 * depth as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = context
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("texture readback"),
        });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded_row_bytes),
                rows_per_image: Some(size.height),
            },
        },
        wgpu::Extent3d {
            width: size.width,
            height: size.height,
            depth_or_array_layers: depth,
        },
    );
    context.queue.submit([encoder.finish()]);
    let bytes = read_mappable_buffer(context, &staging)?;
    Ok(bytes
        .chunks_exact(padded_row_bytes as usize)
        .flat_map(|row| row[..row_bytes as usize].iter().copied())
        .collect())
}

/// Copies a whole rgba32float or rgba16float texture (2D or 3D, which must have COPY_SRC usage)
/// to the CPU: texels in x-fastest, then y, then z order, four channels each, halves widened to
/// f32 (exact).
pub fn read_texture(
    context: &GpuContext,
    texture: &wgpu::Texture,
) -> Result<Vec<[f32; 4]>, GpuError> {
    let half = match texture.format() {
        wgpu::TextureFormat::Rgba32Float => false,
        wgpu::TextureFormat::Rgba16Float => true,
        other => {
            return Err(GpuError::Readback(format!(
                "a table texture is rgba32float or rgba16float, not {other:?}"
            )))
        }
    };
    let bytes = read_texture_bytes(context, texture, if half { 8 } else { 16 })?;
    let texels = if half {
        bytes
            .chunks_exact(8)
            .map(|texel| {
                super::half::unpack_texel([
                    u32::from_le_bytes(texel[0..4].try_into().unwrap()),
                    u32::from_le_bytes(texel[4..8].try_into().unwrap()),
                ])
            })
            .collect()
    } else {
        let values: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes);
        values
            .chunks_exact(4)
            .map(|texel| [texel[0], texel[1], texel[2], texel[3]])
            .collect()
    };
    Ok(texels)
}

/// Copies a whole rgba8unorm texture (2D or 3D, with COPY_SRC usage) to the CPU, texels in
/// x-fastest, then y, then z order.
pub fn read_rgba8_texture(
    context: &GpuContext,
    texture: &wgpu::Texture,
) -> Result<Vec<[u8; 4]>, GpuError> {
    if texture.format() != wgpu::TextureFormat::Rgba8Unorm {
        return Err(GpuError::Readback(format!(
            "expected an rgba8unorm texture, not {:?}",
            texture.format()
        )));
    }
    let bytes = read_texture_bytes(context, texture, 4)?;
    Ok(bytes
        .chunks_exact(4)
        .map(|texel| [texel[0], texel[1], texel[2], texel[3]])
        .collect())
}
