// The scattering that single scattering integrates along a view ray, per table: at an altitude,
// table_scattering_at(altitude_km) sums β_s,c d_c(h) (per km) over the constituents whose phase
// is their table's own (has_table_phase), those of table A in `a`, those of table B in `b`.
// This file's general form reads every constituent and its profile from the atmosphere uniform
// in each call. The bake composes single scattering with a module generated for its atmosphere
// in this file's place (`bake::specialise::scattering_module`), whose sums name only the
// constituents that scatter, each density a chain of its layers with their terms as literals,
// and read the coefficients from the uniform at constant indices: on lavapipe the general
// loop's reads at an index that varies are gathers, lane by lane, in every sample.
// #import common/atmosphere_bindings.wgsl

struct TableScattering {
    a: Spectrum4,
    b: Spectrum4,
}

fn table_scattering_at(altitude_km: Length) -> TableScattering {
    var scattering = TableScattering(Spectrum4(0.0), Spectrum4(0.0));
    for (var index = 0u; index < atmosphere.constituent_count; index++) {
        let constituent = atmosphere.constituents[index];
        if (has_table_phase(constituent)) {
            let coefficient = constituent.scattering_per_km * constituent_density(index, altitude_km);
            if (constituent.scattering_table == 0u) {
                scattering.a += coefficient;
            } else {
                scattering.b += coefficient;
            }
        }
    }
    return scattering;
}

// The extinction coefficient (per km) of every constituent at altitude_km, as the rule in
// optical depth divides by it (common/thick_quadrature.wgsl): extinction_at here, and in the
// generated module a sum of the constituents that extinguish, their densities as literals.
fn extinction_of_atmosphere_at(altitude_km: Length) -> Spectrum4 {
    return extinction_at(altitude_km);
}
