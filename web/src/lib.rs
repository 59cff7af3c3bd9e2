//! skylut in a web page: the engine compiled to wasm32, baking its tables on the visitor's GPU
//! through WebGPU and drawing the sky, the terrain and the aerial perspective on a canvas.
//!
//! The page (`web/index.html`, built by `tools/web.sh build`) holds a canvas `#skylut`, the
//! controls (inputs naming the scene-file field each sets, [`CONTROL_ATTRIBUTE`]), a
//! `#numbers` block and an `#error` block. Scene knobs come from the address (`?quality=fast&sun_zenith_deg=60`,
//! [`skylut::scene::scene_from_query`]). Nothing blocks: the bake advances a few steps a frame
//! ([`Baker::advance`]), its order sums are read back when the browser maps them, and frames
//! are untimed on the device (the page's own clock gives the frame time).
//!
//! What a test reads: `document.title` is `skylut: ready` once the first frame from freshly
//! baked tables has been drawn (its commands done on the device), or `skylut: error: …`;
//! `window.skylut` is `{ adapter, bakeMs, frameMs, tables, frames, bakes, baking, orders }`
//! (`orders`: each scattering order's measure, as a table set's manifest records them).

use skylut::bake::{Advance, BakeSettings, Baker};
use skylut::gpu::uniforms::table_scattering;
use skylut::gpu::GpuContext;
use skylut::render::frame::FrameSettings;
use skylut::render::present::Presenter;
use skylut::render::{GpuTables, Renderer};
use skylut::scene::Scene;
use skylut::terrain::{TerrainGenerator, TerrainParamsGpu, TerrainSurface, HEIGHTMAP_SIZE};
use skylut::wgpu;
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::{Arc, Mutex};
use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;

/// Bake steps a frame records before it draws, on a software adapter and on a GPU (a step is
/// one r slice of the scattering table on the first, eight on the second, as the native
/// viewer's). A frame's commands are not waited for, but the next frame starts only once they
/// are done ([`Flight`]), so the queue never holds more than one frame's work.
const BAKE_STEPS_PER_FRAME: [u32; 2] = [4, 16];

/// How the page's controls are found: each input with this attribute sets the scene-file field
/// it names (`data-field="sun.zenith_deg"`); a range gives its number, a checkbox true or false.
const CONTROL_ATTRIBUTE: &str = "data-field";
/// The attribute the page's script sets on a control once the visitor has moved it: only those
/// join the address's knobs, so an untouched control never overrides the address.
const TOUCHED_ATTRIBUTE: &str = "data-touched";

/// The page's start: runs [`Page::open`] and then a frame per animation frame; any error ends
/// in the title and on the page.
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| report_error(&format!("panic: {info}"))));
    wasm_bindgen_futures::spawn_local(async {
        match Page::open().await {
            Ok(page) => run_frames(page),
            Err(error) => report_error(&format!("{error:#}")),
        }
    });
}

/// What the page holds between frames.
struct Page {
    context: GpuContext,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    presenter: Presenter,
    renderer: Renderer,
    baker: Baker,
    terrain_generator: TerrainGenerator,
    terrain: Option<(TerrainParamsGpu, TerrainSurface)>,
    scene: Scene,
    /// The address's query (its knobs) and the touched controls' `field=value` pairs the scene
    /// was last resolved from.
    query: String,
    applied_controls: String,
    /// The atmosphere and settings the baker's tables are (being) baked for.
    baked_for: Option<(skylut::atmosphere::Atmosphere, BakeSettings)>,
    /// Whether the baker holds finished tables to draw with.
    has_tables: bool,
    /// The page's clock when the bake in progress began (ms).
    bake_started_ms: f64,
    /// How long the last finished bake took, from its first step to its last step's submission
    /// (ms; its commands end on the device before the frame that follows).
    bake_ms: Option<f64>,
    /// The first frame from fresh tables is drawn and the title is being set.
    ready: bool,
    frames: u32,
    /// Bakes finished: the first, then one per change of the atmosphere.
    bakes: u32,
    flight: Arc<Mutex<Flight>>,
}

