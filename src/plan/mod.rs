//! The plan: from a scene to the exact list of GPU buffers (tables, scratch tables, terrain and
//! frame buffers, each with its size, format and bytes), bake passes and frame passes the
//! engine runs for it, each with the reason it is there. `skylut explain` prints it; the baker
//! and the renderer follow it (`Baker::allocated_bytes` and `Renderer::pipelines_created` are
//! held against it in `tests/plan.rs`).
//!
//! What follows the scene today: orders = 1 runs no multiple-scattering pass and allocates
//! none of their scratch tables; no terrain means no terrain passes, no heightmap and no
//! normal map; shadows alone add the shadow pass; light shafts (with terrain) add the shadow
//! map and its pass; the shading pass is compiled per set of
//! effects (WGSL overrides for the sky, the sun's disc, limb darkening, aerial perspective, the
//! grid and light shafts), so an effect that is off has no instructions in it; a table stored as f16 adds
//! its half copy and the pass that makes it; a table whose effect is off (single Mie without a
//! Mie-like scatterer or with Mie in alpha, multiple scattering and ground irradiance without
//! orders) is a one-texel placeholder, left out of the exported set (`bake::StoredTables`).

use crate::bake::{BakeSettings, StoredTables};
use crate::gpu::uniforms::table_scatters;
use crate::scene::Scene;
use crate::terrain::HEIGHTMAP_SIZE;
use serde::Serialize;

/// Bytes of an rgba32float texel.
const TEXEL_BYTES: u64 = 16;
/// Bytes of an f16 texel (four halves packed in two u32).
const HALF_TEXEL_BYTES: u64 = 8;

/// One GPU buffer of the plan.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BufferPlan {
    pub name: String,
    /// Texels along each axis (fastest first).
    pub size: Vec<u32>,
    pub format: String,
    pub bytes: u64,
    /// `table` (a final table, exported), `scratch` (used during the bake only), `placeholder`
    /// (one texel bound where a pass expects a table the scene does not need: its lookups are
    /// zero), `terrain` or `frame`.
    pub role: String,
    pub reason: String,
}

/// One pass of the plan, named as the engine's timings name it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PassPlan {
    pub name: String,
    pub reason: String,
}

/// What the engine builds, bakes and draws for a scene, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Plan {
    /// The bake's buffers (final tables and scratch), then terrain and frame buffers.
    pub tables: Vec<BufferPlan>,
    pub bake_passes: Vec<PassPlan>,
    pub render_passes: Vec<PassPlan>,
    /// What the frame shades: the effects compiled into its variant of the shading pass, the
    /// terrain and shadows (separate passes), and the planet's surface, always lit where a view
    /// ray meets it (below the horizon without terrain).
    pub shaded_effects: Vec<String>,
}

fn buffer(name: &str, size: &[u32], bytes_per_texel: u64, format: &str, role: &str, reason: impl Into<String>) -> BufferPlan {
    let texels: u64 = size.iter().map(|&n| n as u64).product();
    BufferPlan { name: name.to_string(), size: size.to_vec(), format: format.to_string(), bytes: texels * bytes_per_texel, role: role.to_string(), reason: reason.into() }
}

