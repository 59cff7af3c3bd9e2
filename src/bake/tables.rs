//! The bake's tables: one inventory of every texture and buffer a bake of an atmosphere with some
//! settings allocates — its name, role, size, format and why it is there — from which the baker
//! allocates ([`BakeTables::allocate`]), the device's bytes are summed
//! ([`super::BakeSettings::device_bytes`]) and the plan lists the bake's part
//! (`plan::Plan`). Nothing else describes them.
//!
//! The bake works in f32 textures and buffers: the passes write a texture as a storage texture
//! and the later passes sample it; the orders add up in two buffers. The publish pass then
//! copies the final tables into the published textures, in the precision the frame reads
//! (`bake.transmittance_precision`, `bake.scattering_precision`): what frames sample, hosts
//! bind and sets export.

use super::{BakeSettings, StoredTables, TablePrecisions};
use crate::atmosphere::Atmosphere;
use crate::gpu::GpuError;
use crate::scene::Precision;

/// One table of the inventory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TableId {
    /// The bake's transmittance (optical depth to the top, μ × r), which its passes sample.
    BakeTransmittance,
    /// The indirect ground irradiance of the last order, in one of two slots: with the
    /// geometric tail the last order reads the previous order's while it writes its own
    /// (slot = order % 2), else slot 0 serves every order.
    DeltaIrradiance(u8),
    /// Single scattering of table A (the Rayleigh-like constituents), all four channels.
    SingleA,
    /// Single scattering of table B (the Mie-like constituents).
    SingleB,
    /// The radiance of the last order, in one of two slots as [`TableId::DeltaIrradiance`].
    DeltaMultiple(u8),
    /// The radiance arriving at each (r, μs) of the scattering table from each direction of the
    /// density's grid, for the r slices of one step (3D texture: x = l · N + m over the grid's
    /// N × N directions, y = μs, z = the step's r slice).
    IncidentRadiance,
    /// The scattering density of the current order.
    Density,
    /// The indirect ground irradiance summed over the orders (f32 buffer).
    IrradianceSum,
    /// The multiple scattering summed over the orders (f32 buffer).
    MultipleSum,
    /// The scattering density summed over the orders (f32 buffer), when the bake stores the
    /// published [`TableId::MultipleDensity`]; else one texel the density pass leaves alone.
    DensitySum,
    /// Per workgroup of the multiple-scattering pass, the sums of the last order's radiance and
    /// of the sky's, which the bake reads back after each order to measure its convergence
    /// (`super::OrderMeasure`; f32 buffer).
    OrderSums,
    /// Hillaire 2020's multiple-scattering transfer Ψ (f32 buffer), when the bake makes it.
    Transfer,
    /// Published: the transmittance table frames read.
    Transmittance,
    /// Published: the indirect ground irradiance.
    Irradiance,
    /// Published: single scattering of table A (rgb) and, with Mie in alpha, table B's first
    /// channel in alpha.
    Scattering,
    /// Published: single scattering of table B.
    SingleMie,
    /// Published: multiple scattering, orders 2…N.
    Multiple,
    /// Published: the scattering density of orders 2…N, J₂ + … + J_N (and the geometric tail's
    /// estimate of the rest), from which the frame marches the higher orders' light toward a
    /// point (`aerial_perspective` in shaders/common/sky_from_tables.wgsl).
    MultipleDensity,
}

impl TableId {
    /// The published tables, in the order frames bind them.
    pub const PUBLISHED: [TableId; 6] = [
        TableId::Transmittance,
        TableId::Irradiance,
        TableId::Scattering,
        TableId::SingleMie,
        TableId::Multiple,
        TableId::MultipleDensity,
    ];

