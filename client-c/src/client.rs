//! The `rdk_client` handle: connect, free, and the robots the daemon offers.

use std::ffi::c_char;
use std::rc::Rc;

use rangedik_client::{Client, Error};

use crate::args::str_arg;
use crate::codes::{RDK_E_ARGUMENT, RDK_E_NULL, RDK_E_PANIC};
use crate::error::{fail, guard, handle_or_null, rdk_error, report, Failure, FailureText};

/// A connection to a daemon. Opaque.
pub struct rdk_client {
    pub(crate) client: Rc<Client>,
}

/// Connects to the daemon serving under `prefix` (its `service_prefix`, "rangedik" by
/// default). NULL on failure, with the reason in `err` (which may be NULL).
///
/// # Safety
/// `prefix` is NULL or a NUL-terminated string; `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_client_connect(
    prefix: *const c_char,
    err: *mut rdk_error,
) -> *mut rdk_client {
    let result = guard(
        Err(fail(RDK_E_PANIC, "panic in rdk_client_connect")),
        || {
            // SAFETY: the caller's contract.
            let prefix = unsafe { str_arg(prefix, "prefix is NULL") }?;
            Ok(Client::connect(prefix)?)
        },
    );
    handle_or_null(
        err,
        result.map(|client| {
            Box::new(rdk_client {
                client: Rc::new(client),
            })
        }),
    )
}

/// Frees a client. Sessions opened from it stay usable: the connection is released when the
/// last of them is closed. NULL is ignored.
///
/// # Safety
/// `client` is NULL or a handle from `rdk_client_connect`, not freed before.
#[no_mangle]
pub unsafe extern "C" fn rdk_client_free(client: *mut rdk_client) {
    if !client.is_null() {
        // SAFETY: the caller's contract: ours, freed once.
        guard((), || drop(unsafe { Box::from_raw(client) }));
    }
}

/// Writes the names of the robots the daemon offers into `names`, separated by '\n' and
/// NUL-terminated, and returns how many there are (>= 0), or a negative code (`RDK_E_ARGUMENT`
/// when `names_len` is too short: the message gives the length needed).
///
/// # Safety
/// `client` is NULL or a live handle; `names` is NULL or `names_len` writable bytes; `err` is
/// NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_client_robots(
    client: *mut rdk_client,
    names: *mut c_char,
    names_len: u32,
    err: *mut rdk_error,
) -> i32 {
    let result = guard(Err(fail(RDK_E_PANIC, "panic in rdk_client_robots")), || {
        // SAFETY: the caller's contract.
        let client = unsafe { client.as_ref() }.ok_or(fail(RDK_E_NULL, "client is NULL"))?;
        if names.is_null() {
            return Err(fail(RDK_E_NULL, "names is NULL"));
        }
        let robots = client.client.list_robots()?;
        let joined = robots
            .iter()
            .map(|r| r.name.as_str())
            .collect::<Vec<_>>()
            .join("\n");
        if joined.len() + 1 > names_len as usize {
            return Err(Failure {
                code: RDK_E_ARGUMENT,
                message: FailureText::Sdk(Error::Protocol(format!(
                    "names_len {names_len} is too short: {} bytes needed",
                    joined.len() + 1
                ))),
            });
        }
        // SAFETY: `names` has `names_len` bytes, checked above to hold the names and the NUL.
        unsafe {
            std::ptr::copy_nonoverlapping(joined.as_ptr().cast::<c_char>(), names, joined.len());
            *names.add(joined.len()) = 0;
        }
        Ok(robots.len() as i32)
    });
    match result {
        Ok(n) => {
            report(err, Ok(()));
            n
        }
        Err(f) => report(err, Err(f)),
    }
}
