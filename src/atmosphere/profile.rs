//! Density profiles: how the number density of a constituent varies with altitude.
//!
//! A profile is a stack of layers, after Bruneton 2017 (`DensityProfileLayer` in
//! `definitions.glsl`), generalised to any number of layers. Layer `i` covers altitudes
//! `[start_i, start_i + width_i)` above the bottom of the atmosphere; the last layer extends
//! upward without limit. Inside a layer the relative density at altitude `h` (metres above the
//! bottom radius, measured from the ground, not from the layer's start) is
//!
//! ```text
//! d(h) = clamp(exp_term · exp(exp_scale · h) + linear_term · h + constant_term, 0, 1)
//! ```
//!
//! so a constituent's extinction at altitude h is `β_ext · d(h)`. All lengths here are metres;
//! `exp_scale` and `linear_term` are per metre.

use serde::{Deserialize, Serialize};

/// One layer of a [`DensityProfile`]. Units: metres and per-metre.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DensityLayer {
    /// Thickness of the layer in metres (ignored for the last layer, which is unbounded).
    #[serde(default)]
    pub width_m: f64,
    /// Dimensionless factor of the exponential term.
    #[serde(default)]
    pub exp_term: f64,
    /// Rate of the exponential term, per metre (−1/H for a scale height H).
    #[serde(default)]
    pub exp_scale_per_m: f64,
    /// Slope of the linear term, per metre.
    #[serde(default)]
    pub linear_term_per_m: f64,
    /// Dimensionless constant term.
    #[serde(default)]
    pub constant_term: f64,
}

impl DensityLayer {
    /// Relative density of this layer's formula at altitude `altitude_m` (metres above the
    /// bottom radius), clamped to [0, 1] as Bruneton 2017 does (`GetLayerDensity`).
    pub fn density_at(&self, altitude_m: f64) -> f64 {
        let unclamped = self.exp_term * (self.exp_scale_per_m * altitude_m).exp()
            + self.linear_term_per_m * altitude_m
            + self.constant_term;
        unclamped.clamp(0.0, 1.0)
    }
}

/// A stack of density layers, bottom first. In a scene file it is written as one of the
/// shortcuts of [`ProfileSection`]; it is always written back as `kind = "layers"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ProfileSection", into = "ProfileSection")]
pub struct DensityProfile {
    /// The layers, from the ground up.
    pub layers: Vec<DensityLayer>,
}

impl DensityProfile {
    /// `d(h) = exp(−h / H)`: an exponential atmosphere of scale height `scale_height_m`.
    pub fn exponential(scale_height_m: f64) -> Self {
        DensityProfile {
            layers: vec![DensityLayer {
                width_m: 0.0,
                exp_term: 1.0,
                exp_scale_per_m: -1.0 / scale_height_m,
                linear_term_per_m: 0.0,
                constant_term: 0.0,
            }],
        }
    }

    /// `d(h) = 1` at every altitude.
    pub fn constant() -> Self {
        DensityProfile {
            layers: vec![DensityLayer {
                width_m: 0.0,
                exp_term: 0.0,
                exp_scale_per_m: 0.0,
                linear_term_per_m: 0.0,
                constant_term: 1.0,
            }],
        }
    }

    /// A tent (triangle) of peak 1 at `center_m`, falling linearly to 0 at
    /// `center_m ± half_width_m` and 0 outside: the ozone layer of Bruneton 2017 is
    /// `tent(25 km, 15 km)`. Two layers: rising below the centre, falling above it.
    pub fn tent(center_m: f64, half_width_m: f64) -> Self {
        DensityProfile {
            layers: vec![
                DensityLayer {
                    width_m: center_m,
                    exp_term: 0.0,
                    exp_scale_per_m: 0.0,
                    linear_term_per_m: 1.0 / half_width_m,
                    constant_term: 1.0 - center_m / half_width_m,
                },
                DensityLayer {
                    width_m: 0.0,
                    exp_term: 0.0,
                    exp_scale_per_m: 0.0,
                    linear_term_per_m: -1.0 / half_width_m,
                    constant_term: 1.0 + center_m / half_width_m,
                },
            ],
        }
    }

    /// Index of the layer that holds altitude `altitude_m` (metres above the bottom radius).
    /// Altitudes below 0 belong to the first layer, altitudes above the stack to the last.
    pub fn layer_index_at(&self, altitude_m: f64) -> usize {
        let mut layer_start_m = 0.0;
        for (index, layer) in self.layers.iter().enumerate() {
            if index + 1 == self.layers.len() || altitude_m < layer_start_m + layer.width_m {
                return index;
            }
            layer_start_m += layer.width_m;
        }
        0
    }

    /// Relative density (dimensionless, in [0, 1]) at `altitude_m` metres above the bottom.
    pub fn density_at(&self, altitude_m: f64) -> f64 {
        match self.layers.get(self.layer_index_at(altitude_m)) {
            Some(layer) => layer.density_at(altitude_m),
            None => 0.0,
        }
    }

