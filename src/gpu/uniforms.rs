//! The GPU mirror of the physical model: the one place where Rust structs shared with WGSL are
//! declared (their WGSL twins are in `shaders/common/atmosphere.wgsl`; a test compares every
//! member offset with naga's layout). Lengths here are kilometres and coefficients per
//! kilometre, to keep f32 precise at planetary radii, converted by [`crate::units`].

use crate::atmosphere::{Atmosphere, MAX_CONSTITUENTS, MAX_DENSITY_LAYERS};
use bytemuck::{Pod, Zeroable};

/// Channels the GPU handles in one pass (the four lanes of a vec4). Atmospheres with more
/// wavelengths are baked in groups of four.
pub const GPU_CHANNELS: usize = 4;

/// One density layer. WGSL: `DensityLayer`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct DensityLayerGpu {
    /// Thickness of the layer, km.
    pub width_km: f32,
    /// Density in the layer: exp_term · exp(exp_scale · h) + linear_term · h + constant_term,
    /// clamped to [0, 1], h the altitude in km (Bruneton 2017's DensityProfileLayer).
    pub exp_term: f32,
    /// See `exp_term`, per km.
    pub exp_scale_per_km: f32,
    /// See `exp_term`, per km.
    pub linear_term_per_km: f32,
    /// See `exp_term`.
    pub constant_term: f32,
    /// WGSL's 16-byte alignment of the array's elements.
    pub _padding: [f32; 3],
}

/// One constituent. WGSL: `Constituent`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct ConstituentGpu {
    /// Scattering coefficient at density 1, per km, four channels.
    pub scattering_per_km: [f32; 4],
    /// Absorption coefficient at density 1, per km, four channels.
    pub absorption_per_km: [f32; 4],
    /// `PhaseFunction::gpu_code`.
    pub phase_kind: u32,
    /// The phase function's asymmetry g (Cornette–Shanks, Henyey–Greenstein; else 0).
    pub phase_g: f32,
    /// Index of the constituent's first layer in the layer array.
    pub first_layer: u32,
    /// Its layers, from the ground up.
    pub layer_count: u32,
    /// Single-scattering table that holds it: 0 (A, Rayleigh phase at lookup) or 1 (B).
    pub scattering_table: u32,
    /// 1 when its phase function is its table's render-time phase (Rayleigh for A,
    /// [`table_b_phase`] for B), so its phase ratio is 1 at every ν; else 0
    /// ([`phase_is_tables`]).
    pub phase_is_tables: u32,
    /// WGSL's 16-byte alignment of the array's elements.
    pub _padding: [u32; 2],
}

/// The whole atmosphere as one uniform block. WGSL: `AtmosphereParams`: the planet and the sun,
/// then [`MAX_CONSTITUENTS`] constituents and [`MAX_DENSITY_LAYERS`] layers, of which the first
/// `constituent_count` and the layers they name are used (the rest zero).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct AtmosphereParamsGpu {
    /// Solar irradiance at the top of the atmosphere, four channels.
    pub solar_irradiance: [f32; 4],
    /// Lambertian ground albedo, four channels.
    pub ground_albedo: [f32; 4],
    /// Radius of the ground, km.
    pub bottom_radius_km: f32,
    /// Radius of the top of the atmosphere, km.
    pub top_radius_km: f32,
    /// Angular radius of the sun's disc, radians.
    pub sun_angular_radius_rad: f32,
    /// Constituents in use.
    pub constituent_count: u32,
    /// The constituents, the first `constituent_count` used.
    pub constituents: [ConstituentGpu; MAX_CONSTITUENTS],
    /// Every constituent's density layers, each constituent's consecutive.
    pub layers: [DensityLayerGpu; MAX_DENSITY_LAYERS],
}

impl Default for AtmosphereParamsGpu {
    fn default() -> Self {
        Zeroable::zeroed()
    }
}

