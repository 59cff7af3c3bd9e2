//! The cloud layer: the GPU noise volume is its CPU twin, a homogeneous slab cloud marched on
//! the GPU meets the closed forms of single scattering and transmittance, the marched
//! transmittance of the cumulus field is the CPU field's, `coverage` is the fraction of the sky
//! the layer covers, and cloud frames from the ground, inside the layer, above it and from
//! orbit are finite and bounded.

use crate::common;

use skylut::clouds::noise::{
    cloud_noise_texel, cloud_weather_texel, cpu_noise_volume, cpu_weather_map, CloudField,
    WEATHER_MAP_SIZE,
};
use skylut::clouds::{cloud_phase, CloudLayerGpu, CloudNoise};
use skylut::render::frame::FrameSettings;
use skylut::scene::Scene;

/// A rig of baked tables (`common::FrameRig`) drawing cloud frames.
struct CloudRig(common::FrameRig);

impl CloudRig {
    fn new(scene: &Scene) -> Option<CloudRig> {
        common::FrameRig::new(scene).map(CloudRig)
    }

    /// The HDR frame and the cloud march's radiance and (transmittance, distance) per pixel.
    fn frame(&mut self, scene: &Scene) -> (Vec<[f32; 4]>, Vec<[f32; 4]>, Vec<[f32; 4]>) {
        let hdr = self.0.hdr(scene);
        let (radiance, through) = self
            .0
            .renderer
            .read_clouds(&self.0.context)
            .unwrap()
            .expect("a frame with clouds");
        (hdr, radiance, through)
    }
}

fn scene(text: &str) -> Scene {
    Scene::parse(text, "clouds test").unwrap()
}

#[test]
fn the_noise_volume_is_its_cpu_twin_and_tiles() {
    // The weather map tiles too, and spans most of [0, 1].
    let weather = cloud_weather_texel([0.3, 0.8]);
    assert!((weather - cloud_weather_texel([1.3, -0.2])).abs() < 2e-4);
    let map = cpu_weather_map(64);
    let (low, high) = map
        .iter()
        .fold((255u8, 0u8), |(low, high), &v| (low.min(v), high.max(v)));
    assert!(high - low > 128, "the weather map spans only {low}..{high}");
    // The noise tiles: one period on, the same texel (the volume has no seam).
    for u in [[0.1f32, 0.7, 0.3], [0.93, 0.02, 0.5]] {
        let here = cloud_noise_texel(u);
        let there = cloud_noise_texel([u[0] + 1.0, u[1] - 1.0, u[2] + 2.0]);
        for channel in 0..4 {
            assert!(
                (here[channel] - there[channel]).abs() < 2e-4,
                "channel {channel} at {u:?}: {} against {} one period on",
                here[channel],
                there[channel]
            );
        }
    }
    let cpu = cpu_noise_volume(32);
    // Each channel spans over half of [0, 1] (a constant channel would cut no shapes).
    for channel in 0..4 {
        let (low, high) = cpu.iter().fold((255u8, 0u8), |(low, high), texel| {
            (low.min(texel[channel]), high.max(texel[channel]))
        });
        assert!(
            high - low > 128,
            "channel {channel} spans only {low}..{high} of 255"
        );
    }
    let Some(context) = common::gpu_context() else {
        return;
    };
    let (noise, timings) = CloudNoise::generate(&context, 32).unwrap();
    assert_eq!(timings.len(), 2);
    let weather = noise.read_weather(&context).unwrap();
    let cpu_weather = cpu_weather_map(WEATHER_MAP_SIZE);
    let worst_weather = weather
        .iter()
        .zip(&cpu_weather)
        .map(|(g, c)| (*g as i32 - *c as i32).abs())
        .fold(0, i32::max);
    assert!(
        worst_weather <= 1,
        "the GPU weather map differs from the CPU twin by {worst_weather}/255"
    );
    let gpu = noise.read(&context).unwrap();
    assert_eq!(gpu.len(), cpu.len());
    let differing = gpu
        .iter()
        .zip(&cpu)
        .flat_map(|(g, c)| (0..4).map(move |channel| (g[channel] as i32 - c[channel] as i32).abs()))
        .fold(0, i32::max);
    assert!(
        differing <= 1,
        "the GPU noise volume differs from the CPU twin by {differing}/255"
    );
}

