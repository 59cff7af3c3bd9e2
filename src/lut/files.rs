//! Tables as files: a baked table set exported as one lossless OpenEXR file per table plus a
//! `manifest.json`, and imported back with every file checked against its manifest.
//!
//! Layout of a file (see docs/tables.md): four channels R, G, B, A holding
//! the first four wavelengths of the bake (unused channels are zero), f32, or f16 for a table
//! stored as f16 (the layout's `sample_type` says which); texel (x, y) of a 2D table
//! at pixel (x, y); a 4D scattering table (ν, μs, μ, r) stored like the GPU's 3D table, x =
//! ν·Nμs + μs, y = μ, slice z = r, with slice k at image rows k·Nμ … (k+1)·Nμ − 1. ZIP compression
//! (lossless), scan lines in increasing order, header attributes sorted by name (as OpenEXR's own
//! library writes them), so the same tables always give the same bytes.

use super::mapping::Mapping;
use super::LutData;
use crate::atmosphere::Atmosphere;
use crate::bake::tables::TableId;
use crate::bake::{BakeReport, BakeSettings, TablePrecisions};
use anyhow::{bail, Context};
use exr::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Version of the file layout below; an import refuses any other. Version 2 added each file's
/// checksum to the manifest.
pub const TABLE_FORMAT_VERSION: u32 = 2;
/// Most texels a table file may declare (2²⁵, 512 MiB as f32 RGBA; the default bake's largest
/// table has 2²⁰). A header is checked against it before any pixel is allocated, so a corrupt
/// or hostile file cannot ask for more memory than a real table needs.
pub const MAX_TABLE_TEXELS: u64 = 1 << 25;
/// The parameterisation of every table (Bruneton 2017's mappings, `lut::mapping`).
pub const PARAMETERISATION: &str = "bruneton-2017";
/// `format` field of a manifest.
pub const MANIFEST_FORMAT: &str = "skylut-tables";
/// The manifest's file name inside a set's folder.
pub const MANIFEST_NAME: &str = "manifest.json";

/// Names of the header attributes skylut writes into each file (besides the standard `name`
/// and `software`).
pub mod attribute {
    /// The table's name (`transmittance`, `scattering`, …).
    pub const TABLE: &str = "skylut.table";
    /// The mappings' name ([`super::PARAMETERISATION`]).
    pub const PARAMETERISATION: &str = "skylut.parameterisation";
    /// The set format's version ([`super::TABLE_FORMAT_VERSION`]).
    pub const FORMAT_VERSION: &str = "skylut.formatVersion";
    /// The table's [`super::TableLayout`] as JSON.
    pub const LAYOUT: &str = "skylut.layout";
    /// The atmosphere the table was baked for, as JSON.
    pub const ATMOSPHERE: &str = "skylut.atmosphere";
    /// The skylut version that wrote the file.
    pub const VERSION: &str = "skylut.version";
}

/// The shape of one table in its file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableLayout {
    /// The table's name.
    pub table: String,
    /// What a texel holds, with its unit.
    pub quantity: String,
    /// Logical axes, fastest first: `["mu", "r"]`, `["mu_s", "r"]` or `["nu", "mu_s", "mu", "r"]`.
    pub axes: Vec<String>,
    /// Texels along each axis.
    pub size: Vec<u32>,
    /// Width of the file's image, pixels.
    pub image_width: u32,
    /// Height of the file's image, pixels (all slices).
    pub image_height: u32,
    /// Depth slices stacked vertically (1 for a 2D table), each `slice_height` rows.
    pub slices: u32,
    /// Rows per slice.
    pub slice_height: u32,
    /// Channel names in the file and what each holds ("wavelength 680 nm" or "unused").
    pub channels: Vec<String>,
    /// What each channel holds, in the order of `channels`.
    pub channel_meaning: Vec<String>,
    /// The file's sample type: `f32` or `f16`.
    pub sample_type: String,
    /// The mapping between texels and (r, μ, μs, ν), lengths in kilometres.
    pub mapping: Mapping,
}

