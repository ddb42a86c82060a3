//! The C ABI of the rangedik client SDK: `librangedik_c.so` / `librangedik_c.a` and the
//! generated header `include/rangedik.h` (the C++ wrapper `include/rangedik.hpp` sits on it).
//!
//! One implementation of the protocol, the Rust SDK's: every function here converts C arguments,
//! calls [`rangedik_client`] and converts back.
//!
//! - Handles: `rdk_client` and `rdk_session` are opaque and heap-allocated once, at connect and
//!   open. Everything else (`rdk_error`, `rdk_answer_info`, `rdk_goal`, `rdk_change`,
//!   `rdk_telemetry`) is a plain struct the caller declares.
//! - Errors: functions that return `int32_t` return [`RDK_OK`] (0), a positive "not yet"
//!   ([`RDK_PENDING`]) or a negative `RDK_E_*` code. The message of the last failure of a session
//!   is [`rdk_session_last_error`]; connect and open write theirs into the caller's `rdk_error`.
//!   No function panics across the ABI: a panic inside becomes [`RDK_E_PANIC`].
//! - The tick path (`rdk_session_solve_pose`, `_solve`, `_send`, `_poll`, `_wait`) allocates
//!   nothing of its own when it succeeds (iceoryx2 0.10 makes one 48-byte allocation per request;
//!   `tests/c_abi.rs` counts them).
//!
//! One module a concern, in the order of the header (cbindgen writes declarations in the order
//! it meets them), all re-exported here:
//! - `codes`: the `RDK_*` constants (return codes, statuses, sizes, wait strategies, task and
//!   change kinds, solvers), checked against the SDK's values.
//! - `names`: `rdk_status_name` and `rdk_reject_name`.
//! - `error`: `rdk_error`, the `Failure` type, the message writer, the panic guard, the reports,
//!   `rdk_code_name` and `rdk_error_message`.
//! - `args`: reading C strings and arrays.
//! - `client`: `rdk_client`: connect, free, the robots offered.
//! - `world`: the collision world: `RDK_SHAPE_*` and `rdk_world_*`.
//! - `session`: `rdk_session`: open, close, facts, last error, wait strategy.
//! - `goal`: `rdk_goal`, `rdk_chain_goal`, `rdk_goal_init` and the `rdk_goal_set_*` helpers.
//! - `answer`: `rdk_answer_info` and writing an answer into the caller's buffers.
//! - `tick`: the tick path: solve_pose, solve, send, poll, wait.
//! - `change`: `rdk_loss`, `rdk_change` and `rdk_session_configure`.
//! - `reset`: `rdk_session_reset` and `rdk_session_reset_too_close`.
//! - `telemetry`: `rdk_telemetry` and `rdk_session_telemetry`.
#![allow(non_camel_case_types)]

// One group a line: rustfmt would sort a group of `mod` lines, and their order is the header's.
mod codes;

mod names;

mod error;

mod args;

mod client;

mod world;

mod session;

mod goal;

mod answer;

mod tick;

mod change;

mod reset;

mod telemetry;

pub use answer::*;
pub use change::*;
pub use client::*;
pub use codes::*;
pub use error::*;
pub use goal::*;
pub use names::*;
pub use reset::*;
pub use session::*;
pub use telemetry::*;
pub use tick::*;
pub use world::*;
