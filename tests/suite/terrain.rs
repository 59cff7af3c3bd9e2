//! The terrain: the GPU heightmap matches the CPU noise, the normals are unit vectors that
//! match finite differences of the heightmap, and the noise behaves as fractal noise should.

use crate::common;

use skylut::scene::{NoiseKind, Scene};
use skylut::terrain::{self, noise, TerrainGenerator, TerrainParamsGpu};

fn params(noise_kind: NoiseKind, size: u32) -> TerrainParamsGpu {
    let mut scene = Scene::default_scene();
    scene.terrain.noise = noise_kind;
    TerrainParamsGpu::new(&scene.terrain, 0.0, size)
}

#[test]
fn gpu_heightmap_and_normals_match_the_cpu_twin() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let generator = TerrainGenerator::new(&context).expect("terrain pipelines");
    for kind in [
        NoiseKind::Simplex,
        NoiseKind::Value,
        NoiseKind::Ridged,
        NoiseKind::Warped,
    ] {
        let params = params(
            kind,
            if kind == NoiseKind::Simplex {
                1024
            } else {
                256
            },
        );
        let (surface, _) = generator
            .generate(&context, params, None)
            .expect("generate");
        let gpu_heights = surface.read_heights(&context).unwrap();
        let cpu_heights = terrain::cpu_heightmap(&params);
        let worst = gpu_heights
            .iter()
            .zip(&cpu_heights)
            .map(|(gpu, cpu)| ((gpu - cpu) / params.amplitude_km).abs())
            .fold(0.0f32, f32::max);
        assert!(
            worst < 1e-4,
            "{kind:?}: GPU heightmap differs from the CPU noise by {worst} of the amplitude"
        );
        // Every quadrant has relief (the map is not flat anywhere but the faded edge).
        let size = params.heightmap_size as usize;
        for (qx, qy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let quadrant: Vec<f32> = (0..size * size)
                .filter(|index| {
                    (index % size) / (size / 2) == qx && (index / size) / (size / 2) == qy
                })
                .map(|index| gpu_heights[index])
                .collect();
            let (low, high) = quadrant
                .iter()
                .fold((f32::MAX, f32::MIN), |(low, high), &h| {
                    (low.min(h), high.max(h))
                });
            assert!(
                high - low > 0.3 * params.amplitude_km,
                "{kind:?}: quadrant ({qx}, {qy}) spans only {low}..{high} km"
            );
        }
        let gpu_surface = surface.read_surface(&context).unwrap();
        let cpu_surface = terrain::cpu_surface(&params, &gpu_heights);
        for (index, (gpu, cpu)) in gpu_surface.iter().zip(&cpu_surface).enumerate() {
            let length = (gpu[0] * gpu[0] + gpu[1] * gpu[1] + gpu[2] * gpu[2]).sqrt();
            assert!(
                (length - 1.0).abs() < 1e-5,
                "normal {index} has length {length}"
            );
            assert!(
                (0..3).all(|axis| (gpu[axis] - cpu[axis]).abs() < 1e-4),
                "normal {index}: GPU {gpu:?}, CPU {cpu:?}"
            );
            assert_eq!(gpu[3], gpu_heights[index]);
        }
        // The normal is perpendicular to the surface: against an independent finite difference
        // of the exact noise (not the heightmap) at an interior texel, within the step's error.
        let (x, y) = (100u32, 77u32);
        let spacing = params.spacing_km();
        let at = |i: u32, j: u32| {
            noise::terrain_height_km(noise::heightmap_texel_position([i, j], &params), &params)
        };
        let slope_x = (at(x + 1, y) - at(x - 1, y)) / (2.0 * spacing);
        let slope_y = (at(x, y + 1) - at(x, y - 1)) / (2.0 * spacing);
        let normal = gpu_surface[(x + params.heightmap_size * y) as usize];
        assert!(
            (normal[0] / normal[2] + slope_x).abs() < 1e-3
                && (normal[1] / normal[2] + slope_y).abs() < 1e-3,
            "normal {normal:?} against slopes ({slope_x}, {slope_y})"
        );
    }
}

#[test]
fn noise_is_bounded_seeded_and_continuous() {
    for (name, function) in [
        ("simplex", noise::simplex_noise as fn([f32; 2], u32) -> f32),
        ("value", noise::value_noise),
    ] {
        let mut low = f32::MAX;
        let mut high = f32::MIN;
        for index in 0..20000 {
            let p = [
                (index % 200) as f32 * 0.173 - 17.0,
                (index / 200) as f32 * 0.191 - 9.0,
            ];
            let value = function(p, 7);
            low = low.min(value);
            high = high.max(value);
            // Continuity: a step of 1e-3 changes the value by little.
            let nearby = function([p[0] + 1e-3, p[1]], 7);
            assert!(
                (nearby - value).abs() < 0.05,
                "{name} jumps at {p:?}: {value} → {nearby}"
            );
        }
        assert!(
            low >= -1.0001 && high <= 1.0001,
            "{name} leaves [−1, 1]: {low}..{high}"
        );
        assert!(high - low > 1.2, "{name} spans only {low}..{high}");
        assert_ne!(
            function([3.3, 4.4], 1),
            function([3.3, 4.4], 2),
            "{name}: the seed changes the field"
        );
    }
    // Outside the extent the terrain is flat; at the centre it is not zero.
    let params = params(NoiseKind::Simplex, 64);
    assert_eq!(
        noise::terrain_height_km([params.extent_km, 0.0], &params),
        0.0
    );
    assert!(noise::terrain_height_km([0.0, 0.0], &params) > 0.0);
    // The animation slides the field: height at x with offset equals height at x + offset.
    let mut scene = Scene::default_scene();
    scene.terrain.animation_speed = 0.5;
    let moved = TerrainParamsGpu::new(&scene.terrain, 2.0, 64);
    let slide = moved.noise_offset_km[0];
    assert!((slide - 2.0 * 0.5 / scene.terrain.frequency_per_km as f32).abs() < 1e-4);
    let still = TerrainParamsGpu {
        noise_offset_km: [0.0, 0.0],
        ..moved
    };
    assert!(
        (noise::terrain_height_km([1.0, 2.0], &moved)
            - noise::terrain_height_km([1.0 + slide, 2.0], &still))
        .abs()
            < 1e-5
    );
}