fn pass(name: &str, reason: impl Into<String>) -> PassPlan {
    PassPlan { name: name.to_string(), reason: reason.into() }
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
        let mut tables = Vec::new();
        let mut bake_passes = Vec::new();
        let multiple = settings.scattering_orders > 1;
        let scattering_size = settings.scattering_size;
        let rgba = "rgba32float";

        tables.push(buffer("transmittance", &settings.transmittance_size, TEXEL_BYTES, rgba, "table", "optical depth to the top: every other table, the sun's colour and aerial perspective read it"));
        bake_passes.push(pass("transmittance", "the transmittance table"));

        let table_a = table_scatters(atmosphere, 0);
        let stored = StoredTables::of(atmosphere, settings);
        let omitted = stored.omitted();
        let omission = |name: &str| omitted.iter().find(|table| table.table == name).map(|table| table.reason.clone());
        let mie_in_alpha = settings.mie_in_alpha && atmosphere.channel_count() <= 3;
        // A table a set omits is a one-texel placeholder on the device (the passes bind it).
        let placeholder = |name: &str, reason: String| buffer(name, &[1], TEXEL_BYTES, rgba, "placeholder", format!("a one-texel placeholder, left out of the set: {reason}"));
        tables.push(buffer(
            "scattering",
            &scattering_size,
            TEXEL_BYTES,
            rgba,
            "table",
            match (table_a, stored.table_b_scatters && mie_in_alpha) {
                (true, true) => "single scattering of the Rayleigh-like constituents, table B's first channel in alpha (Mie in alpha)".to_string(),
                (true, false) => "single scattering of the Rayleigh-like constituents".to_string(),
                (false, true) => "zero but for alpha: no Rayleigh-like constituent scatters; table B's first channel in alpha".to_string(),
                (false, false) => "zero: no Rayleigh-like constituent scatters (kept: the frame and the orders read it)".to_string(),
            },
        ));
        tables.push(match omission("single_mie") {
            None => buffer("single_mie", &scattering_size, TEXEL_BYTES, rgba, "table", "single scattering of the Mie-like constituents"),
            Some(reason) if stored.single_b_buffer => buffer("single_mie", &scattering_size, TEXEL_BYTES, rgba, "scratch", format!("single scattering of the Mie-like constituents, which the density of order 2 reads; left out of the set: {reason}")),
            Some(reason) => placeholder("single_mie", reason),
        });
        tables.push(match omission("multiple") {
            None => buffer("multiple", &scattering_size, TEXEL_BYTES, rgba, "table", format!("scattering orders 2 to {}", settings.scattering_orders)),
            Some(reason) => placeholder("multiple", reason),
        });
        tables.push(match omission("irradiance") {
            None => buffer("irradiance", &settings.irradiance_size, TEXEL_BYTES, rgba, "table", "indirect ground irradiance: the sky's light on the ground (the terrain, or the planet's surface without it), and the ground's bounce into orders 3 and up"),
            Some(reason) => placeholder("irradiance", reason),
        });
        tables.push(buffer("transfer", &settings.transfer_size, TEXEL_BYTES, rgba, "table", "Hillaire 2020's multiple-scattering transfer Ψ, exported with the set for engines that use it; no skylut frame pass reads it"));
        bake_passes.push(pass("multiple_scattering_transfer", "the transfer table Ψ"));

        // A ground-bound camera's 4D tables keep fewer r slices (BakeSettings::from_scene).
        let all_r_slices = scene.bake.scattering_size[3];
        if scattering_size[3] < all_r_slices {
            for table in tables.iter_mut().filter(|table| table.size.len() == 4) {
                table.reason = format!("{}; {} of {} r slices: the camera stays within {} m of the surface (camera.ground_bound)", table.reason, scattering_size[3], all_r_slices, crate::scene::GROUND_BOUND_MAX_ALTITUDE_M);
            }
        }
        // Tables stored as f16: the bake keeps its f32 table (its later passes read it, and the
        // orders accumulate in it) and makes the half copy that frames read and sets export.
        let storage = settings.storage();
        let mut halves = Vec::new();
        for table in tables.iter_mut().filter(|table| table.role == "table") {
            let (f16, key) = match table.name.as_str() {
                "transmittance" => (storage.transmittance_f16, "bake.transmittance_precision"),
                "scattering" | "single_mie" | "multiple" | "irradiance" => (storage.scattering_f16, "bake.scattering_precision"),
                _ => (false, ""),
            };
            if f16 {
                halves.push(buffer(&format!("{}_f16", table.name), &table.size, HALF_TEXEL_BYTES, "rgba16float", "table", format!("{key} = f16: the half copy of {} that frames read and sets export", table.name)));
                table.role = "scratch".to_string();
                table.reason = format!("the bake's f32 table, which its passes write and read ({key} = f16 keeps it f32 here): {}", table.reason);
            }
        }
        let half_names: Vec<String> = halves.iter().map(|half| half.name.clone()).collect();
        if storage.scattering_f16 {
            // The half copy of a table the set omits is a placeholder too (the frame binds it).
            for name in ["single_mie", "multiple", "irradiance"].into_iter().filter(|name| omission(name).is_some()) {
                halves.push(buffer(&format!("{name}_f16"), &[1], HALF_TEXEL_BYTES, "rgba16float", "placeholder", format!("a one-texel placeholder: {name} is left out of the set")));
            }
        }
        tables.extend(halves);

        if multiple {
            let reason = format!("orders 2 to {}", settings.scattering_orders);
            tables.push(buffer("single_scattering_a", &scattering_size, TEXEL_BYTES, rgba, "scratch", format!("single scattering of table A unpacked, which the scattering density of order 2 reads ({reason})")));
            tables.push(buffer("delta_irradiance", &settings.irradiance_size, TEXEL_BYTES, rgba, "scratch", format!("the ground irradiance of the last order, which the next order's density reads ({reason})")));
            tables.push(buffer("delta_multiple", &scattering_size, TEXEL_BYTES, rgba, "scratch", format!("the radiance of the last order ({reason})")));
            tables.push(buffer("scattering_density", &scattering_size, TEXEL_BYTES, rgba, "scratch", format!("the light scattered toward each direction at each point, per order ({reason})")));
            bake_passes.push(pass("single_scattering", "the single-scattering tables, and table A unpacked for the orders"));
            bake_passes.push(pass("direct_irradiance", "direct sunlight on the ground: the first bounce, which order 2 scatters (made again with every bake of the orders)"));
            bake_passes.push(pass("scattering_density", format!("per order, {reason}")));
            bake_passes.push(pass("indirect_irradiance", format!("per order, {reason}")));
            bake_passes.push(pass("multiple_scattering", format!("per order, {reason}")));
        } else {
            for name in ["single_scattering_a", "delta_irradiance", "delta_multiple", "scattering_density"] {
                tables.push(buffer(name, &[1], TEXEL_BYTES, rgba, "placeholder", "a one-texel placeholder: the orders are off, so nothing reads it (the passes still bind it)"));
            }
            bake_passes.push(pass("single_scattering", "the single-scattering tables (multiple scattering is off: no order passes, no scratch tables)"));
        }
        if !half_names.is_empty() {
            bake_passes.push(pass("pack_f16", format!("after the bake, the f16 copies: {}", half_names.join(", "))));
        }

        let mut render_passes = Vec::new();
        if effects.terrain {
            let heightmap = [HEIGHTMAP_SIZE, HEIGHTMAP_SIZE];
            tables.push(buffer("terrain_heights", &heightmap, 4, "r32float", "terrain", "the heightmap, generated once per terrain change"));
            tables.push(buffer("terrain_surface", &heightmap, TEXEL_BYTES, rgba, "terrain", "normals and material of the heightmap"));
            render_passes.push(pass("terrain_heightmap", "terrain is on (once per terrain change, not per frame)"));
            render_passes.push(pass("terrain_normals", "terrain is on (once per terrain change, not per frame)"));
        }
        let pixels = [scene.render.width, scene.render.height];
        tables.push(buffer("frame_hdr", &pixels, TEXEL_BYTES, rgba, "frame", "linear radiance per pixel"));
        tables.push(buffer("frame_hits", &pixels, TEXEL_BYTES, rgba, "frame", "where each view ray meets the terrain or the planet"));
        tables.push(buffer("frame_ldr", &pixels, 4, "rgba8unorm", "frame", "the tone-mapped frame"));
        let light_shafts = effects.terrain && effects.light_shafts;
        if light_shafts {
            let map = [crate::render::SHAFT_MAP_SIZE, crate::render::SHAFT_MAP_SIZE];
            tables.push(buffer("sun_shadow_heights", &map, 4, "r32float", "frame", "light shafts are on: the altitude below which the terrain hides the sun, over the terrain's extent (made again when the sun, the terrain or the atmosphere changes)"));
        }
        render_passes.push(pass("render_march", if effects.terrain { "where each view ray meets the terrain (ray march of the heightmap) or the planet" } else { "where each view ray meets the planet (no terrain)" }));
        if effects.terrain && effects.shadows {
            render_passes.push(pass("render_shadow", "shadows are on: the sun ray from each terrain point is marched"));
        }
        if light_shafts {
            render_passes.push(pass("render_shaft_map", "light shafts are on: the terrain's shadow as a height field, marched toward the sun from each of its texels (only in frames whose sun, terrain or atmosphere changed)"));
        }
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
        ] {
            if on {
                shaded_effects.push(name.to_string());
            }
        }
        render_passes.push(pass("render_shade", format!("shading, the variant compiled with: {} (every other effect compiled out)", shaded_effects.join(", "))));
        render_passes.push(pass("tonemap", format!("{:?} tone mapping to 8 bits", scene.render.tonemap).to_lowercase()));
        Plan { tables, bake_passes, render_passes, shaded_effects }
    }

    /// Bytes of the bake's buffers (final tables, scratch and placeholders).
    pub fn bake_bytes(&self) -> u64 {
        self.tables.iter().filter(|table| matches!(table.role.as_str(), "table" | "scratch" | "placeholder")).map(|table| table.bytes).sum()
    }

    /// Bytes of every buffer of the plan.
    pub fn total_bytes(&self) -> u64 {
        self.tables.iter().map(|table| table.bytes).sum()
    }

    /// The plan as text, one line per buffer and pass.
    pub fn describe(&self) -> String {
        let mebibytes = |bytes: u64| bytes as f64 / (1024.0 * 1024.0);
        let mut text = format!("# plan: {} buffers, {:.1} MiB ({:.1} MiB for the bake)\n", self.tables.len(), mebibytes(self.total_bytes()), mebibytes(self.bake_bytes()));
        for table in &self.tables {
            let size = table.size.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(" × ");
            text.push_str(&format!("#   {:<11} {:<20} {:<18} {:<12} {:>9.2} MiB  {}\n", table.role, table.name, size, table.format, mebibytes(table.bytes), table.reason));
        }
        text.push_str("# bake passes:\n");
        for pass in &self.bake_passes {
            text.push_str(&format!("#   {:<30} {}\n", pass.name, pass.reason));
        }
        text.push_str("# frame passes:\n");
        for pass in &self.render_passes {
            text.push_str(&format!("#   {:<30} {}\n", pass.name, pass.reason));
        }
        text
    }
}

