//! How a drop ended (`RunEnd`), typed, written in `summary.json` and `study.csv` as the text it
//! always had (`RunEnd::text`), and read back from it (`RunEnd::parse`), so that no caller
//! compares strings.

/// The plate's force counts as quiet below this fraction of its rise to the largest force so
/// far (`run.rebound_quiet_time`): half the impact duration's level (`analysis.duration_fraction`
/// 0.1), so that no sample the duration counts is cut off.
pub const REBOUND_FORCE_FRACTION: f64 = 0.05;

#[derive(Debug, Clone, PartialEq)]
pub enum RunEnd {
    /// `run.duration` (s) after first contact.
    Window { duration_s: f64 },
    /// The projectile and the grains at rest (`run.rest_speed`, `run.rest_energy`).
    Rest,
    /// The projectile moving up above where it started, touching nothing.
    ReboundClear,
    /// The rebound plainly over for `run.rebound_quiet_time`.
    ReboundQuiet,
    /// No contact within 1 s of the release.
    NoContact,
    /// Stopped by a signal (or a VTK frame that could not be written): a checkpoint to go on.
    Interrupted,
    /// The state stopped being trustworthy; why.
    Diverged(String),
    /// A text this sandbag does not write (a folder of another version), as it stands.
    Other(String),
}

impl RunEnd {
    /// The words `summary.json` holds.
    pub fn text(&self) -> String {
        match self {
            RunEnd::Window { duration_s } => format!("run.duration = {duration_s} s after contact"),
            RunEnd::Rest => {
                "at rest (projectile speed < run.rest_speed, grain KE < run.rest_energy)".into()
            }
            RunEnd::ReboundClear => "rebounded clear of the bed".into(),
            RunEnd::ReboundQuiet => format!(
                "rebounded: moving up out of contact, plate force below {} % of its peak, for run.rebound_quiet_time",
                100.0 * REBOUND_FORCE_FRACTION
            ),
            RunEnd::NoContact => "no contact within 1 s".into(),
            RunEnd::Interrupted => "interrupted".into(),
            RunEnd::Diverged(why) => format!("diverged at {why}"),
            RunEnd::Other(text) => text.clone(),
        }
    }

    /// The end whose words are `text` (`Other` for words of another version).
    pub fn parse(text: &str) -> Self {
        for e in [
            RunEnd::Rest,
            RunEnd::ReboundClear,
            RunEnd::ReboundQuiet,
            RunEnd::NoContact,
            RunEnd::Interrupted,
        ] {
            if e.text() == text {
                return e;
            }
        }
        if let Some(why) = text.strip_prefix("diverged at ") {
            return RunEnd::Diverged(why.to_string());
        }
        if let Some(d) = text
            .strip_prefix("run.duration = ")
            .and_then(|x| x.strip_suffix(" s after contact"))
            .and_then(|x| x.parse::<f64>().ok())
        {
            return RunEnd::Window { duration_s: d };
        }
        RunEnd::Other(text.to_string())
    }

    pub fn is_diverged(&self) -> bool {
        matches!(self, RunEnd::Diverged(_))
    }

    pub fn is_interrupted(&self) -> bool {
        matches!(self, RunEnd::Interrupted)
    }
}

impl std::fmt::Display for RunEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text())
    }
}

impl serde::Serialize for RunEnd {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.text())
    }
}

impl<'de> serde::Deserialize<'de> for RunEnd {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(RunEnd::parse(&String::deserialize(d)?))
    }
}

impl Default for RunEnd {
    fn default() -> Self {
        RunEnd::Other(String::new())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_end_reads_back_from_its_words() {
        for e in [
            RunEnd::Window { duration_s: 0.05 },
            RunEnd::Window { duration_s: 1e-3 },
            RunEnd::Rest,
            RunEnd::ReboundClear,
            RunEnd::ReboundQuiet,
            RunEnd::NoContact,
            RunEnd::Interrupted,
            RunEnd::Diverged("step 28, t = 5.7e-2 s: grain 290 at (NaN, NaN, NaN) m".into()),
            RunEnd::Other("stopped by a cosmic ray".into()),
        ] {
            assert_eq!(RunEnd::parse(&e.text()), e, "{}", e.text());
        }
        assert_eq!(
            RunEnd::Window { duration_s: 0.05 }.text(),
            "run.duration = 0.05 s after contact"
        );
    }
}
