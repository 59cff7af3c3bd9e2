//! The GPU on any machine: adapter choice, device set-up, the features the engine needs, shader
//! composition, GPU mirrors of the physical model, timing and readback.
//!
//! The engine never opens a window here: everything renders or computes into textures and
//! buffers, so the same code runs headless, in tests and in the viewer. A caller with its own
//! `wgpu::Device` and `Queue` hands them in through [`GpuContext::from_device`].

pub mod half;
pub mod pipeline;
pub mod profiler;
pub mod readback;
pub mod reflect;
pub mod selftest;
pub mod shader;
pub mod uniforms;

use std::fmt;

/// Why no usable GPU device could be had.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found (backends tried: {backends}). On Debian or Ubuntu without a GPU, install \
         Mesa's software Vulkan driver: `apt-get install mesa-vulkan-drivers libvulkan1` \
         (tools/test.sh does this), then run with WGPU_BACKEND=vulkan"
    )]
    /// wgpu found no adapter on the backends it tried.
    NoAdapter {
        /// The backends wgpu tried.
        backends: String,
    },
    #[error("the adapter {adapter} refused a device: {message}")]
    /// The adapter would not give a device.
    DeviceRefused {
        /// The adapter.
        adapter: String,
        /// What wgpu said.
        message: String,
    },
    #[error("the adapter {adapter} lacks {feature}, which skylut needs for {purpose}")]
    /// The adapter lacks a feature the engine cannot do without.
    MissingFeature {
        /// The adapter.
        adapter: String,
        /// The feature it lacks.
        feature: &'static str,
        /// What skylut needs it for.
        purpose: &'static str,
    },
    #[error("GPU readback failed: {0}")]
    /// Mapping a buffer back to the CPU failed.
    Readback(String),
    #[error("shader: {0}")]
    /// A shader did not compose or validate.
    Shader(#[from] shader::ShaderError),
    #[error("{0}")]
    /// Orders chosen by convergence reached their ceiling unconverged (`bake::convergence`).
    OrdersDidNotConverge(crate::error::FieldError),
    #[error(
        "the GPU device was lost ({0}): make a new GpuContext (and Baker, Renderer) and bake again"
    )]
    /// The device was lost (destroyed, a driver reset, a hang).
    DeviceLost(String),
    #[error("the GPU ran out of memory: {0}")]
    /// An allocation outside skylut's own error scopes was refused (reported by the device's
    /// callback).
    OutOfMemory(String),
    #[error("the GPU refused {what} of {} MiB ({bytes} bytes): {message}", crate::units::mebibytes(*bytes))]
    /// The device refused to make one of skylut's resources ([`allocate_scoped`]): too little
    /// memory, or larger than one allocation may be. Nothing is lost: smaller sizes work.
    AllocationRefused {
        /// What was being made ("table irradiance", "the frame's HDR target").
        what: String,
        /// Its size, bytes.
        bytes: u64,
        /// What wgpu said.
        message: String,
    },
    #[error("the GPU device reported an error: {0}")]
    /// An error no error scope caught (a validation error: a defect, or a resource of another
    /// device).
    Device(String),
    #[error("pass {pass}: {message}")]
    /// A pass's interface, read from its shader, does not fit what a caller binds
    /// ([`reflect::ShaderInterface`]).
    Interface {
        /// The pass (its entry point or label).
        pass: String,
        /// What does not fit.
        message: String,
    },
    #[error("step {0} finishes an order and was recorded, but its measure was not taken: submit the encoder and call Baker::finish_step with it before recording the next step")]
    /// [`crate::bake::Baker::record_step`] called again before the `finish_step` of a recorded
    /// step that finishes an order (the steps after it depend on its measure).
    StepNotFinished(String),
    #[error("no tables: nothing has been baked yet")]
    /// Tables were asked for before any bake.
    NotBaked,
}

/// What the engine found out about the adapter and which optional paths it takes.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Capabilities {
    /// GPU timestamp queries in compute and render passes; without them the profiler times on
    /// the CPU and says so.
    pub timestamp_queries: bool,
    /// Linear filtering of rgba32float textures; without it tables are stored as f16 or filtered
    /// by hand (the report says which).
    pub float32_filterable: bool,
    /// The adapter's limit on 3D texture sides, texels.
    pub max_texture_dimension_3d: u32,
    /// The adapter's limit on 2D texture sides, texels.
    pub max_texture_dimension_2d: u32,
    /// The largest storage buffer binding, bytes.
    pub max_storage_buffer_binding_size: u64,
}

