//! The sky techniques the bench compares beside the Bruneton tables, run on the GPU by one
//! compute pass (`shaders/bench/sky_techniques.wgsl`): (a) one lookup of the 4D tables, (c) a
//! per-pixel march with the transmittance table, with or without Hillaire's Ψ for the orders
//! beyond the first, and (d) the seed's approach, nested samples and no tables. Each is run on
//! the bench's rays (to hold against the reference) and on every pixel of a 1920 × 1080 frame
//! of the scene's camera (to time it: sky only, the same harness for every technique, so the
//! frame times compare with each other and not with the renderer's whole frame). Technique (b),
//! Hillaire's sky-view table, is built per camera and sun (one per frame; for the rays, one per
//! camera altitude and sun zenith of the ray set) and then read once per pixel.
//!
//! The aerial perspective (the light between the camera and a point in the air or on a surface)
//! is measured apart ([`AerialTechnique`]), on the aerial rays of `rays::aerial_rays`: (a) the 4D
//! tables' GetSkyRadianceToPoint, as the light pass shades it; (b) Hillaire's aerial-perspective
//! volume, built per camera and sun (one per frame; for the rays, one per ray direction, the ray
//! through the volume's centre where four columns meet); (c) the march to the point with Ψ;
//! (e) the march to the point with the orders' density table, as the light pass shades it.

use super::BakeTimes;
use crate::bake::BakeSettings;
use crate::gpu::shader::TableFiltering;

/// Rays per row of the list mode's dispatch (WGSL `RAY_ROW`).
pub(super) const RAY_ROW: u32 = 256;
/// WGSL `TECHNIQUE_SKY_VIEW_BUILD` and `TECHNIQUE_SKY_VIEW`.
pub(super) const SKY_VIEW_BUILD: u32 = 4;
pub(super) const SKY_VIEW: u32 = 5;
/// WGSL `TECHNIQUE_TABLES_TO_POINT`, `TECHNIQUE_MARCH_TO_POINT`,
/// `TECHNIQUE_AERIAL_VOLUME_BUILD` and `TECHNIQUE_AERIAL_VOLUME`.
pub(super) const TABLES_TO_POINT: u32 = 6;
pub(super) const MARCH_TO_POINT: u32 = 7;
pub(super) const AERIAL_VOLUME_BUILD: u32 = 8;
pub(super) const AERIAL_VOLUME: u32 = 9;
/// WGSL `TECHNIQUE_DENSITY_MARCH_TO_POINT`.
pub(super) const DENSITY_MARCH_TO_POINT: u32 = 10;
/// At most this many aerial-perspective volumes are built in one dispatch for the rays (fewer
/// where they would not fit one storage binding); small, so that the quick set's eight volumes
/// already take two batches.
pub(super) const VOLUMES_PER_BATCH: u64 = 4;
/// How deep Hillaire's aerial-perspective volume reaches (km; his 32 km).
pub const AERIAL_DEPTH_KM: f32 = 32.0;

/// A way to compute the sky.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Technique {
    /// (a) Bruneton 2017's 4D in-scatter tables with N orders: one lookup per pixel, filtered
    /// by the sampler (what the light pass does where the adapter filters rgba32float).
    Tables,
    /// (a) again, its bilinear and trilinear filtering written out over `textureLoad`
    /// (`table_filtering_by_hand.wgsl`, the light pass's fallback): the sampler's lookup
    /// against the one the CPU sampler twins, in time and in error.
    TablesByHand,
    /// (c) A per-pixel march of `steps` samples with the transmittance table; single
    /// scattering, plus Hillaire 2020's σ_s Ψ_ms for the higher orders when `transfer`.
    March { steps: u32, transfer: bool },
    /// (b) Hillaire 2020's sky-view table of `size` (azimuth, zenith) texels, built for each
    /// camera and sun by the march of (c) with Ψ in `steps` samples, then one bilinear lookup
    /// per pixel.
    SkyView { size: [u32; 2], steps: u32 },
    /// (d) Nested samples, no tables (O'Neil 2005, the seed's approach): `view_steps` along the
    /// view ray, `light_steps` toward the sun at each; single scattering only.
    Nested { view_steps: u32, light_steps: u32 },
}

