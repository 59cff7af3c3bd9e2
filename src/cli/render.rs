//! `skylut render`: one frame of a scene, headless, to PNG or EXR, with the GPU time per pass.

use crate::scene::{Scene, Tonemap};
use anyhow::bail;
use std::path::PathBuf;
use std::process::ExitCode;

/// Command-line overrides of the scene's camera, sun and render settings.
#[derive(clap::Args, Debug, Default, Clone)]
pub struct FrameOverrides {
    /// Image width, pixels.
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height, pixels.
    #[arg(long)]
    pub height: Option<u32>,
    /// Sun zenith angle, degrees, in [0, 180].
    #[arg(long)]
    pub sun_zenith_deg: Option<f64>,
    /// Sun azimuth, degrees.
    #[arg(long, allow_hyphen_values = true)]
    pub sun_azimuth_deg: Option<f64>,
    /// Camera height above the surface under it, metres (below 1 m: lifted to 1 m).
    #[arg(long, allow_hyphen_values = true)]
    pub camera_altitude_m: Option<f64>,
    /// View zenith angle, degrees, in [0, 180].
    #[arg(long)]
    pub view_zenith_deg: Option<f64>,
    /// View azimuth, degrees.
    #[arg(long, allow_hyphen_values = true)]
    pub view_azimuth_deg: Option<f64>,
    /// Vertical field of view, degrees, in (0, 179].
    #[arg(long)]
    pub fov_deg: Option<f64>,
    /// Exposure multiplied into radiance before tone mapping.
    #[arg(long)]
    pub exposure: Option<f64>,
    /// Tone-mapping curve: hable, aces or linear.
    #[arg(long, value_parser = parse_tonemap)]
    pub tonemap: Option<Tonemap>,
    /// Draw the frame this many times (1–1000) and print each pass's median over the frames
    /// after the first (which carries the pipelines' compiles): steady frames.
    #[arg(long, default_value_t = 1)]
    pub frames: u32,
}

fn parse_tonemap(text: &str) -> Result<Tonemap, String> {
    match text {
        "hable" => Ok(Tonemap::Hable),
        "aces" => Ok(Tonemap::Aces),
        "linear" => Ok(Tonemap::Linear),
        other => Err(format!("{other:?}: accepted: hable, aces, linear")),
    }
}

fn check(name: &str, value: f64, min: f64, max: f64, open_min: bool) -> anyhow::Result<()> {
    let above = if open_min { value > min } else { value >= min };
    if !(value.is_finite() && above && value <= max) {
        bail!(
            "--{name} {value}: accepted: finite, in {}{min}, {max}]",
            if open_min { "(" } else { "[" }
        );
    }
    Ok(())
}

impl FrameOverrides {
    /// Applies the overrides to `scene`, each checked against its accepted range.
    pub fn apply(&self, scene: &mut Scene) -> anyhow::Result<()> {
        if let Some(width) = self.width {
            check("width", width as f64, 1.0, 16384.0, false)?;
            scene.render.width = width;
        }
        if let Some(height) = self.height {
            check("height", height as f64, 1.0, 16384.0, false)?;
            scene.render.height = height;
        }
        if let Some(value) = self.sun_zenith_deg {
            check("sun-zenith-deg", value, 0.0, 180.0, false)?;
            scene.sun.zenith_deg = value;
        }
        if let Some(value) = self.sun_azimuth_deg {
            check("sun-azimuth-deg", value, -360.0, 360.0, false)?;
            scene.sun.azimuth_deg = value;
        }
        if let Some(value) = self.camera_altitude_m {
            check("camera-altitude-m", value, -1.0e6, 1.0e12, false)?;
            if scene.camera.ground_bound && value > crate::scene::GROUND_BOUND_MAX_ALTITUDE_M {
                bail!("--camera-altitude-m {value}: accepted: at most {} m for a scene with camera.ground_bound = true (its tables keep fewer r slices)", crate::scene::GROUND_BOUND_MAX_ALTITUDE_M);
            }
            scene.camera.altitude_m = value;
        }
        if let Some(value) = self.view_zenith_deg {
            check("view-zenith-deg", value, 0.0, 180.0, false)?;
            scene.camera.view_zenith_deg = value;
        }
        if let Some(value) = self.view_azimuth_deg {
            check("view-azimuth-deg", value, -360.0, 360.0, false)?;
            scene.camera.view_azimuth_deg = value;
        }
        if let Some(value) = self.fov_deg {
            check("fov-deg", value, 0.0, 179.0, true)?;
            scene.camera.fov_deg = value;
        }
        if let Some(value) = self.exposure {
            check("exposure", value, 0.0, 1.0e9, false)?;
            scene.render.exposure = value;
        }
        if let Some(curve) = self.tonemap {
            scene.render.tonemap = curve;
        }
        check("frames", self.frames as f64, 1.0, 1000.0, false)?;
        Ok(())
    }
}

pub fn run(
    scene_path: Option<PathBuf>,
    quality: Option<crate::scene::Quality>,
    out: PathBuf,
    overrides: FrameOverrides,
    tables: Option<PathBuf>,
    no_cache: bool,
) -> anyhow::Result<ExitCode> {
    crate::render::headless::frame_format(&out)?;
    let mut scene = crate::scene::load_with_quality(scene_path.as_deref(), quality)?;
    overrides.apply(&mut scene)?;
    let context = crate::gpu::GpuContext::new()?;
    println!("adapter: {}", context.adapter);
    render_frames_to(&context, &scene, &out, tables, no_cache, overrides.frames)?;
    Ok(ExitCode::SUCCESS)
}

