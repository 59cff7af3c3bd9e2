//! WGSL composition: each pass is one file in `shaders/`; shared modules are pulled in with a
//! line `// #import common/NAME.wgsl`, resolved recursively, each module once, in order of first
//! use. The composer keeps a map from lines of the composed source back to (file, line), so a
//! naga error names the file the mistake is in. A variant of a pass is composed with some
//! modules replaced by others ([`TableStorage`]: the f16 storage modules of the tables in place
//! of the f32 ones), so one pass file serves every storage format.

/// Every WGSL file of `shaders/`, embedded at build time. A test checks that this list and the
/// folder agree.
pub const SHADER_FILES: &[(&str, &str)] = &[
    ("common/atmosphere.wgsl", include_str!("../../shaders/common/atmosphere.wgsl")),
    ("common/atmosphere_bindings.wgsl", include_str!("../../shaders/common/atmosphere_bindings.wgsl")),
    ("common/lut_layout.wgsl", include_str!("../../shaders/common/lut_layout.wgsl")),
    ("common/lut_tables.wgsl", include_str!("../../shaders/common/lut_tables.wgsl")),
    ("common/transmittance_storage.wgsl", include_str!("../../shaders/common/transmittance_storage.wgsl")),
    ("common/transmittance_storage_f16.wgsl", include_str!("../../shaders/common/transmittance_storage_f16.wgsl")),
    ("common/scattering_storage.wgsl", include_str!("../../shaders/common/scattering_storage.wgsl")),
    ("common/scattering_storage_f16.wgsl", include_str!("../../shaders/common/scattering_storage_f16.wgsl")),
    ("common/scattering_tables.wgsl", include_str!("../../shaders/common/scattering_tables.wgsl")),
    ("common/half_precision.wgsl", include_str!("../../shaders/common/half_precision.wgsl")),
    ("common/hash.wgsl", include_str!("../../shaders/common/hash.wgsl")),
    ("common/terrain.wgsl", include_str!("../../shaders/common/terrain.wgsl")),
    ("common/sky_from_tables.wgsl", include_str!("../../shaders/common/sky_from_tables.wgsl")),
    ("common/frame.wgsl", include_str!("../../shaders/common/frame.wgsl")),
    ("common/heightfield.wgsl", include_str!("../../shaders/common/heightfield.wgsl")),
    ("column_optical_depth.wgsl", include_str!("../../shaders/column_optical_depth.wgsl")),
    ("transmittance.wgsl", include_str!("../../shaders/transmittance.wgsl")),
    ("direct_irradiance.wgsl", include_str!("../../shaders/direct_irradiance.wgsl")),
    ("single_scattering.wgsl", include_str!("../../shaders/single_scattering.wgsl")),
    ("scattering_density.wgsl", include_str!("../../shaders/scattering_density.wgsl")),
    ("indirect_irradiance.wgsl", include_str!("../../shaders/indirect_irradiance.wgsl")),
    ("multiple_scattering.wgsl", include_str!("../../shaders/multiple_scattering.wgsl")),
    ("multiple_scattering_transfer.wgsl", include_str!("../../shaders/multiple_scattering_transfer.wgsl")),
    ("terrain_heightmap.wgsl", include_str!("../../shaders/terrain_heightmap.wgsl")),
    ("terrain_normals.wgsl", include_str!("../../shaders/terrain_normals.wgsl")),
    ("render_march.wgsl", include_str!("../../shaders/render_march.wgsl")),
    ("render_shadow.wgsl", include_str!("../../shaders/render_shadow.wgsl")),
    ("render_shaft_map.wgsl", include_str!("../../shaders/render_shaft_map.wgsl")),
    ("render.wgsl", include_str!("../../shaders/render.wgsl")),
    ("tonemap.wgsl", include_str!("../../shaders/tonemap.wgsl")),
    ("present.wgsl", include_str!("../../shaders/present.wgsl")),
    ("sky_techniques.wgsl", include_str!("../../shaders/sky_techniques.wgsl")),
    ("pack_f16.wgsl", include_str!("../../shaders/pack_f16.wgsl")),
];

/// How a pass reads the final tables: the transmittance table, and the irradiance and
/// scattering tables, each stored as f32 or as f16 (`bake.transmittance_precision` and
/// `bake.scattering_precision`). The bake passes always read f32; a frame pass is composed for
/// the storage of the tables it is given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TableStorage {
    pub transmittance_f16: bool,
    pub scattering_f16: bool,
}

impl TableStorage {
    /// Every table in f32: what the bake passes read.
    pub const F32: TableStorage = TableStorage { transmittance_f16: false, scattering_f16: false };

    /// The four combinations.
    pub const ALL: [TableStorage; 4] = [
        TableStorage::F32,
        TableStorage { transmittance_f16: true, scattering_f16: false },
        TableStorage { transmittance_f16: false, scattering_f16: true },
        TableStorage { transmittance_f16: true, scattering_f16: true },
    ];

