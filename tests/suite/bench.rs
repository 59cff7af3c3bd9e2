//! The accuracy-versus-time sweep: a tiny sweep must show the shape a correct engine shows, and
//! its outputs must be whole.
#![cfg(feature = "bench")]

use crate::common;

use skylut::bake::BakeSettings;
use skylut::bench::rays::{ray_set, reference_answers, RaySet};
use skylut::bench::technique_probe::TechniqueProbe;
use skylut::bench::techniques::{AerialTechnique, Technique};
use skylut::bench::{self, report, Group, Knob, Member, SweepOptions, TablePrecisions};
use skylut::scene::Scene;

/// A tiny sweep: the quick baseline with orders 1–4, and a fine transmittance table at f32 and
/// f16 (fine enough that its own interpolation error stays under the f16 rounding).
fn tiny_sweep(context: &skylut::gpu::GpuContext, cache: &std::path::Path) -> bench::Sweep {
    let scene = Scene::default_scene();
    let base = bench::base_settings(&scene, true);
    let orders = Group::orders(
        BakeSettings {
            scattering_orders: 4,
            ..base.clone()
        },
        Knob::Orders,
        "quick",
        1..=4,
    );
    let fine_transmittance = BakeSettings {
        transmittance_size: [256, 64],
        transmittance_samples: 500,
        scattering_orders: 1,
        ..base
    };
    // Each precision is a bake of its own: the f16 copy is made after the bake.
    let full = Group {
        settings: fine_transmittance.clone(),
        members: vec![Member {
            orders: 1,
            precisions: TablePrecisions::F32,
            knob: Knob::TransmittanceSize,
            name: "fine transmittance".into(),
        }],
    };
    let halves = Group {
        settings: TablePrecisions::F16.apply(&fine_transmittance),
        members: vec![Member {
            orders: 1,
            precisions: TablePrecisions::F16,
            knob: Knob::Precision,
            name: "fine transmittance, f16".into(),
        }],
    };
    let options = SweepOptions {
        scene,
        set: RaySet::Quick,
        reference_accuracy: 0,
        runs: 1,
        width: 64,
        height: 36,
        cache: Some(cache.to_path_buf()),
        groups: vec![orders, full, halves],
        baseline: 3,
        frames: true,
        wavelength_counts: vec![3, 16],
        techniques: vec![
            Technique::Tables,
            Technique::TablesByHand,
            Technique::SkyView {
                size: [192, 108],
                steps: 16,
            },
            Technique::March {
                steps: 16,
                transfer: true,
            },
            Technique::March {
                steps: 16,
                transfer: false,
            },
            Technique::Nested {
                view_steps: 8,
                light_steps: 8,
            },
        ],
        aerial: vec![
            AerialTechnique::Tables,
            VOLUME,
            AerialTechnique::March { steps: 32 },
        ],
    };
    bench::run(context, &options).unwrap()
}

/// The tiny sweep's aerial-perspective volume.
const VOLUME: AerialTechnique = AerialTechnique::Volume {
    size: [32, 32, 32],
    steps_per_slice: 1,
};

/// Splits one CSV line into fields (quoted fields may hold commas and doubled quotes).
fn csv_fields(line: &str) -> Vec<String> {
    let (mut fields, mut field, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(std::mem::take(&mut field)),
            _ => field.push(c),
        }
    }
    fields.push(field);
    fields
}

