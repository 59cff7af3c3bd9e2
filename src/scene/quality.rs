//! Quality presets: named `[bake]` tables chosen from the accuracy-versus-time front that
//! `skylut bench` measures (README, "What accuracy costs"), each the cheapest configuration of
//! that sweep under an error target (the worst channel's RMS relative radiance error over the
//! bench's main rays): `fast` 3 %, `balanced` 1 %, `reference-grade` 0.2 %.

use super::Bake;
use serde::{Deserialize, Serialize};

/// A quality preset.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Quality {
    Fast,
    Balanced,
    ReferenceGrade,
}

impl Quality {
    pub const ALL: [Quality; 3] = [Quality::Fast, Quality::Balanced, Quality::ReferenceGrade];

    pub fn name(&self) -> &'static str {
        match self {
            Quality::Fast => "fast",
            Quality::Balanced => "balanced",
            Quality::ReferenceGrade => "reference-grade",
        }
    }

    /// The error target the preset was chosen under (fraction).
    pub fn error_target(&self) -> f64 {
        match self {
            Quality::Fast => 0.03,
            Quality::Balanced => 0.01,
            Quality::ReferenceGrade => 0.002,
        }
    }

    /// The preset's `[bake]` table: sizes, samples, directions and orders; `mie_in_alpha`,
    /// `max_sun_zenith_deg` and the precisions are kept from `bake`.
    pub fn apply(&self, bake: &Bake) -> Bake {
        let (scattering_size, transmittance_size, transmittance_samples, scattering_samples, density_directions, scattering_orders) = match self {
            Quality::Fast => ([8, 16, 64, 16], [128, 32], 150, 30, 8, 3),
            Quality::Balanced => ([8, 32, 128, 32], [256, 64], 500, 50, 16, 4),
            Quality::ReferenceGrade => ([16, 32, 256, 64], [512, 128], 500, 100, 16, 10),
        };
        Bake { scattering_size, transmittance_size, transmittance_samples, scattering_samples, density_directions, scattering_orders, ..bake.clone() }
    }
}
