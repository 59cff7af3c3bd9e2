//! The viewer's egui panel: every control of the seed's GUI and the scene's effects, edits to
//! the scene file's sections, and the numbers (frame and pass times, bake log, memory, adapter).

use super::Viewer;
use crate::atmosphere::Preset;
use crate::gpu::profiler::PassTiming;
use crate::scene::{FogMethod, NoiseKind, Precision, ScatteringOrders, SceneFile, Tonemap};
use std::collections::VecDeque;

/// What the panel edits and shows: the scene file as edited, the viewer's own settings, and
/// the numbers the viewer measured. Kept apart from the window so the panel can be driven in
/// tests without one.
pub struct PanelModel {
    pub file: SceneFile,
    pub render_scale: f32,
    pub path_text: String,
    pub status: String,
    pub screenshot_requested: bool,
    pub numbers: Numbers,
}

/// The numbers on screen.
#[derive(Default)]
pub struct Numbers {
    pub adapter: String,
    pub frame_times_ms: VecDeque<f32>,
    /// Wall time of the last frame's render and tone-mapping passes (submit to idle), ms.
    pub render_wall_ms: f64,
    pub frame_timings: Vec<PassTiming>,
    /// (node, GPU time of its passes, wall time of its step), ms.
    pub bake_timings: Vec<(String, f64, f64)>,
    pub bake_log: VecDeque<String>,
    pub baking: bool,
    pub device_mib: f64,
    pub scene_error: Option<String>,
}

impl PanelModel {
    pub fn new(
        file: SceneFile,
        path_text: String,
        render_scale: f32,
        adapter: String,
    ) -> PanelModel {
        PanelModel {
            file,
            render_scale,
            path_text,
            status: String::new(),
            screenshot_requested: false,
            numbers: Numbers {
                adapter,
                ..Default::default()
            },
        }
    }
}

/// What the panel asked for that can fail, done after the frame's UI.
#[derive(Default)]
pub struct Actions {
    /// A section of the scene file changed: resolve it again.
    pub scene_changed: bool,
    pub open: bool,
    pub save: bool,
    /// Stand on the highest point of the terrain in view.
    pub mountain_top: bool,
}

/// Saved viewpoints: (name, altitude above the surface in metres, view zenith, field of view).
const VIEWPOINTS: [(&str, f64, f64, f64); 5] = [
    ("ground", 2.0, 86.0, 60.0),
    ("hill", 300.0, 89.0, 60.0),
    ("10 km", 10_000.0, 95.0, 70.0),
    ("100 km", 100_000.0, 110.0, 80.0),
    ("orbit", 4.0e6, 170.0, 90.0),
];

fn slider(
    ui: &mut egui::Ui,
    value: &mut f64,
    range: std::ops::RangeInclusive<f64>,
    label: &str,
    logarithmic: bool,
) -> bool {
    ui.add(
        egui::Slider::new(value, range)
            .text(label)
            .logarithmic(logarithmic),
    )
    .changed()
}

fn optional_slider(
    ui: &mut egui::Ui,
    value: &mut Option<f64>,
    default: f64,
    range: std::ops::RangeInclusive<f64>,
    label: &str,
    logarithmic: bool,
) -> bool {
    let mut current = value.unwrap_or(default);
    let changed = slider(ui, &mut current, range, label, logarithmic);
    if changed {
        *value = Some(current);
    }
    changed
}

