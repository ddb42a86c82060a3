//! One session: its own worker thread, solver state, history and iceoryx2 services.
//!
//! The hot path — receive a goal update, solve, answer — takes no lock and allocates nothing of
//! ours: commands from the control thread arrive on a channel read with `try_recv` between two
//! ticks, already validated.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender};
use std::sync::Arc;
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use rangedik_client::protocol::{self as wire, ErrorCode, WaitStrategy, PROTOCOL_VERSION};
use tracing::{debug, error, info, warn};

use super::wire::{answer_to_wire, goals_from_wire, rejection};
use rangedik_core::robot::Robot;
use rangedik_core::settings::{SolverSettings, TaskSettings};

/// A change for a session, validated by the control thread. The worker applies it between two
/// ticks and then signals `applied`, so the control thread answers `Done` only once the next
/// goal update will be solved with it.
#[derive(Debug)]
pub enum Command {
    /// New task settings and solver settings and budget, applied together.
    Configure {
        /// Tasks.
        tasks: Box<TaskSettings>,
        /// Solver.
        solver: SolverSettings,
        /// Latency budget (µs).
        budget_us: f64,
        /// Signalled once applied.
        applied: SyncSender<()>,
    },
    /// Restart at rest at this (checked) configuration.
    Reset {
        /// The configuration.
        q0: Vec<f64>,
        /// Signalled once applied.
        applied: SyncSender<()>,
    },
    /// Stop the session.
    Close,
}

/// What a session worker needs.
pub struct SessionSpec {
    /// Session id.
    pub id: u64,
    /// Request-response and event service name.
    pub service: String,
    /// Telemetry service name.
    pub telemetry_service: String,
    /// The robot.
    pub robot: Robot,
    /// Start configuration (checked).
    pub q0: Vec<f64>,
    /// Latency budget (µs).
    pub budget_us: f64,
    /// Wait strategy.
    pub wait: WaitStrategy,
    /// Hybrid spin window (µs).
    pub spin_us: f64,
    /// Answer without solving (IPC measurements).
    pub echo: bool,
}

/// The solver's share of the latency budget; the rest covers the last iteration, the answer's
/// checks and the send.
pub const SOLVER_SHARE_OF_BUDGET: f64 = 0.7;

/// The solver settings for a budget.
pub fn solver_for_budget(solver: SolverSettings, budget_us: f64) -> SolverSettings {
    SolverSettings {
        time_budget_us: budget_us * SOLVER_SHARE_OF_BUDGET,
        ..solver
    }
}

/// Latency histogram: 1 µs buckets below 100 µs, 10 µs below 1 ms, 100 µs below 10 ms, then one.
struct Histogram {
    buckets: [u64; 281],
    count: u64,
    max_ns: u64,
}

impl Histogram {
    fn new() -> Self {
        Self {
            buckets: [0; 281],
            count: 0,
            max_ns: 0,
        }
    }

    fn bucket(ns: u64) -> usize {
        let us = ns / 1000;
        match us {
            0..=99 => us as usize,
            100..=999 => 100 + ((us - 100) / 10) as usize,
            1000..=9999 => 190 + ((us - 1000) / 100) as usize,
            _ => 280,
        }
    }

    fn upper_edge_ns(b: usize) -> u64 {
        let us = match b {
            0..=99 => b as u64 + 1,
            100..=189 => 100 + (b as u64 - 99) * 10,
            190..=279 => 1000 + (b as u64 - 189) * 100,
            _ => u64::MAX / 1000,
        };
        us * 1000
    }

    fn record(&mut self, ns: u64) {
        self.buckets[Self::bucket(ns)] += 1;
        self.count += 1;
        self.max_ns = self.max_ns.max(ns);
    }

    fn percentile(&self, p: f64) -> u64 {
        if self.count == 0 {
            return 0;
        }
        let target = ((self.count as f64) * p).ceil().max(1.0) as u64;
        let mut seen = 0;
        for (b, &n) in self.buckets.iter().enumerate() {
            seen += n;
            if seen >= target {
                return Self::upper_edge_ns(b).min(self.max_ns.max(1));
            }
        }
        self.max_ns
    }
}

