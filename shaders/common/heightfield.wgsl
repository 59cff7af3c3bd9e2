// Group 3 of the three frame passes (march, shadow, shade), their one binding map, and the
// height field's geometry: sampling the terrain's surface table and marching rays through it.
// Positions in km from the planet's centre; the terrain is centred on the +z axis.
//   binding 0: Frame (storage, read)  binding 1: TerrainParams (uniform)
//   binding 2: terrain surface table, (normal x, y, z, height km) per texel, x fastest
//   binding 3: the HDR frame          binding 4: per pixel (hit distance km or −1, 1 on the
//              terrain / 0 elsewhere, sun visibility 0–1, 0), written by march and shadow
//   binding 5: the sun's shadow over the terrain (light shafts only; a placeholder otherwise):
//              SHAFT_MAP_SIZE² altitudes (km), x fastest, written by the shaft-map pass
// #import common/atmosphere_bindings.wgsl
// #import common/frame.wgsl
// #import common/terrain.wgsl

// The frame is a read-only storage buffer, not a uniform: as a uniform, lavapipe (Mesa 22.3)
// kept about 1.1 MiB of heap per dispatch of the shading pass, freed only at exit (`skylut soak
// --frames`, docs/reliability.md); as storage it keeps nothing, at the same frame time.
@group(3) @binding(0) var<storage, read> frame: Frame;
@group(3) @binding(1) var<uniform> terrain: TerrainParams;
@group(3) @binding(2) var<storage, read> terrain_surface: array<vec4<f32>>;
@group(3) @binding(3) var<storage, read_write> hdr: array<vec4<f32>>;
@group(3) @binding(4) var<storage, read_write> hits: array<vec4<f32>>;
@group(3) @binding(5) var<storage, read_write> sun_shadow_heights: array<f32>;
// The heightmap alone (km per texel, x fastest): what the marches read, a quarter of the
// surface table's bytes.
@group(3) @binding(15) var<storage, read> terrain_heights: array<f32>;

const TERRAIN_MARCH_STEPS: u32 = 320u;
const SHADOW_MARCH_STEPS: u32 = 96u;
// Texels per side of the sun's shadow map (mirrors src/render/mod.rs `SHAFT_MAP_SIZE`).
const SHAFT_MAP_SIZE: u32 = 256u;

// The four texels around horizontal position p (km from the terrain's centre) of a square map
// of `size`² texels over the terrain's extent, x fastest, and the bilinear weights between
// their centres, clamped to the map.
struct MapTaps {
    bottom_left: u32,
    bottom_right: u32,
    top_left: u32,
    top_right: u32,
    weight: vec2<f32>,
}

fn extent_map_taps(p: vec2<f32>, size: u32) -> MapTaps {
    let half_extent = 0.5 * terrain.extent_km;
    let spacing = terrain.extent_km / f32(size);
    let coordinate = clamp((p + vec2<f32>(half_extent)) / spacing - vec2<f32>(0.5), vec2<f32>(0.0), vec2<f32>(f32(size - 1u)));
    let first = vec2<u32>(floor(coordinate));
    let second = min(first + vec2<u32>(1u), vec2<u32>(size - 1u));
    return MapTaps(first.x + size * first.y, second.x + size * first.y, first.x + size * second.y, second.x + size * second.y, coordinate - floor(coordinate));
}

// (normal, height) of the surface at horizontal position p (km from the terrain's centre):
// bilinear between texel centres, clamped to the map; flat and zero outside the extent.
fn terrain_sample(p: vec2<f32>) -> vec4<f32> {
    let half_extent = 0.5 * terrain.extent_km;
    let inside = frame_has(frame, FLAG_TERRAIN) && abs(p.x) < half_extent && abs(p.y) < half_extent;
    let taps = extent_map_taps(p, terrain.heightmap_size);
    let bottom = mix(terrain_surface[taps.bottom_left], terrain_surface[taps.bottom_right], taps.weight.x);
    let top = mix(terrain_surface[taps.top_left], terrain_surface[taps.top_right], taps.weight.x);
    return select(vec4<f32>(0.0, 0.0, 1.0, 0.0), mix(bottom, top, taps.weight.y), inside);
}

// The terrain's height (km) at horizontal position p: terrain_sample's height, from the
// heightmap alone.
fn terrain_height(p: vec2<f32>) -> f32 {
    let half_extent = 0.5 * terrain.extent_km;
    let inside = frame_has(frame, FLAG_TERRAIN) && abs(p.x) < half_extent && abs(p.y) < half_extent;
    let taps = extent_map_taps(p, terrain.heightmap_size);
    let bottom = mix(terrain_heights[taps.bottom_left], terrain_heights[taps.bottom_right], taps.weight.x);
    let top = mix(terrain_heights[taps.top_left], terrain_heights[taps.top_right], taps.weight.x);
    return select(0.0, mix(bottom, top, taps.weight.y), inside);
}

