//! Differences between two table sets (or two table files): per table and channel the largest,
//! mean and RMS absolute and relative error, where the largest sit (texel and (r, μ, μs, ν)),
//! and the NaN and Inf counts on each side; and heat maps of the relative error.
//!
//! A is compared against B: relative error |a − b| / max(|b|, floor), with floor = 10⁻⁶ of the
//! largest |b| of that table and channel (so texels near zero, such as a night-side scattering
//! texel, do not turn rounding into huge ratios), and never below 10⁻³⁰. A texel where either
//! side is NaN or Inf is counted, not averaged.

use super::files::{TableFile, TableLayout};
use super::mapping::Mapping;
use anyhow::{bail, Context};
use serde::Serialize;
use std::path::Path;

/// Fraction of the largest |b| of a channel below which relative errors are taken against it.
pub const RELATIVE_FLOOR: f64 = 1e-6;

/// Where a texel sits: pixel (x, y) of slice z, its index along each logical axis, and the
/// (r km, μ, μs, ν) of its centre (the entries the table has).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Location {
    /// Pixel x, y of the file's image, and the slice.
    pub texel: [u32; 3],
    /// The index along each logical axis of the table, fastest first.
    pub index: Vec<u32>,
    /// Radius of the texel's centre, km.
    pub r_km: f64,
    /// View zenith cosine, where the table has that axis.
    pub mu: Option<f64>,
    /// Sun zenith cosine, where the table has that axis.
    pub mu_s: Option<f64>,
    /// Cosine between view and sun, where the table has that axis.
    pub nu: Option<f64>,
}

impl Location {
    /// Texel `(x, y, z)` of a table with this layout.
    pub fn of(layout: &TableLayout, x: u32, y: u32, z: u32) -> Location {
        let mapping: &Mapping = &layout.mapping;
        let centre = |index: u32, n: u32| (index as f64 + 0.5) / n as f64;
        match layout
            .axes
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
            .as_slice()
        {
            ["mu", "r"] => {
                let (r_km, mu) = mapping
                    .transmittance_r_mu([centre(x, layout.size[0]), centre(y, layout.size[1])]);
                Location {
                    texel: [x, y, z],
                    index: vec![x, y],
                    r_km,
                    mu: Some(mu),
                    ..Default::default()
                }
            }
            ["mu_s", "r"] => {
                let (r_km, mu_s) = mapping
                    .irradiance_r_mu_s([centre(x, layout.size[0]), centre(y, layout.size[1])]);
                Location {
                    texel: [x, y, z],
                    index: vec![x, y],
                    r_km,
                    mu_s: Some(mu_s),
                    ..Default::default()
                }
            }
            _ => {
                let mu_s_size = layout.size[1];
                let (nu_index, mu_s_index) = (x / mu_s_size, x % mu_s_size);
                let at = mapping.scattering_r_mu_mu_s_nu([
                    mapping.nu_unit_of_column(nu_index),
                    centre(mu_s_index, mu_s_size),
                    centre(y, layout.size[2]),
                    centre(z, layout.size[3]),
                ]);
                Location {
                    texel: [x, y, z],
                    index: vec![nu_index, mu_s_index, y, z],
                    r_km: at.r,
                    mu: Some(at.mu),
                    mu_s: Some(at.mu_s),
                    nu: Some(at.nu),
                }
            }
        }
    }

    /// One line: the texel and its coordinates.
    pub fn describe(&self) -> String {
        let mut text = format!(
            "texel ({}, {}, slice {}), r = {:.3} km",
            self.texel[0], self.texel[1], self.texel[2], self.r_km
        );
        for (name, value) in [("μ", self.mu), ("μs", self.mu_s), ("ν", self.nu)] {
            if let Some(value) = value {
                text.push_str(&format!(", {name} = {value:.4}"));
            }
        }
        text
    }
}

