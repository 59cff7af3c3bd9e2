//! The scene file: defaults, presets, overrides, round trips and errors that name file, line
//! and field.

use skylut::atmosphere::{PhaseFunction, Preset};
use skylut::scene::{Scene, SceneError};
use std::path::Path;

fn scene_path(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scenes")
        .join(name)
}

#[test]
fn an_empty_file_is_the_default_scene() {
    let empty = Scene::parse("", "empty.toml").unwrap();
    assert_eq!(empty, Scene::default_scene());
    assert_eq!(empty.atmosphere, skylut::atmosphere::earth());
    let written = Scene::load(&scene_path("default.toml")).unwrap();
    assert_eq!(written.atmosphere, empty.atmosphere);
}

#[test]
fn every_example_scene_loads_and_round_trips() {
    let mut count = 0;
    for entry in std::fs::read_dir(scene_path("")).unwrap() {
        let path = entry.unwrap().path();
        if path
            .extension()
            .is_some_and(|extension| extension == "toml")
        {
            let scene = Scene::load(&path).unwrap_or_else(|error| panic!("{error}"));
            let again = Scene::parse(&scene.to_toml(), "round trip")
                .unwrap_or_else(|error| panic!("{}: {error}\n{}", path.display(), scene.to_toml()));
            assert_eq!(again, scene, "{}", path.display());
            count += 1;
        }
    }
    assert!(count >= 5, "only {count} example scenes");
}

#[test]
fn overrides_and_effects_shape_the_atmosphere() {
    let hazy = Scene::load(&scene_path("sunset-hazy.toml")).unwrap();
    assert_eq!(hazy.file.atmosphere.preset, Some(Preset::EarthHazy));
    let mie = hazy
        .atmosphere
        .constituents
        .iter()
        .find(|constituent| constituent.name == "mie")
        .unwrap();
    assert_eq!(mie.phase, PhaseFunction::CornetteShanks { g: 0.76 });
    assert_eq!(hazy.atmosphere.ground_albedo, vec![0.3; 3]);
    assert_eq!(
        hazy.bake.scattering_orders,
        skylut::scene::ScatteringOrders::Fixed(6)
    );
    let hazy_mie = mie.scattering_per_m[1];
    let earth_mie = skylut::atmosphere::earth().constituents[1].scattering_per_m[1];
    assert!(
        hazy_mie > 10.0 * earth_mie,
        "turbidity 3 must add far more aerosol than the earth preset has"
    );

    let mars = Scene::load(&scene_path("mars.toml")).unwrap();
    assert_eq!(mars.atmosphere.bottom_radius_m, 3_389_500.0);

    let scaled = Scene::parse(
        "[atmosphere]\nrayleigh_scale = 2.0\nozone_scale = 0.0\n",
        "scaled",
    )
    .unwrap();
    assert_eq!(
        scaled.atmosphere.constituents[0].scattering_per_m[2],
        2.0 * 33.1e-6
    );
    assert!(scaled.atmosphere.constituents[2].is_inert());

    let no_mie = Scene::parse("[effects]\nmie = false\n", "no mie").unwrap();
    assert!(no_mie
        .atmosphere
        .constituents
        .iter()
        .all(|constituent| constituent.name != "mie"));
    assert_eq!(no_mie.atmosphere.constituents.len(), 2);

    let custom = Scene::load(&scene_path("custom-constituents.toml")).unwrap();
    assert_eq!(custom.atmosphere.constituents.len(), 4);
    let fog = &custom.atmosphere.constituents[3];
    assert_eq!(fog.profile.density_at(100.0), 1.0);
    assert!((fog.profile.density_at(400.0) - (-2.0f64).exp()).abs() < 1e-12);
    assert_eq!(fog.absorption_per_m, vec![0.0; 3]);
    assert!(!custom.effects.terrain);
}

fn load_invalid(name: &str) -> SceneError {
    Scene::load(&scene_path(&format!("invalid/{name}"))).expect_err(name)
}

#[test]
fn malformed_toml_names_file_and_line() {
    let message = load_invalid("malformed.toml").to_string();
    assert!(message.contains("malformed.toml:3:"), "{message}");
}

#[test]
fn unknown_keys_are_errors_naming_the_key_and_line() {
    let error = load_invalid("unknown-key.toml");
    let message = error.to_string();
    assert!(message.contains("unknown-key.toml:6:"), "{message}");
    assert!(message.contains("brightness"), "{message}");
}

/// A value the scene's types refuse (an unknown choice, a wrong type) is named by its field,
/// nested tables and arrays included, with its line and column.
#[test]
fn refused_values_name_their_field() {
    for (text, expected) in [
        (
            "[render]\naerial_perspective = \"froxels\"\n",
            ":2:22: render.aerial_perspective: unknown variant `froxels`, expected one of `march`, `table-ends`, `volume`",
        ),
        ("[render]\nwidth = \"big\"\n", ":2:9: render.width: invalid type"),
        (
            "[[atmosphere.constituents]]\nname = \"a\"\nphase = { kind = \"hg\", g = \"x\" }\n",
            ":3:28: atmosphere.constituents[0].phase.g: invalid type",
        ),
    ] {
        let message = Scene::parse(text, "scene.toml").unwrap_err().to_string();
        assert!(message.starts_with("scene.toml") && message.contains(expected), "{message}");
    }
}

