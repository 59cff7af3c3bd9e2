//! The sweep written out: `results.csv` (one row per configuration, every knob, time and error),
//! `report.md` (sorted by time, the Pareto front marked, what each knob costs, the presets the
//! front suggests, the sky techniques) and, through `plot`, `accuracy_vs_time.png` and
//! `techniques.png`.

use super::errors::{ClassErrors, RayClass};
use super::{Knob, Measured, Sweep};
use crate::units::mebibytes;
use std::fmt::Write;

/// Today's date (UTC), YYYY-MM-DD, from the system clock (Hinnant's days-to-civil algorithm).
pub fn today() -> String {
    let seconds = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |elapsed| elapsed.as_secs()) as i64;
    let days = seconds.div_euclid(86_400) + 719_468;
    let era = days.div_euclid(146_097);
    let day_of_era = days - era * 146_097;
    let year_of_era =
        (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let month_index = (5 * day_of_year + 2) / 153;
    let day = day_of_year - (153 * month_index + 2) / 5 + 1;
    let month = if month_index < 10 {
        month_index + 3
    } else {
        month_index - 9
    };
    let year = year_of_era + era * 400 + (month <= 2) as i64;
    format!("{year:04}-{month:02}-{day:02}")
}

/// Indices of the configurations on the Pareto front of (bake time, headline error): none other
/// is at least as fast and at least as accurate, and better in one. Sorted by time.
pub fn pareto_front(results: &[Measured]) -> Vec<usize> {
    let point = |m: &Measured| (m.bake.total, m.errors.headline());
    let mut front: Vec<usize> = (0..results.len())
        .filter(|&i| {
            let (time, error) = point(&results[i]);
            time.is_finite()
                && error.is_finite()
                && !results.iter().any(|other| {
                    let (other_time, other_error) = point(other);
                    other_time <= time
                        && other_error <= error
                        && (other_time < time || other_error < error)
                })
        })
        .collect();
    front.sort_by(|&a, &b| results[a].bake.total.total_cmp(&results[b].bake.total));
    front
}

/// The rule the quality presets are chosen by, over a sweep's configurations:
/// - `fast`: the fastest bake whose error (main rays, worst channel's RMS) is under 3 %;
/// - `balanced`: the fastest under 1.5 % whose horizon and twilight errors are under 3 % too;
/// - `reference-grade`: the lowest error among those with horizon and twilight under 3 %.
///
/// (Issue 8 suggested 3 %, 1 % and 0.2 %; on the full sweep here nothing reached 1 %, and 0.2 %
/// is below the level-1 reference's own noise, so the last two are set where the front is.)
pub fn suggested_presets(results: &[Measured]) -> Vec<(&'static str, String, Option<usize>)> {
    let time = |i: &usize| results[*i].bake.total;
    let error = |i: &usize| results[*i].errors.headline();
    let edges_under = |i: &usize, limit: f64| {
        results[*i].errors.horizon.worst_rms() < limit
            && results[*i].errors.twilight.worst_rms() < limit
    };
    let all = || 0..results.len();
    let fast = all()
        .filter(|i| error(i) < 0.03)
        .min_by(|a, b| time(a).total_cmp(&time(b)));
    let balanced = all()
        .filter(|i| error(i) < 0.015 && edges_under(i, 0.03))
        .min_by(|a, b| time(a).total_cmp(&time(b)));
    let reference = all()
        .filter(|i| edges_under(i, 0.03))
        .min_by(|a, b| error(a).total_cmp(&error(b)));
    vec![
        ("fast", "error under 3 %".to_string(), fast),
        (
            "balanced",
            "error under 1.5 %, horizon and twilight under 3 %".to_string(),
            balanced,
        ),
        (
            "reference-grade",
            "lowest error with horizon and twilight under 3 %".to_string(),
            reference,
        ),
    ]
}

fn size2(size: [u32; 2]) -> String {
    format!("{}x{}", size[0], size[1])
}

fn size4(size: [u32; 4]) -> String {
    format!("{}x{}x{}x{}", size[0], size[1], size[2], size[3])
}

fn quoted(text: &str) -> String {
    format!("\"{}\"", text.replace('"', "\"\""))
}

