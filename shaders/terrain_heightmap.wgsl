// Terrain pass 1: the heightmap, one texel per invocation: terrain_height_km at each texel
// centre (km).
// #import common/terrain.wgsl

@group(0) @binding(0) var<uniform> terrain: TerrainParams;
@group(0) @binding(1) var<storage, read_write> heights: array<f32>;

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = terrain.heightmap_size;
    if (id.x >= size || id.y >= size) {
        return;
    }
    heights[id.x + size * id.y] = terrain_height_km(heightmap_texel_position(id.xy, terrain), terrain);
}
