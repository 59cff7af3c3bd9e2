// Terrain pass 2: the surface table, normal and height per texel. The normal of the height
// field z = h(x, y) is (−∂h/∂x, −∂h/∂y, 1) normalised (x east, y north, z up, all in km),
// with the derivatives by central differences of the heightmap (one-sided at its edges): the
// correct normal of the surface itself, with no tangent frame to get wrong.
// #import common/terrain.wgsl

@group(0) @binding(0) var<uniform> terrain: TerrainParams;
@group(0) @binding(1) var<storage, read> heights: array<f32>;
@group(0) @binding(2) var<storage, read_write> surface: array<vec4<f32>>;

fn height_at(x: u32, y: u32) -> f32 {
    return heights[x + terrain.heightmap_size * y];
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = terrain.heightmap_size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    let spacing = terrain.extent_km / f32(size);
    let x0 = max(id.x, 1u) - 1u;
    let x1 = min(id.x + 1u, size - 1u);
    let y0 = max(id.y, 1u) - 1u;
    let y1 = min(id.y + 1u, size - 1u);
    let slope_x = (height_at(x1, id.y) - height_at(x0, id.y)) / (f32(x1 - x0) * spacing);
    let slope_y = (height_at(id.x, y1) - height_at(id.x, y0)) / (f32(y1 - y0) * spacing);
    surface[id.x + size * id.y] = vec4<f32>(normalize(vec3<f32>(-slope_x, -slope_y, 1.0)), height_at(id.x, id.y));
}
