//! Goals: the `rdk_chain_goal` and `rdk_goal` structs, `rdk_goal_init` and the
//! `rdk_goal_set_*` / `rdk_goal_clear_chain` helpers, and the wire update a goal becomes.

use rangedik_client::protocol::{ChainGoal, GoalUpdate, FLAG_LOOK_AT, MAX_CHAINS, MAX_DOF};

use crate::args::array_arg;
use crate::codes::{RDK_E_ARGUMENT, RDK_E_NULL, RDK_OK};
use crate::error::{fail, Failure};

/// The goal for one end effector: a pose and, per DoF in the goal frame (x, y, z in m, then
/// rx, ry, rz in rad), a range `[lower, upper]` with an optional preferred value (NaN: none).
/// `lower == upper == 0` is an exact goal; `±INFINITY` leaves a DoF free.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_chain_goal {
    /// Goal position, base frame (m).
    pub position: [f64; 3],
    /// Goal orientation, unit quaternion x, y, z, w, base frame.
    pub quaternion_xyzw: [f64; 4],
    /// Per-DoF lower bounds.
    pub lower: [f64; 6],
    /// Per-DoF upper bounds.
    pub upper: [f64; 6],
    /// Per-DoF preferred values inside the range; NaN for none.
    pub preferred: [f64; 6],
    /// 1: this chain has a goal; 0: its end effector is free.
    pub active: u32,
    /// Zero.
    pub reserved: u32,
}

/// A full goal: every chain, joint-space ranges, a look-at target. [`rdk_goal_init`] clears it;
/// the `rdk_goal_set_*` helpers fill it, or write the fields directly. The daemon checks it
/// (an invalid goal is answered with `RDK_STATUS_REJECTED`).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct rdk_goal {
    /// Per end effector, in the robot's chain order.
    pub chains: [rdk_chain_goal; 4],
    /// 1: `look_at` holds a target for the camera.
    pub has_look_at: u32,
    /// Bit j set: joint j has a range in `joint_lower/upper/preferred`.
    pub joint_mask: u32,
    /// Look-at target, base frame (m).
    pub look_at: [f64; 3],
    /// Joint-space lower bounds.
    pub joint_lower: [f64; 16],
    /// Joint-space upper bounds.
    pub joint_upper: [f64; 16],
    /// Joint-space preferred values (NaN: none).
    pub joint_preferred: [f64; 16],
    /// The caller's timestamp (ns, any monotonic clock) from which the daemon takes the time
    /// step; 0: the library stamps the update with the time of sending.
    pub timestamp_ns: u64,
}

/// Clears `goal`: no chain active, no joint ranges, no look-at, timestamp 0.
///
/// # Safety
/// `goal` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_init(goal: *mut rdk_goal) -> i32 {
    // SAFETY: the caller's contract.
    let Some(goal) = (unsafe { goal.as_mut() }) else {
        return RDK_E_NULL;
    };
    *goal = rdk_goal::empty();
    RDK_OK
}

impl rdk_goal {
    fn empty() -> Self {
        let none = ChainGoal::NONE;
        Self {
            chains: [rdk_chain_goal {
                position: none.position,
                quaternion_xyzw: none.quaternion,
                lower: none.lower,
                upper: none.upper,
                preferred: none.preferred,
                active: 0,
                reserved: 0,
            }; MAX_CHAINS],
            has_look_at: 0,
            joint_mask: 0,
            look_at: [0.0; 3],
            joint_lower: [0.0; MAX_DOF],
            joint_upper: [0.0; MAX_DOF],
            joint_preferred: [f64::NAN; MAX_DOF],
            timestamp_ns: 0,
        }
    }

    /// The wire update for `session`.
    pub(crate) fn update_for(&self, session: u64, dof: u32) -> GoalUpdate {
        let mut u = GoalUpdate::new(session, dof);
        for (dst, src) in u.chains.iter_mut().zip(&self.chains) {
            *dst = ChainGoal {
                position: src.position,
                quaternion: src.quaternion_xyzw,
                lower: src.lower,
                upper: src.upper,
                preferred: src.preferred,
                active: u8::from(src.active != 0),
                reserved: [0; 7],
            };
        }
        if self.has_look_at != 0 {
            u.flags |= FLAG_LOOK_AT;
            u.look_at = self.look_at;
        }
        u.joint_mask = self.joint_mask;
        u.joint_lower = self.joint_lower;
        u.joint_upper = self.joint_upper;
        u.joint_preferred = self.joint_preferred;
        u.timestamp_ns = self.timestamp_ns;
        u
    }
}

