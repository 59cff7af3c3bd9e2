//! Wavelengths and colour: from per-wavelength radiance to CIE XYZ, luminance and linear sRGB.
//!
//! A bake computes spectral radiance at a few wavelengths (3 for RGB, N for spectral). Colour is
//! found as Bruneton 2017 does it for the spectral case: the samples are interpolated linearly in
//! wavelength (held constant beyond the first and last), multiplied by the CIE 1931 2°
//! colour-matching functions and integrated over 360–830 nm in 1 nm steps, times the maximum
//! luminous efficacy `K_m = 683 lm W⁻¹`. With radiance in W m⁻² sr⁻¹ nm⁻¹, `Y` is a luminance in
//! cd m⁻².

use glam::DVec3;
use std::sync::OnceLock;

/// Maximum luminous efficacy of radiation, lumens per watt (CIE; exactly 683 lm/W at 540 THz).
pub const MAX_LUMINOUS_EFFICACY_LM_PER_W: f64 = 683.0;

/// First and last wavelength of the tabulated colour-matching functions, nanometres.
pub const CMF_FIRST_NM: f64 = 360.0;
/// See [`CMF_FIRST_NM`].
pub const CMF_LAST_NM: f64 = 830.0;

/// The CIE 1931 2° colour-matching functions at 1 nm steps from 360 nm:
/// each entry is (x̄, ȳ, z̄).
pub fn cie_1931_cmf() -> &'static [DVec3] {
    static TABLE: OnceLock<Vec<DVec3>> = OnceLock::new();
    TABLE.get_or_init(|| {
        include_str!("data/cie1931_2deg_cmf_1nm.csv")
            .lines()
            .skip(1)
            .filter(|line| !line.trim().is_empty())
            .map(|line| {
                let fields: Vec<f64> = line
                    .split(',')
                    .map(|field| {
                        field
                            .trim()
                            .parse()
                            .expect("the CMF table is checked by a test")
                    })
                    .collect();
                DVec3::new(fields[1], fields[2], fields[3])
            })
            .collect()
    })
}

/// Linear interpolation of (wavelength, value) samples at `wavelength_nm`, constant beyond the
/// ends. The samples need not be sorted.
pub fn interpolate_samples(wavelengths_nm: &[f64], values: &[f64], wavelength_nm: f64) -> f64 {
    let mut samples: Vec<(f64, f64)> = wavelengths_nm
        .iter()
        .copied()
        .zip(values.iter().copied())
        .collect();
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    interpolate_sorted(&samples, wavelength_nm)
}

fn interpolate_sorted(samples: &[(f64, f64)], wavelength_nm: f64) -> f64 {
    match samples {
        [] => 0.0,
        [(_, only)] => *only,
        _ => {
            if wavelength_nm <= samples[0].0 {
                return samples[0].1;
            }
            for pair in samples.windows(2) {
                let ((l0, v0), (l1, v1)) = (pair[0], pair[1]);
                if wavelength_nm <= l1 {
                    let t = if l1 > l0 {
                        (wavelength_nm - l0) / (l1 - l0)
                    } else {
                        1.0
                    };
                    return v0 + (v1 - v0) * t;
                }
            }
            samples[samples.len() - 1].1
        }
    }
}

/// CIE XYZ of a spectral radiance given by samples (W m⁻² sr⁻¹ nm⁻¹ at `wavelengths_nm`):
/// `X = K_m ∫ L(λ) x̄(λ) dλ`, likewise Y and Z, over 360–830 nm in 1 nm steps (Y in cd m⁻²).
pub fn spectral_radiance_to_xyz(wavelengths_nm: &[f64], radiance: &[f64]) -> DVec3 {
    let mut samples: Vec<(f64, f64)> = wavelengths_nm
        .iter()
        .copied()
        .zip(radiance.iter().copied())
        .collect();
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut xyz = DVec3::ZERO;
    for (index, cmf) in cie_1931_cmf().iter().enumerate() {
        let wavelength_nm = CMF_FIRST_NM + index as f64;
        xyz += *cmf * interpolate_sorted(&samples, wavelength_nm);
    }
    xyz * MAX_LUMINOUS_EFFICACY_LM_PER_W
}

/// Luminance (cd m⁻²) of a spectral radiance given by samples: the Y of
/// [`spectral_radiance_to_xyz`].
pub fn luminance(wavelengths_nm: &[f64], radiance: &[f64]) -> f64 {
    spectral_radiance_to_xyz(wavelengths_nm, radiance).y
}

/// Linear sRGB (Rec. 709 primaries, D65 white) from CIE XYZ, with the matrix of IEC 61966-2-1.
pub fn xyz_to_linear_srgb(xyz: DVec3) -> DVec3 {
    DVec3::new(
        3.2404542 * xyz.x - 1.5371385 * xyz.y - 0.4985314 * xyz.z,
        -0.9692660 * xyz.x + 1.8760108 * xyz.y + 0.0415560 * xyz.z,
        0.0556434 * xyz.x - 0.2040259 * xyz.y + 1.0572252 * xyz.z,
    )
}

/// CIE 1931 chromaticity (x, y) of an XYZ colour; (1/3, 1/3) for black, by convention.
pub fn chromaticity(xyz: DVec3) -> (f64, f64) {
    let sum = xyz.x + xyz.y + xyz.z;
    if sum > 0.0 {
        (xyz.x / sum, xyz.y / sum)
    } else {
        (1.0 / 3.0, 1.0 / 3.0)
    }
}
