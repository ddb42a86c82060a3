//! The tick path: `rdk_session_solve_pose`, `_solve`, `_send`, `_poll` and `_wait`, with one goal
//! update in flight at a time; nothing allocated of its own when it succeeds.

use std::time::Duration;

use rangedik_client::protocol::{ChainGoal, GoalUpdate, MAX_CHAINS};

use crate::answer::{check_outputs, deliver, rdk_answer_info};
use crate::args::array_arg;
use crate::codes::{
    RDK_DEFAULT_TIMEOUT_US, RDK_E_ARGUMENT, RDK_E_BUSY, RDK_E_NOTHING_IN_FLIGHT, RDK_E_NULL,
    RDK_OK, RDK_PENDING,
};
use crate::error::{fail, Failure};
use crate::goal::{rdk_goal, tolerances_arg};
use crate::session::{dof, rdk_session, with_session};

fn timeout_of(timeout_us: u64) -> Duration {
    Duration::from_micros(if timeout_us == 0 {
        RDK_DEFAULT_TIMEOUT_US
    } else {
        timeout_us
    })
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
