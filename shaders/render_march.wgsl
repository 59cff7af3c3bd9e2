// Frame pass 1: what each pixel's ray meets first, the terrain (marched through its height
// field) or the planet's ground sphere, or nothing; into `hits` (distance km or −1, 1 on the
// terrain). Sun visibility starts at 1; the shadow pass lowers it.
// #import common/heightfield.wgsl

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= frame.size.x || id.y >= frame.size.y) {
        return;
    }
    let view = pixel_direction(frame, id.xy);
    let camera = frame.camera_km;
    let ground_span = sphere_span(camera, view, atmosphere.bottom_radius_km);
    var ground_distance = -1.0;
    if (ground_span.x <= ground_span.y && ground_span.y > 0.0) {
        ground_distance = max(ground_span.x, 0.0);
    }
    let far_limit = select(1e30, ground_distance, ground_distance >= 0.0);
    let terrain_distance = march_terrain(camera, view, far_limit, TERRAIN_MARCH_STEPS);
    let on_terrain = terrain_distance >= 0.0;
    hits[id.x + frame.size.x * id.y] = vec4<f32>(select(ground_distance, terrain_distance, on_terrain), select(0.0, 1.0, on_terrain), 1.0, 0.0);
}
