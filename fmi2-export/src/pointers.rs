//! Slices and strings from the master's C pointers, checked for NULL: shared by both C layers
//! and the FMU-state bodies.

use std::ffi::{CStr, c_char};

use crate::instance::{Failure, fail};

/// A slice from a C array; `n == 0` accepts null; a null pointer with `n > 0` is an error.
///
/// # Safety
/// A non-null `p` must point to `n` valid elements.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], Failure> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        fail(format!("{what} is NULL but n = {n}"))
    } else {
        // SAFETY: non-null and, per the caller's contract, n valid elements.
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// Mutable counterpart of [`slice`].
///
/// # Safety
/// A non-null `p` must point to `n` writable elements.
pub(crate) unsafe fn slice_mut<'a, T>(
    p: *mut T,
    n: usize,
    what: &str,
) -> Result<&'a mut [T], Failure> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        fail(format!("{what} is NULL but n = {n}"))
    } else {
        // SAFETY: non-null and, per the caller's contract, n writable elements.
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// A C string argument as UTF-8, `None` for null.
///
/// # Safety
/// A non-null `s` must be NUL-terminated.
pub(crate) unsafe fn text<'a>(s: *const c_char) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        // SAFETY: non-null and NUL-terminated per the caller's contract.
        unsafe { CStr::from_ptr(s) }.to_str().ok()
    }
}
