// The extinction coefficient (per km) at an altitude, as the transmittance pass integrates it:
// this file's general form reads every constituent's profile from the atmosphere uniform. The
// bake composes that pass with a module generated for its atmosphere in this file's place
// (`bake::specialise::extinction_module`), where each profile's layers are literals and the
// constituents that extinguish nothing are left out, so the driver compiles the densities as
// constants instead of walking the layer arrays in every sample (the transmittance pass 256 × 64
// at 500 samples: 600 → 200 ms on lavapipe); the coefficients stay in the uniform.
// #import common/atmosphere_bindings.wgsl

fn extinction_along_ray(altitude_km: Length) -> Spectrum4 {
    return extinction_at(altitude_km);
}
