//! A bake's sizes, sample counts, orders and precisions ([`BakeSettings`]), as a scene asks
//! for them, with what they cost on a device.

use super::*;

/// The optical depth of one quadrature step above which the scattering passes integrate in
/// optical depth ([`BakeSettings::exponential_quadrature_for`]; the rule of
/// shaders/common/thick_quadrature.wgsl). Simpson's rule on T = e^{−τ} over a pair of steps of
/// this depth each is 0.04 % high (0.5 % at 1, 5.9 % at 2); the rule in optical depth costs the
/// scattering passes some 30 % on lavapipe, so thinner atmospheres (the Earth's horizontal ray:
/// about 0.2 a step of 50) keep Simpson's.
pub const EXPONENTIAL_QUADRATURE_STEP_DEPTH: f64 = 0.5;

/// The change of ln σ_ext over one quadrature step above which the scattering passes take the
/// rule in optical depth as well ([`BakeSettings::exponential_quadrature_for`]): a layer thin
/// against the steps (a fog of 100 m scale height: e^{12} over a vertical step of 1.2 km), which
/// Simpson's rule takes for a parabola and integrates several times too large, and which the
/// rule cuts into sub-steps. The Earth's steepest step changes its aerosols' ln σ_ext by 1.0 over
/// the default 50 steps (1.2 km of scale height).
pub const EXPONENTIAL_QUADRATURE_LOG_CHANGE: f64 = 2.0;

/// Sizes, sample counts and orders of a bake.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BakeSettings {
    /// (μ, r).
    pub transmittance_size: [u32; 2],
    /// (μs, r).
    pub irradiance_size: [u32; 2],
    /// (ν, μs, μ, r).
    pub scattering_size: [u32; 4],
    /// Quadrature steps of the transmittance integral along each ray.
    pub transmittance_samples: u32,
    /// Quadrature steps along each view ray of the single and multiple scattering integrals.
    pub scattering_samples: u32,
    /// Zenith steps of the scattering density's direction grid (twice as many in azimuth).
    pub density_directions: u32,
    /// 1: single scattering only. With `orders_tolerance`, the most orders the bake may
    /// compute (`bake.max_scattering_orders`).
    pub scattering_orders: u32,
    /// Orders chosen by convergence (`bake.scattering_orders = "auto"`): the bake stops at the
    /// first order from 3 whose change of the sky, and the estimated rest of the series, are
    /// within this fraction (`bake.orders_tolerance`; [`convergence`]); reaching
    /// `scattering_orders` unconverged is an error. None: exactly `scattering_orders`.
    #[serde(default)]
    pub orders_tolerance: Option<f64>,
    /// Fold single Mie scattering's first channel into the scattering table's alpha (Bruneton
    /// 2017's combined textures: one 3D table fewer, Mie's other channels extrapolated from it).
    pub mie_in_alpha: bool,
    /// Largest sun zenith angle the scattering table covers, degrees (Bruneton: 102°).
    pub max_sun_zenith_deg: f64,
    /// Bake Hillaire's multiple-scattering transfer table Ψ too (read by the bench's march and
    /// exported; no frame pass reads it).
    #[serde(default)]
    pub multiple_scattering_transfer: bool,
    /// Add the orders' scattering density up and publish it (`TableId::MultipleDensity`), for
    /// the aerial perspective's march: what a scene with aerial perspective marched asks for
    /// (`render.aerial_perspective = "volume"`, the default, or `"march"`).
    #[serde(default)]
    pub multiple_density: bool,
    /// (μs, r) of Hillaire's multiple-scattering transfer table Ψ.
    pub transfer_size: [u32; 2],
    /// Add the orders beyond `scattering_orders` as a geometric series of the last two (from 3
    /// orders; see `geometric_tail` in shaders/common/lut_layout.wgsl).
    #[serde(default)]
    pub geometric_tail: bool,
    /// Storage of the transmittance table the frame reads.
    #[serde(default)]
    pub transmittance_precision: Precision,
    /// Storage of the irradiance and scattering tables the frame reads.
    #[serde(default)]
    pub scattering_precision: Precision,
    /// Strength of the logarithmic warp of the scattering table's μ rows, for shells much
    /// thinner than their planet (`lut::mapping::Mapping::mu_row_unit`); 0: Bruneton's rows.
    #[serde(default)]
    pub mu_warp: f64,
}

/// The storage precisions of a bake's published tables: `bake.transmittance_precision` (the
/// transmittance, as optical depth) and `bake.scattering_precision` (the rest), each a
/// [`Precision`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TablePrecisions {
    /// The transmittance table's.
    pub transmittance: Precision,
    /// The irradiance and scattering tables'.
    pub scattering: Precision,
}

