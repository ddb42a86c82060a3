//! A session's telemetry: the wait for a sample and the sample as a dict.

use std::time::{Duration, Instant};

use pyo3::prelude::*;
use pyo3::types::PyDict;

use rangedik_client::protocol::Telemetry;
use rangedik_client::TelemetryReader;

use crate::answer::status_name;
use crate::args::TASK_NAMES;
use crate::errors::to_py;

/// The newest sample, polled until `deadline` (Python's signals checked meanwhile); None if none
/// came.
pub(crate) fn latest_by(
    py: Python<'_>,
    reader: &TelemetryReader,
    deadline: Instant,
) -> PyResult<Option<Telemetry>> {
    loop {
        if let Some(t) = reader.latest().map_err(to_py)? {
            return Ok(Some(t));
        }
        if Instant::now() >= deadline {
            return Ok(None);
        }
        py.check_signals()?;
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The sample as the dict `Session.telemetry` returns.
pub(crate) fn dict_of<'py>(py: Python<'py>, t: &Telemetry) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("answers", t.answers)?;
    d.set_item("deadline_misses", t.deadline_misses)?;
    // Recorded events dropped by a recording daemon's full queue (0 when not recording).
    d.set_item("record_drops", t.record_drops)?;
    let counts = PyDict::new(py);
    for (status, count) in t.status_counts.iter().enumerate() {
        counts.set_item(status_name(status as u32), count)?;
    }
    d.set_item("status_counts", counts)?;
    d.set_item("latency_p50_ns", t.latency_p50_ns)?;
    d.set_item("latency_p99_ns", t.latency_p99_ns)?;
    d.set_item("latency_max_ns", t.latency_max_ns)?;
    let losses = PyDict::new(py);
    for ((name, _), loss) in TASK_NAMES.iter().zip(t.task_losses) {
        losses.set_item(name, loss)?;
    }
    d.set_item("task_losses", losses)?;
    Ok(d)
}
