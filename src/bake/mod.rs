//! The GPU bake: compute passes that fill the tables of the Bruneton 2017 scheme, and the bake
//! graph that re-bakes a table only when a parameter it depends on changed.
//!
//! Nodes, in order (each a hash key of exactly what it depends on):
//! - `transmittance`: radii, every constituent's extinction and profile, the table's size and
//!   samples;
//! - `single_scattering` (with the direct irradiance): transmittance's key, scattering
//!   coefficients, which table holds each constituent and the phase ratios folded into it,
//!   scattering and irradiance sizes, samples, the minimum sun zenith, the μ rows' warp, Mie in
//!   alpha;
//! - `multiple_scattering` (orders 2…N with the indirect irradiance): single scattering's key,
//!   every phase function, the ground albedo, the orders and the direction counts;
//! - `multiple_scattering_transfer` (Hillaire 2020's Ψ, the alternative to explicit orders):
//!   transmittance's key, scattering coefficients, the ground albedo and its size;
//! - `pack_f16`, only where a table is stored as f16 (`transmittance_precision`,
//!   `scattering_precision`): the half-precision copies the frame reads, made from the f32
//!   tables whenever they were re-baked or the precisions changed. The bake itself works in f32
//!   throughout, so a change of precision alone re-bakes nothing but this copy.
//!
//! Tables are baked per unit solar irradiance, so the irradiance, the sun's size, the exposure
//! and the camera re-bake nothing. A bake advances one step per [`Baker::step`] call (the first
//! two nodes, then one scattering order at a time), so an interactive caller never blocks long.

mod pipelines;

use crate::atmosphere::Atmosphere;
use crate::error::FieldError;
use crate::gpu::profiler::{PassTiming, Profiler};
use crate::gpu::uniforms::{self, AtmosphereBuffers, AtmosphereGpu, LutLayoutGpu};
use crate::gpu::{GpuContext, GpuError};
use crate::gpu::shader::TableStorage;
use crate::scene::{Precision, Scene};
use pipelines::{BakePipelines, Pass};
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};

/// Sizes, sample counts and orders of a bake.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BakeSettings {
    /// (μ, r).
    pub transmittance_size: [u32; 2],
    /// (μs, r).
    pub irradiance_size: [u32; 2],
    /// (ν, μs, μ, r).
    pub scattering_size: [u32; 4],
    pub transmittance_samples: u32,
    pub scattering_samples: u32,
    pub density_directions: u32,
    /// 1: single scattering only.
    pub scattering_orders: u32,
    pub mie_in_alpha: bool,
    /// Largest sun zenith angle the scattering table covers, degrees (Bruneton: 102°).
    pub max_sun_zenith_deg: f64,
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
            scattering_orders: if scene.effects.multiple_scattering { bake.scattering_orders } else { 1 },
            mie_in_alpha: bake.mie_in_alpha,
            max_sun_zenith_deg: bake.max_sun_zenith_deg,
            transfer_size: bake.transfer_size,
            geometric_tail: bake.geometric_tail,
            transmittance_precision: bake.transmittance_precision,
            scattering_precision: bake.scattering_precision,
            mu_warp: bake.mu_warp,
        }
    }

    /// How the frame reads the final tables.
    pub fn storage(&self) -> TableStorage {
        TableStorage { transmittance_f16: self.transmittance_precision == Precision::F16, scattering_f16: self.scattering_precision == Precision::F16 }
    }

    /// Texels of the 3D-packed scattering table.
    pub fn scattering_texels(&self) -> u64 {
        self.scattering_size.iter().map(|&size| size as u64).product()
    }

    /// Whether the bake runs scattering orders beyond the first (and so needs their scratch
    /// tables and passes).
    pub fn has_orders(&self) -> bool {
        self.scattering_orders > 1
    }

    /// Bytes of every buffer a bake of `atmosphere` allocates (tables and scratch), at 16 bytes
    /// a texel: transmittance, scattering and Ψ always; irradiance, single B and multiple where
    /// [`StoredTables`] stores them; the four scratch tables only with orders beyond the first;
    /// each table not allocated a 16-byte placeholder; and at 8 bytes a texel the f16 copies of
    /// the tables stored so (8 bytes for a placeholder's). `plan::Plan::bake_bytes` says the
    /// same from the plan.
    pub fn device_bytes(&self, atmosphere: &Atmosphere) -> u64 {
        let stored = StoredTables::of(atmosphere, self);
        let optional = |stored: bool, texels: u64| if stored { texels } else { 1 };
        let transmittance = (self.transmittance_size[0] * self.transmittance_size[1]) as u64;
        let irradiance = (self.irradiance_size[0] * self.irradiance_size[1]) as u64;
        let transfer = (self.transfer_size[0] * self.transfer_size[1]) as u64;
        let scattering = self.scattering_texels();
        let finals = transmittance + scattering + transfer + optional(stored.irradiance, irradiance) + optional(stored.single_b_buffer, scattering) + optional(stored.multiple, scattering);
        // Scratch: single A, delta multiple, density, delta irradiance.
        let scratch = if self.has_orders() { 3 * scattering + irradiance } else { 4 };
        let storage = self.storage();
        let scattering_halves = scattering + optional(stored.irradiance, irradiance) + optional(stored.single_mie, scattering) + optional(stored.multiple, scattering);
        let halves = if storage.transmittance_f16 { transmittance } else { 0 } + if storage.scattering_f16 { scattering_halves } else { 0 };
        16 * (finals + scratch) + 8 * halves
    }

    /// Checks the settings against the device before any allocation.
    pub fn check_device_limits(&self, context: &GpuContext) -> Result<(), FieldError> {
        let largest = 16 * self.scattering_texels();
        let limit = context.capabilities.max_storage_buffer_binding_size;
        if largest > limit {
            return Err(FieldError::new(
                "bake.scattering_size",
                format!("{:?} ({} MiB a table)", self.scattering_size, largest / (1024 * 1024)),
                format!("accepted: tables of at most {} MiB on adapter {} (max_storage_buffer_binding_size)", limit / (1024 * 1024), context.adapter.name),
            ));
        }
        if self.scattering_size[2] % 2 != 0 {
            return Err(FieldError::new("bake.scattering_size[2]", self.scattering_size[2], "accepted: an even μ size (half the rows hit the ground)"));
        }
        Ok(())
    }
}

