//! The `RDK_*` constants of the header (return codes, answer statuses, sizes, wait strategies,
//! task and change kinds, solvers) and the compile-time checks that they are the SDK's values.

use rangedik_client::protocol::{Status, Task, MAX_CHAINS, MAX_DOF};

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
