//! Height fog: its closed forms (the mean density over a step, the Chapman column toward the
//! sun) against the reference's quadrature of the same constituent, the plan's choice between
//! the tables and the light pass, the light pass on the GPU against its CPU twin and its
//! transmittance against the reference, and fog frames finite from the hard cameras by either
//! method.

use crate::common;

use glam::DVec3;
use skylut::atmosphere::Atmosphere;
use skylut::fog::{self, FogMedium};
use skylut::lut::LutData;
use skylut::plan::Plan;
use skylut::reference;
use skylut::render::frame::{FrameSettings, FLAG_FOG};
use skylut::scene::{FogMethod, Scene};
use skylut::units::m_from_km;

fn scene(text: &str) -> Scene {
    Scene::parse(text, "fog test").unwrap()
}

/// The default Earth with nothing in it but the scene's fog (as a constituent).
fn fog_only(medium: &FogMedium) -> Atmosphere {
    let mut atmosphere = Scene::default_scene().atmosphere;
    atmosphere.constituents = vec![medium.constituent(atmosphere.channel_count())];
    atmosphere
}

/// The reference's optical depth of `atmosphere` from `start` along `direction` up to
/// `distance_m`, at most to where the ray leaves the atmosphere (None where it meets the ground
/// first, with no distance given).
fn reference_depth(
    atmosphere: &Atmosphere,
    start: DVec3,
    direction: DVec3,
    distance_m: f64,
) -> Option<f64> {
    let (_, exit) =
        reference::geometry::sphere_intersections(start, direction, atmosphere.top_radius_m)?;
    let ground =
        reference::geometry::sphere_intersections(start, direction, atmosphere.bottom_radius_m)
            .filter(|(near, _)| *near > -1.0);
    if distance_m.is_infinite() && ground.is_some() {
        return None;
    }
    let depth =
        reference::optical_depth(atmosphere, start, direction, distance_m.min(exit))[0].value;
    assert!(depth.is_finite() && depth >= 0.0, "{depth}");
    Some(depth)
}

fn valley_medium() -> FogMedium {
    FogMedium {
        extinction_per_m: fog::extinction_from_visibility_per_m(500.0),
        single_scattering_albedo: 0.999,
        phase_g: 0.8,
        base_m: 60.0,
        scale_height_m: 80.0,
        march_steps: 24,
        octaves: 1,
        octave_factors: [0.5, 0.5, 0.5],
    }
}

#[test]
fn the_fog_s_closed_forms_are_the_reference_s_quadrature() {
    // Koschmieder: an object at the visibility keeps 2 % of its contrast.
    let sigma = fog::extinction_from_visibility_per_m(400.0);
    assert!(((-sigma * 400.0).exp() - 0.02).abs() < 1e-12);
    // The mean density over a linear stretch of altitude, against a fine midpoint sum.
    let (base, height) = (0.06, 0.08);
    for (a, b) in [
        (0.0, 0.03),
        (0.02, 0.3),
        (0.1, 0.5),
        (0.4, 0.1),
        (0.2, 0.20000001),
    ] {
        let n = 20_000;
        let numeric = (0..n)
            .map(|i| {
                let h: f64 = a + (b - a) * (i as f64 + 0.5) / n as f64;
                (-(h - base).max(0.0) / height).exp()
            })
            .sum::<f64>()
            / n as f64;
        let closed = fog::mean_density_between(a, b, base, height);
        assert!(
            (closed - numeric).abs() < 1e-6 * numeric.max(1e-3),
            "{a}–{b} km: closed form {closed}, sum {numeric}"
        );
    }
    // erfcx against its values (e^(y²) erfc(y), to six digits).
    for (y, exact) in [
        (0.0, 1.0),
        (0.01, 0.988_815),
        (1.0, 0.427_584),
        (3.0, 0.179_001),
        (30.0, 0.018_796),
    ] {
        let approximation = fog::scaled_complementary_error_function(y);
        assert!(
            (approximation / exact - 1.0).abs() < 0.0055,
            "erfcx({y}) = {exact}, approximated {approximation}"
        );
    }
    // The column toward the sun against the reference's adaptive quadrature of the constituent.
    let medium = valley_medium();
    let atmosphere = fog_only(&medium);
    let bottom_km = skylut::units::km_from_m(atmosphere.bottom_radius_m);
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for altitude_m in [0.0, 40.0, 60.0, 150.0, 400.0] {
        for mu in [1.0, 0.5, 0.2, 0.05, 0.01, 0.0, -0.005, -0.02] {
            let start = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + altitude_m);
            let direction = DVec3::new((1.0f64 - mu * mu).sqrt(), 0.0, mu);
            let Some(exact) = reference_depth(&atmosphere, start, direction, f64::INFINITY) else {
                continue;
            };
            checked += 1;
            let column = fog::column_toward(
                bottom_km + skylut::units::km_from_m(altitude_m),
                mu,
                bottom_km,
                skylut::units::km_from_m(medium.base_m),
                skylut::units::km_from_m(medium.scale_height_m),
            );
            let closed = m_from_km(column) * medium.extinction_per_m;
            let error = (closed - exact).abs() / exact;
            println!("h {altitude_m:>5} m, μ {mu:>6}: τ {exact:>10.4} reference, {closed:>10.4} Chapman ({:+.2} %)", 100.0 * (closed - exact) / exact);
            worst = worst.max(error);
        }
    }
    assert!(checked >= 30, "{checked} rays");
    assert!(
        worst < 0.02,
        "the Chapman column is {:.2} % from the reference",
        100.0 * worst
    );
}

