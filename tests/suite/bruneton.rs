//! The export in Bruneton 2017's conventions (`lut::bruneton`): its files, read back as a host
//! built on his shaders reads them (a 3D texture filtered trilinearly, two ν columns lerped,
//! the Rayleigh phase applied to rgb), give the sky radiance skylut's own sampler gives for the
//! same rays, to the rounding of half floats. No GPU: the golden set `luts/earth/` is converted.

use crate::common;
use glam::DVec3;
use skylut::atmosphere::PhaseFunction;
use skylut::lut::bruneton::{self, BrunetonOptions};
use skylut::lut::files;
use skylut::lut::mapping::ScatteringCoordinates;
use skylut::lut::LutData;
use skylut::scene::Precision;
use std::path::Path;

/// A texture read back from its file, with its size.
struct Texture {
    size: [u32; 3],
    texels: Vec<[f32; 4]>,
}

/// `bruneton.json` of an exported folder, as a host reads it: JSON, no skylut type.
fn description_of(folder: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(folder.join("bruneton.json")).unwrap()).unwrap()
}

/// Texture `name` read from its file with nothing but what `bruneton.json` says of it.
fn read(folder: &Path, description: &serde_json::Value, name: &str) -> Texture {
    let file = format!("{name}.bin");
    let entry = description["files"]
        .as_array()
        .unwrap()
        .iter()
        .find(|entry| entry["file"] == file.as_str())
        .unwrap_or_else(|| panic!("{file} missing from bruneton.json"));
    let bytes = std::fs::read(folder.join(&file)).unwrap();
    let size: [u32; 3] =
        ["width", "height", "depth"].map(|axis| entry[axis].as_u64().unwrap() as u32);
    let precision =
        bruneton::precision_of_pixel_format(entry["pixel_format"].as_str().unwrap()).unwrap();
    let texel_bytes = match precision {
        Precision::F32 => 16,
        Precision::F16 => 8,
    };
    assert_eq!(
        bytes.len() as u64,
        size.iter().map(|&n| n as u64).product::<u64>() * texel_bytes,
        "{file}: RGBA {} of its size",
        precision.name()
    );
    assert_eq!(bytes.len() as u64, entry["bytes"].as_u64().unwrap());
    Texture {
        size,
        texels: bruneton::decode(&bytes, precision),
    }
}

