//! The plan: from a scene to the exact list of GPU textures and buffers (the bake's tables,
//! terrain and frame buffers, each with its size, format and bytes), bake passes and frame
//! passes the engine runs for it, each with the reason it is there. `skylut explain` prints it.
//! Its bake part is the bake's own inventory (`bake::tables::inventory`), which the baker
//! allocates from, and the passes of the bake's own schedule for a first bake
//! (`bake::first_bake_steps`, which `Baker::prepare` records); the renderer follows its frame
//! part (`Renderer::pipelines_created` is held against it in `tests/suite/plan.rs`).
//!
//! What follows the scene today: orders = 1 runs no multiple-scattering pass and allocates
//! none of their tables; no terrain means no terrain passes, no heightmap and no normal map;
//! shadows alone add the shadow pass; light shafts (with terrain) add the shadow map and its
//! pass; the shading pass is compiled per set of effects (WGSL overrides for the sky, the sun's
//! disc, limb darkening, aerial perspective, the grid and light shafts), so an effect that is
//! off has no instructions in it; a table stored as f16 is published as an rgba16float
//! texture; a table whose effect is off (single Mie without a Mie-like scatterer or with Mie in
//! alpha, multiple scattering and ground irradiance without orders, the orders' density without
//! aerial perspective marched) is a one-texel placeholder, left out of the exported set
//! (`bake::StoredTables`); Hillaire's Ψ is baked only when the scene asks for it
//! (`bake.multiple_scattering_transfer`).

use crate::bake::tables::{self, TableRole};
use crate::bake::BakeSettings;
use crate::scene::Scene;
use crate::terrain::HEIGHTMAP_SIZE;
use serde::Serialize;

/// Bytes of an rgba32float texel.
const TEXEL_BYTES: u64 = 16;

/// What a buffer of the plan is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// A final table: frames sample it, hosts bind it, sets export it.
    Table,
    /// Written and read by the bake's passes only.
    Bake,
    /// One texel bound where a pass expects a table the scene does not need: its lookups are
    /// zero, and the set leaves it out.
    Placeholder,
    /// The terrain's heightmap and surface.
    Terrain,
    /// The frame's own buffers (radiance, pixels).
    Frame,
    /// The cloud layer's noise volume.
    Clouds,
}

impl Role {
    /// The role's name in `skylut explain`.
    pub fn name(&self) -> &'static str {
        match self {
            Role::Table => "table",
            Role::Bake => "bake",
            Role::Placeholder => "placeholder",
            Role::Terrain => "terrain",
            Role::Frame => "frame",
            Role::Clouds => "clouds",
        }
    }

    /// The bake's textures and buffers (the rest are the terrain's and the frame's).
    pub fn is_bake(&self) -> bool {
        matches!(self, Role::Table | Role::Bake | Role::Placeholder)
    }
}

/// One texture or buffer of the plan.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BufferPlan {
    /// The texture's or buffer's name.
    pub name: String,
    /// Texels along each axis (fastest first).
    pub size: Vec<u32>,
    /// Its texel format (`rgba32float`, …).
    pub format: String,
    /// Device memory, bytes.
    pub bytes: u64,
    /// What it is for.
    pub role: Role,
    /// Why the scene needs it.
    pub reason: String,
}

/// One pass of the plan, named as the engine's timings name it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PassPlan {
    /// The pass's name.
    pub name: String,
    /// Why it runs.
    pub reason: String,
}

/// What the engine builds, bakes and draws for a scene, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plan {
    /// The bake's buffers (final tables and scratch), then terrain and frame buffers.
    pub tables: Vec<BufferPlan>,
    /// The bake's passes, in order.
    pub bake_passes: Vec<PassPlan>,
    /// A frame's passes, in order.
    pub render_passes: Vec<PassPlan>,
    /// What the frame shades: the effects compiled into its variant of the shading pass, the
    /// terrain and shadows (separate passes), and the planet's surface, always lit where a view
    /// ray meets it (below the horizon without terrain).
    pub shaded_effects: Vec<String>,
    /// Which rule the scattering passes integrate their view rays by, and why.
    pub quadrature: String,
    /// Where the atmosphere lies beyond what the table sizes can represent, with how far and
    /// what would do (`bake::limits`; empty for the presets at the default sizes).
    pub table_limits: Vec<crate::bake::limits::TableLimit>,
    /// How the fog is drawn and why (`fog::plan`); None without fog.
    pub fog: Option<String>,
}

fn buffer(
    name: &str,
    size: &[u32],
    bytes_per_texel: u64,
    format: &str,
    role: Role,
    reason: impl Into<String>,
) -> BufferPlan {
    let texels: u64 = size.iter().map(|&n| n as u64).product();
    BufferPlan {
        name: name.to_string(),
        size: size.to_vec(),
        format: format.to_string(),
        bytes: texels * bytes_per_texel,
        role,
        reason: reason.into(),
    }
}

