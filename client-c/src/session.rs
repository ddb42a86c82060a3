//! The `rdk_session` handle: open and close, the robot's facts (DoF, chains, id, budget, joint
//! limits), the last failure's message, the wait strategy, and `with_session`, which runs every
//! session call behind the panic guard and records its failure.

use std::ffi::c_char;
use std::rc::Rc;

use rangedik_client::protocol::WaitStrategy;
use rangedik_client::{Client, Session, TelemetryReader};

use crate::args::str_arg;
use crate::client::rdk_client;
use crate::codes::{
    RDK_E_ARGUMENT, RDK_E_NULL, RDK_E_PANIC, RDK_MESSAGE_LEN, RDK_OK, RDK_WAIT_BLOCK,
    RDK_WAIT_HYBRID, RDK_WAIT_SPIN,
};
use crate::error::{fail, guard, handle_or_null, rdk_error, write_message, Failure};

/// An open session. Opaque.
pub struct rdk_session {
    // Dropped in field order: the subscriber and the session before the client they borrow.
    pub(crate) telemetry: Option<TelemetryReader>,
    pub(crate) session: Session<'static>,
    /// Keeps the client alive while the session is open (read by nobody).
    _client: Rc<Client>,
    pub(crate) in_flight: bool,
    pub(crate) last_error: [c_char; RDK_MESSAGE_LEN],
}

/// Opens a session on `robot`, at rest at its configured start. NULL on failure (an unknown
/// robot is `RDK_E_REFUSED`), with the reason in `err`.
///
/// # Safety
/// `client` is NULL or a live handle; `robot` is NULL or a NUL-terminated string; `err` is NULL
/// or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_open(
    client: *mut rdk_client,
    robot: *const c_char,
    err: *mut rdk_error,
) -> *mut rdk_session {
    let result = guard(Err(fail(RDK_E_PANIC, "panic in rdk_session_open")), || {
        // SAFETY: the caller's contract.
        let client = unsafe { client.as_ref() }.ok_or(fail(RDK_E_NULL, "client is NULL"))?;
        // SAFETY: the caller's contract.
        let robot = unsafe { str_arg(robot, "robot is NULL") }?;
        let rc = Rc::clone(&client.client);
        // SAFETY: the session borrows the Client inside the Rc, whose heap place does not move;
        // the handle holds a clone of the Rc and drops the session before it (field order).
        let borrowed: &'static Client = unsafe { &*Rc::as_ptr(&rc) };
        let session = borrowed.open_session(robot, None)?;
        Ok(Box::new(rdk_session {
            telemetry: None,
            session,
            _client: rc,
            in_flight: false,
            last_error: [0; RDK_MESSAGE_LEN],
        }))
    });
    handle_or_null(err, result)
}

/// Closes the session in the daemon and frees the handle (the pointer is invalid afterwards).
/// NULL is ignored.
///
/// # Safety
/// `session` is NULL or a handle from `rdk_session_open`, not closed before.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_close(session: *mut rdk_session) {
    if !session.is_null() {
        // SAFETY: the caller's contract: ours, closed once. Dropping closes it in the daemon.
        guard((), || drop(unsafe { Box::from_raw(session) }));
    }
}

/// The robot's number of joints; 0 for NULL.
///
/// # Safety
/// `session` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_dof(session: *const rdk_session) -> u32 {
    // SAFETY: the caller's contract.
    unsafe { session.as_ref() }.map_or(0, |s| dof(s) as u32)
}

pub(crate) fn dof(s: &rdk_session) -> usize {
    s.session.info().robot.joints.len()
}

/// The robot's number of end effectors (chains); 0 for NULL.
///
/// # Safety
/// `session` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_chains(session: *const rdk_session) -> u32 {
    // SAFETY: the caller's contract.
    unsafe { session.as_ref() }.map_or(0, |s| s.session.info().robot.end_effectors.len() as u32)
}

/// The session's id in the daemon; 0 for NULL.
///
/// # Safety
/// `session` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_id(session: *const rdk_session) -> u64 {
    // SAFETY: the caller's contract.
    unsafe { session.as_ref() }.map_or(0, |s| s.session.info().session)
}

/// The session's latency budget as opened (µs; `RDK_CHANGE_BUDGET_US` changes it later); NaN for
/// NULL.
///
/// # Safety
/// `session` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_budget_us(session: *const rdk_session) -> f64 {
    // SAFETY: the caller's contract.
    unsafe { session.as_ref() }.map_or(f64::NAN, |s| s.session.info().budget_us)
}

/// Copies the robot's joint limits (rad or m) into `lower` and `upper` (each `len >= dof`
/// doubles; either may be NULL), and its configured start configuration into `q0` (NULL allowed).
///
/// # Safety
/// `session` is NULL or a live handle; each non-NULL array has `len` writable doubles.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_joint_limits(
    session: *mut rdk_session,
    lower: *mut f64,
    upper: *mut f64,
    q0: *mut f64,
    len: u32,
) -> i32 {
    with_session(session, |s| {
        let robot = &s.session.info().robot;
        if (len as usize) < robot.joints.len() {
            return Err(fail(RDK_E_ARGUMENT, "len is shorter than the robot's DoF"));
        }
        for (dst, src) in [
            (lower, &robot.lower),
            (upper, &robot.upper),
            (q0, &robot.q0),
        ] {
            if !dst.is_null() {
                // SAFETY: `dst` has `len >= dof` doubles.
                unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), dst, src.len()) };
            }
        }
        Ok(RDK_OK)
    })
}

/// The message of the session's last failure ("no error" if none); a pointer into the handle,
/// valid until its next call.
///
/// # Safety
/// `session` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_last_error(session: *const rdk_session) -> *const c_char {
    // SAFETY: the caller's contract.
    match unsafe { session.as_ref() } {
        None => c"(null rdk_session)".as_ptr(),
        Some(s) if s.last_error[0] == 0 => c"no error".as_ptr(),
        Some(s) => s.last_error.as_ptr(),
    }
}

/// Runs `f` on a live session, recording a failure's message in the handle.
pub(crate) fn with_session(
    session: *mut rdk_session,
    f: impl FnOnce(&mut rdk_session) -> Result<i32, Failure>,
) -> i32 {
    // SAFETY: the public functions' contract: NULL or a live handle.
    let Some(s) = (unsafe { session.as_mut() }) else {
        return RDK_E_NULL;
    };
    let result = guard(Err(fail(RDK_E_PANIC, "panic inside librangedik_c")), || {
        f(s)
    });
    match result {
        Ok(code) => {
            s.last_error[0] = 0;
            code
        }
        Err(e) => {
            write_message(&mut s.last_error, format_args!("{}", e.message));
            e.code
        }
    }
}

/// How the session waits for answers: `RDK_WAIT_SPIN`, `RDK_WAIT_HYBRID` (default) or
/// `RDK_WAIT_BLOCK`.
///
/// # Safety
/// `session` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_set_wait(session: *mut rdk_session, wait: u32) -> i32 {
    with_session(session, |s| {
        let wait = match wait {
            RDK_WAIT_SPIN => WaitStrategy::Spin,
            RDK_WAIT_HYBRID => WaitStrategy::Hybrid,
            RDK_WAIT_BLOCK => WaitStrategy::Block,
            _ => return Err(fail(RDK_E_ARGUMENT, "wait is not an RDK_WAIT_* value")),
        };
        s.session.set_wait(wait)?;
        Ok(RDK_OK)
    })
}