/// Statistics of one channel of one table.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ChannelDiff {
    /// The channel's name in the files (R, G, B, A).
    pub channel: String,
    /// What it holds ("wavelength 680 nm", "unused").
    pub meaning: String,
    /// Texels where both sides are finite.
    pub compared: usize,
    /// Largest |a − b|.
    pub max_abs: f64,
    /// Mean |a − b|.
    pub mean_abs: f64,
    /// Root mean square of a − b.
    pub rms_abs: f64,
    /// Where |a − b| is largest.
    pub max_abs_at: Location,
    /// Largest relative error |a − b| / max(|b|, floor).
    pub max_rel: f64,
    /// Mean relative error.
    pub mean_rel: f64,
    /// Root mean square of the relative error.
    pub rms_rel: f64,
    /// Where the relative error is largest.
    pub max_rel_at: Location,
    /// NaN texels of A.
    pub nan_a: usize,
    /// Infinite texels of A.
    pub inf_a: usize,
    /// NaN texels of B.
    pub nan_b: usize,
    /// Infinite texels of B.
    pub inf_b: usize,
}

impl ChannelDiff {
    /// NaN and infinite texels of both sides.
    pub fn non_finite(&self) -> usize {
        self.nan_a + self.inf_a + self.nan_b + self.inf_b
    }
}

/// One table compared.
#[derive(Clone, Debug, Serialize)]
pub struct TableDiff {
    /// The table's name.
    pub table: String,
    /// Each channel's statistics.
    pub channels: Vec<ChannelDiff>,
    /// max(|a − b| / max(|b|, floor)) over the channels, per texel (for heat maps).
    #[serde(skip)]
    pub relative_error: Vec<f32>,
    /// B's layout (for heat maps and locations).
    #[serde(skip)]
    pub layout: TableLayout,
}

impl TableDiff {
    /// The largest relative error over the channels.
    pub fn max_rel(&self) -> f64 {
        self.channels
            .iter()
            .map(|channel| channel.max_rel)
            .fold(0.0, f64::max)
    }

    /// NaN and infinite texels over the channels.
    pub fn non_finite(&self) -> usize {
        self.channels.iter().map(ChannelDiff::non_finite).sum()
    }
}

/// Two sets compared.
#[derive(Clone, Debug, Serialize)]
pub struct SetDiff {
    /// Set A's path.
    pub a: String,
    /// Set B's path, the one relative errors are taken against.
    pub b: String,
    /// [`RELATIVE_FLOOR`].
    pub relative_floor: f64,
    /// The tables both sets hold.
    pub tables: Vec<TableDiff>,
    /// Tables only one side holds (the other left it out, or lacks it), each with why: the two
    /// sets were baked for different effects. Any of them puts the diff over every tolerance.
    pub unmatched: Vec<String>,
}

/// Compares table A with table B; they must have the same axes and sizes.
pub fn diff_tables(a: &TableFile, b: &TableFile) -> anyhow::Result<TableDiff> {
    let layout = &b.layout;
    if a.layout.axes != layout.axes
        || a.layout.size != layout.size
        || a.texels.len() != b.texels.len()
    {
        bail!("table {}: A has axes {:?} of sizes {:?}, B {:?} of sizes {:?}: only tables of the same shape can be compared", layout.table, a.layout.axes, a.layout.size, layout.axes, layout.size);
    }
    let width = layout.image_width as usize;
    let slice_height = layout.slice_height as usize;
    let locate = |index: usize| {
        let (x, y) = (index % width, index / width);
        Location::of(
            layout,
            x as u32,
            (y % slice_height) as u32,
            (y / slice_height) as u32,
        )
    };
    let mut relative_error = vec![0.0f32; b.texels.len()];
    let channels = (0..4)
        .map(|channel| {
            let largest_b = b
                .texels
                .iter()
                .map(|texel| texel[channel] as f64)
                .filter(|value| value.is_finite())
                .fold(0.0, |largest, value| value.abs().max(largest));
            let floor = (RELATIVE_FLOOR * largest_b).max(1e-30);
            let mut stats = ChannelDiff {
                channel: layout.channels.get(channel).cloned().unwrap_or_default(),
                meaning: layout
                    .channel_meaning
                    .get(channel)
                    .cloned()
                    .unwrap_or_default(),
                ..Default::default()
            };
            let (mut sum_abs, mut sum_abs2, mut sum_rel, mut sum_rel2) = (0.0, 0.0, 0.0, 0.0);
            let (mut max_abs_index, mut max_rel_index) = (0, 0);
            for (index, (texel_a, texel_b)) in a.texels.iter().zip(&b.texels).enumerate() {
                let (value_a, value_b) = (texel_a[channel] as f64, texel_b[channel] as f64);
                stats.nan_a += value_a.is_nan() as usize;
                stats.inf_a += value_a.is_infinite() as usize;
                stats.nan_b += value_b.is_nan() as usize;
                stats.inf_b += value_b.is_infinite() as usize;
                if !(value_a.is_finite() && value_b.is_finite()) {
                    relative_error[index] = f32::INFINITY;
                    continue;
                }
                let absolute = (value_a - value_b).abs();
                let relative = absolute / value_b.abs().max(floor);
                stats.compared += 1;
                sum_abs += absolute;
                sum_abs2 += absolute * absolute;
                sum_rel += relative;
                sum_rel2 += relative * relative;
                if absolute > stats.max_abs {
                    stats.max_abs = absolute;
                    max_abs_index = index;
                }
                if relative > stats.max_rel {
                    stats.max_rel = relative;
                    max_rel_index = index;
                }
                relative_error[index] = relative_error[index].max(relative as f32);
            }
            let count = stats.compared.max(1) as f64;
            stats.mean_abs = sum_abs / count;
            stats.rms_abs = (sum_abs2 / count).sqrt();
            stats.mean_rel = sum_rel / count;
            stats.rms_rel = (sum_rel2 / count).sqrt();
            stats.max_abs_at = locate(max_abs_index);
            stats.max_rel_at = locate(max_rel_index);
            stats
        })
        .collect();
    Ok(TableDiff {
        table: layout.table.clone(),
        channels,
        relative_error,
        layout: layout.clone(),
    })
}

