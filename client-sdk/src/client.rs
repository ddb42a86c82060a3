//! The session API over iceoryx2: [`Client::connect`], [`Client::open_session`],
//! [`Session::solve`] (blocking, with a timeout), [`Session::send`] / [`Session::poll`] for
//! streaming, [`Session::configure`], [`Session::reset`], [`Session::close`].
//!
//! Waiting for an answer ([`Session::wait`], [`Session::solve`]) follows the session's
//! [`WaitStrategy`] ([`Client::set_wait`], [`Session::set_wait`]): `Spin` busy-polls, `Block`
//! sleeps on the session's answer event (the daemon's worker notifies it after each answer), and
//! `Hybrid` (the default) busy-polls for [`DEFAULT_SPIN`] and then sleeps, so a client waiting
//! for its answer does not take a core.

use std::time::{Duration, Instant};

use iceoryx2::node::NodeState;
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client as IpcClient;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use thiserror::Error;

use crate::protocol::{
    decode, encode, Answer, Change, ControlErrorKind, ControlRequest, ControlResponse, GoalUpdate,
    ObstacleShape, RobotInfo, SessionInfo, Telemetry, WaitStrategy, WorldChange, PROTOCOL_VERSION,
};

/// What can go wrong talking to the daemon.
#[derive(Debug, Error)]
pub enum Error {
    /// iceoryx2 refused an operation (the daemon may not be running).
    #[error("iceoryx2: {0}")]
    Ipc(String),
    /// No daemon answered within the timeout.
    #[error("no answer from the daemon within {0:?}")]
    Timeout(Duration),
    /// The daemon is not serving (no server on the service).
    #[error("the daemon is not serving {0}")]
    NotServing(String),
    /// The daemon refused the request; nothing changed.
    #[error("daemon refused ({kind:?}): {message}")]
    Refused {
        /// The kind of refusal.
        kind: ControlErrorKind,
        /// The daemon's explanation.
        message: String,
    },
    /// The daemon answered something this SDK does not understand.
    #[error("unexpected answer from the daemon: {0}")]
    Protocol(String),
    /// A streaming request is already in flight; poll it first.
    #[error("a goal update is already in flight")]
    Busy,
    /// A wait with no goal update in flight.
    #[error("no goal update is in flight")]
    NothingInFlight,
}

/// iceoryx2's process-wide config, loaded once the way iceoryx2 looks it up: the first of
/// `config/iceoryx2.toml` (relative to the working directory), `~/.config/iceoryx2/iceoryx2.toml`
/// and `/etc/iceoryx2/iceoryx2.toml`, else its defaults.
///
/// When none of those files exists this loads the defaults without iceoryx2's "No config file
/// was loaded" warning (for rangedik the defaults are the normal case); when one exists iceoryx2
/// loads it as usual and reports any problem with it. (The user file is looked for under
/// `$HOME`; iceoryx2 itself uses the home directory of the passwd entry.) The daemon and its
/// clients must use the same config. [`Client::connect`] calls this; the quiet load lowers
/// iceoryx2's log level to errors for the moment it takes, so call it early if other threads of
/// the process use iceoryx2 at the same time.
pub fn load_ipc_config() -> &'static iceoryx2::config::Config {
    use iceoryx2::config::Config;
    static QUIET: std::sync::Once = std::sync::Once::new();
    QUIET.call_once(|| {
        let mut candidates = vec![
            std::path::PathBuf::from("config/iceoryx2.toml"),
            std::path::PathBuf::from("/etc/iceoryx2/iceoryx2.toml"),
        ];
        if let Some(home) = std::env::var_os("HOME") {
            candidates.push(std::path::Path::new(&home).join(".config/iceoryx2/iceoryx2.toml"));
        }
        // Anything but "not found" (a file, or one we may not read) is left to iceoryx2 to
        // load or report.
        let absent = |p: &std::path::PathBuf| {
            matches!(std::fs::metadata(p), Err(e) if e.kind() == std::io::ErrorKind::NotFound)
        };
        if !candidates.iter().all(absent) {
            return;
        }
        let level = iceoryx2_log::get_log_level();
        if level < LogLevel::Error as u8 {
            set_log_level(LogLevel::Error);
        }
        let _ = Config::global_config();
        set_log_level(match level {
            0 => LogLevel::Trace,
            1 => LogLevel::Debug,
            2 => LogLevel::Info,
            3 => LogLevel::Warn,
            4 => LogLevel::Error,
            _ => LogLevel::Fatal,
        });
    });
    Config::global_config()
}

