//! Every WGSL file validates with naga on the CPU, errors point at the right file and line, and
//! the structs shared with Rust have the same layout on both sides.

use skylut::gpu::shader::{compose, compose_with, ShaderError, SHADER_FILES};
use std::path::{Path, PathBuf};

fn shader_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders")
}

fn wgsl_files_on_disk(dir: &Path, prefix: &str, found: &mut Vec<String>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = format!("{prefix}{}", path.file_name().unwrap().to_string_lossy());
        if path.is_dir() {
            wgsl_files_on_disk(&path, &format!("{name}/"), found);
        } else if name.ends_with(".wgsl") {
            found.push(name);
        }
    }
}

#[test]
fn every_shader_on_disk_is_embedded_and_validates() {
    let mut on_disk = Vec::new();
    wgsl_files_on_disk(&shader_dir(), "", &mut on_disk);
    // The bench's own passes are embedded with its feature only.
    if cfg!(not(feature = "bench")) {
        on_disk.retain(|name| !name.starts_with("bench/"));
    }
    on_disk.sort();
    let mut embedded: Vec<String> = SHADER_FILES
        .iter()
        .map(|(name, _)| name.to_string())
        .collect();
    embedded.sort();
    assert_eq!(
        on_disk, embedded,
        "shaders/ and gpu::shader::SHADER_FILES disagree"
    );
    for name in &on_disk {
        // Validate from the files on disk, so the test sees exactly what is in the folder; the
        // bake's passes and its tables' bindings with those bindings in place of the published.
        let tables = if bake_passes().contains(&name.as_str())
            || name == "common/bake_table_bindings.wgsl"
        {
            skylut::gpu::shader::TableBindings::Bake
        } else {
            skylut::gpu::shader::TableBindings::Published
        };
        let substitutions = skylut::gpu::shader::Composition {
            tables,
            ..Default::default()
        }
        .substitutions();
        let composed = skylut::gpu::shader::compose_substituted(
            name,
            &|path| {
                std::fs::read_to_string(shader_dir().join(path))
                    .ok()
                    .or_else(|| skylut::gpu::shader::generated_module(path))
            },
            &substitutions,
        )
        .unwrap();
        composed
            .validate()
            .unwrap_or_else(|error| panic!("{error}"));
    }
}

#[test]
fn a_broken_shader_is_reported_in_its_own_file_and_line() {
    let files = |path: &str| -> Option<String> {
        match path {
            "pass.wgsl" => Some("// #import common/lib.wgsl\n@compute @workgroup_size(1)\nfn main() { let x = helper(); }\n".into()),
            "common/lib.wgsl" => Some("fn helper() -> f32 {\n    return 1.0;\n}\nfn broken() -> f32 {\n    return undefined_name;\n}\n".into()),
            _ => None,
        }
    };
    let composed = compose_with("pass.wgsl", &files).unwrap();
    match composed.validate() {
        Err(ShaderError::Invalid {
            file,
            line,
            message,
        }) => {
            assert_eq!(file, "common/lib.wgsl", "{message}");
            assert_eq!(line, 5, "{message}");
        }
        other => panic!("expected a located error, got {other:?}"),
    }
    assert!(matches!(
        compose_with("missing.wgsl", &files),
        Err(ShaderError::Missing(_))
    ));
}

#[test]
fn mirrored_structs_have_the_same_layout_in_rust_and_wgsl() {
    // The render pass imports every shared module: atmosphere, tables, frame and terrain.
    let mut layouts = skylut::gpu::uniforms::mirrored_layouts();
    layouts.push(skylut::render::frame::mirrored_layout());
    layouts.push(skylut::terrain::mirrored_layout());
    layouts.push(skylut::clouds::mirrored_layout());
    layouts.push(skylut::fog::mirrored_layout());
    check_layouts("render.wgsl", layouts);
    #[cfg(feature = "bench")]
    check_layouts(
        "bench/sky_techniques.wgsl",
        skylut::bench::technique_probe::mirrored_layouts(),
    );
}

