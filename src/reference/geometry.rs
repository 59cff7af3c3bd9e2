//! Rays against the planet's spheres, in f64 and in metres, written to stay exact at grazing
//! angles and far from the planet (no discriminant or division is left unguarded).

use crate::atmosphere::Atmosphere;
use glam::DVec3;

/// The part of a ray inside the atmosphere: from `start_m` to `end_m` (distances along the
/// ray, metres), and whether it ends on the ground.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Where the ray enters the atmosphere (0 for a camera inside it), metres along the ray.
    pub start_m: f64,
    /// Where it leaves the atmosphere or meets the ground, metres along the ray.
    pub end_m: f64,
    /// Whether it ends on the ground.
    pub hits_ground: bool,
}

/// Distances along the ray `origin + t·direction` (unit direction) to the sphere of radius
/// `radius_m` about the centre, nearest first; `None` when the line misses it. Uses
/// `|o|² − R² = (|o| − R)(|o| + R)` and the stable root pair `q = −b ∓ √disc`, `t = c / q`, so
/// a point on the sphere gives exactly 0.
pub fn sphere_intersections(origin: DVec3, direction: DVec3, radius_m: f64) -> Option<(f64, f64)> {
    let b = origin.dot(direction);
    let origin_radius = origin.length();
    let c = (origin_radius - radius_m) * (origin_radius + radius_m);
    let discriminant = b * b - c;
    if discriminant < 0.0 {
        return None;
    }
    let root = discriminant.sqrt();
    let q = if b > 0.0 { -b - root } else { -b + root };
    if q == 0.0 {
        return Some((0.0, 0.0));
    }
    let (first, second) = (q, c / q);
    Some((first.min(second), first.max(second)))
}

/// Moves a position below the ground up onto it (the engine's documented clamp for a camera
/// under the ground); positions above are unchanged. The moved position's length is at least
/// the ground's radius: the scaling's rounding can leave it an ulp short, which it corrects.
pub fn clamp_above_ground(atmosphere: &Atmosphere, position: DVec3) -> DVec3 {
    let radius = position.length();
    let bottom = atmosphere.bottom_radius_m;
    if radius >= bottom {
        return position;
    }
    let mut moved = if radius > 0.0 {
        position * (bottom / radius)
    } else {
        DVec3::Z * bottom
    };
    while moved.length() < bottom {
        moved *= 1.0 + f64::EPSILON;
    }
    moved
}

/// The segment of the ray inside the atmosphere, or `None` when it never enters (a ray from
/// space that misses, or one leaving from the top). The origin must not be below the ground
/// (see [`clamp_above_ground`]).
pub fn atmosphere_segment(
    atmosphere: &Atmosphere,
    origin: DVec3,
    direction: DVec3,
) -> Option<Segment> {
    let (top_near, top_far) = sphere_intersections(origin, direction, atmosphere.top_radius_m)?;
    if top_far <= 0.0 {
        return None;
    }
    let start_m = top_near.max(0.0);
    let mut end_m = top_far;
    let mut hits_ground = false;
    if let Some((ground_near, ground_far)) =
        sphere_intersections(origin, direction, atmosphere.bottom_radius_m)
    {
        // The ground is hit when the ray goes into it: a forward intersection while moving
        // toward the centre (a ray starting on the ground and looking up has ground_near = 0
        // with an outward direction, and does not hit). An origin within rounding under the
        // ground (ground_near < 0 < ground_far) moving inward is in it already: it hits at 0,
        // instead of running on through the planet (tests/HARD_CASES.md, "Found").
        let moving_inward = origin.dot(direction) < 0.0;
        if moving_inward && ground_far > 0.0 && ground_near.max(0.0) < end_m {
            end_m = ground_near.max(0.0);
            hits_ground = true;
        }
    }
    if end_m <= start_m && !hits_ground {
        return None;
    }
    Some(Segment {
        start_m,
        end_m: end_m.max(start_m),
        hits_ground,
    })
}

/// Whether the sun (a direction) is below the planet's geometric horizon at `position`: the ray
/// toward it hits the ground.
pub fn sun_hidden_by_planet(
    atmosphere: &Atmosphere,
    position: DVec3,
    sun_direction: DVec3,
) -> bool {
    if position.dot(sun_direction) >= 0.0 {
        return false;
    }
    match sphere_intersections(position, sun_direction, atmosphere.bottom_radius_m) {
        Some((near, _)) => near >= 0.0,
        None => false,
    }
}

/// The unit direction of zenith angle `zenith_rad` and azimuth `azimuth_rad` in the local frame
/// of a point on the +z axis (x toward azimuth 0, y toward azimuth 90°).
pub fn direction_from_angles(zenith_rad: f64, azimuth_rad: f64) -> DVec3 {
    DVec3::new(
        zenith_rad.sin() * azimuth_rad.cos(),
        zenith_rad.sin() * azimuth_rad.sin(),
        zenith_rad.cos(),
    )
}