/// The single-scattering table a constituent of this phase function is stored in: A (0) for the
/// smooth phases (Rayleigh, isotropic), whose ratio to the Rayleigh phase the coarse ν axis
/// holds well; B (1) for the peaked ones, looked up with phase B at render time.
pub fn scattering_table_of(phase: crate::atmosphere::PhaseFunction) -> u32 {
    use crate::atmosphere::PhaseFunction;
    match phase {
        PhaseFunction::Rayleigh | PhaseFunction::Isotropic => 0,
        PhaseFunction::CornetteShanks { .. } | PhaseFunction::HenyeyGreenstein { .. } => 1,
    }
}

/// Whether a constituent of phase `phase` scatters with the render-time phase of its table, given
/// table B's (`phase_b`, [`table_b_phase`]): then the single-scattering pass adds it without a
/// phase ratio; any other that scatters needs the ratio at every texel's ν
/// ([`AtmosphereGpu::has_phase_ratios`]). Compared as the GPU holds the phases (code and f32 g).
pub fn phase_is_tables(
    phase: crate::atmosphere::PhaseFunction,
    phase_b: crate::atmosphere::PhaseFunction,
) -> bool {
    let table_phase = if scattering_table_of(phase) == 0 {
        crate::atmosphere::PhaseFunction::Rayleigh
    } else {
        phase_b
    };
    phase.gpu_code() == table_phase.gpu_code()
        && phase.asymmetry() as f32 == table_phase.asymmetry() as f32
}

/// The render-time phase function of table B: that of the first constituent stored in it with a
/// non-zero scattering coefficient (isotropic when there is none).
pub fn table_b_phase(atmosphere: &Atmosphere) -> crate::atmosphere::PhaseFunction {
    atmosphere
        .constituents
        .iter()
        .find(|constituent| {
            scattering_table_of(constituent.phase) == 1
                && constituent
                    .scattering_per_m
                    .iter()
                    .any(|&value| value > 0.0)
        })
        .map(|constituent| constituent.phase)
        .unwrap_or(crate::atmosphere::PhaseFunction::Isotropic)
}

/// The scattering coefficients (per metre, per channel) of the constituents stored in tables A
/// and B: what the Mie-in-alpha extrapolation scales by.
pub fn table_scattering(atmosphere: &Atmosphere) -> ([f64; 4], [f64; 4]) {
    let mut scattering = ([0.0; 4], [0.0; 4]);
    for constituent in &atmosphere.constituents {
        let target = if scattering_table_of(constituent.phase) == 0 {
            &mut scattering.0
        } else {
            &mut scattering.1
        };
        for (channel, value) in target.iter_mut().enumerate() {
            *value += constituent
                .scattering_per_m
                .get(channel)
                .copied()
                .unwrap_or(0.0);
        }
    }
    scattering
}

/// Table layout, sample counts and the current order of a bake. WGSL: `LutLayout`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct LutLayoutGpu {
    /// μ, r.
    pub transmittance_size: [u32; 2],
    /// μs, r.
    pub irradiance_size: [u32; 2],
    /// ν, μs, μ, r.
    pub scattering_size: [u32; 4],
    /// Cosine of the largest sun zenith angle the scattering table covers.
    pub mu_s_min: f32,
    /// The order the current bake step computes (1: single scattering).
    pub scattering_order: u32,
    /// `BakeSettings::transmittance_samples`.
    pub transmittance_samples: u32,
    /// `BakeSettings::scattering_samples`.
    pub scattering_samples: u32,
    /// `BakeSettings::density_directions`.
    pub density_directions: u32,
    /// 1: table B's first channel is in the scattering table's alpha.
    pub mie_in_alpha: u32,
    /// `PhaseFunction::gpu_code` of table B's render-time phase.
    pub phase_b_kind: u32,
    /// Its asymmetry g.
    pub phase_b_g: f32,
    /// (μs, r) of Hillaire's Ψ table.
    pub transfer_size: [u32; 2],
    /// First r slice of a dispatch that covers only part of the scattering table (a bake
    /// step split into slices).
    pub r_slice_offset: u32,
    /// The ratio the geometric tail clamps each texel's to (`bake::GEOMETRIC_TAIL_TEXEL_RATIO`,
    /// or the table's measured ratio where larger: `OrderConvergence::texel_ratio_clamp`).
    pub geometric_tail_max_ratio: f32,
    /// The optional tables bound to a one-texel placeholder, which lookups read as zero:
    /// [`ABSENT_SINGLE_B`], [`ABSENT_MULTIPLE`], [`ABSENT_IRRADIANCE`] (`bake::StoredTables`).
    pub absent_tables: u32,
    /// Strength of the logarithmic warp of the scattering table's μ rows
    /// (`BakeSettings::mu_warp`, `lut::mapping::Mapping::mu_row_unit`); 0: Bruneton's rows.
    pub mu_warp: f32,
    /// WGSL's 16-byte size of a uniform struct.
    pub _padding: [u32; 2],
}

