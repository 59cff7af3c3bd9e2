//! `skylut bench --effects`: what each effect costs. The effects ladder (`plan::effects_ladder`:
//! single Rayleigh sky, then Mie, ozone, multiple scattering, terrain, aerial perspective and
//! shadows added one by one) measured in one run: per step the bake's and the frame's GPU time (median of
//! `--runs`), the terrain generation, and the bytes its plan allocates, each beside the step
//! before. Written as a Markdown table to standard output and, with `--out DIR`, as
//! `DIR/effects.csv` and `DIR/effects.md`.

use crate::bake::{BakeSettings, Baker};
use crate::bench::median;
use crate::gpu::profiler::{PassTiming, TimingSource};
use crate::gpu::uniforms::table_scattering;
use crate::gpu::GpuContext;
use crate::plan::{effects_ladder, Plan};
use crate::render::frame::FrameSettings;
use crate::render::{GpuTables, Renderer};
use crate::terrain::{TerrainGenerator, TerrainParamsGpu, HEIGHTMAP_SIZE};
use anyhow::Context;
use std::path::PathBuf;
use std::process::{Command, ExitCode};

/// Options of `skylut bench --effects`.
pub struct EffectsOptions {
    pub scene: Option<PathBuf>,
    pub out: Option<PathBuf>,
    /// Small tables (those of `luts/earth.toml`) instead of the scene's.
    pub quick: bool,
    pub runs: u32,
    pub width: u32,
    pub height: u32,
}

/// One measured step of the ladder.
struct Step {
    name: &'static str,
    bake_ms: f64,
    frame_ms: f64,
    terrain_ms: f64,
    bake_bytes: u64,
    total_bytes: u64,
}

fn total(passes: &[PassTiming]) -> f64 {
    passes.iter().map(|pass| pass.milliseconds).sum()
}

