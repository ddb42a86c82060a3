//! The daemon: RangedIK served over iceoryx2.
//!
//! - `{prefix}/control`: request-response of bincode bytes ([`ControlRequest`] →
//!   [`ControlResponse`]), served by the main thread: list robots, open/configure/reset/close
//!   sessions. Requests are validated here; a bad one changes nothing.
//! - `{prefix}/session/{id}`: each session's zero-copy request-response (`GoalUpdate` →
//!   `Answer`) and event service, served by the session's own worker thread
//!   ([`session`]); `{prefix}/session/{id}/telemetry` publishes its telemetry.

pub mod config;
pub mod histogram;
pub mod session;
pub mod wire;

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Sender};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use iceoryx2::port::listener::ListenerWaitError;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::server::ServerCreateError;
use rangedik_client::protocol::{
    decode, encode, Change, ControlErrorKind, ControlRequest, ControlResponse, RobotInfo,
    SessionInfo, SolverChoice, MAX_CONTROL_BYTES, PROTOCOL_VERSION,
};
use tracing::{info, warn};

use self::config::ServerConfig;
use self::session::{Command, SessionSpec};
use rangedik_core::robot::Robot;
use rangedik_core::settings::{SolverMethod, SolverSettings, TaskSettings};

/// Why the daemon could not run.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// iceoryx2 refused something at start-up.
    #[error("iceoryx2: {0}")]
    Ipc(String),
    /// Another daemon serves this prefix.
    #[error("another rangedik daemon is already serving the prefix {0:?}")]
    AlreadyServing(String),
}

/// The longest the control thread sleeps when no client signals a request.
pub const CONTROL_WAKE_PERIOD: Duration = Duration::from_millis(100);

struct SessionHandle {
    robot: usize,
    commands: Sender<Command>,
    thread: JoinHandle<()>,
    tasks: TaskSettings,
    solver: SolverSettings,
    budget_us: f64,
}

/// The daemon's state on the control thread.
pub struct Daemon {
    config: ServerConfig,
    shutdown: Arc<AtomicBool>,
    sessions: HashMap<u64, SessionHandle>,
    next_session: u64,
}

fn robot_info(robot: &Robot) -> RobotInfo {
    let m = &robot.model;
    RobotInfo {
        name: robot.name.clone(),
        joints: m.vars.iter().map(|v| v.name.clone()).collect(),
        end_effectors: m
            .chains
            .iter()
            .map(|c| m.links[c.ee_link].name.clone())
            .collect(),
        lower: m.lower_limits(),
        upper: m.upper_limits(),
        q0: robot.q0.clone(),
        has_camera: robot.camera.is_some(),
    }
}

fn error(kind: ControlErrorKind, message: impl Into<String>) -> ControlResponse {
    ControlResponse::Error {
        kind,
        message: message.into(),
    }
}

impl Daemon {
    /// A daemon for `config`; it stops when `shutdown` is set.
    pub fn new(config: ServerConfig, shutdown: Arc<AtomicBool>) -> Self {
        Self {
            config,
            shutdown,
            sessions: HashMap::new(),
            // Session ids differ across restarts, so a client of a previous run is told its
            // session is unknown rather than talking to someone else's.
            next_session: (std::process::id() as u64) << 20,
        }
    }

