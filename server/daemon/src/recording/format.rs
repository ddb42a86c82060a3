//! The records of a session recording: what each channel's message holds, and how.

use rangedik_client::protocol::ObstacleShape;
use rangedik_core::settings::{SolverSettings, TaskSettings};
use rangedik_core::world::{Obstacle, Shape, World};
use serde::{Deserialize, Serialize};

/// What a recording says about its session first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// [`super::FORMAT_VERSION`].
    pub format: u32,
    /// The daemon's version (its crate's).
    pub daemon_version: String,
    /// The wire protocol's version.
    pub protocol_version: u32,
    /// The session id.
    pub session: u64,
    /// The robot's name.
    pub robot: String,
    /// The robot config's file name and TOML.
    pub robot_file: String,
    /// The robot config's text.
    pub robot_config: String,
    /// The URDF path the config names, and its text.
    pub urdf_path: String,
    /// The URDF's text.
    pub urdf: String,
    /// FNV-1a 64 of the URDF's bytes, hex.
    pub urdf_fnv1a: String,
    /// The start configuration.
    pub q0: Vec<f64>,
    /// Answer without solving.
    pub echo: bool,
    /// When the session opened (ns since the Unix epoch).
    pub opened_unix_ns: u64,
}

/// The session's settings: at its start, then after each configure.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Configured {
    /// Tasks.
    #[serde(with = "tasks_as_record")]
    pub tasks: TaskSettings,
    /// Solver (before the budget's share is applied).
    pub solver: SolverSettings,
    /// Latency budget (µs).
    pub budget_us: f64,
}

/// [`TaskSettings`] field by field (its own serde form is a config's: maps of names, which
/// bincode cannot read back).
mod tasks_as_record {
    use rangedik_core::settings::{LossParams, PerTask, TaskSettings};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    struct Record {
        weights: Vec<f64>,
        losses: Vec<LossParams>,
        nominal_dt: f64,
        manipulability_goal: f64,
        look_at_cone: f64,
        velocity_scale: f64,
        max_dt: f64,
    }

    pub fn serialize<S: Serializer>(t: &TaskSettings, s: S) -> Result<S::Ok, S::Error> {
        // Every field named: a new one does not compile until it is recorded.
        let TaskSettings {
            weights,
            losses,
            nominal_dt,
            manipulability_goal,
            look_at_cone,
            velocity_scale,
            max_dt,
        } = *t;
        Record {
            weights: weights.0.to_vec(),
            losses: losses.0.to_vec(),
            nominal_dt,
            manipulability_goal,
            look_at_cone,
            velocity_scale,
            max_dt,
        }
        .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<TaskSettings, D::Error> {
        let r = Record::deserialize(d)?;
        let bad = |what| serde::de::Error::custom(format!("{what}: not one per task"));
        Ok(TaskSettings {
            weights: PerTask(r.weights.try_into().map_err(|_| bad("weights"))?),
            losses: PerTask(r.losses.try_into().map_err(|_| bad("losses"))?),
            nominal_dt: r.nominal_dt,
            manipulability_goal: r.manipulability_goal,
            look_at_cone: r.look_at_cone,
            velocity_scale: r.velocity_scale,
            max_dt: r.max_dt,
        })
    }
}

/// A reset.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ResetTo {
    /// The configuration.
    pub q0: Vec<f64>,
    /// Taken although a distance may be below its limit.
    pub too_close: bool,
}

/// A collision world, bit for bit (poses as translation and unit-quaternion coordinates, so that
/// nothing is normalised again on the way back).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RecordedWorld {
    /// Smallest allowed distance (m).
    pub min_distance: f64,
    /// Obstacles: id, shape, translation, quaternion (x, y, z, w).
    pub obstacles: Vec<(String, ObstacleShape, [f64; 3], [f64; 4])>,
}

