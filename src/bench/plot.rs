//! `accuracy_vs_time.png`: headline error against bake time, log–log, one marker per
//! configuration coloured by the knob it varies, the Pareto front drawn, the adapter in the
//! title. Drawn by plotters into an RGB buffer with egui's bundled font, encoded by the `image`
//! crate's PNG codec.

use super::report::pareto_front;
use super::{Knob, Sweep};
use plotters::prelude::*;
use std::sync::Once;

const WIDTH: u32 = 1200;
const HEIGHT: u32 = 800;

fn register_font() {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The font is egui's, compiled into the binary: it parses.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

fn colour(knob: Knob) -> RGBColor {
    match knob {
        Knob::Baseline => RGBColor(0, 0, 0),
        Knob::Orders => RGBColor(31, 119, 180),
        Knob::ScatteringSize => RGBColor(255, 127, 14),
        Knob::TransmittanceSize => RGBColor(44, 160, 44),
        Knob::IrradianceSize => RGBColor(140, 86, 75),
        Knob::TransmittanceSamples => RGBColor(214, 39, 40),
        Knob::ScatteringSamples => RGBColor(148, 103, 189),
        Knob::DensityDirections => RGBColor(227, 119, 194),
        Knob::Precision => RGBColor(127, 127, 127),
        Knob::GeometricTail => RGBColor(160, 40, 100),
        Knob::Preset => RGBColor(0, 100, 0),
        Knob::MieInAlpha => RGBColor(188, 189, 34),
        Knob::Combined => RGBColor(23, 190, 207),
        Knob::Wavelengths => RGBColor(90, 90, 160),
    }
}

/// An axis label: three significant digits, no trailing zeros.
fn float_label(value: f64) -> String {
    let digits = (2 - value.abs().max(1e-12).log10().floor() as i32).max(0) as usize;
    let text = format!("{value:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// One series of markers: its legend, colour and points (x, y), each with a name drawn beside it
/// when `named`; without a legend, only the names are drawn.
struct Series {
    label: String,
    colour: RGBColor,
    points: Vec<(f64, f64, String)>,
    named: bool,
}

/// A line drawn under the markers: its legend, colour and points.
struct Line {
    label: String,
    colour: RGBColor,
    points: Vec<(f64, f64)>,
}

/// A log–log scatter plot as PNG bytes: the series' markers, and each of `lines` drawn as a line.
fn scatter_png(
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[Series],
    lines: &[Line],
    legend: SeriesLabelPosition,
) -> anyhow::Result<Vec<u8>> {
    register_font();
    let plotted = |point: &&(f64, f64, String)| {
        point.0.is_finite() && point.0 > 0.0 && point.1.is_finite() && point.1 > 0.0
    };
    let all: Vec<&(f64, f64, String)> = series
        .iter()
        .flat_map(|series| series.points.iter())
        .filter(plotted)
        .collect();
    if all.is_empty() {
        anyhow::bail!("no configuration has a finite, positive time and error to plot");
    }
    let line_points: Vec<(f64, f64)> = lines
        .iter()
        .flat_map(|line| line.points.iter().copied())
        .filter(|&(x, y)| x.is_finite() && x > 0.0 && y.is_finite() && y > 0.0)
        .collect();
    let (mut x_min, mut x_max, mut y_min, mut y_max) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in all
        .iter()
        .map(|point| (point.0, point.1))
        .chain(line_points)
    {
        x_min = x_min.min(x);
        x_max = x_max.max(x);
        y_min = y_min.min(y);
        y_max = y_max.max(y);
    }
    // Room on the right for the names written beside the points.
    let (x_range, y_range) = ((x_min / 1.5)..(x_max * 3.0), (y_min / 1.5)..(y_max * 1.5));
    let mut buffer = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    let draw_error = |error: &dyn std::fmt::Display| anyhow::anyhow!("drawing the plot: {error}");
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_error(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range.log_scale(), y_range.log_scale())
            .map_err(|e| draw_error(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .label_style(("sans-serif", 16))
            .x_labels(6)
            .light_line_style(RGBColor(240, 240, 240))
            .x_label_formatter(&|value| float_label(*value))
            .y_label_formatter(&|value| float_label(*value))
            .draw()
            .map_err(|e| draw_error(&e))?;
        for line in lines.iter().filter(|line| !line.points.is_empty()) {
            let colour = line.colour;
            chart
                .draw_series(LineSeries::new(line.points.clone(), colour.stroke_width(2)))
                .map_err(|e| draw_error(&e))?
                .label(line.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        let mut named: Vec<(f64, f64)> = Vec::new();
        for one in series {
            let style = one.colour.filled();
            // A series without a label only names its points.
            if !one.label.is_empty() {
                chart
                    .draw_series(
                        one.points
                            .iter()
                            .filter(|point| plotted(point))
                            .map(|&(x, y, _)| Circle::new((x, y), 6, style)),
                    )
                    .map_err(|e| draw_error(&e))?
                    .label(one.label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 6, style));
            }
            if one.named {
                // A name is left out where it would overprint one already drawn.
                let mut names = Vec::new();
                for (x, y, name) in one.points.iter().filter(|point| plotted(point)) {
                    let crowded = named.iter().any(|&(other_x, other_y): &(f64, f64)| {
                        (x / other_x).log10().abs() < 0.35 && (y / other_y).log10().abs() < 0.05
                    });
                    if !crowded {
                        named.push((*x, *y));
                        names.push(Text::new(
                            format!("  {name}"),
                            (*x, *y),
                            ("sans-serif", 14).into_font(),
                        ));
                    }
                }
                chart.draw_series(names).map_err(|e| draw_error(&e))?;
            }
        }
        chart
            .configure_series_labels()
            .position(legend)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| draw_error(&e))?;
        root.present().map_err(|e| draw_error(&e))?;
    }
    crate::files::png_bytes(WIDTH, HEIGHT, crate::files::PngChannels::Rgb, &buffer)
}

fn timing_label(sweep: &Sweep) -> String {
    format!("{}, median of {}", sweep.timing_source.label(), sweep.runs)
}

const ERROR_AXIS: &str = "RMS relative radiance error, worst channel, main rays (%)";

/// The Pareto front of an earlier sweep's `results.csv` (its Bruneton 4D rows): (bake time ms,
/// the worst channel's RMS error over the main rays, %), fastest first; and its date.
pub fn previous_front(csv: &str) -> anyhow::Result<(Vec<(f64, f64)>, String)> {
    let mut lines = csv.lines();
    let header = crate::files::csv_fields(
        lines
            .next()
            .ok_or_else(|| anyhow::anyhow!("an empty results.csv"))?,
    );
    let column = |name: &str| {
        header
            .iter()
            .position(|field| field == name)
            .ok_or_else(|| anyhow::anyhow!("results.csv has no column {name}"))
    };
    let (technique, bake, red, green, blue, date) = (
        column("technique")?,
        column("bake_ms")?,
        column("main_rms_r")?,
        column("main_rms_g")?,
        column("main_rms_b")?,
        column("date"),
    );
    let mut points = Vec::new();
    let mut when = String::new();
    for line in lines.filter(|line| !line.trim().is_empty()) {
        let fields = crate::files::csv_fields(line);
        if fields.get(technique).map(String::as_str) != Some("bruneton-4d") {
            continue;
        }
        let number = |index: usize| {
            fields
                .get(index)
                .and_then(|field| field.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        let error = [red, green, blue]
            .map(number)
            .into_iter()
            .fold(f64::NAN, f64::max)
            * 100.0;
        if let (Ok(date), true) = (&date, when.is_empty()) {
            when = fields.get(*date).cloned().unwrap_or_default();
        }
        points.push((number(bake), error));
    }
    let mut front: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|&(time, error)| {
            time.is_finite()
                && error.is_finite()
                && !points
                    .iter()
                    .any(|&(t, e)| t <= time && e <= error && (t < time || e < error))
        })
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok((front, when))
}

/// `accuracy_vs_time.png`: every configuration of the bake's knobs, error against bake time,
/// coloured by knob, the Pareto front drawn and its configurations named; with `previous` (an
/// earlier sweep's front and its date), that front too, in grey.
pub fn accuracy_vs_time_png(
    sweep: &Sweep,
    previous: Option<&(Vec<(f64, f64)>, String)>,
) -> anyhow::Result<Vec<u8>> {
    let front_indices = pareto_front(&sweep.results);
    let point = |index: usize| {
        let m = &sweep.results[index];
        (
            m.bake.total,
            m.errors.headline() * 100.0,
            m.configuration.name.clone(),
        )
    };
    let mut knobs: Vec<Knob> = Vec::new();
    for m in &sweep.results {
        if !knobs.contains(&m.configuration.knob) {
            knobs.push(m.configuration.knob);
        }
    }
    // The baseline last, on top of the variants that share its point.
    knobs.sort_by_key(|knob| *knob == Knob::Baseline);
    let mut series: Vec<Series> = knobs
        .iter()
        .map(|&knob| Series {
            label: knob.name().to_string(),
            colour: colour(knob),
            points: (0..sweep.results.len())
                .filter(|&i| sweep.results[i].configuration.knob == knob)
                .map(point)
                .collect(),
            named: false,
        })
        .collect();
    // Names beside the front's points.
    series.push(Series {
        label: String::new(),
        colour: BLACK,
        points: front_indices.iter().map(|&i| point(i)).collect(),
        named: true,
    });
    let mut lines = vec![Line {
        label: "Pareto front".to_string(),
        colour: BLACK,
        points: front_indices
            .iter()
            .map(|&i| (point(i).0, point(i).1))
            .collect(),
    }];
    if let Some((points, date)) = previous {
        lines.push(Line {
            label: format!("Pareto front of the sweep of {date}"),
            colour: RGBColor(160, 160, 160),
            points: points.clone(),
        });
    }
    let title = format!("skylut: error against bake time on {}", sweep.adapter);
    scatter_png(
        &title,
        &format!("bake time, ms ({})", timing_label(sweep)),
        ERROR_AXIS,
        &series,
        &lines,
        SeriesLabelPosition::UpperRight,
    )
}

/// `techniques.png`: each sky technique on the baseline's bake, error against the GPU time of a
/// sky-only frame, named.
pub fn techniques_png(sweep: &Sweep) -> anyhow::Result<Vec<u8>> {
    use super::techniques::Technique;
    let colour_of = |technique: &Technique| match technique {
        Technique::Tables => RGBColor(0, 0, 0),
        Technique::TablesByHand => RGBColor(128, 128, 128),
        Technique::March { transfer: true, .. } => RGBColor(31, 119, 180),
        Technique::March {
            transfer: false, ..
        } => RGBColor(255, 127, 14),
        Technique::Nested { .. } => RGBColor(214, 39, 40),
        Technique::SkyView { .. } => RGBColor(44, 160, 44),
    };
    let kinds = [
        ("(a) 4D tables", Technique::Tables),
        ("(a) 4D tables, filtered by hand", Technique::TablesByHand),
        (
            "(b) sky-view table + Ψ",
            Technique::SkyView {
                size: [0, 0],
                steps: 0,
            },
        ),
        (
            "(c) march + Ψ",
            Technique::March {
                steps: 0,
                transfer: true,
            },
        ),
        (
            "(c) march, single only",
            Technique::March {
                steps: 0,
                transfer: false,
            },
        ),
        (
            "(d) nested samples, no tables",
            Technique::Nested {
                view_steps: 0,
                light_steps: 0,
            },
        ),
    ];
    let series: Vec<Series> = kinds
        .iter()
        .map(|(label, kind)| Series {
            label: label.to_string(),
            colour: colour_of(kind),
            points: sweep
                .techniques
                .iter()
                .filter(|m| m.technique.id() == kind.id())
                .map(|m| {
                    (
                        m.sky_frame_ms,
                        m.errors.headline() * 100.0,
                        m.technique.name(),
                    )
                })
                .collect(),
            named: true,
        })
        .filter(|series| !series.points.is_empty())
        .collect();
    let title = format!(
        "skylut: sky techniques, error against frame time on {}",
        sweep.adapter
    );
    scatter_png(
        &title,
        &format!(
            "sky-only frame {} × {}, ms ({})",
            sweep.width,
            sweep.height,
            timing_label(sweep)
        ),
        ERROR_AXIS,
        &series,
        &[],
        SeriesLabelPosition::LowerRight,
    )
}