#[test]
fn a_tiny_sweep_shows_the_shape_of_a_correct_engine() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let sweep = {
        let (_computing, cache) = common::shared_reference_cache();
        tiny_sweep(&context, &cache)
    };
    let headline = |name: &str| {
        sweep
            .results
            .iter()
            .find(|m| m.configuration.name == name)
            .unwrap_or_else(|| panic!("no row {name}"))
            .errors
            .headline()
    };
    let by_orders: Vec<f64> = [
        "quick, 1 order",
        "quick, 2 orders",
        "quick, 3 orders",
        "quick, 4 orders",
    ]
    .iter()
    .map(|name| headline(name))
    .collect();
    println!("error by orders: {by_orders:?}");
    // Orders 2 and up are a large part of the sky: leaving them out is the largest error.
    assert!(by_orders[0] > 2.0 * by_orders[1], "{by_orders:?}");
    // Then the error falls, or stays at the tables' resolution floor (within a point of noise).
    for pair in by_orders[1..].windows(2) {
        assert!(pair[1] <= pair[0] + 0.01, "{by_orders:?}");
    }
    assert!(by_orders[3] < by_orders[1], "{by_orders:?}");
    // More orders cost more bake time.
    let bake = |name: &str| {
        sweep
            .results
            .iter()
            .find(|m| m.configuration.name == name)
            .unwrap()
            .bake
            .total
    };
    assert!(
        bake("quick, 1 order") < bake("quick, 2 orders")
            && bake("quick, 2 orders") < bake("quick, 4 orders")
    );

    // f16 optical depth loses digits that a fine f32 table keeps.
    let transmittance = |name: &str| {
        sweep
            .results
            .iter()
            .find(|m| m.configuration.name == name)
            .unwrap()
            .errors
            .transmittance_rms
    };
    let (f32_error, f16_error) = (
        transmittance("fine transmittance"),
        transmittance("fine transmittance, f16"),
    );
    println!("transmittance RMS: f32 {f32_error:e}, f16 {f16_error:e}");
    assert!(
        f16_error > 1.2 * f32_error,
        "f16 {f16_error:e} against f32 {f32_error:e}"
    );
    let bytes = |name: &str| {
        sweep
            .results
            .iter()
            .find(|m| m.configuration.name == name)
            .unwrap()
            .table_bytes
    };
    assert!(bytes("fine transmittance, f16") * 2 == bytes("fine transmittance"));

    // Sixteen wavelengths give a sunset's colour better than the three RGB ones.
    if let Some(note) = &sweep.spectral_note {
        eprintln!("spectral part skipped: {note}");
    } else {
        let spectral = |count: usize| {
            sweep
                .spectral
                .iter()
                .find(|s| s.wavelengths == count)
                .unwrap_or_else(|| panic!("no {count}-wavelength bake"))
        };
        let (rgb, sixteen) = (spectral(3), spectral(16));
        println!(
            "3 wavelengths: XYZ {:.4}, Δxy {:.4}; 16: XYZ {:.4}, Δxy {:.4} ({} rays)",
            rgb.xyz_rms,
            rgb.chromaticity_rms,
            sixteen.xyz_rms,
            sixteen.chromaticity_rms,
            sixteen.rays
        );
        assert!(sixteen.rays >= 4);
        assert!(
            sixteen.xyz_rms < rgb.xyz_rms && sixteen.chromaticity_rms < 0.7 * rgb.chromaticity_rms
        );
        assert_eq!((rgb.bakes, sixteen.bakes), (1, 4));
    }

    // The techniques: (a) through the technique pass measures what the CPU sampler of the same
    // tables measures; Ψ brings the orders beyond the first to a march that has only single
    // scattering; the nested samples of (d) have no multiple scattering either.
    let technique = |wanted: Technique| {
        sweep
            .techniques
            .iter()
            .find(|m| m.technique == wanted)
            .unwrap_or_else(|| panic!("no {wanted:?}"))
    };
    let tables = technique(Technique::Tables);
    let with_transfer = technique(Technique::March {
        steps: 16,
        transfer: true,
    });
    let single_only = technique(Technique::March {
        steps: 16,
        transfer: false,
    });
    let nested = technique(Technique::Nested {
        view_steps: 8,
        light_steps: 8,
    });
    let errors = [tables, with_transfer, single_only, nested].map(|m| m.errors.headline());
    println!("techniques (a), (c) with Ψ, (c) single only, (d): {errors:?}");
    assert!(
        (errors[0] - headline("quick, 4 orders")).abs() < 2e-3,
        "{errors:?} against {}",
        headline("quick, 4 orders")
    );
    assert!(errors[1] < 0.5 * errors[2], "{errors:?}");
    assert!(errors[3] > 2.0 * errors[1] && errors[2] > 0.1, "{errors:?}");
    // The same tables filtered by hand: the same error (the filters differ in the last bits),
    // the same tables and bake.
    let by_hand = technique(Technique::TablesByHand);
    assert!(
        (by_hand.errors.headline() - errors[0]).abs() < 1e-4,
        "by hand {} against {}",
        by_hand.errors.headline(),
        errors[0]
    );
    assert_eq!(
        (by_hand.table_bytes, by_hand.bake_ms),
        (tables.table_bytes, tables.bake_ms)
    );
    // (b) is (c)'s march resampled through a table: close to it, far from single scattering.
    let sky_view = technique(Technique::SkyView {
        size: [192, 108],
        steps: 16,
    });
    println!(
        "(b) sky-view 192 × 108, 16 steps: {}",
        sky_view.errors.headline()
    );
    assert!(
        (sky_view.errors.headline() - errors[1]).abs() < 0.02
            && sky_view.errors.headline() < 0.5 * errors[2],
        "{} against {errors:?}",
        sky_view.errors.headline()
    );
    for m in &sweep.techniques {
        assert!(
            m.sky_frame_ms.is_finite() && m.sky_frame_ms > 0.0,
            "{:?}: {}",
            m.technique,
            m.sky_frame_ms
        );
    }
    assert_eq!((nested.table_bytes, nested.bake_ms), (0, 0.0));
    assert!(
        with_transfer.table_bytes > single_only.table_bytes
            && with_transfer.bake_ms > single_only.bake_ms
    );
    let png = bench::plot::techniques_png(&sweep).unwrap();
    assert!(common::Picture::from_png(&png).is_ok());

    // The aerial perspective: every technique near the reference's in-scattering and
    // transmittance toward the point; the volume is the march resampled (32 slices of one step
    // over 32 km against 32 steps over the stretch itself), so their errors are close. The tables
    // take the in-scattering as the difference of two lookups, S(camera) − T·S(point): at the
    // quick sweep's small tables their error is the largest.
    let aerial = |wanted: AerialTechnique| {
        sweep
            .aerial
            .iter()
            .find(|m| m.technique == wanted)
            .unwrap_or_else(|| panic!("no {wanted:?}"))
    };
    let reference = sweep
        .aerial_reference
        .as_ref()
        .expect("the aerial reference");
    assert!(
        reference.rays.len() >= 16,
        "{} aerial rays",
        reference.rays.len()
    );
    for m in &sweep.aerial {
        let errors = &m.errors;
        println!("{}: in-scattering {:?} (max {:?}), transmittance {:.2e}, {} rays, {} left out, frame {:.3} ms", m.technique.name(), errors.main.rms, errors.main.max, errors.transmittance_rms, errors.main.rays, errors.left_out, m.frame_ms);
    }
    for m in &sweep.aerial {
        let errors = &m.errors;
        assert!(
            errors.main.rays >= 12,
            "{:?}: {} rays judged",
            m.technique,
            errors.main.rays
        );
        let bound = if m.technique == AerialTechnique::Tables {
            0.15
        } else {
            0.08
        };
        assert!(
            errors.main.worst_rms() < bound,
            "{:?}: {:?}",
            m.technique,
            errors.main.rms
        );
        assert!(
            errors.transmittance_rms < 0.01,
            "{:?}: transmittance {}",
            m.technique,
            errors.transmittance_rms
        );
        assert!(m.frame_ms.is_finite() && m.frame_ms > 0.0);
    }
    let (volume, march) = (aerial(VOLUME), aerial(AerialTechnique::March { steps: 32 }));
    assert!(
        (volume.errors.main.worst_rms() - march.errors.main.worst_rms()).abs() < 0.03,
        "{:?} against {:?}",
        volume.errors.main.rms,
        march.errors.main.rms
    );
    assert_eq!(
        volume.table_bytes,
        march.table_bytes + 2 * 16 * 32 * 32 * 32
    );
    assert_eq!(volume.bake_ms, march.bake_ms);

    // The CSV has every column, one row per configuration, numbers where numbers belong.
    let csv = report::csv(&sweep);
    let mut lines = csv.lines();
    let header = csv_fields(lines.next().unwrap());
    assert_eq!(header, report::csv_columns());
    let rows: Vec<Vec<String>> = lines.map(csv_fields).collect();
    assert_eq!(
        rows.len(),
        sweep.results.len() + sweep.spectral.len() + sweep.techniques.len() + sweep.aerial.len()
    );
    let knob = header.iter().position(|name| name == "knob").unwrap();
    let column = |name: &str| header.iter().position(|column| column == name).unwrap();
    let technique_rows: Vec<&Vec<String>> =
        rows.iter().filter(|row| row[knob] == "technique").collect();
    assert_eq!(technique_rows.len(), sweep.techniques.len());
    for row in &technique_rows {
        assert_eq!(row.len(), header.len(), "{row:?}");
        for name in [
            "sky_frame_ms",
            "sky_frame_ratio",
            "main_rms_b",
            "view_steps",
            "bake_ms",
            "bake_ratio",
            "table_bytes",
        ] {
            let value: f64 = row[column(name)]
                .parse()
                .unwrap_or_else(|_| panic!("{name} = {}", row[column(name)]));
            assert!(value.is_finite() && value >= 0.0, "{name} = {value}");
        }
    }
    let aerial_rows: Vec<&Vec<String>> = rows
        .iter()
        .filter(|row| row[knob] == "aerial perspective")
        .collect();
    assert_eq!(aerial_rows.len(), sweep.aerial.len());
    for row in &aerial_rows {
        assert_eq!(row.len(), header.len(), "{row:?}");
        for name in [
            "aerial_frame_ms",
            "aerial_frame_ratio",
            "main_rms_b",
            "transmittance_rms",
            "rays",
            "bake_ms",
            "bake_ratio",
            "table_bytes",
        ] {
            let value: f64 = row[column(name)]
                .parse()
                .unwrap_or_else(|_| panic!("{name} = {}", row[column(name)]));
            assert!(value.is_finite() && value >= 0.0, "{name} = {value}");
        }
    }
    for row in rows.iter().filter(|row| {
        !["wavelengths", "technique", "aerial perspective"].contains(&row[knob].as_str())
    }) {
        assert_eq!(row.len(), header.len(), "{row:?}");
        for column in [
            "bake_ms",
            "frame_ms",
            "main_rms_g",
            "transmittance_rms",
            "table_bytes",
        ] {
            let index = header.iter().position(|name| name == column).unwrap();
            let value: f64 = row[index]
                .parse()
                .unwrap_or_else(|_| panic!("{column} = {}", row[index]));
            assert!(value.is_finite() && value >= 0.0, "{column} = {value}");
        }
    }
    let pareto = header.iter().position(|name| name == "pareto").unwrap();
    assert!(rows.iter().any(|row| row[pareto] == "true"));
    // The fastest configuration is always on the front.
    let fastest = (0..sweep.results.len())
        .min_by(|&a, &b| {
            sweep.results[a]
                .bake
                .total
                .total_cmp(&sweep.results[b].bake.total)
        })
        .unwrap();
    assert!(report::pareto_front(&sweep.results).contains(&fastest));

    // The plot is a PNG of the advertised size.
    let png = bench::plot::accuracy_vs_time_png(&sweep, None).unwrap();
    let image = common::Picture::from_png(&png).unwrap();
    assert_eq!((image.width(), image.height()), (1200, 800));
    // A previous sweep's front read back from this sweep's own results.csv: the sky rows'
    // non-dominated points, sorted by time, and the plot that draws them beside the new front.
    let (previous, _) = bench::plot::previous_front(&csv).unwrap();
    assert!(!previous.is_empty());
    assert!(
        previous
            .windows(2)
            .all(|pair| pair[0].0 <= pair[1].0 && pair[0].1 >= pair[1].1),
        "{previous:?}"
    );
    let with_previous =
        bench::plot::accuracy_vs_time_png(&sweep, Some(&(previous, "earlier".into()))).unwrap();
    assert_ne!(with_previous, png);
    let report = report::markdown(&sweep);
    assert!(report.contains("The Pareto front") && report.contains(&sweep.adapter));
    assert!(report.contains("## Aerial perspective") && report.contains(&VOLUME.name()));
}

