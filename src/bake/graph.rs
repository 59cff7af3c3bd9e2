//! The bake graph: its nodes, the steps a bake is cut into, the hash key of what each node
//! depends on, and which optional tables a bake stores.

use super::*;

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
    pub(super) fn first(&self) -> u32 {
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

/// Hash keys of the nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct NodeKeys {
    pub(super) transmittance: u64,
    pub(super) single_scattering: u64,
    pub(super) multiple_scattering: u64,
    pub(super) transfer: u64,
}

impl NodeKeys {
    pub(super) fn of(&self, node: Node) -> u64 {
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

pub(super) fn node_keys(atmosphere: &Atmosphere, settings: &BakeSettings) -> NodeKeys {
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
    settings.multiple_density.hash(&mut hasher);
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
    /// The orders' scattering density is a final table: the bake has orders and a frame
    /// marches the aerial perspective from it (`BakeSettings::multiple_density`).
    pub multiple_density: bool,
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
            multiple_density: orders && settings.multiple_density,
        }
    }

    /// The final tables a set of this bake leaves out (`irradiance`, `single_mie`, `multiple`,
    /// `transfer`), each with the reason.
    pub fn omitted(&self) -> Vec<OmittedTable> {
        let mut omitted = Vec::new();
        let mut omit = |table: TableId, reason: &str| {
            omitted.push(OmittedTable {
                table,
                reason: reason.to_string(),
            })
        };
        if !self.irradiance {
            omit(TableId::Irradiance, "multiple scattering is off (scattering_orders = 1): the ground's skylight comes from the orders, so it is zero");
        }
        if !self.single_mie {
            omit(
                TableId::SingleMie,
                if self.table_b_scatters {
                    "Mie is folded into the scattering table's alpha (mie_in_alpha)"
                } else {
                    "no constituent of table B (a Mie-like phase function) scatters, so it is zero"
                },
            );
        }
        if !self.multiple {
            omit(
                TableId::Multiple,
                "multiple scattering is off (scattering_orders = 1), so it is zero",
            );
        }
        if !self.multiple_density {
            omit(
                TableId::MultipleDensity,
                if self.multiple {
                    "no frame marches the aerial perspective (effects.aerial_perspective = false): only the march reads the orders' density"
                } else {
                    "multiple scattering is off (scattering_orders = 1), so it is zero"
                },
            );
        }
        if !self.transfer {
            omit(TableId::Transfer, "Hillaire's Ψ was not asked for (bake.multiple_scattering_transfer = false): no frame pass reads it");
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
            (self.multiple_density, uniforms::ABSENT_MULTIPLE_DENSITY),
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
    /// The table (written by its name in a set: `single_mie`, `transfer`, …).
    pub table: TableId,
    /// Why the set has no such table.
    pub reason: String,
}

/// The key each node was last baked with; None while a node has never been baked, or while a
/// bake of it is in progress (its tables then hold neither the old texels nor the new).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Baked {
    pub(super) transmittance: Option<u64>,
    pub(super) transfer: Option<u64>,
    pub(super) single_scattering: Option<u64>,
    pub(super) multiple_scattering: Option<u64>,
    /// For each published table ([`TableId::PUBLISHED`] order): the key of the node whose
    /// tables it was published from.
    pub(super) published: [Option<u64>; 6],
}

impl Baked {
    pub(super) fn slot(&mut self, node: Node) -> Option<&mut Option<u64>> {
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
pub(super) fn source_node(table: TableId) -> Node {
    match table {
        TableId::Transmittance => Node::Transmittance,
        TableId::Scattering | TableId::SingleMie => Node::SingleScattering,
        _ => Node::MultipleScattering,
    }
}

/// The node whose passes fill a table of the inventory (Publish for the published ones).
pub(super) fn producer(table: TableId) -> Node {
    match table {
        TableId::BakeTransmittance => Node::Transmittance,
        TableId::Transfer => Node::MultipleScatteringTransfer,
        TableId::SingleA | TableId::SingleB => Node::SingleScattering,
        TableId::DeltaIrradiance(_)
        | TableId::DeltaMultiple(_)
        | TableId::IncidentRadiance
        | TableId::Density
        | TableId::IrradianceSum
        | TableId::MultipleSum
        | TableId::DensitySum => Node::MultipleScattering,
        _ => Node::Publish,
    }
}

/// What a published table's texels depend on: its source node's key and, for the scattering
/// table, whether its alpha holds single Mie.
pub(super) fn publish_key(table: TableId, keys: &NodeKeys, mie_in_alpha: bool) -> u64 {
    let key = keys.of(source_node(table));
    if table == TableId::Scattering {
        key ^ (mie_in_alpha as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
    } else {
        key
    }
}

pub(super) fn published_index(table: TableId) -> usize {
    TableId::PUBLISHED
        .iter()
        .position(|&published| published == table)
        .expect("a published table")
}
