//! The wire protocol between clients and the daemon, used by both sides.
//!
//! - Hot path: fixed-size, `#[repr(C)]`, zero-copy types ([`GoalUpdate`] → [`Answer`]) on each
//!   session's request-response service. No pointers, no heap; counts and masks say which
//!   fixed slots are in use.
//! - Control: variable-size messages ([`ControlRequest`] → [`ControlResponse`]) as bincode bytes
//!   on the daemon's control service, through [`encode`] and [`decode`] (which rejects trailing
//!   bytes and oversize input).
//!
//! A change of any layout is a [`PROTOCOL_VERSION`] bump; the golden byte vectors in the tests
//! pin the current one.

use iceoryx2::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The protocol version; every hot-path message carries it.
pub const PROTOCOL_VERSION: u32 = 6;
/// Joint slots in a message.
pub const MAX_DOF: usize = 16;
/// End-effector slots in a message.
pub const MAX_CHAINS: usize = 4;
/// The largest control message, either way (bytes).
pub const MAX_CONTROL_BYTES: usize = 64 * 1024;

/// `GoalUpdate::flags`: `look_at` holds a target.
pub const FLAG_LOOK_AT: u32 = 1;

/// The goal for one end effector.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("rangedik::ChainGoal.v1")]
pub struct ChainGoal {
    /// Goal position, base frame (m).
    pub position: [f64; 3],
    /// Goal orientation, quaternion `[x, y, z, w]`, base frame.
    pub quaternion: [f64; 4],
    /// Per-DoF lower bounds in the goal frame: x, y, z (m), rx, ry, rz (rad). `-inf` allowed.
    pub lower: [f64; 6],
    /// Per-DoF upper bounds. `+inf` allowed; `lower == upper` is an exact goal.
    pub upper: [f64; 6],
    /// Per-DoF preferred value inside `[lower, upper]`; NaN for none.
    pub preferred: [f64; 6],
    /// 1 when this chain has a goal, 0 when its end effector is unconstrained.
    pub active: u8,
    /// Zero.
    pub reserved: [u8; 7],
}

impl ChainGoal {
    /// No goal for this chain.
    pub const NONE: Self = Self {
        position: [0.0; 3],
        quaternion: [0.0, 0.0, 0.0, 1.0],
        lower: [0.0; 6],
        upper: [0.0; 6],
        preferred: [f64::NAN; 6],
        active: 0,
        reserved: [0; 7],
    };

    /// A pose goal with symmetric tolerances `±tol[i]` (0 exact, `inf` free).
    pub fn with_tolerances(position: [f64; 3], quaternion: [f64; 4], tol: [f64; 6]) -> Self {
        Self {
            position,
            quaternion,
            lower: tol.map(|t| -t),
            upper: tol,
            preferred: [f64::NAN; 6],
            active: 1,
            reserved: [0; 7],
        }
    }
}

/// A goal update: one control tick's request to a session.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("rangedik::GoalUpdate.v1")]
pub struct GoalUpdate {
    /// [`PROTOCOL_VERSION`].
    pub protocol_version: u32,
    /// [`FLAG_LOOK_AT`], or 0.
    pub flags: u32,
    /// The session this is for.
    pub session: u64,
    /// The caller's sequence number, echoed in the answer.
    pub sequence: u64,
    /// The caller's timestamp (ns, any monotonic clock). The time step is the difference to the
    /// previous update's; 0 means "use the session's nominal period".
    pub timestamp_ns: u64,
    /// The number of joints the caller believes the robot has (checked).
    pub dof: u32,
    /// Bit `i` set: joint `i` has a range in `joint_lower/upper/preferred`.
    pub joint_mask: u32,
    /// Per end effector, in chain order.
    pub chains: [ChainGoal; MAX_CHAINS],
    /// Look-at target, base frame (with [`FLAG_LOOK_AT`]).
    pub look_at: [f64; 3],
    /// Joint-space lower bounds.
    pub joint_lower: [f64; MAX_DOF],
    /// Joint-space upper bounds.
    pub joint_upper: [f64; MAX_DOF],
    /// Joint-space preferred values (NaN: none).
    pub joint_preferred: [f64; MAX_DOF],
}

