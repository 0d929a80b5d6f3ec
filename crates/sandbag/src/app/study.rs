//! A study, its collection and the paper's studies as requests.

use super::{Progress, in_pool, study_hooks};
use crate::Result;
use crate::study::folder;
use crate::study::result::StudyResult;
use crate::study::runner::{self, Plan, Split, StudyOutcome};
use crate::study::spec::{Case, StudySpec};
use std::path::{Path, PathBuf};

/// Where a study comes from.
pub enum StudySource {
    /// A built-in study's name or a study file's path.
    Named(String),
    /// A study already read, with the folder its paths are relative to.
    Spec {
        spec: Box<StudySpec>,
        base_dir: PathBuf,
    },
}

/// A study run into its folder (every case, or one of a Slurm array), then collected.
pub struct StudyRequest {
    pub source: StudySource,
    /// The study folder; None: `studies/<name>`.
    pub out: Option<PathBuf>,
    /// A number of realisations or "auto", over the study file's.
    pub realisations: Option<String>,
    /// Cases at once; None: one per worker thread.
    pub jobs: Option<usize>,
    /// Only this case (a task of a Slurm array).
    pub case: Option<usize>,
    /// The shared bed cache; None: one of the study folder's own.
    pub cache: Option<PathBuf>,
    pub threads: Option<usize>,
}

/// A study as it will run: the spec (its realisations set), its cases and its folder.
pub struct StudyPlan {
    pub spec: StudySpec,
    pub base_dir: PathBuf,
    pub cases: Vec<Case>,
    pub out: PathBuf,
}

/// What a study will prepare and cost, estimated (`setup::derived::cost`), before it runs.
pub struct StudyCost {
    pub runs: usize,
    /// The beds it deposits (each once, whatever number of runs start from it): thickness
    /// (m) and grains (estimate).
    pub deposited: Vec<(f64, usize)>,
    /// Thread-seconds of the drops at most.
    pub drop_s: f64,
    /// Seconds (on 2 threads) to deposit its beds from nothing.
    pub bed_s: f64,
    /// Where the drops' speed comes from, in words (`setup::speed::known`).
    pub speed_source: String,
}

impl StudyPlan {
    pub fn cost(&self) -> Result<StudyCost> {
        let mut deposited: Vec<crate::setup::bed::BedSpec> = Vec::new();
        let (mut drop_s, mut bed_s) = (0.0, 0.0);
        // This machine's recorded speed, read once for every case.
        let speed = crate::setup::speed::known(Some(&crate::setup::cache::cache_dir()));
        for c in &self.cases {
            let cost = crate::setup::derived::cost_at(&c.scenario, speed.clone())?;
            drop_s += cost.drop_s;
            if c.scenario.bed.thickness <= 0.0 || !c.scenario.bed.from.is_empty() {
                continue;
            }
            // The bed deposited at the root of what this run's bed is made from.
            let mut root = c.scenario.bed_spec();
            while let Some(up) = root.parent().or_else(|| root.deposited()) {
                root = up;
            }
            if !deposited.contains(&root) {
                bed_s += cost.bed_s;
                deposited.push(root);
            }
        }
        Ok(StudyCost {
            runs: self.cases.len(),
            deposited: deposited
                .iter()
                .map(|b| (b.thickness, b.estimated_count()))
                .collect(),
            drop_s,
            bed_s,
            speed_source: speed.1,
        })
    }
}

impl StudyCost {
    pub fn text(&self) -> String {
        let mut t = String::new();
        // By thickness: the realisations of one bed are beds of their own (their seeds).
        let mut by_h: Vec<(f64, usize, usize)> = Vec::new();
        for &(h, n) in &self.deposited {
            match by_h.iter_mut().find(|x| x.0 == h) {
                Some(x) => x.2 += 1,
                None => by_h.push((h, n, 1)),
            }
        }
        for (h, n, k) in by_h {
            t += &format!(
                "# deposits {k} bed{} of H = {h} m (about {n} grains{}) unless the cache holds {}\n",
                if k > 1 { "s" } else { "" },
                if k > 1 {
                    " each, one per realisation"
                } else {
                    ""
                },
                if k > 1 { "them" } else { "it" },
            );
        }
        t += &format!(
            "# cost (estimate at {}): {} runs, the drops at most {:.0} thread-seconds, depositing the beds about {:.0} s on 2 threads (none when cached): on 2 cores about {:.0} min at most\n",
            self.speed_source,
            self.runs,
            self.drop_s,
            self.bed_s,
            (self.drop_s / 2.0 + self.bed_s) / 60.0
        );
        t
    }
}

