//! The GPU bake: compute passes that fill the tables of the Bruneton 2017 scheme, and the bake
//! graph that re-bakes a table only when a parameter it depends on changed.
//!
//! Nodes, in order (each a hash key of exactly what it depends on):
//! - `transmittance`: radii, every constituent's extinction and profile, the table's size and
//!   samples;
//! - `multiple_scattering_transfer` (Hillaire 2020's Ψ, only with
//!   `BakeSettings::multiple_scattering_transfer`): transmittance's key, scattering
//!   coefficients, the ground albedo and its size;
//! - `single_scattering`: transmittance's key, scattering coefficients, which table holds each
//!   constituent and the phase ratios folded into it, scattering size, samples, the minimum sun
//!   zenith, the μ rows' warp;
//! - `multiple_scattering` (orders 2…N with the indirect irradiance; order 2's ground light,
//!   the direct sunlight, comes from the transmittance table where it is needed): single
//!   scattering's key, every phase function, the ground albedo, the orders, the irradiance
//!   size, the direction counts and the tail;
//! - `publish`: each final table copied into the texture frames sample and sets export, at the
//!   precision the scene asks for, whenever its source was re-baked or its texture allocated
//!   anew (a change of precision alone re-bakes nothing but this copy).
//!
//! The tables themselves are described once, by [`tables::inventory`]. Tables are baked per
//! unit solar irradiance, so the irradiance, the sun's size, the exposure and the camera
//! re-bake nothing. A bake advances one step per [`Baker::step`] call (one node, one order or
//! part of one, one published table), so an interactive caller never blocks long; a caller
//! with its own command encoder records steps into it with [`Baker::record_step`] (and calls
//! [`Baker::finish_step`] after each, for the orders' convergence).

mod baker;
pub mod convergence;
mod graph;
pub mod limits;
mod pipelines;
mod record;
mod schedule;
mod settings;
pub mod specialise;
pub mod tables;

use crate::atmosphere::Atmosphere;
use crate::error::FieldError;
use crate::gpu::pipeline::Extent;
use crate::gpu::profiler::{PassTiming, Profiler};
use crate::gpu::reflect::Resource;
use crate::gpu::uniforms::{self, AtmosphereBuffers, AtmosphereGpu, LutLayoutGpu};
use crate::gpu::{GpuContext, GpuError};
use crate::scene::{Precision, ScatteringOrders, Scene};
pub use convergence::{
    OrderConvergence, OrderDecision, OrderMeasure, GEOMETRIC_TAIL_MAX_RATIO,
    GEOMETRIC_TAIL_TEXEL_RATIO,
};
use pipelines::{BakePipelines, Pass};
use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use tables::{BakeTables, TableId, TableStorage};

pub use baker::{Advance, BakeProgress, BakeReport, Baker, NodeRun};
use baker::{PreparedBake, LAYOUT_STRIDE};
use graph::{node_keys, producer, publish_key, published_index, source_node, Baked, NodeKeys};
pub use graph::{Node, OmittedTable, OrderPart, Step, StoredTables};
pub use schedule::{first_bake_steps, planned_passes, StepReason};
use schedule::{schedule, ScheduleState};
pub use settings::{
    BakeSettings, TablePrecisions, EXPONENTIAL_QUADRATURE_LOG_CHANGE,
    EXPONENTIAL_QUADRATURE_STEP_DEPTH,
};