/// An adapter's description, for reports.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AdapterSummary {
    /// The adapter's name (`llvmpipe (LLVM 15.0.6, 256 bits)`, a GPU's model).
    pub name: String,
    /// The wgpu backend (`Vulkan`, `Metal`, `Dx12`, `Gl`).
    pub backend: String,
    /// wgpu's device type (`Cpu` for a software adapter, `DiscreteGpu`, …), as reports
    /// write it.
    pub device_type: String,
    /// The same, as wgpu's type ([`AdapterSummary::is_software`] reads it).
    #[serde(skip)]
    pub kind: wgpu::DeviceType,
    /// The driver's name and version, where the backend reports them.
    pub driver: String,
}

impl fmt::Display for AdapterSummary {
    fn fmt(&self, formatter: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            formatter,
            "{} ({}, {}",
            self.name, self.backend, self.device_type
        )?;
        if !self.driver.is_empty() {
            write!(formatter, ", {}", self.driver)?;
        }
        write!(formatter, ")")
    }
}

impl AdapterSummary {
    /// Whether the adapter runs on the CPU (lavapipe, llvmpipe, SwiftShader, WARP):
    /// `wgpu::DeviceType::Cpu`.
    pub fn is_software(&self) -> bool {
        self.kind == wgpu::DeviceType::Cpu
    }
}

impl From<&wgpu::AdapterInfo> for AdapterSummary {
    fn from(info: &wgpu::AdapterInfo) -> Self {
        AdapterSummary {
            name: info.name.clone(),
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            kind: info.device_type,
            driver: [info.driver.as_str(), info.driver_info.as_str()]
                .iter()
                .filter(|part| !part.is_empty())
                .copied()
                .collect::<Vec<_>>()
                .join(" "),
        }
    }
}

/// A fault a device's callbacks reported ([`GpuContext::check`]).
#[derive(Clone, Debug)]
enum DeviceFault {
    Lost(String),
    OutOfMemory(String),
    Error(String),
}

impl DeviceFault {
    fn error(&self) -> GpuError {
        match self {
            DeviceFault::Lost(message) => GpuError::DeviceLost(message.clone()),
            DeviceFault::OutOfMemory(message) => GpuError::OutOfMemory(message.clone()),
            DeviceFault::Error(message) => GpuError::Device(message.clone()),
        }
    }
}

/// A device and queue with what the engine knows about them.
pub struct GpuContext {
    /// The device every pass runs on.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter is, for reports.
    pub adapter: AdapterSummary,
    /// The features and limits the engine uses.
    pub capabilities: Capabilities,
    /// The first fault the device reported through its callbacks (lost, or an error no scope
    /// caught), kept until [`GpuContext::check`] takes it; a lost device stays lost.
    faults: std::sync::Arc<std::sync::Mutex<Option<DeviceFault>>>,
}

/// Features the engine asks for when the adapter offers them; none is required.
const OPTIONAL_FEATURES: wgpu::Features =
    wgpu::Features::TIMESTAMP_QUERY.union(wgpu::Features::FLOAT32_FILTERABLE);

impl GpuContext {
    /// Finds an adapter (high performance first, on any backend wgpu was built with, as
    /// `WGPU_BACKEND` allows) and opens a device on it with the adapter's own limits.
    pub fn new() -> Result<GpuContext, GpuError> {
        pollster::block_on(Self::new_async())
    }

