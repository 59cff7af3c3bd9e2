// The physical model on the GPU: types and pure functions. Lengths in kilometres, coefficients
// per kilometre. The structs mirror src/gpu/uniforms.rs member for member (a test checks the
// offsets); the phase-function codes mirror PhaseFunction::gpu_code.

// Dimensional vocabulary, after Bruneton 2017's definitions.glsl.
alias Length = f32;          // kilometres
alias Number = f32;          // dimensionless
alias Angle = f32;           // radians
alias InverseLength = f32;   // per kilometre
alias Spectrum4 = vec4<f32>; // one value per channel, four channels

const PI: f32 = 3.14159265358979;

const PHASE_ISOTROPIC: u32 = 0u;
const PHASE_RAYLEIGH: u32 = 1u;
const PHASE_CORNETTE_SHANKS: u32 = 2u;
const PHASE_HENYEY_GREENSTEIN: u32 = 3u;

struct DensityLayer {
    width_km: Length,
    exp_term: Number,
    exp_scale_per_km: InverseLength,
    linear_term_per_km: InverseLength,
    constant_term: Number,
    _padding0: f32,
    _padding1: f32,
    _padding2: f32,
}

struct Constituent {
    scattering_per_km: Spectrum4,
    absorption_per_km: Spectrum4,
    phase_kind: u32,
    phase_g: Number,
    first_layer: u32,
    layer_count: u32,
    // Which single-scattering table holds it: 0 (A, Rayleigh phase at lookup) or 1 (B).
    scattering_table: u32,
    // 1 when its phase is its table's render-time phase (Rayleigh for A, LutLayout.phase_b for
    // B): its phase ratio is 1 at every ν.
    phase_is_tables: u32,
    _padding1: u32,
    _padding2: u32,
}

// Capacity of the atmosphere uniform: MAX_CONSTITUENTS and MAX_DENSITY_LAYERS, generated from
// atmosphere::MAX_CONSTITUENTS and MAX_DENSITY_LAYERS (which Atmosphere::validate enforces) by
// `gpu::shader::generated_module`.
// #import common/capacities.wgsl

// The whole atmosphere in one uniform block: the planet and the sun, then the constituents and
// every constituent's layers (constituent c owns layers first_layer .. first_layer +
// layer_count). A uniform rather than storage arrays: lavapipe (Mesa 22.3) loads a storage
// buffer lane by lane, and a sample loop that read the constituents from storage spent 28 times
// as long as one with constants (measured on the transmittance pass, 256 × 64 texels).
struct AtmosphereParams {
    solar_irradiance: Spectrum4,
    ground_albedo: Spectrum4,
    bottom_radius_km: Length,
    top_radius_km: Length,
    sun_angular_radius_rad: Angle,
    constituent_count: u32,
    constituents: array<Constituent, MAX_CONSTITUENTS>,
    layers: array<DensityLayer, MAX_DENSITY_LAYERS>,
}

// Relative density of one layer's formula at altitude_km above the ground (Bruneton 2017,
// GetLayerDensity): clamp(a·exp(b·h) + c·h + d, 0, 1). The exponent is bounded so a growing
// exponential cannot overflow to infinity (drivers may assume no Inf exists).
fn layer_density(layer: DensityLayer, altitude_km: Length) -> Number {
    let exponent = min(layer.exp_scale_per_km * altitude_km, 64.0);
    let density = layer.exp_term * exp(exponent) + layer.linear_term_per_km * altitude_km + layer.constant_term;
    return clamp(density, 0.0, 1.0);
}

// Phase function (per steradian) for the cosine of the scattering angle; each integrates to 1
// over the sphere. Cornette & Shanks 1992 eq. 4; Henyey & Greenstein 1941.
fn phase_function(kind: u32, g: Number, cos_theta: Number) -> f32 {
    let mu = clamp(cos_theta, -1.0, 1.0);
    if (kind == PHASE_RAYLEIGH) {
        return 3.0 / (16.0 * PI) * (1.0 + mu * mu);
    }
    if (kind == PHASE_ISOTROPIC) {
        return 1.0 / (4.0 * PI);
    }
    // (1 + g² − 2gμ) ≥ (1 − |g|)² > 0 for |g| < 1; bounded below all the same.
    let base = max(1.0 + g * g - 2.0 * g * mu, 1e-12);
    let denominator = base * sqrt(base);
    if (kind == PHASE_CORNETTE_SHANKS) {
        return 3.0 / (8.0 * PI) * (1.0 - g * g) / (2.0 + g * g) * (1.0 + mu * mu) / denominator;
    }
    return (1.0 - g * g) / (4.0 * PI * denominator);
}

