//! The daemon: RangedIK served over iceoryx2.
//!
//! - `{prefix}/control`: request-response of bincode bytes (`ControlRequest` →
//!   `ControlResponse`), served by the main thread (`control`, its ports in `control::ports`):
//!   list robots, open/configure/reset/close sessions, update the world. Requests are validated
//!   there; a bad one changes nothing.
//! - `{prefix}/session/{id}`: each session's zero-copy request-response (`GoalUpdate` →
//!   `Answer`), served by one thread of the worker pool ([`pool`]), which owns the session's
//!   state ([`session`]); `{prefix}/session/{id}/answer` is the event it notifies after each
//!   answer, `{prefix}/session/{id}/telemetry` publishes its telemetry, and
//!   `{prefix}/worker/{k}/wake` is the event clients notify to wake worker `k`.

pub mod config;
mod control;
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
use std::sync::mpsc::Sender;
use std::sync::{Arc, Weak};
use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniqueNodeId;
use iceoryx2::service::port_factory::PortFactory;
use tracing::info;

use self::config::ServerConfig;
use self::control::ports::{live_clients, live_nodes, ControlPorts};
use self::pool::{Pool, PoolSpec, SessionService};
use self::session::Command;
use rangedik_core::settings::{SolverSettings, TaskSettings};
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
}