#[test]
fn reference_answers_are_cached_by_atmosphere_and_rays() {
    let folder = common::scratch("bench", "cache");
    let mut atmosphere = skylut::atmosphere::earth();
    // Two daylight rays, quick for the reference: the cache is what is tested, not the answers.
    let rays: Vec<_> = ray_set(&atmosphere, RaySet::Quick)
        .into_iter()
        .filter(|ray| ray.sun_zenith_deg <= 45.0 && ray.view_zenith_deg <= 60.0)
        .take(2)
        .collect();
    assert_eq!(rays.len(), 2);
    let (first, cached) = reference_answers(&atmosphere, &rays, 0, Some(&folder)).unwrap();
    assert!(!cached);
    let (second, cached) = reference_answers(&atmosphere, &rays, 0, Some(&folder)).unwrap();
    assert!(cached);
    assert_eq!(first.answers.len(), second.answers.len());
    for (a, b) in first.answers.iter().zip(&second.answers) {
        for (x, y) in a.radiance.iter().zip(&b.radiance) {
            assert!(x == y || (x.is_nan() && y.is_nan()));
        }
    }
    // Another atmosphere is another key: computed afresh.
    atmosphere.ground_albedo = vec![0.3; 3];
    let (_, cached) = reference_answers(&atmosphere, &rays, 0, Some(&folder)).unwrap();
    assert!(!cached);
    assert_eq!(std::fs::read_dir(&folder).unwrap().count(), 2);
}