/// Why a node ran.
#[derive(Clone, Debug)]
pub struct NodeRun {
    /// `transmittance`, `single_scattering` or `multiple_scattering` (order n).
    pub node: String,
    pub reason: String,
    pub passes: Vec<PassTiming>,
}

/// What one call of [`Baker::bake`] did.
#[derive(Clone, Debug, Default)]
pub struct BakeReport {
    pub runs: Vec<NodeRun>,
}

impl BakeReport {
    /// Names of the nodes that ran, each once, in order.
    pub fn nodes(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for run in &self.runs {
            let name = run.node.split(' ').next().unwrap_or("").to_string();
            if !names.contains(&name) {
                names.push(name);
            }
        }
        names
    }

    pub fn total_milliseconds(&self) -> f64 {
        self.runs.iter().flat_map(|run| &run.passes).map(|pass| pass.milliseconds).sum()
    }
}

/// Hash keys of the three nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct NodeKeys {
    transmittance: u64,
    single_scattering: u64,
    multiple_scattering: u64,
    transfer: u64,
    /// The storage of the frame's tables (which f16 copies exist).
    storage: TableStorage,
}

fn hash_f64s(hasher: &mut DefaultHasher, values: &[f64]) {
    for value in values {
        value.to_bits().hash(hasher);
    }
}

fn node_keys(atmosphere: &Atmosphere, settings: &BakeSettings) -> NodeKeys {
    let mut hasher = DefaultHasher::new();
    hash_f64s(&mut hasher, &[atmosphere.bottom_radius_m, atmosphere.top_radius_m]);
    for constituent in &atmosphere.constituents {
        hash_f64s(&mut hasher, &constituent.extinction_per_m());
        for layer in &constituent.profile.layers {
            hash_f64s(&mut hasher, &[layer.width_m, layer.exp_term, layer.exp_scale_per_m, layer.linear_term_per_m, layer.constant_term]);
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
        let reference = if table == 0 { crate::atmosphere::PhaseFunction::Rayleigh } else { table_b };
        if constituent.phase != reference {
            format!("{:?}/{:?}", constituent.phase, reference).hash(&mut hasher);
        }
    }
    settings.scattering_size.hash(&mut hasher);
    settings.irradiance_size.hash(&mut hasher);
    settings.scattering_samples.hash(&mut hasher);
    settings.mie_in_alpha.hash(&mut hasher);
    hash_f64s(&mut hasher, &[settings.max_sun_zenith_deg, settings.mu_warp]);
    let single_scattering = hasher.finish();

    for constituent in &atmosphere.constituents {
        format!("{:?}", constituent.phase).hash(&mut hasher);
    }
    format!("{table_b:?}").hash(&mut hasher);
    hash_f64s(&mut hasher, &atmosphere.ground_albedo);
    settings.scattering_orders.hash(&mut hasher);
    settings.density_directions.hash(&mut hasher);
    settings.geometric_tail.hash(&mut hasher);
    let multiple_scattering = hasher.finish();
    NodeKeys { transmittance, single_scattering, multiple_scattering, transfer, storage: settings.storage() }
}

/// Which of the optional tables a bake of an atmosphere with some settings stores. A table that
/// is not stored is a one-texel placeholder on the device, absent from the exported set, and
/// zero to every lookup (`LutLayoutGpu::absent_tables`): the effect it serves costs no memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StoredTables {
    /// The single-Mie table is a final table: some constituent of table B scatters, and Mie is
    /// not folded into the scattering table's alpha.
    pub single_mie: bool,
    /// Table B is on the device at full size: as the final single-Mie table, or as the orders'
    /// scratch (with Mie in alpha, order 2's density still reads it).
    pub single_b_buffer: bool,
    /// The multiple-scattering and ground-irradiance tables: only orders beyond the first fill
    /// them (without orders the ground gets no skylight).
    pub multiple: bool,
    pub irradiance: bool,
    /// Some constituent of table B scatters (what `single_mie` also needs).
    pub table_b_scatters: bool,
}

