//! `skylut bench --only clouds`: what the cloud march's knobs cost and buy. Three layers, each
//! under a transparent atmosphere and with the sky's light off (the reference traces the sun's
//! light only, `reference::clouds`): two conservative Henyey–Greenstein slabs (g = 0.75, τ = 1
//! and 8, the sun at the zenith: van de Hulst's problems 3a and 3b, whose published answers the
//! reference is held to in the tests) and the default cumulus field made thinner (extinction 0.01 per m, so
//! that its paths stay affordable), the sun at 45°. Each has a fixed set of rays (for the
//! cumulus: those from the ground and from above that the CPU field says cross a cloud, in a
//! fixed grid of directions); the reference answers each with its standard error. Then every
//! configuration of the march (march steps, light steps, octaves: one knob at a time from the
//! scene's defaults) is rendered ray by ray as 1 × 1 frames and its errors taken against the
//! reference, and its `render_clouds` pass timed on a 480 × 270 frame (median of `runs`
//! frames after one warm-up). Writes OUT/clouds/clouds.md and clouds.csv.

use crate::bake::{BakeSettings, Baker};
use crate::clouds::noise::CloudField;
use crate::clouds::CloudLayerGpu;
use crate::gpu::uniforms::table_scattering;
use crate::gpu::GpuContext;
use crate::reference::clouds::{CloudReferenceSettings, CloudScene};
use crate::render::frame::FrameSettings;
use crate::render::{GpuTables, Renderer};
use crate::scene::Scene;
use crate::units::km_from_m;
use anyhow::Context;
use glam::DVec3;
use std::fmt::Write as _;
use std::path::Path;

/// One ray of a layer's set: camera altitude (m), view zenith and azimuth (degrees).
#[derive(Clone, Copy, Debug)]
pub struct CloudRay {
    pub altitude_m: f64,
    pub view_zenith_deg: f64,
    pub view_azimuth_deg: f64,
}

/// A configuration of the march.
#[derive(Clone, Debug)]
pub struct MarchConfig {
    pub name: String,
    pub march_steps: u32,
    pub light_steps: u32,
    pub octaves: u32,
    /// The octaves' factors a, b, c.
    pub factors: [f64; 3],
}

/// One configuration's measurement on one layer.
#[derive(Clone, Debug)]
pub struct CloudRow {
    pub layer: &'static str,
    pub config: MarchConfig,
    /// RMS and largest relative radiance error over the rays (the mean of the channels), %.
    pub rms_percent: f64,
    pub max_percent: f64,
    /// Largest |ΔT| of the transmittance through the cloud.
    pub transmittance_error: f64,
    /// Median `render_clouds` time, ms.
    pub pass_ms: f64,
}

/// The layers measured: van de Hulst's conservative slabs of τ = 1 and 8 (problems 3a, 3b) and
/// the thinned cumulus.
pub const LAYERS: [&str; 3] = ["thin slab", "slab", "cumulus"];

/// The scene of a layer.
pub fn layer_scene(layer: &str) -> Scene {
    let common = "[atmosphere]\nrayleigh_scale = 0.0\nmie_scale = 0.0\nozone_scale = 0.0\n\
                  [effects]\nterrain = false\nsun_disc = false\n[render]\ndither = false\n";
    let text = match layer {
        "thin slab" | "slab" => format!(
            "{common}[sun]\nzenith_deg = 0.0\n[camera]\naltitude_m = 500.0\nview_zenith_deg = 30.0\nfov_deg = 90.0\n\
             [clouds]\ncoverage = 1.0\nkind = \"slab\"\nbottom_m = 1000.0\ntop_m = 2000.0\n\
             extinction_per_m = {}\nsingle_scattering_albedo = 1.0\nforward_g = 0.75\nforward_weight = 1.0\n\
             ambient = false\nlight_distance_m = 20000.0\n",
            if layer == "slab" { 0.008 } else { 0.001 }
        ),
        _ => format!(
            "{common}[sun]\nzenith_deg = 45.0\n[camera]\naltitude_m = 100.0\nview_zenith_deg = 40.0\nfov_deg = 90.0\n\
             [clouds]\ncoverage = 0.5\nextinction_per_m = 0.01\nambient = false\n"
        ),
    };
    Scene::parse(&text, layer).expect("the bench's cloud scenes are valid")
}

