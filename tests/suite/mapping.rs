//! The table mappings on their own (the CPU twin of shaders/common/lut_layout.wgsl): round trips,
//! monotonicity, and continuity where μ splits into rays that hit the ground and rays that do not.

use skylut::lut::mapping::{texcoord_from_unit, unit_from_texcoord, Mapping};

fn earth_mapping() -> Mapping {
    Mapping {
        bottom_radius_km: 6360.0,
        top_radius_km: 6420.0,
        transmittance_size: [256, 64],
        irradiance_size: [64, 16],
        scattering_size: [8, 32, 128, 32],
        mu_s_min: f64::to_radians(102.0).cos(),
        mu_warp: 0.0,
    }
}

/// Bruneton's rows and the same with a strong logarithmic μ warp: the properties below hold
/// for both.
fn earth_mappings() -> [Mapping; 2] {
    [
        earth_mapping(),
        Mapping {
            mu_warp: 20.0,
            ..earth_mapping()
        },
    ]
}

/// A 10 km shell on a 10⁴ km planet, the tests' stand-in for a plane-parallel slab.
fn thin_shell_mapping(mu_warp: f64) -> Mapping {
    Mapping {
        bottom_radius_km: 1.0e4,
        top_radius_km: 1.0e4 + 10.0,
        scattering_size: [16, 16, 64, 16],
        mu_warp,
        ..earth_mapping()
    }
}

#[test]
fn texel_centre_mapping_round_trips_and_hits_the_centres() {
    for n in [2u32, 8, 32, 256] {
        assert!((texcoord_from_unit(0.0, n) - 0.5 / n as f64).abs() < 1e-15);
        assert!((texcoord_from_unit(1.0, n) - (1.0 - 0.5 / n as f64)).abs() < 1e-15);
        for step in 0..=20 {
            let x = step as f64 / 20.0;
            assert!((unit_from_texcoord(texcoord_from_unit(x, n), n) - x).abs() < 1e-12);
        }
    }
}

#[test]
fn transmittance_mapping_round_trips_and_is_monotone() {
    let mapping = earth_mapping();
    let mut previous_u = -1.0;
    for step in 0..=200 {
        let mu = -1.0 + 2.0 * step as f64 / 200.0;
        for r in [6360.0, 6360.001, 6365.0, 6400.0, 6419.999, 6420.0] {
            // The table covers the rays that do not meet the ground; a ray that does is looked
            // up reversed (upward) by the transmittance ratios.
            if mapping.ray_intersects_ground(r, mu) {
                continue;
            }
            let uv = mapping.transmittance_uv(r, mu);
            let (r_back, mu_back) = mapping.transmittance_r_mu(uv);
            assert!((r_back - r).abs() < 1e-6, "r {r} μ {mu}: {r_back}");
            // μ is recoverable wherever the distance to the top changes with it.
            if r < 6419.0 {
                assert!((mu_back - mu).abs() < 1e-6, "r {r} μ {mu}: {mu_back}");
            }
        }
        // At fixed r, over the rays the table covers, u decreases as μ rises (shorter distance
        // to the top).
        if !mapping.ray_intersects_ground(6370.0, mu) {
            let u = mapping.transmittance_uv(6370.0, mu)[0];
            if previous_u >= 0.0 {
                assert!(u < previous_u, "μ {mu}: {u} ≥ {previous_u}");
            }
            previous_u = u;
        }
    }
}

#[test]
fn scattering_mapping_round_trips_on_both_halves() {
    for mapping in earth_mappings() {
        for r in [6360.0, 6361.0, 6380.0, 6410.0, 6420.0] {
            for step in 0..=100 {
                let mu = -1.0 + 2.0 * step as f64 / 100.0;
                let ground = mapping.ray_intersects_ground(r, mu);
                for mu_s in [-0.2, -0.1, 0.0, 0.3, 0.9, 1.0] {
                    for nu in [-1.0, 0.0, 0.5] {
                        let uvwz = mapping.scattering_uvwz(r, mu, mu_s, nu, ground);
                        assert!(
                            uvwz.iter().all(|value| (0.0..=1.0).contains(value)),
                            "{uvwz:?}"
                        );
                        assert_eq!(
                            uvwz[2] < 0.5,
                            ground,
                            "r {r} μ {mu}: the half must say whether the ray hits the ground"
                        );
                        let back = mapping.scattering_r_mu_mu_s_nu(uvwz);
                        assert!((back.r - r).abs() < 1e-6, "r {r}: {}", back.r);
                        assert_eq!(back.intersects_ground, ground);
                        if (mu.abs() < 0.999) && r < 6419.0 && r > 6360.0 {
                            assert!((back.mu - mu).abs() < 1e-5, "r {r} μ {mu}: {}", back.mu);
                        }
                        assert!(
                            (back.mu_s - mu_s).abs() < 1e-6 || mu_s < mapping.mu_s_min,
                            "μs {mu_s}: {}",
                            back.mu_s
                        );
                        assert!((back.nu - nu).abs() < 1e-12);
                    }
                }
            }
        }
    }
}

