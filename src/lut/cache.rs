//! A cache of baked table sets on disk, so a second render of the same atmosphere and bake
//! settings imports its tables instead of baking them again. Folder: `$SKYLUT_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/skylut`, else `~/.cache/skylut`; one exported set per key, the key a stable
//! hash (FNV-1a, 64 bits) of the table format, the skylut version, the atmosphere and the bake
//! settings as JSON. Every import is checked against its manifest (`files::import`); a set that
//! fails it is baked again and replaced.

use super::files::{self, TableSet};
use crate::bake::BakeSettings;
use crate::scene::Scene;
use std::path::PathBuf;

/// Where the cache lives, if anywhere.
pub fn folder() -> Option<PathBuf> {
    let from_env = |name: &str| {
        std::env::var_os(name)
            .filter(|value| !value.is_empty())
            .map(PathBuf::from)
    };
    from_env("SKYLUT_CACHE_DIR")
        .or_else(|| from_env("XDG_CACHE_HOME").map(|cache| cache.join("skylut")))
        .or_else(|| from_env("HOME").map(|home| home.join(".cache").join("skylut")))
}

/// The cache key of the tables `scene` needs.
pub fn key(scene: &Scene) -> String {
    let settings = BakeSettings::from_scene(scene);
    let text = format!(
        "{}|{}|{}|{}",
        files::TABLE_FORMAT_VERSION,
        crate::VERSION,
        serde_json::to_string(&scene.atmosphere).unwrap_or_default(),
        serde_json::to_string(&settings).unwrap_or_default()
    );
    format!("{:016x}", crate::files::fnv1a64(text.as_bytes()))
}

/// The cache entry (folder) of `scene`'s tables, where the cache has a folder.
fn entry(scene: &Scene) -> Option<PathBuf> {
    folder().map(|cache| cache.join(format!("tables-{}", key(scene))))
}

/// Whether the cache has an entry for `scene`'s tables (a manifest in its folder; [`load`]
/// still checks the set before using it).
pub fn has_entry(scene: &Scene) -> bool {
    entry(scene).is_some_and(|entry| entry.join(files::MANIFEST_NAME).is_file())
}

/// `scene`'s tables from the cache, when a set that imports cleanly and was baked for exactly
/// this atmosphere and these settings is there; with the folder it came from.
pub fn load(scene: &Scene) -> Option<(TableSet, PathBuf)> {
    load_observed(scene, &mut |_| {})
}

/// [`load`], calling `observe` after each table's file is read.
pub fn load_observed(
    scene: &Scene,
    observe: &mut dyn FnMut(files::FileProgress<'_>),
) -> Option<(TableSet, PathBuf)> {
    let entry = entry(scene).filter(|entry| entry.join(files::MANIFEST_NAME).is_file())?;
    match files::import_observed(&entry, observe) {
        Ok(set)
            if set.provenance.atmosphere == scene.atmosphere
                && set.provenance.bake == BakeSettings::from_scene(scene) =>
        {
            Some((set, entry))
        }
        Ok(_) => {
            log::warn!(
                "{} holds tables of another scene (hash collision): baking again",
                entry.display()
            );
            None
        }
        Err(error) => {
            log::warn!("{}: {error:#}: baking again", entry.display());
            None
        }
    }
}

/// Stores `set`, baked for `scene`, in the cache; the entry it went to, or None where the cache
/// has no folder or cannot be written (a warning says why: it only costs the next bake).
pub fn store(scene: &Scene, set: &TableSet) -> Option<PathBuf> {
    store_observed(scene, set, &mut |_| {})
}

/// [`store`], calling `observe` after each table's file is written.
pub fn store_observed(
    scene: &Scene,
    set: &TableSet,
    observe: &mut dyn FnMut(files::FileProgress<'_>),
) -> Option<PathBuf> {
    entry(scene).filter(|entry| match files::export_observed(set, entry, observe) {
        Ok(_) => true,
        Err(error) => {
            log::warn!("cannot cache the tables in {}: {error:#}", entry.display());
            false
        }
    })
}
