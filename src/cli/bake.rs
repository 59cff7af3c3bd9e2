//! `skylut bake`: bakes the tables a scene needs, prints per pass what ran and its GPU time,
//! and with `--out DIR` exports them as OpenEXR with a manifest.

use crate::bake::{BakeSettings, Baker};
use crate::gpu::GpuContext;
use crate::lut::files::{self, Provenance, TableSet};
use crate::lut::LutData;
use std::path::PathBuf;
use std::process::ExitCode;

pub fn run(scene_path: Option<PathBuf>, quality: Option<crate::scene::Quality>, out: Option<PathBuf>, slices_per_step: Option<u32>) -> anyhow::Result<ExitCode> {
    if slices_per_step == Some(0) {
        anyhow::bail!("--slices-per-step 0: accepted: at least 1");
    }
    let scene = crate::scene::load_with_quality(scene_path.as_deref(), quality)?;
    let context = GpuContext::new()?;
    let settings = BakeSettings::from_scene(&scene);
    println!("adapter: {}", context.adapter);
    println!(
        "bake: transmittance {:?}, scattering {:?} (ν, μs, μ, r), irradiance {:?}, {} order(s), {} MiB on the device",
        settings.transmittance_size,
        settings.scattering_size,
        settings.irradiance_size,
        settings.scattering_orders,
        settings.device_bytes(&scene.atmosphere) / (1024 * 1024)
    );
    let mut baker = Baker::new(&context)?;
    baker.set_slices_per_step(slices_per_step);
    let started = std::time::Instant::now();
    baker.prepare(&context, &scene.atmosphere, &settings)?;
    let mut report = crate::bake::BakeReport::default();
    loop {
        let step_started = std::time::Instant::now();
        let Some(run) = baker.step(&context)? else { break };
        println!("{} ({}): {:.2} ms wall", run.node, run.reason, step_started.elapsed().as_secs_f64() * 1e3);
        for pass in &run.passes {
            println!("  {:<22} {:>10.2} ms  [{}]", pass.label, pass.milliseconds, pass.source.label());
        }
        report.runs.push(run);
    }
    let wall = started.elapsed().as_secs_f64();
    let longest = report.runs.iter().map(|run| run.passes.iter().map(|pass| pass.milliseconds).sum::<f64>()).fold(0.0, f64::max);
    println!("{} steps, the longest {longest:.1} ms", report.runs.len());
    println!("total pass time {:.1} ms, wall {:.2} s", report.total_milliseconds(), wall);
    let data = LutData::read_back(&context, &baker, &scene.atmosphere)?;
    let data_omitted = data.omitted_tables.clone();
    match data.all_finite_and_non_negative() {
        Ok(()) => println!("every texel finite and non-negative"),
        Err(texel) => anyhow::bail!("a table holds a non-finite or negative texel: {texel}"),
    }
    if let Some(folder) = out {
        let set = TableSet { data, provenance: Provenance::new(&context.adapter.to_string(), &settings, &report, &scene.atmosphere) };
        let manifest = files::export(&set, &folder)?;
        for entry in &manifest.tables {
            println!("wrote {} ({} × {} px, {} slice(s), {} bytes)", folder.join(&entry.file).display(), entry.layout.image_width, entry.layout.image_height, entry.layout.slices, entry.bytes);
        }
        println!("wrote {}", folder.join(files::MANIFEST_NAME).display());
    }
    for omitted in &data_omitted {
        println!("left out {}: {}", omitted.table, omitted.reason);
    }
    Ok(ExitCode::SUCCESS)
}
