//! What accuracy costs in time: the sweep behind `skylut bench`. For each configuration of the
//! bake's knobs it bakes on the GPU (timed per pass), renders a frame with the tables (timed), and
//! holds the tables against the f64 reference over a fixed ray set (`rays`), sampling them on
//! the CPU exactly as the shaders do (`LutData::sky_radiance`). Then the other ways to compute
//! the sky (`techniques`) run on the baseline's bake, against the same rays. `report` writes the
//! CSV and the Markdown report, `plot` the plots.
//!
//! Configurations come in groups that share one bake: a group bakes its highest order count,
//! and the tables are read back after each order, so "N orders" for every N up to it costs one
//! bake (the tables after order N are exactly those of a bake with N orders, and its time is the
//! passes up to order N). A precision variant is a bake of its own: the bake works in f32 and
//! ends with its `publish` passes, the errors are those of the f16 tables read back, and the
//! frame is sampled from their f16 textures. `speed` times whole bakes against Bruneton's 2017
//! implementation.

pub mod clouds;
pub mod errors;
pub mod fog;
pub mod plot;
pub mod rays;
pub mod report;
pub mod spectral;
pub mod speed;
pub mod technique_probe;
pub mod techniques;

use crate::atmosphere::Atmosphere;
use crate::bake::{BakeSettings, Baker};
use crate::gpu::profiler::{PassTiming, TimingSource};
use crate::gpu::uniforms::table_scattering;
use crate::gpu::GpuContext;
use crate::lut::LutData;
use crate::render::frame::FrameSettings;
use crate::render::{GpuTables, Renderer};
use crate::scene::Scene;
use crate::terrain::{TerrainGenerator, TerrainParamsGpu, HEIGHTMAP_SIZE};
use errors::Errors;
use rays::{RaySet, ReferenceSet};
use std::path::PathBuf;

pub use crate::bake::TablePrecisions;

/// One configuration of a [`Group`]: the order count its tables are read back after, its
/// storage precisions, the knob it varies, and its name in the reports.
#[derive(Clone, Debug)]
pub struct Member {
    pub orders: u32,
    pub precisions: TablePrecisions,
    pub knob: Knob,
    pub name: String,
}

/// The knob a group varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Knob {
    Baseline,
    Orders,
    ScatteringSize,
    TransmittanceSize,
    IrradianceSize,
    TransmittanceSamples,
    ScatteringSamples,
    DensityDirections,
    Precision,
    GeometricTail,
    Preset,
    MieInAlpha,
    Combined,
    Wavelengths,
}

impl Knob {
    pub fn name(&self) -> &'static str {
        match self {
            Knob::Baseline => "baseline",
            Knob::Orders => "scattering orders",
            Knob::ScatteringSize => "scattering table size",
            Knob::TransmittanceSize => "transmittance table size",
            Knob::IrradianceSize => "irradiance table size",
            Knob::TransmittanceSamples => "transmittance samples",
            Knob::ScatteringSamples => "scattering samples",
            Knob::DensityDirections => "density directions",
            Knob::Precision => "storage precision",
            Knob::GeometricTail => "geometric tail",
            Knob::Preset => "quality preset",
            Knob::MieInAlpha => "Mie in alpha",
            Knob::Combined => "combined",
            Knob::Wavelengths => "wavelengths",
        }
    }
}

/// One configuration of the sweep.
#[derive(Clone, Debug)]
pub struct Configuration {
    pub name: String,
    pub knob: Knob,
    /// Its bake (orders included).
    pub settings: BakeSettings,
    pub precisions: TablePrecisions,
}

/// Configurations that share one bake: `settings` with its highest order count.
#[derive(Clone, Debug)]
pub struct Group {
    pub settings: BakeSettings,
    pub members: Vec<Member>,
}