    /// Serves until shutdown; then closes every session and removes the services.
    pub fn run(mut self) -> Result<(), DaemonError> {
        let node = NodeBuilder::new()
            .config(rangedik_client::load_ipc_config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| DaemonError::Ipc(format!("node: {e}")))?;
        let name = format!("{}/control", self.config.service_prefix);
        let name: ServiceName = name
            .as_str()
            .try_into()
            .map_err(|e| DaemonError::Ipc(format!("service name {name}: {e:?}")))?;
        // A daemon killed with SIGKILL left its ports behind: remove them before claiming the
        // control service, which has room for one server so a second daemon cannot join in.
        let cleanup = |timeout| {
            let cleaned = node.blocking_cleanup_dead_nodes(timeout);
            if cleaned.cleanups > 0 {
                info!(
                    cleanups = cleaned.cleanups,
                    "removed the resources of dead processes"
                );
            }
        };
        cleanup(Duration::from_millis(500));
        let control = node
            .service_builder(&name)
            .request_response::<[u8], [u8]>()
            .max_clients(32)
            .max_servers(1)
            .max_nodes(64)
            .open_or_create()
            .map_err(|e| DaemonError::Ipc(format!("control service: {e}")))?;
        let create_server = || {
            control
                .server_builder()
                .initial_max_slice_len(4096)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
        };
        let server = match create_server() {
            // A dead daemon's slot another process was still cleaning: wait for it once more.
            Err(ServerCreateError::ExceedsMaxSupportedServers) => {
                cleanup(Duration::from_secs(2));
                create_server()
            }
            other => other,
        };
        let already = || DaemonError::AlreadyServing(self.config.service_prefix.clone());
        let server = server.map_err(|e| match e {
            ServerCreateError::ExceedsMaxSupportedServers => already(),
            e => DaemonError::Ipc(format!("control server: {e}")),
        })?;
        // A control service created by an older daemon may have room for more servers.
        if control.dynamic_config().number_of_servers() > 1 {
            return Err(already());
        }
        // Clients signal each control request on this event, so the control thread can block
        // between requests instead of polling on the cores the session workers spin on.
        let wake = node
            .service_builder(&name)
            .event()
            .max_notifiers(64)
            .max_nodes(64)
            .open_or_create()
            .map_err(|e| DaemonError::Ipc(format!("control event service: {e}")))?
            .listener_builder()
            .create()
            .map_err(|e| DaemonError::Ipc(format!("control listener: {e}")))?;
        info!(prefix = %self.config.service_prefix, robots = self.config.robots.len(), "rangedik daemon serving");

        let mut last_cleanup = Instant::now();
        while !self.shutdown.load(Ordering::Relaxed) {
            let mut served = false;
            loop {
                match server.receive() {
                    Ok(Some(active)) => {
                        served = true;
                        let response = self.handle_bytes(active.payload());
                        let bytes = encode(&response);
                        match active.loan_slice_uninit(bytes.len()) {
                            Ok(out) => {
                                if let Err(e) = out.write_from_slice(&bytes).send() {
                                    warn!(error = %e, "control answer not delivered");
                                }
                            }
                            Err(e) => warn!(error = %e, "cannot loan a control answer"),
                        }
                    }
                    Ok(None) => break,
                    Err(e) => {
                        warn!(error = %e, "control receive failed");
                        break;
                    }
                }
            }
            if last_cleanup.elapsed() > Duration::from_secs(1) {
                last_cleanup = Instant::now();
                let state = node.try_cleanup_dead_nodes();
                if state.cleanups > 0 {
                    info!(
                        cleanups = state.cleanups,
                        "removed the resources of dead processes"
                    );
                }
                self.reap_finished();
            }
            if !served {
                // Sleep until a client signals a request. The timeout bounds how late shutdown,
                // the periodic cleanup and a client that does not signal are seen.
                match wake.timed_wait(|_| {}, CONTROL_WAKE_PERIOD) {
                    // SIGINT/SIGTERM interrupt the wait: the loop then sees the shutdown flag.
                    Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
                    Err(e) => {
                        warn!(error = %e, "control wait failed");
                        std::thread::sleep(CONTROL_WAKE_PERIOD);
                    }
                }
            }
        }
        info!("shutting down");
        for (_, s) in self.sessions.drain() {
            let _ = s.commands.send(Command::Close);
            let _ = s.thread.join();
        }
        Ok(())
    }

    fn reap_finished(&mut self) {
        self.sessions.retain(|_, s| !s.thread.is_finished());
    }

    /// Decodes and handles one control request.
    pub fn handle_bytes(&mut self, bytes: &[u8]) -> ControlResponse {
        if bytes.len() > MAX_CONTROL_BYTES {
            return error(
                ControlErrorKind::Malformed,
                format!("{} bytes is over the limit", bytes.len()),
            );
        }
        match decode::<ControlRequest>(bytes) {
            Ok(request) => self.handle(request),
            Err(e) => error(ControlErrorKind::Malformed, e.to_string()),
        }
    }

    fn handle(&mut self, request: ControlRequest) -> ControlResponse {
        match request {
            ControlRequest::ListRobots => {
                ControlResponse::Robots(self.config.robots.iter().map(robot_info).collect())
            }
            ControlRequest::OpenSession {
                protocol_version,
                robot,
                q0,
            } => self.open(protocol_version, &robot, q0),
            ControlRequest::Configure { session, changes } => self.configure(session, &changes),
            ControlRequest::Reset { session, q0 } => {
                let s = match live_session(&mut self.sessions, session) {
                    Ok(s) => s,
                    Err((kind, message)) => return error(kind, message),
                };
                let robot = &self.config.robots[s.robot];
                if let Err(e) = check_q(robot, &q0) {
                    return error(ControlErrorKind::InvalidValue, format!("q0: {e}"));
                }
                match apply(session, s, |applied| Command::Reset { q0, applied }) {
                    Ok(()) => ControlResponse::Done,
                    Err((kind, message)) => error(kind, message),
                }
            }
            ControlRequest::Close { session } => match self.sessions.remove(&session) {
                Some(s) => {
                    let _ = s.commands.send(Command::Close);
                    let _ = s.thread.join();
                    ControlResponse::Done
                }
                None => error(
                    ControlErrorKind::UnknownSession,
                    format!("no session {session}"),
                ),
            },
        }
    }