fn check_layouts(shader: &str, layouts: Vec<(&'static str, usize, Vec<(&'static str, usize)>)>) {
    let composed = compose(shader).unwrap();
    let module = composed.validate().unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for (struct_name, rust_size, rust_members) in layouts {
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, ty)| ty.name.as_deref() == Some(struct_name))
            .unwrap_or_else(|| panic!("{struct_name} not in WGSL"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{struct_name} is not a struct")
        };
        assert_eq!(
            *span as usize, rust_size,
            "{struct_name}: WGSL size {span}, Rust size {rust_size}"
        );
        assert_eq!(layouter[handle].size as usize, rust_size);
        for (member_name, rust_offset) in rust_members {
            let member = members
                .iter()
                .find(|member| member.name.as_deref() == Some(member_name))
                .unwrap_or_else(|| panic!("{struct_name}.{member_name} not in WGSL"));
            assert_eq!(
                member.offset as usize, rust_offset,
                "{struct_name}.{member_name}"
            );
        }
    }
}

/// Every pass validates with each filtering of the tables: the sampler's, and the same filtering
/// by hand over textureLoad (for adapters that cannot filter rgba32float), which never samples;
/// the publish pass validates for both published formats and stores the one it names.
#[test]
fn every_pass_composes_for_each_filtering_and_published_format() {
    use skylut::gpu::shader::{
        compose_for, AtmosphereBinding, Composition, TableBindings, TableFiltering,
    };
    use skylut::scene::Precision;
    for (name, _) in SHADER_FILES
        .iter()
        .filter(|(name, _)| !name.starts_with("common/"))
    {
        // The bake's passes bind its intermediate tables, the rest the published ones.
        let tables = if bake_passes().contains(name) {
            TableBindings::Bake
        } else {
            TableBindings::Published
        };
        // The frame passes read the atmosphere from a storage buffer, the rest from a uniform.
        let atmosphere = if tables == TableBindings::Published {
            AtmosphereBinding::Storage
        } else {
            AtmosphereBinding::Uniform
        };
        for filtering in [TableFiltering::Sampler, TableFiltering::ByHand] {
            let composed = compose_for(
                name,
                Composition {
                    filtering,
                    published: Precision::F32,
                    tables,
                    atmosphere,
                },
            )
            .unwrap();
            composed
                .validate()
                .unwrap_or_else(|error| panic!("{name} filtered {}: {error}", filtering.name()));
            // Each pass that reads the tables sees one of the two sets, never both.
            let reads_tables = composed.source.contains("fn sample_scattering");
            assert_eq!(
                composed.source.contains("var delta_irradiance_table"),
                reads_tables && tables == TableBindings::Bake,
                "{name}"
            );
            assert_eq!(
                composed.source.contains("var irradiance_table"),
                reads_tables && tables == TableBindings::Published,
                "{name}"
            );
            if composed.source.contains("fn filtered_3d") {
                assert_eq!(
                    composed
                        .source
                        .contains("textureSampleLevel(table, table_sampler"),
                    filtering == TableFiltering::Sampler,
                    "{name} filtered {}",
                    filtering.name()
                );
            }
        }
    }
    for (published, format) in [
        (Precision::F32, "rgba32float"),
        (Precision::F16, "rgba16float"),
    ] {
        let composed = compose_for(
            "publish.wgsl",
            Composition {
                published,
                ..Default::default()
            },
        )
        .unwrap();
        composed
            .validate()
            .unwrap_or_else(|error| panic!("publish.wgsl as {}: {error}", published.name()));
        assert!(
            composed
                .source
                .contains(&format!("texture_storage_3d<{format}, write>")),
            "publish.wgsl as {}",
            published.name()
        );
    }
}

#[test]
fn the_passes_composed_for_each_preset_validate() {
    use skylut::atmosphere::Preset;
    use skylut::bake::specialise::{
        extinction_module, scattering_module, EXTINCTION_FILE, SCATTERING_FILE,
    };
    use skylut::gpu::shader::{compose_generated, Composition};
    use skylut::gpu::uniforms::{AtmosphereGpu, AtmosphereParamsGpu};
    // Each pass with its generated module, and the line that module begins with.
    let passes: [(&str, &str, fn(&AtmosphereParamsGpu) -> String, &str); 2] = [
        (
            "transmittance.wgsl",
            EXTINCTION_FILE,
            extinction_module,
            "Generated by skylut::bake::specialise::extinction_module",
        ),
        (
            "single_scattering.wgsl",
            SCATTERING_FILE,
            scattering_module,
            "Generated by skylut::bake::specialise::scattering_module",
        ),
    ];
    for preset in Preset::ALL {
        let params = AtmosphereGpu::new(&preset.atmosphere(3.0), 0).params;
        for (pass, file, generate, mark) in passes {
            let module = generate(&params);
            let composed =
                compose_generated(pass, Composition::default(), &[(file, &module)]).unwrap();
            assert!(
                composed.source.contains(mark),
                "{} {pass}: the generated module was not used",
                preset.name()
            );
            composed
                .validate()
                .unwrap_or_else(|error| panic!("{} {pass}: {error}\n{module}", preset.name()));
        }
    }
}