/// The rays of a layer: for the slab, van de Hulst's four (above it looking down at 0° and 60°
/// from the nadir, below it looking up at 0° and 60°); for the cumulus, a grid of directions from
/// 100 m and from 6 km kept where the CPU field's transmittance is under 0.95, `most` of them.
pub fn layer_rays(layer: &str, field: &CloudField, most: usize) -> Vec<CloudRay> {
    if layer != "cumulus" {
        return [
            (2500.0, 180.0),
            (2500.0, 120.0),
            (500.0, 0.0),
            (500.0, 60.0),
        ]
        .map(|(altitude_m, view_zenith_deg)| CloudRay {
            altitude_m,
            view_zenith_deg,
            view_azimuth_deg: 0.0,
        })
        .to_vec();
    }
    let bottom_km = field.bottom_radius_km as f64;
    let mut rays = Vec::new();
    for (altitude_m, zeniths) in [
        (100.0, [10.0, 30.0, 50.0, 70.0]),
        (6000.0, [170.0, 150.0, 130.0, 110.0]),
    ] {
        for zenith in zeniths {
            for azimuth_index in 0..8 {
                let ray = CloudRay {
                    altitude_m,
                    view_zenith_deg: zenith,
                    view_azimuth_deg: azimuth_index as f64 * 45.0,
                };
                let camera = DVec3::new(0.0, 0.0, bottom_km + km_from_m(altitude_m));
                let view = crate::reference::geometry::direction_from_angles(
                    zenith.to_radians(),
                    ray.view_azimuth_deg.to_radians(),
                );
                let mut depth = 0.0;
                let mut t = 0.005;
                while t < 60.0 && depth < 0.2 {
                    let point = camera + view * t;
                    if point.length() < bottom_km {
                        break;
                    }
                    depth += field.extinction([point.x as f32, point.y as f32, point.z as f32])
                        as f64
                        * 0.01;
                    t += 0.01;
                }
                if (-depth).exp() < 0.95 && rays.len() < most {
                    rays.push(ray);
                }
            }
        }
    }
    rays
}

/// The march's configurations: the scene's, then one knob at a time, then the octaves' factors
/// (a, b, c) over a grid at 8 octaves.
pub fn configurations(scene: &Scene) -> Vec<MarchConfig> {
    let clouds = &scene.clouds;
    let factors = [
        clouds.octave_scattering,
        clouds.octave_extinction,
        clouds.octave_asymmetry,
    ];
    let base = (
        clouds.march_steps,
        clouds.light_steps,
        clouds.octaves,
        factors,
    );
    let mut configs = vec![(String::from("default"), base)];
    for steps in [16, 32, 128, 256] {
        configs.push((
            format!("{steps} march steps"),
            (steps, base.1, base.2, factors),
        ));
    }
    for light in [2, 3, 12, 24] {
        configs.push((
            format!("{light} light steps"),
            (base.0, light, base.2, factors),
        ));
    }
    for octaves in [1, 2, 6, 8] {
        configs.push((
            format!("{octaves} octaves"),
            (base.0, base.1, octaves, factors),
        ));
    }
    for a in [0.5, 0.6, 0.7, 0.8] {
        for b in [0.15, 0.3, 0.5] {
            for c in [0.3, 0.6] {
                configs.push((
                    format!("octaves a {a} b {b} c {c}"),
                    (base.0, base.1, 8, [a, b, c]),
                ));
            }
        }
    }
    configs
        .into_iter()
        .map(
            |(name, (march_steps, light_steps, octaves, factors))| MarchConfig {
                name,
                march_steps,
                light_steps,
                octaves,
                factors,
            },
        )
        .collect()
}

fn with_config(scene: &Scene, config: &MarchConfig) -> Scene {
    let mut scene = scene.clone();
    scene.clouds.march_steps = config.march_steps;
    scene.clouds.light_steps = config.light_steps;
    scene.clouds.octaves = config.octaves;
    [
        scene.clouds.octave_scattering,
        scene.clouds.octave_extinction,
        scene.clouds.octave_asymmetry,
    ] = config.factors;
    scene
}

