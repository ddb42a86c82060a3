//! Client SDK for the rangedik daemon.
//!
//! ```no_run
//! use std::time::Duration;
//! use rangedik_client::{Client, protocol::ChainGoal};
//!
//! let client = Client::connect("rangedik")?;
//! let mut session = client.open_session("ur5", None)?;
//! let mut goal = session.goal();
//! goal.chains[0] = ChainGoal::with_tolerances(
//!     [0.45, 0.11, 0.45], [-0.7071068, 0.7071068, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY]);
//! let answer = session.solve(&goal, Duration::from_millis(10))?;
//! println!("{:?} {:?}", answer.joints(), answer.status());
//! # Ok::<(), rangedik_client::Error>(())
//! ```
#![deny(missing_docs)]

mod client;
pub mod protocol;

pub use client::{
    current_cpu, load_ipc_config, Client, Error, Session, TelemetryReader, BLOCK_SLICE,
    DEFAULT_SPIN, LIVENESS_PERIOD,
};
