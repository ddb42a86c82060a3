//! The C ABI of the rangedik client SDK: `librangedik_c.so` / `librangedik_c.a` and the
//! generated header `include/rangedik.h` (the C++ wrapper `include/rangedik.hpp` sits on it).
//!
//! One implementation of the protocol, the Rust SDK's: every function here converts C arguments,
//! calls [`rangedik_client`] and converts back.
//!
//! - Handles: `rdk_client` and `rdk_session` are opaque and heap-allocated once, at connect and
//!   open. Everything else (`rdk_error`, `rdk_answer_info`, `rdk_goal`, `rdk_change`,
//!   `rdk_telemetry`) is a plain struct the caller declares.
//! - Errors: functions that return `int32_t` return [`RDK_OK`] (0), a positive "not yet"
//!   ([`RDK_PENDING`]) or a negative `RDK_E_*` code. The message of the last failure of a session
//!   is [`rdk_session_last_error`]; connect and open write theirs into the caller's `rdk_error`.
//!   No function panics across the ABI: a panic inside becomes [`RDK_E_PANIC`].
//! - The tick path (`rdk_session_solve_pose`, `_solve`, `_send`, `_poll`, `_wait`) allocates
//!   nothing of its own when it succeeds (iceoryx2 0.10 makes one 48-byte allocation per request;
//!   `tests/c_abi.rs` counts them).
#![allow(non_camel_case_types)]

use std::ffi::{c_char, CStr};
use std::fmt::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::rc::Rc;
use std::time::Duration;

use rangedik_client::protocol::{
    Answer, ChainGoal, Change, GoalUpdate, LossParams, SolverChoice, Status, Task, WaitStrategy,
    FLAG_LOOK_AT, MAX_CHAINS, MAX_DOF,
};
use rangedik_client::{Client, Error, Session, TelemetryReader};

/// Success.
pub const RDK_OK: i32 = 0;
/// Not an error: no answer (or no telemetry sample) has arrived yet.
pub const RDK_PENDING: i32 = 1;
/// A required pointer was NULL.
pub const RDK_E_NULL: i32 = -1;
/// An argument is invalid: NaN, a negative tolerance, a buffer shorter than the robot's DoF, an
/// index out of range, a string that is not UTF-8.
pub const RDK_E_ARGUMENT: i32 = -2;
/// The daemon is not serving (not running, gone, or the session was closed in the daemon).
pub const RDK_E_NOT_SERVING: i32 = -3;
/// No answer within the timeout.
pub const RDK_E_TIMEOUT: i32 = -4;
/// The daemon refused the request (unknown robot, too many sessions, a bad value); nothing
/// changed.
pub const RDK_E_REFUSED: i32 = -5;
/// iceoryx2 refused an operation.
pub const RDK_E_IPC: i32 = -6;
/// The daemon answered something this library does not understand.
pub const RDK_E_PROTOCOL: i32 = -7;
/// A goal update is already in flight: poll or wait for it first.
pub const RDK_E_BUSY: i32 = -8;
/// Wait or poll with no goal update in flight.
pub const RDK_E_NOTHING_IN_FLIGHT: i32 = -9;
/// A bug inside the library (a Rust panic, caught at the boundary).
pub const RDK_E_PANIC: i32 = -10;

/// Status of an answer (`rdk_answer_info.status`): the solver converged.
pub const RDK_STATUS_CONVERGED: u32 = 0;
/// The iteration cap was hit; the best iterate is returned.
pub const RDK_STATUS_ITERATION_CAP: u32 = 1;
/// The session's latency budget cut the solve short.
pub const RDK_STATUS_BUDGET: u32 = 2;
/// The daemon rejected the goal (`rdk_answer_info.error` says why); the previous configuration
/// is returned.
pub const RDK_STATUS_REJECTED: u32 = 3;
/// The solve failed numerically; the previous configuration is returned.
pub const RDK_STATUS_NUMERICAL_FAILURE: u32 = 4;

/// Joint slots in a goal or answer.
pub const RDK_MAX_DOF: u32 = 16;
/// End-effector slots in a goal or answer.
pub const RDK_MAX_CHAINS: u32 = 4;
/// The timeout used when 0 is passed (µs).
pub const RDK_DEFAULT_TIMEOUT_US: u64 = 10_000;
/// Bytes in an error message buffer, NUL included.
pub const RDK_MESSAGE_LEN: usize = 256;

/// Wait strategies ([`rdk_session_set_wait`]): busy-poll for the answer.
pub const RDK_WAIT_SPIN: u32 = 0;
/// Busy-poll for 20 µs, then sleep on the answer event (the default).
pub const RDK_WAIT_HYBRID: u32 = 1;
/// Sleep on the answer event.
pub const RDK_WAIT_BLOCK: u32 = 2;

/// Task kinds (`rdk_change.task`), in the order of `rdk_telemetry.task_losses`.
pub const RDK_TASK_POSITION: u32 = 0;
/// End-effector rotation.
pub const RDK_TASK_ROTATION: u32 = 1;
/// Joint velocity.
pub const RDK_TASK_VELOCITY: u32 = 2;
/// Joint acceleration.
pub const RDK_TASK_ACCELERATION: u32 = 3;
/// Joint jerk.
pub const RDK_TASK_JERK: u32 = 4;
/// Yoshikawa manipulability.
pub const RDK_TASK_MANIPULABILITY: u32 = 5;
/// Self-collision.
pub const RDK_TASK_SELF_COLLISION: u32 = 6;
/// Camera look-at.
pub const RDK_TASK_LOOK_AT: u32 = 7;
/// Joint-space ranges.
pub const RDK_TASK_JOINT: u32 = 8;
/// Collision avoidance with the world's obstacles.
pub const RDK_TASK_WORLD_COLLISION: u32 = 9;
/// The number of task kinds.
pub const RDK_TASK_COUNT: u32 = 10;