impl StoredTables {
    pub fn of(atmosphere: &Atmosphere, settings: &BakeSettings) -> StoredTables {
        let table_b = uniforms::table_scatters(atmosphere, 1);
        let mie_in_alpha = settings.mie_in_alpha && atmosphere.channel_count() <= 3;
        let orders = settings.has_orders();
        StoredTables { single_mie: table_b && !mie_in_alpha, single_b_buffer: table_b && (!mie_in_alpha || orders), multiple: orders, irradiance: orders, table_b_scatters: table_b }
    }

    /// The final tables a set of this bake leaves out (`irradiance`, `single_mie`, `multiple`),
    /// each with the reason.
    pub fn omitted(&self) -> Vec<OmittedTable> {
        let mut omitted = Vec::new();
        let mut omit = |table: &str, reason: &str| omitted.push(OmittedTable { table: table.to_string(), reason: reason.to_string() });
        if !self.irradiance {
            omit("irradiance", "multiple scattering is off (scattering_orders = 1): the ground's skylight comes from the orders, so it is zero");
        }
        if !self.single_mie {
            omit("single_mie", if self.table_b_scatters { "Mie is folded into the scattering table's alpha (mie_in_alpha)" } else { "no constituent of table B (a Mie-like phase function) scatters, so it is zero" });
        }
        if !self.multiple {
            omit("multiple", "multiple scattering is off (scattering_orders = 1), so it is zero");
        }
        omitted
    }

