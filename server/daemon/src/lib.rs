//! The daemon: RangedIK served over iceoryx2.
//!
//! - `{prefix}/control`: request-response of bincode bytes ([`ControlRequest`] →
//!   [`ControlResponse`]), served by the main thread: list robots, open/configure/reset/close
//!   sessions. Requests are validated here; a bad one changes nothing.
//! - `{prefix}/session/{id}`: each session's zero-copy request-response (`GoalUpdate` →
//!   `Answer`), served by one thread of the worker pool ([`pool`]), which owns the session's
//!   state ([`session`]); `{prefix}/session/{id}/answer` is the event it notifies after each
//!   answer, `{prefix}/session/{id}/telemetry` publishes its telemetry, and
//!   `{prefix}/worker/{k}/wake` is the event clients notify to wake worker `k`.

pub mod config;
pub mod cpu;
pub mod fuzzing;
pub mod histogram;
pub mod pool;
pub mod recording;
pub mod replay;
pub mod scene;
pub mod session;
pub mod wire;

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Sender};
use std::sync::{Arc, Weak};
use std::time::{Duration, Instant};

use iceoryx2::identifiers::{UniqueClientId, UniqueNodeId};
use iceoryx2::port::listener::ListenerWaitError;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::server::ServerCreateError;
use iceoryx2::service::port_factory::PortFactory;
use rangedik_client::protocol::{
    decode, encode, Change, ControlErrorKind, ControlRequest, ControlResponse, RobotInfo,
    SessionInfo, SolverChoice, WorldChange, MAX_CONTROL_BYTES, PROTOCOL_VERSION,
};
use tracing::{info, warn};

use self::config::ServerConfig;
use self::pool::{Assignment, Pool, PoolSpec, SessionService};
use self::session::{Command, SessionSpec};
use rangedik_core::model::ConfigurationError;
use rangedik_core::robot::Robot;
use rangedik_core::settings::{SolverMethod, SolverSettings, TaskSettings};
use rangedik_core::world::World;