impl Group {
    /// A group of one configuration per order count in `orders` (f32), named by `name` and the
    /// count. With more than one count the group bakes without the geometric tail: the tables
    /// are read back after each order, and the tail is added only in a bake's last one.
    pub fn orders(
        settings: BakeSettings,
        knob: Knob,
        name: &str,
        orders: std::ops::RangeInclusive<u32>,
    ) -> Group {
        let several = orders.start() < orders.end();
        let members = orders
            .map(|count| Member {
                orders: count,
                precisions: TablePrecisions::F32,
                knob: if count == settings.scattering_orders {
                    knob
                } else {
                    Knob::Orders
                },
                name: format!("{name}, {count} order{}", if count == 1 { "" } else { "s" }),
            })
            .collect();
        let mut settings = settings;
        settings.scattering_orders = settings.scattering_orders.max(1);
        // Its members are fixed counts, read back after each order.
        settings.orders_tolerance = None;
        settings.geometric_tail &= !several;
        Group { settings, members }
    }

    /// A group of one configuration: `settings` as they are, named `name`.
    pub fn single(settings: BakeSettings, knob: Knob, name: &str) -> Group {
        Group {
            members: vec![Member {
                orders: settings.scattering_orders,
                precisions: TablePrecisions::F32,
                knob,
                name: name.to_string(),
            }],
            settings,
        }
    }

    fn highest_order(&self) -> u32 {
        self.members
            .iter()
            .map(|member| member.orders)
            .max()
            .unwrap_or(1)
    }
}

/// Bake time of a configuration, split by pass family, milliseconds (medians over runs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BakeTimes {
    pub transmittance: f64,
    /// Single scattering.
    pub single_scattering: f64,
    /// Scattering density, indirect irradiance and multiple scattering, every order.
    pub multiple_scattering: f64,
    /// Hillaire's Ψ table, where the bake makes it (`BakeSettings::multiple_scattering_transfer`).
    pub transfer: f64,
    /// The copies of the final tables into the textures frames read, at their precision.
    pub publish: f64,
    pub total: f64,
}

/// A configuration and what it measured.
#[derive(Clone, Debug)]
pub struct Measured {
    pub configuration: Configuration,
    pub bake: BakeTimes,
    pub frame_ms: f64,
    /// Bytes of the tables a frame reads (at the configuration's precision).
    pub table_bytes: u64,
    /// Bytes the baker allocates (f32 tables and scratch, and the f16 copies of tables stored so).
    pub device_bytes: u64,
    pub errors: Errors,
}

/// The sweep's inputs.
pub struct SweepOptions {
    pub scene: Scene,
    pub set: RaySet,
    /// Reference accuracy level (`ReferenceSettings::with_accuracy`).
    pub reference_accuracy: u32,
    /// Bakes and frames per configuration; medians are reported.
    pub runs: u32,
    pub width: u32,
    pub height: u32,
    /// Where reference answers are cached.
    pub cache: Option<PathBuf>,
    pub groups: Vec<Group>,
    /// Index into the flattened configurations of the baseline every time is divided by.
    pub baseline: usize,
    /// Render and time a frame per group.
    pub frames: bool,
    /// Spectral bakes of these wavelength counts (3: the RGB wavelengths) with the baseline's
    /// settings, against the 40-wavelength reference on sunset rays; empty: none.
    pub wavelength_counts: Vec<usize>,
    /// Sky techniques run beside the tables on the baseline's bake (`techniques`); empty: none.
    pub techniques: Vec<techniques::Technique>,
    /// Aerial-perspective techniques run on the baseline's bake over the aerial rays
    /// (`rays::aerial_rays`, quick when the ray set is); empty: none.
    pub aerial: Vec<techniques::AerialTechnique>,
}

/// The sweep's outputs.
pub struct Sweep {
    pub adapter: String,
    pub timing_source: TimingSource,
    pub date: String,
    pub set: RaySet,
    pub rays: usize,
    pub reference: ReferenceSet,
    pub reference_cached: bool,
    pub width: u32,
    pub height: u32,
    pub runs: u32,
    pub results: Vec<Measured>,
    pub baseline: usize,
    /// The spectral bakes, by wavelength count.
    pub spectral: Vec<spectral::SpectralMeasured>,
    /// Why the spectral bakes are missing, where they are.
    pub spectral_note: Option<String>,
    /// The sky techniques, on the baseline's bake.
    pub techniques: Vec<TechniqueMeasured>,
    /// The aerial-perspective techniques, on the baseline's bake, and the reference they were
    /// held against (its rays the aerial rays' bench rays); `None` without them.
    pub aerial: Vec<AerialMeasured>,
    pub aerial_reference: Option<ReferenceSet>,
}

