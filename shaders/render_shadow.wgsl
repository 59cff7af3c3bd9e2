// Frame pass 2 (only with shadows): for each pixel whose ray met a surface facing the sun, a
// second march from that point toward the sun; the terrain in the way sets its sun
// visibility to 0.
// #import common/heightfield.wgsl

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= frame.size.x || id.y >= frame.size.y) {
        return;
    }
    let index = id.x + frame.size.x * id.y;
    let hit = hits[index];
    if (hit.x < 0.0) {
        return;
    }
    let point = frame.camera_km + pixel_direction(frame, id.xy) * hit.x;
    let up = normalize(point);
    if (dot(up, frame.sun_direction) < -0.3) {
        return;
    }
    let lifted = point + up * 0.002;
    if (march_terrain(lifted, frame.sun_direction, 2.0 * terrain.extent_km, SHADOW_MARCH_STEPS) >= 0.0) {
        hits[index] = vec4<f32>(hit.x, hit.y, 0.0, 0.0);
    }
}