/// Change kinds (`rdk_change.kind`): a task's weight (`task`, `value`; 0 switches it off).
pub const RDK_CHANGE_WEIGHT: u32 = 0;
/// A task's loss parameters (`task`, `loss`).
pub const RDK_CHANGE_LOSS: u32 = 1;
/// The time step assumed for the first update after a reset (`value`, s).
pub const RDK_CHANGE_NOMINAL_DT: u32 = 2;
/// The look-at cone half-angle (`value`, rad).
pub const RDK_CHANGE_LOOK_AT_CONE: u32 = 3;
/// The manipulability goal (`value`).
pub const RDK_CHANGE_MANIPULABILITY_GOAL: u32 = 4;
/// The latency budget (`value`, µs).
pub const RDK_CHANGE_BUDGET_US: u32 = 5;
/// The solver's iteration cap (`value`, a whole number).
pub const RDK_CHANGE_MAX_ITERATIONS: u32 = 6;
/// The optimizer (`value`: [`RDK_SOLVER_NEWTON`] or [`RDK_SOLVER_PANOC`]).
pub const RDK_CHANGE_SOLVER: u32 = 7;
/// The share of the URDF velocity limits answers may use (`value`, in (0, 1]).
pub const RDK_CHANGE_VELOCITY_SCALE: u32 = 8;
/// The longest time step taken as a continuing stream (`value`, s; 0: four nominal steps).
pub const RDK_CHANGE_MAX_DT: u32 = 9;
/// `rdk_change.value` for [`RDK_CHANGE_SOLVER`]: projected Gauss–Newton (the default).
pub const RDK_SOLVER_NEWTON: u32 = 0;
/// `rdk_change.value` for [`RDK_CHANGE_SOLVER`]: PANOC.
pub const RDK_SOLVER_PANOC: u32 = 1;

// The C constants are literals (cbindgen copies them); they must be the SDK's values.
const _: () = {
    assert!(RDK_STATUS_CONVERGED == Status::Converged as u32);
    assert!(RDK_STATUS_ITERATION_CAP == Status::IterationCap as u32);
    assert!(RDK_STATUS_BUDGET == Status::Budget as u32);
    assert!(RDK_STATUS_REJECTED == Status::Rejected as u32);
    assert!(RDK_STATUS_NUMERICAL_FAILURE == Status::NumericalFailure as u32);
    assert!(RDK_MAX_DOF as usize == MAX_DOF);
    assert!(RDK_MAX_CHAINS as usize == MAX_CHAINS);
    assert!(RDK_TASK_COUNT as usize == Task::ALL.len());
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

/// What came with an answer, besides the joint targets.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_answer_info {
    /// An `RDK_STATUS_*` value; [`rdk_status_name`] names it.
    pub status: u32,
    /// When `status` is `RDK_STATUS_REJECTED`: why (the daemon's error code, named by
    /// [`rdk_reject_name`]); 0 otherwise.
    pub error: u32,
    /// Where the rejected input is: a chain, chain · 8 + DoF, or a joint (see `rdk_reject_name`).
    pub error_detail: u32,
    /// Solver iterations.
    pub iterations: u32,
    /// The sequence number of the update this answers.
    pub sequence: u64,
    /// Receive-to-send time in the daemon (ns).
    pub solve_time_ns: u64,
    /// The objective's value at the answer (NaN when rejected).
    pub loss: f64,
    /// Per chain: position (m) and rotation (rad) error per DoF in the goal frame.
    pub pose_errors: [[f64; 6]; 4],
    /// Per chain: bit i set when DoF i's range (or exact goal) holds.
    pub goals_held: [u8; 4],
    /// 1 when the answer left after the session's latency budget.
    pub deadline_missed: u8,
    /// 1 when the stream had paused (a time step beyond the session's max_dt) and this tick
    /// restarted at rest.
    pub paused: u8,
    /// 1 when `world_distance` is below the world's `min_distance` or `self_distance` below the
    /// robot's `self_collision.min_distance` (already that close before: this answer moves the
    /// pair apart, never closer).
    pub too_close: u8,
    /// 1 when a distance limit changed this answer (the solver's would have brought a pair
    /// below its limit).
    pub distance_limited: u8,
    /// Bit j set when joint j is held at its velocity or acceleration bound this tick.
    pub limited: u32,
    /// The number of joints written to `joints_out`.
    pub dof: u32,
    /// The look-at angle (rad) at the answer; NaN without a look-at target.
    pub look_at_angle: f64,
    /// The smallest robot–obstacle distance at the answer (m; negative: overlap); NaN when the
    /// daemon's world has no obstacles.
    pub world_distance: f64,
    /// The smallest distance of a checked self-collision pair at the answer (m; negative:
    /// overlap); NaN when the robot has no checked pair.
    pub self_distance: f64,
}

/// The goal for one end effector: a pose and, per DoF in the goal frame (x, y, z in m, then
/// rx, ry, rz in rad), a range `[lower, upper]` with an optional preferred value (NaN: none).
/// `lower == upper == 0` is an exact goal; `±INFINITY` leaves a DoF free.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_chain_goal {
    /// Goal position, base frame (m).
    pub position: [f64; 3],
    /// Goal orientation, unit quaternion x, y, z, w, base frame.
    pub quaternion_xyzw: [f64; 4],
    /// Per-DoF lower bounds.
    pub lower: [f64; 6],
    /// Per-DoF upper bounds.
    pub upper: [f64; 6],
    /// Per-DoF preferred values inside the range; NaN for none.
    pub preferred: [f64; 6],
    /// 1: this chain has a goal; 0: its end effector is free.
    pub active: u32,
    /// Zero.
    pub reserved: u32,
}

/// A full goal: every chain, joint-space ranges, a look-at target. [`rdk_goal_init`] clears it;
/// the `rdk_goal_set_*` helpers fill it, or write the fields directly. The daemon checks it
/// (an invalid goal is answered with `RDK_STATUS_REJECTED`).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_goal {
    /// Per end effector, in the robot's chain order.
    pub chains: [rdk_chain_goal; 4],
    /// 1: `look_at` holds a target for the camera.
    pub has_look_at: u32,
    /// Bit j set: joint j has a range in `joint_lower/upper/preferred`.
    pub joint_mask: u32,
    /// Look-at target, base frame (m).
    pub look_at: [f64; 3],
    /// Joint-space lower bounds.
    pub joint_lower: [f64; 16],
    /// Joint-space upper bounds.
    pub joint_upper: [f64; 16],
    /// Joint-space preferred values (NaN: none).
    pub joint_preferred: [f64; 16],
    /// The caller's timestamp (ns, any monotonic clock) from which the daemon takes the time
    /// step; 0: the library stamps the update with the time of sending.
    pub timestamp_ns: u64,
}

/// Loss parameters of a task (the paper's §IV).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_loss {
    /// Gaussian spread c.
    pub c: f64,
    /// Wall height a1.
    pub a1: f64,
    /// Polynomial severity a2.
    pub a2: f64,
    /// Polynomial degree m (even).
    pub m: i32,
    /// Wall steepness n (even).
    pub n: i32,
    /// One-sided range wall half-width s.
    pub one_sided_width: f64,
}

