//! The worker pool: a fixed set of threads (config `workers`), each serving many sessions.
//!
//! The control thread assigns each new session to the least-loaded worker ([`Pool::assign`]);
//! from then on the session's solver state and iceoryx2 ports belong to that worker alone, so
//! the tick path takes no lock. A worker loops over its sessions in passes: each pass answers at
//! most [`REQUESTS_PER_PASS`] requests of each session, so a session that floods its service
//! cannot starve the others on the same worker. Between passes it busy-polls (spin, and hybrid
//! through the clients' expected gap) or blocks on its one wake-up event, which every client of
//! every session on the worker notifies after each send, and the control thread after each new
//! session or command. (One event per worker rather than a WaitSet over one event per session:
//! the set of sessions changes at run time and a single listener needs no rebuilding, and
//! iceoryx2 0.10's `WaitSet::wait_and_process_once_with_timeout` allocates on every wait.)
//!
//! After each answer the worker notifies the session's answer event, on which a client that
//! blocks while waiting (the SDK's hybrid and block waiting) sleeps.
//!
//! A session's ports are made by the control thread ([`Pool::make_parts`]) and handed to the
//! worker whole; a finished session's ports go back to the control thread to be dropped
//! ([`Pool::drop_retired`]). Making them is slow (six iceoryx2 calls of 0.3–1.5 ms each on a
//! 2-core VM, up to 14 ms each while clients start and die around it) and dropping them takes
//! ~0.4 ms a service, so a session coming or going costs its worker nothing. That is why the
//! ports are of iceoryx2's `ipc_threadsafe` flavour (the `ipc` ports cannot move between
//! threads): each call locks a mutex inside the port, which only its worker ever takes once the
//! session is handed over, so it is never contended. Clients use `ipc` ports on the same services.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, Sender, SyncSender};
use std::sync::{Arc, Weak};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;
use iceoryx2::service::ipc_threadsafe;
use rangedik_client::protocol::{self as wire, WaitStrategy};
use tracing::{debug, info, warn};

use crate::cpu;
use crate::recording::{Configured, Event, RecordedWorld, ResetTo, SessionRecording};
use crate::session::{
    ipc, Command, Flow, Pacing, Presence, SessionError, SessionSpec, SessionWorker,
};

/// The most requests of one session a worker answers before it turns to the next session.
pub const REQUESTS_PER_PASS: usize = 2;

/// Idle polls between two housekeepings (shutdown flag, new sessions, commands, client checks,
/// hybrid window): done after every pass that answered something and every block, else every
/// this many polls, so a busy-polling worker spends its loop on `receive`.
pub const POLLS_PER_CHECK: u32 = 64;

/// The longest a blocked worker sleeps before it looks at its sessions again (commands and new
/// sessions also wake it at once).
///
/// Every client of a hybrid or block daemon notifies the worker after each send, so this is
/// only the pace of an idle worker's housekeeping (commands and new sessions wake it too):
/// at 10 ms, an idle debug daemon with 8 open sessions took 4–7 % of a core on a 2-core VM.
pub const BLOCK_TIMEOUT: Duration = Duration::from_millis(50);

/// How often a session's telemetry is published while it answers.
const TELEMETRY_PERIOD: Duration = Duration::from_millis(100);

/// What a worker is: its index, its wake-up event and how it waits.
#[derive(Clone, Debug)]
pub struct WorkerSpec {
    /// Index in the pool (thread name `worker-{index}`).
    pub index: usize,
    /// The event service clients and the control thread notify to wake the worker.
    pub wake_service: String,
    /// How the worker waits between requests.
    pub wait: WaitStrategy,
    /// Hybrid: the least busy-polling after the last answer (µs).
    pub spin_us: f64,
    /// The most sessions it may serve (sizes its wake-up event).
    pub max_sessions: usize,
}

/// A session handed to a worker.
pub struct Assignment {
    /// Its solver state and ports, made by the control thread.
    pub parts: SessionParts,
    /// Validated changes from the control thread, applied between two ticks.
    pub commands: Receiver<Command>,
    /// Set once the session has ended and its ports are gone.
    pub finished: Arc<AtomicBool>,
    /// While the session has had no request for [`QUIET_AFTER`], the number of that quiet spell
    /// (1, 2, …), else 0: set by the worker, read by the control thread, which looks at a quiet
    /// session's clients' nodes.
    pub quiet: Arc<AtomicU64>,
    /// The session's recording, when the daemon records.
    pub recording: Option<SessionRecording>,
}