pub fn run_effects(options: EffectsOptions) -> anyhow::Result<ExitCode> {
    let mut base = crate::scene::load_or_default(options.scene.as_deref())?;
    if options.runs == 0 {
        anyhow::bail!("--runs 0: accepted: at least 1");
    }
    if options.quick {
        let bake = &mut base.bake;
        bake.transmittance_size = [64, 16];
        bake.scattering_size = [8, 16, 32, 8];
        bake.irradiance_size = [32, 8];
        bake.transmittance_samples = 200;
        bake.scattering_samples = 30;
        bake.density_directions = 8;
        bake.transfer_size = [16, 16];
    }
    base.render.width = options.width;
    base.render.height = options.height;
    let ladder = effects_ladder(&base)?;
    let context = GpuContext::new()?;
    Renderer::check_size(&context, options.width, options.height)?;
    let progress = crate::progress::Progress::new(
        "effects",
        "frames",
        Some((ladder.len() as u32 * options.runs) as u64),
    );
    let mut source = TimingSource::GpuTimestamps;
    let mut steps = Vec::new();
    let generator = TerrainGenerator::new(&context)?;
    for (name, scene) in &ladder {
        progress.set_message(*name);
        let plan = Plan::for_scene(scene);
        let settings = BakeSettings::from_scene(scene);
        let terrain = if scene.effects.terrain {
            let (surface, timings) = generator.generate(
                &context,
                TerrainParamsGpu::new(&scene.terrain, 0.0, HEIGHTMAP_SIZE),
                None,
            )?;
            Some((surface, total(&timings)))
        } else {
            None
        };
        let (mut bakes, mut frames) = (Vec::new(), Vec::new());
        let mut renderer = Renderer::new(&context)?;
        let frame_settings =
            FrameSettings::from_scene(scene, terrain.as_ref().map(|(surface, _)| &surface.params));
        let (a, b) = table_scattering(&scene.atmosphere);
        for _ in 0..options.runs {
            // A new baker each run: a whole bake, not the bake graph's no-op.
            let mut baker = Baker::new(&context)?;
            let report = baker.bake(&context, &scene.atmosphere, &settings)?;
            if let Some(pass) = report.runs.iter().flat_map(|run| run.passes.iter()).next() {
                source = pass.source;
            }
            bakes.push(report.total_milliseconds());
            let tables = GpuTables::from_baker(&baker)?;
            // The first frame includes pipeline compilation on some drivers: render one first.
            renderer.render(
                &context,
                &tables,
                terrain.as_ref().map(|(surface, _)| surface),
                &frame_settings,
                a,
                b,
            )?;
            let timings = renderer.render(
                &context,
                &tables,
                terrain.as_ref().map(|(surface, _)| surface),
                &frame_settings,
                a,
                b,
            )?;
            frames.push(total(&timings));
            progress.inc(1);
        }
        steps.push(Step {
            name,
            bake_ms: median(bakes),
            frame_ms: median(frames),
            terrain_ms: terrain.map_or(0.0, |(_, ms)| ms),
            bake_bytes: plan.bake_bytes(),
            total_bytes: plan.total_bytes(),
        });
    }
    progress.finish();
    use crate::units::mebibytes;
    let ratio = |now: f64, before: Option<f64>| {
        before
            .filter(|before| *before > 0.0)
            .map_or("—".to_string(), |before| format!("×{:.2}", now / before))
    };
    let settings = BakeSettings::from_scene(&ladder[ladder.len() - 1].1);
    let mut markdown = format!(
        "Effects ladder on {}, {} × {} frames, tables {:?} (ν, μs, μ, r) with {} where on; median of {} runs; times from {}.\n\n",
        context.adapter,
        options.width,
        options.height,
        settings.scattering_size,
        settings.orders_text(),
        options.runs,
        source.label()
    );
    markdown.push_str("| step | bake (ms) | vs previous | frame (ms) | vs previous | terrain generation (ms) | bake memory (MiB) | all buffers (MiB) |\n|---|---|---|---|---|---|---|---|\n");
    let mut csv = String::from("step,bake_ms,frame_ms,terrain_ms,bake_bytes,total_bytes,width,height,runs,timing_source,adapter\n");
    let mut previous: Option<&Step> = None;
    for step in &steps {
        markdown.push_str(&format!(
            "| {} | {:.1} | {} | {:.1} | {} | {:.1} | {:.1} | {:.1} |\n",
            step.name,
            step.bake_ms,
            ratio(step.bake_ms, previous.map(|before| before.bake_ms)),
            step.frame_ms,
            ratio(step.frame_ms, previous.map(|before| before.frame_ms)),
            step.terrain_ms,
            mebibytes(step.bake_bytes),
            mebibytes(step.total_bytes)
        ));
        csv.push_str(&format!(
            "\"{}\",{},{},{},{},{},{},{},{},\"{}\",\"{}\"\n",
            step.name,
            step.bake_ms,
            step.frame_ms,
            step.terrain_ms,
            step.bake_bytes,
            step.total_bytes,
            options.width,
            options.height,
            options.runs,
            source.label(),
            context.adapter
        ));
        previous = Some(step);
    }
    print!("{markdown}");
    if let Some(folder) = options.out {
        std::fs::create_dir_all(&folder)
            .with_context(|| format!("cannot create the folder {}", folder.display()))?;
        for (name, text) in [("effects.csv", &csv), ("effects.md", &markdown)] {
            let path = folder.join(name);
            crate::files::write_atomically(&path, text.as_bytes())
                .with_context(|| format!("cannot write {}", path.display()))?;
            eprintln!("wrote {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Options of `skylut bench` (the accuracy-versus-time sweep).
pub struct SweepCommand {
    pub scene: Option<PathBuf>,
    pub out: Option<PathBuf>,
    pub quick: bool,
    pub runs: u32,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub accuracy: Option<u32>,
    pub cache: Option<PathBuf>,
    pub wavelengths: Option<Vec<usize>>,
    pub spectral_only: bool,
    pub techniques_only: bool,
    pub only: Option<OnlyKnob>,
    /// `--only speed`: the orders and precisions to time, and Bruneton's binary.
    pub orders: Option<Vec<u32>>,
    pub precisions: Option<Vec<String>>,
    pub peer: Option<PathBuf>,
    pub no_peer: bool,
    /// An earlier sweep's results.csv, whose Pareto front the plot draws beside the new one.
    pub previous: Option<PathBuf>,
}

/// A knob `skylut bench --only` measures alone, against the baseline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OnlyKnob {
    /// The f16 storages.
    Precision,
    /// The geometric tail of the orders.
    Tail,
    /// The three quality presets at their own table sizes (the baseline is `balanced`).
    Presets,
    /// The scattering table's r slices at the scene's own sizes (the baseline: all of them),
    /// over the ground rays: what `camera.ground_bound` may drop.
    Ground,
    /// skylut's bake against Bruneton's 2017 implementation, process by process, at the
    /// side-by-side harness's sizes (`bench::speed`).
    Speed,
    /// skylut's steady frame against Bruneton's demo frame, process by process, through the
    /// shared harness `shared/peers/bruneton/frames_side_by_side.sh` (`render --frames`),
    /// written to OUT/frame/.
    Frame,
    /// The cloud march's steps, light steps and octaves against the cloud reference (Monte
    /// Carlo through the CPU twin of the field), with the pass's time (`bench::clouds`), written
    /// to OUT/clouds/.
    Clouds,
    /// Fog in the tables and in the light pass against the reference of the atmosphere with the
    /// fog as a constituent, with the frame's and the bake's time (`bench::fog`), written to
    /// OUT/fog/.
    Fog,
}

pub fn run_sweep(command: SweepCommand) -> anyhow::Result<ExitCode> {
    use crate::bench::{self, rays::RaySet, report, SweepOptions};
    let scene = crate::scene::load_or_default(command.scene.as_deref())?;
    let out = command
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/bench"));
    let command_previous = command.previous.clone();
    if let Some(path) = &command_previous {
        anyhow::ensure!(
            path.is_file(),
            "--previous {}: no such file (an earlier sweep's results.csv)",
            path.display()
        );
    }
    let accuracy = command
        .accuracy
        .unwrap_or(if command.quick { 0 } else { 1 });
    if accuracy > 3 {
        anyhow::bail!("--accuracy {accuracy}: accepted: 0 to 3");
    }
    if command.only == Some(OnlyKnob::Speed) {
        return run_speed(command, out, accuracy);
    }
    if command.only == Some(OnlyKnob::Frame) {
        return run_frame(&command, &out);
    }
    if command.only == Some(OnlyKnob::Clouds) {
        let context = GpuContext::new()?;
        bench::clouds::run(&context, &out, command.quick, command.runs.max(1))?;
        return Ok(ExitCode::SUCCESS);
    }
    if command.only == Some(OnlyKnob::Fog) {
        let context = GpuContext::new()?;
        bench::fog::run(&context, &out, command.quick, command.runs.max(1), accuracy)?;
        return Ok(ExitCode::SUCCESS);
    }
    if command.orders.is_some()
        || command.precisions.is_some()
        || command.peer.is_some()
        || command.no_peer
    {
        anyhow::bail!("--orders, --precisions, --peer and --no-peer go with --only speed");
    }
    let context = GpuContext::new()?;
    let base = bench::fixed_orders(
        &context,
        &scene.atmosphere,
        &bench::base_settings(&scene, command.quick),
    )?;
    let (groups, baseline) = if command.spectral_only || command.techniques_only {
        // The baseline's bake alone.
        (
            vec![bench::Group::single(
                base.clone(),
                bench::Knob::Baseline,
                "baseline",
            )],
            0,
        )
    } else if command.only == Some(OnlyKnob::Presets) {
        bench::preset_groups(&scene)
    } else if command.only == Some(OnlyKnob::Ground) {
        (bench::ground_groups(&scene), 0)
    } else if let Some(knob) = command.only {
        let mut groups = vec![bench::Group::single(
            base.clone(),
            bench::Knob::Baseline,
            "baseline",
        )];
        groups.extend(match knob {
            OnlyKnob::Precision => bench::precision_groups(&base),
            OnlyKnob::Tail => bench::tail_groups(&base),
            OnlyKnob::Presets
            | OnlyKnob::Ground
            | OnlyKnob::Speed
            | OnlyKnob::Frame
            | OnlyKnob::Clouds
            | OnlyKnob::Fog => Vec::new(),
        });
        (groups, 0)
    } else {
        bench::standard_groups(&base, command.quick)
    };
    let mut wavelength_counts = if command.techniques_only || command.only.is_some() {
        Vec::new()
    } else {
        command.wavelengths.unwrap_or_else(|| {
            if command.quick {
                vec![3, 16]
            } else {
                vec![3, 4, 8, 12, 16]
            }
        })
    };
    // 0: no spectral bakes.
    wavelength_counts.retain(|&count| count != 0);
    if let Some(&count) = wavelength_counts
        .iter()
        .find(|&&count| !(1..=64).contains(&count))
    {
        anyhow::bail!("--wavelengths {count}: accepted: 1 to 64 wavelengths");
    }
    let (default_width, default_height) = if command.quick {
        (480, 270)
    } else {
        (1920, 1080)
    };
    let options = SweepOptions {
        scene,
        set: if command.only == Some(OnlyKnob::Ground) {
            RaySet::Ground
        } else if command.quick {
            RaySet::Quick
        } else {
            RaySet::Full
        },
        reference_accuracy: accuracy,
        runs: command.runs,
        width: command.width.unwrap_or(default_width),
        height: command.height.unwrap_or(default_height),
        cache: Some(command.cache.unwrap_or_else(|| out.join("reference-cache"))),
        groups,
        baseline,
        frames: true,
        wavelength_counts,
        techniques: if command.spectral_only || command.only.is_some() {
            Vec::new()
        } else {
            bench::techniques::standard_techniques(command.quick)
        },
        aerial: if command.spectral_only || command.only.is_some() {
            Vec::new()
        } else {
            bench::techniques::standard_aerial_techniques(command.quick)
        },
    };
    let sweep = bench::run(&context, &options)?;
    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create the folder {}", out.display()))?;
    let markdown = report::markdown(&sweep);
    let previous = match &command_previous {
        Some(path) => Some(
            bench::plot::previous_front(
                &std::fs::read_to_string(path)
                    .with_context(|| format!("--previous {}: cannot read it", path.display()))?,
            )
            .with_context(|| format!("--previous {}", path.display()))?,
        ),
        None => None,
    };
    let mut files = vec![
        ("results.csv", report::csv(&sweep).into_bytes()),
        ("report.md", markdown.clone().into_bytes()),
        (
            "accuracy_vs_time.png",
            bench::plot::accuracy_vs_time_png(&sweep, previous.as_ref())?,
        ),
    ];
    if !sweep.techniques.is_empty() {
        files.push(("techniques.png", bench::plot::techniques_png(&sweep)?));
    }
    for (name, bytes) in files {
        let path = out.join(name);
        crate::files::write_atomically(&path, &bytes)
            .with_context(|| format!("cannot write {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    print!("{markdown}");
    Ok(ExitCode::SUCCESS)
}

/// `skylut bench --only speed`: checks its options, then times the configurations.
/// The shared Bruneton harness's folder: `SKYLUT_BRUNETON_HARNESS`, else
/// `../shared/peers/bruneton` from the working folder or from the checkout.
fn bruneton_harness() -> Option<PathBuf> {
    [
        std::env::var_os("SKYLUT_BRUNETON_HARNESS").map(PathBuf::from),
        Some(PathBuf::from("../shared/peers/bruneton")),
        Some(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/peers/bruneton")),
    ]
    .into_iter()
    .flatten()
    .find(|folder| folder.join("frames_side_by_side.sh").is_file())
}

/// `bench --only frame`: bakes Bruneton's tables with this binary (`bake --format bruneton
/// --bruneton-transmittance f16`: his frame program reads every file as halves), runs the shared
/// frame harness with them for `--runs` rounds (its progress on stderr), and copies its summary
/// and records into OUT/frame/; the tables, logs, pictures and caches (30 MB) stay in a scratch
/// folder, whose path it prints.
fn run_frame(command: &SweepCommand, out: &std::path::Path) -> anyhow::Result<ExitCode> {
    if command.runs == 0 {
        anyhow::bail!("--runs 0: accepted: at least 1 round");
    }
    let harness = bruneton_harness().context(
        "the frame harness (shared/peers/bruneton/frames_side_by_side.sh) was not found beside the checkout; set SKYLUT_BRUNETON_HARNESS to its folder",
    )?;
    let skylut = std::env::current_exe().context("cannot find this skylut binary")?;
    let folder = out.join("frame");
    let scratch = std::env::temp_dir().join(format!("skylut-bench-frame-{}", std::process::id()));
    let tables = scratch.join("tables");
    let run = scratch.join("run");
    std::fs::create_dir_all(&folder)
        .with_context(|| format!("cannot create {}", folder.display()))?;
    let to_stderr = || std::process::Stdio::from(std::io::stderr());
    eprintln!("frame: baking Bruneton's tables into {}", tables.display());
    let baked = Command::new(&skylut)
        .arg("bake")
        .arg(harness.join("scenes/bruneton_o4_f16.toml"))
        .arg("--out")
        .arg(&tables)
        .args(["--format", "bruneton", "--bruneton-transmittance", "f16"])
        .stdout(to_stderr())
        .status()
        .context("cannot run skylut bake")?;
    anyhow::ensure!(
        baked.success(),
        "skylut bake of Bruneton's tables failed ({baked})"
    );
    let status = Command::new("bash")
        .arg(harness.join("frames_side_by_side.sh"))
        .args(["-k", &command.runs.to_string(), "-f", "5", "-o"])
        .arg(&run)
        .env("TABLES", &tables)
        .env("SKYLUT", &skylut)
        .stdout(to_stderr())
        .status()
        .context("cannot run bash frames_side_by_side.sh")?;
    anyhow::ensure!(
        status.success(),
        "the frame harness failed ({status}); its logs are in {}",
        run.join("logs").display()
    );
    for file in ["summary.md", "runs.csv", "frames.csv", "meta.txt"] {
        std::fs::copy(run.join(file), folder.join(file))
            .with_context(|| format!("the harness wrote no {file} in {}", run.display()))?;
        println!("{}", folder.join(file).display());
    }
    eprintln!(
        "frame: the harness's logs and pictures are in {}",
        run.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn run_speed(command: SweepCommand, out: PathBuf, accuracy: u32) -> anyhow::Result<ExitCode> {
    use crate::bench::speed::{self, SpeedOptions};
    use crate::scene::Precision;
    let orders = command.orders.unwrap_or_else(|| vec![2, 4, 8]);
    if let Some(&bad) = orders.iter().find(|&&order| !(2..=16).contains(&order)) {
        anyhow::bail!("--orders {bad}: accepted: 2 to 16 (Bruneton's Init takes at least 2)");
    }
    let precisions = command
        .precisions
        .unwrap_or_else(|| vec!["f16".to_string(), "f32".to_string()])
        .iter()
        .map(|name| match name.as_str() {
            "f16" => Ok(Precision::F16),
            "f32" => Ok(Precision::F32),
            other => Err(anyhow::anyhow!("--precisions {other}: accepted: f16, f32")),
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    if command.runs == 0 {
        anyhow::bail!("--runs 0: accepted: at least 1");
    }
    let peer = if command.no_peer {
        None
    } else {
        command.peer.clone().or_else(speed::default_peer)
    };
    if let Some(peer) = &peer {
        anyhow::ensure!(
            peer.is_file(),
            "--peer {}: no such file (build it with shared/peers/bruneton/build_bruneton.sh)",
            peer.display()
        );
    }
    let context = GpuContext::new()?;
    let options = SpeedOptions {
        orders,
        precisions,
        runs: command.runs,
        peer,
        cache: command
            .cache
            .clone()
            .unwrap_or_else(|| out.join("reference-cache")),
        out,
        accuracy,
    };
    if options.peer.is_none() {
        eprintln!(
            "{}: timing skylut alone",
            if command.no_peer {
                "--no-peer"
            } else {
                "Bruneton's bruneton_bench not found (build it with shared/peers/bruneton/build_bruneton.sh, or give --peer)"
            }
        );
    }
    let results = speed::run(&context, &options)?;
    let commit = Command::new("git")
        .args(["describe", "--always", "--dirty"])
        .output()
        .ok()
        .filter(|output| output.status.success())
        .map_or_else(
            || "an unknown commit".to_string(),
            |output| format!("commit {}", String::from_utf8_lossy(&output.stdout).trim()),
        );
    let text = speed::write(
        &results,
        &options,
        &speed::machine(&context),
        &commit,
        &crate::bench::report::today(),
    )?;
    print!("{text}");
    Ok(ExitCode::SUCCESS)
}
