//! Phase functions: the angular distribution of scattered light.
//!
//! Every phase function here is normalised over the sphere, `∫ p(θ) dω = 1`, and is written as a
//! function of `cos θ` (θ the scattering angle, the angle between the direction the light
//! travels before and after scattering; `cos θ = 1` is forward scattering). Units: per steradian.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The phase function of a constituent.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PhaseSection", into = "PhaseSection")]
pub enum PhaseFunction {
    /// `3 / (16π) · (1 + cos²θ)`: scattering by particles much smaller than the wavelength.
    Rayleigh,
    /// Cornette and Shanks 1992, eq. 4 (the seed report's equation 1, there written without the
    /// power 3/2 of the denominator and without the 1/(4π) that normalises it):
    /// `3 / (8π) · (1 − g²) / (2 + g²) · (1 + cos²θ) / (1 + g² − 2 g cos θ)^(3/2)`.
    CornetteShanks {
        /// Asymmetry, −1 < g < 1.
        g: f64,
    },
    /// Henyey and Greenstein 1941: `(1 − g²) / (4π (1 + g² − 2 g cos θ)^(3/2))`.
    HenyeyGreenstein {
        /// Asymmetry, −1 < g < 1.
        g: f64,
    },
    /// `1 / (4π)`.
    Isotropic,
}

impl PhaseFunction {
    /// Value of the phase function (per steradian) for the cosine of the scattering angle.
    pub fn evaluate(&self, cos_theta: f64) -> f64 {
        let cos_theta = cos_theta.clamp(-1.0, 1.0);
        match *self {
            PhaseFunction::Rayleigh => 3.0 / (16.0 * PI) * (1.0 + cos_theta * cos_theta),
            PhaseFunction::CornetteShanks { g } => {
                let denominator = henyey_greenstein_denominator(g, cos_theta);
                3.0 / (8.0 * PI) * (1.0 - g * g) / (2.0 + g * g) * (1.0 + cos_theta * cos_theta)
                    / denominator
            }
            PhaseFunction::HenyeyGreenstein { g } => {
                (1.0 - g * g) / (4.0 * PI * henyey_greenstein_denominator(g, cos_theta))
            }
            PhaseFunction::Isotropic => 1.0 / (4.0 * PI),
        }
    }

    /// The asymmetry parameter g of the function, 0 for the symmetric ones.
    pub fn asymmetry(&self) -> f64 {
        match *self {
            PhaseFunction::CornetteShanks { g } | PhaseFunction::HenyeyGreenstein { g } => g,
            PhaseFunction::Rayleigh | PhaseFunction::Isotropic => 0.0,
        }
    }

    /// Stable integer code of the kind, shared with the shaders (`PHASE_*` in
    /// `shaders/common/atmosphere.wgsl`).
    pub fn gpu_code(&self) -> u32 {
        match self {
            PhaseFunction::Isotropic => 0,
            PhaseFunction::Rayleigh => 1,
            PhaseFunction::CornetteShanks { .. } => 2,
            PhaseFunction::HenyeyGreenstein { .. } => 3,
        }
    }

    /// Name of the kind as the scene file spells it.
    pub fn kind_name(&self) -> &'static str {
        match self {
            PhaseFunction::Isotropic => "isotropic",
            PhaseFunction::Rayleigh => "rayleigh",
            PhaseFunction::CornetteShanks { .. } => "cornette-shanks",
            PhaseFunction::HenyeyGreenstein { .. } => "henyey-greenstein",
        }
    }
}

/// `(1 + g² − 2 g cos θ)^(3/2)`, bounded away from zero: at g → 1 and cos θ → 1 it tends to
/// `(1 − g)³`, which is positive for every accepted |g| < 1.
fn henyey_greenstein_denominator(g: f64, cos_theta: f64) -> f64 {
    let base = (1.0 + g * g - 2.0 * g * cos_theta).max(f64::MIN_POSITIVE);
    base * base.sqrt()
}

/// The phase function as the scene file writes it: `{ kind = "henyey-greenstein", g = 0.76 }`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhaseSection {
    /// Which phase function.
    pub kind: PhaseKind,
    /// Its asymmetry, −1 < g < 1 (Cornette–Shanks and Henyey–Greenstein only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g: Option<f64>,
}

/// The kinds of phase function a scene may name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PhaseKind {
    /// `rayleigh`: 3/(16π) (1 + ν²).
    Rayleigh,
    /// `cornette-shanks`, with `g`.
    CornetteShanks,
    /// `henyey-greenstein`, with `g`.
    HenyeyGreenstein,
    /// `isotropic`: 1/(4π).
    Isotropic,
}

impl TryFrom<PhaseSection> for PhaseFunction {
    type Error = String;
    fn try_from(section: PhaseSection) -> Result<Self, String> {
        match (section.kind, section.g) {
            (PhaseKind::Rayleigh, None) => Ok(PhaseFunction::Rayleigh),
            (PhaseKind::Isotropic, None) => Ok(PhaseFunction::Isotropic),
            (PhaseKind::Rayleigh | PhaseKind::Isotropic, Some(_)) => Err(
                "phase.g applies only to kind = \"cornette-shanks\" or \"henyey-greenstein\""
                    .into(),
            ),
            (PhaseKind::CornetteShanks | PhaseKind::HenyeyGreenstein, None) => {
                Err("phase.g is required for this kind (accepted: -1 < g < 1)".into())
            }
            (kind, Some(g)) => {
                if !(g.is_finite() && g > -1.0 && g < 1.0) {
                    return Err(format!("phase.g = {g}: accepted: -1 < g < 1"));
                }
                Ok(if kind == PhaseKind::CornetteShanks {
                    PhaseFunction::CornetteShanks { g }
                } else {
                    PhaseFunction::HenyeyGreenstein { g }
                })
            }
        }
    }
}

impl From<PhaseFunction> for PhaseSection {
    fn from(phase: PhaseFunction) -> Self {
        match phase {
            PhaseFunction::Rayleigh => PhaseSection {
                kind: PhaseKind::Rayleigh,
                g: None,
            },
            PhaseFunction::Isotropic => PhaseSection {
                kind: PhaseKind::Isotropic,
                g: None,
            },
            PhaseFunction::CornetteShanks { g } => PhaseSection {
                kind: PhaseKind::CornetteShanks,
                g: Some(g),
            },
            PhaseFunction::HenyeyGreenstein { g } => PhaseSection {
                kind: PhaseKind::HenyeyGreenstein,
                g: Some(g),
            },
        }
    }
}