/// The config of a client's node: [`load_ipc_config`] without iceoryx2's look for dead nodes
/// when the node is made and when it is dropped. The daemon looks for them (when it starts, and
/// every 1–8 s while it serves). A client SIGKILLed in the middle of such a look can leave a dead
/// node half removed, and a port of it on a session's service for good: the session then never
/// counts as orphaned (seen in the fault test's kill storm, 100 clients killed at random).
/// Leaving the look to the daemon also spares each `connect` a scan of every node on the machine.
fn client_node_config() -> &'static iceoryx2::config::Config {
    static CONFIG: std::sync::OnceLock<iceoryx2::config::Config> = std::sync::OnceLock::new();
    CONFIG.get_or_init(|| {
        let mut config = load_ipc_config().clone();
        config.global.node.cleanup_dead_nodes_on_creation = false;
        config.global.node.cleanup_dead_nodes_on_destruction = false;
        config
    })
}

/// How long a hybrid wait busy-polls before it sleeps on the answer event. It polls without
/// yielding: measured on a 2-core VM with up to 16 clients and one worker, polling for 50 µs with
/// `sched_yield` between polls left 3–4 ms stalls (p99.9) and ~10× the deadline misses; a plain
/// 20 µs poll holds a worker on the same core off for at most those 20 µs (benches/README).
pub const DEFAULT_SPIN: Duration = Duration::from_micros(20);

/// The longest one sleep of a blocking wait: between two sleeps the wait checks that the daemon
/// is still there.
pub const BLOCK_SLICE: Duration = Duration::from_millis(10);

/// How often a wait (or [`Session::poll`]) whose answer is late checks that the daemon's process
/// is alive: a daemon killed with SIGKILL leaves its ports connected in shared memory, so only
/// its node's liveness (iceoryx2's node monitoring) tells. A client learns the daemon is gone
/// within about this much, plus the answer's normal time.
pub const LIVENESS_PERIOD: Duration = Duration::from_millis(25);

/// Whether the node `id` (a daemon's) is alive, as iceoryx2's node monitoring sees it among
/// `service`'s nodes: `false` once it is dead or off the service; `true` when it cannot tell or
/// `id` is not known. The daemon's node, which made the service, comes first in the list: one
/// node's state is read (~0.3 ms), where `Node::state_of` lists every node on the machine (1 ms
/// with 60 node files, 4–5 ms with 360).
fn node_alive(
    service: &impl iceoryx2::service::port_factory::PortFactory<Service = ipc::Service>,
    id: Option<iceoryx2::identifiers::UniqueNodeId>,
) -> bool {
    let Some(id) = id else {
        return true;
    };
    let mut alive = false;
    let listed = service.nodes(|state| {
        if *state.node_id() != id {
            return CallbackProgression::Continue;
        }
        // Cannot tell (permissions, a half-made node): assume it lives.
        alive = !matches!(state, NodeState::Dead(_));
        CallbackProgression::Stop
    });
    alive || listed.is_err()
}

/// A notifier on the event service `name`, if it exists.
fn open_notifier(node: &Node<ipc::Service>, name: &ServiceName) -> Option<Notifier<ipc::Service>> {
    let events = node.service_builder(name).event().open().ok()?;
    events.notifier_builder().create().ok()
}

/// The CPU the calling thread runs on (sched_getcpu(3)); `None` where unknown.
pub fn current_cpu() -> Option<usize> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: sched_getcpu takes no arguments and only reads the thread's state.
        let cpu = unsafe { libc::sched_getcpu() };
        usize::try_from(cpu).ok()
    }
    #[cfg(not(target_os = "linux"))]
    None
}

fn ipc(e: impl std::fmt::Display) -> Error {
    Error::Ipc(e.to_string())
}

type ControlPort = IpcClient<ipc::Service, [u8], (), [u8], ()>;
type SessionPort = IpcClient<ipc::Service, GoalUpdate, (), Answer, ()>;
type RequestResponse<Req, Res> =
    iceoryx2::service::port_factory::request_response::PortFactory<ipc::Service, Req, (), Res, ()>;
type Pending = PendingResponse<ipc::Service, GoalUpdate, (), Answer, ()>;

