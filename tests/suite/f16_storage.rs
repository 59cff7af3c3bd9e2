//! Tables stored as f16 (`bake.transmittance_precision`, `bake.scattering_precision`): the bake
//! works in f32 and publishes them as rgba16float textures, which are what is read back,
//! exported, uploaded and sampled by the frame. A change of precision alone runs only the
//! publish; the values are the f32 tables rounded to halves; the files hold f16 channels; the
//! frame drawn from halves is the f32 frame to half precision.

use crate::common;

use skylut::bake::tables::TableId;
use skylut::bake::{BakeSettings, Baker};
use skylut::gpu::uniforms::table_scattering;
use skylut::gpu::GpuContext;
use skylut::lut::files::{self, tables_of};
use skylut::lut::LutData;
use skylut::plan::Plan;
use skylut::render::frame::FrameSettings;
use skylut::render::{GpuTables, RenderedFrame, Renderer, UploadedTables};
use skylut::scene::{Precision, Scene};

fn golden_scene() -> Scene {
    Scene::load(&common::repository("luts/earth.toml")).expect("luts/earth.toml loads")
}

fn with_precisions(
    settings: &BakeSettings,
    transmittance: Precision,
    scattering: Precision,
) -> BakeSettings {
    BakeSettings {
        transmittance_precision: transmittance,
        scattering_precision: scattering,
        ..settings.clone()
    }
}

/// Largest distance, in units in the last place of a half, between each value of `halves` and
/// the half nearest the same value of `full` (ties to even); and whether every value of
/// `halves` is a half.
fn half_ulps(full: &[[f32; 4]], halves: &[[f32; 4]]) -> (i32, bool) {
    assert_eq!(full.len(), halves.len());
    let mut worst = 0;
    let mut all_halves = true;
    for (a, b) in full.iter().flatten().zip(halves.iter().flatten()) {
        let nearest = half::f16::from_f32(*a);
        let stored = half::f16::from_f32(*b);
        all_halves &= stored.to_f32() == *b;
        worst = worst.max((nearest.to_bits() as i32 - stored.to_bits() as i32).abs());
    }
    (worst, all_halves)
}