    /// The module replacements of this storage: (module imported by `lut_tables.wgsl`, module
    /// composed in its place).
    pub fn substitutions(&self) -> Vec<(&'static str, &'static str)> {
        let mut substitutions = Vec::new();
        if self.transmittance_f16 {
            substitutions.push(("common/transmittance_storage.wgsl", "common/transmittance_storage_f16.wgsl"));
        }
        if self.scattering_f16 {
            substitutions.push(("common/scattering_storage.wgsl", "common/scattering_storage_f16.wgsl"));
        }
        substitutions
    }

    /// A short name: `f32`, `f16`, `f16 transmittance` or `f16 scattering`.
    pub fn name(&self) -> &'static str {
        match (self.transmittance_f16, self.scattering_f16) {
            (false, false) => "f32",
            (true, true) => "f16",
            (true, false) => "f16 transmittance",
            (false, true) => "f16 scattering",
        }
    }
}

const IMPORT_PREFIX: &str = "// #import ";

/// A composed shader: its source and where each line came from.
#[derive(Clone, Debug)]
pub struct ComposedShader {
    pub name: String,
    pub source: String,
    /// For line `i` (0-based) of `source`: the file and 1-based line it came from.
    pub origins: Vec<(String, usize)>,
}

/// A shader that failed to compose or validate, located in its own file.
#[derive(Debug, thiserror::Error)]
pub enum ShaderError {
    #[error("shader {0} does not exist in shaders/")]
    Missing(String),
    #[error("{file}:{line}: {message}")]
    Invalid { file: String, line: usize, message: String },
}

impl ComposedShader {
    /// The (file, line) a 1-based line of the composed source came from.
    pub fn origin_of(&self, composed_line: usize) -> (String, usize) {
        self.origins.get(composed_line.saturating_sub(1)).cloned().unwrap_or_else(|| (self.name.clone(), composed_line))
    }

    /// Parses and validates the composed source with naga, as wgpu will.
    pub fn validate(&self) -> Result<naga::Module, ShaderError> {
        let module = naga::front::wgsl::parse_str(&self.source).map_err(|error| {
            let line = error.location(&self.source).map(|location| location.line_number as usize).unwrap_or(1);
            let (file, line) = self.origin_of(line);
            ShaderError::Invalid { file, line, message: error.emit_to_string(&self.source) }
        })?;
        let mut validator = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all());
        validator.validate(&module).map_err(|error| {
            let line = error.location(&self.source).map(|location| location.line_number as usize).unwrap_or(1);
            let (file, line) = self.origin_of(line);
            ShaderError::Invalid { file, line, message: error.emit_to_string(&self.source) }
        })?;
        Ok(module)
    }
}

fn embedded(path: &str) -> Option<String> {
    SHADER_FILES.iter().find(|(file, _)| *file == path).map(|(_, source)| source.to_string())
}

/// Composes `name` from the embedded shader files.
pub fn compose(name: &str) -> Result<ComposedShader, ShaderError> {
    compose_with(name, &embedded)
}

/// Composes `name` for tables stored as `storage`.
pub fn compose_for(name: &str, storage: TableStorage) -> Result<ComposedShader, ShaderError> {
    compose_substituted(name, &embedded, &storage.substitutions())
}

/// Composes `name`, reading files through `read` (the embedded table, or the folder on disk in
/// tests).
pub fn compose_with(name: &str, read: &dyn Fn(&str) -> Option<String>) -> Result<ComposedShader, ShaderError> {
    compose_substituted(name, read, &[])
}

/// Composes `name` through `read`, each import of a module named first in `substitutions`
/// taking the second instead.
pub fn compose_substituted(name: &str, read: &dyn Fn(&str) -> Option<String>, substitutions: &[(&str, &str)]) -> Result<ComposedShader, ShaderError> {
    let mut composed = ComposedShader { name: name.to_owned(), source: String::new(), origins: Vec::new() };
    let mut included = Vec::new();
    append(name, read, substitutions, &mut composed, &mut included)?;
    Ok(composed)
}

fn append(name: &str, read: &dyn Fn(&str) -> Option<String>, substitutions: &[(&str, &str)], composed: &mut ComposedShader, included: &mut Vec<String>) -> Result<(), ShaderError> {
    let name = substitutions.iter().find(|(module, _)| *module == name).map_or(name, |(_, replacement)| *replacement);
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
/// the file and line).
pub fn create_module(device: &wgpu::Device, name: &str) -> Result<wgpu::ShaderModule, ShaderError> {
    create_module_for(device, name, TableStorage::F32)
}

/// [`create_module`] for tables stored as `storage`.
pub fn create_module_for(device: &wgpu::Device, name: &str, storage: TableStorage) -> Result<wgpu::ShaderModule, ShaderError> {
    let composed = compose_for(name, storage)?;
    composed.validate()?;
    Ok(device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(name),
        source: wgpu::ShaderSource::Wgsl(composed.source.into()),
    }))
}