#[test]
fn the_plan_chooses_the_tables_or_the_light_pass_and_says_why() {
    let clear = Scene::default_scene();
    assert!(clear.fog_plan.is_none());
    let plan = Plan::for_scene(&clear);
    assert!(plan.fog.is_none());
    assert!(!plan.shaded_effects.iter().any(|effect| effect == "fog"));
    assert_eq!(FrameSettings::from_scene(&clear, None).flags & FLAG_FOG, 0);

    // A valley fog of 80 m is below the three lowest r rows (565 m at 32 rows): the light pass.
    let valley = scene("[fog]\nvisibility_m = 400.0\nbase_m = 100.0\nheight_m = 80.0\n");
    assert_eq!(
        valley.fog_plan.as_ref().unwrap().method,
        FogMethod::LightPass
    );
    assert!(!valley
        .atmosphere
        .constituents
        .iter()
        .any(|constituent| constituent.name == "fog"));
    let frame = FrameSettings::from_scene(&valley, None);
    assert_ne!(frame.flags & FLAG_FOG, 0);
    let gpu = frame.fog.unwrap();
    assert!((gpu.extinction_per_km - 3.912 / 0.4).abs() < 0.01);
    let plan = Plan::for_scene(&valley);
    assert!(plan.shaded_effects.iter().any(|effect| effect == "fog"));
    let explained = plan.describe();
    assert!(
        explained.contains("# fog in the light pass: its scale height 80 m is below the 565 m"),
        "{explained}"
    );

    // A deep haze of 1 km is resolved: a constituent, no flag.
    let haze = scene("[fog]\nvisibility_m = 3000.0\nheight_m = 1000.0\n");
    assert_eq!(haze.fog_plan.as_ref().unwrap().method, FogMethod::Tables);
    let constituent = haze
        .atmosphere
        .constituents
        .iter()
        .find(|constituent| constituent.name == "fog")
        .expect("the fog is a constituent");
    assert!((constituent.scattering_per_m[0] - 0.999 * 3.912 / 3000.0).abs() < 1e-6);
    assert!((constituent.profile.density_at(500.0) - (-0.5f64).exp()).abs() < 1e-12);
    assert_eq!(FrameSettings::from_scene(&haze, None).flags & FLAG_FOG, 0);
    assert!(Plan::for_scene(&haze)
        .describe()
        .contains("# fog in the tables"));

    // Fewer rows (a ground-bound camera keeps 16) need a deeper fog for the tables.
    let ground_bound =
        scene("[camera]\nground_bound = true\n[fog]\nvisibility_m = 3000.0\nheight_m = 1000.0\n");
    assert_eq!(
        ground_bound.fog_plan.unwrap().method,
        FogMethod::LightPass,
        "16 rows put the third at {:.0} m",
        fog::table_row_altitude_m(&haze.atmosphere, 3, 16)
    );
    // A dense base holds its density below it.
    let dense = scene("[fog]\nvisibility_m = 1000.0\nbase_m = 300.0\nheight_m = 2000.0\n");
    let fog = dense
        .atmosphere
        .constituents
        .iter()
        .find(|constituent| constituent.name == "fog")
        .unwrap();
    assert_eq!(fog.profile.density_at(0.0), 1.0);
    assert_eq!(fog.profile.density_at(299.0), 1.0);
    assert!((fog.profile.density_at(2300.0) - (-1.0f64).exp()).abs() < 1e-12);
    // As asked.
    let asked = scene("[fog]\nvisibility_m = 3000.0\nheight_m = 1000.0\nmethod = \"light-pass\"\n");
    assert_eq!(asked.fog_plan.unwrap().method, FogMethod::LightPass);
}

