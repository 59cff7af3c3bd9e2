//! The baked tables as a value: read back from the GPU into CPU arrays, and sampled on the CPU
//! exactly as the shaders sample them (same mappings, same hand-written filtering), so that
//! `skylut query` answers from the tables and tests can hold them against the reference.

/// The aerial-perspective volume on the CPU.
pub mod aerial_volume;
/// A set in Bruneton 2017's conventions, for hosts built on his shaders.
pub mod bruneton;
/// The table cache: sets keyed by the scene's atmosphere and bake settings.
pub mod cache;
/// Comparing two table sets, texel by texel.
pub mod diff;
/// Table sets as OpenEXR files with a manifest.
pub mod files;
/// The mappings between texels and (r, μ, μs, ν).
pub mod mapping;

use crate::atmosphere::{Atmosphere, PhaseFunction};
use crate::bake::tables::TableId;
use crate::bake::{BakeSettings, Baker, OmittedTable};
use crate::gpu::uniforms::{table_b_phase, table_scattering};
use crate::gpu::{half, readback, GpuContext, GpuError};
use crate::scene::Precision;
use crate::units::{km_from_m, km_from_m_vector};
use glam::DVec3;
use mapping::{Mapping, ScatteringCoordinates};

/// Baked tables on the CPU. Every table holds four channels per texel, x fastest; scattering is
/// per unit solar irradiance and per steradian, irradiance per unit solar irradiance. As JSON
/// (a set's manifest) it holds everything but the texels, which live in the table files.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LutData {
    /// The tables' sizes and mappings.
    pub mapping: Mapping,
    /// Channels actually used (≤ 4).
    pub channels: usize,
    /// The channels' wavelengths, nanometres.
    pub wavelengths_nm: Vec<f64>,
    /// The solar irradiance at the top of the atmosphere per channel (radiance from the tables
    /// is per unit of it until multiplied).
    pub solar_irradiance: Vec<f64>,
    /// Render-time phase function of table B (single Mie).
    pub phase_b: PhaseFunction,
    /// Table B's first channel is in the scattering table's alpha (no single_mie table).
    pub mie_in_alpha: bool,
    /// Total scattering coefficient of the constituents of tables A and B, per channel, per
    /// metre (for the Mie-in-alpha extrapolation).
    #[serde(rename = "scattering_a_per_m")]
    pub scattering_a: [f64; 4],
    /// The same for table B.
    #[serde(rename = "scattering_b_per_m")]
    pub scattering_b: [f64; 4],
    /// Optical depth to the top of the atmosphere (μ, r).
    #[serde(skip)]
    pub transmittance: Vec<[f32; 4]>,
    /// Single scattering of table A (rgb, times the Rayleigh phase at lookup) and, with Mie in
    /// alpha, table B's first channel.
    #[serde(skip)]
    pub scattering: Vec<[f32; 4]>,
    /// Single scattering of table B (times phase B at lookup); empty with Mie in alpha.
    #[serde(skip)]
    pub single_mie: Vec<[f32; 4]>,
    /// Orders 2…N, phase included.
    #[serde(skip)]
    pub multiple: Vec<[f32; 4]>,
    /// The scattering density of orders 2…N (phase included, per km), which the aerial
    /// perspective marches; empty where the set has none (then the aerial perspective takes the
    /// higher orders from `multiple` at the stretch's two ends).
    #[serde(skip)]
    pub multiple_density: Vec<[f32; 4]>,
    /// Ground irradiance from the sky (μs, r), per unit solar irradiance.
    #[serde(skip)]
    pub irradiance: Vec<[f32; 4]>,
    /// Hillaire's Ψ_ms (μs, r), per unit solar irradiance.
    #[serde(skip)]
    pub transfer: Vec<[f32; 4]>,
    /// Ψ's size (μs, r), as the bake settings give it (its texels are empty where it was not
    /// baked).
    pub transfer_size: [u32; 2],
    /// How the transmittance table is stored. An f16 table's texels here are its halves
    /// widened to f32 (exact), so the CPU sampler reads the values the GPU reads.
    #[serde(default)]
    pub transmittance_precision: Precision,
    /// How the irradiance, scattering, single-Mie and multiple tables are stored (Ψ is f32).
    #[serde(default)]
    pub scattering_precision: Precision,
    /// The tables this set leaves out (their effect is off), each with the reason; their texel
    /// lists are empty and every lookup of them is zero (`bake::StoredTables`).
    #[serde(default)]
    pub omitted_tables: Vec<OmittedTable>,
}

