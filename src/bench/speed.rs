//! `skylut bench --only speed`: skylut's bake against Bruneton's 2017 implementation, process by
//! process, on the configurations of the side-by-side harness (`shared/peers/bruneton/`):
//! transmittance 256 × 64, scattering 8 × 32 × 128 × 32, irradiance 64 × 16, 500 transmittance
//! and 50 scattering samples, 16 density directions, no geometric tail, Mie in alpha, at 2, 4
//! and 8 orders, with the 3D tables stored as f16 (Bruneton's demo) or every table f32
//! (`bruneton_bench --f32`).
//!
//! Each configuration runs as its own process, alternating the engines, `--runs` times: skylut
//! as `skylut bake SCENE` (this binary, the scene written next to the results), Bruneton as
//! `bruneton_bench --orders N [--f32] --readback` where that binary exists (`--peer`; the
//! harness's `build_bruneton.sh` builds it). Each process's wall time is the time from spawn to
//! exit, its CPU time the user + system time the OS accounts to it (getrusage of the children);
//! both include device or context creation, every shader compile and JIT (Mesa's on-disk
//! shader cache is off for both, as in the harness), the bake and a readback of the tables
//! checked finite and non-negative. Medians are reported, with skylut's error against the f64
//! reference (the sweep's full ray set) for each configuration.

use crate::bake::{BakeSettings, Baker};
use crate::bench::errors::{self, Errors};
use crate::bench::median;
use crate::bench::rays::{ray_set, reference_answers, RaySet};
use crate::gpu::GpuContext;
use crate::lut::LutData;
use crate::scene::{Precision, Scene};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// One configuration of the harness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedConfiguration {
    pub orders: u32,
    /// F16: the 3D tables (and irradiance) stored as f16, transmittance f32, sun zenith to 102°
    /// (Bruneton's demo); F32: every table f32, sun zenith to 120° (`--f32`).
    pub precision: Precision,
}

impl SpeedConfiguration {
    /// The scene file skylut bakes for it: the harness's `scenes/bruneton_oN_PREC.toml`.
    pub fn scene_text(&self) -> String {
        let (max_sun_zenith, scattering) = match self.precision {
            Precision::F16 => (102, "f16"),
            Precision::F32 => (120, "f32"),
        };
        format!(
            "# Bruneton 2017's Model::Init({orders}) sizes and samples (atmosphere/constants.h, functions.glsl), written by\n\
             # `skylut bench --only speed`: the side-by-side harness's scenes/bruneton_o{orders}_{scattering}.toml.\n\
             [atmosphere]\npreset = \"earth\"\n\n[bake]\nscattering_orders = {orders}\ntransmittance_size = [256, 64]\n\
             scattering_size = [8, 32, 128, 32]\nirradiance_size = [64, 16]\ntransmittance_samples = 500\nscattering_samples = 50\n\
             density_directions = 16\ngeometric_tail = false\nmie_in_alpha = true\nmax_sun_zenith_deg = {max_sun_zenith}\n\
             transmittance_precision = \"f32\"\nscattering_precision = \"{scattering}\"\n",
            orders = self.orders,
        )
    }

    pub fn name(&self) -> String {
        format!("{} orders, {}", self.orders, self.precision.name())
    }
}

/// Wall and CPU seconds of one process.
#[derive(Clone, Copy, Debug)]
pub struct ProcessTime {
    pub wall_s: f64,
    pub cpu_s: f64,
}

/// What one configuration measured.
#[derive(Clone, Debug)]
pub struct SpeedResult {
    pub configuration: SpeedConfiguration,
    pub skylut: Vec<ProcessTime>,
    /// Empty without the peer.
    pub bruneton: Vec<ProcessTime>,
    pub errors: Errors,
}

impl SpeedResult {
    fn median(times: &[ProcessTime], pick: fn(&ProcessTime) -> f64) -> f64 {
        if times.is_empty() {
            f64::NAN
        } else {
            median(times.iter().map(pick).collect())
        }
    }

    pub fn skylut_wall(&self) -> f64 {
        Self::median(&self.skylut, |time| time.wall_s)
    }

    pub fn skylut_cpu(&self) -> f64 {
        Self::median(&self.skylut, |time| time.cpu_s)
    }

    pub fn bruneton_wall(&self) -> f64 {
        Self::median(&self.bruneton, |time| time.wall_s)
    }

    pub fn bruneton_cpu(&self) -> f64 {
        Self::median(&self.bruneton, |time| time.cpu_s)
    }
}

