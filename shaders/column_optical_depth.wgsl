// The GPU self-test: vertical optical depth of each constituent between the ground and a set of
// altitudes, integrated layer by layer with Simpson's rule. Checked on the CPU against closed
// forms (exponential: β H (1 − exp(−Z/H)); tent: β · half width), so the whole path — uniforms,
// storage arrays, a compute dispatch, readback — is tested end to end.
// #import common/atmosphere_bindings.wgsl

struct ColumnParams {
    // Number of column tops.
    column_count: u32,
    // Simpson intervals per layer segment (even).
    intervals_per_layer: u32,
    _padding0: u32,
    _padding1: u32,
}

@group(1) @binding(0) var<uniform> column: ColumnParams;
// Altitude of each column's top, km above the ground.
@group(1) @binding(1) var<storage, read> column_tops_km: array<f32>;
// Output: optical depth of constituent c for column i at index i · constituent_count + c.
@group(1) @binding(2) var<storage, read_write> optical_depths: array<Spectrum4>;

// ∫ of one layer's density formula over [from_km, to_km], composite Simpson rule. The layer's
// own formula is used at both ends, so a profile that jumps at a boundary is integrated right.
fn simpson_layer_density(layer: DensityLayer, from_km: Length, to_km: Length, intervals: u32) -> f32 {
    let steps = simpson_steps(intervals);
    let width = (to_km - from_km) / f32(steps);
    var sum = 0.0;
    for (var step = 0u; step <= steps; step++) {
        sum += simpson_weight(step, steps) * layer_density(layer, from_km + f32(step) * width);
    }
    return sum * width;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let column_index = id.x;
    if (column_index >= column.column_count) {
        return;
    }
    let top_km = column_tops_km[column_index];
    for (var index = 0u; index < atmosphere.constituent_count; index++) {
        let constituent = atmosphere.constituents[index];
        // Integrate each layer's part of [0, top] on its own: the profile is only piecewise smooth.
        var column_density: f32 = 0.0;
        var layer_start_km: Length = 0.0;
        for (var layer_index = 0u; layer_index < constituent.layer_count; layer_index++) {
            let layer = atmosphere.layers[constituent.first_layer + layer_index];
            let is_last = layer_index + 1u == constituent.layer_count;
            let layer_end_km = select(layer_start_km + layer.width_km, top_km, is_last);
            let from_km = min(layer_start_km, top_km);
            let to_km = min(layer_end_km, top_km);
            if (to_km > from_km) {
                column_density += simpson_layer_density(layer, from_km, to_km, column.intervals_per_layer);
            }
            layer_start_km = layer_end_km;
        }
        let extinction = constituent.scattering_per_km + constituent.absorption_per_km;
        optical_depths[column_index * atmosphere.constituent_count + index] = extinction * column_density;
    }
}