    /// The `LutLayoutGpu::absent_tables` bits of the device buffers that are placeholders.
    pub fn absent_bits(&self) -> u32 {
        let mut bits = 0;
        for (stored, bit) in [(self.single_b_buffer, uniforms::ABSENT_SINGLE_B), (self.multiple, uniforms::ABSENT_MULTIPLE), (self.irradiance, uniforms::ABSENT_IRRADIANCE)] {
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
    pub table: String,
    pub reason: String,
}

/// The GPU buffers of a bake: the final tables and the scratch ones.
pub struct LutBuffers {
    pub settings: BakeSettings,
    /// Which optional tables are allocated at full size (the others are one-texel placeholders).
    pub stored: StoredTables,
    pub transmittance: wgpu::Buffer,
    /// Indirect ground irradiance, per unit solar irradiance.
    pub irradiance: wgpu::Buffer,
    /// Final single scattering: rgb = table A (the renderer multiplies it by the Rayleigh phase
    /// function); alpha = table B's first channel when Mie is in alpha.
    pub scattering: wgpu::Buffer,
    /// Final multiple scattering: orders 2…N, phase included.
    pub multiple: wgpu::Buffer,
    /// Single scattering of table B (the final single-Mie table).
    pub single_b: wgpu::Buffer,
    /// Hillaire's Ψ_ms, per unit solar irradiance.
    pub transfer: wgpu::Buffer,
    /// The f16 copy of the transmittance table (with `transmittance_precision` f16).
    pub transmittance_f16: Option<wgpu::Buffer>,
    /// The f16 copies of irradiance, scattering, single B and multiple (with
    /// `scattering_precision` f16).
    pub scattering_f16: Option<HalfScatteringTables>,
    single_a: wgpu::Buffer,
    delta_irradiance: wgpu::Buffer,
    delta_multiple: wgpu::Buffer,
    density: wgpu::Buffer,
}

/// The f16 copies of the tables `scattering_precision` covers, four halves a texel packed in
/// two u32 (`shaders/common/half_precision.wgsl`).
pub struct HalfScatteringTables {
    pub irradiance: wgpu::Buffer,
    pub scattering: wgpu::Buffer,
    pub single_b: wgpu::Buffer,
    pub multiple: wgpu::Buffer,
}

/// A table buffer of `texels` f32 texels (16 bytes each).
fn table_buffer(device: &wgpu::Device, label: &str, texels: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: texels.max(1) * 16,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// A buffer of `texels` f16 texels (8 bytes each).
fn half_buffer(device: &wgpu::Device, label: &str, texels: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: texels.max(1) * 8, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false })
}

impl LutBuffers {
    fn new(device: &wgpu::Device, settings: &BakeSettings, stored: StoredTables) -> LutBuffers {
        let transmittance = (settings.transmittance_size[0] * settings.transmittance_size[1]) as u64;
        let scattering = settings.scattering_texels();
        let [single_a, delta_irradiance, delta_multiple, density] = Self::scratch(device, settings);
        let [irradiance, single_b, multiple] = Self::optional(device, settings, stored);
        let mut buffers = LutBuffers {
            settings: settings.clone(),
            stored,
            transmittance: table_buffer(device, "transmittance", transmittance),
            irradiance,
            scattering: table_buffer(device, "scattering", scattering),
            single_b,
            transfer: table_buffer(device, "multiple scattering transfer", (settings.transfer_size[0] * settings.transfer_size[1]) as u64),
            multiple,
            single_a,
            delta_irradiance,
            delta_multiple,
            density,
            transmittance_f16: None,
            scattering_f16: None,
        };
        buffers.allocate_halves(device, settings);
        buffers
    }

    /// The optional tables (irradiance, single B, multiple): full size where `stored` says so,
    /// else a one-texel placeholder.
    fn optional(device: &wgpu::Device, settings: &BakeSettings, stored: StoredTables) -> [wgpu::Buffer; 3] {
        let irradiance = (settings.irradiance_size[0] * settings.irradiance_size[1]) as u64;
        let scattering = settings.scattering_texels();
        let texels = |stored: bool, texels: u64| if stored { texels } else { 1 };
        [
            table_buffer(device, "irradiance", texels(stored.irradiance, irradiance)),
            table_buffer(device, "single scattering B", texels(stored.single_b_buffer, scattering)),
            table_buffer(device, "multiple scattering", texels(stored.multiple, scattering)),
        ]
    }

    /// Replaces the optional tables for a new `stored` (orders or table B switched on or off);
    /// the f16 copies follow.
    fn allocate_optional(&mut self, device: &wgpu::Device, settings: &BakeSettings, stored: StoredTables) {
        [self.irradiance, self.single_b, self.multiple] = Self::optional(device, settings, stored);
        self.stored = stored;
        self.scattering_f16 = None;
        self.allocate_halves(device, settings);
    }

    /// Creates or drops the f16 copies so that they match `settings`' precisions (a copy that
    /// stays is kept, with its texels).
    fn allocate_halves(&mut self, device: &wgpu::Device, settings: &BakeSettings) {
        let storage = settings.storage();
        if storage.transmittance_f16 != self.transmittance_f16.is_some() {
            self.transmittance_f16 = storage.transmittance_f16.then(|| half_buffer(device, "transmittance (f16)", (settings.transmittance_size[0] * settings.transmittance_size[1]) as u64));
        }
        if storage.scattering_f16 != self.scattering_f16.is_some() {
            self.scattering_f16 = storage.scattering_f16.then(|| {
                // The copy of a table that is not stored is a placeholder too, and is not packed.
                let scattering = settings.scattering_texels();
                let stored = self.stored;
                let texels = |stored: bool, texels: u64| if stored { texels } else { 1 };
                HalfScatteringTables {
                    irradiance: half_buffer(device, "irradiance (f16)", texels(stored.irradiance, (settings.irradiance_size[0] * settings.irradiance_size[1]) as u64)),
                    scattering: half_buffer(device, "scattering (f16)", scattering),
                    single_b: half_buffer(device, "single scattering B (f16)", texels(stored.single_mie, scattering)),
                    multiple: half_buffer(device, "multiple scattering (f16)", texels(stored.multiple, scattering)),
                }
            });
        }
    }

