//! skylut inside a host's shader (`skylut::host`): the module [`skylut::host::wgsl`] composes,
//! followed by the host's own compute shader in group 3, sees the sky that the CPU sampler reads
//! from the same tables, for cameras on the ground and above it, looking up, across and down.

use crate::common;
use glam::DVec3;
use skylut::host::Sky;
use skylut::lut::LutData;
use skylut::wgpu;
use skylut::wgpu::util::DeviceExt;

/// The host's own code, in the host's binding group 3: one sky lookup per ray.
pub const HOST_BODY: &str = r#"
struct Ray {
    camera_km: vec4<f32>,
    view: vec4<f32>,
    sun: vec4<f32>,
}

@group(3) @binding(0) var<storage, read> rays: array<Ray>;
@group(3) @binding(1) var<storage, read_write> radiance: array<vec4<f32>>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= arrayLength(&rays)) {
        return;
    }
    let ray = rays[id.x];
    let light: SkylutLight = skylut_sky(ray.camera_km.xyz, ray.view.xyz, ray.sun.xyz);
    radiance[id.x] = vec4<f32>(light.radiance, 1.0);
}
"#;

/// Runs `source`'s `main` over `rays` (camera in km, view, sun) with the sky's groups 0–2.
pub fn run(
    sky: &Sky,
    context: &skylut::gpu::GpuContext,
    source: &str,
    rays: &[[[f32; 4]; 3]],
) -> Vec<[f32; 4]> {
    let device = &context.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("host shader"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let host_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("host group"),
        entries: &[0, 1].map(|binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage {
                    read_only: binding == 0,
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }),
    });
    let [atmosphere, lut, tables] = sky.bind_group_layouts();
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("host"),
        bind_group_layouts: &[
            Some(atmosphere),
            Some(lut),
            Some(tables),
            Some(&host_layout),
        ],
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("host"),
        layout: Some(&pipeline_layout),
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let ray_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("rays"),
        contents: bytemuck::cast_slice(rays),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("radiance"),
        size: (rays.len() * 16) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let host_group =
        skylut::gpu::buffer_bind_group(device, "host", &host_layout, &[&ray_buffer, &output]);
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        for (index, group) in sky.bind_groups().expect("baked").into_iter().enumerate() {
            pass.set_bind_group(index as u32, group, &[]);
        }
        pass.set_bind_group(3, &host_group, &[]);
        pass.dispatch_workgroups((rays.len() as u32).div_ceil(64), 1, 1);
    }
    context.queue.submit([encoder.finish()]);
    skylut::gpu::readback::read_buffer(context, &output).expect("read back")
}

/// Rays (camera in metres, view, sun) from 10 m and 8 km above the ground, the sun 60° and 5°
/// high, views to the zenith, across, toward the sun and 3° below the horizon; and the same as the
/// shader's input (camera in kilometres, f32).
pub fn rays(
    atmosphere: &skylut::atmosphere::Atmosphere,
) -> (Vec<(DVec3, DVec3, DVec3)>, Vec<[[f32; 4]; 3]>) {
    let mut rays = Vec::new();
    for altitude_m in [10.0, 8000.0] {
        let camera_m = DVec3::new(0.0, 0.0, atmosphere.bottom_radius_m + altitude_m);
        for sun_elevation_deg in [60.0f64, 5.0] {
            let (sin, cos) = sun_elevation_deg.to_radians().sin_cos();
            let sun = DVec3::new(cos, 0.0, sin);
            for view in [
                [0.0, 0.0, 1.0],
                [0.0, 1.0, 0.2],
                [0.97, 0.0, 0.25],
                [0.6, 0.0, -0.05],
            ] {
                rays.push((camera_m, DVec3::from(view).normalize(), sun));
            }
        }
    }
    let gpu_rays: Vec<[[f32; 4]; 3]> = rays
        .iter()
        .map(|&(camera_m, view, sun)| {
            [skylut::units::km_from_m_vector(camera_m), view, sun]
                .map(|v| [v.x as f32, v.y as f32, v.z as f32, 0.0])
        })
        .collect();

    (rays, gpu_rays)
}

/// The default Earth's small tables, on a host's `Sky`.
pub fn baked_sky(context: &skylut::gpu::GpuContext) -> (skylut::atmosphere::Atmosphere, Sky) {
    let atmosphere = skylut::atmosphere::earth();
    let mut sky = Sky::new(context).unwrap();
    sky.bake(context, &atmosphere, &common::small_bake_settings())
        .unwrap();
    (atmosphere, sky)
}

