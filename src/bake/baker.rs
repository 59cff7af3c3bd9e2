//! The [`Baker`]: prepares a bake, runs it step by step, reads back each order's measure, and
//! reports what ran.

use super::*;

/// What one step did, and why it ran.
#[derive(Clone, Debug)]
pub struct NodeRun {
    /// The step.
    pub step: Step,
    /// The step as text (`Step`'s `Display`).
    pub node: String,
    /// Why it ran: the first bake, or which input of the node changed.
    pub reason: StepReason,
    /// Its compute passes with their times.
    pub passes: Vec<PassTiming>,
    /// The step that finished an order: what the order did to the sky.
    pub measure: Option<OrderMeasure>,
}

/// What one call of [`Baker::bake`] did.
#[derive(Clone, Debug, Default)]
pub struct BakeReport {
    /// The steps that ran, in order.
    pub runs: Vec<NodeRun>,
    /// The orders this bake computed, as measured, and how they ended (None: it computed none).
    pub orders: Option<OrderConvergence>,
}

impl BakeReport {
    /// Names of the nodes that ran, each once, in order.
    pub fn nodes(&self) -> Vec<&'static str> {
        let mut names: Vec<&'static str> = Vec::new();
        for run in &self.runs {
            let name = run.step.node().name();
            if !names.contains(&name) {
                names.push(name);
            }
        }
        names
    }

    /// The passes' times summed, milliseconds.
    pub fn total_milliseconds(&self) -> f64 {
        self.runs
            .iter()
            .flat_map(|run| &run.passes)
            .map(|pass| pass.milliseconds)
            .sum()
    }

    /// Milliseconds of the passes named `pass`, summed over the runs.
    pub fn pass_milliseconds(&self, pass: &str) -> f64 {
        self.runs
            .iter()
            .flat_map(|run| &run.passes)
            .filter(|timing| timing.label == pass)
            .map(|timing| timing.milliseconds)
            .sum()
    }
}

/// A bake's progress after one of its steps ([`Baker::bake_observed`]).
#[derive(Clone, Copy, Debug)]
pub struct BakeProgress<'a> {
    /// Steps finished, this one included.
    pub done: usize,
    /// Steps the bake was planned with.
    pub total: usize,
    /// The step that just finished: what ran, why, and its passes' times.
    pub run: &'a NodeRun,
}

/// Bytes between the layouts of consecutive steps in the layout buffer (the uniform offset
/// alignment every adapter accepts).
pub(super) const LAYOUT_STRIDE: u64 = 256;

/// What [`Baker::prepare`] made for a bake, kept while its steps run and after (the tables a
/// frame reads, the keys the next bake is compared with).
pub(super) struct PreparedBake {
    /// The tables, allocated for the bake's settings (reused from the last bake where they fit).
    pub(super) tables: BakeTables,
    /// The key of each node for this bake's atmosphere and settings.
    pub(super) keys: NodeKeys,
    /// The layout of the tables the bake publishes.
    pub(super) layout: LutLayoutGpu,
    /// Whether the bake folds Mie into the scattering table's alpha.
    pub(super) mie_in_alpha: bool,
    /// The atmosphere on the GPU (group 0 of every pass).
    pub(super) atmosphere_buffers: AtmosphereBuffers,
    /// One `LutLayoutGpu` per prepared step, LAYOUT_STRIDE bytes apart.
    pub(super) layout_buffer: wgpu::Buffer,
}

/// Bakes tables on a device, re-baking only what changed.
pub struct Baker {
    pub(super) pipelines: BakePipelines,
    /// The last prepared bake (None before the first).
    pub(super) prepared: Option<PreparedBake>,
    pub(super) baked: Baked,
    /// The prepared steps with their reasons and the index of each one's layout in the
    /// prepared bake's `layout_buffer`.
    pub(super) pending: std::collections::VecDeque<(Step, StepReason, u32)>,
    /// r slices of the scattering table per step of a scattering order (None: a whole order
    /// per step).
    pub(super) slices_per_step: Option<u32>,
    /// Whether the transmittance and single-scattering passes are compiled for the atmosphere
    /// being baked ([`specialise`]; on unless [`Baker::set_specialised`] turned it off).
    pub(super) general: bool,
    /// The orders of the last bake of multiple scattering, as measured after each ([`convergence`]).
    pub(super) convergence: Option<OrderConvergence>,
    /// A recorded step that finishes an order, whose [`Baker::finish_step`] (its measure) has
    /// not run yet: no later step may be recorded before it.
    pub(super) awaiting_finish: Option<Step>,
    /// [`Baker::advance`]'s readback of the sums of the order `Step` finished, not yet mapped.
    pub(super) order_sums_read: Option<(Step, crate::gpu::readback::PendingRead)>,
}