/// One timed pass of the bake that made the tables.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PassRecord {
    /// The step it belonged to (`Step`'s `Display`).
    pub node: String,
    /// Why the step ran.
    pub reason: String,
    /// The pass's label.
    pub pass: String,
    /// Its time, milliseconds.
    pub milliseconds: f64,
    /// How it was timed (GPU timestamps, or the CPU's wall clock on a software adapter).
    pub timing: String,
}

/// Where a table set came from: the bake's settings, adapter and pass times, and the atmosphere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// The adapter that baked them.
    pub adapter: String,
    /// The bake's settings.
    pub bake: BakeSettings,
    /// Every pass of the bake, in order.
    pub passes: Vec<PassRecord>,
    /// The atmosphere, SI units.
    pub atmosphere: Atmosphere,
    /// The bake's scattering orders as measured, and how they ended (absent: none, or a set
    /// written before they were measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orders: Option<crate::bake::OrderConvergence>,
}

impl Provenance {
    /// The provenance of a bake of `atmosphere` with `settings` on `adapter`, from its report.
    pub fn new(
        adapter: &str,
        settings: &BakeSettings,
        report: &BakeReport,
        atmosphere: &Atmosphere,
    ) -> Provenance {
        let passes = report
            .runs
            .iter()
            .flat_map(|run| {
                run.passes.iter().map(|pass| PassRecord {
                    node: run.node.clone(),
                    reason: run.reason.to_string(),
                    pass: pass.label.clone(),
                    milliseconds: pass.milliseconds,
                    timing: pass.source.label().to_string(),
                })
            })
            .collect();
        Provenance {
            adapter: adapter.to_string(),
            bake: settings.clone(),
            passes,
            atmosphere: atmosphere.clone(),
            orders: report.orders.clone(),
        }
    }
}

/// One file of a table set, as listed in the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableEntry {
    /// The file's name inside the set's folder.
    pub file: String,
    /// Its size, bytes.
    pub bytes: u64,
    /// FNV-1a (64 bits, hex) of the file's bytes: an import refuses a file that does not match,
    /// so a set whose export was interrupted, or whose files come from two exports, never loads.
    pub fnv1a64: String,
    /// The table's shape in the file.
    pub layout: TableLayout,
}

/// `manifest.json`: the files, their layouts, the sampling metadata and the provenance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: String,
    /// [`TABLE_FORMAT_VERSION`].
    pub format_version: u32,
    /// [`PARAMETERISATION`].
    pub parameterisation: String,
    /// The skylut version that wrote the set.
    pub skylut_version: String,
    /// The set's files.
    pub tables: Vec<TableEntry>,
    /// Everything besides the texels that sampling the set needs (the texels are in the files).
    pub lut: LutData,
    /// Where the set came from.
    pub provenance: Provenance,
}

/// A table set in memory: the tables and where they came from.
#[derive(Clone, Debug)]
pub struct TableSet {
    /// The tables, as the CPU sampler reads them.
    pub data: LutData,
    /// Where they came from.
    pub provenance: Provenance,
}

/// The tables of a set, in file order ([`TableId::SET`]), with their texels.
pub fn tables_of(data: &LutData) -> [(TableId, &Vec<[f32; 4]>); 7] {
    TableId::SET.map(|table| {
        (
            table,
            match table {
                TableId::Transmittance => &data.transmittance,
                TableId::Irradiance => &data.irradiance,
                TableId::Scattering => &data.scattering,
                TableId::SingleMie => &data.single_mie,
                TableId::Multiple => &data.multiple,
                TableId::MultipleDensity => &data.multiple_density,
                _ => &data.transfer,
            },
        )
    })
}

/// The precisions a set's tables are stored at.
fn precisions_of(meta: &LutData) -> TablePrecisions {
    TablePrecisions {
        transmittance: meta.transmittance_precision,
        scattering: meta.scattering_precision,
    }
}