/// A session's solver state and ports: made on the control thread, moved to a worker.
pub struct SessionParts {
    id: u64,
    worker: SessionWorker,
    service: Arc<SessionService>,
    server: SessionServer,
    answered: AnswerNotifier,
    telemetry: TelemetryPublisher,
}

impl SessionParts {
    /// Makes the session's solver state, services and ports on `node` (~5 ms on a small VM).
    pub fn make(
        node: &Node<ipc_threadsafe::Service>,
        spec: &SessionSpec,
    ) -> Result<Self, SessionError> {
        let name = |name: &str, what| -> Result<ServiceName, SessionError> {
            name.try_into()
                .map_err(|e| ipc(what, format!("{name}: {e:?}")))
        };
        let worker = SessionWorker::new(spec)?;
        let service = node
            .service_builder(&name(&spec.service, "service name")?)
            .request_response::<wire::GoalUpdate, wire::Answer>()
            .max_clients(SESSION_CLIENTS)
            .max_servers(1)
            .max_active_requests_per_client(4)
            .max_nodes(2 * SESSION_CLIENTS)
            .open_or_create()
            .map_err(|e| ipc("session service", e))?;
        let server = service
            .server_builder()
            .create()
            .map_err(|e| ipc("server", e))?;
        let answered = node
            .service_builder(&name(&spec.answer_service, "answer service name")?)
            .event()
            .max_notifiers(1)
            .max_listeners(SESSION_CLIENTS)
            .max_nodes(2 * SESSION_CLIENTS)
            .open_or_create()
            .map_err(|e| ipc("answer event", e))?
            .notifier_builder()
            .create()
            .map_err(|e| ipc("answer notifier", e))?;
        let telemetry = node
            .service_builder(&name(&spec.telemetry_service, "telemetry name")?)
            .publish_subscribe::<wire::Telemetry>()
            .history_size(1)
            .max_subscribers(SESSION_CLIENTS)
            .open_or_create()
            .map_err(|e| ipc("telemetry service", e))?
            .publisher_builder()
            .create()
            .map_err(|e| ipc("publisher", e))?;
        Ok(Self {
            id: spec.id,
            worker,
            service: Arc::new(service),
            server,
            answered,
            telemetry,
        })
    }

    /// A handle on the session's service for the control thread, which counts its live clients
    /// there without opening it again (an open takes ~1.1 ms). The worker owns the service: it
    /// goes with the session's ports.
    pub fn service(&self) -> Weak<SessionService> {
        Arc::downgrade(&self.service)
    }
}

/// A finished session's ports, sent back to the control thread to be dropped.
pub struct Retired {
    parts: (
        SessionServer,
        AnswerNotifier,
        TelemetryPublisher,
        Arc<SessionService>,
    ),
    finished: Arc<AtomicBool>,
}

impl Retired {
    /// Drops the ports, then marks the session finished.
    fn drop_now(self) {
        drop(self.parts);
        self.finished.store(true, Ordering::Release);
    }
}

/// A worker thread as the control thread sees it.
struct WorkerHandle {
    inbox: Sender<Assignment>,
    /// Sessions assigned and not yet finished.
    load: Arc<AtomicUsize>,
    wake: Notifier<ipc::Service>,
    wake_service: String,
    thread: JoinHandle<()>,
}

/// The pool, owned by the control thread.
pub struct Pool {
    workers: Vec<WorkerHandle>,
    /// Keeps the control thread's wake-up notifiers' services open.
    _node: Node<ipc::Service>,
    /// Makes the sessions' ports ([`SessionParts::make`]).
    ports: Node<ipc_threadsafe::Service>,
    /// Finished sessions' ports, from the workers.
    retired: Receiver<Retired>,
}