/// Bits of `LutLayoutGpu::absent_tables` (WGSL: `ABSENT_*`, shaders/common/lut_layout.wgsl):
/// single scattering of table B.
pub const ABSENT_SINGLE_B: u32 = 1;
/// The multiple-scattering table (see [`ABSENT_SINGLE_B`]).
pub const ABSENT_MULTIPLE: u32 = 2;
/// The ground-irradiance table (see [`ABSENT_SINGLE_B`]).
pub const ABSENT_IRRADIANCE: u32 = 4;
/// The orders' scattering density (see [`ABSENT_SINGLE_B`]): the aerial perspective then takes
/// the higher orders from the difference of the multiple-scattering table at its two ends.
pub const ABSENT_MULTIPLE_DENSITY: u32 = 8;

/// Whether any constituent stored in scattering table `table` (0: A, Rayleigh-like phase; 1: B,
/// Mie-like) scatters light.
pub fn table_scatters(atmosphere: &Atmosphere, table: u32) -> bool {
    atmosphere.constituents.iter().any(|constituent| {
        scattering_table_of(constituent.phase) == table
            && constituent
                .scattering_per_m
                .iter()
                .any(|&value| value > 0.0)
    })
}

/// Everything the GPU needs of an atmosphere for one group of four channels.
#[derive(Clone, Debug, PartialEq)]
pub struct AtmosphereGpu {
    /// The uniform block.
    pub params: AtmosphereParamsGpu,
}

/// Four channels of a per-channel list starting at `first_channel`, zero past its end.
fn four_channels(values: &[f64], first_channel: usize, convert: fn(f64) -> f64) -> [f32; 4] {
    let mut lanes = [0.0f32; 4];
    for (lane, value) in lanes.iter_mut().enumerate() {
        *value = values
            .get(first_channel + lane)
            .map(|&value| convert(value) as f32)
            .unwrap_or(0.0);
    }
    lanes
}