/// Runs a session until it is closed or the daemon shuts down. Reports readiness (its services
/// exist) or the reason it could not start on `ready` first.
pub fn run(
    spec: SessionSpec,
    shutdown: Arc<AtomicBool>,
    commands: Receiver<Command>,
    ready: SyncSender<Result<(), String>>,
) {
    let ports = match Ports::create(&spec) {
        Ok(p) => p,
        Err(e) => {
            let _ = ready.send(Err(e));
            return;
        }
    };
    let mut generator = spec.robot.motion_generator();
    let mut budget = Duration::from_secs_f64(spec.budget_us * 1e-6);
    let _ = generator.set_settings(solver_for_budget(spec.robot.solver, spec.budget_us));
    if let Err(e) = generator.reset(&spec.q0) {
        let _ = ready.send(Err(e.to_string()));
        return;
    }
    let _ = ready.send(Ok(()));
    info!(session = spec.id, robot = %spec.robot.name, service = %spec.service, "session open");

    let mut nominal_dt = spec.robot.tasks.nominal_dt;
    let mut last_timestamp = 0u64;
    let mut histogram = Histogram::new();
    let mut status_counts = [0u64; 5];
    let mut misses = 0u64;
    let mut last_telemetry = Instant::now();
    let mut idle_since = Instant::now();
    let spin = Duration::from_secs_f64(spec.spin_us * 1e-6);
    // Hybrid waiting follows the client's rhythm: it spins through the expected gap to the next
    // update (twice the smoothed inter-arrival time, at most 10 ms) and only then blocks, so a
    // steady stream is served at busy-poll latency and an idle session costs no CPU.
    let mut period = Duration::ZERO;
    let mut last_arrival: Option<Instant> = None;
    // A session whose clients are all gone (closed without `close`, or killed: the daemon's
    // dead-node cleanup removes their ports) is closed after this long.
    let orphan_after = Duration::from_secs(3);
    let mut had_client = false;
    let mut clientless_since: Option<Instant> = None;
    let mut last_client_check = Instant::now();

    // Polls without a request since the last housekeeping (shutdown flag, commands, client
    // check, hybrid window): done after every answer and every block, else every
    // `POLLS_PER_CHECK` polls, so a busy-polling worker spends its loop on `receive`.
    const POLLS_PER_CHECK: u32 = 64;
    let mut idle_polls = 0u32;
    'serve: loop {
        if idle_polls.is_multiple_of(POLLS_PER_CHECK) {
            if shutdown.load(Ordering::Relaxed) {
                break 'serve;
            }
            while let Ok(command) = commands.try_recv() {
                match command {
                    Command::Configure {
                        tasks,
                        solver,
                        budget_us,
                        applied,
                    } => {
                        // Validated by the control thread, which holds the same checks; a
                        // failure here is a bug, logged, and leaves that part unchanged.
                        nominal_dt = tasks.nominal_dt;
                        if let Err(e) = generator.set_tasks(*tasks) {
                            error!(session = spec.id, error = ?e, "task settings not applied");
                        }
                        let settings = solver_for_budget(solver, budget_us);
                        if let Err(e) = generator.set_settings(settings) {
                            error!(session = spec.id, error = ?e, "solver settings not applied");
                        }
                        budget = Duration::from_secs_f64(budget_us * 1e-6);
                        let _ = applied.send(());
                        debug!(session = spec.id, "reconfigured");
                    }
                    Command::Reset { q0, applied } => {
                        if let Err(e) = generator.reset(&q0) {
                            error!(session = spec.id, error = %e, "reset not applied");
                        }
                        last_timestamp = 0;
                        let _ = applied.send(());
                    }
                    Command::Close => break 'serve,
                }
            }
            if last_client_check.elapsed() >= Duration::from_millis(250) {
                last_client_check = Instant::now();
                let clients = ports.service.dynamic_config().number_of_clients();
                if clients > 0 {
                    had_client = true;
                    clientless_since = None;
                } else {
                    let since = *clientless_since.get_or_insert_with(Instant::now);
                    // A client that never connected gets longer than one that left.
                    let limit = if had_client {
                        orphan_after
                    } else {
                        orphan_after * 4
                    };
                    if since.elapsed() >= limit {
                        info!(session = spec.id, "all clients gone: closing the session");
                        break 'serve;
                    }
                }
            }
        }
        let request = match ports.server.receive() {
            Ok(r) => r,
            Err(e) => {
                warn!(session = spec.id, error = %e, "receive failed");
                std::thread::sleep(Duration::from_millis(1));
                idle_polls = 0; // keep seeing shutdown and commands
                continue;
            }
        };
        let Some(active) = request else {
            let block = match spec.wait {
                WaitStrategy::Spin => false,
                WaitStrategy::Hybrid => {
                    idle_polls.is_multiple_of(POLLS_PER_CHECK) && {
                        let window = spin.max((period * 2).min(Duration::from_millis(10)));
                        idle_since.elapsed() >= window
                    }
                }
                WaitStrategy::Block => true,
            };
            if block {
                let _ = ports.listener.timed_wait(|_| {}, Duration::from_millis(10));
                idle_polls = 0;
            } else {
                std::hint::spin_loop();
                idle_polls = idle_polls.wrapping_add(1);
            }
            continue;
        };
        idle_polls = 0;
        let received = Instant::now();
        if let Some(last) = last_arrival {
            let gap = received - last;
            period = if period.is_zero() {
                gap
            } else {
                (period * 7 + gap) / 8
            };
        }
        last_arrival = Some(received);
        // Read in place in shared memory (not copied out: 1.3 kB); the scalars used more than
        // once are read once, so a client rewriting its sent sample cannot make them disagree.
        let update = active.payload();
        let (sequence, timestamp) = (update.sequence, update.timestamp_ns);
        let mut answer = match goals_from_wire(update, spec.id, generator.dof()) {
            Ok(_) if spec.echo => {
                let mut a = generator.rejected();
                a.status = rangedik_core::solver::Status::Converged;
                answer_to_wire(spec.id, sequence, &a, None)
            }
            Err(r) => answer_to_wire(spec.id, sequence, &generator.rejected(), Some(r)),
            Ok(goals) => {
                let dt = if timestamp == 0 || last_timestamp == 0 {
                    Ok(nominal_dt)
                } else if timestamp > last_timestamp {
                    Ok((timestamp - last_timestamp) as f64 * 1e-9)
                } else {
                    Err((ErrorCode::BadTimeStep, 0))
                };
                match dt.and_then(|dt| generator.step(&goals, dt).map_err(|e| rejection(&e))) {
                    Ok(a) => {
                        last_timestamp = timestamp;
                        answer_to_wire(spec.id, sequence, &a, None)
                    }
                    Err(r) => answer_to_wire(spec.id, sequence, &generator.rejected(), Some(r)),
                }
            }
        };
        let elapsed = received.elapsed();
        answer.solve_time_ns = elapsed.as_nanos() as u64;
        if elapsed > budget {
            answer.deadline_missed = 1;
            misses += 1;
        }
        if let Err(e) = active.send_copy(answer) {
            debug!(session = spec.id, error = %e, "answer not delivered");
        }
        histogram.record(answer.solve_time_ns);
        if let Some(c) = status_counts.get_mut(answer.status as usize) {
            *c += 1;
        }
        idle_since = Instant::now();

        if last_telemetry.elapsed() >= Duration::from_millis(100) {
            last_telemetry = Instant::now();
            let losses = generator.task_losses();
            let telemetry = wire::Telemetry {
                protocol_version: PROTOCOL_VERSION,
                reserved: 0,
                session: spec.id,
                answers: histogram.count,
                deadline_misses: misses,
                status_counts,
                latency_p50_ns: histogram.percentile(0.5),
                latency_p99_ns: histogram.percentile(0.99),
                latency_max_ns: histogram.max_ns,
                task_losses: losses.0,
            };
            let _ = ports.telemetry.send_copy(telemetry);
        }
    }
    info!(
        session = spec.id,
        answers = histogram.count,
        deadline_misses = misses,
        "session closed"
    );
}

