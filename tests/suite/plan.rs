//! The plan (`src/plan/`, `skylut explain`): for a ladder of scenes, from a sky of single
//! Rayleigh scattering up to terrain with shadows and light shafts, the exact buffers and passes; the engine
//! allocates the plan's bytes and runs the plan's passes; a scene without terrain builds no
//! terrain pipeline; dropping a constituent draws the same frame as zeroing it.

use crate::common;

use skylut::bake::{BakeSettings, Baker};
use skylut::gpu::uniforms::{
    ABSENT_IRRADIANCE, ABSENT_MULTIPLE, ABSENT_MULTIPLE_DENSITY, ABSENT_SINGLE_B,
};
use skylut::plan::{effects_ladder, Plan, Role};
use skylut::render::headless::render_scene;
use skylut::render::source::TableSource;
use skylut::scene::Scene;

/// The effects ladder (`plan::effects_ladder`) over a scene of small tables and a small frame.
fn ladder() -> Vec<(&'static str, Scene)> {
    let text = "[render]\nwidth = 32\nheight = 18\n[bake]\nscattering_orders = 3\ntransmittance_size = [64, 16]\nscattering_size = [4, 8, 16, 4]\nirradiance_size = [16, 8]\ndensity_directions = 4\ntransfer_size = [16, 16]\n";
    effects_ladder(&Scene::parse(text, "ladder.toml").expect("ladder base"))
        .expect("the ladder resolves")
}

fn names<'a>(items: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    items.into_iter().map(str::to_string).collect()
}