impl GoalUpdate {
    /// An update for `session` with no goals set.
    pub fn new(session: u64, dof: u32) -> Self {
        Self {
            protocol_version: PROTOCOL_VERSION,
            flags: 0,
            session,
            sequence: 0,
            timestamp_ns: 0,
            dof,
            joint_mask: 0,
            chains: [ChainGoal::NONE; MAX_CHAINS],
            look_at: [0.0; 3],
            joint_lower: [0.0; MAX_DOF],
            joint_upper: [0.0; MAX_DOF],
            joint_preferred: [f64::NAN; MAX_DOF],
        }
    }
}

/// How a tick ended ([`Answer::status`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Status {
    /// The solver converged.
    Converged = 0,
    /// The iteration cap was hit; best iterate returned.
    IterationCap = 1,
    /// The session's latency budget cut the solve short; best iterate found in time.
    Budget = 2,
    /// The input was rejected (see [`Answer::error`]); the previous configuration is returned.
    Rejected = 3,
    /// The solve failed numerically; the previous configuration is returned.
    NumericalFailure = 4,
}

impl Status {
    /// From the wire value.
    pub fn from_u32(v: u32) -> Option<Self> {
        Some(match v {
            0 => Self::Converged,
            1 => Self::IterationCap,
            2 => Self::Budget,
            3 => Self::Rejected,
            4 => Self::NumericalFailure,
            _ => return None,
        })
    }
}

/// Why an input was rejected ([`Answer::error`]; `detail` says where).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum ErrorCode {
    /// No error.
    None = 0,
    /// The message's protocol version is not ours.
    ProtocolVersion = 1,
    /// The session id is not this session's.
    UnknownSession = 2,
    /// A pose has NaN/inf (detail: chain).
    NonFinitePose = 3,
    /// A quaternion is not of unit norm (detail: chain).
    NonUnitQuaternion = 4,
    /// A per-DoF range is invalid: NaN, `l > u`, preferred outside (detail: chain · 8 + DoF).
    BadRange = 5,
    /// The DoF count or a joint index does not match the robot (detail: the robot's DoF).
    WrongDof = 6,
    /// The time step (from the timestamps) is not positive (detail: 0).
    BadTimeStep = 7,
    /// A goal for a chain the robot does not have (detail: chain).
    UnknownChain = 8,
    /// A look-at target but no camera, or a non-finite target.
    BadLookAt = 9,
    /// A joint-space range is invalid (detail: joint).
    BadJointRange = 10,
    /// A message that could not be decoded.
    Malformed = 11,
}

impl ErrorCode {
    /// From the wire value.
    pub fn from_u32(v: u32) -> Option<Self> {
        Some(match v {
            0 => Self::None,
            1 => Self::ProtocolVersion,
            2 => Self::UnknownSession,
            3 => Self::NonFinitePose,
            4 => Self::NonUnitQuaternion,
            5 => Self::BadRange,
            6 => Self::WrongDof,
            7 => Self::BadTimeStep,
            8 => Self::UnknownChain,
            9 => Self::BadLookAt,
            10 => Self::BadJointRange,
            11 => Self::Malformed,
            _ => return None,
        })
    }
}

