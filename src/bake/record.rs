//! Recording a step of a prepared bake: each step's pass, its named resources and its extent.

use super::*;

impl Baker {
    /// Records the next step of the prepared bake into `encoder` (timed by `profiler` when
    /// given) without submitting it; returns the step and why it runs, `None` when nothing is
    /// left. The caller submits the encoder; the steps recorded into one encoder run in order.
    pub fn record_step(
        &mut self,
        context: &GpuContext,
        encoder: &mut wgpu::CommandEncoder,
        mut profiler: Option<&mut Profiler>,
    ) -> Result<Option<(Step, StepReason)>, GpuError> {
        context.check()?;
        // The steps after an order depend on its measure (whether to stop, the tail's clamp).
        if let Some(unfinished) = self.awaiting_finish {
            return Err(GpuError::StepNotFinished(unfinished.to_string()));
        }
        let Some((step, reason, layout_index)) = self.pending.pop_front() else {
            return Ok(None);
        };
        // A pending step was scheduled by prepare(), which made the bake it belongs to.
        let Some(prepared) = &self.prepared else {
            return Err(GpuError::NotBaked);
        };
        if step
            .finished_order(prepared.tables.settings.scattering_size[3])
            .is_some()
        {
            self.awaiting_finish = Some(step);
        }
        let PreparedBake {
            tables,
            layout,
            layout_buffer,
            atmosphere_buffers: atmosphere,
            keys,
            mie_in_alpha,
        } = prepared;
        let layout_offset = layout_index * LAYOUT_STRIDE as u32;
        let settings = &tables.settings;
        let slots = tables::delta_slots(settings);
        let slot = |order: u32| (order % slots as u32) as u8;
        let view = |id: TableId| tables.view(id);
        let buffer = |id: TableId| {
            tables
                .buffer(id)
                .expect("the pass's buffer is in the inventory")
        };
        let [nu, mu_s, mu, _] = settings.scattering_size;
        // The single- and multiple-scattering passes: workgroups of one (μ, r) ray each, as
        // many per ν·μs row as their compiled texels per invocation need.
        let row_workgroups = self.pipelines.row_split().workgroups;
        let context_device = &context.device;
        let texture = |id: TableId| Resource::Texture(view(id).expect("the pass's table"));
        let buffer_resource = |id: TableId| Resource::Buffer(buffer(id));
        // The pass is the step's own (`Step::pass`, which the plan reads too).
        let pass = step.pass();
        let mut run = |extent: Extent,
                       resources: &[(&str, Resource)],
                       encoder: &mut wgpu::CommandEncoder|
         -> Result<(), GpuError> {
            self.pipelines.record(
                context_device,
                encoder,
                profiler.as_deref_mut(),
                pass.expect("a step of a compute pass"),
                extent,
                atmosphere,
                layout_buffer,
                layout_offset,
                resources,
            )
        };
        match step {
            Step::Transmittance { count, .. } => run(
                Extent::Invocations([settings.transmittance_size[0], count, 1]),
                &[("transmittance_out", texture(TableId::BakeTransmittance))],
                encoder,
            )?,
            Step::MultipleScatteringTransfer => {
                let [width, height] = settings.transfer_size;
                run(
                    Extent::Invocations([width, height, 1]),
                    &[
                        ("transmittance_table", texture(TableId::BakeTransmittance)),
                        ("transfer_out", buffer_resource(TableId::Transfer)),
                    ],
                    encoder,
                )?
            }
            Step::SingleScattering { count, .. } => run(
                Extent::Workgroups([row_workgroups, mu, count]),
                &[
                    ("transmittance_table", texture(TableId::BakeTransmittance)),
                    ("single_a_out", texture(TableId::SingleA)),
                    ("single_b_out", texture(TableId::SingleB)),
                ],
                encoder,
            )?,
            Step::BeginOrders => {
                encoder.clear_buffer(buffer(TableId::MultipleSum), 0, None);
                encoder.clear_buffer(buffer(TableId::IrradianceSum), 0, None);
                encoder.clear_buffer(buffer(TableId::DensitySum), 0, None);
            }
            Step::OrderPart { part, .. } => {
                let order = step.order();
                // Order n's light: single scattering, and from n = 3 the delta multiple and the
                // ground irradiance of order n − 1 (order 2's ground light is the direct
                // sunlight, which its incident radiance computes from the transmittance).
                let mut light = vec![
                    ("single_a_table", texture(TableId::SingleA)),
                    ("single_b_table", texture(TableId::SingleB)),
                ];
                if order > 2 {
                    light.push((
                        "delta_multiple_table",
                        texture(TableId::DeltaMultiple(slot(order - 1))),
                    ));
                }
                let transmittance = ("transmittance_table", texture(TableId::BakeTransmittance));
                match part {
                    OrderPart::Incident { count, .. } => {
                        let steps = tables::density_theta_steps(settings);
                        let mut resources = light;
                        resources.push(transmittance);
                        resources.push(("incident_out", texture(TableId::IncidentRadiance)));
                        if order > 2 {
                            resources.push((
                                "delta_irradiance_table",
                                texture(TableId::DeltaIrradiance(slot(order - 1))),
                            ));
                        }
                        run(
                            Extent::Invocations([steps * steps, mu_s, count]),
                            &resources,
                            encoder,
                        )?
                    }
                    OrderPart::Density { count, .. } => {
                        // A workgroup is `@workgroup_size` μ rows of one chunk of
                        // NU_PER_INVOCATION ν slices.
                        let interface = self
                            .pipelines
                            .interface(context_device, Pass::ScatteringDensity)?;
                        let mu_blocks = mu.div_ceil(interface.workgroup_size[0]);
                        let nu_chunks = nu.div_ceil(interface.constant("NU_PER_INVOCATION")?);
                        self.pipelines.record(
                            context_device,
                            encoder,
                            profiler.as_deref_mut(),
                            Pass::ScatteringDensity,
                            Extent::Workgroups([mu_blocks * nu_chunks, mu_s, count]),
                            atmosphere,
                            layout_buffer,
                            layout_offset,
                            &[
                                ("density_out", texture(TableId::Density)),
                                ("incident", texture(TableId::IncidentRadiance)),
                                ("density_accumulated", buffer_resource(TableId::DensitySum)),
                            ],
                        )?
                    }
                    OrderPart::Irradiance { count, .. } => {
                        let mut resources = light;
                        resources.push((
                            "delta_irradiance_out",
                            texture(TableId::DeltaIrradiance(slot(order))),
                        ));
                        resources.push((
                            "irradiance_accumulated",
                            buffer_resource(TableId::IrradianceSum),
                        ));
                        run(
                            Extent::Invocations([settings.irradiance_size[0], count, 1]),
                            &resources,
                            encoder,
                        )?
                    }
                    OrderPart::Multiple { count, .. } => run(
                        Extent::Workgroups([row_workgroups, mu, count]),
                        &[
                            transmittance,
                            ("density_table", texture(TableId::Density)),
                            // Single scattering, for the sky's sum the order's change is
                            // measured against.
                            ("single_a_table", texture(TableId::SingleA)),
                            ("single_b_table", texture(TableId::SingleB)),
                            (
                                "delta_multiple_out",
                                texture(TableId::DeltaMultiple(slot(order))),
                            ),
                            (
                                "multiple_accumulated",
                                buffer_resource(TableId::MultipleSum),
                            ),
                            ("order_sums", buffer_resource(TableId::OrderSums)),
                        ],
                        encoder,
                    )?,
                }
            }
            Step::GeometricTail { order } => {
                // Order N's delta tables in group 2, order N − 1's in its own group.
                let [irradiance_width, irradiance_height] = settings.irradiance_size;
                run(
                    Extent::Invocations([
                        (nu * mu_s).max(irradiance_width),
                        mu.max(irradiance_height),
                        settings.scattering_size[3],
                    ]),
                    &[
                        (
                            "delta_irradiance_table",
                            texture(TableId::DeltaIrradiance(slot(order))),
                        ),
                        (
                            "delta_multiple_table",
                            texture(TableId::DeltaMultiple(slot(order))),
                        ),
                        (
                            "delta_multiple_previous",
                            texture(TableId::DeltaMultiple(slot(order - 1))),
                        ),
                        (
                            "delta_irradiance_previous",
                            texture(TableId::DeltaIrradiance(slot(order - 1))),
                        ),
                        (
                            "multiple_accumulated",
                            buffer_resource(TableId::MultipleSum),
                        ),
                        (
                            "irradiance_accumulated",
                            buffer_resource(TableId::IrradianceSum),
                        ),
                        ("density_table", texture(TableId::Density)),
                        ("density_accumulated", buffer_resource(TableId::DensitySum)),
                    ],
                    encoder,
                )?
            }
            Step::Publish {
                table,
                first,
                count,
            } => {
                let spec = tables.spec(table).expect("a published table");
                let target = view(table).expect("a published texture");
                let source = match table {
                    TableId::Transmittance => pipelines::PublishSource::Texture2d(
                        view(TableId::BakeTransmittance).expect("table"),
                    ),
                    TableId::Irradiance => {
                        pipelines::PublishSource::Buffer(buffer(TableId::IrradianceSum))
                    }
                    TableId::Scattering => pipelines::PublishSource::Texture3d {
                        texture: view(TableId::SingleA).expect("table"),
                        alpha: (layout.mie_in_alpha == 1)
                            .then(|| view(TableId::SingleB).expect("table")),
                    },
                    TableId::SingleMie => pipelines::PublishSource::Texture3d {
                        texture: view(TableId::SingleB).expect("table"),
                        alpha: None,
                    },
                    TableId::MultipleDensity => {
                        pipelines::PublishSource::Buffer(buffer(TableId::DensitySum))
                    }
                    _ => pipelines::PublishSource::Buffer(buffer(TableId::MultipleSum)),
                };
                let precision = tables::precision_of(spec.format);
                let [width, height, _] = spec.extent();
                self.pipelines.record_publish(
                    context_device,
                    encoder,
                    profiler,
                    &source,
                    target,
                    [width, height, count],
                    first,
                    spec.storage == TableStorage::Texture3d,
                    precision,
                )?;
            }
        }
        // The node is done once no step of it remains.
        match step {
            Step::Publish { table, .. }
                if !self.pending.iter().any(|(later, _, _)| matches!(later, Step::Publish { table: other, .. } if *other == table)) => {
                    self.baked.published[published_index(table)] = Some(publish_key(table, keys, *mie_in_alpha));
                }
            step if !self.pending.iter().any(|(later, _, _)| later.node() == step.node()) => {
                if let Some(slot) = self.baked.slot(step.node()) {
                    *slot = Some(keys.of(step.node()));
                }
            }
            _ => {}
        }
        Ok(Some((step, reason)))
    }
}
