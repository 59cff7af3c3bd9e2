// What the single- and multiple-scattering passes are compiled for, as constants, so that the
// driver unrolls the texel loops and drops the phase ratios' loop where it is not needed (as
// override constants: 5–10 % slower on lavapipe). The bake composes the
// passes with this file generated for the table and the atmosphere being baked
// (`bake::specialise::scattering_variant_module`); these values are what validation and a
// composition without the bake see.
//   INVOCATIONS: a workgroup's invocations (the bake reads it from this file:
//     `bake::specialise::scattering_invocations`).
//   TEXELS_PER_INVOCATION: texels of the ν·μs row each invocation adds up, 1 to 4
//     (`bake::specialise::RowSplit`: the fewest that cover the row with few to spare).
//   WITH_PHASE_RATIOS: whether some scattering constituent's phase is not its table's, so that
//     single scattering needs its ratio at each texel's ν (`AtmosphereGpu::has_phase_ratios`;
//     none in the presets). Compiled in but skipped, that loop slowed every bake's pass by half.
//   EXPONENTIAL_QUADRATURE: whether the view rays are integrated in optical depth, with
//     sub-steps across thin layers (common/thick_quadrature.wgsl), for atmospheres with
//     optically thick steps or layers thin against them, or by Simpson's rule
//     (`BakeSettings::exponential_quadrature_for`); the density passes store J as it says.
//   SUB_STEPS: whether that rule looks for thin layers to cut its steps at
//     (`BakeSettings::sub_steps_for`).
const INVOCATIONS: u32 = 64u;
const TEXELS_PER_INVOCATION: u32 = 4u;
const WITH_PHASE_RATIOS: bool = true;
const EXPONENTIAL_QUADRATURE: bool = true;
const SUB_STEPS: bool = true;
