//! WGSL composition: each pass is one file in `shaders/`; shared modules are pulled in with a
//! line `// #import common/NAME.wgsl`, resolved recursively, each module once, in order of first
//! use. The composer keeps a map from lines of the composed source back to (file, line), so a
//! naga error names the file the mistake is in. A variant of a pass is composed with some
//! modules replaced by others ([`Composition`]: how the tables are filtered, in which format
//! the publish pass stores them), so one pass file serves every variant.

use crate::scene::Precision;

/// Every WGSL file of `shaders/`, embedded at build time (`shaders/bench/`, the bench's own
/// passes, only with the `bench` feature): the list is made from the folder by `build.rs`, so a
/// new pass is its file alone. A test checks that this list and the folder agree.
pub const SHADER_FILES: &[(&str, &str)] = include!(concat!(env!("OUT_DIR"), "/shader_files.rs"));

/// How the table lookups filter: the sampler (`shaders/common/table_filtering.wgsl`), or the same
/// bilinear and trilinear filtering written out over `textureLoad`
/// (`table_filtering_by_hand.wgsl`) where the adapter cannot filter rgba32float.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum TableFiltering {
    /// The sampler's filtering (`FLOAT32_FILTERABLE`).
    #[default]
    Sampler,
    /// Bilinear and trilinear filtering over `textureLoad`.
    ByHand,
}

impl TableFiltering {
    /// The filtering a device can do: the sampler where it filters rgba32float textures
    /// (`FLOAT32_FILTERABLE`), else by hand.
    pub fn for_device(device: &wgpu::Device) -> TableFiltering {
        if device
            .features()
            .contains(wgpu::Features::FLOAT32_FILTERABLE)
        {
            TableFiltering::Sampler
        } else {
            TableFiltering::ByHand
        }
    }

    /// Its name in reports (`sampler`, `by hand`).
    pub fn name(&self) -> &'static str {
        match self {
            TableFiltering::Sampler => "sampler",
            TableFiltering::ByHand => "by hand",
        }
    }
}

/// Which tables group 2 binds: those a bake published (`shaders/common/
/// published_table_bindings.wgsl`: the frame passes, the bench, a host) or the bake's own
/// intermediates (`common/bake_table_bindings.wgsl`: the bake's passes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum TableBindings {
    /// The published tables.
    #[default]
    Published,
    /// The bake's intermediate tables.
    Bake,
}

/// The module choices of a composed pass: the tables' filtering, which tables group 2 binds,
/// and the format the publish pass stores its table in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Composition {
    /// How the table lookups filter.
    pub filtering: TableFiltering,
    /// The precision the publish pass stores its table in.
    pub published: Precision,
    /// The tables of group 2.
    pub tables: TableBindings,
    /// How group 0 holds the atmosphere.
    pub atmosphere: AtmosphereBinding,
}

/// How a pass binds the atmosphere (group 0, binding 0).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum AtmosphereBinding {
    /// A uniform buffer (common/atmosphere_uniform.wgsl): the bake's passes and hosts.
    #[default]
    Uniform,
    /// A read-only storage buffer (common/atmosphere_storage.wgsl): the frame passes, which
    /// loop over the constituents. Lavapipe compiles a pass anew each time a uniform its loops
    /// or branches read is written, and keeps every copy; a re-bake writes the atmosphere.
    Storage,
}

impl Composition {
    /// The composition for a device: its filtering, tables published as f32.
    pub fn for_device(device: &wgpu::Device) -> Composition {
        Composition {
            filtering: TableFiltering::for_device(device),
            published: Precision::F32,
            tables: TableBindings::Published,
            atmosphere: AtmosphereBinding::Uniform,
        }
    }

    /// The composition of a frame pass on a device: [`Composition::for_device`] with the
    /// atmosphere in a storage buffer ([`AtmosphereBinding::Storage`]).
    pub fn for_frame_pass(device: &wgpu::Device) -> Composition {
        Composition {
            atmosphere: AtmosphereBinding::Storage,
            ..Composition::for_device(device)
        }
    }

