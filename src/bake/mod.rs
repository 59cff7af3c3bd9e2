//! The GPU bake: compute passes that fill the tables of the Bruneton 2017 scheme, and the bake
//! graph that re-bakes a table only when a parameter it depends on changed.
//!
//! Nodes, in order (each a hash key of exactly what it depends on):
//! - `transmittance`: radii, every constituent's extinction and profile, the table's size and
//!   samples;
//! - `multiple_scattering_transfer` (Hillaire 2020's Ψ, only with
//!   `BakeSettings::multiple_scattering_transfer`): transmittance's key, scattering
//!   coefficients, the ground albedo and its size;
//! - `single_scattering`: transmittance's key, scattering coefficients, which table holds each
//!   constituent and the phase ratios folded into it, scattering size, samples, the minimum sun
//!   zenith, the μ rows' warp;
//! - `multiple_scattering` (orders 2…N with the indirect irradiance; order 2's ground light,
//!   the direct sunlight, comes from the transmittance table where it is needed): single
//!   scattering's key, every phase function, the ground albedo, the orders, the irradiance
//!   size, the direction counts and the tail;
//! - `publish`: each final table copied into the texture frames sample and sets export, at the
//!   precision the scene asks for, whenever its source was re-baked or its texture allocated
//!   anew (a change of precision alone re-bakes nothing but this copy).
//!
//! The tables themselves are described once, by [`tables::inventory`]. Tables are baked per
//! unit solar irradiance, so the irradiance, the sun's size, the exposure and the camera
//! re-bake nothing. A bake advances one step per [`Baker::step`] call (one node, one order or
//! part of one, one published table), so an interactive caller never blocks long; a caller
//! with its own command encoder records steps into it with [`Baker::record_step`] (and calls
//! [`Baker::finish_step`] after each, for the orders' convergence).

pub mod convergence;
pub mod limits;
mod pipelines;
pub mod specialise;
pub mod tables;

use crate::atmosphere::Atmosphere;
use crate::error::FieldError;
use crate::gpu::pipeline::Extent;
use crate::gpu::profiler::{PassTiming, Profiler};
use crate::gpu::reflect::Resource;
use crate::gpu::uniforms::{self, AtmosphereBuffers, AtmosphereGpu, LutLayoutGpu};
use crate::gpu::{GpuContext, GpuError};
use crate::scene::{Precision, ScatteringOrders, Scene};
pub use convergence::{
    OrderConvergence, OrderDecision, OrderMeasure, GEOMETRIC_TAIL_MAX_RATIO,
    GEOMETRIC_TAIL_TEXEL_RATIO,
};
use pipelines::{BakePipelines, Pass};
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use tables::{BakeTables, TableId, TableStorage};

/// The optical depth of one quadrature step above which the scattering passes integrate by the
/// exponential Simpson's rule ([`BakeSettings::exponential_quadrature_for`]). Simpson's rule on
/// T = e^{−τ} over a pair of steps of this depth each is 0.04 % high (0.5 % at 1, 5.9 % at 2);
/// the exponential rule costs the scattering passes some 30 % on lavapipe, so thinner
/// atmospheres (the Earth's horizontal ray: about 0.2 a step of 50) keep Simpson's.
pub const EXPONENTIAL_QUADRATURE_STEP_DEPTH: f64 = 0.5;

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

    /// Whether the single- and multiple-scattering passes integrate their view rays by the
    /// exponential Simpson's rule (`exponential_simpson_pair` in
    /// shaders/common/atmosphere.wgsl) rather than Simpson's: where some step is optically
    /// thicker than [`EXPONENTIAL_QUADRATURE_STEP_DEPTH`], which Simpson's rule overestimates
    /// and the orders amplify (docs/bake.md, "Thick atmospheres"). The one place this rule is
    /// written.
    pub fn exponential_quadrature_for(&self, atmosphere: &Atmosphere) -> bool {
        self.largest_step_optical_depth(atmosphere) > EXPONENTIAL_QUADRATURE_STEP_DEPTH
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

/// The passes a first bake of `atmosphere` with `settings` runs, each named as its timings are,
/// in the order they first run, with what it makes: the passes of [`first_bake_steps`], the
/// schedule [`Baker::prepare`] records.
pub fn planned_passes(
    atmosphere: &Atmosphere,
    settings: &BakeSettings,
) -> Vec<(&'static str, String)> {
    let mut passes: Vec<(&'static str, String)> = Vec::new();
    for (step, _) in first_bake_steps(atmosphere, settings) {
        let Some(name) = step.pass_name() else {
            continue;
        };
        if !passes.iter().any(|(planned, _)| *planned == name) {
            passes.push((name, step.purpose(atmosphere, settings)));
        }
    }
    passes
}

/// A node of the bake graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// The transmittance table.
    Transmittance,
    /// Hillaire's Ψ table.
    MultipleScatteringTransfer,
    /// Single scattering, tables A and B.
    SingleScattering,
    /// Orders 2 and up, with the ground irradiance.
    MultipleScattering,
    /// The final tables copied into their published textures.
    Publish,
}

impl Node {
    /// The node's name in reports and plans.
    pub fn name(&self) -> &'static str {
        match self {
            Node::Transmittance => "transmittance",
            Node::MultipleScatteringTransfer => "multiple_scattering_transfer",
            Node::SingleScattering => "single_scattering",
            Node::MultipleScattering => "multiple_scattering",
            Node::Publish => "publish",
        }
    }
}

impl std::fmt::Display for Node {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str(self.name())
    }
}

/// One step of a bake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Rows `first..first + count` of the transmittance table (every row, or ranges of them
    /// when steps are split: `Baker::set_slices_per_step`).
    Transmittance {
        /// The first row or slice.
        first: u32,
        /// How many.
        count: u32,
    },
    /// Hillaire's Ψ table, whole.
    MultipleScatteringTransfer,
    /// r slices `first..first + count` of the single-scattering tables.
    SingleScattering {
        /// The first row or slice.
        first: u32,
        /// How many.
        count: u32,
    },
    /// Clear the sums of the orders (no compute pass).
    BeginOrders,
    /// One pass of an order: the density of r slices `first..first + count` (every slice, or
    /// ranges of them when steps are split: `Baker::set_slices_per_step`), then the indirect
    /// irradiance, then the multiple scattering of the same ranges, in that order.
    OrderPart {
        /// The order, 2 and up.
        order: u32,
        /// Which pass of it, over which slices.
        part: OrderPart,
    },
    /// The geometric tail of the orders beyond `order`, the last computed, added to the sums
    /// of the radiance and the ground irradiance (shaders/geometric_tail.wgsl). Planned after
    /// the last order and run only where the measured ratio of successive orders trusts it
    /// ([`OrderConvergence::tail_trusted`]); with orders chosen by convergence, `order` is
    /// the ceiling until the orders stop.
    GeometricTail {
        /// The last order computed.
        order: u32,
    },
    /// A final table copied into its published texture: slices `first..first + count` of a 3D
    /// table, all of a 2D one (0, 1).
    Publish {
        /// The final table.
        table: TableId,
        /// The first slice.
        first: u32,
        /// How many.
        count: u32,
    },
}