/// An aerial-perspective technique and what it measured.
#[derive(Clone, Debug)]
pub struct AerialMeasured {
    pub technique: techniques::AerialTechnique,
    /// Bake time of the tables it reads, from the baseline's passes (ms).
    pub bake_ms: f64,
    /// GPU time of its aerial perspective over every pixel of a frame (ms, median of runs; for
    /// the volume, its build included).
    pub frame_ms: f64,
    pub table_bytes: u64,
    /// In-scattering errors (the `radiance` figures) and the transmittance's, per ray class.
    pub errors: Errors,
}

/// A sky technique and what it measured.
#[derive(Clone, Debug)]
pub struct TechniqueMeasured {
    pub technique: techniques::Technique,
    /// Bake time of the tables it reads, from the baseline's passes (ms).
    pub bake_ms: f64,
    /// GPU time of the technique over every pixel of a frame, sky only (ms, median of runs).
    pub sky_frame_ms: f64,
    pub table_bytes: u64,
    pub errors: Errors,
}

/// The median (NaN of none).
pub fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    match values.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => values[n / 2],
        n => 0.5 * (values[n / 2 - 1] + values[n / 2]),
    }
}

/// The scattering order a bake step computes, for the steps of the orders.
fn order_of(step: &crate::bake::Step) -> Option<u32> {
    match step {
        crate::bake::Step::OrderPart { order, .. } => Some(*order),
        _ => None,
    }
}

/// One bake's passes, per step.
pub(crate) type StepTimings = Vec<(crate::bake::Step, Vec<PassTiming>)>;

/// The bake time of the first `orders` orders of a bake whose steps are `steps`.
pub(crate) fn bake_times(steps: &StepTimings, orders: u32) -> BakeTimes {
    let mut times = BakeTimes::default();
    for (step, passes) in steps {
        if order_of(step).is_some_and(|order| order > orders) {
            continue;
        }
        for pass in passes {
            let slot = match pass.label.as_str() {
                "transmittance" => &mut times.transmittance,
                "single_scattering" => &mut times.single_scattering,
                "multiple_scattering_transfer" => &mut times.transfer,
                "publish" => &mut times.publish,
                _ => &mut times.multiple_scattering,
            };
            *slot += pass.milliseconds;
        }
    }
    times.total = times.transmittance
        + times.single_scattering
        + times.multiple_scattering
        + times.transfer
        + times.publish;
    times
}

/// The f16 storages of `base`: bakes of their own (not members of the baseline's group), since
/// the f16 tables are published after the last order.
pub fn precision_groups(base: &BakeSettings) -> Vec<Group> {
    [
        TablePrecisions::F16,
        TablePrecisions::F16_EXCEPT_TRANSMITTANCE,
    ]
    .into_iter()
    .map(|precisions| Group {
        settings: precisions.apply(base),
        members: vec![Member {
            orders: base.scattering_orders,
            precisions,
            knob: Knob::Precision,
            name: format!("baseline, {}", precisions.name()),
        }],
    })
    .collect()
}

/// The geometric tail of the orders beyond the last (`BakeSettings::geometric_tail`), with and
/// without, at the base's orders and one fewer and one more (at least 3), but for the base
/// itself: bakes of their own, since the tail is added in the last order.
pub fn tail_groups(base: &BakeSettings) -> Vec<Group> {
    let orders = base.scattering_orders.max(3);
    let mut groups = Vec::new();
    for count in (orders - 1..=orders + 1).filter(|&count| count >= 3) {
        for tail in [false, true] {
            if count == base.scattering_orders && tail == base.geometric_tail {
                continue;
            }
            let settings = BakeSettings {
                scattering_orders: count,
                geometric_tail: tail,
                ..base.clone()
            };
            groups.push(Group::single(
                settings,
                Knob::GeometricTail,
                &format!(
                    "baseline, {count} orders{}",
                    if tail {
                        " + geometric tail"
                    } else {
                        ", no tail"
                    }
                ),
            ));
        }
    }
    groups
}

