//! Restarting a session at rest at a configuration: `rdk_session_reset` and
//! `rdk_session_reset_too_close`.

use crate::codes::{RDK_E_ARGUMENT, RDK_E_NULL, RDK_OK};
use crate::error::fail;
use crate::session::{dof, rdk_session, with_session};

/// Restarts the session at rest at `q0` (`len` must equal the DoF); drops an update in flight.
/// Refused (`RDK_E_REFUSED`) when a distance is below its limit at `q0`; see
/// `rdk_session_reset_too_close`.
///
/// # Safety
/// `session` is NULL or a live handle; `q0` has `len` readable doubles.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_reset(
    session: *mut rdk_session,
    q0: *const f64,
    len: u32,
) -> i32 {
    // SAFETY: the caller's contract, passed on.
    unsafe { reset(session, q0, len, false) }
}

/// As `rdk_session_reset`, but takes `q0` even where a distance is below its limit: the answers
/// from there move such pairs apart, never closer, with `too_close` set until they are clear.
///
/// # Safety
/// `session` is NULL or a live handle; `q0` has `len` readable doubles.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_reset_too_close(
    session: *mut rdk_session,
    q0: *const f64,
    len: u32,
) -> i32 {
    // SAFETY: the caller's contract, passed on.
    unsafe { reset(session, q0, len, true) }
}

/// # Safety
/// As `rdk_session_reset`.
unsafe fn reset(session: *mut rdk_session, q0: *const f64, len: u32, too_close: bool) -> i32 {
    with_session(session, |s| {
        if q0.is_null() {
            return Err(fail(RDK_E_NULL, "q0 is NULL"));
        }
        if len as usize != dof(s) {
            return Err(fail(RDK_E_ARGUMENT, "len is not the robot's DoF"));
        }
        // SAFETY: the caller's contract.
        let q0 = unsafe { std::slice::from_raw_parts(q0, len as usize) };
        if too_close {
            s.session.reset_too_close(q0)?;
        } else {
            s.session.reset(q0)?;
        }
        Ok(RDK_OK)
    })
}
