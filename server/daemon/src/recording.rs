//! Session recordings: one MCAP file per session, written by one recorder thread.
//!
//! The tick path does not wait for the disk. A worker hands each tick (the goal update's and the
//! answer's wire bytes, their receive and send instants, the deadline check that cut the tick
//! short) to the recorder over a bounded lock-free queue ([`crossbeam_queue::ArrayQueue`]); when
//! the queue is full the tick is dropped and counted, never waited for. A session's rarer events
//! (its opening header, a configure, a reset, a world, its close) are never dropped: one that
//! finds the queue full waits in the session's own backlog, and ticks are dropped while it does,
//! so that the file keeps their order.
//!
//! The recorder thread encodes and writes, and closes the open MCAP chunk of every file at least
//! every [`FLUSH_PERIOD`]: a file can be read while its session runs, and a daemon killed at any
//! moment leaves every chunk but the last one readable.
//!
//! Channels (all little-endian; the wire types are `#[repr(C)]`, their layout fixed by
//! `rangedik_client::protocol`'s tests):
//!
//! | topic | encoding | message |
//! | --- | --- | --- |
//! | `/rangedik/session` | `json` | the [`Header`], once, first |
//! | `/rangedik/goal_update` | `rangedik.wire` | the `GoalUpdate`'s bytes; log time = received |
//! | `/rangedik/answer` | `rangedik.wire` | the `Answer`'s bytes, then a [`TickTrailer`]; log time = sent |
//! | `/rangedik/configure` | `bincode` | a [`Configured`] (the session's start settings, then each change) |
//! | `/rangedik/reset` | `bincode` | a [`ResetTo`] |
//! | `/rangedik/world` | `bincode` | a [`RecordedWorld`] (the start world, then each update) |
//! | `/rangedik/telemetry` | `rangedik.wire` | the `Telemetry`'s bytes, with `record_drops` |
//! | `/rangedik/close` | `json` | a [`Closed`], last |
//!
//! and the 3D scene in Foxglove's schemas ([`crate::scene`]: `/tf`, `/joint_states`,
//! `/scene/robot`, `/scene/goals`, `/scene/world`).

use std::collections::{HashMap, VecDeque};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use crossbeam_queue::ArrayQueue;
use rangedik_client::protocol::{self as wire, ObstacleShape, PROTOCOL_VERSION};
use rangedik_core::robot::Robot;
use rangedik_core::settings::{SolverSettings, TaskSettings};
use rangedik_core::world::{Obstacle, Shape, World};
use serde::{Deserialize, Serialize};
use tracing::{info, warn};

use crate::scene;

/// The recording format's version (in the [`Header`]).
pub const FORMAT_VERSION: u32 = 1;
/// The longest a recorded event waits in memory before its chunk is closed and written.
pub const FLUSH_PERIOD: Duration = Duration::from_millis(500);
/// Events the queue holds (about 1.8 kB each; 4 clients at 1 kHz fill it in a second).
pub const QUEUE_CAPACITY: usize = 4096;

/// Topics.
pub mod topic {
    /// The header.
    pub const SESSION: &str = "/rangedik/session";
    /// Goal updates.
    pub const GOAL_UPDATE: &str = "/rangedik/goal_update";
    /// Answers.
    pub const ANSWER: &str = "/rangedik/answer";
    /// Settings.
    pub const CONFIGURE: &str = "/rangedik/configure";
    /// Resets.
    pub const RESET: &str = "/rangedik/reset";
    /// Worlds.
    pub const WORLD: &str = "/rangedik/world";
    /// Telemetry.
    pub const TELEMETRY: &str = "/rangedik/telemetry";
    /// The close.
    pub const CLOSE: &str = "/rangedik/close";
}

/// What a recording says about its session first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// [`FORMAT_VERSION`].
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

/// What a session's recording starts with.
pub struct Opening {
    /// The header.
    pub header: Header,
    /// The settings at the start.
    pub start: Configured,
    /// The world at the start.
    pub world: RecordedWorld,
    /// The robot (for the scene: its capsules, its kinematics).
    pub robot: Robot,
}

