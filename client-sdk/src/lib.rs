//! Client SDK for the rangedik daemon: the wire protocol ([`protocol`]) and, with the daemon,
//! the session API.
#![deny(missing_docs)]

pub mod protocol;
