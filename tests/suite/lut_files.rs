//! Tables as files: the EXR export round-trips bit for bit, import refuses files that do not
//! match their manifest, `diff` measures what it claims, and fresh bakes match the goldens in
//! `luts/` (regenerated only by `tools/bless-luts.sh`), while a perturbed bake does not.

use crate::common;

use skylut::lut::diff::{diff_paths, diff_tables};
use skylut::lut::files::{self, TableSet};
use skylut::scene::Scene;
use std::path::{Path, PathBuf};

/// The RMS relative error a fresh bake may show against its golden, per table (worst channel;
/// `skylut diff`'s "rms rel"). Lavapipe bakes bit-identically run to run. Another adapter rounds
/// f32 exp, sqrt and the geometry differently; moving the planet's radii by ±1 m or 0.3 m (2 f32
/// ulps of 6360 km) stands in for that here: it moves a few twilight and horizon texels, where the
/// edge of the planet's shadow or the horizon crosses a sample, by up to 30 % of themselves
/// (single Mie; 1.4 % scattering, 0.4 % multiple), so a largest relative error cannot hold them,
/// but the RMS by at most 2.6·10⁻³ (single Mie), 2.1·10⁻⁴ (scattering, multiple), 6.6·10⁻⁵
/// (irradiance), 10⁻⁵ (transmittance, Ψ). A 1 % change of Rayleigh, Mie or the ground albedo
/// moves the tables it enters by an RMS of 3·10⁻⁴ to 3·10⁻² (the least, Mie: irradiance
/// 3.5·10⁻⁴, transmittance 5.1·10⁻⁴, scattering 9.2·10⁻⁴, multiple 1.6·10⁻³, single Mie
/// 7.0·10⁻³). Each tolerance sits about halfway between the two on a log scale
/// (`golden_tables_tell_a_change_of_physics_from_a_change_of_rounding` prints them).
const GOLDEN_RMS_TOLERANCE: [(&str, f64); 7] = [
    ("transmittance", 5e-5),
    ("irradiance", 1.5e-4),
    ("scattering", 4.5e-4),
    ("single_mie", 4.3e-3),
    ("multiple", 5e-4),
    ("multiple_density", 5e-4),
    ("transfer", 5e-5),
];

use common::repository;

fn scratch(name: &str) -> PathBuf {
    common::scratch("lut-files", name)
}

fn golden_scene(name: &str) -> Scene {
    Scene::load(&repository(&format!("luts/{name}.toml"))).expect("golden scene parses")
}

fn bake(context: &skylut::gpu::GpuContext, scene: &Scene) -> TableSet {
    files::bake_set(context, scene, &mut |_| {}).expect("bake")
}

/// Every table's RMS relative error against the golden (its worst channel's), with its
/// tolerance: (table, RMS, tolerance, largest relative error).
fn against_golden(fresh: &Path, golden: &Path) -> Vec<(String, f64, f64, f64)> {
    let report = diff_paths(fresh, golden).expect("diff against the golden");
    assert!(
        report.unmatched.is_empty(),
        "the fresh set and the golden hold the same tables: {:?}",
        report.unmatched
    );
    let omitted = files::read_manifest(golden)
        .expect("the golden's manifest")
        .lut
        .omitted_tables
        .len();
    assert_eq!(
        report.tables.len() + omitted,
        GOLDEN_RMS_TOLERANCE.len(),
        "every table is compared"
    );
    report
        .tables
        .iter()
        .map(|table| {
            let tolerance = GOLDEN_RMS_TOLERANCE
                .iter()
                .find(|(name, _)| *name == table.table)
                .expect("a tolerance per table")
                .1;
            assert_eq!(table.non_finite(), 0, "{}: NaN or Inf texels", table.table);
            let rms = table
                .channels
                .iter()
                .map(|channel| channel.rms_rel)
                .fold(0.0, f64::max);
            (table.table.clone(), rms, tolerance, table.max_rel())
        })
        .collect()
}

/// The tables of `checks` over their RMS tolerance.
fn over_tolerance(checks: &[(String, f64, f64, f64)]) -> Vec<&str> {
    checks
        .iter()
        .filter(|(_, rms, tolerance, _)| rms > tolerance)
        .map(|(table, ..)| table.as_str())
        .collect()
}

