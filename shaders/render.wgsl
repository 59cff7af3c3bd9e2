// The light pass: one invocation per pixel builds the camera ray, marches the terrain's height
// field, and shades what it finds from the baked tables: the sky (Bruneton 2017,
// GetSkyRadiance), the sun's disc, the terrain or the planet's ground lit by the transmitted
// sun and the sky's irradiance, seen through the air between (GetSkyRadianceToPoint). Output:
// linear radiance per pixel (rgb, the atmosphere's solar irradiance unit per steradian) and in
// alpha the distance to the surface hit (km; 0 for the sky). The CPU twin of the sky path is
// `LutData::sky_radiance`.
//
// Group 2 holds the final tables in the slots of common/lut_tables.wgsl: 0 transmittance,
// 1 ground irradiance (the "delta irradiance" slot), 2 single scattering A (with Mie in alpha),
// 3 single scattering B, 4 multiple scattering (the "delta multiple" slot), 5 unused.
// #import common/lut_tables.wgsl
// #import common/sky_from_tables.wgsl
// #import common/heightfield.wgsl
// #import common/cloud_layer.wgsl
// #import common/fog.wgsl
// #import common/aerial_volume.wgsl


// Effects compiled in or out. The renderer builds one variant of this pass per set of effects
// the frames use (`Renderer`, src/render/mod.rs): in a variant with an effect off its branch is
// a constant false and its instructions are gone. The frame's flags still gate each effect at
// run time, so the all-on variant draws any frame the same way.
override SKY_ON: bool = true;
override SUN_DISC_ON: bool = true;
override LIMB_DARKENING_ON: bool = true;
override AERIAL_PERSPECTIVE_ON: bool = true;
override GRID_ON: bool = true;
override LIGHT_SHAFTS_ON: bool = true;
override CLOUDS_ON: bool = true;
override FOG_ON: bool = true;
// The terrain's shading (its normals and materials): out of a frame without terrain, whose
// surfaces are all the ground sphere's. Untaken, its code still slows the pass on lavapipe.
override TERRAIN_ON: bool = true;
// The aerial perspective from the frame's volume, and per pixel. A frame with the volume
// (FLAG_AERIAL_VOLUME, set only where the volume can answer) is drawn by a variant without the
// per-pixel march: on lavapipe the march's code costs the pass about as much untaken as taken.
override AERIAL_VOLUME_ON: bool = true;
override AERIAL_PER_PIXEL_ON: bool = true;

// Samples of the light-shaft march along the part of a view ray where the terrain's shadow can
// be (inside the terrain's column, below `sun_shadow_ceiling_km`).
const SHAFT_MARCH_STEPS: u32 = 64u;

struct Material {
    albedo: Spectrum4,
    specular: f32,
    shininess: f32,
}

// ---------------------------------------------------------------------------------------------
// The sky from the tables (common/sky_from_tables.wgsl), with the coefficients table A's alpha
// channel was made with, which the frame carries.
fn alpha_reference_scattering() -> AlphaReferenceScattering {
    return AlphaReferenceScattering(frame.scattering_a, frame.scattering_b);
}

// The aerial-perspective volume of this frame's camera and sun (common/aerial_volume.wgsl,
// made by render_aerial_volume.wgsl; placeholders in frames without FLAG_AERIAL_VOLUME).
@group(3) @binding(12) var aerial_volume_single_a: texture_3d<f32>;
@group(3) @binding(13) var aerial_volume_single_b: texture_3d<f32>;
@group(3) @binding(14) var aerial_volume_multiple: texture_3d<f32>;

