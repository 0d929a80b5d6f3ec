//! Checkpoints of a drop in progress: everything needed to continue it bit for bit, in a
//! versioned binary file with a checksum, written atomically.
//!
//! Layout: the magic `SANDBAG-CKPT` (12 bytes), format version (u32 LE), payload length (u64 LE),
//! FNV-1a 64 of the payload (u64 LE), then the payload (postcard-encoded `Checkpoint`).

use crate::setup::bed::BedStats;
use crate::setup::cache::fnv1a;
use crate::run::drop::Drop;
use crate::output::write_atomic;
use std::path::Path;

const MAGIC: &[u8; 12] = b"SANDBAG-CKPT";
/// Bump when `Checkpoint` or anything in it changes shape.
pub const FORMAT: u32 = 4;
const HEADER: usize = 12 + 4 + 8 + 8;

#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct Checkpoint {
    /// The resolved scenario the run was started with (TOML), to refuse a mismatched resume.
    pub scenario_toml: String,
    pub bed_stats: BedStats,
    pub bed_wall_s: f64,
    pub cache_hit: bool,
    pub drop: Drop,
}

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: {why}")]
    Io { path: String, why: std::io::Error },
    #[error("{path}: not a sandbag checkpoint")]
    Foreign { path: String },
    #[error("{path}: checkpoint format {found}, this sandbag reads format {FORMAT}")]
    Version { path: String, found: u32 },
    #[error("{path}: truncated checkpoint ({have} bytes of {want})")]
    Truncated {
        path: String,
        have: usize,
        want: usize,
    },
    #[error("{path}: checksum mismatch: the checkpoint is corrupt")]
    Corrupt { path: String },
    #[error("{path}: undecodable checkpoint: {why}")]
    Decode { path: String, why: String },
    #[error("{path}: the checkpoint's state cannot be run: {why}")]
    Invalid { path: String, why: String },
}

/// The file layout above around any serialisable value, under a 12-byte magic.
pub fn encode<T: serde::Serialize>(magic: &[u8; 12], value: &T) -> Result<Vec<u8>, String> {
    let payload = postcard::to_stdvec(value).map_err(|e| e.to_string())?;
    let mut bytes = Vec::with_capacity(HEADER + payload.len());
    bytes.extend_from_slice(magic);
    bytes.extend_from_slice(&FORMAT.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&fnv1a(&payload).to_le_bytes());
    bytes.extend_from_slice(&payload);
    Ok(bytes)
}

pub fn save(path: &Path, c: &Checkpoint) -> Result<(), CheckpointError> {
    let bytes = encode(MAGIC, c).map_err(|why| CheckpointError::Decode {
        path: path.display().to_string(),
        why,
    })?;
    write_atomic(path, &bytes).map_err(|why| CheckpointError::Io {
        path: path.display().to_string(),
        why,
    })
}

pub fn load(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let p = || path.display().to_string();
    let bytes = std::fs::read(path).map_err(|why| CheckpointError::Io { path: p(), why })?;
    decode(&bytes).map_err(|e| e.at(p()))
}

/// What can be wrong with the bytes of a checkpoint, before the path is known.
#[derive(Debug)]
pub enum Bad {
    Foreign,
    Version(u32),
    Truncated(usize, usize),
    Corrupt,
    Decode(String),
    /// Decoded, but not a state the engine may run (`dem::World::validate`).
    Invalid(String),
}

impl Bad {
    pub fn at(self, path: String) -> CheckpointError {
        match self {
            Bad::Foreign => CheckpointError::Foreign { path },
            Bad::Version(found) => CheckpointError::Version { path, found },
            Bad::Truncated(have, want) => CheckpointError::Truncated { path, have, want },
            Bad::Corrupt => CheckpointError::Corrupt { path },
            Bad::Decode(why) => CheckpointError::Decode { path, why },
            Bad::Invalid(why) => CheckpointError::Invalid { path, why },
        }
    }
}

/// Decode checkpoint bytes and check the state they hold (a checksum proves the bytes were
/// not damaged, not that they were written by this program: the engine's unchecked kernel must
/// not run on a crafted pair list); never panics, whatever the bytes.
pub fn decode(bytes: &[u8]) -> Result<Checkpoint, Bad> {
    let mut c: Checkpoint = decode_as(MAGIC, bytes)?;
    c.drop
        .world
        .validate()
        .map_err(|e| Bad::Invalid(e.to_string()))?;
    Ok(c)
}

/// `decode` without the check of the state (for tests that craft bad states).
#[doc(hidden)]
pub fn decode_unchecked(bytes: &[u8]) -> Result<Checkpoint, Bad> {
    decode_as(MAGIC, bytes)
}

/// Decode bytes written by `encode` with the same magic; never panics, whatever the bytes.
pub fn decode_as<T: serde::de::DeserializeOwned>(magic: &[u8; 12], bytes: &[u8]) -> Result<T, Bad> {
    if bytes.len() < 12 || &bytes[..12] != magic {
        return Err(Bad::Foreign);
    }
    if bytes.len() < HEADER {
        return Err(Bad::Truncated(bytes.len(), HEADER));
    }
    let u32_at = |k: usize| u32::from_le_bytes(bytes[k..k + 4].try_into().expect("4 bytes"));
    let u64_at = |k: usize| u64::from_le_bytes(bytes[k..k + 8].try_into().expect("8 bytes"));
    let version = u32_at(12);
    if version != FORMAT {
        return Err(Bad::Version(version));
    }
    let len = u64_at(16);
    let want = (HEADER as u64).saturating_add(len);
    if (bytes.len() as u64) < want {
        return Err(Bad::Truncated(
            bytes.len(),
            want.min(usize::MAX as u64) as usize,
        ));
    }
    let payload = &bytes[HEADER..HEADER + len as usize];
    if fnv1a(payload) != u64_at(24) {
        return Err(Bad::Corrupt);
    }
    postcard::from_bytes(payload).map_err(|e| Bad::Decode(e.to_string()))
}
