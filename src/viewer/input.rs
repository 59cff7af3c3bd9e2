//! The viewer's input: keys, the mouse's orbit and the sun placed at the pointer.

use super::*;

impl Viewer {
    /// Handles one window event; false when the viewer should close.
    pub(super) fn handle(
        &mut self,
        event_loop: &ActiveEventLoop,
        event: WindowEvent,
    ) -> anyhow::Result<bool> {
        let response = self.egui_state.on_window_event(&self.window, &event);
        match event {
            WindowEvent::CloseRequested => return Ok(false),
            WindowEvent::Resized(size) => {
                self.config.width = size.width.max(1);
                self.config.height = size.height.max(1);
                self.surface.configure(&self.context.device, &self.config);
            }
            WindowEvent::KeyboardInput { event, .. } if !response.consumed => {
                if let PhysicalKey::Code(code) = event.physical_key {
                    match event.state {
                        ElementState::Pressed => {
                            if !self.keys_down.contains(&code) {
                                self.keys_down.push(code);
                            }
                            match code {
                                KeyCode::F12 | KeyCode::KeyP => {
                                    self.panel.screenshot_requested = true
                                }
                                KeyCode::Escape => return Ok(false),
                                _ => {}
                            }
                        }
                        ElementState::Released => self.keys_down.retain(|key| *key != code),
                    }
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let pressed =
                    state == ElementState::Pressed && !self.egui_context.egui_wants_pointer_input();
                match button {
                    MouseButton::Left => self.pointer.looking = pressed,
                    MouseButton::Middle => self.pointer.orbiting = pressed,
                    MouseButton::Right => self.pointer.placing_sun = pressed,
                    _ => {}
                }
                if pressed && button == MouseButton::Right {
                    self.place_sun_at_pointer();
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (Some((x, y)), true) = (self.pointer.position, self.pointer.looking) {
                    let degrees_per_pixel = self.scene.camera.fov_deg / self.config.height as f64;
                    let camera = &mut self.panel.file.camera;
                    camera.view_azimuth_deg = (camera.view_azimuth_deg
                        + (position.x - x) * degrees_per_pixel)
                        .rem_euclid(360.0);
                    camera.view_zenith_deg = (camera.view_zenith_deg
                        + (position.y - y) * degrees_per_pixel)
                        .clamp(0.0, 180.0);
                    self.scene.camera = self.panel.file.camera.clone();
                }
                if let (Some((x, y)), true) = (self.pointer.position, self.pointer.orbiting) {
                    self.orbit(position.x - x, position.y - y);
                }
                self.pointer.position = Some((position.x, position.y));
                if self.pointer.placing_sun {
                    self.place_sun_at_pointer();
                }
            }
            WindowEvent::MouseWheel { delta, .. } if !response.consumed => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y as f64,
                    MouseScrollDelta::PixelDelta(position) => position.y / 40.0,
                };
                self.panel.file.camera.fov_deg =
                    (self.panel.file.camera.fov_deg * (1.0 - 0.1 * lines)).clamp(1.0, 150.0);
                self.scene.camera = self.panel.file.camera.clone();
            }
            WindowEvent::RedrawRequested => return self.redraw(event_loop),
            _ => {}
        }
        Ok(true)
    }

    /// Moves the camera onto the highest point of the terrain now around it (searched on a
    /// 96 × 96 grid of the CPU noise over the inner 80 % of the extent), 2 m above it, looking
    /// at the horizon.
    pub(crate) fn stand_on_highest_point(&mut self) {
        let Some(params) = self.terrain_params else {
            return;
        };
        let half = 0.4 * params.extent_km;
        let mut best = ([0.0f32, 0.0], f32::MIN);
        for index in 0..96 * 96 {
            let p = [
                (index % 96) as f32 / 95.0 * 2.0 * half - half,
                (index / 96) as f32 / 95.0 * 2.0 * half - half,
            ];
            let height = crate::terrain::noise::terrain_height_km(p, &params);
            if height > best.1 {
                best = (p, height);
            }
        }
        self.position_km = [
            self.position_km[0] + best.0[0] as f64,
            self.position_km[1] + best.0[1] as f64,
        ];
        let camera = &mut self.panel.file.camera;
        camera.altitude_m = 2.0;
        camera.view_zenith_deg = 91.0;
        self.scene.camera = camera.clone();
        self.panel.status = format!(
            "on the highest point in view, {:.0} m up",
            crate::units::m_from_km(best.1 as f64)
        );
    }

    /// Orbits the camera around the ground point it looks at (middle-button drag): sideways
    /// turns around it, up and down tilts the view. The point is where a ray along the view
    /// meets the ground plane below, at most 50 km ahead (5 km when looking up).
    pub(super) fn orbit(&mut self, dx: f64, dy: f64) {
        let camera = &mut self.panel.file.camera;
        let depression = (camera.view_zenith_deg - 90.0).to_radians();
        let height_km = crate::units::km_from_m(camera.altitude_m);
        let distance_km = if depression > 0.01 {
            (height_km / depression.tan()).clamp(0.1, 50.0)
        } else {
            5.0
        };
        let azimuth = camera.view_azimuth_deg.to_radians();
        let target = [
            self.position_km[0] + distance_km * azimuth.cos(),
            self.position_km[1] + distance_km * azimuth.sin(),
        ];
        let turned = azimuth - dx * 0.005;
        self.position_km = [
            target[0] - distance_km * turned.cos(),
            target[1] - distance_km * turned.sin(),
        ];
        camera.view_azimuth_deg = turned.to_degrees().rem_euclid(360.0);
        camera.view_zenith_deg = (camera.view_zenith_deg + dy * 0.1).clamp(90.5, 180.0);
        self.scene.camera = camera.clone();
    }

    /// Puts the sun where the pointer is in the sky (right-button drag).
    pub(super) fn place_sun_at_pointer(&mut self) {
        let Some((x, y)) = self.pointer.position else {
            return;
        };
        let settings = self.frame_settings();
        let scale = self.panel.render_scale as f64;
        let direction = settings.pixel_direction(
            ((x * scale) as u32).min(settings.width - 1),
            ((y * scale) as u32).min(settings.height - 1),
        );
        self.panel.file.sun.zenith_deg = direction.z.clamp(-1.0, 1.0).acos().to_degrees();
        self.panel.file.sun.azimuth_deg = direction.y.atan2(direction.x).to_degrees();
        self.scene.sun = self.panel.file.sun.clone();
    }
}