/// One run-time change to a session ([`rdk_session_configure`]).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_change {
    /// An `RDK_CHANGE_*` kind.
    pub kind: u32,
    /// An `RDK_TASK_*` for `RDK_CHANGE_WEIGHT` and `RDK_CHANGE_LOSS`.
    pub task: u32,
    /// The value (see the kind).
    pub value: f64,
    /// The loss parameters for `RDK_CHANGE_LOSS`.
    pub loss: rdk_loss,
}

/// A session's telemetry, published by the daemon about every 100 ms.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_telemetry {
    /// Answers sent since the session opened.
    pub answers: u64,
    /// Answers that left after the latency budget.
    pub deadline_misses: u64,
    /// Answers per status (index: `RDK_STATUS_*`).
    pub status_counts: [u64; 5],
    /// Receive-to-send time, median (ns).
    pub latency_p50_ns: u64,
    /// 99th percentile (ns).
    pub latency_p99_ns: u64,
    /// Largest (ns).
    pub latency_max_ns: u64,
    /// Weighted loss per task at the last answer (index: `RDK_TASK_*`).
    pub task_losses: [f64; 10],
    /// Recorded events of the session a recording daemon dropped because its recorder's queue
    /// was full (0 when the daemon does not record).
    pub record_drops: u64,
}

/// A connection to a daemon. Opaque.
pub struct rdk_client {
    client: Rc<Client>,
}