/// The committed reference answers the bench tests start from (`tests/fixtures/
/// reference-cache/`, see `common::shared_reference_cache`) are today's reference: their keys
/// are the default scene's quick sets, and rays taken from each set, computed afresh, agree with
/// the stored answers within four standard errors (the Monte Carlo's own noise). A change of
/// the reference that moves its answers fails here: `tools/bless-reference-cache.sh` makes the
/// fixture again.
#[test]
fn the_committed_reference_answers_are_the_references_answers() {
    let fixture = common::repository("tests/fixtures/reference-cache");
    let atmosphere = Scene::default_scene().atmosphere;
    let quick = ray_set(&atmosphere, RaySet::Quick);
    let main_key = skylut::bench::rays::reference_key(&atmosphere, &quick, 0);
    let sets: Vec<skylut::bench::rays::ReferenceSet> = std::fs::read_dir(&fixture)
        .unwrap()
        .map(|entry| {
            serde_json::from_str(&std::fs::read_to_string(entry.unwrap().path()).unwrap()).unwrap()
        })
        .collect();
    assert_eq!(sets.len(), 3);
    let main = sets
        .iter()
        .find(|set| set.key == main_key)
        .expect("the fixture holds the quick ray set of the default scene at accuracy 0 (tools/bless-reference-cache.sh)");
    assert_eq!(main.rays.len(), quick.len());
    // Three rays of the main set into a daylit sky, afresh.
    let picked: Vec<usize> = (0..main.rays.len())
        .filter(|&index| {
            let ray = main.rays[index];
            ray.sun_zenith_deg <= 60.0 && ray.view_zenith_deg < 85.0 && ray.altitude_m <= 10_000.0
        })
        .step_by(5)
        .take(3)
        .collect();
    assert_eq!(picked.len(), 3);
    let rays: Vec<_> = picked.iter().map(|&index| main.rays[index]).collect();
    let (fresh, cached) = reference_answers(&atmosphere, &rays, 0, None).unwrap();
    assert!(!cached);
    for (slot, &index) in picked.iter().enumerate() {
        let (stored, now) = (&main.answers[index], &fresh.answers[slot]);
        for channel in 0..3 {
            let sigma = (stored.radiance_error[channel].powi(2)
                + now.radiance_error[channel].powi(2))
            .sqrt();
            assert!(
                (stored.radiance[channel] - now.radiance[channel]).abs() <= 4.0 * sigma + 1e-12,
                "ray {:?}, channel {channel}: stored {} against today's {} (σ {sigma:e}): run tools/bless-reference-cache.sh",
                main.rays[index],
                stored.radiance[channel],
                now.radiance[channel]
            );
            assert!((stored.transmittance[channel] - now.transmittance[channel]).abs() < 1e-9);
        }
    }
}

