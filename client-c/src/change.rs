//! Run-time changes to a session: the `rdk_loss` and `rdk_change` structs, their mapping to the
//! SDK's `Change`, and `rdk_session_configure`.

use rangedik_client::protocol::{Change, LossParams, SolverChoice, Task};

use crate::codes::{
    RDK_CHANGE_BUDGET_US, RDK_CHANGE_LOOK_AT_CONE, RDK_CHANGE_LOSS, RDK_CHANGE_MANIPULABILITY_GOAL,
    RDK_CHANGE_MAX_DT, RDK_CHANGE_MAX_ITERATIONS, RDK_CHANGE_NOMINAL_DT, RDK_CHANGE_SOLVER,
    RDK_CHANGE_VELOCITY_SCALE, RDK_CHANGE_WEIGHT, RDK_E_ARGUMENT, RDK_E_NULL, RDK_OK,
    RDK_SOLVER_NEWTON, RDK_SOLVER_PANOC,
};
use crate::error::{fail, Failure};
use crate::session::{rdk_session, with_session};

/// Loss parameters of a task (the paper's §IV).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_loss {
    /// Gaussian spread c.
    pub c: f64,
    /// Wall height a1.
    pub a1: f64,
    /// Polynomial severity a2.
    pub a2: f64,
    /// Polynomial degree m (even).
    pub m: i32,
    /// Wall steepness n (even).
    pub n: i32,
    /// One-sided range wall half-width s.
    pub one_sided_width: f64,
}

/// One run-time change to a session ([`rdk_session_configure`]).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_change {
    /// An `RDK_CHANGE_*` kind.
    pub kind: u32,
    /// An `RDK_TASK_*` for `RDK_CHANGE_WEIGHT` and `RDK_CHANGE_LOSS`.
    pub task: u32,
    /// The value (see the kind).
    pub value: f64,
    /// The loss parameters for `RDK_CHANGE_LOSS`.
    pub loss: rdk_loss,
}

fn task_of(task: u32) -> Result<Task, Failure> {
    Task::ALL
        .get(task as usize)
        .copied()
        .ok_or(fail(RDK_E_ARGUMENT, "task is not an RDK_TASK_* value"))
}

fn change_of(c: &rdk_change) -> Result<Change, Failure> {
    Ok(match c.kind {
        RDK_CHANGE_WEIGHT => Change::Weight(task_of(c.task)?, c.value),
        RDK_CHANGE_LOSS => Change::Loss(
            task_of(c.task)?,
            LossParams {
                c: c.loss.c,
                a1: c.loss.a1,
                a2: c.loss.a2,
                m: c.loss.m,
                n: c.loss.n,
                one_sided_width: c.loss.one_sided_width,
            },
        ),
        RDK_CHANGE_NOMINAL_DT => Change::NominalDt(c.value),
        RDK_CHANGE_LOOK_AT_CONE => Change::LookAtCone(c.value),
        RDK_CHANGE_MANIPULABILITY_GOAL => Change::ManipulabilityGoal(c.value),
        RDK_CHANGE_BUDGET_US => Change::BudgetMicros(c.value),
        RDK_CHANGE_MAX_ITERATIONS => {
            if !(c.value >= 1.0 && c.value <= u32::MAX as f64 && c.value.fract() == 0.0) {
                return Err(fail(
                    RDK_E_ARGUMENT,
                    "RDK_CHANGE_MAX_ITERATIONS needs a whole number >= 1",
                ));
            }
            Change::MaxIterations(c.value as u32)
        }
        RDK_CHANGE_SOLVER => Change::Solver(match c.value {
            v if v == RDK_SOLVER_NEWTON as f64 => SolverChoice::Newton,
            v if v == RDK_SOLVER_PANOC as f64 => SolverChoice::Panoc,
            _ => {
                return Err(fail(
                    RDK_E_ARGUMENT,
                    "RDK_CHANGE_SOLVER needs RDK_SOLVER_NEWTON or RDK_SOLVER_PANOC",
                ))
            }
        }),
        RDK_CHANGE_VELOCITY_SCALE => Change::VelocityScale(c.value),
        RDK_CHANGE_MAX_DT => Change::MaxDt(c.value),
        _ => return Err(fail(RDK_E_ARGUMENT, "kind is not an RDK_CHANGE_* value")),
    })
}

/// Applies `count` changes together, between two ticks, or none of them (the daemon checks the
/// values: a bad one is `RDK_E_REFUSED` with its message).
///
/// # Safety
/// `session` is NULL or a live handle; `changes` has `count` readable entries.
#[no_mangle]
pub unsafe extern "C" fn rdk_session_configure(
    session: *mut rdk_session,
    changes: *const rdk_change,
    count: u32,
) -> i32 {
    with_session(session, |s| {
        if changes.is_null() {
            return Err(fail(RDK_E_NULL, "changes is NULL"));
        }
        // SAFETY: the caller's contract.
        let changes = unsafe { std::slice::from_raw_parts(changes, count as usize) };
        let changes = changes
            .iter()
            .map(change_of)
            .collect::<Result<Vec<_>, _>>()?;
        s.session.configure(changes)?;
        Ok(RDK_OK)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codes::{RDK_TASK_COUNT, RDK_TASK_JERK, RDK_TASK_POSITION};

    #[test]
    fn changes_map_to_the_sdk() {
        let loss = rdk_loss {
            c: 0.1,
            a1: 1.0,
            a2: 10.0,
            m: 2,
            n: 60,
            one_sided_width: 0.1,
        };
        let c = |kind, task, value| rdk_change {
            kind,
            task,
            value,
            loss,
        };
        assert!(
            matches!(change_of(&c(RDK_CHANGE_WEIGHT, RDK_TASK_JERK, 2.0)), Ok(Change::Weight(Task::Jerk, w)) if w == 2.0)
        );
        assert!(matches!(
            change_of(&c(RDK_CHANGE_SOLVER, 0, 1.0)),
            Ok(Change::Solver(SolverChoice::Panoc))
        ));
        assert!(
            matches!(change_of(&c(RDK_CHANGE_LOSS, RDK_TASK_POSITION, 0.0)), Ok(Change::Loss(Task::Position, p)) if p.n == 60)
        );
        for bad in [
            c(RDK_CHANGE_WEIGHT, RDK_TASK_COUNT, 1.0),
            c(99, 0, 0.0),
            c(RDK_CHANGE_SOLVER, 0, 2.0),
            c(RDK_CHANGE_MAX_ITERATIONS, 0, 1.5),
            c(RDK_CHANGE_MAX_ITERATIONS, 0, f64::NAN),
        ] {
            assert_eq!(change_of(&bad).err().map(|f| f.code), Some(RDK_E_ARGUMENT));
        }
    }
}