/// A part of an order split into r slices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderPart {
    /// The incident radiance of r slices `first..first + count`, which their density sums.
    Incident {
        /// The first row or slice.
        first: u32,
        /// How many.
        count: u32,
    },
    /// The scattering density of r slices `first..first + count`.
    Density {
        /// The first row or slice.
        first: u32,
        /// How many.
        count: u32,
    },
    /// The indirect irradiance of rows `first..first + count` of the irradiance table (its r
    /// rows, in proportion to the r slices when steps are split).
    Irradiance {
        /// The first row or slice.
        first: u32,
        /// How many.
        count: u32,
    },
    /// The multiple scattering of r slices `first..first + count`, added to the sum.
    Multiple {
        /// The first row or slice.
        first: u32,
        /// How many.
        count: u32,
    },
}

impl Step {
    /// The node this step belongs to.
    pub fn node(&self) -> Node {
        match self {
            Step::Transmittance { .. } => Node::Transmittance,
            Step::MultipleScatteringTransfer => Node::MultipleScatteringTransfer,
            Step::SingleScattering { .. } => Node::SingleScattering,
            Step::BeginOrders | Step::OrderPart { .. } | Step::GeometricTail { .. } => {
                Node::MultipleScattering
            }
            Step::Publish { .. } => Node::Publish,
        }
    }

    /// The order this step finishes, in a bake of `r_slices` r slices: the order of its last
    /// step, the radiance of the r slices that end the table.
    pub fn finished_order(&self, r_slices: u32) -> Option<u32> {
        match self {
            Step::OrderPart {
                order,
                part: OrderPart::Multiple { first, count },
            } if first + count == r_slices => Some(*order),
            _ => None,
        }
    }

    /// The scattering order the step computes (1 outside the orders).
    pub fn order(&self) -> u32 {
        match self {
            Step::OrderPart { order, .. } | Step::GeometricTail { order } => *order,
            _ => 1,
        }
    }

    /// The compute pass this step records (None: a publish, which records
    /// [`pipelines::PUBLISH_PASS`], or the clear that begins the orders, which records none).
    pub(crate) fn pass(&self) -> Option<Pass> {
        Some(match self {
            Step::Transmittance { .. } => Pass::Transmittance,
            Step::MultipleScatteringTransfer => Pass::MultipleScatteringTransfer,
            Step::SingleScattering { .. } => Pass::SingleScattering,
            Step::BeginOrders => return None,
            Step::GeometricTail { .. } => Pass::GeometricTail,
            Step::OrderPart { part, .. } => match part {
                OrderPart::Incident { .. } => Pass::IncidentRadiance,
                OrderPart::Density { .. } => Pass::ScatteringDensity,
                OrderPart::Irradiance { .. } => Pass::IndirectIrradiance,
                OrderPart::Multiple { .. } => Pass::MultipleScattering,
            },
            Step::Publish { .. } => return None,
        })
    }

    /// What the pass of this step makes, for a bake of `atmosphere` with `settings` (the plan's
    /// reason for the pass).
    pub fn purpose(&self, atmosphere: &Atmosphere, settings: &BakeSettings) -> String {
        let orders = settings.orders_text();
        match self {
            Step::Transmittance { .. } => "the transmittance table".to_string(),
            Step::MultipleScatteringTransfer => {
                "the transfer table Ψ (bake.multiple_scattering_transfer)".to_string()
            }
            Step::SingleScattering { .. } if settings.has_orders() => {
                "the single-scattering tables, which the orders start from".to_string()
            }
            Step::SingleScattering { .. } => "the single-scattering tables (multiple scattering is off: no order passes, no order tables)".to_string(),
            Step::BeginOrders => format!("the sums of {orders} cleared"),
            Step::OrderPart {
                part: OrderPart::Incident { .. },
                ..
            } => format!("per order, the light arriving from each direction of the density's grid, the ground's included (for order 2 the direct sunlight on it, from the transmittance) ({orders})"),
            Step::OrderPart { .. } => format!("per order, {orders}"),
            Step::GeometricTail { .. } => format!("the orders beyond the last, as a geometric series of the last two (bake.geometric_tail), where their measured ratio is at most {GEOMETRIC_TAIL_MAX_RATIO} ({orders})"),
            Step::Publish { .. } => {
                let published: Vec<&str> = tables::inventory(atmosphere, settings)
                    .iter()
                    .filter(|spec| spec.role == tables::TableRole::Published)
                    .map(|spec| spec.id.name())
                    .collect();
                format!(
                    "the final tables into the textures frames sample, as {}: {}",
                    TablePrecisions::of(settings).name(),
                    published.join(", ")
                )
            }
        }
    }

    /// The name of the pass this step records, as its timing is labelled (None: it records
    /// none).
    pub fn pass_name(&self) -> Option<&'static str> {
        match self {
            Step::Publish { .. } => Some(pipelines::PUBLISH_PASS),
            _ => self.pass().map(|pass| pass.name()),
        }
    }

    /// The first row or slice of the step's range, which its pass reads as
    /// `LutLayout.r_slice_offset` (0 where it covers a whole table).
    fn first(&self) -> u32 {
        match self {
            Step::Transmittance { first, .. }
            | Step::SingleScattering { first, .. }
            | Step::Publish { first, .. } => *first,
            Step::OrderPart {
                part:
                    OrderPart::Incident { first, .. }
                    | OrderPart::Density { first, .. }
                    | OrderPart::Irradiance { first, .. }
                    | OrderPart::Multiple { first, .. },
                ..
            } => *first,
            _ => 0,
        }
    }
}

impl std::fmt::Display for Step {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let node = self.node();
        match self {
            Step::OrderPart {
                order,
                part: OrderPart::Incident { first, count },
            } => write!(
                formatter,
                "{node} (order {order}, incident radiance of r slices {first}–{})",
                first + count - 1
            ),
            Step::OrderPart {
                order,
                part: OrderPart::Density { first, count },
            } => write!(
                formatter,
                "{node} (order {order}, density of r slices {first}–{})",
                first + count - 1
            ),
            Step::OrderPart {
                order,
                part: OrderPart::Irradiance { first, count },
            } => write!(
                formatter,
                "{node} (order {order}, indirect irradiance of rows {first}–{})",
                first + count - 1
            ),
            Step::OrderPart {
                order,
                part: OrderPart::Multiple { first, count },
            } => write!(
                formatter,
                "{node} (order {order}, radiance of r slices {first}–{})",
                first + count - 1
            ),
            Step::BeginOrders => write!(formatter, "{node} (clear the sums)"),
            Step::GeometricTail { order } => {
                write!(formatter, "{node} (geometric tail beyond order {order})")
            }
            Step::Transmittance { first, count } => {
                write!(formatter, "{node} (rows {first}–{})", first + count - 1)
            }
            Step::SingleScattering { first, count } => {
                write!(formatter, "{node} (r slices {first}–{})", first + count - 1)
            }
            Step::Publish {
                table,
                first,
                count,
            } => write!(
                formatter,
                "{node} ({}, slices {first}–{})",
                table.name(),
                first + count - 1
            ),
            _ => write!(formatter, "{node}"),
        }
    }
}

/// What one step did, and why it ran.
#[derive(Clone, Debug)]
pub struct NodeRun {
    /// The step.
    pub step: Step,
    /// The step as text (`Step`'s `Display`).
    pub node: String,
    /// Why it ran: the first bake, or which input of the node changed.
    pub reason: String,
    /// Its compute passes with their times.
    pub passes: Vec<PassTiming>,
    /// The step that finished an order: what the order did to the sky.
    pub measure: Option<OrderMeasure>,
}

