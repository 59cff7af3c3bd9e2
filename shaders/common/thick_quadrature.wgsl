// How the single- and multiple-scattering passes integrate a view ray where the exponential rule
// is on (EXPONENTIAL_QUADRATURE: `BakeSettings::exponential_quadrature_for`), in one place for the
// passes that must agree on it: scattering_density.wgsl stores J_n, multiple_scattering.wgsl
// integrates it, geometric_tail.wgsl adds up its tail, single_scattering.wgsl integrates the sun's
// light the same way.
//
// The integrals are taken in the view ray's optical depth τ rather than its length s:
// ∫ T q ds = ∫ e^{−τ} (q / σ_ext) dτ, with σ_ext = dτ/ds the extinction coefficient and q the
// source (the scattering density J_n, or the sun's light times the scattering coefficients), by
// optical_step_weights (common/atmosphere.wgsl): e^{−τ} exactly, q / σ_ext, the light scattered
// per unit optical depth, linear within a step. So the density table holds J_n / σ_ext(r) under
// this rule, and J_n itself under Simpson's.
//
// A step over which the extinction changes by more than e^{SUB_STEP_LOG_CHANGE} is cut into
// sub-steps, each a step of the same rule with its own table lookups (ray_sub_steps): on rays
// sampled every 1.2 km a fog of 100 m scale height falls by e^{12} from one sample to the next,
// its optical depth lies in the step's first tenth, and where it overlays the Rayleigh sky the
// share of each constituent in q / σ_ext swings from one end of the step to the other. Simpson's
// rule integrated that fog's light 3.6 times too large (single scattering at the ground looking
// up), and the orders grew by 2 to 6 a step instead of fading (docs/bake.md, "Thick
// atmospheres"). The cut is decided per ray (from the analytic extinction at the step's ends and
// middle), so every lane of a workgroup, one ray's texels, takes the same branch.
// #import common/lut_tables.wgsl
// #import common/scattering_of_atmosphere.wgsl
// #import common/scattering_variant.wgsl

// The largest change of ln σ_ext a sub-step is left with, and the most sub-steps a step is cut
// into.
const SUB_STEP_LOG_CHANGE: f32 = 1.0;
const MAX_SUB_STEPS: u32 = 32u;
// The share of the extinction, at the denser end of a step, from which a constituent's own
// change over the step counts (a layer over smoother air: a haze of 100 m scale height under the
// Earth's Rayleigh air changes the total extinction by e^{1.6} over a vertical step of 1.5 km,
// itself by e^{15}); the bake's choice of this rule reads it too
// (`BakeSettings::largest_step_extinction_change`).
const LAYER_SHARE: f32 = 0.1;

// σ_ext(h), the extinction coefficient of every constituent (per km) at altitude_km, as the
// density table divides by it: at least 10⁻³⁰ per km (the density is zero wherever the
// extinction is, since scattering is part of it).
fn density_extinction_at(altitude_km: Length) -> Spectrum4 {
    return max(extinction_of_atmosphere_at(altitude_km), Spectrum4(1e-30));
}

// The optical depth of a step of length h_km between two nodes whose extinction coefficients
// are extinction_start and extinction_end (per km), as the rule weighs the step's source:
// h · (σ₁ − σ₀) / ln(σ₁/σ₀), the logarithmic mean, exact where the extinction is exponential
// along the step, h σ where it is constant. Computed from the atmosphere rather than as the
// difference of the transmittance table's depths at the two nodes: on a step thin against the
// depth to it that difference is f32 rounding and the table's interpolation, and a source
// weighed by it inherited both (the exponent e^{−τ} still comes from the table).
fn step_optical_depth(extinction_start: Spectrum4, extinction_end: Spectrum4, h_km: Length) -> Spectrum4 {
    let log_ratio = log(extinction_end) - log(extinction_start);
    let close = abs(log_ratio) < Spectrum4(1e-3);
    let logarithmic_mean = (extinction_end - extinction_start) / select(log_ratio, Spectrum4(1.0), close);
    return h_km * select(logarithmic_mean, 0.5 * (extinction_start + extinction_end), close);
}

// What the density table stores for a density J (per km per sr) at altitude_km.
fn stored_density(density: Spectrum4, altitude_km: Length) -> Spectrum4 {
    if (EXPONENTIAL_QUADRATURE) {
        return density / density_extinction_at(altitude_km);
    }
    return density;
}

// The density J (per km per sr) of a texel the density table stores at altitude_km.
fn density_of_stored(stored: Spectrum4, altitude_km: Length) -> Spectrum4 {
    if (EXPONENTIAL_QUADRATURE) {
        return stored * density_extinction_at(altitude_km);
    }
    return stored;
}

// Radius (km) at distance d along the ray from (r, μ).
fn radius_along(r: Length, mu: Number, d: Length) -> Length {
    return clamp_radius(sqrt(max(d * d + 2.0 * r * mu * d + r * r, 0.0)));
}