/// An open session. Opaque.
pub struct rdk_session {
    // Dropped in field order: the subscriber and the session before the client they borrow.
    telemetry: Option<TelemetryReader>,
    session: Session<'static>,
    /// Keeps the client alive while the session is open (read by nobody).
    _client: Rc<Client>,
    in_flight: bool,
    last_error: [c_char; RDK_MESSAGE_LEN],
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

fn write_message(buffer: &mut [c_char; RDK_MESSAGE_LEN], args: std::fmt::Arguments<'_>) {
    buffer[0] = 0;
    let mut w = MessageWriter { buffer, len: 0 };
    let _ = w.write_fmt(args);
}

/// A failure: its code and message.
struct Failure {
    code: i32,
    message: FailureText,
}

enum FailureText {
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

fn fail(code: i32, message: &'static str) -> Failure {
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
fn guard<T>(on_panic: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(on_panic)
}

/// Writes a failure (or success) into a caller's `rdk_error`, if it gave one.
fn report(err: *mut rdk_error, result: Result<(), Failure>) -> i32 {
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

/// The C string `s` as UTF-8.
///
/// # Safety
/// `s` is NULL or a NUL-terminated string.
unsafe fn str_arg<'a>(s: *const c_char, what: &'static str) -> Result<&'a str, Failure> {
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
unsafe fn array_arg<const N: usize>(
    p: *const f64,
    what: &'static str,
) -> Result<[f64; N], Failure> {
    if p.is_null() {
        return Err(fail(RDK_E_NULL, what));
    }
    // SAFETY: the caller's contract.
    Ok(unsafe { std::ptr::read_unaligned(p.cast::<[f64; N]>()) })
}

// ---------------------------------------------------------------------------------------------
// Names

/// The name of an answer status: "converged", "iteration_cap", "budget", "rejected",
/// "numerical_failure", or "unknown" for a value this library does not know. A static string.
#[no_mangle]
pub extern "C" fn rdk_status_name(status: u32) -> *const c_char {
    status_name(status).as_ptr()
}

/// The names of the statuses, NUL-terminated.
fn status_name(status: u32) -> &'static CStr {
    match Status::from_u32(status) {
        Some(Status::Converged) => c"converged",
        Some(Status::IterationCap) => c"iteration_cap",
        Some(Status::Budget) => c"budget",
        Some(Status::Rejected) => c"rejected",
        Some(Status::NumericalFailure) => c"numerical_failure",
        None => c"unknown",
    }
}

/// The name of the daemon's reason for rejecting a goal (`rdk_answer_info.error`), e.g.
/// "non_unit_quaternion"; "none" for 0, "unknown" for a value this library does not know.
#[no_mangle]
pub extern "C" fn rdk_reject_name(error: u32) -> *const c_char {
    use rangedik_client::protocol::ErrorCode as E;
    let name = match E::from_u32(error) {
        Some(E::None) => c"none",
        Some(E::ProtocolVersion) => c"protocol_version",
        Some(E::UnknownSession) => c"unknown_session",
        Some(E::NonFinitePose) => c"non_finite_pose",
        Some(E::NonUnitQuaternion) => c"non_unit_quaternion",
        Some(E::BadRange) => c"bad_range",
        Some(E::WrongDof) => c"wrong_dof",
        Some(E::BadTimeStep) => c"bad_time_step",
        Some(E::UnknownChain) => c"unknown_chain",
        Some(E::BadLookAt) => c"bad_look_at",
        Some(E::BadJointRange) => c"bad_joint_range",
        Some(E::Malformed) => c"malformed",
        None => c"unknown",
    };
    name.as_ptr()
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

// ---------------------------------------------------------------------------------------------
// Client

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

/// The new handle, or NULL with the failure in `err`.
fn handle_or_null<T>(err: *mut rdk_error, result: Result<Box<T>, Failure>) -> *mut T {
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

// ---------------------------------------------------------------------------------------------
// The collision world (shared by every session of the daemon)

/// Obstacle shapes ([`rdk_world_add`]): a ball, `size[0]` its radius.
pub const RDK_SHAPE_SPHERE: u32 = 0;
/// A capsule along the obstacle's local z: `size[0]` radius, `size[1]` half length.
pub const RDK_SHAPE_CAPSULE: u32 = 1;
/// A box: `size` its half extents along local x, y, z.
pub const RDK_SHAPE_BOX: u32 = 2;
/// A half-space: the free side is local +z of the plane through the position (`size` unused).
pub const RDK_SHAPE_HALFSPACE: u32 = 3;

/// Runs one world change through the client, reporting into `err`.
fn world_change(
    client: *mut rdk_client,
    err: *mut rdk_error,
    change: impl FnOnce() -> Result<rangedik_client::protocol::WorldChange, Failure>,
) -> i32 {
    let result = guard(Err(fail(RDK_E_PANIC, "panic in a world update")), || {
        // SAFETY: the public functions' contract: NULL or a live handle.
        let client = unsafe { client.as_ref() }.ok_or(fail(RDK_E_NULL, "client is NULL"))?;
        let change = change()?;
        client.client.update_world(vec![change])?;
        Ok(())
    });
    report(err, result)
}

/// Adds obstacle `id` (1 to 63 bytes, new) of `shape` (`RDK_SHAPE_*`) at `position` and
/// `quaternion_xyzw` in the world frame; `size` as the shape says (NULL for a half-space). Every
/// session of the daemon avoids it from its next tick; `RDK_E_REFUSED` (nothing changed) for a
/// duplicate id, a bad size or a non-unit quaternion.
///
/// # Safety
/// `client` is NULL or a live handle; `id` is NULL or a NUL-terminated string; `position` has 3,
/// `quaternion_xyzw` 4 and `size` (NULL allowed for a half-space) 3 readable doubles; `err` is
/// NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_world_add(
    client: *mut rdk_client,
    id: *const c_char,
    shape: u32,
    position: *const f64,
    quaternion_xyzw: *const f64,
    size: *const f64,
    err: *mut rdk_error,
) -> i32 {
    use rangedik_client::protocol::{ObstacleShape, WorldChange};
    world_change(client, err, || {
        // SAFETY: the caller's contract.
        let id = unsafe { str_arg(id, "id is NULL") }?.to_owned();
        // SAFETY: the caller's contract.
        let (position, quaternion) = unsafe {
            (
                array_arg::<3>(position, "position is NULL")?,
                array_arg::<4>(quaternion_xyzw, "quaternion_xyzw is NULL")?,
            )
        };
        let size = || {
            // SAFETY: the caller's contract.
            unsafe { array_arg::<3>(size, "size is NULL (this shape needs its sizes)") }
        };
        let shape = match shape {
            RDK_SHAPE_SPHERE => ObstacleShape::Sphere { radius: size()?[0] },
            RDK_SHAPE_CAPSULE => {
                let s = size()?;
                ObstacleShape::Capsule {
                    radius: s[0],
                    half_length: s[1],
                }
            }
            RDK_SHAPE_BOX => ObstacleShape::Box {
                half_extents: size()?,
            },
            RDK_SHAPE_HALFSPACE => ObstacleShape::HalfSpace,
            _ => return Err(fail(RDK_E_ARGUMENT, "shape is not an RDK_SHAPE_* value")),
        };
        Ok(WorldChange::Add {
            id,
            shape,
            position,
            quaternion,
        })
    })
}

/// Moves obstacle `id` to `position`, `quaternion_xyzw` (world frame).
///
/// # Safety
/// As [`rdk_world_add`].
#[no_mangle]
pub unsafe extern "C" fn rdk_world_move(
    client: *mut rdk_client,
    id: *const c_char,
    position: *const f64,
    quaternion_xyzw: *const f64,
    err: *mut rdk_error,
) -> i32 {
    world_change(client, err, || {
        // SAFETY: the caller's contract.
        let id = unsafe { str_arg(id, "id is NULL") }?.to_owned();
        // SAFETY: the caller's contract.
        let (position, quaternion) = unsafe {
            (
                array_arg::<3>(position, "position is NULL")?,
                array_arg::<4>(quaternion_xyzw, "quaternion_xyzw is NULL")?,
            )
        };
        Ok(rangedik_client::protocol::WorldChange::Move {
            id,
            position,
            quaternion,
        })
    })
}

/// Removes obstacle `id`.
///
/// # Safety
/// As [`rdk_world_add`].
#[no_mangle]
pub unsafe extern "C" fn rdk_world_remove(
    client: *mut rdk_client,
    id: *const c_char,
    err: *mut rdk_error,
) -> i32 {
    world_change(client, err, || {
        // SAFETY: the caller's contract.
        let id = unsafe { str_arg(id, "id is NULL") }?.to_owned();
        Ok(rangedik_client::protocol::WorldChange::Remove { id })
    })
}

/// Removes every obstacle.
///
/// # Safety
/// `client` is NULL or a live handle; `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_world_clear(client: *mut rdk_client, err: *mut rdk_error) -> i32 {
    world_change(client, err, || {
        Ok(rangedik_client::protocol::WorldChange::Clear)
    })
}

/// Sets the smallest allowed robot–obstacle distance (m, finite, >= 0).
///
/// # Safety
/// `client` is NULL or a live handle; `err` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_world_set_min_distance(
    client: *mut rdk_client,
    min_distance: f64,
    err: *mut rdk_error,
) -> i32 {
    world_change(client, err, || {
        Ok(rangedik_client::protocol::WorldChange::MinDistance(
            min_distance,
        ))
    })
}

// ---------------------------------------------------------------------------------------------
// Session: open, close, facts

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

fn dof(s: &rdk_session) -> usize {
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
fn with_session(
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

// ---------------------------------------------------------------------------------------------
// Goals

/// Clears `goal`: no chain active, no joint ranges, no look-at, timestamp 0.
///
/// # Safety
/// `goal` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_init(goal: *mut rdk_goal) -> i32 {
    // SAFETY: the caller's contract.
    let Some(goal) = (unsafe { goal.as_mut() }) else {
        return RDK_E_NULL;
    };
    *goal = rdk_goal::empty();
    RDK_OK
}

impl rdk_goal {
    fn empty() -> Self {
        let none = ChainGoal::NONE;
        Self {
            chains: [rdk_chain_goal {
                position: none.position,
                quaternion_xyzw: none.quaternion,
                lower: none.lower,
                upper: none.upper,
                preferred: none.preferred,
                active: 0,
                reserved: 0,
            }; MAX_CHAINS],
            has_look_at: 0,
            joint_mask: 0,
            look_at: [0.0; 3],
            joint_lower: [0.0; MAX_DOF],
            joint_upper: [0.0; MAX_DOF],
            joint_preferred: [f64::NAN; MAX_DOF],
            timestamp_ns: 0,
        }
    }

    /// The wire update for `session`.
    fn update_for(&self, session: u64, dof: u32) -> GoalUpdate {
        let mut u = GoalUpdate::new(session, dof);
        for (dst, src) in u.chains.iter_mut().zip(&self.chains) {
            *dst = ChainGoal {
                position: src.position,
                quaternion: src.quaternion_xyzw,
                lower: src.lower,
                upper: src.upper,
                preferred: src.preferred,
                active: u8::from(src.active != 0),
                reserved: [0; 7],
            };
        }
        if self.has_look_at != 0 {
            u.flags |= FLAG_LOOK_AT;
            u.look_at = self.look_at;
        }
        u.joint_mask = self.joint_mask;
        u.joint_lower = self.joint_lower;
        u.joint_upper = self.joint_upper;
        u.joint_preferred = self.joint_preferred;
        u.timestamp_ns = self.timestamp_ns;
        u
    }
}

/// Sets chain `chain`'s goal: a pose with symmetric tolerances ± `tolerances[i]` per DoF in the
/// goal frame (0 exact, `INFINITY` free; NULL: exact in all six). No preferred values.
/// `RDK_E_ARGUMENT` for a chain >= `RDK_MAX_CHAINS` or a NaN or negative tolerance.
///
/// # Safety
/// `goal` is NULL or writable; `position` has 3, `quaternion_xyzw` 4 and `tolerances` (NULL
/// allowed) 6 readable doubles.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_set_pose(
    goal: *mut rdk_goal,
    chain: u32,
    position: *const f64,
    quaternion_xyzw: *const f64,
    tolerances: *const f64,
) -> i32 {
    // SAFETY: the caller's contract.
    let tol = match unsafe { tolerances_arg(tolerances) } {
        Ok(t) => t,
        Err(f) => return f.code,
    };
    let lower = tol.map(|t| -t);
    // SAFETY: the caller's contract.
    unsafe {
        set_chain(
            goal,
            chain,
            position,
            quaternion_xyzw,
            &lower,
            &tol,
            &[f64::NAN; 6],
        )
    }
}

/// Sets chain `chain`'s goal with a range `[lower[i], upper[i]]` per DoF in the goal frame and
/// optional preferred values (`preferred` NULL, or NaN entries: none). The daemon checks the
/// ranges (`l <= u`, preferred inside).
///
/// # Safety
/// `goal` is NULL or writable; `position` 3, `quaternion_xyzw` 4, `lower` and `upper` 6 and
/// `preferred` (NULL allowed) 6 readable doubles.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_set_ranges(
    goal: *mut rdk_goal,
    chain: u32,
    position: *const f64,
    quaternion_xyzw: *const f64,
    lower: *const f64,
    upper: *const f64,
    preferred: *const f64,
) -> i32 {
    // SAFETY: the caller's contract.
    let arrays = unsafe {
        (
            array_arg::<6>(lower, "lower is NULL"),
            array_arg::<6>(upper, "upper is NULL"),
        )
    };
    let (Ok(lower), Ok(upper)) = arrays else {
        return RDK_E_NULL;
    };
    let preferred = if preferred.is_null() {
        [f64::NAN; 6]
    } else {
        // SAFETY: the caller's contract.
        match unsafe { array_arg::<6>(preferred, "") } {
            Ok(p) => p,
            Err(f) => return f.code,
        }
    };
    // SAFETY: the caller's contract.
    unsafe {
        set_chain(
            goal,
            chain,
            position,
            quaternion_xyzw,
            &lower,
            &upper,
            &preferred,
        )
    }
}

