//! Checkpoints of a drop in progress: everything needed to continue it bit for bit, in the
//! framed binary format of `files` (magic `SANDBAG-CKPT`), written atomically.

use crate::files::{Bad, FORMAT, decode_as, encode, write_atomic};
use crate::run::drop::Impact;
use crate::setup::bed::BedStats;
use std::path::Path;

const MAGIC: &[u8; 12] = b"SANDBAG-CKPT";

#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct Checkpoint {
    /// The resolved scenario the run was started with (TOML), to refuse a mismatched resume.
    pub scenario_toml: String,
    pub bed_stats: BedStats,
    /// `bed_stats.deposition_rolling`, which the bed's own serialisation leaves out.
    pub bed_deposition_rolling: f64,
    pub bed_wall_s: f64,
    pub cache_hit: bool,
    /// The FNV-1a of `bed.from`'s content when the run read it (None: a prepared bed).
    pub bed_file_fnv1a: Option<String>,
    pub drop: Impact,
}

impl Checkpoint {
    /// What the run folder records of the bed.
    pub fn run_bed(&self) -> crate::setup::bed::RunBed<'_> {
        crate::setup::bed::RunBed {
            stats: &self.bed_stats,
            wall_s: self.bed_wall_s,
            cache_hit: self.cache_hit,
            file_fnv1a: self.bed_file_fnv1a.as_deref(),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("{path}: {why}")]
    Io { path: String, why: std::io::Error },
    #[error("{path}: not a sandbag checkpoint")]
    Foreign { path: String },
    #[error(
        "{path}: checkpoint format {found}, this sandbag reads format {FORMAT}: it was written by another version of sandbag; run the scenario again"
    )]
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

impl CheckpointError {
    /// What `bad` means for the checkpoint at `path`.
    pub fn at(bad: Bad, path: String) -> Self {
        match bad {
            Bad::Foreign => CheckpointError::Foreign { path },
            Bad::Version(found) => CheckpointError::Version { path, found },
            Bad::Truncated(have, want) => CheckpointError::Truncated { path, have, want },
            Bad::Corrupt => CheckpointError::Corrupt { path },
            Bad::Decode(why) => CheckpointError::Decode { path, why },
            Bad::Invalid(why) => CheckpointError::Invalid { path, why },
        }
    }
}

pub fn save(path: &Path, c: &Checkpoint) -> Result<(), CheckpointError> {
    let bytes = encode(MAGIC, c).map_err(|b| CheckpointError::at(b, path.display().to_string()))?;
    write_atomic(path, &bytes).map_err(|why| CheckpointError::Io {
        path: path.display().to_string(),
        why,
    })
}

pub fn load(path: &Path) -> Result<Checkpoint, CheckpointError> {
    let p = || path.display().to_string();
    let bytes = crate::files::read_input(path, crate::files::MAX_INPUT_BYTES)
        .map_err(|why| CheckpointError::Io { path: p(), why })?;
    decode(&bytes).map_err(|e| CheckpointError::at(e, p()))
}

/// Decode checkpoint bytes and check the state they hold (a checksum proves the bytes were
/// not damaged, not that they were written by this program: the engine's unchecked kernel must
/// not run on a crafted pair list); never panics, whatever the bytes.
pub fn decode(bytes: &[u8]) -> Result<Checkpoint, Bad> {
    let mut c: Checkpoint = decode_as(MAGIC, bytes)?;
    c.bed_stats.deposition_rolling = c.bed_deposition_rolling;
    c.drop
        .world
        .validate()
        .map_err(|e| Bad::Invalid(e.to_string()))?;
    Ok(c)
}

/// `decode` without the check of the state (for tests that craft bad states).
#[doc(hidden)]
pub fn decode_unchecked(bytes: &[u8]) -> Result<Checkpoint, Bad> {
    let mut c: Checkpoint = decode_as(MAGIC, bytes)?;
    c.bed_stats.deposition_rolling = c.bed_deposition_rolling;
    Ok(c)
}
