//! Whether a bake's scattering orders have converged: after each order the multiple-scattering
//! pass leaves, per workgroup, the sum of the order's radiance and of the sky's after it
//! (`order_sums`, shaders/multiple_scattering.wgsl); the baker reads them back
//! ([`OrderMeasure::from_sums`]) and decides here whether to stop, and whether the geometric
//! tail of the orders beyond the last can be trusted.
//!
//! The measure of order n, per channel c, over every texel of the 4D table:
//! - its change of the sky, δ_n = Σ Δ_n / Σ (L_1 + Δ_2 + … + Δ_n), where L_1 is single
//!   scattering with its phase functions and Δ_k the radiance of order k;
//! - the ratio of successive orders, q_n = Σ Δ_n / Σ Δ_{n−1};
//! - the rest of the series, estimated as geometric: Σ_{k>n} Δ_k ≈ δ_n q_n / (1 − q_n) of the
//!   sky (infinite where q_n ≥ 1: the orders are not decaying).
//!
//! The ratio is measured from order 3 (order 2's is against single scattering, of another
//! angular shape, and not yet the series' own). Once the light has spread through the medium,
//! successive orders tend to the transport operator's leading eigenfunction, each q times the
//! one before everywhere, so the ratio settles. The geometric tail is added only where
//! q_n ≤ [`GEOMETRIC_TAIL_MAX_RATIO`], safely below 1; elsewhere it is off.
//!
//! The orders' estimated error, as a fraction of the sky in the worst channel: without the tail,
//! the rest of the series; with it, the tail's uncertainty from the ratio's drift,
//! δ_n |q_n − q_{n−1}| / (1 − q_n)³ ([`OrderConvergence::tail_uncertainty`], from order 4).
//! Orders chosen by convergence (`bake.scattering_orders = "auto"`) stop at the first order
//! whose estimated error is within the tolerance.

use crate::error::FieldError;

/// The largest ratio of one order to the one before, over the whole table, at which the
/// geometric tail is added at all ([`OrderConvergence::tail_trusted`]): the tail is then at
/// most 19 times the last order, and closer to 1 a small error of the ratio makes a large one
/// of the tail.
pub const GEOMETRIC_TAIL_MAX_RATIO: f64 = 0.95;

/// The ratio each texel's is clamped to in the tail (`geometric_tail` in
/// shaders/geometric_tail.wgsl, which reads it from the step's layout), where the table's
/// measured ratio is smaller: a texel whose two orders are both near zero, or where
/// interpolation makes the last exceed the one before, adds at most three times its last order.
/// Where the table's ratio is larger (optically thick media), the clamp is that ratio.
pub const GEOMETRIC_TAIL_TEXEL_RATIO: f64 = 0.75;

/// What one order did to the sky, summed over the 4D table per channel.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OrderMeasure {
    /// The order, 2 and up.
    pub order: u32,
    /// Σ Δ_n: the order's radiance summed over the table's texels, per channel (per unit solar
    /// irradiance per sr, times texels).
    pub order_radiance: [f64; 4],
    /// Σ (L_1 + Δ_2 + … + Δ_n): the sky's radiance after it, summed the same way.
    pub sky_radiance: [f64; 4],
}

impl OrderMeasure {
    /// The measure of `order` from the `order_sums` buffer the multiple-scattering pass wrote:
    /// per workgroup, the order's radiance, then (in order 2) single scattering's; added up in
    /// f64. The sky after it is `previous`'s plus this order, or for order 2 single scattering
    /// plus this order.
    pub fn from_sums(
        order: u32,
        sums: &[[f32; 4]],
        previous: Option<&OrderMeasure>,
    ) -> OrderMeasure {
        let mut order_radiance = [0.0; 4];
        let mut single = [0.0; 4];
        for pair in sums.chunks_exact(2) {
            for channel in 0..4 {
                order_radiance[channel] += pair[0][channel] as f64;
                single[channel] += pair[1][channel] as f64;
            }
        }
        let before = previous.map_or(single, |previous| previous.sky_radiance);
        OrderMeasure {
            order,
            order_radiance,
            sky_radiance: std::array::from_fn(|channel| before[channel] + order_radiance[channel]),
        }
    }

