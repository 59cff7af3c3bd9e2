//! Optically thick and thin-shell atmospheres: the tables' orders conserve energy, and converge
//! toward the f64 reference (tests/HARD_CASES.md, "Thick and thin-shell atmospheres").
//!
//! A conservative slab (single-scattering albedo 1) over a black ground loses light only
//! through its two boundaries, so the light it sends out, reflected at the top plus transmitted
//! at the bottom (diffuse and direct), is at most the sunlight it receives, μ₀ per unit solar
//! irradiance, and each order of scattering adds less than the one before once the light has
//! spread through the layer. Both are read from the tables here: the fluxes are hemispheric
//! integrals of the tables' radiance (the CPU sampler, `LutData::sky_radiance`) at the top and
//! at the ground.

use crate::common;
use glam::DVec3;
use skylut::atmosphere::{slab, Atmosphere, PhaseFunction};
use skylut::bake::{BakeSettings, Baker};
use skylut::lut::LutData;
use skylut::reference::geometry::direction_from_angles;

/// Radius of the tables' stand-in for a plane-parallel slab: 10⁴ km under the 10 km layer
/// (f32 kilometres hold this radius; the slab preset's 10¹¹ m do not).
const SLAB_STAND_IN_RADIUS_M: f64 = 1.0e7;

/// A 10 km slab of vertical optical depth `tau` and single-scattering albedo `albedo`, Rayleigh
/// phase, on the stand-in planet, over a ground of albedo `ground`.
pub fn slab_stand_in(tau: f64, albedo: f64, ground: f64) -> Atmosphere {
    let mut atmosphere = slab(tau, albedo, PhaseFunction::Rayleigh, ground);
    let thickness = atmosphere.top_radius_m - atmosphere.bottom_radius_m;
    atmosphere.bottom_radius_m = SLAB_STAND_IN_RADIUS_M;
    atmosphere.top_radius_m = SLAB_STAND_IN_RADIUS_M + thickness;
    atmosphere
}

/// Small tables for a thin shell: μ rows warped (`mu_warp` 10), the orders given, no tail.
pub fn slab_settings(orders: u32) -> BakeSettings {
    let mut settings = common::small_bake_settings();
    settings.multiple_scattering_transfer = false;
    settings.scattering_size = [4, 32, 64, 16];
    settings.scattering_orders = orders;
    settings.mu_warp = 10.0;
    settings
}

/// The slab's fluxes per unit solar irradiance from the tables, for the sun at zenith cosine
/// `sun_mu`: (reflected at the top, diffuse transmitted at the ground), each ∫ L |μ| dω over its
/// hemisphere by the midpoint rule, 48 cosines by 24 azimuths (the radiance is symmetric about
/// the sun's vertical plane, so the azimuths cover [0, π] and count twice).
pub fn slab_fluxes(data: &LutData, atmosphere: &Atmosphere, sun_mu: f64) -> (f64, f64) {
    let thickness = atmosphere.top_radius_m - atmosphere.bottom_radius_m;
    let sun = direction_from_angles(sun_mu.acos(), 0.0);
    let top = DVec3::new(0.0, 0.0, atmosphere.top_radius_m - 1e-3 * thickness);
    let ground = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m);
    let (cosines, azimuths) = (48, 24);
    let d_mu = 1.0 / cosines as f64;
    let d_phi = std::f64::consts::PI / azimuths as f64;
    let (mut reflected, mut transmitted) = (0.0, 0.0);
    for i in 0..cosines {
        let mu = (i as f64 + 0.5) * d_mu;
        for k in 0..azimuths {
            let phi = (k as f64 + 0.5) * d_phi;
            let weight = 2.0 * mu * d_mu * d_phi;
            let (up, _) = data.sky_radiance(ground, direction_from_angles(mu.acos(), phi), sun);
            let (down, _) = data.sky_radiance(top, direction_from_angles((-mu).acos(), phi), sun);
            transmitted += weight * up[0];
            reflected += weight * down[0];
        }
    }
    (reflected, transmitted)
}