/// The page's commands in flight: at most one frame's (bake steps and the frame), so that a
/// slow device is never sent more than it can do. Its done callback measures the frame time.
#[derive(Default)]
struct Flight {
    /// A frame's commands are submitted and not done yet.
    busy: bool,
    /// When the last frame's commands were done (the page's clock, ms).
    last_done_ms: Option<f64>,
    /// Between the last two frames done (ms): the frame time a visitor sees.
    frame_ms: f64,
}

impl Page {
    async fn open() -> anyhow::Result<Page> {
        let window = web_sys::window().ok_or_else(|| anyhow::anyhow!("no window"))?;
        let document = window
            .document()
            .ok_or_else(|| anyhow::anyhow!("no document"))?;
        let query = window.location().search().unwrap_or_default();
        let scene = skylut::scene::scene_from_query(&query)?;
        let has_webgpu =
            js_sys::Reflect::has(&window.navigator(), &JsValue::from_str("gpu")).unwrap_or(false);
        if !has_webgpu {
            anyhow::bail!(
                "this browser has no WebGPU (navigator.gpu is missing): skylut bakes its tables with compute shaders, which WebGL cannot run; open the page in a browser with WebGPU on (Chrome or Edge 113+, Firefox 141+, Safari 26+)"
            );
        }
        let canvas: web_sys::HtmlCanvasElement = document
            .get_element_by_id("skylut")
            .ok_or_else(|| anyhow::anyhow!("the page has no canvas #skylut"))?
            .dyn_into()
            .map_err(|_| anyhow::anyhow!("#skylut is not a canvas"))?;
        canvas.set_width(scene.render.width);
        canvas.set_height(scene.render.height);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::BROWSER_WEBGPU,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let surface = instance.create_surface(wgpu::SurfaceTarget::Canvas(canvas))?;
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: Some(&surface),
                apply_limit_buckets: false,
            })
            .await
            .map_err(|_| {
                anyhow::anyhow!(
                    "this browser offers no WebGPU adapter (WebGPU is off, or its GPU is blocklisted: chrome://gpu tells): skylut bakes its tables with compute shaders, which need one"
                )
            })?;
        let mut context = GpuContext::from_adapter(&adapter).await?;
        if context.adapter.name.is_empty() {
            // Browsers keep GPUAdapterInfo.description empty; its vendor and architecture are
            // what they tell.
            context.adapter.name = browser_adapter_name(&window).await;
        }
        let config = skylut::render::present::surface_configuration(
            &surface.get_capabilities(&adapter),
            [scene.render.width, scene.render.height],
            wgpu::TextureUsages::empty(),
        )
        .ok_or_else(|| anyhow::anyhow!("the canvas offers no surface format"))?;
        let format = config.format;
        surface.configure(&context.device, &config);
        Renderer::check_size(&context, scene.render.width, scene.render.height)?;
        let presenter = Presenter::new(&context, format)?;
        let mut renderer = Renderer::new(&context)?;
        renderer.set_timed(false);
        let mut baker = Baker::new(&context)?;
        // Short steps on a software adapter (one r slice of the scattering table), as the
        // native viewer takes, so that a frame is never held long by the bake.
        baker.set_slices_per_step(Some(if context.adapter.is_software() { 1 } else { 8 }));
        let terrain_generator = TerrainGenerator::new(&context)?;
        let mut page = Page {
            context,
            surface,
            config,
            presenter,
            renderer,
            baker,
            terrain_generator,
            terrain: None,
            scene,
            query,
            applied_controls: String::new(),
            baked_for: None,
            has_tables: false,
            bake_started_ms: 0.0,
            bake_ms: None,
            ready: false,
            frames: 0,
            bakes: 0,
            flight: Default::default(),
        };
        page.show_controls(&document);
        page.prepare_bake(now_ms())?;
        Ok(page)
    }

    /// Sets each control to the scene's value where the scene file has the field (the address
    /// may have set it); a field the file leaves to its default keeps the page's value.
    fn show_controls(&self, document: &web_sys::Document) {
        let file = toml::Value::try_from(self.scene.to_file())
            .unwrap_or_else(|_| toml::Value::Table(toml::Table::new()));
        for (input, field) in controls(document) {
            match field
                .split('.')
                .try_fold(&file, |value, key| value.get(key))
            {
                Some(toml::Value::Boolean(on)) => input.set_checked(*on),
                Some(toml::Value::Float(number)) => input.set_value_as_number(*number),
                Some(toml::Value::Integer(number)) => input.set_value_as_number(*number as f64),
                _ => {}
            }
        }
    }

    /// Resolves the scene again when a touched control's value changed: the address's knobs,
    /// then each touched control's `field=value`, read as an address is
    /// ([`skylut::scene::scene_from_query`]). A refused value is shown and leaves the scene as
    /// it was; a changed atmosphere or bake is re-baked by [`Page::prepare_bake`].
    fn read_controls(&mut self, document: &web_sys::Document) {
        let pairs: Vec<String> = controls(document)
            .into_iter()
            .filter(|(input, _)| input.has_attribute(TOUCHED_ATTRIBUTE))
            .map(|(input, field)| {
                let value = if input.type_() == "checkbox" {
                    input.checked().to_string()
                } else {
                    input.value()
                };
                format!("{field}={value}")
            })
            .collect();
        let applied = pairs.join("&");
        if applied == self.applied_controls {
            return;
        }
        self.applied_controls = applied.clone();
        let query = format!("{}&{applied}", self.query.trim_start_matches('?'));
        match skylut::scene::scene_from_query(&query) {
            Ok(scene) => {
                self.scene = scene;
                show_error(None);
            }
            Err(error) => show_error(Some(&error.to_string())),
        }
    }

    /// Prepares a bake of the scene's tables where they differ from those baked or being
    /// baked (a bake in progress finishes first).
    fn prepare_bake(&mut self, now_ms: f64) -> anyhow::Result<()> {
        let settings = BakeSettings::from_scene(&self.scene);
        let wanted = (self.scene.atmosphere.clone(), settings.clone());
        if self.baked_for.as_ref() == Some(&wanted) || self.baker.is_baking() {
            return Ok(());
        }
        settings.check_device_limits(&self.context)?;
        self.baker
            .prepare(&self.context, &self.scene.atmosphere, &settings)?;
        self.baked_for = Some(wanted);
        self.bake_started_ms = now_ms;
        Ok(())
    }

    /// One animation frame: the controls, then, once the last frame's commands are done, bake
    /// steps and the frame.
    fn frame(&mut self) -> anyhow::Result<()> {
        self.context.check()?;
        let document = web_sys::window()
            .and_then(|window| window.document())
            .ok_or_else(|| anyhow::anyhow!("no document"))?;
        self.read_controls(&document);
        self.show_numbers(&document);
        if flight(&self.flight).busy {
            return Ok(());
        }
        self.prepare_bake(now_ms())?;
        let mut fresh_tables = false;
        let steps = BAKE_STEPS_PER_FRAME[usize::from(!self.context.adapter.is_software())];
        for _ in 0..steps {
            if !self.baker.is_baking() {
                break;
            }
            if self.baker.advance(&self.context)? == Advance::Waiting {
                break;
            }
            if !self.baker.is_baking() {
                self.bakes += 1;
                self.has_tables = true;
                fresh_tables = true;
                self.bake_ms = Some(now_ms() - self.bake_started_ms);
            }
        }
        if self.has_tables {
            self.draw()?;
        }
        // Ready once the first frame from fresh tables is done on the device.
        let announce_ready = fresh_tables && !self.ready;
        self.ready |= announce_ready;
        flight(&self.flight).busy = true;
        let flight = self.flight.clone();
        self.context.queue.on_submitted_work_done(move || {
            let mut flight = self::flight(&flight);
            let now = now_ms();
            if let Some(last) = flight.last_done_ms {
                flight.frame_ms = now - last;
            }
            flight.last_done_ms = Some(now);
            flight.busy = false;
            if announce_ready {
                if let Some(document) = web_sys::window().and_then(|window| window.document()) {
                    if !document.title().starts_with("skylut: error") {
                        document.set_title("skylut: ready");
                    }
                }
            }
        });
        Ok(())
    }

    /// Renders the scene's frame and draws it on the canvas.
    fn draw(&mut self) -> anyhow::Result<()> {
        let scene = &self.scene;
        let terrain_params = if scene.effects.terrain {
            let params = TerrainParamsGpu::new(&scene.terrain, 0.0, HEIGHTMAP_SIZE);
            if self.terrain.as_ref().map(|(made, _)| made) != Some(&params) {
                let previous = self.terrain.take().map(|(_, surface)| surface);
                let (surface, _) =
                    self.terrain_generator
                        .generate(&self.context, params, previous)?;
                self.terrain = Some((params, surface));
            }
            self.terrain.as_ref()
        } else {
            None
        };
        let mut settings =
            FrameSettings::from_scene(scene, terrain_params.map(|(params, _)| params));
        settings.frame_index = self.frames;
        let (a, b) = table_scattering(&scene.atmosphere);
        let tables = GpuTables::from_baker(&self.baker)?;
        self.renderer.render(
            &self.context,
            &tables,
            terrain_params.map(|(_, surface)| surface),
            &settings,
            a,
            b,
        )?;
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame)
            | wgpu::CurrentSurfaceTexture::Suboptimal(frame) => frame,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.context.device, &self.config);
                return Ok(());
            }
            _ => return Ok(()),
        };
        let view = frame
            .texture
            .create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder =
            self.context
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("canvas"),
                });
        let (_, ldr) = self
            .renderer
            .targets()
            .ok_or_else(|| anyhow::anyhow!("the renderer drew no frame"))?;
        self.presenter.record(
            &self.context,
            &mut encoder,
            &view,
            [self.config.width, self.config.height],
            ldr,
            [settings.width, settings.height],
        );
        self.context.queue.submit([encoder.finish()]);
        self.context.queue.present(frame);
        self.frames += 1;
        Ok(())
    }

    /// What was baked and how long things took: on the page and in `window.skylut`.
    fn show_numbers(&self, document: &web_sys::Document) {
        let settings = BakeSettings::from_scene(&self.scene);
        let [nu, mu_s, mu, r] = settings.scattering_size;
        // The orders baked, once the bake has measured them (orders chosen by convergence stop
        // below their ceiling).
        let orders = match self.baker.convergence() {
            Some(convergence) if !self.baker.is_baking() && settings.scattering_orders > 1 => {
                format!(
                    "{} orders (of at most {})",
                    convergence.measures.len() + 1,
                    settings.scattering_orders
                )
            }
            _ => format!("at most {} orders", settings.scattering_orders),
        };
        let tables = format!(
            "transmittance {}×{}, scattering {nu}×{mu_s}×{mu}×{r} (ν×μs×μ×r), irradiance {}×{}, {orders}",
            settings.transmittance_size[0],
            settings.transmittance_size[1],
            settings.irradiance_size[0],
            settings.irradiance_size[1],
        );
        let bake = match (self.baker.is_baking(), self.bake_ms) {
            (true, _) => format!("baking: {} steps left", self.baker.steps_left()),
            (false, Some(ms)) => format!("baked in {ms:.0} ms"),
            (false, None) => "not baked".to_string(),
        };
        let text = format!(
            "adapter: {}\ntables: {tables}\n{bake}\nframe: {:.1} ms ({} × {} pixels)",
            self.context.adapter,
            flight(&self.flight).frame_ms,
            self.scene.render.width,
            self.scene.render.height,
        );
        if let Some(element) = document.get_element_by_id("numbers") {
            element.set_text_content(Some(&text));
        }
        let state = js_sys::Object::new();
        let set = |key: &str, value: JsValue| {
            let _ = js_sys::Reflect::set(&state, &JsValue::from_str(key), &value);
        };
        set(
            "adapter",
            JsValue::from_str(&self.context.adapter.to_string()),
        );
        set(
            "bakeMs",
            self.bake_ms.map_or(JsValue::NULL, JsValue::from_f64),
        );
        set("frameMs", JsValue::from_f64(flight(&self.flight).frame_ms));
        set("tables", JsValue::from_str(&tables));
        set("frames", JsValue::from_f64(self.frames as f64));
        set("bakes", JsValue::from_f64(self.bakes as f64));
        set("baking", JsValue::from_bool(self.baker.is_baking()));
        // Each order's measure, as a table set's manifest records them (provenance.orders).
        let orders = self
            .baker
            .convergence()
            .and_then(|convergence| serde_json::to_string(&convergence.measures).ok())
            .and_then(|text| js_sys::JSON::parse(&text).ok())
            .unwrap_or(JsValue::NULL);
        set("orders", orders);
        if let Some(window) = web_sys::window() {
            let _ = js_sys::Reflect::set(&window, &JsValue::from_str("skylut"), &state);
        }
    }
}

