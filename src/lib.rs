//! skylut: a precomputed-LUT atmosphere engine on wgpu.
//!
//! Data flows one way through the rooms below (see docs/design.md):
//! scene file → [`scene`] → plan → bake → tables → render, and [`mod@reference`] judges the tables.
//! The physics ([`atmosphere`], [`spectrum`]) knows no device; the reference never reads the
//! tables it judges; the engine knows no window and no command line.

//!
//! # Using it from your own renderer
//!
//! With `default-features = false` the crate is the engine alone (no window, GUI, plots or
//! command line); the `cli`, `viewer` and `bench` features add those users. The engine runs on
//! the caller's [`wgpu::Device`] and [`wgpu::Queue`] (re-exported as [`wgpu`], so the versions
//! cannot disagree):
//!
//! ```no_run
//! use skylut::bake::{BakeSettings, Baker};
//! use skylut::gpu::{AdapterSummary, GpuContext};
//!
//! /// The default Earth's tables baked on the host's own device, as texture views its passes bind.
//! fn bake_on(device: skylut::wgpu::Device, queue: skylut::wgpu::Queue, adapter: &skylut::wgpu::AdapterInfo) -> anyhow::Result<Baker> {
//!     let context = GpuContext::from_device(device, queue, AdapterSummary::from(adapter));
//!     let mut baker = Baker::new(&context)?;
//!     baker.bake(&context, &skylut::atmosphere::earth(), &BakeSettings::default())?;
//!     // Texture views of the published tables, for the caller's bind groups
//!     // (`skylut::gpu::table_entries` and `table_sampler` give their layout and sampler).
//!     let _tables = baker.tables().expect("baked").published();
//!     Ok(baker)
//! }
//! ```
//!
//! `examples/bake_tables.rs` bakes an atmosphere written in code and exports it;
//! `examples/sky_colour.rs` reads that set on the CPU.

// Two clippy lints the physics reads better without: constants keep every digit their source
// publishes (CIE tables, Bruneton's and the slab papers' values), and `!(x > 0.0)` is how a test
// that must also reject NaN is written.
#![allow(clippy::excessive_precision, clippy::neg_cmp_op_on_partial_ord)]
// Every public item of the engine says what it is (docs.rs); the three users at its edge (the
// bench, the command line, the viewer) are documented as programs in docs/ instead.
#![warn(missing_docs)]

pub mod atmosphere;
pub mod bake;
#[cfg(feature = "bench")]
#[allow(missing_docs)]
pub mod bench;
#[cfg(feature = "cli")]
#[allow(missing_docs)]
pub mod cli;
pub mod clouds;
pub mod error;
pub mod files;
pub mod fog;
#[doc(hidden)]
pub mod fuzzing;
pub mod gpu;
pub mod host;
pub mod lut;
pub mod plan;
// Progress bars and lines on stderr for the command line and the bench (both bring indicatif).
#[cfg(feature = "bench")]
pub(crate) mod progress;
pub mod reference;
pub mod render;
pub mod scene;
pub mod spectrum;
pub mod terrain;
pub mod units;
#[cfg(feature = "viewer")]
#[allow(missing_docs)]
pub mod viewer;

/// The wgpu this engine is built on: take the caller's `Device` and `Queue` types from here.
pub use wgpu;

/// The skylut version written into every exported file.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