    fn open(
        &mut self,
        protocol_version: u32,
        robot: &str,
        q0: Option<Vec<f64>>,
    ) -> ControlResponse {
        if protocol_version != PROTOCOL_VERSION {
            return error(
                ControlErrorKind::ProtocolVersion,
                format!("client speaks protocol {protocol_version}, daemon {PROTOCOL_VERSION}"),
            );
        }
        let Some(index) = self.config.robots.iter().position(|r| r.name == robot) else {
            let names: Vec<&str> = self.config.robots.iter().map(|r| r.name.as_str()).collect();
            return error(
                ControlErrorKind::UnknownRobot,
                format!("no robot {robot:?}; offered: {names:?}"),
            );
        };
        self.reap_finished();
        if self.sessions.len() >= self.config.max_sessions {
            return error(
                ControlErrorKind::Capacity,
                format!("{} sessions open, the maximum", self.sessions.len()),
            );
        }
        let r = self.config.robots[index].clone();
        let q0 = q0.unwrap_or_else(|| r.q0.clone());
        if let Err(e) = check_q(&r, &q0) {
            return error(ControlErrorKind::InvalidValue, format!("q0: {e}"));
        }
        let id = self.next_session;
        self.next_session += 1;
        let service = format!("{}/session/{id}", self.config.service_prefix);
        let telemetry_service = format!("{service}/telemetry");
        let spec = SessionSpec {
            id,
            service: service.clone(),
            telemetry_service: telemetry_service.clone(),
            robot: r.clone(),
            q0,
            budget_us: self.config.budget_us,
            wait: self.config.wait,
            spin_us: self.config.spin_us,
            echo: self.config.echo,
        };
        let (commands, receiver) = mpsc::channel();
        let (ready_tx, ready_rx) = mpsc::sync_channel(1);
        let shutdown = self.shutdown.clone();
        let cpu = (!self.config.cpus.is_empty())
            .then(|| self.config.cpus[(id as usize) % self.config.cpus.len()]);
        let thread = std::thread::Builder::new()
            .name(format!("session-{id}"))
            .spawn(move || {
                if let Some(cpu) = cpu {
                    pin_to_cpu(cpu);
                }
                session::run(spec, shutdown, receiver, ready_tx)
            });
        let thread = match thread {
            Ok(t) => t,
            Err(e) => {
                return error(
                    ControlErrorKind::Internal,
                    format!("cannot start a worker: {e}"),
                )
            }
        };
        match ready_rx.recv_timeout(Duration::from_secs(5)) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return error(ControlErrorKind::Internal, e.to_string()),
            Err(_) => {
                // It may still come up: tell it to stop first thing.
                let _ = commands.send(Command::Close);
                return error(ControlErrorKind::Internal, "session worker did not start");
            }
        }
        self.sessions.insert(
            id,
            SessionHandle {
                robot: index,
                commands,
                thread,
                tasks: r.tasks,
                solver: r.solver,
                budget_us: self.config.budget_us,
            },
        );
        ControlResponse::SessionOpened(SessionInfo {
            session: id,
            service,
            telemetry_service,
            robot: robot_info(&r),
            budget_us: self.config.budget_us,
            wait: self.config.wait,
        })
    }

    fn configure(&mut self, session: u64, changes: &[Change]) -> ControlResponse {
        let s = match live_session(&mut self.sessions, session) {
            Ok(s) => s,
            Err((kind, message)) => return error(kind, message),
        };
        let mut tasks = s.tasks;
        let mut solver = s.solver;
        let mut budget_us = s.budget_us;
        for change in changes {
            match *change {
                Change::Weight(task, w) => tasks.weights[wire::task_kind(task)] = w,
                Change::Loss(task, p) => {
                    tasks.losses[wire::task_kind(task)] = wire::loss_params_from_wire(p)
                }
                Change::NominalDt(t) => tasks.nominal_dt = t,
                Change::LookAtCone(c) => tasks.look_at_cone = c,
                Change::ManipulabilityGoal(g) => tasks.manipulability_goal = g,
                Change::BudgetMicros(b) => budget_us = b,
                Change::MaxIterations(n) => solver.max_iterations = n as usize,
                Change::Solver(choice) => {
                    solver.method = match choice {
                        SolverChoice::Newton => SolverMethod::Newton,
                        SolverChoice::Panoc => SolverMethod::Panoc,
                    }
                }
            }
        }
        if let Err(e) = tasks.validate().and_then(|()| solver.validate()) {
            return error(ControlErrorKind::InvalidValue, e.to_string());
        }
        if let Err(why) = config::check_budget_us(budget_us) {
            return error(
                ControlErrorKind::InvalidValue,
                format!("budget {budget_us} µs: {why}"),
            );
        }
        let command = |applied| Command::Configure {
            tasks: Box::new(tasks),
            solver,
            budget_us,
            applied,
        };
        let applied = apply(session, s, command);
        if !matches!(&applied, Err((ControlErrorKind::UnknownSession, _))) {
            // Handed over: the worker applies it, now or (after a timeout) when it resumes.
            s.tasks = tasks;
            s.solver = solver;
            s.budget_us = budget_us;
        }
        match applied {
            Ok(()) => ControlResponse::Done,
            Err((kind, message)) => error(kind, message),
        }
    }
}