/// A clear, transparent atmosphere (every constituent at zero) over a black ground, with a
/// homogeneous slab cloud from 1000 to 1500 m of optical depth `tau` lit by single scattering
/// only, seen from a camera looking straight along `view_zenith_deg` through a 1 × 1 frame.
fn slab_scene(tau: f64, albedo: f64, altitude_m: f64, view_zenith_deg: f64) -> Scene {
    scene(&slab_text(tau, albedo, altitude_m, view_zenith_deg))
}

/// The scene text of [`slab_scene`].
fn slab_text(tau: f64, albedo: f64, altitude_m: f64, view_zenith_deg: f64) -> String {
    format!(
        "[atmosphere]\nrayleigh_scale = 0.0\nmie_scale = 0.0\nozone_scale = 0.0\nground_albedo = [0.0, 0.0, 0.0]\n\
         [effects]\nterrain = false\nsun_disc = false\n\
         [camera]\naltitude_m = {altitude_m}\nview_zenith_deg = {view_zenith_deg}\nfov_deg = 0.5\n\
         [sun]\nzenith_deg = 60.0\n[render]\nwidth = 1\nheight = 1\ndither = false\n\
         [clouds]\ncoverage = 1.0\nkind = \"slab\"\nbottom_m = 1000.0\ntop_m = 1500.0\n\
         extinction_per_m = {}\nsingle_scattering_albedo = {albedo}\noctaves = 1\nambient = false\n\
         march_steps = 1024\nlight_steps = 8\nlight_distance_m = 20000.0\n",
        tau / 500.0
    )
}

/// Bruneton's and every plane-parallel text's closed forms for a homogeneous slab of optical
/// depth τ and single-scattering albedo ϖ under a sun of zenith cosine μ0 = ½ and irradiance E:
/// looking straight up from below it, single scattering is ϖ E p(ν) μ0/(1 − μ0)·(e^(−τ) −
/// e^(−τ/μ0)); looking straight down from above, ϖ E p(ν) μ0/(1 + μ0)·(1 − e^(−τ(1 + 1/μ0)));
/// the transmittance through it is e^(−τ) both ways. The march and the composite over a black
/// ground and an empty sky must give these.
#[test]
fn a_slab_cloud_meets_the_closed_forms_of_single_scattering() {
    let below = slab_scene(2.0, 0.9, 10.0, 0.0);
    let Some(mut rig) = CloudRig::new(&below) else {
        return;
    };
    let mu0 = 0.5f64;
    for (tau, name, altitude_m, view_zenith_deg) in [
        (2.0, "below, looking up", 10.0, 0.0),
        (0.3, "below, looking up", 10.0, 0.0),
        (2.0, "above, looking down", 3000.0, 180.0),
        (6.0, "above, looking down", 3000.0, 180.0),
    ] {
        let albedo = 0.9;
        let scene = slab_scene(tau, albedo, altitude_m, view_zenith_deg);
        let (hdr, radiance, through) = rig.frame(&scene);
        let looking_up = view_zenith_deg == 0.0;
        let nu = if looking_up { mu0 } else { -mu0 };
        let phase = cloud_phase(&scene.clouds, 1.0, nu);
        let expected_share = if looking_up {
            mu0 / (1.0 - mu0) * ((-tau).exp() - (-tau / mu0).exp())
        } else {
            mu0 / (1.0 + mu0) * (1.0 - (-tau * (1.0 + 1.0 / mu0)).exp())
        };
        let transmittance = through[0][0] as f64;
        assert!(
            (transmittance - (-tau).exp()).abs() < 2e-3 * (-tau).exp() + 1e-5,
            "{name}, τ = {tau}: transmittance {transmittance} against e^-τ = {}",
            (-tau).exp()
        );
        for channel in 0..scene.atmosphere.channel_count() {
            let irradiance = scene.atmosphere.solar_irradiance[channel];
            let expected = albedo * irradiance * phase * expected_share;
            for (what, value) in [("march", radiance[0][channel]), ("frame", hdr[0][channel])] {
                if what == "frame" && channel == 3 {
                    continue; // the HDR frame keeps three channels and the distance
                }
                let error = (value as f64 - expected) / expected;
                assert!(
                    error.abs() < 0.01,
                    "{name}, τ = {tau}, channel {channel}: the {what} gives {value}, the closed form {expected} ({:+.2} %)",
                    100.0 * error
                );
            }
        }
    }
}

