//! The sky's colour from an exported table set, on the CPU: no GPU, no device.
//!
//!   cargo run --release --example sky_colour -- [FOLDER]
//!
//! Reads the set (by default `out/example-tables`, which `examples/bake_tables.rs` writes) and
//! prints, for a camera 2 m above the ground and the sun at a few elevations, the sky radiance
//! at the zenith, toward the sun 10° up and away from it, in the set's irradiance unit per
//! steradian, one line each: a tab-separated table a script can read.

use glam::DVec3;
use skylut::lut::files::import;

fn main() -> anyhow::Result<()> {
    let folder = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "out/example-tables".into());
    let set = import(std::path::Path::new(&folder))?;
    let tables = &set.data;
    let camera = DVec3::Z * (tables.mapping.bottom_radius_km * 1000.0 + 2.0);
    // Unit direction at `elevation` degrees above the horizon, `azimuth` degrees from the sun.
    let direction = |elevation: f64, azimuth: f64| {
        let (elevation, azimuth) = (elevation.to_radians(), azimuth.to_radians());
        DVec3::new(
            elevation.cos() * azimuth.cos(),
            elevation.cos() * azimuth.sin(),
            elevation.sin(),
        )
    };
    println!("sun_elevation_deg\tview\tred\tgreen\tblue");
    for sun_elevation in [60.0, 20.0, 5.0, 0.0, -4.0] {
        let sun = direction(sun_elevation, 0.0);
        for (name, view) in [
            ("zenith", direction(90.0, 0.0)),
            ("toward_sun", direction(10.0, 0.0)),
            ("away_from_sun", direction(10.0, 180.0)),
        ] {
            let (radiance, _transmittance) = tables.sky_radiance(camera, view, sun);
            println!(
                "{sun_elevation}\t{name}\t{:.6e}\t{:.6e}\t{:.6e}",
                radiance[0], radiance[1], radiance[2]
            );
        }
    }
    Ok(())
}
