//! Reading a session recording ([`crate::recording`]) and replaying it: the recorded inputs run
//! through a fresh session worker built from the recorded robot config, in their recorded order,
//! each answer compared with the recorded one.
//!
//! An answer matches when its wire bytes are the recorded ones bit for bit, except the three
//! fields that say when and where it was computed rather than what (`solve_time_ns`,
//! `deadline_missed`, `worker_cpu`). A budget-cut Newton tick is cut at its recorded deadline
//! check, so it matches too; a PANOC tick cut by its own clock cannot be repeated and is counted
//! apart (the comparison goes on, and may diverge from there).

use std::path::Path;
use std::sync::mpsc;
use std::time::Instant;

use mcap::read::Options;
use rangedik_client::protocol::{self as wire, Status, PROTOCOL_VERSION};
use rangedik_core::robot::Robot;

use crate::recording::{
    fnv1a_hex, from_wire_bytes, topic, wire_bytes, Closed, Configured, Header, RecordedWorld,
    ResetTo, TickTrailer, FORMAT_VERSION,
};
use crate::session::{Command, SessionSpec, SessionWorker};

/// Why a recording cannot be read or replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file cannot be read.
    #[error("{file}: {why}")]
    Io {
        /// The file.
        file: String,
        /// Why.
        why: String,
    },
    /// Not a rangedik recording, or damaged before its first tick.
    #[error("{file}: not a rangedik session recording: {why}")]
    Foreign {
        /// The file.
        file: String,
        /// Why.
        why: String,
    },
    /// Recorded by a daemon of another format or protocol version.
    #[error("{file}: recorded with format {format} and protocol {protocol}; this rangedik reads format {FORMAT_VERSION}, protocol {PROTOCOL_VERSION}")]
    Version {
        /// The file.
        file: String,
        /// The recording's format.
        format: u32,
        /// The recording's protocol.
        protocol: u32,
    },
    /// The recorded robot config does not load here.
    #[error("{file}: the recorded robot config does not load: {why}")]
    Robot {
        /// The file.
        file: String,
        /// Why.
        why: String,
    },
}

/// One recorded event, in file order.
#[derive(Clone, Debug)]
pub enum Recorded {
    /// New settings.
    Configure(Box<Configured>),
    /// A reset.
    Reset(ResetTo),
    /// A new world.
    World(RecordedWorld),
    /// A goal update and its answer.
    Tick(Box<Tick>),
    /// Telemetry as published.
    Telemetry(Box<wire::Telemetry>),
}

/// A recorded tick.
#[derive(Clone, Debug)]
pub struct Tick {
    /// When the update was received (ns since the Unix epoch).
    pub received_ns: u64,
    /// When the answer was sent.
    pub sent_ns: u64,
    /// The update.
    pub update: wire::GoalUpdate,
    /// The answer.
    pub answer: wire::Answer,
    /// What the tick did besides.
    pub trailer: TickTrailer,
}

/// A session recording, read.
#[derive(Clone, Debug)]
pub struct Recording {
    /// Its header.
    pub header: Header,
    /// The session's settings and world at its start.
    pub start: (Configured, RecordedWorld),
    /// Everything after, in order.
    pub events: Vec<Recorded>,
    /// Its close, if the file has it.
    pub closed: Option<Closed>,
    /// Why reading stopped before the file's end (a daemon killed mid-chunk), if it did.
    pub truncated: Option<String>,
}

