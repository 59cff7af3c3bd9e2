//! `skylut bake`: bakes the tables a scene needs, prints per pass what ran and its GPU time,
//! and with `--out DIR` exports them as OpenEXR with a manifest.

use crate::bake::{BakeSettings, Baker};
use crate::gpu::GpuContext;
use crate::lut::files::{self, TableSet};
use std::path::PathBuf;
use std::process::ExitCode;

/// The files `bake --out` writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// skylut's set: one OpenEXR file per table and manifest.json (docs/tables.md).
    Skylut,
    /// Bruneton 2017's conventions: RGBA .bin files (the transmittance f32, the rest f16) and
    /// bruneton.json (docs/tables.md).
    Bruneton,
}

/// How `bake --format bruneton` stores the transmittance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TransmittanceStorage {
    /// f32, as Bruneton's model keeps it.
    F32,
    /// f16, for three-geospatial's loader, which reads half floats only.
    F16,
}

pub fn run(
    scene_path: Option<PathBuf>,
    quality: Option<crate::scene::Quality>,
    out: Option<PathBuf>,
    format: ExportFormat,
    transmittance: TransmittanceStorage,
    slices_per_step: Option<u32>,
    rebake: bool,
) -> anyhow::Result<ExitCode> {
    if slices_per_step == Some(0) {
        anyhow::bail!("--slices-per-step 0: accepted: at least 1");
    }
    let scene = crate::scene::load_with_quality(scene_path.as_deref(), quality)?;
    if format == ExportFormat::Bruneton {
        crate::lut::bruneton::check_convertible(
            scene.atmosphere.channel_count(),
            scene.bake.mu_warp,
        )?;
    }
    let context = GpuContext::new()?;
    let settings = BakeSettings::from_scene(&scene);
    println!("adapter: {}", context.adapter);
    println!(
        "bake: transmittance {:?}, scattering {:?} (ν, μs, μ, r), irradiance {:?}, {}, {} MiB on the device",
        settings.transmittance_size,
        settings.scattering_size,
        settings.irradiance_size,
        if settings.has_orders() {
            settings.orders_text()
        } else {
            "single scattering only".to_string()
        },
        settings.device_bytes(&scene.atmosphere) / (1024 * 1024)
    );
    // Where the sizes cannot represent this atmosphere: said before the bake, not found after.
    for limit in crate::bake::limits::table_limits(&scene.atmosphere, &settings) {
        eprintln!(
            "warning: the tables cannot answer ({}): {}; try {}",
            limit.estimate, limit.message, limit.suggestion
        );
    }
    let mut baker = Baker::new(&context)?;
    baker.set_slices_per_step(slices_per_step);
    // Split as the viewer splits it, and like the viewer with the general transmittance pass.
    baker.set_specialised(slices_per_step.is_none());
    if rebake {
        // First the scene with its aerosol moved, then the scene itself: the second bake is
        // the re-bake measured, and its tables the ones checked and exported below.
        let mut moved = scene.atmosphere.clone();
        let aerosols = moved
            .constituents
            .iter_mut()
            .filter(|constituent| constituent.name == "mie");
        aerosols.for_each(|constituent| {
            constituent
                .scattering_per_m
                .iter_mut()
                .for_each(|coefficient| *coefficient *= 1.01)
        });
        println!("first bake: every \"mie\" constituent's scattering × 1.01");
        bake_printing_steps(&context, &mut baker, &moved, &settings)?;
        println!("re-bake: the scene's own atmosphere");
    }
    let report = bake_printing_steps(&context, &mut baker, &scene.atmosphere, &settings)?;
    let set = TableSet::read_back(&context, &baker, &settings, &report, &scene.atmosphere)?;
    let data_omitted = set.data.omitted_tables.clone();
    match set.data.all_finite_and_non_negative() {
        Ok(()) => println!("every texel finite and non-negative"),
        Err(texel) => anyhow::bail!("a table holds a non-finite or negative texel: {texel}"),
    }
    match out {
        Some(folder) if format == ExportFormat::Bruneton => {
            let options = crate::lut::bruneton::BrunetonOptions {
                transmittance_precision: match transmittance {
                    TransmittanceStorage::F32 => crate::scene::Precision::F32,
                    TransmittanceStorage::F16 => crate::scene::Precision::F16,
                },
            };
            let description = crate::lut::bruneton::export(&set, options, &folder)?;
            for file in &description.files {
                println!(
                    "wrote {} ({} × {} × {} texels, {}, {} bytes)",
                    folder.join(&file.file).display(),
                    file.width,
                    file.height,
                    file.depth,
                    file.pixel_format,
                    file.bytes
                );
            }
            if let Some(reason) = &description.atmosphere_parameters_left_out {
                println!("bruneton.json has no AtmosphereParameters: {reason}");
            }
            for left_out in &description.left_out {
                println!("left out {}: {}", left_out.file, left_out.reason);
            }
            println!("wrote {}", folder.join(crate::lut::bruneton::DESCRIPTION_NAME).display());
            if !description.default_sizes {
                eprintln!("note: these sizes are not those of Bruneton's constants.h (transmittance 256 × 64, scattering 8 × 32 × 128 × 32, irradiance 64 × 16), which three-geospatial compiles in: bake with --quality balanced or set the [bake] sizes for its loader");
            }
        }
        Some(folder) => {
            let bar = super::progress::FileBar::new("export");
            let manifest = files::export_observed(&set, &folder, &mut |file| bar.observe(file))?;
            bar.finish();
            for entry in &manifest.tables {
                println!("wrote {} ({} × {} px, {} slice(s), {} bytes)", folder.join(&entry.file).display(), entry.layout.image_width, entry.layout.image_height, entry.layout.slices, entry.bytes);
            }
            println!("wrote {}", folder.join(files::MANIFEST_NAME).display());
        }
        // Without --out the set goes to the table cache, where render, view and query find it.
        None => match store_in_cache(&scene, &set) {
            Some(entry) => println!("stored in the table cache: {}", entry.display()),
            None => eprintln!("not stored: the table cache has no folder here or cannot be written (see the warning above); --out DIR exports the set"),
        },
    }
    for omitted in &data_omitted {
        println!("left out {}: {}", omitted.table, omitted.reason);
    }
    Ok(ExitCode::SUCCESS)
}