/// The quality presets (`scene::Quality`) applied to `scene`'s `[bake]`, at their own sizes (not
/// halved like the sweep's baseline): what the viewer's and `--quality`'s error labels come
/// from. Returns the groups and the index of `balanced`, the default.
pub fn preset_groups(scene: &Scene) -> (Vec<Group>, usize) {
    let groups = crate::scene::Quality::ALL
        .iter()
        .map(|quality| {
            let mut preset = scene.clone();
            preset.bake = quality.apply(&scene.bake);
            Group::single(
                BakeSettings::from_scene(&preset),
                Knob::Preset,
                quality.name(),
            )
        })
        .collect();
    (
        groups,
        crate::scene::Quality::ALL
            .iter()
            .position(|quality| *quality == crate::scene::Quality::Balanced)
            .unwrap_or(0),
    )
}

/// The scene's own tables (its `[bake]` as a scene with `camera.ground_bound = false` bakes
/// them: every r slice, the baseline) and the same with ½, ¼ and ⅛ of the scattering table's r
/// slices (at least 2), for the ground rays: how few slices a ground-bound camera needs
/// (`scene::ground_bound_r_slices`).
pub fn ground_groups(scene: &Scene) -> Vec<Group> {
    let mut free = scene.clone();
    free.camera.ground_bound = false;
    let base = BakeSettings::from_scene(&free);
    let slices = base.scattering_size[3];
    [1, 2, 4, 8]
        .into_iter()
        .map(|divisor| (slices / divisor).max(2))
        .collect::<std::collections::BTreeSet<u32>>()
        .into_iter()
        .rev()
        .map(|r| {
            let mut settings = base.clone();
            settings.scattering_size[3] = r;
            let name = if r == slices {
                format!("all {r} r slices")
            } else {
                format!("{r} r slices")
            };
            Group::single(
                settings,
                if r == slices {
                    Knob::Baseline
                } else {
                    Knob::ScatteringSize
                },
                &name,
            )
        })
        .collect()
}

/// The configurations of a standard sweep around `base`, and the index of the baseline.
pub fn standard_groups(base: &BakeSettings, quick: bool) -> (Vec<Group>, usize) {
    let with = |change: &dyn Fn(&mut BakeSettings)| {
        let mut settings = base.clone();
        change(&mut settings);
        settings
    };
    let size = |size: [u32; 4]| format!("{}×{}×{}×{}", size[0], size[1], size[2], size[3]);
    let orders = base.scattering_orders;
    let mut groups = Vec::new();
    // The baseline, then every order count up to 10 (quick: up to the base's) in one bake read
    // back after each order, so without the geometric tail; then the precisions and the tail.
    groups.push(Group::single(base.clone(), Knob::Baseline, "baseline"));
    let baseline = 0;
    let highest = if quick { orders } else { orders.max(10) };
    groups.push(Group::orders(
        with(&|s| s.scattering_orders = highest),
        Knob::Orders,
        "no tail",
        1..=highest,
    ));
    groups.extend(precision_groups(base));
    groups.extend(tail_groups(base));
    let sizes: Vec<[u32; 4]> = if quick {
        vec![[4, 8, 16, 4]]
    } else {
        // The last doubles the default's μs rows: the issue-4 measurement found the worst
        // daylight ray (a sun on the horizon) 7.6 % off with 32 and 4.3 % with 64.
        vec![
            [4, 8, 32, 8],
            [16, 16, 64, 16],
            [8, 16, 128, 16],
            [8, 16, 64, 32],
            [8, 32, 128, 32],
            [8, 64, 128, 32],
        ]
    };
    for scattering_size in sizes {
        groups.push(Group::orders(
            with(&|s| s.scattering_size = scattering_size),
            Knob::ScatteringSize,
            &format!("scattering {}", size(scattering_size)),
            orders..=orders,
        ));
    }
    let transmittance_sizes: Vec<[u32; 2]> = if quick {
        vec![[256, 64]]
    } else {
        vec![[64, 16], [128, 32], [512, 128]]
    };
    for transmittance_size in transmittance_sizes {
        groups.push(Group::orders(
            with(&|s| s.transmittance_size = transmittance_size),
            Knob::TransmittanceSize,
            &format!(
                "transmittance {}×{}",
                transmittance_size[0], transmittance_size[1]
            ),
            orders..=orders,
        ));
    }
    if !quick {
        for samples in [50, 150] {
            groups.push(Group::orders(
                with(&|s| s.transmittance_samples = samples),
                Knob::TransmittanceSamples,
                &format!("{samples} transmittance samples"),
                orders..=orders,
            ));
        }
        for samples in [15, 30, 100] {
            groups.push(Group::orders(
                with(&|s| s.scattering_samples = samples),
                Knob::ScatteringSamples,
                &format!("{samples} scattering samples"),
                orders..=orders,
            ));
        }
        for directions in [4, 8] {
            groups.push(Group::orders(
                with(&|s| s.density_directions = directions),
                Knob::DensityDirections,
                &format!("{directions} density directions"),
                orders..=orders,
            ));
        }
        groups.push(Group::orders(
            with(&|s| s.irradiance_size = [32, 8]),
            Knob::IrradianceSize,
            "irradiance 32×8",
            orders..=orders,
        ));
        // A cheap corner: everything small, three orders.
        groups.push(Group::orders(
            with(&|s| {
                s.scattering_size = [4, 8, 32, 8];
                s.transmittance_size = [128, 32];
                s.transmittance_samples = 100;
                s.scattering_samples = 20;
                s.density_directions = 8;
                s.scattering_orders = 3;
            }),
            Knob::Combined,
            "small tables, few samples",
            1..=3,
        ));
    }
    groups.push(Group::orders(
        with(&|s| s.mie_in_alpha = true),
        Knob::MieInAlpha,
        "Mie in alpha",
        orders..=orders,
    ));
    (groups, baseline)
}