/// What one call of [`Baker::advance`] did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Advance {
    /// Recorded and submitted this step (its name, as [`NodeRun::node`] gives it).
    Stepped(String),
    /// Nothing: the sums of the order just baked are not read back yet, and the next step
    /// depends on them (whether the orders stop).
    Waiting,
    /// No step is left: the tables are baked.
    Done,
}

impl Baker {
    /// A baker on `context`'s device; each pipeline is created the first time a bake needs it.
    pub fn new(context: &GpuContext) -> Result<Baker, GpuError> {
        context.check()?;
        Ok(Baker {
            pipelines: BakePipelines::new(&context.device),
            prepared: None,
            baked: Baked::default(),
            pending: Default::default(),
            slices_per_step: None,
            general: false,
            convergence: None,
            awaiting_finish: None,
            order_sums_read: None,
        })
    }

    /// Whether later bakes compile the transmittance and single-scattering passes for their
    /// atmosphere, its density profiles as literals ([`specialise::extinction_module`] and
    /// [`specialise::scattering_module`], the default: on lavapipe at the default sizes the
    /// transmittance took 39–46 ms against the general pass's 545–572 ms, and single scattering
    /// 632 against 1035 ms with Mesa's shader cache warm, docs/bench/speed/scattering-passes.md;
    /// a pipeline made again when a profile changes), or read the profiles from the uniform as
    /// every other pass does (no pipeline made again). The tables are the same.
    pub fn set_specialised(&mut self, specialised: bool) {
        self.general = !specialised;
    }

    /// Splits later bakes into steps of `slices` r slices of the scattering tables (at least
    /// 1): single scattering, each order's passes and the 4D publishes, and the transmittance
    /// and each order's indirect irradiance into as many ranges of rows; so that one step stays
    /// short on a slow adapter. None: each
    /// pass over its whole table. The tables are the same either way.
    pub fn set_slices_per_step(&mut self, slices: Option<u32>) {
        self.slices_per_step = slices.map(|slices| slices.max(1));
    }

    /// Number of compute pipelines this baker created.
    pub fn pipelines_created(&self) -> usize {
        self.pipelines.count()
    }

    /// The tables of the last complete bake (or of the one in progress).
    pub fn tables(&self) -> Option<&BakeTables> {
        self.prepared.as_ref().map(|prepared| &prepared.tables)
    }

    /// True while steps of a bake remain.
    pub fn is_baking(&self) -> bool {
        !self.pending.is_empty() || self.order_sums_read.is_some()
    }