/// Sets chain `chain`'s goal: a pose with symmetric tolerances ± `tolerances[i]` per DoF in the
/// goal frame (0 exact, `INFINITY` free; NULL: exact in all six). No preferred values.
/// `RDK_E_ARGUMENT` for a chain >= `RDK_MAX_CHAINS` or a NaN or negative tolerance.
///
/// # Safety
/// `goal` is NULL or writable; `position` has 3, `quaternion_xyzw` 4 and `tolerances` (NULL
/// allowed) 6 readable doubles.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_set_pose(
    goal: *mut rdk_goal,
    chain: u32,
    position: *const f64,
    quaternion_xyzw: *const f64,
    tolerances: *const f64,
) -> i32 {
    // SAFETY: the caller's contract.
    let tol = match unsafe { tolerances_arg(tolerances) } {
        Ok(t) => t,
        Err(f) => return f.code,
    };
    let lower = tol.map(|t| -t);
    // SAFETY: the caller's contract.
    unsafe {
        set_chain(
            goal,
            chain,
            position,
            quaternion_xyzw,
            &lower,
            &tol,
            &[f64::NAN; 6],
        )
    }
}

/// Sets chain `chain`'s goal with a range `[lower[i], upper[i]]` per DoF in the goal frame and
/// optional preferred values (`preferred` NULL, or NaN entries: none). The daemon checks the
/// ranges (`l <= u`, preferred inside).
///
/// # Safety
/// `goal` is NULL or writable; `position` 3, `quaternion_xyzw` 4, `lower` and `upper` 6 and
/// `preferred` (NULL allowed) 6 readable doubles.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_set_ranges(
    goal: *mut rdk_goal,
    chain: u32,
    position: *const f64,
    quaternion_xyzw: *const f64,
    lower: *const f64,
    upper: *const f64,
    preferred: *const f64,
) -> i32 {
    // SAFETY: the caller's contract.
    let arrays = unsafe {
        (
            array_arg::<6>(lower, "lower is NULL"),
            array_arg::<6>(upper, "upper is NULL"),
        )
    };
    let (Ok(lower), Ok(upper)) = arrays else {
        return RDK_E_NULL;
    };
    let preferred = if preferred.is_null() {
        [f64::NAN; 6]
    } else {
        // SAFETY: the caller's contract.
        match unsafe { array_arg::<6>(preferred, "") } {
            Ok(p) => p,
            Err(f) => return f.code,
        }
    };
    // SAFETY: the caller's contract.
    unsafe {
        set_chain(
            goal,
            chain,
            position,
            quaternion_xyzw,
            &lower,
            &upper,
            &preferred,
        )
    }
}

/// # Safety
/// As [`rdk_goal_set_ranges`].
unsafe fn set_chain(
    goal: *mut rdk_goal,
    chain: u32,
    position: *const f64,
    quaternion_xyzw: *const f64,
    lower: &[f64; 6],
    upper: &[f64; 6],
    preferred: &[f64; 6],
) -> i32 {
    // SAFETY: the caller's contract.
    let Some(goal) = (unsafe { goal.as_mut() }) else {
        return RDK_E_NULL;
    };
    if chain as usize >= MAX_CHAINS {
        return RDK_E_ARGUMENT;
    }
    // SAFETY: the caller's contract.
    let arrays = unsafe {
        (
            array_arg::<3>(position, ""),
            array_arg::<4>(quaternion_xyzw, ""),
        )
    };
    let (Ok(position), Ok(quaternion_xyzw)) = arrays else {
        return RDK_E_NULL;
    };
    goal.chains[chain as usize] = rdk_chain_goal {
        position,
        quaternion_xyzw,
        lower: *lower,
        upper: *upper,
        preferred: *preferred,
        active: 1,
        reserved: 0,
    };
    RDK_OK
}

/// Frees chain `chain`'s end effector (no goal).
///
/// # Safety
/// `goal` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_clear_chain(goal: *mut rdk_goal, chain: u32) -> i32 {
    // SAFETY: the caller's contract.
    let Some(goal) = (unsafe { goal.as_mut() }) else {
        return RDK_E_NULL;
    };
    if chain as usize >= MAX_CHAINS {
        return RDK_E_ARGUMENT;
    }
    goal.chains[chain as usize] = rdk_goal::empty().chains[0];
    RDK_OK
}