    /// Pairs (f32 table, its f16 copy) of the copies that exist.
    fn half_copies(&self) -> Vec<(&wgpu::Buffer, &wgpu::Buffer)> {
        let mut pairs = Vec::new();
        if let Some(half) = &self.transmittance_f16 {
            pairs.push((&self.transmittance, half));
        }
        if let Some(halves) = &self.scattering_f16 {
            let stored = self.stored;
            for (table, half, packed) in [(&self.irradiance, &halves.irradiance, stored.irradiance), (&self.scattering, &halves.scattering, true), (&self.single_b, &halves.single_b, stored.single_mie), (&self.multiple, &halves.multiple, stored.multiple)] {
                if packed {
                    pairs.push((table, half));
                }
            }
        }
        pairs
    }

    /// Bytes of the f16 copies, packed or placeholders.
    fn half_bytes(&self) -> u64 {
        let transmittance = self.transmittance_f16.as_ref().map_or(0, wgpu::Buffer::size);
        let scattering = self.scattering_f16.as_ref().map_or(0, |halves| [&halves.irradiance, &halves.scattering, &halves.single_b, &halves.multiple].iter().map(|buffer| buffer.size()).sum());
        transmittance + scattering
    }

    /// The scratch tables of the orders (single A, delta irradiance, delta multiple, density):
    /// one placeholder texel each when there are no orders beyond the first (the
    /// single-scattering pass still binds table A's scratch; nothing reads it then).
    fn scratch(device: &wgpu::Device, settings: &BakeSettings) -> [wgpu::Buffer; 4] {
        let texels = |texels: u64| if settings.has_orders() { texels } else { 1 };
        let scattering = texels(settings.scattering_texels());
        let irradiance = texels((settings.irradiance_size[0] * settings.irradiance_size[1]) as u64);
        [("single scattering A", scattering), ("delta irradiance", irradiance), ("delta multiple scattering", scattering), ("scattering density", scattering)].map(|(label, texels)| {
            device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size: texels * 16, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false })
        })
    }

    /// Replaces the scratch tables for `settings` (orders switched on or off).
    fn allocate_scratch(&mut self, device: &wgpu::Device, settings: &BakeSettings) {
        [self.single_a, self.delta_irradiance, self.delta_multiple, self.density] = Self::scratch(device, settings);
    }

    /// Bytes of every buffer here.
    pub fn bytes(&self) -> u64 {
        let tables: u64 = [&self.transmittance, &self.irradiance, &self.scattering, &self.multiple, &self.single_b, &self.transfer, &self.single_a, &self.delta_irradiance, &self.delta_multiple, &self.density].iter().map(|buffer| buffer.size()).sum();
        tables + self.half_bytes()
    }
}

/// One step of a bake.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    Transmittance,
    SingleScattering,
    /// Clear the multiple-scattering and irradiance tables and make the direct irradiance that
    /// order 2 reads, before the orders.
    BeginOrders,
    Order(u32),
    /// Part of an order, when steps are split into r slices: the density of slices
    /// `first..first + count`, then the indirect irradiance, then the multiple scattering of
    /// each slice range, in that order.
    OrderPart { order: u32, part: OrderPart },
    Transfer,
    /// The f16 copies of the tables stored so.
    PackF16,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum OrderPart {
    Density { first: u32, count: u32 },
    Irradiance,
    Multiple { first: u32, count: u32 },
}

/// Bakes tables on a device, re-baking only what changed.
pub struct Baker {
    pipelines: BakePipelines,
    buffers: Option<LutBuffers>,
    baked: Option<NodeKeys>,
    pending: Vec<(Step, String)>,
    target: Option<(NodeKeys, AtmosphereGpu, LutLayoutGpu)>,
    atmosphere_buffers: Option<AtmosphereBuffers>,
    layout_buffer: wgpu::Buffer,
    /// Compute pipelines created (once, by `new`).
    pipelines_created: usize,
    /// r slices of the scattering table per step of a scattering order (None: a whole order
    /// per step).
    slices_per_step: Option<u32>,
}

impl Baker {
    /// Creates the bake pipelines (once; they serve every later bake).
    pub fn new(context: &GpuContext) -> Result<Baker, GpuError> {
        let pipelines = BakePipelines::new(&context.device)?;
        let pipelines_created = pipelines.count();
        let layout_buffer = context.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("lut layout"),
            size: std::mem::size_of::<LutLayoutGpu>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(Baker { pipelines, buffers: None, baked: None, pending: Vec::new(), target: None, atmosphere_buffers: None, layout_buffer, pipelines_created, slices_per_step: None })
    }