    /// Plans a bake of `atmosphere` (its first four channels) with `settings`: only the nodes
    /// whose key changed, or whose tables were allocated anew, and what depends on them.
    /// Returns the planned steps with reasons. A bake in progress is replaced; what it left
    /// half made is made again.
    pub fn prepare(
        &mut self,
        context: &GpuContext,
        atmosphere: &Atmosphere,
        settings: &BakeSettings,
    ) -> Result<Vec<String>, FieldError> {
        atmosphere.validate()?;
        // Nothing is allocated on a lost device (wgpu's helpers would panic).
        if let Err(error) = context.check() {
            return Err(FieldError::new(
                "the GPU device",
                error,
                "accepted: a device that is not lost: make a new GpuContext and Baker",
            ));
        }
        settings.check_device_limits(context)?;
        let device = &context.device;
        let keys = node_keys(atmosphere, settings);
        let stored = StoredTables::of(atmosphere, settings);
        let inventory = tables::inventory(atmosphere, settings);
        let first_bake = self.prepared.is_none();
        let (tables, fresh) = BakeTables::allocate(
            device,
            settings,
            stored,
            inventory.clone(),
            self.prepared.take().map(|prepared| prepared.tables),
        )
        .map_err(|refused| {
            let tables::RefusedTable { spec, error } = *refused;
            let planned: u64 = inventory.iter().map(tables::TableSpec::bytes).sum();
            FieldError::new(
                spec.id.size_setting(),
                format!("{:?} (table {}: {:.1} MiB)", spec.size, spec.id.name(), crate::units::mebibytes(spec.bytes())),
                format!("accepted: sizes whose tables the device can make ({error}; the bake's tables are {:.1} MiB in all)", crate::units::mebibytes(planned)),
            )
        })?;
        let pending = schedule(
            atmosphere,
            settings,
            &inventory,
            &ScheduleState {
                keys,
                baked: self.baked,
                fresh: &fresh,
                first_bake,
                slices_per_step: self.slices_per_step,
            },
        );
        let phase_b = uniforms::table_b_phase(atmosphere);
        let layout = LutLayoutGpu {
            transmittance_size: settings.transmittance_size,
            irradiance_size: settings.irradiance_size,
            scattering_size: settings.scattering_size,
            mu_s_min: settings.max_sun_zenith_deg.to_radians().cos() as f32,
            scattering_order: 1,
            transmittance_samples: settings.transmittance_samples,
            scattering_samples: settings.scattering_samples,
            density_directions: settings.density_directions,
            mie_in_alpha: settings.mie_in_alpha_for(atmosphere) as u32,
            phase_b_kind: phase_b.gpu_code(),
            phase_b_g: phase_b.asymmetry() as f32,
            transfer_size: settings.transfer_size,
            r_slice_offset: 0,
            geometric_tail_max_ratio: GEOMETRIC_TAIL_TEXEL_RATIO as f32,
            absent_tables: stored.absent_bits(),
            mu_warp: settings.mu_warp as f32,
            _padding: [0; 2],
        };
        // Every step's layout, uploaded once: steps recorded into one encoder each bind their
        // own (a write between them would reach the GPU before any of them ran).
        // The bake reads its own table B whenever some Mie-like constituent scatters, even where
        // the frame reads single Mie from alpha: its layouts mark B absent only without one.
        let bake_absent = (stored.absent_bits() & !uniforms::ABSENT_SINGLE_B)
            | if stored.table_b_scatters {
                0
            } else {
                uniforms::ABSENT_SINGLE_B
            };
        let step_layout = |step: Step| -> LutLayoutGpu {
            let mut layout = LutLayoutGpu {
                absent_tables: bake_absent,
                ..layout
            };
            layout.scattering_order = step.order();
            layout.r_slice_offset = step.first();
            layout
        };
        let mut layout_bytes = vec![0u8; LAYOUT_STRIDE as usize * pending.len().max(1)];
        for (index, (step, _)) in pending.iter().enumerate() {
            let offset = index * LAYOUT_STRIDE as usize;
            layout_bytes[offset..offset + std::mem::size_of::<LutLayoutGpu>()]
                .copy_from_slice(bytemuck::bytes_of(&step_layout(*step)));
        }
        use wgpu::util::DeviceExt;
        let layout_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("bake layouts"),
            contents: &layout_bytes,
            // The tail's step gets its texel clamp once the orders are measured.
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let atmosphere_gpu = AtmosphereGpu::new(atmosphere, 0);
        if self.general {
            self.pipelines
                .set_atmosphere_modules(String::new(), String::new());
        } else {
            self.pipelines.set_atmosphere_modules(
                specialise::extinction_module(&atmosphere_gpu.params),
                specialise::scattering_module(&atmosphere_gpu.params),
            );
        }
        self.pipelines.set_scattering_variant(
            atmosphere_gpu.has_phase_ratios(),
            settings.scattering_size[0] * settings.scattering_size[1],
            settings.exponential_quadrature_for(atmosphere),
            settings.sub_steps_for(atmosphere),
        );
        self.prepared = Some(PreparedBake {
            tables,
            keys,
            layout,
            mie_in_alpha: settings.mie_in_alpha_for(atmosphere),
            atmosphere_buffers: AtmosphereBuffers::new(device, &atmosphere_gpu),
            layout_buffer,
        });
        if pending.iter().any(|(step, _)| *step == Step::BeginOrders) {
            self.convergence = Some(OrderConvergence::new(
                settings.orders_tolerance,
                settings.scattering_orders,
                settings.geometric_tail,
            ));
        } else if !settings.has_orders() {
            self.convergence = None;
        }
        // A node about to run holds neither its old texels nor its new ones until it finishes.
        for (step, _) in &pending {
            match step {
                Step::Publish { table, .. } => self.baked.published[published_index(*table)] = None,
                step => {
                    if let Some(slot) = self.baked.slot(step.node()) {
                        *slot = None;
                    }
                }
            }
        }
        let plan = pending
            .iter()
            .map(|(step, reason)| format!("{step}: {reason}"))
            .collect();
        // A step of the replaced bake awaiting its measure is the old bake's: no longer awaited.
        self.awaiting_finish = None;
        self.order_sums_read = None;
        self.pending = pending
            .into_iter()
            .enumerate()
            .map(|(index, (step, reason))| (step, reason, index as u32))
            .collect();
        Ok(plan)
    }