/// Every column of `results.csv`, in order.
pub fn csv_columns() -> Vec<String> {
    let mut columns: Vec<String> = [
        "configuration",
        "knob",
        "technique",
        "orders",
        "precision",
        "mie_in_alpha",
        "transmittance_size",
        "transmittance_samples",
        "scattering_size",
        "scattering_samples",
        "density_directions",
        "irradiance_size",
        "transfer_size",
        "max_sun_zenith_deg",
        "bake_ms",
        "bake_ratio",
        "transmittance_ms",
        "single_scattering_ms",
        "multiple_scattering_ms",
        "transfer_ms",
        "publish_ms",
        "frame_ms",
        "frame_ratio",
        "frame_width",
        "frame_height",
        "table_bytes",
        "device_bytes",
    ]
    .iter()
    .map(|name| name.to_string())
    .collect();
    for class in RayClass::ALL {
        let name = class.name();
        columns.push(format!("{name}_rays"));
        for statistic in ["rms", "p99", "max"] {
            for channel in ["r", "g", "b"] {
                columns.push(format!("{name}_{statistic}_{channel}"));
            }
        }
        for suffix in ["luminance_rms", "luminance_max", "reference_noise_rms"] {
            columns.push(format!("{name}_{suffix}"));
        }
    }
    for name in [
        "transmittance_rms",
        "transmittance_max",
        "rays_left_out",
        "pareto",
        "wavelengths",
        "spectral_rays",
        "spectral_xyz_rms",
        "spectral_xyz_max",
        "spectral_luminance_rms",
        "spectral_chromaticity_rms",
        "view_steps",
        "light_steps",
        "sky_frame_ms",
        "sky_frame_ratio",
        "aerial_volume_size",
        "aerial_frame_ms",
        "aerial_frame_ratio",
        "timing_source",
        "runs",
        "ray_set",
        "rays",
        "reference_accuracy",
        "adapter",
        "date",
    ] {
        columns.push(name.to_string());
    }
    columns
}

/// What names a technique's row and what its bake cost, next to the baseline's bake.
struct TechniqueColumns<'a> {
    name: &'a str,
    knob: &'a str,
    id: &'a str,
    /// Whether it reads the 4D tables (and so every table size of the baseline).
    reads_tables: bool,
    bake_ms: f64,
    baseline_bake_ms: f64,
    table_bytes: u64,
}

/// A CSV row filled by column name; the columns never set are NaN.
struct NamedRow<'a> {
    columns: &'a [String],
    fields: Vec<String>,
}