    /// The table's name in plans, reports and sets (the published ones are the set's tables).
    pub fn name(&self) -> &'static str {
        match self {
            TableId::BakeTransmittance => "bake_transmittance",
            TableId::DeltaIrradiance(0) => "delta_irradiance",
            TableId::DeltaIrradiance(_) => "delta_irradiance_previous",
            TableId::SingleA => "single_scattering_a",
            TableId::SingleB => "single_scattering_b",
            TableId::DeltaMultiple(0) => "delta_multiple",
            TableId::DeltaMultiple(_) => "delta_multiple_previous",
            TableId::IncidentRadiance => "incident_radiance",
            TableId::Density => "scattering_density",
            TableId::IrradianceSum => "irradiance_sum",
            TableId::MultipleSum => "multiple_sum",
            TableId::DensitySum => "density_sum",
            TableId::OrderSums => "order_sums",
            TableId::Transfer => "transfer",
            TableId::Transmittance => "transmittance",
            TableId::Irradiance => "irradiance",
            TableId::Scattering => "scattering",
            TableId::SingleMie => "single_mie",
            TableId::Multiple => "multiple",
            TableId::MultipleDensity => "multiple_density",
        }
    }

    /// The scene field that sets the table's size (`inventory` sizes it from that setting), for
    /// messages about its allocation.
    pub fn size_setting(&self) -> &'static str {
        match self {
            TableId::BakeTransmittance | TableId::Transmittance => "bake.transmittance_size",
            TableId::DeltaIrradiance(_) | TableId::IrradianceSum | TableId::Irradiance => {
                "bake.irradiance_size"
            }
            TableId::IncidentRadiance => "bake.density_directions",
            TableId::Transfer => "bake.transfer_size",
            TableId::SingleA
            | TableId::SingleB
            | TableId::DeltaMultiple(_)
            | TableId::Density
            | TableId::MultipleSum
            | TableId::DensitySum
            | TableId::MultipleDensity
            | TableId::OrderSums
            | TableId::Scattering
            | TableId::SingleMie
            | TableId::Multiple => "bake.scattering_size",
        }
    }

    /// Whether it is a final table ([`TableId::PUBLISHED`]).
    pub fn is_published(&self) -> bool {
        TableId::PUBLISHED.contains(self)
    }

    /// The tables of an exported set, in file order: the published ones and Ψ.
    pub const SET: [TableId; 7] = [
        TableId::Transmittance,
        TableId::Irradiance,
        TableId::Scattering,
        TableId::SingleMie,
        TableId::Multiple,
        TableId::MultipleDensity,
        TableId::Transfer,
    ];

    /// The table of a set named `name` (`transmittance`, `single_mie`, …).
    pub fn of_set_name(name: &str) -> Option<TableId> {
        TableId::SET.into_iter().find(|table| table.name() == name)
    }

    /// The names of a set's tables, for messages.
    pub fn set_names() -> String {
        TableId::SET.map(|table| table.name()).join(", ")
    }

    /// Whether a set may leave this table out (`lut.omitted_tables`): those of effects that can
    /// be off, and Ψ, which a set has only when the bake was asked for it.
    pub fn omittable(&self) -> bool {
        matches!(
            self,
            TableId::Irradiance
                | TableId::SingleMie
                | TableId::Multiple
                | TableId::MultipleDensity
                | TableId::Transfer
        )
    }

    /// The precision a published or exported table is stored at: the transmittance's own
    /// (`bake.transmittance_precision`), the other published tables the scattering's, Ψ and
    /// every bake table f32. The one rule, for the textures and the files.
    pub fn precision_in(&self, precisions: TablePrecisions) -> Precision {
        match self {
            TableId::Transmittance => precisions.transmittance,
            TableId::Irradiance
            | TableId::Scattering
            | TableId::SingleMie
            | TableId::Multiple
            | TableId::MultipleDensity => precisions.scattering,
            _ => Precision::F32,
        }
    }

    /// The scene key that sets a published table's precision.
    pub fn precision_key(&self) -> &'static str {
        if *self == TableId::Transmittance {
            "bake.transmittance_precision"
        } else {
            "bake.scattering_precision"
        }
    }

    /// What a texel of a set's table holds, with its unit ("" for a bake table).
    pub fn quantity(&self) -> &'static str {
        match self {
            TableId::Transmittance => "optical depth to the top of the atmosphere (unitless; transmittance = exp(-depth))",
            TableId::Irradiance => "indirect ground irradiance per unit solar irradiance (unitless)",
            TableId::Scattering => "single scattering of table A (rgb, times the Rayleigh phase at lookup; alpha: table B's first channel with Mie in alpha), per unit solar irradiance, per steradian",
            TableId::SingleMie => "single scattering of table B (times its phase function at lookup), per unit solar irradiance, per steradian",
            TableId::Multiple => "scattering orders 2 and up, phase included, per unit solar irradiance, per steradian",
            TableId::MultipleDensity => "scattering density of orders 2 and up (the light the air scatters toward the view direction, phase included), per km, per unit solar irradiance, per steradian",
            TableId::Transfer => "Hillaire 2020's multiple-scattering transfer Psi_ms, per unit solar irradiance, per steradian",
            _ => "",
        }
    }

    /// The axes of a set's table, fastest first.
    pub fn axes(&self) -> &'static [&'static str] {
        match self {
            TableId::Transmittance => &["mu", "r"],
            TableId::Irradiance | TableId::Transfer => &["mu_s", "r"],
            _ => &["nu", "mu_s", "mu", "r"],
        }
    }
}

