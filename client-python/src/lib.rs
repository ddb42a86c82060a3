//! The `rangedik` Python package's native module, `rangedik._rangedik`: the Rust SDK wrapped
//! with PyO3 (abi3, CPython >= 3.8). `python/rangedik/__init__.py` re-exports it and
//! `_rangedik.pyi` types it.
//!
//! Objects are tied to the thread that made them (`unsendable`): iceoryx2's ports are not
//! `Send`. The wait for an answer releases the GIL, so other Python threads run meanwhile.
//!
//! - `errors`: the Python exceptions, and the SDK's errors made into them;
//! - `args`: Python arguments parsed into the protocol's values (task and wait names, float
//!   sequences, timeouts, poses);
//! - `client`: the `Client` class: the connection, opening sessions, the collision world;
//! - `session`: the `Session` class: goals sent and answered, settings, reset, close;
//! - `goal`: the `Goal` class: a full goal update built by chained setters;
//! - `answer`: the `Answer` class, and the names of its status and rejection codes;
//! - `telemetry`: a session's telemetry sample, waited for and made into a dict.

mod answer;
mod args;
mod client;
mod errors;
mod goal;
mod session;
mod telemetry;

use pyo3::prelude::*;

use answer::Answer;
use args::TASK_NAMES;
use client::Client;
use errors::{ClosedError, Error, NotServingError, RefusedError, TimeoutError};
use goal::Goal;
use session::Session;

#[pymodule]
fn _rangedik(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Client>()?;
    m.add_class::<Session>()?;
    m.add_class::<Goal>()?;
    m.add_class::<Answer>()?;
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("NotServingError", py.get_type::<NotServingError>())?;
    m.add("TimeoutError", py.get_type::<TimeoutError>())?;
    m.add("RefusedError", py.get_type::<RefusedError>())?;
    m.add("ClosedError", py.get_type::<ClosedError>())?;
    m.add("TASKS", TASK_NAMES.map(|(n, _)| n).to_vec())?;
    Ok(())
}