impl Recording {
    /// Reads a recording.
    pub fn read(path: &Path) -> Result<Self, ReplayError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| ReplayError::Io {
            file: file.clone(),
            why: e.to_string(),
        })?;
        Self::from_bytes(&bytes, &file)
    }

    /// Reads a recording from its bytes (`file` names it in errors).
    pub fn from_bytes(bytes: &[u8], file: &str) -> Result<Self, ReplayError> {
        let foreign = |why: String| ReplayError::Foreign {
            file: file.to_owned(),
            why,
        };
        if !bytes.starts_with(mcap::MAGIC) {
            return Err(foreign("no MCAP magic at its start".into()));
        }
        let stream = mcap::MessageStream::new_with_options(bytes, Options::IgnoreEndMagic.into())
            .map_err(|e| foreign(e.to_string()))?;
        let mut reader = Reader::default();
        let mut truncated = None;
        for message in stream {
            match message {
                Ok(m) => reader
                    .message(&m.channel.topic, m.log_time, &m.data)
                    .map_err(&foreign)?,
                Err(e) => {
                    truncated = Some(e.to_string());
                    break;
                }
            }
        }
        let header = reader
            .header
            .ok_or_else(|| foreign(format!("no {} header", topic::SESSION)))?;
        if header.format != FORMAT_VERSION || header.protocol_version != PROTOCOL_VERSION {
            return Err(ReplayError::Version {
                file: file.to_owned(),
                format: header.format,
                protocol: header.protocol_version,
            });
        }
        let mut events = reader.events.into_iter();
        let start = match (events.next(), events.next()) {
            (Some(Recorded::Configure(c)), Some(Recorded::World(w))) => (*c, w),
            _ => {
                return Err(foreign(
                    "no start settings and world after the header".into(),
                ))
            }
        };
        Ok(Self {
            header,
            start,
            events: events.collect(),
            closed: reader.closed,
            truncated,
        })
    }

    /// The recorded ticks.
    pub fn ticks(&self) -> impl Iterator<Item = &Tick> {
        self.events.iter().filter_map(|e| match e {
            Recorded::Tick(t) => Some(&**t),
            _ => None,
        })
    }
}

/// Messages to events.
#[derive(Default)]
struct Reader {
    header: Option<Header>,
    events: Vec<Recorded>,
    pending: Option<(u64, wire::GoalUpdate)>,
    closed: Option<Closed>,
}

impl Reader {
    fn message(&mut self, topic: &str, log_time: u64, data: &[u8]) -> Result<(), String> {
        let bad = |what: &str| format!("a malformed {topic} message ({what})");
        fn bincode<T: serde::de::DeserializeOwned>(data: &[u8]) -> Result<T, String> {
            bincode::serde::decode_from_slice(data, bincode::config::standard())
                .map(|(v, _)| v)
                .map_err(|e| e.to_string())
        }
        if self.header.is_none() && topic != topic::SESSION {
            return Err(format!("{topic} before the {} header", topic::SESSION));
        }
        match topic {
            topic::SESSION => {
                let header: Header =
                    serde_json::from_slice(data).map_err(|e| bad(&e.to_string()))?;
                self.header = Some(header);
            }
            topic::GOAL_UPDATE => {
                let update = from_wire_bytes(data).ok_or_else(|| bad("size"))?;
                self.pending = Some((log_time, update));
            }
            topic::ANSWER => {
                let n = size_of::<wire::Answer>();
                if data.len() != n + TickTrailer::SIZE {
                    return Err(bad("size"));
                }
                let answer = from_wire_bytes(&data[..n]).ok_or_else(|| bad("size"))?;
                let trailer = TickTrailer::from_bytes(data[n..].try_into().expect("16 bytes"));
                let (received_ns, update) = self
                    .pending
                    .take()
                    .ok_or_else(|| bad("no goal update before it"))?;
                self.events.push(Recorded::Tick(Box::new(Tick {
                    received_ns,
                    sent_ns: log_time,
                    update,
                    answer,
                    trailer,
                })));
            }
            topic::CONFIGURE => self
                .events
                .push(Recorded::Configure(bincode(data).map_err(|e| bad(&e))?)),
            topic::RESET => self
                .events
                .push(Recorded::Reset(bincode(data).map_err(|e| bad(&e))?)),
            topic::WORLD => self
                .events
                .push(Recorded::World(bincode(data).map_err(|e| bad(&e))?)),
            topic::TELEMETRY => {
                let t = from_wire_bytes(data).ok_or_else(|| bad("size"))?;
                self.events.push(Recorded::Telemetry(Box::new(t)));
            }
            topic::CLOSE => {
                self.closed = Some(serde_json::from_slice(data).map_err(|e| bad(&e.to_string()))?);
            }
            _ => {} // another tool's channel: not ours to replay
        }
        Ok(())
    }
}