// phase_function for four cosines at once (the scattering density's four texels).
fn phase_function4(kind: u32, g: Number, cos_theta: vec4<f32>) -> vec4<f32> {
    let mu = clamp(cos_theta, vec4<f32>(-1.0), vec4<f32>(1.0));
    if (kind == PHASE_RAYLEIGH) {
        return 3.0 / (16.0 * PI) * (vec4<f32>(1.0) + mu * mu);
    }
    if (kind == PHASE_ISOTROPIC) {
        return vec4<f32>(1.0 / (4.0 * PI));
    }
    let base = max(vec4<f32>(1.0 + g * g) - 2.0 * g * mu, vec4<f32>(1e-12));
    let inverse_denominator = inverseSqrt(base) / base;
    if (kind == PHASE_CORNETTE_SHANKS) {
        return 3.0 / (8.0 * PI) * (1.0 - g * g) / (2.0 + g * g) * (vec4<f32>(1.0) + mu * mu) * inverse_denominator;
    }
    return (1.0 - g * g) / (4.0 * PI) * inverse_denominator;
}

// Composite Simpson's rule along a ray: the number of steps for `samples` requested (rounded up
// to even, at least 2) and the weight of sample i = 0…steps in units of the step length
// (1/3, 4/3, 2/3, …, 4/3, 1/3). Its error falls as h⁴ where the trapezoid's falls as h²: on an
// exponential of scale height H sampled every h, (h/H)⁴/180 against (h/H)²/12, which is what
// matters for aerosols (H ≈ 1.2 km) on rays of tens of kilometres and 50 samples.
fn simpson_steps(samples: u32) -> u32 {
    let steps = max(samples, 2u);
    return steps + (steps & 1u);
}

fn simpson_weight(i: u32, steps: u32) -> f32 {
    if (i == 0u || i == steps) {
        return 1.0 / 3.0;
    }
    return select(2.0 / 3.0, 4.0 / 3.0, (i & 1u) == 1u);
}

// The moments of an exponential over one step of a ray integral, for the rule in optical depth
// (optical_step_weights, below; common/thick_quadrature.wgsl). Where a step is optically thick
// (a thick medium, or any near-horizontal ray of a thin shell: 223 optical depths along a
// horizontal ray at the top of a τ = 5, 10 km slab on a 10⁴ km planet, 4.5 a step of 50), T
// falls by orders of magnitude within the step and Simpson's first weight, h/3, stands for
// ∫ e^{−τ} ds = 1/β_ext: the radiance came out τ_step/3 times too large, and each order of
// scattering inherited the excess and multiplied it (docs/bake.md, "Thick atmospheres"). So the
// transmittance is integrated exactly as an exponential within each step, through its nodes.
// The exponent may fall along a step (the sun's path shortening faster than the view ray
// lengthens, in single scattering): the step is then taken from its end (step_moments), so that
// no factor of the weights exceeds 1 (taken from its start, e^{+τ} overflowed f32 in a fog and
// 0 × ∞ left NaN in single scattering).