/// A session's iceoryx2 ports (not `Send`: created on the worker thread).
struct Ports {
    _node: Node<ipc::Service>,
    service: iceoryx2::service::port_factory::request_response::PortFactory<
        ipc::Service,
        wire::GoalUpdate,
        (),
        wire::Answer,
        (),
    >,
    server: iceoryx2::port::server::Server<ipc::Service, wire::GoalUpdate, (), wire::Answer, ()>,
    listener: iceoryx2::port::listener::Listener<ipc::Service>,
    telemetry: iceoryx2::port::publisher::Publisher<ipc::Service, wire::Telemetry, ()>,
}

impl Ports {
    fn create(spec: &SessionSpec) -> Result<Self, String> {
        let node = NodeBuilder::new()
            .config(rangedik_client::load_ipc_config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| format!("node: {e}"))?;
        let name: ServiceName = spec
            .service
            .as_str()
            .try_into()
            .map_err(|e| format!("service name: {e:?}"))?;
        let service = node
            .service_builder(&name)
            .request_response::<wire::GoalUpdate, wire::Answer>()
            .max_clients(8)
            .max_servers(1)
            .max_active_requests_per_client(4)
            .max_nodes(16)
            .open_or_create()
            .map_err(|e| format!("session service: {e}"))?;
        let server = service
            .server_builder()
            .create()
            .map_err(|e| format!("server: {e}"))?;
        let service_factory = service;
        let events = node
            .service_builder(&name)
            .event()
            .open_or_create()
            .map_err(|e| format!("event service: {e}"))?;
        let listener = events
            .listener_builder()
            .create()
            .map_err(|e| format!("listener: {e}"))?;
        let telemetry_name: ServiceName = spec
            .telemetry_service
            .as_str()
            .try_into()
            .map_err(|e| format!("telemetry name: {e:?}"))?;
        let telemetry = node
            .service_builder(&telemetry_name)
            .publish_subscribe::<wire::Telemetry>()
            .history_size(1)
            .max_subscribers(8)
            .open_or_create()
            .map_err(|e| format!("telemetry service: {e}"))?;
        let telemetry = telemetry
            .publisher_builder()
            .create()
            .map_err(|e| format!("publisher: {e}"))?;
        Ok(Self {
            _node: node,
            service: service_factory,
            server,
            listener,
            telemetry,
        })
    }
}
