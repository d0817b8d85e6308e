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

/// The C library's version where it is glibc (the four-lane passes' tests require the version they
/// were written from before they insist that the fast path is in use).
#[cfg(test)]
#[allow(unsafe_code)] // glibc's version query: no arguments, a static string
pub(crate) fn glibc_version() -> Option<String> {
    #[cfg(target_env = "gnu")]
    {
        unsafe extern "C" {
            fn gnu_get_libc_version() -> *const core::ffi::c_char;
        }
        // SAFETY: glibc returns a static NUL-terminated string.
        let v = unsafe { core::ffi::CStr::from_ptr(gnu_get_libc_version()) };
        Some(v.to_string_lossy().into_owned())
    }
    #[cfg(not(target_env = "gnu"))]
    None
}