/// `settings` with a fixed count of orders: as they are, or for orders chosen by convergence
/// (`bake.scattering_orders = "auto"`) the count they stop at for `atmosphere`, found by one
/// bake (untimed). The sweep measures fixed counts, and a fixed count N bakes what orders that
/// converge at N bake, tail included (`bake::OrderConvergence::record`).
pub fn fixed_orders(
    context: &GpuContext,
    atmosphere: &Atmosphere,
    settings: &BakeSettings,
) -> anyhow::Result<BakeSettings> {
    if settings.orders_tolerance.is_none() || !settings.has_orders() {
        return Ok(BakeSettings {
            orders_tolerance: None,
            ..settings.clone()
        });
    }
    let report = Baker::new(context)?.bake(context, atmosphere, settings)?;
    let orders = report
        .orders
        .ok_or_else(|| anyhow::anyhow!("a bake with orders measured none"))?;
    eprintln!("bench: orders chosen by convergence: {}", orders.summary());
    Ok(BakeSettings {
        scattering_orders: orders
            .last()
            .map_or(settings.scattering_orders, |last| last.order),
        orders_tolerance: None,
        ..settings.clone()
    })
}

/// Every group of `groups` with fixed counts of orders ([`fixed_orders`]): a group of orders
/// chosen by convergence, and its members at its ceiling, take the count they stop at.
pub fn fix_group_orders(
    context: &GpuContext,
    atmosphere: &Atmosphere,
    groups: &mut [Group],
) -> anyhow::Result<()> {
    for group in groups
        .iter_mut()
        .filter(|group| group.settings.orders_tolerance.is_some())
    {
        let fixed = fixed_orders(context, atmosphere, &group.settings)?;
        for member in group
            .members
            .iter_mut()
            .filter(|member| member.orders == group.settings.scattering_orders)
        {
            member.orders = fixed.scattering_orders;
        }
        group.settings = fixed;
    }
    Ok(())
}

/// The baseline bake of the sweep: the scene's tables at half the μs, μ and r resolution (full),
/// or small tables (quick: those of `luts/earth.toml`, fewer samples and directions).
pub fn base_settings(scene: &Scene, quick: bool) -> BakeSettings {
    let mut settings = BakeSettings::from_scene(scene);
    settings.scattering_orders = settings.scattering_orders.max(2);
    if quick {
        settings.transmittance_size = [64, 16];
        settings.transmittance_samples = 100;
        settings.scattering_size = [8, 16, 32, 8];
        settings.irradiance_size = [32, 8];
        settings.scattering_samples = 20;
        settings.density_directions = 4;
        settings.transfer_size = [16, 16];
    } else {
        let [nu, mu_s, mu, r] = settings.scattering_size;
        settings.scattering_size = [
            nu,
            mu_s.div_ceil(2).max(2),
            (mu / 2).max(2) & !1,
            r.div_ceil(2).max(2),
        ];
    }
    settings
}