/// The pool's settings.
#[derive(Clone, Debug)]
pub struct PoolSpec {
    /// Service prefix (`{prefix}/worker/{k}/wake`).
    pub prefix: String,
    /// Number of workers (at least 1).
    pub workers: usize,
    /// How workers wait.
    pub wait: WaitStrategy,
    /// Hybrid spin window (µs).
    pub spin_us: f64,
    /// CPUs to pin the workers to, round-robin (empty: no pinning).
    pub cpus: Vec<usize>,
    /// The most sessions of the daemon.
    pub max_sessions: usize,
}

impl Pool {
    /// Starts the workers; each has made its wake-up event when this returns.
    pub fn start(spec: &PoolSpec, shutdown: &Arc<AtomicBool>) -> Result<Self, SessionError> {
        let node = NodeBuilder::new()
            .config(rangedik_client::load_ipc_config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| ipc("pool node", e))?;
        let ports = NodeBuilder::new()
            .config(rangedik_client::load_ipc_config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc_threadsafe::Service>()
            .map_err(|e| ipc("session ports node", e))?;
        let (retire, retired) = mpsc::channel();
        let mut workers = Vec::with_capacity(spec.workers);
        for index in 0..spec.workers.max(1) {
            let worker = WorkerSpec {
                index,
                wake_service: format!("{}/worker/{index}/wake", spec.prefix),
                wait: spec.wait,
                spin_us: spec.spin_us,
                max_sessions: spec.max_sessions,
            };
            let cpu = (!spec.cpus.is_empty()).then(|| spec.cpus[index % spec.cpus.len()]);
            let (inbox, assignments) = mpsc::channel();
            let load = Arc::new(AtomicUsize::new(0));
            let (ready, started) = mpsc::sync_channel(1);
            let (stop, worker_load, wake_service, retire) = (
                shutdown.clone(),
                load.clone(),
                worker.wake_service.clone(),
                retire.clone(),
            );
            let thread = std::thread::Builder::new()
                .name(format!("worker-{index}"))
                .spawn(move || {
                    if let Some(cpu) = cpu {
                        if let Err(e) = cpu::pin_current_thread(&[cpu]) {
                            warn!(cpu, error = %e, "could not pin the worker");
                        }
                    }
                    serve(&worker, &stop, &assignments, &worker_load, &retire, ready);
                })
                .map_err(|e| ipc("worker thread", e))?;
            started
                .recv_timeout(Duration::from_secs(5))
                .map_err(|_| ipc("worker", "did not start within 5 s"))??;
            let wake = wake_notifier(&node, &wake_service)?;
            workers.push(WorkerHandle {
                inbox,
                load,
                wake,
                wake_service,
                thread,
            });
        }
        Ok(Self {
            workers,
            _node: node,
            ports,
            retired,
        })
    }

    /// Makes a session's solver state and ports, to hand to a worker with [`Self::assign`].
    pub fn make_parts(&self, spec: &SessionSpec) -> Result<SessionParts, SessionError> {
        SessionParts::make(&self.ports, spec)
    }

    /// Drops the ports of the sessions the workers have finished, and marks them finished; how
    /// many.
    pub fn drop_retired(&self) -> usize {
        let mut n = 0;
        while let Ok(r) = self.retired.try_recv() {
            r.drop_now();
            n += 1;
        }
        n
    }

    /// The worker with the fewest sessions (the lowest index among equals).
    pub fn least_loaded(&self) -> usize {
        (0..self.workers.len())
            .min_by_key(|&k| self.workers[k].load.load(Ordering::Relaxed))
            .unwrap_or(0)
    }

    /// The wake-up event of worker `k`, for its sessions' clients.
    pub fn wake_service(&self, k: usize) -> &str {
        &self.workers[k].wake_service
    }

    /// Hands a session to worker `k` and wakes it.
    pub fn assign(&self, k: usize, assignment: Assignment) -> Result<(), SessionError> {
        let worker = &self.workers[k];
        worker.load.fetch_add(1, Ordering::Relaxed);
        if worker.inbox.send(assignment).is_err() {
            worker.load.fetch_sub(1, Ordering::Relaxed);
            return Err(ipc("worker", format!("worker {k} has stopped")));
        }
        self.wake(k);
        Ok(())
    }

    /// Wakes worker `k` (after a command was queued for one of its sessions).
    pub fn wake(&self, k: usize) {
        if let Err(e) = self.workers[k].wake.notify() {
            debug!(worker = k, error = %e, "wake-up not delivered");
        }
    }

    /// Wakes every worker and waits until they have stopped (call after setting the shutdown
    /// flag).
    pub fn join(mut self) {
        for k in 0..self.workers.len() {
            self.wake(k);
        }
        for w in std::mem::take(&mut self.workers) {
            let _ = w.thread.join();
        }
        self.drop_retired();
    }
}

fn wake_notifier(
    node: &Node<ipc::Service>,
    name: &str,
) -> Result<Notifier<ipc::Service>, SessionError> {
    let name: ServiceName = name
        .try_into()
        .map_err(|e| ipc("wake service name", format!("{name}: {e:?}")))?;
    node.service_builder(&name)
        .event()
        .open()
        .map_err(|e| ipc("wake event", e))?
        .notifier_builder()
        .create()
        .map_err(|e| ipc("wake notifier", e))
}

/// Runs a worker on the calling thread until the shutdown flag is set: takes sessions from
/// `assignments`, serves them in passes, and reports on `ready` first that its wake-up event
/// exists (or why not).
pub fn serve(
    spec: &WorkerSpec,
    shutdown: &AtomicBool,
    assignments: &Receiver<Assignment>,
    load: &AtomicUsize,
    retire: &Sender<Retired>,
    ready: SyncSender<Result<(), SessionError>>,
) {
    let started = WakePorts::create(spec);
    let wake = match started {
        Ok(w) => w,
        Err(e) => {
            let _ = ready.send(Err(e));
            return;
        }
    };
    let _ = ready.send(Ok(()));
    debug!(worker = spec.index, "worker serving");

    let mut slots: Vec<Slot> = Vec::with_capacity(spec.max_sessions);
    // Closed sessions' recordings whose last events wait for room in the recorder's queue.
    let mut closing: Vec<SessionRecording> = Vec::new();
    let mut pacing = Pacing::new(spec.spin_us);
    let mut idle_polls = 0u32;
    loop {
        let checkpoint = idle_polls.is_multiple_of(POLLS_PER_CHECK);
        if checkpoint {
            if shutdown.load(Ordering::Relaxed) {
                break;
            }
            while let Ok(assignment) = assignments.try_recv() {
                slots.push(Slot::new(assignment));
            }
            let mut k = 0;
            while k < slots.len() {
                if slots[k].housekeep() {
                    k += 1;
                } else {
                    closing.extend(slots.swap_remove(k).finish(load, retire));
                }
            }
            closing.retain_mut(|r| !r.drain_backlog());
        }
        if pass(&mut slots, &mut pacing) > 0 {
            idle_polls = 0;
            continue;
        }
        if pacing.block(spec.wait, checkpoint) {
            // Consume the wake-ups of requests already served, look once more (a request may
            // have come in between the pass and the drain), then sleep until the next one.
            let _ = wake.listener.try_wait(|_| {});
            if pass(&mut slots, &mut pacing) == 0 {
                wake.wait(spec.index);
            }
            idle_polls = 0;
        } else {
            if spec.wait == WaitStrategy::Hybrid {
                // On cores the clients share, a spinning worker would keep a client woken on
                // its core waiting for the end of its time slice (milliseconds); yielding lets
                // it run at once and costs the worker ~1 µs of reaction.
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
            idle_polls = idle_polls.wrapping_add(1);
        }
    }
    closing.extend(
        slots
            .into_iter()
            .filter_map(|slot| slot.finish(load, retire)),
    );
    // Stopping: the recorder runs until the workers are joined, so waiting here loses nothing.
    for r in closing {
        r.wait_closed(CLOSE_PATIENCE);
    }
    debug!(worker = spec.index, "worker stopped");
}

/// One pass over the sessions; the number of requests answered.
fn pass(slots: &mut [Slot], pacing: &mut Pacing) -> usize {
    slots.iter_mut().map(|slot| slot.serve(pacing)).sum()
}

/// A worker's node and wake-up listener.
struct WakePorts {
    _node: Node<ipc::Service>,
    listener: Listener<ipc::Service>,
}

impl WakePorts {
    fn create(spec: &WorkerSpec) -> Result<Self, SessionError> {
        let node = NodeBuilder::new()
            .config(rangedik_client::load_ipc_config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| ipc("node", e))?;
        let name: ServiceName = spec
            .wake_service
            .as_str()
            .try_into()
            .map_err(|e| ipc("wake service name", format!("{e:?}")))?;
        // One notifier per client port of every session it may serve, and the control thread's.
        let notifiers = spec.max_sessions * SESSION_CLIENTS + 2;
        let listener = node
            .service_builder(&name)
            .event()
            .max_notifiers(notifiers)
            .max_listeners(2)
            .max_nodes(notifiers + 2)
            .open_or_create()
            .map_err(|e| ipc("wake event", e))?
            .listener_builder()
            .create()
            .map_err(|e| ipc("wake listener", e))?;
        Ok(Self {
            _node: node,
            listener,
        })
    }

    /// Sleeps until a wake-up or [`BLOCK_TIMEOUT`].
    fn wait(&self, worker: usize) {
        match self.listener.timed_wait(|_| {}, BLOCK_TIMEOUT) {
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
            Err(e) => {
                warn!(worker, error = %e, "wait for an update failed");
                std::thread::sleep(BLOCK_TIMEOUT);
            }
        }
    }
}

/// Client ports one session's services have room for.
pub const SESSION_CLIENTS: usize = 8;

/// A session's request-response service.
pub type SessionService = iceoryx2::service::port_factory::request_response::PortFactory<
    ipc_threadsafe::Service,
    wire::GoalUpdate,
    (),
    wire::Answer,
    (),
>;

/// One session on a worker: its ports, its state and its housekeeping.
struct Slot {
    id: u64,
    service: Arc<SessionService>,
    server: SessionServer,
    answered: AnswerNotifier,
    telemetry: TelemetryPublisher,
    worker: SessionWorker,
    commands: Receiver<Command>,
    presence: Presence,
    /// When the last request came in.
    last_request: Instant,
    /// Quiet spells so far, and whether one is on ([`Assignment::quiet`]).
    quiet_spells: u64,
    quiet: Arc<AtomicU64>,
    last_telemetry: Instant,
    receive_failed: bool,
    finished: Arc<AtomicBool>,
    recording: Option<SessionRecording>,
}

impl Slot {
    /// A session handed over by the control thread.
    fn new(a: Assignment) -> Self {
        let p = a.parts;
        debug!(session = p.id, "session taken on");
        Self {
            id: p.id,
            service: p.service,
            server: p.server,
            answered: p.answered,
            telemetry: p.telemetry,
            worker: p.worker,
            commands: a.commands,
            presence: Presence::new(),
            last_request: Instant::now(),
            last_telemetry: Instant::now(),
            receive_failed: false,
            finished: a.finished,
            quiet_spells: 0,
            quiet: a.quiet,
            recording: a.recording,
        }
    }

    /// Commands and the client check; whether the session stays open.
    fn housekeep(&mut self) -> bool {
        if let Some(r) = &mut self.recording {
            r.drain_backlog();
        }
        while let Ok(command) = self.commands.try_recv() {
            if let Some(r) = &mut self.recording {
                record_command(r, &command);
            }
            match self.worker.apply(command) {
                Ok(Flow::Continue) => debug!(session = self.id, "command applied"),
                Ok(Flow::Close) => return false,
                Err(e) => warn!(session = self.id, error = %e, "command not applied"),
            }
        }
        let (quiet, was) = (
            self.last_request.elapsed() >= QUIET_AFTER,
            self.quiet.load(Ordering::Relaxed) != 0,
        );
        if quiet && !was {
            self.quiet_spells += 1;
            self.quiet.store(self.quiet_spells, Ordering::Relaxed);
        } else if !quiet && was {
            self.quiet.store(0, Ordering::Relaxed);
        }
        let service = &self.service;
        if self
            .presence
            .orphaned(|| service.dynamic_config().number_of_clients())
        {
            info!(session = self.id, "all clients gone: closing the session");
            return false;
        }
        true
    }

    /// Answers up to [`REQUESTS_PER_PASS`] requests; how many.
    fn serve(&mut self, pacing: &mut Pacing) -> usize {
        for served in 0..REQUESTS_PER_PASS {
            let request = match self.server.receive() {
                Ok(Some(r)) => r,
                Ok(None) => return served,
                Err(e) => {
                    if !self.receive_failed {
                        warn!(session = self.id, error = %e, "receive failed");
                        self.receive_failed = true;
                    }
                    return served;
                }
            };
            let received = Instant::now();
            self.last_request = received;
            pacing.arrived(received);
            // Copied only when recording: the update's sample goes back to the client below.
            // Recording, the copy is what is solved: a client rewriting its sent sample cannot
            // make the recorded input differ from the solved one.
            let recorded = self.recording.is_some().then(|| *request.payload());
            let update = recorded.as_ref().unwrap_or_else(|| request.payload());
            let mut answer = self.worker.answer(update, received);
            answer.worker_cpu = rangedik_client::current_cpu()
                .and_then(|cpu| u16::try_from(cpu + 1).ok())
                .unwrap_or(0);
            if let Err(e) = request.send_copy(answer) {
                debug!(session = self.id, error = %e, "answer not delivered");
            }
            drop(request);
            // Wakes a client that sleeps while it waits; nobody listens for a spinning one.
            if let Err(e) = self.answered.notify() {
                debug!(session = self.id, error = %e, "answer event not delivered");
            }
            self.worker.record(&answer);
            pacing.answered();
            if let (Some(r), Some(update)) = (&mut self.recording, &recorded) {
                r.tick(received, update, &answer, self.worker.last_deadline_check());
            }
            if self.last_telemetry.elapsed() >= TELEMETRY_PERIOD {
                self.last_telemetry = Instant::now();
                let mut telemetry = self.worker.telemetry();
                if let Some(r) = &mut self.recording {
                    telemetry.record_drops = u32::try_from(r.dropped()).unwrap_or(u32::MAX);
                    r.telemetry(&telemetry);
                }
                if let Err(e) = self.telemetry.send_copy(telemetry) {
                    debug!(session = self.id, error = %e, "telemetry not published");
                }
            }
        }
        REQUESTS_PER_PASS
    }

    /// Takes the session off the load and sends its ports to the control thread to be dropped
    /// (or drops them here, if the control thread has gone).
    /// Returns the session's recording if its close still waits for room in the queue.
    fn finish(mut self, load: &AtomicUsize, retire: &Sender<Retired>) -> Option<SessionRecording> {
        let recording = self
            .recording
            .take()
            .and_then(SessionRecording::close_without_waiting);
        let (answers, deadline_misses) = self.worker.answers();
        info!(
            session = self.id,
            answers, deadline_misses, "session closed"
        );
        load.fetch_sub(1, Ordering::Relaxed);
        let retired = Retired {
            parts: (self.server, self.answered, self.telemetry, self.service),
            finished: self.finished,
        };
        if let Err(mpsc::SendError(r)) = retire.send(retired) {
            r.drop_now();
        }
        recording
    }
}

/// How long a stopping worker waits for room in a full recorder queue for its sessions' last
/// events (a worker that goes on serving never waits: it keeps them and retries).
const CLOSE_PATIENCE: Duration = Duration::from_millis(100);

/// Records a command before it is applied (one the worker refuses is refused again on replay).
fn record_command(r: &mut SessionRecording, command: &Command) {
    match command {
        Command::Configure {
            tasks,
            solver,
            budget_us,
            ..
        } => r.keep(Event::Configure(Box::new(Configured {
            tasks: **tasks,
            solver: *solver,
            budget_us: *budget_us,
        }))),
        Command::Reset { q0, too_close, .. } => r.keep(Event::Reset(Box::new(ResetTo {
            q0: q0.clone(),
            too_close: *too_close,
        }))),
        Command::World { world, .. } => {
            r.keep(Event::World(Box::new(RecordedWorld::of(world))));
        }
        Command::Close => {}
    }
}

/// How long without a request before a session counts as quiet.
pub const QUIET_AFTER: Duration = Duration::from_secs(1);

type SessionServer =
    iceoryx2::port::server::Server<ipc_threadsafe::Service, wire::GoalUpdate, (), wire::Answer, ()>;
type AnswerNotifier = Notifier<ipc_threadsafe::Service>;
type TelemetryPublisher =
    iceoryx2::port::publisher::Publisher<ipc_threadsafe::Service, wire::Telemetry, ()>;