// The light between the camera and a surface point as this frame draws it: from the volume
// where the frame has one (the renderer sets FLAG_AERIAL_VOLUME only for a camera inside the
// atmosphere, whose rays all start at the camera as the volume's do, and for a set with the
// orders' density), else per pixel (aerial_perspective). From the volume: the two
// single-scattering integrals times their phase functions at the pixel's own ν plus the higher
// orders', times the solar irradiance; the transmittance from the table, as the march takes it.
fn frame_aerial_perspective(camera: vec3<f32>, point: vec3<f32>, sun: vec3<f32>) -> SkySample {
    if (!(AERIAL_VOLUME_ON && frame_has(frame, FLAG_AERIAL_VOLUME))) {
        if (AERIAL_PER_PIXEL_ON) {
            return aerial_perspective(camera, point, sun, alpha_reference_scattering());
        }
        return SkySample(Spectrum4(0.0), Spectrum4(1.0));
    }
    let stretch = aerial_stretch(camera, point);
    if (!stretch.inside) {
        return SkySample(Spectrum4(0.0), Spectrum4(1.0));
    }
    let volume = aerial_volume_frame(camera, sun);
    let uvw = aerial_volume_uvw(volume, stretch.view, stretch.d);
    let nu = clamp_cosine(dot(stretch.view, sun));
    let single_a = filtered_3d(aerial_volume_single_a, uvw);
    let single_b = filtered_3d(aerial_volume_single_b, uvw);
    let multiple = filtered_3d(aerial_volume_multiple, uvw);
    let light = single_a * phase_function(PHASE_RAYLEIGH, 0.0, nu) + single_b * phase_function(lut.phase_b_kind, lut.phase_b_g, nu) + multiple;
    let transmittance = transmittance_along(stretch.start.r, stretch.mu, stretch.d, stretch.ground);
    return SkySample(max(light * atmosphere.solar_irradiance, Spectrum4(0.0)), transmittance);
}

// Light shafts: the single scattering that the tables count along the view ray but that the
// terrain's shadow takes away. The tables assume every point of the ray sees the sun; a point
// in the shadow (its altitude below the shadow map's, `sun_shadow_height`) scatters no sunlight
// toward the camera, so its share of single scattering,
//   ∫ T(camera, x) · Σᵢ σᵢ(x) Pᵢ(ν) · T(x, sun) · E_sun dt   over the shadowed t,
// is subtracted (the integral of Bruneton 2017's single scattering, eq. 8, restricted to the
// shadowed segments; a midpoint march, each sample jittered by the pixel's hash so the steps do
// not band). Higher orders are left as they are: their light comes from the whole sky. Units:
// the atmosphere's solar irradiance unit per steradian.
fn shadowed_single_scattering(camera_km: vec3<f32>, view: vec3<f32>, sun: vec3<f32>, max_distance: Length, pixel: vec2<u32>) -> Spectrum4 {
    let start = enter_atmosphere(camera_km, view);
    let bottom = atmosphere.bottom_radius_km;
    let shell = sphere_span(camera_km, view, bottom + sun_shadow_ceiling_km());
    let column = column_span(camera_km, view, 0.5 * terrain.extent_km);
    let near = max(max(shell.x, column.x), max(start.entry_distance, 0.0));
    let far = min(min(shell.y, column.y), max_distance);
    if (!start.inside || !(near < far)) {
        return Spectrum4(0.0);
    }
    let r = start.r;
    let mu = clamp_cosine(start.r_mu / r);
    let ground = ray_intersects_ground(r, mu);
    let nu = clamp_cosine(dot(view, sun));
    let step = (far - near) / f32(SHAFT_MARCH_STEPS);
    let jitter = f32(hash_u32(pixel.x ^ hash_u32(pixel.y)) >> 8u) / 16777216.0;
    var lost = Spectrum4(0.0);
    for (var sample = 0u; sample < SHAFT_MARCH_STEPS; sample++) {
        let t = near + (f32(sample) + jitter) * step;
        let point = camera_km + view * t;
        let radius = length(point);
        let altitude = radius - bottom;
        if (altitude < sun_shadow_height(point.xy)) {
            var scattering_with_phase = Spectrum4(0.0);
            for (var index = 0u; index < atmosphere.constituent_count; index++) {
                let constituent = atmosphere.constituents[index];
                scattering_with_phase += constituent.scattering_per_km * constituent_density(index, max(altitude, 0.0)) * phase_function(constituent.phase_kind, constituent.phase_g, nu);
            }
            let to_camera = transmittance_along(r, mu, max(t - start.entry_distance, 0.0), ground);
            let to_sun = transmittance_to_sun_disc(clamp_radius(radius), clamp_cosine(dot(point, sun) / radius));
            lost += to_camera * to_sun * scattering_with_phase * step;
        }
    }
    return lost * atmosphere.solar_irradiance;
}