impl Technique {
    /// Whether it reads Hillaire's Ψ (which a bake makes only when asked:
    /// `BakeSettings::multiple_scattering_transfer`).
    pub fn reads_transfer(&self) -> bool {
        matches!(
            self,
            Technique::March { transfer: true, .. } | Technique::SkyView { .. }
        )
    }

    /// How the pass filters the tables for this technique.
    pub(super) fn filtering(&self) -> TableFiltering {
        match self {
            Technique::TablesByHand => TableFiltering::ByHand,
            _ => TableFiltering::Sampler,
        }
    }

    /// WGSL `TECHNIQUE_*`.
    pub(super) fn code(&self) -> u32 {
        match self {
            Technique::Tables | Technique::TablesByHand => 0,
            Technique::March { transfer: true, .. } => 1,
            Technique::March {
                transfer: false, ..
            } => 2,
            Technique::Nested { .. } => 3,
            Technique::SkyView { .. } => SKY_VIEW,
        }
    }

    /// The `technique` column of `results.csv`.
    pub fn id(&self) -> &'static str {
        match self {
            Technique::Tables => "bruneton-4d",
            Technique::TablesByHand => "bruneton-4d-by-hand",
            Technique::March { transfer: true, .. } => "march-transfer",
            Technique::March {
                transfer: false, ..
            } => "march-single",
            Technique::Nested { .. } => "nested-samples",
            Technique::SkyView { .. } => "sky-view",
        }
    }

    /// The letter for the technique.
    pub fn letter(&self) -> char {
        match self {
            Technique::Tables | Technique::TablesByHand => 'a',
            Technique::SkyView { .. } => 'b',
            Technique::March { .. } => 'c',
            Technique::Nested { .. } => 'd',
        }
    }

    pub fn name(&self) -> String {
        match self {
            Technique::Tables => "(a) 4D tables, one lookup".to_string(),
            Technique::TablesByHand => "(a) 4D tables, filtered by hand".to_string(),
            Technique::March {
                steps,
                transfer: true,
            } => format!("(c) march, {steps} steps, Ψ"),
            Technique::March {
                steps,
                transfer: false,
            } => format!("(c) march, {steps} steps, single only"),
            Technique::Nested {
                view_steps,
                light_steps,
            } => format!("(d) nested, {view_steps} × {light_steps} samples"),
            Technique::SkyView { size, steps } => {
                format!("(b) sky-view {} × {}, {steps} steps, Ψ", size[0], size[1])
            }
        }
    }

    /// Samples along the view ray and toward the sun (0 where the technique has none).
    pub fn steps(&self) -> (u32, u32) {
        match self {
            Technique::Tables | Technique::TablesByHand => (0, 0),
            Technique::March { steps, .. } | Technique::SkyView { steps, .. } => (*steps, 0),
            Technique::Nested {
                view_steps,
                light_steps,
            } => (*view_steps, *light_steps),
        }
    }

    /// The tables the technique reads per frame.
    pub fn tables(&self) -> &'static str {
        match self {
            Technique::Tables | Technique::TablesByHand => {
                "transmittance, scattering A and B, multiple"
            }
            Technique::March { transfer: true, .. } => "transmittance, Ψ",
            Technique::SkyView { .. } => "transmittance, Ψ; a sky-view table per frame",
            Technique::March {
                transfer: false, ..
            } => "transmittance",
            Technique::Nested { .. } => "none",
        }
    }

    /// Bytes of those tables (f32).
    pub fn table_bytes(&self, settings: &BakeSettings) -> u64 {
        let texel = 16u64;
        let transmittance =
            (settings.transmittance_size[0] * settings.transmittance_size[1]) as u64 * texel;
        let transfer = (settings.transfer_size[0] * settings.transfer_size[1]) as u64 * texel;
        match self {
            Technique::Tables | Technique::TablesByHand => {
                transmittance + 3 * settings.scattering_texels() * texel
            }
            Technique::March { transfer: true, .. } => transmittance + transfer,
            Technique::SkyView { size, .. } => {
                transmittance + transfer + (size[0] * size[1]) as u64 * texel
            }
            Technique::March {
                transfer: false, ..
            } => transmittance,
            Technique::Nested { .. } => 0,
        }
    }

    /// The bake time of those tables, from the passes of a whole bake (the transmittance and Ψ
    /// passes read nothing else); the sky-view table is per frame, in the frame time.
    pub fn bake_ms(&self, bake: &BakeTimes) -> f64 {
        match self {
            Technique::Tables | Technique::TablesByHand => {
                bake.transmittance + bake.single_scattering + bake.multiple_scattering
            }
            Technique::March { transfer: true, .. } | Technique::SkyView { .. } => {
                bake.transmittance + bake.transfer
            }
            Technique::March {
                transfer: false, ..
            } => bake.transmittance,
            Technique::Nested { .. } => 0.0,
        }
    }
}