    /// Whether both sums are finite in every channel (a NaN or infinite texel makes them not).
    pub fn is_finite(&self) -> bool {
        self.order_radiance
            .iter()
            .chain(&self.sky_radiance)
            .all(|value| value.is_finite())
    }

    /// δ_n per channel: the order's radiance over the sky's (0 where the sky is dark).
    pub fn change_per_channel(&self) -> [f64; 4] {
        std::array::from_fn(|channel| {
            let sky = self.sky_radiance[channel];
            if sky > 0.0 {
                (self.order_radiance[channel] / sky).max(0.0)
            } else {
                0.0
            }
        })
    }

    /// The largest δ_n of the channels: how much the order changed the sky.
    pub fn change(&self) -> f64 {
        self.change_per_channel().into_iter().fold(0.0, f64::max)
    }
}

/// A bake's orders as they were measured, and what was decided from them.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OrderConvergence {
    /// The tolerance on the last order's change and the estimated rest (None: a fixed count).
    pub tolerance: Option<f64>,
    /// The most orders the bake may compute: the fixed count, or the ceiling of "auto".
    pub ceiling: u32,
    /// Each order's measure, from order 2.
    pub measures: Vec<OrderMeasure>,
    /// Whether the scene asks for the geometric tail (`bake.geometric_tail`).
    pub geometric_tail: bool,
    /// Whether the geometric tail of the orders beyond the last was added, once decided.
    pub tail_added: Option<bool>,
}

impl OrderConvergence {
    /// No order measured yet, for a bake of at most `ceiling` orders (`tolerance`: chosen by
    /// convergence) that asks for the geometric tail or not.
    pub fn new(tolerance: Option<f64>, ceiling: u32, geometric_tail: bool) -> OrderConvergence {
        OrderConvergence {
            tolerance,
            ceiling,
            measures: Vec::new(),
            geometric_tail,
            tail_added: None,
        }
    }

    /// Whether the tail is added after the last order: asked for and trusted
    /// ([`OrderConvergence::tail_trusted`]).
    pub fn adds_tail(&self) -> bool {
        self.geometric_tail && self.tail_trusted()
    }

    /// The last order measured.
    pub fn last(&self) -> Option<&OrderMeasure> {
        self.measures.last()
    }

    /// q per channel of the measure at `index`: its order's radiance over the order before's
    /// (None for order 2, whose order before is single scattering, of another shape; None in
    /// a channel where the order before carried nothing).
    fn ratio_per_channel_at(&self, index: usize) -> Option<[Option<f64>; 4]> {
        let (previous, measure) = (
            self.measures.get(index.checked_sub(1)?)?,
            self.measures.get(index)?,
        );
        Some(std::array::from_fn(|channel| {
            let before = previous.order_radiance[channel];
            (before > 0.0).then(|| (measure.order_radiance[channel] / before).max(0.0))
        }))
    }

    /// The largest ratio of successive orders of the channels, q_n (None before order 3).
    pub fn ratio(&self) -> Option<f64> {
        self.ratio_per_channel_at(self.measures.len().checked_sub(1)?)
            .map(|ratios| ratios.into_iter().flatten().fold(0.0, f64::max))
    }

    /// The rest of the series after the last order, as a fraction of the sky, per channel, with
    /// the ratios of the measure at `index`: δ_n q / (1 − q), infinite where q ≥ 1.
    fn rest_per_channel(&self, index: usize) -> Option<[f64; 4]> {
        let ratios = self.ratio_per_channel_at(index)?;
        let changes = self.last()?.change_per_channel();
        Some(std::array::from_fn(|channel| match ratios[channel] {
            _ if changes[channel] == 0.0 => 0.0,
            Some(ratio) if ratio < 1.0 => changes[channel] * ratio / (1.0 - ratio),
            _ => f64::INFINITY,
        }))
    }

