//! The one schedule of a bake: which steps run, in which order, and why.

use super::*;

/// Why a step of a bake runs (its text is what plans and bake logs print).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepReason {
    /// The baker has baked nothing yet.
    FirstBake,
    /// The node was never baked by this baker, or its last bake was left unfinished.
    Unfinished,
    /// A parameter the node's key covers changed.
    ParametersChanged(Node),
    /// A node it depends on runs in this bake.
    Rebaked(Node),
    /// Its tables were allocated anew (a size changed).
    TablesAllocatedAnew,
    /// `bake.mie_in_alpha` switched: the published scattering table's alpha changes.
    MieInAlphaSwitched,
    /// The published texture was allocated anew, at this precision, set by this scene key.
    TextureAllocatedAnew {
        /// Its storage.
        precision: Precision,
        /// The scene key that sets it.
        scene_key: &'static str,
    },
    /// Its last publish was left unfinished.
    PublishUnfinished,
}

impl std::fmt::Display for StepReason {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepReason::FirstBake => write!(formatter, "first bake"),
            StepReason::Unfinished => {
                write!(
                    formatter,
                    "not baked yet, or its last bake was left unfinished"
                )
            }
            StepReason::ParametersChanged(node) => write!(
                formatter,
                "its parameters changed ({})",
                match node {
                    Node::Transmittance => "radii, extinction, profiles or table size",
                    Node::MultipleScatteringTransfer =>
                        "scattering coefficients, ground albedo or size",
                    Node::SingleScattering =>
                        "scattering coefficients, phase ratios, sizes or samples",
                    _ => "phase functions, ground albedo, orders or directions",
                }
            ),
            StepReason::Rebaked(node) => write!(formatter, "{node} re-baked"),
            StepReason::TablesAllocatedAnew => write!(formatter, "its tables were allocated anew"),
            StepReason::MieInAlphaSwitched => write!(
                formatter,
                "Mie in alpha switched (bake.mie_in_alpha): its alpha channel changes"
            ),
            StepReason::TextureAllocatedAnew {
                precision,
                scene_key,
            } => write!(
                formatter,
                "its texture was allocated anew ({}, {scene_key})",
                precision.name()
            ),
            StepReason::PublishUnfinished => {
                write!(formatter, "its last publish was left unfinished")
            }
        }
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

/// What a bake must redo, beside its atmosphere and settings: the key each node was last baked
/// with, the tables allocated anew, and how the steps are split.
pub(super) struct ScheduleState<'a> {
    pub(super) keys: NodeKeys,
    pub(super) baked: Baked,
    pub(super) fresh: &'a [TableId],
    pub(super) first_bake: bool,
    pub(super) slices_per_step: Option<u32>,
}

/// The steps of a bake of `atmosphere` with `settings` from `state`, each with why it runs: the
/// nodes whose key changed or whose tables were allocated anew, what depends on them, and the
/// publishes of what they re-baked. The one schedule: [`Baker::prepare`] records it and
/// [`planned_passes`] (the plan's bake passes) reads a first bake's.
pub(super) fn schedule(
    atmosphere: &Atmosphere,
    settings: &BakeSettings,
    inventory: &[tables::TableSpec],
    state: &ScheduleState,
) -> Vec<(Step, StepReason)> {
    let spec = |table: TableId| inventory.iter().find(|spec| spec.id == table);
    let fresh = state.fresh;
    let allocated_anew = |node: Node| fresh.iter().any(|&table| producer(table) == node);
    let first_bake = state.first_bake;
    let baked = state.baked;
    let keys = state.keys;
    let reason = |node: Node,
                  baked_key: Option<u64>,
                  upstream: Option<(Node, bool)>|
     -> Option<StepReason> {
        if let Some((upstream, true)) = upstream {
            return Some(StepReason::Rebaked(upstream));
        }
        match baked_key {
            None if first_bake => Some(StepReason::FirstBake),
            None => Some(StepReason::Unfinished),
            Some(key) if key != keys.of(node) => Some(StepReason::ParametersChanged(node)),
            _ if allocated_anew(node) => Some(StepReason::TablesAllocatedAnew),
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
    let mut pending: Vec<(Step, StepReason)> = Vec::new();
    if let Some(reason) = transmittance {
        for (first, count) in ranges(rows, (rows * slices / r_size).max(1)) {
            pending.push((Step::Transmittance { first, count }, reason));
        }
    }
    if let Some(reason) = transfer {
        pending.push((Step::MultipleScatteringTransfer, reason));
    }
    if let Some(reason) = single {
        for (first, count) in ranges(r_size, slices) {
            pending.push((Step::SingleScattering { first, count }, reason));
        }
    }
    if let Some(reason) = multiple {
        pending.push((Step::BeginOrders, reason));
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
                    reason,
                ));
                pending.push((
                    Step::OrderPart {
                        order,
                        part: OrderPart::Density { first, count },
                    },
                    reason,
                ));
            }
            for &(first, count) in &irradiance_ranges {
                pending.push((
                    Step::OrderPart {
                        order,
                        part: OrderPart::Irradiance { first, count },
                    },
                    reason,
                ));
            }
            for &(first, count) in &ranges(slices) {
                pending.push((
                    Step::OrderPart {
                        order,
                        part: OrderPart::Multiple { first, count },
                    },
                    reason,
                ));
            }
        }
        if settings.geometric_tail && settings.scattering_orders >= 3 {
            pending.push((
                Step::GeometricTail {
                    order: settings.scattering_orders,
                },
                reason,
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
            Some(StepReason::Rebaked(source))
        } else if baked.published[index].is_some()
            && table == TableId::Scattering
            && baked.published[index]
                != Some(publish_key(
                    table,
                    &keys,
                    settings.mie_in_alpha_for(atmosphere),
                ))
        {
            Some(StepReason::MieInAlphaSwitched)
        } else if fresh.contains(&table) {
            Some(StepReason::TextureAllocatedAnew {
                precision: spec(table)
                    .map_or(Precision::F32, |spec| tables::precision_of(spec.format)),
                scene_key: table.precision_key(),
            })
        } else if baked.published[index]
            != Some(publish_key(
                table,
                &keys,
                settings.mie_in_alpha_for(atmosphere),
            ))
        {
            Some(StepReason::PublishUnfinished)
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
                    reason,
                ));
            }
        }
    }
    pending
}

/// The steps of a first bake of `atmosphere` with `settings` on a baker that has no tables yet,
/// unsplit ([`Baker::set_slices_per_step`] at None): what [`Baker::prepare`] schedules then.
pub fn first_bake_steps(
    atmosphere: &Atmosphere,
    settings: &BakeSettings,
) -> Vec<(Step, StepReason)> {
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
