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
    for kind in [NoiseKind::Simplex, NoiseKind::Value] {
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