#[test]
fn the_plan_of_each_ladder_scene_is_exactly_the_expected_one() {
    let bake = [
        "bake_transmittance",
        "single_scattering_a",
        "single_scattering_b",
    ];
    // Three orders with the tail: the last order reads the order before's delta tables.
    let order_tables = [
        "delta_irradiance",
        "delta_multiple",
        "delta_irradiance_previous",
        "delta_multiple_previous",
        "incident_radiance",
        "scattering_density",
        "irradiance_sum",
        "multiple_sum",
        "density_sum",
        "order_sums",
    ];
    let published = [
        "transmittance",
        "irradiance",
        "scattering",
        "single_mie",
        "multiple",
        "multiple_density",
    ];
    let frame = ["frame_hdr", "frame_hits", "frame_ldr"];
    let single_passes = ["transmittance", "single_scattering", "publish"];
    let order_passes = [
        "transmittance",
        "single_scattering",
        "incident_radiance",
        "scattering_density",
        "indirect_irradiance",
        "multiple_scattering",
        "geometric_tail",
        "publish",
    ];
    for (step, (name, scene)) in ladder().into_iter().enumerate() {
        let plan = Plan::for_scene(&scene);
        let orders = step >= 3;
        let terrain = step >= 4;
        let mut tables = names(bake);
        if orders {
            tables.extend(names(order_tables));
        }
        tables.extend(names(published));
        for table in plan.tables.iter().filter(|table| {
            bake.contains(&table.name.as_str()) || order_tables.contains(&table.name.as_str())
        }) {
            assert_eq!(table.role, Role::Bake, "{name}: {table:?}");
        }
        // Without a Mie-like scatterer (step 0) the bake's table B is one texel.
        let table_b = plan
            .tables
            .iter()
            .find(|table| table.name == "single_scattering_b")
            .unwrap();
        assert_eq!(table_b.bytes == 16, step == 0, "{name}: {table_b:?}");
        // A table whose effect is off is a one-texel placeholder, left out of the set, and the
        // reason says why: single Mie without Mie (step 0), multiple and irradiance without
        // orders (steps 0 to 2), the orders' density without aerial perspective (steps 0 to 4).
        for (table_name, stored) in [
            ("single_mie", step >= 1),
            ("multiple", orders),
            ("irradiance", orders),
            ("multiple_density", step >= 5),
        ] {
            let table = plan
                .tables
                .iter()
                .find(|table| table.name == table_name)
                .unwrap();
            assert_eq!(
                table.role,
                if stored {
                    Role::Table
                } else {
                    Role::Placeholder
                },
                "{name}: {table:?}"
            );
            assert_eq!(table.bytes == 16, !stored, "{name}: {table:?}");
            assert_eq!(
                table.reason.contains("left out of the set"),
                !stored,
                "{name}: {}",
                table.reason
            );
        }
        let clouds = step >= 8;
        if terrain {
            tables.extend(names(["terrain_heights", "terrain_surface"]));
        }
        if clouds {
            tables.extend(names(["cloud_noise", "cloud_weather"]));
        }
        tables.extend(names(frame));
        if clouds {
            tables.extend(names(["frame_clouds", "frame_cloud_transmittance"]));
        }
        if step >= 7 {
            tables.push("sun_shadow_heights".to_string());
        }
        if step >= 5 {
            tables.extend(names([
                "aerial_volume_single_a",
                "aerial_volume_single_b",
                "aerial_volume_multiple",
            ]));
        }
        assert_eq!(
            plan.tables
                .iter()
                .map(|table| table.name.clone())
                .collect::<Vec<_>>(),
            tables,
            "{name}: tables"
        );
        assert_eq!(
            plan.bake_passes
                .iter()
                .map(|pass| pass.name.clone())
                .collect::<Vec<_>>(),
            names(
                if orders {
                    &order_passes[..]
                } else {
                    &single_passes[..]
                }
                .iter()
                .copied()
            ),
            "{name}: bake passes"
        );
        let mut render = Vec::new();
        if terrain {
            render.extend(names(["terrain_heightmap", "terrain_normals"]));
        }
        if clouds {
            render.extend(names(["cloud_noise", "cloud_weather"]));
        }
        render.push("render_march".to_string());
        if step >= 6 {
            render.push("render_shadow".to_string());
        }
        if step >= 7 {
            render.push("render_shaft_map".to_string());
        }
        if step >= 5 {
            render.push("render_aerial_volume".to_string());
        }
        if clouds {
            render.push("render_clouds".to_string());
        }
        render.extend(names(["render_shade", "tonemap"]));
        assert_eq!(
            plan.render_passes
                .iter()
                .map(|pass| pass.name.clone())
                .collect::<Vec<_>>(),
            render,
            "{name}: frame passes"
        );
        let mut shaded = names(["sky", "sun", "planet_surface"]);
        if terrain {
            shaded.push("terrain".to_string());
        }
        if step >= 5 {
            shaded.push("aerial_perspective".to_string());
        }
        if step >= 6 {
            shaded.push("shadows".to_string());
        }
        if step >= 7 {
            shaded.push("light_shafts".to_string());
        }
        if clouds {
            shaded.push("clouds".to_string());
        }
        let fog = step >= 9;
        if fog {
            shaded.push("fog".to_string());
        }
        assert_eq!(plan.shaded_effects, shaded, "{name}: shaded effects");
        assert_eq!(plan.fog.is_some(), fog, "{name}: {:?}", plan.fog);
        assert!(plan
            .tables
            .iter()
            .chain(plan.tables.iter())
            .all(|table| !table.reason.is_empty() && table.bytes > 0));
    }
    // Orders cost their tables (two delta slots of each, the density, the two sums, the
    // incident radiance of 4 × 4 directions at 8 μs columns and 4 r slices, the order sums of
    // one workgroup a ν·μs row, two texels each, over 16 μ by 4 r, and the density's sum, one
    // texel without aerial perspective) and the published multiple and irradiance tables, which
    // are one-texel placeholders without them.
    let (without, with) = (
        Plan::for_scene(&ladder()[2].1),
        Plan::for_scene(&ladder()[3].1),
    );
    let scattering_bytes = 4 * 8 * 16 * 4 * 16;
    let irradiance_bytes = 16 * 8 * 16;
    let incident_bytes = 4 * 4 * 8 * 4 * 16;
    let order_sums_bytes = 2 * 16 * 4 * 16;
    assert_eq!(
        with.bake_bytes() - without.bake_bytes(),
        5 * scattering_bytes + 4 * irradiance_bytes + incident_bytes + order_sums_bytes - 2 * 16
            + 16
    );
}

