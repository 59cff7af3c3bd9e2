//! Every integration test of skylut, in one test binary: one link of wgpu, egui and the engine
//! instead of one per file, and one process whose tests share the machine's cores. Each module
//! is the tests of one part; `tools/test.sh MODULE::` runs one (docs/testing.md). Modules that
//! need the command line, the viewer or the bench say so with `#![cfg(feature = …)]`, so the
//! binary also builds without default features.

// Tests compare parallel per-channel arrays (`for channel in 0..3 { a[channel] vs b[channel] }`,
// as the physics writes them), tabulate cases in tuples, and reject NaN with `!(x <= limit)`.
#![allow(
    clippy::needless_range_loop,
    clippy::type_complexity,
    clippy::neg_cmp_op_on_partial_ord
)]

mod common;

mod aerial_volume;
mod bake;
mod bench;
mod bruneton;
mod cli;
mod clouds;
mod examples;
mod f16_storage;
mod fog;
mod gpu;
mod hard_cases;
mod hard_cases_files;
mod hard_cases_gpu;
mod host;
mod lut_files;
mod mapping;
mod orders;
mod physics;
mod plan;
mod random_scenes;
mod reference_earth;
mod reference_slab;
mod render;
mod scene;
mod shaders;
mod spectral_bake;
mod spectrum;
mod terrain;
mod thick_atmospheres;
mod units;
mod viewer;
mod viewer_panel;
mod wesl;