    async fn new_async() -> Result<GpuContext, GpuError> {
        let descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        let backends = format!("{:?}", descriptor.backends);
        let instance = wgpu::Instance::new(descriptor);
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::from_env()
                    .unwrap_or(wgpu::PowerPreference::HighPerformance),
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            })
            .await
            .map_err(|_| GpuError::NoAdapter { backends })?;
        Self::from_adapter(&adapter).await
    }

    /// Opens a device on `adapter` (the optional features it offers, its own limits): the
    /// viewer's path, with an adapter chosen for its window's surface.
    pub async fn from_adapter(adapter: &wgpu::Adapter) -> Result<GpuContext, GpuError> {
        let summary = AdapterSummary::from(&adapter.get_info());
        let features = adapter.features() & OPTIONAL_FEATURES;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("skylut"),
                required_features: features,
                required_limits: adapter.limits(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|error| GpuError::DeviceRefused {
                adapter: summary.to_string(),
                message: error.to_string(),
            })?;
        Ok(Self::from_device(device, queue, summary))
    }

    /// Wraps a caller's own device and queue. The engine reads their features and limits and
    /// takes the fallbacks it needs.
    pub fn from_device(
        device: wgpu::Device,
        queue: wgpu::Queue,
        adapter: AdapterSummary,
    ) -> GpuContext {
        let features = device.features();
        let limits = device.limits();
        let capabilities = Capabilities {
            timestamp_queries: features.contains(wgpu::Features::TIMESTAMP_QUERY),
            float32_filterable: features.contains(wgpu::Features::FLOAT32_FILTERABLE),
            max_texture_dimension_3d: limits.max_texture_dimension_3d,
            max_texture_dimension_2d: limits.max_texture_dimension_2d,
            max_storage_buffer_binding_size: limits.max_storage_buffer_binding_size,
        };
        // wgpu's default for an uncaptured error is a panic inside its callback; the engine keeps
        // the first fault instead and returns it as an error from the next wait
        // (`GpuContext::check`), so that a lost device or a refused allocation is an error a
        // host can recover from by making a new context.
        let faults: std::sync::Arc<std::sync::Mutex<Option<DeviceFault>>> = Default::default();
        let record = |faults: &std::sync::Arc<std::sync::Mutex<Option<DeviceFault>>>,
                      fault: DeviceFault| {
            log::error!("{}", fault.error());
            let mut slot = faults
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner());
            // A loss replaces an earlier error: it is what every later call will meet.
            if slot.is_none() || matches!(fault, DeviceFault::Lost(_)) {
                *slot = Some(fault);
            }
        };
        let sink = faults.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |error: wgpu::Error| {
            let fault = match error {
                wgpu::Error::OutOfMemory { .. } => DeviceFault::OutOfMemory(error.to_string()),
                _ => DeviceFault::Error(error.to_string()),
            };
            record(&sink, fault);
        }));
        let sink = faults.clone();
        device.set_device_lost_callback(move |reason, message| {
            record(&sink, DeviceFault::Lost(format!("{reason:?}: {message}")));
        });
        GpuContext {
            device,
            queue,
            adapter,
            capabilities,
            faults,
        }
    }

    /// The first fault the device reported since the last check (lost, out of memory, or an
    /// error no error scope caught), as an error; `Ok` when there was none. Every wait for the
    /// GPU ([`GpuContext::wait_idle`], so every readback and timed pass) checks.
    pub fn check(&self) -> Result<(), GpuError> {
        let mut slot = self
            .faults
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        match slot.as_ref() {
            None => Ok(()),
            // Lost for good: every later check says so, before anything is made on it.
            Some(DeviceFault::Lost(message)) => Err(GpuError::DeviceLost(message.clone())),
            Some(_) => Err(slot.take().expect("matched above").error()),
        }
    }

    /// Blocks until the GPU has finished all submitted work.
    pub fn wait_idle(&self) -> Result<(), GpuError> {
        let polled = self
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|error| GpuError::Readback(error.to_string()));
        // A fault the callbacks reported says more than the poll's own error.
        self.check()?;
        polled
    }

    /// One line per capability, for `skylut` reports.
    pub fn describe(&self) -> String {
        let capabilities = &self.capabilities;
        format!(
            "adapter: {}\n  timestamp queries: {}\n  rgba32float filtering: {}\n  max 3D texture: {} texels a side\n  max storage binding: {} MiB",
            self.adapter,
            match (capabilities.timestamp_queries, self.adapter.is_software()) {
                (true, false) => "yes (GPU pass times)",
                (true, true) => "yes, but a software adapter's: pass times by the CPU wall clock instead",
                (false, _) => "no (CPU wall-clock times instead)",
            },
            if capabilities.float32_filterable { "yes (tables filtered by the sampler)" } else { "no (table lookups filter by hand with textureLoad)" },
            capabilities.max_texture_dimension_3d,
            capabilities.max_storage_buffer_binding_size / (1024 * 1024),
        )
    }
}

/// Makes one resource of `bytes` bytes (`make`) inside an out-of-memory and a validation error
/// scope, so that a refusal is [`GpuError::AllocationRefused`] naming `what` and its size, returned
/// here, instead of a fault the device's callback hears of and a later call reports without
/// saying which. The scopes are popped at once: a native device answers them without waiting.
pub fn allocate_scoped<T>(
    device: &wgpu::Device,
    what: &str,
    bytes: u64,
    make: impl FnOnce() -> T,
) -> Result<T, GpuError> {
    // A browser answers an error scope only once control returns to its event loop: there a
    // refusal is the device's fault, which the next [`GpuContext::check`] returns.
    if cfg!(target_arch = "wasm32") {
        let _ = (what, bytes);
        return Ok(make());
    }
    let out_of_memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let resource = make();
    let invalid = pollster::block_on(validation.pop());
    let refused = pollster::block_on(out_of_memory.pop());
    match refused.or(invalid) {
        None => Ok(resource),
        Some(error) => Err(GpuError::AllocationRefused {
            what: what.to_string(),
            bytes,
            message: error.to_string(),
        }),
    }
}

/// The shader stages the atmosphere, layout and table bindings are visible to: a host's vertex
/// and fragment shaders may read them as skylut's compute passes do.
pub const TABLE_STAGES: wgpu::ShaderStages =
    wgpu::ShaderStages::VERTEX_FRAGMENT.union(wgpu::ShaderStages::COMPUTE);

