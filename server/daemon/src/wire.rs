//! Conversions between the wire protocol and the solver's types, with every check of the edge.

use nalgebra::Point3;
use rangedik_client::protocol::{self as wire, ErrorCode, FLAG_LOOK_AT, PROTOCOL_VERSION};

use rangedik_core::goals::{DofRange, GoalError, Goals, PoseGoal, MAX_CHAINS};
use rangedik_core::model::MAX_DOF;
use rangedik_core::settings::{LossParams, TaskKind};
use rangedik_core::solver::{Answer, Status};

// The wire's fixed slots are the solver's.
const _: () = assert!(wire::MAX_DOF == MAX_DOF && wire::MAX_CHAINS == MAX_CHAINS);

/// A rejected update: the code and its detail.
pub type Rejection = (ErrorCode, u32);

fn range(lower: f64, upper: f64, preferred: f64) -> DofRange {
    DofRange {
        lower,
        upper,
        preferred: (!preferred.is_nan()).then_some(preferred),
    }
}

/// Maps a solver goal error to its wire code and detail.
pub fn rejection(e: &GoalError) -> Rejection {
    match *e {
        GoalError::NonFinitePose { chain } => (ErrorCode::NonFinitePose, chain as u32),
        GoalError::NonUnitQuaternion { chain, .. } => (ErrorCode::NonUnitQuaternion, chain as u32),
        GoalError::PoseRange { chain, dof, .. } => (ErrorCode::BadRange, (chain * 8 + dof) as u32),
        GoalError::JointRange { joint, .. } => (ErrorCode::BadJointRange, joint as u32),
        GoalError::UnknownChain { chain, .. } => (ErrorCode::UnknownChain, chain as u32),
        GoalError::WrongDof { expected, .. } => (ErrorCode::WrongDof, expected as u32),
        GoalError::JointOutOfLimits { joint, .. } => (ErrorCode::BadJointRange, joint as u32),
        GoalError::BadTimeStep(_) => (ErrorCode::BadTimeStep, 0),
        GoalError::NonFiniteTarget | GoalError::NoCamera => (ErrorCode::BadLookAt, 0),
        // A reset's configuration closer than a distance limit; a goal update never is.
        GoalError::TooClose { .. } => (ErrorCode::BadJointRange, 0),
    }
}

/// Checks and converts a goal update for a session `session` of a robot with `dof` joints.
pub fn goals_from_wire(
    update: &wire::GoalUpdate,
    session: u64,
    dof: usize,
) -> Result<Goals, Rejection> {
    if update.protocol_version != PROTOCOL_VERSION {
        return Err((ErrorCode::ProtocolVersion, PROTOCOL_VERSION));
    }
    if update.session != session {
        return Err((ErrorCode::UnknownSession, 0));
    }
    if update.dof as usize != dof || (dof < 32 && update.joint_mask >> dof != 0) {
        return Err((ErrorCode::WrongDof, dof as u32));
    }
    let mut goals = Goals::default();
    for (c, chain) in update.chains.iter().enumerate() {
        match chain.active {
            0 => {}
            1 => {
                let mut ranges = [DofRange::EXACT; 6];
                for (i, r) in ranges.iter_mut().enumerate() {
                    *r = range(chain.lower[i], chain.upper[i], chain.preferred[i]);
                }
                let goal = PoseGoal::new(c, chain.position, chain.quaternion, ranges)
                    .map_err(|e| rejection(&e))?;
                goals.poses[c] = Some(goal);
            }
            _ => return Err((ErrorCode::Malformed, c as u32)),
        }
    }
    for j in 0..dof {
        if update.joint_mask & (1 << j) != 0 {
            let r = range(
                update.joint_lower[j],
                update.joint_upper[j],
                update.joint_preferred[j],
            );
            goals.set_joint(j, r).map_err(|e| rejection(&e))?;
        }
    }
    if update.flags & !FLAG_LOOK_AT != 0 {
        return Err((ErrorCode::Malformed, update.flags));
    }
    if update.flags & FLAG_LOOK_AT != 0 {
        goals.look_at = Some(Point3::from(update.look_at));
    }
    Ok(goals)
}

/// The task kind of a wire [`wire::Task`]: both follow the core's table of task kinds, in the
/// same order (checked here at compile time for the count, in the tests for the names).
pub fn task_kind(task: wire::Task) -> TaskKind {
    TaskKind::ALL[task as usize]
}

