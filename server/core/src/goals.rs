//! What a caller asks for at one tick: end-effector pose goals with per-DoF ranges, joint-space
//! ranges, a look-at target. Parsed and checked once at the edge ([`PoseGoal::new`],
//! [`Goals::validate`]); the objective trusts what it is given.

use nalgebra::{Point3, Quaternion, UnitQuaternion, Vector3};
use thiserror::Error;

use crate::losses::{Goal, LossError};
use crate::model::{ConfigurationError, MAX_DOF};

/// The largest number of end-effector chains.
pub const MAX_CHAINS: usize = 4;

/// How far a goal quaternion's norm may be from 1 before it is rejected (it is then normalised).
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// A rejected goal. `Copy`, so it can travel on the hot path without allocating.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum GoalError {
    /// A position or quaternion component is NaN or infinite.
    #[error("chain {chain}: goal pose has a non-finite component")]
    NonFinitePose {
        /// The chain.
        chain: usize,
    },
    /// The quaternion is not of unit norm.
    #[error("chain {chain}: goal quaternion has norm {norm}, not 1")]
    NonUnitQuaternion {
        /// The chain.
        chain: usize,
        /// Its norm.
        norm: f64,
    },
    /// A per-DoF range is invalid.
    #[error("chain {chain}, pose DoF {dof}: {error}")]
    PoseRange {
        /// The chain.
        chain: usize,
        /// 0..3 position x, y, z; 3..6 rotation x, y, z (goal frame).
        dof: usize,
        /// What is wrong.
        error: LossError,
    },
    /// A joint range is invalid.
    #[error("joint {joint}: {error}")]
    JointRange {
        /// The joint variable.
        joint: usize,
        /// What is wrong.
        error: LossError,
    },
    /// A goal names a chain the robot does not have.
    #[error("goal for chain {chain}, but the robot has {chains} chains")]
    UnknownChain {
        /// The chain asked for.
        chain: usize,
        /// How many there are.
        chains: usize,
    },
    /// A joint vector of the wrong length.
    #[error("expected {expected} joint values, got {got}")]
    WrongDof {
        /// The robot's DoF.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// A joint configuration with NaN or values outside the joint limits.
    #[error("joint {joint}: value {value} is NaN or outside [{lower}, {upper}]")]
    JointOutOfLimits {
        /// The joint variable.
        joint: usize,
        /// The value.
        value: f64,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// The time step is not a positive finite number.
    #[error("time step {0} s is not positive and finite")]
    BadTimeStep(f64),
    /// A look-at target is not finite.
    #[error("look-at target has a non-finite component")]
    NonFiniteTarget,
    /// A configuration closer than a distance limit (a reset there is refused unless asked for).
    #[error(
        "configuration too close: smallest self-collision distance {own} m, to an obstacle \
         {world} m (below a min_distance)"
    )]
    TooClose {
        /// The smallest self-collision distance (m; ∞ without checked pairs).
        own: f64,
        /// The smallest distance to an obstacle (m; ∞ without obstacles).
        world: f64,
    },
    /// A look-at target was given to a robot with no camera.
    #[error("look-at target given, but the robot has no camera configured")]
    NoCamera,
}

impl From<ConfigurationError> for GoalError {
    fn from(e: ConfigurationError) -> Self {
        match e {
            ConfigurationError::WrongDof { expected, got } => Self::WrongDof { expected, got },
            ConfigurationError::OutOfLimits {
                joint,
                value,
                lower,
                upper,
            } => Self::JointOutOfLimits {
                joint,
                value,
                lower,
                upper,
            },
        }
    }
}

/// A per-DoF range in the goal frame, as a caller writes it: `[lower, upper]`, optionally a
/// preferred value. `[0, 0]` is exact, `[−∞, ∞]` is free.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DofRange {
    /// Lower bound (may be −∞).
    pub lower: f64,
    /// Upper bound (may be +∞).
    pub upper: f64,
    /// Preferred value inside the range, if any.
    pub preferred: Option<f64>,
}

impl DofRange {
    /// Exact: `[0, 0]`.
    pub const EXACT: Self = Self::tolerance(0.0);
    /// Free: `(−∞, ∞)`.
    pub const FREE: Self = Self::tolerance(f64::INFINITY);