fn pass(name: &str, reason: impl Into<String>) -> PassPlan {
    PassPlan {
        name: name.to_string(),
        reason: reason.into(),
    }
}

impl Plan {
    /// The plan of `scene` with its own `[bake]` settings.
    pub fn for_scene(scene: &Scene) -> Plan {
        Plan::new(scene, &BakeSettings::from_scene(scene))
    }

    /// The plan of `scene` baked with `settings`.
    pub fn new(scene: &Scene, settings: &BakeSettings) -> Plan {
        let atmosphere = &scene.atmosphere;
        let effects = &scene.effects;
        let rgba = "rgba32float";
        // The bake's part is its inventory, which the baker allocates from.
        let mut tables: Vec<BufferPlan> = tables::inventory(atmosphere, settings)
            .into_iter()
            .map(|spec| BufferPlan {
                name: spec.id.name().to_string(),
                bytes: spec.bytes(),
                format: format!("{:?}", spec.format).to_lowercase()
                    + if spec.storage == tables::TableStorage::Buffer {
                        " buffer"
                    } else {
                        ""
                    },
                role: match spec.role {
                    TableRole::Published => Role::Table,
                    TableRole::Bake => Role::Bake,
                    TableRole::Placeholder => Role::Placeholder,
                },
                size: spec.size,
                reason: spec.reason,
            })
            .collect();
        // A ground-bound camera's 4D tables keep fewer r slices (BakeSettings::from_scene).
        let all_r_slices = scene.bake.scattering_size[3];
        if settings.scattering_size[3] < all_r_slices {
            for table in tables
                .iter_mut()
                .filter(|table| table.size.len() == 4 && table.size[3] > 1)
            {
                table.reason = format!("{}; {} of {} r slices: the camera stays within {} m of the surface (camera.ground_bound)", table.reason, settings.scattering_size[3], all_r_slices, crate::scene::GROUND_BOUND_MAX_ALTITUDE_M);
            }
        }
        let bake_passes = crate::bake::planned_passes(atmosphere, settings)
            .into_iter()
            .map(|(name, reason)| pass(name, reason))
            .collect();

        let mut render_passes = Vec::new();
        if effects.terrain {
            let heightmap = [HEIGHTMAP_SIZE, HEIGHTMAP_SIZE];
            tables.push(buffer(
                "terrain_heights",
                &heightmap,
                4,
                "r32float",
                Role::Terrain,
                "the heightmap, generated once per terrain change",
            ));
            tables.push(buffer(
                "terrain_surface",
                &heightmap,
                TEXEL_BYTES,
                rgba,
                Role::Terrain,
                "normals and material of the heightmap",
            ));
            render_passes.push(pass(
                "terrain_heightmap",
                "terrain is on (once per terrain change, not per frame)",
            ));
            render_passes.push(pass(
                "terrain_normals",
                "terrain is on (once per terrain change, not per frame)",
            ));
        }
        let clouds = &scene.clouds;
        if clouds.on() {
            let side = clouds.noise_resolution;
            tables.push(buffer(
                "cloud_noise",
                &[side, side, side],
                4,
                "rgba8unorm",
                Role::Clouds,
                "clouds are on (coverage > 0): the Perlin–Worley shape and Worley detail noise the layer is cut from, made once per resolution",
            ));
            let weather = crate::clouds::noise::WEATHER_MAP_SIZE;
            tables.push(buffer(
                "cloud_weather",
                &[weather, weather],
                4,
                "rgba8unorm",
                Role::Clouds,
                "clouds are on: the weather map that gathers the layer into fields of cloud and clear sky, made with the noise",
            ));
            render_passes.push(pass(
                "cloud_noise",
                "clouds are on (once per noise resolution, not per frame)",
            ));
            render_passes.push(pass(
                "cloud_weather",
                "clouds are on (once, with the noise volume)",
            ));
        }
        let pixels = [scene.render.width, scene.render.height];
        tables.push(buffer(
            "frame_hdr",
            &pixels,
            TEXEL_BYTES,
            rgba,
            Role::Frame,
            "linear radiance per pixel",
        ));
        tables.push(buffer(
            "frame_hits",
            &pixels,
            TEXEL_BYTES,
            rgba,
            Role::Frame,
            "where each view ray meets the terrain or the planet",
        ));
        tables.push(buffer(
            "frame_ldr",
            &pixels,
            4,
            "rgba8unorm",
            Role::Frame,
            "the tone-mapped frame",
        ));
        if clouds.on() {
            tables.push(buffer(
                "frame_clouds",
                &pixels,
                TEXEL_BYTES,
                rgba,
                Role::Frame,
                "clouds are on: the light the layer sends toward the camera per pixel, put over the frame by the shading pass",
            ));
            tables.push(buffer(
                "frame_cloud_transmittance",
                &pixels,
                8,
                "rg32float",
                Role::Frame,
                "clouds are on: the transmittance through the layer and the mean distance of its scattering per pixel",
            ));
        }
        let light_shafts = effects.terrain && effects.light_shafts;
        if light_shafts {
            let map = [crate::render::SHAFT_MAP_SIZE, crate::render::SHAFT_MAP_SIZE];
            tables.push(buffer("sun_shadow_heights", &map, 4, "r32float", Role::Frame, "light shafts are on: the altitude below which the terrain hides the sun, over the terrain's extent (made again when the sun, the terrain or the atmosphere changes)"));
        }
        let aerial_volume = effects.aerial_perspective
            && scene.render.aerial_perspective == crate::scene::AerialPerspectiveMethod::Volume;
        if aerial_volume {
            let [distances, zeniths, azimuths] = crate::lut::aerial_volume::size();
            for (name, what) in [
                (
                    "aerial_volume_single_a",
                    "single scattering of table A's constituents",
                ),
                (
                    "aerial_volume_single_b",
                    "single scattering of table B's constituents",
                ),
                (
                    "aerial_volume_multiple",
                    "the higher orders, from the orders' density",
                ),
            ] {
                tables.push(buffer(
                    name,
                    &[distances, zeniths, azimuths],
                    TEXEL_BYTES,
                    rgba,
                    Role::Frame,
                    format!("aerial perspective from the volume: {what} toward the camera, by distance, view zenith and azimuth from the sun"),
                ));
            }
        }
        render_passes.push(pass(
            "render_march",
            if effects.terrain {
                "where each view ray meets the terrain (ray march of the heightmap) or the planet"
            } else {
                "where each view ray meets the planet (no terrain)"
            },
        ));
        if effects.terrain && effects.shadows {
            render_passes.push(pass(
                "render_shadow",
                "shadows are on: the sun ray from each terrain point is marched",
            ));
        }
        if light_shafts {
            render_passes.push(pass("render_shaft_map", "light shafts are on: the terrain's shadow as a height field, marched toward the sun from each of its texels (only in frames whose sun, terrain or atmosphere changed)"));
        }
        if aerial_volume {
            let [distances, zeniths, azimuths] = crate::lut::aerial_volume::size();
            render_passes.push(pass(
                "render_aerial_volume",
                format!(
                    "aerial perspective from the volume: {zeniths} × {azimuths} view rays from the camera marched once to {distances} distances (only in frames whose camera altitude, sun or atmosphere changed; a camera in space marches each pixel instead)"
                ),
            ));
        }
        if clouds.on() {
            render_passes.push(pass(
                "render_clouds",
                format!(
                    "clouds are on ({:?}, coverage {}): {}, {} samples a view ray through the layer, {} toward the sun from each, {} multiple-scattering octave(s){}",
                    clouds.kind,
                    clouds.coverage,
                    if clouds.march_scale > 1 {
                        format!("one ray per {0} × {0} pixels, put over each by distance", clouds.march_scale)
                    } else {
                        "one ray per pixel".to_string()
                    },
                    clouds.march_steps,
                    clouds.light_steps,
                    clouds.octaves,
                    if clouds.ambient { ", the sky's light from the irradiance table" } else { ", no sky light" }
                )
                .to_lowercase(),
            ));
        }
        let fog_in_light_pass = matches!(&scene.fog_plan, Some(plan) if plan.method == crate::scene::FogMethod::LightPass);
        let mut shaded_effects = Vec::new();
        for (on, name) in [
            (effects.sky, "sky"),
            (effects.sun_disc, "sun"),
            (effects.sun_disc && effects.limb_darkening, "limb_darkening"),
            (true, "planet_surface"),
            (effects.terrain, "terrain"),
            (effects.aerial_perspective, "aerial_perspective"),
            (effects.terrain && effects.shadows, "shadows"),
            (light_shafts, "light_shafts"),
            (clouds.on(), "clouds"),
            (fog_in_light_pass, "fog"),
        ] {
            if on {
                shaded_effects.push(name.to_string());
            }
        }
        render_passes.push(pass(
            "render_shade",
            format!(
                "shading, the variant compiled with: {} (every other effect compiled out)",
                shaded_effects.join(", ")
            ),
        ));
        render_passes.push(pass(
            "tonemap",
            format!("{:?} tone mapping to 8 bits", scene.render.tonemap).to_lowercase(),
        ));
        Plan {
            tables,
            bake_passes,
            render_passes,
            shaded_effects,
            quadrature: crate::bake::limits::quadrature(atmosphere, settings),
            table_limits: crate::bake::limits::table_limits(atmosphere, settings),
            fog: scene.fog_plan.as_ref().map(|plan| {
                format!(
                    "{}: {}",
                    match plan.method {
                        crate::scene::FogMethod::Tables => "in the tables",
                        _ => "in the light pass",
                    },
                    plan.reason
                )
            }),
        }
    }

