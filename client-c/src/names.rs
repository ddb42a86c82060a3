//! The names of an answer's status and of the daemon's reasons for rejecting a goal: static C
//! strings.

use std::ffi::{c_char, CStr};

use rangedik_client::protocol::Status;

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

#[cfg(test)]
mod tests {
    use super::*;
    use rangedik_client::protocol::Task;

    use crate::codes::{RDK_TASK_JOINT, RDK_TASK_LOOK_AT, RDK_TASK_WORLD_COLLISION};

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
}