/// One thing to record. A tick is by far the largest and the most frequent: it is held by value
/// (the queue's slots are allocated once), so that the tick path allocates nothing.
#[allow(clippy::large_enum_variant)]
pub enum Event {
    /// The session opened.
    Open(Box<Opening>),
    /// A goal update and its answer.
    Tick {
        /// When the update was received.
        received: Instant,
        /// When the answer was sent.
        sent: Instant,
        /// The update, as received (by value: the tick path allocates nothing).
        update: wire::GoalUpdate,
        /// The answer, as sent.
        answer: wire::Answer,
        /// After the answer.
        trailer: TickTrailer,
    },
    /// New settings.
    Configure(Box<Configured>),
    /// A reset.
    Reset(Box<ResetTo>),
    /// A new world.
    World(Box<RecordedWorld>),
    /// Telemetry as published.
    Telemetry(wire::Telemetry),
    /// The session closed.
    Close(Closed),
}

/// An event of a session at an instant.
pub struct Queued {
    session: u64,
    at: Instant,
    event: Event,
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

/// The header of a session of `robot` opened now.
pub fn header(session: u64, robot: &Robot, q0: &[f64], echo: bool) -> Header {
    let s = &robot.source;
    Header {
        format: FORMAT_VERSION,
        daemon_version: env!("CARGO_PKG_VERSION").to_owned(),
        protocol_version: PROTOCOL_VERSION,
        session,
        robot: robot.name.clone(),
        robot_file: s.file.clone(),
        robot_config: s.toml.clone(),
        urdf_path: s.urdf_path.clone(),
        urdf: s.urdf.clone(),
        urdf_fnv1a: fnv1a_hex(s.urdf.as_bytes()),
        q0: q0.to_vec(),
        echo,
        opened_unix_ns: unix_ns(SystemTime::now()),
    }
}

fn unix_ns(t: SystemTime) -> u64 {
    t.duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// A session's side of the queue: its backlog of events that must not be lost, and its drops.
pub struct SessionRecording {
    queue: Arc<ArrayQueue<Queued>>,
    session: u64,
    backlog: VecDeque<Queued>,
    dropped: u64,
    ticks: u64,
}

impl SessionRecording {
    /// Events dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Records an event that must not be lost (queued behind the backlog).
    pub fn keep(&mut self, event: Event) {
        self.backlog.push_back(Queued {
            session: self.session,
            at: Instant::now(),
            event,
        });
        self.drain_backlog();
    }

    /// Moves the backlog into the queue while it has room; whether it is empty.
    pub fn drain_backlog(&mut self) -> bool {
        while let Some(front) = self.backlog.pop_front() {
            if let Err(back) = self.queue.push(front) {
                self.backlog.push_front(back);
                return false;
            }
        }
        true
    }

    /// Records a tick, or counts it dropped (the queue full, or a backlog waiting).
    pub fn tick(
        &mut self,
        received: Instant,
        update: &wire::GoalUpdate,
        answer: &wire::Answer,
        deadline_check: u32,
    ) {
        let trailer = TickTrailer {
            deadline_check,
            reserved: 0,
            dropped_before: self.dropped,
        };
        let event = Event::Tick {
            received,
            sent: Instant::now(),
            update: *update,
            answer: *answer,
            trailer,
        };
        self.ticks += 1;
        self.offer(event);
    }

    /// Records telemetry, or counts it dropped.
    pub fn telemetry(&mut self, telemetry: &wire::Telemetry) {
        self.offer(Event::Telemetry(*telemetry));
    }

    fn offer(&mut self, event: Event) {
        if !self.drain_backlog() {
            self.dropped += 1;
            return;
        }
        let queued = Queued {
            session: self.session,
            at: Instant::now(),
            event,
        };
        if self.queue.push(queued).is_err() {
            self.dropped += 1;
        }
    }

    /// Records the close, waiting up to `patience` for room in the queue.
    pub fn close(mut self, patience: Duration) {
        let closed = Closed {
            ticks: self.ticks,
            dropped: self.dropped,
        };
        self.keep(Event::Close(closed));
        let start = Instant::now();
        while !self.drain_backlog() && start.elapsed() < patience {
            std::thread::sleep(Duration::from_millis(1));
        }
        if !self.backlog.is_empty() {
            warn!(
                session = self.session,
                "recording: the recorder is behind; the end of the session is not recorded"
            );
        }
    }
}

/// The recorder thread and its queue.
pub struct Recorder {
    queue: Arc<ArrayQueue<Queued>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    dir: PathBuf,
}

/// Why recording cannot start.
#[derive(Debug, thiserror::Error)]
#[error("record directory {dir}: {why}")]
pub struct RecordError {
    /// The directory.
    pub dir: String,
    /// What failed.
    pub why: String,
}

impl Recorder {
    /// Starts recording into `dir` (created if needed; a file is written and removed there
    /// first, so that a directory that cannot be written is an error now, not a lost recording).
    pub fn start(dir: &Path) -> Result<Self, RecordError> {
        Self::start_with_delay(dir, Arc::new(AtomicU64::new(0)))
    }

    /// [`Self::start`], the recorder thread sleeping `delay_ns` (read before each event, so it
    /// can change while it runs) after each event it writes: a slow disk, for tests of a full
    /// queue.
    #[doc(hidden)]
    pub fn start_with_delay(dir: &Path, delay_ns: Arc<AtomicU64>) -> Result<Self, RecordError> {
        let fail = |why: String| RecordError {
            dir: dir.display().to_string(),
            why,
        };
        std::fs::create_dir_all(dir).map_err(|e| fail(format!("cannot be created: {e}")))?;
        let probe = dir.join(format!(".rangedik-probe-{}", std::process::id()));
        std::fs::write(&probe, b"probe").map_err(|e| fail(format!("cannot be written: {e}")))?;
        let _ = std::fs::remove_file(&probe);
        let queue = Arc::new(ArrayQueue::new(QUEUE_CAPACITY));
        let stop = Arc::new(AtomicBool::new(false));
        let mut writer = Writer {
            dir: dir.to_path_buf(),
            files: HashMap::new(),
            origin: (Instant::now(), unix_ns(SystemTime::now())),
            started: unix_ns(SystemTime::now()) / 1_000_000,
            slow: delay_ns,
        };
        let (q, s) = (Arc::clone(&queue), Arc::clone(&stop));
        let thread = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || writer.run(&q, &s))
            .map_err(|e| fail(format!("no recorder thread: {e}")))?;
        info!(dir = %dir.display(), "recording sessions");
        Ok(Self {
            queue,
            stop,
            thread: Some(thread),
            dir: dir.to_path_buf(),
        })
    }

    /// The directory recorded into.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// A session's side, its header, start settings and world recorded first.
    pub fn session(&self, open: Opening) -> SessionRecording {
        let mut s = SessionRecording {
            queue: Arc::clone(&self.queue),
            session: open.header.session,
            backlog: VecDeque::new(),
            dropped: 0,
            ticks: 0,
        };
        s.keep(Event::Open(Box::new(open)));
        s
    }

    /// Writes what is queued, finishes every file and stops the thread.
    pub fn stop(mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// `at` as nanoseconds since the Unix epoch, from `origin` (an instant and its Unix time).
fn unix_ns_at(origin: (Instant, u64), at: Instant) -> u64 {
    let (instant, unix) = origin;
    match at.checked_duration_since(instant) {
        Some(d) => unix + d.as_nanos() as u64,
        None => unix.saturating_sub(instant.duration_since(at).as_nanos() as u64),
    }
}

/// The recorder thread's state: one MCAP file per session.
struct Writer {
    dir: PathBuf,
    files: HashMap<u64, SessionFile>,
    /// An instant and the Unix time then (ns): log times are wall-clock nanoseconds.
    origin: (Instant, u64),
    /// When recording started (ms since the epoch), in each file's name.
    started: u64,
    /// Sleep after each event (ns; tests).
    slow: Arc<AtomicU64>,
}

impl Writer {
    fn run(&mut self, queue: &ArrayQueue<Queued>, stop: &AtomicBool) {
        let mut last_flush = Instant::now();
        loop {
            let mut written = 0;
            while let Some(q) = queue.pop() {
                self.write(q);
                written += 1;
                let slow = self.slow.load(Ordering::Relaxed);
                if slow > 0 {
                    std::thread::sleep(Duration::from_nanos(slow));
                }
                if written >= 1024 || last_flush.elapsed() >= FLUSH_PERIOD {
                    break;
                }
            }
            if last_flush.elapsed() >= FLUSH_PERIOD {
                last_flush = Instant::now();
                self.files.retain(|_, f| f.flush());
            }
            if written == 0 {
                if stop.load(Ordering::Acquire) && queue.is_empty() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
        }
        for (_, f) in self.files.drain() {
            f.finish();
        }
    }

    fn ns(&self, at: Instant) -> u64 {
        unix_ns_at(self.origin, at)
    }

    fn write(&mut self, q: Queued) {
        let at = self.ns(q.at);
        if let Event::Open(open) = q.event {
            let name = format!(
                "rangedik-{}-session{}-{}.mcap",
                self.started, q.session, open.header.robot
            );
            let path = self.dir.join(name);
            match SessionFile::create(&path, open.robot.clone()) {
                Ok(mut f) => {
                    if f.open(at, &open).is_ok() {
                        info!(session = q.session, file = %path.display(), "recording");
                        self.files.insert(q.session, f);
                    }
                }
                Err(e) => {
                    warn!(session = q.session, file = %path.display(), error = %e, "recording: cannot create the file")
                }
            }
            return;
        }
        let Some(file) = self.files.get_mut(&q.session) else {
            return;
        };
        let closed = matches!(q.event, Event::Close(_));
        let result = match q.event {
            Event::Tick {
                received,
                sent,
                update,
                answer,
                trailer,
            } => {
                let origin = self.origin;
                let (received, sent) = (unix_ns_at(origin, received), unix_ns_at(origin, sent));
                file.tick(received, sent, &update, &answer, trailer)
            }
            Event::Configure(c) => {
                file.look_at_cone = c.tasks.look_at_cone;
                file.bincode(file.channels.configure, at, &*c)
            }
            Event::Reset(r) => file.bincode(file.channels.reset, at, &*r),
            Event::World(w) => file.bincode(file.channels.world, at, &*w).and_then(|()| {
                let scene = scene::encode(&scene::world_scene(at, &w));
                file.message(file.channels.scene_world, at, &scene)
            }),
            Event::Telemetry(t) => file.message(file.channels.telemetry, at, wire_bytes(&t)),
            Event::Close(c) => {
                let json = serde_json::to_vec(&c).unwrap_or_default();
                file.message(file.channels.close, at, &json)
            }
            Event::Open(_) => unreachable!("handled above"),
        };
        if let Err(e) = result {
            warn!(session = q.session, error = %e, "recording: write failed; the session's recording stops");
            if let Some(f) = self.files.remove(&q.session) {
                f.finish();
            }
        } else if closed {
            if let Some(f) = self.files.remove(&q.session) {
                f.finish();
            }
        }
    }
}

/// Channel ids of a session's file.
struct Channels {
    session: u16,
    goal_update: u16,
    answer: u16,
    configure: u16,
    reset: u16,
    world: u16,
    telemetry: u16,
    close: u16,
    tf: u16,
    joint_states: u16,
    scene_robot: u16,
    scene_goals: u16,
    scene_world: u16,
}

/// One session's MCAP file.
struct SessionFile {
    mcap: mcap::Writer<BufWriter<File>>,
    channels: Channels,
    sequence: u32,
    path: PathBuf,
    scene: scene::SceneState,
    look_at_cone: f64,
}

impl SessionFile {
    fn create(path: &Path, robot: Robot) -> mcap::McapResult<Self> {
        let file = File::create(path)?;
        let mut mcap = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Lz4))
            .chunk_size(Some(256 * 1024))
            .profile("rangedik")
            .library(concat!("rangedik ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::new(file))?;
        let none = std::collections::BTreeMap::new();
        let mut foxglove = |topic: &str, (name, encoding, data): (String, String, Vec<u8>)| {
            let schema = mcap.add_schema(&name, &encoding, &data)?;
            mcap.add_channel(schema, topic, "protobuf", &none)
        };
        use foxglove::messages as fm;
        let tf = foxglove(scene::topic::TF, scene::schema::<fm::FrameTransforms>())?;
        let joint_states = foxglove(
            scene::topic::JOINT_STATES,
            scene::schema::<fm::JointStates>(),
        )?;
        let scene_robot = foxglove(scene::topic::ROBOT, scene::schema::<fm::SceneUpdate>())?;
        let scene_goals = foxglove(scene::topic::GOALS, scene::schema::<fm::SceneUpdate>())?;
        let scene_world = foxglove(scene::topic::WORLD, scene::schema::<fm::SceneUpdate>())?;
        let mut channel = |topic: &str, encoding: &str| mcap.add_channel(0, topic, encoding, &none);
        let channels = Channels {
            tf,
            joint_states,
            scene_robot,
            scene_goals,
            scene_world,
            session: channel(topic::SESSION, "json")?,
            goal_update: channel(topic::GOAL_UPDATE, "rangedik.wire")?,
            answer: channel(topic::ANSWER, "rangedik.wire")?,
            configure: channel(topic::CONFIGURE, "bincode")?,
            reset: channel(topic::RESET, "bincode")?,
            world: channel(topic::WORLD, "bincode")?,
            telemetry: channel(topic::TELEMETRY, "rangedik.wire")?,
            close: channel(topic::CLOSE, "json")?,
        };
        Ok(Self {
            mcap,
            channels,
            sequence: 0,
            path: path.to_path_buf(),
            look_at_cone: robot.tasks.look_at_cone,
            scene: scene::SceneState::new(robot),
        })
    }

    fn open(&mut self, at: u64, open: &Opening) -> mcap::McapResult<()> {
        let json = serde_json::to_vec(&open.header).unwrap_or_default();
        self.message(self.channels.session, at, &json)?;
        self.bincode(self.channels.configure, at, &open.start)?;
        self.bincode(self.channels.world, at, &open.world)?;
        self.look_at_cone = open.start.tasks.look_at_cone;
        let robot = scene::encode(&scene::robot_scene(at, self.scene.robot()));
        self.message(self.channels.scene_robot, at, &robot)?;
        let world = scene::encode(&scene::world_scene(at, &open.world));
        self.message(self.channels.scene_world, at, &world)?;
        // The header on disk at once: the file names its session from the start.
        self.mcap.flush()
    }

    fn message(&mut self, channel_id: u16, at: u64, data: &[u8]) -> mcap::McapResult<()> {
        self.sequence = self.sequence.wrapping_add(1);
        self.mcap.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id,
                sequence: self.sequence,
                log_time: at,
                publish_time: at,
            },
            data,
        )
    }

    fn bincode<T: Serialize>(&mut self, channel: u16, at: u64, value: &T) -> mcap::McapResult<()> {
        let bytes = bincode::serde::encode_to_vec(value, bincode::config::standard())
            .map_err(|e| std::io::Error::other(e.to_string()))?;
        self.message(channel, at, &bytes)
    }

    fn tick(
        &mut self,
        received: u64,
        sent: u64,
        update: &wire::GoalUpdate,
        answer: &wire::Answer,
        trailer: TickTrailer,
    ) -> mcap::McapResult<()> {
        self.message(self.channels.goal_update, received, wire_bytes(update))?;
        let mut bytes = [0u8; size_of::<wire::Answer>() + TickTrailer::SIZE];
        bytes[..size_of::<wire::Answer>()].copy_from_slice(wire_bytes(answer));
        bytes[size_of::<wire::Answer>()..].copy_from_slice(&trailer.to_bytes());
        self.message(self.channels.answer, sent, &bytes)?;
        if let Some(sample) = self.scene.sample(sent, update, answer, self.look_at_cone) {
            let tf = scene::encode(&sample.transforms);
            self.message(self.channels.tf, sent, &tf)?;
            let joints = scene::encode(&sample.joints);
            self.message(self.channels.joint_states, sent, &joints)?;
            let goals = scene::encode(&sample.goals);
            self.message(self.channels.scene_goals, sent, &goals)?;
        }
        Ok(())
    }

    /// Closes the open chunk and writes it out; whether the file is still good.
    fn flush(&mut self) -> bool {
        match self.mcap.flush() {
            Ok(()) => true,
            Err(e) => {
                warn!(file = %self.path.display(), error = %e, "recording: flush failed; the recording stops");
                false
            }
        }
    }

    fn finish(mut self) {
        if let Err(e) = self.mcap.finish() {
            warn!(file = %self.path.display(), error = %e, "recording: cannot finish the file");
        }
    }
}