    /// Bytes of the bake's buffers (final tables, scratch and placeholders).
    pub fn bake_bytes(&self) -> u64 {
        self.tables
            .iter()
            .filter(|table| table.role.is_bake())
            .map(|table| table.bytes)
            .sum()
    }

    /// Bytes of every buffer of the plan.
    pub fn total_bytes(&self) -> u64 {
        self.tables.iter().map(|table| table.bytes).sum()
    }

    /// The plan as text, one line per buffer and pass.
    pub fn describe(&self) -> String {
        use crate::units::mebibytes;
        let mut text = format!(
            "# plan: {} buffers, {:.1} MiB ({:.1} MiB for the bake)\n",
            self.tables.len(),
            mebibytes(self.total_bytes()),
            mebibytes(self.bake_bytes())
        );
        for table in &self.tables {
            let size = table
                .size
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(" × ");
            text.push_str(&format!(
                "#   {:<11} {:<25} {:<18} {:<18} {:>9.2} MiB  {}\n",
                table.role.name(),
                table.name,
                size,
                table.format,
                mebibytes(table.bytes),
                table.reason
            ));
        }
        text.push_str("# bake passes:\n");
        for pass in &self.bake_passes {
            text.push_str(&format!("#   {:<30} {}\n", pass.name, pass.reason));
        }
        text.push_str(&format!("# view rays: {}\n", self.quadrature));
        text.push_str("# frame passes:\n");
        for pass in &self.render_passes {
            text.push_str(&format!("#   {:<30} {}\n", pass.name, pass.reason));
        }
        if let Some(fog) = &self.fog {
            text.push_str(&format!("# fog {fog}\n"));
        }
        text.push_str(&self.describe_limits());
        text
    }