const _: () = assert!(TaskKind::COUNT == wire::Task::ALL.len());

/// The solver's loss parameters from their wire form.
pub fn loss_params_from_wire(p: wire::LossParams) -> LossParams {
    LossParams {
        c: p.c,
        a1: p.a1,
        a2: p.a2,
        m: p.m,
        n: p.n,
        one_sided_width: p.one_sided_width,
    }
}

fn status_to_wire(s: Status) -> wire::Status {
    match s {
        Status::Converged => wire::Status::Converged,
        Status::IterationCap => wire::Status::IterationCap,
        Status::TimeBudget => wire::Status::Budget,
        Status::Rejected => wire::Status::Rejected,
        Status::NumericalFailure => wire::Status::NumericalFailure,
    }
}

/// The wire answer for a solver answer (`rejection` set for a rejected update).
pub fn answer_to_wire(
    session: u64,
    sequence: u64,
    a: &Answer,
    rejection: Option<Rejection>,
) -> wire::Answer {
    let (error, error_detail) = rejection.map_or((ErrorCode::None, 0), |r| r);
    wire::Answer {
        protocol_version: PROTOCOL_VERSION,
        status: status_to_wire(a.status) as u32,
        session,
        sequence,
        q: a.q,
        dof: a.dof as u32,
        iterations: a.iterations as u32,
        solve_time_ns: a.solve_time.as_nanos() as u64,
        loss: a.loss,
        pose_errors: a.pose_errors,
        goals_held: a.goals_held,
        error: error as u32,
        error_detail,
        deadline_missed: 0,
        reserved: 0,
        worker_cpu: 0,
        look_at_angle: a.look_at_angle.unwrap_or(f64::NAN),
        limited: a.limited,
        flags: if a.paused { wire::ANSWER_PAUSED } else { 0 }
            | if a.too_close {
                wire::ANSWER_TOO_CLOSE
            } else {
                0
            }
            | if a.distance_limited {
                wire::ANSWER_DISTANCE_LIMITED
            } else {
                0
            },
        world_distance: a.world_distance.unwrap_or(f64::NAN),
        self_distance: a.self_distance.unwrap_or(f64::NAN),
    }
}

/// Applies one wire world change to `world`; the error says what is wrong.
pub fn apply_world_change(
    world: &mut rangedik_core::world::World,
    change: &wire::WorldChange,
) -> Result<(), String> {
    use rangedik_core::world::{pose_of, Obstacle, Shape};
    let pose = |position: [f64; 3], quaternion: [f64; 4]| {
        pose_of(position, quaternion).map_err(|(key, why)| format!("`{key}` = {why}"))
    };
    match change {
        wire::WorldChange::Add {
            id,
            shape,
            position,
            quaternion,
        } => {
            let shape = match *shape {
                wire::ObstacleShape::Sphere { radius } => Shape::Sphere { radius },
                wire::ObstacleShape::Capsule {
                    radius,
                    half_length,
                } => Shape::Capsule {
                    radius,
                    half_length,
                },
                wire::ObstacleShape::Box { half_extents } => Shape::Box { half_extents },
                wire::ObstacleShape::HalfSpace => Shape::HalfSpace,
            };
            let pose = pose(*position, *quaternion).map_err(|e| format!("obstacle {id:?}: {e}"))?;
            world
                .add(Obstacle {
                    id: id.clone(),
                    shape,
                    pose,
                })
                .map_err(|e| e.to_string())
        }
        wire::WorldChange::Move {
            id,
            position,
            quaternion,
        } => {
            let pose = pose(*position, *quaternion).map_err(|e| format!("obstacle {id:?}: {e}"))?;
            world.move_to(id, pose).map_err(|e| e.to_string())
        }
        wire::WorldChange::Remove { id } => world.remove(id).map(|_| ()).map_err(|e| e.to_string()),
        wire::WorldChange::Clear => {
            world.clear();
            Ok(())
        }
        wire::WorldChange::MinDistance(d) => {
            if d.is_finite() && *d >= 0.0 {
                world.min_distance = *d;
                Ok(())
            } else {
                Err(format!("min_distance = {d}: must be finite and ≥ 0"))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wire_task_kinds_are_the_core_table_in_order() {
        for (i, task) in wire::Task::ALL.into_iter().enumerate() {
            assert_eq!(task as usize, i);
            assert_eq!(format!("{task:?}"), format!("{:?}", task_kind(task)));
        }
    }
}