#[test]
fn a_16_bit_greyscale_png_is_read_at_its_full_depth() {
    // Two levels one 16-bit step apart, which 8 bits would merge, and the extremes.
    let levels: [u16; 4] = [0, 30_000, 30_001, u16::MAX];
    let image =
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(2, 2, levels.to_vec()).unwrap();
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.write_to(&mut bytes, image::ImageFormat::Png).unwrap();
    let (width, height, values) = skylut::files::read_luminance(bytes.get_ref()).unwrap();
    assert_eq!((width, height), (2, 2));
    let expected: Vec<f32> = levels
        .iter()
        .map(|&level| f32::from(level) / 65535.0)
        .collect();
    assert_eq!(values, expected);
    assert!(values[2] > values[1]);
    // The frames the project writes read back as the pixels written.
    let pixels: Vec<u8> = (0..2 * 3 * 4).map(|index| (index * 10) as u8).collect();
    let png = skylut::files::png_bytes(2, 3, skylut::files::PngChannels::Rgba, &pixels).unwrap();
    assert_eq!(
        skylut::files::read_rgba8(&png).unwrap(),
        (2, 3, pixels.clone())
    );
    assert!(skylut::files::read_luminance(b"not an image").is_err());
}

/// The four noise kinds on the CPU: every height within [0, Σ amplitudes] (the march's bound,
/// `max_height_km`), the ridged kind included; the warped kind is the simplex sum sampled at
/// `warped_point_km` (away from the faded edge); the kinds differ from one another; and the
/// shader's kind codes are the CPU twin's.
#[test]
fn the_noise_kinds_stay_in_bounds_and_are_what_they_say() {
    let kinds = [
        NoiseKind::Simplex,
        NoiseKind::Value,
        NoiseKind::Ridged,
        NoiseKind::Warped,
    ];
    let size = 128;
    let mut maps = Vec::new();
    for kind in kinds {
        let params = params(kind, size);
        let heights = terrain::cpu_heightmap(&params);
        let (low, high) = heights
            .iter()
            .fold((f32::MAX, f32::MIN), |(low, high), &h| {
                (low.min(h), high.max(h))
            });
        assert!(
            low >= 0.0 && high <= params.max_height_km * (1.0 + 1e-6),
            "{kind:?}: heights {low}..{high} km, bound {}",
            params.max_height_km
        );
        assert!(
            high > 0.3 * params.max_height_km,
            "{kind:?}: flat ({high} km)"
        );
        maps.push(heights);
    }
    for a in 0..kinds.len() {
        for b in a + 1..kinds.len() {
            let mean_difference = maps[a]
                .iter()
                .zip(&maps[b])
                .map(|(x, y)| (x - y).abs())
                .sum::<f32>()
                / maps[a].len() as f32;
            assert!(
                mean_difference > 0.02 * params(kinds[a], size).amplitude_km,
                "{:?} and {:?} differ by {mean_difference} km on average",
                kinds[a],
                kinds[b]
            );
        }
    }
    let warped = params(NoiseKind::Warped, size);
    let simplex = params(NoiseKind::Simplex, size);
    for point in [[1.0f32, 2.0], [-7.5, 3.25], [12.0, -9.0]] {
        let moved = noise::warped_point_km(point, &warped);
        assert!(
            (moved[0] - point[0]).hypot(moved[1] - point[1])
                <= 1.5 * noise::TERRAIN_WARP_WAVELENGTHS / warped.frequency_per_km,
            "{point:?} moved to {moved:?}"
        );
        assert_eq!(
            noise::terrain_height_km(point, &warped),
            noise::terrain_height_km(moved, &simplex),
            "{point:?}"
        );
    }
    let module = skylut::gpu::shader::compose("common/terrain.wgsl")
        .unwrap()
        .validate()
        .unwrap();
    for (name, code) in [
        ("NOISE_SIMPLEX", noise::NOISE_SIMPLEX),
        ("NOISE_VALUE", noise::NOISE_VALUE),
        ("NOISE_RIDGED", noise::NOISE_RIDGED),
        ("NOISE_WARPED", noise::NOISE_WARPED),
    ] {
        let (_, constant) = module
            .constants
            .iter()
            .find(|(_, constant)| constant.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("the shader has no {name}"));
        assert!(
            matches!(
                module.global_expressions[constant.init],
                naga::Expression::Literal(naga::Literal::U32(value)) if value == code
            ),
            "{name}: the shader's code is not the CPU twin's {code}"
        );
    }
    let warp = skylut::gpu::shader::f32_constant("common/terrain.wgsl", "TERRAIN_WARP_WAVELENGTHS")
        .unwrap();
    assert_eq!(warp, noise::TERRAIN_WARP_WAVELENGTHS);
}