/// Compares two sets (folders with a manifest) table by table, or two table files.
pub fn diff_paths(a: &Path, b: &Path) -> anyhow::Result<SetDiff> {
    let mut unmatched = Vec::new();
    let tables = if a.is_dir() && b.is_dir() {
        let manifest_a = super::files::read_manifest(a)?;
        let manifest_b = super::files::read_manifest(b)?;
        // Why a set lacks a table: it left it out (its effect is off), with the bake's reason.
        let why_not = |manifest: &super::files::Manifest, table: &str| match manifest
            .lut
            .omitted_tables
            .iter()
            .find(|omitted| omitted.table.name() == table)
        {
            Some(omitted) => format!("it leaves it out: {}", omitted.reason),
            None => "its manifest lists no such table".to_string(),
        };
        let mut tables = Vec::new();
        for entry_b in &manifest_b.tables {
            match manifest_a
                .tables
                .iter()
                .find(|entry| entry.layout.table == entry_b.layout.table)
            {
                Some(entry_a) => {
                    let table_a = super::files::read_table_file(&a.join(&entry_a.file))?;
                    let table_b = super::files::read_table_file(&b.join(&entry_b.file))?;
                    tables.push(diff_tables(&table_a, &table_b)?);
                }
                None => unmatched.push(format!(
                    "{}: only in B; A {}",
                    entry_b.layout.table,
                    why_not(&manifest_a, &entry_b.layout.table)
                )),
            }
        }
        for extra in manifest_a.tables.iter().filter(|entry| {
            !manifest_b
                .tables
                .iter()
                .any(|other| other.layout.table == entry.layout.table)
        }) {
            unmatched.push(format!(
                "{}: only in A; B {}",
                extra.layout.table,
                why_not(&manifest_b, &extra.layout.table)
            ));
        }
        tables
    } else if a.is_file() && b.is_file() {
        vec![diff_tables(
            &super::files::read_table_file(a)?,
            &super::files::read_table_file(b)?,
        )?]
    } else {
        bail!("diff compares two table-set folders or two .exr table files: {} and {} are not both of one kind (or do not exist)", a.display(), b.display());
    };
    Ok(SetDiff {
        a: a.display().to_string(),
        b: b.display().to_string(),
        relative_floor: RELATIVE_FLOOR,
        tables,
        unmatched,
    })
}

impl SetDiff {
    /// The largest relative error over the tables.
    pub fn max_rel(&self) -> f64 {
        self.tables
            .iter()
            .map(TableDiff::max_rel)
            .fold(0.0, f64::max)
    }