/// The published tables' bytes (what the bench reports as a configuration's tables) in closed
/// form: transmittance μ × r, irradiance μs × r and each 4D table, 16 bytes a texel in f32 and
/// 8 in f16. Single Mie counts unless it is folded into the scattering table's alpha, which a
/// four-channel atmosphere cannot do (alpha holds its fourth channel); the multiple scattering
/// and the irradiance count only with orders beyond the first; Ψ never (no frame reads it).
#[test]
fn published_bytes_count_the_tables_frames_read() {
    use skylut::bake::TablePrecisions;
    let settings = common::small_bake_settings();
    let transmittance = 128 * 32;
    let irradiance = 32 * 8;
    let scattering = 8 * 16 * 64 * 16;
    let earth = skylut::atmosphere::earth();
    let mut four_channels = earth.clone();
    four_channels.wavelengths_nm.push(600.0);
    for values in [
        &mut four_channels.ground_albedo,
        &mut four_channels.solar_irradiance,
    ] {
        values.push(values[1]);
    }
    for constituent in &mut four_channels.constituents {
        constituent
            .scattering_per_m
            .push(constituent.scattering_per_m[1]);
        constituent
            .absorption_per_m
            .push(constituent.absorption_per_m[1]);
    }
    assert_eq!(four_channels.channel_count(), 4);
    let with = |mie_in_alpha: bool, orders: u32, precisions: TablePrecisions| BakeSettings {
        mie_in_alpha,
        scattering_orders: orders,
        ..precisions.apply(&settings)
    };
    let f32 = TablePrecisions::F32;
    for (what, settings, atmosphere, expected) in [
        (
            "f32, Mie apart",
            with(false, 4, f32),
            &earth,
            16 * (transmittance + irradiance + 4 * scattering),
        ),
        (
            "f32, Mie in alpha",
            with(true, 4, f32),
            &earth,
            16 * (transmittance + irradiance + 3 * scattering),
        ),
        (
            "four channels: Mie in alpha asked for, kept apart",
            with(true, 4, f32),
            &four_channels,
            16 * (transmittance + irradiance + 4 * scattering),
        ),
        (
            "one order: no multiple, no irradiance",
            with(true, 1, f32),
            &earth,
            16 * (transmittance + scattering),
        ),
        (
            "f16 but the transmittance",
            with(true, 4, TablePrecisions::F16_EXCEPT_TRANSMITTANCE),
            &earth,
            16 * transmittance + 8 * (irradiance + 3 * scattering),
        ),
        (
            "f16",
            with(false, 4, TablePrecisions::F16),
            &earth,
            8 * (transmittance + irradiance + 4 * scattering),
        ),
    ] {
        assert_eq!(settings.published_bytes(atmosphere), expected, "{what}");
    }
}