/// What one call of [`Baker::bake`] did.
#[derive(Clone, Debug, Default)]
pub struct BakeReport {
    /// The steps that ran, in order.
    pub runs: Vec<NodeRun>,
    /// The orders this bake computed, as measured, and how they ended (None: it computed none).
    pub orders: Option<OrderConvergence>,
}

impl BakeReport {
    /// Names of the nodes that ran, each once, in order.
    pub fn nodes(&self) -> Vec<&'static str> {
        let mut names: Vec<&'static str> = Vec::new();
        for run in &self.runs {
            let name = run.step.node().name();
            if !names.contains(&name) {
                names.push(name);
            }
        }
        names
    }

    /// The passes' times summed, milliseconds.
    pub fn total_milliseconds(&self) -> f64 {
        self.runs
            .iter()
            .flat_map(|run| &run.passes)
            .map(|pass| pass.milliseconds)
            .sum()
    }

    /// Milliseconds of the passes named `pass`, summed over the runs.
    pub fn pass_milliseconds(&self, pass: &str) -> f64 {
        self.runs
            .iter()
            .flat_map(|run| &run.passes)
            .filter(|timing| timing.label == pass)
            .map(|timing| timing.milliseconds)
            .sum()
    }
}

/// Hash keys of the nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct NodeKeys {
    transmittance: u64,
    single_scattering: u64,
    multiple_scattering: u64,
    transfer: u64,
}

impl NodeKeys {
    fn of(&self, node: Node) -> u64 {
        match node {
            Node::Transmittance => self.transmittance,
            Node::MultipleScatteringTransfer => self.transfer,
            Node::SingleScattering => self.single_scattering,
            Node::MultipleScattering => self.multiple_scattering,
            Node::Publish => 0,
        }
    }
}

fn hash_f64s(hasher: &mut DefaultHasher, values: &[f64]) {
    for value in values {
        value.to_bits().hash(hasher);
    }
}

fn node_keys(atmosphere: &Atmosphere, settings: &BakeSettings) -> NodeKeys {
    let mut hasher = DefaultHasher::new();
    hash_f64s(
        &mut hasher,
        &[atmosphere.bottom_radius_m, atmosphere.top_radius_m],
    );
    for constituent in &atmosphere.constituents {
        hash_f64s(&mut hasher, &constituent.extinction_per_m());
        for layer in &constituent.profile.layers {
            hash_f64s(
                &mut hasher,
                &[
                    layer.width_m,
                    layer.exp_term,
                    layer.exp_scale_per_m,
                    layer.linear_term_per_m,
                    layer.constant_term,
                ],
            );
        }
    }
    settings.transmittance_size.hash(&mut hasher);
    settings.transmittance_samples.hash(&mut hasher);
    let transmittance = hasher.finish();

    let mut transfer_hasher = DefaultHasher::new();
    transmittance.hash(&mut transfer_hasher);
    for constituent in &atmosphere.constituents {
        hash_f64s(&mut transfer_hasher, &constituent.scattering_per_m);
    }
    hash_f64s(&mut transfer_hasher, &atmosphere.ground_albedo);
    settings.transfer_size.hash(&mut transfer_hasher);
    let transfer = transfer_hasher.finish();

    let table_b = uniforms::table_b_phase(atmosphere);
    for constituent in &atmosphere.constituents {
        hash_f64s(&mut hasher, &constituent.scattering_per_m);
        let table = uniforms::scattering_table_of(constituent.phase);
        table.hash(&mut hasher);
        // The phase enters single scattering only as a ratio to its table's own phase.
        let reference = if table == 0 {
            crate::atmosphere::PhaseFunction::Rayleigh
        } else {
            table_b
        };
        if constituent.phase != reference {
            format!("{:?}/{:?}", constituent.phase, reference).hash(&mut hasher);
        }
    }
    settings.scattering_size.hash(&mut hasher);
    settings.scattering_samples.hash(&mut hasher);
    hash_f64s(
        &mut hasher,
        &[settings.max_sun_zenith_deg, settings.mu_warp],
    );
    let single_scattering = hasher.finish();

    for constituent in &atmosphere.constituents {
        format!("{:?}", constituent.phase).hash(&mut hasher);
    }
    format!("{table_b:?}").hash(&mut hasher);
    hash_f64s(&mut hasher, &atmosphere.ground_albedo);
    settings.irradiance_size.hash(&mut hasher);
    settings.scattering_orders.hash(&mut hasher);
    settings
        .orders_tolerance
        .map(f64::to_bits)
        .hash(&mut hasher);
    settings.density_directions.hash(&mut hasher);
    settings.geometric_tail.hash(&mut hasher);
    let multiple_scattering = hasher.finish();
    NodeKeys {
        transmittance,
        single_scattering,
        multiple_scattering,
        transfer,
    }
}

/// Which of the optional tables a bake of an atmosphere with some settings stores. A table that
/// is not stored is a one-texel placeholder on the device, absent from the exported set, and
/// zero to every lookup (`LutLayoutGpu::absent_tables`): the effect it serves costs no memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StoredTables {
    /// The single-Mie table is a final table: some constituent of table B scatters, and Mie is
    /// not folded into the scattering table's alpha.
    pub single_mie: bool,
    /// The multiple-scattering and ground-irradiance tables: only orders beyond the first fill
    /// them (without orders the ground gets no skylight).
    pub multiple: bool,
    /// The ground-irradiance table (the same rule as `multiple`).
    pub irradiance: bool,
    /// Some constituent of table B scatters: the bake's table B is full size (single Mie, its
    /// alpha copy, order 2's light come from it).
    pub table_b_scatters: bool,
    /// Hillaire's Ψ is baked (`BakeSettings::multiple_scattering_transfer`).
    pub transfer: bool,
}

impl StoredTables {
    /// Which tables a bake of `atmosphere` with `settings` stores.
    pub fn of(atmosphere: &Atmosphere, settings: &BakeSettings) -> StoredTables {
        let table_b = uniforms::table_scatters(atmosphere, 1);
        let orders = settings.has_orders();
        StoredTables {
            single_mie: table_b && !settings.mie_in_alpha_for(atmosphere),
            multiple: orders,
            irradiance: orders,
            table_b_scatters: table_b,
            transfer: settings.multiple_scattering_transfer,
        }
    }

    /// The final tables a set of this bake leaves out (`irradiance`, `single_mie`, `multiple`,
    /// `transfer`), each with the reason.
    pub fn omitted(&self) -> Vec<OmittedTable> {
        let mut omitted = Vec::new();
        let mut omit = |table: &str, reason: &str| {
            omitted.push(OmittedTable {
                table: table.to_string(),
                reason: reason.to_string(),
            })
        };
        if !self.irradiance {
            omit("irradiance", "multiple scattering is off (scattering_orders = 1): the ground's skylight comes from the orders, so it is zero");
        }
        if !self.single_mie {
            omit(
                "single_mie",
                if self.table_b_scatters {
                    "Mie is folded into the scattering table's alpha (mie_in_alpha)"
                } else {
                    "no constituent of table B (a Mie-like phase function) scatters, so it is zero"
                },
            );
        }
        if !self.multiple {
            omit(
                "multiple",
                "multiple scattering is off (scattering_orders = 1), so it is zero",
            );
        }
        if !self.transfer {
            omit("transfer", "Hillaire's Ψ was not asked for (bake.multiple_scattering_transfer = false): no frame pass reads it");
        }
        omitted
    }