/// On a thin shell Bruneton's rows crowd the upper sky: from the ground, μ ∈ [0.5, 1] spans
/// under 3 % of the sky half's rows. A warp of 10 spreads it over a sixth of them or more, keeps
/// the rows monotone in μ, round-trips, and leaves the horizon at the edge.
#[test]
fn the_mu_warp_spreads_a_thin_shells_upper_sky_over_many_rows() {
    let share = |mapping: &Mapping| {
        let bottom = mapping.bottom_radius_km;
        let row = |mu: f64| 2.0 * mapping.scattering_uvwz(bottom, mu, 1.0, mu, false)[2] - 1.0;
        (row(0.5) - row(1.0)).abs()
    };
    let (plain, warped) = (thin_shell_mapping(0.0), thin_shell_mapping(10.0));
    assert!(share(&plain) < 0.03, "{}", share(&plain));
    assert!(share(&warped) > 0.15, "{}", share(&warped));
    for r in [1.0e4, 1.0e4 + 0.5, 1.0e4 + 5.0, 1.0e4 + 9.99] {
        let mut previous = 0.0;
        for step in 0..=200 {
            let mu = 1.0 - 2.0 * step as f64 / 200.0;
            let ground = warped.ray_intersects_ground(r, mu);
            let uvwz = warped.scattering_uvwz(r, mu, 1.0, mu, ground);
            let back = warped.scattering_r_mu_mu_s_nu(uvwz);
            assert_eq!(back.intersects_ground, ground);
            assert!(
                (back.mu - mu).abs() < 1e-6 || r > 1.0e4 + 9.9 || (ground && r == 1.0e4),
                "r {r} μ {mu}: {}",
                back.mu
            );
            // Within the sky half, u rises as μ falls toward the horizon.
            if !ground {
                assert!(
                    uvwz[2] >= previous,
                    "r {r} μ {mu}: {} < {previous}",
                    uvwz[2]
                );
                previous = uvwz[2];
            }
        }
    }
    let horizon = warped.scattering_uvwz(
        1.0e4 + 1.0,
        -(1.0 - (1.0e4_f64 / (1.0e4 + 1.0)).powi(2)).sqrt() + 1e-9,
        1.0,
        0.0,
        false,
    )[2];
    assert!(
        (horizon - (1.0 - 0.5 / 64.0)).abs() < 1e-3,
        "the horizon stays at the last row: {horizon}"
    );
}

#[test]
fn mu_s_mapping_is_monotone_and_clamps_below_its_minimum() {
    let mapping = earth_mapping();
    let mut previous = -1.0;
    for step in 0..=400 {
        let mu_s = mapping.mu_s_min + (1.0 - mapping.mu_s_min) * step as f64 / 400.0;
        let u = mapping.scattering_uvwz(6370.0, 0.5, mu_s, 0.0, false)[1];
        assert!(u > previous, "μs {mu_s}");
        previous = u;
    }
    let at_minimum = mapping.scattering_uvwz(6370.0, 0.5, mapping.mu_s_min, 0.0, false)[1];
    let below = mapping.scattering_uvwz(6370.0, 0.5, -0.9, 0.0, false)[1];
    assert!((below - at_minimum).abs() < 1e-12);
    assert!(
        (at_minimum - 0.5 / 32.0).abs() < 1e-9,
        "the minimum maps to the first texel centre"
    );
}

/// Bruneton's split puts the horizon at the two edges of the μ axis (u → 0 from below, u → 1
/// from above) and the nadir and zenith on either side of u = 0.5, so no lookup interpolates
/// across the horizon: rays approaching it from either side must converge to their edge's texel
/// centre, monotonically, down to 1e-7 of it.
#[test]
fn mu_is_continuous_at_the_horizon_from_both_sides() {
    for mapping in earth_mappings() {
        let first_centre = 0.5 / 128.0;
        let last_centre = 1.0 - 0.5 / 128.0;
        for r in [6360.5, 6370.0, 6400.0] {
            let horizon = -(1.0 - (mapping.bottom_radius_km / r).powi(2)).sqrt();
            let (mut previous_below, mut previous_above) = (1.0, 0.0);
            for offset in [1e-1, 1e-2, 1e-3, 1e-5, 1e-7] {
                let below = mapping.scattering_uvwz(r, horizon - offset, 0.5, 0.0, true)[2];
                let above = mapping.scattering_uvwz(r, horizon + offset, 0.5, 0.0, false)[2];
                assert!(
                    below < 0.5 && below >= first_centre - 1e-12 && below <= previous_below,
                    "r {r} below by {offset}: {below}"
                );
                assert!(
                    above > 0.5 && above <= last_centre + 1e-12 && above >= previous_above,
                    "r {r} above by {offset}: {above}"
                );
                previous_below = below;
                previous_above = above;
            }
            assert!(
                (previous_below - first_centre).abs() < 2e-3,
                "r {r}: {previous_below}"
            );
            assert!(
                (previous_above - last_centre).abs() < 2e-3,
                "r {r}: {previous_above}"
            );
            // Straight down and straight up sit on either side of u = 0.5.
            let nadir = mapping.scattering_uvwz(r, -1.0, 0.5, 0.0, true)[2];
            let zenith = mapping.scattering_uvwz(r, 1.0, 0.5, 0.0, false)[2];
            assert!(
                (nadir - (0.5 - first_centre)).abs() < 1e-9
                    && (zenith - (0.5 + first_centre)).abs() < 1e-9,
                "{nadir} {zenith}"
            );
        }
    }
}

#[test]
fn irradiance_mapping_round_trips() {
    let mapping = earth_mapping();
    for r in [6360.0, 6390.0, 6420.0] {
        for step in 0..=20 {
            let mu_s = -1.0 + step as f64 / 10.0;
            let (r_back, mu_s_back) = mapping.irradiance_r_mu_s(mapping.irradiance_uv(r, mu_s));
            assert!((r_back - r).abs() < 1e-9 && (mu_s_back - mu_s).abs() < 1e-12);
        }
    }
}
