//! Client SDK for the rangedik daemon (wire protocol and session API; see issue 3).
#![deny(missing_docs)]