#[test]
fn out_of_range_values_name_the_field_and_its_line() {
    let error = load_invalid("negative-radius.toml");
    assert_eq!(error.field(), Some("atmosphere.bottom_radius_m"));
    let message = error.to_string();
    assert!(message.contains("negative-radius.toml:3"), "{message}");
    assert!(message.contains("accepted"), "{message}");

    let error = load_invalid("mie-g-one.toml");
    assert_eq!(error.field(), Some("atmosphere.mie_g"));
    assert!(error.to_string().contains("mie-g-one.toml:3"), "{error}");

    let message = load_invalid("phase-g-one.toml").to_string();
    assert!(
        message.contains("phase.g") && message.contains("-1 < g < 1"),
        "{message}"
    );
    assert!(message.contains("phase-g-one.toml:4"), "{message}");

    let error = load_invalid("albedo-range.toml");
    assert_eq!(error.field(), Some("atmosphere.ground_albedo[1]"));
    assert!(error.to_string().contains("albedo-range.toml:5"), "{error}");
}

#[test]
fn every_section_rejects_values_out_of_range() {
    for (text, field) in [
        ("[camera]\nfov_deg = 0.0\n", "camera.fov_deg"),
        (
            "[camera]\nview_zenith_deg = 190.0\n",
            "camera.view_zenith_deg",
        ),
        ("[sun]\nzenith_deg = -1.0\n", "sun.zenith_deg"),
        ("[terrain]\noctaves = 0\n", "terrain.octaves"),
        ("[terrain]\ngain = 1.5\n", "terrain.gain"),
        ("[render]\nwidth = 0\n", "render.width"),
        ("[bake]\nscattering_orders = 0\n", "bake.scattering_orders"),
        ("[bake]\norders_tolerance = 0.5\n", "bake.orders_tolerance"),
        (
            "[bake]\nmax_scattering_orders = 2\n",
            "bake.max_scattering_orders",
        ),
        (
            "[bake]\nscattering_size = [8, 32, 128, 1]\n",
            "bake.scattering_size[3]",
        ),
        (
            "[atmosphere]\nturbidity = 0.5\npreset = \"earth-hazy\"\n",
            "atmosphere.turbidity",
        ),
        (
            "[atmosphere]\ntop_radius_m = 6000000.0\n",
            "atmosphere.top_radius_m",
        ),
    ] {
        let error = Scene::parse(text, "inline.toml").expect_err(field);
        assert_eq!(error.field(), Some(field), "{error}");
        let message = error.to_string();
        assert!(
            message.contains("inline.toml:") && message.contains("accepted"),
            "{message}"
        );
    }
    // A missing g for a kind that needs one, and a g for a kind that has none.
    for text in [
        "[[atmosphere.constituents]]\nname = \"x\"\nphase = { kind = \"henyey-greenstein\" }\nprofile = { kind = \"constant\" }\n",
        "[[atmosphere.constituents]]\nname = \"x\"\nphase = { kind = \"rayleigh\", g = 0.5 }\nprofile = { kind = \"constant\" }\n",
        "[[atmosphere.constituents]]\nname = \"x\"\nprofile = { kind = \"exponential\", scale_height_m = -1.0 }\n",
        "[[atmosphere.constituents]]\nname = \"x\"\nprofile = { kind = \"sigmoid\" }\n",
        "[[atmosphere.constituents]]\nname = \"x\"\nscattering_per_m = [1e-6, 1e-6]\nprofile = { kind = \"constant\" }\n",
    ] {
        let message = Scene::parse(text, "inline.toml").expect_err(text).to_string();
        assert!(message.starts_with("inline.toml:"), "{message}");
    }
    // The orders are "auto" or a count: anything else is refused as it is parsed, naming the
    // key and what it accepts.
    for text in [
        "[bake]\nscattering_orders = \"many\"\n",
        "[bake]\nscattering_orders = -3\n",
    ] {
        let message = Scene::parse(text, "inline.toml")
            .expect_err(text)
            .to_string();
        assert!(
            message.starts_with("inline.toml:2")
                && message.contains("bake.scattering_orders = \"auto\" or a whole number"),
            "{message}"
        );
    }
}

