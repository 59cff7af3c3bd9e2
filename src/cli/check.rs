//! `skylut adapter` and the default run: find the GPU, run its self-test against the f64
//! reference, and say what the engine can do today.

use crate::gpu::{selftest, GpuContext};
use crate::reference;
use crate::scene::Scene;
use std::process::ExitCode;

/// Heights of the self-test's columns, metres above the ground.
const COLUMN_TOPS_M: [f64; 6] = [1_000.0, 5_000.0, 10_000.0, 25_000.0, 40_000.0, 60_000.0];

/// The largest relative difference between the GPU's column optical depths and the reference's.
fn run_column_check(context: &GpuContext, scene: &Scene) -> anyhow::Result<(f64, f64)> {
    let atmosphere = &scene.atmosphere;
    let gpu = selftest::column_optical_depths(context, atmosphere, &COLUMN_TOPS_M, 512)?;
    let mut worst: f64 = 0.0;
    for (column, &top_m) in gpu.optical_depth.iter().zip(&COLUMN_TOPS_M) {
        for (constituent_index, constituent) in atmosphere.constituents.iter().enumerate() {
            let single = crate::atmosphere::Atmosphere {
                constituents: vec![constituent.clone()],
                ..atmosphere.clone()
            };
            let exact = reference::vertical_optical_depth(&single, 0.0, top_m);
            for channel in 0..atmosphere.channel_count().min(4) {
                let expected = exact[channel].value;
                if expected > 0.0 {
                    let got = column[constituent_index][channel] as f64;
                    worst = worst.max((got - expected).abs() / expected);
                }
            }
        }
    }
    let milliseconds = gpu.timings.iter().map(|timing| timing.milliseconds).sum();
    Ok((worst, milliseconds))
}

/// `skylut adapter`: exit 1 without an adapter; else (unless `quiet`) its description, its
/// capabilities and the self-test's answer, as text or as JSON.
pub fn adapter(quiet: bool, json: bool) -> anyhow::Result<ExitCode> {
    let context = match GpuContext::new() {
        Ok(context) => context,
        Err(error) => {
            if !quiet {
                eprintln!("error: {error}");
            }
            return Ok(ExitCode::FAILURE);
        }
    };
    if quiet {
        return Ok(ExitCode::SUCCESS);
    }
    let (worst, milliseconds) = run_column_check(&context, &Scene::default_scene())?;
    if json {
        let document = serde_json::json!({
            "adapter": &context.adapter,
            "capabilities": &context.capabilities,
            "self_test": {
                "what": "vertical optical depths of the default scene's constituents against the f64 reference",
                "worst_relative_error": worst,
                "milliseconds": milliseconds,
            },
        });
        println!("{}", serde_json::to_string_pretty(&document)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}", context.describe());
    println!("GPU self-test: vertical optical depths of the default scene's constituents, worst relative error against the f64 reference {worst:.2e} ({milliseconds:.3} ms)");
    Ok(ExitCode::SUCCESS)
}

/// Where the default run writes its frame (relative to the current folder).
pub const DEFAULT_FRAME: &str = "out/skylut-default.png";

/// What `skylut` does without a subcommand: the self-test, then the viewer where a display
/// exists, else a headless frame of the default scene.
pub fn default_run() -> anyhow::Result<ExitCode> {
    let scene = Scene::default_scene();
    println!(
        "skylut {}: the default scene is valid ({} constituents, planet radius {} km).",
        crate::VERSION,
        scene.atmosphere.constituents.len(),
        crate::units::km_from_m(scene.atmosphere.bottom_radius_m)
    );
    let context = GpuContext::new()?;
    println!("{}", context.describe());
    let (worst, milliseconds) = run_column_check(&context, &scene)?;
    println!("GPU self-test passed the GPU path end to end: column optical depths within {worst:.2e} of the f64 reference ({milliseconds:.3} ms).");
    if worst > 1e-4 {
        anyhow::bail!("GPU self-test: relative error {worst:.2e} exceeds 1e-4");
    }
    if crate::viewer::display_available() && std::env::var_os("SKYLUT_HEADLESS").is_none() {
        println!("Opening the viewer (set SKYLUT_HEADLESS=1 for the headless frame instead).");
        match crate::viewer::run(crate::viewer::ViewOptions::default()) {
            Ok(()) => return Ok(ExitCode::SUCCESS),
            // A DISPLAY that leads nowhere: say so, and fall back to the headless frame.
            Err(error) => {
                eprintln!("the viewer could not run ({error:#}); rendering headless instead")
            }
        }
    }
    // No display: a headless frame of the default scene (tables from the cache after the
    // first run).
    let out = std::path::Path::new(DEFAULT_FRAME);
    if let Some(folder) = out.parent() {
        std::fs::create_dir_all(folder)?;
    }
    println!(
        "No display: rendering the default scene headless to {}.",
        out.display()
    );
    if !crate::lut::cache::has_entry(&scene) {
        // A picture in seconds first: the fast preset's tables, then the scene's own over it.
        let started = std::time::Instant::now();
        let mut fast = scene.clone();
        fast.bake = crate::scene::Quality::Fast.apply(&scene.bake);
        println!("First the fast preset's tables (a bake of seconds), then the scene's own.");
        super::render::render_to(&context, &fast, out, None, false)?;
        println!(
            "first picture (fast tables) in {:.1} s: {}; now the scene's own tables",
            started.elapsed().as_secs_f64(),
            out.display()
        );
    }
    super::render::render_to(&context, &scene, out, None, false)?;
    println!("`skylut render SCENE --out FILE.png|.exr` renders any scene; `skylut bake SCENE --out DIR` exports its tables; `skylut --help` lists the rest.");
    Ok(ExitCode::SUCCESS)
}