/// The answer to a [`GoalUpdate`].
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("rangedik::Answer.v5")]
pub struct Answer {
    /// [`PROTOCOL_VERSION`].
    pub protocol_version: u32,
    /// A [`Status`].
    pub status: u32,
    /// The session.
    pub session: u64,
    /// The sequence number of the update this answers.
    pub sequence: u64,
    /// Joint targets; the first `dof` are meaningful. Never NaN, always within the limits.
    pub q: [f64; MAX_DOF],
    /// Number of joints.
    pub dof: u32,
    /// Solver iterations.
    pub iterations: u32,
    /// Time from receiving the update to sending this answer, as measured by the daemon (ns).
    pub solve_time_ns: u64,
    /// The objective's value at `q` (NaN when rejected).
    pub loss: f64,
    /// Per chain: position (m) and rotation (rad) error in the goal frame at `q`.
    pub pose_errors: [[f64; 6]; MAX_CHAINS],
    /// Per chain: bit `i` set when DoF `i`'s range (or exact goal) holds.
    pub goals_held: [u8; MAX_CHAINS],
    /// An [`ErrorCode`] (0 unless `status` is `Rejected`).
    pub error: u32,
    /// Where the error is (see [`ErrorCode`]).
    pub error_detail: u32,
    /// 1 when this answer left after the session's latency budget.
    pub deadline_missed: u8,
    /// Zero.
    pub reserved: u8,
    /// One more than the index of the CPU the daemon's worker sent this answer from (0: not
    /// known). A hybrid-waiting client that runs on that CPU sleeps at once rather than poll:
    /// its polling would hold the worker off the core it needs to answer.
    pub worker_cpu: u16,
    /// The look-at angle at `q` (rad) between the camera's view axis and the direction to the
    /// target; NaN when the update set no look-at target (or was rejected).
    pub look_at_angle: f64,
    /// Bit `j` set when joint `j` is held at its hard velocity or acceleration bound this tick
    /// (the goal asked for more than the robot may do).
    pub limited: u32,
    /// [`ANSWER_PAUSED`] when the time step since the last update was beyond the session's
    /// `max_dt`: the stream paused, and this tick restarted at rest. [`ANSWER_TOO_CLOSE`] when
    /// `world_distance` is below the world's `min_distance` or `self_distance` below the robot's
    /// `self_collision.min_distance`. [`ANSWER_DISTANCE_LIMITED`] when a distance limit changed
    /// this answer.
    pub flags: u32,
    /// The smallest distance from a robot capsule to an obstacle of the daemon's world at `q`
    /// (m; negative when they overlap); NaN when the world has no obstacles.
    pub world_distance: f64,
    /// The smallest distance between two capsules of a checked self-collision pair at `q` (m;
    /// negative when they overlap); NaN when the robot has no checked pair.
    pub self_distance: f64,
}

/// [`Answer::flags`]: the stream had paused; this tick restarted at rest at the last answer.
pub const ANSWER_PAUSED: u32 = 1;
/// [`Answer::flags`]: a distance is below its limit — to an obstacle (the world's
/// `min_distance`) or between two of the robot's capsules (`self_collision.min_distance`). It was
/// already that close before this answer (an obstacle moved in, a reset there): the answer moves
/// it apart and never closer.
pub const ANSWER_TOO_CLOSE: u32 = 2;
/// [`Answer::flags`]: the distance limits changed this answer: the solver's answer would have
/// brought a pair below its limit (or closer, while too close).
pub const ANSWER_DISTANCE_LIMITED: u32 = 4;

impl Answer {
    /// The status, if the value is known.
    pub fn status(&self) -> Option<Status> {
        Status::from_u32(self.status)
    }

    /// The error code, if the value is known.
    pub fn error(&self) -> Option<ErrorCode> {
        ErrorCode::from_u32(self.error)
    }

    /// The joint targets.
    pub fn joints(&self) -> &[f64] {
        &self.q[..(self.dof as usize).min(MAX_DOF)]
    }
}