/// The decimal float literals of `text` (`1.5`, `2e-3`, `.5` is not WGSL), with their offsets.
fn float_literals(text: &str) -> Vec<(usize, &str)> {
    let bytes = text.as_bytes();
    let mut literals = Vec::new();
    let mut index = 0;
    while index < bytes.len() {
        let starts = bytes[index].is_ascii_digit()
            && (index == 0
                || !(bytes[index - 1].is_ascii_alphanumeric()
                    || bytes[index - 1] == b'_'
                    || bytes[index - 1] == b'.'));
        if !starts {
            index += 1;
            continue;
        }
        let start = index;
        let digits = |index: &mut usize| {
            while *index < bytes.len() && bytes[*index].is_ascii_digit() {
                *index += 1;
            }
        };
        digits(&mut index);
        // One point, not a range's `..`.
        if bytes.get(index) == Some(&b'.') && bytes.get(index + 1) != Some(&b'.') {
            index += 1;
            digits(&mut index);
        }
        if index < bytes.len() && (bytes[index] == b'e' || bytes[index] == b'E') {
            index += 1;
            if index < bytes.len() && (bytes[index] == b'+' || bytes[index] == b'-') {
                index += 1;
            }
            digits(&mut index);
        }
        let literal = &text[start..index];
        if literal.contains(['.', 'e', 'E']) {
            literals.push((start, literal));
        }
    }
    literals
}

/// Browsers' WGSL compiler (Tint) refuses a float literal whose exact value lies beyond the
/// largest finite f32, even one that rounds down to it (`3.40282347e38`), where naga rounds:
/// such a shader validates here and fails on every web page. Every literal of every shader,
/// and the literal the specialised passes write for the largest f32, stay within it.
#[test]
fn every_float_literal_is_one_a_browser_accepts() {
    let largest = f32::MAX as f64;
    let mut beyond = Vec::new();
    for (name, text) in SHADER_FILES {
        for (offset, literal) in float_literals(text) {
            let value: f64 = literal.parse().unwrap_or(f64::INFINITY);
            if value.abs() > largest {
                let line = text[..offset].lines().count().max(1);
                beyond.push(format!("{name}:{line}: {literal}"));
            }
        }
    }
    assert!(beyond.is_empty(), "literals beyond f32's range: {beyond:?}");
    assert_eq!(
        float_literals("let a = 3.40282347e38; let b = vec2<f32>(1.0, 2e-3); x1.5; 0..4"),
        [(8, "3.40282347e38"), (41, "1.0"), (46, "2e-3")]
    );
    // The literal the f32 tables' clamp had: beyond, though it rounds to f32::MAX.
    assert!("3.40282347e38".parse::<f64>().unwrap() > largest);
    assert_eq!("3.40282347e38".parse::<f32>().unwrap(), f32::MAX);
    for value in [f32::MAX, 3.0e38, 1.0e-7] {
        let text = skylut::bake::specialise::literal(value);
        let literal = text.trim_matches(|c| c == '(' || c == ')');
        let exact: f64 = literal.parse().unwrap();
        assert!(exact.abs() <= largest, "{text}");
    }
}