#[test]
fn a_change_of_precision_runs_only_the_publish_and_the_halves_are_the_tables_rounded() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let scene = golden_scene();
    let f32_settings = BakeSettings::from_scene(&scene);
    let mut baker = Baker::new(&context).unwrap();
    baker
        .bake(&context, &scene.atmosphere, &f32_settings)
        .unwrap();
    let f32_pipelines = baker.pipelines_created();
    let full = LutData::read_back(&context, &baker, &scene.atmosphere).unwrap();

    // Every table f16: nothing is re-baked but the publish, one pass a table, by the two f16
    // publish pipelines (2D and 3D), the only new ones.
    let f16_settings = with_precisions(&f32_settings, Precision::F16, Precision::F16);
    let report = baker
        .bake(&context, &scene.atmosphere, &f16_settings)
        .unwrap();
    assert_eq!(report.nodes(), ["publish"], "{:?}", report.runs);
    let labels: Vec<&str> = report
        .runs
        .iter()
        .flat_map(|run| run.passes.iter().map(|pass| pass.label.as_str()))
        .collect();
    assert_eq!(labels, ["publish"; 6]);
    assert_eq!(baker.pipelines_created(), f32_pipelines + 2);
    let halves = LutData::read_back(&context, &baker, &scene.atmosphere).unwrap();
    assert_eq!(
        (halves.transmittance_precision, halves.scattering_precision),
        (Precision::F16, Precision::F16)
    );
    for ((name, a), (_, b)) in tables_of(&full).into_iter().zip(tables_of(&halves)) {
        if name == skylut::bake::tables::TableId::Transfer {
            assert_eq!(a, b, "Ψ stays f32");
            continue;
        }
        let (ulps, all_halves) = half_ulps(a, b);
        assert!(all_halves, "{name}: a value read back is not a half");
        assert_eq!(
            ulps, 0,
            "{name}: {ulps} half ulps from the f32 table rounded to the nearest half"
        );
        assert_ne!(
            a, b,
            "{name}: the f16 copy equals the f32 table (nothing was rounded?)"
        );
        assert!(
            b.iter()
                .flatten()
                .all(|value| value.is_finite() && *value >= 0.0),
            "{name}"
        );
    }

    // Memory: the plan, the settings and the baker agree, and the published tables are half the
    // size.
    let mut f16_scene = scene.clone();
    f16_scene.bake.transmittance_precision = Precision::F16;
    f16_scene.bake.scattering_precision = Precision::F16;
    let plan = Plan::for_scene(&f16_scene);
    assert_eq!(baker.allocated_bytes(), plan.bake_bytes());
    assert_eq!(
        f16_settings.device_bytes(&scene.atmosphere),
        plan.bake_bytes()
    );
    let texels = |size: &[u32]| size.iter().map(|&n| n as u64).product::<u64>();
    let saved_bytes = 8
        * (texels(&f32_settings.transmittance_size)
            + texels(&f32_settings.irradiance_size)
            + 4 * texels(&f32_settings.scattering_size));
    assert_eq!(
        Plan::for_scene(&scene).bake_bytes() - plan.bake_bytes(),
        saved_bytes
    );
    for name in [
        "transmittance",
        "irradiance",
        "scattering",
        "single_mie",
        "multiple",
    ] {
        let table = plan
            .tables
            .iter()
            .find(|table| table.name == name)
            .unwrap_or_else(|| panic!("{name} not in the plan"));
        assert_eq!(
            (table.format.as_str(), table.role),
            ("rgba16float", skylut::plan::Role::Table),
            "{name}"
        );
    }
    assert_eq!(
        plan.bake_passes.last().map(|pass| pass.name.as_str()),
        Some("publish")
    );

    // Back to f32: the bake's f32 tables never changed, so only the publish runs, and the
    // tables read back as before.
    let report = baker
        .bake(&context, &scene.atmosphere, &f32_settings)
        .unwrap();
    assert_eq!(report.nodes(), ["publish"], "{:?}", report.runs);
    let again = LutData::read_back(&context, &baker, &scene.atmosphere).unwrap();
    assert_eq!(tables_of(&again), tables_of(&full));
    assert_eq!(
        baker.allocated_bytes(),
        f32_settings.device_bytes(&scene.atmosphere)
    );

    // Only the scattering tables in f16 (the five but the transmittance re-published):
    // transmittance reads back in full.
    let mixed_settings = with_precisions(&f32_settings, Precision::F32, Precision::F16);
    let report = baker
        .bake(&context, &scene.atmosphere, &mixed_settings)
        .unwrap();
    assert_eq!(
        report
            .runs
            .iter()
            .map(|run| run.passes.len())
            .sum::<usize>(),
        5
    );
    let mixed = LutData::read_back(&context, &baker, &scene.atmosphere).unwrap();
    assert_eq!(mixed.transmittance, full.transmittance);
    assert_eq!(mixed.scattering, halves.scattering);

    // A re-bake of the atmosphere publishes again: a new albedo changes the f16 irradiance.
    let mut brighter = scene.atmosphere.clone();
    brighter.ground_albedo = vec![0.6; brighter.ground_albedo.len()];
    let report = baker.bake(&context, &brighter, &mixed_settings).unwrap();
    assert_eq!(
        report.nodes(),
        [
            "multiple_scattering_transfer",
            "multiple_scattering",
            "publish"
        ]
    );
    let rebaked = LutData::read_back(&context, &baker, &brighter).unwrap();
    assert_ne!(
        rebaked.irradiance, mixed.irradiance,
        "the f16 irradiance was not published again"
    );
    assert_eq!(rebaked.transmittance, full.transmittance);
}

