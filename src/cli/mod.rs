//! The command line: parses arguments and hands each subcommand to the library.

mod bake;
mod bench;
mod check;
mod progress;
pub mod query;
pub mod render;
pub mod soak;

use crate::scene::{load_with_quality, Quality, Scene};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(name = "skylut", version, about = "A precomputed-LUT atmosphere engine: bake, render, measure.", long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the interactive viewer on a scene.
    ///
    /// The window draws from the table cache when it holds the scene's tables, bakes them step
    /// by step otherwise while it stays responsive, and re-bakes when a slider moves a
    /// coefficient.
    View {
        /// The scene file (TOML, docs/scenes.md); the default scene when omitted.
        scene: Option<PathBuf>,
        /// Bake with a quality preset's tables (fast, balanced, reference-grade) instead of the
        /// scene's `[bake]` sizes, samples and orders.
        #[arg(long, value_enum)]
        quality: Option<Quality>,
        /// Scripted mode: after the first bake, render this many frames in the window, then exit.
        #[arg(long)]
        frames: Option<u32>,
        /// Scripted mode: write the last frame here (.png or .exr), with the scene as .toml.
        #[arg(long, requires = "frames")]
        screenshot: Option<PathBuf>,
        /// Scripted mode: change the Mie scattering scale every frame (a dragged slider) and
        /// print the median and worst frame time.
        #[arg(long, requires = "frames")]
        stress: bool,
    },
    /// Render one frame headless to a PNG or an EXR.
    ///
    /// FILE.png is tone mapped sRGB; FILE.exr holds the linear radiance in R, G, B, the
    /// coverage in A (1) and the distance to the surface hit in Z (metres, +inf for the sky).
    /// The options override the scene's values. Tables come from --tables, the table cache, or
    /// a bake (stored in the cache).
    Render {
        /// The scene file (TOML, docs/scenes.md); the default scene when omitted.
        scene: Option<PathBuf>,
        /// Bake with a quality preset's tables (fast, balanced, reference-grade) instead of the
        /// scene's `[bake]` sizes, samples and orders.
        #[arg(long, value_enum)]
        quality: Option<Quality>,
        /// The frame to write: a file name ending in .png or .exr (checked before any GPU work).
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        overrides: render::FrameOverrides,
        /// Render from the table set in this folder (written by `bake --out`) instead of baking;
        /// the set's atmosphere replaces the scene's.
        #[arg(long)]
        tables: Option<PathBuf>,
        /// Bake even when the table cache holds the scene's tables, and do not store them.
        #[arg(long)]
        no_cache: bool,
    },
    /// Bake the tables a scene needs, print each step's time, and export or cache them.
    ///
    /// With --out DIR the set is written there as OpenEXR files with a manifest
    /// (docs/tables.md), or with --format bruneton as the half-float files of Bruneton's
    /// conventions that his shaders and three-geospatial's loader read; without --out, into the
    /// table cache, where render, view and query find it.
    Bake {
        /// The scene file (TOML, docs/scenes.md); the default scene when omitted.
        scene: Option<PathBuf>,
        /// Bake with a quality preset's tables (fast, balanced, reference-grade) instead of the
        /// scene's `[bake]` sizes, samples and orders.
        #[arg(long, value_enum)]
        quality: Option<Quality>,
        /// Export the set into this folder (made if missing) instead of the table cache.
        #[arg(long)]
        out: Option<PathBuf>,
        /// The files --out writes: skylut's OpenEXR set with its manifest, or Bruneton 2017's
        /// conventions (T, solar irradiance folded in, combined scattering; RGBA f16 .bin and
        /// bruneton.json).
        #[arg(long, value_enum, default_value_t = bake::ExportFormat::Skylut, requires = "out")]
        format: bake::ExportFormat,
        /// With --format bruneton: the transmittance file's storage, f32 as his model keeps it,
        /// or f16 for three-geospatial's loader.
        #[arg(long, value_enum, default_value_t = bake::TransmittanceStorage::F32)]
        bruneton_transmittance: bake::TransmittanceStorage,
        /// Split the bake into steps of this many r slices of the scattering tables as the viewer
        /// does (1 on a software adapter, 8 on a GPU; its transmittance pass not compiled for
        /// the atmosphere), so that each step prints its own time.
        #[arg(long)]
        slices_per_step: Option<u32>,
        /// Bake twice in one process, the first time with every constituent named "mie"
        /// scattering 1 % more: the second bake is a re-bake as the viewer's when a slider moves
        /// an aerosol coefficient (pipelines compiled, every node re-baked).
        #[arg(long)]
        rebake: bool,
    },
    /// Re-bake a scene's tables many times in one process and report whether memory stays flat.
    ///
    /// Each re-bake moves the sun, scales the aerosol's scattering by 0.8 to 1.2 (a fixed
    /// pseudo-random sequence) and, every tenth, changes a table size for one re-bake. Prints
    /// the resident memory and the device's table memory at the start, every 100 re-bakes and
    /// the end, their growth after warm-up and the median bake time; progress on stderr.
    Soak {
        /// The scene file (TOML, docs/scenes.md); the default scene when omitted.
        scene: Option<PathBuf>,
        /// Bake with a quality preset's tables instead of the scene's `[bake]`.
        #[arg(long, value_enum)]
        quality: Option<Quality>,
        /// Re-bakes after the first bake.
        #[arg(long, default_value_t = 100)]
        rebakes: u32,
        /// Draw a frame (the scene's render size) after each bake.
        #[arg(long)]
        frames: bool,
        /// Print JSON: `rss_bytes`, `device_bytes`, `sampled_at`, `bake_ms`, the growths.
        #[arg(long)]
        json: bool,
    },
    /// Compare two table sets (or two table files): errors per table and channel.
    ///
    /// Per table and channel the max, mean and RMS of absolute and relative error, where the
    /// maxima sit, and NaN/Inf counts. Exit status: 0 within --tolerance (or without one), 1
    /// over it, 2 when the comparison could not be made (a missing or corrupt file).
    Diff {
        /// The first set: a folder written by `bake --out`, or one .exr table file.
        a: PathBuf,
        /// The second set, of the same kind as A; errors are relative to B.
        b: PathBuf,
        /// Exit with status 1 when any relative error exceeds this (or any texel is NaN/Inf).
        #[arg(long)]
        tolerance: Option<f64>,
        /// Write PNG heat maps of the relative error (per table, per depth slice) here.
        #[arg(long)]
        heatmap: Option<PathBuf>,
        /// Print the report as JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Radiance and transmittance of given rays, from the tables or the f64 reference, as CSV.
    ///
    /// From the tables (baked first with the scene's `[bake]` settings, or --tables) or the f64
    /// reference: one row per ray and channel with the ray's columns, then
    /// channel,wavelength_nm,radiance,radiance_error,transmittance (radiance_error is NaN for
    /// the tables, which carry no error estimate). Progress goes to stderr.
    Query {
        /// The scene file (TOML, docs/scenes.md); the default scene when omitted.
        scene: Option<PathBuf>,
        /// Bake with a quality preset's tables (fast, balanced, reference-grade) instead of the
        /// scene's `[bake]` sizes, samples and orders.
        #[arg(long, value_enum)]
        quality: Option<Quality>,
        /// Answer from the f64 reference (quadrature for single scattering, Monte Carlo for
        /// the rest) instead of the tables.
        #[arg(long)]
        reference: bool,
        /// A CSV of rays with the header
        /// altitude_m,view_zenith_deg,view_azimuth_deg,sun_zenith_deg,sun_azimuth_deg and
        /// optionally distance_m (aerial perspective to the point at that distance; a row may
        /// leave it empty).
        #[arg(long)]
        rays: Option<PathBuf>,
        /// Camera altitude above the ground, metres (one ray).
        #[arg(long, allow_hyphen_values = true)]
        altitude_m: Option<f64>,
        /// View zenith angle, degrees (one ray).
        #[arg(long)]
        view_zenith_deg: Option<f64>,
        /// View azimuth, degrees, same origin as the sun's (one ray).
        #[arg(long, allow_hyphen_values = true)]
        view_azimuth_deg: Option<f64>,
        /// Sun zenith angle, degrees (one ray).
        #[arg(long)]
        sun_zenith_deg: Option<f64>,
        /// Sun azimuth, degrees (one ray).
        #[arg(long, allow_hyphen_values = true)]
        sun_azimuth_deg: Option<f64>,
        /// Aerial perspective (one ray): the light scattered toward the camera by the air
        /// between it and the point this many metres along the ray, and that stretch's
        /// transmittance.
        #[arg(long, allow_hyphen_values = true)]
        distance_m: Option<f64>,
        /// Highest scattering order (1: single scattering only); default: every order.
        #[arg(long)]
        orders: Option<u32>,
        /// Reference accuracy 0–3: standard error under 2 %, 0.5 %, 0.2 % or 0.1 % of the
        /// radiance, and tighter quadrature.
        #[arg(long, default_value_t = 1)]
        accuracy: u32,
        /// Write the CSV here (atomically) instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Answer from the table set in this folder (written by `bake --out`) instead of baking.
        #[arg(long)]
        tables: Option<PathBuf>,
    },
    /// Measurements: the accuracy-versus-time sweep, one knob, the speed runs or the effects.
    ///
    /// Without `--effects`: the accuracy-versus-time sweep: per configuration of
    /// the bake's knobs (orders, table sizes, sample counts, f16 or f32, Mie in alpha) the bake's
    /// GPU time per pass, a frame's time, the tables' memory and their error against the f64
    /// reference over a fixed ray set, then the sky techniques (tables, sky-view table, per-pixel
    /// march with and without Ψ, nested samples) and the aerial-perspective techniques (tables to
    /// the point, Hillaire's volume, march to the point) on the baseline's bake; writes
    /// results.csv, report.md,
    /// accuracy_vs_time.png and techniques.png to --out. `--effects`: the effects ladder (single Rayleigh sky, + Mie, + ozone, + multiple
    /// scattering, + terrain, + aerial perspective, + shadows), each step's bake and frame GPU
    /// time and memory beside the step before.
    Bench {
        /// The scene file (TOML) whose atmosphere and sizes are the baseline; default scene when
        /// omitted.
        scene: Option<PathBuf>,
        /// Output folder (the sweep: results.csv, report.md, accuracy_vs_time.png; the
        /// effects ladder: effects.csv, effects.md). Default for the sweep: out/bench.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Measure the effects ladder.
        #[arg(long)]
        effects: bool,
        /// Reduced sweep (tiny tables, the quick ray set, a quicker reference, 480 × 270 frames;
        /// under two minutes on a software adapter); with --effects, small tables (8 × 16 × 32 × 8).
        #[arg(long)]
        quick: bool,
        /// Runs per configuration; the median is reported.
        #[arg(long, default_value_t = 5)]
        runs: u32,
        /// Frame width, pixels (default 1920; the quick sweep 480).
        #[arg(long)]
        width: Option<u32>,
        /// Frame height, pixels (default 1080; the quick sweep 270).
        #[arg(long)]
        height: Option<u32>,
        /// Reference accuracy level 0–3 (default: 1, the quick sweep 0).
        #[arg(long)]
        accuracy: Option<u32>,
        /// Where reference answers are cached (default: OUT/reference-cache).
        #[arg(long)]
        cache: Option<PathBuf>,
        /// Wavelength counts of the spectral bakes, against a 40-wavelength reference on
        /// sunset rays (3: the RGB wavelengths; 0: none); default 3,4,8,12,16 (quick: 3,16); reads the
        /// spectra from the shared data folder (SKYLUT_SHARED_DATA).
        #[arg(long, value_delimiter = ',')]
        wavelengths: Option<Vec<usize>>,
        /// Only the baseline and the spectral bakes (no other knob, no techniques).
        #[arg(long)]
        spectral_only: bool,
        /// Only the baseline and the sky and aerial-perspective techniques (no other knob, no
        /// spectral bakes).
        #[arg(long, conflicts_with_all = ["spectral_only", "wavelengths"])]
        techniques_only: bool,
        /// Only the baseline and one knob's configurations (no spectral bakes, no techniques),
        /// or `speed`: whole bakes timed process by process against Bruneton's 2017
        /// implementation at the side-by-side harness's sizes, written to OUT/speed.md and
        /// speed.csv; or `frame`: steady frames against his demo frame through the shared
        /// harness (--runs rounds), its summary and records written to OUT/frame/.
        #[arg(long, value_enum, conflicts_with_all = ["spectral_only", "techniques_only", "wavelengths"])]
        only: Option<bench::OnlyKnob>,
        /// With --only speed: the scattering orders to time (default 2,4,8).
        #[arg(long, value_delimiter = ',')]
        orders: Option<Vec<u32>>,
        /// With --only speed: the table precisions to time, f16 and/or f32 (default both).
        #[arg(long, value_delimiter = ',')]
        precisions: Option<Vec<String>>,
        /// With --only speed: Bruneton's `bruneton_bench` (default: where the harness's
        /// build_bruneton.sh writes it, $TMPDIR/bruneton-build/bruneton_bench, if it is there).
        #[arg(long)]
        peer: Option<PathBuf>,
        /// With --only speed: time skylut alone.
        #[arg(long, conflicts_with = "peer")]
        no_peer: bool,
        /// An earlier sweep's results.csv: accuracy_vs_time.png draws its Pareto front beside
        /// the new one.
        #[arg(long)]
        previous: Option<PathBuf>,
    },
    /// Print the parsed scene and its plan: what the engine builds for it, and why.
    ///
    /// The scene with every default written out, the atmosphere it resolves to, and the plan:
    /// every GPU buffer (size, format, bytes), bake pass and frame pass, each with its reason.
    Explain {
        /// The scene file (TOML, docs/scenes.md); the default scene when omitted.
        scene: Option<PathBuf>,
        /// Bake with a quality preset's tables (fast, balanced, reference-grade) instead of the
        /// scene's `[bake]` sizes, samples and orders.
        #[arg(long, value_enum)]
        quality: Option<Quality>,
        /// Print JSON instead: `scene` (as parsed, defaults written out), `atmosphere` (resolved,
        /// SI units) and `plan` (`tables`: name, size, format, bytes, role, reason;
        /// `bake_passes` and `render_passes`: name, reason; `shaded_effects`).
        #[arg(long)]
        json: bool,
    },
    /// Find the GPU adapter, print its capabilities and run the GPU self-test.
    ///
    /// The self-test compares vertical optical depths against the f64 reference. Exits 1 when
    /// no adapter is found.
    Adapter {
        /// Print nothing; only the exit status tells whether an adapter exists.
        #[arg(long)]
        quiet: bool,
        /// Print JSON instead: `adapter` (name, backend, device_type, driver), `capabilities`
        /// and `self_test` (worst_relative_error, milliseconds).
        #[arg(long, conflicts_with = "quiet")]
        json: bool,
    },
}

/// Gives the window system a runtime folder where the environment lacks one (a container, a CI
/// job): without `XDG_RUNTIME_DIR` winit's Wayland and X11 layers print errors before the viewer
/// can fall back to the headless frame. Called first, before any thread exists; returns the
/// folder it made, for `main` to remove at the end.
fn ensure_runtime_dir() -> Option<PathBuf> {
    let usable = std::env::var_os("XDG_RUNTIME_DIR")
        .is_some_and(|folder| std::path::Path::new(&folder).is_dir());
    if usable || !cfg!(unix) {
        return None;
    }
    let folder = std::env::temp_dir().join(format!("skylut-runtime-{}", std::process::id()));
    std::fs::create_dir_all(&folder).ok()?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&folder, std::fs::Permissions::from_mode(0o700)).ok()?;
    }
    std::env::set_var("XDG_RUNTIME_DIR", &folder);
    Some(folder)
}

