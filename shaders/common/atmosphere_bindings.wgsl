// Bind group 0 of every pass that reads the atmosphere: the one binding-number map.
//   binding 0: AtmosphereParams (the planet, the sun, the constituents and their layers), a
//              uniform (common/atmosphere_uniform.wgsl), or in the frame passes a read-only
//              storage buffer (common/atmosphere_storage.wgsl, composed in its place:
//              `gpu::shader::AtmosphereBinding`)
// #import common/atmosphere.wgsl
// #import common/atmosphere_uniform.wgsl

// Whether the constituent scatters with its table's own phase, so that its phase ratio is 1
// for every ν (Rayleigh-like ones in table A; table B's defining phase in table B).
fn has_table_phase(constituent: Constituent) -> bool {
    return constituent.phase_is_tables == 1u;
}

// Relative density of constituent `index` at altitude_km above the ground: the formula of the
// layer that holds the altitude (layers stack from the ground up; the last is unbounded).
fn constituent_density(index: u32, altitude_km: Length) -> Number {
    let constituent = atmosphere.constituents[index];
    var layer_start_km: Length = 0.0;
    for (var layer_index = 0u; layer_index < constituent.layer_count; layer_index++) {
        let layer = atmosphere.layers[constituent.first_layer + layer_index];
        let is_last = layer_index + 1u == constituent.layer_count;
        if (is_last || altitude_km < layer_start_km + layer.width_km) {
            return layer_density(layer, altitude_km);
        }
        layer_start_km += layer.width_km;
    }
    return 0.0;
}

// Extinction coefficient (per km) of all constituents at altitude_km.
fn extinction_at(altitude_km: Length) -> Spectrum4 {
    var extinction = Spectrum4(0.0);
    for (var index = 0u; index < atmosphere.constituent_count; index++) {
        let constituent = atmosphere.constituents[index];
        extinction += (constituent.scattering_per_km + constituent.absorption_per_km) * constituent_density(index, altitude_km);
    }
    return extinction;
}

// Scattering coefficient (per km) of all constituents at altitude_km.
fn scattering_at(altitude_km: Length) -> Spectrum4 {
    var scattering = Spectrum4(0.0);
    for (var index = 0u; index < atmosphere.constituent_count; index++) {
        scattering += atmosphere.constituents[index].scattering_per_km * constituent_density(index, altitude_km);
    }
    return scattering;
}