// A medium in front of the camera (the cloud layer's march, render_clouds.wgsl, or the fog,
// common/fog.wgsl) put over what lies behind it: the radiance behind is dimmed by the medium's
// transmittance T_m, and the medium's own light reaches the camera through the air in front of
// it, taken as the air up to the mean distance of its scattering d:
//   L = L_behind·T_m + L_medium·T_air(d) + S_air(d)·(1 − T_m),
// where S_air(d) is the aerial perspective's in-scattering up to d (already in L_behind, where
// only T_m of it now survives: the air in front of the medium is lit as before).
fn over_medium(behind: Spectrum4, medium: Spectrum4, transmittance: f32, mean_distance: f32, camera: vec3<f32>, view: vec3<f32>, sun: vec3<f32>) -> Spectrum4 {
    if (transmittance >= 1.0) {
        return behind;
    }
    var air = SkySample(Spectrum4(0.0), Spectrum4(1.0));
    if (AERIAL_PERSPECTIVE_ON && frame_has(frame, FLAG_AERIAL_PERSPECTIVE)) {
        air = frame_aerial_perspective(camera, camera + view * mean_distance, sun);
    }
    return behind * transmittance + medium * air.transmittance + air.radiance * (1.0 - transmittance);
}

// The cloud march's answer at a pixel whose surface is `distance` away (a huge number for the
// sky): radiance, and (transmittance, mean distance of the scattering). With one march per
// pixel, the pixel's own; with one per block (march_scale > 1), the four blocks around the
// pixel, bilinear in the blocks' centres, each weighted also by how near the distance its
// march stopped at is to the pixel's own (a joint bilateral upsampling), so that a mountain's
// pixel takes the cloud of the blocks in front of mountains, not of the sky beside it.
struct CloudSample {
    radiance: Spectrum4,
    through: vec2<f32>,
}

// Relative difference of two stopping distances at which a block's weight halves.
const CLOUD_UPSAMPLE_DISTANCE_TOLERANCE: f32 = 0.05;

fn cloud_at(pixel: vec2<u32>, distance: f32) -> CloudSample {
    let scale = max(cloud_layer.march_scale, 1u);
    if (scale == 1u) {
        let index = pixel.x + frame.size.x * pixel.y;
        return CloudSample(clouds[index], cloud_through[index].xy);
    }
    let blocks = vec2<i32>(cloud_blocks(scale));
    let position = (vec2<f32>(pixel) + vec2<f32>(0.5)) / f32(scale) - vec2<f32>(0.5);
    let base = vec2<i32>(floor(position));
    let fraction = position - floor(position);
    let own = min(distance, cloud_layer.max_distance_km);
    var radiance = Spectrum4(0.0);
    var through = vec2<f32>(0.0);
    var total = 0.0;
    for (var corner = 0u; corner < 4u; corner++) {
        let offset = vec2<i32>(i32(corner & 1u), i32(corner >> 1u));
        let block = clamp(base + offset, vec2<i32>(0), blocks - vec2<i32>(1));
        let index = u32(block.x + blocks.x * block.y);
        let sample = cloud_through[index];
        let bilinear = select(1.0 - fraction.x, fraction.x, offset.x == 1) * select(1.0 - fraction.y, fraction.y, offset.y == 1);
        let relative = abs(sample.z - own) / max(min(sample.z, own), 1e-3) / CLOUD_UPSAMPLE_DISTANCE_TOLERANCE;
        let weight = bilinear * (1.0 / (1.0 + relative * relative) + 1e-4);
        radiance += clouds[index] * weight;
        through += sample.xy * weight;
        total += weight;
    }
    let norm = 1.0 / max(total, 1e-12);
    return CloudSample(radiance * norm, through * norm);
}

