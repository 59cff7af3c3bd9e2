// Frame pass: the aerial-perspective volume (common/aerial_volume.wgsl) for the frame's camera
// and sun. One invocation per view direction of the grid (μ, φ) marches its ray from the camera
// once, out to the volume's depth, and writes the three integrals at each distance slice:
// midpoint samples (AERIAL_VOLUME_SAMPLES_PER_SLICE between two slices), each step's light
// weighted by the transmittance from the camera accumulated over the steps before it and by the
// step's exact integral of its own extinction (step_integral), the single-scattering source from
// each constituent's profile with the sun's transmittance from the table, the higher orders from
// the orders' density J_{≥2} (Bruneton 2017, eq. 3 and 8 without the ground term; the same
// integrand as inscatter_marched). Below the ground the ray goes on through air held at the
// ground's density, so that the slice past a surface point continues the integral smoothly and
// interpolation toward it stays right; past the top it gathers nothing. Units: per unit solar
// irradiance, per sr.
// #import common/heightfield.wgsl
// #import common/aerial_volume.wgsl

@group(3) @binding(12) var aerial_volume_single_a_out: texture_storage_3d<rgba32float, write>;
@group(3) @binding(13) var aerial_volume_single_b_out: texture_storage_3d<rgba32float, write>;
@group(3) @binding(14) var aerial_volume_multiple_out: texture_storage_3d<rgba32float, write>;

fn store_slice(slice: u32, zenith: u32, azimuth: u32, texel: AerialVolumeTexel) {
    let at = vec3<u32>(slice, zenith, azimuth);
    textureStore(aerial_volume_single_a_out, at, texel.single_a);
    textureStore(aerial_volume_single_b_out, at, texel.single_b);
    textureStore(aerial_volume_multiple_out, at, texel.multiple);
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= AERIAL_VOLUME_ZENITHS || id.y >= AERIAL_VOLUME_AZIMUTHS) {
        return;
    }
    let camera = frame.camera_km;
    let sun = frame.sun_direction;
    let volume = aerial_volume_frame(camera, sun);
    let mu = aerial_volume_mu_from_unit(f32(id.x) / f32(AERIAL_VOLUME_ZENITHS - 1u), volume.mu_horizon);
    let phi = PI * f32(id.y) / f32(AERIAL_VOLUME_AZIMUTHS - 1u);
    let view = aerial_volume_direction(volume, mu, phi);
    let nu = clamp_cosine(dot(view, sun));
    let start = volume.up * volume.r;
    let top = atmosphere.top_radius_km;
    var texel = AerialVolumeTexel(Spectrum4(0.0), Spectrum4(0.0), Spectrum4(0.0));
    var optical_depth = Spectrum4(0.0);
    var previous = 0.0;
    store_slice(0u, id.x, id.y, texel);
    for (var slice = 1u; slice < AERIAL_VOLUME_DISTANCES; slice++) {
        let next = aerial_volume_slice_distance(slice, volume.depth_km);
        let dt = (next - previous) / f32(AERIAL_VOLUME_SAMPLES_PER_SLICE);
        for (var sample = 0u; sample < AERIAL_VOLUME_SAMPLES_PER_SLICE; sample++) {
            let t = previous + (f32(sample) + 0.5) * dt;
            let point = start + view * t;
            let radius = length(point);
            if (radius <= top) {
                let r_t = clamp_radius(radius);
                let mu_t = clamp_cosine(dot(point, view) / radius);
                let mu_s_t = clamp_cosine(dot(point, sun) / radius);
                let altitude = r_t - atmosphere.bottom_radius_km;
                var extinction = Spectrum4(0.0);
                var scattering_a = Spectrum4(0.0);
                var scattering_b = Spectrum4(0.0);
                for (var index = 0u; index < atmosphere.constituent_count; index++) {
                    let constituent = atmosphere.constituents[index];
                    let density = constituent_density(index, altitude);
                    let scattering = constituent.scattering_per_km * density;
                    extinction += scattering + constituent.absorption_per_km * density;
                    let phased = scattering * phase_ratio_to_table(index, nu);
                    if (constituent.scattering_table == 0u) {
                        scattering_a += phased;
                    } else {
                        scattering_b += phased;
                    }
                }
                let to_sun = transmittance_to_sun(r_t, mu_s_t);
                let higher_orders = sample_scattering(TABLE_DENSITY, r_t, mu_t, mu_s_t, nu, ray_intersects_ground(r_t, mu_t));
                let weight = exp(-optical_depth) * step_integral(extinction, dt);
                texel.single_a += weight * scattering_a * to_sun;
                texel.single_b += weight * scattering_b * to_sun;
                texel.multiple += weight * higher_orders;
                optical_depth += extinction * dt;
            }
        }
        store_slice(slice, id.x, id.y, texel);
        previous = next;
    }
}