/// Gives joint `joint` a range `[lower, upper]` with a preferred value (NaN: none).
///
/// # Safety
/// `goal` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_set_joint_range(
    goal: *mut rdk_goal,
    joint: u32,
    lower: f64,
    upper: f64,
    preferred: f64,
) -> i32 {
    // SAFETY: the caller's contract.
    let Some(goal) = (unsafe { goal.as_mut() }) else {
        return RDK_E_NULL;
    };
    let j = joint as usize;
    if j >= MAX_DOF {
        return RDK_E_ARGUMENT;
    }
    goal.joint_mask |= 1 << j;
    (
        goal.joint_lower[j],
        goal.joint_upper[j],
        goal.joint_preferred[j],
    ) = (lower, upper, preferred);
    RDK_OK
}

/// Points the camera at `target` (base frame, m); the robot's config must have a camera.
///
/// # Safety
/// `goal` is NULL or writable; `target` has 3 readable doubles.
#[no_mangle]
pub unsafe extern "C" fn rdk_goal_set_look_at(goal: *mut rdk_goal, target: *const f64) -> i32 {
    // SAFETY: the caller's contract.
    let (Some(goal), Ok(target)) = (unsafe { goal.as_mut() }, unsafe {
        array_arg::<3>(target, "")
    }) else {
        return RDK_E_NULL;
    };
    goal.has_look_at = 1;
    goal.look_at = target;
    RDK_OK
}

/// # Safety
/// `tolerances` is NULL or has 6 readable doubles.
pub(crate) unsafe fn tolerances_arg(tolerances: *const f64) -> Result<[f64; 6], Failure> {
    if tolerances.is_null() {
        return Ok([0.0; 6]);
    }
    // SAFETY: the caller's contract.
    let tol = unsafe { array_arg::<6>(tolerances, "") }?;
    if tol.iter().any(|t| t.is_nan() || *t < 0.0) {
        return Err(fail(
            RDK_E_ARGUMENT,
            "a tolerance is NaN or negative (0 is exact, INFINITY free)",
        ));
    }
    Ok(tol)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goal_helpers_check_their_arguments() {
        let mut goal = rdk_goal::empty();
        let p = [0.1, 0.2, 0.3];
        let q = [0.0, 0.0, 0.0, 1.0];
        let bad = [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
        let neg = [0.0, -1.0, 0.0, 0.0, 0.0, 0.0];
        // SAFETY: valid pointers, or NULL on purpose.
        unsafe {
            assert_eq!(
                rdk_goal_set_pose(&mut goal, 0, p.as_ptr(), q.as_ptr(), bad.as_ptr()),
                RDK_E_ARGUMENT
            );
            assert_eq!(
                rdk_goal_set_pose(&mut goal, 0, p.as_ptr(), q.as_ptr(), neg.as_ptr()),
                RDK_E_ARGUMENT
            );
            assert_eq!(
                rdk_goal_set_pose(&mut goal, 4, p.as_ptr(), q.as_ptr(), std::ptr::null()),
                RDK_E_ARGUMENT
            );
            assert_eq!(
                rdk_goal_set_pose(&mut goal, 0, std::ptr::null(), q.as_ptr(), std::ptr::null()),
                RDK_E_NULL
            );
            assert_eq!(
                rdk_goal_set_pose(
                    std::ptr::null_mut(),
                    0,
                    p.as_ptr(),
                    q.as_ptr(),
                    std::ptr::null()
                ),
                RDK_E_NULL
            );
            assert_eq!(
                rdk_goal_set_joint_range(&mut goal, 16, 0.0, 1.0, f64::NAN),
                RDK_E_ARGUMENT
            );
            assert_eq!(
                rdk_goal_set_pose(&mut goal, 1, p.as_ptr(), q.as_ptr(), std::ptr::null()),
                RDK_OK
            );
            assert_eq!(
                rdk_goal_set_joint_range(&mut goal, 2, -1.0, 1.0, 0.5),
                RDK_OK
            );
            assert_eq!(rdk_goal_set_look_at(&mut goal, p.as_ptr()), RDK_OK);
        }
        let u = goal.update_for(7, 6);
        assert_eq!((u.session, u.dof, u.flags), (7, 6, FLAG_LOOK_AT));
        assert_eq!(u.chains[1].active, 1);
        assert_eq!(u.chains[1].upper, [0.0; 6]);
        assert_eq!(u.chains[0].active, 0);
        assert_eq!(u.joint_mask, 1 << 2);
        assert_eq!(
            (u.joint_lower[2], u.joint_upper[2], u.joint_preferred[2]),
            (-1.0, 1.0, 0.5)
        );
        // SAFETY: valid pointer.
        unsafe { assert_eq!(rdk_goal_clear_chain(&mut goal, 1), RDK_OK) };
        assert_eq!(goal.update_for(7, 6).chains[1].active, 0);
    }
}
