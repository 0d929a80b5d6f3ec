//! The one queue that the runs of one or several studies are drawn from: the beds several
//! runs start from and the runs themselves, taken `jobs` at a time by workers of their own,
//! each task as soon as the beds it starts from are ready, so that no worker waits on a bed
//! another is preparing while there is other work, and the studies' tails overlap
//! (`sandbag paper` runs its four studies as one queue). Runs whose drop is the same physics
//! run once and are copied (`study::reuse`), across the studies too.

use crate::pipeline::{self, Hooks};
use crate::setup::bed::BedSpec;
use crate::setup::packing::Pour;
use crate::study::folder::{self, CaseState};
use crate::study::reuse;
use crate::study::spec::Case;
use crate::{Error, Result};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// What a caller sees of a study as it runs, and how it stops one.
pub struct StudyHooks<'a> {
    /// One line for the user.
    pub say: Box<dyn Fn(&str) + Sync + 'a>,
    /// The cases running now changed (their indices).
    pub running: Box<dyn Fn(&[usize]) + Sync + 'a>,
    /// A case finished: its summary and its wall time (s).
    pub finished: Box<dyn Fn(&Case, &crate::output::run_folder::Summary, f64) + Sync + 'a>,
    /// Raised to stop: finished cases are kept, running ones checkpointed.
    pub stop: &'a AtomicBool,
}

/// Thread-seconds a study spent in each of its steps (cases run side by side overlap, so the
/// sum exceeds the elapsed time): the beds' deposition, cutting thinner beds and settling
/// them, the friction changes, and the drops. Beds read from the cache cost nothing.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Split {
    pub deposition_s: f64,
    pub cut_s: f64,
    pub friction_s: f64,
    pub drops_s: f64,
    /// The drops' work, grains x steps summed over the runs: with `drops_s` the machine's
    /// speed in this run (it drifts by tens of per cent between hours on a shared machine).
    pub drop_particle_steps: f64,
}

impl Split {
    pub fn add(&mut self, o: &Split) {
        self.deposition_s += o.deposition_s;
        self.cut_s += o.cut_s;
        self.friction_s += o.friction_s;
        self.drops_s += o.drops_s;
        self.drop_particle_steps += o.drop_particle_steps;
    }

    pub fn total_s(&self) -> f64 {
        self.deposition_s + self.cut_s + self.friction_s + self.drops_s
    }

    /// "time in each step, summed over the cases run side by side: deposition 120 s, ...".
    pub fn text(&self) -> String {
        let mut t = format!(
            "time in each step, summed over the cases run side by side: deposition {:.0} s, cut and settle {:.0} s, friction change {:.0} s, drops {:.0} s",
            self.deposition_s, self.cut_s, self.friction_s, self.drops_s
        );
        if self.drops_s > 0.0 {
            t += &format!(
                " ({:.3e} particle-steps, {:.3e} per thread-second)",
                self.drop_particle_steps,
                self.drop_particle_steps / self.drops_s
            );
        }
        t
    }
}

/// The clock of a study's bed preparations: the time between two progress reports of a
/// preparation (every few hundred steps) goes to the step the later one belongs to.
#[derive(Default)]
struct BedClock {
    split: Mutex<Split>,
}

thread_local! {
    /// The last progress report of the preparation running on this thread.
    static LAST: std::cell::Cell<Option<Instant>> = const { std::cell::Cell::new(None) };
}

impl BedClock {
    fn tick(&self, stage: crate::setup::bed::Stage, t: f64, e: f64) {
        use crate::setup::bed::Stage;
        let now = Instant::now();
        // Each preparation step reports its start at (0, 0): the time before it is not its own.
        let start = t == 0.0
            && e == 0.0
            && matches!(stage, Stage::Generate | Stage::Derive | Stage::Friction);
        LAST.with(|last| {
            if let Some(prev) = last.get()
                && !start
            {
                let dt = (now - prev).as_secs_f64();
                let mut s = self.split.lock().unwrap();
                match stage.step() {
                    "deposition" => s.deposition_s += dt,
                    "cut and settle" => s.cut_s += dt,
                    // Another process's work, not this study's.
                    "waiting" => {}
                    _ => s.friction_s += dt,
                }
            }
            last.set(Some(now));
        });
    }
}