impl std::fmt::Display for TableId {
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str(self.name())
    }
}

/// A set's table is written and read by its name.
impl serde::Serialize for TableId {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for TableId {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<TableId, D::Error> {
        let name = String::deserialize(deserializer)?;
        TableId::of_set_name(&name).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown table {name:?}: accepted: {}",
                TableId::set_names()
            ))
        })
    }
}

/// What a table is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TableRole {
    /// A final table: frames sample it, hosts bind it, sets export it.
    Published,
    /// Written and read by the bake's passes only.
    Bake,
    /// A published table the scene does not need (its effect is off): one texel, which every
    /// lookup reads as zero (`LutLayoutGpu::absent_tables`), left out of the set.
    Placeholder,
}

impl TableRole {
    /// The role's name in plans.
    pub fn name(&self) -> &'static str {
        match self {
            TableRole::Published => "table",
            TableRole::Bake => "bake",
            TableRole::Placeholder => "placeholder",
        }
    }
}

/// How a table is held on the device.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TableStorage {
    /// A 2D texture.
    Texture2d,
    /// A 4D table packed in 3D: (ν·μs, μ, r).
    Texture3d,
    /// An f32 storage buffer, four channels a texel, x fastest.
    Buffer,
}

/// One texture or buffer of a bake.
#[derive(Clone, Debug, PartialEq)]
pub struct TableSpec {
    /// Which table.
    pub id: TableId,
    /// What it is for.
    pub role: TableRole,
    /// How the device holds it.
    pub storage: TableStorage,
    /// Texels along each of the table's own axes, fastest first: (μ, r), (μs, r) or (ν, μs, μ, r).
    pub size: Vec<u32>,
    /// The texel format (a buffer's texels are rgba32float too).
    pub format: wgpu::TextureFormat,
    /// Why this bake has it, at this size.
    pub reason: String,
}

impl TableSpec {
    /// The texture's extent (x, y, z): a 4D table's ν and μs share x.
    pub fn extent(&self) -> [u32; 3] {
        match self.size.as_slice() {
            [x, y] => [*x, *y, 1],
            [nu, mu_s, mu, r] => [nu * mu_s, *mu, *r],
            other => [other.iter().product(), 1, 1],
        }
    }

    /// Texels in all.
    pub fn texels(&self) -> u64 {
        self.size.iter().map(|&n| n as u64).product()
    }

    /// Device memory, bytes.
    pub fn bytes(&self) -> u64 {
        self.texels() * texel_bytes(self.format)
    }

    /// The same allocation (everything but the reason).
    fn same_allocation(&self, other: &TableSpec) -> bool {
        self.id == other.id
            && self.storage == other.storage
            && self.size == other.size
            && self.format == other.format
    }
}