impl AtmosphereGpu {
    /// The GPU form of channels `first_channel .. first_channel + 4` of `atmosphere`, which
    /// must be valid (`Atmosphere::validate` bounds its constituents and layers by the
    /// uniform's capacity; past it the extra ones are dropped).
    pub fn new(atmosphere: &Atmosphere, first_channel: usize) -> AtmosphereGpu {
        let mut params = AtmosphereParamsGpu {
            solar_irradiance: four_channels(&atmosphere.solar_irradiance, first_channel, |value| {
                value
            }),
            ground_albedo: four_channels(&atmosphere.ground_albedo, first_channel, |value| value),
            bottom_radius_km: crate::units::km_from_m(atmosphere.bottom_radius_m) as f32,
            top_radius_km: crate::units::km_from_m(atmosphere.top_radius_m) as f32,
            sun_angular_radius_rad: atmosphere.sun_angular_radius_rad as f32,
            ..Default::default()
        };
        let phase_b = table_b_phase(atmosphere);
        let mut layer_count = 0;
        for (slot, constituent) in params.constituents.iter_mut().zip(&atmosphere.constituents) {
            let layers = &constituent.profile.layers;
            if layer_count + layers.len() > MAX_DENSITY_LAYERS {
                break;
            }
            *slot = ConstituentGpu {
                scattering_per_km: four_channels(
                    &constituent.scattering_per_m,
                    first_channel,
                    crate::units::per_km_from_per_m,
                ),
                absorption_per_km: four_channels(
                    &constituent.absorption_per_m,
                    first_channel,
                    crate::units::per_km_from_per_m,
                ),
                phase_kind: constituent.phase.gpu_code(),
                phase_g: constituent.phase.asymmetry() as f32,
                first_layer: layer_count as u32,
                layer_count: layers.len() as u32,
                scattering_table: scattering_table_of(constituent.phase),
                phase_is_tables: phase_is_tables(constituent.phase, phase_b) as u32,
                _padding: [0; 2],
            };
            for (layer_slot, layer) in params.layers[layer_count..].iter_mut().zip(layers) {
                *layer_slot = DensityLayerGpu {
                    width_km: crate::units::km_from_m(layer.width_m) as f32,
                    exp_term: layer.exp_term as f32,
                    exp_scale_per_km: crate::units::per_km_from_per_m(layer.exp_scale_per_m) as f32,
                    linear_term_per_km: crate::units::per_km_from_per_m(layer.linear_term_per_m)
                        as f32,
                    constant_term: layer.constant_term as f32,
                    _padding: [0.0; 3],
                };
            }
            layer_count += layers.len();
            params.constituent_count += 1;
        }
        AtmosphereGpu { params }
    }

    /// Whether some constituent that scatters in these channels has a phase other than its
    /// table's ([`phase_is_tables`]): then the single-scattering pass is compiled with its phase
    /// ratios' loop (`WITH_PHASE_RATIOS` in `common/scattering_variant.wgsl`), which the presets
    /// never need and whose mere presence slowed the pass by half on lavapipe.
    pub fn has_phase_ratios(&self) -> bool {
        let count = (self.params.constituent_count as usize).min(self.params.constituents.len());
        self.params.constituents[..count].iter().any(|constituent| {
            constituent.phase_is_tables == 0
                && constituent
                    .scattering_per_km
                    .iter()
                    .any(|&value| value != 0.0)
        })
    }
}

/// A struct mirrored in WGSL as the layout test compares it: its name, its size in bytes, and
/// each member's name and offset in bytes.
pub type MirroredLayout = (&'static str, usize, Vec<(&'static str, usize)>);