/// A set baked with f16 tables: its files hold f16 channels (Ψ's f32), are smaller than the f32
/// set's, and import to exactly the texels read back; a manifest that claims f32 for an f16
/// file is refused.
#[test]
fn an_f16_set_exports_half_channels_and_imports_exactly() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let scene = golden_scene();
    let mut f16_scene = scene.clone();
    f16_scene.bake.transmittance_precision = Precision::F16;
    f16_scene.bake.scattering_precision = Precision::F16;
    let halves = files::bake_set(&context, &f16_scene, &mut |_| {}).unwrap();
    let full = files::bake_set(&context, &scene, &mut |_| {}).unwrap();
    let (half_folder, full_folder) = (
        common::scratch("f16_storage", "f16-set"),
        common::scratch("f16_storage", "f32-set"),
    );
    files::export(&halves, &half_folder).unwrap();
    files::export(&full, &full_folder).unwrap();
    for (name, _) in tables_of(&halves.data) {
        let file = format!("{name}.exr");
        let meta = exr::meta::MetaData::read_from_file(half_folder.join(&file), false).unwrap();
        let types: Vec<exr::meta::attribute::SampleType> = meta.headers[0]
            .channels
            .list
            .iter()
            .map(|channel| channel.sample_type)
            .collect();
        let expected = if name == skylut::bake::tables::TableId::Transfer {
            exr::meta::attribute::SampleType::F32
        } else {
            exr::meta::attribute::SampleType::F16
        };
        assert_eq!(types, vec![expected; 4], "{file}");
        let size = |folder: &std::path::Path| std::fs::metadata(folder.join(&file)).unwrap().len();
        if name != skylut::bake::tables::TableId::Transfer {
            assert!(
                size(&half_folder) < size(&full_folder),
                "{file}: f16 {} bytes, f32 {} bytes",
                size(&half_folder),
                size(&full_folder)
            );
        }
    }
    let imported = files::import(&half_folder).unwrap();
    assert_eq!(
        (
            imported.data.transmittance_precision,
            imported.data.scattering_precision
        ),
        (Precision::F16, Precision::F16)
    );
    assert_eq!(tables_of(&imported.data), tables_of(&halves.data));

    let manifest_path = half_folder.join(files::MANIFEST_NAME);
    let manifest = std::fs::read_to_string(&manifest_path).unwrap();
    assert!(
        manifest.contains("\"transmittance_precision\": \"f16\""),
        "{manifest}"
    );
    std::fs::write(
        &manifest_path,
        manifest.replace(
            "\"transmittance_precision\": \"f16\"",
            "\"transmittance_precision\": \"f32\"",
        ),
    )
    .unwrap();
    let error = common::import_error(&half_folder);
    assert!(error.contains("transmittance"), "{error}");
}

/// The relative difference of two frames over the pixels with light in them: (median, worst).
fn frame_difference(a: &RenderedFrame, b: &RenderedFrame) -> (f32, f32) {
    let mut differences: Vec<f32> = Vec::new();
    for (p, q) in a.hdr.iter().zip(&b.hdr) {
        for channel in 0..3 {
            if q[channel] > 1e-4 {
                differences.push((p[channel] - q[channel]).abs() / q[channel]);
            }
        }
    }
    assert!(
        differences.len() > a.hdr.len(),
        "too few lit pixels to compare"
    );
    differences.sort_by(f32::total_cmp);
    (
        differences[differences.len() / 2],
        differences[differences.len() - 1],
    )
}

fn render(
    context: &GpuContext,
    renderer: &mut Renderer,
    scene: &Scene,
    tables: &GpuTables,
) -> RenderedFrame {
    let settings = FrameSettings::from_scene(scene, None);
    let (a, b) = table_scattering(&scene.atmosphere);
    renderer
        .render_and_read(context, tables, None, &settings, a, b)
        .unwrap()
}