#[test]
fn bad_fog_fields_are_named() {
    for (text, field) in [
        ("[fog]\nvisibility_m = -5.0\n", "fog.visibility_m"),
        ("[fog]\nvisibility_m = 0.5\n", "fog.visibility_m"),
        (
            "[fog]\nvisibility_m = 400.0\nbase_m = 90000.0\n",
            "fog.base_m",
        ),
        (
            "[fog]\nvisibility_m = 400.0\nheight_m = 0.0\n",
            "fog.height_m",
        ),
        (
            "[fog]\nvisibility_m = 400.0\nphase_g = 1.0\n",
            "fog.phase_g",
        ),
        (
            "[fog]\nvisibility_m = 400.0\nsingle_scattering_albedo = 1.2\n",
            "fog.single_scattering_albedo",
        ),
        (
            "[fog]\nvisibility_m = 400.0\nmarch_steps = 0\n",
            "fog.march_steps",
        ),
        (
            "[fog]\nvisibility_m = 400.0\nmethod = \"lut\"\n",
            "fog.method",
        ),
    ] {
        let error = Scene::parse(text, "bad.toml").unwrap_err().to_string();
        assert!(error.contains(field), "{text:?}: {error}");
    }
    // An atmosphere that already holds the most constituents has no room for the fog's.
    let full: String = (0..skylut::atmosphere::MAX_CONSTITUENTS)
        .map(|index| {
            format!(
                "[[atmosphere.constituents]]\nname = \"haze{index}\"\nscattering_per_m = [1e-6, 1e-6, 1e-6]\nprofile = {{ kind = \"exponential\", scale_height_m = 1000.0 }}\n"
            )
        })
        .collect();
    assert!(Scene::parse(&full, "full.toml").is_ok());
    let error = Scene::parse(
        &format!("[fog]\nvisibility_m = 3000.0\nheight_m = 1000.0\nmethod = \"tables\"\n{full}"),
        "full.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        error.contains("fog.method") && error.contains("light-pass"),
        "{error}"
    );
}