/// A connection to a daemon (one iceoryx2 node). Not `Send`: use one per thread.
pub struct Client {
    node: Node<ipc::Service>,
    /// The control service, whose node list tells whether the daemon lives.
    control_service: RequestResponse<[u8], [u8]>,
    control: ControlPort,
    /// Wakes the daemon's control thread for each request (it blocks between requests);
    /// opened again on the next request while missing.
    control_wake: std::cell::RefCell<Option<Notifier<ipc::Service>>>,
    control_name: ServiceName,
    /// The node of the daemon's control server, watched while a control answer is late.
    daemon_node: Option<iceoryx2::identifiers::UniqueNodeId>,
    prefix: String,
    timeout: Duration,
    wait: WaitStrategy,
    spin: Duration,
}

impl Client {
    /// Connects to the daemon serving under `prefix` (its `service_prefix`).
    pub fn connect(prefix: &str) -> Result<Self, Error> {
        let node = NodeBuilder::new()
            .config(client_node_config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(ipc)?;
        let name = format!("{prefix}/control");
        let service_name: ServiceName = name
            .as_str()
            .try_into()
            .map_err(|e| Error::Ipc(format!("{e:?}")))?;
        let service = node
            .service_builder(&service_name)
            .request_response::<[u8], [u8]>()
            .open()
            .map_err(|e| Error::NotServing(format!("{name} ({e})")))?;
        let control = service
            .client_builder()
            .initial_max_slice_len(4096)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(ipc)?;
        let control_wake = std::cell::RefCell::new(open_notifier(&node, &service_name));
        let mut daemon_node = None;
        service.dynamic_config().list_servers(|server| {
            daemon_node = Some(server.node_id);
            CallbackProgression::Stop
        });
        Ok(Self {
            node,
            control_service: service,
            control,
            daemon_node,
            control_wake,
            control_name: service_name,
            prefix: prefix.to_owned(),
            timeout: Duration::from_secs(5),
            wait: WaitStrategy::Hybrid,
            spin: DEFAULT_SPIN,
        })
    }

    /// How sessions opened from now on wait for their answers (default: hybrid, spinning for
    /// [`DEFAULT_SPIN`]); `spin` is the busy-polling of a hybrid wait.
    pub fn set_wait(&mut self, wait: WaitStrategy, spin: Duration) {
        (self.wait, self.spin) = (wait, spin);
    }

    /// The service prefix.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// Sends raw bytes on the control service and returns the raw answer (for tests of the
    /// daemon's input checks; normal use goes through the typed methods).
    pub fn control_raw(&self, bytes: &[u8]) -> Result<Vec<u8>, Error> {
        let request = self.control.loan_slice_uninit(bytes.len()).map_err(ipc)?;
        let pending = request.write_from_slice(bytes).send().map_err(ipc)?;
        if pending.number_of_server_connections() == 0 {
            return Err(Error::NotServing(format!("{}/control", self.prefix)));
        }
        // Best effort: without the wake-up the daemon still sees the request within 100 ms.
        let mut wake = self.control_wake.borrow_mut();
        if wake.is_none() {
            *wake = open_notifier(&self.node, &self.control_name);
        }
        if let Some(wake) = wake.as_ref() {
            let _ = wake.notify();
        }
        drop(wake);
        let start = Instant::now();
        let mut next_check = LIVENESS_PERIOD;
        loop {
            if let Some(r) = pending.receive().map_err(ipc)? {
                return Ok(r.payload().to_vec());
            }
            let waited = start.elapsed();
            if waited > self.timeout {
                return Err(Error::Timeout(self.timeout));
            }
            // A daemon killed with SIGKILL leaves its ports connected: ask whether its node
            // lives, so that a client learns within about LIVENESS_PERIOD, not at the timeout.
            if waited >= next_check {
                next_check = waited + LIVENESS_PERIOD;
                if !node_alive(&self.control_service, self.daemon_node) {
                    return Err(Error::NotServing(format!("{}/control", self.prefix)));
                }
            }
            std::thread::sleep(Duration::from_micros(50));
        }
    }

    fn control(&self, request: &ControlRequest) -> Result<ControlResponse, Error> {
        let bytes = self.control_raw(&encode(request))?;
        let response: ControlResponse =
            decode(&bytes).map_err(|e| Error::Protocol(e.to_string()))?;
        match response {
            ControlResponse::Error { kind, message } => Err(Error::Refused { kind, message }),
            other => Ok(other),
        }
    }

    fn expect_done(&self, request: &ControlRequest) -> Result<(), Error> {
        match self.control(request)? {
            ControlResponse::Done => Ok(()),
            other => Err(Error::Protocol(format!("{other:?}"))),
        }
    }

    /// The robots the daemon offers.
    pub fn list_robots(&self) -> Result<Vec<RobotInfo>, Error> {
        match self.control(&ControlRequest::ListRobots)? {
            ControlResponse::Robots(r) => Ok(r),
            other => Err(Error::Protocol(format!("{other:?}"))),
        }
    }

    /// Changes the daemon's collision world: validated as a whole and applied between two ticks
    /// of every session, or refused with nothing changed. When it returns, the next tick of every
    /// session sees the new world.
    pub fn update_world(&self, changes: Vec<WorldChange>) -> Result<(), Error> {
        self.expect_done(&ControlRequest::UpdateWorld { changes })
    }

    /// Adds an obstacle (world frame).
    pub fn add_obstacle(
        &self,
        id: &str,
        shape: ObstacleShape,
        position: [f64; 3],
        quaternion: [f64; 4],
    ) -> Result<(), Error> {
        self.update_world(vec![WorldChange::Add {
            id: id.to_owned(),
            shape,
            position,
            quaternion,
        }])
    }

    /// Moves obstacle `id` (world frame).
    pub fn move_obstacle(
        &self,
        id: &str,
        position: [f64; 3],
        quaternion: [f64; 4],
    ) -> Result<(), Error> {
        self.update_world(vec![WorldChange::Move {
            id: id.to_owned(),
            position,
            quaternion,
        }])
    }

    /// Removes obstacle `id`.
    pub fn remove_obstacle(&self, id: &str) -> Result<(), Error> {
        self.update_world(vec![WorldChange::Remove { id: id.to_owned() }])
    }

    /// Removes every obstacle.
    pub fn clear_world(&self) -> Result<(), Error> {
        self.update_world(vec![WorldChange::Clear])
    }

    /// Opens a session on `robot`, at rest at `q0` (the robot's configured start if `None`).
    pub fn open_session(&self, robot: &str, q0: Option<&[f64]>) -> Result<Session<'_>, Error> {
        let request = ControlRequest::OpenSession {
            protocol_version: PROTOCOL_VERSION,
            robot: robot.to_owned(),
            q0: q0.map(<[f64]>::to_vec),
        };
        let info = match self.control(&request)? {
            ControlResponse::SessionOpened(info) => *info,
            other => return Err(Error::Protocol(format!("{other:?}"))),
        };
        let name: ServiceName = info
            .service
            .as_str()
            .try_into()
            .map_err(|e| Error::Ipc(format!("{e:?}")))?;
        let service = self
            .node
            .service_builder(&name)
            .request_response::<GoalUpdate, Answer>()
            .open()
            .map_err(ipc)?;
        let port = service.client_builder().create().map_err(ipc)?;
        let mut daemon_node = None;
        service.dynamic_config().list_servers(|server| {
            daemon_node = Some(server.node_id);
            CallbackProgression::Stop
        });
        let notifier = match info.wait {
            WaitStrategy::Spin => None,
            WaitStrategy::Hybrid | WaitStrategy::Block => {
                let wake: ServiceName = info
                    .wake_service
                    .as_str()
                    .try_into()
                    .map_err(|e| Error::Ipc(format!("{e:?}")))?;
                let events = self.node.service_builder(&wake).event().open();
                Some(
                    events
                        .map_err(ipc)?
                        .notifier_builder()
                        .create()
                        .map_err(ipc)?,
                )
            }
        };
        let mut session = Session {
            client: self,
            info,
            service,
            port,
            notifier,
            answered: None,
            wait: WaitStrategy::Spin,
            spin: self.spin,
            worker_cpu: 0,
            daemon_node,
            last_liveness_check: Instant::now(),
            pending: None,
            sequence: 0,
            epoch: Instant::now(),
            closed: false,
        };
        session.set_wait(self.wait)?;
        Ok(session)
    }

