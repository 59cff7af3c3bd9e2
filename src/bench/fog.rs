//! `skylut bench --only fog`: what each way of drawing the fog costs and how far it is from the
//! truth. Two fogs over the default Earth with a black ground (so that a pixel on the ground is
//! the light scattered along its ray alone, which the reference gives): a valley fog (visibility
//! 500 m, dense to 60 m, scale height 80 m, which `auto` draws in the light pass) and a deep
//! haze (visibility 3 km, scale height 1 km, which `auto` puts in the tables). Each is drawn by
//! both methods (the light pass with single scattering and a grid of octave factors), each ray
//! as a 1 × 1 frame with the terrain off, and measured against the f64
//! reference of the atmosphere with the fog as a constituent (single scattering by quadrature,
//! every higher order by Monte Carlo, `reference::radiance`). The rays: from inside the fog and
//! from above it, up, near and across the horizon and down to the ground, toward the sun, across
//! and away; the sun 10° above the horizon. Then the frame: the default scene's 640 × 360 frame
//! (terrain, aerial perspective) clear and with a valley fog over its valleys by each method,
//! every pass timed, median of `runs` interleaved rounds after one warm-up, and the bake's wall
//! time with and
//! without the fog in the tables. Writes OUT/fog/fog.md, fog.csv (a row per
//! method and octave configuration), fog-rays.csv (every ray of each) and fog-frame.csv.

use crate::bake::{BakeSettings, Baker};
use crate::gpu::uniforms::table_scattering;
use crate::gpu::GpuContext;
use crate::reference::{self, ReferenceSettings};
use crate::render::frame::FrameSettings;
use crate::render::{GpuTables, Renderer};
use crate::scene::{FogMethod, Scene};
use anyhow::Context;
use std::fmt::Write as _;
use std::path::Path;

/// The fogs measured, by name, as scene text.
pub const FOGS: [(&str, &str); 2] = [
    (
        "valley",
        "visibility_m = 500.0\nbase_m = 60.0\nheight_m = 80.0\n",
    ),
    ("haze", "visibility_m = 3000.0\nheight_m = 1000.0\n"),
];

/// One ray: camera altitude (m), view zenith and azimuth from the sun's (degrees).
#[derive(Clone, Copy, Debug)]
pub struct FogRay {
    pub altitude_m: f64,
    pub view_zenith_deg: f64,
    pub view_azimuth_deg: f64,
}

/// One method's measurement on one fog.
#[derive(Clone, Debug)]
pub struct FogRow {
    pub fog: &'static str,
    pub method: FogMethod,
    /// The light pass's octaves and their factors a, b, c (the scene's for the tables).
    pub octaves: u32,
    pub factors: [f64; 3],
    /// RMS and largest relative radiance error over the rays (mean of the channels), %.
    pub rms_percent: f64,
    pub max_percent: f64,
    /// The same over the rays from inside the fog only, and from above it only (RMS, %).
    pub inside_rms_percent: f64,
    pub above_rms_percent: f64,
}

/// The rays of a fog whose dense part ends near `top_m`: from inside it (a third of the way up)
/// and from above it (three times its top), each up (70°), near and at the horizon (88°, 90°),
/// down (92°, 100°), toward the sun, across and away (0°, 90°, 180°).
pub fn fog_rays(top_m: f64, quick: bool) -> Vec<FogRay> {
    let zeniths: &[f64] = if quick {
        &[70.0, 90.0, 100.0]
    } else {
        &[70.0, 88.0, 90.0, 92.0, 100.0]
    };
    let azimuths: &[f64] = if quick {
        &[0.0, 180.0]
    } else {
        &[0.0, 90.0, 180.0]
    };
    let mut rays = Vec::new();
    for altitude_m in [top_m / 3.0, 3.0 * top_m] {
        for &view_zenith_deg in zeniths {
            for &view_azimuth_deg in azimuths {
                rays.push(FogRay {
                    altitude_m,
                    view_zenith_deg,
                    view_azimuth_deg,
                });
            }
        }
    }
    rays
}