#[test]
fn the_ray_set_covers_the_hard_places() {
    let atmosphere = skylut::atmosphere::earth();
    let rays = ray_set(&atmosphere, RaySet::Full);
    assert!(
        rays.iter().any(|ray| ray.sun_zenith_deg == 0.0)
            && rays.iter().any(|ray| ray.sun_zenith_deg == 95.0)
    );
    for altitude in [0.0, 10_000.0, 160_000.0] {
        assert!(rays.iter().any(|ray| ray.altitude_m == altitude));
    }
    let near_horizon = rays
        .iter()
        .filter(|ray| ray.near_horizon(&atmosphere))
        .count();
    let upward = rays.iter().filter(|ray| ray.view_zenith_deg < 90.0).count();
    // Denser near the horizon: per degree of view zenith, the 2° band around the horizon holds
    // over ten times the rays of the other 178°.
    let band_density = near_horizon as f64 / 2.0;
    let elsewhere_density = (rays.len() - near_horizon) as f64 / 178.0;
    assert!(
        band_density > 10.0 * elsewhere_density,
        "{near_horizon} of {} rays near the horizon",
        rays.len()
    );
    assert!(upward > 0);
}

#[test]
fn the_technique_pass_reads_the_tables_as_the_cpu_sampler_does() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let scene = Scene::default_scene();
    let atmosphere = &scene.atmosphere;
    // Ψ too: the march below reads it.
    let settings = BakeSettings {
        multiple_scattering_transfer: true,
        ..bench::base_settings(&scene, true)
    };
    let mut baker = skylut::bake::Baker::new(&context).unwrap();
    baker.bake(&context, atmosphere, &settings).unwrap();
    let tables = skylut::lut::LutData::read_back(&context, &baker, atmosphere).unwrap();
    let rays = ray_set(atmosphere, RaySet::Quick);
    let probe = TechniqueProbe::new(&context).unwrap();
    // (a) with the sampler's filtering and with the same filtering written out by hand.
    let against_cpu = |technique: Technique| {
        let gpu = probe
            .radiance(&context, &baker, technique, &rays, atmosphere)
            .unwrap();
        let mut compared = 0;
        let mut worst = 0.0f64;
        for (ray, gpu) in rays.iter().zip(&gpu) {
            let (cpu, _) = tables.sky_radiance(ray.camera(atmosphere), ray.view(), ray.sun());
            for channel in 0..3 {
                assert!(
                    gpu[channel].is_finite() && gpu[channel] >= 0.0,
                    "{ray:?}: {gpu:?}"
                );
                if cpu[channel] > 1e-6 {
                    worst = worst.max((gpu[channel] - cpu[channel]).abs() / cpu[channel]);
                    compared += 1;
                }
            }
        }
        println!("{} on the GPU against the CPU sampler: {compared} values, worst relative difference {worst:e}", technique.name());
        assert!(compared > 500, "{compared}");
        worst
    };
    // f32 on the GPU against f64 on the CPU, the same texels and weights: the sampler's weights
    // are the hardware's (lavapipe's are f32), the hand-written ones the CPU sampler's formula.
    let sampler = against_cpu(Technique::Tables);
    assert!(sampler < 2e-3, "{sampler:e}");
    let by_hand = against_cpu(Technique::TablesByHand);
    assert!(by_hand < 2e-3, "{by_hand:e}");
    // A march with many steps converges: 64 steps and 128 agree closely where 4 do not.
    let march = |steps: u32| {
        probe
            .radiance(
                &context,
                &baker,
                Technique::March {
                    steps,
                    transfer: true,
                },
                &rays,
                atmosphere,
            )
            .unwrap()
    };
    let (coarse, fine, finer) = (march(4), march(64), march(128));
    // Relative RMS difference where the sky is lit (a camera on the ground looking down sees a
    // ray of zero length, radiance 0 up to f32 rounding).
    let difference = |a: &[[f64; 4]], b: &[[f64; 4]]| {
        let pairs: Vec<f64> = a
            .iter()
            .zip(b)
            .flat_map(|(a, b)| {
                (0..3)
                    .filter(|&c| b[c] > 1e-4)
                    .map(move |c| ((a[c] - b[c]) / b[c]).powi(2))
            })
            .collect();
        (pairs.iter().sum::<f64>() / pairs.len() as f64).sqrt()
    };
    let (coarse_error, fine_error) = (difference(&coarse, &finer), difference(&fine, &finer));
    println!(
        "march RMS difference to 128 steps: 4 steps {coarse_error:.4}, 64 steps {fine_error:.4}"
    );
    assert!(
        fine_error < 0.1 * coarse_error && fine_error < 0.01,
        "{coarse_error} {fine_error}"
    );
    // The sky-view table holds the march at its texels: a fine table reads back the march it was
    // built from, a coarse one less well.
    let sky_view = |size: [u32; 2]| {
        probe
            .radiance(
                &context,
                &baker,
                Technique::SkyView { size, steps: 64 },
                &rays,
                atmosphere,
            )
            .unwrap()
    };
    let (fine_table, coarse_table) = (
        difference(&sky_view([384, 216]), &fine),
        difference(&sky_view([48, 27]), &fine),
    );
    println!("sky-view table against the march it samples: 384 × 216 {fine_table:.4}, 48 × 27 {coarse_table:.4}");
    assert!(
        fine_table < 0.02 && fine_table < 0.5 * coarse_table,
        "{fine_table} {coarse_table}"
    );
    // Thin air in many short steps: 50 km up looking upward, each of 4096 steps has an optical
    // depth near 10⁻⁸, where 1 − e^(−x) in f32 is all rounding (step_integral's series). The
    // march must not depend on how finely it is cut.
    let thin: Vec<skylut::bench::rays::BenchRay> = [0.0, 30.0, 60.0]
        .iter()
        .map(|&view_zenith_deg| skylut::bench::rays::BenchRay {
            altitude_m: 50_000.0,
            view_zenith_deg,
            view_azimuth_deg: 0.0,
            sun_zenith_deg: 30.0,
        })
        .collect();
    let thin_march = |steps: u32| {
        probe
            .radiance(
                &context,
                &baker,
                Technique::March {
                    steps,
                    transfer: false,
                },
                &thin,
                atmosphere,
            )
            .unwrap()
    };
    let (coarse_thin, fine_thin) = (thin_march(64), thin_march(4096));
    for (coarse, fine) in coarse_thin.iter().zip(&fine_thin) {
        for channel in 0..3 {
            let relative = (fine[channel] - coarse[channel]).abs() / coarse[channel];
            assert!(
                coarse[channel] > 0.0 && relative < 0.01,
                "thin air, 64 against 4096 steps: {coarse:?} {fine:?}"
            );
        }
    }
}

