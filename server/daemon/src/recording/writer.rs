//! The recorder thread: one MCAP file per session, written from the queue.

use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_queue::ArrayQueue;
use rangedik_client::protocol as wire;
use rangedik_core::robot::Robot;
use serde::Serialize;
use tracing::{info, warn};

use super::{topic, wire_bytes, Event, Opening, Queued, TickTrailer, FLUSH_PERIOD};
use crate::scene;

/// `at` as nanoseconds since the Unix epoch, from `origin` (an instant and its Unix time).
fn unix_ns_at(origin: (Instant, u64), at: Instant) -> u64 {
    let (instant, unix) = origin;
    match at.checked_duration_since(instant) {
        Some(d) => unix + d.as_nanos() as u64,
        None => unix.saturating_sub(instant.duration_since(at).as_nanos() as u64),
    }
}

/// The recorder thread's state: one MCAP file per session.
pub(super) struct Writer {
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
    /// The writer of files in `dir`; `origin` is an instant and its Unix time (ns).
    pub(super) fn new(dir: &Path, origin: (Instant, u64), slow: Arc<AtomicU64>) -> Self {
        Self {
            dir: dir.to_path_buf(),
            files: HashMap::new(),
            origin,
            started: origin.1 / 1_000_000,
            slow,
        }
    }

    /// Writes what the queue brings until `stop` and an empty queue; then finishes every file.
    pub(super) fn run(&mut self, queue: &ArrayQueue<Queued>, stop: &AtomicBool) {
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
                self.started,
                q.session,
                // A file name, whatever the robot is called.
                open.header
                    .robot
                    .chars()
                    .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                        c
                    } else {
                        '_'
                    })
                    .collect::<String>()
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
