// skylut's lookups for a host's own shaders: the sky along a view ray, the air between the
// camera and a surface point (aerial perspective), and the sun and sky light reaching a surface,
// all from the tables a skylut bake published (Bruneton 2017's GetSkyRadiance,
// GetSkyRadianceToPoint and GetSunAndSkyIrradiance). No entry point: `skylut::host::wgsl` gives
// this module composed for the host's device, and the host appends its own code to it.
//
// Bindings it declares (`skylut::host::Sky` makes their layouts, visible to the vertex, fragment
// and compute stages, and their bind groups):
//   @group(0) @binding(0)  atmosphere: AtmosphereParams (uniform: the planet, the sun, the
//                          constituents)
//   @group(1) @binding(0)  lut: LutLayout (uniform: the tables' sizes and options)
//   @group(2) @binding(0)  transmittance table (2D), 1 ground irradiance (2D), 2 single
//                          scattering A with Mie in alpha (3D), 3 single scattering B (3D),
//                          4 multiple scattering (3D), 5 their sampler
//                          (common/published_table_bindings.wgsl; `skylut::gpu::table_entries`
//                          reads their layout from this module)
// The host's own bindings go in groups 3 and up.
//
// Units: positions in kilometres from the planet's centre; directions unit vectors in the same
// frame; radiance in the atmosphere's solar irradiance unit per steradian (the three channels of
// the bake's first three wavelengths); irradiance in the solar irradiance unit.
// #import common/sky_from_tables.wgsl

// Light along a ray: what the air adds (radiance) and what it lets through (transmittance).
struct SkylutLight {
    radiance: vec3<f32>,
    transmittance: vec3<f32>,
}

// Light reaching a surface: the sun's direct irradiance (through the air, on the surface as
// tilted) and the sky's.
struct SkylutIrradiance {
    sun: vec3<f32>,
    sky: vec3<f32>,
}

// The scattering coefficients (per km) of the constituents kept in tables A and B, which the
// extrapolation of table B from table A's alpha scales by (Bruneton 2017,
// GetExtrapolatedSingleMieScattering): computed from the atmosphere uniform, so the host passes
// nothing.
fn skylut_alpha_reference() -> AlphaReferenceScattering {
    var table_a = Spectrum4(0.0);
    var table_b = Spectrum4(0.0);
    for (var index = 0u; index < atmosphere.constituent_count; index++) {
        let constituent = atmosphere.constituents[index];
        if (constituent.scattering_table == 0u) {
            table_a += constituent.scattering_per_km;
        } else {
            table_b += constituent.scattering_per_km;
        }
    }
    return AlphaReferenceScattering(table_a, table_b);
}

// The sky seen from camera_km along view, the sun in direction sun: scattered radiance (the
// sun's disc excluded) and the transmittance to where the ray leaves the atmosphere or meets the
// ground. A camera outside the atmosphere sees the ray from where it enters.
fn skylut_sky(camera_km: vec3<f32>, view: vec3<f32>, sun: vec3<f32>) -> SkylutLight {
    let sky = sky_radiance(camera_km, view, sun, skylut_alpha_reference());
    return SkylutLight(sky.radiance.xyz, sky.transmittance.xyz);
}

// The air between camera_km and a surface point point_km: the radiance it scatters toward the
// camera and its transmittance, so that the surface appears as
//   surface_radiance · transmittance + radiance,
// with the horizon guard of GetSkyRadianceToPoint.
fn skylut_sky_to_point(camera_km: vec3<f32>, point_km: vec3<f32>, sun: vec3<f32>) -> SkylutLight {
    let light = aerial_perspective(camera_km, point_km, sun, skylut_alpha_reference());
    return SkylutLight(light.radiance.xyz, light.transmittance.xyz);
}

// Transmittance from point_km toward the sun, faded over the disc as it sets behind the planet.
fn skylut_transmittance_to_sun(point_km: vec3<f32>, sun: vec3<f32>) -> vec3<f32> {
    let r = length(point_km);
    let mu_s = clamp_cosine(dot(point_km, sun) / max(r, 1e-6));
    return transmittance_to_sun_disc(clamp_radius(r), mu_s).xyz;
}

// The sun's and the sky's irradiance on a surface at point_km with unit normal `normal`: the
// sun E·T·max(n·s, 0), the sky the ground-irradiance table's value for a horizontal surface
// times (1 + n·up)/2 for a tilted one (Bruneton 2017, GetSunAndSkyIrradiance). A Lambertian
// surface of albedo ρ then leaves ρ/π·(sun + sky) toward the camera.
fn skylut_sun_and_sky_irradiance(point_km: vec3<f32>, normal: vec3<f32>, sun: vec3<f32>) -> SkylutIrradiance {
    let r = max(length(point_km), 1e-6);
    let up = point_km / r;
    let mu_s = clamp_cosine(dot(up, sun));
    let solar = atmosphere.solar_irradiance.xyz;
    let sun_light = solar * transmittance_to_sun_disc(clamp_radius(r), mu_s).xyz * max(dot(normal, sun), 0.0);
    let sky_light = solar * delta_irradiance(clamp_radius(r), mu_s).xyz * (0.5 * (1.0 + dot(normal, up)));
    return SkylutIrradiance(sun_light, sky_light);
}

// The radiance of the sun's disc seen from camera_km along view (uniform over the disc, its
// solar irradiance spread over its solid angle, through the air): zero off the disc and where
// the ray meets the ground.
fn skylut_sun_disc(camera_km: vec3<f32>, view: vec3<f32>, sun: vec3<f32>) -> vec3<f32> {
    let radius = atmosphere.sun_angular_radius_rad;
    if (dot(view, sun) <= cos(radius)) {
        return vec3<f32>(0.0);
    }
    let solid_angle = 2.0 * PI * (1.0 - cos(radius));
    let sky = sky_radiance(camera_km, view, sun, skylut_alpha_reference());
    let start = enter_atmosphere(camera_km, view);
    if (start.inside && ray_intersects_ground(start.r, clamp_cosine(start.r_mu / start.r))) {
        return vec3<f32>(0.0);
    }
    return atmosphere.solar_irradiance.xyz / solid_angle * sky.transmittance.xyz;
}