// Height of the point above the surface below it (km): its altitude minus the terrain's height.
fn height_above_surface(point: vec3<f32>) -> f32 {
    return length(point) - atmosphere.bottom_radius_km - terrain_height(point.xy);
}

// Distances along a ray from `origin` where it is inside the sphere of radius `radius`:
// (near, far), or near > far when it misses.
fn sphere_span(origin: vec3<f32>, direction: vec3<f32>, radius: f32) -> vec2<f32> {
    let b = dot(origin, direction);
    let across = cross(origin, direction);
    let discriminant = radius * radius - dot(across, across);
    if (discriminant < 0.0) {
        return vec2<f32>(1.0, -1.0);
    }
    let root = sqrt(discriminant);
    return vec2<f32>(-b - root, -b + root);
}

// Distances along the ray inside the column |x|, |y| < half (the terrain's square extent).
fn column_span(origin: vec3<f32>, direction: vec3<f32>, half: f32) -> vec2<f32> {
    let x = slab_span(origin.x, direction.x, half);
    let y = slab_span(origin.y, direction.y, half);
    return vec2<f32>(max(x.x, y.x), min(x.y, y.y));
}

// Distances where |o + t·dir| < half along one axis (o the origin's coordinate, dir the
// direction's): all of them or none for a ray parallel to the slab.
fn slab_span(o: f32, dir: f32, half: f32) -> vec2<f32> {
    let parallel = abs(dir) < 1e-12;
    let safe_dir = select(dir, 1.0, parallel);
    let t0 = (-half - o) / safe_dir;
    let t1 = (half - o) / safe_dir;
    let inside = select(vec2<f32>(1.0, -1.0), vec2<f32>(-1e30, 1e30), abs(o) < half);
    return select(vec2<f32>(min(t0, t1), max(t0, t1)), inside, parallel);
}

// First distance (km) at which the ray meets the terrain within `max_distance`, or −1: a march
// whose steps follow the height above the surface, then a bisection of the last step. Written
// with one return and the exit in the loop's condition: Mesa 22.3's lavapipe crashes compiling
// the same march written with early returns and breaks.
fn march_terrain(origin: vec3<f32>, direction: vec3<f32>, max_distance: f32, steps: u32) -> f32 {
    let shell = sphere_span(origin, direction, atmosphere.bottom_radius_km + terrain.max_height_km);
    let column = column_span(origin, direction, 0.5 * terrain.extent_km);
    let start = max(max(shell.x, column.x), 0.0);
    let end = min(min(shell.y, column.y), max_distance);
    let spacing = terrain.extent_km / f32(terrain.heightmap_size);
    var previous = start;
    var t = start;
    var crossed = false;
    var marching = (frame.flags & FLAG_TERRAIN) != 0u && terrain.max_height_km > 0.0 && start < end;
    for (var iteration = 0u; iteration < steps && marching; iteration++) {
        let height = height_above_surface(origin + direction * t);
        crossed = height < 0.0;
        marching = !crossed && t < end;
        if (marching) {
            previous = t;
            t = min(t + max(0.5 * height, max(0.25 * spacing, 0.002 * t)), end);
        }
    }
    // Bisection between the last point above the surface and the first below it, only for a
    // ray that crossed it (a ray that met nothing, the sky's and the ground sphere's, reads no
    // more of the table).
    var low = previous;
    var high = t;
    for (var refinement = 0u; refinement < 10u && crossed; refinement++) {
        let middle = 0.5 * (low + high);
        if (height_above_surface(origin + direction * middle) < 0.0) {
            high = middle;
        } else {
            low = middle;
        }
    }
    return select(-1.0, high, crossed);
}

// Altitude (km above the ground sphere) below which a point above horizontal position p (km
// from the terrain's centre) is in the terrain's shadow: bilinear between the shadow map's
// texel centres, clamped to the map; −1 (nothing shadowed) outside the extent.
fn sun_shadow_height(p: vec2<f32>) -> f32 {
    let half_extent = 0.5 * terrain.extent_km;
    if (abs(p.x) >= half_extent || abs(p.y) >= half_extent) {
        return -1.0;
    }
    let taps = extent_map_taps(p, SHAFT_MAP_SIZE);
    let bottom = mix(sun_shadow_heights[taps.bottom_left], sun_shadow_heights[taps.bottom_right], taps.weight.x);
    let top = mix(sun_shadow_heights[taps.top_left], sun_shadow_heights[taps.top_right], taps.weight.x);
    return mix(bottom, top, taps.weight.y);
}

// Highest altitude (km) the terrain's shadow can reach for the frame's sun: the terrain's top,
// raised where the sun is below the local horizon (its rays then descend across the extent).
fn sun_shadow_ceiling_km() -> f32 {
    return terrain.max_height_km + max(-frame.sun_direction.z, 0.0) * 1.5 * terrain.extent_km;
}
