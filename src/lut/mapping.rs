//! The mappings between (r, μ, μs, ν) and table coordinates, the CPU twin of
//! `shaders/common/lut_layout.wgsl` (Bruneton 2017's parameterisation), in f64. Lengths in
//! kilometres, as on the GPU. Tested on their own: round trips, monotonicity, continuity at the
//! ground/sky split of μ.

/// The geometry and sizes a mapping needs.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mapping {
    /// Radius of the ground, km.
    pub bottom_radius_km: f64,
    /// Radius of the top of the atmosphere, km.
    pub top_radius_km: f64,
    /// (μ, r).
    pub transmittance_size: [u32; 2],
    /// (μs, r).
    pub irradiance_size: [u32; 2],
    /// (ν, μs, μ, r).
    pub scattering_size: [u32; 4],
    /// Cosine of the largest sun zenith angle the scattering table covers.
    pub mu_s_min: f64,
    /// Strength s of the logarithmic warp of the scattering table's μ rows
    /// ([`Mapping::mu_row_unit`]); 0, Bruneton's rows. Sets written before the warp existed
    /// read as 0.
    #[serde(default)]
    pub mu_warp: f64,
}

fn safe_sqrt(a: f64) -> f64 {
    a.max(0.0).sqrt()
}

fn ratio_or(a: f64, b: f64, fallback: f64) -> f64 {
    if b > 0.0 {
        a / b
    } else {
        fallback
    }
}

/// Texel-centre mapping of x in [0, 1] to a coordinate of a table of n texels.
pub fn texcoord_from_unit(x: f64, n: u32) -> f64 {
    0.5 / n as f64 + x * (1.0 - 1.0 / n as f64)
}

/// Inverse of [`texcoord_from_unit`].
pub fn unit_from_texcoord(u: f64, n: u32) -> f64 {
    (u - 0.5 / n as f64) / (1.0 - 1.0 / n as f64)
}

/// (r, μ, μs, ν) of a point of the scattering table, with the ground flag of its μ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScatteringCoordinates {
    /// Radius, km.
    pub r: f64,
    /// View zenith cosine.
    pub mu: f64,
    /// Sun zenith cosine.
    pub mu_s: f64,
    /// Cosine between view and sun.
    pub nu: f64,
    /// The view ray meets the ground (the lower half of the μ rows).
    pub intersects_ground: bool,
}

impl Mapping {
    /// r clamped into the atmosphere's shell.
    pub fn clamp_radius(&self, r: f64) -> f64 {
        r.clamp(self.bottom_radius_km, self.top_radius_km)
    }

    /// Distance from radius r along zenith cosine μ to the top of the atmosphere, km.
    pub fn distance_to_top(&self, r: f64, mu: f64) -> f64 {
        (-r * mu + safe_sqrt(r * r * (mu * mu - 1.0) + self.top_radius_km * self.top_radius_km))
            .max(0.0)
    }

    /// Distance from radius r along zenith cosine μ to the ground (0 where the ray misses it), km.
    pub fn distance_to_bottom(&self, r: f64, mu: f64) -> f64 {
        (-r * mu
            - safe_sqrt(r * r * (mu * mu - 1.0) + self.bottom_radius_km * self.bottom_radius_km))
        .max(0.0)
    }

    /// Whether the ray from radius r along zenith cosine μ meets the ground.
    pub fn ray_intersects_ground(&self, r: f64, mu: f64) -> bool {
        mu < 0.0 && r * r * (mu * mu - 1.0) + self.bottom_radius_km * self.bottom_radius_km >= 0.0
    }

    /// The distance to the ground where the ray meets it, else to the top, km.
    pub fn distance_to_nearest_boundary(&self, r: f64, mu: f64, intersects_ground: bool) -> f64 {
        if intersects_ground {
            self.distance_to_bottom(r, mu)
        } else {
            self.distance_to_top(r, mu)
        }
    }

    /// Radius (km) at the centre of r slice `slice` of the scattering table: the slices lie
    /// evenly in ρ = √(r² − r_bottom²), slice k at ρ = k·H / (n − 1) (Bruneton 2017).
    pub fn scattering_slice_radius(&self, slice: u32) -> f64 {
        let slices = self.scattering_size[3];
        let w = texcoord_from_unit(slice as f64 / (slices.max(2) - 1) as f64, slices);
        self.scattering_r_mu_mu_s_nu([0.0, 0.5, 0.75, w]).r
    }

    /// H: distance to the top for a horizontal ray on the ground.
    pub fn horizon_length(&self) -> f64 {
        safe_sqrt(
            self.top_radius_km * self.top_radius_km - self.bottom_radius_km * self.bottom_radius_km,
        )
    }