/// The groups `bench --only tail|presets|precision` and the standard sweep run: the tail with
/// and without at one order fewer and more than the base (never the base itself again), the
/// presets at the scene's own sizes with `balanced` as the baseline, each precision a bake of
/// its own, and the orders group baked without the tail (it is read back after every order).
#[test]
fn the_knob_groups_bake_what_their_names_say() {
    let scene = Scene::default_scene();
    // The default scene's orders are chosen by convergence; the sweep fixes them to the count
    // they stop at (`bench::fixed_orders`: 4 on the Earth, orders::orders_stop_where…).
    let automatic = bench::base_settings(&scene, false);
    assert!(automatic.orders_tolerance.is_some());
    let base = BakeSettings {
        scattering_orders: 4,
        orders_tolerance: None,
        ..automatic
    };
    assert!(base.geometric_tail);
    let tail = bench::tail_groups(&base);
    let configurations: Vec<(u32, bool)> = tail
        .iter()
        .map(|group| {
            (
                group.settings.scattering_orders,
                group.settings.geometric_tail,
            )
        })
        .collect();
    assert_eq!(
        configurations,
        [(3, false), (3, true), (4, false), (5, false), (5, true)]
    );
    for group in &tail {
        assert_eq!(group.members.len(), 1);
        assert_eq!(
            group.members[0].name.contains("geometric tail"),
            group.settings.geometric_tail,
            "{}",
            group.members[0].name
        );
    }

    let (presets, baseline) = bench::preset_groups(&scene);
    let names: Vec<&str> = presets
        .iter()
        .map(|group| group.members[0].name.as_str())
        .collect();
    assert_eq!(names, ["fast", "balanced", "reference-grade"]);
    assert_eq!(baseline, 1);
    assert_eq!(
        presets[1].settings,
        BakeSettings::from_scene(&scene),
        "balanced is the default bake, at full size"
    );
    assert!(!presets[0].settings.geometric_tail && presets[0].settings.density_directions == 4);

    for group in bench::precision_groups(&base) {
        assert_eq!(
            TablePrecisions::of(&group.settings),
            group.members[0].precisions
        );
        assert_ne!(TablePrecisions::of(&group.settings).name(), "f32");
    }

    let (groups, baseline) = bench::standard_groups(&base, false);
    assert_eq!(
        (
            groups[baseline].members[0].knob,
            groups[baseline].settings.clone()
        ),
        (Knob::Baseline, base.clone())
    );
    let orders = groups.iter().find(|group| group.members.len() > 1).unwrap();
    assert!(!orders.settings.geometric_tail && orders.settings.scattering_orders == 10);
}

/// What `camera.ground_bound` rests on: over the ground rays (every fourth; reference level 0),
/// tables keeping `scene::ground_bound_r_slices` of 32 r slices (16) stay within half a point of
/// the error with all 32, while 8 slices are measurably worse, so the r slices do matter to
/// these rays and the rule is not free by construction.
#[test]
fn ground_rays_keep_their_accuracy_with_the_ground_bound_r_slices() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let scene = Scene::default_scene();
    let atmosphere = &scene.atmosphere;
    let rays: Vec<_> = ray_set(atmosphere, RaySet::Ground)
        .into_iter()
        .step_by(4)
        .collect();
    assert!(rays
        .iter()
        .all(|ray| ray.altitude_m <= skylut::scene::GROUND_BOUND_MAX_ALTITUDE_M));
    let cache = common::scratch("bench", "ground-cache");
    let (reference, _) = reference_answers(atmosphere, &rays, 0, Some(&cache)).unwrap();
    let mut settings = bench::base_settings(&scene, true);
    settings.scattering_size = [8, 16, 32, 32];
    settings.scattering_orders = 4;
    let kept = skylut::scene::ground_bound_r_slices(32);
    let error_with = |r_slices: u32| {
        let mut baker = skylut::bake::Baker::new(&context).unwrap();
        baker
            .bake(
                &context,
                atmosphere,
                &BakeSettings {
                    scattering_size: [8, 16, 32, r_slices],
                    ..settings.clone()
                },
            )
            .unwrap();
        let tables = skylut::lut::LutData::read_back(&context, &baker, atmosphere).unwrap();
        bench::errors::measure(&tables, atmosphere, &reference).headline()
    };
    let (all, ground_bound, eight) = (error_with(32), error_with(kept), error_with(8));
    println!("ground rays ({} of them), worst channel's RMS: 32 r slices {:.2} %, {kept} {:.2} %, 8 {:.2} %", rays.len(), 100.0 * all, 100.0 * ground_bound, 100.0 * eight);
    assert_eq!(kept, 16);
    assert!(
        ground_bound <= all + 0.005,
        "{kept} r slices: {ground_bound}, all 32: {all}"
    );
    assert!(
        eight > ground_bound + 0.002,
        "8 r slices ({eight}) should be worse than {kept} ({ground_bound})"
    );
    let _ = std::fs::remove_dir_all(&cache);
}