/// The scene of a fog drawn by `method`: the default Earth, black ground, the sun at 80°.
pub fn fog_scene(fog: &str, method: FogMethod) -> anyhow::Result<Scene> {
    let fields = FOGS
        .iter()
        .find(|(name, _)| *name == fog)
        .map(|(_, fields)| *fields)
        .context("an unknown fog")?;
    let method = match method {
        FogMethod::Tables => "tables",
        FogMethod::LightPass => "light-pass",
        FogMethod::Auto => "auto",
    };
    let text = format!(
        "[atmosphere]\nground_albedo = [0.0, 0.0, 0.0]\n[effects]\nterrain = false\nsun_disc = false\n\
         [render]\ndither = false\n[sun]\nzenith_deg = 80.0\n[fog]\n{fields}method = \"{method}\"\n"
    );
    Ok(Scene::parse(&text, "bench fog")?)
}

/// The light pass's octave configurations measured: single scattering, then a grid of the
/// factors a, b, c at 8 octaves.
pub fn octave_configurations(quick: bool) -> Vec<(u32, [f64; 3])> {
    let (scatterings, extinctions, asymmetries): (&[f64], &[f64], &[f64]) = if quick {
        (&[0.6], &[0.5, 0.7], &[0.8])
    } else {
        (
            &[0.4, 0.5, 0.6, 0.7, 0.8],
            &[0.3, 0.5, 0.7, 0.85],
            &[0.6, 0.8, 1.0],
        )
    };
    let mut configurations = vec![(1, [0.5, 0.5, 0.5])];
    for &a in scatterings {
        for &b in extinctions {
            for &c in asymmetries {
                configurations.push((8, [a, b, c]));
            }
        }
    }
    configurations
}

fn method_name(method: FogMethod) -> &'static str {
    match method {
        FogMethod::Tables => "tables",
        FogMethod::LightPass => "light pass",
        FogMethod::Auto => "auto",
    }
}

/// The frame's radiance along `ray`, as a 1 × 1 frame.
fn frame_ray(
    context: &GpuContext,
    renderer: &mut Renderer,
    baker: &Baker,
    scene: &Scene,
    ray: &FogRay,
) -> anyhow::Result<[f32; 4]> {
    let mut scene = scene.clone();
    scene.render.width = 1;
    scene.render.height = 1;
    scene.camera.fov_deg = 0.5;
    scene.camera.altitude_m = ray.altitude_m;
    scene.camera.view_zenith_deg = ray.view_zenith_deg;
    scene.camera.view_azimuth_deg = scene.sun.azimuth_deg + ray.view_azimuth_deg;
    let settings = FrameSettings::from_scene(&scene, None);
    let (a, b) = table_scattering(&scene.atmosphere);
    let tables = GpuTables::from_baker(baker)?;
    renderer.set_timed(false);
    let frame = renderer.render_and_read(context, &tables, None, &settings, a, b)?;
    Ok(frame.hdr[0])
}

/// One frame's pass times summed, ms.
fn time_frame(
    context: &GpuContext,
    renderer: &mut Renderer,
    baker: &Baker,
    scene: &Scene,
    terrain: &crate::terrain::TerrainSurface,
) -> anyhow::Result<f64> {
    let settings = FrameSettings::from_scene(scene, Some(&terrain.params));
    let (a, b) = table_scattering(&scene.atmosphere);
    let tables = GpuTables::from_baker(baker)?;
    renderer.set_timed(true);
    let timings = renderer.render(context, &tables, Some(terrain), &settings, a, b)?;
    Ok(timings.iter().map(|timing| timing.milliseconds).sum())
}

