//! The converged f64 CPU reference: radiance and transmittance for any ray, without tables.
//! It is slow, and it is the truth the tables are measured against. It never reads a table.
//!
//! Geometry: the planet's centre is the origin; positions are in metres. A ray is a start
//! position and a unit direction.

pub mod quadrature;

use crate::atmosphere::Atmosphere;
use glam::DVec3;
pub use quadrature::Estimate;

/// Relative tolerance of every optical-depth integral.
pub const OPTICAL_DEPTH_RELATIVE_TOLERANCE: f64 = 1e-11;

/// Altitude (metres above the bottom radius) of a point at distance `radius_m` from the centre.
pub fn altitude_m(atmosphere: &Atmosphere, radius_m: f64) -> f64 {
    radius_m - atmosphere.bottom_radius_m
}

/// Optical depth (dimensionless) per channel along the segment from `start` (metres) to
/// `start + distance_m · direction`: `τ = ∫ Σ_i β_ext,i d_i(h(s)) ds`, by adaptive
/// Gauss–Kronrod quadrature with relative tolerance 1e-11, split where the segment crosses a
/// layer boundary and at its closest approach to the centre. Returns one estimate per channel.
pub fn optical_depth(atmosphere: &Atmosphere, start: DVec3, direction: DVec3, distance_m: f64) -> Vec<Estimate> {
    let channels = atmosphere.channel_count();
    let breakpoints = segment_breakpoints(atmosphere, start, direction, distance_m);
    (0..channels)
        .map(|channel| {
            quadrature::integrate(
                |s| {
                    let radius = (start + direction * s).length();
                    let altitude = altitude_m(atmosphere, radius);
                    atmosphere
                        .constituents
                        .iter()
                        .map(|constituent| {
                            (constituent.scattering_per_m[channel] + constituent.absorption_per_m[channel]) * constituent.profile.density_at(altitude)
                        })
                        .sum::<f64>()
                },
                0.0,
                distance_m,
                &breakpoints,
                OPTICAL_DEPTH_RELATIVE_TOLERANCE,
                1e-300,
                4096,
            )
        })
        .collect()
}

/// Distances along the segment where the integrand is not smooth: crossings of every layer
/// boundary of every profile, and the point closest to the centre.
fn segment_breakpoints(atmosphere: &Atmosphere, start: DVec3, direction: DVec3, distance_m: f64) -> Vec<f64> {
    let mut points = Vec::new();
    let along = start.dot(direction);
    let closest = -along;
    if closest > 0.0 && closest < distance_m {
        points.push(closest);
    }
    let start_radius_squared = start.length_squared();
    for constituent in &atmosphere.constituents {
        for boundary_altitude in constituent.profile.layer_boundaries_m() {
            let radius = atmosphere.bottom_radius_m + boundary_altitude;
            // |start + s·direction|² = radius² ⇒ s² + 2 along s + (|start|² − radius²) = 0.
            let discriminant = along * along - (start_radius_squared - radius * radius);
            if discriminant >= 0.0 {
                let root = discriminant.sqrt();
                for s in [-along - root, -along + root] {
                    if s > 0.0 && s < distance_m {
                        points.push(s);
                    }
                }
            }
        }
    }
    points
}

/// Optical depth per channel of the vertical column from altitude `from_m` to `to_m` (metres
/// above the ground).
pub fn vertical_optical_depth(atmosphere: &Atmosphere, from_m: f64, to_m: f64) -> Vec<Estimate> {
    let start = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + from_m);
    optical_depth(atmosphere, start, DVec3::Z, to_m - from_m)
}