/// The bed cache a study uses: `shared` (the user's, named by the caller), or without one a
/// cache of the study's own (so that its cases still share their parent beds).
pub fn study_cache(out: &Path, shared: Option<&Path>) -> PathBuf {
    match shared {
        Some(dir) => dir.to_path_buf(),
        None => out.join("bed-cache"),
    }
}

/// The beds a run on `spec` is built from, itself first, then the thicker parent it is cut
/// from and the deposited bed a friction change starts from, down to the deposition.
fn chain(spec: &BedSpec) -> Vec<BedSpec> {
    let mut v = Vec::new();
    let mut s = Some(spec.clone());
    while let Some(x) = s {
        s = x.parent().or_else(|| x.deposited());
        v.push(x);
    }
    v
}

/// The beds that several of `specs` start from (as themselves, a thick parent, a deposited
/// bed), each once, the beds they are made from before them.
pub fn shared_beds(specs: &[BedSpec]) -> Vec<BedSpec> {
    let mut count: Vec<(BedSpec, usize)> = Vec::new();
    for spec in specs.iter().filter(|s| s.thickness > 0.0) {
        for up in chain(spec) {
            match count.iter_mut().find(|x| x.0 == up) {
                Some(x) => x.1 += 1,
                None => count.push((up, 1)),
            }
        }
    }
    let mut shared: Vec<BedSpec> = count
        .into_iter()
        .filter(|x| x.1 >= 2)
        .map(|x| x.0)
        .collect();
    // A bed after the beds it is made from (its chain's length orders it).
    shared.sort_by_key(|s| chain(s).len());
    shared
}

/// One study's share of the queue: its folder (prepared), its cases, the ones to run
/// (`only`), and the other study folders whose finished runs it may copy.
pub struct Work<'a> {
    pub out: &'a Path,
    pub cases: &'a [Case],
    pub only: Vec<usize>,
    /// The shared bed cache; None: the study's own (`study_cache`).
    pub cache: Option<PathBuf>,
    pub reuse: Vec<PathBuf>,
}

/// What a worker does: prepare a bed that several runs start from, or run a case.
enum Job<'a> {
    Bed { work: usize, spec: Box<BedSpec> },
    Run { work: usize, case: &'a Case },
}

struct Task<'a> {
    job: Job<'a>,
    /// The bed tasks that must have finished first.
    after: Vec<usize>,
}

#[derive(Clone, Copy, PartialEq)]
enum State {
    Waiting,
    Running,
    Done,
}