/// Bytes of one texel of a table format.
pub fn texel_bytes(format: wgpu::TextureFormat) -> u64 {
    match format {
        wgpu::TextureFormat::Rgba16Float => 8,
        _ => 16,
    }
}

/// The texture format of a table stored at `precision`.
pub fn format_of(precision: Precision) -> wgpu::TextureFormat {
    match precision {
        Precision::F32 => wgpu::TextureFormat::Rgba32Float,
        Precision::F16 => wgpu::TextureFormat::Rgba16Float,
    }
}

/// The precision a table of texture format `format` is stored at: the inverse of [`format_of`].
pub fn precision_of(format: wgpu::TextureFormat) -> Precision {
    if format == format_of(Precision::F16) {
        Precision::F16
    } else {
        Precision::F32
    }
}

/// Whether the geometric tail may read the previous order's delta tables beside the last's, so
/// that they take two slots: with the tail on and 3 orders or more (or orders chosen by
/// convergence, which may stop at 3).
pub fn delta_slots(settings: &BakeSettings) -> u8 {
    if settings.geometric_tail && settings.scattering_orders >= 3 {
        2
    } else {
        1
    }
}

/// Zenith steps of the density's direction grid (`density_theta_steps` in
/// shaders/common/density_grid.wgsl).
pub fn density_theta_steps(settings: &BakeSettings) -> u32 {
    settings.density_directions.max(2)
}

/// Bytes the incident-radiance texture may take: the r slices of a step are made and summed in
/// chunks that fit.
pub const INCIDENT_RADIANCE_BUDGET_BYTES: u64 = 32 << 20;

/// Bytes of the incident radiance of one r slice: N² directions of every μs column.
pub fn incident_slice_bytes(settings: &BakeSettings) -> u64 {
    let steps = density_theta_steps(settings) as u64;
    steps * steps * settings.scattering_size[1] as u64 * 16
}

/// r slices the incident-radiance texture holds: as many as fit the budget, at least one.
pub fn incident_slices(settings: &BakeSettings) -> u32 {
    (INCIDENT_RADIANCE_BUDGET_BYTES / incident_slice_bytes(settings))
        .clamp(1, settings.scattering_size[3] as u64) as u32
}