/// Runs the command line and returns its exit status.
pub fn main() -> ExitCode {
    let runtime_dir = ensure_runtime_dir();
    let code = run_command();
    if let Some(folder) = runtime_dir {
        let _ = std::fs::remove_dir_all(folder);
    }
    code
}

fn run_command() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    // `diff` keeps 1 for "over tolerance", so that a script can tell a regression from a call
    // that could not compare (2); every other command fails with 1.
    let failure = if matches!(cli.command, Some(Command::Diff { .. })) {
        ExitCode::from(2)
    } else {
        ExitCode::FAILURE
    };
    let result = match cli.command {
        None => check::default_run(),
        Some(Command::Explain {
            scene,
            quality,
            json,
        }) => explain(scene, quality, json),
        Some(Command::Adapter { quiet, json }) => check::adapter(quiet, json),
        Some(Command::View {
            scene,
            quality,
            frames,
            screenshot,
            stress,
        }) => crate::viewer::run(crate::viewer::ViewOptions {
            scene,
            quality,
            frames,
            screenshot,
            stress,
        })
        .map(|()| ExitCode::SUCCESS),
        Some(Command::Render {
            scene,
            quality,
            out,
            overrides,
            tables,
            no_cache,
        }) => render::run(scene, quality, out, overrides, tables, no_cache),
        Some(Command::Bake {
            scene,
            quality,
            out,
            slices_per_step,
            rebake,
            format,
            bruneton_transmittance,
        }) => bake::run(
            scene,
            quality,
            out,
            format,
            bruneton_transmittance,
            slices_per_step,
            rebake,
        ),
        Some(Command::Soak {
            scene,
            quality,
            rebakes,
            frames,
            json,
        }) => soak::run(scene, quality, rebakes, frames, json),
        Some(Command::Diff {
            a,
            b,
            tolerance,
            heatmap,
            json,
        }) => diff(a, b, tolerance, heatmap, json),
        Some(Command::Query {
            scene,
            quality,
            reference,
            rays,
            altitude_m,
            view_zenith_deg,
            view_azimuth_deg,
            sun_zenith_deg,
            sun_azimuth_deg,
            distance_m,
            orders,
            accuracy,
            out,
            tables,
        }) => query::run(query::QueryOptions {
            scene,
            quality,
            reference,
            rays,
            single_ray: [
                altitude_m,
                view_zenith_deg,
                view_azimuth_deg,
                sun_zenith_deg,
                sun_azimuth_deg,
            ],
            distance_m,
            orders,
            accuracy,
            out,
            tables,
        }),
        Some(Command::Bench {
            scene,
            out,
            effects: true,
            quick,
            runs,
            width,
            height,
            ..
        }) => bench::run_effects(bench::EffectsOptions {
            scene,
            out,
            quick,
            runs,
            width: width.unwrap_or(1920),
            height: height.unwrap_or(1080),
        }),
        Some(Command::Bench {
            scene,
            out,
            effects: false,
            quick,
            runs,
            width,
            height,
            accuracy,
            cache,
            wavelengths,
            spectral_only,
            techniques_only,
            only,
            orders,
            precisions,
            peer,
            no_peer,
            previous,
        }) => bench::run_sweep(bench::SweepCommand {
            scene,
            out,
            quick,
            runs,
            width,
            height,
            accuracy,
            cache,
            wavelengths,
            spectral_only,
            techniques_only,
            only,
            orders,
            precisions,
            peer,
            no_peer,
            previous,
        }),
    };
    match result {
        Ok(code) => code,
        Err(error) => {
            eprintln!("error: {error:#}");
            failure
        }
    }
}