/// # Safety
/// As [`rdk_goal_set_ranges`].
unsafe fn set_chain(
    goal: *mut rdk_goal,
    chain: u32,
    position: *const f64,
    quaternion_xyzw: *const f64,
    lower: &[f64; 6],
    upper: &[f64; 6],
    preferred: &[f64; 6],
) -> i32 {
    // SAFETY: the caller's contract.
    let Some(goal) = (unsafe { goal.as_mut() }) else {
        return RDK_E_NULL;
    };
    if chain as usize >= MAX_CHAINS {
        return RDK_E_ARGUMENT;
    }
    // SAFETY: the caller's contract.
    let arrays = unsafe {
        (
            array_arg::<3>(position, ""),
            array_arg::<4>(quaternion_xyzw, ""),
        )
    };
    let (Ok(position), Ok(quaternion_xyzw)) = arrays else {
        return RDK_E_NULL;
    };
    goal.chains[chain as usize] = rdk_chain_goal {
        position,
        quaternion_xyzw,
        lower: *lower,
        upper: *upper,
        preferred: *preferred,
        active: 1,
        reserved: 0,
    };
    RDK_OK
}

/// Frees chain `chain`'s end effector (no goal).
///
/// # Safety
/// `goal` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_clear_chain(goal: *mut rdk_goal, chain: u32) -> i32 {
    // SAFETY: the caller's contract.
    let Some(goal) = (unsafe { goal.as_mut() }) else {
        return RDK_E_NULL;
    };
    if chain as usize >= MAX_CHAINS {
        return RDK_E_ARGUMENT;
    }
    goal.chains[chain as usize] = rdk_goal::empty().chains[0];
    RDK_OK
}

/// Gives joint `joint` a range `[lower, upper]` with a preferred value (NaN: none).
///
/// # Safety
/// `goal` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_set_joint_range(
    goal: *mut rdk_goal,
    joint: u32,
    lower: f64,
    upper: f64,
    preferred: f64,
) -> i32 {
    // SAFETY: the caller's contract.
    let Some(goal) = (unsafe { goal.as_mut() }) else {
        return RDK_E_NULL;
    };
    let j = joint as usize;
    if j >= MAX_DOF {
        return RDK_E_ARGUMENT;
    }
    goal.joint_mask |= 1 << j;
    (
        goal.joint_lower[j],
        goal.joint_upper[j],
        goal.joint_preferred[j],
    ) = (lower, upper, preferred);
    RDK_OK
}

/// Points the camera at `target` (base frame, m); the robot's config must have a camera.
///
/// # Safety
/// `goal` is NULL or writable; `target` has 3 readable doubles.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_set_look_at(goal: *mut rdk_goal, target: *const f64) -> i32 {
    // SAFETY: the caller's contract.
    let (Some(goal), Ok(target)) = (unsafe { goal.as_mut() }, unsafe {
        array_arg::<3>(target, "")
    }) else {
        return RDK_E_NULL;
    };
    goal.has_look_at = 1;
    goal.look_at = target;
    RDK_OK
}

/// # Safety
/// `tolerances` is NULL or has 6 readable doubles.
unsafe fn tolerances_arg(tolerances: *const f64) -> Result<[f64; 6], Failure> {
    if tolerances.is_null() {
        return Ok([0.0; 6]);
    }
    // SAFETY: the caller's contract.
    let tol = unsafe { array_arg::<6>(tolerances, "") }?;
    if tol.iter().any(|t| t.is_nan() || *t < 0.0) {
        return Err(fail(
            RDK_E_ARGUMENT,
            "a tolerance is NaN or negative (0 is exact, INFINITY free)",
        ));
    }
    Ok(tol)
}

// ---------------------------------------------------------------------------------------------
// The tick path