pub fn show(ui: &mut egui::Ui, viewer: &mut PanelModel, actions: &mut Actions) {
    egui::Panel::left("controls").resizable(true).default_size(330.0).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| {
            numbers(ui, &viewer.numbers);
            let file: &mut SceneFile = &mut viewer.file;
            let mut changed = false;
            egui::CollapsingHeader::new("Camera").default_open(true).show(ui, |ui| {
                ui.label("Left drag: look. Middle drag: orbit the ground point ahead. W A S D: fly, Q / E: down and up, arrows: turn, wheel: zoom.");
                let highest = if file.camera.ground_bound { crate::scene::GROUND_BOUND_MAX_ALTITUDE_M } else { 1.0e8 };
                changed |= slider(ui, &mut file.camera.altitude_m, 1.0..=highest, "altitude above the surface (m)", true);
                if ui.checkbox(&mut file.camera.ground_bound, "ground-bound (stays within 1 km of the surface; fewer r slices baked)").changed() {
                    if file.camera.ground_bound {
                        file.camera.altitude_m = file.camera.altitude_m.min(crate::scene::GROUND_BOUND_MAX_ALTITUDE_M);
                    }
                    changed = true;
                }
                changed |= slider(ui, &mut file.camera.view_zenith_deg, 0.0..=180.0, "view zenith (°)", false);
                changed |= slider(ui, &mut file.camera.view_azimuth_deg, 0.0..=360.0, "view azimuth (°)", false);
                changed |= slider(ui, &mut file.camera.fov_deg, 1.0..=150.0, "field of view (°)", false);
                ui.horizontal_wrapped(|ui| {
                    actions.mountain_top |= ui.button("mountain top").clicked();
                    for (name, altitude, zenith, fov) in VIEWPOINTS {
                        if ui.button(name).clicked() {
                            file.camera.altitude_m = altitude;
                            // A viewpoint above a ground-bound camera's ceiling frees it.
                            file.camera.ground_bound &= altitude <= crate::scene::GROUND_BOUND_MAX_ALTITUDE_M;
                            file.camera.view_zenith_deg = zenith;
                            file.camera.fov_deg = fov;
                            changed = true;
                        }
                    }
                });
            });
            egui::CollapsingHeader::new("Sun").default_open(true).show(ui, |ui| {
                ui.label("Drag with the right button to put the sun where the pointer is.");
                changed |= slider(ui, &mut file.sun.zenith_deg, 0.0..=180.0, "zenith (°)", false);
                changed |= slider(ui, &mut file.sun.azimuth_deg, -180.0..=180.0, "azimuth (°)", false);
                changed |= ui.checkbox(&mut file.sun.animate, "rise and set automatically").changed();
                changed |= slider(ui, &mut file.sun.animation_speed_deg_per_s, 0.1..=60.0, "speed (°/s)", true);
                changed |= ui.checkbox(&mut file.sun.marker, "marker sun").changed();
            });
            egui::CollapsingHeader::new("Atmosphere").default_open(true).show(ui, |ui| {
                let atmosphere = &mut file.atmosphere;
                let mut preset = atmosphere.preset.unwrap_or(Preset::Earth);
                egui::ComboBox::from_label("preset").selected_text(preset.name()).show_ui(ui, |ui| {
                    for candidate in [Preset::Earth, Preset::EarthHazy, Preset::Mars] {
                        changed |= ui.selectable_value(&mut preset, candidate, candidate.name()).changed();
                    }
                });
                atmosphere.preset = Some(preset);
                changed |= optional_slider(ui, &mut atmosphere.turbidity, 2.0, 1.0..=16.0, "turbidity (earth-hazy)", false);
                changed |= optional_slider(ui, &mut atmosphere.rayleigh_scale, 1.0, 0.0..=10.0, "Rayleigh scattering ×", false);
                changed |= optional_slider(ui, &mut atmosphere.mie_scale, 1.0, 0.0..=20.0, "Mie scattering ×", false);
                changed |= optional_slider(ui, &mut atmosphere.mie_g, 0.8, -0.95..=0.95, "Mie direction g", false);
                changed |= optional_slider(ui, &mut atmosphere.ozone_scale, 1.0, 0.0..=10.0, "ozone amount ×", false);
                changed |= ui.checkbox(&mut file.effects.ozone, "ozone").changed();
                let mut albedo = file.atmosphere.ground_albedo.as_ref().and_then(|albedo| albedo.first().copied()).unwrap_or(0.1);
                if slider(ui, &mut albedo, 0.0..=1.0, "ground albedo", false) {
                    file.atmosphere.ground_albedo = Some(vec![albedo; 3]);
                    changed = true;
                }
                changed |= optional_slider(ui, &mut file.atmosphere.bottom_radius_m, 6.36e6, 1.0e6..=2.0e7, "planet radius (m)", true);
                changed |= optional_slider(ui, &mut file.atmosphere.top_radius_m, 6.42e6, 1.0e6..=2.01e7, "top of the atmosphere (m)", true);
                changed |= ui.checkbox(&mut file.effects.multiple_scattering, "multiple scattering").changed();
                // Orders until converged, or a fixed count on the slider.
                let mut auto = file.bake.scattering_orders == ScatteringOrders::Auto;
                if ui.checkbox(&mut auto, "orders until converged").changed() {
                    file.bake.scattering_orders = if auto { ScatteringOrders::Auto } else { ScatteringOrders::Fixed(4) };
                    changed = true;
                }
                if let ScatteringOrders::Fixed(count) = file.bake.scattering_orders {
                    let mut orders = count as f64;
                    if slider(ui, &mut orders, 1.0..=16.0, "scattering orders", false) {
                        file.bake.scattering_orders = ScatteringOrders::Fixed(orders.round() as u32);
                        changed = true;
                    }
                } else {
                    let mut tolerance = file.bake.orders_tolerance;
                    if slider(ui, &mut tolerance, 1e-4..=0.05, "orders' tolerance", true) {
                        file.bake.orders_tolerance = tolerance;
                        changed = true;
                    }
                }
                ui.horizontal_wrapped(|ui| {
                    // The presets `skylut bench` chose from its accuracy-versus-time front.
                    ui.label("quality:");
                    for quality in crate::scene::Quality::ALL {
                        let preset = quality.apply(&file.bake);
                        let label = format!("{} ({:.1} %)", quality.name(), quality.measured_error() * 100.0);
                        if ui.selectable_label(file.bake == preset, label).clicked() {
                            file.bake = preset;
                            changed = true;
                        }
                    }
                });
                changed |= ui.checkbox(&mut file.bake.mie_in_alpha, "Mie in the alpha channel").changed();
                // Storage of the tables the frame reads; switching re-bakes only their f16 copy.
                for (precision, label) in [(&mut file.bake.transmittance_precision, "transmittance storage:"), (&mut file.bake.scattering_precision, "scattering storage:")] {
                    ui.horizontal(|ui| {
                        ui.label(label);
                        for option in [Precision::F32, Precision::F16] {
                            changed |= ui.selectable_value(precision, option, option.name()).changed();
                        }
                    });
                }
            });
            egui::CollapsingHeader::new("Terrain").default_open(false).show(ui, |ui| {
                changed |= ui.checkbox(&mut file.effects.terrain, "terrain").changed();
                let terrain = &mut file.terrain;
                egui::ComboBox::from_label("noise").selected_text(format!("{:?}", terrain.noise)).show_ui(ui, |ui| {
                    changed |= ui.selectable_value(&mut terrain.noise, NoiseKind::Simplex, "Simplex").changed();
                    changed |= ui.selectable_value(&mut terrain.noise, NoiseKind::Value, "Value").changed();
                    changed |= ui.selectable_value(&mut terrain.noise, NoiseKind::Ridged, "Ridged").changed();
                    changed |= ui.selectable_value(&mut terrain.noise, NoiseKind::Warped, "Warped").changed();
                });
                let mut octaves = terrain.octaves as f64;
                if slider(ui, &mut octaves, 1.0..=16.0, "octaves", false) {
                    terrain.octaves = octaves.round() as u32;
                    changed = true;
                }
                changed |= slider(ui, &mut terrain.frequency_per_km, 0.005..=2.0, "frequency (cycles/km)", true);
                changed |= slider(ui, &mut terrain.amplitude_m, 0.0..=5000.0, "amplitude (m)", false);
                changed |= slider(ui, &mut terrain.lacunarity, 1.0..=4.0, "lacunarity", false);
                changed |= slider(ui, &mut terrain.gain, 0.0..=1.0, "gain", false);
                let mut seed = terrain.seed as f64;
                if slider(ui, &mut seed, 0.0..=1000.0, "seed", false) {
                    terrain.seed = seed.round() as u32;
                    changed = true;
                }
                changed |= slider(ui, &mut terrain.animation_speed, 0.0..=2.0, "animation (cycles/s)", false);
                changed |= ui.checkbox(&mut terrain.grid, "grid").changed();
            });
            egui::CollapsingHeader::new("Clouds").default_open(false).show(ui, |ui| {
                let clouds = &mut file.clouds;
                // On at half coverage; the noise is made again only when its resolution changes.
                let mut on = clouds.on();
                if ui.checkbox(&mut on, "clouds").changed() {
                    clouds.coverage = if on { 0.5 } else { 0.0 };
                    changed = true;
                }
                changed |= slider(ui, &mut clouds.coverage, 0.0..=1.0, "coverage", false);
                changed |= slider(ui, &mut clouds.bottom_m, 0.0..=12_000.0, "base (m)", false);
                changed |= slider(ui, &mut clouds.top_m, 100.0..=15_000.0, "top (m)", false);
                changed |= slider(ui, &mut clouds.extinction_per_m, 0.001..=0.2, "extinction (per m)", true);
                changed |= slider(ui, &mut clouds.wind_offset_m[0], -50_000.0..=50_000.0, "wind east (m)", false);
                changed |= slider(ui, &mut clouds.wind_offset_m[1], -50_000.0..=50_000.0, "wind north (m)", false);
                for (value, range, label) in [(&mut clouds.march_steps, 8.0..=256.0, "march steps"), (&mut clouds.light_steps, 1.0..=24.0, "light steps"), (&mut clouds.octaves, 1.0..=16.0, "octaves"), (&mut clouds.march_scale, 1.0..=4.0, "pixels a march (side)")] {
                    let mut count = *value as f64;
                    if slider(ui, &mut count, range, label, false) {
                        *value = count.round() as u32;
                        changed = true;
                    }
                }
                changed |= ui.checkbox(&mut clouds.ambient, "sky light").changed();
            });
            egui::CollapsingHeader::new("Fog").default_open(false).show(ui, |ui| {
                let fog = &mut file.fog;
                // On at a visibility of 1 km; in the light pass no control bakes again, in the
                // tables (a deep fog, or asked) each one does (docs/fog.md).
                let mut on = fog.on();
                if ui.checkbox(&mut on, "fog").changed() {
                    fog.visibility_m = if on { 1000.0 } else { 0.0 };
                    changed = true;
                }
                changed |= slider(ui, &mut fog.visibility_m, 0.0..=20_000.0, "visibility (m)", true);
                changed |= slider(ui, &mut fog.base_m, 0.0..=3000.0, "dense up to (m)", false);
                changed |= slider(ui, &mut fog.height_m, 1.0..=3000.0, "scale height (m)", true);
                changed |= slider(ui, &mut fog.phase_g, 0.0..=0.95, "phase g", false);
                egui::ComboBox::from_label("fog drawn").selected_text(format!("{:?}", fog.method)).show_ui(ui, |ui| {
                    for method in [FogMethod::Auto, FogMethod::Tables, FogMethod::LightPass] {
                        changed |= ui.selectable_value(&mut fog.method, method, format!("{method:?}")).changed();
                    }
                });
            });
            egui::CollapsingHeader::new("Rendering").default_open(false).show(ui, |ui| {
                let render = &mut file.render;
                changed |= slider(ui, &mut render.exposure, 0.01..=1000.0, "exposure (luminance)", true);
                egui::ComboBox::from_label("tone mapping").selected_text(format!("{:?}", render.tonemap)).show_ui(ui, |ui| {
                    for curve in [Tonemap::Hable, Tonemap::Aces, Tonemap::Linear] {
                        changed |= ui.selectable_value(&mut render.tonemap, curve, format!("{curve:?}")).changed();
                    }
                });
                changed |= ui.checkbox(&mut render.dither, "dither").changed();
                let effects = &mut file.effects;
                for (value, name) in [(&mut effects.sky, "sky"), (&mut effects.sun_disc, "sun disc"), (&mut effects.limb_darkening, "limb darkening"), (&mut effects.aerial_perspective, "aerial perspective"), (&mut effects.shadows, "terrain shadows"), (&mut effects.light_shafts, "light shafts"), (&mut effects.rayleigh, "Rayleigh"), (&mut effects.mie, "Mie")] {
                    changed |= ui.checkbox(value, name).changed();
                }
                let mut scale = viewer.render_scale as f64;
                if slider(ui, &mut scale, 0.1..=1.0, "render scale", false) {
                    viewer.render_scale = scale as f32;
                }
            });
            actions.scene_changed |= changed;
            egui::CollapsingHeader::new("Scene file and screenshots").default_open(false).show(ui, |ui| {
                ui.text_edit_singleline(&mut viewer.path_text);
                ui.horizontal(|ui| {
                    actions.open |= ui.button("open").clicked();
                    actions.save |= ui.button("save").clicked();
                    if ui.button("screenshot (F12)").clicked() {
                        viewer.screenshot_requested = true;
                    }
                });
                if !viewer.status.is_empty() {
                    ui.label(viewer.status.clone());
                }
            });
        });
    });
}

