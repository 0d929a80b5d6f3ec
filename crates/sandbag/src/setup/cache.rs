//! The on-disk cache of settled beds, keyed by a hash of everything that determines a bed and
//! the program version. Entries are JSON files written atomically.

use crate::setup::bed::{self, Bed, BedError, BedSpec, Progress};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

use crate::files::fnv1a;

/// The environment variable `k`; an empty one counts as unset (else the cache would land in
/// the current folder).
fn var(k: &str) -> Option<std::ffi::OsString> {
    std::env::var_os(k).filter(|v| !v.is_empty())
}

/// The cache folder: `$SANDBAG_CACHE`, else `$XDG_CACHE_HOME/sandbag`, else `~/.cache/sandbag`.
pub fn cache_dir() -> PathBuf {
    if let Some(d) = var("SANDBAG_CACHE") {
        return PathBuf::from(d);
    }
    if let Some(d) = var("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("sandbag");
    }
    let home = var("HOME")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    home.join(".cache").join("sandbag")
}

/// Why the cache folder is where it is, when that is not where a user would look: with no
/// `HOME` (nor `SANDBAG_CACHE`, `XDG_CACHE_HOME`) it is under the temporary folder, which a
/// reboot may empty. None when it is the user's own.
pub fn cache_dir_warning() -> Option<String> {
    if var("SANDBAG_CACHE").is_some() || var("XDG_CACHE_HOME").is_some() || var("HOME").is_some() {
        return None;
    }
    Some(format!(
        "note: HOME is not set: the bed cache is {}, under the temporary folder (a reboot may empty it); set SANDBAG_CACHE to keep it elsewhere",
        cache_dir().display()
    ))
}

/// Bump when bed preparation or the engine's arithmetic changes, so that a cached bed is
/// always the one a fresh preparation would give, bit for bit.
pub const BED_REVISION: u32 = 10;

pub fn key(spec: &BedSpec) -> String {
    let text = serde_json::to_string(spec).expect("a bed spec serialises");
    let salt = format!("{}|{}|{}", env!("CARGO_PKG_VERSION"), BED_REVISION, text);
    format!("{:016x}", fnv1a(salt.as_bytes()))
}

/// Where the deposition friction found for a packing target is kept: keyed by the bed as
/// deposited (any friction) and the target.
pub fn packing_path(dir: &Path, spec: &BedSpec, target: &crate::setup::packing::Target) -> PathBuf {
    let base = crate::setup::packing::trial_spec(
        spec,
        crate::setup::packing::Pour {
            friction: 0.0,
            rolling: 0.0,
        },
    );
    let text = format!(
        "packing|{}|{}|{}|{}",
        env!("CARGO_PKG_VERSION"),
        BED_REVISION,
        serde_json::to_string(&base).expect("a bed spec serialises"),
        serde_json::to_string(target).expect("a target serialises")
    );
    dir.join("beds")
        .join(format!("packing-{:016x}.json", fnv1a(text.as_bytes())))
}

/// Magic of a saved deposition in progress (`beds/bed-KEY.partial`).
const PARTIAL_MAGIC: &[u8; 12] = b"SANDBAG-DEPO";

pub fn path_for(dir: &Path, spec: &BedSpec) -> PathBuf {
    dir.join("beds").join(format!("bed-{}.json", key(spec)))
}

/// A cache entry that cannot be used, with its file.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {why}")]
pub struct BadEntry {
    pub path: PathBuf,
    pub why: String,
}

/// A cached bed, if there is a readable one for this spec. A corrupt entry is reported as
/// `Err` with its path so that the caller can say so and rebuild. An entry must hold its own
/// spec, the checksum of its bed (an entry without one is prepared again: deleting the field
/// must not switch the check off), and a bed
/// that can be run: as many radii and positions as its stats count, every value finite, every
/// radius within the spec's sizes and every grain inside the cylinder.
pub fn load(dir: &Path, spec: &BedSpec) -> Result<Option<Bed>, BadEntry> {
    let p = path_for(dir, spec);
    let Ok(text) = std::fs::read_to_string(&p) else {
        return Ok(None);
    };
    #[derive(serde::Deserialize)]
    struct Entry {
        spec: BedSpec,
        bed: Bed,
        #[serde(default)]
        checksum: Option<String>,
    }
    let bad = |why: String| BadEntry {
        path: p.clone(),
        why,
    };
    let e = serde_json::from_str::<Entry>(&text)
        .map_err(|e| bad(format!("unreadable cache entry: {e}")))?;
    if e.spec != *spec {
        return Err(bad("cache entry does not match its key".into()));
    }
    match &e.checksum {
        Some(c) if *c == checksum_of(&e.bed) => {}
        Some(_) => {
            return Err(bad(
                "checksum mismatch: the entry was changed after it was written".into(),
            ));
        }
        None => return Err(bad("no checksum: the entry cannot be trusted".into())),
    }
    if let Some(why) = unrunnable(spec, &e.bed) {
        return Err(bad(format!(
            "cache entry holds a bed that cannot be run: {why}"
        )));
    }
    let mut bed = e.bed;
    bed.stats.deposition_rolling = spec.deposition_rolling;
    Ok(Some(bed))
}