/// Run the cases of each of `works` named by its `only` that have not finished, in one queue
/// with `jobs` workers sharing the threads: a case whose run is the same physics as a
/// finished run (of its study, of its `reuse` folders) copies it; of several pending cases of
/// the same physics (in any of the studies) one runs and the others copy it afterwards.
/// Returns each study's split of thread-seconds.
pub fn run_studies(works: &[Work], jobs: usize, hooks: &StudyHooks) -> Result<Vec<Split>> {
    let stop = hooks.stop;
    let caches: Vec<PathBuf> = works
        .iter()
        .map(|w| study_cache(w.out, w.cache.as_deref()))
        .collect();
    let clocks: Vec<BedClock> = works.iter().map(|_| BedClock::default()).collect();
    // Each study's drops: thread-seconds and particle-steps.
    let drops: Vec<Mutex<(f64, f64)>> = works.iter().map(|_| Mutex::new((0.0, 0.0))).collect();
    let quiet: Vec<Hooks> = clocks
        .iter()
        .map(|clock| Hooks {
            say: Box::new(|l| (hooks.say)(l)),
            bed: Box::new(move |stage, t, e| clock.tick(stage, t, e)),
            sample: Box::new(|_, _| {}),
            stop,
        })
        .collect();
    let name = |w: usize| {
        if works.len() > 1 {
            format!("study {}", works[w].out.display())
        } else {
            "study".to_string()
        }
    };
    let pendings = pending_cases(works, &*hooks.say);
    let searches = searches_to_run(&pendings, &caches);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let next_search = |failed: &AtomicBool| {
        let k = next.fetch_add(1, Ordering::SeqCst);
        (k < searches.len() && !failed.load(Ordering::SeqCst) && !stop.load(Ordering::SeqCst))
            .then_some(k)
    };
    // A stop, in the searches or in the queue: the same word to the user.
    let interrupted = |e: Error| {
        if matches!(e, Error::Interrupted) || stop.load(Ordering::SeqCst) {
            (hooks.say)(
                "study interrupted: finished cases are kept, running ones checkpointed; rerun the same command to continue",
            );
            Error::Interrupted
        } else {
            e
        }
    };
    on_workers(jobs.min(searches.len()), stop, &next_search, &|pool, k| {
        let (w, c) = searches[k];
        pool.install(|| {
            rayon::scope(|_| pipeline::resolved_spec(&c.scenario, Some(&caches[w]), &quiet[w]))
        })
        .map(|_| ())
    })
    .map_err(interrupted)?;
    // Each study's pending cases, their beds (a packing target resolved).
    let mut beds = Beds::default();
    for (w, (work, pending)) in works.iter().zip(&pendings).enumerate() {
        if pending.len() < work.only.len() {
            (hooks.say)(&format!(
                "{}: {} of {} runs already done, {} to run",
                name(w),
                work.only.len() - pending.len(),
                work.only.len(),
                pending.len()
            ));
        }
        for c in pending {
            let pour = if c.scenario.bed.from.is_empty() {
                // A search not done above (in the cache, unless it could not be stored) runs
                // here with every thread.
                let spec = rayon::scope(|_| {
                    pipeline::resolved_spec(&c.scenario, Some(&caches[w]), &quiet[w])
                })
                .map_err(interrupted)?;
                let pour = Pour::of(&spec);
                beds.spec.insert((w, c.index), spec);
                pour
            } else {
                Pour::of(&c.scenario.bed_spec())
            };
            beds.pour.insert((w, c.index), pour);
        }
    }
    let finished: Vec<Vec<reuse::Finished>> = works
        .iter()
        .map(|w| reuse::finished_runs(&w.reuse, w.out, w.cases))
        .collect();
    let pending: Vec<(usize, &Case)> = pendings
        .iter()
        .enumerate()
        .flat_map(|(w, p)| p.iter().map(move |c| (w, *c)))
        .collect();
    let QueuePlan {
        copies,
        tasks,
        beds: n_beds,
        later,
    } = plan(&pending, &beds, &caches, &finished);
    for (w, c, f) in copies {
        copy(works[w].out, c, f, hooks)?;
    }
    if n_beds > 0 {
        (hooks.say)(&format!(
            "queue: {n_beds} shared beds, then {} runs, {} at a time",
            tasks.len() - n_beds,
            jobs.min(tasks.len()).max(1)
        ));
    }
    let state: Mutex<Vec<State>> = Mutex::new(vec![State::Waiting; tasks.len()]);
    let wake = Condvar::new();
    let running: Mutex<Vec<usize>> = Mutex::new(Vec::new());
    // The next task whose beds are ready; None when none is left or the queue stops.
    let take = |failed: &AtomicBool| -> Option<usize> {
        let mut st = state.lock().unwrap();
        loop {
            if stop.load(Ordering::SeqCst) || failed.load(Ordering::SeqCst) {
                return None;
            }
            if let Some(k) = (0..tasks.len()).find(|&k| {
                st[k] == State::Waiting && tasks[k].after.iter().all(|&d| st[d] == State::Done)
            }) {
                st[k] = State::Running;
                return Some(k);
            }
            if !st.contains(&State::Waiting) {
                return None;
            }
            // Woken when a task finishes; the timeout so that a stop or a failure is seen.
            st = wake.wait_timeout(st, Duration::from_millis(100)).unwrap().0;
        }
    };
    let done = on_workers(jobs.min(tasks.len()), stop, &take, &|pool, k| {
        let ok = match &tasks[k].job {
            Job::Bed { work, spec } => {
                (hooks.say)(&format!("shared bed H = {} m", spec.thickness));
                // On a thread of the pool, as `pipeline::run`.
                let r = pool.install(|| {
                    rayon::scope(|_| pipeline::bed_for(spec, Some(&caches[*work]), &quiet[*work]))
                });
                r.map(|_| ()).map_err(|e| {
                    e.within(format!(
                        "{}: shared bed H = {} m",
                        name(*work),
                        spec.thickness
                    ))
                })
            }
            Job::Run { work, case } => {
                run_case(&works[*work], case, &caches[*work], &quiet[*work], pool, {
                    let running = &running;
                    move |add| {
                        let mut r = running.lock().unwrap();
                        if add {
                            r.push(case.index);
                        } else {
                            r.retain(|&i| i != case.index);
                        }
                        (hooks.running)(&r);
                    }
                })
                .map(|(summary, secs)| {
                    let mut d = drops[*work].lock().unwrap();
                    d.0 += summary.wall_time_s;
                    d.1 += summary.steps as f64 * summary.particles as f64;
                    drop(d);
                    (hooks.finished)(case, &summary, secs);
                })
                .map_err(|e| {
                    e.within(format!(
                        "{}{} [{}]",
                        if works.len() > 1 {
                            format!("{}: ", name(*work))
                        } else {
                            String::new()
                        },
                        case.id(),
                        case.label()
                    ))
                })
            }
        };
        if ok.is_ok() {
            state.lock().unwrap()[k] = State::Done;
        }
        wake.notify_all();
        ok
    });
    done.map_err(interrupted)?;
    if !later.is_empty() {
        let outs: Vec<PathBuf> = works.iter().map(|w| w.out.to_path_buf()).collect();
        let pool = reuse::finished_runs(&outs, works[0].out, &[]);
        for (w, c) in later {
            match reuse::find(&pool, &c.scenario, beds.pour[&(w, c.index)]) {
                Some(f) => copy(works[w].out, c, f, hooks)?,
                None => {
                    return Err(Error::Study(format!(
                        "{} [{}]: the case of the same physics it was to copy did not finish (it diverged?); rerun the study",
                        c.id(),
                        c.label()
                    )));
                }
            }
        }
    }
    Ok(clocks
        .iter()
        .zip(&drops)
        .map(|(clock, d)| {
            let (drops_s, drop_particle_steps) = *d.lock().unwrap();
            Split {
                drops_s,
                drop_particle_steps,
                ..*clock.split.lock().unwrap()
            }
        })
        .collect())
}