/// The ladder of effects that `skylut bench --effects` measures and `tests/plan.rs` checks,
/// each step adding one effect to the one before: a sky of single Rayleigh scattering; + Mie;
/// + ozone; + multiple scattering; + terrain; + aerial perspective; + shadows; + light shafts. Built from
/// `base` (its atmosphere preset, tables, camera and frame) by setting `[effects]`; an error if
/// `base` cannot take them (a constituent an effect needs is missing).
pub fn effects_ladder(base: &Scene) -> Result<Vec<(&'static str, Scene)>, crate::error::FieldError> {
    let steps: [(&str, [bool; 8]); 8] = [
        ("sky, single Rayleigh", [true, false, false, false, false, false, false, false]),
        ("+ Mie", [true, true, false, false, false, false, false, false]),
        ("+ ozone", [true, true, true, false, false, false, false, false]),
        ("+ multiple scattering", [true, true, true, true, false, false, false, false]),
        ("+ terrain", [true, true, true, true, true, false, false, false]),
        ("+ aerial perspective", [true, true, true, true, true, true, false, false]),
        ("+ shadows", [true, true, true, true, true, true, true, false]),
        ("+ light shafts", [true, true, true, true, true, true, true, true]),
    ];
    steps
        .iter()
        .map(|(name, [rayleigh, mie, ozone, multiple_scattering, terrain, aerial_perspective, shadows, light_shafts])| {
            let mut file = base.to_file();
            file.effects = crate::scene::Effects {
                rayleigh: *rayleigh,
                mie: *mie,
                ozone: *ozone,
                multiple_scattering: *multiple_scattering,
                terrain: *terrain,
                aerial_perspective: *aerial_perspective,
                shadows: *shadows,
                light_shafts: *light_shafts,
                ..base.effects.clone()
            };
            Scene::resolve(file).map(|scene| (*name, scene))
        })
        .collect()
}