/// The frame drawn from the f16 textures is the f32 frame to half precision; from f16 tables
/// packed on the CPU and uploaded, it is the same frame; one shading pipeline samples both.
/// Checked at noon and in twilight, where the tables hold their smallest values.
#[test]
fn the_frame_from_f16_tables_is_the_f32_frame_to_half_precision() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let mut scene = golden_scene();
    scene.render.width = 64;
    scene.render.height = 36;
    scene.render.dither = false;
    scene.effects.terrain = false;
    let f32_settings = BakeSettings::from_scene(&scene);
    let mut baker = Baker::new(&context).unwrap();
    let mut renderer = Renderer::new(&context).unwrap();
    for sun_zenith_deg in [30.0, 93.0] {
        scene.sun.zenith_deg = sun_zenith_deg;
        baker
            .bake(&context, &scene.atmosphere, &f32_settings)
            .unwrap();
        let full_data = LutData::read_back(&context, &baker, &scene.atmosphere).unwrap();
        let full = render(
            &context,
            &mut renderer,
            &scene,
            &GpuTables::from_baker(&baker).unwrap(),
        );
        baker
            .bake(
                &context,
                &scene.atmosphere,
                &with_precisions(&f32_settings, Precision::F16, Precision::F16),
            )
            .unwrap();
        let tables = GpuTables::from_baker(&baker).unwrap();
        let formats: Vec<wgpu::TextureFormat> = TableId::PUBLISHED
            .iter()
            .map(|&table| baker.tables().unwrap().spec(table).unwrap().format)
            .collect();
        assert_eq!(formats, vec![wgpu::TextureFormat::Rgba16Float; 6]);
        let halves = render(&context, &mut renderer, &scene, &tables);
        assert!(halves
            .hdr
            .iter()
            .flatten()
            .all(|value| value.is_finite() && *value >= 0.0));
        let (median, worst) = frame_difference(&halves, &full);
        eprintln!(
            "sun at {sun_zenith_deg}°: f16 against f32 frame: median {median:e}, worst {worst:e}"
        );
        assert!(
            median < 5e-4 && worst < 1e-2,
            "sun at {sun_zenith_deg}°: f16 against f32 frame: median {median:e}, worst {worst:e}"
        );
        assert!(worst > 0.0, "sun at {sun_zenith_deg}°: the f16 frame is the f32 frame exactly (were the halves read?)");

        let uploaded = UploadedTables::new(
            &context,
            &full_data.stored_as(Precision::F16, Precision::F16),
            &scene.atmosphere,
        );
        let from_upload = render(&context, &mut renderer, &scene, &uploaded.tables());
        let (_, worst_upload) = frame_difference(&from_upload, &halves);
        eprintln!("sun at {sun_zenith_deg}°: CPU-packed against GPU-packed halves: worst {worst_upload:e}");
        assert_eq!(worst_upload, 0.0, "sun at {sun_zenith_deg}°: CPU-rounded against GPU-rounded halves: worst {worst_upload:e}");
    }
    assert_eq!(
        renderer.shade_variants().len(),
        1,
        "one shading pipeline samples f32 and f16 textures"
    );
}

/// The channel order is an rgba16float texel's in memory: the first component in the low 16
/// bits.
#[test]
fn a_texel_packs_low_half_first_and_widens_back_exactly() {
    let texel = [1.0, 2.0, 0.5, 65504.0];
    let packed = skylut::gpu::half::pack_texel(texel);
    assert_eq!(packed, [0x3c00 | 0x4000 << 16, 0x3800 | 0x7bff << 16]);
    assert_eq!(skylut::gpu::half::unpack_texel(packed), texel);
}

#[test]
fn packing_clamps_to_the_finite_non_negative_halves_and_rounds_to_nearest() {
    assert_eq!(
        skylut::gpu::half::unpack_texel(skylut::gpu::half::pack_texel([
            1e9,
            -3.0,
            1.0 + 1.0 / 4096.0,
            1.0 + 3.0 / 4096.0
        ])),
        [65504.0, 0.0, 1.0, 1.0 + 1.0 / 1024.0]
    );
    // Subnormal halves keep tiny values: 2⁻²⁴ is the smallest.
    assert_eq!(
        skylut::gpu::half::unpack_texel(skylut::gpu::half::pack_texel([
            2f32.powi(-24),
            0.0,
            0.0,
            0.0
        ]))[0],
        2f32.powi(-24)
    );
}