/// `scene` baked and exported into a scratch folder named `name`.
fn exported(context: &skylut::gpu::GpuContext, scene: &Scene, name: &str) -> PathBuf {
    let folder = scratch(name);
    files::export(&bake(context, scene), &folder).expect("export");
    folder
}

/// The golden scene `name` with its radii moved by `metres`.
fn nudged_scene(name: &str, metres: f64) -> Scene {
    let mut scene = golden_scene(name);
    scene.atmosphere.bottom_radius_m += metres;
    scene.atmosphere.top_radius_m += metres;
    scene
}

/// The golden scene `name` with the scattering of its constituent `constituent` (or, for
/// "albedo", the ground albedo) 1 % higher.
fn one_percent_more(name: &str, constituent: &str) -> Scene {
    let mut scene = golden_scene(name);
    let atmosphere = &mut scene.atmosphere;
    if constituent == "albedo" {
        atmosphere
            .ground_albedo
            .iter_mut()
            .for_each(|value| *value *= 1.01);
    }
    for value in atmosphere
        .constituents
        .iter_mut()
        .filter(|candidate| candidate.name == constituent)
        .flat_map(|candidate| candidate.scattering_per_m.iter_mut())
    {
        *value *= 1.01;
    }
    scene
}

#[test]
fn fresh_bakes_match_the_golden_tables() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    for name in ["earth", "mars"] {
        let folder = exported(&context, &golden_scene(name), &format!("fresh-{name}"));
        let checks = against_golden(&folder, &repository(&format!("luts/{name}")));
        println!("{name} (table, RMS relative, tolerance, largest relative): {checks:?}");
        let over = over_tolerance(&checks);
        assert!(over.is_empty(), "{name}: tables over their RMS tolerance against luts/{name}: {over:?} in {checks:?}; if the change is deliberate, run tools/bless-luts.sh");
        let _ = std::fs::remove_dir_all(&folder);
    }
}