/// Renders `scene` to `out` with tables from `tables`, the cache, or a bake, and prints what
/// ran. Also the default run's headless frame.
pub fn render_to(
    context: &crate::gpu::GpuContext,
    scene: &Scene,
    out: &std::path::Path,
    tables: Option<PathBuf>,
    no_cache: bool,
) -> anyhow::Result<()> {
    render_frames_to(context, scene, out, tables, no_cache, 1)
}

/// [`render_to`], the frame drawn `frames` times: after the first, the steady frames' median
/// per pass and per frame.
pub fn render_frames_to(
    context: &crate::gpu::GpuContext,
    scene: &Scene,
    out: &std::path::Path,
    tables: Option<PathBuf>,
    no_cache: bool,
    frames: u32,
) -> anyhow::Result<()> {
    use crate::render::source::{self, Origin, TableSource};
    // A frame the device cannot hold is refused before any table is baked or read.
    crate::render::Renderer::check_size(context, scene.render.width, scene.render.height)?;
    let started = std::time::Instant::now();
    let source = match &tables {
        Some(folder) => TableSource::Folder(folder),
        None if no_cache => TableSource::Bake,
        None => TableSource::Cache,
    };
    let mut bar = super::progress::BakeBar::new("bake");
    let files = super::progress::FileBar::new(match source {
        TableSource::Folder(_) => "import",
        _ => "cache",
    });
    let obtained = source::obtain(
        context,
        scene,
        source,
        &mut |step| bar.observe(step),
        &mut |file| files.observe(file),
    )?;
    bar.finish();
    files.finish();
    match &obtained.origin {
        Origin::Folder(folder) => println!("tables: imported from {}", folder.display()),
        Origin::Cache(folder) => println!("tables: from the cache, {}", folder.display()),
        Origin::Baked { .. } if no_cache => {
            println!("tables: baked for this frame (--no-cache: not stored)")
        }
        Origin::Baked { cached_in } => println!(
            "tables: baked in {:.1} s{}",
            started.elapsed().as_secs_f64(),
            cached_in
                .as_ref()
                .map(|folder| format!(", cached in {}", folder.display()))
                .unwrap_or_default()
        ),
        Origin::Memory => {}
    }
    let started = std::time::Instant::now();
    let rendered = crate::render::headless::render_frames_with(context, scene, &obtained, frames)?;
    let wall = started.elapsed().as_secs_f64();
    crate::render::headless::write_frame(&rendered.frame, out)?;
    let mut total = 0.0;
    for (what, pass) in &rendered.passes {
        println!(
            "  {:<32} {:<26} {:>10.2} ms  [{}]",
            what,
            pass.label,
            pass.milliseconds,
            pass.source.label()
        );
        // The frame's own passes; the bake's (when it baked) are the tables'.
        if what == "terrain" || what == "frame" {
            total += pass.milliseconds;
        }
    }
    let camera = rendered.frame.settings.camera_km;
    let bottom_radius_m = obtained.atmosphere.bottom_radius_m;
    println!(
        "camera {:.1} m above the ground sphere; pass time {total:.1} ms, wall {wall:.2} s (after the tables)",
        crate::units::m_from_km(camera.length()) - bottom_radius_m
    );
    println!(
        "wrote {} ({} × {})",
        out.display(),
        rendered.frame.width,
        rendered.frame.height
    );
    print_steady_frames(&rendered.steady);
    Ok(())
}

/// The steady frames' median time of each pass (in the first frame's layout, its timing source
/// in brackets), then the median of the passes' sum and of the frame's wall time (submit to
/// idle), ms.
fn print_steady_frames(steady: &[(Vec<crate::gpu::profiler::PassTiming>, f64)]) {
    if steady.is_empty() {
        return;
    }
    println!(
        "steady frames: {} after the first, each pass's median",
        steady.len()
    );
    let mut labels: Vec<(&str, &str)> = Vec::new();
    for (timings, _) in steady {
        for pass in timings {
            if !labels.iter().any(|(label, _)| *label == pass.label) {
                labels.push((&pass.label, pass.source.label()));
            }
        }
    }
    let what = format!("steady (median of {})", steady.len());
    for (label, source) in labels {
        let times: Vec<f64> = steady
            .iter()
            .flat_map(|(timings, _)| timings.iter().filter(|pass| pass.label == label))
            .map(|pass| pass.milliseconds)
            .collect();
        println!(
            "  {what:<32} {label:<26} {:>10.2} ms  [{source}]",
            crate::bench::median(times)
        );
    }
    let sums: Vec<f64> = steady
        .iter()
        .map(|(timings, _)| timings.iter().map(|pass| pass.milliseconds).sum())
        .collect();
    let walls: Vec<f64> = steady.iter().map(|(_, wall)| *wall).collect();
    println!(
        "steady frame: median {:.2} ms (passes summed), wall {:.2} ms a frame",
        crate::bench::median(sums),
        crate::bench::median(walls)
    );
}
