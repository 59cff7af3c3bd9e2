//! Orders chosen by convergence (`bake.scattering_orders = "auto"`, `bake::convergence`): the
//! bake stops where its estimated error is within the tolerance, and the true error, against a
//! bake of many more orders, is within it too; the Earth stops at its few orders; a ceiling
//! reached unconverged is an error that names the field.

use crate::common;
use crate::thick_atmospheres::{slab_settings, slab_stand_in};
use skylut::atmosphere::Atmosphere;
use skylut::bake::{BakeSettings, Baker, OrderConvergence};
use skylut::gpu::GpuContext;
use skylut::lut::LutData;

/// The bake's multiple-scattering table summed per channel, and what its orders measured.
fn bake_multiple_sum(
    context: &GpuContext,
    atmosphere: &Atmosphere,
    settings: &BakeSettings,
) -> ([f64; 4], OrderConvergence) {
    let mut baker = Baker::new(context).unwrap();
    let report = baker.bake(context, atmosphere, settings).unwrap();
    let data = LutData::read_back(context, &baker, atmosphere).unwrap();
    data.all_finite_and_non_negative().unwrap();
    let mut sum = [0.0; 4];
    for texel in &data.multiple {
        for channel in 0..4 {
            sum[channel] += texel[channel] as f64;
        }
    }
    (
        sum,
        report.orders.expect("a bake with orders measures them"),
    )
}

/// The largest difference of two multiple-scattering sums over the sky's sum, per channel.
fn sky_error(sum: [f64; 4], truth: [f64; 4], sky: [f64; 4]) -> f64 {
    (0..4)
        .filter(|&channel| sky[channel] > 0.0)
        .map(|channel| (sum[channel] - truth[channel]).abs() / sky[channel])
        .fold(0.0, f64::max)
}

/// The orders of `settings` chosen by convergence to `tolerance`, at most `ceiling`.
fn auto(settings: &BakeSettings, tolerance: f64, ceiling: u32) -> BakeSettings {
    BakeSettings {
        orders_tolerance: Some(tolerance),
        scattering_orders: ceiling,
        geometric_tail: true,
        ..settings.clone()
    }
}

/// `orders` fixed orders of `settings`, no tail: the truth the automatic bakes are held to.
fn fixed(settings: &BakeSettings, orders: u32) -> BakeSettings {
    BakeSettings {
        orders_tolerance: None,
        scattering_orders: orders,
        geometric_tail: false,
        ..settings.clone()
    }
}

/// The Earth at the default tolerance stops after 4 orders with the geometric tail (today's
/// fixed default, so its tables and time are kept), and its sky is within the tolerance of 30
/// orders; a thick conservative slab (τ = 5) needs many more orders, and is within it too.
#[test]
fn orders_stop_where_the_sky_has_converged_and_the_true_error_is_within_the_tolerance() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let tolerance = skylut::scene::DEFAULT_ORDERS_TOLERANCE;
    let earth = skylut::atmosphere::earth();
    let earth_settings = BakeSettings {
        multiple_scattering_transfer: false,
        ..common::small_bake_settings()
    };
    let slab = slab_stand_in(5.0, 1.0, 0.0);
    let mut failures = Vec::new();
    for (name, atmosphere, settings, truth_orders, most) in [
        ("Earth", &earth, earth_settings, 30, 4),
        ("τ = 5 slab", &slab, slab_settings(4), 120, 64),
    ] {
        let (sum, orders) =
            bake_multiple_sum(&context, atmosphere, &auto(&settings, tolerance, 64));
        let (truth, truth_orders) =
            bake_multiple_sum(&context, atmosphere, &fixed(&settings, truth_orders));
        let sky = truth_orders.last().unwrap().sky_radiance;
        let error = sky_error(sum, truth, sky);
        let stopped = orders.last().unwrap().order;
        println!(
            "{name}: {}; true error against {} orders {:.3} %",
            orders.summary(),
            truth_orders.last().unwrap().order,
            error * 100.0
        );
        if stopped > most {
            failures.push(format!("{name}: {stopped} orders, more than {most}"));
        }
        if !(error <= tolerance) {
            failures.push(format!(
                "{name}: the sky is {:.3} % from the converged one, over the tolerance {:.2} %",
                error * 100.0,
                tolerance * 100.0
            ));
        }
        let estimated = orders.estimated_error().unwrap();
        if !(estimated <= tolerance) {
            failures.push(format!(
                "{name}: stopped with an estimated error of {estimated}"
            ));
        }
    }
    // The Earth's orders decay fast enough for the tail; the thick slab's (0.93 an order) need
    // it settled to a few 10⁻⁴ first.
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A ceiling reached unconverged is an error naming `bake.max_scattering_orders`, how far the
/// orders were and how many would do, and leaves no half-made tables published.
#[test]
fn a_ceiling_reached_unconverged_is_an_error_naming_the_field() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let slab = slab_stand_in(5.0, 1.0, 0.0);
    let mut baker = Baker::new(&context).unwrap();
    let error = baker
        .bake(&context, &slab, &auto(&slab_settings(4), 1e-3, 6))
        .expect_err("6 orders of a τ = 5 slab are not converged to 0.1 %")
        .to_string();
    println!("{error}");
    for part in [
        "bake.max_scattering_orders = 6",
        "did not converge",
        "ratio of successive orders",
        "orders would reach it",
    ] {
        assert!(error.contains(part), "{part:?} in {error}");
    }
    assert!(!baker.is_baking(), "the bake stops at the error");
}

