//! Bakes an atmosphere described in code and writes its tables as an OpenEXR set.
//!
//!   cargo run --release --example bake_tables -- [FOLDER]
//!
//! The atmosphere is skylut's Earth with three times the aerosol and a darker ground; the
//! tables are smaller than the default ones so the bake takes seconds on a software adapter.
//! The set (one EXR per table and `manifest.json`, docs/tables.md) goes to FOLDER, by default
//! `out/example-tables`; `examples/sky_colour.rs` reads it back on the CPU.

use skylut::bake::{BakeSettings, Baker};
use skylut::gpu::GpuContext;
use skylut::lut::files::{export, Provenance, TableSet};
use skylut::lut::LutData;

fn main() -> anyhow::Result<()> {
    let folder = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "out/example-tables".into());

    let mut atmosphere = skylut::atmosphere::earth();
    for constituent in atmosphere
        .constituents
        .iter_mut()
        .filter(|constituent| constituent.name == "mie")
    {
        constituent
            .scattering_per_m
            .iter_mut()
            .chain(constituent.absorption_per_m.iter_mut())
            .for_each(|coefficient| *coefficient *= 3.0);
    }
    atmosphere
        .ground_albedo
        .iter_mut()
        .for_each(|albedo| *albedo = 0.05);
    // The same checks a scene file gets: a bad coefficient is refused naming the field.
    atmosphere.validate()?;

    let settings = BakeSettings {
        scattering_size: [8, 16, 64, 16],
        transmittance_size: [128, 32],
        irradiance_size: [32, 8],
        // The default's orders, chosen by convergence (`BakeSettings::orders_tolerance`; None
        // and a `scattering_orders` count for a fixed number).
        ..BakeSettings::default()
    };
    let context = GpuContext::new()?;
    eprintln!("adapter: {}", context.adapter);
    let mut baker = Baker::new(&context)?;
    let report = baker.bake(&context, &atmosphere, &settings)?;
    for run in &report.runs {
        let milliseconds: f64 = run.passes.iter().map(|pass| pass.milliseconds).sum();
        eprintln!(
            "  {:<44} {milliseconds:>9.2} ms  ({})",
            run.node, run.reason
        );
    }
    let data = LutData::read_back(&context, &baker, &atmosphere)?;
    let set = TableSet {
        provenance: Provenance::new(
            &context.adapter.to_string(),
            &settings,
            &report,
            &atmosphere,
        ),
        data,
    };
    export(&set, std::path::Path::new(&folder))?;
    println!("{folder}");
    Ok(())
}