/// A session's telemetry, published on its telemetry service about every 100 ms.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("rangedik::Telemetry.v2")]
pub struct Telemetry {
    /// [`PROTOCOL_VERSION`].
    pub protocol_version: u32,
    /// Recorded events of the session dropped so far because the recorder's queue was full
    /// (0 when the daemon does not record; saturates).
    pub record_drops: u32,
    /// The session.
    pub session: u64,
    /// Answers sent since the session opened.
    pub answers: u64,
    /// Answers that left after the latency budget.
    pub deadline_misses: u64,
    /// Answers per [`Status`] (index = status value).
    pub status_counts: [u64; 5],
    /// Receive-to-send time percentiles over the session so far (ns, histogram bucket upper
    /// edges: 1 µs resolution below 100 µs, 10 µs below 1 ms, 100 µs below 10 ms).
    pub latency_p50_ns: u64,
    /// 99th percentile (ns).
    pub latency_p99_ns: u64,
    /// Largest (ns).
    pub latency_max_ns: u64,
    /// Weighted loss per task at the last answer, in [`Task`] order.
    pub task_losses: [f64; Task::ALL.len()],
}

/// A task kind, for run-time reconfiguration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Task {
    /// End-effector position, per DoF.
    Position,
    /// End-effector rotation, per DoF.
    Rotation,
    /// Joint velocity.
    Velocity,
    /// Joint acceleration.
    Acceleration,
    /// Joint jerk.
    Jerk,
    /// Manipulability.
    Manipulability,
    /// Self-collision.
    SelfCollision,
    /// Look-at.
    LookAt,
    /// Joint-space ranges.
    Joint,
    /// World collision (appended: earlier variants keep their encoding).
    WorldCollision,
}

impl Task {
    /// Every task kind, in encoding order (the order of [`Telemetry::task_losses`]). The daemon
    /// checks it against its own table of task kinds.
    pub const ALL: [Task; 10] = [
        Task::Position,
        Task::Rotation,
        Task::Velocity,
        Task::Acceleration,
        Task::Jerk,
        Task::Manipulability,
        Task::SelfCollision,
        Task::LookAt,
        Task::Joint,
        Task::WorldCollision,
    ];
}

/// Loss parameters `Ω` of the paper's §IV.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LossParams {
    /// Gaussian spread `c`.
    pub c: f64,
    /// Wall height `a1`.
    pub a1: f64,
    /// Polynomial severity `a2`.
    pub a2: f64,
    /// Polynomial degree `m` (even).
    pub m: i32,
    /// Wall steepness `n` (even).
    pub n: i32,
    /// One-sided range wall half-width `s`.
    pub one_sided_width: f64,
}

/// One run-time change to a session. A [`ControlRequest::Configure`] carries a list, validated
/// as a whole and applied between two ticks, or not at all.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Change {
    /// A task's weight.
    Weight(Task, f64),
    /// A task's loss parameters.
    Loss(Task, LossParams),
    /// The time step assumed for the first update after a reset (s).
    NominalDt(f64),
    /// The look-at cone half-angle (rad).
    LookAtCone(f64),
    /// The manipulability goal value.
    ManipulabilityGoal(f64),
    /// The session's latency budget (µs).
    BudgetMicros(f64),
    /// The solver's iteration cap.
    MaxIterations(u32),
    /// The optimizer (appended: earlier variants keep their encoding).
    Solver(SolverChoice),
    /// The share of the URDF velocity limits answers may use, in (0, 1].
    VelocityScale(f64),
    /// The longest time step taken as a continuing stream (s); 0: four times the nominal one.
    MaxDt(f64),
}

/// Which optimizer a session's motion generator runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SolverChoice {
    /// Projected Gauss–Newton on the losses' curvature model (the default).
    Newton,
    /// PANOC (optimization_engine), the paper prototype's solver.
    Panoc,
}