/// Runs `page` a frame per animation frame until an error, which ends the loop.
fn run_frames(page: Page) {
    type Callback = Closure<dyn FnMut(f64)>;
    let page = Rc::new(RefCell::new(page));
    let callback: Rc<RefCell<Option<Callback>>> = Rc::new(RefCell::new(None));
    let next = callback.clone();
    *callback.borrow_mut() = Some(Closure::new(move |_now_ms: f64| {
        if let Err(error) = page.borrow_mut().frame() {
            report_error(&format!("{error:#}"));
            return;
        }
        if let Some(closure) = next.borrow().as_ref() {
            request_frame(closure);
        }
    }));
    // The closure holds itself (through `next`) for as long as the page lives.
    let first = callback.borrow();
    if let Some(closure) = first.as_ref() {
        request_frame(closure);
    }
}

fn request_frame(closure: &Closure<dyn FnMut(f64)>) {
    if let Some(window) = web_sys::window() {
        let _ = window.request_animation_frame(closure.as_ref().unchecked_ref());
    }
}

/// `vendor architecture` of the adapter the browser offers (`google swiftshader`), read from
/// its GPUAdapterInfo; "unnamed" where it tells neither.
async fn browser_adapter_name(window: &web_sys::Window) -> String {
    let get = |object: &JsValue, key: &str| js_sys::Reflect::get(object, &JsValue::from_str(key));
    let named = async {
        let gpu = get(&window.navigator(), "gpu").ok()?;
        let request: js_sys::Function = get(&gpu, "requestAdapter").ok()?.dyn_into().ok()?;
        let promise: js_sys::Promise = request.call0(&gpu).ok()?.dyn_into().ok()?;
        let adapter = wasm_bindgen_futures::JsFuture::from(promise).await.ok()?;
        let info = get(&adapter, "info").ok()?;
        let parts: Vec<String> = ["vendor", "architecture"]
            .iter()
            .filter_map(|key| get(&info, key).ok()?.as_string())
            .filter(|part| !part.is_empty())
            .collect();
        (!parts.is_empty()).then(|| parts.join(" "))
    };
    named.await.unwrap_or_else(|| "unnamed".to_string())
}