/// Where a replayed answer first differed from the recorded one.
#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    /// The tick's index among the recorded ticks (0-based).
    pub tick: usize,
    /// The update's sequence number.
    pub sequence: u64,
    /// Joints that differ: index, recorded, replayed.
    pub joints: Vec<(usize, f64, f64)>,
    /// Other fields that differ, by name.
    pub fields: Vec<&'static str>,
}

/// What a replay found.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayReport {
    /// Ticks replayed.
    pub ticks: usize,
    /// Of them, matching bit for bit.
    pub matched: usize,
    /// Budget-cut ticks repeated at their recorded deadline check.
    pub cut_replayed: usize,
    /// PANOC ticks cut by their own clock (not repeatable).
    pub cut_by_clock: usize,
    /// The first tick that did not match.
    pub first_divergence: Option<Divergence>,
    /// Where the comparison stopped because the recording dropped events (tick index).
    pub gap_at: Option<usize>,
}

/// Replays `recording` (see the module doc).
pub fn replay(recording: &Recording, file: &str) -> Result<ReplayReport, ReplayError> {
    let mut worker = start_worker(recording, file)?;
    let mut report = ReplayReport {
        ticks: 0,
        matched: 0,
        cut_replayed: 0,
        cut_by_clock: 0,
        first_divergence: None,
        gap_at: None,
    };
    for event in &recording.events {
        let (applied, _done) = mpsc::sync_channel(1);
        let command = match event {
            Recorded::Configure(c) => configure_command(c, file, report.ticks, applied)?,
            Recorded::Reset(r) => Command::Reset {
                q0: r.q0.clone(),
                too_close: r.too_close,
                applied,
            },
            Recorded::World(w) => Command::World {
                world: std::sync::Arc::new(w.world()),
                applied,
            },
            Recorded::Telemetry(_) => {
                // As the live worker did between the same two ticks (its losses are evaluated
                // at the last answer).
                let _ = worker.telemetry();
                continue;
            }
            Recorded::Tick(t) => {
                if t.trailer.dropped_before > 0 {
                    report.gap_at = Some(report.ticks);
                    break;
                }
                compare_tick(&mut worker, t, &mut report);
                continue;
            }
        };
        // A change the recorded session refused is refused here as well.
        let _ = worker.apply(command);
    }
    Ok(report)
}

/// A fresh session worker as the recorded session started: its robot config (the URDF checked
/// against its recorded hash), settings and world.
fn start_worker(recording: &Recording, file: &str) -> Result<SessionWorker, ReplayError> {
    let h = &recording.header;
    let robot_error = |why: String| ReplayError::Robot {
        file: file.to_owned(),
        why,
    };
    if fnv1a_hex(h.urdf.as_bytes()) != h.urdf_fnv1a {
        return Err(robot_error(
            "the URDF's text does not match its recorded hash".into(),
        ));
    }
    let mut robot = Robot::from_toml_str(&h.robot_config, &h.robot_file, |_| Ok(h.urdf.clone()))
        .map_err(|e| robot_error(e.to_string()))?;
    let (start, world) = &recording.start;
    checked(start).map_err(|why| ReplayError::Foreign {
        file: file.to_owned(),
        why: format!("its start settings: {why}"),
    })?;
    robot.tasks = start.tasks;
    robot.solver = start.solver;
    let spec = SessionSpec {
        id: h.session,
        service: String::new(),
        telemetry_service: String::new(),
        answer_service: String::new(),
        robot,
        q0: h.q0.clone(),
        budget_us: start.budget_us,
        echo: h.echo,
        world: world.world(),
    };
    SessionWorker::new(&spec).map_err(|e| robot_error(e.to_string()))
}

