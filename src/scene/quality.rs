//! Quality presets: named `[bake]` tables, each a configuration measured by `skylut bench` and
//! chosen by the rule of `bench::report::suggested_presets` (docs/accuracy.md;
//! error = the worst channel's RMS relative radiance error over the bench's main rays), measured
//! again with Simpson's rule and the geometric tail by `skylut bench --only presets` and, for
//! `fast`'s candidates, `--spectral-only --wavelengths 0` (`docs/bench/presets/`):
//! - `fast`: the fastest bake measured under 3 % (the sweep's baseline tables, 4 density
//!   directions, 4 orders, no tail: with 4 directions the orders come out high, and the tail
//!   extrapolates that; 100 transmittance samples, which keep the optical depth within 1e-4 of
//!   the reference where 500 cost a quarter of its bake);
//! - `balanced`, the default bake: the fastest under 1.5 % with horizon and twilight under 3 %
//!   (measured with 4 orders and the tail, where its orders chosen by convergence stop on the
//!   Earth);
//! - `reference-grade`: the lowest error measured with horizon and twilight under 3 % (100
//!   samples and 5 orders, no better than `balanced` within the reference's own noise; its
//!   orders converge to 0.05 %, which on the Earth is those 5).

use super::{Bake, ScatteringOrders};
use serde::{Deserialize, Serialize};

/// A quality preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum Quality {
    /// Small tables baked in seconds on a software adapter.
    Fast,
    /// The default tables.
    Balanced,
    /// The default tables with twice the scattering samples and orders converged ten times
    /// tighter (five on the Earth).
    ReferenceGrade,
}

impl Quality {
    /// Every preset, fastest first.
    pub const ALL: [Quality; 3] = [Quality::Fast, Quality::Balanced, Quality::ReferenceGrade];

    /// Its name in scene files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Quality::Fast => "fast",
            Quality::Balanced => "balanced",
            Quality::ReferenceGrade => "reference-grade",
        }
    }

    /// The preset's error as `skylut bench --only presets` measured it here (main rays, worst
    /// channel's RMS), read from the committed output, `docs/bench/presets/results.csv`, so the
    /// viewer's quality buttons quote what the bench last wrote; NaN where that file has no row
    /// for the preset.
    pub fn measured_error(&self) -> f64 {
        const RESULTS: &str = include_str!("../../docs/bench/presets/results.csv");
        let mut lines = RESULTS.lines();
        let header = crate::files::csv_fields(lines.next().unwrap_or_default());
        let columns: Vec<usize> = ["main_rms_r", "main_rms_g", "main_rms_b"]
            .iter()
            .filter_map(|name| header.iter().position(|column| column == name))
            .collect();
        lines
            .map(crate::files::csv_fields)
            .find(|fields| fields.first().map(String::as_str) == Some(self.name()))
            .and_then(|fields| {
                columns
                    .iter()
                    .map(|&column| fields.get(column)?.parse::<f64>().ok())
                    .collect::<Option<Vec<f64>>>()
            })
            .filter(|errors| errors.len() == 3)
            .map_or(f64::NAN, |errors| errors.into_iter().fold(0.0, f64::max))
    }

    /// The preset's `[bake]` table: sizes, samples, directions, orders and the tail; `mie_in_alpha`,
    /// `max_sun_zenith_deg`, the precisions and Ψ's size are kept from `bake`.
    pub fn apply(&self, bake: &Bake) -> Bake {
        let defaults = Bake::default();
        let balanced = Bake {
            scattering_orders: defaults.scattering_orders,
            orders_tolerance: defaults.orders_tolerance,
            max_scattering_orders: defaults.max_scattering_orders,
            transmittance_size: defaults.transmittance_size,
            scattering_size: defaults.scattering_size,
            irradiance_size: defaults.irradiance_size,
            transmittance_samples: defaults.transmittance_samples,
            scattering_samples: defaults.scattering_samples,
            density_directions: defaults.density_directions,
            geometric_tail: defaults.geometric_tail,
            ..bake.clone()
        };
        match self {
            Quality::Fast => Bake {
                scattering_orders: ScatteringOrders::Fixed(4),
                scattering_size: [8, 16, 64, 16],
                density_directions: 4,
                geometric_tail: false,
                transmittance_samples: 100,
                ..balanced
            },
            Quality::Balanced => balanced,
            Quality::ReferenceGrade => Bake {
                scattering_samples: 100,
                orders_tolerance: 0.0005,
                ..balanced
            },
        }
    }
}
