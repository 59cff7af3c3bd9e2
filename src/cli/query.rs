//! `skylut query`: radiance and transmittance for given rays as CSV (the sky, or with a
//! `distance_m` the aerial perspective to a point), from the f64 reference
//! (`--reference`) or, once the bake exists, from the tables.

use crate::reference::{self, geometry::direction_from_angles, ReferenceSettings};
use crate::scene::Scene;
use anyhow::{bail, Context};
use glam::DVec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The columns every rays file must have, in this order.
pub const RAY_COLUMNS: [&str; 5] = [
    "altitude_m",
    "view_zenith_deg",
    "view_azimuth_deg",
    "sun_zenith_deg",
    "sun_azimuth_deg",
];

/// The optional column of a rays file after [`RAY_COLUMNS`]: the distance along the ray to the
/// point an aerial-perspective row looks at.
pub const DISTANCE_COLUMN: &str = "distance_m";

/// One ray of a query: the camera's altitude, the view direction and the sun, in the local
/// frame of the camera (azimuths share their origin); with `distance_m`, the aerial perspective
/// to the point that far along the ray instead of the sky.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QueryRay {
    pub altitude_m: f64,
    pub view_zenith_deg: f64,
    pub view_azimuth_deg: f64,
    pub sun_zenith_deg: f64,
    pub sun_azimuth_deg: f64,
    pub distance_m: Option<f64>,
}

impl QueryRay {
    fn values(&self) -> [f64; 5] {
        [
            self.altitude_m,
            self.view_zenith_deg,
            self.view_azimuth_deg,
            self.sun_zenith_deg,
            self.sun_azimuth_deg,
        ]
    }

    /// The row's leading fields as the answer repeats them: the five values, and the distance
    /// (empty where the row has none) when the query has the column.
    fn prefix(&self, with_distance: bool) -> String {
        let mut fields: Vec<String> = self.values().iter().map(f64::to_string).collect();
        if with_distance {
            fields.push(self.distance_m.map(|d| d.to_string()).unwrap_or_default());
        }
        fields.join(",")
    }

    /// Camera position (metres from the centre), view direction and sun direction.
    pub fn geometry(&self, bottom_radius_m: f64) -> (DVec3, DVec3, DVec3) {
        (
            DVec3::new(0.0, 0.0, bottom_radius_m + self.altitude_m),
            direction_from_angles(
                self.view_zenith_deg.to_radians(),
                self.view_azimuth_deg.to_radians(),
            ),
            direction_from_angles(
                self.sun_zenith_deg.to_radians(),
                self.sun_azimuth_deg.to_radians(),
            ),
        )
    }

    fn validate(&self, origin: &str) -> anyhow::Result<()> {
        for ((name, value), (min, max)) in RAY_COLUMNS.iter().zip(self.values()).zip([
            (-1.0e6, 1.0e12),
            (0.0, 180.0),
            (-360.0, 360.0),
            (0.0, 180.0),
            (-360.0, 360.0),
        ]) {
            if !(value.is_finite() && value >= min && value <= max) {
                bail!("{origin}: {name} = {value}: accepted: finite, in [{min}, {max}]");
            }
        }
        if let Some(distance) = self.distance_m {
            if !(distance.is_finite() && (0.0..=1.0e12).contains(&distance)) {
                bail!("{origin}: {DISTANCE_COLUMN} = {distance}: accepted: finite, in [0, 1e12] m");
            }
        }
        Ok(())
    }
}

