//! A session's telemetry: the `rdk_telemetry` struct and `rdk_session_telemetry`, which
//! subscribes on its first call.

use crate::codes::{RDK_E_NULL, RDK_OK, RDK_PENDING};
use crate::error::fail;
use crate::session::{rdk_session, with_session};

/// A session's telemetry, published by the daemon about every 100 ms.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_telemetry {
    /// Answers sent since the session opened.
    pub answers: u64,
    /// Answers that left after the latency budget.
    pub deadline_misses: u64,
    /// Answers per status (index: `RDK_STATUS_*`).
    pub status_counts: [u64; 5],
    /// Receive-to-send time, median (ns).
    pub latency_p50_ns: u64,
    /// 99th percentile (ns).
    pub latency_p99_ns: u64,
    /// Largest (ns).
    pub latency_max_ns: u64,
    /// Weighted loss per task at the last answer (index: `RDK_TASK_*`).
    pub task_losses: [f64; 10],
    /// Recorded events of the session a recording daemon dropped because its recorder's queue
    /// was full (0 when the daemon does not record).
    pub record_drops: u64,
}

/// The newest telemetry sample since the last call: 0 with it in `out`, `RDK_PENDING` when none
/// has come (the first call subscribes; the daemon publishes about every 100 ms).
///
/// # Safety
/// `session` is NULL or a live handle; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_telemetry(
    session: *mut rdk_session,
    out: *mut rdk_telemetry,
) -> i32 {
    with_session(session, |s| {
        if out.is_null() {
            return Err(fail(RDK_E_NULL, "out is NULL"));
        }
        if s.telemetry.is_none() {
            s.telemetry = Some(s.session.telemetry()?);
        }
        let reader = s.telemetry.as_ref().expect("subscribed above");
        let Some(t) = reader.latest()? else {
            return Ok(RDK_PENDING);
        };
        // SAFETY: checked non-NULL; the caller's contract.
        unsafe {
            *out = rdk_telemetry {
                answers: t.answers,
                deadline_misses: t.deadline_misses,
                status_counts: t.status_counts,
                latency_p50_ns: t.latency_p50_ns,
                latency_p99_ns: t.latency_p99_ns,
                latency_max_ns: t.latency_max_ns,
                task_losses: t.task_losses,
                record_drops: u64::from(t.record_drops),
            }
        };
        Ok(RDK_OK)
    })
}