/// The flight's state (a callback that panicked left it as it was).
fn flight(flight: &Mutex<Flight>) -> std::sync::MutexGuard<'_, Flight> {
    flight
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The page's clock (ms).
fn now_ms() -> f64 {
    web_sys::window()
        .and_then(|window| window.performance())
        .map_or(0.0, |performance| performance.now())
}

/// The page's controls: each input with [`CONTROL_ATTRIBUTE`], and the field it names.
fn controls(document: &web_sys::Document) -> Vec<(web_sys::HtmlInputElement, String)> {
    let Ok(found) = document.query_selector_all(&format!("input[{CONTROL_ATTRIBUTE}]")) else {
        return Vec::new();
    };
    (0..found.length())
        .filter_map(|index| {
            let input: web_sys::HtmlInputElement = found.item(index)?.dyn_into().ok()?;
            let field = input.get_attribute(CONTROL_ATTRIBUTE)?;
            Some((input, field))
        })
        .collect()
}

/// A control's refused value on the page (`#error`), or none; the title stays as it is.
fn show_error(message: Option<&str>) {
    let Some(element) = web_sys::window()
        .and_then(|window| window.document())
        .and_then(|document| document.get_element_by_id("error"))
    else {
        return;
    };
    element.set_text_content(message);
    if let Some(element) = element.dyn_ref::<web_sys::HtmlElement>() {
        let display = if message.is_some() { "block" } else { "none" };
        let _ = element.style().set_property("display", display);
    }
}

/// Puts `message` in the title (`skylut: error: …`), on the page (`#error`) and on the console.
fn report_error(message: &str) {
    web_sys::console::error_1(&JsValue::from_str(message));
    let Some(document) = web_sys::window().and_then(|window| window.document()) else {
        return;
    };
    document.set_title(&format!("skylut: error: {message}"));
    if let Some(element) = document.get_element_by_id("error") {
        element.set_text_content(Some(message));
        if let Some(element) = element.dyn_ref::<web_sys::HtmlElement>() {
            let _ = element.style().set_property("display", "block");
        }
    }
}
