//! The `Answer` class: the daemon's answer to one goal, and the names of its status and
//! rejection codes.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use rangedik_client::protocol::{
    Answer as WireAnswer, ErrorCode, Status, ANSWER_DISTANCE_LIMITED, ANSWER_PAUSED,
    ANSWER_TOO_CLOSE, MAX_CHAINS, MAX_DOF,
};

use crate::errors::Error;

/// The status names, as the C ABI names them.
pub(crate) fn status_name(status: u32) -> String {
    match Status::from_u32(status) {
        Some(Status::Converged) => "converged".into(),
        Some(Status::IterationCap) => "iteration_cap".into(),
        Some(Status::Budget) => "budget".into(),
        Some(Status::Rejected) => "rejected".into(),
        Some(Status::NumericalFailure) => "numerical_failure".into(),
        None => format!("unknown_{status}"),
    }
}

fn reject_name(error: u32) -> Option<String> {
    let name = match ErrorCode::from_u32(error)? {
        ErrorCode::None => return None,
        ErrorCode::ProtocolVersion => "protocol_version",
        ErrorCode::UnknownSession => "unknown_session",
        ErrorCode::NonFinitePose => "non_finite_pose",
        ErrorCode::NonUnitQuaternion => "non_unit_quaternion",
        ErrorCode::BadRange => "bad_range",
        ErrorCode::WrongDof => "wrong_dof",
        ErrorCode::BadTimeStep => "bad_time_step",
        ErrorCode::UnknownChain => "unknown_chain",
        ErrorCode::BadLookAt => "bad_look_at",
        ErrorCode::BadJointRange => "bad_joint_range",
        ErrorCode::Malformed => "malformed",
    };
    Some(name.into())
}

/// The daemon's answer to one goal.
#[pyclass(module = "rangedik", frozen)]
pub(crate) struct Answer {
    wire: WireAnswer,
    chains: usize,
}

impl Answer {
    pub(crate) fn new(wire: &WireAnswer, chains: usize) -> Self {
        Self {
            wire: *wire,
            chains: chains.min(MAX_CHAINS),
        }
    }
}

#[pymethods]
impl Answer {
    /// The joint targets (numpy float64, one per joint). Never NaN, always within the limits.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.wire.joints())
    }

    /// "converged", "iteration_cap", "budget", "rejected" or "numerical_failure".
    #[getter]
    fn status(&self) -> String {
        status_name(self.wire.status)
    }

    /// Receive-to-send time in the daemon (ns).
    #[getter]
    fn solve_time_ns(&self) -> u64 {
        self.wire.solve_time_ns
    }

    /// Per end effector: position (m) and rotation (rad) error per DoF in the goal frame
    /// (numpy, shape chains × 6).
    #[getter]
    fn pose_errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self.wire.pose_errors[..self.chains]
            .iter()
            .map(|r| r.to_vec())
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| Error::new_err(e.to_string()))
    }

    /// Per end effector: which of its six DoF ranges hold.
    #[getter]
    fn goals_held(&self) -> Vec<[bool; 6]> {
        self.wire.goals_held[..self.chains]
            .iter()
            .map(|&bits| std::array::from_fn(|i| bits & (1 << i) != 0))
            .collect()
    }

    /// Why the daemon rejected the goal (e.g. "non_unit_quaternion"), or None.
    #[getter]
    fn error(&self) -> Option<String> {
        reject_name(self.wire.error)
    }

    /// Where the rejected input is (a chain, chain · 8 + DoF, or a joint).
    #[getter]
    fn error_detail(&self) -> u32 {
        self.wire.error_detail
    }

    /// The sequence number of the update this answers.
    #[getter]
    fn sequence(&self) -> u64 {
        self.wire.sequence
    }

    /// Solver iterations.
    #[getter]
    fn iterations(&self) -> u32 {
        self.wire.iterations
    }

    /// The objective's value at the answer (NaN when rejected).
    #[getter]
    fn loss(&self) -> f64 {
        self.wire.loss
    }

    /// True when the answer left after the session's latency budget.
    #[getter]
    fn deadline_missed(&self) -> bool {
        self.wire.deadline_missed != 0
    }

    /// Indices of the joints held at their velocity or acceleration bound this tick.
    #[getter]
    fn limited(&self) -> Vec<usize> {
        (0..MAX_DOF)
            .filter(|j| self.wire.limited & (1 << j) != 0)
            .collect()
    }

    /// True when the stream had paused and this tick restarted at rest.
    #[getter]
    fn paused(&self) -> bool {
        self.wire.flags & ANSWER_PAUSED != 0
    }

    /// The look-at angle (rad) at the answer; NaN without a look-at target.
    #[getter]
    fn look_at_angle(&self) -> f64 {
        self.wire.look_at_angle
    }

    /// The smallest robot–obstacle distance at the answer (m; negative: overlap); NaN when the
    /// daemon's world has no obstacles.
    #[getter]
    fn world_distance(&self) -> f64 {
        self.wire.world_distance
    }

    /// The smallest distance of a checked self-collision pair at the answer (m; negative:
    /// overlap); NaN when the robot has no checked pair.
    #[getter]
    fn self_distance(&self) -> f64 {
        self.wire.self_distance
    }

    /// True when `world_distance` is below the world's `min_distance` or `self_distance` below
    /// the robot's `self_collision.min_distance` (it was already that close: this answer moves
    /// the pair apart, never closer).
    #[getter]
    fn too_close(&self) -> bool {
        self.wire.flags & ANSWER_TOO_CLOSE != 0
    }

    /// True when a distance limit changed this answer.
    #[getter]
    fn distance_limited(&self) -> bool {
        self.wire.flags & ANSWER_DISTANCE_LIMITED != 0
    }

    fn __repr__(&self) -> String {
        format!(
            "rangedik.Answer(status={:?}, joints={:?}, solve_time_ns={})",
            self.status(),
            self.wire.joints(),
            self.wire.solve_time_ns
        )
    }
}
