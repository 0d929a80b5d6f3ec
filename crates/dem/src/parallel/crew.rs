//! Helper threads that stay awake between the passes of a step.
//!
//! Why not rayon here: a step has three short parallel passes, and a rayon worker that runs out
//! of work sleeps within tens of microseconds; waking it again is a futex call, and on 2
//! threads that waiting was the whole shortfall from 2x (results/code-comments-2026-12-21.md).
//! These helpers spin for a while (`SPINS`) before they park, and a pass never waits for a
//! helper that has not started: the caller claims the helper's turn itself and does its blocks
//! (`team::for_each_block`).
//!
//! A crew belongs to the thread that calls (thread-local), with one helper fewer than the
//! threads of the caller's rayon pool, so `World::step` keeps meaning "this many threads".

use std::cell::{RefCell, UnsafeCell};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;

/// A pass: called with the index of the thread running it (0 for the caller).
type Job = dyn Fn(usize) + Sync + 'static;

/// How long an idle helper spins before it parks (about 0.1-0.3 ms).
const SPINS: u32 = 1 << 12;

/// One word per cache line: each helper's counters are written by it and the caller only.
#[repr(align(64))]
#[derive(Default)]
struct Line(AtomicU64);

struct Shared {
    /// Bumped by the caller for every pass.
    epoch: AtomicU64,
    /// The pass of the current epoch; written before the epoch is bumped, read by a helper
    /// only once it has claimed the epoch (and the caller waits for that helper before the
    /// job goes out of scope).
    job: UnsafeCell<Option<*const Job>>,
    /// Per helper, the last epoch claimed (by the helper, or by the caller in its place).
    claimed: Vec<Line>,
    /// Per helper, the last epoch it finished.
    done: Vec<Line>,
    /// What a helper's pass panicked with, handed to the caller.
    panic: Mutex<Option<Box<dyn std::any::Any + Send>>>,
    quit: AtomicBool,
    sleepers: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

// SAFETY: `job` is written only by the caller between passes, and read by a helper only after
// it observed (Acquire) the epoch published (Release) after the write; see `Crew::run`.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

pub(crate) struct Crew {
    shared: Arc<Shared>,
    helpers: Vec<JoinHandle<()>>,
}

impl Crew {
    fn new(helpers: usize) -> Self {
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            job: UnsafeCell::new(None),
            claimed: (0..helpers).map(|_| Line::default()).collect(),
            done: (0..helpers).map(|_| Line::default()).collect(),
            panic: Mutex::new(None),
            quit: AtomicBool::new(false),
            sleepers: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let handles = (0..helpers)
            .map(|i| {
                let sh = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("dem-crew-{}", i + 1))
                    .spawn(move || helper(&sh, i))
                    .expect("spawn a crew thread")
            })
            .collect();
        Self {
            shared,
            helpers: handles,
        }
    }

    /// Runs `job(0)` here and `job(i)` on helper i (1-based) if it starts in time; returns
    /// when every started call has returned. A helper that has not started when the caller is
    /// done is not waited for: its turn is claimed and skipped (the job's own work division
    /// must cover it, as `team::for_each_block`'s does).
    fn run(&self, job: &(dyn Fn(usize) + Sync)) {
        let sh = &*self.shared;
        // SAFETY: no helper reads `job` now: each finished or skipped the previous epoch.
        // The lifetime is erased; this call does not return before every helper that claimed
        // the epoch is done with it.
        unsafe {
            let p: *const Job = std::mem::transmute::<&(dyn Fn(usize) + Sync), &'static Job>(job);
            *sh.job.get() = Some(p);
        }
        let e = sh.epoch.fetch_add(1, Ordering::SeqCst) + 1;
        if sh.sleepers.load(Ordering::SeqCst) > 0 {
            let _g = sh.lock.lock().unwrap();
            sh.wake.notify_all();
        }
        // The caller's own part may panic: the helpers must be done with the job first.
        let own = catch_unwind(AssertUnwindSafe(|| job(0)));
        for (c, d) in sh.claimed.iter().zip(&sh.done) {
            // Claim the turn of a helper that has not started; else wait for it.
            if c.0
                .compare_exchange(e - 1, e, Ordering::AcqRel, Ordering::Acquire)
                .is_err()
            {
                while d.0.load(Ordering::Acquire) != e {
                    std::hint::spin_loop();
                }
            }
        }
        let theirs = sh.panic.lock().unwrap().take();
        if let Some(p) = own.err().or(theirs) {
            std::panic::resume_unwind(p);
        }
    }
}

impl Drop for Crew {
    fn drop(&mut self) {
        self.shared.quit.store(true, Ordering::SeqCst);
        {
            let _g = self.shared.lock.lock().unwrap();
            self.shared.wake.notify_all();
        }
        for h in self.helpers.drain(..) {
            let _ = h.join();
        }
    }
}

fn helper(sh: &Shared, i: usize) {
    let mut seen = 0u64;
    loop {
        let mut spins = 0u32;
        let e = loop {
            let e = sh.epoch.load(Ordering::Acquire);
            if e != seen {
                break e;
            }
            if sh.quit.load(Ordering::Acquire) {
                return;
            }
            spins += 1;
            if spins < SPINS {
                std::hint::spin_loop();
                continue;
            }
            let g = sh.lock.lock().unwrap();
            sh.sleepers.fetch_add(1, Ordering::SeqCst);
            let g = sh
                .wake
                .wait_while(g, |_| {
                    sh.epoch.load(Ordering::SeqCst) == seen && !sh.quit.load(Ordering::SeqCst)
                })
                .unwrap();
            sh.sleepers.fetch_sub(1, Ordering::SeqCst);
            drop(g);
            spins = 0;
        };
        seen = e;
        // Run this epoch's pass unless the caller already claimed it.
        if sh.claimed[i]
            .0
            .compare_exchange(e - 1, e, Ordering::AcqRel, Ordering::Acquire)
            .is_ok()
        {
            // SAFETY: claimed, so the caller waits for `done` before the job's scope ends.
            let job = unsafe { (*sh.job.get()).expect("a job with the epoch") };
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| unsafe { (*job)(i + 1) })) {
                sh.panic.lock().unwrap().get_or_insert(p);
            }
            sh.done[i].0.store(e, Ordering::Release);
        }
    }
}

