//! The one seam between the engine's two length units. The physics, the scene file, the
//! reference and every public value are in SI metres; the GPU's uniforms, tables and shaders are
//! in kilometres, which keeps f32 precise at planetary radii. Every conversion between the two
//! goes through these functions (`tests/suite/units.rs` finds any other).

use glam::DVec3;

/// Metres in a kilometre; private, so that a conversion can only be one of the functions below.
const METRES_PER_KM: f64 = 1000.0;

/// A length in metres, in kilometres.
pub fn km_from_m(metres: f64) -> f64 {
    metres / METRES_PER_KM
}

/// A length in kilometres, in metres.
pub fn m_from_km(kilometres: f64) -> f64 {
    kilometres * METRES_PER_KM
}

/// A position or displacement in metres, in kilometres.
pub fn km_from_m_vector(metres: DVec3) -> DVec3 {
    metres / METRES_PER_KM
}

/// A position or displacement in kilometres, in metres.
pub fn m_from_km_vector(kilometres: DVec3) -> DVec3 {
    kilometres * METRES_PER_KM
}

/// A coefficient per metre (scattering, absorption, an exponential scale, a linear term), per
/// kilometre.
pub fn per_km_from_per_m(per_metre: f64) -> f64 {
    per_metre * METRES_PER_KM
}

/// A size in bytes, in mebibytes (2²⁰ bytes), for messages, plans and reports.
pub fn mebibytes(bytes: u64) -> f64 {
    bytes as f64 / (1024.0 * 1024.0)
}
