// The tone-mapping pass: exposure, a curve (Hable's filmic, Narkowicz's ACES fit, or a plain
// clamp), the sRGB transfer function, triangular dither of ±1 code value against banding, and
// the marker sun (the seed's dummy sun: a ring where the sun is, visible or not). Writes RGBA8
// packed in a u32 per pixel (R in the low byte). The CPU twin is src/render/tonemap.rs.
// #import common/frame.wgsl
// #import common/hash.wgsl

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> hdr: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> ldr: array<u32>;

// Hable 2010 ("Uncharted 2" filmic curve), with his constants.
fn hable_partial(x: vec3<f32>) -> vec3<f32> {
    let a = 0.15;
    let b = 0.50;
    let c = 0.10;
    let d = 0.20;
    let e = 0.02;
    let f = 0.30;
    return ((x * (a * x + vec3<f32>(c * b)) + vec3<f32>(d * e)) / (x * (a * x + vec3<f32>(b)) + vec3<f32>(d * f))) - vec3<f32>(e / f);
}

fn hable(x: vec3<f32>) -> vec3<f32> {
    let white = 11.2;
    return hable_partial(2.0 * x) / hable_partial(vec3<f32>(white));
}

// Narkowicz 2015's fit of the ACES reference rendering transform.
fn aces(x: vec3<f32>) -> vec3<f32> {
    return clamp((x * (2.51 * x + vec3<f32>(0.03))) / (x * (2.43 * x + vec3<f32>(0.59)) + vec3<f32>(0.14)), vec3<f32>(0.0), vec3<f32>(1.0));
}

// The sRGB transfer function (IEC 61966-2-1).
fn srgb_encode(linear: vec3<f32>) -> vec3<f32> {
    let c = clamp(linear, vec3<f32>(0.0), vec3<f32>(1.0));
    return select(1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - vec3<f32>(0.055), 12.92 * c, c <= vec3<f32>(0.0031308));
}

fn tone_map(radiance: vec3<f32>) -> vec3<f32> {
    let exposed = max(radiance * frame.exposure, vec3<f32>(0.0));
    switch frame.tonemap {
        case 0u: { return hable(exposed); }
        case 1u: { return aces(exposed); }
        default: { return clamp(exposed, vec3<f32>(0.0), vec3<f32>(1.0)); }
    }
}


// Triangular noise in (−1, 1) code values: the sum of two uniform variables.
fn dither_noise(pixel: vec2<u32>) -> f32 {
    let first = hash_u32(pixel.x + 0x10000u * pixel.y + 0x3c6ef372u * frame.frame_index);
    let second = hash_u32(first ^ 0x9e3779b9u);
    return (f32(first >> 8u) + f32(second >> 8u)) / 16777216.0 - 1.0;
}

@compute @workgroup_size(8, 8, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if (id.x >= frame.size.x || id.y >= frame.size.y) {
        return;
    }
    let index = id.x + frame.size.x * id.y;
    var encoded = srgb_encode(tone_map(hdr[index].xyz)) * 255.0;
    if (frame_has(frame, FLAG_DITHER)) {
        encoded += vec3<f32>(dither_noise(id.xy));
    }
    if (frame_has(frame, FLAG_SUN_MARKER)) {
        // A ring of 2.5–3.5 times the sun's radius (at least 4 pixels wide) around the sun.
        let pixel_angle = 2.0 * frame.tan_half_fov / f32(frame.size.y);
        let angle = acos(clamp(dot(pixel_direction(frame, id.xy), frame.sun_direction), -1.0, 1.0));
        let inner = max(2.5 * frame.sun_angular_radius, 6.0 * pixel_angle);
        if (angle > inner && angle < inner + max(frame.sun_angular_radius, 2.0 * pixel_angle)) {
            encoded = vec3<f32>(255.0, 214.0, 0.0);
        }
    }
    let bytes = vec3<u32>(clamp(round(encoded), vec3<f32>(0.0), vec3<f32>(255.0)));
    ldr[index] = bytes.x | (bytes.y << 8u) | (bytes.z << 16u) | (255u << 24u);
}
