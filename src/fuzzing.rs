//! The bodies of the fuzz targets: any bytes into each parser of outside input (scene files,
//! table files, manifests), which must answer with a value or an error, never panic, and never
//! allocate more than a real input of that kind needs. `fuzz/` runs them under cargo-fuzz;
//! `tests/suite/hard_cases_files.rs` runs them on proptest's random bytes and on mutated real files,
//! so they are built and exercised by every test run. A panic here is a bug found.

use crate::bake::tables::TableId;
use crate::lut::files::{decode_table, parse_manifest};
use crate::lut::LutData;
use crate::scene::Scene;
use glam::DVec3;

/// Scene text: a scene that parses has a valid atmosphere and parses back from its own TOML to
/// the same scene.
pub fn scene_file(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let Ok(scene) = Scene::parse(text, "fuzz.toml") else {
        return;
    };
    if let Err(error) = scene.atmosphere.validate() {
        panic!("a parsed scene has an invalid atmosphere: {error}");
    }
    let written = scene.to_toml();
    let again = match Scene::parse(&written, "round-trip.toml") {
        Ok(again) => again,
        Err(error) => panic!("a parsed scene's own TOML does not parse: {error}\n{written}"),
    };
    assert_eq!(
        again.atmosphere, scene.atmosphere,
        "the atmosphere changed in a TOML round trip"
    );
    assert_eq!(
        again.to_toml(),
        written,
        "the scene changed in a TOML round trip"
    );
}

/// An EXR table file: a table that decodes has exactly the texels its layout declares.
pub fn table_file(bytes: &[u8]) {
    let Ok(table) = decode_table(bytes) else {
        return;
    };
    let layout = &table.layout;
    assert_eq!(
        table.texels.len() as u64,
        layout.image_width as u64 * layout.image_height as u64,
        "texel count against the layout"
    );
}

/// A manifest: one that passes its checks describes tables that can be allocated and sampled;
/// the sampler, given zero tables of those sizes (and none for the tables it omits), answers
/// finite values for a few rays.
pub fn manifest(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let Ok(manifest) = parse_manifest(text) else {
        return;
    };
    let lut = manifest.lut;
    let mapping = lut.mapping;
    let count = |size: &[u32]| size.iter().map(|&n| n as usize).product::<usize>();
    // Sample only sets of at most 2²² texels in all (64 MiB of zeros): past that the parse is
    // what was under test, and a fuzzer's memory limit would stop the run.
    let all = count(&mapping.transmittance_size)
        + 4 * count(&mapping.scattering_size)
        + count(&mapping.irradiance_size)
        + count(&lut.transfer_size);
    if all > 1 << 22 {
        return;
    }
    let texels = |size: &[u32]| vec![[0.0f32; 4]; count(size)];
    // A table the manifest omits stays empty, as an import leaves it.
    let optional = |table: TableId, size: &[u32]| {
        if lut.omits(table) {
            Vec::new()
        } else {
            texels(size)
        }
    };
    let (single_mie, multiple, multiple_density, irradiance) = (
        optional(TableId::SingleMie, &mapping.scattering_size),
        optional(TableId::Multiple, &mapping.scattering_size),
        optional(TableId::MultipleDensity, &mapping.scattering_size),
        optional(TableId::Irradiance, &mapping.irradiance_size),
    );
    let data = LutData {
        transmittance: texels(&mapping.transmittance_size),
        scattering: texels(&mapping.scattering_size),
        single_mie,
        multiple,
        multiple_density,
        irradiance,
        transfer: texels(&lut.transfer_size),
        ..lut
    };
    let bottom_m = crate::units::m_from_km(mapping.bottom_radius_km);
    let top_m = crate::units::m_from_km(mapping.top_radius_km);
    for (camera_m, view) in [
        (bottom_m, DVec3::Z),
        (0.5 * (bottom_m + top_m), DVec3::X),
        (2.0 * top_m, -DVec3::Z),
    ] {
        let (radiance, transmittance) = data.sky_radiance(
            DVec3::new(0.0, 0.0, camera_m),
            view,
            DVec3::new(0.6, 0.0, 0.8),
        );
        assert!(
            radiance
                .iter()
                .chain(&transmittance)
                .all(|value| value.is_finite()),
            "{radiance:?} {transmittance:?}"
        );
    }
}