// How far a step's extinction strays from a straight line, as the change of ln σ_ext over the
// step of the exponential that strays as far: the largest among the constituents c that carry at
// least LAYER_SHARE of the extinction at an end or the middle, in the channel that strays most.
// A profile exponential along the step, σ(t) = σ₀ e^{−L t}, stands off its chord at the middle
// by b = (1 − e^{−L/2})² / 2 of σ₀, so L = −2 ln(1 − √(2b)) with b measured. A straight profile
// counts as no change at all, however far it falls (the Earth's ozone tent on either side of its
// peak), and a constituent absent at one of the three does not count (the tent's ends at 10 and
// 40 km, where it meets zero at a kink; a layer that ends within a step is integrated as it is).
fn step_extinction_change(altitudes_km: vec3<f32>) -> f32 {
    var totals = array<Spectrum4, 3>(Spectrum4(0.0), Spectrum4(0.0), Spectrum4(0.0));
    for (var k = 0u; k < 3u; k++) {
        totals[k] = extinction_at(altitudes_km[k]);
    }
    var bend = 0.0;
    for (var index = 0u; index < atmosphere.constituent_count; index++) {
        let constituent = atmosphere.constituents[index];
        let coefficient = constituent.scattering_per_km + constituent.absorption_per_km;
        var extinction = array<Spectrum4, 3>();
        var share = Spectrum4(0.0);
        for (var k = 0u; k < 3u; k++) {
            extinction[k] = coefficient * constituent_density(index, altitudes_km[k]);
            share = max(share, extinction[k] / max(totals[k], Spectrum4(1e-30)));
        }
        let largest = max(max(extinction[0], extinction[1]), extinction[2]);
        let smallest = min(min(extinction[0], extinction[1]), extinction[2]);
        let off_chord = abs(extinction[1] - 0.5 * (extinction[0] + extinction[2])) / max(largest, Spectrum4(1e-30));
        let counted = select(Spectrum4(0.0), off_chord, (smallest > Spectrum4(0.0)) & (share >= Spectrum4(LAYER_SHARE)));
        bend = max(bend, max(max(counted.x, counted.y), max(counted.z, counted.w)));
    }
    return -2.0 * log(max(1.0 - sqrt(2.0 * min(bend, 0.5)), 1e-6));
}

// Where a pass's walk along a ray's nodes is: node `node` (1 to sub_steps) of step `step`, the
// ray's first node (distance 0) being before the walk. The single- and multiple-scattering passes
// walk their rays so: `var cursor = RayCursor(0u, 0u, 0u);` then
// `while (ray_cursor_advance(&cursor, …)) { let node = ray_node(…, cursor, dx); … }`.
struct RayCursor {
    step: u32,
    node: u32,
    sub_steps: u32,
}

// Moves the cursor to the next node of the ray from (r, μ) over `steps` steps of dx, each cut
// as ray_sub_steps says; false past the ray's last node.
fn ray_cursor_advance(cursor: ptr<function, RayCursor>, r: Length, mu: Number, steps: u32, dx: Length) -> bool {
    if ((*cursor).node == (*cursor).sub_steps) {
        if ((*cursor).sub_steps != 0u) {
            (*cursor).step += 1u;
        }
        if ((*cursor).step >= steps) {
            return false;
        }
        (*cursor).sub_steps = ray_sub_steps(r, mu, f32((*cursor).step) * dx, dx);
        (*cursor).node = 0u;
    }
    (*cursor).node += 1u;
    return true;
}

// The cursor's node on the ray from (r, μ) sampled every dx: its distance and radius, and the
// length of the sub-step that ends there.
struct RayNode {
    distance: Length,
    radius: Length,
    length: Length,
}

fn ray_node(r: Length, mu: Number, cursor: RayCursor, dx: Length) -> RayNode {
    let distance = (f32(cursor.step) + f32(cursor.node) / f32(cursor.sub_steps)) * dx;
    return RayNode(distance, radius_along(r, mu, distance), dx / f32(cursor.sub_steps));
}

// Sub-steps of the step [d, d + dx] of the ray from (r, μ): enough that each constituent's
// extinction changes by at most e^{SUB_STEP_LOG_CHANGE} over each where it is exponential in the
// distance (step_extinction_change), at most MAX_SUB_STEPS; 1 where it is smooth or straight, as
// on every step of a slab of constant density.
fn ray_sub_steps(r: Length, mu: Number, d: Length, dx: Length) -> u32 {
    if (!SUB_STEPS) {
        return 1u;
    }
    let bottom = atmosphere.bottom_radius_km;
    let altitudes = vec3<f32>(radius_along(r, mu, d), radius_along(r, mu, d + 0.5 * dx), radius_along(r, mu, d + dx)) - vec3<f32>(bottom);
    return clamp(u32(ceil(step_extinction_change(altitudes) / SUB_STEP_LOG_CHANGE)), 1u, MAX_SUB_STEPS);
}