/// The layout of `table` of a set with this metadata.
pub fn layout_of(table: TableId, meta: &LutData) -> anyhow::Result<TableLayout> {
    let mapping = meta.mapping;
    let size: Vec<u32> = match table {
        TableId::Transmittance => mapping.transmittance_size.to_vec(),
        TableId::Irradiance => mapping.irradiance_size.to_vec(),
        TableId::Transfer => meta.transfer_size.to_vec(),
        TableId::Scattering | TableId::SingleMie | TableId::Multiple | TableId::MultipleDensity => {
            mapping.scattering_size.to_vec()
        }
        other => bail!(
            "{}: not a table of a set: accepted: {}",
            other.name(),
            TableId::set_names()
        ),
    };
    let axes = table.axes();
    let precision = table.precision_in(precisions_of(meta));
    let name = table.name();
    let (image_width, slice_height, slices) = if size.len() == 2 {
        (size[0], size[1], 1)
    } else {
        (size[0] * size[1], size[2], size[3])
    };
    let channel_meaning = (0..4)
        .map(|channel| match meta.wavelengths_nm.get(channel) {
            _ if channel == 3 && name == "scattering" && meta.mie_in_alpha => {
                "table B, first wavelength (Mie in alpha)".to_string()
            }
            Some(wavelength) if channel < meta.channels => format!("wavelength {wavelength} nm"),
            _ => "unused".to_string(),
        })
        .collect();
    Ok(TableLayout {
        table: name.to_string(),
        quantity: table.quantity().to_string(),
        axes: axes.iter().map(|axis| axis.to_string()).collect(),
        size,
        image_width,
        image_height: slice_height * slices,
        slices,
        slice_height,
        channels: ["R", "G", "B", "A"].map(String::from).to_vec(),
        channel_meaning,
        sample_type: precision.name().to_string(),
        mapping: if table == TableId::Transfer {
            Mapping {
                irradiance_size: meta.transfer_size,
                ..mapping
            }
        } else {
            mapping
        },
    })
}

fn text(value: &str, what: &str) -> anyhow::Result<Text> {
    Text::new_or_none(value).with_context(|| {
        format!("{what} holds characters an EXR text attribute cannot (accepted: Latin-1)")
    })
}