// I_n(a) = ∫₀¹ tⁿ e^{−a t} dt for n = 0, 1, 2, per channel: I₀ = (1 − e^{−a})/a,
// I₁ = (1 − (1 + a) e^{−a})/a², I₂ = (2 − (a² + 2a + 2) e^{−a})/a³; below |a| = 1/2 these cancel in
// f32, so their Taylor series Σ_k (−a)^k / (k! (n + k + 1)) (to a⁷; the first term left out is
// below 4·10⁻⁷) take over; for a ≥ 0 (step_moments takes a step from its more transparent end).
fn exponential_moments(a: Spectrum4) -> array<Spectrum4, 3> {
    let series_0 = 1.0 + a * (-1.0 / 2.0 + a * (1.0 / 6.0 + a * (-1.0 / 24.0 + a * (1.0 / 120.0 + a * (-1.0 / 720.0 + a * (1.0 / 5040.0 + a * (-1.0 / 40320.0)))))));
    let series_1 = 1.0 / 2.0 + a * (-1.0 / 3.0 + a * (1.0 / 8.0 + a * (-1.0 / 30.0 + a * (1.0 / 144.0 + a * (-1.0 / 840.0 + a * (1.0 / 5760.0 + a * (-1.0 / 45360.0)))))));
    let series_2 = 1.0 / 3.0 + a * (-1.0 / 4.0 + a * (1.0 / 10.0 + a * (-1.0 / 36.0 + a * (1.0 / 168.0 + a * (-1.0 / 960.0 + a * (1.0 / 6480.0 + a * (-1.0 / 50400.0)))))));
    let small = abs(a) < Spectrum4(0.5);
    // The Earth's steps are thin in every channel: the closed forms are skipped (every lane of a
    // workgroup weighs the same ray, so the branch is uniform).
    if (all(small)) {
        return array<Spectrum4, 3>(series_0, series_1, series_2);
    }
    let decay = exp(-a);
    let inverse = 1.0 / select(a, Spectrum4(1.0), small);
    let closed_0 = (1.0 - decay) * inverse;
    let closed_1 = (1.0 - (1.0 + a) * decay) * inverse * inverse;
    let closed_2 = (2.0 - (a * a + 2.0 * a + 2.0) * decay) * inverse * inverse * inverse;
    return array<Spectrum4, 3>(select(closed_0, series_0, small), select(closed_1, series_1, small), select(closed_2, series_2, small));
}

// ∫₀¹ tⁿ e^{−(p + (q − p) t)} dt for n = 0, 1, 2: the moments of one step whose optical depth
// runs from p at its start to q at its end (both ≥ 0), taken from the step's more transparent
// end, so that no factor exceeds 1: e^{−p} I_n(q − p) where the depth grows, and where it falls
// e^{−q} ∫₀¹ tⁿ e^{−(p − q)(1 − t)} dt = e^{−q} (I₀, I₀ − I₁, I₀ − 2I₁ + I₂)(p − q).
fn step_moments(p: Spectrum4, q: Spectrum4) -> array<Spectrum4, 3> {
    let falling = q < p;
    let moments = exponential_moments(abs(q - p));
    let base = exp(-min(p, q));
    let reversed_1 = moments[0] - moments[1];
    let reversed_2 = moments[0] - 2.0 * moments[1] + moments[2];
    return array<Spectrum4, 3>(base * moments[0], base * select(moments[1], reversed_1, falling), base * select(moments[2], reversed_2, falling));
}

// The exponential rule in optical depth (common/thick_quadrature.wgsl): the weights of one step
// of a ray integral ∫ e^{−E} f dτ over the view ray's optical depth τ, Δτ = view_depth_step ≥ 0
// over the step, where the exponent E runs linearly from exponent_start to exponent_end (the
// view ray's optical depth to the step's nodes, plus the sun's path's in single scattering) and
// the source f (light scattered per unit optical depth) linearly between its nodes:
//   ∫ ≈ Δτ (f_a (M₀ − M₁) + f_b M₁),  M_n = ∫₀¹ tⁿ e^{−(E_a + (E_b − E_a) t)} dt (step_moments).
// Exact for a source constant over the step, whatever the extinction does within it; both
// weights are positive. Returns the weights of f_a and f_b.
fn optical_step_weights(view_depth_step: Spectrum4, exponent_start: Spectrum4, exponent_end: Spectrum4) -> array<Spectrum4, 2> {
    let moments = step_moments(exponent_start, exponent_end);
    return array<Spectrum4, 2>(view_depth_step * (moments[0] - moments[1]), view_depth_step * moments[1]);
}

// ∫₀^Δt e^{−σ_t s} ds = (1 − e^{−σ_t Δt}) / σ_t for a step of length dt_km through a medium of
// constant extinction (per km), per channel (Hillaire 2015). Where σ_t Δt is small, 1 − e^{−x}
// cancels to f32's rounding, so the series Δt (1 − x/2 + x²/6) takes over.
fn step_integral(extinction: Spectrum4, dt_km: Length) -> Spectrum4 {
    let x = extinction * dt_km;
    let series = dt_km * (Spectrum4(1.0) - 0.5 * x + x * x / 6.0);
    let exact = (Spectrum4(1.0) - exp(-x)) / max(extinction, Spectrum4(1e-30));
    return select(exact, series, x < Spectrum4(1e-3));
}
