//! `skylut soak`: re-bakes a scene's tables many times in one process, as a viewer left running
//! does, and reports whether memory stays flat: the process's resident memory and the table
//! memory the engine holds on the device, at the start, every 100 re-bakes and at the end, and
//! every bake's time. Each re-bake changes what a session changes: the sun (with `--frames`, a
//! frame is drawn under it), the aerosol's scattering (every node re-baked), and every tenth one
//! a table size (the tables allocated anew).

use crate::bake::{BakeSettings, Baker};
use crate::gpu::GpuContext;
use crate::render::frame::FrameSettings;
use crate::render::{GpuTables, Renderer};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// What `skylut soak --json` prints.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SoakReport {
    /// Re-bakes made (the first bake not counted).
    pub rebakes: u32,
    /// Whether a frame was drawn after each bake.
    pub frames: bool,
    /// After each sample: how many re-bakes were done (0: after the first bake).
    pub sampled_at: Vec<u32>,
    /// The process's resident memory at each sample, bytes (`/proc/self/statm`; empty where the
    /// system has none).
    pub rss_bytes: Vec<u64>,
    /// The tables the baker holds on the device at each sample, bytes.
    pub device_bytes: Vec<u64>,
    /// Every bake's wall time, ms, the first bake first.
    pub bake_ms: Vec<f64>,
    /// Growth of the resident memory from the first sample after warm-up (the 100th re-bake,
    /// or the first bake for a shorter soak) to the last, relative; None without RSS.
    pub rss_growth_after_warm_up: Option<f64>,
    /// The same for the device's tables.
    pub device_growth_after_warm_up: f64,
}

/// The process's resident memory, bytes, where `/proc/self/statm` tells it (Linux).
pub fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    #[cfg(unix)]
    let page = {
        // SAFETY: sysconf reads a constant of the system; it has no preconditions.
        let size = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
        u64::try_from(size).ok()?
    };
    #[cfg(not(unix))]
    let page = 4096;
    Some(pages * page)
}

/// A fixed sequence of pseudo-random numbers in [0, 1) (xorshift64*), the same every run.
struct Sequence(u64);

impl Sequence {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Relative growth from `values[from]` to the last value.
fn growth(values: &[u64], from: usize) -> Option<f64> {
    let start = *values.get(from)? as f64;
    let end = *values.last()? as f64;
    (start > 0.0).then(|| (end - start) / start)
}

/// Runs `skylut soak`.
pub fn run(
    scene_path: Option<PathBuf>,
    quality: Option<crate::scene::Quality>,
    rebakes: u32,
    frames: bool,
    json: bool,
) -> anyhow::Result<ExitCode> {
    let scene = crate::scene::load_with_quality(scene_path.as_deref(), quality)?;
    let context = GpuContext::new()?;
    eprintln!("adapter: {}", context.adapter);
    let base = BakeSettings::from_scene(&scene);
    let mut baker = Baker::new(&context)?;
    let mut renderer = if frames {
        Some(Renderer::new(&context)?)
    } else {
        None
    };
    let mut sequence = Sequence(0x5eed_5eed_5eed_5eed);
    let mut report = SoakReport {
        rebakes,
        frames,
        sampled_at: Vec::new(),
        rss_bytes: Vec::new(),
        device_bytes: Vec::new(),
        bake_ms: Vec::new(),
        rss_growth_after_warm_up: None,
        device_growth_after_warm_up: 0.0,
    };
    let sample = |report: &mut SoakReport, done: u32, baker: &Baker| {
        report.sampled_at.push(done);
        if let Some(rss) = resident_bytes() {
            report.rss_bytes.push(rss);
        }
        report.device_bytes.push(baker.allocated_bytes());
        eprintln!(
            "soak: {done}/{rebakes} re-bakes, resident {:.1} MiB, device tables {:.1} MiB",
            report.rss_bytes.last().copied().unwrap_or(0) as f64 / (1 << 20) as f64,
            baker.allocated_bytes() as f64 / (1 << 20) as f64
        );
    };
    for index in 0..=rebakes {
        let mut atmosphere = scene.atmosphere.clone();
        let mut settings = base.clone();
        let mut frame_scene = scene.clone();
        if index > 0 {
            // The aerosol (every constituent of a Mie-like phase) scattering 0.8 to 1.2 times.
            let factor = 0.8 + 0.4 * sequence.next();
            for constituent in &mut atmosphere.constituents {
                if constituent.phase != crate::atmosphere::PhaseFunction::Rayleigh {
                    for value in &mut constituent.scattering_per_m {
                        *value *= factor;
                    }
                }
            }
            // Every tenth re-bake a table size changes (the tables allocated anew), and back at
            // the next (the last re-bake and every sample keep the scene's sizes).
            if index % 10 == 5 && index != rebakes {
                settings.irradiance_size[0] += 8;
            }
            frame_scene.sun.zenith_deg = 100.0 * sequence.next();
        }
        frame_scene.atmosphere = atmosphere.clone();
        let started = Instant::now();
        baker.bake(&context, &atmosphere, &settings)?;
        report.bake_ms.push(started.elapsed().as_secs_f64() * 1e3);
        if let Some(renderer) = renderer.as_mut() {
            let tables = GpuTables::from_baker(&baker)?;
            let frame_settings = FrameSettings::from_scene(&frame_scene, None);
            let (scattering_a, scattering_b) = crate::gpu::uniforms::table_scattering(&atmosphere);
            renderer.render(
                &context,
                &tables,
                None,
                &frame_settings,
                scattering_a,
                scattering_b,
            )?;
            context.wait_idle()?;
        }
        if index == 0 || index % 100 == 0 || index == rebakes {
            sample(&mut report, index, &baker);
        }
    }
    // Warm-up: the first 100 re-bakes (pipelines compiled, the driver's caches filled), or the
    // first bake of a shorter soak.
    let warm = usize::from(rebakes >= 200);
    report.rss_growth_after_warm_up = growth(&report.rss_bytes, warm);
    report.device_growth_after_warm_up = growth(&report.device_bytes, warm).unwrap_or(0.0);
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{rebakes} re-bakes{}: resident memory {} after warm-up, device tables {:+.2} %; bakes {:.1} ms median",
            if frames { " with a frame each" } else { "" },
            report
                .rss_growth_after_warm_up
                .map_or("unknown".to_string(), |growth| format!("{:+.2} %", growth * 100.0)),
            report.device_growth_after_warm_up * 100.0,
            median(&report.bake_ms)
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted.get(sorted.len() / 2).copied().unwrap_or(0.0)
}
