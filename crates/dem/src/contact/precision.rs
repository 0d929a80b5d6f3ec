//! The precision the grain-pair law runs in: `f64` (the default, every result so far), or `f32`,
//! an accuracy option for speed (`pipeline::pairs_f32`). Only the law's arithmetic changes:
//! positions, velocities, springs kept between steps, sums and the walls' and the body's
//! contacts stay `f64`, as do each pair's overlap and normal. Its accuracy against `f64` on the
//! paper's drops is in `results/` (`docs/benchmarks.md` links it).

use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// Double precision: the same bits with either kernel, on every CPU.
    #[default]
    F64,
    /// The pair law in single precision, eight contacts per 256-bit register: the same bits on
    /// every CPU and thread count, not those of `F64`.
    F32,
}

impl Precision {
    pub const KEYS: &'static [&'static str] = &["f64", "f32"];

    pub fn key(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }

    /// The precision named `key`, if any.
    pub fn from_key(key: &str) -> Option<Self> {
        match key {
            "f64" => Some(Precision::F64),
            "f32" => Some(Precision::F32),
            _ => None,
        }
    }
}

impl fmt::Display for Precision {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.key())
    }
}