/// Every table a bake of `atmosphere` with `settings` allocates, bake tables first, then the
/// published ones.
pub fn inventory(atmosphere: &Atmosphere, settings: &BakeSettings) -> Vec<TableSpec> {
    let stored = StoredTables::of(atmosphere, settings);
    let f32_format = wgpu::TextureFormat::Rgba32Float;
    let transmittance_size = settings.transmittance_size.to_vec();
    let irradiance_size = settings.irradiance_size.to_vec();
    let scattering_size = settings.scattering_size.to_vec();
    let mut specs = Vec::new();
    let mut push = |id: TableId,
                    role: TableRole,
                    storage: TableStorage,
                    size: &[u32],
                    format: wgpu::TextureFormat,
                    reason: String| {
        specs.push(TableSpec {
            id,
            role,
            storage,
            size: size.to_vec(),
            format,
            reason,
        });
    };
    push(
        TableId::BakeTransmittance,
        TableRole::Bake,
        TableStorage::Texture2d,
        &transmittance_size,
        f32_format,
        "optical depth to the top, which every later pass samples".to_string(),
    );
    push(TableId::SingleA, TableRole::Bake, TableStorage::Texture3d, &scattering_size, f32_format, "single scattering of the Rayleigh-like constituents, all four channels: the published scattering table's source and order 2's light".to_string());
    if stored.table_b_scatters {
        push(TableId::SingleB, TableRole::Bake, TableStorage::Texture3d, &scattering_size, f32_format, "single scattering of the Mie-like constituents: the source of single_mie (or of the scattering table's alpha) and order 2's light".to_string());
    } else {
        push(
            TableId::SingleB,
            TableRole::Bake,
            TableStorage::Texture3d,
            &[1, 1, 1, 1],
            f32_format,
            "one texel: no Mie-like constituent scatters".to_string(),
        );
    }
    if settings.has_orders() {
        let orders = settings.orders_text();
        let slots = delta_slots(settings);
        for slot in 0..slots {
            let (which, reader) = if slot == 0 {
                ("the last order's", "")
            } else {
                (
                    "the order before the last's",
                    ", which the geometric tail reads",
                )
            };
            push(
                TableId::DeltaIrradiance(slot),
                TableRole::Bake,
                TableStorage::Texture2d,
                &irradiance_size,
                f32_format,
                format!("{which} indirect ground irradiance{reader} ({orders})"),
            );
            push(
                TableId::DeltaMultiple(slot),
                TableRole::Bake,
                TableStorage::Texture3d,
                &scattering_size,
                f32_format,
                format!("{which} radiance{reader} ({orders})"),
            );
        }
        let steps = density_theta_steps(settings);
        push(
            TableId::IncidentRadiance,
            TableRole::Bake,
            TableStorage::Texture3d,
            &[steps, steps, settings.scattering_size[1], incident_slices(settings)],
            f32_format,
            format!("the light arriving at each (r, μs) from each of the density's {steps} × {steps} sun-aligned direction pairs, for {} r slices at a time ({orders})", incident_slices(settings)),
        );
        push(
            TableId::Density,
            TableRole::Bake,
            TableStorage::Texture3d,
            &scattering_size,
            f32_format,
            format!(
                "the light scattered toward each direction at each point, per order ({orders})"
            ),
        );
        push(
            TableId::IrradianceSum,
            TableRole::Bake,
            TableStorage::Buffer,
            &irradiance_size,
            f32_format,
            format!("the orders' ground irradiance added up ({orders})"),
        );
        push(
            TableId::MultipleSum,
            TableRole::Bake,
            TableStorage::Buffer,
            &scattering_size,
            f32_format,
            format!("the orders' radiance added up ({orders})"),
        );
        if stored.multiple_density {
            push(
                TableId::DensitySum,
                TableRole::Bake,
                TableStorage::Buffer,
                &scattering_size,
                f32_format,
                format!("the orders' scattering density added up, the source of multiple_density ({orders})"),
            );
        } else {
            push(
                TableId::DensitySum,
                TableRole::Bake,
                TableStorage::Buffer,
                &[1, 1, 1, 1],
                f32_format,
                "one texel: no frame marches the aerial perspective, so the density is not added up".to_string(),
            );
        }
        let row_workgroups = super::specialise::RowSplit::of_row(
            settings.scattering_size[0] * settings.scattering_size[1],
        )
        .workgroups;
        push(
            TableId::OrderSums,
            TableRole::Bake,
            TableStorage::Buffer,
            &[2 * row_workgroups, settings.scattering_size[2], settings.scattering_size[3]],
            f32_format,
            format!("each order's radiance and the sky's, summed per workgroup, read back to measure how much the order changed the sky ({orders})"),
        );
    }
    if settings.multiple_scattering_transfer {
        push(TableId::Transfer, TableRole::Bake, TableStorage::Buffer, &settings.transfer_size, f32_format, "Hillaire 2020's multiple-scattering transfer Ψ (bake.multiple_scattering_transfer): the bench's march reads it, sets export it".to_string());
    }
    let precisions = TablePrecisions::of(settings);
    let transmittance_format = format_of(TableId::Transmittance.precision_in(precisions));
    let scattering_format = format_of(TableId::Scattering.precision_in(precisions));
    push(
        TableId::Transmittance,
        TableRole::Published,
        TableStorage::Texture2d,
        &transmittance_size,
        transmittance_format,
        "optical depth to the top: the sun's colour, the sky and aerial perspective read it"
            .to_string(),
    );
    let omitted = stored.omitted();
    let published = |id: TableId,
                     size: &[u32],
                     storage: TableStorage,
                     reason: String|
     -> (
        TableId,
        TableRole,
        TableStorage,
        Vec<u32>,
        wgpu::TextureFormat,
        String,
    ) {
        match omitted.iter().find(|table| table.table == id) {
            None => (
                id,
                TableRole::Published,
                storage,
                size.to_vec(),
                scattering_format,
                reason,
            ),
            Some(table) => (
                id,
                TableRole::Placeholder,
                storage,
                vec![1; size.len()],
                scattering_format,
                format!("one texel, left out of the set: {}", table.reason),
            ),
        }
    };
    let entries = [
        published(TableId::Irradiance, &irradiance_size, TableStorage::Texture2d, "indirect ground irradiance: the sky's light on the ground".to_string()),
        published(
            TableId::Scattering,
            &scattering_size,
            TableStorage::Texture3d,
            if stored.table_b_scatters && settings.mie_in_alpha_for(atmosphere) { "single scattering of the Rayleigh-like constituents, table B's first channel in alpha (Mie in alpha)" } else { "single scattering of the Rayleigh-like constituents" }.to_string(),
        ),
        published(TableId::SingleMie, &scattering_size, TableStorage::Texture3d, "single scattering of the Mie-like constituents".to_string()),
        published(TableId::Multiple, &scattering_size, TableStorage::Texture3d, format!("scattering {}", settings.orders_text())),
        published(TableId::MultipleDensity, &scattering_size, TableStorage::Texture3d, format!("the scattering density of {}: the aerial perspective marches the higher orders' light toward each surface point from it", settings.orders_text())),
    ];
    for (id, role, storage, size, format, reason) in entries {
        push(id, role, storage, &size, format, reason);
    }
    specs
}

