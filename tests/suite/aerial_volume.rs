//! The aerial-perspective volume (`render.aerial_perspective = "volume"`,
//! shaders/common/aerial_volume.wgsl): its pass is its CPU twin, the frames it draws are the
//! per-pixel march's, it is made again only when the camera's altitude or the sun change, and a
//! camera in space goes back to the march.

use crate::common;

use skylut::lut::LutData;
use skylut::render::frame::{FrameSettings, FLAG_AERIAL_VOLUME};
use skylut::render::{GpuTables, RenderedFrame};
use skylut::scene::{AerialPerspectiveMethod, Scene};

/// The default scene's small tables (with the orders' density) and a renderer, no terrain.
struct Rig {
    rig: common::FrameRig,
    scene: Scene,
}

impl Rig {
    fn new() -> Option<Rig> {
        let scene = Scene::default_scene();
        Some(Rig {
            rig: common::FrameRig::new(&scene)?,
            scene,
        })
    }

    /// A 96 × 54 frame after `adjust`, drawn with `method`.
    fn frame(
        &mut self,
        method: AerialPerspectiveMethod,
        adjust: &dyn Fn(&mut Scene),
    ) -> RenderedFrame {
        let mut scene = self.scene.clone();
        scene.render.width = 96;
        scene.render.height = 54;
        scene.render.dither = false;
        scene.effects.terrain = false;
        scene.render.aerial_perspective = method;
        adjust(&mut scene);
        let settings = FrameSettings::from_scene(&scene, None);
        let (a, b) = skylut::gpu::uniforms::table_scattering(&scene.atmosphere);
        let tables = GpuTables::from_baker(&self.rig.baker).unwrap();
        self.rig
            .renderer
            .render_and_read(&self.rig.context, &tables, None, &settings, a, b)
            .unwrap()
    }

    fn made_volume(frame: &RenderedFrame) -> bool {
        frame
            .timings
            .iter()
            .any(|timing| timing.label == "render_aerial_volume")
    }
}

/// Cameras whose frames are mostly the ground sphere seen through the air: low and high, the
/// sun high and low, toward and away from it.
fn cameras() -> Vec<(&'static str, Box<dyn Fn(&mut Scene)>)> {
    vec![
        (
            "300 m, noon, down the valley",
            Box::new(|scene: &mut Scene| {
                scene.camera.altitude_m = 300.0;
                scene.camera.view_zenith_deg = 93.0;
                scene.sun.zenith_deg = 30.0;
                scene.camera.fov_deg = 60.0;
            }),
        ),
        (
            "1 km, sunrise, toward the sun",
            Box::new(|scene: &mut Scene| {
                scene.camera.altitude_m = 1_000.0;
                scene.camera.view_zenith_deg = 91.0;
                scene.camera.view_azimuth_deg = 0.0;
                scene.sun.zenith_deg = 87.0;
                scene.sun.azimuth_deg = 10.0;
                scene.camera.fov_deg = 50.0;
            }),
        ),
        (
            "1 km, sunset, away from the sun",
            Box::new(|scene: &mut Scene| {
                scene.camera.altitude_m = 1_000.0;
                scene.camera.view_zenith_deg = 92.0;
                scene.camera.view_azimuth_deg = 180.0;
                scene.sun.zenith_deg = 85.0;
                scene.camera.fov_deg = 70.0;
            }),
        ),
        (
            "20 km, looking down",
            Box::new(|scene: &mut Scene| {
                scene.camera.altitude_m = 20_000.0;
                scene.camera.view_zenith_deg = 120.0;
                scene.sun.zenith_deg = 60.0;
                scene.sun.azimuth_deg = 90.0;
                scene.camera.fov_deg = 90.0;
            }),
        ),
    ]
}

/// The volume's three textures, made by the GPU pass, against the CPU twin's texels
/// (`LutData::aerial_volume`) for two cameras: f32 sums of a hundred samples through the
/// sampler's filtering against f64 through exact weights. Each texel's difference is taken
/// relative to its column's largest value of that integral and channel, the scale the frame
/// interpolates over.
#[test]
fn the_volume_pass_is_its_cpu_twin() {
    let Some(mut rig) = Rig::new() else {
        return;
    };
    let data = LutData::read_back(&rig.rig.context, &rig.rig.baker, &rig.scene.atmosphere).unwrap();
    let [distances, _, _] = skylut::lut::aerial_volume::size();
    let cameras = cameras();
    for (name, adjust) in [&cameras[0], &cameras[2]] {
        let frame = rig.frame(AerialPerspectiveMethod::Volume, adjust.as_ref());
        assert!(Rig::made_volume(&frame), "{name}: {:?}", frame.timings);
        let gpu = rig
            .rig
            .renderer
            .read_aerial_volume(&rig.rig.context)
            .unwrap()
            .expect("a frame with the volume made it");
        let settings = &frame.settings;
        let cpu = data
            .aerial_volume(
                &rig.scene.atmosphere,
                skylut::units::m_from_km_vector(settings.camera_km),
                settings.sun,
            )
            .expect("the camera is inside the atmosphere");
        let mut worst = [0.0f64; 3];
        for (column, texels) in cpu.texels().chunks(distances as usize).enumerate() {
            for integral in 0..3 {
                for channel in 0..3 {
                    let scale = texels
                        .iter()
                        .map(|texel| texel[integral][channel].abs())
                        .fold(1e-12, f64::max);
                    for (slice, texel) in texels.iter().enumerate() {
                        let index = column * distances as usize + slice;
                        let difference =
                            (gpu[integral][index][channel] as f64 - texel[integral][channel]).abs();
                        worst[integral] = worst[integral].max(difference / scale);
                    }
                }
            }
        }
        println!("{name}: GPU volume against its CPU twin, worst of A, B, higher orders {worst:?}");
        assert!(worst.iter().all(|&value| value < 1e-3), "{name}: {worst:?}");
    }
}