/// The CPU twin of the frame's aerial perspective (`LutData::radiance_to_point`, which
/// `skylut query` answers `distance_m` rows with) against the frame's own WGSL (through the
/// technique pass) over the bench's aerial rays, for both methods: the march (the frame's, with
/// the orders' density) and the tables at the stretch's two ends (sets without the density).
/// The same texels and formula, f64 against f32. The march sums positive terms and agrees to
/// 0.1 % everywhere; the ends' difference of two nearly equal lookups, S(camera) − T·S(point),
/// magnifies f32's rounding of the point's (r, μ) within 5° of level (a 1 km level ray: 1.8 %
/// of the ray's brightest channel) and agrees to 0.2 % elsewhere.
#[test]
fn the_frames_aerial_perspective_has_a_cpu_twin() {
    use skylut::bench::rays::aerial_rays;
    let Some(context) = common::gpu_context() else {
        return;
    };
    let scene = Scene::default_scene();
    let atmosphere = &scene.atmosphere;
    let settings = bench::base_settings(&scene, true);
    assert!(settings.multiple_density, "the default scene marches");
    let mut baker = skylut::bake::Baker::new(&context).unwrap();
    baker.bake(&context, atmosphere, &settings).unwrap();
    let tables = skylut::lut::LutData::read_back(&context, &baker, atmosphere).unwrap();
    assert!(!tables.multiple_density.is_empty());
    let without_density = skylut::lut::LutData {
        multiple_density: Vec::new(),
        ..tables.clone()
    };
    let rays = aerial_rays(atmosphere, false);
    let probe = TechniqueProbe::new(&context).unwrap();
    let (a, b) = skylut::gpu::uniforms::table_scattering(atmosphere);
    let frame = skylut::render::frame::FrameSettings::from_scene(&scene, None).to_gpu(a, b);
    let guard = skylut::lut::horizon_guard_mu();
    for (technique, cpu, near_level_limit, elsewhere_limit) in [
        (
            AerialTechnique::DensityMarch { steps: 0 },
            &tables,
            1e-3,
            1e-3,
        ),
        (AerialTechnique::Tables, &without_density, 3e-2, 2e-3),
    ] {
        let gpu = probe
            .aerial_light(&context, &baker, technique, &rays, atmosphere, &frame)
            .unwrap();
        let (mut in_band, mut compared) = (0, 0);
        // The worst difference near level and elsewhere, relative to the ray's brightest
        // channel (where a channel is dark its f32 error is of the bright one's order), and
        // of T.
        let (mut near_level, mut elsewhere, mut worst_t) = (0.0f64, 0.0f64, 0.0f64);
        for (ray, (gpu_radiance, gpu_transmittance)) in rays.iter().zip(&gpu) {
            let camera = ray.ray.camera(atmosphere);
            let view = ray.ray.view();
            let (radiance, transmittance) =
                cpu.radiance_to_point(atmosphere, camera, view, ray.ray.sun(), ray.distance_m);
            let mu = camera.normalize().dot(view);
            let horizon = -(1.0 - (atmosphere.bottom_radius_m / camera.length()).powi(2))
                .max(0.0)
                .sqrt();
            in_band += ((mu - horizon).abs() < guard) as usize;
            let scale = gpu_radiance[..3].iter().cloned().fold(1e-6, f64::max);
            for channel in 0..3 {
                let difference = (radiance[channel] - gpu_radiance[channel]).abs() / scale;
                let worst = if (ray.ray.view_zenith_deg - 90.0).abs() <= 5.0 {
                    &mut near_level
                } else {
                    &mut elsewhere
                };
                *worst = worst.max(difference);
                worst_t = worst_t.max((transmittance[channel] - gpu_transmittance[channel]).abs());
                compared += 1;
            }
        }
        println!(
            "{}, CPU twin against the frame's WGSL: {compared} values ({in_band} rays in the \
             horizon band); worst difference of the ray's brightest channel {near_level:e} \
             within 5° of level, {elsewhere:e} elsewhere; transmittance {worst_t:e}",
            technique.name()
        );
        assert!(
            compared > 300 && in_band > 0,
            "{compared} values, {in_band} in the band"
        );
        assert!(elsewhere < elsewhere_limit, "{elsewhere:e}");
        assert!(near_level < near_level_limit, "{near_level:e}");
        assert!(worst_t < 1e-3, "{worst_t:e}");
    }
}