fn timeout_of(timeout_us: u64) -> Duration {
    Duration::from_micros(if timeout_us == 0 {
        RDK_DEFAULT_TIMEOUT_US
    } else {
        timeout_us
    })
}

/// Checks the output arguments of an answer before anything is sent.
fn check_outputs(s: &rdk_session, joints_out: *mut f64, joints_len: u32) -> Result<(), Failure> {
    if joints_out.is_null() {
        return Err(fail(RDK_E_NULL, "joints_out is NULL"));
    }
    if (joints_len as usize) < dof(s) {
        return Err(fail(
            RDK_E_ARGUMENT,
            "joints_len is shorter than the robot's DoF",
        ));
    }
    Ok(())
}

/// Writes an answer's joints and facts.
///
/// # Safety
/// `joints_out` has at least `answer.dof` writable doubles (checked by `check_outputs`); `info`
/// is NULL or writable.
unsafe fn deliver(answer: &Answer, joints_out: *mut f64, info: *mut rdk_answer_info) {
    let joints = answer.joints();
    // SAFETY: the caller's contract.
    unsafe { std::ptr::copy_nonoverlapping(joints.as_ptr(), joints_out, joints.len()) };
    // SAFETY: the caller's contract.
    if let Some(info) = unsafe { info.as_mut() } {
        *info = rdk_answer_info {
            status: answer.status,
            error: answer.error,
            error_detail: answer.error_detail,
            iterations: answer.iterations,
            sequence: answer.sequence,
            solve_time_ns: answer.solve_time_ns,
            loss: answer.loss,
            pose_errors: answer.pose_errors,
            goals_held: answer.goals_held,
            deadline_missed: answer.deadline_missed,
            paused: u8::from(answer.flags & rangedik_client::protocol::ANSWER_PAUSED != 0),
            too_close: u8::from(answer.flags & rangedik_client::protocol::ANSWER_TOO_CLOSE != 0),
            distance_limited: u8::from(
                answer.flags & rangedik_client::protocol::ANSWER_DISTANCE_LIMITED != 0,
            ),
            limited: answer.limited,
            dof: joints.len() as u32,
            look_at_angle: answer.look_at_angle,
            world_distance: answer.world_distance,
            self_distance: answer.self_distance,
        };
    }
}

fn send_update(s: &mut rdk_session, update: &GoalUpdate) -> Result<u64, Failure> {
    if s.in_flight {
        return Err(fail(
            RDK_E_BUSY,
            "a goal update is already in flight: poll or wait for it first",
        ));
    }
    // A caller's timestamp goes as given; 0 is stamped now by the SDK.
    let sequence = if update.timestamp_ns == 0 {
        s.session.send(update)?
    } else {
        s.session.send_stamped(update, update.timestamp_ns)?
    };
    s.in_flight = true;
    Ok(sequence)
}

fn wait_answer(
    s: &mut rdk_session,
    timeout: Duration,
    joints_out: *mut f64,
    info: *mut rdk_answer_info,
) -> Result<i32, Failure> {
    if !s.in_flight {
        return Err(fail(RDK_E_NOTHING_IN_FLIGHT, "no goal update is in flight"));
    }
    // The SDK drops the request on every outcome but an answer.
    s.in_flight = false;
    let answer = s.session.wait(timeout)?;
    // SAFETY: outputs checked by the caller of this function.
    unsafe { deliver(&answer, joints_out, info) };
    Ok(RDK_OK)
}

/// Sends a pose goal for chain `chain` (the other chains free) and waits for the answer, at
/// most `timeout_us` (0: `RDK_DEFAULT_TIMEOUT_US`). Tolerances are ± per DoF in the goal frame
/// (x, y, z in m, rx, ry, rz in rad; 0 exact, `INFINITY` free; NULL: exact pose).
///
/// Returns 0 when an answer came: the joint targets are in `joints_out` (the first `dof`) and its
/// status, solve time and pose errors in `info` (NULL allowed). A goal the daemon rejects (a
/// non-unit quaternion, an unknown chain) is an answer with `RDK_STATUS_REJECTED`, holding the
/// previous targets. A negative code otherwise, with the message in `rdk_session_last_error`:
/// `RDK_E_ARGUMENT` for a NaN position, quaternion or tolerance, a chain >= `RDK_MAX_CHAINS`, or
/// `joints_len` < dof (nothing is sent then).
///
/// # Safety
/// `session` is NULL or a live handle; `position` has 3, `quaternion_xyzw` 4 and `tolerances` 6
/// readable doubles (NULL allowed); `joints_out` has `joints_len` writable doubles; `info` is
/// NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_solve_pose(
    session: *mut rdk_session,
    chain: u32,
    position: *const f64,
    quaternion_xyzw: *const f64,
    tolerances: *const f64,
    timeout_us: u64,
    joints_out: *mut f64,
    joints_len: u32,
    info: *mut rdk_answer_info,
) -> i32 {
    with_session(session, |s| {
        check_outputs(s, joints_out, joints_len)?;
        // SAFETY: the caller's contract.
        let (position, quaternion, tol) = unsafe {
            (
                array_arg::<3>(position, "position is NULL")?,
                array_arg::<4>(quaternion_xyzw, "quaternion_xyzw is NULL")?,
                tolerances_arg(tolerances)?,
            )
        };
        if chain as usize >= MAX_CHAINS {
            return Err(fail(RDK_E_ARGUMENT, "chain >= RDK_MAX_CHAINS"));
        }
        if position.iter().chain(&quaternion).any(|v| !v.is_finite()) {
            return Err(fail(
                RDK_E_ARGUMENT,
                "the position or quaternion has a NaN or infinite value",
            ));
        }
        let mut update = s.session.goal();
        update.chains[chain as usize] = ChainGoal::with_tolerances(position, quaternion, tol);
        send_update(s, &update)?;
        wait_answer(s, timeout_of(timeout_us), joints_out, info)
    })
}

/// Sends a full goal and waits for its answer; returns as `rdk_session_solve_pose`.
///
/// # Safety
/// `session` is NULL or a live handle; `goal` is NULL or readable; `joints_out` has
/// `joints_len` writable doubles; `info` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_solve(
    session: *mut rdk_session,
    goal: *const rdk_goal,
    timeout_us: u64,
    joints_out: *mut f64,
    joints_len: u32,
    info: *mut rdk_answer_info,
) -> i32 {
    with_session(session, |s| {
        check_outputs(s, joints_out, joints_len)?;
        // SAFETY: the caller's contract.
        let goal = unsafe { goal.as_ref() }.ok_or(fail(RDK_E_NULL, "goal is NULL"))?;
        let update = goal.update_for(s.session.info().session, dof(s) as u32);
        send_update(s, &update)?;
        wait_answer(s, timeout_of(timeout_us), joints_out, info)
    })
}