/// The march's transmittance through the cumulus field is exp(−∫σ) of the CPU twin of the field
/// (src/clouds/noise.rs) along the same rays, so the shader's density is the twin's.
#[test]
fn the_marched_cumulus_is_the_cpu_field() {
    let mut cumulus = scene(
        "[effects]\nterrain = false\n[camera]\naltitude_m = 100.0\nview_zenith_deg = 20.0\nfov_deg = 60.0\n\
         [render]\nwidth = 12\nheight = 8\ndither = false\n\
         [clouds]\ncoverage = 0.8\nmarch_steps = 1024\n",
    );
    let Some(mut rig) = CloudRig::new(&cumulus) else {
        return;
    };
    for altitude_m in [100.0, 2500.0, 6000.0] {
        cumulus.camera.altitude_m = altitude_m;
        cumulus.camera.view_zenith_deg = if altitude_m > 5000.0 { 160.0 } else { 20.0 };
        let settings = FrameSettings::from_scene(&cumulus, None);
        let (_, _, through) = rig.frame(&cumulus);
        let layer = CloudLayerGpu::new(&cumulus.clouds, cumulus.atmosphere.bottom_radius_m);
        let field = CloudField::new(layer, (cumulus.atmosphere.bottom_radius_m / 1000.0) as f32);
        let camera = settings.camera_km;
        let (mut covered, mut worst, mut sum) = (0, 0.0f64, 0.0f64);
        for y in 0..settings.height {
            for x in 0..settings.width {
                let view = settings.pixel_direction(x, y);
                // exp(−∫σ dt) by the midpoint rule, 5 m steps, to the ground or 30 km.
                let step = 0.005;
                let mut depth = 0.0f64;
                let mut t = 0.5 * step;
                while t < 30.0 {
                    let point = camera + view * t;
                    if point.length() < cumulus.atmosphere.bottom_radius_m / 1000.0 {
                        break;
                    }
                    depth += field.extinction([point.x as f32, point.y as f32, point.z as f32])
                        as f64
                        * step;
                    t += step;
                }
                let cpu = (-depth).exp();
                let gpu = through[(x + settings.width * y) as usize][0] as f64;
                if cpu < 0.9 {
                    covered += 1;
                }
                worst = worst.max((gpu - cpu).abs());
                sum += (gpu - cpu).abs();
            }
        }
        let mean = sum / 96.0;
        println!("camera at {altitude_m} m: {covered} of 96 rays through cloud, |ΔT| mean {mean:.4}, worst {worst:.4}");
        assert!(
            covered > 0,
            "camera at {altitude_m} m: no ray meets a cloud"
        );
        // The device's trilinear weights are coarser than f32 (8 fraction bits on lavapipe),
        // and the coverage's threshold stretches the density's differences.
        assert!(
            worst < 0.05 && mean < 0.01,
            "camera at {altitude_m} m: the marched transmittance differs from the CPU field's by {mean} on average, {worst} at worst"
        );
    }
}