/// Each work's cases of `only` that have not finished (a finished run whose bed file changed
/// since runs again, said).
fn pending_cases<'a>(works: &[Work<'a>], say: &dyn Fn(&str)) -> Vec<Vec<&'a Case>> {
    works
        .iter()
        .map(|work| {
            work.only
                .iter()
                .map(|&i| &work.cases[i])
                .filter(
                    |c| match folder::case_state(&folder::case_dir(work.out, c), &c.scenario) {
                        CaseState::Done(_) => false,
                        CaseState::Stale(why) => {
                            say(&format!("{}: {why}: running it again", c.id()));
                            true
                        }
                        _ => true,
                    },
                )
                .collect()
        })
        .collect()
}

/// The packing targets' searches (each deposits beds) that no earlier run stored, one per
/// target and bed: run on the workers side by side (two depositions on a thread each end
/// sooner than one after the other on both), the cases then read what they found from the
/// cache.
fn searches_to_run<'a>(pendings: &[Vec<&'a Case>], caches: &[PathBuf]) -> Vec<(usize, &'a Case)> {
    let mut searches = Vec::new();
    let mut seen: Vec<PathBuf> = Vec::new();
    for (w, pending) in pendings.iter().enumerate() {
        for c in pending {
            if let Some(target) = c.scenario.packing_target() {
                let p =
                    crate::setup::cache::packing_path(&caches[w], &c.scenario.bed_spec(), &target);
                let stored = matches!(crate::setup::cache::load_packing(&p), Ok(Some(_)));
                if !stored && !seen.contains(&p) {
                    seen.push(p);
                    searches.push((w, *c));
                }
            }
        }
    }
    searches
}

/// The beds of the pending cases, by (work, case index): the bed spec where the case
/// prepares one (a packing target resolved), and the pour of every one.
#[derive(Default)]
struct Beds {
    spec: HashMap<(usize, usize), BedSpec>,
    pour: HashMap<(usize, usize), Pour>,
}