/// One table as EXR bytes.
pub fn encode_table(
    layout: &TableLayout,
    texels: &[[f32; 4]],
    atmosphere_json: &str,
) -> anyhow::Result<Vec<u8>> {
    let (width, height) = (layout.image_width as usize, layout.image_height as usize);
    if texels.len() != width * height {
        bail!(
            "table {}: {} texels, its layout says {width} × {height}",
            layout.table,
            texels.len()
        );
    }
    let mut attributes = LayerAttributes::named(text(&layout.table, "the table name")?);
    attributes.software_name = Some(text(&format!("skylut {}", crate::VERSION), "the version")?);
    let custom = [
        (attribute::TABLE, layout.table.clone()),
        (attribute::PARAMETERISATION, PARAMETERISATION.to_string()),
        (attribute::FORMAT_VERSION, TABLE_FORMAT_VERSION.to_string()),
        (attribute::LAYOUT, serde_json::to_string(layout)?),
        (attribute::ATMOSPHERE, atmosphere_json.to_string()),
        (attribute::VERSION, crate::VERSION.to_string()),
    ];
    for (name, value) in custom {
        attributes
            .other
            .insert(Text::from(name), AttributeValue::Text(text(&value, name)?));
    }
    let encoding = Encoding {
        compression: Compression::ZIP16,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    let texel_at = |position: Vec2<usize>| texels[position.x() + width * position.y()];
    let mut bytes = std::io::Cursor::new(Vec::new());
    match layout.sample_type.as_str() {
        "f32" => {
            let channels = SpecificChannels::rgba(|position: Vec2<usize>| {
                let texel = texel_at(position);
                (texel[0], texel[1], texel[2], texel[3])
            });
            let image =
                Image::from_layer(Layer::new((width, height), attributes, encoding, channels));
            image
                .write()
                .non_parallel()
                .to_buffered(&mut bytes)
                .with_context(|| format!("cannot encode table {}", layout.table))?;
        }
        "f16" => {
            // The texels of an f16 table are halves widened to f32, so this conversion is exact.
            let channels = SpecificChannels::rgba(|position: Vec2<usize>| {
                let texel = texel_at(position).map(half::f16::from_f32);
                (texel[0], texel[1], texel[2], texel[3])
            });
            let image =
                Image::from_layer(Layer::new((width, height), attributes, encoding, channels));
            image
                .write()
                .non_parallel()
                .to_buffered(&mut bytes)
                .with_context(|| format!("cannot encode table {}", layout.table))?;
        }
        other => bail!(
            "table {}: sample type {other:?}: accepted: f32, f16",
            layout.table
        ),
    }
    let mut bytes = bytes.into_inner();
    sort_header_attributes(&mut bytes)?;
    Ok(bytes)
}

/// Puts the attributes of a single-part scan-line EXR header in name order. The header's length
/// does not change, so the chunk offsets after it stay valid.
fn sort_header_attributes(bytes: &mut [u8]) -> anyhow::Result<()> {
    const MULTI_PART_OR_DEEP_OR_TILED: u32 = 0x0200 | 0x0800 | 0x1000;
    let malformed = || anyhow::anyhow!("the EXR encoder wrote a header skylut cannot read");
    if bytes.len() < 9 || bytes[..4] != [0x76, 0x2f, 0x31, 0x01] {
        return Err(malformed());
    }
    if u32::from_le_bytes(bytes[4..8].try_into()?) & MULTI_PART_OR_DEEP_OR_TILED != 0 {
        bail!("sorting header attributes needs a single-part scan-line file");
    }
    let mut spans: Vec<(Vec<u8>, std::ops::Range<usize>)> = Vec::new();
    let mut position = 8;
    while *bytes.get(position).ok_or_else(malformed)? != 0 {
        let zero_after = |from: usize| {
            bytes[from..]
                .iter()
                .position(|&byte| byte == 0)
                .map(|offset| from + offset)
                .ok_or_else(malformed)
        };
        let name_end = zero_after(position)?;
        let type_end = zero_after(name_end + 1)?;
        let size_bytes = bytes
            .get(type_end + 1..type_end + 5)
            .ok_or_else(malformed)?;
        let size = i32::from_le_bytes(size_bytes.try_into()?);
        let end = type_end + 5 + usize::try_from(size).map_err(|_| malformed())?;
        if end > bytes.len() {
            return Err(malformed());
        }
        spans.push((bytes[position..name_end].to_vec(), position..end));
        position = end;
    }
    spans.sort_by(|a, b| a.0.cmp(&b.0));
    let sorted: Vec<u8> = spans
        .iter()
        .flat_map(|(_, span)| bytes[span.clone()].to_vec())
        .collect();
    bytes[8..position].copy_from_slice(&sorted);
    Ok(())
}

/// A table read from an EXR file: its texels and skylut's header attributes.
#[derive(Clone, Debug)]
pub struct TableFile {
    /// Its shape ([`attribute::LAYOUT`]).
    pub layout: TableLayout,
    /// Its texels in the layout's order, four channels each.
    pub texels: Vec<[f32; 4]>,
    /// [`attribute::FORMAT_VERSION`].
    pub format_version: u32,
    /// [`attribute::ATMOSPHERE`], as written.
    pub atmosphere_json: String,
}

/// Reads one table file, checking that it is an f32 RGBA skylut table of the current format
/// whose pixels match the layout in its header.
pub fn read_table_file(path: &Path) -> anyhow::Result<TableFile> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    decode_table(&bytes)
        .with_context(|| format!("{} is not a readable skylut table", path.display()))
}

