//! Failures and how they cross the ABI: the caller's `rdk_error`, the message writer for the
//! fixed C buffers, the `Failure` of an argument or of the SDK, the `catch_unwind` guard, the
//! reports into an `rdk_error` or a NULL handle, and the name and message of a code.

use std::ffi::c_char;
use std::fmt::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};

use rangedik_client::Error;

use crate::codes::{
    RDK_E_ARGUMENT, RDK_E_BUSY, RDK_E_IPC, RDK_E_NOTHING_IN_FLIGHT, RDK_E_NOT_SERVING, RDK_E_NULL,
    RDK_E_PANIC, RDK_E_PROTOCOL, RDK_E_REFUSED, RDK_E_TIMEOUT, RDK_MESSAGE_LEN, RDK_OK,
    RDK_PENDING,
};

/// An error from connect or open: a code (`RDK_E_*`, 0 on success) and a NUL-terminated message.
/// Declare it on the stack; [`rdk_error_message`] reads it.
#[repr(C)]
pub struct rdk_error {
    /// `RDK_OK` or an `RDK_E_*` code.
    pub code: i32,
    /// The message, NUL-terminated (empty on success).
    pub message: [c_char; RDK_MESSAGE_LEN],
}

/// Writes formatted text into a fixed C buffer, truncating, always NUL-terminated; allocates
/// nothing.
struct MessageWriter<'a> {
    buffer: &'a mut [c_char; RDK_MESSAGE_LEN],
    len: usize,
}

impl std::fmt::Write for MessageWriter<'_> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        for &b in s.as_bytes() {
            if self.len + 1 >= RDK_MESSAGE_LEN {
                break;
            }
            self.buffer[self.len] = b as c_char;
            self.len += 1;
        }
        self.buffer[self.len] = 0;
        Ok(())
    }
}

pub(crate) fn write_message(buffer: &mut [c_char; RDK_MESSAGE_LEN], args: std::fmt::Arguments<'_>) {
    buffer[0] = 0;
    let mut w = MessageWriter { buffer, len: 0 };
    let _ = w.write_fmt(args);
}

/// A failure: its code and message.
pub(crate) struct Failure {
    pub(crate) code: i32,
    pub(crate) message: FailureText,
}

pub(crate) enum FailureText {
    Static(&'static str),
    Sdk(Error),
}

impl std::fmt::Display for FailureText {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Static(s) => f.write_str(s),
            Self::Sdk(e) => write!(f, "{e}"),
        }
    }
}

pub(crate) fn fail(code: i32, message: &'static str) -> Failure {
    Failure {
        code,
        message: FailureText::Static(message),
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        let code = match e {
            Error::Ipc(_) => RDK_E_IPC,
            Error::Timeout(_) => RDK_E_TIMEOUT,
            Error::NotServing(_) => RDK_E_NOT_SERVING,
            Error::Refused { .. } => RDK_E_REFUSED,
            Error::Protocol(_) => RDK_E_PROTOCOL,
            Error::Busy => RDK_E_BUSY,
            Error::NothingInFlight => RDK_E_NOTHING_IN_FLIGHT,
        };
        Self {
            code,
            message: FailureText::Sdk(e),
        }
    }
}

/// Runs `f`, turning a panic into `on_panic`.
pub(crate) fn guard<T>(on_panic: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(on_panic)
}

/// Writes a failure (or success) into a caller's `rdk_error`, if it gave one.
pub(crate) fn report(err: *mut rdk_error, result: Result<(), Failure>) -> i32 {
    let code = match &result {
        Ok(()) => RDK_OK,
        Err(f) => f.code,
    };
    // SAFETY: the caller passes NULL or a valid, writable rdk_error.
    if let Some(err) = unsafe { err.as_mut() } {
        err.code = code;
        match &result {
            Ok(()) => err.message[0] = 0,
            Err(f) => write_message(&mut err.message, format_args!("{}", f.message)),
        }
    }
    code
}

/// The new handle, or NULL with the failure in `err`.
pub(crate) fn handle_or_null<T>(err: *mut rdk_error, result: Result<Box<T>, Failure>) -> *mut T {
    match result {
        Ok(handle) => {
            report(err, Ok(()));
            Box::into_raw(handle)
        }
        Err(f) => {
            report(err, Err(f));
            std::ptr::null_mut()
        }
    }
}

/// The name of a return code (`RDK_OK`, `RDK_PENDING`, `RDK_E_*`), e.g. "timeout". A static
/// string.
#[no_mangle]
pub extern "C" fn rdk_code_name(code: i32) -> *const c_char {
    let name = match code {
        RDK_OK => c"ok",
        RDK_PENDING => c"pending",
        RDK_E_NULL => c"null_pointer",
        RDK_E_ARGUMENT => c"invalid_argument",
        RDK_E_NOT_SERVING => c"not_serving",
        RDK_E_TIMEOUT => c"timeout",
        RDK_E_REFUSED => c"refused",
        RDK_E_IPC => c"ipc",
        RDK_E_PROTOCOL => c"protocol",
        RDK_E_BUSY => c"busy",
        RDK_E_NOTHING_IN_FLIGHT => c"nothing_in_flight",
        RDK_E_PANIC => c"internal_panic",
        _ => c"unknown",
    };
    name.as_ptr()
}

/// The message in `err`: "no error" when its code is 0, "(null rdk_error)" for NULL. The
/// pointer is into `err` (valid while it is).
///
/// # Safety
/// `err` is NULL or an `rdk_error` written by this library.
#[no_mangle]
pub unsafe extern "C" fn rdk_error_message(err: *const rdk_error) -> *const c_char {
    // SAFETY: the caller's contract.
    match unsafe { err.as_ref() } {
        None => c"(null rdk_error)".as_ptr(),
        Some(e) if e.code == RDK_OK => c"no error".as_ptr(),
        Some(e) => e.message.as_ptr(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_truncate_and_terminate() {
        let mut buf = [1 as c_char; RDK_MESSAGE_LEN];
        write_message(&mut buf, format_args!("{}", "x".repeat(1000)));
        assert_eq!(buf[RDK_MESSAGE_LEN - 1], 0);
        assert_eq!(buf[RDK_MESSAGE_LEN - 2], b'x' as c_char);
        write_message(&mut buf, format_args!(""));
        assert_eq!(buf[0], 0);
    }
}