/// Options of the speed run.
pub struct SpeedOptions {
    pub orders: Vec<u32>,
    pub precisions: Vec<Precision>,
    pub runs: u32,
    /// Bruneton's `bruneton_bench`, if it exists.
    pub peer: Option<PathBuf>,
    pub out: PathBuf,
    pub accuracy: u32,
    pub cache: PathBuf,
}

/// The peer's binary where the harness's `build_bruneton.sh` puts it, if it is there.
pub fn default_peer() -> Option<PathBuf> {
    let base = std::env::var_os("TMPDIR")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    let path = base.join("bruneton-build").join("bruneton_bench");
    path.is_file().then_some(path)
}

/// CPU seconds (user + system) the OS has accounted to this process's waited-for children.
#[cfg(unix)]
fn children_cpu_seconds() -> f64 {
    // SAFETY: getrusage writes one rusage struct, which lives on this stack frame.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut usage) };
    let seconds = |time: libc::timeval| time.tv_sec as f64 + time.tv_usec as f64 * 1e-6;
    seconds(usage.ru_utime) + seconds(usage.ru_stime)
}

#[cfg(not(unix))]
fn children_cpu_seconds() -> f64 {
    f64::NAN
}

/// Runs `command` to its end, its output to `log`; its wall and CPU time.
fn time_process(mut command: Command, log: &Path) -> anyhow::Result<ProcessTime> {
    let log_file = std::fs::File::create(log)?;
    command
        .stdout(log_file.try_clone()?)
        .stderr(log_file)
        .env("MESA_SHADER_CACHE_DISABLE", "true");
    let cpu_before = children_cpu_seconds();
    let start = Instant::now();
    let status = command
        .status()
        .map_err(|error| anyhow::anyhow!("cannot run {command:?}: {error}"))?;
    let wall_s = start.elapsed().as_secs_f64();
    let cpu_s = children_cpu_seconds() - cpu_before;
    anyhow::ensure!(
        status.success(),
        "{command:?} failed ({status}); its output is in {}",
        log.display()
    );
    Ok(ProcessTime { wall_s, cpu_s })
}

/// The configurations of `options`, in the order they are measured.
pub fn configurations(options: &SpeedOptions) -> Vec<SpeedConfiguration> {
    options
        .precisions
        .iter()
        .flat_map(|&precision| {
            options
                .orders
                .iter()
                .map(move |&orders| SpeedConfiguration { orders, precision })
        })
        .collect()
}

/// Measures every configuration: the reference first (computed once, cached), then the timed
/// processes, then skylut's error of each configuration in this process.
pub fn run(context: &GpuContext, options: &SpeedOptions) -> anyhow::Result<Vec<SpeedResult>> {
    let scenes = options.out.join("scenes");
    let logs = options.out.join("logs");
    std::fs::create_dir_all(&scenes)?;
    std::fs::create_dir_all(&logs)?;
    let skylut = std::env::current_exe()?;
    let configurations = configurations(options);
    // The reference before any timing, so that its threads do not load the machine.
    let earth = Scene::default_scene().atmosphere;
    let rays = ray_set(&earth, RaySet::Full);
    let (reference, _) = reference_answers(&earth, &rays, options.accuracy, Some(&options.cache))?;
    let progress = crate::progress::Progress::new(
        "speed",
        "runs",
        Some(configurations.len() as u64 * options.runs as u64),
    );
    let mut results = Vec::new();
    for configuration in configurations {
        let tag = format!(
            "o{}_{}",
            configuration.orders,
            configuration.precision.name()
        );
        let scene_path = scenes.join(format!("bruneton_{tag}.toml"));
        std::fs::write(&scene_path, configuration.scene_text())?;
        progress.set_message(configuration.name());
        let mut result = SpeedResult {
            configuration,
            skylut: Vec::new(),
            bruneton: Vec::new(),
            errors: Errors::default(),
        };
        for run in 0..options.runs {
            let mut command = Command::new(&skylut);
            command.arg("bake").arg(&scene_path);
            result.skylut.push(time_process(
                command,
                &logs.join(format!("skylut_{tag}_run{run}.log")),
            )?);
            if let Some(peer) = &options.peer {
                let mut command = Command::new(peer);
                command.args([
                    "--orders",
                    &configuration.orders.to_string(),
                    "--readback",
                    "--quiet",
                ]);
                if configuration.precision == Precision::F32 {
                    command.arg("--f32");
                }
                result.bruneton.push(time_process(
                    command,
                    &logs.join(format!("bruneton_{tag}_run{run}.log")),
                )?);
            }
            progress.inc(1);
        }
        results.push(result);
    }
    progress.finish();
    for result in &mut results {
        let scene = Scene::parse(&result.configuration.scene_text(), "speed.toml")?;
        let mut baker = Baker::new(context)?;
        baker.bake(
            context,
            &scene.atmosphere,
            &BakeSettings::from_scene(&scene),
        )?;
        let tables = LutData::read_back(context, &baker, &scene.atmosphere)?;
        result.errors = errors::measure(&tables, &scene.atmosphere, &reference);
    }
    Ok(results)
}

