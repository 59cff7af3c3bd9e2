// The extinction that the transmittance pass integrates along a ray, as a running sum: the pass
// starts it with column_start(), adds each sample with column_add(sum, altitude, length) (the
// altitude in km, the sample's quadrature length in km) and reads the optical depth τ of the
// sum with optical_depth_of_column(sum). This file's general form sums the extinction
// coefficient itself, Σ_k Σ_c β_ext,c d_c(h_k) Δs_k, reading every constituent's profile from
// the atmosphere uniform. The bake composes the pass with a module generated for its
// atmosphere in this file's place (`bake::specialise::extinction_module`), whose profiles'
// layers are literals and whose sum is one column density per constituent that extinguishes
// something, Σ_k d_c(h_k) Δs_k (km), times β_ext,c only at the end, as Bruneton 2017 integrates
// one optical length per profile (ComputeOpticalLengthToTopAtmosphereBoundary): the driver
// compiles the densities as constants, and a sample adds four numbers instead of four per
// constituent.
// #import common/atmosphere_bindings.wgsl

// The running sum: here the optical depth itself, per channel.
alias ColumnSum = Spectrum4;

fn column_start() -> ColumnSum {
    return Spectrum4(0.0);
}

// The sum with the extinction at `altitude_km` over `length_km` added.
fn column_add(sum: ColumnSum, altitude_km: Length, length_km: Length) -> ColumnSum {
    return sum + extinction_at(altitude_km) * length_km;
}

// The optical depth (dimensionless) of the sum.
fn optical_depth_of_column(sum: ColumnSum) -> Spectrum4 {
    return sum;
}
