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

/// Whether the flag of this thread's `scope` is raised (false outside any scope).
pub fn requested() -> bool {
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