/// Every function-scope `var` of every shader has an initializer. WGSL zeroes a `var` without
/// one each time its declaration runs, but Chromium's WebGPU (Tint and Dawn on SwiftShader,
/// Chromium 156) zeroed one declared inside a loop only once: the scattering density's per-row
/// phase sums (`var row: PhaseSums;` in the zenith loop) carried every row before, and the
/// page's orders came out 9–68 % brighter than the native bake's (order 2, 2–8 zenith steps).
#[test]
fn every_function_variable_is_initialised_where_it_is_declared() {
    let mut bare = Vec::new();
    for (name, text) in SHADER_FILES {
        for (index, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("").trim();
            let Some(declaration) = code.strip_prefix("var ") else {
                continue;
            };
            if !declaration.contains('=') {
                bare.push(format!("{name}:{}: {code}", index + 1));
            }
        }
    }
    assert!(
        bare.is_empty(),
        "declare with a value, e.g. `var sums = PhaseSums();`: {bare:#?}"
    );
}

#[test]
fn literals_read_back_as_the_same_f32() {
    for value in [
        0.125f32,
        -1.0 / 15.0,
        1.0e-7,
        3.0e38,
        8.0 / 3.0,
        1.0,
        -0.0,
        f32::MAX,
    ] {
        let text = skylut::bake::specialise::literal(value);
        let parsed: f32 = text.trim_matches(|c| c == '(' || c == ')').parse().unwrap();
        assert_eq!(parsed.to_bits(), value.to_bits(), "{text}");
        assert!(
            text.contains('.') || text.contains('e'),
            "{text} is not a float literal"
        );
    }
}

#[test]
fn the_earth_module_has_each_extinguishing_constituent_and_its_layers() {
    let params = skylut::gpu::uniforms::AtmosphereGpu::new(&skylut::atmosphere::earth(), 0).params;
    let text = skylut::bake::specialise::extinction_module(&params);
    // Rayleigh and Mie: one exponential layer each; ozone: a tent of two linear layers.
    assert_eq!(
        text.matches("fn density_of_constituent_").count(),
        3,
        "{text}"
    );
    assert_eq!(text.matches("exp(min(").count(), 2, "{text}");
    assert_eq!(text.matches("if (altitude_km < 25.0)").count(), 1, "{text}");
}

#[test]
fn the_earth_scattering_module_sums_rayleigh_in_table_a_and_mie_in_table_b() {
    // Earth: Rayleigh (table A) and Mie (table B) scatter, each with its table's phase; ozone
    // only absorbs, so its density enters the extinction (the rule in optical depth divides by
    // it) and not the tables' sums.
    let atmosphere = skylut::atmosphere::earth();
    let params = skylut::gpu::uniforms::AtmosphereGpu::new(&atmosphere, 0).params;
    let text = skylut::bake::specialise::scattering_module(&params);
    assert_eq!(
        text.matches("fn density_of_constituent_").count(),
        3,
        "{text}"
    );
    let extinction = &text[text
        .find("fn extinction_of_atmosphere_at")
        .expect("no extinction")..];
    for index in 0..3 {
        assert!(
            extinction.contains(&format!("density_of_constituent_{index}(altitude_km)")),
            "constituent {index} is not in the extinction:\n{text}"
        );
    }
    let sums = &text[text.find("return TableScattering(").expect("no sum")..];
    let sums = &sums[..sums.find('}').unwrap()];
    assert!(
        !sums.contains("density_of_constituent_2"),
        "ozone is in the tables' sums:\n{text}"
    );
    let (a, b) = sums
        .split_once("Spectrum4(0.0) + ")
        .map(|(_, rest)| rest.split_once(", Spectrum4(0.0)").unwrap())
        .unwrap();
    for (index, constituent) in params.constituents[..params.constituent_count as usize]
        .iter()
        .enumerate()
    {
        let term = format!("atmosphere.constituents[{index}u].scattering_per_km");
        let scatters = constituent
            .scattering_per_km
            .iter()
            .any(|&value| value != 0.0);
        let in_a = a.contains(&term);
        let in_b = b.contains(&term);
        assert_eq!(
            in_a,
            scatters && constituent.scattering_table == 0,
            "constituent {index}: {text}"
        );
        assert_eq!(
            in_b,
            scatters && constituent.scattering_table == 1,
            "constituent {index}: {text}"
        );
    }
}

/// The bake's passes, composed with its intermediate tables (`TableBindings::Bake`).
fn bake_passes() -> [&'static str; 9] {
    [
        "transmittance.wgsl",
        "single_scattering.wgsl",
        "incident_radiance.wgsl",
        "scattering_density.wgsl",
        "indirect_irradiance.wgsl",
        "multiple_scattering.wgsl",
        "multiple_scattering_transfer.wgsl",
        "geometric_tail.wgsl",
        "publish.wgsl",
    ]
}

