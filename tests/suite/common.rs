//! Helpers shared by the integration tests.

use skylut::gpu::GpuContext;

/// The GPU context, or None (with a message) where no adapter exists; under CI=true a missing
/// adapter fails the test instead, so a missing driver is never mistaken for a pass.
#[allow(dead_code)]
pub fn gpu_context() -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(context) => Some(context),
        Err(error) if std::env::var("CI").as_deref() != Ok("true") => {
            eprintln!("skipping GPU test: {error}");
            None
        }
        Err(error) => panic!("CI=true and no GPU adapter: {error}"),
    }
}

use skylut::atmosphere::{earth, Atmosphere, DensityProfile, PhaseFunction};

/// Vertical optical depth of `atmosphere` from the ground to the top at 550 nm (channel 1).
#[allow(dead_code)]
pub fn zenith_optical_depth(atmosphere: &Atmosphere) -> f64 {
    skylut::reference::vertical_optical_depth(atmosphere, 0.0, atmosphere.thickness_m())[1].value
}

/// `atmosphere` with every coefficient scaled by one factor so that its zenith optical depth at
/// 550 nm is `target`.
#[allow(dead_code)]
pub fn with_zenith_optical_depth(mut atmosphere: Atmosphere, target: f64) -> Atmosphere {
    let scale = target / zenith_optical_depth(&atmosphere);
    for constituent in &mut atmosphere.constituents {
        constituent
            .scattering_per_m
            .iter_mut()
            .chain(constituent.absorption_per_m.iter_mut())
            .for_each(|value| *value *= scale);
    }
    atmosphere
}

