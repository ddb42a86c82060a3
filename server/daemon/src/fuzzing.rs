//! The properties that the fuzz targets (`fuzz/`) and the property tests of the normal suite
//! check on arbitrary input: the control decoder and handler, and the goal-update path of a
//! session (validation, then the solver). Each check returns the violated property, so a fuzzer
//! can panic on it and a property test can report it.

use std::time::Instant;

use rangedik_client::protocol::{
    decode, encode, ControlRequest, ControlResponse, GoalUpdate, Status, MAX_DOF, PROTOCOL_VERSION,
};
use rangedik_core::robot::Robot;

use crate::session::{SessionSpec, SessionWorker};
use crate::Daemon;

/// A goal update from arbitrary bytes: the first `size_of::<GoalUpdate>()` of them, zero-padded.
pub fn goal_update_from_bytes(bytes: &[u8]) -> GoalUpdate {
    let mut update = GoalUpdate::new(0, 0);
    let size = std::mem::size_of::<GoalUpdate>().min(bytes.len());
    // SAFETY: `GoalUpdate` is `#[repr(C)]` of integers, floats and byte arrays only, so every bit
    // pattern is a valid value; at most its size is copied into it from a distinct buffer.
    unsafe {
        std::ptr::copy_nonoverlapping(
            bytes.as_ptr(),
            (&mut update as *mut GoalUpdate).cast::<u8>(),
            size,
        );
    }
    update
}

/// [`goal_update_from_bytes`] with the header made right for `worker`'s session when the first
/// byte is even (so that most inputs reach the solver rather than the version check); the
/// timestamp stays arbitrary, and is 0 (the nominal time step) when the second byte is even.
pub fn structured_goal_update(bytes: &[u8], session: u64, dof: usize) -> GoalUpdate {
    let mut update = goal_update_from_bytes(bytes);
    if bytes.first().is_some_and(|b| b % 2 == 0) {
        update.protocol_version = PROTOCOL_VERSION;
        update.session = session;
        update.dof = dof as u32;
        if bytes.get(1).is_some_and(|b| b % 2 == 0) {
            update.timestamp_ns = 0;
        }
    }
    update
}

/// A session worker on the UR5 with the daemon's defaults, for the checks.
pub fn ur5_worker(id: u64) -> (SessionWorker, Robot) {
    let robot = Robot::builtin_ur5();
    let spec = SessionSpec {
        id,
        service: String::new(),
        telemetry_service: String::new(),
        answer_service: String::new(),
        q0: robot.q0.clone(),
        robot: robot.clone(),
        budget_us: 1000.0,
        echo: false,
        world: Default::default(),
    };
    (SessionWorker::new(&spec).expect("the UR5 starts"), robot)
}

/// Answers `update` and checks the answer: it names the session and sequence it answers, holds
/// the robot's DoF count, finite joints within the limits (zero beyond the DoF), and, unless it
/// is a rejection, finite pose errors for every chain with a goal; the worker's own
/// configuration stays finite and within the limits.
pub fn check_answer(
    worker: &mut SessionWorker,
    robot: &Robot,
    update: &GoalUpdate,
) -> Result<(), String> {
    let (sequence, session) = (update.sequence, update.session);
    let answer = worker.answer(update, Instant::now());
    let n = robot.model.dof();
    if answer.sequence != sequence {
        return Err(format!(
            "answer to {} for update {sequence}",
            answer.sequence
        ));
    }
    if answer.dof as usize != n {
        return Err(format!(
            "answer with {} joints for a {n}-joint robot",
            answer.dof
        ));
    }
    let (lower, upper) = (robot.model.lower_limits(), robot.model.upper_limits());
    for j in 0..MAX_DOF {
        let q = answer.q[j];
        if j >= n {
            if q != 0.0 {
                return Err(format!("slot {j} beyond the DoF holds {q}"));
            }
            continue;
        }
        if !(q.is_finite() && q >= lower[j] && q <= upper[j]) {
            return Err(format!(
                "joint {j} = {q} outside [{}, {}]",
                lower[j], upper[j]
            ));
        }
    }
    let rejected = answer.status == Status::Rejected as u32;
    if !rejected {
        if answer.session != session {
            return Err(format!(
                "answer for session {} to {session}",
                answer.session
            ));
        }
        // Chains with a goal report finite errors (the others NaN: no goal).
        let chains = robot.model.chains.len().min(answer.pose_errors.len());
        for c in (0..chains).filter(|&c| update.chains[c].active != 0) {
            if let Some(e) = answer.pose_errors[c].iter().find(|e| !e.is_finite()) {
                return Err(format!("pose error {e} of chain {c} in a solved answer"));
            }
        }
    }
    let joints = worker.joints();
    if let Some(j) =
        (0..n).find(|&j| !(joints[j].is_finite() && joints[j] >= lower[j] && joints[j] <= upper[j]))
    {
        return Err(format!("the session's joint {j} became {}", joints[j]));
    }
    Ok(())
}

