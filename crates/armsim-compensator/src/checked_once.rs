//! A fast path used only once a check at its first use has found it equal to the code it replaces
//! (the four-lane tanh passes, [`crate::tanh4`] and [`crate::tanhf4`]): the check runs once per
//! process, and its answer stands.

use std::sync::atomic::{AtomicU8, Ordering};

const UNKNOWN: u8 = 0;
const FAST: u8 = 1;
const SCALAR: u8 = 2;

/// Whether a fast path is in use here, from `check` at first use.
pub(crate) struct CheckedOnce {
    state: AtomicU8,
    check: fn() -> bool,
}

impl CheckedOnce {
    /// A fast path that `check` (true: equal, usable) decides on at its first use.
    pub(crate) const fn new(check: fn() -> bool) -> Self {
        CheckedOnce {
            state: AtomicU8::new(UNKNOWN),
            check,
        }
    }

    /// Whether the fast path is in use (the check runs at the first call; two threads racing at
    /// the first call both run it, and both find the same).
    #[inline]
    pub(crate) fn in_use(&self) -> bool {
        match self.state.load(Ordering::Relaxed) {
            UNKNOWN => {
                let fast = (self.check)();
                let state = if fast { FAST } else { SCALAR };
                self.state.store(state, Ordering::Relaxed);
                fast
            }
            s => s == FAST,
        }
    }
}