/// A table the device refused to allocate, and what it said.
pub struct RefusedTable {
    /// The table.
    pub spec: TableSpec,
    /// The refusal ([`GpuError::AllocationRefused`]).
    pub error: GpuError,
}

/// A table's resource on the device.
pub enum TableResource {
    /// A 2D or 3D texture.
    Texture {
        /// The texture.
        texture: wgpu::Texture,
        /// Its view of every texel.
        view: wgpu::TextureView,
    },
    /// A storage buffer.
    Buffer(wgpu::Buffer),
}

/// The textures and buffers of a bake, allocated from its inventory.
pub struct BakeTables {
    /// The settings they were allocated for.
    pub settings: BakeSettings,
    /// Which final tables the bake stores.
    pub stored: StoredTables,
    tables: Vec<(TableSpec, TableResource)>,
}

/// Allocates one table inside an error scope ([`crate::gpu::allocate_scoped`]): a refusal is an
/// error naming the table and its size.
fn allocate_one(device: &wgpu::Device, spec: &TableSpec) -> Result<TableResource, GpuError> {
    let what = format!("table {} ({:?} texels)", spec.id.name(), spec.size);
    crate::gpu::allocate_scoped(device, &what, spec.bytes(), || make_one(device, spec))
}

fn make_one(device: &wgpu::Device, spec: &TableSpec) -> TableResource {
    match spec.storage {
        TableStorage::Buffer => {
            TableResource::Buffer(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(spec.id.name()),
                size: spec.bytes().max(16),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }))
        }
        TableStorage::Texture2d | TableStorage::Texture3d => {
            let [width, height, depth] = spec.extent();
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(spec.id.name()),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: depth,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: if spec.storage == TableStorage::Texture2d {
                    wgpu::TextureDimension::D2
                } else {
                    wgpu::TextureDimension::D3
                },
                format: spec.format,
                usage: wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::STORAGE_BINDING
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            TableResource::Texture { texture, view }
        }
    }
}

