//! The viewer's panel driven headless (egui_kittest, through its accessibility tree): a control
//! edits the scene file, the edited file resolves, and the bake graph plans only the nodes that
//! depend on what the control changed.
#![cfg(feature = "viewer")]

use crate::common;

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use skylut::bake::{BakeReport, BakeSettings, Baker};
use skylut::scene::Scene;
use skylut::viewer::panel::{show, Actions, PanelModel};
use std::path::Path;

struct State {
    model: PanelModel,
    changed: bool,
}

fn harness(scene: &Scene) -> Harness<'static, State> {
    let model = PanelModel::new(
        scene.file.clone(),
        "scene.toml".to_string(),
        1.0,
        "test adapter".to_string(),
    );
    // Tall enough that every section is on screen (clipped widgets are not in the tree).
    let mut harness = Harness::builder()
        .with_size(egui::vec2(420.0, 4000.0))
        .build_ui_state(
            |ui, state: &mut State| {
                let mut actions = Actions::default();
                show(ui, &mut state.model, &mut actions);
                state.changed |= actions.scene_changed;
            },
            State {
                model,
                changed: false,
            },
        );
    harness.run();
    harness
}

fn golden_scene() -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("luts/earth.toml")).expect("scene")
}

#[test]
fn controls_edit_the_scene_file() {
    let scene = golden_scene();
    let mut harness = harness(&scene);
    // A saved viewpoint sets the camera.
    harness.get_by_label("10 km").click();
    harness.run();
    assert_eq!(harness.state().model.file.camera.altitude_m, 10_000.0);
    assert!(harness.state().changed);
    // The terrain section opens, and its checkbox turns the terrain off.
    assert!(harness.state().model.file.effects.terrain);
    harness.get_by_label("Terrain").click();
    harness.run();
    harness.get_by_label("terrain").click();
    harness.run();
    assert!(!harness.state().model.file.effects.terrain);
    // The marker sun, as the seed had it.
    harness.get_by_label("marker sun").click();
    harness.run();
    assert!(harness.state().model.file.sun.marker);
    // The clouds section opens, and its checkbox turns a layer on at half coverage.
    assert!(!harness.state().model.file.clouds.on());
    harness.get_by_label("Clouds").click();
    harness.run();
    harness.get_by_label("clouds").click();
    harness.run();
    assert_eq!(harness.state().model.file.clouds.coverage, 0.5);
    // The fog section opens, and its checkbox turns a fog of 1 km visibility on.
    assert!(!harness.state().model.file.fog.on());
    harness.get_by_label("Fog").click();
    harness.run();
    harness.get_by_label("fog").click();
    harness.run();
    assert_eq!(harness.state().model.file.fog.visibility_m, 1000.0);
    // The edited file resolves to a scene with those values.
    let edited =
        Scene::resolve(harness.state().model.file.clone()).expect("the edited file resolves");
    assert!(!edited.effects.terrain && edited.sun.marker && edited.camera.altitude_m == 10_000.0);
    assert!(edited.clouds.on());
    assert_eq!(
        edited.fog_plan.map(|plan| plan.method),
        Some(skylut::scene::FogMethod::LightPass),
        "a 100 m fog is drawn in the light pass"
    );
}

#[test]
fn a_control_rebakes_only_what_depends_on_it() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let scene = golden_scene();
    let mut baker = Baker::new(&context).expect("baker");
    baker
        .bake(
            &context,
            &scene.atmosphere,
            &BakeSettings::from_scene(&scene),
        )
        .expect("first bake");
    let mut harness = harness(&scene);
    // Multiple scattering off: nothing is baked again; the orders' tables become placeholders.
    harness.get_by_label("multiple scattering").click();
    harness.run();
    let edited = Scene::resolve(harness.state().model.file.clone()).expect("resolves");
    assert!(!edited.effects.multiple_scattering);
    let mut report = BakeReport::default();
    baker
        .prepare(
            &context,
            &edited.atmosphere,
            &BakeSettings::from_scene(&edited),
        )
        .expect("plan");
    while let Some(run) = baker.step(&context).expect("step") {
        report.runs.push(run);
    }
    assert!(
        report.nodes().is_empty(),
        "{:?}",
        report
            .runs
            .iter()
            .map(|run| (&run.node, &run.reason))
            .collect::<Vec<_>>()
    );
    // Clouds on: the tables stay as they are (the layer is a frame pass of its own).
    harness.get_by_label("Clouds").click();
    harness.run();
    harness.get_by_label("clouds").click();
    harness.run();
    let clouded = Scene::resolve(harness.state().model.file.clone()).expect("resolves");
    assert!(clouded.clouds.on());
    let report = baker
        .bake(
            &context,
            &clouded.atmosphere,
            &BakeSettings::from_scene(&clouded),
        )
        .expect("bake");
    assert!(
        report.nodes().is_empty(),
        "clouds re-baked {:?}",
        report.nodes()
    );
    // A valley fog on: drawn in the light pass, so the tables stay as they are too.
    harness.get_by_label("Fog").click();
    harness.run();
    harness.get_by_label("fog").click();
    harness.run();
    let foggy = Scene::resolve(harness.state().model.file.clone()).expect("resolves");
    assert!(foggy.fog.on());
    let report = baker
        .bake(
            &context,
            &foggy.atmosphere,
            &BakeSettings::from_scene(&foggy),
        )
        .expect("bake");
    assert!(
        report.nodes().is_empty(),
        "fog re-baked {:?}",
        report.nodes()
    );
    // Mie folded into alpha: only the scattering table is published again (its alpha).
    harness.get_by_label("Mie in the alpha channel").click();
    harness.run();
    let edited = Scene::resolve(harness.state().model.file.clone()).expect("resolves");
    let report = baker
        .bake(
            &context,
            &edited.atmosphere,
            &BakeSettings::from_scene(&edited),
        )
        .expect("bake");
    assert_eq!(
        report.nodes(),
        ["publish"],
        "{:?}",
        report
            .runs
            .iter()
            .map(|run| (&run.node, &run.reason))
            .collect::<Vec<_>>()
    );
    assert!(
        report.runs.iter().any(|run| matches!(
            run.step,
            skylut::bake::Step::Publish {
                table: skylut::bake::tables::TableId::Scattering,
                ..
            }
        )),
        "{:?}",
        report.runs.iter().map(|run| &run.node).collect::<Vec<_>>()
    );
}
