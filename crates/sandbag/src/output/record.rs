//! The record of the files a run wrote under `snapshots/` and `vtk/` (`.sandbag-files`: one
//! path per line, relative to the run folder), so that `--force` removes those and nothing a
//! user put there. Every run folder has one (empty where the run wrote nothing there): a run
//! folder without is a run of an older sandbag.

use std::path::{Component, Path, PathBuf};

/// The record's name in a run folder.
pub const WRITTEN: &str = ".sandbag-files";

/// Add `paths` (relative to `dir`) to the folder's record, before they are written: a file
/// cut short by a crash is still sandbag's.
pub fn record_written(dir: &Path, paths: &[String]) -> crate::Result<()> {
    use std::io::Write;
    let p = dir.join(WRITTEN);
    // Appended to in place: a link there would carry the record (and what `--force` later
    // removes) into another folder.
    if std::fs::symlink_metadata(&p).is_ok_and(|m| !m.is_file()) {
        return Err(crate::Error::Input(format!(
            "{}: is not a regular file (a link, a pipe or a folder); sandbag keeps its record of the files it writes there: remove it, or use another folder",
            p.display()
        )));
    }
    let mut text = String::new();
    for x in paths {
        text += x;
        text.push('\n');
    }
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&p)
        .and_then(|mut f| f.write_all(text.as_bytes()))
        .map_err(crate::Error::io(&p))
}

/// The paths of the folder's record that may be removed: under `snapshots/` or `vtk/`, with no
/// `..` or root (a crafted record cannot reach outside); None: the folder has no record.
pub fn recorded(dir: &Path) -> Option<Vec<PathBuf>> {
    let p = dir.join(WRITTEN);
    // Only a regular file is a record (a link or a pipe there is not one, and a pipe would
    // block the read).
    if !std::fs::symlink_metadata(&p).ok()?.is_file() {
        return None;
    }
    let text = std::fs::read_to_string(&p).ok()?;
    let mut v: Vec<PathBuf> = text
        .lines()
        .map(PathBuf::from)
        .filter(|p| {
            let mut c = p.components();
            matches!(c.next(), Some(Component::Normal(f)) if f == "snapshots" || f == "vtk")
                && c.all(|x| matches!(x, Component::Normal(_)))
        })
        .collect();
    v.sort();
    v.dedup();
    Some(v)
}