/// The share of vertical columns (a 32 × 32 grid over 200 km square) whose optical depth
/// through the default layer is over 0.1, at threshold coverage `threshold`.
fn covered_share(field: &mut CloudField, threshold: f64) -> f64 {
    field.layer.coverage = threshold as f32;
    let (bottom, top) = (field.layer.bottom_radius_km, field.layer.top_radius_km);
    let side = 32;
    let mut covered = 0;
    for i in 0..side * side {
        let x = ((i % side) as f32 + 0.5) / side as f32 * 200.0 - 100.0;
        let y = ((i / side) as f32 + 0.5) / side as f32 * 200.0 - 100.0;
        let steps = 64;
        let dz = (top - bottom) / steps as f32;
        let depth: f32 = (0..steps)
            .map(|k| field.extinction([x, y, bottom + (k as f32 + 0.5) * dz]) * dz)
            .sum();
        if depth > 0.1 {
            covered += 1;
        }
    }
    covered as f64 / (side * side) as f64
}

/// `coverage` says what share of the sky the layer covers: through the calibration
/// (`skylut::clouds::COVERAGE_CALIBRATION`, made from the shares this test prints at each
/// threshold) the covered share is within 0.1 of it, and grows with it.
#[test]
fn coverage_is_the_covered_share_of_the_sky() {
    let clouds = Scene::default_scene().clouds;
    let mut field = CloudField::new(CloudLayerGpu::new(&clouds, 6_360_000.0), 6360.0);
    let mut previous = -1.0;
    for step in 1..=16 {
        let threshold = step as f64 * 0.1;
        let share = covered_share(&mut field, threshold);
        println!("threshold coverage {threshold:.2}: share {share:.3}");
        assert!(
            share >= previous,
            "threshold {threshold} covers less than the one before"
        );
        previous = share;
    }
    for coverage in [0.1, 0.3, 0.5, 0.7, 0.9] {
        let share = covered_share(&mut field, skylut::clouds::threshold_coverage(coverage));
        println!("coverage {coverage}: {share:.3} of the columns covered");
        assert!(
            (share - coverage).abs() < 0.1,
            "coverage {coverage} covers {share:.3} of the sky"
        );
    }
}

/// Frames with clouds from the ground, inside the layer, above it and from orbit have no NaN,
/// infinite or negative pixel, and the march's transmittance stays in [0, 1].
#[test]
fn cloud_frames_stay_finite_from_every_camera() {
    let mut cumulus = scene(
        "[effects]\nterrain = false\n[render]\nwidth = 24\nheight = 16\ndither = false\n\
         [camera]\nfov_deg = 90.0\n[clouds]\ncoverage = 0.6\n",
    );
    let Some(mut rig) = CloudRig::new(&cumulus) else {
        return;
    };
    for (altitude_m, view_zenith_deg, sun_zenith_deg) in [
        (10.0, 60.0, 30.0),
        (10.0, 89.0, 95.0),
        (2500.0, 90.0, 70.0),
        (8000.0, 120.0, 10.0),
        (400_000.0, 175.0, 60.0),
    ] {
        cumulus.camera.altitude_m = altitude_m;
        cumulus.camera.view_zenith_deg = view_zenith_deg;
        cumulus.sun.zenith_deg = sun_zenith_deg;
        let (hdr, radiance, through) = rig.frame(&cumulus);
        let place =
            format!("camera at {altitude_m} m, view {view_zenith_deg}°, sun {sun_zenith_deg}°");
        assert_eq!(common::first_bad_pixel(&hdr), None, "{place}");
        assert_eq!(common::first_bad_pixel(&radiance), None, "{place}");
        assert!(
            through
                .iter()
                .all(
                    |[transmittance, distance, _, _]| (0.0..=1.0).contains(transmittance)
                        && distance.is_finite()
                        && *distance >= 0.0
                ),
            "{place}: a transmittance outside [0, 1] or a bad distance"
        );
    }
}