    /// A symmetric tolerance `±h`.
    pub const fn tolerance(h: f64) -> Self {
        Self {
            lower: -h,
            upper: h,
            preferred: None,
        }
    }
}

/// The goal for one end effector: a pose and six per-DoF goals in its frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseGoal {
    /// Goal position, base frame.
    pub position: Vector3<f64>,
    /// Goal orientation, base frame.
    pub orientation: UnitQuaternion<f64>,
    /// Goals on the position error x, y, z in the goal frame.
    pub position_goals: [Goal; 3],
    /// Goals on the rotation error (scaled axis) x, y, z in the goal frame.
    pub rotation_goals: [Goal; 3],
}

impl PoseGoal {
    /// Checks and builds a pose goal. `quaternion` is `[x, y, z, w]`.
    pub fn new(
        chain: usize,
        position: [f64; 3],
        quaternion: [f64; 4],
        ranges: [DofRange; 6],
    ) -> Result<Self, GoalError> {
        if position.iter().chain(&quaternion).any(|v| !v.is_finite()) {
            return Err(GoalError::NonFinitePose { chain });
        }
        let [x, y, z, w] = quaternion;
        let raw = Quaternion::new(w, x, y, z);
        let norm = raw.norm();
        if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
            return Err(GoalError::NonUnitQuaternion { chain, norm });
        }
        let mut goals = [Goal::Free; 6];
        for (dof, (goal, r)) in goals.iter_mut().zip(&ranges).enumerate() {
            *goal = Goal::new(r.lower, r.upper, r.preferred)
                .map_err(|error| GoalError::PoseRange { chain, dof, error })?;
        }
        Ok(Self {
            position: Vector3::from(position),
            orientation: UnitQuaternion::from_quaternion(raw),
            position_goals: [goals[0], goals[1], goals[2]],
            rotation_goals: [goals[3], goals[4], goals[5]],
        })
    }

    /// A pose goal with symmetric tolerances `±tol[i]` (0 exact, ∞ free).
    pub fn with_tolerances(
        chain: usize,
        position: [f64; 3],
        quaternion: [f64; 4],
        tol: [f64; 6],
    ) -> Result<Self, GoalError> {
        if tol.iter().any(|t| t.is_nan()) {
            return Err(GoalError::PoseRange {
                chain,
                dof: tol.iter().position(|t| t.is_nan()).unwrap_or(0),
                error: LossError::NaN,
            });
        }
        Self::new(
            chain,
            position,
            quaternion,
            tol.map(|t| DofRange::tolerance(t.abs())),
        )
    }

    /// The six per-DoF goals, position then rotation.
    pub fn dof_goals(&self) -> [Goal; 6] {
        let [a, b, c] = self.position_goals;
        let [d, e, f] = self.rotation_goals;
        [a, b, c, d, e, f]
    }
}

/// Everything asked for at one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Goals {
    /// Pose goal per chain (`None`: that end effector is unconstrained).
    pub poses: [Option<PoseGoal>; MAX_CHAINS],
    /// Joint-space goals per joint variable (`Goal::Free` when unset).
    pub joints: [Goal; MAX_DOF],
    /// Look-at target for the camera, base frame.
    pub look_at: Option<Point3<f64>>,
}

impl Default for Goals {
    fn default() -> Self {
        Self {
            poses: [None; MAX_CHAINS],
            joints: [Goal::Free; MAX_DOF],
            look_at: None,
        }
    }
}

impl Goals {
    /// Goals for a single chain's pose.
    pub fn pose(goal: PoseGoal) -> Self {
        let mut goals = Self::default();
        goals.poses[0] = Some(goal);
        goals
    }

    /// Sets joint `joint`'s range and preference.
    pub fn set_joint(&mut self, joint: usize, range: DofRange) -> Result<(), GoalError> {
        if joint >= MAX_DOF {
            return Err(GoalError::WrongDof {
                expected: MAX_DOF,
                got: joint + 1,
            });
        }
        self.joints[joint] = Goal::new(range.lower, range.upper, range.preferred)
            .map_err(|error| GoalError::JointRange { joint, error })?;
        Ok(())
    }

