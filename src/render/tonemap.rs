//! Tone mapping on the CPU: the twin of `shaders/tonemap.wgsl` (without dither and marker), for
//! tests and for anyone mapping the linear EXR output the same way.

use crate::scene::Tonemap;

fn hable_partial(x: f32) -> f32 {
    let (a, b, c, d, e, f) = (0.15, 0.50, 0.10, 0.20, 0.02, 0.30);
    ((x * (a * x + c * b) + d * e) / (x * (a * x + b) + d * f)) - e / f
}

/// Hable 2010's filmic curve with exposure bias 2 and white point 11.2.
pub fn hable(x: f32) -> f32 {
    hable_partial(2.0 * x) / hable_partial(11.2)
}

/// Narkowicz 2015's ACES fit.
pub fn aces(x: f32) -> f32 {
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// The sRGB transfer function (IEC 61966-2-1) of a linear value, clamped to [0, 1].
pub fn srgb_encode(linear: f32) -> f32 {
    let c = linear.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Exposure, curve and sRGB of one channel of radiance, in code values 0–255 (not rounded).
pub fn tone_map(radiance: f32, exposure: f32, curve: Tonemap) -> f32 {
    let exposed = (radiance * exposure).max(0.0);
    let mapped = match curve {
        Tonemap::Hable => hable(exposed),
        Tonemap::Aces => aces(exposed),
        Tonemap::Linear => exposed.clamp(0.0, 1.0),
    };
    srgb_encode(mapped) * 255.0
}
