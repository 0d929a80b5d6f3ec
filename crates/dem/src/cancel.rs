//! Stopping a long computation that has no progress callback of its own (the collisions of
//! a damping calibration, run deep inside a scenario's set-up): the caller names a flag for
//! the work it runs on this thread (`scope`), and the loops look at it (`requested`).

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};

thread_local! {
    /// The flag of the innermost `scope` on this thread.
    static FLAG: Cell<Option<*const AtomicBool>> = const { Cell::new(None) };
}

/// Run `f` on this thread with `flag` as its stop: a loop inside that asks `requested()`
/// ends once the flag is raised (a signal handler's, say).
pub fn scope<R>(flag: &AtomicBool, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<*const AtomicBool>);
    impl Drop for Restore {
        fn drop(&mut self) {
            FLAG.with(|c| c.set(self.0));
        }
    }
    let _restore = Restore(FLAG.with(|c| c.replace(Some(flag as *const AtomicBool))));
    f()
}

/// The process's own stop (a command line's signal flag), seen by every thread: the
/// threads of a pool (heaps poured side by side, a study's workers) have no `scope` of the
/// caller's, and a signal must end their calibrations too. Set once; a library caller that
/// runs several computations with their own stops (Python) leaves it unset and uses `scope`.
static GLOBAL: std::sync::OnceLock<&'static AtomicBool> = std::sync::OnceLock::new();

/// Make `flag` the process's stop, seen by `requested` on every thread (the first call wins).
pub fn set_global(flag: &'static AtomicBool) {
    let _ = GLOBAL.set(flag);
}

/// Whether the process's stop, or the flag of this thread's `scope`, is raised (false outside
/// any scope with no process stop set).
pub fn requested() -> bool {
    if GLOBAL.get().is_some_and(|f| f.load(Ordering::Relaxed)) {
        return true;
    }
    FLAG.with(|c| {
        // SAFETY: the pointer is set only by `scope`, from a reference that outlives the
        // call of `f` it was set for, and `Restore` puts the previous value back when that
        // call ends (or unwinds): no pointer outlives its flag.
        c.get()
            .is_some_and(|p| unsafe { (*p).load(Ordering::Relaxed) })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scope_sees_its_flag_and_restores_the_outer_one() {
        let outer = AtomicBool::new(false);
        let inner = AtomicBool::new(true);
        assert!(!requested());
        scope(&outer, || {
            assert!(!requested());
            scope(&inner, || assert!(requested()));
            assert!(!requested());
            outer.store(true, Ordering::SeqCst);
            assert!(requested());
        });
        assert!(!requested());
    }
}
