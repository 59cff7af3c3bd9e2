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
    pub value: f64,
    pub error: f64,
}

/// One G7K15 step over [a, b].
fn gauss_kronrod_15(function: &mut dyn FnMut(f64) -> f64, a: f64, b: f64) -> Estimate {
    let centre = 0.5 * (a + b);
    let half_length = 0.5 * (b - a);
    let centre_value = function(centre);
    let mut kronrod = centre_value * KRONROD_WEIGHTS[7];
    let mut gauss = centre_value * GAUSS_WEIGHTS[3];
    for node in 0..7 {
        let offset = half_length * KRONROD_NODES[node];
        let pair = function(centre - offset) + function(centre + offset);
        kronrod += KRONROD_WEIGHTS[node] * pair;
        if node % 2 == 1 {
            gauss += GAUSS_WEIGHTS[node / 2] * pair;
        }
    }
    Estimate { value: kronrod * half_length, error: ((kronrod - gauss) * half_length).abs() }
}

/// ∫ₐᵇ f(x) dx to `relative_tolerance` (and `absolute_tolerance`), splitting the interval first
/// at every point of `breakpoints` inside it (where f is not smooth). At most `max_intervals`
/// intervals; past that the estimate is returned with its (larger) error.
pub fn integrate(
    mut function: impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    breakpoints: &[f64],
    relative_tolerance: f64,
    absolute_tolerance: f64,
    max_intervals: usize,
) -> Estimate {
    if !(b > a) {
        return Estimate { value: 0.0, error: 0.0 };
    }
    let mut edges: Vec<f64> = std::iter::once(a).chain(breakpoints.iter().copied().filter(|&x| x > a && x < b)).chain(std::iter::once(b)).collect();
    edges.sort_by(f64::total_cmp);
    edges.dedup();
    let mut intervals: Vec<(f64, f64, Estimate)> = edges.windows(2).map(|pair| (pair[0], pair[1], gauss_kronrod_15(&mut function, pair[0], pair[1]))).collect();
    loop {
        let value: f64 = intervals.iter().map(|interval| interval.2.value).sum();
        let error: f64 = intervals.iter().map(|interval| interval.2.error).sum();
        let target = (relative_tolerance * value.abs()).max(absolute_tolerance);
        if error <= target || intervals.len() >= max_intervals {
            return Estimate { value, error };
        }
        let worst = intervals
            .iter()
            .enumerate()
            .max_by(|x, y| x.1 .2.error.total_cmp(&y.1 .2.error))
            .map(|(index, _)| index)
            .unwrap_or(0);
        let (lo, hi, _) = intervals.swap_remove(worst);
        let middle = 0.5 * (lo + hi);
        if !(middle > lo && middle < hi) {
            // Cannot split further in f64: accept what we have.
            return Estimate { value, error };
        }
        intervals.push((lo, middle, gauss_kronrod_15(&mut function, lo, middle)));
        intervals.push((middle, hi, gauss_kronrod_15(&mut function, middle, hi)));
    }
}
