//! The parsing of Python arguments into the protocol's values: task and wait names, float
//! sequences, quaternions, timeouts, poses.

use std::time::Duration;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use rangedik_client::protocol::{Task, WaitStrategy};

pub(crate) const TASK_NAMES: [(&str, Task); 10] = [
    ("position", Task::Position),
    ("rotation", Task::Rotation),
    ("velocity", Task::Velocity),
    ("acceleration", Task::Acceleration),
    ("jerk", Task::Jerk),
    ("manipulability", Task::Manipulability),
    ("self_collision", Task::SelfCollision),
    ("look_at", Task::LookAt),
    ("joint", Task::Joint),
    ("world_collision", Task::WorldCollision),
];

pub(crate) fn task_of(name: &str) -> PyResult<Task> {
    TASK_NAMES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            let names: Vec<_> = TASK_NAMES.iter().map(|(n, _)| *n).collect();
            PyValueError::new_err(format!(
                "unknown task {name:?}; tasks: {}",
                names.join(", ")
            ))
        })
}

pub(crate) fn wait_of(name: &str) -> PyResult<WaitStrategy> {
    match name {
        "spin" => Ok(WaitStrategy::Spin),
        "hybrid" => Ok(WaitStrategy::Hybrid),
        "block" => Ok(WaitStrategy::Block),
        _ => Err(PyValueError::new_err(format!(
            "wait must be \"spin\", \"hybrid\" or \"block\", not {name:?}"
        ))),
    }
}

/// `N` floats from any sequence (a list, a tuple, a numpy array).
pub(crate) fn floats<const N: usize>(what: &str, values: &Bound<'_, PyAny>) -> PyResult<[f64; N]> {
    let v: Vec<f64> = values
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{what} must be a sequence of {N} floats")))?;
    v.try_into().map_err(|v: Vec<f64>| {
        PyValueError::new_err(format!("{what} must have {N} values, not {}", v.len()))
    })
}

pub(crate) fn quaternion_or_identity(q: Option<&Bound<'_, PyAny>>) -> PyResult<[f64; 4]> {
    q.map_or(Ok([0.0, 0.0, 0.0, 1.0]), |q| floats::<4>("quaternion", q))
}

pub(crate) fn timeout_of(seconds: f64) -> PyResult<Duration> {
    if seconds.is_finite() && seconds > 0.0 {
        Ok(Duration::from_secs_f64(seconds))
    } else {
        Err(PyValueError::new_err(format!(
            "timeout must be a positive number of seconds, not {seconds}"
        )))
    }
}

pub(crate) fn check_pose(position: &[f64; 3], quaternion: &[f64; 4]) -> PyResult<()> {
    if position.iter().chain(quaternion).any(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(
            "the position or quaternion has a NaN or infinite value",
        ));
    }
    Ok(())
}