// The clouds and the fog over what lies behind them (`distance`: the surface's, or a huge
// number for the sky), the farther of the two first.
fn over_clouds_and_fog(behind: Spectrum4, camera: vec3<f32>, view: vec3<f32>, sun: vec3<f32>, pixel: vec2<u32>, distance: f32) -> Spectrum4 {
    let clouds_on = CLOUDS_ON && frame_has(frame, FLAG_CLOUDS);
    let fog_on = FOG_ON && frame_has(frame, FLAG_FOG);
    var cloud_radiance = Spectrum4(0.0);
    var cloud = vec2<f32>(1.0, 0.0);
    if (clouds_on) {
        let sample = cloud_at(pixel, distance);
        cloud_radiance = sample.radiance;
        cloud = sample.through;
    }
    var fog = FogAlongRay(Spectrum4(0.0), 1.0, 0.0);
    if (fog_on) {
        fog = fog_along_ray(camera, view, sun, distance);
    }
    var radiance = behind;
    if (cloud.y >= fog.mean_distance) {
        radiance = over_medium(radiance, cloud_radiance, cloud.x, cloud.y, camera, view, sun);
        radiance = over_medium(radiance, fog.radiance, fog.transmittance, fog.mean_distance, camera, view, sun);
    } else {
        radiance = over_medium(radiance, fog.radiance, fog.transmittance, fog.mean_distance, camera, view, sun);
        radiance = over_medium(radiance, cloud_radiance, cloud.x, cloud.y, camera, view, sun);
    }
    return radiance;
}

// ---------------------------------------------------------------------------------------------
// Surfaces.

// The two materials of the seed: low and murky, high and light; steep slopes show the high one.
fn terrain_material(height_km: f32, normal_up: f32) -> Material {
    let height_fraction = clamp(height_km / max(terrain.max_height_km, 1e-6), 0.0, 1.0);
    let slope = 1.0 - normal_up;
    let blend = smoothstep(0.5, 0.75, height_fraction + 0.8 * slope);
    return Material(mix(frame.low_albedo, frame.high_albedo, blend), mix(0.02, 0.04, blend), mix(8.0, 24.0, blend));
}

// Radiance leaving a surface point toward the camera: Lambertian albedo under the transmitted
// sun and the sky's irradiance (the table's value for a horizontal surface, scaled by
// (1 + n·up)/2 for a tilted one, as Bruneton's demo does), plus normalised Blinn–Phong.
fn surface_radiance(point: vec3<f32>, normal: vec3<f32>, view: vec3<f32>, material: Material, sun_visible: f32) -> Spectrum4 {
    let sun = frame.sun_direction;
    let r = length(point);
    let up = point / r;
    let mu_s = clamp_cosine(dot(up, sun));
    let facing = max(dot(normal, sun), 0.0);
    let sun_irradiance = atmosphere.solar_irradiance * transmittance_to_sun_disc(clamp_radius(r), mu_s) * (facing * sun_visible);
    let sky_irradiance = atmosphere.solar_irradiance * delta_irradiance(clamp_radius(r), mu_s) * (0.5 * (1.0 + dot(normal, up)));
    let diffuse = material.albedo * (1.0 / PI) * (sun_irradiance + sky_irradiance);
    let halfway = normalize(sun - view);
    let specular = material.specular * (material.shininess + 8.0) / (8.0 * PI) * pow(max(dot(normal, halfway), 0.0), material.shininess);
    return diffuse + sun_irradiance * specular;
}

// The surface normal at a point of the terrain, in the planet's frame: the table's normal
// (east, north, up) turned into the local frame at the point.
fn world_normal(point: vec3<f32>, local: vec3<f32>) -> vec3<f32> {
    let up = normalize(point);
    let east = normalize(vec3<f32>(1.0, 0.0, 0.0) - up * up.x);
    let north = cross(up, east);
    return normalize(east * local.x + north * local.y + up * local.z);
}

// A 1 km grid drawn over the ground (the seed's grid toggle): the albedo darkened on the lines.
fn grid_factor(p: vec2<f32>, distance: f32) -> f32 {
    let width = max(0.01, 0.0015 * distance);
    let cell = abs(fract(p + vec2<f32>(0.5)) - vec2<f32>(0.5));
    let line = 1.0 - smoothstep(0.0, width, min(cell.x, cell.y));
    return 1.0 - 0.7 * line;
}