/// Every quality preset is a valid `[bake]` that survives a scene file, each does at least the
/// work of the one before (memory, samples, orders, directions) and more of one, and `balanced`
/// is the default bake.
#[test]
fn quality_presets_are_valid_ordered_and_balanced_is_the_default() {
    use skylut::bake::BakeSettings;
    use skylut::scene::{Quality, Scene};
    let default = Scene::default_scene();
    let mut work = Vec::new();
    for quality in Quality::ALL {
        let mut scene = default.clone();
        scene.bake = quality.apply(&default.bake);
        let text = toml::to_string(&scene.to_file()).unwrap();
        let parsed = Scene::parse(&text, "preset.toml")
            .unwrap_or_else(|error| panic!("{}: {error}", quality.name()));
        assert_eq!(parsed.bake, scene.bake, "{}", quality.name());
        let settings = BakeSettings::from_scene(&scene);
        work.push([
            settings.device_bytes(&scene.atmosphere),
            settings.scattering_samples as u64,
            settings.scattering_orders as u64,
            settings.density_directions as u64,
        ]);
    }
    for pair in work.windows(2) {
        assert!(
            pair[0].iter().zip(&pair[1]).all(|(a, b)| a <= b) && pair[0] != pair[1],
            "{work:?}"
        );
    }
    assert_eq!(Quality::Balanced.apply(&default.bake), default.bake);
}

/// The viewer's quality buttons quote each preset's error from the committed bench output
/// (docs/bench/presets/results.csv): every preset has its row, the errors lie inside what the
/// presets are chosen for (`fast` under 3 %, `balanced` under 1.5 %) and fall as the work grows.
#[test]
fn quality_presets_quote_the_errors_the_bench_measured() {
    use skylut::scene::Quality;
    let errors: Vec<f64> = Quality::ALL.iter().map(Quality::measured_error).collect();
    assert!(
        errors.iter().all(|error| error.is_finite() && *error > 0.0),
        "{errors:?}"
    );
    assert!(errors[0] < 0.03 && errors[1] < 0.015, "{errors:?}");
    assert!(
        errors[0] > errors[1] && errors[1] >= errors[2],
        "{errors:?}"
    );
}

/// The web page's address: the example, dotted keys, the command line's spellings and
/// bare field names set the scene's fields; escapes are undone; unknown keys and refused values
/// are errors naming the key or field.
#[test]
fn a_page_address_sets_the_scene_as_its_file_would() {
    use skylut::scene::{scene_from_query, Quality};
    let scene = scene_from_query("?quality=fast&sun_zenith_deg=60").unwrap();
    let default = Scene::default_scene();
    assert_eq!(scene.sun.zenith_deg, 60.0);
    assert_eq!(scene.bake, Quality::Fast.apply(&default.bake));
    assert_ne!(scene.bake, default.bake, "fast is not the default");
    assert_eq!(scene.camera, default.camera);

    let scene = scene_from_query(
        "width=480&height=270&camera.altitude_m=2500&view_zenith_deg=80.5&effects.terrain=false&mie_scale=4&atmosphere.ozone_scale=0.5&tonemap=aces&clouds_coverage=0.5",
    )
    .unwrap();
    assert_eq!((scene.render.width, scene.render.height), (480, 270));
    assert_eq!(scene.camera.altitude_m, 2500.0);
    assert_eq!(scene.camera.view_zenith_deg, 80.5);
    assert!(!scene.effects.terrain);
    assert_eq!(scene.file.atmosphere.mie_scale, Some(4.0));
    assert_eq!(scene.file.atmosphere.ozone_scale, Some(0.5));
    assert_ne!(
        scene.atmosphere, default.atmosphere,
        "the scales reach the atmosphere"
    );
    assert_eq!(scene.render.tonemap, skylut::scene::Tonemap::Aces);
    assert_eq!(scene.clouds.coverage, 0.5);
    // The same scene as its file gives it.
    let file = Scene::parse(
        "[render]\nwidth = 480\nheight = 270\ntonemap = \"aces\"\n[camera]\naltitude_m = 2500\nview_zenith_deg = 80.5\n[effects]\nterrain = false\n[atmosphere]\nmie_scale = 4\nozone_scale = 0.5\n[clouds]\ncoverage = 0.5\n",
        "address.toml",
    )
    .unwrap();
    assert_eq!(scene, file);

    // %XX escapes and + are undone before the value is read.
    let scene = scene_from_query("tonemap=%22linear%22&sun.azimuth_deg=%2D45").unwrap();
    assert_eq!(scene.render.tonemap, skylut::scene::Tonemap::Linear);
    assert_eq!(scene.sun.azimuth_deg, -45.0);
    assert_eq!(scene_from_query("").unwrap(), default);

    let error = scene_from_query("sun_zenit_deg=60").unwrap_err();
    assert_eq!(error.field, "sun_zenit_deg", "{error}");
    assert!(
        error.to_string().contains("camera"),
        "lists the sections: {error}"
    );
    let error = scene_from_query("sun_zenith_deg=200").unwrap_err();
    assert_eq!(error.field, "sun.zenith_deg", "{error}");
    let error = scene_from_query("quality=best").unwrap_err();
    assert_eq!(error.field, "quality");
    assert!(error.to_string().contains("reference-grade"), "{error}");
    let error = scene_from_query("width=wide").unwrap_err();
    assert!(error.to_string().contains("width"), "{error}");
}
