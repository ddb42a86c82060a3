//! Reading C arguments: a string as UTF-8, a fixed array of doubles (`RDK_E_NULL` for NULL,
//! `RDK_E_ARGUMENT` for a string that is not UTF-8).

use std::ffi::{c_char, CStr};

use crate::codes::{RDK_E_ARGUMENT, RDK_E_NULL};
use crate::error::{fail, Failure};

/// The C string `s` as UTF-8.
///
/// # Safety
/// `s` is NULL or a NUL-terminated string.
pub(crate) unsafe fn str_arg<'a>(s: *const c_char, what: &'static str) -> Result<&'a str, Failure> {
    if s.is_null() {
        return Err(fail(RDK_E_NULL, what));
    }
    // SAFETY: non-NULL and NUL-terminated, by the caller's contract.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map_err(|_| fail(RDK_E_ARGUMENT, "a string argument is not UTF-8"))
}

/// Copies `N` doubles from a C array.
///
/// # Safety
/// `p` is NULL or points at `N` readable doubles.
pub(crate) unsafe fn array_arg<const N: usize>(
    p: *const f64,
    what: &'static str,
) -> Result<[f64; N], Failure> {
    if p.is_null() {
        return Err(fail(RDK_E_NULL, what));
    }
    // SAFETY: the caller's contract.
    Ok(unsafe { std::ptr::read_unaligned(p.cast::<[f64; N]>()) })
}