impl TablePrecisions {
    /// Every table in f32.
    pub const F32: TablePrecisions = TablePrecisions {
        transmittance: Precision::F32,
        scattering: Precision::F32,
    };
    /// Every table in f16.
    pub const F16: TablePrecisions = TablePrecisions {
        transmittance: Precision::F16,
        scattering: Precision::F16,
    };
    /// The scattering and irradiance tables in f16, the transmittance in f32.
    pub const F16_EXCEPT_TRANSMITTANCE: TablePrecisions = TablePrecisions {
        transmittance: Precision::F32,
        scattering: Precision::F16,
    };

    /// The precisions `settings` bake with.
    pub fn of(settings: &BakeSettings) -> TablePrecisions {
        TablePrecisions {
            transmittance: settings.transmittance_precision,
            scattering: settings.scattering_precision,
        }
    }

    /// Their name in plans and reports: `f32`, `f16`, `f16 (transmittance f32)` or
    /// `f32 (transmittance f16)`.
    pub fn name(&self) -> &'static str {
        use Precision::{F16, F32};
        match (self.transmittance, self.scattering) {
            (F32, F32) => "f32",
            (F16, F16) => "f16",
            (F32, F16) => "f16 (transmittance f32)",
            (F16, F32) => "f32 (transmittance f16)",
        }
    }

    /// `settings` with these precisions.
    pub fn apply(&self, settings: &BakeSettings) -> BakeSettings {
        BakeSettings {
            transmittance_precision: self.transmittance,
            scattering_precision: self.scattering,
            ..settings.clone()
        }
    }
}

impl Default for BakeSettings {
    fn default() -> Self {
        Self::from_scene(&Scene::default_scene())
    }
}

impl BakeSettings {
    /// The bake a scene asks for: its `[bake]` table, with one order only when multiple
    /// scattering is off.
    pub fn from_scene(scene: &Scene) -> BakeSettings {
        let bake = &scene.bake;
        let mut scattering_size = bake.scattering_size;
        if scene.camera.ground_bound {
            scattering_size[3] = crate::scene::ground_bound_r_slices(scattering_size[3]);
        }
        BakeSettings {
            transmittance_size: bake.transmittance_size,
            irradiance_size: bake.irradiance_size,
            scattering_size,
            transmittance_samples: bake.transmittance_samples,
            scattering_samples: bake.scattering_samples,
            density_directions: bake.density_directions,
            scattering_orders: match bake.scattering_orders {
                _ if !scene.effects.multiple_scattering => 1,
                ScatteringOrders::Auto => bake.max_scattering_orders,
                ScatteringOrders::Fixed(orders) => orders,
            },
            orders_tolerance: match bake.scattering_orders {
                ScatteringOrders::Auto if scene.effects.multiple_scattering => {
                    Some(bake.orders_tolerance)
                }
                _ => None,
            },
            mie_in_alpha: bake.mie_in_alpha,
            max_sun_zenith_deg: bake.max_sun_zenith_deg,
            multiple_scattering_transfer: bake.multiple_scattering_transfer,
            multiple_density: scene.effects.aerial_perspective
                && scene.render.aerial_perspective.needs_multiple_density(),
            transfer_size: bake.transfer_size,
            geometric_tail: bake.geometric_tail,
            transmittance_precision: bake.transmittance_precision,
            scattering_precision: bake.scattering_precision,
            mu_warp: bake.mu_warp,
        }
    }

    /// Whether single Mie is folded into the scattering table's alpha for `atmosphere`: when
    /// the settings ask for it and the atmosphere has at most three channels (a fourth needs
    /// alpha itself). The one place this rule is written.
    pub fn mie_in_alpha_for(&self, atmosphere: &Atmosphere) -> bool {
        self.mie_in_alpha && atmosphere.channel_count() <= 3
    }

    /// The largest optical depth of one quadrature step along the scattering passes' view rays
    /// for `atmosphere`, in its most opaque channel: that of the longest ray through the
    /// densest air, the horizontal one from the ground to the top, over its
    /// `scattering_samples` steps (rounded up to even, as `simpson_steps` rounds them).
    pub fn largest_step_optical_depth(&self, atmosphere: &Atmosphere) -> f64 {
        let bottom = atmosphere.bottom_radius_m;
        let top = atmosphere.top_radius_m;
        let horizontal = ((top - bottom) * (top + bottom)).max(0.0).sqrt();
        let depth = crate::reference::optical_depth(
            atmosphere,
            glam::DVec3::new(0.0, 0.0, bottom),
            glam::DVec3::X,
            horizontal,
        )
        .iter()
        .map(|estimate| estimate.value)
        .fold(0.0, f64::max);
        let steps = self.scattering_samples.max(2);
        depth / (steps + (steps & 1)) as f64
    }