/// The interface of entry point `entry` of `file` as the pipelines read it (sampler filtering;
/// the bake's tables for its passes).
fn interface_of(file: &str, entry: &str) -> skylut::gpu::reflect::ShaderInterface {
    let tables = if bake_passes().contains(&file) {
        skylut::gpu::shader::TableBindings::Bake
    } else {
        skylut::gpu::shader::TableBindings::Published
    };
    let composed = skylut::gpu::shader::compose_for(
        file,
        skylut::gpu::shader::Composition {
            tables,
            ..Default::default()
        },
    )
    .unwrap();
    let (module, info) = composed.validate_with_info().unwrap();
    skylut::gpu::reflect::ShaderInterface::of(
        &module,
        &info,
        entry,
        wgpu::ShaderStages::COMPUTE,
        &["lut"],
    )
    .unwrap()
}

/// The names of group `group`'s bindings, in binding order.
fn names(interface: &skylut::gpu::reflect::ShaderInterface, group: u32) -> Vec<&str> {
    interface.groups[&group]
        .iter()
        .map(|binding| binding.name.as_str())
        .collect()
}

fn texture_is_filterable(
    interface: &skylut::gpu::reflect::ShaderInterface,
    name: &str,
) -> Option<bool> {
    interface
        .groups
        .values()
        .flatten()
        .find(|binding| binding.name == name)
        .map(|binding| match binding.entry.ty {
            wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Float { filterable },
                ..
            } => filterable,
            ref other => panic!("{name}: not a float texture: {other:?}"),
        })
}

#[test]
fn each_pass_interface_is_read_from_its_shader() {
    // The bake's passes: their outputs, in binding order, are what the WGSL declares.
    let transmittance = interface_of("transmittance.wgsl", "main");
    assert_eq!(transmittance.workgroup_size, [64, 1, 1]);
    assert_eq!(names(&transmittance, 3), ["transmittance_out"]);
    assert!(
        !transmittance.groups.contains_key(&2),
        "the transmittance pass samples no table"
    );
    assert!(matches!(
        transmittance.groups[&3][0].entry.ty,
        wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::WriteOnly,
            format: wgpu::TextureFormat::Rgba32Float,
            view_dimension: wgpu::TextureViewDimension::D2,
        }
    ));
    // The step's layout is a uniform at a dynamic offset of its own size.
    match transmittance.groups[&1][0].entry.ty {
        wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: true,
            min_binding_size: Some(size),
        } => assert_eq!(
            size.get(),
            std::mem::size_of::<skylut::gpu::uniforms::LutLayoutGpu>() as u64
        ),
        ref other => panic!("lut: {other:?}"),
    }

    let multiple = interface_of("multiple_scattering.wgsl", "main");
    assert_eq!(
        names(&multiple, 3),
        ["delta_multiple_out", "multiple_accumulated", "order_sums"]
    );
    // Tables sampled through the sampler are filterable; the incident field the density pass
    // loads texel by texel is not.
    assert_eq!(
        texture_is_filterable(&multiple, "density_table"),
        Some(true)
    );
    let density = interface_of("scattering_density.wgsl", "main");
    assert_eq!(
        names(&density, 3),
        ["density_out", "incident", "density_accumulated"]
    );
    assert_eq!(texture_is_filterable(&density, "incident"), Some(false));
    // The density pass's workgroup is its MU_PER_WORKGROUP rows (the bake reads both).
    assert_eq!(
        density.workgroup_size[0],
        density.constant("MU_PER_WORKGROUP").unwrap()
    );
    assert_eq!(density.constant("NU_PER_INVOCATION").unwrap(), 4);
    assert!(density.constant("NO_SUCH_CONSTANT").is_err());

    // The publish pass: one group, its 2D entry point binding no 3D texture.
    let publish_2d = interface_of("publish.wgsl", "publish_2d");
    assert_eq!(publish_2d.workgroup_size, [8, 8, 1]);
    assert_eq!(
        names(&publish_2d, 0),
        ["publish", "source_2d", "source_buffer", "published_2d"]
    );
    let publish_3d = interface_of("publish.wgsl", "publish_3d");
    assert_eq!(
        names(&publish_3d, 0),
        [
            "publish",
            "source_3d",
            "second_3d",
            "source_buffer",
            "published_3d"
        ]
    );
    assert_eq!(publish_3d.workgroups_for([17, 8, 3]), [3, 1, 3]);
}