    /// Runs the next step of the prepared bake and times its passes; `None` when nothing is
    /// left.
    pub fn step(&mut self, context: &GpuContext) -> Result<Option<NodeRun>, GpuError> {
        let mut profiler = Profiler::new(context, 1);
        let mut encoder = context
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("bake step"),
            });
        let Some((step, reason)) = self.record_step(context, &mut encoder, Some(&mut profiler))?
        else {
            return Ok(None);
        };
        let passes = profiler.submit_and_time(context, encoder)?;
        let measure = self.finish_step(context, step)?;
        Ok(Some(NodeRun {
            step,
            node: step.to_string(),
            reason,
            passes,
            measure,
        }))
    }

    /// What follows a step once its commands have run on the device ([`Baker::step`] calls it;
    /// a caller of [`Baker::record_step`] calls it after submitting the encoder and before
    /// recording the next step). After the step that finishes an order: reads the order's sums
    /// back, measures it ([`OrderConvergence::record`]) and, when the orders are done, drops
    /// the orders left in the plan and keeps the geometric tail only where it is trusted. An
    /// error where orders chosen by convergence reach their ceiling unconverged.
    pub fn finish_step(
        &mut self,
        context: &GpuContext,
        step: Step,
    ) -> Result<Option<OrderMeasure>, GpuError> {
        let sums = match self.order_sums_to_read(step) {
            Some(buffer) => Some(crate::gpu::readback::read_buffer(context, buffer)?),
            None => None,
        };
        self.finish_step_with_sums(context, step, sums.as_deref())
    }

    /// The buffer of per-texel-block order sums that [`Baker::finish_step_with_sums`] needs
    /// after `step`: Some only where `step` finishes a scattering order.
    fn order_sums_to_read(&self, step: Step) -> Option<&wgpu::Buffer> {
        let tables = &self.prepared.as_ref()?.tables;
        step.finished_order(tables.settings.scattering_size[3])?;
        Some(
            tables
                .buffer(TableId::OrderSums)
                .expect("a bake with orders has its sums"),
        )
    }

    /// [`Baker::finish_step`] with the order's sums already read back (None where `step`
    /// finishes no order).
    fn finish_step_with_sums(
        &mut self,
        context: &GpuContext,
        step: Step,
        sums: Option<&[[f32; 4]]>,
    ) -> Result<Option<OrderMeasure>, GpuError> {
        if self.awaiting_finish == Some(step) {
            self.awaiting_finish = None;
        }
        let Some(prepared) = &self.prepared else {
            return Ok(None);
        };
        let tables = &prepared.tables;
        let (Some(order), Some(sums)) = (
            step.finished_order(tables.settings.scattering_size[3]),
            sums,
        ) else {
            return Ok(None);
        };
        let convergence = self
            .convergence
            .as_mut()
            .expect("prepare() starts the measures of a bake with orders");
        let measure = OrderMeasure::from_sums(order, sums, convergence.last());
        if !measure.is_finite() && convergence.tolerance.is_none() {
            // A fixed count runs its orders as planned; a sum that is not finite measures
            // nothing (the publish clamps the texels into range, as it always has).
            return Ok(None);
        }
        let decision = if measure.is_finite() {
            convergence
                .record(measure)
                .map_err(GpuError::OrdersDidNotConverge)
        } else {
            // Orders chosen by convergence cannot judge an order whose texels are NaN or
            // infinite somewhere, which the publish's clamp would hide.
            Err(GpuError::OrdersDidNotConverge(FieldError::new(
                "bake",
                format!("order {order}"),
                "the order's radiance summed to NaN or infinity over the table: the bake overflowed, and orders chosen by convergence cannot judge it; accepted: an atmosphere the tables can represent (`skylut explain` lists the limits it passes), or a fixed bake.scattering_orders",
            )))
        };
        if decision.is_err() {
            // The bake ends here, unfinished: what it left half made is made again.
            self.pending.clear();
        }
        if decision? == OrderDecision::Stop {
            let tail = convergence.adds_tail();
            convergence.tail_added = Some(tail);
            let clamp = convergence.texel_ratio_clamp() as f32;
            if let Some((_, _, layout_index)) = self
                .pending
                .iter()
                .find(|(later, _, _)| matches!(later, Step::GeometricTail { .. }))
            {
                let offset = *layout_index as u64 * LAYOUT_STRIDE
                    + std::mem::offset_of!(LutLayoutGpu, geometric_tail_max_ratio) as u64;
                context.queue.write_buffer(
                    &prepared.layout_buffer,
                    offset,
                    bytemuck::bytes_of(&clamp),
                );
            }
            self.pending.retain_mut(|(later, _, _)| match later {
                Step::OrderPart { order: later, .. } => *later <= order,
                Step::GeometricTail { order: last } => {
                    *last = order;
                    tail
                }
                _ => true,
            });
            if !self
                .pending
                .iter()
                .any(|(later, _, _)| later.node() == Node::MultipleScattering)
            {
                self.baked.multiple_scattering = Some(prepared.keys.of(Node::MultipleScattering));
            }
        }
        Ok(Some(measure))
    }

    /// Advances the prepared bake without waiting for the device: records and submits the
    /// next step untimed, and after a step that finishes an order asks for its sums and
    /// returns [`Advance::Waiting`] until the device has mapped them (a browser maps them
    /// between frames, a native device when it is polled). A frame loop that must not block
    /// calls it once a frame; the tables are those of [`Baker::bake`] once it returns
    /// [`Advance::Done`].
    pub fn advance(&mut self, context: &GpuContext) -> Result<Advance, GpuError> {
        context.check()?;
        if let Some((step, read)) = &self.order_sums_read {
            let step = *step;
            let Some(sums) = read.take::<[f32; 4]>() else {
                return Ok(Advance::Waiting);
            };
            self.order_sums_read = None;
            let sums = sums?;
            self.finish_step_with_sums(context, step, Some(&sums))?;
        }
        let mut encoder = context
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("bake step"),
            });
        let Some((step, _)) = self.record_step(context, &mut encoder, None)? else {
            return Ok(Advance::Done);
        };
        context.queue.submit([encoder.finish()]);
        match self.order_sums_to_read(step) {
            Some(buffer) => {
                let read = crate::gpu::readback::PendingRead::start(context, buffer);
                self.order_sums_read = Some((step, read));
            }
            None => {
                self.finish_step_with_sums(context, step, None)?;
            }
        }
        Ok(Advance::Stepped(step.to_string()))
    }

    /// The orders of the last bake of multiple scattering as they were measured, with what was
    /// decided from them (None: no bake with orders yet).
    pub fn convergence(&self) -> Option<&OrderConvergence> {
        self.convergence.as_ref()
    }

    /// Prepares and runs a whole bake.
    pub fn bake(
        &mut self,
        context: &GpuContext,
        atmosphere: &Atmosphere,
        settings: &BakeSettings,
    ) -> anyhow::Result<BakeReport> {
        self.bake_observed(context, atmosphere, settings, &mut |_| {})
    }

    /// [`Baker::bake`], handing `observe` each step as it finishes, with the count of steps
    /// done and planned: for a progress bar, or to keep a window responsive.
    pub fn bake_observed(
        &mut self,
        context: &GpuContext,
        atmosphere: &Atmosphere,
        settings: &BakeSettings,
        observe: &mut dyn FnMut(BakeProgress<'_>),
    ) -> anyhow::Result<BakeReport> {
        self.prepare(context, atmosphere, settings)?;
        let mut report = BakeReport::default();
        let mut ran_orders = false;
        while let Some(run) = self.step(context)? {
            ran_orders |= run.step == Step::BeginOrders;
            report.runs.push(run);
            // Orders that converge leave fewer steps than were planned.
            observe(BakeProgress {
                done: report.runs.len(),
                total: report.runs.len() + self.pending.len(),
                run: report.runs.last().expect("the step just pushed"),
            });
        }
        if ran_orders {
            report.orders = self.convergence.clone();
        }
        Ok(report)
    }

    /// Steps of the prepared bake not yet run.
    pub fn steps_left(&self) -> usize {
        self.pending.len()
    }

    /// Bytes of the bake's textures and buffers now allocated; 0 before the first bake.
    pub fn allocated_bytes(&self) -> u64 {
        self.tables().map_or(0, BakeTables::bytes)
    }

    /// The atmosphere of the last prepared bake on the GPU (bind group 0 of every pass).
    pub fn atmosphere_buffers(&self) -> Option<&AtmosphereBuffers> {
        self.prepared
            .as_ref()
            .map(|prepared| &prepared.atmosphere_buffers)
    }

    /// The layout of the tables now in the textures.
    pub fn layout(&self) -> Option<LutLayoutGpu> {
        self.prepared.as_ref().map(|prepared| prepared.layout)
    }
}
