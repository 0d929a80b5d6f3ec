//! LAMMPS / LIGGGHTS data files, `atom_style granular` (columns `id type diameter density x y
//! z [ix iy iz]`), so that beds move between sandbag and those codes. Written by hand: the
//! format is a few header lines and one table, and no maintained crate reads it.

use std::fmt::Write as _;

/// Grains read from a data file (type-1 atoms only, in file order).
#[derive(Debug, Clone, PartialEq)]
pub struct DataFile {
    pub id: Vec<u64>,
    pub diameter: Vec<f64>,
    pub density: Vec<f64>,
    pub pos: Vec<[f64; 3]>,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DataError {
    #[error("line {line}: {what}")]
    Parse { line: usize, what: String },
    #[error("no Atoms section")]
    NoAtoms,
    /// The file could not be read (or decompressed).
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

/// Read a data file; a name ending in `.xz` is decompressed with the `xz` program.
pub fn read_file(path: &std::path::Path) -> Result<DataFile, FileError> {
    let fail = |error: DataError| FileError {
        path: path.display().to_string(),
        error,
    };
    let read = |why: String| fail(DataError::Read(why));
    let text = if path.extension().is_some_and(|e| e == "xz") {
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
        std::fs::read_to_string(path).map_err(|e| read(e.to_string()))?
    };
    parse(&text).map_err(fail)
}

pub fn parse(text: &str) -> Result<DataFile, DataError> {
    let mut natoms: Option<usize> = None;
    let mut lines = text.lines().enumerate();
    let mut found = false;
    for (_, l) in lines.by_ref() {
        let l = l.split('#').next().unwrap_or("").trim();
        if let Some(n) = l.strip_suffix("atoms") {
            natoms = n.trim().parse().ok();
        }
        if l.starts_with("Atoms") {
            found = true;
            break;
        }
    }
    if !found {
        return Err(DataError::NoAtoms);
    }
    let mut d = DataFile {
        id: vec![],
        diameter: vec![],
        density: vec![],
        pos: vec![],
    };
    let mut started = false;
    for (no, l) in lines {
        let l = l.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            if started {
                break;
            }
            continue;
        }
        started = true;
        let f: Vec<&str> = l.split_whitespace().collect();
        let err = |what: String| DataError::Parse { line: no + 1, what };
        if f.len() < 7 {
            return Err(err(format!(
                "expected `id type diameter density x y z`, got `{l}`"
            )));
        }
        let num = |k: usize| {
            f[k].parse::<f64>()
                .map_err(|e| err(format!("column {}: `{}`: {e}", k + 1, f[k])))
        };
        let id = f[0]
            .parse::<u64>()
            .map_err(|e| err(format!("id `{}`: {e}", f[0])))?;
        if f[1] != "1" {
            continue;
        }
        d.id.push(id);
        d.diameter.push(num(2)?);
        d.density.push(num(3)?);
        d.pos.push([num(4)?, num(5)?, num(6)?]);
    }
    if let Some(n) = natoms
        && d.id.len() > n
    {
        return Err(DataError::Parse {
            line: 0,
            what: format!("header says {n} atoms, found {}", d.id.len()),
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
}