    /// A listener on a session's answer event.
    fn answer_listener(&self, info: &SessionInfo) -> Result<Listener<ipc::Service>, Error> {
        let name: ServiceName = info
            .answer_service
            .as_str()
            .try_into()
            .map_err(|e| Error::Ipc(format!("{e:?}")))?;
        let events = self.node.service_builder(&name).event().open();
        events
            .map_err(ipc)?
            .listener_builder()
            .create()
            .map_err(ipc)
    }
}

/// An open session: its own solver state and history in the daemon.
pub struct Session<'c> {
    client: &'c Client,
    info: SessionInfo,
    /// The session's service, whose node list tells whether the daemon lives.
    service: RequestResponse<GoalUpdate, Answer>,
    port: SessionPort,
    /// Wakes the daemon's worker after each send (when it blocks between requests).
    notifier: Option<Notifier<ipc::Service>>,
    /// The answer event, while the session waits by sleeping (hybrid, block).
    answered: Option<Listener<ipc::Service>>,
    wait: WaitStrategy,
    spin: Duration,
    /// [`Answer::worker_cpu`] of the last answer: the CPU the worker last answered from, plus 1.
    worker_cpu: u16,
    /// The daemon's node that holds this session's server port (made by its control thread),
    /// watched while an answer is late.
    daemon_node: Option<iceoryx2::identifiers::UniqueNodeId>,
    last_liveness_check: Instant,
    pending: Option<(u64, Pending, Instant)>,
    sequence: u64,
    epoch: Instant,
    closed: bool,
}