    /// The largest change of ln σ_ext over one of the `scattering_samples` steps of the vertical
    /// ray from the ground to the top, as the passes' sub-steps measure it
    /// (`step_extinction_change` in shaders/common/thick_quadrature.wgsl): per constituent that
    /// carries at least `LAYER_SHARE` of the extinction at a step's end or middle, how far its
    /// extinction at the middle stands off the chord of its ends, b of the largest of the three,
    /// read as the change L = −2 ln(1 − √(2b)) of the exponential that stands as far off. How thin
    /// the atmosphere's steepest layer is against the steps; a straight profile (the sides of a
    /// tent) counts as none, and a constituent absent at one of the three (a tent's ends) not at
    /// all.
    pub fn largest_step_extinction_change(&self, atmosphere: &Atmosphere) -> f64 {
        static LAYER_SHARE: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
        let share = *LAYER_SHARE.get_or_init(|| {
            crate::gpu::shader::f32_constant("common/thick_quadrature.wgsl", "LAYER_SHARE")
                .expect("the embedded shaders declare LAYER_SHARE") as f64
        });
        let samples = self.scattering_samples.max(2);
        let steps = samples + (samples & 1);
        let step_m = atmosphere.thickness_m() / steps as f64;
        let channels = atmosphere.channel_count();
        // Per constituent and channel, the extinction at an altitude (per m).
        let extinctions = |altitude_m: f64| -> Vec<Vec<f64>> {
            atmosphere
                .constituents
                .iter()
                .map(|constituent| {
                    let density = constituent.profile.density_at(altitude_m);
                    (0..channels)
                        .map(|channel| {
                            density
                                * (constituent.scattering_per_m[channel]
                                    + constituent.absorption_per_m[channel])
                        })
                        .collect()
                })
                .collect()
        };
        let mut bend = 0.0f64;
        for step in 0..steps {
            let nodes = [0.0, 0.5, 1.0].map(|at| extinctions((step as f64 + at) * step_m));
            let totals: Vec<Vec<f64>> = nodes
                .iter()
                .map(|node| {
                    (0..channels)
                        .map(|channel| node.iter().map(|values| values[channel]).sum())
                        .collect()
                })
                .collect();
            for ((lower, middle), upper) in nodes[0].iter().zip(&nodes[1]).zip(&nodes[2]) {
                for channel in 0..channels {
                    let [a, m, b] = [lower[channel], middle[channel], upper[channel]];
                    let carried = [a, m, b]
                        .iter()
                        .zip(&totals)
                        .map(|(value, total)| value / total[channel].max(1e-300))
                        .fold(0.0, f64::max);
                    if a.min(m).min(b) > 0.0 && carried >= share {
                        bend = bend.max((m - 0.5 * (a + b)).abs() / a.max(m).max(b));
                    }
                }
            }
        }
        -2.0 * (1.0 - (2.0 * bend.min(0.5)).sqrt()).max(1e-300).ln()
    }

    /// Whether the single- and multiple-scattering passes integrate their view rays in optical
    /// depth, with sub-steps across thin layers (shaders/common/thick_quadrature.wgsl), rather
    /// than by Simpson's rule: where some step is optically thicker than
    /// [`EXPONENTIAL_QUADRATURE_STEP_DEPTH`], which Simpson's rule overestimates and the orders
    /// amplify, or where the extinction changes by more than
    /// e^[`EXPONENTIAL_QUADRATURE_LOG_CHANGE`] over a step (docs/bake.md, "Thick
    /// atmospheres"). The one place this rule is written.
    pub fn exponential_quadrature_for(&self, atmosphere: &Atmosphere) -> bool {
        self.largest_step_optical_depth(atmosphere) > EXPONENTIAL_QUADRATURE_STEP_DEPTH
            || self.largest_step_extinction_change(atmosphere) > EXPONENTIAL_QUADRATURE_LOG_CHANGE
    }

    /// Whether the rule in optical depth looks for thin layers along each ray to cut its steps
    /// into sub-steps (`SUB_STEPS` in shaders/common/scattering_variant.wgsl): under that rule,
    /// where the vertical ray's steepest step changes a constituent's extinction by more than a
    /// sub-step may (`SUB_STEP_LOG_CHANGE` of shaders/common/thick_quadrature.wgsl). A slab of
    /// constant density has none, and spares the passes the search.
    pub fn sub_steps_for(&self, atmosphere: &Atmosphere) -> bool {
        static SUB_STEP_LOG_CHANGE: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
        let limit = *SUB_STEP_LOG_CHANGE.get_or_init(|| {
            crate::gpu::shader::f32_constant("common/thick_quadrature.wgsl", "SUB_STEP_LOG_CHANGE")
                .expect("the embedded shaders declare SUB_STEP_LOG_CHANGE") as f64
        });
        self.exponential_quadrature_for(atmosphere)
            && self.largest_step_extinction_change(atmosphere) > limit
    }