    /// The module replacements: (module a pass imports, module composed in its place).
    pub fn substitutions(&self) -> Vec<(&'static str, &'static str)> {
        let mut substitutions = Vec::new();
        if self.filtering == TableFiltering::ByHand {
            substitutions.push((
                "common/table_filtering.wgsl",
                "common/table_filtering_by_hand.wgsl",
            ));
        }
        if self.tables == TableBindings::Bake {
            substitutions.push((
                "common/published_table_bindings.wgsl",
                "common/bake_table_bindings.wgsl",
            ));
        }
        if self.published == Precision::F16 {
            substitutions.push(("common/published_f32.wgsl", "common/published_f16.wgsl"));
        }
        if self.atmosphere == AtmosphereBinding::Storage {
            substitutions.push((
                "common/atmosphere_uniform.wgsl",
                "common/atmosphere_storage.wgsl",
            ));
        }
        substitutions
    }
}

const IMPORT_PREFIX: &str = "// #import ";

/// A composed shader: its source and where each line came from.
#[derive(Clone, Debug)]
pub struct ComposedShader {
    /// The pass file it was composed from.
    pub name: String,
    /// The composed WGSL.
    pub source: String,
    /// For line `i` (0-based) of `source`: the file and 1-based line it came from.
    pub origins: Vec<(String, usize)>,
}

/// A shader that failed to compose or validate, located in its own file.
#[derive(Debug, thiserror::Error)]
pub enum ShaderError {
    #[error("shader {0} does not exist in shaders/")]
    /// No such file among the embedded shaders.
    Missing(String),
    #[error("{file}:{line}: {message}")]
    /// naga refused the composed source: where, in the file the mistake is in.
    Invalid {
        /// The shader file, in `shaders/`.
        file: String,
        /// The line in that file, from 1.
        line: usize,
        /// naga's message.
        message: String,
    },
}

impl ComposedShader {
    /// The (file, line) a 1-based line of the composed source came from.
    pub fn origin_of(&self, composed_line: usize) -> (String, usize) {
        self.origins
            .get(composed_line.saturating_sub(1))
            .cloned()
            .unwrap_or_else(|| (self.name.clone(), composed_line))
    }

    /// Parses and validates the composed source with naga, as wgpu will.
    pub fn validate(&self) -> Result<naga::Module, ShaderError> {
        self.validate_with_info().map(|(module, _)| module)
    }

    /// [`ComposedShader::validate`], with what the validator found out about each function
    /// (the globals each entry point uses, the textures it samples: `gpu::reflect`).
    pub fn validate_with_info(
        &self,
    ) -> Result<(naga::Module, naga::valid::ModuleInfo), ShaderError> {
        let module = naga::front::wgsl::parse_str(&self.source).map_err(|error| {
            let line = error
                .location(&self.source)
                .map(|location| location.line_number as usize)
                .unwrap_or(1);
            let (file, line) = self.origin_of(line);
            ShaderError::Invalid {
                file,
                line,
                message: error.emit_to_string(&self.source),
            }
        })?;
        let mut validator = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        );
        let info = validator.validate(&module).map_err(|error| {
            let line = error
                .location(&self.source)
                .map(|location| location.line_number as usize)
                .unwrap_or(1);
            let (file, line) = self.origin_of(line);
            ShaderError::Invalid {
                file,
                line,
                message: error.emit_to_string(&self.source),
            }
        })?;
        Ok((module, info))
    }
}

/// The module of the atmosphere uniform's capacity, made from Rust's constants.
pub const CAPACITIES_FILE: &str = "common/capacities.wgsl";

/// The module of the light pass fog's march constants, made from Rust's constants.
pub const FOG_CONSTANTS_FILE: &str = "common/fog_constants.wgsl";