/// The machine the numbers came from: processor, cores, the adapter and its driver.
pub fn machine(context: &GpuContext) -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|line| line.starts_with("model name"))
                .and_then(|line| line.split(':').nth(1))
                .map(|name| name.trim().to_string())
        })
        .unwrap_or_else(|| "unknown processor".to_string());
    let cores = std::thread::available_parallelism().map_or(0, |cores| cores.get());
    let threads = std::env::var("LP_NUM_THREADS").unwrap_or_else(|_| "Mesa's default".to_string());
    format!(
        "{cpu}, {cores} cores; adapter {}; LP_NUM_THREADS {threads}",
        context.adapter
    )
}

fn seconds(value: f64) -> String {
    if value.is_finite() {
        format!("{value:.1}")
    } else {
        "—".to_string()
    }
}

fn ratio(a: f64, b: f64) -> String {
    if a.is_finite() && b.is_finite() && b > 0.0 {
        format!("{:.3}", a / b)
    } else {
        "—".to_string()
    }
}

/// `speed.csv`: one row per configuration and engine run, then the medians as Markdown in
/// `speed.md`.
pub fn write(
    results: &[SpeedResult],
    options: &SpeedOptions,
    machine: &str,
    commit: &str,
    date: &str,
) -> anyhow::Result<String> {
    let mut csv = String::from("orders,precision,engine,run,wall_s,cpu_s\n");
    for result in results {
        for (engine, times) in [("skylut", &result.skylut), ("bruneton", &result.bruneton)] {
            for (run, time) in times.iter().enumerate() {
                let _ = writeln!(
                    csv,
                    "{},{},{engine},{run},{:.3},{:.3}",
                    result.configuration.orders,
                    result.configuration.precision.name(),
                    time.wall_s,
                    time.cpu_s
                );
            }
        }
    }
    crate::files::write_atomically(&options.out.join("speed.csv"), csv.as_bytes())?;
    let mut text = String::new();
    let _ = writeln!(text, "# skylut against Bruneton 2017, process by process\n");
    let _ = writeln!(text, "`skylut bench --only speed` at {commit}, {date}; {machine}. Median of {} runs per engine and configuration, the engines alternating, each a process of its own with Mesa's shader cache off: wall and CPU (user + system) seconds of the whole process (device or context, every shader compile and JIT, the bake, a readback checked finite and non-negative). Bruneton: `bruneton_bench` (his `atmosphere/model.cc`, unmodified, OpenGL on llvmpipe){}. Sizes and samples of the side-by-side harness (`shared/peers/bruneton/`): transmittance 256 × 64, scattering 8 × 32 × 128 × 32, irradiance 64 × 16, 500 and 50 samples, 16 density directions, Mie in alpha, no geometric tail; f16: the 3D tables stored as halves (sun zenith to 102°), f32: every table f32 (to 120°). Error: skylut's worst channel's RMS relative radiance error over the bench's main rays against the f64 reference (accuracy level {}), with the horizon and twilight rays' own.\n", options.runs, if options.peer.is_some() { "" } else { " — not built on this machine, so its columns are empty" }, options.accuracy);
    let _ = writeln!(text, "| orders | tables | skylut wall s | skylut CPU s | Bruneton wall s | Bruneton CPU s | CPU ratio | wall ratio | error | horizon | twilight |");
    let _ = writeln!(text, "|---|---|---|---|---|---|---|---|---|---|---|");
    for result in results {
        let percent = |value: f64| format!("{:.2} %", value * 100.0);
        let _ = writeln!(
            text,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            result.configuration.orders,
            result.configuration.precision.name(),
            seconds(result.skylut_wall()),
            seconds(result.skylut_cpu()),
            seconds(result.bruneton_wall()),
            seconds(result.bruneton_cpu()),
            ratio(result.skylut_cpu(), result.bruneton_cpu()),
            ratio(result.skylut_wall(), result.bruneton_wall()),
            percent(result.errors.main.worst_rms()),
            percent(result.errors.horizon.worst_rms()),
            percent(result.errors.twilight.worst_rms()),
        );
    }
    let _ = writeln!(text, "\nRatios are skylut's over Bruneton's: below 1, skylut is faster. Raw runs: `speed.csv`; the scenes skylut baked: `scenes/`; every process's output: `logs/`.");
    crate::files::write_atomically(&options.out.join("speed.md"), text.as_bytes())?;
    Ok(text)
}