#[test]
fn bad_cloud_fields_are_named() {
    for (text, field) in [
        ("[clouds]\ncoverage = 1.5\n", "clouds.coverage"),
        (
            "[clouds]\nbottom_m = 3000.0\ntop_m = 2000.0\n",
            "clouds.top_m",
        ),
        ("[clouds]\ntop_m = 200000.0\n", "clouds.top_m"),
        ("[clouds]\nmarch_steps = 0\n", "clouds.march_steps"),
        ("[clouds]\nforward_g = 1.0\n", "clouds.forward_g"),
        (
            "[clouds]\nnoise_resolution = 1024\n",
            "clouds.noise_resolution",
        ),
        (
            "[clouds]\noctave_scattering = 1.5\n",
            "clouds.octave_scattering",
        ),
        ("[clouds]\nmarch_scale = 0\n", "clouds.march_scale"),
        ("[clouds]\nmarch_scale = 5\n", "clouds.march_scale"),
    ] {
        let error = Scene::parse(text, "bad.toml").unwrap_err().to_string();
        assert!(error.contains(field), "{text:?}: {error}");
    }
}

/// The cloud reference (src/reference/clouds.rs) against what it must give: the closed form of
/// single scattering in a slab (one order), and van de Hulst's published radiances of a
/// conservative Henyey–Greenstein slab (g = 0.75, τ = 1 and 8, sun at the zenith; problems 3a
/// and 3b of DISORT's tests, ../shared/data), every order, reflected above it and transmitted
/// below it. The slab lies 1000–2000 m up on the Earth's radius under a transparent atmosphere.
#[test]
fn the_cloud_reference_meets_closed_forms_and_published_slabs() {
    use skylut::reference::clouds::{CloudReferenceSettings, CloudScene};
    use skylut::reference::geometry::direction_from_angles;
    let slab = |tau: f64, albedo: f64, g: f64, sun_zenith_deg: f64| {
        scene(&format!(
            "[atmosphere]\nrayleigh_scale = 0.0\nmie_scale = 0.0\nozone_scale = 0.0\n\
             [sun]\nzenith_deg = {sun_zenith_deg}\n\
             [clouds]\ncoverage = 1.0\nkind = \"slab\"\nbottom_m = 1000.0\ntop_m = 2000.0\n\
             extinction_per_m = {}\nsingle_scattering_albedo = {albedo}\n\
             forward_g = {g}\nforward_weight = 1.0\n",
            tau / 1000.0
        ))
    };
    let trace =
        |scene: &Scene, below: bool, view_zenith_deg: f64, settings: CloudReferenceSettings| {
            let bottom_km = scene.atmosphere.bottom_radius_m / 1000.0;
            let layer = CloudLayerGpu::new(&scene.clouds, scene.atmosphere.bottom_radius_m);
            let field = CloudField::new(layer, bottom_km as f32);
            let reference = CloudScene {
                field: &field,
                clouds: &scene.clouds,
                atmosphere: &scene.atmosphere,
            };
            let camera = glam::DVec3::new(0.0, 0.0, bottom_km + if below { 0.5 } else { 2.5 });
            let view = direction_from_angles(view_zenith_deg.to_radians(), 0.0);
            let sun = direction_from_angles(scene.sun.zenith_deg.to_radians(), 0.0);
            reference.radiance(camera, view, sun, f64::INFINITY, &settings)
        };
    // One order against the closed form, from below (the sun at 60°, τ = 2, ϖ = 0.9).
    let single = slab(2.0, 0.9, 0.8, 60.0);
    let result = trace(
        &single,
        true,
        0.0,
        CloudReferenceSettings {
            paths: 40_000,
            max_order: Some(1),
            ..Default::default()
        },
    );
    let mu0 = 0.5f64;
    let expected =
        0.9 * single.atmosphere.solar_irradiance[0] * cloud_phase(&single.clouds, 1.0, mu0) * mu0
            / (1.0 - mu0)
            * ((-2.0f64).exp() - (-2.0 / mu0).exp());
    let (got, error) = (result.radiance[0], result.standard_error[0]);
    println!("single scattering: reference {got:.6} ± {error:.6}, closed form {expected:.6}");
    assert!((got - expected).abs() < 3.0 * error + 0.002 * expected);
    assert!(error < 0.01 * expected);
    assert!((result.transmittance - (-2.0f64).exp()).abs() < 1e-4);
    // Every order against van de Hulst (intensity per unit beam flux π: I / π per unit E).
    for (tau, below, view_zenith_deg, published) in [
        (1.0, false, 180.0, 0.039546),
        (1.0, false, 120.0, 0.101103),
        (1.0, true, 0.0, 3.05855),
        (1.0, true, 60.0, 0.266648),
        (8.0, false, 180.0, 0.493302),
        (8.0, false, 120.0, 0.519598),
        (8.0, true, 0.0, 0.669581),
        (8.0, true, 60.0, 0.42235),
    ] {
        let conservative = slab(tau, 1.0, 0.75, 0.0);
        let result = trace(
            &conservative,
            below,
            view_zenith_deg,
            CloudReferenceSettings {
                paths: 20_000,
                ..Default::default()
            },
        );
        let expected =
            published / std::f64::consts::PI * conservative.atmosphere.solar_irradiance[0];
        let (got, error) = (result.radiance[0], result.standard_error[0]);
        let relative = (got - expected) / expected;
        println!(
            "τ = {tau}, {} at {view_zenith_deg}°: reference {got:.6} ± {error:.6}, van de Hulst {expected:.6} ({:+.2} %)",
            if below { "below" } else { "above" },
            100.0 * relative
        );
        assert!(
            relative.abs() < (3.0 * error / expected).max(0.01),
            "τ = {tau}, view zenith {view_zenith_deg}°: {:+.2} % from van de Hulst (standard error {:.2} %)",
            100.0 * relative,
            100.0 * error / expected
        );
    }
}