/// What the queue will do, decided before anything runs.
struct QueuePlan<'a, 'f> {
    /// Cases that copy a finished run now: (work, case, the run).
    copies: Vec<(usize, &'a Case, &'f reuse::Finished)>,
    /// The shared beds (first `beds` tasks, each after the beds it is made from), then one
    /// run of each physics, longest first.
    tasks: Vec<Task<'a>>,
    beds: usize,
    /// Cases of the same physics as a run in `tasks`: copied once it has finished.
    later: Vec<(usize, &'a Case)>,
}

/// The queue's plan, pure: of the `pending` cases (work, case), those of the same physics as
/// a finished run of their work's `finished` copy it; of the rest one of each physics runs
/// (the first, whose outputs cover the others') and the others copy it afterwards; the beds
/// that several runs in the same cache start from are prepared first.
fn plan<'a, 'f>(
    pending: &[(usize, &'a Case)],
    beds: &Beds,
    caches: &[PathBuf],
    finished: &'f [Vec<reuse::Finished>],
) -> QueuePlan<'a, 'f> {
    let pour = |w: usize, c: &Case| beds.pour[&(w, c.index)];
    let mut copies = Vec::new();
    let mut to_run: Vec<(usize, &Case)> = Vec::new();
    for &(w, c) in pending {
        match reuse::find(&finished[w], &c.scenario, pour(w, c)) {
            Some(f) => copies.push((w, c, f)),
            None => to_run.push((w, c)),
        }
    }
    let mut firsts: Vec<((usize, &Case), String)> = Vec::new();
    let mut later: Vec<(usize, &Case)> = Vec::new();
    for x in to_run {
        let k = reuse::physics_key(&x.1.scenario, pour(x.0, x.1));
        if firsts
            .iter()
            .any(|(f, fk)| *fk == k && reuse::covers(&f.1.scenario, &x.1.scenario))
        {
            later.push(x);
        } else {
            firsts.push((x, k));
        }
    }
    // Longest first (a bed's grains, and so its run's cost, grow with its thickness), so that
    // the last runs to finish are short and no worker idles long at the end.
    let mut firsts: Vec<(usize, &Case)> = firsts.into_iter().map(|x| x.0).collect();
    firsts.sort_by(|a, b| {
        b.1.scenario
            .bed
            .thickness
            .total_cmp(&a.1.scenario.bed.thickness)
    });
    // The beds several runs start from (in the same cache), first in the queue: a bed task
    // belongs to the first study that asks for it (its preparation counts in that study's
    // split).
    let mut tasks: Vec<Task> = Vec::new();
    let mut bed_task: Vec<(PathBuf, BedSpec, usize)> = Vec::new();
    let mut groups: Vec<&PathBuf> = Vec::new();
    for c in caches {
        if !groups.contains(&c) {
            groups.push(c);
        }
    }
    for cache in groups {
        let in_group: Vec<&(usize, &Case)> = firsts
            .iter()
            .filter(|(w, _)| caches[*w] == *cache)
            .collect();
        let specs: Vec<BedSpec> = in_group
            .iter()
            .filter_map(|(w, c)| beds.spec.get(&(*w, c.index)).cloned())
            .collect();
        for spec in shared_beds(&specs) {
            let owner = in_group
                .iter()
                .find(|(w, c)| {
                    beds.spec
                        .get(&(*w, c.index))
                        .is_some_and(|s| chain(s).contains(&spec))
                })
                .map_or(0, |x| x.0);
            let after = bed_tasks_of(&bed_task, cache, &chain(&spec)[1..]);
            bed_task.push((cache.clone(), spec.clone(), tasks.len()));
            tasks.push(Task {
                job: Job::Bed {
                    work: owner,
                    spec: Box::new(spec),
                },
                after,
            });
        }
    }
    let n_beds = tasks.len();
    for &(w, c) in &firsts {
        let after = beds
            .spec
            .get(&(w, c.index))
            .map_or_else(Vec::new, |s| bed_tasks_of(&bed_task, &caches[w], &chain(s)));
        tasks.push(Task {
            job: Job::Run { work: w, case: c },
            after,
        });
    }
    QueuePlan {
        copies,
        tasks,
        beds: n_beds,
        later,
    }
}

/// `f(pool, k)` for each k that `next` hands out (None: no more), on `jobs` workers, each
/// with a pool of its share of the threads; `next` is told when a task has failed, to hand
/// out no more. The first error (an interruption only if nothing else failed) once all
/// have stopped; a stop seen between tasks, with no error, is an interruption too (so the
/// callers need no check of their own: `tests/study_stop.rs`).
fn on_workers(
    jobs: usize,
    stop: &AtomicBool,
    next: &(dyn Fn(&AtomicBool) -> Option<usize> + Sync),
    f: &(dyn Fn(&rayon::ThreadPool, usize) -> Result<()> + Sync),
) -> Result<()> {
    let jobs = jobs.max(1);
    let per_job = (rayon::current_num_threads() / jobs).max(1);
    let failed = AtomicBool::new(false);
    let failure: Mutex<Option<Error>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            scope.spawn(|| {
                let r = rayon::ThreadPoolBuilder::new()
                    .num_threads(per_job)
                    .build()
                    .map_err(|e| Error::Input(format!("thread pool: {e}")))
                    .and_then(|pool| {
                        while let Some(k) = next(&failed) {
                            f(&pool, k)?;
                        }
                        Ok(())
                    });
                if let Err(e) = r {
                    let mut x = failure.lock().unwrap();
                    if x.is_none() || matches!(*x, Some(Error::Interrupted)) {
                        *x = Some(e);
                    }
                    failed.store(true, Ordering::SeqCst);
                }
            });
        }
    });
    match failure.into_inner().unwrap() {
        Some(e) => Err(e),
        None if stop.load(Ordering::SeqCst) => Err(Error::Interrupted),
        None => Ok(()),
    }
}