impl BakeTables {
    /// Allocates the tables of `specs`, keeping those of `previous` whose allocation is the same
    /// (with their texels). Returns the tables and the ids allocated anew, whose texels the bake
    /// must make again; or, where the device refuses one, that table's spec and the
    /// [`GpuError::AllocationRefused`] (what was allocated before it is freed).
    pub fn allocate(
        device: &wgpu::Device,
        settings: &BakeSettings,
        stored: StoredTables,
        specs: Vec<TableSpec>,
        previous: Option<BakeTables>,
    ) -> Result<(BakeTables, Vec<TableId>), Box<RefusedTable>> {
        let mut kept: Vec<(TableSpec, TableResource)> =
            previous.map(|previous| previous.tables).unwrap_or_default();
        let mut tables = Vec::with_capacity(specs.len());
        let mut fresh = Vec::new();
        for spec in specs {
            let resource = match kept.iter().position(|(old, _)| old.same_allocation(&spec)) {
                Some(position) => kept.swap_remove(position).1,
                None => {
                    fresh.push(spec.id);
                    match allocate_one(device, &spec) {
                        Ok(resource) => resource,
                        Err(error) => return Err(Box::new(RefusedTable { spec, error })),
                    }
                }
            };
            tables.push((spec, resource));
        }
        Ok((
            BakeTables {
                settings: settings.clone(),
                stored,
                tables,
            },
            fresh,
        ))
    }

    /// The inventory these tables were allocated from.
    pub fn specs(&self) -> impl Iterator<Item = &TableSpec> {
        self.tables.iter().map(|(spec, _)| spec)
    }

    /// The table `id`, where the bake has it.
    pub fn spec(&self, id: TableId) -> Option<&TableSpec> {
        self.tables
            .iter()
            .find(|(spec, _)| spec.id == id)
            .map(|(spec, _)| spec)
    }

    fn resource(&self, id: TableId) -> Option<&TableResource> {
        self.tables
            .iter()
            .find(|(spec, _)| spec.id == id)
            .map(|(_, resource)| resource)
    }

    /// The texture of table `id`, when it is one of this bake's textures.
    pub fn texture(&self, id: TableId) -> Option<&wgpu::Texture> {
        match self.resource(id) {
            Some(TableResource::Texture { texture, .. }) => Some(texture),
            _ => None,
        }
    }

    /// The view of table `id`, when it is one of this bake's textures.
    pub fn view(&self, id: TableId) -> Option<&wgpu::TextureView> {
        match self.resource(id) {
            Some(TableResource::Texture { view, .. }) => Some(view),
            _ => None,
        }
    }

    /// The buffer of table `id`, when it is one of this bake's buffers.
    pub fn buffer(&self, id: TableId) -> Option<&wgpu::Buffer> {
        match self.resource(id) {
            Some(TableResource::Buffer(buffer)) => Some(buffer),
            _ => None,
        }
    }

    /// Bytes of every table here.
    pub fn bytes(&self) -> u64 {
        self.specs().map(TableSpec::bytes).sum()
    }

    /// The published tables as frames bind them.
    pub fn published(&self) -> PublishedViews<'_> {
        let view = |id: TableId| self.view(id).expect("every published table is allocated");
        PublishedViews {
            transmittance: view(TableId::Transmittance),
            irradiance: view(TableId::Irradiance),
            scattering: view(TableId::Scattering),
            single_mie: view(TableId::SingleMie),
            multiple: view(TableId::Multiple),
            multiple_density: view(TableId::MultipleDensity),
        }
    }
}

/// Views of the six published tables, wherever they came from (a bake, an imported set).
#[derive(Clone, Copy)]
pub struct PublishedViews<'a> {
    /// Optical depth to the top (μ, r), 2D.
    pub transmittance: &'a wgpu::TextureView,
    /// Ground irradiance (μs, r), 2D.
    pub irradiance: &'a wgpu::TextureView,
    /// Single scattering of table A, Mie's first channel in alpha where folded, 3D.
    pub scattering: &'a wgpu::TextureView,
    /// Single scattering of table B (a one-texel placeholder where absent), 3D.
    pub single_mie: &'a wgpu::TextureView,
    /// Orders 2 and up, 3D.
    pub multiple: &'a wgpu::TextureView,
    /// The scattering density of orders 2 and up (a one-texel placeholder where absent), 3D.
    pub multiple_density: &'a wgpu::TextureView,
}