/// The clouds' shadow on the ground: under the slab of τ = 2 (the sun at 60°, a transparent
/// atmosphere, a grey ground of albedo 0.3), the ground straight below the camera gets the sun
/// through the cloud's slant optical depth, L = ρ/π · E μ0 · e^(−τ/μ0), within 1 %; without the
/// layer, ρ/π · E μ0.
#[test]
fn a_slab_cloud_shadows_the_ground_by_its_slant_optical_depth() {
    let grey = |coverage: f64| {
        let text = slab_text(2.0, 0.9, 500.0, 180.0).replace(
            "ground_albedo = [0.0, 0.0, 0.0]",
            "ground_albedo = [0.3, 0.3, 0.3]",
        );
        let mut scene = scene(&text);
        scene.clouds.coverage = coverage;
        scene
    };
    let shadowed = grey(1.0);
    assert_eq!(shadowed.atmosphere.ground_albedo, vec![0.3; 3]);
    let Some(mut rig) = CloudRig::new(&shadowed) else {
        return;
    };
    let mu0 = 0.5f64;
    let (hdr, _, through) = rig.frame(&shadowed);
    assert_eq!(
        through[0][0], 1.0,
        "the view ray down does not cross the layer"
    );
    for channel in 0..3 {
        let lit = 0.3 / std::f64::consts::PI * shadowed.atmosphere.solar_irradiance[channel] * mu0;
        let expected = lit * (-2.0 / mu0).exp();
        let got = hdr[0][channel] as f64;
        assert!(
            ((got - expected) / expected).abs() < 0.01,
            "channel {channel}: the shadowed ground is {got}, the closed form {expected}"
        );
    }
    let clear = grey(0.0);
    let frame_hdr = rig.0.hdr(&clear);
    let lit = 0.3 / std::f64::consts::PI * clear.atmosphere.solar_irradiance[0] * mu0;
    assert!(
        ((frame_hdr[0][0] as f64 - lit) / lit).abs() < 0.01,
        "{:?}",
        frame_hdr[0]
    );
}

