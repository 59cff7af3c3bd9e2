//! The viewer's bakes: the quick tables of its first frames, the bake of the scene's tables a
//! step per frame, and the terrain's height field.

use super::*;

impl Viewer {
    /// Bakes the fast preset's tables at once (seconds on a software adapter), for the frames
    /// drawn while the scene's own bake a step a frame; nothing where the scene's own tables are
    /// no larger than the fast preset's.
    pub(super) fn bake_quick_tables(&mut self) -> anyhow::Result<()> {
        let own = BakeSettings::from_scene(&self.scene);
        let mut quick_scene = self.scene.clone();
        quick_scene.bake = crate::scene::Quality::Fast.apply(&self.scene.bake);
        let quick = BakeSettings::from_scene(&quick_scene);
        let cost = |settings: &BakeSettings| {
            settings.scattering_texels() * settings.scattering_orders.max(1) as u64
        };
        if cost(&quick) >= cost(&own) {
            return Ok(());
        }
        let started = Instant::now();
        let tables = source::obtain(
            &self.context,
            &quick_scene,
            source::TableSource::Bake,
            &mut |_| {},
            &mut |_| {},
        )?;
        self.tables = FrameTables::Obtained {
            tables: Box::new(tables),
            quick: true,
        };
        self.log(format!(
            "the fast preset's tables in {:.1} s, for the first frames; baking the scene's own",
            started.elapsed().as_secs_f64()
        ));
        Ok(())
    }

    pub(crate) fn log(&mut self, line: String) {
        self.panel.numbers.bake_log.push_front(line);
        self.panel.numbers.bake_log.truncate(12);
    }

    /// The tables of the scene's atmosphere and settings, if they differ from the last bake's:
    /// prepares the bake graph, which re-bakes only the nodes whose inputs changed.
    pub(super) fn prepare_bake(&mut self) -> anyhow::Result<()> {
        let settings = BakeSettings::from_scene(&self.scene);
        if self.baked_for.as_ref() == Some(&(self.scene.atmosphere.clone(), settings.clone())) {
            self.rebake_wanted = false;
            return Ok(());
        }
        // A bake in progress finishes first (latest edit wins after it), so that a slider
        // dragged every frame still gets whole, consistent tables on screen.
        if self.baker.is_baking() {
            self.rebake_wanted = true;
            return Ok(());
        }
        self.rebake_wanted = false;
        if let Err(error) = settings.check_device_limits(&self.context) {
            self.panel.numbers.scene_error = Some(error.to_string());
            return Ok(());
        }
        match self
            .baker
            .prepare(&self.context, &self.scene.atmosphere, &settings)
        {
            Ok(nodes) => {
                let line = if nodes.is_empty() {
                    "nothing to re-bake".to_string()
                } else {
                    format!("re-baking: {}", nodes.join(", "))
                };
                self.log(line);
                self.baked_for = Some((self.scene.atmosphere.clone(), settings));
            }
            Err(error) => self.panel.numbers.scene_error = Some(error.to_string()),
        }
        Ok(())
    }

    /// Re-resolves the scene from the edited file; on success re-bakes what changed.
    pub(crate) fn apply_file(&mut self) -> anyhow::Result<()> {
        match Scene::resolve(self.panel.file.clone()) {
            Ok(scene) => {
                self.scene = scene;
                self.panel.numbers.scene_error = None;
                self.prepare_bake()
            }
            Err(error) => {
                self.panel.numbers.scene_error = Some(error.to_string());
                Ok(())
            }
        }
    }

    pub(crate) fn is_baking(&self) -> bool {
        self.baker.is_baking()
    }

    /// One bake step, when a bake is pending.
    pub(super) fn step_bake(&mut self) -> anyhow::Result<()> {
        if !self.baker.is_baking() {
            return Ok(());
        }
        let started = Instant::now();
        let step = match self.baker.step(&self.context) {
            // Orders that do not converge within their ceiling: the panel says so, the frames
            // keep the tables they had.
            Err(crate::gpu::GpuError::OrdersDidNotConverge(error)) => {
                self.panel.numbers.scene_error = Some(error.to_string());
                self.log(format!("bake stopped: {error}"));
                return Ok(());
            }
            step => step?,
        };
        if let Some(run) = step {
            let wall_ms = started.elapsed().as_secs_f64() * 1e3;
            let gpu_ms: f64 = run
                .passes
                .iter()
                .map(|pass| pass.milliseconds)
                .fold(0.0, |sum, ms| sum + ms);
            self.panel
                .numbers
                .bake_timings
                .retain(|(node, _, _)| *node != run.node);
            self.panel
                .numbers
                .bake_timings
                .push((run.node.clone(), gpu_ms, wall_ms));
            self.log(format!(
                "{} (GPU {gpu_ms:.1} ms, wall {wall_ms:.1} ms): {}",
                run.node, run.reason
            ));
            if let Some(measure) = run.measure {
                self.log(format!(
                    "order {} changed the sky by {}",
                    measure.order,
                    crate::bake::convergence::percent(measure.change())
                ));
            }
        }
        if !self.baker.is_baking() {
            self.tables = FrameTables::Baker;
            self.log("bake finished".to_string());
            if let Some(orders) = self.baker.convergence() {
                self.log(format!("orders: {}", orders.summary()));
            }
            if self.rebake_wanted {
                self.prepare_bake()?;
            }
        }
        Ok(())
    }

    /// The terrain of the scene at the current time and position, regenerated when it changed.
    pub(super) fn update_terrain(&mut self) -> anyhow::Result<()> {
        if !self.scene.effects.terrain {
            return Ok(());
        }
        let mut params = TerrainParamsGpu::new(&self.scene.terrain, self.time_s, HEIGHTMAP_SIZE);
        params.noise_offset_km[0] += self.position_km[0] as f32;
        params.noise_offset_km[1] += self.position_km[1] as f32;
        if self.terrain_params != Some(params) {
            let (surface, _) =
                self.terrain_generator
                    .generate(&self.context, params, self.terrain.take())?;
            self.terrain = Some(surface);
            self.terrain_params = Some(params);
        }
        Ok(())
    }
}
