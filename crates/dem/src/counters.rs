//! Time spent in each stage of a step, printed at the end of a run as LAMMPS does.

use std::time::{Duration, Instant};

#[derive(Debug, Clone, Default)]
pub struct StageTimes {
    /// First half kick and drift, where it is a pass of its own (`World::step`, and the first
    /// step of `World::run`).
    pub integrate: Duration,
    /// Rebuild test, cell sort, neighbour list, history carry-over, body list.
    pub neighbour: Duration,
    /// Contact forces on the grains: gravity, walls, the body, grain pairs (one pass per
    /// block of grains).
    pub forces: Duration,
    /// The body's wall contacts.
    pub body: Duration,
    /// Per-particle sum of the pair forces and the second half kick; within `World::run`,
    /// also the next step's first half kick and drift (the same pass).
    pub gather: Duration,
    pub steps: u64,
    pub rebuilds: u64,
    /// Sum over steps of the particle count (for particle-steps per second).
    pub particle_steps: u64,
}

impl StageTimes {
    pub fn total(&self) -> Duration {
        self.integrate + self.neighbour + self.forces + self.body + self.gather
    }

    /// (name, seconds, share of total) for each stage.
    pub fn rows(&self) -> Vec<(&'static str, f64, f64)> {
        let total = self.total().as_secs_f64().max(1e-300);
        [
            ("neighbour", self.neighbour),
            ("forces", self.forces),
            ("body+walls", self.body),
            ("gather+kick", self.gather),
            ("integrate", self.integrate),
        ]
        .into_iter()
        .map(|(n, d)| (n, d.as_secs_f64(), d.as_secs_f64() / total))
        .collect()
    }

    pub fn particle_steps_per_second(&self) -> f64 {
        self.particle_steps as f64 / self.total().as_secs_f64().max(1e-300)
    }

    /// A LAMMPS-like table of the stages.
    pub fn report(&self) -> String {
        let mut s = format!("{:<12} {:>10} {:>7}\n", "stage", "time (s)", "%");
        for (n, t, f) in self.rows() {
            s += &format!("{:<12} {:>10.3} {:>7.1}\n", n, t, 100.0 * f);
        }
        s += &format!(
            "{} steps, {} neighbour rebuilds, {:.3e} particle-steps/s\n",
            self.steps,
            self.rebuilds,
            self.particle_steps_per_second()
        );
        s
    }
}

/// Adds the time since the last lap to a stage.
pub(crate) struct Lap(Instant);

impl Lap {
    pub fn start() -> Self {
        Lap(Instant::now())
    }
    pub fn lap(&mut self, into: &mut Duration) {
        let now = Instant::now();
        *into += now - self.0;
        self.0 = now;
    }
}
