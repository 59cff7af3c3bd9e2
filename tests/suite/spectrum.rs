//! Colour: the CIE tables and conversions against published figures.

use skylut::spectrum::*;

#[test]
fn cmf_table_is_complete_and_peaks_where_published() {
    let table = cie_1931_cmf();
    assert_eq!(table.len(), 471, "360..=830 nm at 1 nm");
    // ȳ is the photopic luminosity function V(λ): 1 at 555 nm.
    assert!((table[555 - 360].y - 1.0).abs() < 1e-9);
    // Sum of ȳ at 1 nm over 360–830 nm: 106.857 (CIE 1931 2°, 1 nm table).
    let sum_y: f64 = table.iter().map(|cmf| cmf.y).sum();
    assert!((sum_y - 106.857).abs() < 2e-3, "{sum_y}");
}

#[test]
fn luminous_efficacy_and_a_flat_spectrum_convert_as_published() {
    // Monochromatic 555 nm radiance of 1 W m⁻² sr⁻¹ nm⁻¹, sampled densely: Y = K_m ∫ δ ȳ ≈ 683.
    let wavelengths: Vec<f64> = (360..=830).map(|nm| nm as f64).collect();
    let spike: Vec<f64> = wavelengths
        .iter()
        .map(|&nm| if nm == 555.0 { 1.0 } else { 0.0 })
        .collect();
    assert!((luminance(&wavelengths, &spike) - MAX_LUMINOUS_EFFICACY_LM_PER_W).abs() < 1e-9);
    // A flat spectrum of 1 W m⁻² sr⁻¹ nm⁻¹ (from three samples, held constant): Y = 683 × 106.857.
    let xyz = spectral_radiance_to_xyz(&[440.0, 550.0, 680.0], &[1.0, 1.0, 1.0]);
    assert!((xyz.y - 683.0 * 106.857).abs() < 683.0 * 2e-3, "{}", xyz.y);
    // The equal-energy illuminant E sits at (1/3, 1/3).
    let (x, y) = chromaticity(xyz);
    assert!(
        (x - 1.0 / 3.0).abs() < 1e-3 && (y - 1.0 / 3.0).abs() < 1e-3,
        "({x}, {y})"
    );
}

#[test]
fn srgb_matrix_maps_d65_white_to_equal_channels() {
    // D65 white point XYZ (Y = 1): (0.95047, 1, 1.08883), IEC 61966-2-1.
    let rgb = xyz_to_linear_srgb(glam::DVec3::new(0.95047, 1.0, 1.08883));
    for channel in rgb.to_array() {
        assert!((channel - 1.0).abs() < 1e-3, "{rgb:?}");
    }
}

#[test]
fn interpolation_is_linear_between_samples_and_constant_beyond() {
    let wavelengths = [680.0, 550.0, 440.0];
    let values = [3.0, 2.0, 1.0];
    assert_eq!(interpolate_samples(&wavelengths, &values, 400.0), 1.0);
    assert_eq!(interpolate_samples(&wavelengths, &values, 700.0), 3.0);
    assert!((interpolate_samples(&wavelengths, &values, 495.0) - 1.5).abs() < 1e-12);
}