fn diff(
    a: PathBuf,
    b: PathBuf,
    tolerance: Option<f64>,
    heatmap: Option<PathBuf>,
    json: bool,
) -> anyhow::Result<ExitCode> {
    if let Some(tolerance) = tolerance {
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            anyhow::bail!("--tolerance {tolerance}: accepted: a finite relative error ≥ 0");
        }
    }
    let report = crate::lut::diff::diff_paths(&a, &b)?;
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.report());
    }
    if let Some(folder) = heatmap {
        let written = report.write_heatmaps(&folder)?;
        eprintln!(
            "wrote {} heat map(s) to {}",
            written.len(),
            folder.display()
        );
    }
    if let Some(tolerance) = tolerance {
        let (max_rel, non_finite) = (report.max_rel(), report.non_finite());
        if max_rel > tolerance || non_finite > 0 || !report.unmatched.is_empty() {
            eprintln!("over tolerance: max relative error {max_rel:.3e} (tolerance {tolerance:e}), {non_finite} NaN/Inf texel value(s), {} table(s) in one set only", report.unmatched.len());
            return Ok(ExitCode::FAILURE);
        }
        eprintln!("within tolerance: max relative error {max_rel:.3e} ≤ {tolerance:e}");
    }
    Ok(ExitCode::SUCCESS)
}