    /// The table limits the scene passes as lines ("# the tables cannot answer: …"), or one
    /// line saying there are none.
    pub fn describe_limits(&self) -> String {
        if self.table_limits.is_empty() {
            return "# table limits: none passed (f32 radii, upper-sky rows, optical depth between r slices)\n".to_string();
        }
        self.table_limits
            .iter()
            .map(|limit| {
                format!(
                    "# the tables cannot answer ({}): {}; try {}\n",
                    limit.estimate, limit.message, limit.suggestion
                )
            })
            .collect()
    }
}

/// The ladder of effects that `skylut bench --effects` measures and `tests/suite/plan.rs` checks,
/// each step adding one effect to the one before: a sky of single Rayleigh scattering, then Mie,
/// ozone, multiple scattering, terrain, aerial perspective, shadows, light shafts, a cloud
/// layer (`[clouds]` of `base` at coverage 0.5; the steps before it have none) and a valley fog
/// in the light pass (visibility 400 m, dense to 900 m, 80 m scale height, as
/// tests/scenes/valley-fog.toml; `[fog]` of `base` otherwise). Built from
/// `base` (its atmosphere preset, tables, camera and frame) by setting `[effects]`; an error if
/// `base` cannot take them (a constituent an effect needs is missing).
pub fn effects_ladder(
    base: &Scene,
) -> Result<Vec<(&'static str, Scene)>, crate::error::FieldError> {
    let names = [
        "sky, single Rayleigh",
        "+ Mie",
        "+ ozone",
        "+ multiple scattering",
        "+ terrain",
        "+ aerial perspective",
        "+ shadows",
        "+ light shafts",
        "+ clouds",
        "+ fog",
    ];
    names
        .iter()
        .enumerate()
        .map(|(step, name)| {
            // Step k turns on the first k + 1 effects of the ladder.
            let on = |effect: usize| step >= effect;
            let mut file = base.to_file();
            file.effects = crate::scene::Effects {
                rayleigh: true,
                mie: on(1),
                ozone: on(2),
                multiple_scattering: on(3),
                terrain: on(4),
                aerial_perspective: on(5),
                shadows: on(6),
                light_shafts: on(7),
                ..base.effects.clone()
            };
            file.clouds.coverage = if on(8) { 0.5 } else { 0.0 };
            file.fog = if on(9) {
                crate::scene::Fog {
                    visibility_m: 400.0,
                    base_m: 900.0,
                    height_m: 80.0,
                    method: crate::scene::FogMethod::LightPass,
                    ..base.fog.clone()
                }
            } else {
                crate::scene::Fog::default()
            };
            Scene::resolve(file).map(|scene| (*name, scene))
        })
        .collect()
}