thread_local! {
    static CREW: RefCell<Option<Crew>> = const { RefCell::new(None) };
}

/// `job(t)` for t in 0..threads (`threads` = the current rayon pool's), t = 0 here and the
/// others on this thread's crew where they start in time (see `Crew::run`).
pub(crate) fn run(threads: usize, job: &(dyn Fn(usize) + Sync)) {
    if threads <= 1 {
        job(0);
        return;
    }
    CREW.with(|c| {
        let mut c = c.borrow_mut();
        if c.as_ref().map(|c| c.helpers.len() + 1) != Some(threads) {
            *c = None;
            *c = Some(Crew::new(threads - 1));
        }
        c.as_ref().expect("a crew").run(job);
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicU64, AtomicUsize};

    #[test]
    fn every_pass_runs_on_the_caller_and_on_the_helpers_that_start() {
        for threads in [1, 2, 3] {
            let mut helped = 0;
            for pass in 0..2000 {
                let calls = AtomicUsize::new(0);
                let seen = Mutex::new(Vec::new());
                run(threads, &|t| {
                    calls.fetch_add(1, Ordering::Relaxed);
                    seen.lock().unwrap().push(t);
                    // Passes of ~20 us, as a block of grains; now and then a long one, so
                    // that the helpers park and wake.
                    let t0 = std::time::Instant::now();
                    while t0.elapsed() < std::time::Duration::from_micros(20) {
                        std::hint::spin_loop();
                    }
                    if pass % 500 == 0 {
                        std::thread::sleep(std::time::Duration::from_millis(2));
                    }
                });
                let mut seen = seen.into_inner().unwrap();
                seen.sort();
                seen.dedup();
                // The caller always; each helper at most once.
                assert_eq!(seen[0], 0);
                assert!(seen.iter().all(|&t| t < threads));
                assert!(calls.load(Ordering::Relaxed) <= threads);
                helped += (seen.len() > 1) as usize;
            }
            // Awake helpers take their turns. Not in every pass: a helper may be descheduled
            // (other tests or programs run beside this one: on a loaded 2-core machine as few
            // as 8 % of the passes were shared), or parked after a long pass.
            if threads > 1 {
                assert!(
                    helped > 20,
                    "{threads} threads: {helped} of 2000 passes shared"
                );
            }
        }
    }

    /// The protocol under Miri (`cargo +nightly miri test -p dem --lib crew`), which checks
    /// every access for data races and every pointer for use after its lifetime: each pass
    /// borrows the caller's stack (the job's lifetime is erased to hand it to the helpers),
    /// writes what its thread owns, and is gone when `run` returns; the next pass borrows
    /// anew. Passes are short and parks happen (a sleep now and then), so that helpers claim,
    /// skip and wake. Outside Miri it runs as an ordinary test.
    #[test]
    fn passes_borrow_the_callers_stack_and_write_disjoint_data() {
        let passes = if cfg!(miri) { 40 } else { 400 };
        for threads in [2, 3] {
            for pass in 0..passes {
                // A fresh borrow each pass: a helper still using it after `run` returned
                // would read freed memory.
                let input: Vec<u64> = (0..threads as u64).map(|t| t + pass as u64).collect();
                let out: Vec<AtomicU64> = (0..threads).map(|_| AtomicU64::new(0)).collect();
                let mut owned = vec![0u64; threads];
                let cells: Vec<std::sync::Mutex<&mut u64>> =
                    owned.iter_mut().map(std::sync::Mutex::new).collect();
                run(threads, &|t| {
                    out[t].store(input[t] * 2, Ordering::Relaxed);
                    **cells[t].lock().unwrap() = input[t] + 1;
                    if pass % 13 == 0 {
                        std::thread::sleep(std::time::Duration::from_micros(50));
                    }
                });
                drop(cells);
                // The caller's share always ran; a helper's ran once or was skipped.
                assert_eq!(out[0].load(Ordering::Relaxed), 2 * pass as u64);
                assert_eq!(owned[0], pass as u64 + 1);
                for t in 1..threads {
                    let o = out[t].load(Ordering::Relaxed);
                    assert!(o == 0 || o == 2 * input[t], "thread {t}: {o}");
                    assert!(owned[t] == 0 || owned[t] == input[t] + 1);
                }
                drop(input);
            }
        }
    }

    #[test]
    fn a_panic_in_a_helper_reaches_the_caller() {
        let r = std::panic::catch_unwind(|| {
            for _ in 0..200 {
                run(2, &|t| {
                    if t == 1 {
                        panic!("helper fails");
                    }
                    std::thread::sleep(std::time::Duration::from_micros(300));
                });
            }
        });
        let msg = r
            .expect_err("the helper's panic")
            .downcast::<&str>()
            .map(|m| *m);
        assert_eq!(msg.ok(), Some("helper fails"));
        // The crew still works afterwards.
        let calls = AtomicUsize::new(0);
        run(2, &|_| {
            calls.fetch_add(1, Ordering::Relaxed);
        });
        assert!(calls.load(Ordering::Relaxed) >= 1);
    }
}