    /// NaN and infinite texels over the tables.
    pub fn non_finite(&self) -> usize {
        self.tables.iter().map(TableDiff::non_finite).sum()
    }

    /// The report `skylut diff` prints.
    pub fn report(&self) -> String {
        let mut text = format!(
            "A = {}\nB = {}\nrelative error = |a − b| / max(|b|, {:e} × max |b|)\n",
            self.a, self.b, self.relative_floor
        );
        for table in &self.tables {
            text.push_str(&format!(
                "\n{} ({} texels, axes {:?} of sizes {:?})\n",
                table.table,
                table.relative_error.len(),
                table.layout.axes,
                table.layout.size
            ));
            text.push_str("  ch  meaning               max abs     mean abs    rms abs     max rel     mean rel    rms rel     NaN/Inf A  NaN/Inf B\n");
            for channel in &table.channels {
                text.push_str(&format!(
                    "  {:<3} {:<21} {:<11.3e} {:<11.3e} {:<11.3e} {:<11.3e} {:<11.3e} {:<11.3e} {:<10} {}/{}\n",
                    channel.channel,
                    channel.meaning,
                    channel.max_abs,
                    channel.mean_abs,
                    channel.rms_abs,
                    channel.max_rel,
                    channel.mean_rel,
                    channel.rms_rel,
                    format!("{}/{}", channel.nan_a, channel.inf_a),
                    channel.nan_b,
                    channel.inf_b,
                ));
            }
            for channel in table
                .channels
                .iter()
                .filter(|channel| channel.max_rel > 0.0)
            {
                text.push_str(&format!(
                    "  {} max rel at {}; max abs at {}\n",
                    channel.channel,
                    channel.max_rel_at.describe(),
                    channel.max_abs_at.describe()
                ));
            }
        }
        for unmatched in &self.unmatched {
            text.push_str(&format!("\nnot compared: {unmatched}\n"));
        }
        text
    }

    /// Writes one PNG per table (2D) or per depth slice (4D tables, `{table}_slice{k}.png`) of
    /// the relative error on a log scale from 10⁻⁷ (black) to 1 (white); NaN/Inf in magenta.
    /// Returns the files written.
    pub fn write_heatmaps(&self, folder: &Path) -> anyhow::Result<Vec<std::path::PathBuf>> {
        std::fs::create_dir_all(folder)
            .with_context(|| format!("cannot create {}", folder.display()))?;
        let mut written = Vec::new();
        for table in &self.tables {
            let layout = &table.layout;
            let (width, height) = (layout.image_width as usize, layout.slice_height as usize);
            let scale = (256 / width.max(1)).clamp(1, 16);
            for slice in 0..layout.slices as usize {
                let (image_width, image_height) = (width * scale, height * scale);
                let mut pixels = Vec::with_capacity(image_width * image_height * 3);
                for y in 0..image_height {
                    for x in 0..image_width {
                        let index = x / scale + width * (y / scale + height * slice);
                        pixels.extend_from_slice(&heat_colour(table.relative_error[index]));
                    }
                }
                let name = if layout.slices > 1 {
                    format!("{}_slice{slice:03}.png", table.table)
                } else {
                    format!("{}.png", table.table)
                };
                let path = folder.join(name);
                let bytes = crate::files::png_bytes(
                    image_width as u32,
                    image_height as u32,
                    crate::files::PngChannels::Rgb,
                    &pixels,
                )?;
                crate::files::write_atomically(&path, &bytes)
                    .with_context(|| format!("cannot write {}", path.display()))?;
                written.push(path);
            }
        }
        Ok(written)
    }
}

/// A black → red → yellow → white ramp over log10(error) in [−7, 0]; non-finite in magenta.
pub fn heat_colour(relative_error: f32) -> [u8; 3] {
    if !relative_error.is_finite() {
        return [255, 0, 255];
    }
    let t = ((relative_error.max(1e-12).log10() + 7.0) / 7.0).clamp(0.0, 1.0);
    let channel = |start: f32| ((t - start) * 3.0).clamp(0.0, 1.0);
    let to_byte = |value: f32| (value * 255.0).round() as u8;
    [
        to_byte(channel(0.0)),
        to_byte(channel(1.0 / 3.0)),
        to_byte(channel(2.0 / 3.0)),
    ]
}