    /// Checks the goals against a robot with `chains` chains, `dof` joints and maybe a camera.
    pub fn validate(&self, chains: usize, dof: usize, has_camera: bool) -> Result<(), GoalError> {
        if let Some(chain) = (chains..MAX_CHAINS).find(|&c| self.poses[c].is_some()) {
            return Err(GoalError::UnknownChain { chain, chains });
        }
        if let Some(joint) = (dof..MAX_DOF).find(|&j| self.joints[j].is_active()) {
            return Err(GoalError::WrongDof {
                expected: dof,
                got: joint + 1,
            });
        }
        if let Some(t) = self.look_at {
            if !t.coords.iter().all(|v| v.is_finite()) {
                return Err(GoalError::NonFiniteTarget);
            }
            if !has_camera {
                return Err(GoalError::NoCamera);
            }
        }
        Ok(())
    }
}

/// The goal at tick `k` of a circle of radius `radius` in the base frame's y–z plane that starts
/// at `start` (centre `start − (0, radius, 0)`), advancing `step` radians per tick, with the
/// start orientation and symmetric tolerances `tol`. The benches', examples' and tests' goal
/// stream.
pub fn circle_goal(
    start: &nalgebra::Isometry3<f64>,
    radius: f64,
    step: f64,
    tol: [f64; 6],
    k: usize,
) -> Goals {
    let theta = step * k as f64;
    let p = start.translation.vector
        + nalgebra::Vector3::new(0.0, radius * (theta.cos() - 1.0), radius * theta.sin());
    let q = start.rotation.as_ref();
    let pose = PoseGoal::with_tolerances(0, [p.x, p.y, p.z], [q.i, q.j, q.k, q.w], tol)
        .expect("a circle goal from a valid pose is valid");
    Goals::pose(pose)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_pose_goals_are_typed_errors() {
        let q = [0.0, 0.0, 0.0, 1.0];
        let t = [0.0; 6];
        assert_eq!(
            PoseGoal::with_tolerances(0, [f64::NAN, 0.0, 0.0], q, t),
            Err(GoalError::NonFinitePose { chain: 0 })
        );
        assert!(matches!(
            PoseGoal::with_tolerances(1, [0.0; 3], [0.0, 0.0, 0.0, 2.0], t),
            Err(GoalError::NonUnitQuaternion { chain: 1, .. })
        ));
        let mut ranges = [DofRange::EXACT; 6];
        ranges[4] = DofRange {
            lower: 0.3,
            upper: -0.3,
            preferred: None,
        };
        assert!(matches!(
            PoseGoal::new(0, [0.0; 3], q, ranges),
            Err(GoalError::PoseRange {
                dof: 4,
                error: LossError::EmptyRange { .. },
                ..
            })
        ));
        let mut tol = [0.0; 6];
        tol[2] = f64::NAN;
        assert!(matches!(
            PoseGoal::with_tolerances(0, [0.0; 3], q, tol),
            Err(GoalError::PoseRange { dof: 2, .. })
        ));
        // A slightly off-unit quaternion (float32 client) is accepted and normalised.
        let g = PoseGoal::with_tolerances(0, [0.0; 3], [0.0, 0.0, 0.0, 1.0004], t).unwrap();
        assert!((g.orientation.as_ref().norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn goals_validate_against_the_robot() {
        let pose = PoseGoal::with_tolerances(0, [0.0; 3], [0.0, 0.0, 0.0, 1.0], [0.0; 6]).unwrap();
        let mut goals = Goals::pose(pose);
        assert!(goals.validate(1, 6, false).is_ok());
        goals.poses[2] = Some(pose);
        assert_eq!(
            goals.validate(1, 6, false),
            Err(GoalError::UnknownChain {
                chain: 2,
                chains: 1
            })
        );
        let mut goals = Goals::pose(pose);
        goals.set_joint(7, DofRange::tolerance(0.1)).unwrap();
        assert!(matches!(
            goals.validate(1, 6, false),
            Err(GoalError::WrongDof { .. })
        ));
        let mut goals = Goals::pose(pose);
        goals.look_at = Some(Point3::new(1.0, 0.0, 0.0));
        assert_eq!(goals.validate(1, 6, false), Err(GoalError::NoCamera));
        goals.look_at = Some(Point3::new(f64::INFINITY, 0.0, 0.0));
        assert_eq!(goals.validate(1, 6, true), Err(GoalError::NonFiniteTarget));
    }
}