/// The command that applies recorded settings `c`, met after `ticks` ticks, once checked.
fn configure_command(
    c: &Configured,
    file: &str,
    ticks: usize,
    applied: mpsc::SyncSender<()>,
) -> Result<Command, ReplayError> {
    // The live daemon validated every change it applied: one that fails here is a damaged
    // file (and could not be applied without panicking).
    checked(c).map_err(|why| ReplayError::Foreign {
        file: file.to_owned(),
        why: format!("a configure before tick {ticks}: {why}"),
    })?;
    Ok(Command::Configure {
        tasks: Box::new(c.tasks),
        solver: c.solver,
        budget_us: c.budget_us,
        applied,
    })
}

/// Recorded settings as the daemon checks them before it applies them.
fn checked(c: &Configured) -> Result<(), String> {
    c.tasks.validate().map_err(|e| e.to_string())?;
    c.solver.validate().map_err(|e| e.to_string())?;
    crate::config::check_budget_us(c.budget_us)
        .map_err(|why| format!("budget_us {}: {why}", c.budget_us))
}

fn compare_tick(worker: &mut SessionWorker, t: &Tick, report: &mut ReplayReport) {
    let recorded = t.answer;
    let replayed = if recorded.status == Status::Budget as u32 && t.trailer.deadline_check == 0 {
        report.cut_by_clock += 1;
        worker.answer(&t.update, Instant::now())
    } else {
        report.cut_replayed += usize::from(t.trailer.deadline_check != 0);
        worker.replay_answer(&t.update, t.trailer.deadline_check)
    };
    let index = report.ticks;
    report.ticks += 1;
    let timeless = |a: &wire::Answer| wire::Answer {
        solve_time_ns: 0,
        deadline_missed: 0,
        worker_cpu: 0,
        ..*a
    };
    if wire_bytes(&timeless(&recorded)) == wire_bytes(&timeless(&replayed)) {
        report.matched += 1;
    } else if report.first_divergence.is_none() {
        report.first_divergence = Some(divergence(index, &recorded, &replayed));
    }
}