/// Runs the sweep: the reference (cached), then each group's bakes, frames and errors.
pub fn run(context: &GpuContext, options: &SweepOptions) -> anyhow::Result<Sweep> {
    if options.runs == 0 {
        anyhow::bail!("--runs 0: accepted: at least 1");
    }
    let scene = &options.scene;
    let atmosphere = &scene.atmosphere;
    if atmosphere.channel_count() < 3 {
        anyhow::bail!(
            "atmosphere: {} channels; accepted: the bench measures RGB atmospheres (3 channels)",
            atmosphere.channel_count()
        );
    }
    for group in &options.groups {
        group.settings.check_device_limits(context)?;
    }
    // Orders chosen by convergence are measured at the count they stop at.
    let mut groups = options.groups.clone();
    fix_group_orders(context, atmosphere, &mut groups)?;
    let ray_list = rays::ray_set(atmosphere, options.set);
    let (reference, reference_cached) = rays::reference_answers(
        atmosphere,
        &ray_list,
        options.reference_accuracy,
        options.cache.as_deref(),
    )?;
    let mut frame_scene = scene.clone();
    frame_scene.render.width = options.width;
    frame_scene.render.height = options.height;
    if options.frames {
        Renderer::check_size(context, options.width, options.height)?;
    }
    let terrain = if options.frames && frame_scene.effects.terrain {
        let generator = TerrainGenerator::new(context)?;
        Some(
            generator
                .generate(
                    context,
                    TerrainParamsGpu::new(&frame_scene.terrain, 0.0, HEIGHTMAP_SIZE),
                    None,
                )?
                .0,
        )
    } else {
        None
    };
    let frame_settings = FrameSettings::from_scene(
        &frame_scene,
        terrain.as_ref().map(|surface| &surface.params),
    );
    let (scattering_a, scattering_b) = table_scattering(atmosphere);
    let mut renderer = Renderer::new(context)?;
    let progress = crate::progress::Progress::new(
        "sweep",
        "bakes",
        Some(groups.len() as u64 * options.runs as u64),
    );
    let mut timing_source = TimingSource::GpuTimestamps;
    let mut results = Vec::new();
    for group in &groups {
        let highest = group.highest_order();
        let mut settings = group.settings.clone();
        settings.scattering_orders = highest;
        progress.set_message(
            group
                .members
                .first()
                .map_or(String::new(), |member| member.name.clone()),
        );
        let mut runs: Vec<StepTimings> = Vec::new();
        // Tables after each order, from the first run.
        let mut by_order: Vec<(u32, LutData)> = Vec::new();
        let mut frames = Vec::new();
        let wanted = |order: u32| group.members.iter().any(|member| member.orders == order);
        let half_storage = TablePrecisions::of(&settings) != TablePrecisions::F32;
        for run in 0..options.runs {
            let mut baker = Baker::new(context)?;
            baker.prepare(context, atmosphere, &settings)?;
            let mut steps: StepTimings = Vec::new();
            while let Some(step) = baker.step(context)? {
                if let Some(pass) = step.passes.first() {
                    timing_source = pass.source;
                }
                steps.push((step.step, step.passes));
                if run == 0 && !half_storage {
                    // After single scattering (order 1, when the group has no orders beyond it
                    // the bake ends there) and after each order a member is measured at; and
                    // after the first order when a member wants order 1, whose tables are made
                    // from it below.
                    let finished = match step.step.finished_order(settings.scattering_size[3]) {
                        Some(order) => Some(order),
                        None if !baker.is_baking() && highest == 1 => Some(1),
                        None => None,
                    };
                    if let Some(order) = finished {
                        if wanted(order) || (order > 1 && by_order.is_empty() && wanted(1)) {
                            by_order
                                .push((order, LutData::read_bake(context, &baker, atmosphere)?));
                        }
                    }
                }
            }
            if run == 0 && half_storage {
                // The f16 copies are made after the last order: the tables are read back from
                // them once, when the bake is done.
                by_order.push((highest, LutData::read_back(context, &baker, atmosphere)?));
            }
            if run == 0 && highest > 1 && wanted(1) {
                // Order 1 of a bake with orders: the same single-scattering tables, no
                // multiple scattering.
                let mut single = by_order
                    .first()
                    .map(|(_, tables)| tables.clone())
                    .ok_or_else(|| anyhow::anyhow!("the bake ran no order"))?;
                single
                    .multiple
                    .iter_mut()
                    .for_each(|texel| *texel = [0.0; 4]);
                by_order.insert(0, (1, single));
            }
            if options.frames {
                let tables = GpuTables::from_baker(&baker)?;
                if run == 0 {
                    // The first frame may include pipeline compilation: not timed.
                    renderer.render(
                        context,
                        &tables,
                        terrain.as_ref(),
                        &frame_settings,
                        scattering_a,
                        scattering_b,
                    )?;
                }
                let timings = renderer.render(
                    context,
                    &tables,
                    terrain.as_ref(),
                    &frame_settings,
                    scattering_a,
                    scattering_b,
                )?;
                frames.push(timings.iter().map(|pass| pass.milliseconds).sum::<f64>());
            }
            progress.inc(1);
            runs.push(steps);
        }
        let frame_ms = if options.frames {
            median(frames)
        } else {
            f64::NAN
        };
        for Member {
            orders,
            precisions,
            knob,
            name,
        } in &group.members
        {
            anyhow::ensure!(
                *precisions == TablePrecisions::of(&settings),
                "sweep member {name:?} is {} but its group bakes {}: a precision is a group of its own (bench::precision_groups)",
                precisions.name(),
                TablePrecisions::of(&settings).name()
            );
            let per_run: Vec<BakeTimes> = runs
                .iter()
                .map(|steps| bake_times(steps, *orders))
                .collect();
            let pick = |field: fn(&BakeTimes) -> f64| median(per_run.iter().map(field).collect());
            let bake = BakeTimes {
                transmittance: pick(|t| t.transmittance),
                single_scattering: pick(|t| t.single_scattering),
                multiple_scattering: pick(|t| t.multiple_scattering),
                transfer: pick(|t| t.transfer),
                publish: pick(|t| t.publish),
                total: pick(|t| t.total),
            };
            let tables = by_order
                .iter()
                .find(|(order, _)| order == orders)
                .map(|(_, tables)| tables)
                .ok_or_else(|| anyhow::anyhow!("no tables after order {orders}"))?;
            let mut member_settings = settings.clone();
            member_settings.scattering_orders = *orders;
            results.push(Measured {
                errors: errors::measure(tables, atmosphere, &reference),
                bake,
                frame_ms,
                // The member's precisions are its group's (checked above).
                table_bytes: member_settings.published_bytes(atmosphere),
                device_bytes: member_settings.device_bytes(atmosphere),
                configuration: Configuration {
                    name: name.clone(),
                    knob: *knob,
                    settings: member_settings,
                    precisions: *precisions,
                },
            });
        }
    }
    progress.finish();
    let (spectral, spectral_note) = if options.wavelength_counts.is_empty() {
        (Vec::new(), None)
    } else {
        match spectral::shared_data_folder() {
            None => (Vec::new(), Some(format!("no spectral bakes: {} was not found (set SKYLUT_SHARED_DATA to the folder holding it)", spectral::SPECTRA_FILE))),
            Some(folder) => {
                let spectra = spectral::Spectra::load(&folder)?;
                let (_, reference) = spectral::spectral_reference(&spectra, options.set == RaySet::Quick, options.reference_accuracy, options.cache.as_deref())?;
                let base = results[options.baseline].configuration.settings.clone();
                let measured = options.wavelength_counts.iter().map(|&count| spectral::measure(context, &spectra, count, &base, options.runs, &reference)).collect::<anyhow::Result<Vec<_>>>()?;
                (measured, None)
            }
        }
    };
    let (technique_results, aerial_results, aerial_reference) =
        if options.techniques.is_empty() && options.aerial.is_empty() {
            (Vec::new(), Vec::new(), None)
        } else {
            let baseline = &results[options.baseline];
            let aerial_reference = if options.aerial.is_empty() {
                None
            } else {
                let aerial_rays = rays::aerial_rays(atmosphere, options.set == RaySet::Quick);
                Some((
                    rays::aerial_reference_answers(
                        atmosphere,
                        &aerial_rays,
                        options.reference_accuracy,
                        options.cache.as_deref(),
                    )?
                    .0,
                    aerial_rays,
                ))
            };
            let (sky, aerial) = measure_techniques(
                context,
                options,
                &reference,
                aerial_reference.as_ref(),
                baseline,
                &frame_settings.to_gpu(scattering_a, scattering_b),
            )?;
            (sky, aerial, aerial_reference.map(|(set, _)| set))
        };
    Ok(Sweep {
        spectral,
        spectral_note,
        techniques: technique_results,
        aerial: aerial_results,
        aerial_reference,
        adapter: context.adapter.to_string(),
        timing_source,
        date: report::today(),
        set: options.set,
        rays: ray_list.len(),
        reference,
        reference_cached,
        width: options.width,
        height: options.height,
        runs: options.runs,
        results,
        baseline: options.baseline,
    })
}