/// The checksum of a cached value (its JSON's FNV-1a), against a hand-edited entry.
pub fn checksum_of<T: serde::Serialize>(value: &T) -> String {
    let text = serde_json::to_string(value).expect("a cached value serialises");
    format!("{:016x}", fnv1a(text.as_bytes()))
}

/// A packing search stored with its checksum (`packing-KEY.json`), if there is one that
/// checks; `Err` says why one there cannot be used (then the search runs again).
pub fn load_packing(path: &Path) -> Result<Option<crate::setup::packing::Found>, String> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(None);
    };
    #[derive(serde::Deserialize)]
    struct Entry {
        found: crate::setup::packing::Found,
        checksum: Option<String>,
    }
    let e: Entry = serde_json::from_str(&text).map_err(|e| format!("unreadable: {e}"))?;
    match e.checksum {
        Some(c) if c == checksum_of(&e.found) => Ok(Some(e.found)),
        Some(_) => Err("checksum mismatch: changed after it was written".into()),
        None => Err("no checksum: it cannot be trusted".into()),
    }
}

/// Store a packing search's result with its checksum.
pub fn store_packing(path: &Path, found: &crate::setup::packing::Found) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(&serde_json::json!({
        "found": found,
        "checksum": checksum_of(found),
    }))
    .map_err(std::io::Error::other)?;
    crate::files::write_atomic(path, text.as_bytes())
}

/// Why `bed` cannot be a bed of `spec`, if it cannot.
fn unrunnable(spec: &BedSpec, bed: &Bed) -> Option<String> {
    let n = bed.pos.len();
    if bed.radius.len() != n || bed.stats.particles != n {
        return Some(format!(
            "{n} positions, {} radii, {} grains in its stats",
            bed.radius.len(),
            bed.stats.particles
        ));
    }
    if spec.thickness > 0.0 && n == 0 {
        return Some(format!("no grains for a bed of H = {} m", spec.thickness));
    }
    let (lo, hi) = (
        0.5 * spec.d_min * (1.0 - 1e-9),
        0.5 * spec.d_max * (1.0 + 1e-9),
    );
    for (k, (p, r)) in bed.pos.iter().zip(&bed.radius).enumerate() {
        if !(p.iter().all(|x| x.is_finite()) && *r >= lo && *r <= hi) {
            return Some(format!("grain {k} at {p:?} of radius {r}"));
        }
        // Centres inside: a resting grain overlaps the wall and the plate a little.
        if p[0].hypot(p[1]) >= spec.container_radius || p[2] <= 0.0 {
            return Some(format!("grain {k} at {p:?} is outside the container"));
        }
    }
    None
}

pub fn store(dir: &Path, spec: &BedSpec, bed: &Bed) -> std::io::Result<PathBuf> {
    let p = path_for(dir, spec);
    let text = serde_json::to_string(&serde_json::json!({
        "spec": spec,
        "bed": bed,
        "checksum": checksum_of(bed),
    }))
    .map_err(std::io::Error::other)?;
    crate::files::write_atomic(&p, text.as_bytes())?;
    Ok(p)
}

/// One lock per cache key, so that threads of one process that need the same bed wait for
/// the first to prepare it instead of preparing it twice.
fn key_lock(key: &str) -> Arc<Mutex<()>> {
    static LOCKS: OnceLock<Mutex<HashMap<String, Arc<Mutex<()>>>>> = OnceLock::new();
    let mut m = LOCKS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    m.entry(key.to_string()).or_default().clone()
}

/// The lock beside a cache entry while one process prepares it (`bed-KEY.lock`,
/// `files::PidLock`): another process waits for it to go, then reads the entry, reporting the
/// wait to `progress` (`Stage::Waiting`) every 200 ms: a `false` from it (Ctrl-C, SIGTERM)
/// ends the wait at once. Ok(None) where the cache cannot be written (no lock, as before).
fn lock_entry(
    path: &Path,
    say: &dyn Fn(String),
    progress: &mut dyn FnMut(bed::Stage, f64, f64) -> bool,
) -> Result<Option<crate::files::PidLock>, BedError> {
    if let Some(d) = path.parent() {
        let _ = std::fs::create_dir_all(d);
        crate::files::sweep_temporaries(d, 3600.0);
    }
    let stale = |h: &crate::files::Holder| {
        say(format!(
            "bed: {}: a stale lock (pid {} on {}), taken over",
            path.display(),
            h.pid,
            h.host
        ))
    };
    let mut told = false;
    let t0 = std::time::Instant::now();
    loop {
        match crate::files::take_lock(path, true, &stale) {
            Ok(Ok(lock)) => return Ok(Some(lock)),
            Ok(Err(h)) => {
                if !told {
                    say(format!(
                        "bed: waiting for pid {} on {}, which is preparing this bed ({})",
                        h.pid,
                        h.host,
                        path.display()
                    ));
                    told = true;
                }
                if !progress(bed::Stage::Waiting, t0.elapsed().as_secs_f64(), 0.0) {
                    return Err(BedError::Interrupted);
                }
                std::thread::sleep(std::time::Duration::from_millis(200));
            }
            Err(_) => return Ok(None),
        }
    }
}