/// The open session `id`; a session whose worker has ended (all its clients gone) is removed and
/// reported unknown.
fn live_session(
    sessions: &mut HashMap<u64, SessionHandle>,
    id: u64,
) -> Result<&mut SessionHandle, Refusal> {
    if sessions.get(&id).is_some_and(|s| s.thread.is_finished()) {
        sessions.remove(&id);
        return Err((
            ControlErrorKind::UnknownSession,
            format!("session {id} has closed"),
        ));
    }
    sessions
        .get_mut(&id)
        .ok_or_else(|| (ControlErrorKind::UnknownSession, format!("no session {id}")))
}

/// A refused control request: its kind and message.
type Refusal = (ControlErrorKind, String);

/// How long the control thread waits for a worker to apply a change (a blocked worker wakes
/// within 10 ms).
const APPLY_TIMEOUT: Duration = Duration::from_secs(2);

/// Hands a validated change to the session's worker and waits until it is applied, so `Done`
/// means the next goal update is solved with it.
fn apply(
    id: u64,
    s: &SessionHandle,
    command: impl FnOnce(mpsc::SyncSender<()>) -> Command,
) -> Result<(), Refusal> {
    let (applied, done) = mpsc::sync_channel(1);
    let closed = || {
        (
            ControlErrorKind::UnknownSession,
            format!("session {id} has closed"),
        )
    };
    s.commands.send(command(applied)).map_err(|_| closed())?;
    match done.recv_timeout(APPLY_TIMEOUT) {
        Ok(()) => Ok(()),
        Err(mpsc::RecvTimeoutError::Disconnected) => Err(closed()),
        Err(mpsc::RecvTimeoutError::Timeout) => Err((
            ControlErrorKind::Internal,
            format!(
                "session {id} did not apply the change within {APPLY_TIMEOUT:?}; \
                 it stays queued and is applied when the worker resumes"
            ),
        )),
    }
}

fn check_q(robot: &Robot, q: &[f64]) -> Result<(), String> {
    let m = &robot.model;
    m.check_configuration(q).map_err(|e| m.describe(&e))
}

/// The online CPUs (Linux: `/sys/devices/system/cpu/online`, e.g. `0-3,6`); `None` where
/// unknown. A worker may be pinned to any of them, also outside the daemon's own affinity.
pub fn online_cpus() -> Option<Vec<usize>> {
    parse_cpu_list(&std::fs::read_to_string("/sys/devices/system/cpu/online").ok()?)
}

/// A Linux CPU list (`0-3,6`, as in `/sys/devices/system/cpu/online` and
/// `Cpus_allowed_list`); `None` if it does not parse.
pub fn parse_cpu_list(list: &str) -> Option<Vec<usize>> {
    let mut cpus = Vec::new();
    for part in list.trim().split(',') {
        match part.split_once('-') {
            Some((a, b)) => cpus.extend(a.parse::<usize>().ok()?..=b.parse::<usize>().ok()?),
            None => cpus.push(part.parse().ok()?),
        }
    }
    Some(cpus)
}

/// Pins the calling thread to `cpu` (Linux); logs and carries on if it cannot.
fn pin_to_cpu(cpu: usize) {
    #[cfg(target_os = "linux")]
    {
        // A CPU mask with one bit, passed to sched_setaffinity(2) for this thread (pid 0).
        const WORDS: usize = 16;
        if cpu >= WORDS * 64 {
            warn!(cpu, "CPU index too large to pin to");
            return;
        }
        let mut mask = [0u64; WORDS];
        mask[cpu / 64] |= 1 << (cpu % 64);
        unsafe extern "C" {
            fn sched_setaffinity(pid: i32, size: usize, mask: *const u64) -> i32;
        }
        // SAFETY: `mask` is a valid cpu_set_t-sized buffer that outlives the call.
        let rc = unsafe { sched_setaffinity(0, std::mem::size_of_val(&mask), mask.as_ptr()) };
        if rc != 0 {
            warn!(cpu, "could not pin the session worker");
        }
    }
    #[cfg(not(target_os = "linux"))]
    warn!(cpu, "CPU pinning is only supported on Linux");
}