    /// Altitudes (metres) where the density is not smooth: layer boundaries, and the points
    /// where a layer's formula crosses 0 or 1 and the clamp takes over (found in closed form for
    /// layers that are purely linear or purely exponential plus a constant, which covers every
    /// shortcut profile). Integrators split their intervals here.
    pub fn kink_altitudes_m(&self) -> Vec<f64> {
        let mut kinks = self.layer_boundaries_m();
        let mut layer_start_m = 0.0;
        for (index, layer) in self.layers.iter().enumerate() {
            let is_last = index + 1 == self.layers.len();
            let layer_end_m = if is_last {
                f64::INFINITY
            } else {
                layer_start_m + layer.width_m
            };
            for level in [0.0, 1.0] {
                let crossing = if layer.exp_term == 0.0 && layer.linear_term_per_m != 0.0 {
                    Some((level - layer.constant_term) / layer.linear_term_per_m)
                } else if layer.linear_term_per_m == 0.0
                    && layer.exp_term != 0.0
                    && layer.exp_scale_per_m != 0.0
                {
                    let ratio = (level - layer.constant_term) / layer.exp_term;
                    (ratio > 0.0).then(|| ratio.ln() / layer.exp_scale_per_m)
                } else {
                    None
                };
                if let Some(altitude) = crossing.filter(|altitude| {
                    altitude.is_finite() && *altitude > layer_start_m && *altitude < layer_end_m
                }) {
                    kinks.push(altitude);
                }
            }
            layer_start_m = layer_end_m;
        }
        kinks.sort_by(f64::total_cmp);
        // A clamp reached exactly at a layer boundary appears twice, a rounding apart.
        kinks.dedup_by(|later, earlier| (*later - *earlier).abs() <= 1e-9 * earlier.abs().max(1.0));
        kinks
    }

    /// Altitudes (metres) that resolve each exponential term's scale: from the layer's start,
    /// 1, 4, 16 and 64 scale heights along the decay, inside the layer. An integrator that
    /// splits at them cannot step over a layer far thinner than its first interval (a 10 m
    /// scale height seen along a 3000 km ray), where every node would sample zero density and
    /// the error estimate would call the missed layer converged.
    pub fn resolution_altitudes_m(&self) -> Vec<f64> {
        let mut altitudes = Vec::new();
        let mut layer_start_m = 0.0;
        for (index, layer) in self.layers.iter().enumerate() {
            let is_last = index + 1 == self.layers.len();
            let layer_end_m = if is_last {
                f64::INFINITY
            } else {
                layer_start_m + layer.width_m
            };
            if layer.exp_term != 0.0
                && layer.exp_scale_per_m != 0.0
                && layer.exp_scale_per_m.is_finite()
            {
                let scale_height_m = 1.0 / layer.exp_scale_per_m.abs();
                // A decaying term is densest at the layer's start, a growing one at its end.
                let origin_m = if layer.exp_scale_per_m < 0.0 {
                    layer_start_m
                } else {
                    layer_end_m
                };
                let toward = if layer.exp_scale_per_m < 0.0 {
                    1.0
                } else {
                    -1.0
                };
                if origin_m.is_finite() {
                    for multiple in [1.0, 4.0, 16.0, 64.0] {
                        let altitude = origin_m + toward * multiple * scale_height_m;
                        if altitude > layer_start_m && altitude < layer_end_m {
                            altitudes.push(altitude);
                        }
                    }
                }
            }
            layer_start_m = layer_end_m;
        }
        altitudes
    }

    /// Altitudes (metres) where one layer ends and the next begins, bottom first.
    pub fn layer_boundaries_m(&self) -> Vec<f64> {
        let mut boundaries = Vec::new();
        let mut layer_start_m = 0.0;
        for layer in self.layers.iter().take(self.layers.len().saturating_sub(1)) {
            layer_start_m += layer.width_m;
            boundaries.push(layer_start_m);
        }
        boundaries
    }
}

/// A density profile as the scene file writes it.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ProfileSection {
    /// `{ kind = "exponential", scale_height_m = 8000 }`
    Exponential {
        /// Altitude over which the density falls by e, metres.
        scale_height_m: f64,
    },
    /// `{ kind = "constant" }`
    Constant,
    /// `{ kind = "tent", center_m = 25000, half_width_m = 15000 }`
    Tent {
        /// Altitude of the peak (density 1), metres.
        center_m: f64,
        /// Distance from the peak to where the density reaches 0, metres.
        half_width_m: f64,
    },
    /// `{ kind = "layers", layers = [{ width_m = .., exp_term = .., ... }, ...] }`
    Layers {
        /// The layers, from the ground up.
        layers: Vec<DensityLayer>,
    },
}

impl TryFrom<ProfileSection> for DensityProfile {
    type Error = String;
    fn try_from(section: ProfileSection) -> Result<Self, String> {
        match section {
            ProfileSection::Exponential { scale_height_m } => {
                if !(scale_height_m.is_finite() && scale_height_m > 0.0) {
                    return Err(format!(
                        "profile.scale_height_m = {scale_height_m}: accepted: finite and > 0 m"
                    ));
                }
                Ok(DensityProfile::exponential(scale_height_m))
            }
            ProfileSection::Constant => Ok(DensityProfile::constant()),
            ProfileSection::Tent {
                center_m,
                half_width_m,
            } => {
                if !(half_width_m.is_finite() && half_width_m > 0.0) {
                    return Err(format!(
                        "profile.half_width_m = {half_width_m}: accepted: finite and > 0 m"
                    ));
                }
                if !(center_m.is_finite() && center_m >= 0.0) {
                    return Err(format!(
                        "profile.center_m = {center_m}: accepted: finite and >= 0 m"
                    ));
                }
                Ok(DensityProfile::tent(center_m, half_width_m))
            }
            ProfileSection::Layers { layers } => {
                if layers.is_empty() {
                    return Err("profile.layers = []: accepted: at least one layer".into());
                }
                Ok(DensityProfile { layers })
            }
        }
    }
}

impl From<DensityProfile> for ProfileSection {
    fn from(profile: DensityProfile) -> Self {
        ProfileSection::Layers {
            layers: profile.layers,
        }
    }
}