/// Each ladder scene baked and rendered: the bake allocates exactly the plan's bytes and runs
/// exactly its passes, in its order; the frame runs exactly the plan's frame passes; the
/// pipelines created are the plan's (no terrain: no terrain pipeline, no shadow pipeline).
#[test]
fn the_engine_allocates_and_runs_what_the_plan_says() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    for (name, scene) in ladder() {
        let plan = Plan::for_scene(&scene);
        let settings = BakeSettings::from_scene(&scene);
        let mut baker = Baker::new(&context).unwrap();
        let report = baker.bake(&context, &scene.atmosphere, &settings).unwrap();
        assert_eq!(
            baker.allocated_bytes(),
            plan.bake_bytes(),
            "{name}: allocated against planned bytes"
        );
        // The lookups skip exactly the tables the plan makes placeholders.
        let placeholder = |table: &str| {
            plan.tables
                .iter()
                .any(|row| row.name == table && row.role == Role::Placeholder)
        };
        let expected_bits = [
            ("single_mie", ABSENT_SINGLE_B),
            ("multiple", ABSENT_MULTIPLE),
            ("irradiance", ABSENT_IRRADIANCE),
            ("multiple_density", ABSENT_MULTIPLE_DENSITY),
        ]
        .iter()
        .filter(|(table, _)| placeholder(table))
        .fold(0, |bits, (_, bit)| bits | bit);
        assert_eq!(
            baker.layout().unwrap().absent_tables,
            expected_bits,
            "{name}: absent-table bits"
        );
        assert_eq!(
            settings.device_bytes(&scene.atmosphere),
            plan.bake_bytes(),
            "{name}: BakeSettings::device_bytes against the plan"
        );
        let mut ran: Vec<String> = Vec::new();
        for pass in report.runs.iter().flat_map(|run| run.passes.iter()) {
            if !ran.contains(&pass.label) {
                ran.push(pass.label.clone());
            }
        }
        assert_eq!(
            ran,
            plan.bake_passes
                .iter()
                .map(|pass| pass.name.clone())
                .collect::<Vec<_>>(),
            "{name}: bake passes run"
        );
        let frame = render_scene(&context, &scene, TableSource::Bake).unwrap();
        let frame_passes: Vec<String> = frame
            .passes
            .iter()
            .filter(|(what, _)| what == "terrain" || what == "frame")
            .map(|(_, pass)| pass.label.clone())
            .collect();
        assert_eq!(
            frame_passes,
            plan.render_passes
                .iter()
                .map(|pass| pass.name.clone())
                .collect::<Vec<_>>(),
            "{name}: frame passes run"
        );
        let expected_pipelines: Vec<String> = plan
            .render_passes
            .iter()
            .map(|pass| pass.name.clone())
            .collect();
        assert_eq!(
            frame.pipelines, expected_pipelines,
            "{name}: pipelines created"
        );
        if !scene.effects.terrain {
            assert!(
                !frame
                    .pipelines
                    .iter()
                    .any(|pipeline| pipeline.starts_with("terrain")
                        || pipeline == "render_shadow"
                        || pipeline == "render_shaft_map"),
                "{name}: {:?}",
                frame.pipelines
            );
        }
        assert!(
            frame
                .frame
                .hdr
                .iter()
                .all(|pixel| pixel.iter().all(|value| value.is_finite() && *value >= 0.0)),
            "{name}"
        );
    }
}

/// Dropping Mie from the scene (`effects.mie = false`: the plan stores no Mie) draws the same
/// frame as keeping it with zero coefficients (`mie_scale = 0`); likewise multiple scattering
/// off against one order.
#[test]
fn an_effect_left_out_draws_the_frame_of_its_coefficients_at_zero() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let base = "[render]\nwidth = 32\nheight = 18\n[bake]\ntransmittance_size = [64, 16]\nscattering_size = [4, 8, 16, 4]\nirradiance_size = [16, 8]\ndensity_directions = 4\ntransfer_size = [16, 16]\nscattering_orders = 3\n";
    let pairs = [
        (
            "[effects]\nmie = false\n".to_string(),
            format!("[atmosphere]\nmie_scale = 0.0\n{base}"),
        ),
        (
            "[effects]\nmultiple_scattering = false\n".to_string(),
            base.replace("scattering_orders = 3", "scattering_orders = 1"),
        ),
    ];
    for (left_out, zeroed) in pairs {
        let scene_a = Scene::parse(&format!("{left_out}{base}"), "a.toml").unwrap();
        let scene_b = Scene::parse(&zeroed, "b.toml").unwrap();
        assert_ne!(
            scene_a.atmosphere.constituents.len() == scene_b.atmosphere.constituents.len(),
            left_out.contains("mie"),
            "{left_out}: Mie is dropped from the atmosphere, not zeroed"
        );
        let (a, b) = (
            render_scene(&context, &scene_a, TableSource::Bake)
                .unwrap()
                .frame,
            render_scene(&context, &scene_b, TableSource::Bake)
                .unwrap()
                .frame,
        );
        let worst = a
            .hdr
            .iter()
            .zip(&b.hdr)
            .flat_map(|(x, y)| {
                x.iter()
                    .zip(y.iter())
                    .map(|(p, q)| (p - q).abs() / q.abs().max(1e-6))
            })
            .fold(0.0f32, f32::max);
        assert!(
            worst < 1e-4,
            "{left_out} against {zeroed}: frames differ by {worst:e} relative"
        );
    }
}

