//! Files written safely: atomically (`write_atomic`), and the framed binary format of
//! checkpoints and saved depositions (`encode`, `decode_as`): a 12-byte magic, the format
//! version (u32 LE), the payload's length (u64 LE), its FNV-1a 64 (u64 LE), then the payload
//! (postcard).

use std::io::Write;
use std::path::Path;

/// Write `bytes` to `path` so that a reader never sees half of it: a temp file in the same
/// folder, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    // Unique per process and per call: several threads of a study may write at once.
    static SERIAL: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let k = SERIAL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = path.with_file_name(format!(".{name}.tmp{}-{k}", std::process::id()));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        // A full disk: no half-written temporary left behind.
        let _ = std::fs::remove_file(&tmp);
    }
    written
}

/// FNV-1a, 64 bit: a stable hash across runs and platforms (std's hasher is randomised and
/// not promised stable, and neither a cache key nor a checksum against damage needs more).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// Bump when `run::checkpoint::Checkpoint`, `setup::bed::Deposition` or anything in them
/// changes shape.
pub const FORMAT: u32 = 7;
const HEADER: usize = 12 + 4 + 8 + 8;

/// The file layout above around any serialisable value, under a 12-byte magic.
pub fn encode<T: serde::Serialize>(magic: &[u8; 12], value: &T) -> Result<Vec<u8>, Bad> {
    let payload = postcard::to_stdvec(value).map_err(|e| Bad::Decode(e.to_string()))?;
    let mut bytes = Vec::with_capacity(HEADER + payload.len());
    bytes.extend_from_slice(magic);
    bytes.extend_from_slice(&FORMAT.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&fnv1a(&payload).to_le_bytes());
    bytes.extend_from_slice(&payload);
    Ok(bytes)
}

/// What can be wrong with the bytes of a framed file, before its path is known.
#[derive(Debug, thiserror::Error)]
pub enum Bad {
    #[error("not a sandbag file of this kind")]
    Foreign,
    #[error("format {0}, this sandbag reads format {FORMAT}")]
    Version(u32),
    #[error("truncated ({0} bytes of {1})")]
    Truncated(usize, usize),
    #[error("checksum mismatch: the file is corrupt")]
    Corrupt,
    #[error("undecodable: {0}")]
    Decode(String),
    /// Decoded, but not a state the engine may run (`dem::World::validate`).
    #[error("its state cannot be run: {0}")]
    Invalid(String),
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