/// The techniques of a standard sweep.
pub fn standard_techniques(quick: bool) -> Vec<Technique> {
    let mut techniques = vec![Technique::Tables, Technique::TablesByHand];
    let steps: &[u32] = if quick {
        &[8, 32]
    } else {
        &[8, 16, 32, 64, 128]
    };
    techniques.extend(steps.iter().map(|&steps| Technique::March {
        steps,
        transfer: true,
    }));
    techniques.push(Technique::March {
        steps: 32,
        transfer: false,
    });
    let sky_views: &[([u32; 2], u32)] = if quick {
        &[([192, 108], 32)]
    } else {
        &[
            ([96, 54], 32),
            ([192, 108], 32),
            ([192, 108], 64),
            ([384, 216], 64),
        ]
    };
    techniques.extend(
        sky_views
            .iter()
            .map(|&(size, steps)| Technique::SkyView { size, steps }),
    );
    let nested: &[(u32, u32)] = if quick {
        &[(8, 8)]
    } else {
        &[(4, 4), (8, 8), (16, 16)]
    };
    techniques.extend(
        nested
            .iter()
            .map(|&(view_steps, light_steps)| Technique::Nested {
                view_steps,
                light_steps,
            }),
    );
    techniques
}

/// A way to compute the aerial perspective: the in-scattering and transmittance between the
/// camera and a point at a given distance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AerialTechnique {
    /// (a) The 4D tables, Bruneton 2017's GetSkyRadianceToPoint: two lookups of each table and
    /// the transmittance table, as the light pass does it.
    Tables,
    /// (b) Hillaire 2020's aerial-perspective volume of `size` froxels (across, down, depth
    /// slices out to [`AERIAL_DEPTH_KM`]), built per camera and sun by the march of (c) with
    /// `steps_per_slice` steps a slice; one trilinear lookup per pixel.
    Volume {
        size: [u32; 3],
        steps_per_slice: u32,
    },
    /// (c) A march of `steps` steps from the camera to the point with the transmittance table
    /// and Ψ.
    March { steps: u32 },
    /// (e) The march of `steps` steps (0: the light pass's own count for the stretch,
    /// `aerial_march_steps` in shaders/common/sky_from_tables.wgsl) from the camera to the point
    /// with the transmittance table, each constituent's single scattering and the orders'
    /// scattering density table for the higher orders, as the light pass shades it.
    DensityMarch { steps: u32 },
}

impl AerialTechnique {
    pub(super) fn code(&self) -> u32 {
        match self {
            AerialTechnique::Tables => TABLES_TO_POINT,
            AerialTechnique::Volume { .. } => AERIAL_VOLUME,
            AerialTechnique::March { .. } => MARCH_TO_POINT,
            AerialTechnique::DensityMarch { .. } => DENSITY_MARCH_TO_POINT,
        }
    }