/// Modules made from the engine's Rust constants instead of a file, so that no WGSL restates
/// them: [`CAPACITIES_FILE`] (`MAX_CONSTITUENTS`, `MAX_DENSITY_LAYERS`, the array sizes of the
/// atmosphere uniform, from `atmosphere::MAX_CONSTITUENTS` and `MAX_DENSITY_LAYERS`) and
/// [`FOG_CONSTANTS_FILE`] (the sub-steps of the fog's march, `fog::FOG_SUBSTEP_OPTICAL_DEPTH`,
/// `FOG_MAX_SUBSTEPS`, `FOG_VISIBLE_TRANSMITTANCE`, `FOG_STEP_OPTICAL_DEPTH`, `FOG_MIN_STEPS`,
/// `FOG_SPAN_SEGMENTS` and `FOG_MAX_OCTAVES`).
pub fn generated_module(path: &str) -> Option<String> {
    match path {
        CAPACITIES_FILE => Some(format!(
            "// Generated by skylut::gpu::shader::generated_module from the Rust constants.\n\
             const MAX_CONSTITUENTS: u32 = {}u;\n\
             const MAX_DENSITY_LAYERS: u32 = {}u;\n",
            crate::atmosphere::MAX_CONSTITUENTS,
            crate::atmosphere::MAX_DENSITY_LAYERS
        )),
        FOG_CONSTANTS_FILE => Some(format!(
            "// Generated by skylut::gpu::shader::generated_module from the Rust constants.\n\
             const FOG_SUBSTEP_OPTICAL_DEPTH: f32 = {:?};\n\
             const FOG_MAX_SUBSTEPS: u32 = {}u;\n\
             const FOG_VISIBLE_TRANSMITTANCE: f32 = {:?};\n\
             const FOG_STEP_OPTICAL_DEPTH: f32 = {:?};\n\
             const FOG_MIN_STEPS: u32 = {}u;\n\
             const FOG_SPAN_SEGMENTS: u32 = {}u;\n\
             const FOG_MAX_OCTAVES: u32 = {}u;\n",
            crate::fog::FOG_SUBSTEP_OPTICAL_DEPTH as f32,
            crate::fog::FOG_MAX_SUBSTEPS,
            crate::fog::FOG_VISIBLE_TRANSMITTANCE as f32,
            crate::fog::FOG_STEP_OPTICAL_DEPTH as f32,
            crate::fog::FOG_MIN_STEPS,
            crate::fog::FOG_SPAN_SEGMENTS,
            crate::fog::FOG_MAX_OCTAVES
        )),
        _ => None,
    }
}

fn embedded(path: &str) -> Option<String> {
    SHADER_FILES
        .iter()
        .find(|(file, _)| *file == path)
        .map(|(_, source)| source.to_string())
        .or_else(|| generated_module(path))
}

/// Composes `name` from the embedded shader files.
pub fn compose(name: &str) -> Result<ComposedShader, ShaderError> {
    compose_with(name, &embedded)
}

/// The value of `const NAME: f32` in shader `file`, composed and parsed: for the CPU twins of
/// the shaders, which must use the same number.
pub fn f32_constant(file: &str, name: &str) -> Result<f32, ShaderError> {
    literal_constant(file, name, "f32", |literal| match literal {
        naga::Literal::F32(value) => Some(value),
        _ => None,
    })
}

/// The value of the WGSL constant `const NAME: u32 = …;` declared by `file` or a module it
/// imports (as [`f32_constant`]).
pub fn u32_constant(file: &str, name: &str) -> Result<u32, ShaderError> {
    literal_constant(file, name, "u32", |literal| match literal {
        naga::Literal::U32(value) => Some(value),
        _ => None,
    })
}

fn literal_constant<T>(
    file: &str,
    name: &str,
    kind: &str,
    value_of: impl Fn(naga::Literal) -> Option<T>,
) -> Result<T, ShaderError> {
    let module = compose(file)?.validate()?;
    let value = module
        .constants
        .iter()
        .find(|(_, constant)| constant.name.as_deref() == Some(name))
        .and_then(
            |(_, constant)| match module.global_expressions[constant.init] {
                naga::Expression::Literal(literal) => value_of(literal),
                _ => None,
            },
        );
    value.ok_or_else(|| ShaderError::Missing(format!("const {name}: {kind} in {file}")))
}

