//! A whole frame without a window: bake (or take an imported set of) the tables a scene needs,
//! generate its terrain, render, tone map, and write PNG or EXR atomically.

use super::frame::FrameSettings;
use super::source::{self, ObtainedTables, TableSource};
use super::{RenderedFrame, Renderer};
use crate::gpu::profiler::PassTiming;
use crate::gpu::uniforms::table_scattering;
use crate::gpu::GpuContext;
use crate::scene::Scene;
use crate::terrain::{TerrainGenerator, TerrainParamsGpu, HEIGHTMAP_SIZE};
use anyhow::{bail, Context};
use std::path::Path;

/// A frame and the GPU time of every pass that made it, bake included.
pub struct HeadlessFrame {
    /// The frame, read back.
    pub frame: RenderedFrame,
    /// (what ran, pass) in order: bake passes, terrain passes, render and tone mapping.
    pub passes: Vec<(String, PassTiming)>,
    /// Names of the compute pipelines created to make it: the renderer's, and the terrain
    /// generator's when the scene has terrain (bake pipelines aside).
    pub pipelines: Vec<String>,
    /// The frame's passes drawn again after the first ([`render_frames_with`]), one list a
    /// frame, with each frame's wall time, ms: steady frames, whose pipelines exist.
    pub steady: Vec<(Vec<PassTiming>, f64)>,
}

/// Renders `scene` once with tables from `source` (an imported set's atmosphere then replaces
/// the scene's).
pub fn render_scene(
    context: &GpuContext,
    scene: &Scene,
    source: TableSource<'_>,
) -> anyhow::Result<HeadlessFrame> {
    // A frame the device cannot hold is refused before any table is baked or read.
    Renderer::check_size(context, scene.render.width, scene.render.height)?;
    let tables = source::obtain(context, scene, source, &mut |_| {}, &mut |_| {})?;
    render_with(context, scene, &tables)
}

/// Renders `scene` once with `tables` ([`source::obtain`]), whose atmosphere replaces the
/// scene's. Baked tables are drawn from where the bake left them; the frame's passes follow
/// the bake's, where there was one.
pub fn render_with(
    context: &GpuContext,
    scene: &Scene,
    tables: &ObtainedTables,
) -> anyhow::Result<HeadlessFrame> {
    render_frames_with(context, scene, tables, 1)
}

/// [`render_with`], drawing the same frame `frames` times in all (at least once): the first is
/// read back, the others only timed ([`HeadlessFrame::steady`]).
pub fn render_frames_with(
    context: &GpuContext,
    scene: &Scene,
    tables: &ObtainedTables,
    frames: u32,
) -> anyhow::Result<HeadlessFrame> {
    Renderer::check_size(context, scene.render.width, scene.render.height)?;
    let scene = &Scene {
        atmosphere: tables.atmosphere.clone(),
        ..scene.clone()
    };
    let mut passes = Vec::new();
    for run in tables.report.iter().flat_map(|report| &report.runs) {
        passes.extend(
            run.passes
                .iter()
                .map(|pass| (run.node.clone(), pass.clone())),
        );
    }
    let atmosphere = &scene.atmosphere;
    let gpu_tables = tables.tables.gpu()?;
    let mut pipelines = Vec::new();
    let terrain = if scene.effects.terrain {
        let generator = TerrainGenerator::new(context)?;
        pipelines.extend(
            TerrainGenerator::PIPELINES
                .iter()
                .map(|name| name.to_string()),
        );
        let (surface, timings) = generator.generate(
            context,
            TerrainParamsGpu::new(&scene.terrain, 0.0, HEIGHTMAP_SIZE),
            None,
        )?;
        passes.extend(
            timings
                .into_iter()
                .map(|pass| ("terrain".to_string(), pass)),
        );
        Some(surface)
    } else {
        None
    };
    let settings =
        FrameSettings::from_scene(scene, terrain.as_ref().map(|surface| &surface.params));
    let (scattering_a, scattering_b) = table_scattering(atmosphere);
    let mut renderer = Renderer::new(context)?;
    let frame = renderer.render_and_read(
        context,
        &gpu_tables,
        terrain.as_ref(),
        &settings,
        scattering_a,
        scattering_b,
    )?;
    passes.extend(
        frame
            .timings
            .iter()
            .cloned()
            .map(|pass| ("frame".to_string(), pass)),
    );
    pipelines.extend(
        renderer
            .pipelines_created()
            .iter()
            .map(|name| name.to_string()),
    );
    let mut steady = Vec::new();
    for _ in 1..frames.max(1) {
        let started = std::time::Instant::now();
        let timings = renderer.render(
            context,
            &gpu_tables,
            terrain.as_ref(),
            &settings,
            scattering_a,
            scattering_b,
        )?;
        context.wait_idle()?;
        steady.push((timings, started.elapsed().as_secs_f64() * 1e3));
    }
    Ok(HeadlessFrame {
        frame,
        passes,
        pipelines,
        steady,
    })
}