/// Reads a rays file: a header of [`RAY_COLUMNS`], then one ray per line.
pub fn read_rays(path: &Path) -> anyhow::Result<Vec<QueryRay>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read rays file {}", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty());
    let (_, header) = lines.next().with_context(|| {
        format!(
            "{}: empty rays file (expected the header {})",
            path.display(),
            RAY_COLUMNS.join(",")
        )
    })?;
    let header: Vec<&str> = header.split(',').map(str::trim).collect();
    let with_distance = header.len() == RAY_COLUMNS.len() + 1;
    if header[..header.len().min(RAY_COLUMNS.len())] != RAY_COLUMNS
        || header.len() < RAY_COLUMNS.len()
        || (with_distance && header[RAY_COLUMNS.len()] != DISTANCE_COLUMN)
        || header.len() > RAY_COLUMNS.len() + 1
    {
        bail!(
            "{}:1: header {:?}: accepted: {}, optionally followed by {DISTANCE_COLUMN}",
            path.display(),
            header.join(","),
            RAY_COLUMNS.join(",")
        );
    }
    let columns = header.len();
    let mut rays = Vec::new();
    for (index, line) in lines {
        let origin = format!("{}:{}", path.display(), index + 1);
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != columns {
            bail!(
                "{origin}: {} fields: accepted: exactly {columns} ({})",
                fields.len(),
                header.join(",")
            );
        }
        let distance_m = match fields.get(RAY_COLUMNS.len()) {
            None | Some(&"") => None,
            Some(field) => Some(field.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{origin}: {DISTANCE_COLUMN} = {field:?}: accepted: a number or empty"
                )
            })?),
        };
        let mut values = [0.0; 5];
        for (column, (value, field)) in values.iter_mut().zip(&fields[..5]).enumerate() {
            *value = field.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{origin}: {} = {field:?}: accepted: a number",
                    RAY_COLUMNS[column]
                )
            })?;
        }
        let ray = QueryRay {
            altitude_m: values[0],
            view_zenith_deg: values[1],
            view_azimuth_deg: values[2],
            sun_zenith_deg: values[3],
            sun_azimuth_deg: values[4],
            distance_m,
        };
        ray.validate(&origin)?;
        rays.push(ray);
    }
    Ok(rays)
}

/// Options of `skylut query`.
pub struct QueryOptions {
    pub scene: Option<PathBuf>,
    pub quality: Option<crate::scene::Quality>,
    pub reference: bool,
    pub rays: Option<PathBuf>,
    pub single_ray: [Option<f64>; 5],
    /// The single ray's distance to its point (aerial perspective).
    pub distance_m: Option<f64>,
    pub orders: Option<u32>,
    pub accuracy: u32,
    pub out: Option<PathBuf>,
    /// Answer from the table set in this folder (exported by `bake --out`) instead of baking.
    pub tables: Option<PathBuf>,
}

/// The CSV header of query answers.
pub const OUTPUT_HEADER: &str = "altitude_m,view_zenith_deg,view_azimuth_deg,sun_zenith_deg,sun_azimuth_deg,channel,wavelength_nm,radiance,radiance_error,transmittance";

/// The answers' header: [`OUTPUT_HEADER`], with [`DISTANCE_COLUMN`] after the sun's azimuth
/// when some ray has a distance.
fn output_header(with_distance: bool) -> String {
    if with_distance {
        OUTPUT_HEADER.replacen(",channel,", &format!(",{DISTANCE_COLUMN},channel,"), 1)
    } else {
        OUTPUT_HEADER.to_string()
    }
}

/// Whether any ray of the query has a distance (the answers then carry the column).
fn any_distance(rays: &[QueryRay]) -> bool {
    rays.iter().any(|ray| ray.distance_m.is_some())
}