    /// Splits each scattering order of later bakes into steps of `slices` r slices of the
    /// scattering table (at least 1), so one step stays short on a slow adapter; None: one
    /// step per order. The tables are the same either way.
    pub fn set_slices_per_step(&mut self, slices: Option<u32>) {
        self.slices_per_step = slices.map(|slices| slices.max(1));
    }

    /// Number of compute pipelines this baker created.
    pub fn pipelines_created(&self) -> usize {
        self.pipelines_created
    }

    /// The tables of the last complete bake (or of the one in progress).
    pub fn buffers(&self) -> Option<&LutBuffers> {
        self.buffers.as_ref()
    }

    /// True while steps of a bake remain.
    pub fn is_baking(&self) -> bool {
        !self.pending.is_empty()
    }

    /// Plans a bake of `atmosphere` (its first four channels) with `settings`: only the nodes
    /// whose key changed, and what depends on them. Returns the planned steps with reasons.
    pub fn prepare(&mut self, context: &GpuContext, atmosphere: &Atmosphere, settings: &BakeSettings) -> Result<Vec<String>, FieldError> {
        atmosphere.validate()?;
        settings.check_device_limits(context)?;
        let keys = node_keys(atmosphere, settings);
        let sizes_changed = self.buffers.as_ref().map(|buffers| buffers.settings.transmittance_size != settings.transmittance_size
            || buffers.settings.irradiance_size != settings.irradiance_size
            || buffers.settings.scattering_size != settings.scattering_size
            || buffers.settings.transfer_size != settings.transfer_size).unwrap_or(true);
        let mut orders_switched_on = false;
        let stored = StoredTables::of(atmosphere, settings);
        if sizes_changed {
            self.buffers = Some(LutBuffers::new(&context.device, settings, stored));
            self.baked = None;
        } else if let Some(buffers) = &mut self.buffers {
            if buffers.settings.has_orders() != settings.has_orders() {
                orders_switched_on = settings.has_orders();
                // Orders switched on or off: the scratch tables change; the tables that stay
                // keep their texels, and the bake graph decides what to re-bake.
                buffers.allocate_scratch(&context.device, settings);
            }
            if buffers.stored != stored {
                // The tables that change from placeholder to full size (or back) are re-baked:
                // orders, table B's scatterers and Mie in alpha are in their nodes' keys.
                buffers.allocate_optional(&context.device, settings, stored);
            }
            buffers.allocate_halves(&context.device, settings);
            buffers.settings = settings.clone();
        }
        let previous = self.baked;
        let mut pending = Vec::new();
        let transmittance_reason = match previous {
            None => Some("first bake".to_string()),
            Some(old) if old.transmittance != keys.transmittance => Some("its parameters changed (radii, extinction, profiles or table size)".to_string()),
            _ => None,
        };
        let single_reason = match (&transmittance_reason, previous) {
            (Some(_), _) => Some("transmittance re-baked".to_string()),
            // Without orders it skipped the direct irradiance and table A's scratch, which the
            // orders read.
            (None, _) if orders_switched_on => Some("multiple scattering switched on (the orders read its by-products)".to_string()),
            (None, Some(old)) if old.single_scattering != keys.single_scattering => Some("its parameters changed (scattering coefficients, phase ratios, sizes or samples)".to_string()),
            _ => None,
        };
        let multiple_reason = match (&single_reason, previous) {
            (Some(_), _) => Some("single scattering re-baked".to_string()),
            (None, Some(old)) if old.multiple_scattering != keys.multiple_scattering => Some("its parameters changed (phase functions, ground albedo, orders or directions)".to_string()),
            _ => None,
        };
        let transfer_reason = match (&transmittance_reason, previous) {
            (Some(_), _) => Some("transmittance re-baked".to_string()),
            (None, Some(old)) if old.transfer != keys.transfer => Some("its parameters changed (scattering coefficients, ground albedo or size)".to_string()),
            _ => None,
        };
        if let Some(reason) = transmittance_reason {
            pending.push((Step::Transmittance, reason));
        }
        if let Some(reason) = transfer_reason {
            pending.push((Step::Transfer, reason));
        }
        if let Some(reason) = single_reason {
            pending.push((Step::SingleScattering, reason));
        }
        if let Some(reason) = multiple_reason {
            pending.push((Step::BeginOrders, reason.clone()));
            for order in 2..=settings.scattering_orders {
                match self.slices_per_step {
                    None => pending.push((Step::Order(order), reason.clone())),
                    Some(slices) => {
                        let r_size = settings.scattering_size[3];
                        let ranges: Vec<(u32, u32)> = (0..r_size).step_by(slices as usize).map(|first| (first, slices.min(r_size - first))).collect();
                        for &(first, count) in &ranges {
                            pending.push((Step::OrderPart { order, part: OrderPart::Density { first, count } }, reason.clone()));
                        }
                        pending.push((Step::OrderPart { order, part: OrderPart::Irradiance }, reason.clone()));
                        for &(first, count) in &ranges {
                            pending.push((Step::OrderPart { order, part: OrderPart::Multiple { first, count } }, reason.clone()));
                        }
                    }
                }
            }
        }
        let storage = settings.storage();
        if storage != TableStorage::F32 {
            let pack_reason = if !pending.is_empty() {
                Some("the tables it copies were re-baked".to_string())
            } else if previous.map(|old| old.storage) != Some(storage) {
                Some(format!("the frame's tables became {} (bake.transmittance_precision, bake.scattering_precision)", storage.name()))
            } else {
                None
            };
            if let Some(reason) = pack_reason {
                pending.push((Step::PackF16, reason));
            }
        }
        let gpu_atmosphere = AtmosphereGpu::new(atmosphere, 0);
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
            mie_in_alpha: (settings.mie_in_alpha && atmosphere.channel_count() <= 3) as u32,
            phase_b_kind: phase_b.gpu_code(),
            phase_b_g: phase_b.asymmetry() as f32,
            transfer_size: settings.transfer_size,
            r_slice_offset: 0,
            geometric_tail: 0,
            absent_tables: stored.absent_bits(),
            mu_warp: settings.mu_warp as f32,
            _padding: [0; 2],
        };
        self.atmosphere_buffers = Some(AtmosphereBuffers::new(&context.device, &gpu_atmosphere));
        self.target = Some((keys, gpu_atmosphere, layout));
        let plan = pending.iter().map(|(step, reason)| format!("{}: {reason}", step_name(*step))).collect();
        self.pending = pending;
        if self.pending.is_empty() {
            self.baked = Some(keys);
        }
        Ok(plan)
    }

    /// Runs the next step of the prepared bake; `None` when nothing is left.
    pub fn step(&mut self, context: &GpuContext) -> Result<Option<NodeRun>, GpuError> {
        if self.pending.is_empty() {
            return Ok(None);
        }
        let (step, reason) = self.pending.remove(0);
        if step == Step::PackF16 && self.pipelines.ensure_pack(&context.device)? {
            self.pipelines_created += 1;
        }
        let (keys, _, mut layout) = self.target.clone().expect("prepare() sets the target");
        layout.scattering_order = match step {
            Step::Order(order) | Step::OrderPart { order, .. } => order,
            _ => 1,
        };
        if let Step::OrderPart { part: OrderPart::Density { first, .. } | OrderPart::Multiple { first, .. }, .. } = step {
            layout.r_slice_offset = first;
        }
        let last_order = self.buffers.as_ref().map_or(0, |buffers| buffers.settings.scattering_orders);
        layout.geometric_tail = (self.buffers.as_ref().is_some_and(|buffers| buffers.settings.geometric_tail) && layout.scattering_order == last_order && last_order >= 3) as u32;
        context.queue.write_buffer(&self.layout_buffer, 0, bytemuck::bytes_of(&layout));
        let buffers = self.buffers.as_ref().expect("prepare() allocates the buffers");
        let atmosphere_buffers = self.atmosphere_buffers.as_ref().expect("prepare() uploads the atmosphere");
        // At most five passes a step: the f16 copies of five tables.
        let mut profiler = Profiler::new(context, 5);
        let mut encoder = context.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(step_name(step)) });
        let scattering_groups = (workgroups_for(layout.scattering_size[0] * layout.scattering_size[1], 8), workgroups_for(layout.scattering_size[2], 8), layout.scattering_size[3]);
        let irradiance_groups = (workgroups_for(layout.irradiance_size[0], 8), workgroups_for(layout.irradiance_size[1], 8), 1);
        let run = |pass: Pass, groups: (u32, u32, u32), encoder: &mut wgpu::CommandEncoder, profiler: &mut Profiler| {
            self.pipelines.record(context, encoder, profiler, pass, groups, atmosphere_buffers, &self.layout_buffer, buffers);
        };
        match step {
            Step::Transmittance => {
                let groups = (workgroups_for(layout.transmittance_size[0], 8), workgroups_for(layout.transmittance_size[1], 8), 1);
                run(Pass::Transmittance, groups, &mut encoder, &mut profiler);
            }
            Step::SingleScattering => {
                run(Pass::SingleScattering, scattering_groups, &mut encoder, &mut profiler);
            }
            Step::Transfer => {
                let groups = (workgroups_for(layout.transfer_size[0], 8), workgroups_for(layout.transfer_size[1], 8), 1);
                run(Pass::MultipleScatteringTransfer, groups, &mut encoder, &mut profiler);
            }
            Step::PackF16 => {
                for (table, half) in buffers.half_copies() {
                    self.pipelines.record_pack(&context.device, &mut encoder, &mut profiler, table, half);
                }
            }
            Step::BeginOrders => {
                encoder.clear_buffer(&buffers.multiple, 0, None);
                encoder.clear_buffer(&buffers.irradiance, 0, None);
                // Direct irradiance, which only order 2's density reads, into the delta
                // irradiance table: made again with every bake of the orders, since the last
                // bake's orders left their own indirect irradiance there. Without orders the
                // table is a placeholder and nothing reads it.
                if buffers.settings.has_orders() {
                    run(Pass::DirectIrradiance, irradiance_groups, &mut encoder, &mut profiler);
                }
            }
            Step::Order(_) => {
                run(Pass::ScatteringDensity, scattering_groups, &mut encoder, &mut profiler);
                run(Pass::IndirectIrradiance, irradiance_groups, &mut encoder, &mut profiler);
                run(Pass::MultipleScattering, scattering_groups, &mut encoder, &mut profiler);
            }
            Step::OrderPart { part, .. } => match part {
                OrderPart::Density { count, .. } => run(Pass::ScatteringDensity, (scattering_groups.0, scattering_groups.1, count), &mut encoder, &mut profiler),
                OrderPart::Irradiance => run(Pass::IndirectIrradiance, irradiance_groups, &mut encoder, &mut profiler),
                OrderPart::Multiple { count, .. } => run(Pass::MultipleScattering, (scattering_groups.0, scattering_groups.1, count), &mut encoder, &mut profiler),
            },
        }
        let passes = profiler.submit_and_time(context, encoder)?;
        if self.pending.is_empty() {
            self.baked = Some(keys);
        }
        Ok(Some(NodeRun { node: step_name_with_order(step), reason, passes }))
    }

    /// Prepares and runs a whole bake.
    pub fn bake(&mut self, context: &GpuContext, atmosphere: &Atmosphere, settings: &BakeSettings) -> anyhow::Result<BakeReport> {
        self.prepare(context, atmosphere, settings)?;
        let mut report = BakeReport::default();
        while let Some(run) = self.step(context)? {
            report.runs.push(run);
        }
        Ok(report)
    }

    /// Bytes of the bake's buffers now allocated (final tables and scratch); 0 before the first
    /// bake.
    pub fn allocated_bytes(&self) -> u64 {
        self.buffers.as_ref().map_or(0, LutBuffers::bytes)
    }

    /// The atmosphere of the last prepared bake on the GPU (bind group 0 of every pass).
    pub fn atmosphere_buffers(&self) -> Option<&AtmosphereBuffers> {
        self.atmosphere_buffers.as_ref()
    }

    /// The layout of the tables now in the buffers.
    pub fn layout(&self) -> Option<LutLayoutGpu> {
        self.target.as_ref().map(|(_, _, layout)| *layout)
    }
}