/// The light pass's fog on the GPU is its CPU twin (`FogMedium::light_pass` over the tables'
/// sky and aerial perspective) on every sky pixel of a frame across the horizon from inside a
/// valley fog, and the twin's transmittance along each ray is the reference's for the fog.
#[test]
fn the_light_pass_fog_is_its_cpu_twin_and_its_transmittance_the_reference() {
    let scene = scene(
        "[effects]\nterrain = false\n[render]\nwidth = 24\nheight = 16\ndither = false\n\
         [camera]\naltitude_m = 90.0\nview_zenith_deg = 88.0\nfov_deg = 60.0\n\
         [sun]\nzenith_deg = 84.0\nazimuth_deg = 30.0\n\
         [fog]\nvisibility_m = 500.0\nbase_m = 60.0\nheight_m = 80.0\n",
    );
    let Some(mut rig) = common::FrameRig::new(&scene) else {
        return;
    };
    let hdr = rig.hdr(&scene);
    let atmosphere = &scene.atmosphere;
    let data = LutData::read_back(&rig.context, &rig.baker, atmosphere).unwrap();
    let medium = FogMedium::of(&scene.fog).unwrap();
    let settings = FrameSettings::from_scene(&scene, None);
    let camera_m = settings.camera_km * 1000.0;
    let sun = settings.sun;
    let fog_atmosphere = fog_only(&medium);
    let (mut worst, mut worst_depth, mut sky_pixels, mut depth_rays) = (0.0f64, 0.0f64, 0, 0);
    for y in 0..settings.height {
        for x in 0..settings.width {
            let pixel = hdr[(x + settings.width * y) as usize];
            let view = settings.pixel_direction(x, y);
            let distance_m = if pixel[3] > 0.0 {
                m_from_km(pixel[3] as f64)
            } else {
                f64::INFINITY
            };
            let sample = medium.light_pass(&data, atmosphere, camera_m, view, sun, distance_m);
            // The transmittance against the reference's optical depth of the fog alone.
            let exact = reference_depth(&fog_atmosphere, camera_m, view, distance_m)
                .expect("a ray to the sky or to a surface point");
            if exact < 30.0 {
                let depth = -sample.transmittance.ln();
                worst_depth = worst_depth.max((depth - exact).abs() / exact);
                depth_rays += 1;
            }
            if pixel[3] > 0.0 {
                continue;
            }
            sky_pixels += 1;
            let (behind, _) = data.sky_radiance(camera_m, view, sun);
            let (air, air_transmittance) =
                data.radiance_to_point(atmosphere, camera_m, view, sun, sample.mean_distance_m);
            let expected = fog::over_fog(behind, &sample, air, air_transmittance);
            for channel in 0..3 {
                let error = (pixel[channel] as f64 - expected[channel]).abs() / expected[channel];
                worst = worst.max(error);
            }
        }
    }
    assert!(sky_pixels > 50, "{sky_pixels} sky pixels");
    assert!(
        depth_rays > 100,
        "{depth_rays} rays of optical depth below 30"
    );
    assert!(
        worst < 0.02,
        "the GPU's fog is {:.2} % from its twin",
        100.0 * worst
    );
    assert!(
        worst_depth < 0.01,
        "the march's optical depth is {:.2} % from the reference's",
        100.0 * worst_depth
    );
    println!(
        "GPU vs twin {:.3} %, optical depth vs reference {:.3} %",
        100.0 * worst,
        100.0 * worst_depth
    );
}

/// Fog frames stay finite and non-negative from the hard cameras (tests/HARD_CASES.md): in the
/// fog below its base, on the ground with the sun below the horizon, above the fog looking
/// down, from orbit, under the ground; in the light pass, in the tables, and in the light pass
/// under a cumulus layer.
#[test]
fn fog_frames_stay_finite_from_every_camera() {
    for text in [
        "[fog]\nvisibility_m = 200.0\nbase_m = 100.0\nheight_m = 60.0\n",
        "[fog]\nvisibility_m = 1500.0\nheight_m = 1200.0\nmethod = \"tables\"\n",
        // Clouds over the valley fog: the two composites, the farther first.
        "[fog]\nvisibility_m = 200.0\nbase_m = 100.0\nheight_m = 60.0\n[clouds]\ncoverage = 0.6\n",
    ] {
        let mut foggy = scene(&format!(
            "[effects]\nterrain = false\n[render]\nwidth = 24\nheight = 16\ndither = false\n\
             [camera]\nfov_deg = 90.0\n{text}"
        ));
        let Some(mut rig) = common::FrameRig::new(&foggy) else {
            return;
        };
        for (altitude_m, view_zenith_deg, sun_zenith_deg) in [
            (10.0, 89.0, 30.0),
            (10.0, 89.0, 95.0),
            (800.0, 100.0, 88.0),
            (400_000.0, 175.0, 60.0),
            (-50.0, 90.0, 80.0),
        ] {
            foggy.camera.altitude_m = altitude_m;
            foggy.camera.view_zenith_deg = view_zenith_deg;
            foggy.sun.zenith_deg = sun_zenith_deg;
            let hdr = rig.hdr(&foggy);
            assert_eq!(
                common::first_bad_pixel(&hdr),
                None,
                "{text}: camera at {altitude_m} m, view {view_zenith_deg}°, sun {sun_zenith_deg}°"
            );
        }
    }
}

