//! skylut's host module through the `wesl` crate's linker (feature `wesl`; `tools/test.sh
//! --full` runs it): a host's WESL compute shader imports `skylut::skylut_sky`, is linked with
//! [`skylut::host::wesl_package`], and computes the very sky of the string-composed module
//! (`host.rs` holds that one to the CPU sampler).

#![cfg(feature = "wesl")]

use crate::common;
use crate::host::{baked_sky, rays, run, HOST_BODY};
use skylut::host::wesl::Wesl;

#[test]
fn a_host_shader_linked_by_wesl_computes_the_sky_of_the_composed_module() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let (atmosphere, sky) = baked_sky(&context);
    // The host's WESL files: skylut's names imported, the rest its own.
    let folder = common::scratch("wesl", "shaders");
    std::fs::create_dir_all(&folder).unwrap();
    std::fs::write(
        folder.join("main.wesl"),
        format!("import skylut::{{skylut_sky, SkylutLight}};\n{HOST_BODY}"),
    )
    .unwrap();
    let mut compiler = Wesl::new(&folder);
    compiler.add_package(skylut::host::wesl_package(&context.device).unwrap());
    let linked = compiler
        .compile(&"package::main".parse().unwrap())
        .unwrap_or_else(|error| panic!("wesl could not link the host shader: {error}"))
        .to_string();
    let _ = std::fs::remove_dir_all(&folder);
    assert!(
        !linked.contains("import "),
        "the linked shader is plain WGSL"
    );
    // What the linker kept: the lookup and what it reaches, not the module's other entry points
    // of the host API (the irradiance lookup is not called here).
    assert!(
        !linked.contains("skylut_sun_and_sky_irradiance"),
        "stripped of what the host does not call"
    );
    naga::front::wgsl::parse_str(&linked).expect("naga parses the linked shader");

    let (rays, gpu_rays) = rays(&atmosphere);
    let by_wesl = run(&sky, &context, &linked, &gpu_rays);
    let composed = skylut::host::wgsl(&context.device).unwrap() + HOST_BODY;
    let by_composition = run(&sky, &context, &composed, &gpu_rays);
    for ((ray, wesl), composed) in rays.iter().zip(&by_wesl).zip(&by_composition) {
        assert!(
            wesl[..3]
                .iter()
                .all(|value| value.is_finite() && *value > 0.0),
            "ray {ray:?}: {wesl:?}"
        );
        assert_eq!(
            wesl, composed,
            "ray {ray:?}: the same code, linked two ways"
        );
    }
}