/// The golden tables tell a change of physics from one of rounding: the Earth's baked with its
/// radii moved by ±1 m and 0.3 m (rounding's stand-in) stay within every RMS tolerance though a
/// fixed tolerance on the largest relative error, 2·10⁻³ as the goldens once had, fails them at
/// their twilight and horizon texels; 1 % more Rayleigh scattering, Mie scattering or ground
/// albedo fails every table it enters.
#[test]
fn golden_tables_tell_a_change_of_physics_from_a_change_of_rounding() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let golden = repository("luts/earth");
    // `scene` baked, exported and held to the golden; the folder removed again.
    let checked = |scene: &Scene, name: &str| {
        let folder = exported(&context, scene, name);
        let checks = against_golden(&folder, &golden);
        let _ = std::fs::remove_dir_all(&folder);
        checks
    };
    let mut failures = Vec::new();
    for metres in [1.0, -1.0, 0.3] {
        let checks = checked(&nudged_scene("earth", metres), &format!("nudged{metres}"));
        println!("radii {metres:+} m: {checks:?}");
        let over = over_tolerance(&checks);
        if !over.is_empty() {
            failures.push(format!("radii {metres:+} m: {over:?} over in {checks:?}"));
        }
        let fixed_maximum: Vec<&str> = checks
            .iter()
            .filter(|(_, _, _, max_rel)| *max_rel > 2e-3)
            .map(|(table, ..)| table.as_str())
            .collect();
        if !fixed_maximum.contains(&"scattering") {
            failures.push(format!(
                "radii {metres:+} m: a fixed maximum would pass scattering: {checks:?}"
            ));
        }
    }
    // What each change enters: Rayleigh and Mie every table, the albedo the orders' tables and
    // the ground's light (single scattering does not see the ground).
    let every_table: Vec<&str> = GOLDEN_RMS_TOLERANCE
        .iter()
        .map(|(table, _)| *table)
        .collect();
    for (constituent, tables) in [
        ("rayleigh", every_table.clone()),
        ("mie", every_table.clone()),
        (
            "albedo",
            vec!["irradiance", "multiple", "multiple_density", "transfer"],
        ),
    ] {
        let checks = checked(
            &one_percent_more("earth", constituent),
            &format!("more-{constituent}"),
        );
        println!("1 % more {constituent}: {checks:?}");
        let over = over_tolerance(&checks);
        for table in tables {
            if !over.contains(&table) {
                failures.push(format!("1 % more {constituent} passes {table}: {checks:?}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn files_of(folder: &Path) -> Vec<(String, Vec<u8>)> {
    let mut entries: Vec<(String, Vec<u8>)> = std::fs::read_dir(folder)
        .unwrap()
        .map(|entry| {
            let path = entry.unwrap().path();
            (
                path.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&path).unwrap(),
            )
        })
        .collect();
    entries.sort();
    entries
}

#[test]
fn export_import_export_is_bit_identical_and_samples_the_same() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let scene = golden_scene("mars");
    let set = bake(&context, &scene);
    let (first, second) = (scratch("first"), scratch("second"));
    files::export(&set, &first).expect("export");
    let imported = files::import(&first).expect("import");
    files::export(&imported, &second).expect("export again");
    let (a, b) = (files_of(&first), files_of(&second));
    // Mars folds Mie into alpha: its set leaves the single-Mie table out.
    assert_eq!(
        set.data
            .omitted_tables
            .iter()
            .map(|table| table.table.name())
            .collect::<Vec<_>>(),
        ["single_mie"]
    );
    assert_eq!(
        a.len(),
        7,
        "six tables and a manifest: {:?}",
        a.iter().map(|entry| &entry.0).collect::<Vec<_>>()
    );
    for ((name_a, bytes_a), (name_b, bytes_b)) in a.iter().zip(&b) {
        assert_eq!(name_a, name_b);
        assert!(
            bytes_a == bytes_b,
            "{name_a} differs after export → import → export"
        );
    }
    assert!(
        !a.iter().any(|(name, _)| name.contains("partial")),
        "no temporary file left behind"
    );
    assert_eq!(imported.data.transmittance, set.data.transmittance);
    assert_eq!(imported.data.scattering, set.data.scattering);
    assert_eq!(imported.provenance, set.provenance);
    // The imported tables answer exactly as the baked ones.
    let (camera, view, sun) = (
        glam::DVec3::new(0.0, 0.0, scene.atmosphere.bottom_radius_m + 1000.0),
        glam::DVec3::new(0.6, 0.0, 0.8),
        glam::DVec3::new(0.0, 0.8, 0.6),
    );
    assert_eq!(
        imported.data.sky_radiance(camera, view, sun),
        set.data.sky_radiance(camera, view, sun)
    );
    // A set diffed against itself reports zero everywhere.
    let report = diff_paths(&first, &second).expect("diff");
    assert_eq!(report.max_rel(), 0.0);
    assert!(report
        .tables
        .iter()
        .flat_map(|table| &table.channels)
        .all(|channel| channel.max_abs == 0.0 && channel.compared > 0));
    let _ = std::fs::remove_dir_all(&first);
    let _ = std::fs::remove_dir_all(&second);
}

/// A copy of the golden earth set to break.
fn copy_of_golden(name: &str) -> PathBuf {
    common::copy_of_set("luts/earth", scratch(name))
}

#[test]
fn import_refuses_sets_that_do_not_match_their_manifest() {
    // The golden itself imports.
    let golden = files::import(&repository("luts/earth")).expect("the golden imports");
    assert_eq!(golden.data.mapping.scattering_size, [8, 16, 32, 8]);

    let truncated = copy_of_golden("truncated");
    let bytes = std::fs::read(truncated.join("scattering.exr")).unwrap();
    std::fs::write(truncated.join("scattering.exr"), &bytes[..bytes.len() / 2]).unwrap();
    let error = common::import_error(&truncated);
    assert!(error.contains("scattering.exr"), "names the file: {error}");

    let resized = copy_of_golden("resized");
    let manifest = std::fs::read_to_string(resized.join("manifest.json")).unwrap();
    let mut value: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    value["lut"]["mapping"]["transmittance_size"] = serde_json::json!([32, 16]);
    value["tables"][0]["layout"]["size"] = serde_json::json!([32, 16]);
    std::fs::write(
        resized.join("manifest.json"),
        serde_json::to_string(&value).unwrap(),
    )
    .unwrap();
    let error = common::import_error(&resized);
    // The manifest's own check sees that the layout's image no longer follows from its sizes.
    assert!(
        error.contains("manifest.json") && error.contains("\"transmittance\" does not follow"),
        "names the table and the mismatch: {error}"
    );

    let versioned = copy_of_golden("versioned");
    let manifest = std::fs::read_to_string(versioned.join("manifest.json")).unwrap();
    std::fs::write(
        versioned.join("manifest.json"),
        manifest.replacen("\"format_version\": 2", "\"format_version\": 99", 1),
    )
    .unwrap();
    let error = common::import_error(&versioned);
    assert!(
        error.contains("version 99") && error.contains("accepted"),
        "names the version and what is accepted: {error}"
    );

    let swapped = copy_of_golden("swapped");
    std::fs::copy(
        swapped.join("single_mie.exr"),
        swapped.join("scattering.exr"),
    )
    .unwrap();
    let error = common::import_error(&swapped);
    assert!(
        error.contains("scattering.exr"),
        "a file of another table is refused: {error}"
    );

    let foreign = copy_of_golden("foreign");
    std::fs::copy(
        repository("luts/mars/transfer.exr"),
        foreign.join("transfer.exr"),
    )
    .unwrap();
    let error = common::import_error(&foreign);
    assert!(
        error.contains("transfer.exr"),
        "a file of another bake is refused: {error}"
    );

    for folder in [truncated, resized, versioned, swapped, foreign] {
        let _ = std::fs::remove_dir_all(folder);
    }
}

#[test]
fn diff_measures_a_known_perturbation_and_locates_it() {
    let path = repository("luts/earth/transmittance.exr");
    let original = files::read_table_file(&path).expect("read");
    let mut perturbed = original.clone();
    // One texel of the green channel 3 % high, another's blue NaN.
    let (x, y) = (10u32, 5u32);
    let width = original.layout.image_width;
    perturbed.texels[(x + width * y) as usize][1] *= 1.03;
    perturbed.texels[0][2] = f32::NAN;
    let report = diff_tables(&perturbed, &original).expect("diff");
    let green = &report.channels[1];
    assert!(
        (green.max_rel - 0.03).abs() < 1e-6,
        "max rel {}",
        green.max_rel
    );
    assert_eq!(green.max_rel_at.texel, [x, y, 0]);
    let (r, mu) = original
        .layout
        .mapping
        .transmittance_r_mu([(x as f64 + 0.5) / 64.0, (y as f64 + 0.5) / 16.0]);
    assert_eq!((green.max_rel_at.r_km, green.max_rel_at.mu), (r, Some(mu)));
    assert!(
        (green.mean_rel - 0.03 / 1024.0).abs() < 1e-7,
        "mean rel {}",
        green.mean_rel
    );
    assert!(
        (green.rms_rel - 0.03 / 32.0).abs() < 1e-7,
        "rms rel {}",
        green.rms_rel
    );
    assert_eq!(report.channels[2].nan_a, 1);
    assert_eq!(report.channels[2].compared, 1023);
    assert_eq!(report.channels[0].max_rel, 0.0);
}

#[test]
fn scattering_texel_locations_invert_the_mapping() {
    let file = files::read_table_file(&repository("luts/earth/scattering.exr")).expect("read");
    let layout = &file.layout;
    // ν index 5, μs index 3, μ row 20, r slice 6.
    let location = skylut::lut::diff::Location::of(layout, 5 * 16 + 3, 20, 6);
    assert_eq!(location.index, vec![5, 3, 20, 6]);
    let mapping = layout.mapping;
    let intersects_ground = location.mu.unwrap() < 0.0
        && mapping.ray_intersects_ground(location.r_km, location.mu.unwrap());
    let uvwz = mapping.scattering_uvwz(
        location.r_km,
        location.mu.unwrap(),
        location.mu_s.unwrap(),
        location.nu.unwrap(),
        intersects_ground,
    );
    let expected = [5.0 / 7.0, 3.5 / 16.0, 20.5 / 32.0, 6.5 / 8.0];
    for (got, want) in uvwz.iter().zip(expected) {
        assert!(
            (got - want).abs() < 1e-9,
            "uvwz {uvwz:?} against {expected:?}"
        );
    }
}

#[test]
fn heat_maps_are_written_per_slice() {
    let folder = scratch("heatmaps");
    let golden = repository("luts/earth");
    let report = diff_paths(&golden, &golden).expect("diff");
    let written = report.write_heatmaps(&folder).expect("heat maps");
    // 3 two-dimensional tables, 4 four-dimensional ones of 8 slices.
    assert_eq!(written.len(), 3 + 4 * 8);
    let image = common::Picture::open(folder.join("scattering_slice007.png")).expect("a PNG");
    assert_eq!(
        (image.width(), image.height()),
        (256, 64),
        "128 × 32 texels, scaled ×2"
    );
    assert!(
        image.pixels().all(|pixel| pixel[..3] == [0, 0, 0]),
        "zero error is black"
    );
    assert_eq!(skylut::lut::diff::heat_colour(1.0), [255, 255, 255]);
    assert_eq!(skylut::lut::diff::heat_colour(f32::NAN), [255, 0, 255]);
    let _ = std::fs::remove_dir_all(&folder);
}

/// A scene whose effects leave tables unused (no Mie, no orders) bakes them as one-texel
/// placeholders and exports a set without them, each omission named with its reason in the
/// manifest; the set imports, and it samples and draws exactly as a set holding those tables
/// as zeros. A manifest that omits a table every set needs, or that both lists and omits one,
/// is refused.
#[test]
fn a_set_leaves_out_the_tables_of_effects_that_are_off() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let mut file = golden_scene("earth").to_file();
    file.effects.mie = false;
    file.effects.multiple_scattering = false;
    let scene = Scene::resolve(file).expect("the sky-only scene resolves");
    assert!(!scene.effects.mie && !scene.effects.multiple_scattering);
    let set = bake(&context, &scene);
    let omitted: Vec<&str> = set
        .data
        .omitted_tables
        .iter()
        .map(|table| table.table.name())
        .collect();
    assert_eq!(
        omitted,
        ["irradiance", "single_mie", "multiple", "multiple_density"],
        "{:?}",
        set.data.omitted_tables
    );
    assert!(set
        .data
        .omitted_tables
        .iter()
        .all(|table| !table.reason.is_empty()));
    assert!(
        set.data.single_mie.is_empty()
            && set.data.multiple.is_empty()
            && set.data.multiple_density.is_empty()
            && set.data.irradiance.is_empty()
    );

    let folder = scratch("omitted");
    let manifest = files::export(&set, &folder).expect("export");
    let mut exr_files: Vec<String> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.ends_with(".exr"))
        .collect();
    exr_files.sort();
    assert_eq!(
        exr_files,
        ["scattering.exr", "transfer.exr", "transmittance.exr"]
    );
    assert_eq!(manifest.tables.len(), 3);
    let imported = files::import(&folder).expect("the set without its omitted tables imports");
    assert_eq!(
        files::tables_of(&imported.data),
        files::tables_of(&set.data)
    );
    assert_eq!(imported.data.omitted_tables, set.data.omitted_tables);

    // The same tables with the omitted ones present and zero: the CPU sampler and a frame
    // agree with the omitting set.
    let mut zeros = set.data.clone();
    let texels = |size: &[u32]| size.iter().product::<u32>() as usize;
    zeros.irradiance = vec![[0.0; 4]; texels(&zeros.mapping.irradiance_size)];
    zeros.single_mie = vec![[0.0; 4]; texels(&zeros.mapping.scattering_size)];
    zeros.multiple = vec![[0.0; 4]; texels(&zeros.mapping.scattering_size)];
    zeros.multiple_density = vec![[0.0; 4]; texels(&zeros.mapping.scattering_size)];
    zeros.omitted_tables.clear();
    let camera = glam::DVec3::new(0.0, 0.0, 6_361_000.0);
    for (view_zenith, sun_zenith) in [(0.0f64, 30.0f64), (89.0, 88.0), (120.0, 60.0)] {
        let view = glam::DVec3::new(
            view_zenith.to_radians().sin(),
            0.0,
            view_zenith.to_radians().cos(),
        );
        let sun = glam::DVec3::new(
            0.0,
            sun_zenith.to_radians().sin(),
            sun_zenith.to_radians().cos(),
        );
        assert_eq!(
            imported.data.sky_radiance(camera, view, sun),
            zeros.sky_radiance(camera, view, sun),
            "view {view_zenith}°, sun {sun_zenith}°"
        );
    }
    let mut frame_scene = scene.clone();
    frame_scene.render.width = 48;
    frame_scene.render.height = 27;
    frame_scene.render.dither = false;
    frame_scene.camera.view_zenith_deg = 80.0;
    frame_scene.sun.zenith_deg = 70.0;
    let frame_of = |data: &skylut::lut::LutData| {
        let set = TableSet {
            data: data.clone(),
            provenance: imported.provenance.clone(),
        };
        skylut::render::headless::render_scene(
            &context,
            &frame_scene,
            skylut::render::source::TableSource::Set(&set),
        )
        .expect("render")
        .frame
    };
    let uploaded = skylut::render::UploadedTables::new(
        &context,
        &imported.data,
        &imported.provenance.atmosphere,
    );
    use skylut::gpu::uniforms::{
        ABSENT_IRRADIANCE, ABSENT_MULTIPLE, ABSENT_MULTIPLE_DENSITY, ABSENT_SINGLE_B,
    };
    assert_eq!(
        uploaded.layout.absent_tables,
        ABSENT_SINGLE_B | ABSENT_MULTIPLE | ABSENT_IRRADIANCE | ABSENT_MULTIPLE_DENSITY,
        "the upload marks the omitted tables absent"
    );
    assert_eq!(
        skylut::render::UploadedTables::new(&context, &zeros, &imported.provenance.atmosphere)
            .layout
            .absent_tables,
        0
    );
    let (omitting, zero_filled) = (frame_of(&imported.data), frame_of(&zeros));
    assert!(
        omitting.hdr.iter().any(|pixel| pixel[0] > 0.0),
        "the frame shows a sky"
    );
    assert_eq!(
        omitting.hdr, zero_filled.hdr,
        "an omitted table draws as a zero one"
    );

    // A manifest may omit only the tables of effects that can be off, and never list one too.
    let manifest_text = std::fs::read_to_string(folder.join(files::MANIFEST_NAME)).unwrap();
    let omits_transmittance = manifest_text.replacen(
        "\"table\": \"irradiance\",\n        \"reason\"",
        "\"table\": \"transmittance\",\n        \"reason\"",
        1,
    );
    assert_ne!(
        omits_transmittance, manifest_text,
        "the manifest's omission entry has the expected shape"
    );
    let error = format!(
        "{:#}",
        files::parse_manifest(&omits_transmittance).unwrap_err()
    );
    assert!(
        error.contains("lut.omitted_tables[0].table") && error.contains("\"transmittance\""),
        "{error}"
    );
    // A name that is no table of a set is refused with the names a set has.
    let omits_nonsense = manifest_text.replacen(
        "\"table\": \"irradiance\",\n        \"reason\"",
        "\"table\": \"sky_view\",\n        \"reason\"",
        1,
    );
    let error = format!("{:#}", files::parse_manifest(&omits_nonsense).unwrap_err());
    assert!(
        error.contains("unknown table \"sky_view\"")
            && error
                .contains("transmittance, irradiance, scattering, single_mie, multiple, multiple_density, transfer"),
        "{error}"
    );
    let mut unomitted: serde_json::Value = serde_json::from_str(&manifest_text).unwrap();
    unomitted["lut"]["omitted_tables"] = serde_json::json!([]);
    std::fs::write(
        folder.join(files::MANIFEST_NAME),
        serde_json::to_string_pretty(&unomitted).unwrap(),
    )
    .unwrap();
    let error = common::import_error(&folder);
    assert!(
        error.contains("the manifest lists no table \""),
        "a table neither listed nor omitted is refused: {error}"
    );
    let _ = std::fs::remove_dir_all(&folder);
}