/// Workgroups of `workgroup` invocations that cover `size` texels.
fn workgroups_for(size: u32, workgroup: u32) -> u32 {
    size.div_ceil(workgroup)
}

fn step_name(step: Step) -> &'static str {
    match step {
        Step::Transmittance => "transmittance",
        Step::SingleScattering => "single_scattering",
        Step::BeginOrders | Step::Order(_) | Step::OrderPart { .. } => "multiple_scattering",
        Step::Transfer => "multiple_scattering_transfer",
        Step::PackF16 => "pack_f16",
    }
}

fn step_name_with_order(step: Step) -> String {
    match step {
        Step::Order(order) => format!("multiple_scattering (order {order})"),
        Step::OrderPart { order, part: OrderPart::Density { first, count } } => format!("multiple_scattering (order {order}, density of r slices {first}–{})", first + count - 1),
        Step::OrderPart { order, part: OrderPart::Irradiance } => format!("multiple_scattering (order {order}, indirect irradiance)"),
        Step::OrderPart { order, part: OrderPart::Multiple { first, count } } => format!("multiple_scattering (order {order}, radiance of r slices {first}–{})", first + count - 1),
        Step::BeginOrders => "multiple_scattering (clear, direct irradiance)".to_string(),
        other => step_name(other).to_string(),
    }
}
