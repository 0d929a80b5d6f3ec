//! The blocks of grains shared out among the threads once per step: each thread gets one
//! contiguous run of them (the caller the first) and does those blocks in every pass of the
//! step (kick and drift, forces, gather), so that a block's data stays in one core's caches;
//! a thread done with its own takes the others' from their far end, so a late thread costs no
//! balance. The threads are the caller and its `crew`, which stays awake between passes.
//!
//! Why: rayon's splitting moved blocks between cores every pass and gave 1.65-1.71x on two
//! threads where two independent runs give 1.9-2.0x (results/code-comments-2026-12-21.md).
//!
//! The shares follow the work of the last evaluation (listed pairs read, plus the grains). The
//! work done for a block does not depend on the thread that does it, so results stay
//! bit-identical for any number of threads.

use std::ops::Range;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Contiguous runs of `weights.len()` blocks, one per thread (some may be empty), of nearly
/// equal total weight.
pub(crate) fn shares(weights: &[u64], threads: usize) -> Vec<Range<usize>> {
    let threads = threads.max(1);
    let total: u64 = weights.iter().sum();
    let mut out = Vec::with_capacity(threads);
    let (mut start, mut acc) = (0, 0u64);
    for t in 1..=threads {
        // The share ends at the first block whose end passes t / threads of the weight.
        let goal = total as u128 * t as u128 / threads as u128;
        let mut end = start;
        while end < weights.len() && ((acc + weights[end] / 2) as u128) < goal {
            acc += weights[end];
            end += 1;
        }
        if t == threads {
            end = weights.len();
        }
        out.push(start..end);
        start = end;
    }
    out
}

/// `f(item)` for every block's item, each thread first taking its own share of the blocks
/// from the front, then, when it is done, the others' from the back (a thread may start late).
/// Results in block order.
pub(crate) fn for_each_block<T: Send, R: Send>(
    mode: super::Parallel,
    shares: &[Range<usize>],
    items: Vec<T>,
    f: impl Fn(T) -> R + Sync,
) -> Vec<R> {
    if shares.len() <= 1 || items.len() <= 1 {
        return items.into_iter().map(f).collect();
    }
    assert_eq!(shares.len(), rayon::current_num_threads());
    assert_eq!(shares.last().map(|r| r.end), Some(items.len()));
    let slots: Vec<Mutex<Option<T>>> = items.into_iter().map(|p| Mutex::new(Some(p))).collect();
    let results: Vec<Mutex<Option<R>>> = slots.iter().map(|_| Mutex::new(None)).collect();
    // Each share's blocks not yet taken: (first, end) packed in one word.
    let pack = |r: &Range<usize>| (r.start as u64) << 32 | r.end as u64;
    let left: Vec<AtomicU64> = shares.iter().map(|r| AtomicU64::new(pack(r))).collect();
    let take = |share: &AtomicU64, front: bool| -> Option<usize> {
        let mut now = share.load(Ordering::Acquire);
        loop {
            let (first, end) = ((now >> 32) as usize, (now & 0xffff_ffff) as usize);
            if first >= end {
                return None;
            }
            let (b, next) = if front {
                (first, first + 1..end)
            } else {
                (end - 1, first..end - 1)
            };
            match share.compare_exchange_weak(now, pack(&next), Ordering::AcqRel, Ordering::Acquire)
            {
                Ok(_) => return Some(b),
                Err(v) => now = v,
            }
        }
    };
    let run = |b: usize| {
        let item = slots[b].lock().unwrap().take().unwrap();
        *results[b].lock().unwrap() = Some(f(item));
    };
    let n = shares.len();
    let worker = |me: usize| {
        while let Some(b) = take(&left[me], true) {
            run(b);
        }
        for other in (1..n).map(|d| (me + d) % n) {
            while let Some(b) = take(&left[other], false) {
                run(b);
            }
        }
    };
    // Share 0 on the calling thread (the same one every step), share t on its crew's helper t
    // (`crew`) or on a rayon task, or on whoever is done first.
    match mode {
        super::Parallel::Crew => super::crew::run(n, &worker),
        super::Parallel::Rayon => {
            let worker = &worker;
            rayon::scope(|s| {
                for t in 1..n {
                    s.spawn(move |_| worker(t));
                }
                worker(0);
            });
        }
    }
    results
        .into_iter()
        .map(|r| r.into_inner().unwrap().unwrap())
        .collect()
}

/// `s` cut at the ascending `ends` (the last one `s.len()`).
pub(crate) fn split_mut<'a, T>(mut s: &'a mut [T], ends: &[usize]) -> Vec<&'a mut [T]> {
    let mut at = 0;
    ends.iter()
        .map(|&e| {
            let (head, rest) = std::mem::take(&mut s).split_at_mut(e - at);
            s = rest;
            at = e;
            head
        })
        .collect()
}

/// `s` cut at the ascending `ends` (the last one `s.len()`).
pub(crate) fn split<'a, T>(s: &'a [T], ends: &[usize]) -> Vec<&'a [T]> {
    let mut at = 0;
    ends.iter()
        .map(|&e| {
            let head = &s[at..e];
            at = e;
            head
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_the_blocks_in_order_and_balance_the_weight() {
        let w = [5, 1, 1, 1, 1, 1, 10, 1, 1, 2, 2, 2, 2, 2, 2, 2];
        for threads in 1..=5 {
            let s = shares(&w, threads);
            assert_eq!(s.len(), threads);
            assert_eq!(s[0].start, 0);
            assert_eq!(s[threads - 1].end, w.len());
            for p in s.windows(2) {
                assert_eq!(p[0].end, p[1].start);
            }
            let total: u64 = w.iter().sum();
            let heaviest = w.iter().max().unwrap();
            for r in &s {
                let got: u64 = w[r.clone()].iter().sum();
                // Within one block of an equal share.
                assert!(
                    got.abs_diff(total / threads as u64) <= *heaviest,
                    "{threads} threads: {s:?}"
                );
            }
        }
        assert_eq!(shares(&[], 2), vec![0..0, 0..0]);
        let one = shares(&[3], 2);
        assert_eq!((one[0].start, one[1].end, one[0].end), (0, 1, one[1].start));
    }

    #[test]
    fn every_block_runs_once_and_results_come_in_block_order() {
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let nb = 23;
            let s = shares(&vec![1; nb], threads);
            let ran = Mutex::new(Vec::new());
            for mode in [super::super::Parallel::Crew, super::super::Parallel::Rayon] {
                ran.lock().unwrap().clear();
                let got = pool.install(|| {
                    for_each_block(mode, &s, (0..nb).collect(), |b| {
                        ran.lock().unwrap().push(b);
                        10 * b
                    })
                });
                assert_eq!(got, (0..nb).map(|b| 10 * b).collect::<Vec<_>>());
                let mut ran = ran.lock().unwrap().clone();
                ran.sort();
                assert_eq!(
                    ran,
                    (0..nb).collect::<Vec<_>>(),
                    "{threads} threads, {mode:?}"
                );
            }
        }
    }
}