/// Frames drawn from the volume are the frames the per-pixel march draws: over the pixels of the
/// ground, the relative difference of the radiance, with the surface's light in it (the volume
/// changes only the air's part), RMS and worst, for each camera. The march's own error against
/// the reference is 0.7 % RMS (docs/rendering.md); the volume's, on the same rays, the same.
#[test]
fn frames_from_the_volume_are_the_marched_frames() {
    let Some(mut rig) = Rig::new() else {
        return;
    };
    for (name, adjust) in cameras() {
        let marched = rig.frame(AerialPerspectiveMethod::March, adjust.as_ref());
        let from_volume = rig.frame(AerialPerspectiveMethod::Volume, adjust.as_ref());
        assert!(Rig::made_volume(&from_volume), "{name}");
        assert_eq!(
            from_volume.settings.flags & FLAG_AERIAL_VOLUME,
            FLAG_AERIAL_VOLUME
        );
        let (mut sum, mut count, mut worst) = (0.0f64, 0usize, 0.0f64);
        for (march, volume) in marched.hdr.iter().zip(&from_volume.hdr) {
            if march[3] <= 0.0 {
                continue;
            }
            assert_eq!(march[3], volume[3], "{name}: the same surface");
            for channel in 0..3 {
                let relative =
                    ((volume[channel] - march[channel]) / march[channel].max(1e-6)) as f64;
                sum += relative * relative;
                count += 1;
                worst = worst.max(relative.abs());
            }
        }
        let rms = (sum / count.max(1) as f64).sqrt();
        println!(
            "{name}: volume against the march over {} ground pixels: {:.3} % RMS, worst {:.3} %",
            count / 3,
            100.0 * rms,
            100.0 * worst
        );
        assert!(count > 3 * 500, "{name}: {} ground pixels", count / 3);
        assert!(
            rms < 0.01 && worst < 0.05,
            "{name}: RMS {rms:e}, worst {worst:e}"
        );
    }
}

/// The volume depends on the camera's altitude and the sun only: a frame that turns the camera
/// reuses it, one that climbs or moves the sun makes it again. A camera in space has no volume
/// (its rays start where they enter the atmosphere): its frame is the marched frame, exactly.
#[test]
fn the_volume_is_made_when_its_camera_or_sun_change_and_not_from_space() {
    let Some(mut rig) = Rig::new() else {
        return;
    };
    let volume = AerialPerspectiveMethod::Volume;
    let first = rig.frame(volume, &|scene| scene.camera.altitude_m = 500.0);
    assert!(Rig::made_volume(&first));
    let turned = rig.frame(volume, &|scene| {
        scene.camera.altitude_m = 500.0;
        scene.camera.view_azimuth_deg += 70.0;
        scene.camera.view_zenith_deg = 95.0;
    });
    assert!(!Rig::made_volume(&turned), "{:?}", turned.timings);
    let climbed = rig.frame(volume, &|scene| scene.camera.altitude_m = 900.0);
    assert!(Rig::made_volume(&climbed));
    let sun_moved = rig.frame(volume, &|scene| {
        scene.camera.altitude_m = 900.0;
        scene.sun.zenith_deg += 5.0;
    });
    assert!(Rig::made_volume(&sun_moved));
    let space = |scene: &mut Scene| {
        scene.camera.altitude_m = 4.0e6;
        scene.camera.view_zenith_deg = 160.0;
        scene.camera.fov_deg = 90.0;
    };
    let from_space = rig.frame(volume, &space);
    assert!(!Rig::made_volume(&from_space));
    let marched = rig.frame(AerialPerspectiveMethod::March, &space);
    assert!(
        from_space.hdr.iter().any(|pixel| pixel[3] > 0.0),
        "the planet is in view"
    );
    assert_eq!(from_space.hdr, marched.hdr);
}
