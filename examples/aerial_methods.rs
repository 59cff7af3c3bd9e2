//! The aerial perspective's methods against the f64 reference over the bench's aerial rays
//! (`bench::rays::aerial_rays`), on the bench's baseline bake and on the default scene's:
//!
//!   cargo run --release --example aerial_methods -- [ACCURACY]
//!
//! ACCURACY is the reference's level (default 1, the bench's; its answers cached in
//! out/aerial-reference-cache). One line per method and bake: the RMS relative error of the
//! in-scattering per channel over the main rays, p99 and worst, the horizon rays' worst
//! channel's RMS, the transmittance's RMS, the rays left out (dark or too noisy) and the
//! reference's own noise. The methods are the technique pass's (`bench::techniques::
//! AerialTechnique`): (a) the tables at the stretch's two ends, (c) the march with Ψ, (e) the
//! light pass's march with the orders' density, at its own step count and at fixed ones.
use skylut::bench::{
    self, errors, rays, technique_probe::TechniqueProbe, techniques::AerialTechnique,
};
use skylut::scene::Scene;

fn main() -> anyhow::Result<()> {
    let accuracy: u32 = std::env::args().nth(1).map_or(Ok(1), |text| text.parse())?;
    let context = skylut::gpu::GpuContext::new()?;
    let scene = Scene::default_scene();
    let atmosphere = &scene.atmosphere;
    let aerial = rays::aerial_rays(atmosphere, false);
    let cache = std::path::Path::new("out/aerial-reference-cache");
    let (reference, _) =
        rays::aerial_reference_answers(atmosphere, &aerial, accuracy, Some(cache))?;
    let probe = TechniqueProbe::new(&context)?;
    let (a, b) = skylut::gpu::uniforms::table_scattering(atmosphere);
    let frame = skylut::render::frame::FrameSettings::from_scene(&scene, None).to_gpu(a, b);
    println!(
        "adapter {}; reference accuracy {accuracy}, {} aerial rays",
        context.adapter,
        aerial.len()
    );
    for (bake, mut settings) in [
        ("bench baseline", bench::base_settings(&scene, false)),
        (
            "default scene",
            skylut::bake::BakeSettings::from_scene(&scene),
        ),
    ] {
        // Ψ for (c), the orders' density for (e).
        settings.multiple_scattering_transfer = true;
        settings.multiple_density = true;
        let mut baker = skylut::bake::Baker::new(&context)?;
        baker.bake(&context, atmosphere, &settings)?;
        let mut techniques = vec![
            AerialTechnique::Tables,
            AerialTechnique::March { steps: 32 },
        ];
        techniques
            .extend([0u32, 4, 8, 16, 32, 128].map(|steps| AerialTechnique::DensityMarch { steps }));
        println!(
            "\n{bake}: scattering {:?} (ν, μs, μ, r)",
            settings.scattering_size
        );
        // (v) the frame's volume, from its CPU twin: one volume per camera altitude and sun.
        let data = skylut::lut::LutData::read_back(&context, &baker, atmosphere)?;
        let mut volumes = std::collections::HashMap::new();
        let light: Vec<_> = aerial
            .iter()
            .map(|ray| {
                let camera = ray.ray.camera(atmosphere);
                let key = (
                    ray.ray.altitude_m.to_bits(),
                    ray.ray.sun_zenith_deg.to_bits(),
                );
                let volume = volumes.entry(key).or_insert_with(|| {
                    data.aerial_volume(atmosphere, camera, ray.ray.sun())
                        .expect("the bench's cameras are inside the atmosphere")
                });
                volume.radiance_to_point(&data, ray.ray.view(), ray.ray.sun(), ray.distance_m)
            })
            .collect();
        let e = errors::measure_answers(atmosphere, &reference, |ray, _| {
            (light[ray].0, Some(light[ray].1))
        });
        print_errors(
            &format!(
                "(v) the frame's volume, {:?} (d, mu, phi)",
                skylut::lut::aerial_volume::size()
            ),
            &e,
        );
        for technique in techniques {
            let light =
                probe.aerial_light(&context, &baker, technique, &aerial, atmosphere, &frame)?;
            let e = errors::measure_answers(atmosphere, &reference, |ray, _| {
                (light[ray].0, Some(light[ray].1))
            });
            print_errors(&technique.name(), &e);
        }
    }
    Ok(())
}

/// One method's line.
fn print_errors(name: &str, e: &errors::Errors) {
    let worst = |values: [f64; 3]| 100.0 * values.iter().cloned().fold(0.0, f64::max);
    println!(
        "{:64} main {:5.2} / {:5.2} / {:5.2} %, p99 {:5.2} %, max {:5.2} % | horizon {:5.2} % ({} rays) | transmittance {:.3} % | left out {}, reference noise {:.2} %",
        name,
        100.0 * e.main.rms[0], 100.0 * e.main.rms[1], 100.0 * e.main.rms[2],
        worst(e.main.p99), worst(e.main.max).max(worst(e.horizon.max)),
        100.0 * e.horizon.worst_rms(), e.horizon.rays,
        100.0 * e.transmittance_rms, e.left_out, 100.0 * e.main.reference_noise_rms
    );
}
