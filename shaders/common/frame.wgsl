// One frame's camera, sun, effects and tone mapping, shared by the render and tone-mapping
// passes. Mirrors src/render/frame.rs `FrameGpu`. Positions in kilometres from the planet's
// centre; the terrain's centre lies on the ground straight below the camera, on the +z axis.

// The height fog the shading pass marches (common/fog.wgsl). Mirrors src/fog/mod.rs
// `FogLayerGpu`.
struct FogLayer {
    // Extinction at full density, per km.
    extinction_per_km: f32,
    single_scattering_albedo: f32,
    // Asymmetry of the Cornette–Shanks phase function.
    phase_g: f32,
    march_steps: u32,
    // Altitude up to which the density is full, and the scale height of its fall above, km.
    base_km: f32,
    scale_height_km: f32,
    // Radius of the top of the fog's shell, km.
    top_radius_km: f32,
    // Multiple-scattering octaves: octave i scatters aⁱ of the sun's light through bⁱ of the
    // optical depth toward the sun with the asymmetry cⁱ g (Wrenninge et al. 2013).
    octaves: u32,
    octave_scattering: f32,
    octave_extinction: f32,
    octave_asymmetry: f32,
    _pad: u32,
}

struct Frame {
    camera_km: vec3<f32>,
    // tan of half the vertical field of view.
    tan_half_fov: f32,
    // Camera basis: right, up and forward (the view direction), unit vectors.
    right: vec3<f32>,
    aspect: f32,
    up: vec3<f32>,
    exposure: f32,
    forward: vec3<f32>,
    // Angular radius of the sun, radians.
    sun_angular_radius: f32,
    sun_direction: vec3<f32>,
    flags: u32,
    // Scattering coefficients (per metre) of the constituents of tables A and B, for the
    // Mie-in-alpha extrapolation.
    scattering_a: vec4<f32>,
    scattering_b: vec4<f32>,
    // Albedo of the low, murky material and of the high, light one.
    low_albedo: vec4<f32>,
    high_albedo: vec4<f32>,
    size: vec2<u32>,
    tonemap: u32,
    frame_index: u32,
    // Zeros unless FLAG_FOG.
    fog: FogLayer,
}

const FLAG_SKY: u32 = 1u;
const FLAG_SUN_DISC: u32 = 2u;
const FLAG_LIMB_DARKENING: u32 = 4u;
const FLAG_TERRAIN: u32 = 8u;
const FLAG_AERIAL_PERSPECTIVE: u32 = 16u;
const FLAG_SHADOWS: u32 = 32u;
const FLAG_SUN_MARKER: u32 = 64u;
const FLAG_GRID: u32 = 128u;
const FLAG_DITHER: u32 = 256u;
const FLAG_LIGHT_SHAFTS: u32 = 512u;
const FLAG_CLOUDS: u32 = 1024u;
const FLAG_FOG: u32 = 2048u;
const FLAG_AERIAL_VOLUME: u32 = 4096u;

const TONEMAP_HABLE: u32 = 0u;
const TONEMAP_ACES: u32 = 1u;
const TONEMAP_LINEAR: u32 = 2u;

fn frame_has(frame: Frame, flag: u32) -> bool {
    return (frame.flags & flag) != 0u;
}

// The unit view direction through the centre of pixel (x, y), y down.
fn pixel_direction(frame: Frame, pixel: vec2<u32>) -> vec3<f32> {
    return direction_at(frame, vec2<f32>(pixel) + vec2<f32>(0.5));
}

// The unit view direction through `position` of the image (pixels from its top-left corner:
// a pixel's centre is at its index + ½).
fn direction_at(frame: Frame, position: vec2<f32>) -> vec3<f32> {
    let ndc = position / vec2<f32>(frame.size) * 2.0 - vec2<f32>(1.0);
    let offset_right = ndc.x * frame.tan_half_fov * frame.aspect;
    let offset_up = -ndc.y * frame.tan_half_fov;
    return normalize(frame.forward + frame.right * offset_right + frame.up * offset_up);
}