#[test]
fn a_pass_missing_a_resource_names_the_binding() {
    let Some(context) = crate::common::gpu_context() else {
        return;
    };
    let pipeline = skylut::gpu::pipeline::ComputePassPipeline::new(
        &context.device,
        skylut::gpu::pipeline::PassSource {
            file: "transmittance.wgsl",
            entry_point: "main",
            composition: skylut::gpu::shader::Composition::for_device(&context.device),
            generated: &[],
            dynamic: &["lut"],
            constants: &[],
        },
    )
    .unwrap();
    let mut encoder = context
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    let mut compute = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
    let error = pipeline
        .dispatch(
            &context.device,
            &mut compute,
            &[],
            &[],
            skylut::gpu::pipeline::Extent::Invocations([1, 1, 1]),
        )
        .expect_err("nothing bound");
    let message = error.to_string();
    assert!(
        message.contains("transmittance.wgsl")
            && message.contains("`atmosphere` (group 0, binding 0)"),
        "{message}"
    );
}

#[test]
fn the_host_interface_binds_the_published_tables_and_nothing_else() {
    let composed = compose("skylut.wgsl").unwrap();
    let (module, info) = composed.validate_with_info().unwrap();
    let interface = skylut::gpu::reflect::ShaderInterface::of_module(
        &module,
        &info,
        "skylut.wgsl",
        skylut::gpu::TABLE_STAGES,
    )
    .unwrap();
    assert_eq!(names(&interface, 0), ["atmosphere"]);
    assert_eq!(names(&interface, 1), ["lut"]);
    // Five tables, their sampler and the orders' density, in binding order 0 to 6: no slot for a
    // table of the bake.
    assert_eq!(
        names(&interface, 2),
        [
            "transmittance_table",
            "irradiance_table",
            "scattering_table",
            "single_mie_table",
            "multiple_table",
            "table_sampler",
            "multiple_density_table"
        ]
    );
    let bindings: Vec<u32> = interface.groups[&2]
        .iter()
        .map(|binding| binding.entry.binding)
        .collect();
    assert_eq!(bindings, [0, 1, 2, 3, 4, 5, 6]);
    assert_eq!(interface.groups.len(), 3);
    for table in [
        "transmittance_table",
        "irradiance_table",
        "scattering_table",
        "multiple_table",
    ] {
        assert_eq!(
            texture_is_filterable(&interface, table),
            Some(true),
            "{table}"
        );
    }
}

#[test]
fn the_atmosphere_uniform_capacity_comes_from_the_rust_constants() {
    // No WGSL file declares it: the composer makes it from atmosphere::MAX_CONSTITUENTS and
    // MAX_DENSITY_LAYERS, which size Rust's mirror of the uniform.
    let composed = compose("common/atmosphere.wgsl").unwrap();
    let module = composed.validate().unwrap();
    let constant = |name: &str| {
        module
            .constants
            .iter()
            .find(|(_, constant)| constant.name.as_deref() == Some(name))
            .map(
                |(_, constant)| match module.global_expressions[constant.init] {
                    naga::Expression::Literal(naga::Literal::U32(value)) => value as usize,
                    ref other => panic!("{name}: {other:?}"),
                },
            )
            .unwrap()
    };
    assert_eq!(
        constant("MAX_CONSTITUENTS"),
        skylut::atmosphere::MAX_CONSTITUENTS
    );
    assert_eq!(
        constant("MAX_DENSITY_LAYERS"),
        skylut::atmosphere::MAX_DENSITY_LAYERS
    );
    let mut on_disk = Vec::new();
    wgsl_files_on_disk(&shader_dir(), "", &mut on_disk);
    for file in on_disk {
        let text = std::fs::read_to_string(shader_dir().join(&file)).unwrap();
        assert!(
            !text.contains("const MAX_CONSTITUENTS"),
            "{file} restates the capacity"
        );
    }
}