/// A control request (bincode on the control service).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ControlRequest {
    /// The robots this daemon offers.
    ListRobots,
    /// Open a session on `robot`, starting at `q0` (its configured start if `None`).
    OpenSession {
        /// The client's protocol version.
        protocol_version: u32,
        /// Robot name.
        robot: String,
        /// Start configuration.
        q0: Option<Vec<f64>>,
    },
    /// Change a session's task weights (0 switches a task off), loss parameters, time step,
    /// look-at cone, manipulability goal, budget, iteration cap or solver. Ranges and goals
    /// change with every `GoalUpdate`.
    Configure {
        /// Session.
        session: u64,
        /// Changes, applied together.
        changes: Vec<Change>,
    },
    /// Restart a session at rest at `q0`.
    Reset {
        /// Session.
        session: u64,
        /// Start configuration.
        q0: Vec<f64>,
        /// Take `q0` even where a distance is below its limit (the answers from there move it
        /// apart, flagged [`ANSWER_TOO_CLOSE`]); otherwise such a reset is refused.
        too_close: bool,
    },
    /// Close a session.
    Close {
        /// Session.
        session: u64,
    },
    /// Change the daemon's collision world (appended: earlier variants keep their encoding). The
    /// changes are validated as a whole and applied between two ticks of every session, or not
    /// at all; when `Done` comes back, every session's next tick sees them.
    UpdateWorld {
        /// Changes, in order.
        changes: Vec<WorldChange>,
    },
}

/// An obstacle's shape (sizes in m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ObstacleShape {
    /// A ball about the obstacle's origin.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// The segment ±`half_length` along the obstacle's local z, swept by `radius`.
    Capsule {
        /// Radius.
        radius: f64,
        /// Half the segment's length.
        half_length: f64,
    },
    /// A box centred on the obstacle's origin.
    Box {
        /// Half extents along local x, y, z.
        half_extents: [f64; 3],
    },
    /// Everything below the obstacle's local x–y plane (the free side is local +z).
    HalfSpace,
}

/// One change to the collision world. Poses are in the world frame: position (m) and unit
/// quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum WorldChange {
    /// Add an obstacle with a new id (1 to 63 bytes).
    Add {
        /// Unique id.
        id: String,
        /// Shape.
        shape: ObstacleShape,
        /// Position.
        position: [f64; 3],
        /// Orientation.
        quaternion: [f64; 4],
    },
    /// Move obstacle `id`.
    Move {
        /// The obstacle.
        id: String,
        /// New position.
        position: [f64; 3],
        /// New orientation.
        quaternion: [f64; 4],
    },
    /// Remove obstacle `id`.
    Remove {
        /// The obstacle.
        id: String,
    },
    /// Remove every obstacle.
    Clear,
    /// The smallest allowed robot–obstacle distance (m).
    MinDistance(f64),
}

/// A robot the daemon offers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotInfo {
    /// Name to open sessions with.
    pub name: String,
    /// Joint names, in joint-vector order.
    pub joints: Vec<String>,
    /// End-effector link names, in chain order.
    pub end_effectors: Vec<String>,
    /// Lower joint limits.
    pub lower: Vec<f64>,
    /// Upper joint limits.
    pub upper: Vec<f64>,
    /// The configured start configuration.
    pub q0: Vec<f64>,
    /// Whether a camera is configured (look-at goals allowed).
    pub has_camera: bool,
}

/// How the daemon waits for this session's goal updates. Named in lower case in configs and on
/// the command line (`spin`, `hybrid`, `block`); encoded by index on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum WaitStrategy {
    /// Busy-poll: lowest latency, one core per session.
    Spin,
    /// Busy-poll through the client's expected gap, then block on an event; the client notifies
    /// after each send.
    Hybrid,
    /// Block on an event; the client notifies after each send.
    Block,
}

/// A session the daemon opened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionInfo {
    /// Session id.
    pub session: u64,
    /// The request-response service name of the session.
    pub service: String,
    /// The telemetry publish-subscribe service name.
    pub telemetry_service: String,
    /// The robot.
    pub robot: RobotInfo,
    /// The session's latency budget (µs).
    pub budget_us: f64,
    /// How the daemon waits; `Hybrid`/`Block` need a notify after each send.
    pub wait: WaitStrategy,
    /// The event service of the daemon worker serving this session: notify it after each send
    /// when `wait` is `Hybrid` or `Block` (one worker serves many sessions and waits on this one
    /// event for all of them).
    pub wake_service: String,
    /// The event service the worker notifies after each answer of this session, for a client
    /// that blocks while it waits (the SDK's hybrid and block waiting).
    pub answer_service: String,
}