    /// The `technique` column of `aerial.csv`.
    pub fn id(&self) -> &'static str {
        match self {
            AerialTechnique::Tables => "bruneton-4d-to-point",
            AerialTechnique::Volume { .. } => "aerial-volume",
            AerialTechnique::March { .. } => "march-to-point",
            AerialTechnique::DensityMarch { .. } => "density-march-to-point",
        }
    }

    pub fn name(&self) -> String {
        match self {
            AerialTechnique::Tables => "(a) 4D tables to the point".to_string(),
            AerialTechnique::Volume {
                size,
                steps_per_slice,
            } => format!(
                "(b) volume {} × {} × {}, {steps_per_slice} steps a slice, Ψ",
                size[0], size[1], size[2]
            ),
            AerialTechnique::March { steps } => format!("(c) march to the point, {steps} steps, Ψ"),
            AerialTechnique::DensityMarch { steps: 0 } => {
                "(e) march to the point, the light pass's steps, orders' density".to_string()
            }
            AerialTechnique::DensityMarch { steps } => {
                format!("(e) march to the point, {steps} steps, orders' density")
            }
        }
    }

    /// Steps of the march (per slice for the volume).
    pub(super) fn steps(&self) -> u32 {
        match self {
            AerialTechnique::Tables => 0,
            AerialTechnique::Volume {
                steps_per_slice, ..
            } => *steps_per_slice,
            AerialTechnique::March { steps } | AerialTechnique::DensityMarch { steps } => *steps,
        }
    }

    fn volume_size(&self) -> [u32; 3] {
        match self {
            AerialTechnique::Volume { size, .. } => *size,
            _ => [0; 3],
        }
    }

    /// The sky technique whose tables this one reads (and whose bake time it shares).
    pub fn reads_as(&self) -> Technique {
        match self {
            AerialTechnique::Tables => Technique::Tables,
            AerialTechnique::Volume {
                steps_per_slice, ..
            } => Technique::March {
                steps: *steps_per_slice,
                transfer: true,
            },
            AerialTechnique::March { steps } => Technique::March {
                steps: *steps,
                transfer: true,
            },
            AerialTechnique::DensityMarch { .. } => Technique::Tables,
        }
    }

    /// Bytes of the tables read per frame (f32): those of [`Self::reads_as`], the volume's two
    /// texels a froxel, and the orders' density table of (e).
    pub fn table_bytes(&self, settings: &BakeSettings) -> u64 {
        let [x, y, z] = self.volume_size();
        let density = match self {
            AerialTechnique::DensityMarch { .. } => 16 * settings.scattering_texels(),
            _ => 0,
        };
        self.reads_as().table_bytes(settings) + 2 * 16 * (x * y * z) as u64 + density
    }
}

/// The aerial-perspective techniques of a standard sweep.
pub fn standard_aerial_techniques(quick: bool) -> Vec<AerialTechnique> {
    let mut techniques = vec![AerialTechnique::Tables];
    let volumes: &[([u32; 3], u32)] = if quick {
        &[([32, 32, 32], 1)]
    } else {
        &[([16, 16, 16], 2), ([32, 32, 32], 1), ([32, 32, 32], 4)]
    };
    techniques.extend(
        volumes
            .iter()
            .map(|&(size, steps_per_slice)| AerialTechnique::Volume {
                size,
                steps_per_slice,
            }),
    );
    let marches: &[u32] = if quick { &[32] } else { &[8, 32, 128] };
    techniques.extend(
        marches
            .iter()
            .map(|&steps| AerialTechnique::March { steps }),
    );
    let density_marches: &[u32] = if quick { &[0] } else { &[0, 4, 8, 32] };
    techniques.extend(
        density_marches
            .iter()
            .map(|&steps| AerialTechnique::DensityMarch { steps }),
    );
    techniques
}