/// Composes `name` with the modules of `composition`.
pub fn compose_for(name: &str, composition: Composition) -> Result<ComposedShader, ShaderError> {
    compose_substituted(name, &embedded, &composition.substitutions())
}

/// Composes `name`, reading files through `read` (the embedded table, or the folder on disk in
/// tests).
pub fn compose_with(
    name: &str,
    read: &dyn Fn(&str) -> Option<String>,
) -> Result<ComposedShader, ShaderError> {
    compose_substituted(name, read, &[])
}

/// Composes `name` through `read`, each import of a module named first in `substitutions`
/// taking the second instead.
pub fn compose_substituted(
    name: &str,
    read: &dyn Fn(&str) -> Option<String>,
    substitutions: &[(&str, &str)],
) -> Result<ComposedShader, ShaderError> {
    let mut composed = ComposedShader {
        name: name.to_owned(),
        source: String::new(),
        origins: Vec::new(),
    };
    let mut included = Vec::new();
    append(name, read, substitutions, &mut composed, &mut included)?;
    Ok(composed)
}

fn append(
    name: &str,
    read: &dyn Fn(&str) -> Option<String>,
    substitutions: &[(&str, &str)],
    composed: &mut ComposedShader,
    included: &mut Vec<String>,
) -> Result<(), ShaderError> {
    let name = substitutions
        .iter()
        .find(|(module, _)| *module == name)
        .map_or(name, |(_, replacement)| *replacement);
    if included.iter().any(|done| done == name) {
        return Ok(());
    }
    included.push(name.to_owned());
    let source = read(name).ok_or_else(|| ShaderError::Missing(name.to_owned()))?;
    for (index, line) in source.lines().enumerate() {
        if let Some(import) = line.trim().strip_prefix(IMPORT_PREFIX) {
            append(import.trim(), read, substitutions, composed, included)?;
            continue;
        }
        composed.source.push_str(line);
        composed.source.push('\n');
        composed.origins.push((name.to_owned(), index + 1));
    }
    Ok(())
}

/// Creates a wgpu shader module from a composed shader (validated by naga first, so errors name
/// the file and line), composed for the device ([`Composition::for_device`]).
pub fn create_module(device: &wgpu::Device, name: &str) -> Result<wgpu::ShaderModule, ShaderError> {
    create_module_for(device, name, Composition::for_device(device))
}

/// [`create_module`] with the modules of `composition`.
pub fn create_module_for(
    device: &wgpu::Device,
    name: &str,
    composition: Composition,
) -> Result<wgpu::ShaderModule, ShaderError> {
    create_module_generated(device, name, composition, &[])
}

/// Composes `name` with the modules of `composition`, each file named first in `generated`
/// read as the second (WGSL made at run time, such as `bake::specialise::extinction_module`).
pub fn compose_generated(
    name: &str,
    composition: Composition,
    generated: &[(&str, &str)],
) -> Result<ComposedShader, ShaderError> {
    let read = |path: &str| {
        generated
            .iter()
            .find(|(file, _)| *file == path)
            .map(|(_, source)| source.to_string())
            .or_else(|| embedded(path))
    };
    compose_substituted(name, &read, &composition.substitutions())
}

/// [`create_module_for`] with the generated modules of [`compose_generated`].
pub fn create_module_generated(
    device: &wgpu::Device,
    name: &str,
    composition: Composition,
    generated: &[(&str, &str)],
) -> Result<wgpu::ShaderModule, ShaderError> {
    let composed = compose_generated(name, composition, generated)?;
    composed.validate()?;
    Ok(device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(name),
        source: wgpu::ShaderSource::Wgsl(composed.source.into()),
    }))
}