/// Runs the measurement and writes OUT/fog/; `accuracy` is the reference's
/// ([`ReferenceSettings::with_accuracy`]).
pub fn run(
    context: &GpuContext,
    out: &Path,
    quick: bool,
    runs: u32,
    accuracy: u32,
) -> anyhow::Result<Vec<FogRow>> {
    let folder = out.join("fog");
    std::fs::create_dir_all(&folder)
        .with_context(|| format!("cannot create {}", folder.display()))?;
    let mut rows = Vec::new();
    let mut notes = String::new();
    let mut rays_csv = String::from("fog,method,octaves,a,b,c,altitude_m,view_zenith_deg,view_azimuth_from_sun_deg,reference_r,reference_g,reference_b,frame_r,frame_g,frame_b,error_percent\n");
    for (fog, _) in FOGS {
        let truth_scene = fog_scene(fog, FogMethod::Tables)?;
        let medium = crate::fog::FogMedium::of(&truth_scene.fog).context("the fog is on")?;
        let rays = fog_rays(medium.base_m + medium.scale_height_m, quick);
        let sun = crate::reference::geometry::direction_from_angles(
            truth_scene.sun.zenith_deg.to_radians(),
            truth_scene.sun.azimuth_deg.to_radians(),
        );
        let channels = truth_scene.atmosphere.channel_count().min(3);
        let mut answers = Vec::new();
        let mut standard_errors = Vec::new();
        for (index, ray) in rays.iter().enumerate() {
            eprintln!("fog: {fog}: reference ray {} of {}", index + 1, rays.len());
            let camera = glam::DVec3::new(
                0.0,
                0.0,
                truth_scene.atmosphere.bottom_radius_m + ray.altitude_m,
            );
            let view = crate::reference::geometry::direction_from_angles(
                ray.view_zenith_deg.to_radians(),
                (truth_scene.sun.azimuth_deg + ray.view_azimuth_deg).to_radians(),
            );
            let answer = reference::radiance(
                &truth_scene.atmosphere,
                camera,
                view,
                sun,
                ReferenceSettings::with_accuracy(accuracy, None),
            );
            standard_errors.push(
                (0..channels)
                    .map(|c| answer.radiance_error[c] / answer.radiance[c].max(1e-30))
                    .sum::<f64>()
                    / channels as f64,
            );
            answers.push(answer.radiance);
        }
        writeln!(
            notes,
            "- {fog} ({}): {} rays, mean standard error of the reference {:.2} %; `auto` draws it {}",
            FOGS.iter().find(|(name, _)| *name == fog).map(|(_, f)| f.trim().replace('\n', ", ")).unwrap_or_default(),
            rays.len(),
            100.0 * standard_errors.iter().sum::<f64>() / standard_errors.len().max(1) as f64,
            match fog_scene(fog, FogMethod::Auto)?.fog_plan.map(|plan| plan.method) {
                Some(FogMethod::Tables) => "in the tables",
                _ => "in the light pass",
            }
        )?;
        for method in [FogMethod::LightPass, FogMethod::Tables] {
            let scene = fog_scene(fog, method)?;
            eprintln!("fog: {fog}: baking the tables for {method:?}");
            let mut baker = Baker::new(context)?;
            baker.bake(
                context,
                &scene.atmosphere,
                &BakeSettings::from_scene(&scene),
            )?;
            let mut renderer = Renderer::new(context)?;
            let configurations = if method == FogMethod::Tables {
                vec![(
                    scene.fog.octaves,
                    [
                        scene.fog.octave_scattering,
                        scene.fog.octave_extinction,
                        scene.fog.octave_asymmetry,
                    ],
                )]
            } else {
                octave_configurations(quick)
            };
            for (octaves, factors) in configurations {
                let mut configured = scene.clone();
                configured.fog.octaves = octaves;
                [
                    configured.fog.octave_scattering,
                    configured.fog.octave_extinction,
                    configured.fog.octave_asymmetry,
                ] = factors;
                let mut relative = Vec::new();
                for (ray, answer) in rays.iter().zip(&answers) {
                    let radiance = frame_ray(context, &mut renderer, &baker, &configured, ray)?;
                    let error = (0..channels)
                        .map(|c| (radiance[c] as f64 - answer[c]) / answer[c].max(1e-30))
                        .sum::<f64>()
                        / channels as f64;
                    relative.push(error);
                    writeln!(
                        rays_csv,
                        "{fog},{},{octaves},{},{},{},{},{},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.3}",
                        method_name(method),
                        factors[0], factors[1], factors[2],
                        ray.altitude_m, ray.view_zenith_deg, ray.view_azimuth_deg,
                        answer[0], answer[1], answer[2],
                        radiance[0], radiance[1], radiance[2],
                        100.0 * error
                    )?;
                }
                let rms = |errors: &[f64]| {
                    100.0
                        * (errors.iter().map(|e| e * e).sum::<f64>() / errors.len().max(1) as f64)
                            .sqrt()
                };
                let half = relative.len() / 2;
                rows.push(FogRow {
                    fog,
                    method,
                    octaves,
                    factors,
                    rms_percent: rms(&relative),
                    max_percent: 100.0 * relative.iter().fold(0.0f64, |m, e| m.max(e.abs())),
                    inside_rms_percent: rms(&relative[..half]),
                    above_rms_percent: rms(&relative[half..]),
                });
            }
        }
    }
    // The light pass's best octaves over both fogs: the least of the larger RMS.
    let mut best: Option<(f64, u32, [f64; 3])> = None;
    for row in rows.iter().filter(|row| row.method == FogMethod::LightPass) {
        let worst = rows
            .iter()
            .filter(|other| {
                other.method == FogMethod::LightPass
                    && other.octaves == row.octaves
                    && other.factors == row.factors
            })
            .map(|other| other.rms_percent)
            .fold(0.0f64, f64::max);
        if best.is_none_or(|(least, _, _)| worst < least) {
            best = Some((worst, row.octaves, row.factors));
        }
    }
    // The frame: the default scene, clear and with a valley fog over its valleys (the light
    // pass at the best octaves).
    let (width, height) = (640, 360);
    let base = Scene::default_scene();
    let (terrain, _) = crate::terrain::TerrainGenerator::new(context)?.generate(
        context,
        crate::terrain::TerrainParamsGpu::new(&base.terrain, 0.0, crate::terrain::HEIGHTMAP_SIZE),
        None,
    )?;
    let mut frames = Vec::new();
    for (name, fog) in [
        ("clear", ""),
        ("fog in the light pass", "[fog]\nvisibility_m = 400.0\nbase_m = 900.0\nheight_m = 80.0\nmethod = \"light-pass\"\n"),
        ("fog in the tables", "[fog]\nvisibility_m = 400.0\nbase_m = 900.0\nheight_m = 80.0\nmethod = \"tables\"\n"),
    ] {
        let text = format!(
            "[render]\nwidth = {width}\nheight = {height}\n[camera]\naltitude_m = 300.0\nview_zenith_deg = 86.0\nview_azimuth_deg = 20.0\nfov_deg = 70.0\n[sun]\nzenith_deg = 86.0\n{fog}"
        );
        let mut scene = Scene::parse(&text, "bench fog frame")?;
        if let Some((_, octaves, factors)) = best {
            scene.fog.octaves = octaves;
            [
                scene.fog.octave_scattering,
                scene.fog.octave_extinction,
                scene.fog.octave_asymmetry,
            ] = factors;
        }
        eprintln!("fog: frame {name}: baking");
        let mut baker = Baker::new(context)?;
        let start = std::time::Instant::now();
        baker.bake(context, &scene.atmosphere, &BakeSettings::from_scene(&scene))?;
        let bake_s = start.elapsed().as_secs_f64();
        let mut renderer = Renderer::new(context)?;
        // The warm-up: pipelines and variants built.
        time_frame(context, &mut renderer, &baker, &scene, &terrain)?;
        frames.push((name, scene, baker, renderer, bake_s, Vec::new()));
    }
    // The three frames interleaved, round after round, so that a drift of the machine's speed
    // moves them alike.
    for _ in 0..runs {
        for (_, scene, baker, renderer, _, times) in frames.iter_mut() {
            times.push(time_frame(context, renderer, baker, scene, &terrain)?);
        }
    }
    let frame_rows: Vec<(&str, f64, f64)> = frames
        .into_iter()
        .map(|(name, _, _, _, bake_s, mut times)| {
            times.sort_by(f64::total_cmp);
            (
                name,
                bake_s,
                times.get(times.len() / 2).copied().unwrap_or(f64::NAN),
            )
        })
        .collect();
    let clear_ms = frame_rows[0].2;
    let clear_bake = frame_rows[0].1;
    let mut csv = String::from(
        "fog,method,octaves,a,b,c,rms_percent,max_percent,inside_rms_percent,above_rms_percent\n",
    );
    let mut frame_csv = String::from("frame,bake_s,frame_ms\n");
    let mut markdown = format!(
        "# Fog: the tables and the light pass against the reference\n\n`skylut bench --only fog{}` on {}.\n\
         Errors are the mean of the channels' relative errors of a 1 × 1 frame's radiance against \
         `reference::radiance` of the atmosphere with the fog as a constituent (accuracy {accuracy}), \
         RMS and largest over each fog's rays, and RMS over those from inside the fog and from above it. \
         Black ground, no terrain, the sun at 80°.\n\n{notes}\n\
         | fog | method | octaves | a, b, c | error RMS (%) | largest (%) | from inside, RMS (%) | from above, RMS (%) |\n|---|---|---|---|---|---|---|---|\n",
        if quick { " --quick" } else { "" },
        context.describe()
    );
    for row in &rows {
        let method = method_name(row.method);
        let [a, b, c] = row.factors;
        writeln!(
            csv,
            "{},{method},{},{a},{b},{c},{:.3},{:.3},{:.3},{:.3}",
            row.fog,
            row.octaves,
            row.rms_percent,
            row.max_percent,
            row.inside_rms_percent,
            row.above_rms_percent
        )?;
        writeln!(
            markdown,
            "| {} | {method} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} |",
            row.fog,
            row.octaves,
            if row.method == FogMethod::Tables {
                "—".to_string()
            } else {
                format!("{a}, {b}, {c}")
            },
            row.rms_percent,
            row.max_percent,
            row.inside_rms_percent,
            row.above_rms_percent
        )?;
    }
    if let Some((worst, octaves, [a, b, c])) = best {
        writeln!(
            markdown,
            "\nThe light pass's best octaves over both fogs (the least of the larger RMS): {octaves} octaves, a, b, c = {a}, {b}, {c}, RMS at most {worst:.2} %."
        )?;
    }
    writeln!(
        markdown,
        "\nThe frame: the default scene at {width} × {height} (terrain, aerial perspective; camera 300 m up, \
         sun 4° above the horizon), a valley fog of visibility 400 m dense to 900 m, scale height 80 m, \
         the light pass at the best octaves. \
         Frame: the sum of every pass's time, median of {runs} frames after a warm-up, the three interleaved; bake: wall time.\n\n\
         | frame | bake (s) | × clear | frame (ms) | × clear |\n|---|---|---|---|---|"
    )?;
    for (name, bake_s, frame_ms) in &frame_rows {
        writeln!(
            markdown,
            "| {name} | {bake_s:.1} | {:.2} | {frame_ms:.0} | {:.2} |",
            bake_s / clear_bake,
            frame_ms / clear_ms
        )?;
        writeln!(frame_csv, "{name},{bake_s:.2},{frame_ms:.1}")?;
    }
    for (name, text) in [
        ("fog.csv", &csv),
        ("fog-rays.csv", &rays_csv),
        ("fog-frame.csv", &frame_csv),
        ("fog.md", &markdown),
    ] {
        let path = folder.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        println!("{}", path.display());
    }
    Ok(rows)
}
