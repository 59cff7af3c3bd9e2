// Frame pass (only with light shafts): the terrain's shadow as a height field. For each texel
// centre p of a SHAFT_MAP_SIZE² grid over the terrain's extent, the altitude a_s(p) (km above
// the ground sphere) below which a point above p cannot see the sun's centre past the terrain:
//   a_s(p) = max over t ≥ 0 of [ h(p + t·s_xy) − rise(t) ],
// with s the sun's direction, t the distance along the sun ray (km), h the terrain's height and
// rise(t) = t·μs + t²(1 − μs²)/(2 R) how far the ray climbs above the ground sphere of radius R
// (μs the cosine of the sun's zenith angle at p: the sphere's curvature to second order). A
// point at altitude a above p is lit iff a ≥ a_s(p). The light-shaft march of the shading pass
// reads the map (`sun_shadow_height`) instead of marching toward the sun at every sample.
// #import common/heightfield.wgsl

// Most steps of the march along the sun's horizontal direction, and the step as a fraction of
// the map's texel spacing.
const SHAFT_MAP_MAX_STEPS: u32 = 1024u;
const SHAFT_MAP_STEP_FRACTION: f32 = 0.5;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= SHAFT_MAP_SIZE || id.y >= SHAFT_MAP_SIZE) {
        return;
    }
    let half_extent = 0.5 * terrain.extent_km;
    let spacing = terrain.extent_km / f32(SHAFT_MAP_SIZE);
    let p = (vec2<f32>(id.xy) + vec2<f32>(0.5)) * spacing - vec2<f32>(half_extent);
    let radius = atmosphere.bottom_radius_km;
    let up = normalize(vec3<f32>(p, sqrt(max(radius * radius - dot(p, p), 0.0))));
    let sun = frame.sun_direction;
    let mu_s = clamp(dot(up, sun), -1.0, 1.0);
    let horizontal_speed = length(sun.xy);
    var shadow_top = terrain_height(p);
    // Steps of horizontal length `step_km`, until the ray leaves the extent or climbs so high
    // that no terrain (at most max_height_km) can rise above the best found.
    let step_km = SHAFT_MAP_STEP_FRACTION * spacing;
    let heading = select(vec2<f32>(1.0, 0.0), sun.xy / max(horizontal_speed, 1e-12), horizontal_speed > 1e-6);
    let exit = column_exit_2d(p, heading, half_extent);
    let steps = select(0.0, min(ceil(exit / step_km), f32(SHAFT_MAP_MAX_STEPS)), horizontal_speed > 1e-6);
    let curvature = (1.0 - mu_s * mu_s) / (2.0 * radius);
    // A constant bound, with the exit in the loop's condition and the step count kept as a
    // float: Mesa 22.3's lavapipe crashed (a segfault in its worker threads) running this loop
    // bounded by `step <= u32(ceil(exit / step_km))`; see also `march_terrain`.
    var climbing = steps >= 1.0;
    for (var step = 1u; step <= SHAFT_MAP_MAX_STEPS && climbing; step++) {
        let along = min(f32(step) * step_km, exit);
        let t = along / horizontal_speed;
        let rise = t * mu_s + t * t * curvature;
        shadow_top = max(shadow_top, terrain_height(p + heading * along) - rise);
        climbing = terrain.max_height_km - rise > shadow_top && f32(step) < steps;
    }
    sun_shadow_heights[id.x + SHAFT_MAP_SIZE * id.y] = shadow_top;
}

// Horizontal distance from p (inside the square |x|, |y| < half) along the unit direction
// `heading` to the square's edge.
fn column_exit_2d(p: vec2<f32>, heading: vec2<f32>, half: f32) -> f32 {
    let safe = select(heading, vec2<f32>(1e-12), abs(heading) < vec2<f32>(1e-12));
    let to_edge = (sign(safe) * half - p) / safe;
    return max(min(to_edge.x, to_edge.y), 0.0);
}
