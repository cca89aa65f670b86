//! Checked conversions of the C arguments of the FMI functions into safe Rust
//! values: the only place where the layer turns master pointers into
//! references. NULL is detected here and never dereferenced; everything else
//! relies on the FMI 2.0 pointer contract, stated once per function below.
//!
//! Output arrays become `&mut [T]`: the element types are plain C values
//! (`fmi2Real`, `fmi2Integer`, `fmi2Boolean`, `fmi2String`, `fmi2Byte`) that
//! the master owns, and the layer only writes them.

use std::ffi::{c_char, CStr};
use std::str::Utf8Error;

use fmi_sys::fmi2::{fmi2CallbackFunctions, fmi2Component};
use fmu_model::CoSimModel;

use crate::error::Fmi2Error;
use crate::instance::Instance;

/// Why a C string was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum StrError {
    /// The pointer is NULL.
    #[error("NULL")]
    Null,
    /// The bytes are not UTF-8.
    #[error("not UTF-8 ({0})")]
    NotUtf8(Utf8Error),
}

/// The instance behind a component; `None` if `c` is NULL.
///
/// # Safety
///
/// `c` is NULL or was returned by [`crate::functions::instantiate`] for this
/// `M` and not yet freed, and no other reference to that instance is alive
/// during `'a` (FMI 2.0 section 2.1.5: calls on one instance are not
/// concurrent).
pub unsafe fn instance<'a, M: CoSimModel>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    // SAFETY: non-NULL components point to a live, exclusively used
    // `Instance<M>` (this function's contract); `as_mut` handles NULL.
    unsafe { c.cast::<Instance<M>>().as_mut() }
}

/// The master's callback functions; `None` if `p` is NULL.
///
/// # Safety
///
/// `p` is NULL or points to an `fmi2CallbackFunctions` valid for `'a`.
pub unsafe fn callbacks<'a>(p: *const fmi2CallbackFunctions) -> Option<&'a fmi2CallbackFunctions> {
    // SAFETY: non-NULL `p` points to a valid struct (this function's
    // contract); `as_ref` handles NULL.
    unsafe { p.as_ref() }
}

/// A C string as `&str`.
///
/// # Safety
///
/// `p` is NULL or points to a NUL-terminated string that stays valid and
/// unchanged during `'a`.
pub unsafe fn c_str<'a>(p: *const c_char) -> Result<&'a str, StrError> {
    if p.is_null() {
        return Err(StrError::Null);
    }
    // SAFETY: non-NULL and NUL-terminated, valid for `'a` (this function's
    // contract).
    let s = unsafe { CStr::from_ptr(p) };
    s.to_str().map_err(StrError::NotUtf8)
}

/// The `n` elements at `p` (an input array); NULL is refused as
/// `"{what} is NULL"` unless `n == 0`.
///
/// # Safety
///
/// `p` is NULL or points to `n` initialised elements that stay valid and
/// unchanged during `'a` (FMI 2.0 section 2.1.7: arrays come with their
/// length).
pub unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], Fmi2Error> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        Err(Fmi2Error::refused(format!("{what} is NULL")))
    } else {
        // SAFETY: non-NULL, `n` valid elements for `'a` (this function's
        // contract); the master's arrays are aligned C arrays.
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// The `n` elements at `p` (an output array); NULL is refused as
/// `"{what} is NULL"` unless `n == 0`.
///
/// # Safety
///
/// `p` is NULL or points to `n` elements valid for reads and writes and not
/// accessed through any other pointer during `'a`.
pub unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Fmi2Error> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        Err(Fmi2Error::refused(format!("{what} is NULL")))
    } else {
        // SAFETY: non-NULL, `n` writable elements used by nobody else during
        // `'a` (this function's contract).
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// The single value at `p` (an output or in-out argument); NULL is refused
/// as `"{what} is NULL"`.
///
/// # Safety
///
/// `p` is NULL or points to one value valid for reads and writes and not
/// accessed through any other pointer during `'a`.
pub unsafe fn out<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T, Fmi2Error> {
    // SAFETY: non-NULL `p` is valid and unaliased (this function's contract);
    // `as_mut` handles NULL.
    unsafe { p.as_mut() }.ok_or_else(|| Fmi2Error::refused(format!("{what} is NULL")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_and_bad_utf8_strings_are_refused() {
        // SAFETY: NULL, or C string literals (static, NUL-terminated).
        unsafe {
            assert_eq!(c_str(std::ptr::null()), Err(StrError::Null));
            assert_eq!(c_str(c"héllo".as_ptr()), Ok("héllo"));
            assert!(matches!(
                c_str(c"\xff\xfe".as_ptr()),
                Err(StrError::NotUtf8(_))
            ));
        }
    }

    #[test]
    fn arrays_are_refused_only_when_null_with_elements() {
        let data = [1.0, 2.0];
        let mut buf = [0i32; 3];
        // SAFETY: NULL, or pointers to the local arrays with their lengths.
        unsafe {
            assert_eq!(slice(data.as_ptr(), 2, "vr").unwrap(), &data);
            assert!(slice::<f64>(std::ptr::null(), 0, "vr").unwrap().is_empty());
            assert_eq!(
                slice::<f64>(std::ptr::null(), 1, "vr")
                    .unwrap_err()
                    .message(),
                "vr is NULL"
            );
            slice_mut(buf.as_mut_ptr(), 3, "value").unwrap()[2] = 7;
            assert!(slice_mut::<i32>(std::ptr::null_mut(), 2, "value").is_err());
            *out(&mut buf[0], "size").unwrap() = 5;
            assert_eq!(
                out::<usize>(std::ptr::null_mut(), "size")
                    .unwrap_err()
                    .message(),
                "size is NULL"
            );
            assert!(callbacks(std::ptr::null()).is_none());
            assert!(instance::<crate::test_model::Tank>(std::ptr::null_mut()).is_none());
        }
        assert_eq!(buf, [5, 0, 7]);
    }
}