/// Bakes the baseline once more (Mie apart: the technique pass reads table B) and runs every
/// sky technique of `options` on the rays and on a frame, then every aerial-perspective
/// technique on the aerial rays (`aerial`: their reference and the rays) and on a frame.
fn measure_techniques(
    context: &GpuContext,
    options: &SweepOptions,
    reference: &ReferenceSet,
    aerial: Option<&(ReferenceSet, Vec<rays::AerialRay>)>,
    baseline: &Measured,
    frame: &crate::render::frame::FrameGpu,
) -> anyhow::Result<(Vec<TechniqueMeasured>, Vec<AerialMeasured>)> {
    let atmosphere = &options.scene.atmosphere;
    let mut settings = baseline.configuration.settings.clone();
    settings.mie_in_alpha = false;
    // Ψ too, which the march and the sky-view table read; its bake time is this bake's.
    settings.multiple_scattering_transfer = true;
    let mut baker = Baker::new(context)?;
    let report = baker.bake(context, atmosphere, &settings)?;
    let baseline_bake = BakeTimes {
        transfer: report.pass_milliseconds("multiple_scattering_transfer"),
        ..baseline.bake
    };
    let probe = technique_probe::TechniqueProbe::new(context)?;
    let progress = crate::progress::Progress::new(
        "techniques",
        "techniques",
        Some(options.techniques.len() as u64),
    );
    let mut measured = Vec::new();
    for (index, &technique) in options.techniques.iter().enumerate() {
        progress.set_message(technique.name());
        let radiance = probe.radiance(context, &baker, technique, &reference.rays, atmosphere)?;
        let errors = errors::measure_answers(atmosphere, reference, |ray, _| (radiance[ray], None));
        let frames = (0..options.runs)
            .map(|run| probe.frame_time(context, &baker, technique, frame, index == 0 && run == 0))
            .collect::<anyhow::Result<Vec<f64>>>()?;
        measured.push(TechniqueMeasured {
            technique,
            bake_ms: technique.bake_ms(&baseline_bake),
            sky_frame_ms: median(frames),
            table_bytes: technique.table_bytes(&settings),
            errors,
        });
        progress.inc(1);
    }
    progress.finish();
    let mut aerial_measured = Vec::new();
    if let Some((aerial_reference, aerial_rays)) = aerial {
        let progress = crate::progress::Progress::new(
            "aerial perspective",
            "techniques",
            Some(options.aerial.len() as u64),
        );
        for (index, &technique) in options.aerial.iter().enumerate() {
            progress.set_message(technique.name());
            let light =
                probe.aerial_light(context, &baker, technique, aerial_rays, atmosphere, frame)?;
            let errors = errors::measure_answers(atmosphere, aerial_reference, |ray, _| {
                (light[ray].0, Some(light[ray].1))
            });
            if index == 0 && options.techniques.is_empty() {
                // The pipeline's first frame may include the driver's compilation: not timed.
                probe.aerial_frame_time(context, &baker, technique, frame)?;
            }
            let frames = (0..options.runs)
                .map(|_| probe.aerial_frame_time(context, &baker, technique, frame))
                .collect::<anyhow::Result<Vec<f64>>>()?;
            aerial_measured.push(AerialMeasured {
                technique,
                bake_ms: technique.reads_as().bake_ms(&baseline_bake),
                frame_ms: median(frames),
                table_bytes: technique.table_bytes(&settings),
                errors,
            });
            progress.inc(1);
        }
        progress.finish();
    }
    Ok((measured, aerial_measured))
}
