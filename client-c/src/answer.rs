//! Answers on the C side: `rdk_answer_info`, the check of the caller's output arguments before
//! anything is sent, and writing an answer's joints and facts into them.

use rangedik_client::protocol::Answer;

use crate::codes::{RDK_E_ARGUMENT, RDK_E_NULL};
use crate::error::{fail, Failure};
use crate::session::{dof, rdk_session};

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

/// Checks the output arguments of an answer before anything is sent.
pub(crate) fn check_outputs(
    s: &rdk_session,
    joints_out: *mut f64,
    joints_len: u32,
) -> Result<(), Failure> {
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
pub(crate) unsafe fn deliver(answer: &Answer, joints_out: *mut f64, info: *mut rdk_answer_info) {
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