/// Sends a full goal without waiting (streaming); its sequence number goes to `sequence_out`
/// (NULL allowed). One update may be in flight at a time (`RDK_E_BUSY`).
///
/// # Safety
/// `session` is NULL or a live handle; `goal` is NULL or readable; `sequence_out` is NULL or
/// writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_send(
    session: *mut rdk_session,
    goal: *const rdk_goal,
    sequence_out: *mut u64,
) -> i32 {
    with_session(session, |s| {
        // SAFETY: the caller's contract.
        let goal = unsafe { goal.as_ref() }.ok_or(fail(RDK_E_NULL, "goal is NULL"))?;
        let update = goal.update_for(s.session.info().session, dof(s) as u32);
        let sequence = send_update(s, &update)?;
        // SAFETY: the caller's contract.
        if let Some(out) = unsafe { sequence_out.as_mut() } {
            *out = sequence;
        }
        Ok(RDK_OK)
    })
}

/// The answer to the update in flight, if it has come: 0 with the answer written, `RDK_PENDING`
/// if not yet, a negative code on failure (`RDK_E_NOT_SERVING` once the daemon is gone).
///
/// # Safety
/// `session` is NULL or a live handle; `joints_out` has `joints_len` writable doubles; `info` is
/// NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_poll(
    session: *mut rdk_session,
    joints_out: *mut f64,
    joints_len: u32,
    info: *mut rdk_answer_info,
) -> i32 {
    with_session(session, |s| {
        check_outputs(s, joints_out, joints_len)?;
        if !s.in_flight {
            return Err(fail(RDK_E_NOTHING_IN_FLIGHT, "no goal update is in flight"));
        }
        match s.session.poll() {
            Ok(Some(answer)) => {
                s.in_flight = false;
                // SAFETY: outputs checked above.
                unsafe { deliver(&answer, joints_out, info) };
                Ok(RDK_OK)
            }
            Ok(None) => Ok(RDK_PENDING),
            Err(e) => {
                s.in_flight = false;
                Err(e.into())
            }
        }
    })
}

/// Waits for the answer to the update in flight, at most `timeout_us` (0:
/// `RDK_DEFAULT_TIMEOUT_US`), by the session's wait strategy. On timeout the update is dropped.
///
/// # Safety
/// As [`rdk_session_poll`].
#[no_mangle]
pub unsafe extern "C" fn rdk_session_wait(
    session: *mut rdk_session,
    timeout_us: u64,
    joints_out: *mut f64,
    joints_len: u32,
    info: *mut rdk_answer_info,
) -> i32 {
    with_session(session, |s| {
        check_outputs(s, joints_out, joints_len)?;
        wait_answer(s, timeout_of(timeout_us), joints_out, info)
    })
}

// ---------------------------------------------------------------------------------------------
// Control: configure, reset, telemetry

fn task_of(task: u32) -> Result<Task, Failure> {
    Task::ALL
        .get(task as usize)
        .copied()
        .ok_or(fail(RDK_E_ARGUMENT, "task is not an RDK_TASK_* value"))
}

fn change_of(c: &rdk_change) -> Result<Change, Failure> {
    Ok(match c.kind {
        RDK_CHANGE_WEIGHT => Change::Weight(task_of(c.task)?, c.value),
        RDK_CHANGE_LOSS => Change::Loss(
            task_of(c.task)?,
            LossParams {
                c: c.loss.c,
                a1: c.loss.a1,
                a2: c.loss.a2,
                m: c.loss.m,
                n: c.loss.n,
                one_sided_width: c.loss.one_sided_width,
            },
        ),
        RDK_CHANGE_NOMINAL_DT => Change::NominalDt(c.value),
        RDK_CHANGE_LOOK_AT_CONE => Change::LookAtCone(c.value),
        RDK_CHANGE_MANIPULABILITY_GOAL => Change::ManipulabilityGoal(c.value),
        RDK_CHANGE_BUDGET_US => Change::BudgetMicros(c.value),
        RDK_CHANGE_MAX_ITERATIONS => {
            if !(c.value >= 1.0 && c.value <= u32::MAX as f64 && c.value.fract() == 0.0) {
                return Err(fail(
                    RDK_E_ARGUMENT,
                    "RDK_CHANGE_MAX_ITERATIONS needs a whole number >= 1",
                ));
            }
            Change::MaxIterations(c.value as u32)
        }
        RDK_CHANGE_SOLVER => Change::Solver(match c.value {
            v if v == RDK_SOLVER_NEWTON as f64 => SolverChoice::Newton,
            v if v == RDK_SOLVER_PANOC as f64 => SolverChoice::Panoc,
            _ => {
                return Err(fail(
                    RDK_E_ARGUMENT,
                    "RDK_CHANGE_SOLVER needs RDK_SOLVER_NEWTON or RDK_SOLVER_PANOC",
                ))
            }
        }),
        RDK_CHANGE_VELOCITY_SCALE => Change::VelocityScale(c.value),
        RDK_CHANGE_MAX_DT => Change::MaxDt(c.value),
        _ => return Err(fail(RDK_E_ARGUMENT, "kind is not an RDK_CHANGE_* value")),
    })
}

/// Applies `count` changes together, between two ticks, or none of them (the daemon checks the
/// values: a bad one is `RDK_E_REFUSED` with its message).
///
/// # Safety
/// `session` is NULL or a live handle; `changes` has `count` readable entries.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_configure(
    session: *mut rdk_session,
    changes: *const rdk_change,
    count: u32,
) -> i32 {
    with_session(session, |s| {
        if changes.is_null() {
            return Err(fail(RDK_E_NULL, "changes is NULL"));
        }
        // SAFETY: the caller's contract.
        let changes = unsafe { std::slice::from_raw_parts(changes, count as usize) };
        let changes = changes
            .iter()
            .map(change_of)
            .collect::<Result<Vec<_>, _>>()?;
        s.session.configure(changes)?;
        Ok(RDK_OK)
    })
}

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