/// What a GPU's trilinear filter with clamp-to-edge returns at normalised (u, v, w).
fn trilinear(texture: &Texture, uvw: [f64; 3]) -> [f64; 4] {
    let taps: Vec<(usize, usize, f64)> = (0..3)
        .map(|axis| {
            let n = texture.size[axis];
            let x = (uvw[axis] * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
            let first = x.floor() as usize;
            (first, (first + 1).min(n as usize - 1), x - first as f64)
        })
        .collect();
    let [width, height, _] = texture.size.map(|n| n as usize);
    let mut sum = [0.0; 4];
    for (z, wz) in [(taps[2].0, 1.0 - taps[2].2), (taps[2].1, taps[2].2)] {
        for (y, wy) in [(taps[1].0, 1.0 - taps[1].2), (taps[1].1, taps[1].2)] {
            for (x, wx) in [(taps[0].0, 1.0 - taps[0].2), (taps[0].1, taps[0].2)] {
                let texel = texture.texels[x + width * (y + height * z)];
                for c in 0..4 {
                    sum[c] += wx * wy * wz * texel[c] as f64;
                }
            }
        }
    }
    sum
}

/// Bruneton's GetScattering: the two ν columns around ν, each a trilinear lookup.
fn scattering(
    texture: &Texture,
    data: &LutData,
    r: f64,
    mu: f64,
    mu_s: f64,
    nu: f64,
    ground: bool,
) -> [f64; 4] {
    let nu_size = data.mapping.scattering_size[0] as f64;
    let uvwz = data.mapping.scattering_uvwz(r, mu, mu_s, nu, ground);
    let coordinate = uvwz[0] * (nu_size - 1.0);
    let column = coordinate.floor();
    let weight = coordinate - column;
    let at = |column: f64| trilinear(texture, [(column + uvwz[1]) / nu_size, uvwz[2], uvwz[3]]);
    let (first, second) = (at(column), at((column + 1.0).min(nu_size - 1.0)));
    std::array::from_fn(|c| first[c] * (1.0 - weight) + second[c] * weight)
}

fn golden_set() -> files::TableSet {
    files::import(&common::repository("luts/earth")).unwrap()
}

/// Rays from 1 km above the ground with the sun 40°, 65° and 80° from the zenith: (camera, view,
/// sun). Away from the μs edges of the table, where a GPU's filter and skylut's differ (the GPU
/// blends neighbouring ν blocks there; Bruneton's shaders accept it).
fn rays(data: &LutData) -> Vec<(DVec3, DVec3, DVec3)> {
    let camera = DVec3::Z * (data.mapping.bottom_radius_km * 1e3 + 1000.0);
    let mut rays = Vec::new();
    for sun_zenith in [40.0f64, 65.0, 80.0] {
        let sun = DVec3::new(
            sun_zenith.to_radians().sin(),
            0.0,
            sun_zenith.to_radians().cos(),
        );
        for view_zenith in [5.0f64, 45.0, 80.0, 89.0, 95.0] {
            for azimuth in [0.0f64, 60.0, 120.0, 180.0] {
                let (zenith, azimuth) = (view_zenith.to_radians(), azimuth.to_radians());
                let view = DVec3::new(
                    zenith.sin() * azimuth.cos(),
                    zenith.sin() * azimuth.sin(),
                    zenith.cos(),
                );
                rays.push((camera, view, sun));
            }
        }
    }
    rays
}

#[test]
fn bruneton_files_give_skylut_s_sky_radiance_and_transmittance() {
    let set = golden_set();
    let data = &set.data;
    let folder = common::scratch("bruneton", "export");
    bruneton::export(&set, BrunetonOptions::default(), &folder).expect("export");
    // From here on the files are read through bruneton.json alone, as a host would.
    let description = description_of(&folder);
    assert!(
        description["left_out"].as_array().unwrap().is_empty(),
        "{}",
        description["left_out"]
    );
    assert_eq!(
        description["default_sizes"], false,
        "the golden set is small"
    );
    let constants = &description["constants"];
    assert_eq!(constants["SCATTERING_TEXTURE_MU_S_SIZE"], 16);
    assert_eq!(constants["SCATTERING_TEXTURE_MU_SIZE"], 32);
    // The header's AtmosphereParameters, lengths in km: the Earth preset the set was baked of,
    // and the mapping's own radii and μs_min, which every lookup below uses.
    let parameters = &description["atmosphere_parameters"];
    let number = |value: &serde_json::Value| value.as_f64().unwrap();
    assert_eq!(
        number(&parameters["bottom_radius"]),
        data.mapping.bottom_radius_km
    );
    assert_eq!(
        number(&parameters["top_radius"]),
        data.mapping.top_radius_km
    );
    assert_eq!(number(&parameters["mu_s_min"]), data.mapping.mu_s_min);
    assert_eq!(number(&parameters["bottom_radius"]), 6360.0);
    assert_eq!(number(&parameters["sun_angular_radius"]), 0.004675);
    assert_eq!(number(&parameters["mie_phase_function_g"]), 0.8);
    assert_eq!(
        parameters["ground_albedo"],
        serde_json::json!([0.1, 0.1, 0.1])
    );
    // Rayleigh: one exponential of 8 km, in the second (unbounded) layer.
    let rayleigh = &parameters["rayleigh_density"];
    assert_eq!(number(&rayleigh[1]["exp_term"]), 1.0);
    assert!((number(&rayleigh[1]["exp_scale_per_km"]) + 1.0 / 8.0).abs() < 1e-12);
    assert_eq!(number(&rayleigh[0]["width_km"]), 0.0);
    // Ozone: the tent of Bruneton's demo, rising to 25 km and falling above.
    let ozone = &parameters["absorption_density"];
    assert_eq!(number(&ozone[0]["width_km"]), 25.0);
    assert!((number(&ozone[0]["linear_term_per_km"]) - 1.0 / 15.0).abs() < 1e-12);
    assert!((number(&ozone[1]["linear_term_per_km"]) + 1.0 / 15.0).abs() < 1e-12);
    for (name, expected) in [
        ("rayleigh_scattering", data.scattering_a),
        ("mie_scattering", data.scattering_b),
    ] {
        for c in 0..3 {
            let stored = number(&parameters[name][c]);
            assert!(
                (stored - expected[c] * 1e3).abs() <= 1e-9 * stored.abs(),
                "{name}[{c}]: {stored} against {} per km",
                expected[c] * 1e3
            );
        }
    }
    // Extinction is scattering and absorption: the aerosol's albedo is below 1.
    assert!(number(&parameters["mie_extinction"][0]) > number(&parameters["mie_scattering"][0]));
    assert!(number(&parameters["absorption_extinction"][1]) > 0.0);
    let transmittance = read(&folder, &description, "transmittance");
    let combined = read(&folder, &description, "scattering");
    let single_mie = read(&folder, &description, "single_mie_scattering");
    let higher_order = read(&folder, &description, "higher_order_scattering");
    let irradiance = read(&folder, &description, "irradiance");
    assert_eq!(combined.size, [8 * 16, 32, 8]);
    assert_eq!(irradiance.size, [32, 8, 1]);

    // Transmittance is T, not τ: each texel exp(−τ), stored as f32 (no half's subnormals).
    for (stored, depth) in transmittance.texels.iter().zip(&data.transmittance) {
        for c in 0..3 {
            let expected = (-depth[c] as f64).exp();
            assert!(
                (stored[c] as f64 - expected).abs() <= 1e-6 * expected + 1e-30,
                "T {} against exp(−τ) {expected}",
                stored[c]
            );
        }
        assert_eq!(stored[3], 1.0);
    }
    // Irradiance has the sun's irradiance folded in.
    for (stored, per_unit) in irradiance.texels.iter().zip(&data.irradiance) {
        for c in 0..3 {
            let expected = per_unit[c] as f64 * data.solar_irradiance[c];
            assert!((stored[c] as f64 - expected).abs() <= 1e-3 * expected + 1e-7);
        }
    }

    // The combined texture's alpha is the first channel of the single Mie-like scattering,
    // the sun's irradiance folded in.
    for (stored, mie) in combined.texels.iter().zip(&data.single_mie) {
        let expected = mie[0] as f64 * data.solar_irradiance[0];
        assert!((stored[3] as f64 - expected).abs() <= 1e-3 * expected + 1e-7);
    }

    // A host's GetSkyRadiance over the files against skylut's sampler over its own set.
    let mie_phase = data.phase_b;
    let (mut worst_single, mut worst_higher, mut worst_total, mut worst_extrapolated) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (camera, view, sun) in rays(data) {
        let (expected, _) = data.sky_radiance(camera, view, sun);
        let r = camera.length() / 1e3;
        let mu = camera.dot(view) / (r * 1e3);
        let mu_s = camera.dot(sun) / (r * 1e3);
        let nu = view.dot(sun);
        let ground = data.mapping.ray_intersects_ground(r, mu);
        let coordinates = ScatteringCoordinates {
            r,
            mu,
            mu_s,
            nu,
            intersects_ground: ground,
        };
        let (rayleigh_phase, mie_phase) =
            (PhaseFunction::Rayleigh.evaluate(nu), mie_phase.evaluate(nu));
        let rgb = scattering(&combined, data, r, mu, mu_s, nu, ground);
        let mie = scattering(&single_mie, data, r, mu, mu_s, nu, ground);
        let higher = scattering(&higher_order, data, r, mu, mu_s, nu, ground);
        let own_single_a = data.sample_scattering(&data.scattering, coordinates);
        let own_single_b = data.sample_scattering(&data.single_mie, coordinates);
        let own_multiple = data.sample_scattering(&data.multiple, coordinates);
        // Bruneton's GetExtrapolatedSingleMieScattering from the combined texture's alpha.
        let extrapolated = |c: usize| {
            rgb[c] * rgb[3] / rgb[0]
                * (data.scattering_a[0] / data.scattering_b[0])
                * (data.scattering_b[c] / data.scattering_a[c])
        };
        let relative = |value: f64, expected: f64| (value - expected).abs() / expected;
        for c in 0..3 {
            let sun_irradiance = data.solar_irradiance[c];
            // Single scattering: the same texels, to the rounding of halves.
            let single = (rgb[c] - higher[c]) * rayleigh_phase + mie[c] * mie_phase;
            let own =
                (own_single_a[c] * rayleigh_phase + own_single_b[c] * mie_phase) * sun_irradiance;
            worst_single = worst_single.max(relative(single, own));
            // Orders 2 and up: stored over the Rayleigh phase of each ν column, so that the
            // lerp between two columns times the phase at ν differs from the lerp of the
            // radiance by the change of that phase over a column (Bruneton's approximation).
            worst_higher = worst_higher.max(relative(
                higher[c] * rayleigh_phase,
                own_multiple[c] * sun_irradiance,
            ));
            worst_total = worst_total.max(relative(
                rgb[c] * rayleigh_phase + mie[c] * mie_phase,
                expected[c],
            ));
            worst_extrapolated = worst_extrapolated.max(relative(
                rgb[c] * rayleigh_phase + extrapolated(c) * mie_phase,
                expected[c],
            ));
        }
    }
    println!(
        "worst relative error from Bruneton's files: single scattering {worst_single:.2e}, orders 2+ {worst_higher:.2e}, sky radiance {worst_total:.2e}, with the Mie extrapolated from alpha {worst_extrapolated:.2e}"
    );
    assert!(worst_single < 1e-3, "single scattering: {worst_single}");
    // With Nν = 8 the Rayleigh phase changes by up to a third over a column.
    assert!(worst_higher < 0.04, "orders 2 and up: {worst_higher}");
    assert!(worst_total < 0.015, "sky radiance: {worst_total}");
    // Bruneton's extrapolation takes the combined rgb, which holds the higher orders too, as
    // Rayleigh-like: his approximation, measured here, not skylut's error.
    assert!(
        worst_extrapolated < 0.2,
        "extrapolated Mie: {worst_extrapolated}"
    );
    let _ = std::fs::remove_dir_all(&folder);
}

#[test]
fn bruneton_export_refuses_what_his_conventions_cannot_hold_and_writes_nothing() {
    let export = |set: &files::TableSet, folder: &Path| {
        format!(
            "{:#}",
            bruneton::export(set, BrunetonOptions::default(), folder).unwrap_err()
        )
    };
    let mut four = golden_set();
    four.data.channels = 4;
    four.data.wavelengths_nm.push(400.0);
    four.data.solar_irradiance.push(1.7);
    let folder = common::scratch("bruneton", "refused");
    let error = export(&four, &folder);
    assert!(
        error.contains("three wavelengths") && error.contains("4"),
        "{error}"
    );
    let mut warped = golden_set();
    warped.data.mapping.mu_warp = 4.0;
    let error = export(&warped, &folder);
    assert!(error.contains("bake.mu_warp = 4"), "{error}");
    let mut bright = golden_set();
    bright.data.solar_irradiance = vec![1e5; 3];
    let error = export(&bright, &folder);
    assert!(error.contains("65504"), "{error}");
    assert!(!folder.exists(), "a refused export leaves no folder");
}

#[test]
fn bruneton_export_stores_the_transmittance_as_asked_and_says_when_no_header_fits() {
    // Half floats for three-geospatial's loader: the same T to a half's rounding, eight bytes a
    // texel, and the file's entry says so.
    let mut set = golden_set();
    let folder = common::scratch("bruneton", "halves");
    bruneton::export(
        &set,
        BrunetonOptions {
            transmittance_precision: Precision::F16,
        },
        &folder,
    )
    .unwrap();
    let description = description_of(&folder);
    let transmittance = read(&folder, &description, "transmittance");
    for (stored, depth) in transmittance.texels.iter().zip(&set.data.transmittance) {
        let expected = (-depth[2] as f64).exp();
        assert!((stored[2] as f64 - expected).abs() <= 1e-3 * expected + 1e-7);
    }
    assert_eq!(
        description["files"][0]["pixel_format"],
        "RGBA f16 little-endian"
    );
    let _ = std::fs::remove_dir_all(&folder);

    // Two Rayleigh-phase constituents have no AtmosphereParameters: the textures are written,
    // the json says why the header is missing.
    let second = set.provenance.atmosphere.constituents[0].clone();
    set.provenance.atmosphere.constituents.push(second);
    let folder = common::scratch("bruneton", "no-header");
    let written = bruneton::export(&set, BrunetonOptions::default(), &folder).unwrap();
    assert!(written.atmosphere_parameters.is_none());
    let description = description_of(&folder);
    assert!(description["atmosphere_parameters"].is_null());
    let reason = description["atmosphere_parameters_left_out"]
        .as_str()
        .unwrap();
    assert!(reason.contains("2 Rayleigh-phase constituents"), "{reason}");
    assert!(bruneton::precision_of_pixel_format("RGBA f64").is_err());
    let _ = std::fs::remove_dir_all(&folder);
}