/// Frame time, its plot, pass times, the bake and the adapter.
fn numbers(ui: &mut egui::Ui, numbers: &Numbers) {
    let last = numbers.frame_times_ms.back().copied().unwrap_or(0.0);
    let worst = numbers
        .frame_times_ms
        .iter()
        .copied()
        .fold(0.0f32, f32::max);
    ui.heading("skylut");
    ui.label(numbers.adapter.as_str());
    ui.label(format!(
        "frame {last:.1} ms (worst of the last {}: {worst:.1} ms)",
        numbers.frame_times_ms.len()
    ));
    let (response, painter) =
        ui.allocate_painter(egui::vec2(ui.available_width(), 50.0), egui::Sense::hover());
    let rect = response.rect;
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(30));
    let scale = worst.max(1.0);
    let count = numbers.frame_times_ms.len().max(2);
    let points: Vec<egui::Pos2> = numbers
        .frame_times_ms
        .iter()
        .enumerate()
        .map(|(index, ms)| {
            egui::pos2(
                rect.left() + rect.width() * index as f32 / (count - 1) as f32,
                rect.bottom() - rect.height() * ms / scale,
            )
        })
        .collect();
    painter.add(egui::Shape::line(
        points,
        egui::Stroke::new(1.0, egui::Color32::LIGHT_GREEN),
    ));
    ui.label(format!(
        "render passes (one frame in 30): {:.1} ms wall, submit to idle; per pass, {}:",
        numbers.render_wall_ms,
        numbers
            .frame_timings
            .first()
            .map(|pass| pass.source.label())
            .unwrap_or("no timings")
    ));
    for pass in &numbers.frame_timings {
        ui.label(format!(
            "  {:<14} {:>8.2} ms",
            pass.label, pass.milliseconds
        ));
    }
    ui.label(format!(
        "tables: {:.1} MiB on the device",
        numbers.device_mib
    ));
    if numbers.baking {
        ui.colored_label(egui::Color32::YELLOW, "re-baking… (one step a frame)");
    }
    for (node, gpu_ms, wall_ms) in &numbers.bake_timings {
        ui.label(format!(
            "  {node}: GPU {gpu_ms:.1} ms, wall {wall_ms:.1} ms"
        ));
    }
    egui::CollapsingHeader::new("bake log")
        .default_open(false)
        .show(ui, |ui| {
            for line in &numbers.bake_log {
                ui.label(line);
            }
        });
    if let Some(error) = &numbers.scene_error {
        ui.colored_label(egui::Color32::LIGHT_RED, error);
    }
}

/// Does what the panel asked for.
pub(crate) fn apply(viewer: &mut Viewer, actions: Actions) -> anyhow::Result<()> {
    if actions.open {
        let path = std::path::PathBuf::from(viewer.panel.path_text.trim());
        match crate::scene::Scene::load(&path) {
            Ok(scene) => {
                viewer.panel.file = scene.file.clone();
                viewer.scene_path = Some(path.clone());
                viewer.panel.status = format!("opened {}", path.display());
                return viewer.apply_file();
            }
            Err(error) => viewer.panel.status = format!("cannot open: {error}"),
        }
    }
    if actions.save {
        let path = std::path::PathBuf::from(viewer.panel.path_text.trim());
        match crate::files::write_atomically(&path, viewer.scene.to_toml().as_bytes()) {
            Ok(()) => {
                viewer.scene_path = Some(path.clone());
                viewer.panel.status = format!("saved {}", path.display());
            }
            Err(error) => viewer.panel.status = format!("cannot save {}: {error}", path.display()),
        }
    }
    if actions.mountain_top {
        viewer.stand_on_highest_point();
    }
    if actions.scene_changed {
        viewer.apply_file()?;
    }
    Ok(())
}