    /// The rest of the series after the last order, as a fraction of the sky: δ_n q_n / (1 − q_n)
    /// in the worst channel, infinite where q_n ≥ 1 (None before order 3).
    pub fn estimated_rest(&self) -> Option<f64> {
        let rests = self.rest_per_channel(self.measures.len().checked_sub(1)?)?;
        Some(rests.into_iter().fold(0.0, f64::max))
    }

    /// How uncertain the geometric tail is, as a fraction of the sky, in the worst channel
    /// (None before order 4). The tail δ_n q / (1 − q) moves by δ_n / (1 − q)² per unit of q,
    /// and the ratio still drifts: its last change |q_n − q_{n−1}|, continued over the
    /// 1 / (1 − q_n) orders that carry most of the tail, moves the tail by
    /// δ_n |q_n − q_{n−1}| / (1 − q_n)³ (from order 5 with the larger of the last two changes).
    /// Where the ratio has settled the tail is sure; near 1 it must have settled very well.
    pub fn tail_uncertainty(&self) -> Option<f64> {
        let last = self.measures.len().checked_sub(1)?;
        let now = self.ratio_per_channel_at(last)?;
        let before = self.ratio_per_channel_at(last.checked_sub(1)?)?;
        // From order 5 the larger of the last two changes, so that a ratio passing through its
        // peak (a change near zero for one order) does not pass for settled.
        let earlier = last
            .checked_sub(2)
            .and_then(|index| self.ratio_per_channel_at(index));
        let changes = self.last()?.change_per_channel();
        Some(
            (0..4)
                .map(|channel| match (now[channel], before[channel]) {
                    _ if changes[channel] == 0.0 => 0.0,
                    (Some(now), Some(before)) if now < 1.0 => {
                        let drift = match earlier.and_then(|ratios| ratios[channel]) {
                            Some(earlier) => (now - before).abs().max((before - earlier).abs()),
                            None => (now - before).abs(),
                        };
                        changes[channel] * drift / (1.0 - now).powi(3)
                    }
                    _ => f64::INFINITY,
                })
                .fold(0.0, f64::max),
        )
    }

    /// The estimated error of the sky in the orders not computed, as a fraction of it: with the
    /// geometric tail added, the tail's uncertainty; without, the rest of the series (None
    /// before there are ratios enough to say).
    pub fn estimated_error(&self) -> Option<f64> {
        if self.adds_tail() {
            self.tail_uncertainty()
        } else {
            self.estimated_rest()
        }
    }

    /// Whether the orders have converged to `tolerance`: their estimated error
    /// ([`OrderConvergence::estimated_error`]) is within it.
    pub fn converged(&self, tolerance: f64) -> bool {
        self.estimated_error()
            .is_some_and(|error| error <= tolerance)
    }

    /// Whether the geometric tail of the orders beyond the last can be added: from order 3,
    /// with the measured ratio of successive orders at most [`GEOMETRIC_TAIL_MAX_RATIO`].
    pub fn tail_trusted(&self) -> bool {
        self.ratio()
            .is_some_and(|ratio| ratio <= GEOMETRIC_TAIL_MAX_RATIO)
    }

    /// The ratio the tail clamps each texel's to: [`GEOMETRIC_TAIL_TEXEL_RATIO`], or the
    /// table's measured ratio where that is larger (at most [`GEOMETRIC_TAIL_MAX_RATIO`]).
    pub fn texel_ratio_clamp(&self) -> f64 {
        self.ratio()
            .unwrap_or(0.0)
            .clamp(GEOMETRIC_TAIL_TEXEL_RATIO, GEOMETRIC_TAIL_MAX_RATIO)
    }

    /// Takes the measure of the order just finished and says what the bake does next.
    pub fn record(&mut self, measure: OrderMeasure) -> Result<OrderDecision, FieldError> {
        self.measures.push(measure);
        let order = measure.order;
        match self.tolerance {
            Some(tolerance) if self.converged(tolerance) => Ok(OrderDecision::Stop),
            Some(_) if order >= self.ceiling => Err(self.not_converged()),
            Some(_) => Ok(OrderDecision::Continue),
            None if order >= self.ceiling => Ok(OrderDecision::Stop),
            None => Ok(OrderDecision::Continue),
        }
    }