#[test]
fn the_host_module_sees_the_sky_of_the_cpu_sampler_even_from_just_above_the_ground() {
    let Some(context) = common::gpu_context() else {
        return;
    };
    let (atmosphere, sky) = baked_sky(&context);
    let (rays, gpu_rays) = rays(&atmosphere);
    let composed = skylut::host::wgsl(&context.device).unwrap() + HOST_BODY;
    let gpu = run(&sky, &context, &composed, &gpu_rays);
    let tables = LutData::read_back(&context, sky.baker(), &atmosphere).unwrap();
    let mut worst = (0.0f64, 0usize);
    for (index, (&(_, view, sun), radiance)) in rays.iter().zip(&gpu).enumerate() {
        // The camera as the shader received it (kilometres in f32 resolve 0.5 m at the ground).
        let [x, y, z, _] = gpu_rays[index][0].map(f64::from);
        let camera_m = DVec3::new(x, y, z) * skylut::units::m_from_km(1.0);
        let (cpu, _) = tables.sky_radiance(camera_m, view, sun);
        for channel in 0..3 {
            assert!(
                radiance[channel].is_finite() && radiance[channel] > 0.0,
                "ray {:?}: {radiance:?}",
                rays[index]
            );
            let relative = (radiance[channel] as f64 - cpu[channel]).abs() / cpu[channel];
            if relative > worst.0 {
                worst = (relative, index);
            }
        }
    }
    // Lavapipe (a software adapter): 3.6·10⁻⁶. It was 3.7·10⁻³ for the rays toward the ground from 10 m up, until the
    // lookups wrote r² − r_bottom² as (r − r_bottom)(r + r_bottom) (f32 spaces r² by 4 km² there,
    // 3 % of r² − r_bottom²); 10⁻³ leaves room for the fixed-point filter weights of a hardware
    // sampler.
    let software = context.adapter.is_software();
    let tolerance = if software { 2e-5 } else { 1e-3 };
    assert!(
        worst.0 < tolerance,
        "ray {:?}: the GPU's sky {:.2e} off the CPU sampler's",
        rays[worst.1],
        worst.0
    );
    // A high sun's zenith is blue.
    let zenith = gpu[0];
    assert!(
        zenith[2] > zenith[1] && zenith[1] > zenith[0],
        "zenith {zenith:?}"
    );
}

/// The orders of calls a host can get wrong, each a typed error or harmless, never a panic
/// (docs/library.md, "Faults and the order of calls"):
/// - tables, bind groups or a step before any bake: `NotBaked`, `None`, nothing to run;
/// - a step recorded after one that finishes an order, before that one's `finish_step`:
///   `StepNotFinished` naming it (the steps after an order depend on its measure); recorded in
///   the right order, the steps give the tables of `Baker::bake` bit for bit;
/// - `prepare` for another atmosphere while a step of the old bake is recorded but not yet
///   submitted, the old encoder submitted after it: the new tables are a clean bake's.
#[test]
fn the_orders_of_calls_a_host_can_get_wrong_give_typed_errors_or_clean_tables() {
    use skylut::bake::Baker;
    use skylut::gpu::GpuError;
    use skylut::render::GpuTables;
    let Some(context) = common::gpu_context() else {
        return;
    };
    let earth = skylut::atmosphere::earth();
    let mars = skylut::atmosphere::mars();
    let settings = common::small_bake_settings();
    let r_slices = settings.scattering_size[3];
    let encoder = || {
        context
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None })
    };

    let mut baker = Baker::new(&context).unwrap();
    assert!(matches!(
        GpuTables::from_baker(&baker),
        Err(GpuError::NotBaked)
    ));
    assert!(baker.step(&context).unwrap().is_none());
    assert!(baker
        .record_step(&context, &mut encoder(), None)
        .unwrap()
        .is_none());
    assert!(Sky::new(&context).unwrap().bind_groups().is_none());

    // Recorded by hand, one encoder a step; the order-finishing step's measure forgotten once.
    baker.prepare(&context, &earth, &settings).unwrap();
    let mut refused = 0;
    loop {
        let mut commands = encoder();
        let Some((step, _)) = baker.record_step(&context, &mut commands, None).unwrap() else {
            break;
        };
        if step.finished_order(r_slices).is_some() {
            match baker.record_step(&context, &mut encoder(), None) {
                Err(GpuError::StepNotFinished(named)) => {
                    assert_eq!(named, step.to_string());
                    refused += 1;
                }
                other => panic!("a step recorded before {step}'s measure: {other:?}"),
            }
        }
        context.queue.submit([commands.finish()]);
        baker.finish_step(&context, step).unwrap();
    }
    assert_eq!(
        refused,
        settings.scattering_orders as usize - 1,
        "one refusal an order from order 2"
    );
    let by_hand = LutData::read_back(&context, &baker, &earth).unwrap();
    let mut clean = Baker::new(&context).unwrap();
    clean.bake(&context, &earth, &settings).unwrap();
    let baked = LutData::read_back(&context, &clean, &earth).unwrap();
    assert!(
        by_hand == baked,
        "the steps recorded by hand differ from Baker::bake's tables"
    );

    // A new atmosphere prepared while a step of the old bake waits in its encoder.
    let mut stale = encoder();
    let mut baker = Baker::new(&context).unwrap();
    baker.prepare(&context, &earth, &settings).unwrap();
    baker
        .record_step(&context, &mut stale, None)
        .unwrap()
        .unwrap();
    baker.prepare(&context, &mars, &settings).unwrap();
    context.queue.submit([stale.finish()]);
    while baker.step(&context).unwrap().is_some() {}
    let replaced = LutData::read_back(&context, &baker, &mars).unwrap();
    clean.bake(&context, &mars, &settings).unwrap();
    let mars_baked = LutData::read_back(&context, &clean, &mars).unwrap();
    assert!(
        replaced == mars_baked,
        "a stale step's encoder changed the new bake's tables"
    );
}