/// One table from EXR bytes (see [`read_table_file`]).
pub fn decode_table(bytes: &[u8]) -> anyhow::Result<TableFile> {
    struct Pixels {
        width: usize,
        texels: Vec<[f32; 4]>,
    }
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
        .context("not an OpenEXR file (its header does not parse)")?;
    for header in &meta.headers {
        let (width, height) = (
            header.layer_size.width() as u64,
            header.layer_size.height() as u64,
        );
        if width.saturating_mul(height) > MAX_TABLE_TEXELS {
            bail!("its header declares {width} × {height} pixels: accepted: at most {MAX_TABLE_TEXELS} texels per table");
        }
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgba_channels(
            |resolution, _channels: &RgbaChannels| Pixels {
                width: resolution.width(),
                texels: vec![[0.0; 4]; resolution.area()],
            },
            |pixels: &mut Pixels, position: Vec2<usize>, (r, g, b, a): (f32, f32, f32, f32)| {
                pixels.texels[position.x() + pixels.width * position.y()] = [r, g, b, a]
            },
        )
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .context("not an RGBA OpenEXR image")?;
    let layer = &image.layer_data;
    let channels = &layer.channel_data.channels;
    let sample_types = [
        Some(channels.0.sample_type),
        Some(channels.1.sample_type),
        Some(channels.2.sample_type),
        channels.3.as_ref().map(|alpha| alpha.sample_type),
    ];
    if !(sample_types
        .iter()
        .all(|sample_type| *sample_type == Some(SampleType::F32))
        || sample_types
            .iter()
            .all(|sample_type| *sample_type == Some(SampleType::F16)))
    {
        bail!("channels are {sample_types:?}: accepted: R, G, B, A, all f32 or all f16");
    }
    let attribute_text = |name: &str| -> anyhow::Result<String> {
        match layer.attributes.other.get(&Text::from(name)) {
            Some(AttributeValue::Text(value)) => Ok(value.to_string()),
            Some(other) => bail!("header attribute {name} is {other:?}: accepted: text"),
            None => bail!("header attribute {name} is missing (not a skylut table file?)"),
        }
    };
    let format_version: u32 = attribute_text(attribute::FORMAT_VERSION)?
        .parse()
        .context("header attribute skylut.formatVersion is not a number")?;
    if format_version != TABLE_FORMAT_VERSION {
        bail!("{} = {format_version}: accepted: {TABLE_FORMAT_VERSION} (re-export the tables with this skylut)", attribute::FORMAT_VERSION);
    }
    let parameterisation = attribute_text(attribute::PARAMETERISATION)?;
    if parameterisation != PARAMETERISATION {
        bail!(
            "{} = {parameterisation:?}: accepted: {PARAMETERISATION:?}",
            attribute::PARAMETERISATION
        );
    }
    let layout: TableLayout = serde_json::from_str(&attribute_text(attribute::LAYOUT)?)
        .context("header attribute skylut.layout is not a table layout")?;
    let table = attribute_text(attribute::TABLE)?;
    if table != layout.table {
        bail!(
            "{} = {table:?} but the layout describes {:?}",
            attribute::TABLE,
            layout.table
        );
    }
    let file_sample_type = if sample_types[0] == Some(SampleType::F16) {
        "f16"
    } else {
        "f32"
    };
    if layout.sample_type != file_sample_type {
        bail!(
            "its channels are {file_sample_type} but its layout says sample_type {:?}",
            layout.sample_type
        );
    }
    let size = layer.size;
    if (size.width(), size.height()) != (layout.image_width as usize, layout.image_height as usize)
        || layout.slice_height.checked_mul(layout.slices) != Some(layout.image_height)
    {
        bail!(
            "image is {} × {} pixels, its layout says {} × {} ({} slice(s) of {} rows)",
            size.width(),
            size.height(),
            layout.image_width,
            layout.image_height,
            layout.slices,
            layout.slice_height
        );
    }
    Ok(TableFile {
        layout,
        texels: image.layer_data.channel_data.pixels.texels.clone(),
        format_version,
        atmosphere_json: attribute_text(attribute::ATMOSPHERE)?,
    })
}

/// Bakes the tables `scene` asks for and reads them back, with their provenance; `observe`
/// sees each step of the bake as it finishes ([`crate::bake::Baker::bake_observed`]).
pub fn bake_set(
    context: &crate::gpu::GpuContext,
    scene: &crate::scene::Scene,
    observe: &mut dyn FnMut(crate::bake::BakeProgress<'_>),
) -> anyhow::Result<TableSet> {
    let settings = BakeSettings::from_scene(scene);
    let mut baker = crate::bake::Baker::new(context)?;
    let report = baker.bake_observed(context, &scene.atmosphere, &settings, observe)?;
    Ok(TableSet::read_back(
        context,
        &baker,
        &settings,
        &report,
        &scene.atmosphere,
    )?)
}

impl TableSet {
    /// The tables of `baker`'s finished bake of `atmosphere` with `settings`, read back from the
    /// device, with their provenance (the adapter, `report`'s passes).
    pub fn read_back(
        context: &crate::gpu::GpuContext,
        baker: &crate::bake::Baker,
        settings: &BakeSettings,
        report: &BakeReport,
        atmosphere: &Atmosphere,
    ) -> std::result::Result<TableSet, crate::gpu::GpuError> {
        Ok(TableSet {
            data: LutData::read_back(context, baker, atmosphere)?,
            provenance: Provenance::new(&context.adapter.to_string(), settings, report, atmosphere),
        })
    }
}

/// One table file of a set written by [`export_observed`] or read by [`import_observed`]: the
/// callers' progress (a default set's tables are 48 MiB of EXR).
#[derive(Clone, Copy, Debug)]
pub struct FileProgress<'a> {
    /// The table just written or read.
    pub table: &'a str,
    /// Its file's size, bytes.
    pub bytes: u64,
    /// Tables written or read so far, this one included.
    pub done: usize,
    /// Tables the set has (those its bake left out not counted).
    pub count: usize,
}

/// Writes `set` into `folder` (created if needed): one EXR per table, then `manifest.json`, each
/// written to a temporary file and renamed. Returns the manifest written.
pub fn export(set: &TableSet, folder: &Path) -> anyhow::Result<Manifest> {
    export_observed(set, folder, &mut |_| {})
}

/// [`export`], calling `observe` after each table's file is written.
pub fn export_observed(
    set: &TableSet,
    folder: &Path,
    observe: &mut dyn FnMut(FileProgress<'_>),
) -> anyhow::Result<Manifest> {
    std::fs::create_dir_all(folder)
        .with_context(|| format!("cannot create the folder {}", folder.display()))?;
    let meta = &set.data;
    let atmosphere_json = serde_json::to_string(&set.provenance.atmosphere)?;
    let written: Vec<_> = tables_of(&set.data)
        .into_iter()
        .filter(|(table, _)| !meta.omits(*table))
        .collect();
    let mut tables = Vec::new();
    for (name, texels) in written.iter().copied() {
        let layout = layout_of(name, meta)?;
        let bytes = encode_table(&layout, texels, &atmosphere_json)?;
        let file = format!("{name}.exr");
        let path = folder.join(&file);
        crate::files::write_atomically(&path, &bytes)
            .with_context(|| format!("cannot write {}", path.display()))?;
        tables.push(TableEntry {
            file,
            bytes: bytes.len() as u64,
            fnv1a64: checksum(&bytes),
            layout,
        });
        observe(FileProgress {
            table: name.name(),
            bytes: bytes.len() as u64,
            done: tables.len(),
            count: written.len(),
        });
    }
    let manifest = Manifest {
        format: MANIFEST_FORMAT.to_string(),
        format_version: TABLE_FORMAT_VERSION,
        parameterisation: PARAMETERISATION.to_string(),
        skylut_version: crate::VERSION.to_string(),
        tables,
        lut: set.data.without_texels(),
        provenance: set.provenance.clone(),
    };
    let mut json = serde_json::to_string_pretty(&manifest)?;
    json.push('\n');
    let path = folder.join(MANIFEST_NAME);
    crate::files::write_atomically(&path, json.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(manifest)
}

/// Reads the manifest of the set in `folder` (see [`parse_manifest`]).
pub fn read_manifest(folder: &Path) -> anyhow::Result<Manifest> {
    let path = folder.join(MANIFEST_NAME);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "cannot read {} (is {} a table set exported by `skylut bake --out`?)",
            path.display(),
            folder.display()
        )
    })?;
    parse_manifest(&text)
        .with_context(|| format!("{} is not a usable skylut manifest", path.display()))
}