    /// The error of orders chosen by convergence that reached their ceiling unconverged.
    fn not_converged(&self) -> FieldError {
        let tolerance = self.tolerance.unwrap_or_default();
        let ratio = self.ratio().unwrap_or(f64::NAN);
        let suggestion = match self.ratio() {
            Some(ratio) if ratio < 1.0 => {
                // k more orders leave a rest of δ q^k q / (1 − q): within the tolerance from
                // k = ln(tolerance (1 − q) / (δ q)) / ln q.
                let change = self.last().map_or(0.0, OrderMeasure::change);
                let needed = (tolerance * (1.0 - ratio) / (change * ratio).max(1e-300)).ln()
                    / ratio.max(1e-12).ln();
                format!(
                    "about {} orders would reach it",
                    self.ceiling + needed.ceil().max(1.0) as u32
                )
            }
            _ => "the orders are not decaying".to_string(),
        };
        FieldError::new(
            "bake.max_scattering_orders",
            self.ceiling,
            format!(
                "the orders did not converge to bake.orders_tolerance = {} within it: order {} changed the sky by {}, the orders beyond it would by an estimated {} (ratio of successive orders {ratio:.3}); {suggestion}. Accepted: a ceiling the orders converge within (at most {MAX_SCATTERING_ORDERS}), a larger tolerance, or a fixed bake.scattering_orders",
                percent(tolerance),
                self.ceiling,
                percent(self.last().map_or(0.0, OrderMeasure::change)),
                percent(self.estimated_rest().unwrap_or(f64::INFINITY)),
            ),
        )
    }

    /// One line for the bake log and reports: how many orders, how far the last moved the
    /// sky, the estimated rest, whether the tail added it and the estimated error.
    pub fn summary(&self) -> String {
        let Some(last) = self.last() else {
            return "no order measured".to_string();
        };
        let how = match self.tolerance {
            Some(tolerance) => format!(
                "converged to {} after {} orders",
                percent(tolerance),
                last.order
            ),
            None => format!("{} orders (a fixed count)", last.order),
        };
        let rest = match (self.estimated_rest(), self.ratio()) {
            (Some(rest), Some(ratio)) => format!(
                "; the orders beyond it would by an estimated {} (ratio of successive orders {ratio:.3})",
                percent(rest)
            ),
            _ => String::new(),
        };
        let tail = match (self.tail_added, self.ratio()) {
            (Some(true), _) => match self.tail_uncertainty() {
                Some(uncertainty) => format!(
                    "; the geometric tail adds them, to within an estimated {}",
                    percent(uncertainty)
                ),
                None => "; the geometric tail adds them".to_string(),
            },
            (Some(false), _) if !self.geometric_tail => {
                "; no geometric tail (bake.geometric_tail is off)".to_string()
            }
            (Some(false), Some(ratio)) => format!(
                "; no geometric tail: the ratio {ratio:.3} is above {GEOMETRIC_TAIL_MAX_RATIO}, too slow a decay to trust it"
            ),
            (Some(false), None) => "; no geometric tail: it needs 3 orders".to_string(),
            (None, _) => String::new(),
        };
        format!(
            "{how}: the last changed the sky by {}{rest}{tail}",
            percent(last.change())
        )
    }
}

/// What the bake does after an order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderDecision {
    /// Compute the next order.
    Continue,
    /// The orders are done: on to the tail, if trusted, and the publishes.
    Stop,
}

/// The most orders a bake may compute, fixed or as the ceiling of orders chosen by convergence.
pub const MAX_SCATTERING_ORDERS: u32 = 256;

/// A fraction as a percentage with two significant figures or so (0.0031 → "0.31 %").
pub fn percent(fraction: f64) -> String {
    if !fraction.is_finite() {
        return "∞".to_string();
    }
    let value = fraction * 100.0;
    if value >= 10.0 {
        format!("{value:.0} %")
    } else if value >= 1.0 {
        format!("{value:.1} %")
    } else if value >= 0.01 {
        format!("{value:.2} %")
    } else {
        format!("{value:.1e} %")
    }
}