/// A fixed count stays possible, and the measures say what it left: 2 orders of the Earth
/// measure no ratio (so no tail, and no estimate); 6 orders measure the ratio, decaying
/// (below 0.5), and add the tail, the estimated rest below the last order's change.
#[test]
fn a_fixed_count_of_orders_is_measured_and_the_tail_added_where_trusted() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let earth = skylut::atmosphere::earth();
    let settings = BakeSettings {
        multiple_scattering_transfer: false,
        geometric_tail: true,
        ..common::small_bake_settings()
    };
    let mut baker = Baker::new(&context).unwrap();
    let two = baker
        .bake(
            &context,
            &earth,
            &BakeSettings {
                scattering_orders: 2,
                ..settings.clone()
            },
        )
        .unwrap()
        .orders
        .unwrap();
    println!("2 orders: {}", two.summary());
    assert_eq!(two.measures.len(), 1);
    assert_eq!(two.ratio(), None);
    assert_eq!(two.tail_added, Some(false));
    let six = baker
        .bake(
            &context,
            &earth,
            &BakeSettings {
                scattering_orders: 6,
                ..settings
            },
        )
        .unwrap()
        .orders
        .unwrap();
    println!("6 orders: {}", six.summary());
    assert_eq!(six.measures.len(), 5);
    let ratio = six.ratio().unwrap();
    assert!(ratio > 0.1 && ratio < 0.5, "{ratio}");
    assert_eq!(six.tail_added, Some(true));
    let changes: Vec<f64> = six
        .measures
        .iter()
        .map(|measure| measure.change())
        .collect();
    assert!(
        changes.windows(2).all(|pair| pair[1] < pair[0]),
        "{changes:?}"
    );
    assert!(six.estimated_rest().unwrap() < *changes.last().unwrap());
}

/// The measures of an exact geometric series of orders, Δ_n = Δ_2 q^{n−2}, over a sky of
/// single scattering 1 per channel.
fn geometric_orders(
    first: f64,
    ratio: f64,
    orders: u32,
    tolerance: Option<f64>,
) -> OrderConvergence {
    let mut convergence = OrderConvergence::new(tolerance, 64, true);
    for order in 2..=orders {
        let radiance = first * ratio.powi(order as i32 - 2);
        let sums = [
            [radiance as f32; 4],
            [if order == 2 { 1.0 } else { 0.0 }; 4],
        ];
        let measure = skylut::bake::OrderMeasure::from_sums(order, &sums, convergence.last());
        convergence.record(measure).unwrap();
    }
    convergence
}

/// The arithmetic of `bake::convergence` on series whose answers are known: a geometric series
/// has its rest δ q / (1 − q) exactly and a settled ratio (no uncertainty, so orders chosen by
/// convergence stop at order 4 with the tail); orders that do not decay have no finite rest and
/// never converge; the sky is single scattering plus every order so far.
#[test]
fn the_convergence_arithmetic_is_exact_on_geometric_series() {
    let series = geometric_orders(0.25, 0.4, 5, None);
    let last = series.last().unwrap();
    let sky = 1.0 + 0.25 * (1.0 + 0.4 + 0.16 + 0.064);
    assert!((last.sky_radiance[0] - sky).abs() < 1e-6, "{last:?}");
    let change = 0.25 * 0.064 / sky;
    assert!((last.change() - change).abs() < 1e-6);
    assert!((series.ratio().unwrap() - 0.4).abs() < 1e-6);
    let rest = series.estimated_rest().unwrap();
    assert!((rest - change * 0.4 / 0.6).abs() < 1e-6, "{rest}");
    assert!(series.tail_uncertainty().unwrap() < 1e-6);
    assert!(series.tail_trusted() && series.adds_tail());
    assert!((series.texel_ratio_clamp() - skylut::bake::GEOMETRIC_TAIL_TEXEL_RATIO).abs() < 1e-12);

    // Orders chosen by convergence: order 3 has one ratio and no uncertainty yet; order 4 has.
    let mut automatic = OrderConvergence::new(Some(0.005), 64, true);
    let mut decisions = Vec::new();
    for order in 2..=4 {
        let radiance = 0.25 * 0.4f64.powi(order as i32 - 2);
        let sums = [
            [radiance as f32; 4],
            [if order == 2 { 1.0 } else { 0.0 }; 4],
        ];
        let measure = skylut::bake::OrderMeasure::from_sums(order, &sums, automatic.last());
        decisions.push(automatic.record(measure).unwrap());
    }
    use skylut::bake::OrderDecision::{Continue, Stop};
    assert_eq!(decisions, [Continue, Continue, Stop]);

    // A thick medium's ratio, 0.93: the tail is trusted and clamps texels to it.
    let thick = geometric_orders(0.3, 0.93, 6, None);
    assert!((thick.texel_ratio_clamp() - 0.93).abs() < 1e-6);
    // Orders that grow: no finite rest, never converged, no tail.
    let growing = geometric_orders(0.1, 1.1, 6, Some(0.005));
    assert_eq!(growing.estimated_rest(), Some(f64::INFINITY));
    assert!(!growing.converged(0.2) && !growing.tail_trusted());
}