/// One march per 2 × 2 block (`clouds.march_scale = 2`) draws the frame one march per pixel
/// draws: a cumulus from 1 km looking just above the horizon, where the ground sphere's edge
/// cuts the layer (the depth edge the upsampling must keep), 384 × 216. Both are held to the
/// mean of four per-pixel frames with other jitters (frame indices 1–4) over the pixels the cloud
/// covers: the per-block frame's RMS relative difference from it is within twice the per-pixel
/// frame's own (its jitter noise), and the ground's clear pixels below the horizon take no cloud
/// from the sky above them.
#[test]
fn one_march_per_block_draws_the_frame_of_one_per_pixel() {
    let mut cumulus = scene(
        "[effects]\nterrain = false\n[camera]\naltitude_m = 1000.0\nview_zenith_deg = 86.0\nfov_deg = 60.0\n\
         [render]\nwidth = 384\nheight = 216\ndither = false\n\
         [clouds]\ncoverage = 0.6\n",
    );
    let Some(mut rig) = CloudRig::new(&cumulus) else {
        return;
    };
    let (full, _, full_through) = rig.frame(&cumulus);
    let (a, b) = skylut::gpu::uniforms::table_scattering(&cumulus.atmosphere);
    let tables = skylut::render::GpuTables::from_baker(&rig.0.baker).unwrap();
    let mut mean = vec![[0.0f64; 3]; full.len()];
    for frame_index in 1..=4 {
        let mut settings = FrameSettings::from_scene(&cumulus, None);
        settings.frame_index = frame_index;
        let frame = rig
            .0
            .renderer
            .render_and_read(&rig.0.context, &tables, None, &settings, a, b)
            .unwrap()
            .hdr;
        for (sum, pixel) in mean.iter_mut().zip(&frame) {
            for channel in 0..3 {
                sum[channel] += pixel[channel] as f64 / 4.0;
            }
        }
    }
    cumulus.clouds.march_scale = 2;
    let (half, _, _) = rig.frame(&cumulus);
    if let Some((index, pixel)) = common::first_bad_pixel(&half) {
        panic!("pixel {index} = {pixel:?}");
    }
    let (mut full_sum, mut half_sum, mut covered, mut ground_worst) =
        (0.0f64, 0.0f64, 0usize, 0.0f64);
    for (index, ((a, b), reference)) in full.iter().zip(&half).zip(&mean).enumerate() {
        assert_eq!(a[3], b[3], "pixel {index}: the same surface");
        let through = full_through[index][0];
        for channel in 0..3 {
            let relative = |x: f32| (x as f64 - reference[channel]) / reference[channel].max(1e-6);
            if through < 0.9 {
                full_sum += relative(a[channel]).powi(2);
                half_sum += relative(b[channel]).powi(2);
            } else if a[3] > 0.0 {
                ground_worst = ground_worst
                    .max(((b[channel] - a[channel]) / a[channel].max(1e-6)).abs() as f64);
            }
        }
        covered += (through < 0.9) as usize;
    }
    let rms = |sum: f64| (sum / (3 * covered.max(1)) as f64).sqrt();
    let (full_rms, half_rms) = (rms(full_sum), rms(half_sum));
    println!(
        "against the mean of four per-pixel frames, over {covered} covered pixels: one march per \
         pixel {:.2} % RMS, one per 2 × 2 block {:.2} %; clear ground pixels worst {:.2} %",
        100.0 * full_rms,
        100.0 * half_rms,
        100.0 * ground_worst
    );
    assert!(covered > 8000, "{covered} covered pixels");
    assert!(
        full_rms > 0.0 && half_rms < 2.0 * full_rms,
        "{half_rms:e} against {full_rms:e}"
    );
    assert!(ground_worst < 0.02, "{ground_worst:e}");
}