/// A control response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ControlResponse {
    /// The robots offered.
    Robots(Vec<RobotInfo>),
    /// A session was opened.
    SessionOpened(Box<SessionInfo>),
    /// The request was carried out.
    Done,
    /// The request was refused; nothing changed.
    Error {
        /// Machine-readable kind.
        kind: ControlErrorKind,
        /// What was wrong, for people.
        message: String,
    },
}

/// The kinds of control error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControlErrorKind {
    /// Bytes that do not decode to a request.
    Malformed,
    /// The protocol version is not the daemon's.
    ProtocolVersion,
    /// No such robot.
    UnknownRobot,
    /// No such session.
    UnknownSession,
    /// A value is out of range (the message names it).
    InvalidValue,
    /// The daemon cannot take more sessions.
    Capacity,
    /// The daemon failed internally.
    Internal,
}

/// Decoding a control message failed.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum DecodeError {
    /// More than [`MAX_CONTROL_BYTES`].
    #[error("message of {0} bytes exceeds the {MAX_CONTROL_BYTES}-byte limit")]
    Oversize(usize),
    /// Bytes left after the message.
    #[error("{0} trailing bytes after the message")]
    TrailingBytes(usize),
    /// Not a valid message.
    #[error("malformed message: {0}")]
    Malformed(String),
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_limit::<MAX_CONTROL_BYTES>()
}

/// Encodes a control message.
pub fn encode<T: Serialize>(message: &T) -> Vec<u8> {
    // Serializing our own enums into a Vec cannot fail.
    bincode::serde::encode_to_vec(message, config()).expect("control messages encode")
}

