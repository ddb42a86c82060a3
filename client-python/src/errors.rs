//! The Python exceptions, and the SDK's errors made into them.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

use rangedik_client::protocol::ControlErrorKind;

create_exception!(
    rangedik,
    Error,
    PyException,
    "A failure talking to the daemon."
);
create_exception!(
    rangedik,
    NotServingError,
    Error,
    "The daemon is not serving: not running, gone, or the session was closed in it."
);
create_exception!(
    rangedik,
    TimeoutError,
    Error,
    "No answer within the timeout."
);
create_exception!(
    rangedik,
    RefusedError,
    Error,
    "The daemon refused the request (unknown robot, no room, a bad value); nothing changed."
);
create_exception!(
    rangedik,
    ClosedError,
    Error,
    "The session or client was closed."
);

pub(crate) fn to_py(e: rangedik_client::Error) -> PyErr {
    use rangedik_client::Error as E;
    let message = e.to_string();
    match e {
        E::NotServing(_) => NotServingError::new_err(message),
        E::Timeout(_) => TimeoutError::new_err(message),
        E::Refused { kind, message } => {
            RefusedError::new_err(format!("{}: {message}", kind_name(kind)))
        }
        E::Ipc(_) | E::Protocol(_) | E::Busy | E::NothingInFlight => Error::new_err(message),
    }
}

fn kind_name(kind: ControlErrorKind) -> &'static str {
    match kind {
        ControlErrorKind::Malformed => "malformed",
        ControlErrorKind::ProtocolVersion => "protocol_version",
        ControlErrorKind::UnknownRobot => "unknown_robot",
        ControlErrorKind::UnknownSession => "unknown_session",
        ControlErrorKind::InvalidValue => "invalid_value",
        ControlErrorKind::Capacity => "capacity",
        ControlErrorKind::Internal => "internal",
    }
}