/// The newest telemetry sample since the last call: 0 with it in `out`, `RDK_PENDING` when none
/// has come (the first call subscribes; the daemon publishes about every 100 ms).
///
/// # Safety
/// `session` is NULL or a live handle; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_telemetry(
    session: *mut rdk_session,
    out: *mut rdk_telemetry,
) -> i32 {
    with_session(session, |s| {
        if out.is_null() {
            return Err(fail(RDK_E_NULL, "out is NULL"));
        }
        if s.telemetry.is_none() {
            s.telemetry = Some(s.session.telemetry()?);
        }
        let reader = s.telemetry.as_ref().expect("subscribed above");
        let Some(t) = reader.latest()? else {
            return Ok(RDK_PENDING);
        };
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe {
            *out = rdk_telemetry {
                answers: t.answers,
                deadline_misses: t.deadline_misses,
                status_counts: t.status_counts,
                latency_p50_ns: t.latency_p50_ns,
                latency_p99_ns: t.latency_p99_ns,
                latency_max_ns: t.latency_max_ns,
                task_losses: t.task_losses,
                record_drops: u64::from(t.record_drops),
            }
        };
        Ok(RDK_OK)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_static_and_complete() {
        for (v, name) in [
            (0, "converged"),
            (1, "iteration_cap"),
            (2, "budget"),
            (3, "rejected"),
            (4, "numerical_failure"),
            (99, "unknown"),
        ] {
            // SAFETY: static strings.
            let got = unsafe { CStr::from_ptr(rdk_status_name(v)) };
            assert_eq!(got.to_str().unwrap(), name);
        }
        // SAFETY: static string.
        let got = unsafe { CStr::from_ptr(rdk_reject_name(4)) };
        assert_eq!(got.to_str().unwrap(), "non_unit_quaternion");
        assert_eq!(RDK_TASK_WORLD_COLLISION as usize, Task::ALL.len() - 1);
        assert_eq!(Task::ALL[RDK_TASK_JOINT as usize], Task::Joint);
        assert_eq!(Task::ALL[RDK_TASK_LOOK_AT as usize], Task::LookAt);
    }

    #[test]
    fn messages_truncate_and_terminate() {
        let mut buf = [1 as c_char; RDK_MESSAGE_LEN];
        write_message(&mut buf, format_args!("{}", "x".repeat(1000)));
        assert_eq!(buf[RDK_MESSAGE_LEN - 1], 0);
        assert_eq!(buf[RDK_MESSAGE_LEN - 2], b'x' as c_char);
        write_message(&mut buf, format_args!(""));
        assert_eq!(buf[0], 0);
    }

    #[test]
    fn goal_helpers_check_their_arguments() {
        let mut goal = rdk_goal::empty();
        let p = [0.1, 0.2, 0.3];
        let q = [0.0, 0.0, 0.0, 1.0];
        let bad = [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
        let neg = [0.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        // SAFETY: valid pointers, or NULL on purpose.
        unsafe {
            assert_eq!(
                rdk_goal_set_pose(&mut goal, 0, p.as_ptr(), q.as_ptr(), bad.as_ptr()),
                RDK_E_ARGUMENT
            );
            assert_eq!(
                rdk_goal_set_pose(&mut goal, 0, p.as_ptr(), q.as_ptr(), neg.as_ptr()),
                RDK_E_ARGUMENT
            );
            assert_eq!(
                rdk_goal_set_pose(&mut goal, 4, p.as_ptr(), q.as_ptr(), std::ptr::null()),
                RDK_E_ARGUMENT
            );
            assert_eq!(
                rdk_goal_set_pose(&mut goal, 0, std::ptr::null(), q.as_ptr(), std::ptr::null()),
                RDK_E_NULL
            );
            assert_eq!(
                rdk_goal_set_pose(
                    std::ptr::null_mut(),
                    0,
                    p.as_ptr(),
                    q.as_ptr(),
                    std::ptr::null()
                ),
                RDK_E_NULL
            );
            assert_eq!(
                rdk_goal_set_joint_range(&mut goal, 16, 0.0, 1.0, f64::NAN),
                RDK_E_ARGUMENT
            );
            assert_eq!(
                rdk_goal_set_pose(&mut goal, 1, p.as_ptr(), q.as_ptr(), std::ptr::null()),
                RDK_OK
            );
            assert_eq!(
                rdk_goal_set_joint_range(&mut goal, 2, -1.0, 1.0, 0.5),
                RDK_OK
            );
            assert_eq!(rdk_goal_set_look_at(&mut goal, p.as_ptr()), RDK_OK);
        }
        let u = goal.update_for(7, 6);
        assert_eq!((u.session, u.dof, u.flags), (7, 6, FLAG_LOOK_AT));
        assert_eq!(u.chains[1].active, 1);
        assert_eq!(u.chains[1].upper, [0.0; 6]);
        assert_eq!(u.chains[0].active, 0);
        assert_eq!(u.joint_mask, 1 << 2);
        assert_eq!(
            (u.joint_lower[2], u.joint_upper[2], u.joint_preferred[2]),
            (-1.0, 1.0, 0.5)
        );
        // SAFETY: valid pointer.
        unsafe { assert_eq!(rdk_goal_clear_chain(&mut goal, 1), RDK_OK) };
        assert_eq!(goal.update_for(7, 6).chains[1].active, 0);
    }

    #[test]
    fn changes_map_to_the_sdk() {
        let loss = rdk_loss {
            c: 0.1,
            a1: 1.0,
            a2: 10.0,
            m: 2,
            n: 60,
            one_sided_width: 0.1,
        };
        let c = |kind, task, value| rdk_change {
            kind,
            task,
            value,
            loss,
        };
        assert!(
            matches!(change_of(&c(RDK_CHANGE_WEIGHT, RDK_TASK_JERK, 2.0)), Ok(Change::Weight(Task::Jerk, w)) if w == 2.0)
        );
        assert!(matches!(
            change_of(&c(RDK_CHANGE_SOLVER, 0, 1.0)),
            Ok(Change::Solver(SolverChoice::Panoc))
        ));
        assert!(
            matches!(change_of(&c(RDK_CHANGE_LOSS, RDK_TASK_POSITION, 0.0)), Ok(Change::Loss(Task::Position, p)) if p.n == 60)
        );
        for bad in [
            c(RDK_CHANGE_WEIGHT, RDK_TASK_COUNT, 1.0),
            c(99, 0, 0.0),
            c(RDK_CHANGE_SOLVER, 0, 2.0),
            c(RDK_CHANGE_MAX_ITERATIONS, 0, 1.5),
            c(RDK_CHANGE_MAX_ITERATIONS, 0, f64::NAN),
        ] {
            assert_eq!(change_of(&bad).err().map(|f| f.code), Some(RDK_E_ARGUMENT));
        }
    }
}