fn divergence(tick: usize, recorded: &wire::Answer, replayed: &wire::Answer) -> Divergence {
    let joints = (0..wire::MAX_DOF)
        .filter(|&j| recorded.q[j].to_bits() != replayed.q[j].to_bits())
        .map(|j| (j, recorded.q[j], replayed.q[j]))
        .collect();
    let mut fields = Vec::new();
    let bits = |a: f64, b: f64| a.to_bits() != b.to_bits();
    let checks: [(&'static str, bool); 9] = [
        ("status", recorded.status != replayed.status),
        ("iterations", recorded.iterations != replayed.iterations),
        ("loss", bits(recorded.loss, replayed.loss)),
        (
            "pose_errors",
            recorded
                .pose_errors
                .as_flattened()
                .iter()
                .zip(replayed.pose_errors.as_flattened())
                .any(|(a, b)| bits(*a, *b)),
        ),
        ("goals_held", recorded.goals_held != replayed.goals_held),
        (
            "error",
            recorded.error != replayed.error || recorded.error_detail != replayed.error_detail,
        ),
        ("limited", recorded.limited != replayed.limited),
        ("flags", recorded.flags != replayed.flags),
        (
            "distances",
            bits(recorded.world_distance, replayed.world_distance)
                || bits(recorded.self_distance, replayed.self_distance)
                || bits(recorded.look_at_angle, replayed.look_at_angle),
        ),
    ];
    for (name, differs) in checks {
        if differs {
            fields.push(name);
        }
    }
    Divergence {
        tick,
        sequence: recorded.sequence,
        joints,
        fields,
    }
}

/// The recorded goal updates as `rangedik track`'s goal CSV (`t`, then per chain position,
/// quaternion and six half-widths; see `rangedik_eval::track`), and how many rows had a range
/// that CSV cannot hold (asymmetric about the goal, or a preferred value), written as the
/// smallest symmetric range that contains it. `t` is the client's timestamp since the first
/// update's (its receive time where the client sent none). An inactive chain is free.
pub fn goals_csv(recording: &Recording, chains: usize) -> (String, usize) {
    use std::fmt::Write as _;
    let mut s = String::from("t");
    for c in 0..chains {
        for name in [
            "x", "y", "z", "qx", "qy", "qz", "qw", "tol_x", "tol_y", "tol_z", "tol_rx", "tol_ry",
            "tol_rz",
        ] {
            let _ = write!(
                s,
                ",{name}{}",
                if c == 0 { String::new() } else { c.to_string() }
            );
        }
    }
    s.push('\n');
    let mut widened = 0;
    for (t, tick) in tick_times(recording) {
        let _ = write!(s, "{t:.9}");
        let mut wide = false;
        for c in &tick.update.chains[..chains.min(wire::MAX_CHAINS)] {
            let (p, q) = if c.active != 0 {
                (c.position, c.quaternion)
            } else {
                ([0.0; 3], [0.0, 0.0, 0.0, 1.0])
            };
            for v in p.iter().chain(&q) {
                let _ = write!(s, ",{v:.17e}");
            }
            for i in 0..6 {
                let half = if c.active == 0 {
                    f64::INFINITY
                } else {
                    wide |= c.lower[i] != -c.upper[i] || !c.preferred[i].is_nan();
                    c.lower[i].abs().max(c.upper[i].abs())
                };
                if half.is_infinite() {
                    s.push_str(",inf");
                } else {
                    let _ = write!(s, ",{half:.17e}");
                }
            }
        }
        widened += usize::from(wide);
        s.push('\n');
    }
    (s, widened)
}

/// The recorded answers as `rangedik track`'s output CSV (`t`, the joints, then `solve_us`,
/// `iterations`, `status`, `evaluations` — not recorded, left empty —, `limited` (joints held),
/// `self_distance`, `world_distance`, `distance_limited`), `t` as in [`goals_csv`].
pub fn answers_csv(recording: &Recording, dof: usize) -> String {
    use std::fmt::Write as _;
    let mut s = String::from("t");
    for i in 0..dof {
        let _ = write!(s, ",q{i}");
    }
    s.push_str(
        ",solve_us,iterations,status,evaluations,limited,self_distance,world_distance,\
         distance_limited\n",
    );
    let distance = |d: f64| {
        if d.is_nan() {
            String::new()
        } else {
            format!("{d:.6}")
        }
    };
    for (t, tick) in tick_times(recording) {
        let a = &tick.answer;
        let _ = write!(s, "{t:.9}");
        for q in &a.q[..dof.min(wire::MAX_DOF)] {
            let _ = write!(s, ",{q:.12}");
        }
        let status = match Status::from_u32(a.status) {
            Some(Status::Converged) => "converged",
            Some(Status::IterationCap) => "iteration_cap",
            Some(Status::Budget) => "budget",
            Some(Status::Rejected) => "rejected",
            Some(Status::NumericalFailure) | None => "numerical_failure",
        };
        let _ = writeln!(
            s,
            ",{:.3},{},{status},,{},{},{},{}",
            a.solve_time_ns as f64 * 1e-3,
            a.iterations,
            a.limited.count_ones(),
            distance(a.self_distance),
            distance(a.world_distance),
            u8::from(a.flags & wire::ANSWER_DISTANCE_LIMITED != 0)
        );
    }
    s
}

/// Each tick with its time (s) since the first.
fn tick_times(recording: &Recording) -> impl Iterator<Item = (f64, &Tick)> {
    let first = recording.ticks().next();
    let stamped = first.is_some_and(|t| t.update.timestamp_ns != 0);
    let origin = first.map_or(0, |t| {
        if stamped {
            t.update.timestamp_ns
        } else {
            t.received_ns
        }
    });
    recording.ticks().map(move |t| {
        let at = if stamped {
            t.update.timestamp_ns
        } else {
            t.received_ns
        };
        (at.saturating_sub(origin) as f64 * 1e-9, t)
    })
}