impl StudyRequest {
    /// A study by name or file, with the defaults.
    pub fn named(name: &str) -> Self {
        StudyRequest {
            source: StudySource::Named(name.to_string()),
            out: None,
            realisations: None,
            jobs: None,
            case: None,
            cache: None,
            threads: None,
        }
    }

    /// What will run, read and expanded; nothing is written.
    pub fn plan(&self) -> Result<StudyPlan> {
        let (mut spec, base_dir) = match &self.source {
            StudySource::Named(name) => StudySpec::load(name)?,
            StudySource::Spec { spec, base_dir } => ((**spec).clone(), base_dir.clone()),
        };
        if let Some(n) = &self.realisations {
            spec.set_realisations(n)?;
        }
        let cases = spec.expand(&base_dir)?;
        let out = self
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("studies").join(&spec.name));
        Ok(StudyPlan {
            spec,
            base_dir,
            cases,
            out,
        })
    }

    /// Run `p` (this request's `plan()`); a whole study is collected and reported
    /// (`StudyOutcome::result`).
    pub fn execute(
        &self,
        p: StudyPlan,
        progress: &dyn Progress,
    ) -> Result<(StudyPlan, StudyOutcome)> {
        let done = in_pool(self.threads, || {
            let plan = Plan {
                out: p.out.clone(),
                jobs: self.jobs.unwrap_or_else(rayon::current_num_threads),
                case: self.case,
                cache: self.cache.clone(),
                reuse: vec![],
            };
            runner::run(
                &p.spec,
                &p.base_dir,
                &p.cases,
                &plan,
                &study_hooks(progress),
            )
        })?;
        Ok((p, done))
    }

    /// The study `p` stored in `dir` and a Slurm job-array script run by the program `exe`.
    /// Returns the script's path and the number of array tasks.
    pub fn emit_slurm(p: &StudyPlan, dir: &Path, exe: &Path) -> Result<(PathBuf, usize)> {
        let path = runner::emit_slurm(dir, &p.spec, &p.base_dir, &p.cases, exe)?;
        Ok((path, p.cases.len()))
    }
}

/// A study folder's finished cases merged into study.csv, summary.csv and the report.
pub struct CollectRequest {
    pub dir: PathBuf,
    pub threads: Option<usize>,
}

impl CollectRequest {
    /// The collected study (its `missing` cases not finished) and the report's path.
    pub fn execute(&self, progress: &dyn Progress) -> Result<(StudyResult, PathBuf)> {
        in_pool(self.threads, || {
            // A study still running there is refused naming it: its results are not all in.
            let _lock = if self.dir.is_dir() {
                Some(crate::pipeline::lock_folder(&self.dir)?)
            } else {
                None
            };
            let stop = || progress.stop().load(std::sync::atomic::Ordering::SeqCst);
            folder::ensure_repose(&self.dir, rayon::current_num_threads(), &stop, &|l| {
                progress.say(l)
            })?;
            let r = folder::collect(&self.dir)?;
            let report = folder::write_outputs(&self.dir, &r, None)?;
            Ok((r, report))
        })
    }
}

/// The paper's §3-5: the built-in studies as one queue, then one report for all.
pub struct PaperRequest {
    pub out: PathBuf,
    pub jobs: Option<usize>,
    pub realisations: Option<String>,
    /// The shared bed cache; None: each study's own.
    pub cache: Option<PathBuf>,
    pub threads: Option<usize>,
}

/// What the paper's studies gave: the report, each study, the total wall time (s).
pub struct PaperOutcome {
    pub report: PathBuf,
    pub studies: Vec<StudyResult>,
    pub wall_s: f64,
}

impl PaperRequest {
    /// Run; `each` is told of every study collected, with its split of thread-seconds.
    pub fn execute(
        &self,
        progress: &dyn Progress,
        each: &(dyn Fn(&StudyResult, &Split) + Sync),
    ) -> Result<PaperOutcome> {
        in_pool(self.threads, || {
            let jobs = self.jobs.unwrap_or_else(rayon::current_num_threads);
            let (report, studies, wall_s) = runner::paper(
                &self.out,
                jobs,
                self.cache.as_deref(),
                self.realisations.as_deref(),
                &study_hooks(progress),
                each,
            )?;
            Ok(PaperOutcome {
                report,
                studies,
                wall_s,
            })
        })
    }
}