/// The bed tasks (of `cache`) among `beds`.
fn bed_tasks_of(tasks: &[(PathBuf, BedSpec, usize)], cache: &Path, beds: &[BedSpec]) -> Vec<usize> {
    tasks
        .iter()
        .filter(|(c, s, _)| c == cache && beds.contains(s))
        .map(|x| x.2)
        .collect()
}

/// Run `c` of `work` on `pool` into its folder; `running(true)` before, `running(false)`
/// after. Returns its summary and wall time (s). A diverged run is a result, said and kept.
fn run_case(
    work: &Work,
    c: &Case,
    cache: &Path,
    quiet: &Hooks,
    pool: &rayon::ThreadPool,
    running: impl Fn(bool),
) -> Result<(crate::output::run_folder::Summary, f64)> {
    let dir = folder::case_dir(work.out, c);
    running(true);
    let t = Instant::now();
    let r = std::fs::create_dir_all(&dir)
        .map_err(Error::io(&dir))
        .and_then(|_| pipeline::lock_folder(&dir))
        .and_then(|_lock| {
            // One run writes a case's folder at a time, and holds it while it does: a
            // `run --force` into it is refused naming this process.
            crate::files::sweep_temporaries(&dir, 0.0);
            pool.install(|| pipeline::run(&c.scenario, &dir, Some(cache), quiet))
        });
    running(false);
    let report = r?;
    if let Some(d) = &report.result.diverged {
        // The study goes on with its other cases; this one is recorded as diverged.
        (quiet.say)(&format!("{}: the run diverged: {d}", dir.display()));
    }
    Ok((report.summary, t.elapsed().as_secs_f64()))
}