/// Parses a manifest and checks what it says without reading any table: format, version and
/// parameterisation; 1 to 4 channels with one wavelength and one irradiance each; table sizes
/// within [`MAX_TABLE_TEXELS`]; omitted tables among those a set may leave out ([`TableId::omittable`]), each once and not
/// also listed; each table's layout the one its sizes imply; file names that stay inside the
/// set's folder.
pub fn parse_manifest(text: &str) -> anyhow::Result<Manifest> {
    let manifest: Manifest = serde_json::from_str(text).context("not a skylut manifest")?;
    if manifest.format != MANIFEST_FORMAT || manifest.format_version != TABLE_FORMAT_VERSION {
        bail!("format {:?} version {}: accepted: {MANIFEST_FORMAT:?} version {TABLE_FORMAT_VERSION} (re-export the tables with this skylut)", manifest.format, manifest.format_version);
    }
    if manifest.parameterisation != PARAMETERISATION {
        bail!(
            "parameterisation {:?}: accepted: {PARAMETERISATION:?}",
            manifest.parameterisation
        );
    }
    let lut = &manifest.lut;
    if !(1..=4).contains(&lut.channels)
        || lut.wavelengths_nm.len() != lut.channels
        || lut.solar_irradiance.len() != lut.channels
    {
        bail!("lut.channels = {} with {} wavelengths and {} solar irradiances: accepted: 1 to 4 channels, one of each per channel", lut.channels, lut.wavelengths_nm.len(), lut.solar_irradiance.len());
    }
    let mapping = &lut.mapping;
    let sizes: [(&str, &[u32]); 4] = [
        (
            "lut.mapping.transmittance_size",
            &mapping.transmittance_size,
        ),
        ("lut.mapping.irradiance_size", &mapping.irradiance_size),
        ("lut.mapping.scattering_size", &mapping.scattering_size),
        ("lut.transfer_size", &lut.transfer_size),
    ];
    for (field, size) in sizes {
        let texels = size.iter().try_fold(1u64, |product, &n| {
            if n < 2 {
                None
            } else {
                product.checked_mul(n as u64)
            }
        });
        if texels.is_none_or(|texels| texels > MAX_TABLE_TEXELS) {
            bail!("{field} = {size:?}: accepted: at least 2 texels along each axis, at most {MAX_TABLE_TEXELS} in all");
        }
    }
    if mapping.scattering_size[2] % 2 != 0 {
        bail!(
            "lut.mapping.scattering_size[2] = {}: accepted: an even μ size",
            mapping.scattering_size[2]
        );
    }
    if !(mapping.mu_s_min.is_finite() && (-1.0..1.0).contains(&mapping.mu_s_min)) {
        bail!(
            "lut.mapping.mu_s_min = {}: accepted: in [-1, 1)",
            mapping.mu_s_min
        );
    }
    if !(mapping.mu_warp.is_finite() && (0.0..=1000.0).contains(&mapping.mu_warp)) {
        bail!(
            "lut.mapping.mu_warp = {}: accepted: in [0, 1000]",
            mapping.mu_warp
        );
    }
    let max_radius_km = crate::units::km_from_m(crate::atmosphere::MAX_RADIUS_M);
    if !(mapping.bottom_radius_km > 0.0
        && mapping.top_radius_km > mapping.bottom_radius_km
        && mapping.top_radius_km <= max_radius_km)
    {
        bail!(
            "lut.mapping radii {} and {} km: accepted: 0 < bottom < top <= {max_radius_km:e} km",
            mapping.bottom_radius_km,
            mapping.top_radius_km
        );
    }
    for (index, omitted) in lut.omitted_tables.iter().enumerate() {
        if !omitted.table.omittable() {
            let omittable: Vec<&str> = TableId::SET
                .into_iter()
                .filter(TableId::omittable)
                .map(|table| table.name())
                .collect();
            bail!("lut.omitted_tables[{index}].table = {:?}: accepted: one of {omittable:?} (the other tables are in every set)", omitted.table.name());
        }
        if lut.omitted_tables[..index]
            .iter()
            .any(|earlier| earlier.table == omitted.table)
            || manifest
                .tables
                .iter()
                .any(|entry| entry.layout.table == omitted.table.name())
        {
            bail!("lut.omitted_tables[{index}].table = {:?}: listed twice, or also among the set's tables", omitted.table.name());
        }
    }
    for entry in &manifest.tables {
        let table = TableId::of_set_name(&entry.layout.table).with_context(|| {
            format!(
                "table {:?}: accepted: {}",
                entry.layout.table,
                TableId::set_names()
            )
        })?;
        let expected = layout_of(table, lut)?;
        if entry.layout != expected {
            bail!(
                "the layout of table {:?} does not follow from the manifest's sizes (expected {})",
                entry.layout.table,
                serde_json::to_string(&expected)?
            );
        }
        let simple_name = Path::new(&entry.file)
            .file_name()
            .is_some_and(|name| name == entry.file.as_str());
        if !simple_name || !entry.file.ends_with(".exr") {
            bail!("table file {:?}: accepted: a plain file name ending in .exr, inside the set's folder", entry.file);
        }
    }
    Ok(manifest)
}