/// The extreme atmospheres of tests/HARD_CASES.md, each named: Earth with one thing pushed to
/// its limit (g at ±0.999, no Mie, no Rayleigh, nothing at all, zenith τ of 10 and 50, scale
/// heights of 10 m and 10⁴ km), and planets of 1 km and 10⁹ m radius and a top 1 m above the
/// ground.
#[allow(dead_code)]
pub fn extreme_atmospheres() -> Vec<(&'static str, Atmosphere)> {
    let earth_depth = zenith_optical_depth(&earth());
    let mut cases: Vec<(&'static str, Atmosphere)> = Vec::new();
    let mut forward = earth();
    forward.constituents[1].phase = PhaseFunction::CornetteShanks { g: 0.999 };
    cases.push(("mie g = +0.999 (Cornette-Shanks)", forward));
    let mut backward = earth();
    backward.constituents[1].phase = PhaseFunction::HenyeyGreenstein { g: -0.999 };
    cases.push(("mie g = -0.999 (Henyey-Greenstein)", backward));
    let zeroed = |names: &[&str]| {
        let mut atmosphere = earth();
        for constituent in atmosphere
            .constituents
            .iter_mut()
            .filter(|constituent| names.contains(&constituent.name.as_str()))
        {
            constituent
                .scattering_per_m
                .iter_mut()
                .chain(constituent.absorption_per_m.iter_mut())
                .for_each(|value| *value = 0.0);
        }
        atmosphere
    };
    cases.push(("zero mie", zeroed(&["mie"])));
    cases.push(("zero rayleigh", zeroed(&["rayleigh"])));
    cases.push(("zero everything", zeroed(&["rayleigh", "mie", "ozone"])));
    cases.push((
        "no constituents (vacuum)",
        Atmosphere {
            constituents: Vec::new(),
            ..earth()
        },
    ));
    cases.push((
        "zenith optical depth 10",
        with_zenith_optical_depth(earth(), 10.0),
    ));
    cases.push((
        "zenith optical depth 50",
        with_zenith_optical_depth(earth(), 50.0),
    ));
    let with_scale_height = |scale_height_m: f64| {
        let mut atmosphere = earth();
        for constituent in atmosphere
            .constituents
            .iter_mut()
            .filter(|constituent| constituent.name != "ozone")
        {
            constituent.profile = DensityProfile::exponential(scale_height_m);
        }
        with_zenith_optical_depth(atmosphere, earth_depth)
    };
    cases.push(("scale heights 10 m", with_scale_height(10.0)));
    cases.push(("scale heights 10^4 km", with_scale_height(1.0e7)));
    let mut small = earth();
    small.bottom_radius_m = 1_000.0;
    small.top_radius_m = 1_100.0;
    for (constituent, scale_height_m) in small.constituents.iter_mut().zip([13.3, 2.0, 0.0]) {
        constituent.profile = if scale_height_m > 0.0 {
            DensityProfile::exponential(scale_height_m)
        } else {
            DensityProfile::tent(42.0, 25.0)
        };
    }
    cases.push((
        "planet of 1 km radius",
        with_zenith_optical_depth(small, earth_depth),
    ));
    cases.push((
        "planet of 10^9 m radius",
        Atmosphere {
            bottom_radius_m: 1.0e9,
            top_radius_m: 1.0e9 + 60_000.0,
            ..earth()
        },
    ));
    cases.push((
        "top 1 m above the ground",
        Atmosphere {
            top_radius_m: earth().bottom_radius_m + 1.0,
            ..earth()
        },
    ));
    cases
}

/// Whether the slowest full-size checks run: `tools/test.sh --full` sets SKYLUT_FULL_TESTS=1.
/// Without it a check of this kind runs a smaller version of itself, and says so.
#[allow(dead_code)]
pub fn full_tests() -> bool {
    std::env::var_os("SKYLUT_FULL_TESTS").is_some()
}

/// A reduced bake that runs in seconds on a software adapter.
#[allow(dead_code)]
pub fn small_bake_settings() -> skylut::bake::BakeSettings {
    skylut::bake::BakeSettings {
        transmittance_size: [128, 32],
        irradiance_size: [32, 8],
        scattering_size: [8, 16, 64, 16],
        transmittance_samples: 500,
        scattering_samples: 40,
        density_directions: 8,
        scattering_orders: 4,
        orders_tolerance: None,
        mie_in_alpha: false,
        max_sun_zenith_deg: 102.0,
        // Ψ too: the tests of the transfer table and of the bake graph read it.
        multiple_scattering_transfer: true,
        // The orders' density too, as a scene with aerial perspective bakes it.
        multiple_density: true,
        transfer_size: [32, 32],
        geometric_tail: false,
        transmittance_precision: skylut::scene::Precision::F32,
        scattering_precision: skylut::scene::Precision::F32,
        mu_warp: 0.0,
    }
}

/// A path inside the repository.
#[allow(dead_code)]
pub fn repository(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// An empty scratch folder path for test file `test` (the folder itself is not created).
#[allow(dead_code)]
pub fn scratch(test: &str, name: &str) -> std::path::PathBuf {
    let folder = std::env::temp_dir().join(format!("skylut-{test}-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    folder
}

/// A copy of the table set in the repository folder `set` at `folder`.
#[allow(dead_code)]
pub fn copy_of_set(set: &str, folder: std::path::PathBuf) -> std::path::PathBuf {
    std::fs::create_dir_all(&folder).unwrap();
    for entry in std::fs::read_dir(repository(set)).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, folder.join(path.file_name().unwrap())).unwrap();
    }
    folder
}

/// The message of an import that must fail.
#[allow(dead_code)]
pub fn import_error(folder: &std::path::Path) -> String {
    match skylut::lut::files::import(folder) {
        Ok(_) => panic!("{} should have been refused", folder.display()),
        Err(error) => format!("{error:#}"),
    }
}

/// Points `scene`'s camera for a hard-camera frame: altitude, view zenith, a 120° field of view,
/// the sun's zenith, shadows, light shafts and limb darkening on.
#[allow(dead_code)]
pub fn aim_hard_camera(
    scene: &mut skylut::scene::Scene,
    altitude_m: f64,
    view_zenith_deg: f64,
    sun_zenith_deg: f64,
) {
    scene.camera.altitude_m = altitude_m;
    scene.camera.view_zenith_deg = view_zenith_deg;
    scene.camera.fov_deg = 120.0;
    scene.sun.zenith_deg = sun_zenith_deg;
    scene.effects.shadows = true;
    scene.effects.light_shafts = true;
    scene.effects.limb_darkening = true;
}

/// One channel of a frame written by `render --out FILE.exr` (or a viewer screenshot), row by
/// row, with the frame's width; panics naming the file or the channel when either is missing.
#[allow(dead_code)]
pub fn frame_exr_channel(path: &std::path::Path, channel: &str) -> (usize, Vec<f32>) {
    let image = exr::prelude::read_first_flat_layer_from_file(path)
        .unwrap_or_else(|error| panic!("{}: not an EXR: {error}", path.display()));
    let layer = &image.layer_data;
    let found = layer
        .channel_data
        .list
        .iter()
        .find(|candidate| candidate.name == *channel)
        .unwrap_or_else(|| panic!("{}: no channel {channel}", path.display()));
    let samples = found.sample_data.values_as_f32().collect();
    (layer.size.width(), samples)
}

/// An 8-bit picture read from a PNG, widened to RGBA (grey and RGB files alike), for the tests
/// that look at pixels.
#[allow(dead_code)]
#[derive(Clone, Debug, PartialEq)]
pub struct Picture {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

#[allow(dead_code)]
impl Picture {
    pub fn open(path: impl AsRef<std::path::Path>) -> anyhow::Result<Picture> {
        let path = path.as_ref();
        let bytes = std::fs::read(path)
            .map_err(|error| anyhow::anyhow!("cannot read {}: {error}", path.display()))?;
        Picture::from_png(&bytes)
    }

    pub fn from_png(bytes: &[u8]) -> anyhow::Result<Picture> {
        let (width, height, rgba) = skylut::files::read_rgba8(bytes)?;
        Ok(Picture {
            width,
            height,
            rgba,
        })
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    pub fn dimensions(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// RGBA of pixel (x, y), y from the top.
    pub fn get_pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let at = 4 * (x as usize + self.width as usize * y as usize);
        self.rgba[at..at + 4].try_into().unwrap()
    }

    pub fn pixels(&self) -> impl Iterator<Item = [u8; 4]> + '_ {
        self.rgba.chunks(4).map(|p| [p[0], p[1], p[2], p[3]])
    }

    /// Every pixel's RGBA, rows from the top.
    pub fn as_raw(&self) -> &[u8] {
        &self.rgba
    }
}

/// The reference-answer cache that the tiny sweep (`bench.rs`) and `bench --quick`
/// (`cli.rs`) share: both judge the default scene over the quick ray set at accuracy 0 (and
/// the same aerial and 40-wavelength rays). It starts as a copy of `tests/fixtures/
/// reference-cache/` (those three sets, made by `tools/bless-reference-cache.sh`; about a minute
/// of the f64 reference on two cores, most of it the 40 wavelengths), so neither test computes
/// them: the bench is what they test, and `bench::the_committed_reference_answers_are_the_
/// references_answers` holds the fixture to the reference as it is today. A set the fixture
/// lacks (the scene or the rays changed) is computed by the first test and read by the other,
/// which waits on the guard meanwhile.
#[allow(dead_code)]
pub fn shared_reference_cache() -> (std::sync::MutexGuard<'static, ()>, std::path::PathBuf) {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let guard = LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let folder =
        std::env::temp_dir().join(format!("skylut-reference-cache-{}", std::process::id()));
    if !folder.exists() {
        let fixture = repository("tests/fixtures/reference-cache");
        std::fs::create_dir_all(&folder).unwrap();
        for entry in std::fs::read_dir(fixture).unwrap() {
            let path = entry.unwrap().path();
            std::fs::copy(&path, folder.join(path.file_name().unwrap())).unwrap();
        }
    }
    (guard, folder)
}

// ---------------------------------------------------------------------------------------------
// Random atmospheres, for the property tests (hard_cases.rs) and the random scenes
// (random_scenes.rs).

use proptest::prelude::*;
use skylut::atmosphere::Constituent;

/// Uniform in `low..high`, or one time in four exactly one of its two ends: the corners of the
/// accepted ranges are where the numerics break, so they are drawn far more often than a
/// uniform draw would.
#[allow(dead_code)]
pub fn corner_weighted(low: f64, high: f64) -> impl Strategy<Value = f64> {
    prop_oneof![3 => low..high, 1 => prop::sample::select(vec![low, high])]
}

/// A random constituent over an atmosphere `thickness_m` thick: zenith optical depth log-uniform
/// in [10⁻⁶, 50] (or exactly 0), any profile kind with scale heights from 10 m to 10⁴ km, any
/// phase function with |g| up to 0.999, single-scattering albedo in [0, 1]; each range's ends
/// weighted ([`corner_weighted`]).
#[allow(dead_code)]
pub fn constituent_strategy(thickness_m: f64) -> impl Strategy<Value = Constituent> {
    (
        prop_oneof![1 => Just(0.0), 9 => corner_weighted(-6.0, 1.7).prop_map(|exponent| 10f64.powf(exponent))],
        corner_weighted(0.0, 1.0),
        prop_oneof![
            corner_weighted(1.0, 7.0).prop_map(|exponent| DensityProfile::exponential(10f64.powf(exponent))),
            Just(DensityProfile::constant()),
            (corner_weighted(0.0, 1.0), corner_weighted(0.01, 0.5)).prop_map(move |(centre, half_width)| DensityProfile::tent(
                centre * thickness_m,
                half_width * thickness_m
            )),
        ],
        prop_oneof![
            Just(PhaseFunction::Rayleigh),
            Just(PhaseFunction::Isotropic),
            corner_weighted(-0.999, 0.999).prop_map(|g| PhaseFunction::HenyeyGreenstein { g }),
            corner_weighted(-0.999, 0.999).prop_map(|g| PhaseFunction::CornetteShanks { g }),
        ],
        (corner_weighted(0.5, 2.0), corner_weighted(0.5, 2.0)),
    )
        .prop_map(move |(depth, albedo, profile, phase, (red, blue))| {
            let column_m = skylut::reference::vertical_optical_depth(
                &Atmosphere {
                    bottom_radius_m: 6.36e6,
                    top_radius_m: 6.36e6 + thickness_m,
                    constituents: vec![Constituent {
                        name: "probe".into(),
                        scattering_per_m: vec![1.0; 3],
                        absorption_per_m: vec![0.0; 3],
                        profile: profile.clone(),
                        phase: PhaseFunction::Isotropic,
                    }],
                    ..earth()
                },
                0.0,
                thickness_m,
            )[0]
            .value;
            let extinction = if column_m > 0.0 {
                depth / column_m
            } else {
                0.0
            };
            let spectrum = [red, 1.0, blue];
            Constituent {
                name: "random".into(),
                scattering_per_m: spectrum
                    .iter()
                    .map(|factor| extinction * albedo * factor)
                    .collect(),
                absorption_per_m: spectrum
                    .iter()
                    .map(|factor| extinction * (1.0 - albedo) * factor)
                    .collect(),
                profile,
                phase,
            }
        })
}

/// A random atmosphere: planet radius log-uniform in [1 km, 10⁹ m], thickness log-uniform in
/// [1 m, 10⁶ m] (at most the radius), up to three constituents, ground albedo in [0, 1]; each
/// range's ends weighted ([`corner_weighted`]).
#[allow(dead_code)]
pub fn atmosphere_strategy() -> impl Strategy<Value = Atmosphere> {
    (corner_weighted(3.0, 9.0), corner_weighted(0.0, 6.0)).prop_flat_map(
        |(radius_exponent, thickness_exponent)| {
            let bottom_radius_m = 10f64.powf(radius_exponent);
            let thickness_m = 10f64.powf(thickness_exponent).min(bottom_radius_m);
            (
                prop::collection::vec(constituent_strategy(thickness_m), 0..=3),
                prop::collection::vec(corner_weighted(0.0, 1.0), 3),
            )
                .prop_map(move |(constituents, ground_albedo)| Atmosphere {
                    bottom_radius_m,
                    top_radius_m: bottom_radius_m + thickness_m,
                    constituents,
                    ground_albedo,
                    ..earth()
                })
        },
    )
}

/// What the frame tests over many atmospheres share: a baker, a renderer, the default scene
/// and its terrain made once at `heightmap_size` texels a side.
#[allow(dead_code)]
pub fn frame_rig(
    context: &GpuContext,
    heightmap_size: u32,
) -> (
    skylut::bake::Baker,
    skylut::render::Renderer,
    skylut::terrain::TerrainSurface,
    skylut::scene::Scene,
) {
    let baker = skylut::bake::Baker::new(context).unwrap();
    let renderer = skylut::render::Renderer::new(context).unwrap();
    let base = skylut::scene::Scene::default_scene();
    let (surface, _) = skylut::terrain::TerrainGenerator::new(context)
        .unwrap()
        .generate(
            context,
            skylut::terrain::TerrainParamsGpu::new(&base.terrain, 0.0, heightmap_size),
            None,
        )
        .unwrap();
    (baker, renderer, surface, base)
}

/// The first HDR pixel with a NaN, infinite or negative channel, and its value.
#[allow(dead_code)]
pub fn first_bad_pixel(hdr: &[[f32; 4]]) -> Option<(usize, [f32; 4])> {
    hdr.iter()
        .position(|pixel| pixel.iter().any(|value| !value.is_finite() || *value < 0.0))
        .map(|index| (index, hdr[index]))
}

/// Tables baked once (the small settings, no Ψ) for a scene's atmosphere, and a renderer drawing
/// its frames without terrain; None without an adapter.
#[allow(dead_code)]
pub struct FrameRig {
    pub context: GpuContext,
    pub baker: skylut::bake::Baker,
    pub renderer: skylut::render::Renderer,
}

#[allow(dead_code)]
impl FrameRig {
    pub fn new(scene: &skylut::scene::Scene) -> Option<FrameRig> {
        let context = gpu_context()?;
        let mut baker = skylut::bake::Baker::new(&context).unwrap();
        let settings = skylut::bake::BakeSettings {
            multiple_scattering_transfer: false,
            ..small_bake_settings()
        };
        baker.bake(&context, &scene.atmosphere, &settings).unwrap();
        let renderer = skylut::render::Renderer::new(&context).unwrap();
        Some(FrameRig {
            context,
            baker,
            renderer,
        })
    }

    /// The HDR pixels of the scene's frame drawn from the rig's tables.
    pub fn hdr(&mut self, scene: &skylut::scene::Scene) -> Vec<[f32; 4]> {
        let settings = skylut::render::frame::FrameSettings::from_scene(scene, None);
        let (a, b) = skylut::gpu::uniforms::table_scattering(&scene.atmosphere);
        let tables = skylut::render::GpuTables::from_baker(&self.baker).unwrap();
        self.renderer
            .render_and_read(&self.context, &tables, None, &settings, a, b)
            .unwrap()
            .hdr
    }
}
