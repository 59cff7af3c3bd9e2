//! The export in Bruneton 2017's conventions (`lut::bruneton`): its files, read back as a host
//! built on his shaders reads them (a 3D texture filtered trilinearly, two ν columns lerped,
//! the Rayleigh phase applied to rgb), give the sky radiance skylut's own sampler gives for the
//! same rays, to the rounding of half floats. No GPU: the golden set `luts/earth/` is converted.

use crate::common;
use glam::DVec3;
use skylut::atmosphere::PhaseFunction;
use skylut::lut::bruneton::{self, BrunetonDescription};
use skylut::lut::files;
use skylut::lut::mapping::ScatteringCoordinates;
use skylut::lut::LutData;
use std::path::Path;

/// A texture read back from its file, with its size.
struct Texture {
    size: [u32; 3],
    texels: Vec<[f32; 4]>,
}

fn read(folder: &Path, description: &BrunetonDescription, name: &str) -> Texture {
    let file = format!("{name}.bin");
    let entry = description
        .files
        .iter()
        .find(|entry| entry.file == file)
        .unwrap_or_else(|| panic!("{file} missing from bruneton.json"));
    let bytes = std::fs::read(folder.join(&file)).unwrap();
    let size = [entry.width, entry.height, entry.depth];
    assert_eq!(
        bytes.len() as u64,
        size.iter().map(|&n| n as u64).product::<u64>() * 8,
        "{file}: RGBA f16 of its size"
    );
    assert_eq!(bytes.len() as u64, entry.bytes);
    Texture {
        size,
        texels: bruneton::decode(&bytes),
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

fn golden() -> LutData {
    files::import(&common::repository("luts/earth"))
        .unwrap()
        .data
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
    let data = golden();
    let folder = common::scratch("bruneton", "export");
    let description = bruneton::export(&data, &folder).expect("export");
    assert!(
        description.left_out.is_empty(),
        "{:?}",
        description.left_out
    );
    assert!(!description.default_sizes, "the golden set is small");
    assert_eq!(description.constants["SCATTERING_TEXTURE_MU_S_SIZE"], 16);
    assert_eq!(description.constants["SCATTERING_TEXTURE_MU_SIZE"], 32);
    let transmittance = read(&folder, &description, "transmittance");
    let combined = read(&folder, &description, "scattering");
    let single_mie = read(&folder, &description, "single_mie_scattering");
    let higher_order = read(&folder, &description, "higher_order_scattering");
    let irradiance = read(&folder, &description, "irradiance");
    assert_eq!(combined.size, [8 * 16, 32, 8]);
    assert_eq!(irradiance.size, [32, 8, 1]);

    // Transmittance is T, not τ: each texel exp(−τ) to the rounding of a half.
    for (stored, depth) in transmittance.texels.iter().zip(&data.transmittance) {
        for c in 0..3 {
            let expected = (-depth[c] as f64).exp();
            assert!(
                (stored[c] as f64 - expected).abs() <= 1e-3 * expected + 1e-7,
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
    for (camera, view, sun) in rays(&data) {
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
        let rgb = scattering(&combined, &data, r, mu, mu_s, nu, ground);
        let mie = scattering(&single_mie, &data, r, mu, mu_s, nu, ground);
        let higher = scattering(&higher_order, &data, r, mu, mu_s, nu, ground);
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
    let mut four = golden();
    four.channels = 4;
    four.wavelengths_nm.push(400.0);
    four.solar_irradiance.push(1.7);
    let folder = common::scratch("bruneton", "refused");
    let error = format!("{:#}", bruneton::export(&four, &folder).unwrap_err());
    assert!(
        error.contains("three wavelengths") && error.contains("4"),
        "{error}"
    );
    let mut warped = golden();
    warped.mapping.mu_warp = 4.0;
    let error = format!("{:#}", bruneton::export(&warped, &folder).unwrap_err());
    assert!(error.contains("bake.mu_warp = 4"), "{error}");
    let mut bright = golden();
    bright.solar_irradiance = vec![1e5; 3];
    let error = format!("{:#}", bruneton::export(&bright, &folder).unwrap_err());
    assert!(error.contains("65504"), "{error}");
    assert!(!folder.exists(), "a refused export leaves no folder");
}
