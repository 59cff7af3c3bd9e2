// The f16 copy of a table (bake.*_precision = "f16"): each f32 texel of `source` rounded to
// IEEE binary16 and packed as four halves in two u32 (common/half_precision.wgsl), which the
// frame passes read. The bake itself keeps working in f32: the orders accumulate in it, and
// halves would lose the small late orders to rounding.
//
// Values are clamped to [0, 65504] first, the largest finite half: WGSL leaves the packing of a
// value outside the half range indeterminate, and an optical depth above 65504 is a
// transmittance of exactly 0 in f32 anyway. Tables are non-negative (tested), so the lower
// bound changes nothing but guards the sign bit.

@group(0) @binding(0) var<storage, read> source: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> packed: array<vec2<u32>>;

const WORKGROUP_SIZE: u32 = 256u;
const LARGEST_HALF: f32 = 65504.0;

// One texel per invocation; the dispatch is two-dimensional so that tables of more than
// 65535 workgroups fit (src/bake/mod.rs: pack_f16_groups).
@compute @workgroup_size(256, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let index = id.x + id.y * groups.x * WORKGROUP_SIZE;
    if (index >= arrayLength(&source)) {
        return;
    }
    let texel = clamp(source[index], vec4<f32>(0.0), vec4<f32>(LARGEST_HALF));
    packed[index] = vec2<u32>(pack2x16float(texel.xy), pack2x16float(texel.zw));
}