/// Why the daemon could not run.
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// iceoryx2 refused a node, service or port at start-up.
    #[error("iceoryx2: {what}: {message}")]
    Ipc {
        /// What was being created.
        what: &'static str,
        /// iceoryx2's message.
        message: String,
    },
    /// `record` is set and its directory cannot be written.
    #[error(transparent)]
    Record(#[from] recording::RecordError),
    /// Another daemon serves this prefix.
    #[error("another rangedik daemon is already serving the prefix {0:?}")]
    AlreadyServing(String),
    /// `lock_memory` is set and `mlockall` failed.
    #[error("lock_memory: mlockall failed: {0} (allow it: LimitMEMLOCK=infinity in the unit, or ulimit -l)")]
    LockMemory(std::io::Error),
    /// The worker pool could not start.
    #[error("worker pool: {0}")]
    Pool(#[from] session::SessionError),
}

/// The control service's server port.
type ControlServer = iceoryx2::port::server::Server<ipc::Service, [u8], (), [u8], ()>;
/// The control service.
type ControlService = iceoryx2::service::port_factory::request_response::PortFactory<
    ipc::Service,
    [u8],
    (),
    [u8],
    (),
>;

/// The control thread's iceoryx2 node and ports: the control service's one server slot, and the
/// event clients signal after each request.
struct ControlPorts {
    node: Node<ipc::Service>,
    service: ControlService,
    server: ControlServer,
    wake: iceoryx2::port::listener::Listener<ipc::Service>,
}

impl ControlPorts {
    /// Claims `{prefix}/control`. A daemon killed with SIGKILL left its ports behind: they are
    /// removed first. The service has room for one server, so a second daemon cannot join in.
    fn claim(prefix: &str) -> Result<Self, DaemonError> {
        let node = NodeBuilder::new()
            .config(rangedik_client::load_ipc_config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| ipc("node", e))?;
        let name = format!("{prefix}/control");
        let name: ServiceName = name
            .as_str()
            .try_into()
            .map_err(|e| ipc("service name", format!("{name}: {e:?}")))?;
        let cleanup = |timeout| cleanup_dead_nodes(&node, Some(timeout));
        cleanup(Duration::from_millis(500));
        let control = node
            .service_builder(&name)
            .request_response::<[u8], [u8]>()
            .max_clients(32)
            .max_servers(1)
            .max_nodes(64)
            .open_or_create()
            .map_err(|e| ipc("control service", e))?;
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
        let already = || DaemonError::AlreadyServing(prefix.to_owned());
        let server = server.map_err(|e| match e {
            ServerCreateError::ExceedsMaxSupportedServers => already(),
            e => ipc("control server", e),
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
            .map_err(|e| ipc("control event service", e))?
            .listener_builder()
            .create()
            .map_err(|e| ipc("control listener", e))?;
        Ok(Self {
            node,
            service: control,
            server,
            wake,
        })
    }

    /// Removes the resources of dead processes (waiting up to `timeout` for another process's
    /// cleanup, or not at all); how many it cleaned up.
    fn cleanup_dead_nodes(&self, timeout: Option<Duration>) -> usize {
        cleanup_dead_nodes(&self.node, timeout)
    }

    /// Sleeps until a client signals a request. The timeout bounds how late shutdown, the
    /// periodic cleanup and a client that does not signal are seen.
    fn wait_for_request(&self) {
        match self.wake.timed_wait(|_| {}, CONTROL_WAKE_PERIOD) {
            // SIGINT/SIGTERM interrupt the wait: the loop then sees the shutdown flag.
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
            Err(e) => {
                warn!(error = %e, "control wait failed");
                std::thread::sleep(CONTROL_WAKE_PERIOD);
            }
        }
    }
}

fn cleanup_dead_nodes(node: &Node<ipc::Service>, timeout: Option<Duration>) -> usize {
    let cleaned = match timeout {
        Some(t) => node.blocking_cleanup_dead_nodes(t),
        None => node.try_cleanup_dead_nodes(),
    };
    if cleaned.cleanups > 0 {
        info!(
            cleanups = cleaned.cleanups,
            "removed the resources of dead processes"
        );
    }
    cleaned.cleanups as usize
}

/// The nodes on `service`'s node list that iceoryx2 does not know to be dead (in a state other
/// than dead; a node whose state cannot be read, for permissions or half made, counts as alive);
/// `None` if the list cannot be read.
fn live_nodes<F: PortFactory>(service: &F) -> Option<Vec<UniqueNodeId>> {
    use iceoryx2::node::{NodeState, NodeView};
    let mut alive = Vec::with_capacity(2 * pool::SESSION_CLIENTS);
    let listed = service.nodes(|state| {
        match state {
            NodeState::Alive(node) => alive.push(*node.id()),
            NodeState::Dead(_) => {}
            NodeState::Inaccessible(id) | NodeState::Undefined(id) => alive.push(id),
        }
        CallbackProgression::Continue
    });
    listed.ok().map(|()| alive)
}

/// The clients on `service` whose node is alive ([`live_nodes`]); all of them, if the node list
/// cannot be read.
fn live_clients(service: &SessionService) -> usize {
    let Some(alive) = live_nodes(service) else {
        return service.dynamic_config().number_of_clients();
    };
    let mut clients = 0;
    service.dynamic_config().list_clients(|client| {
        clients += usize::from(alive.contains(&client.node_id));
        CallbackProgression::Continue
    });
    clients
}

/// The node of the control client `origin`, if it is still on the control service.
fn client_node(service: &ControlService, origin: UniqueClientId) -> Option<UniqueNodeId> {
    let mut node = None;
    service.dynamic_config().list_clients(|client| {
        if client.client_id == origin {
            node = Some(client.node_id);
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    node
}

fn ipc(what: &'static str, e: impl std::fmt::Display) -> DaemonError {
    DaemonError::Ipc {
        what,
        message: e.to_string(),
    }
}

/// The longest the control thread sleeps when no client signals a request.
pub const CONTROL_WAKE_PERIOD: Duration = Duration::from_millis(100);

/// How often the control thread looks for dead processes' nodes (a SIGKILLed client's ports stay
/// connected until then): every second after a control request or a dead node found, doubling
/// while it finds none up to [`CLEANUP_PERIOD_MAX`]. A look costs ~13 ms of CPU in release with
/// a dozen nodes on a 2-core VM: once a second it was 1.3 % of a core of an idle daemon.
pub const CLEANUP_PERIOD_MIN: Duration = Duration::from_secs(1);

/// The longest between two looks for dead nodes.
pub const CLEANUP_PERIOD_MAX: Duration = Duration::from_secs(8);

/// How often a quiet session's clients' nodes are looked at again when nothing else calls for
/// it (a dead node cleaned up by another process; see `close_sessions_of_dead_clients`).
pub const RELOOK_AFTER: Duration = Duration::from_secs(30);

struct SessionHandle {
    robot: usize,
    commands: Sender<Command>,
    /// The pool worker serving it.
    worker: usize,
    /// Set once the session has ended and its ports are dropped (on this thread, when the worker
    /// sends them back).
    finished: Arc<AtomicBool>,
    /// The worker's count of the session's quiet spells ([`Assignment::quiet`]).
    quiet: Arc<AtomicU64>,
    /// The quiet spell in which the control thread last looked at the clients' nodes, and when.
    looked_at: (u64, Instant),
    /// The session's request-response service, owned by its worker (and its ports once they
    /// are retired), so that it goes with them.
    service: Weak<SessionService>,
    /// The node of the process that opened it.
    opener: Option<UniqueNodeId>,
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
    /// Started by [`Daemon::run`].
    pool: Option<Pool>,
    /// The collision world every session uses (from the config, then live updates).
    world: Arc<World>,
    /// Started by [`Daemon::run`] when the config records.
    recorder: Option<recording::Recorder>,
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
            shutdown,
            sessions: HashMap::new(),
            // Session ids differ across restarts, so a client of a previous run is told its
            // session is unknown rather than talking to someone else's.
            next_session: (std::process::id() as u64) << 20,
            pool: None,
            world: Arc::new(config.world.clone()),
            recorder: None,
            config,
        }
    }

    /// Serves until shutdown; then closes every session and removes the services.
    pub fn run(mut self) -> Result<(), DaemonError> {
        if self.config.lock_memory {
            cpu::lock_memory().map_err(DaemonError::LockMemory)?;
            info!("memory locked (mlockall)");
        }
        let control = ControlPorts::claim(&self.config.service_prefix)?;
        if let Some(dir) = &self.config.record {
            self.recorder = Some(recording::Recorder::start(dir)?);
        }
        let pool = Pool::start(
            &PoolSpec {
                prefix: self.config.service_prefix.clone(),
                workers: self.config.workers,
                wait: self.config.wait,
                spin_us: self.config.spin_us,
                cpus: self.config.cpus.clone(),
                max_sessions: self.config.max_sessions,
            },
            &self.shutdown,
        )?;
        self.pool = Some(pool);
        info!(prefix = %self.config.service_prefix, robots = self.config.robots.len(), workers = self.config.workers, "rangedik daemon serving");
        let (mut last_cleanup, mut cleanup_every) = (Instant::now(), CLEANUP_PERIOD_MIN);
        while !self.shutdown.load(Ordering::Relaxed) {
            self.reap_finished();
            let served = self.serve_pending(&control);
            if served {
                // Clients come and go: look for dead ones often.
                cleanup_every = CLEANUP_PERIOD_MIN;
            }
            if last_cleanup.elapsed() > cleanup_every {
                last_cleanup = Instant::now();
                let cleaned = control.cleanup_dead_nodes(None);
                self.close_sessions_of_dead_clients(&control, cleaned > 0);
                cleanup_every = if cleaned > 0 {
                    CLEANUP_PERIOD_MIN
                } else {
                    (cleanup_every * 2).min(CLEANUP_PERIOD_MAX)
                };
            }
            if !served {
                control.wait_for_request();
            }
        }
        info!("shutting down");
        for (_, s) in self.sessions.drain() {
            let _ = s.commands.send(Command::Close);
        }
        // The workers see the flag, close their sessions and stop.
        self.shutdown.store(true, Ordering::Relaxed);
        if let Some(pool) = self.pool.take() {
            pool.join();
        }
        // After the workers: their sessions' last events are queued.
        if let Some(recorder) = self.recorder.take() {
            recorder.stop();
        }
        Ok(())
    }

    /// Answers every control request waiting; whether there was any.
    fn serve_pending(&mut self, control: &ControlPorts) -> bool {
        let mut served = false;
        loop {
            match control.server.receive() {
                Ok(Some(active)) => {
                    served = true;
                    let requester = client_node(&control.service, active.origin());
                    let bytes = encode(&self.handle_bytes_from(active.payload(), requester));
                    match active.loan_slice_uninit(bytes.len()) {
                        Ok(out) => {
                            if let Err(e) = out.write_from_slice(&bytes).send() {
                                warn!(error = %e, "control answer not delivered");
                            }
                        }
                        Err(e) => warn!(error = %e, "cannot loan a control answer"),
                    }
                }
                Ok(None) => return served,
                Err(e) => {
                    warn!(error = %e, "control receive failed");
                    return served;
                }
            }
        }
    }

    fn reap_finished(&mut self) {
        if let Some(pool) = &self.pool {
            pool.drop_retired();
        }
        self.sessions
            .retain(|_, s| !s.finished.load(Ordering::Acquire));
    }

    /// Closes each quiet session whose clients are all on dead nodes. A dead client's ports stay
    /// on the session's service until iceoryx2's cleanup of its node removes them, and a port
    /// that cleanup fails on stays for good (iceoryx2 takes the node off the service, not the
    /// port): the session's worker, which counts ports, would keep it open. A look reads each
    /// client node's state (0.2 ms a node, as its details file holds a whole config) on the
    /// service the worker shares (no open, which took 1.1 ms more), too much for a worker's
    /// loop: the control thread looks, at its dead-node
    /// cleanup (every 1–8 s), at each session in a new quiet spell ([`pool::QUIET_AFTER`]
    /// without a request), at every quiet one after a dead node was `cleaned`, and at the others
    /// every [`RELOOK_AFTER`]. A quiet session with no client port at all is closed once the
    /// process that opened it is gone (it died between the open and its first port); else it
    /// would wait out twice `session::ORPHAN_AFTER`.
    fn close_sessions_of_dead_clients(&mut self, control: &ControlPorts, cleaned: bool) {
        let Some(pool) = &self.pool else {
            return;
        };
        // The control service's nodes, read at most once per pass.
        let mut alive: Option<Option<Vec<UniqueNodeId>>> = None;
        for (id, s) in &mut self.sessions {
            let spell = s.quiet.load(Ordering::Relaxed);
            let due = spell != s.looked_at.0 || cleaned || s.looked_at.1.elapsed() >= RELOOK_AFTER;
            if spell == 0 || !due || s.finished.load(Ordering::Acquire) {
                continue;
            }
            s.looked_at = (spell, Instant::now());
            let Some(service) = s.service.upgrade() else {
                continue;
            };
            let clients = service.dynamic_config().number_of_clients();
            let abandoned = if clients > 0 {
                live_clients(&service) == 0
            } else {
                s.opener.is_some_and(|opener| {
                    alive
                        .get_or_insert_with(|| live_nodes(&control.service))
                        .as_ref()
                        .is_some_and(|alive| !alive.contains(&opener))
                })
            };
            if abandoned {
                info!(
                    session = id,
                    clients,
                    "every client of the session, or its opener, is on a dead node: closing it"
                );
                let _ = s.commands.send(Command::Close);
                pool.wake(s.worker);
            }
        }
    }

    /// Decodes and handles one control request from an unknown client.
    pub fn handle_bytes(&mut self, bytes: &[u8]) -> ControlResponse {
        self.handle_bytes_from(bytes, None)
    }

    /// Decodes and handles one control request from the client on node `requester`.
    fn handle_bytes_from(
        &mut self,
        bytes: &[u8],
        requester: Option<UniqueNodeId>,
    ) -> ControlResponse {
        if bytes.len() > MAX_CONTROL_BYTES {
            return error(
                ControlErrorKind::Malformed,
                format!("{} bytes is over the limit", bytes.len()),
            );
        }
        match decode::<ControlRequest>(bytes) {
            Ok(request) => self.handle(request, requester),
            Err(e) => error(ControlErrorKind::Malformed, e.to_string()),
        }
    }

    fn handle(
        &mut self,
        request: ControlRequest,
        requester: Option<UniqueNodeId>,
    ) -> ControlResponse {
        match request {
            ControlRequest::ListRobots => {
                ControlResponse::Robots(self.config.robots.iter().map(robot_info).collect())
            }
            ControlRequest::OpenSession {
                protocol_version,
                robot,
                q0,
            } => self.open(protocol_version, &robot, q0, requester),
            ControlRequest::Configure { session, changes } => self.configure(session, &changes),
            ControlRequest::Reset {
                session,
                q0,
                too_close,
            } => {
                let s = match live_session(&mut self.sessions, session) {
                    Ok(s) => s,
                    Err((kind, message)) => return error(kind, message),
                };
                let robot = &self.config.robots[s.robot];
                if let Err(e) = robot.model.check_configuration(&q0) {
                    return bad_q0(robot, e);
                }
                if let Some(refusal) = too_close_q0(robot, &q0, &self.world, too_close) {
                    return refusal;
                }
                let pool = self.pool.as_ref();
                let reset = |applied| Command::Reset {
                    q0,
                    too_close,
                    applied,
                };
                match apply(session, s, pool, reset) {
                    Ok(()) => ControlResponse::Done,
                    Err((kind, message)) => error(kind, message),
                }
            }
            ControlRequest::UpdateWorld { changes } => self.update_world(&changes),
            ControlRequest::Close { session } => match self.sessions.remove(&session) {
                Some(s) => {
                    let _ = s.commands.send(Command::Close);
                    if let Some(pool) = &self.pool {
                        pool.wake(s.worker);
                    }
                    // Done once the session's services are gone.
                    let start = Instant::now();
                    while !s.finished.load(Ordering::Acquire) && start.elapsed() < APPLY_TIMEOUT {
                        match &self.pool {
                            Some(pool) if pool.drop_retired() > 0 => {}
                            _ => std::thread::sleep(Duration::from_micros(200)),
                        }
                    }
                    if s.finished.load(Ordering::Acquire) {
                        ControlResponse::Done
                    } else {
                        error(
                            ControlErrorKind::Internal,
                            format!(
                                "session {session} is closing, but its worker had not finished \
                                 it within {APPLY_TIMEOUT:?}"
                            ),
                        )
                    }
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
        opener: Option<UniqueNodeId>,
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
        if let Err(e) = r.model.check_configuration(&q0) {
            return bad_q0(&r, e);
        }
        let Some(pool) = &self.pool else {
            return error(ControlErrorKind::Internal, "the worker pool is not running");
        };
        let id = self.next_session;
        self.next_session += 1;
        let service = format!("{}/session/{id}", self.config.service_prefix);
        let telemetry_service = format!("{service}/telemetry");
        let answer_service = format!("{service}/answer");
        let spec = SessionSpec {
            id,
            service: service.clone(),
            telemetry_service: telemetry_service.clone(),
            answer_service: answer_service.clone(),
            robot: r.clone(),
            q0,
            budget_us: self.config.budget_us,
            echo: self.config.echo,
            world: (*self.world).clone(),
        };
        // Its ports are made here, not on the worker, which goes on answering its sessions.
        let parts = match pool.make_parts(&spec) {
            Ok(parts) => parts,
            Err(e) => return error(ControlErrorKind::Internal, e.to_string()),
        };
        let session_service = parts.service();
        let (commands, receiver) = mpsc::channel();
        let (finished, quiet) = (Arc::new(AtomicBool::new(false)), Arc::default());
        let worker = pool.least_loaded();
        let recording = self.recorder.as_ref().map(|recorder| {
            recorder.session(recording::Opening::new(
                id,
                &r,
                &spec.q0,
                spec.echo,
                spec.budget_us,
                &spec.world,
            ))
        });
        let assignment = Assignment {
            parts,
            commands: receiver,
            finished: finished.clone(),
            quiet: Arc::clone(&quiet),
            recording,
        };
        if let Err(e) = pool.assign(worker, assignment) {
            return error(ControlErrorKind::Internal, e.to_string());
        }
        info!(session = id, robot = %r.name, %service, "session open");
        let wake_service = pool.wake_service(worker).to_owned();
        self.sessions.insert(
            id,
            SessionHandle {
                robot: index,
                commands,
                worker,
                finished,
                quiet,
                looked_at: (0, Instant::now()),
                service: session_service,
                opener,
                tasks: r.tasks,
                solver: r.solver,
                budget_us: self.config.budget_us,
            },
        );
        ControlResponse::SessionOpened(Box::new(SessionInfo {
            session: id,
            service,
            telemetry_service,
            robot: robot_info(&r),
            budget_us: self.config.budget_us,
            wait: self.config.wait,
            wake_service,
            answer_service,
        }))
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
                Change::VelocityScale(v) => tasks.velocity_scale = v,
                Change::MaxDt(t) => tasks.max_dt = t,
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
        let applied = apply(session, s, self.pool.as_ref(), command);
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

impl Daemon {
    /// Applies world changes to a copy of the world; if all are valid, hands the new world to
    /// every session's worker and waits until each has applied it between two ticks.
    fn update_world(&mut self, changes: &[WorldChange]) -> ControlResponse {
        let mut world = (*self.world).clone();
        for (i, change) in changes.iter().enumerate() {
            if let Err(why) = wire::apply_world_change(&mut world, change) {
                return error(
                    ControlErrorKind::InvalidValue,
                    format!("world change {i}: {why}; nothing changed"),
                );
            }
        }
        for robot in &self.config.robots {
            if let Err(e) = robot.check_world(&world) {
                return error(
                    ControlErrorKind::InvalidValue,
                    format!("robot {}: {e}; nothing changed", robot.name),
                );
            }
        }
        let world = Arc::new(world);
        self.world = Arc::clone(&world);
        self.reap_finished();
        let mut pending = Vec::with_capacity(self.sessions.len());
        for (&id, s) in &self.sessions {
            let (applied, done) = mpsc::sync_channel(1);
            let command = Command::World {
                world: Arc::clone(&world),
                applied,
            };
            if s.commands.send(command).is_ok() {
                if let Some(pool) = &self.pool {
                    pool.wake(s.worker);
                }
                pending.push((id, done));
            }
        }
        let start = Instant::now();
        let mut late = Vec::new();
        for (id, done) in pending {
            let left = APPLY_TIMEOUT.saturating_sub(start.elapsed());
            if let Err(mpsc::RecvTimeoutError::Timeout) = done.recv_timeout(left) {
                late.push(id);
            }
        }
        if late.is_empty() {
            ControlResponse::Done
        } else {
            error(
                ControlErrorKind::Internal,
                format!(
                    "sessions {late:?} did not apply the world within {APPLY_TIMEOUT:?}; it stays \
                     queued and is applied when their workers resume (the others have it)"
                ),
            )
        }
    }
}

/// The open session `id`; a session that has ended without a close (its clients gone, or all on
/// dead nodes) is removed and reported unknown.
fn live_session(
    sessions: &mut HashMap<u64, SessionHandle>,
    id: u64,
) -> Result<&mut SessionHandle, Refusal> {
    if sessions
        .get(&id)
        .is_some_and(|s| s.finished.load(Ordering::Acquire))
    {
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

/// How long the control thread waits for a worker to apply a change (it wakes the worker).
const APPLY_TIMEOUT: Duration = Duration::from_secs(2);

/// Hands a validated change to the session's worker and waits until it is applied, so `Done`
/// means the next goal update is solved with it.
fn apply(
    id: u64,
    s: &SessionHandle,
    pool: Option<&Pool>,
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
    if let Some(pool) = pool {
        pool.wake(s.worker);
    }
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

/// A refusal of a start configuration closer than a distance limit (unless `allowed`).
fn too_close_q0(
    robot: &Robot,
    q0: &[f64],
    world: &World,
    allowed: bool,
) -> Option<ControlResponse> {
    let m = robot.clearance_at(q0, world);
    (!allowed && !m.holds).then(|| {
        error(
            ControlErrorKind::InvalidValue,
            format!(
                "q0: too close: smallest self-collision distance {:.4} m (min_distance {}), to \
                 an obstacle {:.4} m (min_distance {}); a reset with too_close takes it, and the \
                 answers from there move the pair apart",
                m.own, robot.self_collision.min_distance, m.world, world.min_distance
            ),
        )
    })
}

/// A refusal of the start configuration `q0` for `robot`, naming the joint.
fn bad_q0(robot: &Robot, e: ConfigurationError) -> ControlResponse {
    let why = robot.model.describe(&e);
    error(ControlErrorKind::InvalidValue, format!("q0: {why}"))
}