    /// The `LutLayoutGpu::absent_tables` bits of the published tables that are placeholders.
    pub fn absent_bits(&self) -> u32 {
        let mut bits = 0;
        for (stored, bit) in [
            (self.single_mie, uniforms::ABSENT_SINGLE_B),
            (self.multiple, uniforms::ABSENT_MULTIPLE),
            (self.irradiance, uniforms::ABSENT_IRRADIANCE),
        ] {
            if !stored {
                bits |= bit;
            }
        }
        bits
    }
}

/// A final table a set leaves out, and why (in a set's manifest, `lut.omitted_tables`).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OmittedTable {
    /// The table's name in a set (`single_mie`, `transfer`, …).
    pub table: String,
    /// Why the set has no such table.
    pub reason: String,
}

/// The key each node was last baked with; None while a node has never been baked, or while a
/// bake of it is in progress (its tables then hold neither the old texels nor the new).
#[derive(Clone, Copy, Debug, Default)]
struct Baked {
    transmittance: Option<u64>,
    transfer: Option<u64>,
    single_scattering: Option<u64>,
    multiple_scattering: Option<u64>,
    /// For each published table ([`TableId::PUBLISHED`] order): the key of the node whose
    /// tables it was published from.
    published: [Option<u64>; 5],
}

impl Baked {
    fn slot(&mut self, node: Node) -> Option<&mut Option<u64>> {
        match node {
            Node::Transmittance => Some(&mut self.transmittance),
            Node::MultipleScatteringTransfer => Some(&mut self.transfer),
            Node::SingleScattering => Some(&mut self.single_scattering),
            Node::MultipleScattering => Some(&mut self.multiple_scattering),
            Node::Publish => None,
        }
    }
}

/// The node whose tables a published table is copied from.
fn source_node(table: TableId) -> Node {
    match table {
        TableId::Transmittance => Node::Transmittance,
        TableId::Scattering | TableId::SingleMie => Node::SingleScattering,
        _ => Node::MultipleScattering,
    }
}

/// The node whose passes fill a table of the inventory (Publish for the published ones).
fn producer(table: TableId) -> Node {
    match table {
        TableId::BakeTransmittance => Node::Transmittance,
        TableId::Transfer => Node::MultipleScatteringTransfer,
        TableId::SingleA | TableId::SingleB => Node::SingleScattering,
        TableId::DeltaIrradiance(_)
        | TableId::DeltaMultiple(_)
        | TableId::IncidentRadiance
        | TableId::Density
        | TableId::IrradianceSum
        | TableId::MultipleSum => Node::MultipleScattering,
        _ => Node::Publish,
    }
}

/// A bake's progress after one of its steps ([`Baker::bake_observed`]).
#[derive(Clone, Copy, Debug)]
pub struct BakeProgress<'a> {
    /// Steps finished, this one included.
    pub done: usize,
    /// Steps the bake was planned with.
    pub total: usize,
    /// The step that just finished: what ran, why, and its passes' times.
    pub run: &'a NodeRun,
}

/// What a bake must redo, beside its atmosphere and settings: the key each node was last baked
/// with, the tables allocated anew, and how the steps are split.
struct ScheduleState<'a> {
    keys: NodeKeys,
    baked: Baked,
    fresh: &'a [TableId],
    first_bake: bool,
    slices_per_step: Option<u32>,
}

/// The steps of a bake of `atmosphere` with `settings` from `state`, each with why it runs: the
/// nodes whose key changed or whose tables were allocated anew, what depends on them, and the
/// publishes of what they re-baked. The one schedule: [`Baker::prepare`] records it and
/// [`planned_passes`] (the plan's bake passes) reads a first bake's.
fn schedule(
    atmosphere: &Atmosphere,
    settings: &BakeSettings,
    inventory: &[tables::TableSpec],
    state: &ScheduleState,
) -> Vec<(Step, String)> {
    let spec = |table: TableId| inventory.iter().find(|spec| spec.id == table);
    let fresh = state.fresh;
    let allocated_anew = |node: Node| fresh.iter().any(|&table| producer(table) == node);
    let first_bake = state.first_bake;
    let baked = state.baked;
    let keys = state.keys;
    let reason = |node: Node,
                  baked_key: Option<u64>,
                  upstream: Option<(Node, bool)>|
     -> Option<String> {
        if let Some((upstream, true)) = upstream {
            return Some(format!("{upstream} re-baked"));
        }
        match baked_key {
            None if first_bake => Some("first bake".to_string()),
            None => Some("not baked yet, or its last bake was left unfinished".to_string()),
            Some(key) if key != keys.of(node) => Some(match node {
                Node::Transmittance => "its parameters changed (radii, extinction, profiles or table size)".to_string(),
                Node::MultipleScatteringTransfer => "its parameters changed (scattering coefficients, ground albedo or size)".to_string(),
                Node::SingleScattering => "its parameters changed (scattering coefficients, phase ratios, sizes or samples)".to_string(),
                _ => "its parameters changed (phase functions, ground albedo, orders or directions)".to_string(),
            }),
            _ if allocated_anew(node) => Some("its tables were allocated anew".to_string()),
            _ => None,
        }
    };
    let transmittance = reason(Node::Transmittance, baked.transmittance, None);
    let transfer = if settings.multiple_scattering_transfer {
        reason(
            Node::MultipleScatteringTransfer,
            baked.transfer,
            Some((Node::Transmittance, transmittance.is_some())),
        )
    } else {
        None
    };
    let single = reason(
        Node::SingleScattering,
        baked.single_scattering,
        Some((Node::Transmittance, transmittance.is_some())),
    );
    let multiple = if settings.has_orders() {
        reason(
            Node::MultipleScattering,
            baked.multiple_scattering,
            Some((Node::SingleScattering, single.is_some())),
        )
    } else {
        None
    };
    // One pass a step, in ranges of r slices when steps are split (`set_slices_per_step`):
    // the transmittance in as many ranges of rows, the single scattering, each order's
    // incident radiance and density (also in ranges its buffer holds), irradiance and
    // radiance, and the published 3D tables.
    let r_size = settings.scattering_size[3];
    let slices = state.slices_per_step.unwrap_or(r_size).clamp(1, r_size);
    let ranges = |size: u32, count: u32| -> Vec<(u32, u32)> {
        (0..size)
            .step_by(count as usize)
            .map(|first| (first, count.min(size - first)))
            .collect()
    };
    let rows = settings.transmittance_size[1];
    let mut pending: Vec<(Step, String)> = Vec::new();
    if let Some(reason) = transmittance.clone() {
        for (first, count) in ranges(rows, (rows * slices / r_size).max(1)) {
            pending.push((Step::Transmittance { first, count }, reason.clone()));
        }
    }
    if let Some(reason) = transfer {
        pending.push((Step::MultipleScatteringTransfer, reason));
    }
    if let Some(reason) = single.clone() {
        for (first, count) in ranges(r_size, slices) {
            pending.push((Step::SingleScattering { first, count }, reason.clone()));
        }
    }
    if let Some(reason) = multiple.clone() {
        pending.push((Step::BeginOrders, reason.clone()));
        let irradiance_rows = settings.irradiance_size[1];
        let irradiance_ranges = ranges(irradiance_rows, (irradiance_rows * slices / r_size).max(1));
        let ranges = |slices: u32| ranges(r_size, slices);
        let density_ranges = ranges(slices.min(tables::incident_slices(settings)));
        for order in 2..=settings.scattering_orders {
            for &(first, count) in &density_ranges {
                pending.push((
                    Step::OrderPart {
                        order,
                        part: OrderPart::Incident { first, count },
                    },
                    reason.clone(),
                ));
                pending.push((
                    Step::OrderPart {
                        order,
                        part: OrderPart::Density { first, count },
                    },
                    reason.clone(),
                ));
            }
            for &(first, count) in &irradiance_ranges {
                pending.push((
                    Step::OrderPart {
                        order,
                        part: OrderPart::Irradiance { first, count },
                    },
                    reason.clone(),
                ));
            }
            for &(first, count) in &ranges(slices) {
                pending.push((
                    Step::OrderPart {
                        order,
                        part: OrderPart::Multiple { first, count },
                    },
                    reason.clone(),
                ));
            }
        }
        if settings.geometric_tail && settings.scattering_orders >= 3 {
            pending.push((
                Step::GeometricTail {
                    order: settings.scattering_orders,
                },
                reason.clone(),
            ));
        }
    }
    let ran = |node: Node| match node {
        Node::Transmittance => transmittance.is_some(),
        Node::SingleScattering => single.is_some(),
        _ => multiple.is_some(),
    };
    for (index, table) in TableId::PUBLISHED.into_iter().enumerate() {
        if spec(table).is_some_and(|spec| spec.role != tables::TableRole::Published) {
            continue;
        }
        let source = source_node(table);
        let reason = if ran(source) {
            Some(format!("{source} re-baked"))
        } else if baked.published[index].is_some()
            && table == TableId::Scattering
            && baked.published[index]
                != Some(publish_key(
                    table,
                    &keys,
                    settings.mie_in_alpha_for(atmosphere),
                ))
        {
            Some("Mie in alpha switched (bake.mie_in_alpha): its alpha channel changes".to_string())
        } else if fresh.contains(&table) {
            Some(format!(
                "its texture was allocated anew ({}, {})",
                spec(table).map_or("", |spec| {
                    if spec.format == wgpu::TextureFormat::Rgba16Float {
                        "f16"
                    } else {
                        "f32"
                    }
                }),
                precision_key(table)
            ))
        } else if baked.published[index]
            != Some(publish_key(
                table,
                &keys,
                settings.mie_in_alpha_for(atmosphere),
            ))
        {
            Some("its last publish was left unfinished".to_string())
        } else {
            None
        };
        if let Some(reason) = reason {
            let three_d = spec(table).is_some_and(|spec| spec.storage == TableStorage::Texture3d);
            for (first, count) in if three_d {
                ranges(r_size, slices)
            } else {
                vec![(0, 1)]
            } {
                pending.push((
                    Step::Publish {
                        table,
                        first,
                        count,
                    },
                    reason.clone(),
                ));
            }
        }
    }
    pending
}