/// Copy the finished run `from` as case `c` of the study in `out`.
fn copy(out: &Path, c: &Case, from: &reuse::Finished, hooks: &StudyHooks) -> Result<()> {
    let dir = folder::case_dir(out, c);
    let summary = reuse::copy_run(from, &dir, &c.scenario)?;
    (hooks.say)(&format!(
        "{} [{}]: the same physics as {}, copied",
        c.id(),
        c.label(),
        from.dir.display()
    ));
    (hooks.finished)(c, &summary, 0.0);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bed(h: f64, parent: f64, mu: f64) -> BedSpec {
        BedSpec {
            thickness: h,
            parent_thickness: parent,
            friction: mu,
            ..BedSpec::paper(h)
        }
    }

    #[test]
    fn shared_beds_are_those_two_runs_start_from_each_after_its_own_parents() {
        let mu0 = BedSpec::paper(0.08).deposition_friction;
        // Two cuts of one 8 cm parent, a friction change of it, and one bed alone.
        let specs = [
            bed(0.02, 0.08, mu0),
            bed(0.04, 0.08, mu0),
            bed(0.08, 0.0, 0.2),
            bed(0.01, 0.0, mu0),
        ];
        let shared = shared_beds(&specs);
        assert_eq!(shared, vec![bed(0.08, 0.0, mu0)]);
        // The same bed twice is shared, and comes after its parent.
        let specs = [bed(0.02, 0.08, mu0), bed(0.02, 0.08, mu0)];
        assert_eq!(
            shared_beds(&specs),
            vec![bed(0.08, 0.0, mu0), bed(0.02, 0.08, mu0)]
        );
        // No bed at all (the bare plate) is no bed to share.
        assert!(shared_beds(&[bed(0.0, 0.0, mu0), bed(0.0, 0.0, mu0)]).is_empty());
    }

    /// `tiny`'s study of tests/common: beds cut from a 1.5 cm parent in a small cylinder.
    fn tiny(thicknesses: &str) -> Vec<Case> {
        let spec = crate::study::spec::StudySpec::from_toml(&format!(
            r#"base = "paper"
[set]
"container.radius" = 0.03
"bed.parent_thickness" = 0.015
[sweep]
"bed.thickness" = {thicknesses}
"#
        ))
        .unwrap();
        spec.expand(Path::new(".")).unwrap()
    }

    fn beds_of<'a>(works: &[&'a [Case]]) -> (Vec<(usize, &'a Case)>, Beds) {
        let mut beds = Beds::default();
        let mut pending = Vec::new();
        for (w, cases) in works.iter().enumerate() {
            for c in *cases {
                let spec = c.scenario.bed_spec();
                beds.pour.insert((w, c.index), Pour::of(&spec));
                beds.spec.insert((w, c.index), spec);
                pending.push((w, c));
            }
        }
        (pending, beds)
    }

    fn thickness(t: &Task) -> f64 {
        match &t.job {
            Job::Bed { spec, .. } => spec.thickness,
            Job::Run { case, .. } => case.scenario.bed.thickness,
        }
    }

    #[test]
    fn the_plan_prepares_shared_beds_first_runs_each_physics_once_longest_first_and_copies_finished_runs()
     {
        let (a, b) = (tiny("[0.008, 0.015]"), tiny("[0.008, 0.012]"));
        let (pending, beds) = beds_of(&[&a, &b]);
        let cache = vec![PathBuf::from("c"), PathBuf::from("c")];
        let none: Vec<Vec<reuse::Finished>> = vec![vec![], vec![]];
        let p = plan(&pending, &beds, &cache, &none);
        assert!(p.copies.is_empty());
        // The 1.5 cm parent three runs start from, once, first; then the three physics,
        // longest first, each after the parent; b's 0.8 cm case is a's, copied afterwards.
        assert_eq!(p.beds, 1);
        let h: Vec<f64> = p.tasks.iter().map(thickness).collect();
        assert_eq!(h, [0.015, 0.015, 0.012, 0.008]);
        assert!(p.tasks[1..].iter().all(|t| t.after == [0]));
        assert!(matches!(p.tasks[0].job, Job::Bed { work: 0, .. }));
        assert_eq!(p.later.len(), 1);
        assert_eq!(
            (p.later[0].0, p.later[0].1.scenario.bed.thickness),
            (1, 0.008)
        );
        // In caches of their own, no bed is shared across the studies: a's two runs share
        // the parent in a's cache; b's 1.2 cm run is alone in its cache.
        let own = vec![PathBuf::from("a"), PathBuf::from("b")];
        let p = plan(&pending, &beds, &own, &none);
        assert_eq!(p.beds, 1);
        assert!(matches!(p.tasks[0].job, Job::Bed { work: 0, .. }));
        let b12 = p.tasks.iter().find(|t| thickness(t) == 0.012).unwrap();
        assert!(b12.after.is_empty());
        // A finished run of the same physics in b's pool: b's 1.2 cm case copies it, and no
        // longer runs.
        let done = reuse::Finished {
            key: reuse::physics_key(&b[1].scenario, beds.pour[&(1, 1)]),
            scenario: b[1].scenario.clone(),
            dir: PathBuf::from("elsewhere/case-001"),
        };
        let pools = vec![vec![], vec![done]];
        let p = plan(&pending, &beds, &cache, &pools);
        assert_eq!(p.copies.len(), 1);
        assert_eq!((p.copies[0].0, p.copies[0].1.index), (1, 1));
        assert_eq!(p.copies[0].2.dir, PathBuf::from("elsewhere/case-001"));
        let runs = p.tasks.iter().filter(|t| matches!(t.job, Job::Run { .. }));
        assert!(runs.map(thickness).all(|h| h != 0.012));
        assert_eq!(p.later.len(), 1);
    }
}