/// Member offsets (bytes) and sizes of each mirrored struct, for the layout test.
pub fn mirrored_layouts() -> Vec<crate::gpu::uniforms::MirroredLayout> {
    use std::mem::{offset_of, size_of};
    vec![
        (
            "DensityLayer",
            size_of::<DensityLayerGpu>(),
            vec![
                ("width_km", offset_of!(DensityLayerGpu, width_km)),
                ("exp_term", offset_of!(DensityLayerGpu, exp_term)),
                (
                    "exp_scale_per_km",
                    offset_of!(DensityLayerGpu, exp_scale_per_km),
                ),
                (
                    "linear_term_per_km",
                    offset_of!(DensityLayerGpu, linear_term_per_km),
                ),
                ("constant_term", offset_of!(DensityLayerGpu, constant_term)),
            ],
        ),
        (
            "Constituent",
            size_of::<ConstituentGpu>(),
            vec![
                (
                    "scattering_per_km",
                    offset_of!(ConstituentGpu, scattering_per_km),
                ),
                (
                    "absorption_per_km",
                    offset_of!(ConstituentGpu, absorption_per_km),
                ),
                ("phase_kind", offset_of!(ConstituentGpu, phase_kind)),
                ("phase_g", offset_of!(ConstituentGpu, phase_g)),
                ("first_layer", offset_of!(ConstituentGpu, first_layer)),
                ("layer_count", offset_of!(ConstituentGpu, layer_count)),
                (
                    "scattering_table",
                    offset_of!(ConstituentGpu, scattering_table),
                ),
                (
                    "phase_is_tables",
                    offset_of!(ConstituentGpu, phase_is_tables),
                ),
            ],
        ),
        (
            "LutLayout",
            size_of::<LutLayoutGpu>(),
            vec![
                (
                    "transmittance_size",
                    offset_of!(LutLayoutGpu, transmittance_size),
                ),
                ("irradiance_size", offset_of!(LutLayoutGpu, irradiance_size)),
                ("scattering_size", offset_of!(LutLayoutGpu, scattering_size)),
                ("mu_s_min", offset_of!(LutLayoutGpu, mu_s_min)),
                (
                    "scattering_order",
                    offset_of!(LutLayoutGpu, scattering_order),
                ),
                (
                    "transmittance_samples",
                    offset_of!(LutLayoutGpu, transmittance_samples),
                ),
                (
                    "scattering_samples",
                    offset_of!(LutLayoutGpu, scattering_samples),
                ),
                (
                    "density_directions",
                    offset_of!(LutLayoutGpu, density_directions),
                ),
                ("mie_in_alpha", offset_of!(LutLayoutGpu, mie_in_alpha)),
                ("phase_b_kind", offset_of!(LutLayoutGpu, phase_b_kind)),
                ("phase_b_g", offset_of!(LutLayoutGpu, phase_b_g)),
                ("transfer_size", offset_of!(LutLayoutGpu, transfer_size)),
                ("r_slice_offset", offset_of!(LutLayoutGpu, r_slice_offset)),
                (
                    "geometric_tail_max_ratio",
                    offset_of!(LutLayoutGpu, geometric_tail_max_ratio),
                ),
                ("absent_tables", offset_of!(LutLayoutGpu, absent_tables)),
                ("mu_warp", offset_of!(LutLayoutGpu, mu_warp)),
            ],
        ),
        (
            "AtmosphereParams",
            size_of::<AtmosphereParamsGpu>(),
            vec![
                (
                    "solar_irradiance",
                    offset_of!(AtmosphereParamsGpu, solar_irradiance),
                ),
                (
                    "ground_albedo",
                    offset_of!(AtmosphereParamsGpu, ground_albedo),
                ),
                (
                    "bottom_radius_km",
                    offset_of!(AtmosphereParamsGpu, bottom_radius_km),
                ),
                (
                    "top_radius_km",
                    offset_of!(AtmosphereParamsGpu, top_radius_km),
                ),
                (
                    "sun_angular_radius_rad",
                    offset_of!(AtmosphereParamsGpu, sun_angular_radius_rad),
                ),
                (
                    "constituent_count",
                    offset_of!(AtmosphereParamsGpu, constituent_count),
                ),
                (
                    "constituents",
                    offset_of!(AtmosphereParamsGpu, constituents),
                ),
                ("layers", offset_of!(AtmosphereParamsGpu, layers)),
            ],
        ),
    ]
}

/// The atmosphere's GPU buffer and its bind group 0 (`shaders/common/atmosphere_bindings.wgsl`).
pub struct AtmosphereBuffers {
    /// The uniform buffer of [`AtmosphereParamsGpu`].
    pub params: wgpu::Buffer,
    /// Its atmosphere's top radius, km (what the frame checks a camera against on the CPU).
    pub top_radius_km: f32,
}

impl AtmosphereBuffers {
    /// The buffer of `atmosphere` on `device`.
    pub fn new(device: &wgpu::Device, atmosphere: &AtmosphereGpu) -> AtmosphereBuffers {
        use wgpu::util::DeviceExt;
        AtmosphereBuffers {
            params: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("atmosphere"),
                contents: bytemuck::bytes_of(&atmosphere.params),
                // A storage buffer too: the frame passes read it so
                // (`gpu::shader::AtmosphereBinding::Storage`).
                usage: wgpu::BufferUsages::UNIFORM
                    | wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST,
            }),
            top_radius_km: atmosphere.params.top_radius_km,
        }
    }

    /// Bind group 0 for a pipeline whose group 0 is the atmosphere.
    pub fn bind_group(
        &self,
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("atmosphere"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: self.params.as_entire_binding(),
            }],
        })
    }
}