/// Bakes `atmosphere` step by step, printing each step's wall time and passes, then the step
/// count, the longest step and the totals.
fn bake_printing_steps(
    context: &GpuContext,
    baker: &mut Baker,
    atmosphere: &crate::atmosphere::Atmosphere,
    settings: &BakeSettings,
) -> anyhow::Result<crate::bake::BakeReport> {
    let started = std::time::Instant::now();
    baker.prepare(context, atmosphere, settings)?;
    let mut bar = super::progress::BakeBar::new("bake");
    let mut report = crate::bake::BakeReport::default();
    loop {
        let step_started = std::time::Instant::now();
        let Some(run) = baker.step(context)? else {
            break;
        };
        bar.suspend(|| {
            println!(
                "{} ({}): {:.2} ms wall",
                run.node,
                run.reason,
                step_started.elapsed().as_secs_f64() * 1e3
            );
            for pass in &run.passes {
                println!(
                    "  {:<22} {:>10.2} ms  [{}]",
                    pass.label,
                    pass.milliseconds,
                    pass.source.label()
                );
            }
            if let Some(measure) = &run.measure {
                let orders = baker.convergence();
                let ratio = orders
                    .and_then(|orders| orders.ratio())
                    .map_or(String::new(), |ratio| {
                        format!(", ratio to the order before {ratio:.3}")
                    });
                let error = orders.and_then(|orders| orders.estimated_error()).map_or(
                    String::new(),
                    |error| {
                        format!(
                            ", estimated error of the orders {}",
                            crate::bake::convergence::percent(error)
                        )
                    },
                );
                println!(
                    "  order {} changed the sky by {}{ratio}{error}",
                    measure.order,
                    crate::bake::convergence::percent(measure.change())
                );
            }
        });
        report.runs.push(run);
        // Orders that converge leave fewer steps than were planned.
        bar.observe(crate::bake::BakeProgress {
            done: report.runs.len(),
            total: report.runs.len() + baker.steps_left(),
            run: report.runs.last().expect("the step just pushed"),
        });
    }
    bar.finish();
    let wall = started.elapsed().as_secs_f64();
    let step_ms =
        |run: &crate::bake::NodeRun| run.passes.iter().map(|pass| pass.milliseconds).sum::<f64>();
    let longest = report
        .runs
        .iter()
        .max_by(|a, b| step_ms(a).total_cmp(&step_ms(b)));
    let over = report
        .runs
        .iter()
        .filter(|run| step_ms(run) > 150.0)
        .count();
    match longest {
        Some(run) => println!(
            "{} steps, the longest {:.1} ms ({}), {over} over 150 ms",
            report.runs.len(),
            step_ms(run),
            run.node
        ),
        None => println!("0 steps: nothing to bake"),
    }
    println!(
        "total pass time {:.1} ms, wall {:.2} s",
        report.total_milliseconds(),
        wall
    );
    if report.runs.iter().any(|run| run.measure.is_some()) {
        report.orders = baker.convergence().cloned();
    }
    if let Some(orders) = &report.orders {
        println!("orders: {}", orders.summary());
    }
    Ok(report)
}

/// Stores `set`, baked for `scene`, in the table cache, showing its files' progress; the entry
/// it went to.
fn store_in_cache(scene: &crate::scene::Scene, set: &TableSet) -> Option<std::path::PathBuf> {
    let bar = super::progress::FileBar::new("cache");
    let entry = crate::lut::cache::store_observed(scene, set, &mut |file| bar.observe(file));
    bar.finish();
    entry
}
