//! skylut's host module (`shaders/skylut.wgsl` and what it imports) as a WESL package, for hosts
//! whose shaders are linked by the `wesl` crate (WESL: the WGSL extension with imports,
//! conditional compilation and packages that the wgsl-tooling working group specifies).
//!
//! The package is one module named `skylut`: the module [`super::wgsl`] composes, for the
//! device's table filtering. A host's WESL file imports what it calls,
//!
//! ```wgsl
//! import skylut::{skylut_sky, skylut_sky_to_point, SkylutLight};
//! ```
//!
//! and the linker keeps only the declarations those reach, renamed under the package's prefix
//! (bindings keep their group and binding numbers: groups 0–2 are still [`super::Sky`]'s).

use crate::gpu::shader::{compose_for, Composition, ShaderError, TableFiltering};
use std::sync::OnceLock;
use wesl::{CodegenModule, CodegenPkg};

/// The name a host's `import` statements start with.
pub const PACKAGE_NAME: &str = "skylut";

/// skylut's lookups as a WESL package for `device` (the tables filtered by the sampler where the
/// device filters rgba32float, by hand otherwise), to register with the host's compiler:
///
/// ```no_run
/// # fn host(device: &skylut::wgpu::Device) -> anyhow::Result<()> {
/// use skylut::host::wesl::Wesl;
/// let mut compiler = Wesl::new("shaders"); // the host's own WESL files
/// compiler.add_package(skylut::host::wesl_package(device)?);
/// let linked = compiler.compile(&"package::main".parse()?)?.to_string();
/// # let _ = linked; Ok(()) }
/// ```
///
/// The package is made once per filtering and lives for the rest of the process (the `wesl`
/// crate's packages are `'static`).
pub fn wesl_package(device: &wgpu::Device) -> Result<&'static CodegenPkg, ShaderError> {
    package_for(TableFiltering::for_device(device))
}

/// The package for one table filtering, composed on first use.
fn package_for(filtering: TableFiltering) -> Result<&'static CodegenPkg, ShaderError> {
    static SAMPLER: OnceLock<&'static CodegenPkg> = OnceLock::new();
    static BY_HAND: OnceLock<&'static CodegenPkg> = OnceLock::new();
    let cell = match filtering {
        TableFiltering::Sampler => &SAMPLER,
        TableFiltering::ByHand => &BY_HAND,
    };
    if let Some(package) = cell.get() {
        return Ok(package);
    }
    let composition = Composition {
        filtering,
        ..Composition::default()
    };
    let source: &'static str = Box::leak(
        compose_for("skylut.wgsl", composition)?
            .source
            .into_boxed_str(),
    );
    let root: &'static CodegenModule = Box::leak(Box::new(CodegenModule {
        name: PACKAGE_NAME,
        source,
        submodules: &[],
    }));
    let package: &'static CodegenPkg = Box::leak(Box::new(CodegenPkg {
        crate_name: PACKAGE_NAME,
        root,
        dependencies: &[],
    }));
    // Two threads racing here each leak one package; the cell keeps the first.
    Ok(cell.get_or_init(|| package))
}