/// The march's (radiance, transmittance) along `ray`, as a 1 × 1 frame.
fn march_ray(
    context: &GpuContext,
    renderer: &mut Renderer,
    baker: &Baker,
    scene: &Scene,
    ray: &CloudRay,
) -> anyhow::Result<([f32; 4], f32)> {
    let mut scene = scene.clone();
    scene.render.width = 1;
    scene.render.height = 1;
    scene.camera.fov_deg = 0.5;
    scene.camera.altitude_m = ray.altitude_m;
    scene.camera.view_zenith_deg = ray.view_zenith_deg;
    scene.camera.view_azimuth_deg = ray.view_azimuth_deg;
    let settings = FrameSettings::from_scene(&scene, None);
    let (a, b) = table_scattering(&scene.atmosphere);
    let tables = GpuTables::from_baker(baker)?;
    renderer.set_timed(false);
    renderer.render(context, &tables, None, &settings, a, b)?;
    let (radiance, through) = renderer
        .read_clouds(context)?
        .context("a frame with clouds leaves the march's buffers")?;
    Ok((radiance[0], through[0][0]))
}

/// The median `render_clouds` time of `runs` frames of 480 × 270 (after one warm-up), ms.
fn time_pass(
    context: &GpuContext,
    renderer: &mut Renderer,
    baker: &Baker,
    scene: &Scene,
    runs: u32,
) -> anyhow::Result<f64> {
    let mut scene = scene.clone();
    scene.render.width = 480;
    scene.render.height = 270;
    let settings = FrameSettings::from_scene(&scene, None);
    let (a, b) = table_scattering(&scene.atmosphere);
    let tables = GpuTables::from_baker(baker)?;
    renderer.set_timed(true);
    let mut times = Vec::new();
    for run in 0..=runs {
        let timings = renderer.render(context, &tables, None, &settings, a, b)?;
        if run > 0 {
            if let Some(timing) = timings
                .iter()
                .find(|timing| timing.label == "render_clouds")
            {
                times.push(timing.milliseconds);
            }
        }
    }
    times.sort_by(f64::total_cmp);
    Ok(times.get(times.len() / 2).copied().unwrap_or(f64::NAN))
}