// Relative intensity across the sun's disc (quadratic limb-darkening law, coefficients for
// visible light), normalised so that the disc's total irradiance stays the solar irradiance.
fn limb_darkening(cos_from_centre: f32) -> f32 {
    let sin_ratio = clamp(sqrt(max(1.0 - cos_from_centre * cos_from_centre, 0.0)) / sin(frame.sun_angular_radius), 0.0, 1.0);
    let mu = sqrt(1.0 - sin_ratio * sin_ratio);
    let u1 = 0.93;
    let u2 = -0.23;
    let profile = 1.0 - u1 * (1.0 - mu) - u2 * (1.0 - mu) * (1.0 - mu);
    let mean = 1.0 - u1 / 3.0 - u2 / 6.0;
    return profile / mean;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= frame.size.x || id.y >= frame.size.y) {
        return;
    }
    let view = pixel_direction(frame, id.xy);
    let camera = frame.camera_km;
    let sun = frame.sun_direction;
    let hit = hits[id.x + frame.size.x * id.y];
    let hit_distance = hit.x;
    let on_terrain = TERRAIN_ON && hit.y > 0.5;
    var radiance = Spectrum4(0.0);
    if (hit_distance < 0.0) {
        let sky_on = SKY_ON && frame_has(frame, FLAG_SKY);
        let sun_on = SUN_DISC_ON && frame_has(frame, FLAG_SUN_DISC);
        if (sky_on || sun_on) {
            let sky = sky_radiance(camera, view, sun, alpha_reference_scattering());
            if (sky_on) {
                radiance = sky.radiance;
                if (LIGHT_SHAFTS_ON && frame_has(frame, FLAG_LIGHT_SHAFTS)) {
                    radiance = max(radiance - shadowed_single_scattering(camera, view, sun, 1e30, id.xy), Spectrum4(0.0));
                }
            }
            let cos_from_sun = dot(view, sun);
            if (sun_on && cos_from_sun > cos(frame.sun_angular_radius)) {
                let solid_angle = 2.0 * PI * (1.0 - cos(frame.sun_angular_radius));
                var disc = atmosphere.solar_irradiance / solid_angle;
                if (LIMB_DARKENING_ON && frame_has(frame, FLAG_LIMB_DARKENING)) {
                    disc *= limb_darkening(cos_from_sun);
                }
                radiance += disc * sky.transmittance;
            }
        }
        if ((CLOUDS_ON && frame_has(frame, FLAG_CLOUDS)) || (FOG_ON && frame_has(frame, FLAG_FOG))) {
            radiance = over_clouds_and_fog(radiance, camera, view, sun, id.xy, 1e30);
        }
        hdr[id.x + frame.size.x * id.y] = vec4<f32>(max(radiance.xyz, vec3<f32>(0.0)), 0.0);
        return;
    }
    let point = camera + view * hit_distance;
    var normal = normalize(point);
    var material = Material(atmosphere.ground_albedo, 0.0, 1.0);
    if (on_terrain) {
        let sample = terrain_sample(point.xy);
        normal = world_normal(point, sample.xyz);
        material = terrain_material(sample.w, sample.z);
    }
    if (GRID_ON && frame_has(frame, FLAG_GRID)) {
        material.albedo *= grid_factor(point.xy, hit_distance);
    }
    // Keep the shaded point on the right side of the surface for the lookups.
    let surface_point = point + normalize(point) * 0.0005;
    var sun_visible = hit.z;
    if (CLOUDS_ON && frame_has(frame, FLAG_CLOUDS)) {
        // The clouds' shadow: the sun's light through the layer toward the sun.
        sun_visible *= exp(-cloud_optical_depth_toward(surface_point, sun));
    }
    if (FOG_ON && frame_has(frame, FLAG_FOG)) {
        // The fog above the point dims the sun on it.
        sun_visible *= fog_transmittance_to_sun(surface_point, sun);
    }
    radiance = surface_radiance(surface_point, normal, view, material, sun_visible);
    if (AERIAL_PERSPECTIVE_ON && frame_has(frame, FLAG_AERIAL_PERSPECTIVE)) {
        let air = frame_aerial_perspective(camera, surface_point, sun);
        var inscattered = air.radiance;
        if (LIGHT_SHAFTS_ON && frame_has(frame, FLAG_LIGHT_SHAFTS)) {
            inscattered = max(inscattered - shadowed_single_scattering(camera, view, sun, hit_distance, id.xy), Spectrum4(0.0));
        }
        radiance = radiance * air.transmittance + inscattered;
    }
    if ((CLOUDS_ON && frame_has(frame, FLAG_CLOUDS)) || (FOG_ON && frame_has(frame, FLAG_FOG))) {
        radiance = over_clouds_and_fog(radiance, camera, view, sun, id.xy, hit_distance);
    }
    hdr[id.x + frame.size.x * id.y] = vec4<f32>(max(radiance.xyz, vec3<f32>(0.0)), hit_distance);
}