    /// Texels of the 3D-packed scattering table.
    pub fn scattering_texels(&self) -> u64 {
        self.scattering_size
            .iter()
            .map(|&size| size as u64)
            .product()
    }

    /// The orders a bake computes, as plans and table reasons say it: "orders 2 to 4", or
    /// with orders chosen by convergence "orders 2 to at most 64, until they converge to 0.50 %".
    pub fn orders_text(&self) -> String {
        match self.orders_tolerance {
            Some(tolerance) => format!(
                "orders 2 to at most {}, until they converge to {}",
                self.scattering_orders,
                convergence::percent(tolerance)
            ),
            None => format!("orders 2 to {}", self.scattering_orders),
        }
    }

    /// Whether the bake runs scattering orders beyond the first (and so needs their scratch
    /// tables and passes).
    pub fn has_orders(&self) -> bool {
        self.scattering_orders > 1
    }

    /// Bytes of every texture and buffer a bake of `atmosphere` allocates: the sum over its
    /// inventory ([`tables::inventory`]), which the baker allocates from.
    pub fn device_bytes(&self, atmosphere: &Atmosphere) -> u64 {
        tables::inventory(atmosphere, self)
            .iter()
            .map(tables::TableSpec::bytes)
            .sum()
    }

    /// Bytes of the final tables a bake of `atmosphere` publishes (what frames read, hosts bind
    /// and sets export, placeholders aside), at the settings' precisions: from the inventory.
    pub fn published_bytes(&self, atmosphere: &Atmosphere) -> u64 {
        tables::inventory(atmosphere, self)
            .iter()
            .filter(|spec| spec.role == tables::TableRole::Published)
            .map(tables::TableSpec::bytes)
            .sum()
    }

    /// Checks the settings against the device before any allocation: every table within the
    /// adapter's texture and buffer limits.
    pub fn check_device_limits(&self, context: &GpuContext) -> Result<(), FieldError> {
        if self.scattering_size[2] % 2 != 0 {
            return Err(FieldError::new(
                "bake.scattering_size[2]",
                self.scattering_size[2],
                "accepted: an even μ size (half the rows hit the ground)",
            ));
        }
        let capabilities = &context.capabilities;
        let largest = 16 * self.scattering_texels();
        if largest > capabilities.max_storage_buffer_binding_size {
            return Err(FieldError::new(
                "bake.scattering_size",
                format!("{:?} ({} MiB a table)", self.scattering_size, largest / (1024 * 1024)),
                format!("accepted: tables of at most {} MiB on adapter {} (max_storage_buffer_binding_size)", capabilities.max_storage_buffer_binding_size / (1024 * 1024), context.adapter.name),
            ));
        }
        let [nu, mu_s, mu, r] = self.scattering_size;
        let limit_3d = capabilities.max_texture_dimension_3d;
        if nu * mu_s > limit_3d || mu > limit_3d || r > limit_3d {
            return Err(FieldError::new(
                "bake.scattering_size",
                format!("{:?} (a {} × {} × {} texture)", self.scattering_size, nu as u64 * mu_s as u64, mu, r),
                format!("accepted: ν × μs, μ and r each at most {limit_3d} on adapter {} (max_texture_dimension_3d)", context.adapter.name),
            ));
        }
        // The incident field's rows hold the N × N directions of the density's grid.
        let directions = tables::density_theta_steps(self) as u64;
        if self.has_orders() && directions * directions > limit_3d as u64 {
            return Err(FieldError::new(
                "bake.density_directions",
                format!("{} (rows of {} directions in the incident-radiance texture)", self.density_directions, directions * directions),
                format!("accepted: at most {} on adapter {} (its square at most max_texture_dimension_3d, {limit_3d})", (limit_3d as f64).sqrt().floor(), context.adapter.name),
            ));
        }
        let limit_2d = capabilities.max_texture_dimension_2d;
        for (field, size) in [
            ("bake.transmittance_size", self.transmittance_size),
            ("bake.irradiance_size", self.irradiance_size),
        ] {
            if size.iter().any(|&side| side > limit_2d) {
                return Err(FieldError::new(field, format!("{size:?}"), format!("accepted: sides of at most {limit_2d} on adapter {} (max_texture_dimension_2d)", context.adapter.name)));
            }
        }
        Ok(())
    }
}