/// Decodes a control message: the whole input, nothing more, at most [`MAX_CONTROL_BYTES`].
pub fn decode<T: for<'de> Deserialize<'de>>(bytes: &[u8]) -> Result<T, DecodeError> {
    if bytes.len() > MAX_CONTROL_BYTES {
        return Err(DecodeError::Oversize(bytes.len()));
    }
    let (value, used) = bincode::serde::decode_from_slice(bytes, config())
        .map_err(|e| DecodeError::Malformed(e.to_string()))?;
    if used != bytes.len() {
        return Err(DecodeError::TrailingBytes(bytes.len() - used));
    }
    Ok(value)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, offset_of, size_of};

    #[test]
    fn layouts_are_pinned() {
        assert_eq!(size_of::<ChainGoal>(), 208);
        assert_eq!(offset_of!(ChainGoal, active), 200);
        assert_eq!(size_of::<GoalUpdate>(), 40 + 4 * 208 + 24 + 3 * 128);
        assert_eq!(offset_of!(GoalUpdate, session), 8);
        assert_eq!(offset_of!(GoalUpdate, dof), 32);
        assert_eq!(offset_of!(GoalUpdate, chains), 40);
        assert_eq!(offset_of!(GoalUpdate, look_at), 872);
        assert_eq!(offset_of!(GoalUpdate, joint_lower), 896);
        assert_eq!(
            size_of::<Answer>(),
            24 + 128 + 16 + 8 + 192 + 4 + 8 + 4 + 8 + 8 + 8 + 8
        );
        assert_eq!(offset_of!(Answer, q), 24);
        assert_eq!(offset_of!(Answer, dof), 152);
        assert_eq!(offset_of!(Answer, pose_errors), 176);
        assert_eq!(offset_of!(Answer, error), 372);
        assert_eq!(offset_of!(Answer, deadline_missed), 380);
        assert_eq!(offset_of!(Answer, reserved), 381);
        assert_eq!(offset_of!(Answer, worker_cpu), 382);
        assert_eq!(offset_of!(Answer, look_at_angle), 384);
        assert_eq!(offset_of!(Answer, limited), 392);
        assert_eq!(offset_of!(Answer, flags), 396);
        assert_eq!(offset_of!(Answer, world_distance), 400);
        assert_eq!(offset_of!(Answer, self_distance), 408);
        assert_eq!(size_of::<Telemetry>(), 8 + 8 + 8 + 8 + 40 + 24 + 80);
        assert_eq!(offset_of!(Telemetry, session), 8);
        assert_eq!(offset_of!(Telemetry, status_counts), 32);
        assert_eq!(offset_of!(Telemetry, latency_p50_ns), 72);
        assert_eq!(offset_of!(Telemetry, task_losses), 96);
        assert_eq!(align_of::<Telemetry>(), 8);
        assert_eq!(align_of::<GoalUpdate>(), 8);
        assert_eq!(align_of::<Answer>(), 8);
    }

    fn bytes_of<T: Copy>(v: &T) -> Vec<u8> {
        // SAFETY: T is a #[repr(C)] plain-data wire type; we read its bytes only.
        unsafe {
            core::slice::from_raw_parts((v as *const T).cast::<u8>(), size_of::<T>()).to_vec()
        }
    }

    fn fnv1a(bytes: &[u8]) -> u64 {
        bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
    }

    #[test]
    fn golden_hot_path_bytes() {
        let mut update = GoalUpdate::new(7, 6);
        update.sequence = 42;
        update.timestamp_ns = 1_000_000;
        update.chains[0] = ChainGoal::with_tolerances(
            [0.4, 0.1, 0.4],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 0.1, 0.1, f64::INFINITY],
        );
        let bytes = bytes_of(&update);
        // Header: version 6, flags 0, session 7, sequence 42, timestamp 1e6 ns, dof 6, mask 0.
        assert_eq!(
            &bytes[..40],
            &[
                6, 0, 0, 0, 0, 0, 0, 0, 7, 0, 0, 0, 0, 0, 0, 0, 42, 0, 0, 0, 0, 0, 0, 0, 0x40,
                0x42, 0x0f, 0, 0, 0, 0, 0, 6, 0, 0, 0, 0, 0, 0, 0
            ]
        );
        // First chain's x = 0.4 (IEEE 754 little endian) and its `active` byte.
        assert_eq!(&bytes[40..48], &0.4f64.to_le_bytes());
        assert_eq!(bytes[40 + 200], 1);
        // The whole message, pinned by hash: a change here is a protocol version bump.
        assert_eq!(
            fnv1a(&bytes),
            0x2583_1e38_99a5_6565,
            "GoalUpdate layout changed: bump PROTOCOL_VERSION"
        );

        let mut answer = Answer {
            protocol_version: PROTOCOL_VERSION,
            status: Status::Budget as u32,
            session: 7,
            sequence: 42,
            q: [0.0; MAX_DOF],
            dof: 6,
            iterations: 3,
            solve_time_ns: 12_345,
            loss: -180.5,
            pose_errors: [[0.0; 6]; MAX_CHAINS],
            goals_held: [0x3f, 0, 0, 0],
            error: 0,
            error_detail: 0,
            deadline_missed: 0,
            reserved: 0,
            worker_cpu: 0,
            look_at_angle: 0.125,
            limited: 0b10_0001,
            flags: ANSWER_PAUSED | ANSWER_DISTANCE_LIMITED,
            world_distance: 0.5,
            self_distance: 0.25,
        };
        answer.q[..6].copy_from_slice(&[0.0, -1.5, 1.5, -1.5, -1.5, 0.0]);
        let bytes = bytes_of(&answer);
        assert_eq!(&bytes[..8], &[6, 0, 0, 0, 2, 0, 0, 0]);
        assert_eq!(&bytes[152..160], &[6, 0, 0, 0, 3, 0, 0, 0]);
        assert_eq!(&bytes[384..392], &0.125f64.to_le_bytes());
        assert_eq!(&bytes[392..400], &[0x21, 0, 0, 0, 5, 0, 0, 0]);
        assert_eq!(&bytes[400..408], &0.5f64.to_le_bytes());
        assert_eq!(&bytes[408..416], &0.25f64.to_le_bytes());
        assert_eq!(
            fnv1a(&bytes),
            0xf945_e7dd_de5f_f340,
            "Answer layout changed: bump PROTOCOL_VERSION"
        );
    }

    #[test]
    fn golden_control_bytes() {
        let open = ControlRequest::OpenSession {
            protocol_version: 1,
            robot: "ur5".into(),
            q0: None,
        };
        assert_eq!(encode(&open), vec![1, 1, 3, b'u', b'r', b'5', 0]);
        assert_eq!(
            encode(&ControlRequest::Close { session: 300 }),
            vec![4, 251, 44, 1]
        );
        // Appending `Change::Solver` left the earlier variants' encoding as it was.
        let configure = |c: Change| ControlRequest::Configure {
            session: 2,
            changes: vec![c],
        };
        assert_eq!(
            encode(&configure(Change::MaxIterations(7))),
            vec![2, 2, 1, 6, 7]
        );
        assert_eq!(
            encode(&configure(Change::Solver(SolverChoice::Panoc))),
            vec![2, 2, 1, 7, 1]
        );
        // Protocol 3 appended the motion limits.
        let mut scale = vec![2, 2, 1, 8];
        scale.extend_from_slice(&0.5f64.to_le_bytes());
        assert_eq!(encode(&configure(Change::VelocityScale(0.5))), scale);
        let mut max_dt = vec![2, 2, 1, 9];
        max_dt.extend_from_slice(&0.1f64.to_le_bytes());
        assert_eq!(encode(&configure(Change::MaxDt(0.1))), max_dt);
        // Protocol 6: a reset says whether it may start too close.
        let mut reset = vec![3, 2, 1];
        reset.extend_from_slice(&0.5f64.to_le_bytes());
        reset.push(1);
        let request = ControlRequest::Reset {
            session: 2,
            q0: vec![0.5],
            too_close: true,
        };
        assert_eq!(encode(&request), reset);
    }

    #[test]
    fn decode_rejects_trailing_oversize_and_garbage() {
        let mut bytes = encode(&ControlRequest::ListRobots);
        assert_eq!(
            decode::<ControlRequest>(&bytes),
            Ok(ControlRequest::ListRobots)
        );
        bytes.push(0);
        assert_eq!(
            decode::<ControlRequest>(&bytes),
            Err(DecodeError::TrailingBytes(1))
        );
        assert_eq!(
            decode::<ControlRequest>(&vec![0; MAX_CONTROL_BYTES + 1]),
            Err(DecodeError::Oversize(MAX_CONTROL_BYTES + 1))
        );
        assert!(matches!(
            decode::<ControlRequest>(&[200, 1, 2]),
            Err(DecodeError::Malformed(_))
        ));
        assert!(matches!(
            decode::<ControlRequest>(&[]),
            Err(DecodeError::Malformed(_))
        ));
        // A string length claiming more than the limit is refused without allocating it.
        assert!(matches!(
            decode::<ControlRequest>(&[1, 1, 252, 255, 255, 255, 0x7f]),
            Err(DecodeError::Malformed(_))
        ));
    }

    proptest::proptest! {
        #[test]
        fn control_messages_round_trip(robot in "[a-z0-9_]{0,40}", q in proptest::collection::vec(-10.0f64..10.0, 0..16),
                                       session in proptest::num::u64::ANY, w in 0.0f64..100.0) {
            for message in [
                ControlRequest::OpenSession { protocol_version: PROTOCOL_VERSION, robot: robot.clone(), q0: Some(q.clone()) },
                ControlRequest::Reset { session, q0: q.clone(), too_close: w > 0.5 },
                ControlRequest::Configure { session, changes: vec![Change::Weight(Task::Jerk, w), Change::BudgetMicros(w)] },
            ] {
                proptest::prop_assert_eq!(decode::<ControlRequest>(&encode(&message)), Ok(message));
            }
        }

        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..256)) {
            let _ = decode::<ControlRequest>(&bytes);
            let _ = decode::<ControlResponse>(&bytes);
        }
    }
}
