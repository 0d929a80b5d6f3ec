//! The on-disk cache of settled beds, keyed by a hash of everything that determines a bed and
//! the program version. Entries are JSON files written atomically.

use crate::bed::{Bed, BedSpec};
use std::path::{Path, PathBuf};

/// FNV-1a, 64 bit: a stable hash across runs and platforms (std's hasher is randomised and
/// not promised stable, and a cache key needs nothing stronger).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// The cache folder: `$SANDBAG_CACHE`, else `$XDG_CACHE_HOME/sandbag`, else `~/.cache/sandbag`.
pub fn cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("SANDBAG_CACHE") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("sandbag");
    }
    let home = std::env::var_os("HOME")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    home.join(".cache").join("sandbag")
}

/// Bump when bed preparation or the engine's arithmetic changes, so that a cached bed is
/// always the one a fresh preparation would give, bit for bit.
pub const BED_REVISION: u32 = 2;

pub fn key(spec: &BedSpec) -> String {
    let text = serde_json::to_string(spec).expect("a bed spec serialises");
    let salt = format!("{}|{}|{}", env!("CARGO_PKG_VERSION"), BED_REVISION, text);
    format!("{:016x}", fnv1a(salt.as_bytes()))
}

pub fn path_for(dir: &Path, spec: &BedSpec) -> PathBuf {
    dir.join("beds").join(format!("bed-{}.json", key(spec)))
}

/// A cached bed, if there is a readable one for this spec. A corrupt entry is reported as
/// `Err` with its path so that the caller can say so and rebuild.
pub fn load(dir: &Path, spec: &BedSpec) -> Result<Option<Bed>, String> {
    let p = path_for(dir, spec);
    let Ok(text) = std::fs::read_to_string(&p) else {
        return Ok(None);
    };
    #[derive(serde::Deserialize)]
    struct Entry {
        spec: BedSpec,
        bed: Bed,
    }
    match serde_json::from_str::<Entry>(&text) {
        Ok(e) if e.spec == *spec && e.bed.pos.len() == e.bed.radius.len() => Ok(Some(e.bed)),
        Ok(_) => Err(format!(
            "{}: cache entry does not match its key",
            p.display()
        )),
        Err(e) => Err(format!("{}: unreadable cache entry: {e}", p.display())),
    }
}

pub fn store(dir: &Path, spec: &BedSpec, bed: &Bed) -> std::io::Result<PathBuf> {
    let p = path_for(dir, spec);
    let text = serde_json::to_string(&serde_json::json!({ "spec": spec, "bed": bed }))
        .map_err(std::io::Error::other)?;
    crate::output::write_atomic(&p, text.as_bytes())?;
    Ok(p)
}