/// Runs the measurement and writes OUT/clouds/.
pub fn run(
    context: &GpuContext,
    out: &Path,
    quick: bool,
    runs: u32,
) -> anyhow::Result<Vec<CloudRow>> {
    let folder = out.join("clouds");
    std::fs::create_dir_all(&folder)
        .with_context(|| format!("cannot create {}", folder.display()))?;
    let paths = if quick { 512 } else { 8192 };
    let most_rays = if quick { 3 } else { 12 };
    let mut rows = Vec::new();
    let mut notes = String::new();
    for layer in LAYERS {
        let scene = layer_scene(layer);
        let mut baker = Baker::new(context)?;
        let settings = BakeSettings {
            scattering_orders: 1,
            orders_tolerance: None,
            ..BakeSettings::from_scene(&scene)
        };
        eprintln!("clouds: {layer}: baking the (transparent) atmosphere's tables");
        baker.bake(context, &scene.atmosphere, &settings)?;
        let bottom_km = km_from_m(scene.atmosphere.bottom_radius_m);
        let field = CloudField::new(
            CloudLayerGpu::new(&scene.clouds, scene.atmosphere.bottom_radius_m),
            bottom_km as f32,
        );
        let reference = CloudScene {
            field: &field,
            clouds: &scene.clouds,
            atmosphere: &scene.atmosphere,
        };
        let rays = layer_rays(layer, &field, most_rays);
        let sun = crate::reference::geometry::direction_from_angles(
            scene.sun.zenith_deg.to_radians(),
            scene.sun.azimuth_deg.to_radians(),
        );
        let channels = scene.atmosphere.channel_count().min(3);
        let mut answers = Vec::new();
        let mut errors = Vec::new();
        for (index, ray) in rays.iter().enumerate() {
            eprintln!(
                "clouds: {layer}: reference ray {} of {} ({paths} paths)",
                index + 1,
                rays.len()
            );
            let camera = DVec3::new(0.0, 0.0, bottom_km + km_from_m(ray.altitude_m));
            let view = crate::reference::geometry::direction_from_angles(
                ray.view_zenith_deg.to_radians(),
                ray.view_azimuth_deg.to_radians(),
            );
            let answer = reference.radiance(
                camera,
                view,
                sun,
                f64::INFINITY,
                &CloudReferenceSettings {
                    paths,
                    ..Default::default()
                },
            );
            errors.push(
                (0..channels)
                    .map(|c| answer.standard_error[c] / answer.radiance[c].max(1e-30))
                    .sum::<f64>()
                    / channels as f64,
            );
            answers.push(answer);
        }
        let mean_error = 100.0 * errors.iter().sum::<f64>() / errors.len().max(1) as f64;
        writeln!(
            notes,
            "- {layer}: {} rays, {paths} paths a ray, mean standard error {mean_error:.2} %",
            rays.len()
        )?;
        let mut renderer = Renderer::new(context)?;
        for config in configurations(&scene) {
            eprintln!("clouds: {layer}: {}", config.name);
            let configured = with_config(&scene, &config);
            let mut relative = Vec::new();
            let mut transmittance_error = 0.0f64;
            for (ray, answer) in rays.iter().zip(&answers) {
                let (radiance, transmittance) =
                    march_ray(context, &mut renderer, &baker, &configured, ray)?;
                let error = (0..channels)
                    .map(|c| {
                        (radiance[c] as f64 - answer.radiance[c]) / answer.radiance[c].max(1e-30)
                    })
                    .sum::<f64>()
                    / channels as f64;
                relative.push(error);
                transmittance_error =
                    transmittance_error.max((transmittance as f64 - answer.transmittance).abs());
            }
            let rms =
                (relative.iter().map(|e| e * e).sum::<f64>() / relative.len().max(1) as f64).sqrt();
            let max = relative.iter().fold(0.0f64, |m, e| m.max(e.abs()));
            let pass_ms = time_pass(context, &mut renderer, &baker, &configured, runs)?;
            rows.push(CloudRow {
                layer,
                config,
                rms_percent: 100.0 * rms,
                max_percent: 100.0 * max,
                transmittance_error,
                pass_ms,
            });
        }
    }
    let mut csv = String::from("layer,config,march_steps,light_steps,octaves,a,b,c,rms_percent,max_percent,transmittance_error,render_clouds_ms\n");
    let mut markdown = format!(
        "# Clouds: the march's knobs against the reference\n\n`skylut bench --only clouds{}` on {}.\n\
         Sun light only (`ambient = false`, transparent air); radiance errors are the mean of the \
         channels' relative errors against `reference::clouds`, RMS and largest over each layer's rays; \
         ΔT the largest error of the transmittance through the cloud; the pass time is `render_clouds` \
         on a 480 × 270 frame, median of {runs}.\n\n{notes}\n\
         | layer | configuration | march steps | light steps | octaves | a, b, c | error RMS (%) | largest (%) | largest ΔT | render_clouds (ms) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        if quick { " --quick" } else { "" },
        context.describe()
    );
    for row in &rows {
        let c = &row.config;
        let head = [
            row.layer.to_string(),
            c.name.clone(),
            c.march_steps.to_string(),
            c.light_steps.to_string(),
            c.octaves.to_string(),
        ];
        let [a, b, asymmetry] = c.factors;
        let (rms, max, dt, ms) = (
            row.rms_percent,
            row.max_percent,
            row.transmittance_error,
            row.pass_ms,
        );
        writeln!(
            csv,
            "{},{a},{b},{asymmetry},{rms:.3},{max:.3},{dt:.5},{ms:.2}",
            head.join(",")
        )?;
        writeln!(
            markdown,
            "| {} | {a}, {b}, {asymmetry} | {rms:.2} | {max:.2} | {dt:.4} | {ms:.1} |",
            head.join(" | ")
        )?;
    }
    for (name, text) in [("clouds.csv", &csv), ("clouds.md", &markdown)] {
        let path = folder.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("{}", path.display());
    }
    Ok(rows)
}