fn explain(
    scene_path: Option<PathBuf>,
    quality: Option<Quality>,
    json: bool,
) -> anyhow::Result<ExitCode> {
    let scene = load_with_quality(scene_path.as_deref(), quality)?;
    let plan = crate::plan::Plan::for_scene(&scene);
    if json {
        // The scene as parsed (every default written out, as `to_toml` writes it), the
        // atmosphere it resolves to, and the plan: one object, so a script reads all three.
        let document = serde_json::json!({
            "scene": scene.to_file(),
            "atmosphere": &scene.atmosphere,
            "plan": &plan,
        });
        println!("{}", serde_json::to_string_pretty(&document)?);
    } else {
        print!(
            "{}",
            describe_scene(
                &scene,
                scene_path
                    .as_ref()
                    .map(|path| path.display().to_string())
                    .as_deref()
            )
        );
        print!("{}", plan.describe());
    }
    Ok(ExitCode::SUCCESS)
}

/// The human-readable account of a scene that `skylut explain` prints.
pub fn describe_scene(scene: &Scene, source: Option<&str>) -> String {
    let atmosphere = &scene.atmosphere;
    let mut text = String::new();
    text.push_str(&format!(
        "# scene: {}\n",
        source.unwrap_or("(default scene)")
    ));
    text.push_str(&format!(
        "# preset {}, planet radius {} km, atmosphere {} km thick, {} constituent(s): {}\n",
        scene
            .file
            .atmosphere
            .preset
            .unwrap_or(crate::atmosphere::Preset::Earth)
            .name(),
        crate::units::km_from_m(atmosphere.bottom_radius_m),
        crate::units::km_from_m(atmosphere.thickness_m()),
        atmosphere.constituents.len(),
        atmosphere
            .constituents
            .iter()
            .map(|constituent| constituent.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
    ));
    text.push_str("# the scene as parsed (every default written out):\n");
    text.push_str(&scene.to_toml());
    text.push_str(
        "\n# the resolved atmosphere (preset, overrides and effects applied; SI units):\n",
    );
    for line in scene.resolved_atmosphere_toml().lines() {
        text.push_str("#   ");
        text.push_str(line);
        text.push('\n');
    }
    text
}
