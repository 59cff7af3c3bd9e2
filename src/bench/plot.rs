//! `accuracy_vs_time.png`: headline error against bake time, log–log, one marker per
//! configuration coloured by the knob it varies, the Pareto front drawn, the adapter in the
//! title. Drawn by plotters into an RGB buffer with egui's bundled font, encoded by `image`.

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
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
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
        Knob::MieInAlpha => RGBColor(188, 189, 34),
        Knob::Combined => RGBColor(23, 190, 207),
        Knob::Wavelengths => RGBColor(90, 90, 160),
    }
}

/// An axis label: three significant digits, no trailing zeros.
fn float_label(value: f64) -> String {
    let digits = (2 - value.abs().max(1e-12).log10().floor() as i32).max(0) as usize;
    let text = format!("{value:.digits$}");
    if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_string() } else { text }
}

/// The plot as PNG bytes.
pub fn accuracy_vs_time_png(sweep: &Sweep) -> anyhow::Result<Vec<u8>> {
    register_font();
    let points: Vec<(f64, f64, Knob)> = sweep
        .results
        .iter()
        .map(|m| (m.bake.total, m.errors.headline() * 100.0, m.configuration.knob))
        .filter(|(time, error, _)| time.is_finite() && *time > 0.0 && error.is_finite() && *error > 0.0)
        .collect();
    if points.is_empty() {
        anyhow::bail!("no configuration has a finite, positive time and error to plot");
    }
    let (mut x_min, mut x_max, mut y_min, mut y_max) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y, _) in &points {
        x_min = x_min.min(x);
        x_max = x_max.max(x);
        y_min = y_min.min(y);
        y_max = y_max.max(y);
    }
    let (x_range, y_range) = ((x_min / 1.5)..(x_max * 1.5), (y_min / 1.5)..(y_max * 1.5));
    let mut buffer = vec![0u8; (WIDTH * HEIGHT * 3) as usize];
    let draw_error = |error: &dyn std::fmt::Display| anyhow::anyhow!("drawing the plot: {error}");
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_error(&e))?;
        let title = format!("skylut: error against bake time on {}", sweep.adapter);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x_range.log_scale(), y_range.log_scale())
            .map_err(|e| draw_error(&e))?;
        chart
            .configure_mesh()
            .x_desc(format!("bake time, ms ({}, median of {})", if sweep.timing_source == crate::gpu::profiler::TimingSource::GpuTimestamps { "GPU timestamps" } else { "CPU wall clock" }, sweep.runs))
            .y_desc("RMS relative radiance error, worst channel, main rays (%)")
            .label_style(("sans-serif", 16))
            .light_line_style(RGBColor(240, 240, 240))
            .x_label_formatter(&|value| format!("{}", float_label(*value)))
            .y_label_formatter(&|value| format!("{}", float_label(*value)))
            .draw()
            .map_err(|e| draw_error(&e))?;
        let front: Vec<(f64, f64)> = pareto_front(&sweep.results).iter().map(|&i| (sweep.results[i].bake.total, sweep.results[i].errors.headline() * 100.0)).collect();
        chart
            .draw_series(LineSeries::new(front, BLACK.stroke_width(2)))
            .map_err(|e| draw_error(&e))?
            .label("Pareto front")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        let mut knobs: Vec<Knob> = Vec::new();
        for &(_, _, knob) in &points {
            if !knobs.contains(&knob) {
                knobs.push(knob);
            }
        }
        // The baseline last, on top of the variants that share its point.
        knobs.sort_by_key(|knob| *knob == Knob::Baseline);
        for knob in knobs {
            let style = colour(knob).filled();
            chart
                .draw_series(points.iter().filter(|point| point.2 == knob).map(|&(x, y, _)| Circle::new((x, y), 6, style)))
                .map_err(|e| draw_error(&e))?
                .label(knob.name())
                .legend(move |(x, y)| Circle::new((x + 10, y), 6, style));
        }
        // Names beside the front's points.
        let names = pareto_front(&sweep.results).into_iter().map(|i| {
            let m = &sweep.results[i];
            Text::new(format!("  {}", m.configuration.name), (m.bake.total, m.errors.headline() * 100.0), ("sans-serif", 14).into_font())
        });
        chart.draw_series(names).map_err(|e| draw_error(&e))?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| draw_error(&e))?;
        root.present().map_err(|e| draw_error(&e))?;
    }
    let image = image::RgbImage::from_raw(WIDTH, HEIGHT, buffer).ok_or_else(|| anyhow::anyhow!("plot buffer of the wrong size"))?;
    let mut bytes = Vec::new();
    image.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png)?;
    Ok(bytes)
}
