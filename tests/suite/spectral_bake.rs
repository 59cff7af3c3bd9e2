//! Spectral bakes: four channels a bake, any wavelengths.
#![cfg(feature = "bench")]

use crate::common;

use skylut::bake::Baker;
use skylut::bench::rays::BenchRay;
use skylut::bench::spectral::{shared_data_folder, Spectra};
use skylut::lut::LutData;

/// A channel's tables do not depend on the other channels of its bake: the RGB channels of a
/// four-channel bake equal the three-channel bake's, and its fourth channel (600 nm) equals the
/// first of a three-channel bake at 600 nm (the fourth once lost its single scattering).
#[test]
fn a_fourth_channel_changes_nothing_in_the_other_three() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let Some(folder) = shared_data_folder() else {
        eprintln!("skipped: the shared data folder with the spectra is absent");
        return;
    };
    let spectra = Spectra::load(&folder).unwrap();
    let settings = common::small_bake_settings();
    let three = spectra.earth_at(&[680.0, 550.0, 440.0]);
    let four = spectra.earth_at(&[680.0, 550.0, 440.0, 600.0]);
    let tables = |atmosphere: &skylut::atmosphere::Atmosphere| {
        let mut baker = Baker::new(&context).unwrap();
        baker.bake(&context, atmosphere, &settings).unwrap();
        LutData::read_back(&context, &baker, atmosphere).unwrap()
    };
    let orange = spectra.earth_at(&[600.0, 550.0, 440.0]);
    let (a, b, c) = (tables(&three), tables(&four), tables(&orange));
    let mut worst = 0.0f64;
    for (sun_zenith_deg, view_zenith_deg, view_azimuth_deg) in [
        (30.0, 60.0, 0.0),
        (85.0, 85.0, 0.0),
        (89.0, 88.0, 180.0),
        (60.0, 0.0, 0.0),
    ] {
        let ray = BenchRay {
            altitude_m: 0.0,
            view_zenith_deg,
            view_azimuth_deg,
            sun_zenith_deg,
        };
        let camera = ray.camera(&three);
        let (ra, _) = a.sky_radiance(camera, ray.view(), ray.sun());
        let (rb, _) = b.sky_radiance(camera, ray.view(), ray.sun());
        let (rc, _) = c.sky_radiance(camera, ray.view(), ray.sun());
        println!("{ray:?}: {ra:?} and {rc:?} against {rb:?}");
        for channel in 0..3 {
            worst = worst.max((ra[channel] - rb[channel]).abs() / ra[channel]);
        }
        worst = worst.max((rc[0] - rb[3]).abs() / rc[0]);
    }
    assert!(worst < 1e-5, "relative difference {worst:e}");
}