/// The interface of the host module (`shaders/skylut.wgsl`) composed for `device`: bind groups
/// 0–2 as every frame pass and a host declare them (`shaders/common/atmosphere_bindings.wgsl`,
/// `lut_layout.wgsl`, `published_table_bindings.wgsl`), visible to the vertex, fragment and
/// compute stages. Read from the shader, so the layouts below never restate a binding; composed
/// once per filtering ([`shader::TableFiltering`], which sets the textures' filterability).
pub fn table_pass_interface(device: &wgpu::Device) -> &'static reflect::ShaderInterface {
    static SAMPLER: std::sync::OnceLock<reflect::ShaderInterface> = std::sync::OnceLock::new();
    static BY_HAND: std::sync::OnceLock<reflect::ShaderInterface> = std::sync::OnceLock::new();
    let composition = shader::Composition::for_device(device);
    let cell = match composition.filtering {
        shader::TableFiltering::Sampler => &SAMPLER,
        shader::TableFiltering::ByHand => &BY_HAND,
    };
    cell.get_or_init(|| {
        let composed =
            shader::compose_for("skylut.wgsl", composition).expect("the host module is embedded");
        let (module, info) = composed
            .validate_with_info()
            .expect("the host module validates (tests/suite/shaders.rs)");
        reflect::ShaderInterface::of_module(&module, &info, "skylut.wgsl", TABLE_STAGES)
            .expect("every binding of the host module maps to a wgpu binding")
    })
}

/// Bind groups 0–2 of every pass that reads the atmosphere and the tables
/// ([`table_pass_interface`]): the atmosphere (one uniform), the layout uniform, and the
/// published tables with their sampler.
pub struct TablePassLayouts {
    /// Group 0: the atmosphere uniform.
    pub atmosphere: wgpu::BindGroupLayout,
    /// Group 1: the tables' layout uniform.
    pub lut: wgpu::BindGroupLayout,
    /// Group 2: the tables and their sampler.
    pub tables: wgpu::BindGroupLayout,
}

impl TablePassLayouts {
    /// The three layouts on `device`, visible to the vertex, fragment and compute stages.
    pub fn new(device: &wgpu::Device) -> TablePassLayouts {
        let interface = table_pass_interface(device);
        let layout = |label: &str, group: u32| {
            let entries: Vec<wgpu::BindGroupLayoutEntry> = interface.groups[&group]
                .iter()
                .map(|binding| binding.entry)
                .collect();
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries: &entries,
            })
        };
        TablePassLayouts {
            atmosphere: layout("atmosphere", 0),
            lut: layout("lut layout", 1),
            tables: layout("tables", 2),
        }
    }
}

/// The entries of the published tables' bind group (group 2,
/// `shaders/common/published_table_bindings.wgsl`): the transmittance and the ground irradiance
/// (2D), the scattering, single Mie and multiple scattering (3D), then the sampler. Filterable
/// where the device filters rgba32float (the lookups then use the sampler), else read with
/// `textureLoad` ([`shader::TableFiltering`]).
pub fn table_entries(device: &wgpu::Device) -> Vec<wgpu::BindGroupLayoutEntry> {
    table_pass_interface(device).groups[&2]
        .iter()
        .map(|binding| binding.entry)
        .collect()
}

/// The tables' sampler: linear where the device filters rgba32float, nearest otherwise (the
/// lookups then filter by hand and never sample), clamp to edge on every axis.
pub fn table_sampler(device: &wgpu::Device) -> wgpu::Sampler {
    let filter = if shader::TableFiltering::for_device(device) == shader::TableFiltering::Sampler {
        wgpu::FilterMode::Linear
    } else {
        wgpu::FilterMode::Nearest
    };
    device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("tables"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        address_mode_w: wgpu::AddressMode::ClampToEdge,
        mag_filter: filter,
        min_filter: filter,
        ..Default::default()
    })
}

/// A one-texel rgba32float texture view of `dimension`, bound in the slot of a table a pass does
/// not read.
pub fn placeholder_texture(
    device: &wgpu::Device,
    dimension: wgpu::TextureDimension,
) -> wgpu::TextureView {
    placeholder_texture_of(device, dimension, wgpu::TextureFormat::Rgba32Float)
}

/// A one-texel texture view of `dimension` and `format`, bound where a pass expects a texture a
/// frame does not use.
pub fn placeholder_texture_of(
    device: &wgpu::Device,
    dimension: wgpu::TextureDimension,
    format: wgpu::TextureFormat,
) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("placeholder"),
            size: wgpu::Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        })
        .create_view(&wgpu::TextureViewDescriptor::default())
}

/// A bind group of whole buffers, binding i = `buffers[i]`.
pub fn buffer_bind_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    buffers: &[&wgpu::Buffer],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(binding, buffer)| wgpu::BindGroupEntry {
            binding: binding as u32,
            resource: buffer.as_entire_binding(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}
