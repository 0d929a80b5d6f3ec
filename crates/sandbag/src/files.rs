//! Files written safely: atomically (`write_atomic`), and the framed binary format of
//! checkpoints and saved depositions (`encode`, `decode_as`): a 12-byte magic, the format
//! version (u32 LE), the payload's length (u64 LE), its FNV-1a 64 (u64 LE), then the payload
//! (postcard).

use std::io::Write;
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` so that a reader never sees half of it: a temp file in the same
/// folder, then a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    // The rename below replaces whatever the path names: only a regular file (or nothing) may
    // be replaced; a link to a regular file is written through (the link stays); a device, a
    // folder, a pipe or a socket is refused (as root, `--out /dev/null` would else leave a
    // regular file where the device was).
    let resolved;
    let path = match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => {
            resolved = std::fs::canonicalize(path).map_err(|e| {
                std::io::Error::new(
                    e.kind(),
                    format!("a link to nowhere that sandbag will not replace ({e})"),
                )
            })?;
            if resolved.exists() && !resolved.is_file() {
                return Err(not_regular(Some(&resolved)));
            }
            resolved.as_path()
        }
        Ok(m) if !m.file_type().is_file() => return Err(not_regular(None)),
        _ => path,
    };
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

/// The most bytes an input file may hold (`read_input`): a scenario, a study, a bed file of
/// `setup::lammps::MAX_ATOMS` grains at about 150 bytes a line, a checkpoint of as many.
pub const MAX_INPUT_BYTES: u64 = 4 << 30;

/// The input file `path`, opened for reading only if it is a regular file (a link to one is
/// followed). Opened without blocking, then asked what it is: a pipe (FIFO) would else block
/// the open for ever, deaf to a signal, and `/dev/zero` be read until memory runs out; a
/// folder, socket or device is refused the same way, in words.
pub fn open_input(path: &Path) -> std::io::Result<(std::fs::File, u64)> {
    use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
    let f = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let m = f.metadata()?;
    let t = m.file_type();
    if !t.is_file() {
        let what = if t.is_dir() {
            "a folder"
        } else if t.is_fifo() {
            "a pipe (FIFO)"
        } else if t.is_socket() {
            "a socket"
        } else if t.is_char_device() || t.is_block_device() {
            "a device"
        } else {
            "not a regular file"
        };
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("is {what}: sandbag reads its inputs from regular files only"),
        ));
    }
    Ok((f, m.len()))
}

/// The bytes of the input file `path` (`open_input`), of at most `limit` bytes.
pub fn read_input(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let (f, len) = open_input(path)?;
    if len > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("holds {len} bytes, more than the {limit} an input may hold"),
        ));
    }
    let mut bytes = Vec::with_capacity(len as usize);
    // `take`: a file that grows while it is read stops at the limit all the same.
    f.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("grew past the {limit} bytes an input may hold while it was read"),
        ));
    }
    Ok(bytes)
}

/// `read_input` as text (UTF-8, refused in words otherwise).
pub fn read_input_text(path: &Path, limit: u64) -> std::io::Result<String> {
    String::from_utf8(read_input(path, limit)?).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("is not UTF-8 text ({e})"),
        )
    })
}

/// Whether files can be written at `path` (a file to be written, or a folder to be made):
/// asked before minutes of work, not after. The path must not be a folder (for a file) or a
/// non-folder (for a folder), nor a pipe, socket or device; the nearest folder that exists on
/// the way must take a new file (a probe written and removed).
pub fn check_output(path: &Path, folder: bool) -> Result<(), String> {
    if let Ok(m) = std::fs::symlink_metadata(path) {
        // A link judged by what it points to; one to nowhere keeps its own type here and is
        // refused by `write_atomic`, naming it.
        let t = std::fs::metadata(path)
            .map(|m| m.file_type())
            .unwrap_or(m.file_type());
        if folder && !t.is_dir() {
            return Err("exists and is not a folder".into());
        }
        if !folder && t.is_dir() {
            return Err("is a folder".into());
        }
        if !folder && !t.is_file() && !t.is_symlink() {
            return Err(
                "is not a regular file (a pipe, a socket or a device): it is left alone".into(),
            );
        }
    }
    let mut at = if folder {
        path
    } else {
        path.parent().unwrap_or(Path::new("."))
    };
    if at.as_os_str().is_empty() {
        at = Path::new(".");
    }
    let mut existing = at;
    while !existing.exists() {
        existing = match existing.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
    }
    if !existing.is_dir() {
        return Err(format!("{} is not a folder", existing.display()));
    }
    let probe = existing.join(format!(".sandbag-probe.tmp{}-0", std::process::id()));
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(format!("cannot write in {}: {e}", existing.display())),
    }
}

/// The bytes free to this user on the file system of `path` (or of its nearest existing
/// folder); None where the system does not say.
pub fn free_bytes(path: &Path) -> Option<f64> {
    use std::os::unix::ffi::OsStrExt;
    let mut at = path;
    while !at.exists() {
        at = at
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
    }
    let c = std::ffi::CString::new(at.as_os_str().as_bytes()).ok()?;
    // SAFETY: a zeroed statvfs is a valid value of this plain C struct; statvfs(3) below gets
    // a NUL-terminated path and fills it.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    // SAFETY: as above: the path outlives the call, `st` is a valid, writable statvfs.
    if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 {
        return None;
    }
    Some(st.f_bavail as f64 * st.f_frsize as f64)
}

/// The most bytes a scenario or study file may hold (a few KB in practice).
pub const MAX_TEXT_INPUT_BYTES: u64 = 16 << 20;

/// The pid in the name of a temporary of `write_atomic` (`.NAME.tmpPID-K`) or of a lock's
/// sibling (`.NAME.new.PID.NANOS`, `.NAME.stale.PID.NANOS`), if `name` is one.
fn temporary_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    if let Some((_, tail)) = rest.rsplit_once(".tmp") {
        let (pid, k) = tail.split_once('-')?;
        k.parse::<u64>().ok()?;
        return pid.parse().ok();
    }
    let mut parts = rest.rsplitn(4, '.');
    let (nanos, pid, what) = (parts.next()?, parts.next()?, parts.next()?);
    nanos.parse::<u128>().ok()?;
    (what == "new" || what == "stale").then_some(())?;
    pid.parse().ok()
}

/// Remove from `dir` the temporaries (see `temporary_pid`) that processes killed mid-write
/// left behind: those whose pid no longer runs on this host and older than `min_age_s` (a
/// folder shared with other hosts, the bed cache, gives them an hour: a pid there may be
/// another host's, and no write takes that long). A run folder's lock holder calls it with 0.
pub fn sweep_temporaries(dir: &Path, min_age_s: f64) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let me = std::process::id();
    for e in rd.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(temporary_pid) else {
            continue;
        };
        let age = e
            .metadata()
            .ok()
            .and_then(|m| m.modified().ok())
            .and_then(|t| t.elapsed().ok())
            .map_or(0.0, |d| d.as_secs_f64());
        if pid != me
            && !Path::new("/proc").join(pid.to_string()).exists()
            && e.file_type().is_ok_and(|t| t.is_file())
            && age >= min_age_s
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// The refusal of a path that is not a regular file; `target`: the link's target, if it was
/// reached through one (the caller names the path itself).
fn not_regular(target: Option<&Path>) -> std::io::Error {
    let through = target.map_or(String::new(), |t| format!(" (a link to {})", t.display()));
    std::io::Error::new(
        std::io::ErrorKind::AlreadyExists,
        format!(
            "not a regular file{through}: a device, folder, pipe or socket, which sandbag leaves as it is (it writes only regular files)"
        ),
    )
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
/// changes shape. 8: the engine's world saved as its state alone (`dem::world::STATE_VERSION`
/// 2), laws and options rebuilt on load; the registry's models. 9: `bed.friction_change` in
/// the scenario, a bed's relaxation time in its statistics. 11: the energy budget's ledger in
/// the world's state (`STATE_VERSION` 3), its rows in the drop's samples. 12: the
/// pour's rolling resistance beside the bed's statistics. 13: the pair law's precision in the
/// world's config (`STATE_VERSION` 4) and in the scenario (`run.law_precision`). 14: the
/// bed's surface profile before the impact in the drop's state (the crater's rim). 15: the
/// contact models written by name, not by their index in the engine's list. 16: walls made of
/// meshes, and their springs' slots, in the world's state (`STATE_VERSION` 5). 17: a body of a
/// mesh's shape (its orientation and shape in the world's state, `STATE_VERSION` 6), the
/// projectile's bottom, orientation and spin in the drop's samples. 18: the four contact
/// sub-models as one value (`dem::SubModels`) in the world's config, friction after them
/// (`STATE_VERSION` 7).
pub const FORMAT: u32 = 18;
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

/// A lock file holding "host pid" of the process that holds it; removed when dropped. The run
/// folder's lock and the bed cache's use it.
pub struct PidLock(PathBuf);

impl Drop for PidLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

impl PidLock {
    /// Touch the lock: a lock of another host is judged by its age (its host cannot be asked
    /// whether the process runs), so a holder that works for long refreshes it.
    pub fn refresh(&self) {
        if let Ok(f) = std::fs::File::options().append(true).open(&self.0) {
            let _ = f.set_modified(std::time::SystemTime::now());
        }
    }
}

/// How often a holder of a lock that other hosts read refreshes it (s): a tenth of
/// `OTHER_HOST_STALE_S`.
pub const LOCK_REFRESH_S: f64 = OTHER_HOST_STALE_S / 10.0;

/// Who holds a lock: its host and pid as the file says them.
pub struct Holder {
    pub host: String,
    pub pid: String,
}

/// A lock of another host not refreshed for this long (s) is stale: that host cannot be asked
/// whether its process still runs, and a crashed node must not hold a lock for ever (its
/// holder refreshes it every `LOCK_REFRESH_S`).
const OTHER_HOST_STALE_S: f64 = 600.0;

/// Take the lock at `path`, or say who holds it (`Ok(Err(holder))`). A stale lock, of a pid
/// of this host that no longer runs (or of this very process) or of another host not
/// refreshed for `OTHER_HOST_STALE_S`, is removed and taken; `stale` is told of it. The file holds "host pid", or the pid
/// alone without `with_host` (a lock only this host reads). An `Err` is a lock that cannot be
/// created (a folder that cannot be written).
pub fn take_lock(
    path: &Path,
    with_host: bool,
    stale: &dyn Fn(&Holder),
) -> std::io::Result<Result<PidLock, Holder>> {
    let me = std::process::id().to_string();
    // The pid with its start time (`PID@START`): a pid the system gave again to another
    // program (a lock left by a killed run, its pid now a shell's) is then told apart from
    // the holder, instead of being waited on for ever.
    let mine = match start_time(&me) {
        Some(t) => format!("{me}@{t}"),
        None => me.clone(),
    };
    let text = if with_host {
        format!("{} {mine}", host())
    } else {
        mine.clone()
    };
    loop {
        match create_whole(path, &text) {
            Ok(()) => return Ok(Ok(PidLock(path.to_path_buf()))),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let found = std::fs::read_to_string(path).unwrap_or_default();
                let words: Vec<&str> = found.split_whitespace().collect();
                // "pid" alone: a lock of this host.
                let (h, token) = match words.as_slice() {
                    [pid] => (host(), pid.to_string()),
                    [h, pid, ..] => (h.to_string(), pid.to_string()),
                    [] => (host(), String::new()),
                };
                let (pid, started) = match token.split_once('@') {
                    Some((p, t)) => (p.to_string(), Some(t.to_string())),
                    None => (token, None),
                };
                let age = std::fs::metadata(path)
                    .and_then(|m| m.modified())
                    .ok()
                    .and_then(|t| t.elapsed().ok())
                    .map_or(0.0, |d| d.as_secs_f64());
                let gone = if pid.is_empty() {
                    // Written whole by this program; an empty one is a crash between create
                    // and write of an older one, or being written by one now: stale once old.
                    age > EMPTY_STALE_S
                } else if h == host() {
                    // Gone: this process, no such pid, or that pid started at another time
                    // (a lock of an older sandbag has no start time: the pid alone decides).
                    pid == me
                        || !Path::new("/proc").join(&pid).exists()
                        || started.is_some_and(|t| start_time(&pid).is_some_and(|now| now != t))
                } else {
                    age > OTHER_HOST_STALE_S
                };
                let holder = Holder { host: h, pid };
                if !gone {
                    return Ok(Err(holder));
                }
                stale(&holder);
                remove_if_still(path, &found)?;
            }
            Err(e) => return Err(e),
        }
    }
}

/// When the process `pid` of this host started (`/proc/PID/stat`'s 22nd field, in clock
/// ticks since boot): with the pid, a name no other process has had since boot.
fn start_time(pid: &str) -> Option<String> {
    let stat = std::fs::read_to_string(Path::new("/proc").join(pid).join("stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(19).map(str::to_string)
}

/// An empty lock file older than this (s) is stale.
const EMPTY_STALE_S: f64 = 10.0;

/// Create `path` holding `text`, or fail with `AlreadyExists`, atomically: the text is written
/// to a file of its own, then hard-linked into place, so that no reader ever sees the lock
/// empty or half written (a lock created empty and then written let two processes both take
/// it: the second read it empty and took it for stale). Where the file system has no hard
/// links, create-new and write.
fn create_whole(path: &Path, text: &str) -> std::io::Result<()> {
    let tmp = unique_sibling(path, "new");
    std::fs::write(&tmp, text)?;
    let linked = std::fs::hard_link(&tmp, path);
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(e),
        Err(_) => {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)?;
            f.write_all(text.as_bytes())
        }
    }
}

/// Remove the stale lock at `path` if it still holds `found`: it is renamed away first (one
/// process wins the rename), and a lock that turns out to be another's, taken in between, is
/// put back.
fn remove_if_still(path: &Path, found: &str) -> std::io::Result<()> {
    let away = unique_sibling(path, "stale");
    match std::fs::rename(path, &away) {
        Ok(()) => {}
        // Gone already: another process took it over first.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e),
    }
    if std::fs::read_to_string(&away).unwrap_or_default() != found {
        // A fresh lock: back where it was, unless yet another has been taken since.
        let _ = std::fs::hard_link(&away, path);
    }
    let _ = std::fs::remove_file(&away);
    Ok(())
}

/// A file name beside `path` no other process uses: `.NAME.WHAT.PID.NANOS`.
fn unique_sibling(path: &Path, what: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let name = path
        .file_name()
        .map_or_else(|| "lock".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.{what}.{}.{nanos}", std::process::id()))
}

/// This machine's name (for lock files on a shared file system).
pub fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .ok()
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "localhost".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporaries_of_dead_processes_are_swept_and_nothing_else() {
        let t = tempfile::tempdir().unwrap();
        let dead = 4_000_000_000u32;
        let me = std::process::id();
        let names = [
            (format!(".summary.json.tmp{dead}-3"), false),
            (format!(".bed-1.lock.new.{dead}.123456"), false),
            (format!(".bed-1.lock.stale.{dead}.99"), false),
            (format!(".summary.json.tmp{me}-0"), true),
            ("summary.json".to_string(), true),
            (".tmp123-4".to_string(), true),
            (format!("notes.tmp{dead}-1"), true),
        ];
        for (n, _) in &names {
            std::fs::write(t.path().join(n), "x").unwrap();
        }
        sweep_temporaries(t.path(), 3600.0);
        assert!(
            t.path().join(&names[0].0).exists(),
            "too young for a shared folder"
        );
        sweep_temporaries(t.path(), 0.0);
        for (n, kept) in &names {
            assert_eq!(t.path().join(n).exists(), *kept, "{n}");
        }
    }

    /// Only regular files are replaced: a pipe and a folder at the path are refused and left as
    /// they are, a link to a regular file is written through and stays a link.
    #[test]
    fn write_atomic_replaces_regular_files_only() {
        let t = tempfile::tempdir().unwrap();
        let plain = t.path().join("plain.txt");
        write_atomic(&plain, b"one").unwrap();
        write_atomic(&plain, b"two").unwrap();
        assert_eq!(std::fs::read(&plain).unwrap(), b"two");

        let dir = t.path().join("a-folder");
        std::fs::create_dir(&dir).unwrap();
        let e = write_atomic(&dir, b"x").unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
        assert!(dir.is_dir());

        let fifo = t.path().join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let e = write_atomic(&fifo, b"x").unwrap_err().to_string();
            assert!(e.contains("not a regular file"), "{e}");
            let ft = std::fs::symlink_metadata(&fifo).unwrap().file_type();
            assert!(!ft.is_file(), "the pipe was replaced");
        }

        let link = t.path().join("link.txt");
        std::os::unix::fs::symlink(&plain, &link).unwrap();
        write_atomic(&link, b"three").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read(&plain).unwrap(), b"three");

        let to_dir = t.path().join("link-to-folder");
        std::os::unix::fs::symlink(&dir, &to_dir).unwrap();
        assert!(write_atomic(&to_dir, b"x").is_err());
        assert!(dir.is_dir());
    }
}

/// The memory available now (bytes): MemAvailable of /proc/meminfo (16 GiB where it cannot
/// be read).
pub fn available_memory_bytes() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            let line = s
                .lines()
                .find(|l| l.starts_with("MemAvailable:"))?
                .to_string();
            line.split_whitespace().nth(1)?.parse::<f64>().ok()
        })
        .map_or(16.0 * 1073741824.0, |kb| kb * 1024.0)
}