/// The frame's aerial perspective (the march with the orders' density, and the volume made of
/// it) against the f64 reference over the bench's aerial rays, with the issue's bounds: at most
/// 2 % RMS in every channel, 5 % within 1° of the horizon, no ray beyond 10 %; and the tables at the stretch's
/// two ends, which cancel near the horizon, far outside them there (35 % at the bench's
/// accuracy). Under `tools/test.sh --full` against the bench's reference (accuracy 1, its noise
/// 0.55 %: 2 min of reference); else against a quick one (accuracy 0, its noise 1.8 %), the RMS
/// bound then 3 % (measured: 2.3 %, against 0.7 % at accuracy 1).
#[test]
fn the_frames_aerial_perspective_is_within_the_issues_bounds_of_the_reference() {
    use skylut::bench::rays::{aerial_rays, aerial_reference_answers};
    let Some(context) = common::gpu_context() else {
        return;
    };
    let scene = Scene::default_scene();
    let atmosphere = &scene.atmosphere;
    let settings = skylut::bake::BakeSettings::from_scene(&scene);
    let mut baker = skylut::bake::Baker::new(&context).unwrap();
    baker.bake(&context, atmosphere, &settings).unwrap();
    let rays = aerial_rays(atmosphere, false);
    let full = common::full_tests();
    let (accuracy, rms_bound) = if full { (1, 0.02) } else { (0, 0.03) };
    let (reference, _) = aerial_reference_answers(atmosphere, &rays, accuracy, None).unwrap();
    let probe = TechniqueProbe::new(&context).unwrap();
    let (a, b) = skylut::gpu::uniforms::table_scattering(atmosphere);
    let frame = skylut::render::frame::FrameSettings::from_scene(&scene, None).to_gpu(a, b);
    let errors_of = |technique: AerialTechnique| {
        let light = probe
            .aerial_light(&context, &baker, technique, &rays, atmosphere, &frame)
            .unwrap();
        bench::errors::measure_answers(atmosphere, &reference, |ray, _| {
            (light[ray].0, Some(light[ray].1))
        })
    };
    let march = errors_of(AerialTechnique::DensityMarch { steps: 0 });
    let ends = errors_of(AerialTechnique::Tables);
    // The frame's volume through its CPU twin (held to its GPU pass in
    // aerial_volume::the_volume_pass_is_its_cpu_twin): one per camera altitude and sun.
    let data = skylut::lut::LutData::read_back(&context, &baker, atmosphere).unwrap();
    let mut volumes = std::collections::HashMap::new();
    let from_volume: Vec<_> = rays
        .iter()
        .map(|ray| {
            let key = (
                ray.ray.altitude_m.to_bits(),
                ray.ray.sun_zenith_deg.to_bits(),
            );
            let volume = volumes.entry(key).or_insert_with(|| {
                data.aerial_volume(atmosphere, ray.ray.camera(atmosphere), ray.ray.sun())
                    .unwrap()
            });
            volume.radiance_to_point(&data, ray.ray.view(), ray.ray.sun(), ray.distance_m)
        })
        .collect();
    let volume = bench::errors::measure_answers(atmosphere, &reference, |ray, _| {
        (from_volume[ray].0, Some(from_volume[ray].1))
    });
    let worst = |values: [f64; 3]| values.iter().cloned().fold(0.0, f64::max);
    println!(
        "aerial perspective against the reference (accuracy {accuracy}, noise {:.2} %): march {:.2} % RMS \
         (horizon {:.2} %, max {:.2} %), volume {:.2} % (horizon {:.2} %, max {:.2} %), tables at the ends {:.2} % (horizon {:.2} %, max {:.2} %)",
        100.0 * march.main.reference_noise_rms,
        100.0 * march.main.worst_rms(),
        100.0 * march.horizon.worst_rms(),
        100.0 * worst(march.main.max).max(worst(march.horizon.max)),
        100.0 * volume.main.worst_rms(),
        100.0 * volume.horizon.worst_rms(),
        100.0 * worst(volume.main.max).max(worst(volume.horizon.max)),
        100.0 * ends.main.worst_rms(),
        100.0 * ends.horizon.worst_rms(),
        100.0 * worst(ends.main.max).max(worst(ends.horizon.max)),
    );
    for (name, errors) in [("march", &march), ("volume", &volume)] {
        assert!(errors.main.rays > 200 && errors.horizon.rays > 30, "{name}");
        assert!(
            errors.main.worst_rms() < rms_bound,
            "{name}: {:?}",
            errors.main
        );
        assert!(
            errors.horizon.worst_rms() < 0.05,
            "{name}: {:?}",
            errors.horizon
        );
        assert!(
            worst(errors.main.max).max(worst(errors.horizon.max)) < 0.10,
            "{name}: {errors:?}"
        );
        assert!(errors.transmittance_max < 0.01, "{name}: {errors:?}");
    }
    assert!(ends.horizon.worst_rms() > 0.2, "{:?}", ends.horizon);
}