#[cfg(feature = "cli")]
/// `skylut explain --json` prints the plan for tools: `tables` with name, size, format, bytes,
/// role and reason; `bake_passes` and `render_passes` with name and reason. The text form ends
/// with the same plan.
#[test]
fn explain_prints_the_plan_as_json_and_as_text() {
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_skylut"))
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("run skylut")
    };
    let output = run(&["explain", "--json", "luts/earth.toml"]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let document: serde_json::Value =
        serde_json::from_slice(&output.stdout).expect("explain --json prints JSON");
    let scene = Scene::load(&common::repository("luts/earth.toml")).unwrap();
    let plan = Plan::for_scene(&scene);
    let json = &document["plan"];
    assert_eq!(json, &serde_json::to_value(&plan).unwrap());
    // The scene as parsed and the atmosphere it resolves to, beside the plan.
    assert_eq!(document["scene"]["atmosphere"]["preset"], "earth");
    assert_eq!(
        document["scene"]["bake"]["scattering_size"],
        serde_json::json!([8, 16, 32, 8])
    );
    assert_eq!(
        document["atmosphere"]["bottom_radius_m"],
        scene.atmosphere.bottom_radius_m
    );
    let names: Vec<&str> = document["atmosphere"]["constituents"]
        .as_array()
        .unwrap()
        .iter()
        .map(|constituent| constituent["name"].as_str().unwrap())
        .collect();
    assert_eq!(names.len(), scene.atmosphere.constituents.len());
    for table in json["tables"].as_array().unwrap() {
        for field in ["name", "size", "format", "bytes", "role", "reason"] {
            assert!(!table[field].is_null(), "{field} missing in {table}");
        }
    }
    for list in ["bake_passes", "render_passes"] {
        assert!(
            json[list]
                .as_array()
                .unwrap()
                .iter()
                .all(|pass| pass["name"].is_string() && pass["reason"].is_string()),
            "{list}"
        );
    }
    let scattering = json["tables"]
        .as_array()
        .unwrap()
        .iter()
        .find(|table| table["name"] == "scattering")
        .unwrap();
    assert_eq!(
        scattering["bytes"],
        8 * 16 * 32 * 8 * 16,
        "luts/earth.toml's scattering table is 8 × 16 × 32 × 8 texels of 16 bytes"
    );
    let text = String::from_utf8(run(&["explain", "luts/earth.toml"]).stdout).unwrap();
    assert!(
        text.contains("# plan: ")
            && text.contains("# bake passes:")
            && text.contains("scattering_density")
            && text.contains("render_shade"),
        "{text}"
    );
}

/// Orders switched off and on again in one baker (as the viewer does) free and reallocate the
/// orders' tables, re-baking nothing but the orders, and the tables come back bit for bit
/// those of a fresh bake.
#[test]
fn orders_switched_off_and_on_again_bake_the_same_tables() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let scene = ladder()[3].1.clone();
    let with_orders = BakeSettings::from_scene(&scene);
    let without_orders = BakeSettings {
        scattering_orders: 1,
        ..with_orders.clone()
    };
    let mut fresh = Baker::new(&context).unwrap();
    fresh
        .bake(&context, &scene.atmosphere, &with_orders)
        .unwrap();
    let expected = skylut::lut::LutData::read_back(&context, &fresh, &scene.atmosphere).unwrap();
    let mut baker = Baker::new(&context).unwrap();
    baker
        .bake(&context, &scene.atmosphere, &with_orders)
        .unwrap();
    let report = baker
        .bake(&context, &scene.atmosphere, &without_orders)
        .unwrap();
    assert!(
        report.nodes().is_empty(),
        "switching orders off re-bakes nothing (their tables become placeholders): {:?}",
        report.nodes()
    );
    assert_eq!(
        baker.allocated_bytes(),
        without_orders.device_bytes(&scene.atmosphere)
    );
    let single_only = skylut::lut::LutData::read_back(&context, &baker, &scene.atmosphere).unwrap();
    assert!(
        single_only.multiple.is_empty()
            && single_only.omits(skylut::bake::tables::TableId::Multiple)
            && single_only.omits(skylut::bake::tables::TableId::Irradiance),
        "no orders: the multiple and irradiance tables are left out: {:?}",
        single_only.omitted_tables
    );
    let report = baker
        .bake(&context, &scene.atmosphere, &with_orders)
        .unwrap();
    assert_eq!(
        report.nodes(),
        ["multiple_scattering", "publish"],
        "switching orders on again bakes the orders, and single scattering stays"
    );
    let again = skylut::lut::LutData::read_back(&context, &baker, &scene.atmosphere).unwrap();
    assert_eq!(again.multiple, expected.multiple);
    assert_eq!(again.irradiance, expected.irradiance);
    assert_eq!(again.scattering, expected.scattering);
}

