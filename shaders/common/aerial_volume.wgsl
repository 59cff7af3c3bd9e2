// The aerial-perspective volume: the march of sky_from_tables.wgsl's inscatter_marched done once
// per camera altitude and sun elevation, on a grid of view directions and distances around the
// camera, instead of once per pixel (after Hillaire 2020's camera volume, but in the camera's
// own spherical frame rather than the screen's: it holds every view direction, so turning the
// camera re-uses it). In a spherically symmetric atmosphere the light scattered toward a camera
// at radius r from a stretch of length d along a view depends on the view's zenith cosine μ and
// its azimuth φ from the sun's (0..π, the two sides alike), for a given sun zenith cosine μs.
// The pass render_aerial_volume.wgsl fills three textures over (d, μ, φ), x fastest:
//   A: ∫ T(0,t) Σ_{c in table A} σ_s,c ρ_c(h) (P_c/P_A)(ν) T_sun(t) dt   (P_A: Rayleigh)
//   B: the same over the constituents of table B (P_B: the tables' phase B)
//   M: ∫ T(0,t) J_{≥2}(t) dt   (the orders' scattering density, table multiple_density)
// per unit solar irradiance, km of path folded in. The phase functions that single scattering
// peaks with are left out of A and B, so a pixel multiplies them back at its own exact ν
// (aerial_volume_radiance): the grid's coarse φ does not smear the sun's aureole. Constituents
// whose phase is not their table's keep the ratio at the texel's own ν, as the tables do.
//   d: u_d = √(d/D), D the longest stretch of atmosphere a view can cross from the camera
//      (to the horizon and on to the top); quadratic slices, finest near the camera.
//   μ: u_μ = 1/2 ± √x/2 about the ground horizon μ_h, x the distance from μ_h as a share of
//      the way to the zenith (above) or the nadir (below): fine where the rays graze.
//   φ: u_φ = φ/π.
// Texel centres at (i + 1/2)/n (texcoord_from_unit). The CPU twin is src/lut/aerial_volume.rs,
// which reads these constants from this file.
// #import common/lut_tables.wgsl

// Slices in distance, view zenith cosines and azimuths from the sun (texels along x, y, z).
const AERIAL_VOLUME_DISTANCES: u32 = 64u;
const AERIAL_VOLUME_ZENITHS: u32 = 64u;
const AERIAL_VOLUME_AZIMUTHS: u32 = 32u;
// Midpoint samples of the march between two distance slices.
const AERIAL_VOLUME_SAMPLES_PER_SLICE: u32 = 2u;

// The camera's frame for the volume: up (the zenith at the camera), the sun's horizontal
// direction and the one across it, the camera's radius and the volume's depth D (km).
struct AerialVolumeFrame {
    up: vec3<f32>,
    toward_sun: vec3<f32>,
    across_sun: vec3<f32>,
    r: Length,
    depth_km: Length,
    mu_horizon: Number,
}

fn aerial_volume_frame(camera_km: vec3<f32>, sun: vec3<f32>) -> AerialVolumeFrame {
    let r = max(length(camera_km), atmosphere.bottom_radius_km);
    let up = normalize(camera_km);
    var horizontal = sun - up * dot(sun, up);
    if (dot(horizontal, horizontal) < 1e-12) {
        // The sun at the zenith or nadir: every azimuth is alike; any one will do.
        let any = select(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0), abs(up.x) > 0.9);
        horizontal = any - up * dot(any, up);
    }
    let toward_sun = normalize(horizontal);
    let bottom = atmosphere.bottom_radius_km;
    let top = atmosphere.top_radius_km;
    // Differences of squares as products, which keep their digits on a planet far larger than
    // its shell.
    let to_horizon = safe_sqrt((r - bottom) * (r + bottom));
    let depth = max(to_horizon + safe_sqrt((top - bottom) * (top + bottom)), 1e-6);
    return AerialVolumeFrame(up, toward_sun, cross(up, toward_sun), r, depth, -to_horizon / r);
}

// Unit coordinate of view zenith cosine μ (the μ mapping above) and its inverse.
fn aerial_volume_unit_from_mu(mu: Number, mu_horizon: Number) -> f32 {
    if (mu >= mu_horizon) {
        return 0.5 + 0.5 * safe_sqrt((mu - mu_horizon) / max(1.0 - mu_horizon, 1e-6));
    }
    return 0.5 - 0.5 * safe_sqrt((mu_horizon - mu) / max(1.0 + mu_horizon, 1e-6));
}

fn aerial_volume_mu_from_unit(u: f32, mu_horizon: Number) -> Number {
    let x = (2.0 * u - 1.0) * (2.0 * u - 1.0);
    return select(mu_horizon - x * (1.0 + mu_horizon), mu_horizon + x * (1.0 - mu_horizon), u >= 0.5);
}

// Distance (km) of distance slice `slice` of a volume of depth `depth_km`.
fn aerial_volume_slice_distance(slice: u32, depth_km: Length) -> Length {
    let u = f32(slice) / f32(AERIAL_VOLUME_DISTANCES - 1u);
    return depth_km * u * u;
}

// The view direction of zenith cosine μ and azimuth φ from the sun's in the volume's frame.
fn aerial_volume_direction(volume: AerialVolumeFrame, mu: Number, phi: f32) -> vec3<f32> {
    let horizontal = safe_sqrt(1.0 - mu * mu);
    return volume.up * mu + (volume.toward_sun * cos(phi) + volume.across_sun * sin(phi)) * horizontal;
}

// Texture coordinates of the stretch of length d (km) along the unit `view`.
fn aerial_volume_uvw(volume: AerialVolumeFrame, view: vec3<f32>, d: Length) -> vec3<f32> {
    let mu = clamp_cosine(dot(view, volume.up));
    let horizontal = view - volume.up * mu;
    let length_horizontal = length(horizontal);
    var cos_phi = 1.0;
    if (length_horizontal > 1e-6) {
        cos_phi = clamp(dot(horizontal, volume.toward_sun) / length_horizontal, -1.0, 1.0);
    }
    let u_d = safe_sqrt(d / volume.depth_km);
    let u_mu = aerial_volume_unit_from_mu(mu, volume.mu_horizon);
    let u_phi = acos(cos_phi) / PI;
    return vec3<f32>(
        texcoord_from_unit(clamp(u_d, 0.0, 1.0), AERIAL_VOLUME_DISTANCES),
        texcoord_from_unit(u_mu, AERIAL_VOLUME_ZENITHS),
        texcoord_from_unit(u_phi, AERIAL_VOLUME_AZIMUTHS),
    );
}

// The three integrals A, B and M of the volume's header comment at one distance slice.
struct AerialVolumeTexel {
    single_a: Spectrum4,
    single_b: Spectrum4,
    multiple: Spectrum4,
}