/// Bilinear taps of coordinate u in a table of n texels, clamp to edge.
fn linear_taps(u: f64, n: u32) -> (usize, usize, f64) {
    let x = (u * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
    let first = (x.floor() as usize).min(n as usize - 1);
    (first, (first + 1).min(n as usize - 1), x - first as f64)
}

/// The smooth Hermite step from 0 at `low` to 1 at `high`, as WGSL's `smoothstep`.
fn smoothstep(low: f64, high: f64, x: f64) -> f64 {
    let t = ((x - low) / (high - low)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// `∫₀^dt exp(−β s) ds` (km) for extinction β per km, as `step_integral` in
/// shaders/common/atmosphere.wgsl: its series where β·dt is small.
pub(crate) fn step_integral(extinction: f64, dt: f64) -> f64 {
    let x = extinction * dt;
    if x < 1e-3 {
        dt * (1.0 - 0.5 * x + x * x / 6.0)
    } else {
        (1.0 - (-x).exp()) / extinction
    }
}

/// The air at one point as [`LutData::medium_at`] gives it, per km and per channel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AirSample {
    /// Extinction of every constituent.
    pub extinction: [f64; 4],
    /// Scattering of table A's constituents, each times its phase's ratio to Rayleigh's.
    pub scattering_a: [f64; 4],
    /// Scattering of table B's constituents, each times its phase's ratio to phase B.
    pub scattering_b: [f64; 4],
}

/// The part of a ray toward a surface point in the atmosphere ([`LutData::aerial_stretch`]): where
/// it starts (km from the centre), its radius and zenith cosine there, whether it meets the
/// ground, and its length (km).
struct AerialStretch {
    position: DVec3,
    r: f64,
    mu: f64,
    ground: bool,
    d: f64,
}

/// The aerial perspective's march as shaders/common/sky_from_tables.wgsl declares it: a step
/// every `AERIAL_MARCH_STEP_KM`, between `AERIAL_MARCH_MIN_STEPS` and `AERIAL_MARCH_MAX_STEPS`
/// steps (read from the shader, so the CPU twin cannot drift from it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AerialMarch {
    /// Kilometres a step.
    pub step_km: f64,
    /// The fewest steps.
    pub min_steps: u32,
    /// The most steps.
    pub max_steps: u32,
}

/// The aerial perspective's march ([`AerialMarch`]).
pub fn aerial_march() -> AerialMarch {
    static MARCH: std::sync::OnceLock<AerialMarch> = std::sync::OnceLock::new();
    *MARCH.get_or_init(|| {
        let file = "common/sky_from_tables.wgsl";
        let count = |name: &str| {
            crate::gpu::shader::u32_constant(file, name)
                .unwrap_or_else(|_| panic!("the embedded shaders declare {name}"))
        };
        AerialMarch {
            step_km: crate::gpu::shader::f32_constant(file, "AERIAL_MARCH_STEP_KM")
                .expect("the embedded shaders declare AERIAL_MARCH_STEP_KM")
                as f64,
            min_steps: count("AERIAL_MARCH_MIN_STEPS"),
            max_steps: count("AERIAL_MARCH_MAX_STEPS"),
        }
    })
}

/// Steps of the aerial perspective's march over a stretch of `length_km`, as
/// `aerial_march_steps` in shaders/common/sky_from_tables.wgsl.
pub fn aerial_march_steps(length_km: f64) -> u32 {
    let march = aerial_march();
    ((length_km / march.step_km).ceil() as u32).clamp(march.min_steps, march.max_steps)
}

/// The half-width, in view cosine, of the band about the horizon's μ inside which aerial
/// perspective blends the values at its two edges: `HORIZON_GUARD_MU` of
/// shaders/common/sky_from_tables.wgsl, read from the shader so that the two never differ.
pub fn horizon_guard_mu() -> f64 {
    static GUARD: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    *GUARD.get_or_init(|| {
        crate::gpu::shader::f32_constant("common/sky_from_tables.wgsl", "HORIZON_GUARD_MU")
            .expect("the embedded shaders declare HORIZON_GUARD_MU") as f64
    })
}

fn lerp(a: [f64; 4], b: [f64; 4], t: f64) -> [f64; 4] {
    std::array::from_fn(|i| a[i] + (b[i] - a[i]) * t)
}

fn widen(texel: [f32; 4]) -> [f64; 4] {
    texel.map(|value| value as f64)
}

impl LutData {
    /// The same set's metadata with no texels (what a manifest holds).
    pub fn without_texels(&self) -> LutData {
        LutData {
            mapping: self.mapping,
            channels: self.channels,
            wavelengths_nm: self.wavelengths_nm.clone(),
            solar_irradiance: self.solar_irradiance.clone(),
            phase_b: self.phase_b,
            mie_in_alpha: self.mie_in_alpha,
            scattering_a: self.scattering_a,
            scattering_b: self.scattering_b,
            transmittance: Vec::new(),
            scattering: Vec::new(),
            single_mie: Vec::new(),
            multiple: Vec::new(),
            multiple_density: Vec::new(),
            irradiance: Vec::new(),
            transfer: Vec::new(),
            transfer_size: self.transfer_size,
            transmittance_precision: self.transmittance_precision,
            scattering_precision: self.scattering_precision,
            omitted_tables: self.omitted_tables.clone(),
        }
    }

    /// Whether the set leaves `table` out.
    pub fn omits(&self, table: TableId) -> bool {
        self.omitted_tables
            .iter()
            .any(|omitted| omitted.table == table)
    }

    /// The tables as they would be stored at these precisions: every value of a table stored
    /// as f16 rounded to a half (what the bake's f16 copy holds, to one unit in the last place).
    pub fn stored_as(&self, transmittance: Precision, scattering: Precision) -> LutData {
        let mut stored = self.clone();
        if transmittance == Precision::F16 {
            stored.transmittance = half::round_table(&stored.transmittance);
        }
        if scattering == Precision::F16 {
            for table in [
                &mut stored.irradiance,
                &mut stored.scattering,
                &mut stored.single_mie,
                &mut stored.multiple,
                &mut stored.multiple_density,
            ] {
                *table = half::round_table(table);
            }
        }
        stored.transmittance_precision = transmittance;
        stored.scattering_precision = scattering;
        stored
    }

    /// Reads back the published tables of `baker`'s last bake of `atmosphere` (and Ψ when it
    /// was baked): the texels frames read, halves widened to f32 where a table is f16.
    pub fn read_back(
        context: &GpuContext,
        baker: &Baker,
        atmosphere: &Atmosphere,
    ) -> Result<LutData, GpuError> {
        Self::read(context, baker, atmosphere, true)
    }

    /// Reads back the bake's own f32 tables as they stand, before they are published: after
    /// each order of a bake in progress, the tables of that many orders (the bench measures
    /// every order of one bake so). The precision fields say f32.
    pub fn read_bake(
        context: &GpuContext,
        baker: &Baker,
        atmosphere: &Atmosphere,
    ) -> Result<LutData, GpuError> {
        Self::read(context, baker, atmosphere, false)
    }

    fn read(
        context: &GpuContext,
        baker: &Baker,
        atmosphere: &Atmosphere,
        published: bool,
    ) -> Result<LutData, GpuError> {
        let tables = baker.tables().ok_or(GpuError::NotBaked)?;
        let layout = baker.layout().ok_or(GpuError::NotBaked)?;
        let settings: &BakeSettings = &tables.settings;
        let (scattering_a, scattering_b) = table_scattering(atmosphere);
        let channels = atmosphere.channel_count().min(4);
        let omitted_tables = tables.stored.omitted();
        let omits = |table: TableId| omitted_tables.iter().any(|omitted| omitted.table == table);
        let read_table = |table: TableId| -> Result<Vec<[f32; 4]>, GpuError> {
            match tables.texture(table) {
                Some(texture) => readback::read_texture(context, texture),
                None => {
                    readback::read_buffer(context, tables.buffer(table).ok_or(GpuError::NotBaked)?)
                }
            }
        };
        // An omitted table is a placeholder on the device: nothing to read. Unpublished, each
        // final table is read from the bake's table it is published from.
        let read = |table: TableId| -> Result<Vec<[f32; 4]>, GpuError> {
            if omits(table) {
                return Ok(Vec::new());
            }
            if published {
                return read_table(table);
            }
            match table {
                TableId::Transmittance => read_table(TableId::BakeTransmittance),
                TableId::Irradiance => read_table(TableId::IrradianceSum),
                TableId::SingleMie => read_table(TableId::SingleB),
                TableId::Multiple => read_table(TableId::MultipleSum),
                TableId::MultipleDensity => read_table(TableId::DensitySum),
                TableId::Scattering => {
                    let mut scattering = read_table(TableId::SingleA)?;
                    if layout.mie_in_alpha == 1 {
                        for (texel, mie) in scattering.iter_mut().zip(read_table(TableId::SingleB)?)
                        {
                            texel[3] = mie[0];
                        }
                    }
                    Ok(scattering)
                }
                other => read_table(other),
            }
        };
        let (transmittance_precision, scattering_precision) = if published {
            (
                settings.transmittance_precision,
                settings.scattering_precision,
            )
        } else {
            (Precision::F32, Precision::F32)
        };
        Ok(LutData {
            mapping: Mapping {
                bottom_radius_km: km_from_m(atmosphere.bottom_radius_m),
                top_radius_km: km_from_m(atmosphere.top_radius_m),
                transmittance_size: settings.transmittance_size,
                irradiance_size: settings.irradiance_size,
                scattering_size: settings.scattering_size,
                mu_s_min: layout.mu_s_min as f64,
                mu_warp: layout.mu_warp as f64,
            },
            channels,
            wavelengths_nm: atmosphere.wavelengths_nm[..channels].to_vec(),
            solar_irradiance: atmosphere.solar_irradiance[..channels].to_vec(),
            phase_b: table_b_phase(atmosphere),
            mie_in_alpha: layout.mie_in_alpha == 1,
            scattering_a,
            scattering_b,
            transmittance: read(TableId::Transmittance)?,
            scattering: read(TableId::Scattering)?,
            single_mie: read(TableId::SingleMie)?,
            multiple: read(TableId::Multiple)?,
            multiple_density: read(TableId::MultipleDensity)?,
            irradiance: read(TableId::Irradiance)?,
            transfer: read(TableId::Transfer)?,
            transfer_size: settings.transfer_size,
            transmittance_precision,
            scattering_precision,
            omitted_tables,
        })
    }

    /// Bilinear lookup; zero in an omitted (empty) table.
    fn bilinear(table: &[[f32; 4]], size: [u32; 2], uv: [f64; 2]) -> [f64; 4] {
        if table.is_empty() {
            return [0.0; 4];
        }
        let (x0, x1, wx) = linear_taps(uv[0], size[0]);
        let (y0, y1, wy) = linear_taps(uv[1], size[1]);
        let width = size[0] as usize;
        let at = |x: usize, y: usize| widen(table[x + width * y]);
        lerp(
            lerp(at(x0, y0), at(x1, y0), wx),
            lerp(at(x0, y1), at(x1, y1), wx),
            wy,
        )
    }

    /// Optical depth (dimensionless) to the top of the atmosphere from radius `r_km` along
    /// zenith cosine `mu`: the transmittance table stores τ, not exp(−τ).
    pub fn optical_depth_to_top(&self, r_km: f64, mu: f64) -> [f64; 4] {
        Self::bilinear(
            &self.transmittance,
            self.mapping.transmittance_size,
            self.mapping.transmittance_uv(r_km, mu),
        )
    }

    /// Transmittance to the top of the atmosphere from radius `r_km` along zenith cosine `mu`.
    pub fn transmittance_to_top(&self, r_km: f64, mu: f64) -> [f64; 4] {
        self.optical_depth_to_top(r_km, mu)
            .map(|depth| (-depth).exp())
    }

    /// Transmittance between (r, μ) and the point at distance d (km) along the ray, as
    /// `transmittance_along` in the shaders: exp(−(τ₁ − τ₂)) of two depths to the top, at most 1.
    pub fn transmittance_along(
        &self,
        r: f64,
        mu: f64,
        d: f64,
        intersects_ground: bool,
    ) -> [f64; 4] {
        let r_d = self
            .mapping
            .clamp_radius((d * d + 2.0 * r * mu * d + r * r).max(0.0).sqrt());
        let mu_d = if r_d > 0.0 {
            ((r * mu + d) / r_d).clamp(-1.0, 1.0)
        } else {
            1.0
        };
        let (near, far) = if intersects_ground {
            (
                self.optical_depth_to_top(r_d, -mu_d),
                self.optical_depth_to_top(r, -mu),
            )
        } else {
            (
                self.optical_depth_to_top(r, mu),
                self.optical_depth_to_top(r_d, mu_d),
            )
        };
        std::array::from_fn(|i| (-(near[i] - far[i]).max(0.0)).exp())
    }

    /// Indirect ground irradiance per unit solar irradiance at (r, μs).
    pub fn irradiance(&self, r_km: f64, mu_s: f64) -> [f64; 4] {
        Self::bilinear(
            &self.irradiance,
            self.mapping.irradiance_size,
            self.mapping.irradiance_uv(r_km, mu_s),
        )
    }

    /// Hillaire's Ψ_ms at (r, μs), bilinear on the irradiance-style mapping of its own size.
    pub fn transfer(&self, r_km: f64, mu_s: f64) -> [f64; 4] {
        let mapping = Mapping {
            irradiance_size: self.transfer_size,
            ..self.mapping
        };
        Self::bilinear(
            &self.transfer,
            self.transfer_size,
            mapping.irradiance_uv(r_km, mu_s),
        )
    }

    fn scattering_slice(
        &self,
        table: &[[f32; 4]],
        nu_index: usize,
        mu_s: (usize, usize, f64),
        mu: (usize, usize, f64),
        r: (usize, usize, f64),
    ) -> [f64; 4] {
        let size = self.mapping.scattering_size;
        let mu_s_size = size[1] as usize;
        let width = size[0] as usize * mu_s_size;
        let height = size[2] as usize;
        let at = |x: usize, y: usize, z: usize| widen(table[x + width * (y + height * z)]);
        let (x0, x1) = (nu_index * mu_s_size + mu_s.0, nu_index * mu_s_size + mu_s.1);
        let near = lerp(
            lerp(at(x0, mu.0, r.0), at(x1, mu.0, r.0), mu_s.2),
            lerp(at(x0, mu.1, r.0), at(x1, mu.1, r.0), mu_s.2),
            mu.2,
        );
        let far = lerp(
            lerp(at(x0, mu.0, r.1), at(x1, mu.0, r.1), mu_s.2),
            lerp(at(x0, mu.1, r.1), at(x1, mu.1, r.1), mu_s.2),
            mu.2,
        );
        lerp(near, far, r.2)
    }

    /// A 4D table at (r, μ, μs, ν), as `sample_scattering` in the shaders; zero in an omitted
    /// (empty) table.
    pub fn sample_scattering(
        &self,
        table: &[[f32; 4]],
        coordinates: ScatteringCoordinates,
    ) -> [f64; 4] {
        if table.is_empty() {
            return [0.0; 4];
        }
        let ScatteringCoordinates {
            r,
            mu,
            mu_s,
            nu,
            intersects_ground,
        } = coordinates;
        let uvwz = self
            .mapping
            .scattering_uvwz(r, mu, mu_s, nu, intersects_ground);
        let size = self.mapping.scattering_size;
        let nu_coordinate = uvwz[0] * (size[0] - 1) as f64;
        let nu_index = (nu_coordinate.floor() as usize).min(size[0] as usize - 1);
        let nu_weight = nu_coordinate - nu_coordinate.floor();
        let taps = (
            linear_taps(uvwz[1], size[1]),
            linear_taps(uvwz[2], size[2]),
            linear_taps(uvwz[3], size[3]),
        );
        let first = self.scattering_slice(table, nu_index, taps.0, taps.1, taps.2);
        let second = self.scattering_slice(
            table,
            (nu_index + 1).min(size[0] as usize - 1),
            taps.0,
            taps.1,
            taps.2,
        );
        lerp(first, second, nu_weight)
    }

    /// Single Mie (table B) at a point: its own table, or extrapolated from the alpha channel
    /// (Bruneton 2017, GetExtrapolatedSingleMieScattering) when it was folded in.
    fn single_mie(&self, scattering: [f64; 4], coordinates: ScatteringCoordinates) -> [f64; 4] {
        if !self.mie_in_alpha {
            return self.sample_scattering(&self.single_mie, coordinates);
        }
        self.extrapolated_mie(scattering)
    }

    /// Table B's single scattering from table A's texel with table B's first channel in alpha
    /// (Bruneton 2017, GetExtrapolatedSingleMieScattering), as `extrapolated_mie` in the shaders.
    fn extrapolated_mie(&self, scattering: [f64; 4]) -> [f64; 4] {
        if scattering[0] <= 0.0 || self.scattering_b[0] <= 0.0 {
            return [0.0; 4];
        }
        std::array::from_fn(|channel| {
            if channel >= 3 || self.scattering_a[channel] <= 0.0 {
                return 0.0;
            }
            scattering[channel] * scattering[3] / scattering[0]
                * (self.scattering_a[0] / self.scattering_b[0])
                * (self.scattering_b[channel] / self.scattering_a[channel])
        })
    }

    /// Radiance from table A, table B and the multiple scattering at one (r, μ, μs, ν), in the
    /// atmosphere's irradiance unit per steradian: each table times its phase function at ν,
    /// times the solar irradiance (`radiance_from_tables` in the shaders).
    fn radiance_from_tables(
        &self,
        table_a: [f64; 4],
        mie: [f64; 4],
        multiple: [f64; 4],
        nu: f64,
    ) -> [f64; 4] {
        let rayleigh_phase = PhaseFunction::Rayleigh.evaluate(nu);
        let mie_phase = self.phase_b.evaluate(nu);
        std::array::from_fn(|channel| {
            if channel >= self.channels {
                return 0.0;
            }
            ((table_a[channel] * rayleigh_phase + mie[channel] * mie_phase + multiple[channel])
                * self.solar_irradiance[channel])
                .max(0.0)
        })
    }

    /// Where a view ray from `camera` (km) starts inside the atmosphere, as `enter_atmosphere`
    /// in the shaders: a camera below the ground moved onto it; one in space moved to where the
    /// ray enters. Returns the position, its radius, r·μ there and the distance moved along the
    /// ray (km), or None for a ray from space that misses the atmosphere.
    fn enter_atmosphere(&self, camera: DVec3, view: DVec3) -> Option<(DVec3, f64, f64, f64)> {
        let mapping = &self.mapping;
        let (mut camera, mut r) = (camera, camera.length());
        if r < mapping.bottom_radius_km {
            camera = if r > 0.0 {
                camera * (mapping.bottom_radius_km / r)
            } else {
                DVec3::Z * mapping.bottom_radius_km
            };
            r = mapping.bottom_radius_km;
        }
        let r_mu = camera.dot(view);
        if r <= mapping.top_radius_km {
            return Some((camera, r, r_mu, 0.0));
        }
        let discriminant = r_mu * r_mu - r * r + mapping.top_radius_km * mapping.top_radius_km;
        let distance = -r_mu - discriminant.max(0.0).sqrt();
        if discriminant < 0.0 || distance <= 0.0 {
            return None;
        }
        Some((
            camera + view * distance,
            mapping.top_radius_km,
            r_mu + distance,
            distance,
        ))
    }

    /// The part of the ray from `camera_m` (metres from the centre) along the unit `view` to the
    /// point `distance_m` away that lies in the atmosphere, as `aerial_stretch` in
    /// shaders/common/sky_from_tables.wgsl: None where there is none (no distance, or a ray from
    /// space that misses the atmosphere).
    fn aerial_stretch(
        &self,
        camera_m: DVec3,
        view: DVec3,
        distance_m: f64,
    ) -> Option<AerialStretch> {
        let d_total = km_from_m(distance_m);
        if !(d_total > 0.0) {
            return None;
        }
        let (position, r, r_mu, entry) = self.enter_atmosphere(km_from_m_vector(camera_m), view)?;
        let mu = (r_mu / r).clamp(-1.0, 1.0);
        let ground = self.mapping.ray_intersects_ground(r, mu);
        let d = (d_total - entry).clamp(
            0.0,
            self.mapping.distance_to_nearest_boundary(r, mu, ground),
        );
        Some(AerialStretch {
            position,
            r,
            mu,
            ground,
            d,
        })
    }

    /// In-scattering between (r, μ) and the point at distance d (km) along the ray, from the
    /// difference S(camera) − T·S(point) of the tables at both ends (Bruneton 2017,
    /// GetSkyRadianceToPoint), the Mie of a sun below the horizon faded out; as
    /// `inscatter_to_point` in the shaders. Radiance only.
    fn inscatter_to_point(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        d: f64,
        ground: bool,
    ) -> [f64; 4] {
        let transmittance = self.transmittance_along(r, mu, d, ground);
        let r_p = self
            .mapping
            .clamp_radius((d * d + 2.0 * r * mu * d + r * r).max(0.0).sqrt());
        let at = |r: f64, mu: f64, mu_s: f64| ScatteringCoordinates {
            r,
            mu: mu.clamp(-1.0, 1.0),
            mu_s: mu_s.clamp(-1.0, 1.0),
            nu,
            intersects_ground: ground,
        };
        let (camera, point) = (
            at(r, mu, mu_s),
            at(r_p, (r * mu + d) / r_p, (r * mu_s + d * nu) / r_p),
        );
        let between = |table: &[[f32; 4]], transmittance: [f64; 4]| {
            let (near, far) = (
                self.sample_scattering(table, camera),
                self.sample_scattering(table, point),
            );
            std::array::from_fn(|i| (near[i] - transmittance[i] * far[i]).max(0.0))
        };
        let (table_a, mut mie) = if self.mie_in_alpha {
            // Alpha holds table B's first channel: its transmittance is the first channel's.
            let [t0, t1, t2, _] = transmittance;
            let table_a = between(&self.scattering, [t0, t1, t2, t0]);
            (table_a, self.extrapolated_mie(table_a))
        } else {
            (
                between(&self.scattering, transmittance),
                between(&self.single_mie, transmittance),
            )
        };
        let fade = smoothstep(0.0, 0.01, mu_s);
        mie.iter_mut().for_each(|value| *value *= fade);
        let multiple = between(&self.multiple, transmittance);
        self.radiance_from_tables(table_a, mie, multiple, nu)
    }

    /// Aerial perspective from the tables by the frame's method (`aerial_perspective` in
    /// shaders/common/sky_from_tables.wgsl): the light scattered toward the camera (metres from
    /// the centre) by the air between it and the point `distance_m` along the unit `view`, no
    /// ground and no direct sun, in the atmosphere's irradiance unit per steradian, and the
    /// transmittance of that stretch. Marched where the set has the orders' density
    /// ([`LutData::radiance_to_point_marched`]; `atmosphere` is the set's, whose profiles give
    /// single scattering), else from the tables at the stretch's two ends
    /// ([`LutData::radiance_to_point_from_ends`]).
    pub fn radiance_to_point(
        &self,
        atmosphere: &Atmosphere,
        camera_m: DVec3,
        view: DVec3,
        sun: DVec3,
        distance_m: f64,
    ) -> ([f64; 4], [f64; 4]) {
        if self.multiple_density.is_empty() && !self.multiple.is_empty() {
            self.radiance_to_point_from_ends(camera_m, view, sun, distance_m)
        } else {
            self.radiance_to_point_marched(atmosphere, camera_m, view, sun, distance_m)
        }
    }

    /// The aerial perspective marched (`aerial_perspective_marched` in
    /// shaders/common/sky_from_tables.wgsl): midpoint samples over [`aerial_march_steps`]
    /// equal steps, at each constituent's single scattering
    /// with the sun's transmittance from the table plus the orders' scattering density, times
    /// the table's transmittance from the camera and the step's exact integral of its
    /// extinction. Returns the in-scattering and the stretch's transmittance, as
    /// [`LutData::radiance_to_point`].
    pub fn radiance_to_point_marched(
        &self,
        atmosphere: &Atmosphere,
        camera_m: DVec3,
        view: DVec3,
        sun: DVec3,
        distance_m: f64,
    ) -> ([f64; 4], [f64; 4]) {
        let Some(AerialStretch {
            position,
            r,
            mu,
            ground,
            d,
        }) = self.aerial_stretch(camera_m, view, distance_m)
        else {
            return ([0.0; 4], [1.0; 4]);
        };
        let mapping = &self.mapping;
        let nu = view.dot(sun).clamp(-1.0, 1.0);
        let steps = aerial_march_steps(d);
        let dt = d / steps as f64;
        let phases = [
            PhaseFunction::Rayleigh.evaluate(nu),
            self.phase_b.evaluate(nu),
        ];
        let mut radiance = [0.0; 4];
        for step in 0..steps {
            let t = (step as f64 + 0.5) * dt;
            let point = position + view * t;
            let r_t = mapping.clamp_radius(point.length());
            let mu_t = ((r * mu + t) / r_t).clamp(-1.0, 1.0);
            let mu_s_t = (point.dot(sun) / r_t).clamp(-1.0, 1.0);
            let altitude_m = crate::units::m_from_km(r_t - mapping.bottom_radius_km);
            let (to_sun, higher_orders) = self.march_sources(r_t, mu_t, mu_s_t, nu);
            let to_step = self.transmittance_along(r, mu, (t - 0.5 * dt).max(0.0), ground);
            let medium = self.medium_at(atmosphere, altitude_m, nu);
            for channel in 0..self.channels.min(4) {
                let phased = medium.scattering_a[channel] * phases[0]
                    + medium.scattering_b[channel] * phases[1];
                let source = phased * to_sun[channel] + higher_orders[channel];
                radiance[channel] +=
                    to_step[channel] * source * step_integral(medium.extinction[channel], dt);
            }
        }
        for (channel, value) in radiance.iter_mut().enumerate() {
            *value = (*value * self.solar_irradiance.get(channel).copied().unwrap_or(0.0)).max(0.0);
        }
        (radiance, self.transmittance_along(r, mu, d, ground))
    }

    /// What lights a sample of an aerial-perspective march at (r, μ, μs, ν), as the frame's
    /// marches take it: the sun's transmittance from the table (zero where the planet hides
    /// it) and the orders' scattering density J≥2 (table `multiple_density`).
    pub(crate) fn march_sources(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
    ) -> ([f64; 4], [f64; 4]) {
        let mapping = &self.mapping;
        let to_sun = if mapping.ray_intersects_ground(r, mu_s) {
            [0.0; 4]
        } else {
            self.transmittance_to_top(r, mu_s)
        };
        let higher_orders = self.sample_scattering(
            &self.multiple_density,
            ScatteringCoordinates {
                r,
                mu,
                mu_s,
                nu,
                intersects_ground: mapping.ray_intersects_ground(r, mu),
            },
        );
        (to_sun, higher_orders)
    }

    /// The set's air at `altitude_m` along a ray of scattering-angle cosine ν, per km and per
    /// channel (`medium_at` in shaders/common/sky_from_tables.wgsl, split by table as
    /// shaders/render_aerial_volume.wgsl splits it): the extinction, and the scattering of the
    /// constituents of table A and of table B, each times its phase's ratio to its table's
    /// (Rayleigh for A, [`LutData::phase_b`] for B), so that Σ scattering·P(ν) is
    /// `scattering_a`·P_Rayleigh(ν) + `scattering_b`·P_B(ν). `atmosphere` is the set's.
    pub fn medium_at(&self, atmosphere: &Atmosphere, altitude_m: f64, nu: f64) -> AirSample {
        // The set's channels in the atmosphere's (a spectral set's chunk starts further on).
        let first_channel = self
            .wavelengths_nm
            .first()
            .and_then(|first| atmosphere.wavelengths_nm.iter().position(|w| w == first))
            .unwrap_or(0);
        let coefficient = |values: &[f64], channel: usize| {
            values.get(first_channel + channel).copied().unwrap_or(0.0) * 1000.0
        };
        let table_phases = [
            PhaseFunction::Rayleigh.evaluate(nu),
            self.phase_b.evaluate(nu),
        ];
        let mut medium = AirSample::default();
        for constituent in &atmosphere.constituents {
            let density = constituent.profile.density_at(altitude_m);
            let table = crate::gpu::uniforms::scattering_table_of(constituent.phase) as usize;
            let ratio = constituent.phase.evaluate(nu) / table_phases[table].max(1e-30);
            for channel in 0..self.channels.min(4) {
                let scattering = coefficient(&constituent.scattering_per_m, channel) * density;
                medium.extinction[channel] +=
                    scattering + coefficient(&constituent.absorption_per_m, channel) * density;
                let phased = scattering * ratio;
                if table == 0 {
                    medium.scattering_a[channel] += phased;
                } else {
                    medium.scattering_b[channel] += phased;
                }
            }
        }
        medium
    }

    /// Aerial perspective from the tables at the stretch's two ends (`aerial_perspective_from_ends`
    /// in shaders/common/sky_from_tables.wgsl), as [`LutData::radiance_to_point`] returns it.
    /// Within [`horizon_guard_mu`] of the horizon's μ the values at the band's two edges are
    /// blended, as there.
    pub fn radiance_to_point_from_ends(
        &self,
        camera_m: DVec3,
        view: DVec3,
        sun: DVec3,
        distance_m: f64,
    ) -> ([f64; 4], [f64; 4]) {
        let Some(AerialStretch {
            position,
            r,
            mu,
            ground,
            d,
        }) = self.aerial_stretch(camera_m, view, distance_m)
        else {
            return ([0.0; 4], [1.0; 4]);
        };
        let mu_s = (position.dot(sun) / r).clamp(-1.0, 1.0);
        let nu = view.dot(sun).clamp(-1.0, 1.0);
        let bottom_ratio = self.mapping.bottom_radius_km / r;
        let mu_horizon = -(1.0 - bottom_ratio * bottom_ratio).max(0.0).sqrt();
        let guard = horizon_guard_mu();
        let radiance = if (mu - mu_horizon).abs() < guard {
            let above = ((mu - (mu_horizon - guard)) / (2.0 * guard)).clamp(0.0, 1.0);
            let upper = self.inscatter_to_point(r, mu_horizon + guard, mu_s, nu, d, false);
            let lower = self.inscatter_to_point(r, mu_horizon - guard, mu_s, nu, d, true);
            std::array::from_fn(|i| above * upper[i] + (1.0 - above) * lower[i])
        } else {
            self.inscatter_to_point(r, mu, mu_s, nu, d, ground)
        };
        (radiance, self.transmittance_along(r, mu, d, ground))
    }

    /// Sky radiance and transmittance from the tables (Bruneton 2017, GetSkyRadiance): camera in
    /// metres from the planet's centre (moved onto the ground when below it), unit view and sun
    /// directions. Radiance per channel in the atmosphere's irradiance unit per steradian, the
    /// direct sun excluded; transmittance from the camera to where the view ray leaves the
    /// atmosphere or meets the ground.
    pub fn sky_radiance(&self, camera_m: DVec3, view: DVec3, sun: DVec3) -> ([f64; 4], [f64; 4]) {
        let mapping = &self.mapping;
        // From space: moved to where the ray enters, or nothing seen.
        let Some((camera, r, r_mu, _)) = self.enter_atmosphere(km_from_m_vector(camera_m), view)
        else {
            return ([0.0; 4], [1.0; 4]);
        };
        let mu = (r_mu / r).clamp(-1.0, 1.0);
        let mu_s = (camera.dot(sun) / r).clamp(-1.0, 1.0);
        let nu = view.dot(sun).clamp(-1.0, 1.0);
        let intersects_ground = mapping.ray_intersects_ground(r, mu);
        let transmittance = if intersects_ground {
            self.transmittance_along(r, mu, mapping.distance_to_bottom(r, mu), true)
        } else {
            self.transmittance_to_top(r, mu)
        };
        let coordinates = ScatteringCoordinates {
            r,
            mu,
            mu_s,
            nu,
            intersects_ground,
        };
        let scattering = self.sample_scattering(&self.scattering, coordinates);
        let mie = self.single_mie(scattering, coordinates);
        let multiple = self.sample_scattering(&self.multiple, coordinates);
        (
            self.radiance_from_tables(scattering, mie, multiple, nu),
            transmittance,
        )
    }

    /// Every texel of every table is finite and non-negative.
    pub fn all_finite_and_non_negative(&self) -> Result<(), String> {
        for (name, table) in [
            ("transmittance", &self.transmittance),
            ("scattering", &self.scattering),
            ("single_mie", &self.single_mie),
            ("multiple", &self.multiple),
            ("irradiance", &self.irradiance),
            ("transfer", &self.transfer),
        ] {
            if let Some((index, texel)) = table
                .iter()
                .enumerate()
                .find(|(_, texel)| texel.iter().any(|value| !value.is_finite() || *value < 0.0))
            {
                return Err(format!("{name}[{index}] = {texel:?}"));
            }
        }
        Ok(())
    }
}