/// Answers every ray from the reference, as CSV text (header included).
pub fn reference_csv(scene: &Scene, rays: &[QueryRay], settings: ReferenceSettings) -> String {
    let atmosphere = &scene.atmosphere;
    let started = Instant::now();
    let progress =
        ProgressBar::with_draw_target(Some(rays.len() as u64), ProgressDrawTarget::hidden());
    progress.set_style(
        ProgressStyle::with_template("reference {bar:40} {pos}/{len} rays, {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let with_distance = any_distance(rays);
    let rows: Vec<String> = rays
        .par_iter()
        .map(|ray| {
            let (camera, view, sun) = ray.geometry(atmosphere.bottom_radius_m);
            let answer = match ray.distance_m {
                Some(distance) => {
                    reference::radiance_to_point(atmosphere, camera, view, sun, distance, settings)
                }
                None => reference::radiance(atmosphere, camera, view, sun, settings),
            };
            // Show the bar only for runs longer than a second.
            if progress.is_hidden() && started.elapsed().as_secs_f64() > 1.0 {
                progress.set_draw_target(ProgressDrawTarget::stderr());
            }
            progress.inc(1);
            let prefix = ray.prefix(with_distance);
            (0..atmosphere.channel_count())
                .map(|channel| {
                    format!(
                        "{prefix},{channel},{},{:e},{:e},{:e}\n",
                        atmosphere.wavelengths_nm[channel],
                        answer.radiance[channel],
                        answer.radiance_error[channel],
                        answer.transmittance[channel]
                    )
                })
                .collect()
        })
        .collect();
    progress.finish_and_clear();
    let mut csv = output_header(with_distance);
    csv.push('\n');
    rows.iter().for_each(|row| csv.push_str(row));
    csv
}

/// Answers every ray from tables baked for the scene (its `[bake]` settings; `orders` replaces
/// the scene's scattering orders), as CSV text. `radiance_error` is NaN: tables carry no error
/// estimate.
pub fn tables_csv(scene: &Scene, rays: &[QueryRay], orders: Option<u32>) -> anyhow::Result<String> {
    let context = crate::gpu::GpuContext::new()?;
    let mut settings = crate::bake::BakeSettings::from_scene(scene);
    if let Some(orders) = orders {
        settings.scattering_orders = orders.min(crate::bake::convergence::MAX_SCATTERING_ORDERS);
        settings.orders_tolerance = None;
    }
    let mut baker = crate::bake::Baker::new(&context)?;
    let mut bar = super::progress::BakeBar::new("bake");
    let report = baker.bake_observed(&context, &scene.atmosphere, &settings, &mut |step| {
        bar.observe(step)
    })?;
    bar.finish();
    eprintln!(
        "baked {} node(s) in {:.1} ms of GPU passes on {}",
        report.nodes().len(),
        report.total_milliseconds(),
        context.adapter
    );
    let tables = crate::lut::LutData::read_back(&context, &baker, &scene.atmosphere)?;
    Ok(sample_csv(&tables, &scene.atmosphere, rays))
}

/// Answers every ray from `tables` (baked for `atmosphere`, or imported with `--tables` and
/// its manifest's atmosphere), as CSV text.
pub fn sample_csv(
    tables: &crate::lut::LutData,
    atmosphere: &crate::atmosphere::Atmosphere,
    rays: &[QueryRay],
) -> String {
    let bottom_radius_m = atmosphere.bottom_radius_m;
    let with_distance = any_distance(rays);
    let mut csv = output_header(with_distance);
    csv.push('\n');
    for ray in rays {
        let (camera, view, sun) = ray.geometry(bottom_radius_m);
        let (radiance, transmittance) = match ray.distance_m {
            Some(distance) => tables.radiance_to_point(atmosphere, camera, view, sun, distance),
            None => tables.sky_radiance(camera, view, sun),
        };
        let prefix = ray.prefix(with_distance);
        for channel in 0..tables.channels {
            csv.push_str(&format!(
                "{prefix},{channel},{},{:e},NaN,{:e}\n",
                tables.wavelengths_nm[channel], radiance[channel], transmittance[channel]
            ));
        }
    }
    csv
}

pub fn run(options: QueryOptions) -> anyhow::Result<std::process::ExitCode> {
    let scene = crate::scene::load_with_quality(options.scene.as_deref(), options.quality)?;
    let rays = match (&options.rays, options.single_ray) {
        (Some(path), single) if single.iter().any(Option::is_some) || options.distance_m.is_some() => bail!("give either --rays {} or the single-ray options, not both", path.display()),
        (Some(path), _) => read_rays(path)?,
        (None, [Some(altitude_m), Some(view_zenith_deg), Some(view_azimuth_deg), Some(sun_zenith_deg), Some(sun_azimuth_deg)]) => {
            let ray = QueryRay { altitude_m, view_zenith_deg, view_azimuth_deg, sun_zenith_deg, sun_azimuth_deg, distance_m: options.distance_m };
            ray.validate("the command line")?;
            vec![ray]
        }
        (None, _) => bail!("give --rays FILE.csv, or all of --altitude-m --view-zenith-deg --view-azimuth-deg --sun-zenith-deg --sun-azimuth-deg"),
    };
    if let Some(orders) = options.orders {
        if orders == 0 || orders > 1000 {
            bail!("--orders = {orders}: accepted: an integer in [1, 1000]");
        }
    }
    if options.accuracy > 3 {
        bail!("--accuracy = {}: accepted: 0, 1, 2 or 3", options.accuracy);
    }
    if options.tables.is_some()
        && (options.reference || options.scene.is_some() || options.orders.is_some())
    {
        bail!("--tables answers from the exported set alone: give it without a scene, --reference or --orders");
    }
    let csv = if let Some(folder) = &options.tables {
        let files = super::progress::FileBar::new("import");
        let set = crate::lut::files::import_observed(folder, &mut |file| files.observe(file))?;
        files.finish();
        sample_csv(&set.data, &set.provenance.atmosphere, &rays)
    } else if options.reference {
        reference_csv(
            &scene,
            &rays,
            ReferenceSettings::with_accuracy(options.accuracy, options.orders),
        )
    } else {
        tables_csv(&scene, &rays, options.orders)?
    };
    match &options.out {
        Some(path) => crate::files::write_atomically(path, csv.as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?,
        None => print!("{csv}"),
    }
    Ok(std::process::ExitCode::SUCCESS)
}