/// Under a transparent sky over a black ground the light pass's fog is the fog's single
/// scattering alone (the irradiance table holds no sky, one octave): the march's
/// (1 − e^(−Δτ))·J steps with the Chapman column toward the sun against the reference's adaptive
/// quadrature of single scattering by the same constituent, from inside the valley fog and from
/// above it, up, along and across the horizon and down to the ground, toward the sun and away.
#[test]
fn the_light_pass_scatters_the_fog_once_as_the_reference_does() {
    let scene = scene(
        "[atmosphere]\nrayleigh_scale = 0.0\nmie_scale = 0.0\nozone_scale = 0.0\n\
         ground_albedo = [0.0, 0.0, 0.0]\n[effects]\nterrain = false\n\
         [sun]\nzenith_deg = 80.0\n\
         [fog]\nvisibility_m = 500.0\nbase_m = 60.0\nheight_m = 80.0\nmethod = \"light-pass\"\n\
         octaves = 1\n",
    );
    let Some(rig) = common::FrameRig::new(&scene) else {
        return;
    };
    let atmosphere = &scene.atmosphere;
    let data = LutData::read_back(&rig.context, &rig.baker, atmosphere).unwrap();
    let medium = FogMedium::of(&scene.fog).unwrap();
    let fog_atmosphere = fog_only(&medium);
    let sun = FrameSettings::from_scene(&scene, None).sun;
    let mut worst = 0.0f64;
    let mut rays = 0;
    // From a third of the dense part's top and from three times it; up, near, along and across
    // the horizon, down; toward the sun (azimuth 0), across and away.
    let top_m = medium.base_m + medium.scale_height_m;
    let directions = [top_m / 3.0, 3.0 * top_m]
        .into_iter()
        .flat_map(|altitude_m| {
            [70.0, 88.0, 90.0, 92.0, 100.0]
                .into_iter()
                .flat_map(move |zenith_deg: f64| {
                    [0.0, 90.0, 180.0].map(|azimuth_deg: f64| (altitude_m, zenith_deg, azimuth_deg))
                })
        });
    for (altitude_m, view_zenith_deg, view_azimuth_deg) in directions {
        let camera = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + altitude_m);
        let view = reference::geometry::direction_from_angles(
            view_zenith_deg.to_radians(),
            view_azimuth_deg.to_radians(),
        );
        let ground =
            reference::geometry::sphere_intersections(camera, view, atmosphere.bottom_radius_m)
                .filter(|(near, _)| *near > 0.0)
                .map(|(near, _)| near);
        let sample = medium.light_pass(
            &data,
            atmosphere,
            camera,
            view,
            sun,
            ground.unwrap_or(f64::INFINITY),
        );
        let exact =
            reference::single_scattering(&fog_atmosphere, camera, view, sun, Default::default())[0]
                .value;
        let error = (sample.radiance[0] - exact) / exact;
        println!(
            "{:>6.1} m, view {:>5.1}°, {:>5.1}° from the sun: {exact:.5e} reference, {:.5e} light pass ({:+.2} %)",
            altitude_m,
            view_zenith_deg,
            view_azimuth_deg,
            sample.radiance[0],
            100.0 * error
        );
        worst = worst.max(error.abs());
        rays += 1;
    }
    assert_eq!(rays, 30);
    assert!(
        worst < 0.02,
        "the light pass's single scattering is {:.2} % from the reference's",
        100.0 * worst
    );
}