/// A settled bed for `spec` (true: read from the cache). Without a cache folder (`dir` None)
/// it is prepared afresh; with one, each bed of the chain it is built from (the thicker
/// parent, the deposited bed) is read from the cache or prepared and stored there. `say`
/// gets one line per cache event.
pub fn obtain(
    dir: Option<&Path>,
    spec: &BedSpec,
    say: &dyn Fn(String),
    progress: Progress,
) -> Result<(Bed, bool), BedError> {
    let Some(dir) = dir else {
        return Ok((bed::prepare(spec, progress)?, false));
    };
    if spec.thickness <= 0.0 {
        return Ok((bed::prepare(spec, progress)?, false));
    }
    let lock = key_lock(&key(spec));
    let _held = lock.lock().unwrap_or_else(|e| e.into_inner());
    // And across processes (Slurm tasks on a shared cache): the first prepares, the others
    // wait for its entry.
    let file_lock = lock_entry(
        &path_for(dir, spec).with_extension("lock"),
        say,
        &mut *progress,
    )?;
    match load(dir, spec) {
        Ok(Some(b)) => {
            say(format!("bed: cache hit {}", path_for(dir, spec).display()));
            return Ok((b, true));
        }
        Ok(None) => {}
        Err(e) => say(format!("bed: {e}; preparing it again")),
    }
    say(format!(
        "bed: preparing H = {} m ({}about {} grains)",
        spec.thickness,
        if spec.parent().is_some() {
            format!("cut from the H = {} m bed, ", spec.parent_thickness)
        } else if spec.deposited().is_some() {
            format!(
                "friction {} -> {}{} after deposition, ",
                spec.deposition_friction,
                spec.friction,
                if spec.deposition_rolling > 0.0 {
                    format!(", rolling resistance {} removed", spec.deposition_rolling)
                } else {
                    String::new()
                }
            )
        } else {
            String::new()
        },
        spec.estimated_count()
    ));
    // A deposition interrupted earlier (Ctrl-C, kill) continues from its last save.
    let partial = path_for(dir, spec).with_extension("partial");
    let from = match std::fs::read(&partial) {
        Ok(bytes) => match crate::files::decode_as::<bed::Deposition>(PARTIAL_MAGIC, &bytes)
            .and_then(|mut d| {
                d.validate()
                    .map_err(|e| crate::files::Bad::Invalid(e.to_string()))?;
                Ok(d)
            }) {
            Ok(d) if d.is_for(spec) => {
                say(format!(
                    "bed: continuing the deposition saved in {} ({:?})",
                    partial.display(),
                    d.phase
                ));
                Some(d)
            }
            Ok(_) => None,
            Err(e) => {
                say(format!(
                    "bed: {}: saved deposition {e}; depositing afresh",
                    partial.display()
                ));
                None
            }
        },
        Err(_) => None,
    };
    let mut save = |d: &bed::Deposition| {
        if let Ok(bytes) = crate::files::encode(PARTIAL_MAGIC, d)
            && let Err(e) = crate::files::write_atomic(&partial, &bytes)
        {
            say(format!(
                "bed: could not save the deposition in progress: {e}"
            ));
        }
    };
    // Refreshed while preparing, so that a process on another host waiting for it does not
    // take it for a crashed one's.
    let mut refreshed = std::time::Instant::now();
    let mut progress = |stage: bed::Stage, t: f64, e: f64| {
        if let Some(l) = &file_lock
            && refreshed.elapsed().as_secs_f64() > crate::files::LOCK_REFRESH_S
        {
            l.refresh();
            refreshed = std::time::Instant::now();
        }
        progress(stage, t, e)
    };
    let b = bed::prepare_with(
        spec,
        &mut progress,
        &mut |s, p| obtain(Some(dir), s, say, p).map(|x| x.0),
        Some(bed::Resume {
            from,
            save: &mut save,
        }),
    )?;
    if let Err(e) = store(dir, spec, &b) {
        say(format!("bed: could not cache it: {e}"));
    }
    let _ = std::fs::remove_file(&partial);
    Ok((b, false))
}