    /// Transmittance table coordinates of (r, μ) (Bruneton 2017,
    /// GetTransmittanceTextureUvFromRMu).
    pub fn transmittance_uv(&self, r: f64, mu: f64) -> [f64; 2] {
        let big_h = self.horizon_length();
        let rho = safe_sqrt(r * r - self.bottom_radius_km * self.bottom_radius_km);
        let d = self.distance_to_top(r, mu);
        let d_min = self.top_radius_km - r;
        let d_max = rho + big_h;
        let x_mu = ratio_or(d - d_min, d_max - d_min, 0.0).clamp(0.0, 1.0);
        let x_r = ratio_or(rho, big_h, 0.0).clamp(0.0, 1.0);
        [
            texcoord_from_unit(x_mu, self.transmittance_size[0]),
            texcoord_from_unit(x_r, self.transmittance_size[1]),
        ]
    }

    /// Inverse of [`Mapping::transmittance_uv`]: (r km, μ).
    pub fn transmittance_r_mu(&self, uv: [f64; 2]) -> (f64, f64) {
        let x_mu = unit_from_texcoord(uv[0], self.transmittance_size[0]);
        let x_r = unit_from_texcoord(uv[1], self.transmittance_size[1]);
        let big_h = self.horizon_length();
        let rho = big_h * x_r;
        let r = (rho * rho + self.bottom_radius_km * self.bottom_radius_km).sqrt();
        let d_min = self.top_radius_km - r;
        let d_max = rho + big_h;
        let d = d_min + x_mu * (d_max - d_min);
        let mu = if d <= 0.0 {
            1.0
        } else {
            ((big_h * big_h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
        };
        (r, mu)
    }

    /// Ground-irradiance table coordinates of (r, μs): both linear.
    pub fn irradiance_uv(&self, r: f64, mu_s: f64) -> [f64; 2] {
        let x_r = ((r - self.bottom_radius_km) / (self.top_radius_km - self.bottom_radius_km))
            .clamp(0.0, 1.0);
        let x_mu_s = (mu_s * 0.5 + 0.5).clamp(0.0, 1.0);
        [
            texcoord_from_unit(x_mu_s, self.irradiance_size[0]),
            texcoord_from_unit(x_r, self.irradiance_size[1]),
        ]
    }

    /// Inverse of [`Mapping::irradiance_uv`]: (r km, μs).
    pub fn irradiance_r_mu_s(&self, uv: [f64; 2]) -> (f64, f64) {
        let x_mu_s = unit_from_texcoord(uv[0], self.irradiance_size[0]);
        let x_r = unit_from_texcoord(uv[1], self.irradiance_size[1]);
        (
            self.bottom_radius_km + x_r * (self.top_radius_km - self.bottom_radius_km),
            (2.0 * x_mu_s - 1.0).clamp(-1.0, 1.0),
        )
    }

    /// c of [`Mapping::mu_row_unit`]: the shell's thickness over the warp's strength, km.
    fn mu_warp_offset(&self) -> f64 {
        ((self.top_radius_km - self.bottom_radius_km) / self.mu_warp).max(1e-6)
    }

    /// Unit row coordinate x ∈ [0, 1] of a scattering-table μ row from the distance d ∈
    /// [d_min, d_max] to the boundary the ray meets: linear in d (Bruneton 2017) without a warp,
    /// linear in ln(d + c) with c = thickness / `mu_warp` otherwise, which keeps μ ∈ [0.5, 1]
    /// apart on shells much thinner than their planet. The twin of `mu_row_unit` in
    /// shaders/common/lut_layout.wgsl.
    pub fn mu_row_unit(&self, d: f64, d_min: f64, d_max: f64) -> f64 {
        if self.mu_warp <= 0.0 {
            return ratio_or(d - d_min, d_max - d_min, 0.0).clamp(0.0, 1.0);
        }
        let offset = self.mu_warp_offset();
        let span = ((d_max + offset) / (d_min + offset)).ln();
        ratio_or(((d.max(d_min) + offset) / (d_min + offset)).ln(), span, 0.0).clamp(0.0, 1.0)
    }

    /// Inverse of [`Mapping::mu_row_unit`].
    pub fn mu_row_distance(&self, x: f64, d_min: f64, d_max: f64) -> f64 {
        if self.mu_warp <= 0.0 {
            return d_min + (d_max - d_min) * x;
        }
        let offset = self.mu_warp_offset();
        ((d_min + offset) * ((d_max + offset) / (d_min + offset)).powf(x) - offset)
            .clamp(d_min, d_max.max(d_min))
    }

    /// u_ν of the scattering tables' ν column `nu_index`: i / (Nν − 1), 0 for a single column
    /// (the bake's texel, `scattering_texel_coordinates` in shaders/common/lut_layout.wgsl; the
    /// lookups lerp between two columns at u_ν (Nν − 1)).
    pub fn nu_unit_of_column(&self, nu_index: u32) -> f64 {
        ratio_or(nu_index as f64, self.scattering_size[0] as f64 - 1.0, 0.0)
    }

    /// (u_ν, u_μs, u_μ, u_r) of (r, μ, μs, ν).
    pub fn scattering_uvwz(
        &self,
        r: f64,
        mu: f64,
        mu_s: f64,
        nu: f64,
        intersects_ground: bool,
    ) -> [f64; 4] {
        let (bottom, top) = (self.bottom_radius_km, self.top_radius_km);
        let big_h = self.horizon_length();
        let rho = safe_sqrt(r * r - bottom * bottom);
        let u_r = texcoord_from_unit(
            ratio_or(rho, big_h, 0.0).clamp(0.0, 1.0),
            self.scattering_size[3],
        );
        let r_mu = r * mu;
        let discriminant = r_mu * r_mu - r * r + bottom * bottom;
        let half_mu = self.scattering_size[2] / 2;
        let u_mu = if intersects_ground {
            let d = -r_mu - safe_sqrt(discriminant);
            let (d_min, d_max) = (r - bottom, rho);
            0.5 - 0.5 * texcoord_from_unit(self.mu_row_unit(d, d_min, d_max), half_mu)
        } else {
            let d = -r_mu + safe_sqrt(discriminant + big_h * big_h);
            let (d_min, d_max) = (top - r, rho + big_h);
            0.5 + 0.5 * texcoord_from_unit(self.mu_row_unit(d, d_min, d_max), half_mu)
        };
        let d = self.distance_to_top(bottom, mu_s);
        let (d_min, d_max) = (top - bottom, big_h);
        let a = ratio_or(d - d_min, d_max - d_min, 0.0);
        let big_d = self.distance_to_top(bottom, self.mu_s_min);
        let big_a = ratio_or(big_d - d_min, d_max - d_min, 1.0);
        let u_mu_s = texcoord_from_unit(
            ratio_or((1.0 - a / big_a).max(0.0), 1.0 + a, 0.0).clamp(0.0, 1.0),
            self.scattering_size[1],
        );
        let u_nu = ((nu + 1.0) / 2.0).clamp(0.0, 1.0);
        [u_nu, u_mu_s, u_mu, u_r]
    }

    /// Inverse of [`Mapping::scattering_uvwz`].
    pub fn scattering_r_mu_mu_s_nu(&self, uvwz: [f64; 4]) -> ScatteringCoordinates {
        let (bottom, top) = (self.bottom_radius_km, self.top_radius_km);
        let big_h = self.horizon_length();
        let rho = big_h * unit_from_texcoord(uvwz[3], self.scattering_size[3]);
        let r = (rho * rho + bottom * bottom).sqrt();
        let half_mu = self.scattering_size[2] / 2;
        let (mu, intersects_ground) = if uvwz[2] < 0.5 {
            let (d_min, d_max) = (r - bottom, rho);
            let d = self.mu_row_distance(
                unit_from_texcoord(1.0 - 2.0 * uvwz[2], half_mu),
                d_min,
                d_max,
            );
            (
                if d <= 0.0 {
                    -1.0
                } else {
                    (-(rho * rho + d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
                },
                true,
            )
        } else {
            let (d_min, d_max) = (top - r, rho + big_h);
            let d = self.mu_row_distance(
                unit_from_texcoord(2.0 * uvwz[2] - 1.0, half_mu),
                d_min,
                d_max,
            );
            (
                if d <= 0.0 {
                    1.0
                } else {
                    ((big_h * big_h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
                },
                false,
            )
        };
        let x_mu_s = unit_from_texcoord(uvwz[1], self.scattering_size[1]);
        let (d_min, d_max) = (top - bottom, big_h);
        let big_d = self.distance_to_top(bottom, self.mu_s_min);
        let big_a = ratio_or(big_d - d_min, d_max - d_min, 1.0);
        let a = (big_a - x_mu_s * big_a) / (1.0 + x_mu_s * big_a);
        let d = d_min + a.min(big_a) * (d_max - d_min);
        let mu_s = if d <= 0.0 {
            1.0
        } else {
            ((big_h * big_h - d * d) / (2.0 * bottom * d)).clamp(-1.0, 1.0)
        };
        ScatteringCoordinates {
            r,
            mu,
            mu_s,
            nu: (uvwz[0] * 2.0 - 1.0).clamp(-1.0, 1.0),
            intersects_ground,
        }
    }
}