#[cfg(feature = "cli")]
/// `skylut bench --effects` measures the ladder: one CSV row per step, in the ladder's order,
/// with times and the plan's bytes (terrain adds its heightmap and normal map), and the same
/// table as Markdown.
#[test]
fn bench_effects_writes_one_row_per_ladder_step() {
    let Some(_context) = common::gpu_context() else {
        return;
    };
    let out = common::scratch("plan", "bench-effects");
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_skylut"))
        .args([
            "bench",
            "--effects",
            "--quick",
            "--runs",
            "1",
            "--width",
            "16",
            "--height",
            "9",
            "--out",
            out.to_str().unwrap(),
            "luts/earth.toml",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run skylut");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let csv = std::fs::read_to_string(out.join("effects.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    let names: Vec<String> = ladder()
        .iter()
        .map(|(name, _)| format!("\"{name}\""))
        .collect();
    assert_eq!(rows.len(), names.len(), "{csv}");
    let mut total_bytes = Vec::new();
    for (row, name) in rows.iter().zip(&names) {
        assert!(
            row.starts_with(name.as_str()),
            "{row} should start with {name}"
        );
        let fields: Vec<&str> = row[name.len() + 1..].split(',').collect();
        let bake_ms: f64 = fields[0].parse().unwrap();
        let frame_ms: f64 = fields[1].parse().unwrap();
        assert!(bake_ms > 0.0 && frame_ms > 0.0, "{row}");
        total_bytes.push(fields[4].parse::<u64>().unwrap());
    }
    assert!(
        total_bytes[4] > total_bytes[3] + 16 * 1024 * 1024,
        "terrain adds its heightmap and normal map: {total_bytes:?}"
    );
    assert!(
        total_bytes[3] > total_bytes[2],
        "multiple scattering adds its scratch tables: {total_bytes:?}"
    );
    let map_bytes = (skylut::render::SHAFT_MAP_SIZE as u64).pow(2) * 4;
    assert_eq!(
        total_bytes[7],
        total_bytes[6] + map_bytes,
        "light shafts add their shadow map and nothing else: {total_bytes:?}"
    );
    let markdown = std::fs::read_to_string(out.join("effects.md")).unwrap();
    assert!(
        markdown.contains("| + shadows |") && markdown.contains("GPU timestamps")
            || markdown.contains("CPU wall clock"),
        "{markdown}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// A ground-bound camera (`camera.ground_bound`) bakes its 4D tables with fewer r slices
/// (`scene::ground_bound_r_slices`), the plan says why and counts the smaller tables, and a
/// ground-bound camera above its ceiling is refused, naming the field.
#[test]
fn a_ground_bound_camera_bakes_fewer_r_slices() {
    let free = Scene::default_scene();
    let mut file = free.to_file();
    file.camera.ground_bound = true;
    let bound = Scene::resolve(file.clone()).expect("a ground-bound default scene resolves");
    let (all, kept) = (
        BakeSettings::from_scene(&free).scattering_size[3],
        BakeSettings::from_scene(&bound).scattering_size[3],
    );
    assert_eq!(kept, skylut::scene::ground_bound_r_slices(all));
    assert!(kept < all, "{kept} of {all} r slices");
    let plan = Plan::for_scene(&bound);
    for name in ["scattering", "single_mie", "multiple"] {
        let table = plan.tables.iter().find(|table| table.name == name).unwrap();
        assert_eq!(table.size[3], kept, "{name}");
        assert!(
            table.reason.contains("camera.ground_bound"),
            "{name}: {}",
            table.reason
        );
    }
    let free_plan = Plan::for_scene(&free);
    assert!(free_plan
        .tables
        .iter()
        .all(|table| !table.reason.contains("ground_bound")));
    let four_d_bytes = |plan: &Plan| {
        plan.tables
            .iter()
            .filter(|table| table.size.len() == 4)
            .map(|table| table.bytes)
            .sum::<u64>()
    };
    assert_eq!(
        four_d_bytes(&free_plan) * kept as u64,
        four_d_bytes(&plan) * all as u64,
        "the 4D tables shrink with their r slices"
    );
    file.camera.altitude_m = 5000.0;
    let error = Scene::resolve(file).unwrap_err().to_string();
    assert!(
        error.contains("camera.altitude_m") && error.contains("ground_bound"),
        "{error}"
    );
}

/// The plan says where the tables cannot represent an atmosphere (`bake::limits`), and what
/// would: the presets at the default sizes pass none; a τ = 5 slab on a 10⁴ km planet without
/// the μ warp has 1.4 upper-sky rows, a 10 km slab on a 10⁶ km planet 62 m radii, a τ = 50 slab
/// an optical depth of 3 between r slices; each suggestion, applied, clears its limit.
#[test]
fn the_plan_says_where_the_tables_cannot_answer_and_what_would() {
    use crate::thick_atmospheres::slab_stand_in;
    use skylut::bake::limits::table_limits;
    use skylut::bake::BakeSettings;
    let defaults = BakeSettings::default();
    for preset in [
        skylut::atmosphere::earth(),
        skylut::atmosphere::mars(),
        skylut::atmosphere::earth_hazy(2.0),
    ] {
        assert_eq!(table_limits(&preset, &defaults), []);
    }
    let warped = BakeSettings {
        mu_warp: 10.0,
        ..defaults.clone()
    };
    let estimates = |atmosphere: &skylut::atmosphere::Atmosphere, settings: &BakeSettings| {
        table_limits(atmosphere, settings)
            .into_iter()
            .map(|limit| limit.estimate)
            .collect::<Vec<_>>()
    };
    let slab = slab_stand_in(5.0, 1.0, 0.0);
    let limits = table_limits(&slab, &defaults);
    println!("{limits:#?}");
    assert_eq!(estimates(&slab, &defaults), ["upper-sky rows"]);
    assert!(limits[0].value < 2.0 && limits[0].suggestion.contains("bake.mu_warp = 1"));
    assert_eq!(
        estimates(
            &slab,
            &BakeSettings {
                mu_warp: 1.0,
                ..defaults.clone()
            }
        ),
        Vec::<&str>::new()
    );

    let mut far = slab_stand_in(5.0, 1.0, 0.0);
    far.bottom_radius_m = 1.0e9;
    far.top_radius_m = 1.0e9 + 10_000.0;
    let limits = table_limits(&far, &warped);
    println!("{limits:#?}");
    assert_eq!(limits[0].estimate, "radius resolution");
    assert!(
        (limits[0].value - 62.5 / 10_000.0).abs() < 1e-6,
        "{}",
        limits[0].value
    );
    let largest_m: f64 = limits[0]
        .suggestion
        .split("bottom_radius_m ≤ ")
        .nth(1)
        .and_then(|rest| rest.split(')').next())
        .and_then(|number| number.parse().ok())
        .expect("the suggestion names a radius");
    far.bottom_radius_m = largest_m * 0.999;
    far.top_radius_m = far.bottom_radius_m + 10_000.0;
    assert!(!estimates(&far, &warped).contains(&"radius resolution"));

    let thick = slab_stand_in(50.0, 1.0, 0.0);
    let limits = table_limits(&thick, &warped);
    println!("{limits:#?}");
    assert_eq!(
        estimates(&thick, &warped),
        ["optical depth between r slices"]
    );
    assert!(
        limits[0].value > 2.0 && limits[0].value < 5.0,
        "{}",
        limits[0].value
    );
    let slices: u32 = limits[0]
        .suggestion
        .split_whitespace()
        .nth(1)
        .and_then(|number| number.parse().ok())
        .expect("the suggestion names the r slices");
    let mut finer = warped.clone();
    finer.scattering_size[3] = slices;
    assert_eq!(estimates(&thick, &finer), Vec::<&str>::new());
}