/// The steps of a first bake of `atmosphere` with `settings` on a baker that has no tables yet,
/// unsplit ([`Baker::set_slices_per_step`] at None): what [`Baker::prepare`] schedules then.
pub fn first_bake_steps(atmosphere: &Atmosphere, settings: &BakeSettings) -> Vec<(Step, String)> {
    let inventory = tables::inventory(atmosphere, settings);
    let fresh: Vec<TableId> = inventory.iter().map(|spec| spec.id).collect();
    schedule(
        atmosphere,
        settings,
        &inventory,
        &ScheduleState {
            keys: node_keys(atmosphere, settings),
            baked: Baked::default(),
            fresh: &fresh,
            first_bake: true,
            slices_per_step: None,
        },
    )
}

/// Bytes between the layouts of consecutive steps in the layout buffer (the uniform offset
/// alignment every adapter accepts).
const LAYOUT_STRIDE: u64 = 256;

/// Bakes tables on a device, re-baking only what changed.
pub struct Baker {
    pipelines: BakePipelines,
    tables: Option<BakeTables>,
    baked: Baked,
    keys: Option<NodeKeys>,
    /// The prepared steps with their reasons and the index of each one's layout in
    /// `layout_buffer`.
    pending: std::collections::VecDeque<(Step, String, u32)>,
    layout: Option<LutLayoutGpu>,
    /// Whether the prepared bake folds Mie into the scattering table's alpha.
    mie_in_alpha: bool,
    atmosphere_buffers: Option<AtmosphereBuffers>,
    /// One `LutLayoutGpu` per prepared step, LAYOUT_STRIDE bytes apart.
    layout_buffer: Option<wgpu::Buffer>,
    /// r slices of the scattering table per step of a scattering order (None: a whole order
    /// per step).
    slices_per_step: Option<u32>,
    /// Whether the transmittance and single-scattering passes are compiled for the atmosphere
    /// being baked ([`specialise`]; on unless [`Baker::set_specialised`] turned it off).
    general: bool,
    /// The orders of the last bake of multiple scattering, as measured after each ([`convergence`]).
    convergence: Option<OrderConvergence>,
}

impl Baker {
    /// A baker on `context`'s device; each pipeline is created the first time a bake needs it.
    pub fn new(context: &GpuContext) -> Result<Baker, GpuError> {
        Ok(Baker {
            pipelines: BakePipelines::new(&context.device),
            tables: None,
            baked: Baked::default(),
            keys: None,
            pending: Default::default(),
            layout: None,
            mie_in_alpha: false,
            atmosphere_buffers: None,
            layout_buffer: None,
            slices_per_step: None,
            general: false,
            convergence: None,
        })
    }

    /// Whether later bakes compile the transmittance and single-scattering passes for their
    /// atmosphere, its density profiles as literals ([`specialise::extinction_module`] and
    /// [`specialise::scattering_module`], the default: on lavapipe at the default sizes the
    /// transmittance took 39–46 ms against the general pass's 545–572 ms, and single scattering
    /// 632 against 1035 ms with Mesa's shader cache warm, docs/bench/speed/scattering-passes.md;
    /// a pipeline made again when a profile changes), or read the profiles from the uniform as
    /// every other pass does (no pipeline made again). The tables are the same.
    pub fn set_specialised(&mut self, specialised: bool) {
        self.general = !specialised;
    }

    /// Splits later bakes into steps of `slices` r slices of the scattering tables (at least
    /// 1): single scattering, each order's passes and the 4D publishes, and the transmittance
    /// and each order's indirect irradiance into as many ranges of rows; so that one step stays
    /// short on a slow adapter. None: each
    /// pass over its whole table. The tables are the same either way.
    pub fn set_slices_per_step(&mut self, slices: Option<u32>) {
        self.slices_per_step = slices.map(|slices| slices.max(1));
    }

    /// Number of compute pipelines this baker created.
    pub fn pipelines_created(&self) -> usize {
        self.pipelines.count()
    }

    /// The tables of the last complete bake (or of the one in progress).
    pub fn tables(&self) -> Option<&BakeTables> {
        self.tables.as_ref()
    }

    /// True while steps of a bake remain.
    pub fn is_baking(&self) -> bool {
        !self.pending.is_empty()
    }