/// The checksum a manifest lists for a file's bytes.
fn checksum(bytes: &[u8]) -> String {
    format!("{:016x}", crate::files::fnv1a64(bytes))
}

/// Loads the set in `folder`, refusing any file whose layout, size, version or atmosphere does
/// not match the manifest, and any table the manifest neither lists nor omits.
pub fn import(folder: &Path) -> anyhow::Result<TableSet> {
    import_observed(folder, &mut |_| {})
}

/// [`import`], calling `observe` after each table's file is read and checked.
pub fn import_observed(
    folder: &Path,
    observe: &mut dyn FnMut(FileProgress<'_>),
) -> anyhow::Result<TableSet> {
    let manifest = read_manifest(folder)?;
    let atmosphere_json = serde_json::to_string(&manifest.provenance.atmosphere)?;
    let mut done = 0;
    let mut read = |table: TableId| -> anyhow::Result<Vec<[f32; 4]>> {
        let name = table.name();
        if manifest.lut.omits(table) {
            // Left out by the bake (its effect is off): every lookup of it is zero.
            return Ok(Vec::new());
        }
        if table == TableId::MultipleDensity
            && !manifest
                .tables
                .iter()
                .any(|entry| entry.layout.table == name)
        {
            // A set exported before the orders' density was a table: its frames take the
            // aerial perspective from the tables at the stretch's two ends.
            return Ok(Vec::new());
        }
        let entry = manifest
            .tables
            .iter()
            .find(|entry| entry.layout.table == name)
            .with_context(|| {
                format!("{}: the manifest lists no table {name:?}", folder.display())
            })?;
        let path: PathBuf = folder.join(&entry.file);
        let bytes =
            std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        if checksum(&bytes) != entry.fnv1a64 || bytes.len() as u64 != entry.bytes {
            bail!(
                "{}: {} bytes with checksum {}, the manifest lists {} bytes with {}: the file was changed, or it and the manifest come from different exports",
                path.display(),
                bytes.len(),
                checksum(&bytes),
                entry.bytes,
                entry.fnv1a64
            );
        }
        let file = decode_table(&bytes)
            .with_context(|| format!("{} is not a readable skylut table", path.display()))?;
        if file.layout != entry.layout {
            bail!(
                "{}: its layout does not match the manifest's:\n  file:     {}\n  manifest: {}",
                path.display(),
                serde_json::to_string(&file.layout)?,
                serde_json::to_string(&entry.layout)?
            );
        }
        if file.atmosphere_json != atmosphere_json {
            bail!(
                "{}: its atmosphere differs from the manifest's (the file belongs to another bake)",
                path.display()
            );
        }
        done += 1;
        observe(FileProgress {
            table: name,
            bytes: entry.bytes,
            done,
            count: manifest.tables.len(),
        });
        Ok(file.texels)
    };
    let data = LutData {
        transmittance: read(TableId::Transmittance)?,
        scattering: read(TableId::Scattering)?,
        single_mie: read(TableId::SingleMie)?,
        multiple: read(TableId::Multiple)?,
        multiple_density: read(TableId::MultipleDensity)?,
        irradiance: read(TableId::Irradiance)?,
        transfer: read(TableId::Transfer)?,
        ..manifest.lut.without_texels()
    };
    Ok(TableSet {
        data,
        provenance: manifest.provenance,
    })
}
