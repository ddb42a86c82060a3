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

mod format;
mod writer;

pub use format::*;

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use crossbeam_queue::ArrayQueue;
use rangedik_client::protocol::{self as wire, PROTOCOL_VERSION};
use rangedik_core::robot::Robot;
use rangedik_core::world::World;
use tracing::{info, warn};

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

impl Opening {
    /// What session `id`'s recording starts with: `robot` at `q0` (echo mode or not), its
    /// task and solver settings with a budget of `budget_us`, and `world`.
    pub fn new(
        id: u64,
        robot: &Robot,
        q0: &[f64],
        echo: bool,
        budget_us: f64,
        world: &World,
    ) -> Self {
        Self {
            header: header(id, robot, q0, echo),
            start: Configured {
                tasks: robot.tasks,
                solver: robot.solver,
                budget_us,
            },
            world: RecordedWorld::of(world),
            robot: robot.clone(),
        }
    }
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

    /// Records the close without waiting: `None` once it is queued, else the recording, whose
    /// backlog [`Self::drain_backlog`] moves on later (a worker keeps it and goes on serving).
    pub fn close_without_waiting(mut self) -> Option<Self> {
        let closed = Closed {
            ticks: self.ticks,
            dropped: self.dropped,
        };
        self.keep(Event::Close(closed));
        (!self.backlog.is_empty()).then_some(self)
    }

    /// Records the close, waiting up to `patience` for room in the queue.
    pub fn close(self, patience: Duration) {
        if let Some(r) = self.close_without_waiting() {
            r.wait_closed(patience);
        }
    }

    /// Waits up to `patience` for a closed recording's backlog to be queued.
    pub fn wait_closed(mut self, patience: Duration) {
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
        let mut writer =
            writer::Writer::new(dir, (Instant::now(), unix_ns(SystemTime::now())), delay_ns);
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