/// The slab's light out over its light in: (reflected + diffuse and direct transmitted) / μ₀,
/// from tables of `orders` orders.
fn light_out_over_light_in(
    context: &skylut::gpu::GpuContext,
    atmosphere: &Atmosphere,
    tau: f64,
    sun_mu: f64,
    orders: u32,
) -> f64 {
    let mut baker = Baker::new(context).unwrap();
    baker
        .bake(context, atmosphere, &slab_settings(orders))
        .unwrap();
    let data = LutData::read_back(context, &baker, atmosphere).unwrap();
    data.all_finite_and_non_negative().unwrap();
    let (reflected, transmitted) = slab_fluxes(&data, atmosphere, sun_mu);
    let direct = sun_mu * (-tau / sun_mu).exp();
    (reflected + transmitted + direct) / sun_mu
}

/// Conservative Rayleigh slabs of τ = 5 and 50 over a black ground, the sun at μ₀ = 0.5: the
/// tables' light out never exceeds the light in (to 2 %, the flux quadrature's and the tables'
/// interpolation), and each order adds less than the one before from order 2 on. Before the
/// exponential rule (common/thick_quadrature.wgsl) Simpson's rule put up to τ_step/3 times
/// the light in every optically thick step of the view rays, and the orders multiplied it: at
/// τ = 50 the light out was 0.44, 1.29, 2.75, 5.30, 17.4 and 53.9 times the light in after 1, 2,
/// 3, 4, 6 and 8 orders (this test failed); with the exponential rule 0.27, 0.42, 0.50, 0.53,
/// 0.56 and 0.57, and with the sun's path in it too 0.23, 0.36, 0.43, 0.46, 0.49 and 0.50 (the
/// rule in optical depth: 0.229, 0.362, 0.429, 0.462, 0.489 and 0.497).
#[test]
fn the_orders_of_a_thick_conservative_slab_lose_energy() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let sun_mu = 0.5;
    let mut failures = Vec::new();
    for tau in [5.0, 50.0] {
        let atmosphere = slab_stand_in(tau, 1.0, 0.0);
        let orders = [1, 2, 3, 4, 6, 8];
        let ratios: Vec<f64> = orders
            .iter()
            .map(|&n| light_out_over_light_in(&context, &atmosphere, tau, sun_mu, n))
            .collect();
        let line: Vec<String> = orders
            .iter()
            .zip(&ratios)
            .map(|(n, ratio)| format!("{n}: {ratio:.4}"))
            .collect();
        println!(
            "τ = {tau}: light out / light in by orders {}",
            line.join(", ")
        );
        for (index, ratio) in ratios.iter().enumerate() {
            if !(*ratio <= 1.02) {
                failures.push(format!(
                    "τ = {tau}, {} orders: light out {ratio:.4} of the light in",
                    orders[index]
                ));
            }
        }
        // Added per order, from orders 2 → 3 on (order 2 may add more than order 1's escape).
        for index in 2..orders.len() {
            let per_order_before = (ratios[index - 1] - ratios[index - 2])
                / (orders[index - 1] - orders[index - 2]) as f64;
            let per_order =
                (ratios[index] - ratios[index - 1]) / (orders[index] - orders[index - 1]) as f64;
            if !(per_order >= 0.0 && per_order <= per_order_before * 1.02) {
                failures.push(format!(
                    "τ = {tau}: orders {}→{} add {per_order:.5} an order, orders {}→{} {per_order_before:.5}",
                    orders[index - 1],
                    orders[index],
                    orders[index - 2],
                    orders[index - 1]
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The quadrature is chosen by the atmosphere's thickest step and its steepest layer, in one
/// place (`BakeSettings::exponential_quadrature_for`): the Earth's horizontal ray from the
/// ground, some 10 optical depths in blue over 50 steps, keeps Simpson's rule (and so its tables
/// bit for bit); a τ = 5 slab, 223 optical depths along its horizontal ray, and a thin haze of
/// 100 m scale height take the rule in optical depth.
#[test]
fn simpson_stays_for_the_earth_and_the_exponential_rule_takes_thick_atmospheres() {
    let settings = common::small_bake_settings();
    let earth = skylut::atmosphere::earth();
    let earth_step = settings.largest_step_optical_depth(&earth);
    let slab_step = settings.largest_step_optical_depth(&slab_stand_in(5.0, 1.0, 0.0));
    println!("largest optical depth a step: Earth {earth_step:.3}, τ = 5 slab {slab_step:.2}");
    assert!(earth_step > 0.05 && earth_step < skylut::bake::EXPONENTIAL_QUADRATURE_STEP_DEPTH);
    assert!(!settings.exponential_quadrature_for(&earth));
    // 2 √(2 R H) β: 447 km at 0.5 per km, over 40 steps.
    assert!(
        (slab_step - 447.0 * 0.5 / 40.0).abs() < 0.05 * slab_step,
        "{slab_step}"
    );
    assert!(settings.exponential_quadrature_for(&slab_stand_in(5.0, 1.0, 0.0)));
    // A haze of 100 m scale height, thin in optical depth (0.02 per km at the ground, 0.06 a
    // horizontal step) but falling by e^{15} over a vertical step of 1.5 km: the rule in optical
    // depth, for its sub-steps. The Earth's steepest step changes its aerosols' ln σ_ext by 1.25
    // (1.5 km over 1.2 km of scale height).
    let mut haze = earth.clone();
    haze.constituents.push(skylut::atmosphere::Constituent {
        name: "haze".to_string(),
        scattering_per_m: vec![2e-5; 3],
        absorption_per_m: vec![0.0; 3],
        profile: skylut::atmosphere::DensityProfile::exponential(100.0),
        phase: PhaseFunction::HenyeyGreenstein { g: 0.8 },
    });
    let (earth_change, haze_change) = (
        settings.largest_step_extinction_change(&earth),
        settings.largest_step_extinction_change(&haze),
    );
    println!(
        "largest change of ln σ_ext a step: Earth {earth_change:.3}, haze {haze_change:.2} (optical depth a step {:.3})",
        settings.largest_step_optical_depth(&haze)
    );
    assert!(earth_change > 0.1 && earth_change < skylut::bake::EXPONENTIAL_QUADRATURE_LOG_CHANGE);
    assert!(
        settings.largest_step_optical_depth(&haze)
            < skylut::bake::EXPONENTIAL_QUADRATURE_STEP_DEPTH
    );
    assert!(settings.exponential_quadrature_for(&haze));
    // The sub-steps' search runs where a layer is thin against the steps, not over a slab of
    // constant density, which takes the rule for its thickness alone.
    assert!(settings.sub_steps_for(&haze));
    assert!(!settings.sub_steps_for(&slab_stand_in(5.0, 1.0, 0.0)));
    assert!(!settings.sub_steps_for(&earth));
}

/// The slab family of issue 31 at small tables (4 × 16 × 32 × 16 texels, 8 directions, 6
/// orders): τ = 0.1, 1, 5, 20 and 50, single-scattering albedo 1, 0.9 and 0.5, black and white
/// ground, the sun at μ₀ = 1, 0.5 and 0.08 (one bake serves every sun). Every texel is finite
/// and non-negative; the light reflected at the top grows with the albedo, as absorption can only
/// take light away; and it never exceeds the light in (2 % for the flux quadrature and the
/// tables' interpolation) unless the plan said the tables cannot answer (`bake::limits`): at
/// these sizes τ = 20 and 50 pass the limit on the optical depth between r slices, and their
/// conservative slabs under the low sun reflect 0.99 and 1.11 of the light in (0.89 at τ = 50
/// with 32 μs columns and 16 directions, 0.82 with 64 columns and 32 r slices). Before the sun's
/// path entered the exponential rule (shaders/single_scattering.wgsl) the τ = 50 slab reflected
/// 3.4 times the light in under the low sun, and an absorbing one (ω = 0.5) 1.07.
#[test]
fn the_slab_family_bakes_finite_tables_that_reflect_no_more_than_they_receive() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let mut settings = slab_settings(6);
    settings.scattering_size = [4, 16, 32, 16];
    settings.density_directions = 8;
    let suns = [1.0, 0.5, 0.08];
    let mut failures = Vec::new();
    let mut lines = Vec::new();
    for tau in [0.1, 1.0, 5.0, 20.0, 50.0] {
        for ground in [0.0, 1.0] {
            // Reflected over received, per sun, for albedo 1, 0.9, 0.5.
            let mut by_albedo: Vec<[f64; 3]> = Vec::new();
            for albedo in [1.0, 0.9, 0.5] {
                let atmosphere = slab_stand_in(tau, albedo, ground);
                let mut baker = Baker::new(&context).unwrap();
                baker.bake(&context, &atmosphere, &settings).unwrap();
                let data = LutData::read_back(&context, &baker, &atmosphere).unwrap();
                if let Err(texel) = data.all_finite_and_non_negative() {
                    failures.push(format!("τ = {tau}, ω = {albedo}, ground {ground}: {texel}"));
                }
                let reflected: [f64; 3] = std::array::from_fn(|index| {
                    slab_fluxes(&data, &atmosphere, suns[index]).0 / suns[index]
                });
                let limits: Vec<&str> = skylut::bake::limits::table_limits(&atmosphere, &settings)
                    .into_iter()
                    .map(|limit| limit.estimate)
                    .collect();
                lines.push(format!(
                    "τ = {tau}, ω = {albedo}, ground {ground}: reflected / received {:.4}, {:.4}, {:.4}; limits passed {limits:?}",
                    reflected[0], reflected[1], reflected[2]
                ));
                for (index, ratio) in reflected.iter().enumerate() {
                    // (NaN counts as over.)
                    let within = *ratio <= 1.02;
                    if !within && limits.is_empty() {
                        failures.push(format!(
                            "τ = {tau}, ω = {albedo}, ground {ground}, μ₀ = {}: reflects {ratio:.4} of the light in",
                            suns[index]
                        ));
                    }
                }
                by_albedo.push(reflected);
            }
            for pair in by_albedo.windows(2) {
                for index in 0..3 {
                    if !(pair[1][index] <= pair[0][index] * 1.001) {
                        failures.push(format!(
                            "τ = {tau}, ground {ground}, μ₀ = {}: less albedo reflects more ({:.4} after {:.4})",
                            suns[index], pair[1][index], pair[0][index]
                        ));
                    }
                }
            }
        }
    }
    println!("{}", lines.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The Earth's sky over a dense low fog (visibility 200 m: β = 3.912 / 200 m, a 100 m scale
/// height, Henyey–Greenstein g = 0.8): the bake's own tables, before the publish clamps them
/// into range, are finite, non-negative and bounded (no texel above 100 per unit solar
/// irradiance per steradian), the orders fade (each carries less light over the table than the
/// one before, from order 3 on), and single scattering follows the reference where the camera
/// sees through the fog. The exponential rule fitted one exponential through each pair's ends:
/// where the fog sits at a pair's end its middle sample was weighted by up to e^{50}, and the
/// multiple tables reached 10¹¹; taking each step from its start then overflowed f32 in single
/// scattering, which the publish's clamp hid as zeros (90 NaN texels, and 276 125 in the
/// orders). Then Simpson's parabola through the fog's samples, 1.2 km apart vertically where the
/// fog falls by e^{12}, integrated its light 3.6 times too large (single scattering at the
/// ground looking up: +261 % of the reference) and the orders grew by 2.2 to 5.9 an order; the
/// rule in optical depth with its sub-steps (common/thick_quadrature.wgsl) brings both to what
/// the measurements below print.
#[test]
fn a_dense_low_fog_bakes_finite_bounded_tables() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let mut atmosphere = skylut::atmosphere::earth();
    atmosphere
        .constituents
        .push(skylut::atmosphere::Constituent {
            name: "fog".to_string(),
            scattering_per_m: vec![3.912 / 200.0; 3],
            absorption_per_m: vec![0.0; 3],
            profile: skylut::atmosphere::DensityProfile::exponential(100.0),
            phase: PhaseFunction::HenyeyGreenstein { g: 0.8 },
        });
    atmosphere.validate().unwrap();
    let mut settings = common::small_bake_settings();
    settings.multiple_scattering_transfer = false;
    settings.scattering_orders = 6;
    // The default scattering table's μs columns and r slices (the tests' 16 of each leave the
    // fog's single scattering some 8 % off at the ground).
    settings.scattering_size = [8, 32, 64, 32];
    assert!(settings.exponential_quadrature_for(&atmosphere));
    let mut baker = Baker::new(&context).unwrap();
    let report = baker.bake(&context, &atmosphere, &settings).unwrap();
    let orders = report.orders.unwrap();
    println!("{}", orders.summary());
    assert!(orders.measures.iter().all(|measure| measure.is_finite()));
    for pair in orders.measures.windows(2) {
        let ratio = (0..3)
            .map(|channel| pair[1].order_radiance[channel] / pair[0].order_radiance[channel])
            .fold(0.0, f64::max);
        println!("order {}: {ratio:.3} of the order before", pair[1].order);
        assert!(ratio < 0.9, "order {} grew: {ratio}", pair[1].order);
    }
    let data = LutData::read_bake(&context, &baker, &atmosphere).unwrap();
    data.all_finite_and_non_negative().unwrap();
    for (name, table) in [
        ("scattering", &data.scattering),
        ("single_mie", &data.single_mie),
        ("multiple", &data.multiple),
    ] {
        let largest = table
            .iter()
            .flatten()
            .fold(0.0f32, |largest, &value| largest.max(value));
        println!("{name}: largest texel {largest:e}");
        assert!(largest < 100.0, "{name}: {largest}");
    }
    // Single scattering against the reference's quadrature, where the camera looks through the
    // fog from within it and down onto it from above (the tables' μs columns and μ rows, not the
    // quadrature, are what is left: docs/bake.md).
    settings.scattering_orders = 1;
    baker.bake(&context, &atmosphere, &settings).unwrap();
    let data = LutData::read_bake(&context, &baker, &atmosphere).unwrap();
    let reference_settings = skylut::reference::ReferenceSettings::with_accuracy(1, Some(1));
    let bottom = atmosphere.bottom_radius_m;
    let sun = direction_from_angles(30f64.to_radians(), std::f64::consts::PI);
    // Measured: −2.2, −7.0, −0.1 and −6.4 % (Simpson's rule: +261 % at the ground looking up).
    for (altitude_m, view_zenith_deg, bound) in [
        (0.0, 0.0, 0.04),
        (0.0, 60.0, 0.13),
        (2000.0, 60.0, 0.01),
        (2000.0, 120.0, 0.1),
    ] {
        let camera = DVec3::new(0.0, 0.0, bottom + altitude_m);
        let view = direction_from_angles(f64::to_radians(view_zenith_deg), 0.0);
        let (tables, _) = data.sky_radiance(camera, view, sun);
        let reference =
            skylut::reference::radiance(&atmosphere, camera, view, sun, reference_settings);
        let error = tables[1] / reference.radiance[1] - 1.0;
        println!("single scattering at {altitude_m} m, view zenith {view_zenith_deg}°: tables {:.4e}, reference {:.4e} ({:+.1} %)", tables[1], reference.radiance[1], 100.0 * error);
        assert!(
            error.abs() < bound,
            "{altitude_m} m, {view_zenith_deg}°: {error}"
        );
    }
}