impl RecordedWorld {
    /// The record of `world`.
    pub fn of(world: &World) -> Self {
        Self {
            min_distance: world.min_distance,
            obstacles: world
                .obstacles
                .iter()
                .map(|o| {
                    let t = o.pose.translation.vector;
                    let q = o.pose.rotation.coords;
                    let shape = match o.shape {
                        Shape::Sphere { radius } => ObstacleShape::Sphere { radius },
                        Shape::Capsule {
                            radius,
                            half_length,
                        } => ObstacleShape::Capsule {
                            radius,
                            half_length,
                        },
                        Shape::Box { half_extents } => ObstacleShape::Box { half_extents },
                        Shape::HalfSpace => ObstacleShape::HalfSpace,
                    };
                    (o.id.clone(), shape, [t.x, t.y, t.z], [q.x, q.y, q.z, q.w])
                })
                .collect(),
        }
    }

    /// The world it records.
    pub fn world(&self) -> World {
        use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
        World {
            min_distance: self.min_distance,
            obstacles: self
                .obstacles
                .iter()
                .map(|(id, shape, t, q)| Obstacle {
                    id: id.clone(),
                    shape: match *shape {
                        ObstacleShape::Sphere { radius } => Shape::Sphere { radius },
                        ObstacleShape::Capsule {
                            radius,
                            half_length,
                        } => Shape::Capsule {
                            radius,
                            half_length,
                        },
                        ObstacleShape::Box { half_extents } => Shape::Box { half_extents },
                        ObstacleShape::HalfSpace => Shape::HalfSpace,
                    },
                    pose: Isometry3::from_parts(
                        Translation3::new(t[0], t[1], t[2]),
                        UnitQuaternion::new_unchecked(Quaternion::new(q[3], q[0], q[1], q[2])),
                    ),
                })
                .collect(),
        }
    }
}

/// What follows an answer's wire bytes on `/rangedik/answer` (16 bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TickTrailer {
    /// The deadline check that cut the tick short (0: none; see
    /// `rangedik_core::solver::Answer::deadline_check`).
    pub deadline_check: u32,
    /// Reserved (0).
    pub reserved: u32,
    /// Events of this session dropped before this tick (a full queue).
    pub dropped_before: u64,
}

impl TickTrailer {
    /// Its size in bytes.
    pub const SIZE: usize = 16;

    /// Its bytes.
    pub fn to_bytes(self) -> [u8; Self::SIZE] {
        let mut b = [0u8; Self::SIZE];
        b[..4].copy_from_slice(&self.deadline_check.to_le_bytes());
        b[4..8].copy_from_slice(&self.reserved.to_le_bytes());
        b[8..].copy_from_slice(&self.dropped_before.to_le_bytes());
        b
    }

    /// From its bytes.
    pub fn from_bytes(b: &[u8; Self::SIZE]) -> Self {
        let word = |r: std::ops::Range<usize>| u32::from_le_bytes(b[r].try_into().expect("4"));
        Self {
            deadline_check: word(0..4),
            reserved: word(4..8),
            dropped_before: u64::from_le_bytes(b[8..].try_into().expect("8")),
        }
    }
}

/// How a session ended, last in its file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Closed {
    /// Ticks answered (recorded, or dropped).
    pub ticks: u64,
    /// Events dropped because the queue was full.
    pub dropped: u64,
}

/// Bytes of a `#[repr(C)]` wire type without padding.
pub fn wire_bytes<T: Copy>(value: &T) -> &[u8] {
    // SAFETY: the wire types are `#[repr(C)]` of integers, floats and byte arrays laid out
    // without padding (their size is asserted in the protocol's tests), so every byte is
    // initialised; the slice borrows `value`.
    unsafe { std::slice::from_raw_parts((value as *const T).cast::<u8>(), size_of::<T>()) }
}

/// A wire type from its bytes, if there are exactly enough.
pub fn from_wire_bytes<T: Copy>(bytes: &[u8]) -> Option<T> {
    (bytes.len() == size_of::<T>()).then(|| {
        // SAFETY: only the wire types (every bit pattern valid: integers, floats, byte arrays)
        // are read this way; the read is unaligned-safe.
        unsafe { std::ptr::read_unaligned(bytes.as_ptr().cast::<T>()) }
    })
}

/// FNV-1a 64 of `bytes`, as 16 hex digits.
pub fn fnv1a_hex(bytes: &[u8]) -> String {
    let h = bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!("{h:016x}")
}
