//! LAMMPS / LIGGGHTS data files, `atom_style granular` (columns `id type diameter density x y
//! z [ix iy iz]`), so that beds move between sandbag and those codes. Written by hand: the
//! format is a few header lines and one table, and no maintained crate reads it.

use std::fmt::Write as _;

/// Grains read from a data file (in file order), with the line each came from.
#[derive(Debug, Clone, PartialEq)]
pub struct DataFile {
    pub id: Vec<u64>,
    pub diameter: Vec<f64>,
    pub density: Vec<f64>,
    pub pos: Vec<[f64; 3]>,
    /// The line (from 1) of each grain, for messages about it.
    pub line: Vec<usize>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DataError {
    #[error("line {line}: {what}")]
    Parse { line: usize, what: String },
    #[error("no Atoms section")]
    NoAtoms,
    /// The file does not agree with itself (its header, its end).
    #[error("{0}")]
    Inconsistent(String),
    /// The file could not be read (or decompressed), or is too large to run.
    #[error("{0}")]
    Read(String),
}

/// A data file that cannot be used, with its name.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{path}: {error}")]
pub struct FileError {
    pub path: String,
    pub error: DataError,
}

/// Whether the `xz` program runs (reading and writing `.xz` bed files use it).
pub fn xz_available() -> Result<(), String> {
    match std::process::Command::new("xz")
        .arg("--version")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
    {
        Ok(s) if s.success() => Ok(()),
        _ => Err("ends in .xz, but the xz program does not run here (apt-get install xz-utils), or name a plain file".into()),
    }
}

/// `bytes` compressed by the `xz` program.
pub fn xz_compress(bytes: &[u8]) -> Result<Vec<u8>, String> {
    use std::io::Write;
    let mut child = std::process::Command::new("xz")
        .args(["-c", "-6"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| format!("running xz to compress: {e}"))?;
    let mut stdin = child.stdin.take().expect("piped");
    // Written from a thread: xz's output fills its pipe while it reads.
    let input = bytes.to_vec();
    let writer = std::thread::spawn(move || stdin.write_all(&input));
    let out = child
        .wait_with_output()
        .map_err(|e| format!("running xz to compress: {e}"))?;
    writer
        .join()
        .map_err(|_| "xz's input thread panicked".to_string())?
        .map_err(|e| format!("writing to xz: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "xz failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    Ok(out.stdout)
}

/// Read a data file; a name ending in `.xz` is decompressed with the `xz` program. `admit` is
/// asked about the header's atom count before the atoms are read (a memory check: a file of
/// ten million grains is refused at once, not after minutes of work).
pub fn read_file(
    path: &std::path::Path,
    admit: &dyn Fn(usize) -> Result<(), String>,
) -> Result<DataFile, FileError> {
    let fail = |error: DataError| FileError {
        path: path.display().to_string(),
        error,
    };
    let read = |why: String| fail(DataError::Read(why));
    let text = if path.extension().is_some_and(|e| e == "xz") {
        // A regular file first: xz would else block on a pipe as a read here does.
        crate::files::open_input(path).map_err(|e| read(e.to_string()))?;
        let out = std::process::Command::new("xz")
            .arg("-dc")
            .arg(path)
            .output()
            .map_err(|e| read(format!("running xz to decompress: {e}")))?;
        if !out.status.success() {
            return Err(read(format!(
                "xz failed: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        String::from_utf8(out.stdout).map_err(|e| read(e.to_string()))?
    } else {
        crate::files::read_input_text(path, crate::files::MAX_INPUT_BYTES)
            .map_err(|e| read(e.to_string()))?
    };
    parse_admitting(&text, admit).map_err(fail)
}

/// The FNV-1a 64 of the file's bytes (as stored: an `.xz` file's compressed bytes), in hex.
/// Remembered per path, length and modification time, so that a study's hundreds of cases
/// read a large file once.
pub fn content_hash(path: &std::path::Path) -> std::io::Result<String> {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    type Seen = (std::path::PathBuf, u64, Option<std::time::SystemTime>);
    static MEMO: OnceLock<Mutex<HashMap<Seen, String>>> = OnceLock::new();
    let m = std::fs::metadata(path)?;
    let seen: Seen = (path.to_path_buf(), m.len(), m.modified().ok());
    let memo = MEMO.get_or_init(Default::default);
    if let Some(h) = memo.lock().unwrap_or_else(|e| e.into_inner()).get(&seen) {
        return Ok(h.clone());
    }
    let h = format!(
        "{:016x}",
        crate::files::fnv1a(&crate::files::read_input(
            path,
            crate::files::MAX_INPUT_BYTES
        )?)
    );
    memo.lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(seen, h.clone());
    Ok(h)
}

/// The header's atom count (`N atoms`), if the header has one.
fn header_atoms(text: &str) -> Result<Option<usize>, DataError> {
    for (no, l) in text.lines().enumerate() {
        let l = l.split('#').next().unwrap_or("").trim();
        if l.starts_with("Atoms") {
            break;
        }
        if let Some(n) = l.strip_suffix("atoms") {
            return n.trim().parse().map(Some).map_err(|e| DataError::Parse {
                line: no + 1,
                what: format!("atom count `{}`: {e}", n.trim()),
            });
        }
    }
    Ok(None)
}

/// Parse a data file that must agree with itself: the header's `N atoms` equals the Atoms
/// section's lines, every line has the columns of the first, ids are unique, every atom is
/// of type 1 (a bed is of one material), and the file ends with a line break (a file cut
/// inside a number would else give a grain at 2.2 m instead of 2.2e-3 m).
pub fn parse(text: &str) -> Result<DataFile, DataError> {
    parse_admitting(text, &|_| Ok(()))
}

fn parse_admitting(
    text: &str,
    admit: &dyn Fn(usize) -> Result<(), String>,
) -> Result<DataFile, DataError> {
    let natoms = header_atoms(text)?.ok_or_else(|| {
        DataError::Inconsistent(
            "no `N atoms` line in the header: a LAMMPS data file states its atom count".into(),
        )
    })?;
    admit(natoms).map_err(DataError::Read)?;
    let mut lines = text.lines().enumerate();
    if !lines
        .by_ref()
        .any(|(_, l)| l.trim_start().starts_with("Atoms"))
    {
        return Err(DataError::NoAtoms);
    }
    let mut d = DataFile {
        id: Vec::with_capacity(natoms),
        diameter: Vec::with_capacity(natoms),
        density: Vec::with_capacity(natoms),
        pos: Vec::with_capacity(natoms),
        line: Vec::with_capacity(natoms),
    };
    let mut columns: Option<(usize, usize)> = None;
    let mut seen = std::collections::HashSet::with_capacity(natoms);
    let mut last_line = 0;
    for (no, l) in lines {
        let l = l.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            if columns.is_some() {
                break;
            }
            continue;
        }
        let f: Vec<&str> = l.split_whitespace().collect();
        let err = |what: String| DataError::Parse { line: no + 1, what };
        if f.len() < 7 {
            return Err(err(format!(
                "expected `id type diameter density x y z [ix iy iz]`, got `{l}`"
            )));
        }
        match columns {
            None => columns = Some((f.len(), no + 1)),
            Some((n, first)) if n != f.len() => {
                return Err(err(format!(
                    "{} columns, but line {first} has {n}: the file was cut or edited here",
                    f.len()
                )));
            }
            _ => {}
        }
        if d.id.len() == natoms {
            return Err(err(format!(
                "more atoms than the header's {natoms}: the header or the file is wrong"
            )));
        }
        // A number that is not finite (nan, inf) is no position or size: refused as such,
        // not later as a grain "above the container's top".
        let num = |k: usize| {
            f[k].parse::<f64>()
                .map_err(|e| err(format!("column {}: `{}`: {e}", k + 1, f[k])))
                .and_then(|x| {
                    if x.is_finite() {
                        Ok(x)
                    } else {
                        Err(err(format!(
                            "column {}: `{}` is not a finite number",
                            k + 1,
                            f[k]
                        )))
                    }
                })
        };
        let id = f[0]
            .parse::<u64>()
            .map_err(|e| err(format!("id `{}`: {e}", f[0])))?;
        if !seen.insert(id) {
            return Err(err(format!("atom id {id} given twice")));
        }
        if f[1] != "1" {
            return Err(err(format!(
                "atom type `{}`: a bed is of one material, atom type 1 (drop or retype the other atoms)",
                f[1]
            )));
        }
        d.id.push(id);
        d.diameter.push(num(2)?);
        d.density.push(num(3)?);
        d.pos.push([num(4)?, num(5)?, num(6)?]);
        d.line.push(no + 1);
        last_line = no + 1;
    }
    if d.id.len() != natoms {
        return Err(DataError::Inconsistent(format!(
            "the header says {natoms} atoms, the Atoms section has {}{}: the file is cut short or its header is wrong",
            d.id.len(),
            if last_line > 0 {
                format!(" (the last at line {last_line})")
            } else {
                String::new()
            }
        )));
    }
    if !text.ends_with('\n') {
        let n = text.lines().count();
        return Err(DataError::Parse {
            line: n,
            what: "the file ends inside this line (no line break after it): it was cut short; if the line is whole, end the file with a line break".into(),
        });
    }
    Ok(d)
}

/// Write grains as a LIGGGHTS `atom_style granular` data file (one atom type, box around them).
pub fn write(pos: &[[f64; 3]], diameter: &[f64], density: f64, title: &str) -> String {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in pos {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let dmax = diameter.iter().copied().fold(0.0, f64::max);
    let mut s = format!("{title}\n\n{} atoms\n1 atom types\n\n", pos.len());
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let (a, b) = if pos.is_empty() {
            (-1.0, 1.0)
        } else {
            (lo[k] - dmax, hi[k] + dmax)
        };
        let _ = writeln!(s, "{a:.9e} {b:.9e} {ax}lo {ax}hi");
    }
    s += "\nAtoms # granular\n\n";
    for (k, (p, d)) in pos.iter().zip(diameter).enumerate() {
        let _ = writeln!(
            s,
            "{} 1 {:.9e} {:.6e} {:.12e} {:.12e} {:.12e} 0 0 0",
            k + 1,
            d,
            density,
            p[0],
            p[1],
            p[2]
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_positions_and_diameters() {
        let pos = vec![[0.0, 0.001, 0.002], [-0.01, 0.02, 0.0325]];
        let dia = vec![4.0e-3, 4.75e-3];
        let text = write(&pos, &dia, 2650.0, "test");
        let d = parse(&text).unwrap();
        assert_eq!(d.pos.len(), 2);
        for k in 0..2 {
            assert!((d.diameter[k] - dia[k]).abs() < 1e-15);
            for (a, b) in d.pos[k].iter().zip(&pos[k]) {
                assert!((a - b).abs() < 1e-14);
            }
        }
        assert_eq!(d.density, vec![2650.0, 2650.0]);
    }

    #[test]
    fn bad_line_names_the_line_and_column() {
        let text = "t\n\n1 atoms\n\nAtoms # granular\n\n1 1 4e-3 2650 0.0 zero 0.0\n";
        let e = parse(text).unwrap_err();
        assert!(
            e.to_string().contains("line 7") && e.to_string().contains("zero"),
            "{e}"
        );
    }

    fn bed(n: usize) -> String {
        let pos: Vec<[f64; 3]> = (0..n)
            .map(|k| [0.0, 0.0, 2.2e-3 + 0.005 * k as f64])
            .collect();
        write(&pos, &vec![4.4e-3; n], 2650.0, "t")
    }

    fn refused(text: &str, says: &[&str]) {
        let e = parse(text).expect_err("refused").to_string();
        for w in says {
            assert!(e.contains(w), "{w:?} not in {e:?}");
        }
    }

    #[test]
    fn a_file_that_disagrees_with_its_header_is_refused() {
        let good = bed(4);
        assert_eq!(parse(&good).unwrap().pos.len(), 4);
        // Fewer atoms than the header says.
        let short = good.replace("4 atoms", "9 atoms");
        refused(&short, &["header says 9 atoms", "has 4", "line"]);
        // More.
        refused(
            &good.replace("4 atoms", "3 atoms"),
            &["more atoms than the header's 3"],
        );
        // No count at all.
        refused(&good.replace("4 atoms\n", ""), &["no `N atoms` line"]);
    }

    #[test]
    fn a_file_cut_inside_a_number_is_refused() {
        let good = bed(3);
        // Cut inside the last z: its image flags are gone, and so is the final line break.
        let cut = &good[..good.trim_end().len() - 12];
        refused(cut, &["columns", "cut"]);
        // Cut inside z of a file without image flags: no final line break.
        let seven: String = good
            .lines()
            .map(|l| l.strip_suffix(" 0 0 0").unwrap_or(l).to_string() + "\n")
            .collect();
        assert_eq!(parse(&seven).unwrap().pos.len(), 3);
        let cut = &seven[..seven.len() - 10];
        refused(cut, &["cut short", "line"]);
    }

    #[test]
    fn atoms_of_another_type_or_twice_the_same_id_are_refused() {
        let good = bed(3);
        let typed = good.replacen("\n2 1 ", "\n2 2 ", 1);
        refused(&typed, &["atom type `2`", "line"]);
        let twice = good.replacen("\n3 1 ", "\n2 1 ", 1);
        refused(&twice, &["atom id 2 given twice"]);
    }

    #[test]
    fn the_header_count_is_admitted_before_the_atoms_are_read() {
        let e = parse_admitting(&bed(3), &|n| Err(format!("{n} grains: too many"))).unwrap_err();
        assert_eq!(e.to_string(), "3 grains: too many");
    }
}