/// PNG bytes of the tone-mapped frame.
pub fn png_bytes(frame: &RenderedFrame) -> anyhow::Result<Vec<u8>> {
    crate::files::png_bytes(
        frame.width,
        frame.height,
        crate::files::PngChannels::Rgba,
        &frame.ldr,
    )
}

/// EXR bytes of the linear frame: R, G, B radiance (the atmosphere's solar irradiance unit per
/// steradian); A the coverage (1: every pixel of a frame is opaque, sky included, so a
/// compositor does not read the sky as transparent); Z the distance along the view ray to the
/// surface hit, in metres (+∞ for the sky, which no ray hits: OpenEXR's depth convention, so a
/// depth merge puts anything in front of it). ZIP, f32.
pub fn exr_bytes(frame: &RenderedFrame) -> anyhow::Result<Vec<u8>> {
    use exr::prelude::*;
    let width = frame.width as usize;
    let channels = SpecificChannels::build()
        .with_channel("R")
        .with_channel("G")
        .with_channel("B")
        .with_channel("A")
        .with_channel("Z")
        .with_pixel_fn(|position: Vec2<usize>| {
            let pixel = frame.hdr[position.x() + width * position.y()];
            (pixel[0], pixel[1], pixel[2], 1.0f32, depth_m(pixel[3]))
        });
    let mut attributes = LayerAttributes::named("frame");
    attributes.software_name = Some(Text::from(format!("skylut {}", crate::VERSION).as_str()));
    attributes.comments = Some(Text::from("linear radiance per steradian in the atmosphere's solar irradiance unit; A: coverage (1); Z: distance to the surface hit along the view ray, m (+inf: sky)"));
    let layer = Layer::new(
        (width, frame.height as usize),
        attributes,
        Encoding {
            compression: Compression::ZIP16,
            blocks: Blocks::ScanLines,
            line_order: LineOrder::Increasing,
        },
        channels,
    );
    let mut bytes = std::io::Cursor::new(Vec::new());
    Image::from_layer(layer)
        .write()
        .non_parallel()
        .to_buffered(&mut bytes)
        .context("cannot encode the frame as EXR")?;
    Ok(bytes.into_inner())
}

/// The EXR's `Z` of a pixel from the frame's fourth channel, the distance to the surface hit in
/// km with 0 for the sky (what the render pass writes, `shaders/render.wgsl`): metres, and +∞
/// where no surface was hit.
fn depth_m(distance_km: f32) -> f32 {
    if distance_km > 0.0 {
        crate::units::m_from_km(distance_km as f64) as f32
    } else {
        f32::INFINITY
    }
}

/// Writes the frame to `path`: tone-mapped PNG for `.png`, linear EXR for `.exr`, atomically.
/// The file formats a frame is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameFormat {
    /// Tone mapped, sRGB, 8 bits.
    Png,
    /// Linear radiance.
    Exr,
}

/// The format `path` names by its extension, or an error naming the accepted ones: checked
/// before any GPU work, so a bad `--out` is refused at once.
pub fn frame_format(path: &Path) -> anyhow::Result<FrameFormat> {
    match path.extension().and_then(|extension| extension.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("png") => Ok(FrameFormat::Png),
        Some("exr") => Ok(FrameFormat::Exr),
        _ => bail!("--out {}: accepted: a file name ending in .png (tone mapped, sRGB) or .exr (linear radiance)", path.display()),
    }
}

/// Writes `frame` to `path`, PNG (tone mapped) or EXR (linear, distance in `Z`) by its
/// extension, atomically: the file appears whole or not at all.
pub fn write_frame(frame: &RenderedFrame, path: &Path) -> anyhow::Result<()> {
    let bytes = match frame_format(path)? {
        FrameFormat::Png => png_bytes(frame)?,
        FrameFormat::Exr => exr_bytes(frame)?,
    };
    crate::files::write_atomically(path, &bytes)
        .with_context(|| format!("cannot write {}", path.display()))
}
