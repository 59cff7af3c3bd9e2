//! skylut: a precomputed-LUT atmosphere engine on wgpu.
//!
//! Data flows one way through the rooms below (see docs/design.md):
//! scene file → [`scene`] → plan → bake → tables → render, and [`reference`] judges the tables.
//! The physics ([`atmosphere`], [`spectrum`]) knows no device; the reference never reads the
//! tables it judges; the engine knows no window and no command line.

pub mod atmosphere;
pub mod bake;
pub mod bench;
pub mod cli;
pub mod error;
pub mod files;
pub mod fuzzing;
pub mod gpu;
pub mod lut;
pub mod plan;
pub mod reference;
pub mod render;
pub mod scene;
pub mod spectrum;
pub mod terrain;
pub mod viewer;

/// The skylut version written into every exported file.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