impl<'a> NamedRow<'a> {
    fn new(columns: &'a [String]) -> NamedRow<'a> {
        NamedRow {
            columns,
            fields: vec!["NaN".to_string(); columns.len()],
        }
    }

    fn set(&mut self, name: &str, value: String) {
        if let Some(index) = self.columns.iter().position(|column| column == name) {
            self.fields[index] = value;
        }
    }

    /// The columns every row shares: the sweep's timing, runs, reference, adapter and date.
    fn set_sweep(&mut self, sweep: &Sweep) {
        self.set("timing_source", quoted(sweep.timing_source.label()));
        self.set("runs", sweep.runs.to_string());
        self.set("reference_accuracy", sweep.reference.accuracy.to_string());
        self.set("adapter", quoted(&sweep.adapter));
        self.set("date", sweep.date.clone());
    }

    /// The columns of a technique's row: its name, knob, bake and tables (`technique`), what it
    /// reads of the baseline's `settings` (every table size when it reads the 4D tables), its
    /// errors, and the sweep's.
    fn set_technique(
        &mut self,
        sweep: &Sweep,
        settings: &crate::bake::BakeSettings,
        technique: TechniqueColumns,
        errors: &super::errors::Errors,
    ) {
        let reads_tables = technique.reads_tables;
        self.set("configuration", quoted(technique.name));
        self.set("knob", quoted(technique.knob));
        self.set("technique", quoted(technique.id));
        self.set("bake_ms", technique.bake_ms.to_string());
        self.set(
            "bake_ratio",
            (technique.bake_ms / technique.baseline_bake_ms).to_string(),
        );
        self.set("table_bytes", technique.table_bytes.to_string());
        self.set(
            "orders",
            if reads_tables {
                settings.scattering_orders.to_string()
            } else {
                "NaN".to_string()
            },
        );
        self.set("precision", quoted("f32"));
        self.set("mie_in_alpha", "false".to_string());
        self.set("transmittance_size", size2(settings.transmittance_size));
        self.set(
            "transmittance_samples",
            settings.transmittance_samples.to_string(),
        );
        if reads_tables {
            self.set("scattering_size", size4(settings.scattering_size));
            self.set(
                "scattering_samples",
                settings.scattering_samples.to_string(),
            );
            self.set(
                "density_directions",
                settings.density_directions.to_string(),
            );
            self.set("irradiance_size", size2(settings.irradiance_size));
        }
        self.set("transfer_size", size2(settings.transfer_size));
        self.set("frame_width", sweep.width.to_string());
        self.set("frame_height", sweep.height.to_string());
        for class in RayClass::ALL {
            let name = class.name();
            let class_errors = errors.class(class);
            self.set(&format!("{name}_rays"), class_errors.rays.to_string());
            for (statistic, values) in [
                ("rms", class_errors.rms),
                ("p99", class_errors.p99),
                ("max", class_errors.max),
            ] {
                for (channel, value) in ["r", "g", "b"].iter().zip(values) {
                    self.set(&format!("{name}_{statistic}_{channel}"), value.to_string());
                }
            }
            self.set(
                &format!("{name}_luminance_rms"),
                class_errors.luminance_rms.to_string(),
            );
            self.set(
                &format!("{name}_luminance_max"),
                class_errors.luminance_max.to_string(),
            );
            self.set(
                &format!("{name}_reference_noise_rms"),
                class_errors.reference_noise_rms.to_string(),
            );
        }
        self.set("transmittance_rms", errors.transmittance_rms.to_string());
        self.set("transmittance_max", errors.transmittance_max.to_string());
        self.set("rays_left_out", errors.left_out.to_string());
        self.set("pareto", "false".to_string());
        self.set("wavelengths", "3".to_string());
        self.set_sweep(sweep);
    }

    fn line(&self) -> String {
        format!("{}\n", self.fields.join(","))
    }
}

/// `results.csv`: one row per configuration; errors are fractions (0.01 = 1 %), times
/// milliseconds, ratios to the baseline measured in the same run.
pub fn csv(sweep: &Sweep) -> String {
    let front = pareto_front(&sweep.results);
    let baseline = &sweep.results[sweep.baseline.min(sweep.results.len().saturating_sub(1))];
    let mut text = csv_columns().join(",");
    text.push('\n');
    for (index, measured) in sweep.results.iter().enumerate() {
        let configuration = &measured.configuration;
        let settings = &configuration.settings;
        let mut fields: Vec<String> = vec![
            quoted(&configuration.name),
            quoted(configuration.knob.name()),
            quoted("bruneton-4d"),
            settings.scattering_orders.to_string(),
            quoted(configuration.precisions.name()),
            settings.mie_in_alpha.to_string(),
            size2(settings.transmittance_size),
            settings.transmittance_samples.to_string(),
            size4(settings.scattering_size),
            settings.scattering_samples.to_string(),
            settings.density_directions.to_string(),
            size2(settings.irradiance_size),
            size2(settings.transfer_size),
            settings.max_sun_zenith_deg.to_string(),
            measured.bake.total.to_string(),
            (measured.bake.total / baseline.bake.total).to_string(),
            measured.bake.transmittance.to_string(),
            measured.bake.single_scattering.to_string(),
            measured.bake.multiple_scattering.to_string(),
            measured.bake.transfer.to_string(),
            measured.bake.publish.to_string(),
            measured.frame_ms.to_string(),
            (measured.frame_ms / baseline.frame_ms).to_string(),
            sweep.width.to_string(),
            sweep.height.to_string(),
            measured.table_bytes.to_string(),
            measured.device_bytes.to_string(),
        ];
        for class in RayClass::ALL {
            let errors = measured.errors.class(class);
            fields.push(errors.rays.to_string());
            for values in [errors.rms, errors.p99, errors.max] {
                fields.extend(values.iter().map(|value| value.to_string()));
            }
            fields.extend(
                [
                    errors.luminance_rms,
                    errors.luminance_max,
                    errors.reference_noise_rms,
                ]
                .iter()
                .map(|value| value.to_string()),
            );
        }
        fields.extend([
            measured.errors.transmittance_rms.to_string(),
            measured.errors.transmittance_max.to_string(),
            measured.errors.left_out.to_string(),
            front.contains(&index).to_string(),
            // The knob groups bake the scene's RGB atmosphere.
            "3".to_string(),
        ]);
        fields.extend(["NaN"; 5].map(String::from));
        // The table rows have no march steps, no sky-only frame and no aerial-perspective volume.
        fields.extend(["0", "0", "NaN", "NaN", "NaN", "NaN", "NaN"].map(String::from));
        fields.extend([
            quoted(sweep.timing_source.label()),
            sweep.runs.to_string(),
            quoted(&format!("{:?}", sweep.set).to_lowercase()),
            sweep.rays.to_string(),
            sweep.reference.accuracy.to_string(),
            quoted(&sweep.adapter),
            sweep.date.clone(),
        ]);
        text.push_str(&fields.join(","));
        text.push('\n');
    }
    // Spectral bakes: the baseline's settings at N wavelengths; their error is the colour's,
    // against the 40-wavelength reference, so the RGB error columns are NaN.
    let columns = csv_columns();
    for spectral in &sweep.spectral {
        let mut row = NamedRow::new(&columns);
        let settings = &baseline.configuration.settings;
        let mut set = |name: &str, value: String| row.set(name, value);
        set(
            "configuration",
            quoted(&format!("{} wavelengths", spectral.wavelengths)),
        );
        set("knob", quoted(Knob::Wavelengths.name()));
        set("technique", quoted("bruneton-4d"));
        set("orders", settings.scattering_orders.to_string());
        set("precision", quoted("f32"));
        set(
            "mie_in_alpha",
            (settings.mie_in_alpha && spectral.wavelengths <= 3).to_string(),
        );
        set("transmittance_size", size2(settings.transmittance_size));
        set(
            "transmittance_samples",
            settings.transmittance_samples.to_string(),
        );
        set("scattering_size", size4(settings.scattering_size));
        set(
            "scattering_samples",
            settings.scattering_samples.to_string(),
        );
        set(
            "density_directions",
            settings.density_directions.to_string(),
        );
        set("irradiance_size", size2(settings.irradiance_size));
        set("transfer_size", size2(settings.transfer_size));
        set(
            "max_sun_zenith_deg",
            settings.max_sun_zenith_deg.to_string(),
        );
        set("bake_ms", spectral.bake.total.to_string());
        set(
            "bake_ratio",
            (spectral.bake.total / baseline.bake.total).to_string(),
        );
        set("transmittance_ms", spectral.bake.transmittance.to_string());
        set(
            "single_scattering_ms",
            spectral.bake.single_scattering.to_string(),
        );
        set(
            "multiple_scattering_ms",
            spectral.bake.multiple_scattering.to_string(),
        );
        set("transfer_ms", spectral.bake.transfer.to_string());
        set("publish_ms", spectral.bake.publish.to_string());
        set("table_bytes", spectral.table_bytes.to_string());
        set(
            "device_bytes",
            (spectral.bakes as u64 * spectral.device_bytes).to_string(),
        );
        set("pareto", "false".to_string());
        set("wavelengths", spectral.wavelengths.to_string());
        set("spectral_rays", spectral.rays.to_string());
        set("spectral_xyz_rms", spectral.xyz_rms.to_string());
        set("spectral_xyz_max", spectral.xyz_max.to_string());
        set("spectral_luminance_rms", spectral.luminance_rms.to_string());
        set(
            "spectral_chromaticity_rms",
            spectral.chromaticity_rms.to_string(),
        );
        set("ray_set", quoted("sunset"));
        row.set_sweep(sweep);
        text.push_str(&row.line());
    }
    // Sky techniques on the baseline's bake (Mie apart): their time is the sky-only frame's; the
    // bake is that of the tables each reads.
    let tables_frame = technique_baseline_frame(sweep);
    for measured in &sweep.techniques {
        let mut row = NamedRow::new(&columns);
        let technique = measured.technique;
        let (view_steps, light_steps) = technique.steps();
        let columns = TechniqueColumns {
            name: &technique.name(),
            knob: "technique",
            id: technique.id(),
            reads_tables: technique.letter() == 'a',
            bake_ms: measured.bake_ms,
            baseline_bake_ms: baseline.bake.total,
            table_bytes: measured.table_bytes,
        };
        row.set_technique(
            sweep,
            &baseline.configuration.settings,
            columns,
            &measured.errors,
        );
        let mut set = |name: &str, value: String| row.set(name, value);
        set("view_steps", view_steps.to_string());
        set("light_steps", light_steps.to_string());
        set("sky_frame_ms", measured.sky_frame_ms.to_string());
        set(
            "sky_frame_ratio",
            (measured.sky_frame_ms / tables_frame).to_string(),
        );
        set(
            "ray_set",
            quoted(&format!("{:?}", sweep.set).to_lowercase()),
        );
        set("rays", sweep.rays.to_string());
        text.push_str(&row.line());
    }
    // Aerial-perspective techniques on the same bake, over the aerial rays: their errors are the
    // in-scattering's (in the radiance columns) and the transmittance's between camera and point;
    // their time is a frame's aerial perspective.
    let aerial_frame = aerial_baseline_frame(sweep);
    let aerial_rays = sweep
        .aerial_reference
        .as_ref()
        .map_or(0, |reference| reference.rays.len());
    for measured in &sweep.aerial {
        let mut row = NamedRow::new(&columns);
        let technique = measured.technique;
        let columns = TechniqueColumns {
            name: &technique.name(),
            knob: "aerial perspective",
            id: technique.id(),
            reads_tables: technique == super::techniques::AerialTechnique::Tables,
            bake_ms: measured.bake_ms,
            baseline_bake_ms: baseline.bake.total,
            table_bytes: measured.table_bytes,
        };
        row.set_technique(
            sweep,
            &baseline.configuration.settings,
            columns,
            &measured.errors,
        );
        let mut set = |name: &str, value: String| row.set(name, value);
        if let super::techniques::AerialTechnique::Volume {
            size,
            steps_per_slice,
        } = technique
        {
            set(
                "aerial_volume_size",
                quoted(&format!("{}x{}x{}", size[0], size[1], size[2])),
            );
            set("view_steps", steps_per_slice.to_string());
        }
        if let super::techniques::AerialTechnique::March { steps }
        | super::techniques::AerialTechnique::DensityMarch { steps } = technique
        {
            set("view_steps", steps.to_string());
        }
        set("aerial_frame_ms", measured.frame_ms.to_string());
        set(
            "aerial_frame_ratio",
            (measured.frame_ms / aerial_frame).to_string(),
        );
        set("ray_set", quoted("aerial"));
        set("rays", aerial_rays.to_string());
        text.push_str(&row.line());
    }
    text
}

/// The aerial-perspective frame time of technique (a), what the others' are divided by (NaN
/// without it).
fn aerial_baseline_frame(sweep: &Sweep) -> f64 {
    sweep
        .aerial
        .iter()
        .find(|m| m.technique == super::techniques::AerialTechnique::Tables)
        .map_or(f64::NAN, |m| m.frame_ms)
}

/// The sky-only frame time of technique (a) in the technique sweep, what the other techniques'
/// frame times are divided by (NaN without it).
fn technique_baseline_frame(sweep: &Sweep) -> f64 {
    sweep
        .techniques
        .iter()
        .find(|m| m.technique == super::techniques::Technique::Tables)
        .map_or(f64::NAN, |m| m.sky_frame_ms)
}

fn percent(value: f64) -> String {
    if value.is_finite() {
        format!("{:.2}", value * 100.0)
    } else {
        "—".to_string()
    }
}

fn rgb(values: [f64; 3]) -> String {
    values
        .iter()
        .map(|value| percent(*value))
        .collect::<Vec<_>>()
        .join(" / ")
}

fn worst(values: [f64; 3]) -> f64 {
    values.iter().copied().fold(f64::NAN, f64::max)
}

/// One line per member of `knob` against the baseline: what it costs and what it buys.
fn knob_paragraph(sweep: &Sweep, knob: Knob) -> Option<String> {
    let baseline = &sweep.results[sweep.baseline];
    let members: Vec<&Measured> = sweep
        .results
        .iter()
        .filter(|m| m.configuration.knob == knob)
        .collect();
    if members.is_empty() {
        return None;
    }
    let mut text = format!(
        "**{}.** Against the baseline ({:.1} ms, {} %):",
        knob.name(),
        baseline.bake.total,
        percent(baseline.errors.headline())
    );
    for m in members {
        let _ = write!(
            text,
            " {}: bake ×{:.2}, {:.2} MiB of tables, error {} % (horizon {} %, twilight {} %, transmittance {} %);",
            m.configuration.name,
            m.bake.total / baseline.bake.total,
            mebibytes(m.table_bytes),
            percent(m.errors.headline()),
            percent(judged_rms(&m.errors.horizon)),
            percent(judged_rms(&m.errors.twilight)),
            percent(m.errors.transmittance_rms)
        );
    }
    text.pop();
    text.push('.');
    Some(text)
}

/// `report.md`.
pub fn markdown(sweep: &Sweep) -> String {
    let front = pareto_front(&sweep.results);
    let baseline = &sweep.results[sweep.baseline];
    let mut text = String::new();
    let _ = writeln!(text, "# What accuracy costs in time\n");
    let _ = writeln!(
        text,
        "Adapter **{}**, {}; times from {}, median of {} runs; frames {} × {}. Error: relative sky radiance against the f64 reference (accuracy level {}, {}) over the {} ray set ({} rays, {} left out of every configuration's figures as dark or too noisy in the reference). \"Error\" is the worst channel's RMS over the main rays (sun up, view more than 1° from the horizon); horizon rays (within 1°) and twilight rays (sun zenith 90–95°) have their own columns. Every configuration in the first table is technique (a), the Bruneton 4D in-scatter table; the other techniques have a section of their own.\n",
        sweep.adapter,
        sweep.date,
        sweep.timing_source.label(),
        sweep.runs,
        sweep.width,
        sweep.height,
        sweep.reference.accuracy,
        if sweep.reference_cached { "cached".to_string() } else { format!("computed in {:.0} s", sweep.reference.seconds) },
        format!("{:?}", sweep.set).to_lowercase(),
        sweep.rays,
        baseline.errors.left_out
    );
    let _ = writeln!(text, "Reference noise (RMS of its relative standard error over the main rays): {} %; errors near it cannot be told apart.\n", percent(baseline.errors.main.reference_noise_rms));
    let _ = writeln!(text, "| configuration | bake (ms) | × baseline | frame (ms) | tables (MiB) | error RGB RMS (%) | p99 (%) | max (%) | luminance RMS (%) | horizon RMS (%) | twilight RMS (%) | transmittance RMS (%) | front |");
    let _ = writeln!(
        text,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let mut order: Vec<usize> = (0..sweep.results.len()).collect();
    order.sort_by(|&a, &b| {
        sweep.results[a]
            .bake
            .total
            .total_cmp(&sweep.results[b].bake.total)
    });
    for index in order {
        let m = &sweep.results[index];
        let main: &ClassErrors = &m.errors.main;
        let _ = writeln!(
            text,
            "| {} | {:.1} | {:.2} | {:.1} | {:.2} | {} | {} | {} | {} | {} | {} | {} | {} |",
            m.configuration.name,
            m.bake.total,
            m.bake.total / baseline.bake.total,
            m.frame_ms,
            mebibytes(m.table_bytes),
            rgb(main.rms),
            percent(worst(main.p99)),
            percent(worst(main.max)),
            percent(main.luminance_rms),
            percent(m.errors.horizon.worst_rms()),
            percent(m.errors.twilight.worst_rms()),
            percent(m.errors.transmittance_rms),
            if front.contains(&index) { "●" } else { "" }
        );
    }
    let _ = writeln!(text, "\n## The Pareto front (bake time against error)\n");
    for &index in &front {
        let m = &sweep.results[index];
        let _ = writeln!(
            text,
            "- {}: {:.1} ms, {} %",
            m.configuration.name,
            m.bake.total,
            percent(m.errors.headline())
        );
    }
    let _ = writeln!(text, "\n## What each knob costs\n");
    let baseline_settings = &baseline.configuration.settings;
    let _ = writeln!(
        text,
        "Baseline: scattering {} (ν, μs, μ, r), transmittance {} with {} samples, irradiance {}, {} scattering samples, {} density directions, {} orders, f32, Mie apart.\n",
        size4(baseline_settings.scattering_size),
        size2(baseline_settings.transmittance_size),
        baseline_settings.transmittance_samples,
        size2(baseline_settings.irradiance_size),
        baseline_settings.scattering_samples,
        baseline_settings.density_directions,
        baseline_settings.scattering_orders
    );
    for knob in [
        Knob::Orders,
        Knob::ScatteringSize,
        Knob::TransmittanceSize,
        Knob::IrradianceSize,
        Knob::TransmittanceSamples,
        Knob::ScatteringSamples,
        Knob::DensityDirections,
        Knob::Precision,
        Knob::MieInAlpha,
        Knob::Combined,
    ] {
        if let Some(paragraph) = knob_paragraph(sweep, knob) {
            let _ = writeln!(text, "{paragraph}\n");
        }
    }
    let _ = writeln!(text, "f16 rows are bakes of their own: the f32 bake, then its tables published as f16 (the `publish` passes, in the bake time), read back for the errors and sampled as f16 textures by the shading pass for the frame time.\n");
    let _ = writeln!(text, "## Wavelengths\n");
    match &sweep.spectral_note {
        Some(note) => {
            let _ = writeln!(text, "{note}\n");
        }
        None if sweep.spectral.is_empty() => {
            let _ = writeln!(text, "No spectral bakes in this sweep.\n");
        }
        None => {
            let _ = writeln!(text, "The spectral earth (`bench::spectral`) baked at N wavelengths with the baseline's settings (⌈N/4⌉ bakes of four channels; 3 = the RGB wavelengths 680, 550, 440 nm), its samples taken to CIE XYZ, against a 40-wavelength reference over {} sunset rays (camera on the ground, sun zenith 80–90°). Error: the largest relative error of X, Y and Z per ray.\n", sweep.spectral.first().map_or(0, |s| s.rays));
            let _ = writeln!(text, "| wavelengths | bakes | bake (ms) | × baseline | tables (MiB) | XYZ RMS (%) | XYZ max (%) | luminance RMS (%) | chromaticity RMS (Δxy) |\n|---|---|---|---|---|---|---|---|---|");
            for s in &sweep.spectral {
                let _ = writeln!(
                    text,
                    "| {} | {} | {:.1} | {:.2} | {:.2} | {} | {} | {} | {:.4} |",
                    s.wavelengths,
                    s.bakes,
                    s.bake.total,
                    s.bake.total / baseline.bake.total,
                    mebibytes(s.table_bytes),
                    percent(s.xyz_rms),
                    percent(s.xyz_max),
                    percent(s.luminance_rms),
                    s.chromaticity_rms
                );
            }
            let _ = writeln!(text);
        }
    }
    let _ = writeln!(text, "## Techniques\n");
    if sweep.techniques.is_empty() {
        let _ = writeln!(text, "No sky techniques in this sweep.\n");
    } else {
        let tables_frame = technique_baseline_frame(sweep);
        let _ = writeln!(
            text,
            "Each technique computes the sky on the GPU (`shaders/bench/sky_techniques.wgsl`) from the baseline's bake (Mie apart), for the same rays against the same reference, and over every pixel of a {} × {} frame of the scene's camera: sky only, in the same pass for every technique, so these frame times compare with each other, not with the renderer's frames above. Bake: the passes of the tables the technique reads, from the baseline's bake; (b)'s sky-view table is built per frame, so its build is in the frame time (and, for the rays, built once per camera altitude and sun zenith of the ray set). (b)'s aerial-perspective volume is measured below, on rays of its own.\n",
            sweep.width, sweep.height
        );
        let _ = writeln!(text, "| technique | tables read | bake (ms) | sky frame (ms) | × (a) | tables (MiB) | error RGB RMS (%) | p99 (%) | max (%) | luminance RMS (%) | horizon RMS (%) | twilight RMS (%) |\n|---|---|---|---|---|---|---|---|---|---|---|---|");
        for m in &sweep.techniques {
            let main = &m.errors.main;
            let _ = writeln!(
                text,
                "| {} | {} | {:.1} | {:.2} | {:.2} | {:.2} | {} | {} | {} | {} | {} | {} |",
                m.technique.name(),
                m.technique.tables(),
                m.bake_ms,
                m.sky_frame_ms,
                m.sky_frame_ms / tables_frame,
                mebibytes(m.table_bytes),
                rgb(main.rms),
                percent(worst(main.p99)),
                percent(worst(main.max)),
                percent(main.luminance_rms),
                percent(m.errors.horizon.worst_rms()),
                percent(m.errors.twilight.worst_rms())
            );
        }
        let _ = writeln!(text);
    }
    aerial_section(&mut text, sweep);
    let _ = writeln!(text, "## Presets the front suggests\n");
    for (name, rule, best) in suggested_presets(&sweep.results) {
        match best {
            Some(index) => {
                let m = &sweep.results[index];
                let _ = writeln!(
                    text,
                    "- `{name}` ({rule}): {}, {:.1} ms, {} % (horizon {} %, twilight {} %)",
                    m.configuration.name,
                    m.bake.total,
                    percent(m.errors.headline()),
                    percent(m.errors.horizon.worst_rms()),
                    percent(m.errors.twilight.worst_rms())
                );
            }
            None => {
                let _ = writeln!(text, "- `{name}` ({rule}): no configuration of this sweep");
            }
        }
    }
    text
}

/// The worst channel's RMS of a class, NaN (shown as a dash) when the reference judged none of
/// its rays.
fn judged_rms(errors: &super::errors::ClassErrors) -> f64 {
    if errors.rays == 0 {
        f64::NAN
    } else {
        errors.worst_rms()
    }
}

/// The report's aerial-perspective section.
fn aerial_section(text: &mut String, sweep: &Sweep) {
    let _ = writeln!(text, "## Aerial perspective\n");
    let Some(reference) = &sweep.aerial_reference else {
        let _ = writeln!(text, "No aerial-perspective techniques in this sweep.\n");
        return;
    };
    let left_out = sweep.aerial.first().map_or(0, |m| m.errors.left_out);
    let _ = writeln!(
        text,
        "The light between the camera and a point in front of it: the in-scattering and the transmittance, against the f64 reference's (`reference::radiance_to_point`: single scattering over the stretch by quadrature, the higher orders by Monte Carlo paths whose first event lies on it; accuracy level {}), over {} aerial rays ({} left out as dark or too noisy; cameras on the ground and at 1 km, points 1 to 30 km away, `bench::rays::aerial_rays`). Each technique runs on the baseline's bake (Mie apart); its frame time is the aerial perspective of every pixel of a {} × {} frame of the scene's camera, each pixel's point at {} km or where its ray leaves the atmosphere or meets the ground, whichever is nearer (for (b), the volume's build included). \"Error\" is the worst channel's RMS of the in-scattering over the main rays; horizon (view within 1° of the horizon) and twilight (sun zenith 90–95°) have their own columns.\n",
        reference.accuracy,
        reference.rays.len(),
        left_out,
        sweep.width,
        sweep.height,
        super::techniques::AERIAL_DEPTH_KM
    );
    let aerial_frame = aerial_baseline_frame(sweep);
    let _ = writeln!(text, "| technique | frame (ms) | × (a) | tables (MiB) | in-scattering RGB RMS (%) | p99 (%) | max (%) | horizon RMS (%) | twilight RMS (%) | transmittance RMS (%) |\n|---|---|---|---|---|---|---|---|---|---|");
    for m in &sweep.aerial {
        let main = &m.errors.main;
        let _ = writeln!(
            text,
            "| {} | {:.2} | {:.2} | {:.2} | {} | {} | {} | {} | {} | {} |",
            m.technique.name(),
            m.frame_ms,
            m.frame_ms / aerial_frame,
            mebibytes(m.table_bytes),
            rgb(main.rms),
            percent(worst(main.p99)),
            percent(worst(main.max)),
            percent(judged_rms(&m.errors.horizon)),
            percent(judged_rms(&m.errors.twilight)),
            percent(m.errors.transmittance_rms)
        );
    }
    let _ = writeln!(text);
}
