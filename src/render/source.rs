//! Where a frame's tables come from, and the one way to obtain them: a bake on the device, the
//! table cache (baking and storing on a miss), an exported set in a folder, or a set already in
//! memory. The command line's `render`, the headless frame and the viewer take their tables
//! from [`obtain`](crate::render::source::obtain) (the viewer's re-bakes then run on its own
//! stepwise [`Baker`]).
//!
//! Tables that were baked stay where the bake left them: a frame samples the baker's published
//! textures. On a cache miss the set is read back once, for the cache's files only; it is never
//! uploaded again. Only a set from a folder or from memory is uploaded.

use super::{GpuTables, UploadedTables};
use crate::atmosphere::Atmosphere;
use crate::bake::{BakeProgress, BakeReport, BakeSettings, Baker};
use crate::gpu::{GpuContext, GpuError};
use crate::lut::cache;
use crate::lut::files::{self, FileProgress, TableSet};
use crate::scene::Scene;
use std::path::{Path, PathBuf};

/// Where to take a scene's tables from.
#[derive(Clone, Copy, Debug)]
pub enum TableSource<'a> {
    /// Baked now, kept on the device only (`skylut render --no-cache`).
    Bake,
    /// From the table cache when it holds a valid set of exactly this atmosphere and these
    /// settings; else baked, and the set stored in the cache where it can be written.
    Cache,
    /// The exported set in this folder; its atmosphere replaces the scene's.
    Folder(&'a Path),
    /// A set already in memory; its atmosphere replaces the scene's.
    Set(&'a TableSet),
}

/// Where obtained tables came from.
#[derive(Clone, Debug, PartialEq)]
pub enum Origin {
    /// Baked now; stored in this cache entry where the source was the cache and it could be
    /// written.
    Baked {
        /// The cache entry the set went to.
        cached_in: Option<PathBuf>,
    },
    /// Imported from this cache entry.
    Cache(PathBuf),
    /// Imported from this folder.
    Folder(PathBuf),
    /// Uploaded from a set in memory.
    Memory,
}

/// Final tables on the device.
pub enum DeviceTables {
    /// The published textures of a bake.
    Baked(Box<Baker>),
    /// A set uploaded from the CPU.
    Uploaded(Box<UploadedTables>),
}

impl DeviceTables {
    /// The tables as the render pass binds them.
    pub fn gpu(&self) -> Result<GpuTables<'_>, GpuError> {
        match self {
            DeviceTables::Baked(baker) => GpuTables::from_baker(baker),
            DeviceTables::Uploaded(uploaded) => Ok(uploaded.tables()),
        }
    }
}

/// Tables on the device, with what they were made for and how they were obtained.
pub struct ObtainedTables {
    /// The tables.
    pub tables: DeviceTables,
    /// The atmosphere they were made for (an imported set's, which replaces the scene's).
    pub atmosphere: Atmosphere,
    /// Where they came from.
    pub origin: Origin,
    /// What the bake ran, where they were baked.
    pub report: Option<BakeReport>,
}

/// The tables `scene` needs, from `source`, on `context`'s device. `observe` sees each step of
/// a bake, `observe_files` each table file read or written.
pub fn obtain(
    context: &GpuContext,
    scene: &Scene,
    source: TableSource<'_>,
    observe: &mut dyn FnMut(BakeProgress<'_>),
    observe_files: &mut dyn FnMut(FileProgress<'_>),
) -> anyhow::Result<ObtainedTables> {
    match source {
        TableSource::Set(set) => return Ok(upload(context, set, Origin::Memory)),
        TableSource::Folder(folder) => {
            let set = files::import_observed(folder, observe_files)?;
            return Ok(upload(context, &set, Origin::Folder(folder.to_path_buf())));
        }
        TableSource::Cache => {
            if let Some((set, entry)) = cache::load_observed(scene, observe_files) {
                return Ok(upload(context, &set, Origin::Cache(entry)));
            }
        }
        TableSource::Bake => {}
    }
    let settings = BakeSettings::from_scene(scene);
    let mut baker = Baker::new(context)?;
    let report = baker.bake_observed(context, &scene.atmosphere, &settings, observe)?;
    let cached_in = match source {
        TableSource::Cache => {
            let set = TableSet::read_back(context, &baker, &settings, &report, &scene.atmosphere)?;
            cache::store_observed(scene, &set, observe_files)
        }
        _ => None,
    };
    Ok(ObtainedTables {
        tables: DeviceTables::Baked(Box::new(baker)),
        atmosphere: scene.atmosphere.clone(),
        origin: Origin::Baked { cached_in },
        report: Some(report),
    })
}

/// `scene`'s tables from the cache alone, uploaded: None when it holds no valid set for them
/// (the viewer then bakes its own, a step a frame).
pub fn from_cache(context: &GpuContext, scene: &Scene) -> Option<ObtainedTables> {
    let (set, entry) = cache::load(scene)?;
    Some(upload(context, &set, Origin::Cache(entry)))
}

/// `set` uploaded to the device.
fn upload(context: &GpuContext, set: &TableSet, origin: Origin) -> ObtainedTables {
    let atmosphere = set.provenance.atmosphere.clone();
    ObtainedTables {
        tables: DeviceTables::Uploaded(Box::new(UploadedTables::new(
            context,
            &set.data,
            &atmosphere,
        ))),
        atmosphere,
        origin,
        report: None,
    }
}