/// Handles arbitrary control bytes on a daemon without a pool (so nothing is opened) and checks
/// the response: an error for bytes that are not a request, and a response that encodes and
/// decodes back to itself.
pub fn check_control(daemon: &mut Daemon, bytes: &[u8]) -> Result<(), String> {
    let is_request = decode::<ControlRequest>(bytes).is_ok();
    let response = daemon.handle_bytes(bytes);
    if !is_request && !matches!(response, ControlResponse::Error { .. }) {
        return Err(format!(
            "{bytes:?} is no request, but the answer is {response:?}"
        ));
    }
    let round_trip = decode::<ControlResponse>(&encode(&response));
    if round_trip.as_ref() != Ok(&response) {
        return Err(format!(
            "{response:?} does not survive encoding: {round_trip:?}"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;

    use proptest::prelude::*;

    use super::*;
    use crate::config::ServerConfig;
    use rangedik_client::protocol::ChainGoal;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(10_000))]

        #[test]
        fn arbitrary_control_bytes_get_an_answer(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
            let mut daemon = Daemon::new(ServerConfig::embedded_default(), Arc::new(AtomicBool::new(false)));
            prop_assert_eq!(check_control(&mut daemon, &bytes), Ok(()));
        }

        #[test]
        fn arbitrary_goal_updates_never_give_nan_or_a_joint_outside_its_limits(
            bytes in proptest::collection::vec(any::<u8>(), 0..1400),
        ) {
            let (mut worker, robot) = ur5_worker(7);
            let update = structured_goal_update(&bytes, 7, robot.model.dof());
            prop_assert_eq!(check_answer(&mut worker, &robot, &update), Ok(()));
        }
    }

    /// A tolerance: exact, a range, free, or bad (NaN, negative).
    fn tolerance() -> impl Strategy<Value = f64> {
        prop_oneof![
            Just(0.0),
            0.0..0.2f64,
            Just(f64::INFINITY),
            Just(f64::NAN),
            -0.1..0.0f64,
        ]
    }

    /// A pose goal near and far (up to 2 m out), its quaternion unit or not.
    fn chain_goal() -> impl Strategy<Value = ChainGoal> {
        (
            proptest::array::uniform3(-2.0..2.0f64),
            proptest::array::uniform4(-1.0..1.0f64),
            proptest::array::uniform6(tolerance()),
            any::<bool>(),
        )
            .prop_map(|(p, q, t, unit)| {
                let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-9);
                let q = if unit { q.map(|v| v / norm) } else { q };
                ChainGoal::with_tolerances(p, q, t)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(10_000))]

        #[test]
        fn streams_of_random_goals_keep_every_answer_valid(
            goals in proptest::collection::vec((chain_goal(), 0u64..200_000_000), 1..4),
        ) {
            // Well-formed updates with goals anywhere (unreachable, NaN and negative
            // tolerances, non-unit quaternions) and time steps from 0 (refused) to 0.2 s
            // (beyond max_dt: a pause).
            let (mut worker, robot) = ur5_worker(7);
            let mut timestamp = 1u64;
            for (k, (goal, dt_ns)) in goals.into_iter().enumerate() {
                let mut update = GoalUpdate::new(7, robot.model.dof() as u32);
                update.sequence = k as u64 + 1;
                timestamp += dt_ns;
                update.timestamp_ns = timestamp;
                update.chains[0] = goal;
                prop_assert_eq!(check_answer(&mut worker, &robot, &update), Ok(()));
            }
        }
    }

    #[test]
    fn a_stream_of_arbitrary_updates_keeps_the_session_valid() {
        // One session through a thousand arbitrary updates in a row (the fuzz target's shape):
        // history and time steps carry over from one to the next.
        let (mut worker, robot) = ur5_worker(7);
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..1000 {
            let bytes: Vec<u8> = (0..1300)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    state as u8
                })
                .collect();
            let update = structured_goal_update(&bytes, 7, robot.model.dof());
            assert_eq!(check_answer(&mut worker, &robot, &update), Ok(()));
        }
    }
}