    /// Plans a bake of `atmosphere` (its first four channels) with `settings`: only the nodes
    /// whose key changed, or whose tables were allocated anew, and what depends on them.
    /// Returns the planned steps with reasons. A bake in progress is replaced; what it left
    /// half made is made again.
    pub fn prepare(
        &mut self,
        context: &GpuContext,
        atmosphere: &Atmosphere,
        settings: &BakeSettings,
    ) -> Result<Vec<String>, FieldError> {
        atmosphere.validate()?;
        settings.check_device_limits(context)?;
        let device = &context.device;
        let keys = node_keys(atmosphere, settings);
        let stored = StoredTables::of(atmosphere, settings);
        let inventory = tables::inventory(atmosphere, settings);
        let (tables, fresh) = BakeTables::allocate(
            device,
            settings,
            stored,
            inventory.clone(),
            self.tables.take(),
        );
        let pending = schedule(
            atmosphere,
            settings,
            &inventory,
            &ScheduleState {
                keys,
                baked: self.baked,
                fresh: &fresh,
                first_bake: self.keys.is_none(),
                slices_per_step: self.slices_per_step,
            },
        );
        let phase_b = uniforms::table_b_phase(atmosphere);
        let layout = LutLayoutGpu {
            transmittance_size: settings.transmittance_size,
            irradiance_size: settings.irradiance_size,
            scattering_size: settings.scattering_size,
            mu_s_min: settings.max_sun_zenith_deg.to_radians().cos() as f32,
            scattering_order: 1,
            transmittance_samples: settings.transmittance_samples,
            scattering_samples: settings.scattering_samples,
            density_directions: settings.density_directions,
            mie_in_alpha: settings.mie_in_alpha_for(atmosphere) as u32,
            phase_b_kind: phase_b.gpu_code(),
            phase_b_g: phase_b.asymmetry() as f32,
            transfer_size: settings.transfer_size,
            r_slice_offset: 0,
            geometric_tail_max_ratio: GEOMETRIC_TAIL_TEXEL_RATIO as f32,
            absent_tables: stored.absent_bits(),
            mu_warp: settings.mu_warp as f32,
            _padding: [0; 2],
        };
        // Every step's layout, uploaded once: steps recorded into one encoder each bind their
        // own (a write between them would reach the GPU before any of them ran).
        // The bake reads its own table B whenever some Mie-like constituent scatters, even where
        // the frame reads single Mie from alpha: its layouts mark B absent only without one.
        let bake_absent = (stored.absent_bits() & !uniforms::ABSENT_SINGLE_B)
            | if stored.table_b_scatters {
                0
            } else {
                uniforms::ABSENT_SINGLE_B
            };
        let step_layout = |step: Step| -> LutLayoutGpu {
            let mut layout = LutLayoutGpu {
                absent_tables: bake_absent,
                ..layout
            };
            layout.scattering_order = step.order();
            layout.r_slice_offset = step.first();
            layout
        };
        let mut layout_bytes = vec![0u8; LAYOUT_STRIDE as usize * pending.len().max(1)];
        for (index, (step, _)) in pending.iter().enumerate() {
            let offset = index * LAYOUT_STRIDE as usize;
            layout_bytes[offset..offset + std::mem::size_of::<LutLayoutGpu>()]
                .copy_from_slice(bytemuck::bytes_of(&step_layout(*step)));
        }
        use wgpu::util::DeviceExt;
        self.layout_buffer = Some(
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("bake layouts"),
                contents: &layout_bytes,
                // The tail's step gets its texel clamp once the orders are measured.
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            }),
        );
        let atmosphere_gpu = AtmosphereGpu::new(atmosphere, 0);
        if self.general {
            self.pipelines
                .set_atmosphere_modules(String::new(), String::new());
        } else {
            self.pipelines.set_atmosphere_modules(
                specialise::extinction_module(&atmosphere_gpu.params),
                specialise::scattering_module(&atmosphere_gpu.params),
            );
        }
        self.pipelines.set_scattering_variant(
            atmosphere_gpu.has_phase_ratios(),
            settings.scattering_size[0] * settings.scattering_size[1],
            settings.exponential_quadrature_for(atmosphere),
        );
        self.atmosphere_buffers = Some(AtmosphereBuffers::new(device, &atmosphere_gpu));
        self.layout = Some(layout);
        self.tables = Some(tables);
        self.keys = Some(keys);
        self.mie_in_alpha = settings.mie_in_alpha_for(atmosphere);
        if pending.iter().any(|(step, _)| *step == Step::BeginOrders) {
            self.convergence = Some(OrderConvergence::new(
                settings.orders_tolerance,
                settings.scattering_orders,
                settings.geometric_tail,
            ));
        } else if !settings.has_orders() {
            self.convergence = None;
        }
        // A node about to run holds neither its old texels nor its new ones until it finishes.
        for (step, _) in &pending {
            match step {
                Step::Publish { table, .. } => self.baked.published[published_index(*table)] = None,
                step => {
                    if let Some(slot) = self.baked.slot(step.node()) {
                        *slot = None;
                    }
                }
            }
        }
        let plan = pending
            .iter()
            .map(|(step, reason)| format!("{step}: {reason}"))
            .collect();
        self.pending = pending
            .into_iter()
            .enumerate()
            .map(|(index, (step, reason))| (step, reason, index as u32))
            .collect();
        Ok(plan)
    }

    /// Records the next step of the prepared bake into `encoder` (timed by `profiler` when
    /// given) without submitting it; returns the step and why it runs, `None` when nothing is
    /// left. The caller submits the encoder; the steps recorded into one encoder run in order.
    pub fn record_step(
        &mut self,
        context: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        mut profiler: Option<&mut Profiler>,
    ) -> Result<Option<(Step, String)>, GpuError> {
        let Some((step, reason, layout_index)) = self.pending.pop_front() else {
            return Ok(None);
        };
        let tables = self
            .tables
            .as_ref()
            .expect("prepare() allocates the tables");
        let layout = self.layout.expect("prepare() sets the layout");
        let layout_buffer = self
            .layout_buffer
            .as_ref()
            .expect("prepare() uploads the layouts");
        let atmosphere = self
            .atmosphere_buffers
            .as_ref()
            .expect("prepare() uploads the atmosphere");
        let layout_offset = layout_index * LAYOUT_STRIDE as u32;
        let settings = &tables.settings;
        let slots = tables::delta_slots(settings);
        let slot = |order: u32| (order % slots as u32) as u8;
        let view = |id: TableId| tables.view(id);
        let buffer = |id: TableId| {
            tables
                .buffer(id)
                .expect("the pass's buffer is in the inventory")
        };
        let [nu, mu_s, mu, _] = settings.scattering_size;
        // The single- and multiple-scattering passes: workgroups of one (μ, r) ray each, as
        // many per ν·μs row as their compiled texels per invocation need.
        let row_workgroups = self.pipelines.row_split().workgroups;
        let context_device = &context.device;
        let texture = |id: TableId| Resource::Texture(view(id).expect("the pass's table"));
        let buffer_resource = |id: TableId| Resource::Buffer(buffer(id));
        // The pass is the step's own (`Step::pass`, which the plan reads too).
        let pass = step.pass();
        let mut run = |extent: Extent,
                       resources: &[(&str, Resource)],
                       encoder: &mut wgpu::CommandEncoder|
         -> Result<(), GpuError> {
            self.pipelines.record(
                context_device,
                encoder,
                profiler.as_deref_mut(),
                pass.expect("a step of a compute pass"),
                extent,
                atmosphere,
                layout_buffer,
                layout_offset,
                resources,
            )
        };
        match step {
            Step::Transmittance { count, .. } => run(
                Extent::Invocations([settings.transmittance_size[0], count, 1]),
                &[("transmittance_out", texture(TableId::BakeTransmittance))],
                encoder,
            )?,
            Step::MultipleScatteringTransfer => {
                let [width, height] = settings.transfer_size;
                run(
                    Extent::Invocations([width, height, 1]),
                    &[
                        ("transmittance_table", texture(TableId::BakeTransmittance)),
                        ("transfer_out", buffer_resource(TableId::Transfer)),
                    ],
                    encoder,
                )?
            }
            Step::SingleScattering { count, .. } => run(
                Extent::Workgroups([row_workgroups, mu, count]),
                &[
                    ("transmittance_table", texture(TableId::BakeTransmittance)),
                    ("single_a_out", texture(TableId::SingleA)),
                    ("single_b_out", texture(TableId::SingleB)),
                ],
                encoder,
            )?,
            Step::BeginOrders => {
                encoder.clear_buffer(buffer(TableId::MultipleSum), 0, None);
                encoder.clear_buffer(buffer(TableId::IrradianceSum), 0, None);
            }
            Step::OrderPart { part, .. } => {
                let order = step.order();
                // Order n's light: single scattering, and from n = 3 the delta multiple and the
                // ground irradiance of order n − 1 (order 2's ground light is the direct
                // sunlight, which its incident radiance computes from the transmittance).
                let mut light = vec![
                    ("single_a_table", texture(TableId::SingleA)),
                    ("single_b_table", texture(TableId::SingleB)),
                ];
                if order > 2 {
                    light.push((
                        "delta_multiple_table",
                        texture(TableId::DeltaMultiple(slot(order - 1))),
                    ));
                }
                let transmittance = ("transmittance_table", texture(TableId::BakeTransmittance));
                match part {
                    OrderPart::Incident { count, .. } => {
                        let steps = tables::density_theta_steps(settings);
                        let mut resources = light;
                        resources.push(transmittance);
                        resources.push(("incident_out", texture(TableId::IncidentRadiance)));
                        if order > 2 {
                            resources.push((
                                "delta_irradiance_table",
                                texture(TableId::DeltaIrradiance(slot(order - 1))),
                            ));
                        }
                        run(
                            Extent::Invocations([steps * steps, mu_s, count]),
                            &resources,
                            encoder,
                        )?
                    }
                    OrderPart::Density { count, .. } => {
                        // A workgroup is `@workgroup_size` μ rows of one chunk of
                        // NU_PER_INVOCATION ν slices.
                        let interface = self
                            .pipelines
                            .interface(context_device, Pass::ScatteringDensity)?;
                        let mu_blocks = mu.div_ceil(interface.workgroup_size[0]);
                        let nu_chunks = nu.div_ceil(interface.constant("NU_PER_INVOCATION")?);
                        self.pipelines.record(
                            context_device,
                            encoder,
                            profiler.as_deref_mut(),
                            Pass::ScatteringDensity,
                            Extent::Workgroups([mu_blocks * nu_chunks, mu_s, count]),
                            atmosphere,
                            layout_buffer,
                            layout_offset,
                            &[
                                ("density_out", texture(TableId::Density)),
                                ("incident", texture(TableId::IncidentRadiance)),
                            ],
                        )?
                    }
                    OrderPart::Irradiance { count, .. } => {
                        let mut resources = light;
                        resources.push((
                            "delta_irradiance_out",
                            texture(TableId::DeltaIrradiance(slot(order))),
                        ));
                        resources.push((
                            "irradiance_accumulated",
                            buffer_resource(TableId::IrradianceSum),
                        ));
                        run(
                            Extent::Invocations([settings.irradiance_size[0], count, 1]),
                            &resources,
                            encoder,
                        )?
                    }
                    OrderPart::Multiple { count, .. } => run(
                        Extent::Workgroups([row_workgroups, mu, count]),
                        &[
                            transmittance,
                            ("density_table", texture(TableId::Density)),
                            // Single scattering, for the sky's sum the order's change is
                            // measured against.
                            ("single_a_table", texture(TableId::SingleA)),
                            ("single_b_table", texture(TableId::SingleB)),
                            (
                                "delta_multiple_out",
                                texture(TableId::DeltaMultiple(slot(order))),
                            ),
                            (
                                "multiple_accumulated",
                                buffer_resource(TableId::MultipleSum),
                            ),
                            ("order_sums", buffer_resource(TableId::OrderSums)),
                        ],
                        encoder,
                    )?,
                }
            }
            Step::GeometricTail { order } => {
                // Order N's delta tables in group 2, order N − 1's in its own group.
                let [irradiance_width, irradiance_height] = settings.irradiance_size;
                run(
                    Extent::Invocations([
                        (nu * mu_s).max(irradiance_width),
                        mu.max(irradiance_height),
                        settings.scattering_size[3],
                    ]),
                    &[
                        (
                            "delta_irradiance_table",
                            texture(TableId::DeltaIrradiance(slot(order))),
                        ),
                        (
                            "delta_multiple_table",
                            texture(TableId::DeltaMultiple(slot(order))),
                        ),
                        (
                            "delta_multiple_previous",
                            texture(TableId::DeltaMultiple(slot(order - 1))),
                        ),
                        (
                            "delta_irradiance_previous",
                            texture(TableId::DeltaIrradiance(slot(order - 1))),
                        ),
                        (
                            "multiple_accumulated",
                            buffer_resource(TableId::MultipleSum),
                        ),
                        (
                            "irradiance_accumulated",
                            buffer_resource(TableId::IrradianceSum),
                        ),
                    ],
                    encoder,
                )?
            }
            Step::Publish {
                table,
                first,
                count,
            } => {
                let spec = tables.spec(table).expect("a published table");
                let target = view(table).expect("a published texture");
                let source = match table {
                    TableId::Transmittance => pipelines::PublishSource::Texture2d(
                        view(TableId::BakeTransmittance).expect("table"),
                    ),
                    TableId::Irradiance => {
                        pipelines::PublishSource::Buffer(buffer(TableId::IrradianceSum))
                    }
                    TableId::Scattering => pipelines::PublishSource::Texture3d {
                        texture: view(TableId::SingleA).expect("table"),
                        alpha: (layout.mie_in_alpha == 1)
                            .then(|| view(TableId::SingleB).expect("table")),
                    },
                    TableId::SingleMie => pipelines::PublishSource::Texture3d {
                        texture: view(TableId::SingleB).expect("table"),
                        alpha: None,
                    },
                    _ => pipelines::PublishSource::Buffer(buffer(TableId::MultipleSum)),
                };
                let precision = if spec.format == wgpu::TextureFormat::Rgba16Float {
                    Precision::F16
                } else {
                    Precision::F32
                };
                let [width, height, _] = spec.extent();
                self.pipelines.record_publish(
                    context_device,
                    encoder,
                    profiler,
                    &source,
                    target,
                    [width, height, count],
                    first,
                    spec.storage == TableStorage::Texture3d,
                    precision,
                )?;
            }
        }
        let keys = self.keys.expect("prepare() sets the keys");
        // The node is done once no step of it remains.
        match step {
            Step::Publish { table, .. }
                if !self.pending.iter().any(|(later, _, _)| matches!(later, Step::Publish { table: other, .. } if *other == table)) => {
                    self.baked.published[published_index(table)] = Some(publish_key(table, &keys, self.mie_in_alpha));
                }
            step if !self.pending.iter().any(|(later, _, _)| later.node() == step.node()) => {
                if let Some(slot) = self.baked.slot(step.node()) {
                    *slot = Some(keys.of(step.node()));
                }
            }
            _ => {}
        }
        Ok(Some((step, reason)))
    }

    /// Runs the next step of the prepared bake and times its passes; `None` when nothing is
    /// left.
    pub fn step(&mut self, context: &GpuContext) -> Result<Option<NodeRun>, GpuError> {
        let mut profiler = Profiler::new(context, 1);
        let mut encoder = context
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("bake step"),
            });
        let Some((step, reason)) = self.record_step(context, &mut encoder, Some(&mut profiler))?
        else {
            return Ok(None);
        };
        let passes = profiler.submit_and_time(context, encoder)?;
        let measure = self.finish_step(context, step)?;
        Ok(Some(NodeRun {
            step,
            node: step.to_string(),
            reason,
            passes,
            measure,
        }))
    }

    /// What follows a step once its commands have run on the device ([`Baker::step`] calls it;
    /// a caller of [`Baker::record_step`] calls it after submitting the encoder and before
    /// recording the next step). After the step that finishes an order: reads the order's sums
    /// back, measures it ([`OrderConvergence::record`]) and, when the orders are done, drops
    /// the orders left in the plan and keeps the geometric tail only where it is trusted. An
    /// error where orders chosen by convergence reach their ceiling unconverged.
    pub fn finish_step(
        &mut self,
        context: &GpuContext,
        step: Step,
    ) -> Result<Option<OrderMeasure>, GpuError> {
        let tables = self
            .tables
            .as_ref()
            .expect("prepare() allocates the tables");
        let Some(order) = step.finished_order(tables.settings.scattering_size[3]) else {
            return Ok(None);
        };
        let sums: Vec<[f32; 4]> = crate::gpu::readback::read_buffer(
            context,
            tables
                .buffer(TableId::OrderSums)
                .expect("a bake with orders has its sums"),
        )?;
        let convergence = self
            .convergence
            .as_mut()
            .expect("prepare() starts the measures of a bake with orders");
        let measure = OrderMeasure::from_sums(order, &sums, convergence.last());
        if !measure.is_finite() && convergence.tolerance.is_none() {
            // A fixed count runs its orders as planned; a sum that is not finite measures
            // nothing (the publish clamps the texels into range, as it always has).
            return Ok(None);
        }
        let decision = if measure.is_finite() {
            convergence
                .record(measure)
                .map_err(GpuError::OrdersDidNotConverge)
        } else {
            // Orders chosen by convergence cannot judge an order whose texels are NaN or
            // infinite somewhere, which the publish's clamp would hide.
            Err(GpuError::OrdersDidNotConverge(FieldError::new(
                "bake",
                format!("order {order}"),
                "the order's radiance summed to NaN or infinity over the table: the bake overflowed, and orders chosen by convergence cannot judge it; accepted: an atmosphere the tables can represent (`skylut explain` lists the limits it passes), or a fixed bake.scattering_orders",
            )))
        };
        if decision.is_err() {
            // The bake ends here, unfinished: what it left half made is made again.
            self.pending.clear();
        }
        if decision? == OrderDecision::Stop {
            let tail = convergence.adds_tail();
            convergence.tail_added = Some(tail);
            let clamp = convergence.texel_ratio_clamp() as f32;
            if let Some((_, _, layout_index)) = self
                .pending
                .iter()
                .find(|(later, _, _)| matches!(later, Step::GeometricTail { .. }))
            {
                let offset = *layout_index as u64 * LAYOUT_STRIDE
                    + std::mem::offset_of!(LutLayoutGpu, geometric_tail_max_ratio) as u64;
                context.queue.write_buffer(
                    self.layout_buffer
                        .as_ref()
                        .expect("prepare() uploads the layouts"),
                    offset,
                    bytemuck::bytes_of(&clamp),
                );
            }
            self.pending.retain_mut(|(later, _, _)| match later {
                Step::OrderPart { order: later, .. } => *later <= order,
                Step::GeometricTail { order: last } => {
                    *last = order;
                    tail
                }
                _ => true,
            });
            if !self
                .pending
                .iter()
                .any(|(later, _, _)| later.node() == Node::MultipleScattering)
            {
                let keys = self.keys.expect("prepare() sets the keys");
                self.baked.multiple_scattering = Some(keys.of(Node::MultipleScattering));
            }
        }
        Ok(Some(measure))
    }

    /// The orders of the last bake of multiple scattering as they were measured, with what was
    /// decided from them (None: no bake with orders yet).
    pub fn convergence(&self) -> Option<&OrderConvergence> {
        self.convergence.as_ref()
    }

    /// Prepares and runs a whole bake.
    pub fn bake(
        &mut self,
        context: &GpuContext,
        atmosphere: &Atmosphere,
        settings: &BakeSettings,
    ) -> anyhow::Result<BakeReport> {
        self.bake_observed(context, atmosphere, settings, &mut |_| {})
    }

    /// [`Baker::bake`], handing `observe` each step as it finishes, with the count of steps
    /// done and planned: for a progress bar, or to keep a window responsive.
    pub fn bake_observed(
        &mut self,
        context: &GpuContext,
        atmosphere: &Atmosphere,
        settings: &BakeSettings,
        observe: &mut dyn FnMut(BakeProgress<'_>),
    ) -> anyhow::Result<BakeReport> {
        self.prepare(context, atmosphere, settings)?;
        let mut report = BakeReport::default();
        let mut ran_orders = false;
        while let Some(run) = self.step(context)? {
            ran_orders |= run.step == Step::BeginOrders;
            report.runs.push(run);
            // Orders that converge leave fewer steps than were planned.
            observe(BakeProgress {
                done: report.runs.len(),
                total: report.runs.len() + self.pending.len(),
                run: report.runs.last().expect("the step just pushed"),
            });
        }
        if ran_orders {
            report.orders = self.convergence.clone();
        }
        Ok(report)
    }

    /// Steps of the prepared bake not yet run.
    pub fn steps_left(&self) -> usize {
        self.pending.len()
    }

    /// Bytes of the bake's textures and buffers now allocated; 0 before the first bake.
    pub fn allocated_bytes(&self) -> u64 {
        self.tables.as_ref().map_or(0, BakeTables::bytes)
    }

    /// The atmosphere of the last prepared bake on the GPU (bind group 0 of every pass).
    pub fn atmosphere_buffers(&self) -> Option<&AtmosphereBuffers> {
        self.atmosphere_buffers.as_ref()
    }

    /// The layout of the tables now in the textures.
    pub fn layout(&self) -> Option<LutLayoutGpu> {
        self.layout
    }
}

/// What a published table's texels depend on: its source node's key and, for the scattering
/// table, whether its alpha holds single Mie.
fn publish_key(table: TableId, keys: &NodeKeys, mie_in_alpha: bool) -> u64 {
    let key = keys.of(source_node(table));
    if table == TableId::Scattering {
        key ^ (mie_in_alpha as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
    } else {
        key
    }
}

fn published_index(table: TableId) -> usize {
    TableId::PUBLISHED
        .iter()
        .position(|&published| published == table)
        .expect("a published table")
}

/// The scene key that sets a published table's precision.
fn precision_key(table: TableId) -> &'static str {
    if table == TableId::Transmittance {
        "bake.transmittance_precision"
    } else {
        "bake.scattering_precision"
    }
}