impl Session<'_> {
    /// What the daemon said about the session (id, robot, limits, budget, wait strategy).
    pub fn info(&self) -> &SessionInfo {
        &self.info
    }

    /// How [`Self::wait`] waits: busy-polling, sleeping on the answer event, or busy-polling
    /// for the spin time ([`Client::set_wait`]) and then sleeping.
    pub fn set_wait(&mut self, wait: WaitStrategy) -> Result<(), Error> {
        self.answered = match wait {
            WaitStrategy::Spin => None,
            WaitStrategy::Hybrid | WaitStrategy::Block => match self.answered.take() {
                Some(listener) => Some(listener),
                None => Some(self.client.answer_listener(&self.info)?),
            },
        };
        self.wait = wait;
        Ok(())
    }

    /// The wait strategy.
    pub fn wait_strategy(&self) -> WaitStrategy {
        self.wait
    }

    /// A goal update for this session with no goals set yet; fill `chains`, joint ranges,
    /// `look_at`.
    pub fn goal(&self) -> GoalUpdate {
        GoalUpdate::new(self.info.session, self.info.robot.joints.len() as u32)
    }

    /// Sends a goal update without waiting; its sequence number and timestamp are set here
    /// (timestamp: now, so the daemon uses the real time step). Returns the sequence number.
    pub fn send(&mut self, goal: &GoalUpdate) -> Result<u64, Error> {
        let now = (self.epoch.elapsed().as_nanos() as u64).max(1);
        self.send_stamped(goal, now)
    }

    /// Sends a goal update stamped with the caller's `timestamp_ns` (any monotonic clock; the
    /// daemon takes the time step from consecutive stamps), numbered here. Returns the sequence
    /// number.
    pub fn send_stamped(&mut self, goal: &GoalUpdate, timestamp_ns: u64) -> Result<u64, Error> {
        let mut update = *goal;
        self.sequence += 1;
        update.sequence = self.sequence;
        update.timestamp_ns = timestamp_ns;
        self.send_raw(&update)
    }

    /// Sends an update exactly as given (sequence and timestamp untouched).
    pub fn send_raw(&mut self, update: &GoalUpdate) -> Result<u64, Error> {
        if self.pending.is_some() {
            return Err(Error::Busy);
        }
        let pending = self.port.send_copy(*update).map_err(ipc)?;
        if pending.number_of_server_connections() == 0 {
            return Err(Error::NotServing(self.info.service.clone()));
        }
        self.pending = Some((update.sequence, pending, Instant::now()));
        if let Some(n) = &self.notifier {
            // The request is out: a failed wake-up only delays it until the worker's next look
            // (at most its block timeout, 50 ms), so it is not an error of the send.
            let _ = n.notify();
        }
        Ok(update.sequence)
    }

    /// The answer to the update in flight, if it has arrived. An answer late by more than
    /// [`LIVENESS_PERIOD`] makes it check, once per period, that the daemon is alive; a daemon
    /// that went away (closed its ports, or was killed) is [`Error::NotServing`].
    pub fn poll(&mut self) -> Result<Option<Answer>, Error> {
        if let Some(a) = self.take_answer()? {
            return Ok(Some(a));
        }
        let Some((_, pending, sent)) = &self.pending else {
            return Ok(None);
        };
        let late = sent.elapsed() >= LIVENESS_PERIOD
            && self.last_liveness_check.elapsed() >= LIVENESS_PERIOD;
        let killed = late && {
            self.last_liveness_check = Instant::now();
            !self.daemon_alive()
        };
        if killed || !pending.is_connected() {
            // The daemon may have answered just before it went away.
            let last = self.take_answer()?;
            self.pending = None;
            return match last {
                Some(a) => Ok(Some(a)),
                None => Err(Error::NotServing(self.info.service.clone())),
            };
        }
        Ok(None)
    }

    /// Whether the daemon's process (the node holding this session's server port) is alive:
    /// `false` once iceoryx2's node monitoring finds it dead or gone.
    pub fn daemon_alive(&self) -> bool {
        node_alive(&self.service, self.daemon_node)
    }

    /// The answer in flight if it has arrived, without the connection check of [`Self::poll`].
    fn take_answer(&mut self) -> Result<Option<Answer>, Error> {
        let Some((_, pending, _)) = &self.pending else {
            return Ok(None);
        };
        let Some(response) = pending.receive().map_err(ipc)? else {
            return Ok(None);
        };
        let answer = *response.payload();
        drop(response);
        self.pending = None;
        self.worker_cpu = answer.worker_cpu;
        Ok(Some(answer))
    }

    /// Sends `goal` and waits for its answer, at most `timeout`, as [`Self::wait`] does.
    pub fn solve(&mut self, goal: &GoalUpdate, timeout: Duration) -> Result<Answer, Error> {
        self.send(goal)?;
        self.wait(timeout)
    }

    /// Waits for the answer in flight, at most `timeout`, by the session's [`WaitStrategy`]:
    /// busy-polling (spin: for 200 µs, then yielding between polls), sleeping on the answer
    /// event in slices of [`BLOCK_SLICE`] (block), or busy-polling for the spin time (without
    /// yielding) and then sleeping (hybrid). A hybrid wait on the CPU the session's worker sent
    /// its last answer from ([`Answer::worker_cpu`]) sleeps at once: its polling would keep the
    /// worker off that CPU. With no update in flight it is [`Error::NothingInFlight`] at once.
    /// On timeout the request is dropped; a daemon that went away is
    /// [`Error::NotServing`] within one slice.
    pub fn wait(&mut self, timeout: Duration) -> Result<Answer, Error> {
        if self.pending.is_none() {
            return Err(Error::NothingInFlight);
        }
        let start = Instant::now();
        let spin = match (self.wait, &self.answered) {
            // Polling on the worker's own CPU would hold the worker off it until the spin time
            // is up; sleeping at once lets it answer.
            (WaitStrategy::Hybrid, Some(_)) if self.on_worker_cpu() => Duration::ZERO,
            (WaitStrategy::Hybrid, Some(_)) => self.spin.min(timeout),
            (WaitStrategy::Block, Some(_)) => Duration::ZERO,
            _ => timeout,
        };
        // A hybrid wait does not yield: its short poll holds a worker on the same core off for
        // at most the spin time, while yielding between polls let the scheduler keep that worker
        // off for a tick (4 ms) now and then (the p99.9 of benches/README's load table).
        let yield_after = match self.wait {
            WaitStrategy::Spin => Duration::from_micros(200),
            WaitStrategy::Hybrid => self.spin.min(timeout),
            WaitStrategy::Block => Duration::ZERO,
        };
        if let Some(answer) = self.spin_wait(start, spin, timeout, yield_after)? {
            return Ok(answer);
        }
        loop {
            // Consume the wake-ups of earlier answers first, then look: an answer that comes
            // after the look wakes the sleep below.
            if let Some(listener) = &self.answered {
                listener.try_wait(|_| {}).map_err(ipc)?;
            }
            if let Some(answer) = self.poll()? {
                return Ok(answer);
            }
            let left = timeout.saturating_sub(start.elapsed());
            if left.is_zero() {
                self.pending = None;
                return Err(Error::Timeout(timeout));
            }
            match &self.answered {
                Some(listener) => match listener.timed_wait(|_| {}, left.min(BLOCK_SLICE)) {
                    Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                    Err(e) => return Err(ipc(e)),
                },
                None => std::thread::yield_now(),
            }
        }
    }

    /// Whether this thread runs on the CPU the session's worker sent its last answer from.
    fn on_worker_cpu(&self) -> bool {
        self.worker_cpu != 0 && current_cpu() == Some(usize::from(self.worker_cpu - 1))
    }

    /// Busy-polls for the answer until `spin` has passed (yielding between polls after
    /// `yield_after`); `None` if it has not come. Past `timeout` the request is dropped.
    fn spin_wait(
        &mut self,
        start: Instant,
        spin: Duration,
        timeout: Duration,
        yield_after: Duration,
    ) -> Result<Option<Answer>, Error> {
        // The connection check and the clock are read every `POLLS_PER_CHECK` polls (and every
        // poll once yielding), so a busy wait notices the answer within one cheap `receive`.
        const POLLS_PER_CHECK: u32 = 32;
        let mut polls = 0u32;
        let mut yielding = yield_after.is_zero();
        loop {
            let check = yielding || polls.is_multiple_of(POLLS_PER_CHECK);
            let answer = if check {
                self.poll()?
            } else {
                self.take_answer()?
            };
            if answer.is_some() {
                return Ok(answer);
            }
            if check {
                let waited = start.elapsed();
                if waited > timeout {
                    self.pending = None;
                    return Err(Error::Timeout(timeout));
                }
                if waited >= spin {
                    return Ok(None);
                }
                yielding = waited >= yield_after;
            }
            if yielding {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
            polls = polls.wrapping_add(1);
        }
    }

    /// Changes tasks, weights, loss parameters, budget or iteration cap, all at once between two
    /// ticks; a bad change is refused and nothing changes.
    pub fn configure(&self, changes: Vec<Change>) -> Result<(), Error> {
        self.client.expect_done(&ControlRequest::Configure {
            session: self.info.session,
            changes,
        })
    }

    /// Restarts the session at rest at `q0`. Refused when a distance is below its limit there
    /// (two checked capsules, or a capsule and an obstacle); see [`Session::reset_too_close`].
    pub fn reset(&self, q0: &[f64]) -> Result<(), Error> {
        self.client.expect_done(&ControlRequest::Reset {
            session: self.info.session,
            q0: q0.to_vec(),
            too_close: false,
        })
    }

    /// Restarts the session at rest at `q0` even where a distance is below its limit: the
    /// answers from there move such pairs apart, never closer, flagged
    /// [`crate::protocol::ANSWER_TOO_CLOSE`] until they are clear.
    pub fn reset_too_close(&self, q0: &[f64]) -> Result<(), Error> {
        self.client.expect_done(&ControlRequest::Reset {
            session: self.info.session,
            q0: q0.to_vec(),
            too_close: true,
        })
    }

    /// Subscribes to this session's telemetry.
    pub fn telemetry(&self) -> Result<TelemetryReader, Error> {
        let name: ServiceName = self
            .info
            .telemetry_service
            .as_str()
            .try_into()
            .map_err(|e| Error::Ipc(format!("{e:?}")))?;
        let service = self
            .client
            .node
            .service_builder(&name)
            .publish_subscribe::<Telemetry>()
            .open()
            .map_err(ipc)?;
        let subscriber = service
            .subscriber_builder()
            .history_request(1)
            .create()
            .map_err(ipc)?;
        Ok(TelemetryReader { subscriber })
    }

    /// Closes the session in the daemon.
    pub fn close(mut self) -> Result<(), Error> {
        self.closed = true;
        self.pending = None;
        self.client.expect_done(&ControlRequest::Close {
            session: self.info.session,
        })
    }
}

impl Drop for Session<'_> {
    fn drop(&mut self) {
        if !self.closed {
            self.pending = None;
            let _ = self.client.expect_done(&ControlRequest::Close {
                session: self.info.session,
            });
        }
    }
}

/// A subscription to a session's telemetry.
pub struct TelemetryReader {
    subscriber: iceoryx2::port::subscriber::Subscriber<ipc::Service, Telemetry, ()>,
}

impl TelemetryReader {
    /// The newest telemetry sample received since the last call, if any.
    pub fn latest(&self) -> Result<Option<Telemetry>, Error> {
        let mut latest = None;
        while let Some(sample) = self.subscriber.receive().map_err(ipc)? {
            latest = Some(*sample.payload());
        }
        Ok(latest)
    }
}
