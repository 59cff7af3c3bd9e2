//! Adaptive Gauss–Kronrod quadrature (7-point Gauss, 15-point Kronrod), in f64.
//!
//! The Kronrod estimate is taken as the value and |Kronrod − Gauss| as its error; an interval
//! is bisected until the error is below `relative_tolerance · |total|` (or an absolute floor),
//! as in QUADPACK's QAG. Nodes and weights from Kronrod's tables (QUADPACK `qk15`).

/// Kronrod nodes on [−1, 1] (non-negative half, the rest by symmetry): x₀ … x₇, x₇ = 0.
const KRONROD_NODES: [f64; 8] = [
    0.991_455_371_120_812_639_206_854_697_526_329,
    0.949_107_912_342_758_524_526_189_684_047_851,
    0.864_864_423_359_769_072_789_712_788_640_926,
    0.741_531_185_599_394_439_863_864_773_280_788,
    0.586_087_235_467_691_130_294_144_845_693_013,
    0.405_845_151_377_397_166_906_606_412_076_961,
    0.207_784_955_007_898_467_600_689_403_773_245,
    0.0,
];
/// Kronrod weights for the nodes above.
const KRONROD_WEIGHTS: [f64; 8] = [
    0.022_935_322_010_529_224_963_732_008_058_970,
    0.063_092_092_629_978_553_290_700_663_189_204,
    0.104_790_010_322_250_183_839_876_322_541_518,
    0.140_653_259_715_525_918_745_189_590_510_238,
    0.169_004_726_639_267_902_826_583_426_598_550,
    0.190_350_578_064_785_409_913_256_402_421_014,
    0.204_432_940_075_298_892_414_161_999_234_649,
    0.209_482_141_084_727_828_012_999_174_891_714,
];
/// Gauss weights for the Kronrod nodes x₁, x₃, x₅, x₇ (the 7-point Gauss rule).
const GAUSS_WEIGHTS: [f64; 4] = [
    0.129_484_966_168_869_693_270_611_432_679_082,
    0.279_705_391_489_276_667_901_467_771_423_780,
    0.381_830_050_505_118_944_950_369_775_488_975,
    0.417_959_183_673_469_387_755_102_040_816_327,
];

/// A quadrature result with its error estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The value.
    pub value: f64,
    /// Its estimated absolute error.
    pub error: f64,
}

/// One G7K15 step over [a, b] of a vector-valued integrand (`function(x, out)` writes one value
/// per channel into `out`): the Kronrod value and |Kronrod − Gauss| per channel.
fn gauss_kronrod_15(
    function: &mut dyn FnMut(f64, &mut [f64]),
    a: f64,
    b: f64,
    channels: usize,
) -> Vec<Estimate> {
    let centre = 0.5 * (a + b);
    let half_length = 0.5 * (b - a);
    let mut sample = vec![0.0; channels];
    let mut kronrod = vec![0.0; channels];
    let mut gauss = vec![0.0; channels];
    function(centre, &mut sample);
    for channel in 0..channels {
        kronrod[channel] = sample[channel] * KRONROD_WEIGHTS[7];
        gauss[channel] = sample[channel] * GAUSS_WEIGHTS[3];
    }
    let mut other = vec![0.0; channels];
    for node in 0..7 {
        let offset = half_length * KRONROD_NODES[node];
        function(centre - offset, &mut sample);
        function(centre + offset, &mut other);
        for channel in 0..channels {
            let pair = sample[channel] + other[channel];
            kronrod[channel] += KRONROD_WEIGHTS[node] * pair;
            if node % 2 == 1 {
                gauss[channel] += GAUSS_WEIGHTS[node / 2] * pair;
            }
        }
    }
    (0..channels)
        .map(|channel| Estimate {
            value: kronrod[channel] * half_length,
            error: ((kronrod[channel] - gauss[channel]) * half_length).abs(),
        })
        .collect()
}

/// ∫ₐᵇ f(x) dx, per channel, to `relative_tolerance` in every channel (or
/// `absolute_tolerance`), splitting the interval first at each point of `breakpoints` inside it
/// (where f is not smooth), then bisecting the interval of largest error. At most
/// `max_intervals` intervals; past that the estimate is returned with its (larger) error.
#[allow(clippy::too_many_arguments)]
pub fn integrate_channels(
    mut function: impl FnMut(f64, &mut [f64]),
    channels: usize,
    a: f64,
    b: f64,
    breakpoints: &[f64],
    relative_tolerance: f64,
    absolute_tolerance: f64,
    max_intervals: usize,
) -> Vec<Estimate> {
    if !(b > a) {
        return vec![
            Estimate {
                value: 0.0,
                error: 0.0
            };
            channels
        ];
    }
    let mut edges: Vec<f64> = std::iter::once(a)
        .chain(breakpoints.iter().copied().filter(|&x| x > a && x < b))
        .chain(std::iter::once(b))
        .collect();
    edges.sort_by(f64::total_cmp);
    edges.dedup();
    let mut intervals: Vec<(f64, f64, Vec<Estimate>)> = edges
        .windows(2)
        .map(|pair| {
            (
                pair[0],
                pair[1],
                gauss_kronrod_15(&mut function, pair[0], pair[1], channels),
            )
        })
        .collect();
    loop {
        let totals: Vec<Estimate> = (0..channels)
            .map(|channel| Estimate {
                value: intervals
                    .iter()
                    .map(|interval| interval.2[channel].value)
                    .sum(),
                error: intervals
                    .iter()
                    .map(|interval| interval.2[channel].error)
                    .sum(),
            })
            .collect();
        // Each channel's error measured against its own tolerance; the worst ratio decides.
        let excess = |estimates: &[Estimate], totals: &[Estimate]| -> f64 {
            estimates
                .iter()
                .zip(totals)
                .map(|(estimate, total)| {
                    estimate.error
                        / (relative_tolerance * total.value.abs()).max(absolute_tolerance)
                })
                .fold(0.0, f64::max)
        };
        if excess(&totals, &totals) <= 1.0 || intervals.len() >= max_intervals {
            return totals;
        }
        let worst = intervals
            .iter()
            .enumerate()
            .max_by(|x, y| excess(&x.1 .2, &totals).total_cmp(&excess(&y.1 .2, &totals)))
            .map(|(index, _)| index)
            .unwrap_or(0);
        let (lo, hi, _) = intervals.swap_remove(worst);
        let middle = 0.5 * (lo + hi);
        if !(middle > lo && middle < hi) {
            return totals;
        }
        intervals.push((
            lo,
            middle,
            gauss_kronrod_15(&mut function, lo, middle, channels),
        ));
        intervals.push((
            middle,
            hi,
            gauss_kronrod_15(&mut function, middle, hi, channels),
        ));
    }
}

/// ∫ₐᵇ f(x) dx of a scalar integrand: [`integrate_channels`] with one channel.
pub fn integrate(
    mut function: impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    breakpoints: &[f64],
    relative_tolerance: f64,
    absolute_tolerance: f64,
    max_intervals: usize,
) -> Estimate {
    integrate_channels(
        |x, out| out[0] = function(x),
        1,
        a,
        b,
        breakpoints,
        relative_tolerance,
        absolute_tolerance,
        max_intervals,
    )[0]
}
