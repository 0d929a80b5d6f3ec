//! How the threads share a step's passes: one run of blocks per thread (`team`), run by this
//! thread's spinning helpers (`crew`, the default) or by plain rayon tasks (`Parallel::Rayon`).

pub(crate) mod crew;
pub(crate) mod team;

use serde::{Deserialize, Serialize};

/// Who runs the threads' shares of a pass. Results are the same bits either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Parallel {
    /// Helper threads that spin between the passes of a step (`crew`): measured faster on
    /// the 2-core machine (see `crew`'s comment), so the default.
    #[default]
    Crew,
    /// Tasks of the current rayon pool (`rayon::scope`): no thread spins between passes, at
    /// the cost of a sleep and a wake-up per pass.
    Rayon,
}

impl Parallel {
    /// `self`, unless the environment variable `DEM_PARALLEL` says `rayon` or `crew`.
    pub fn effective(self) -> Self {
        static ENV: std::sync::OnceLock<Option<Parallel>> = std::sync::OnceLock::new();
        let env = ENV.get_or_init(|| match std::env::var("DEM_PARALLEL").as_deref() {
            Ok("rayon") => Some(Parallel::Rayon),
            Ok("crew") => Some(Parallel::Crew),
            _ => None,
        });
        env.unwrap_or(self)
    }
}
