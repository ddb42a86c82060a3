//! The control service's requests, handled on the control thread: list the robots, open,
//! configure, reset and close sessions, update the world. Each request is validated here and a
//! bad one changes nothing; a valid change is handed to the session's worker ([`crate::pool`])
//! and waited for, so `Done` means the next goal update is solved with it. The service's ports
//! and the liveness of its clients' nodes are in [`ports`].

pub(crate) mod ports;

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant};

use iceoryx2::identifiers::UniqueNodeId;
use rangedik_client::protocol::{
    decode, encode, Change, ControlErrorKind, ControlRequest, ControlResponse, RobotInfo,
    SessionInfo, SolverChoice, WorldChange, MAX_CONTROL_BYTES, PROTOCOL_VERSION,
};
use tracing::{info, warn};

use self::ports::{client_node, ControlPorts};
use crate::pool::{Assignment, Pool};
use crate::session::{Command, SessionSpec};
use crate::{config, recording, wire, Daemon, SessionHandle};
use rangedik_core::model::ConfigurationError;
use rangedik_core::robot::Robot;
use rangedik_core::settings::SolverMethod;
use rangedik_core::world::World;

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
    /// Answers every control request waiting; whether there was any.
    pub(crate) fn serve_pending(&mut self, control: &ControlPorts) -> bool {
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
            } => self.reset(session, q0, too_close),
            ControlRequest::UpdateWorld { changes } => self.update_world(&changes),
            ControlRequest::Close { session } => self.close(session),
        }
    }

    /// Resets a session's history to `q0` (refused when `q0` is closer than a distance limit,
    /// unless `too_close`).
    fn reset(&mut self, session: u64, q0: Vec<f64>, too_close: bool) -> ControlResponse {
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
        let reset = |applied| Command::Reset {
            q0,
            too_close,
            applied,
        };
        match apply(session, s, self.pool.as_ref(), reset) {
            Ok(()) => ControlResponse::Done,
            Err((kind, message)) => error(kind, message),
        }
    }

    /// Closes a session; done once its services are gone.
    fn close(&mut self, session: u64) -> ControlResponse {
        let Some(s) = self.sessions.remove(&session) else {
            return error(
                ControlErrorKind::UnknownSession,
                format!("no session {session}"),
            );
        };
        let _ = s.commands.send(Command::Close);
        if let Some(pool) = &self.pool {
            pool.wake(s.worker);
        }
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
                    "session {session} is closing, but its worker had not finished it within \
                     {APPLY_TIMEOUT:?}"
                ),
            )
        }
    }

    fn open(
        &mut self,
        protocol_version: u32,
        robot: &str,
        q0: Option<Vec<f64>>,
        opener: Option<UniqueNodeId>,
    ) -> ControlResponse {
        match self.admit(protocol_version, robot) {
            Ok(index) => self.start_session(index, q0, opener),
            Err(refusal) => refusal,
        }
    }

    /// The index of the robot a new session asks for, unless the request is refused (another
    /// protocol, an unknown robot, no room).
    fn admit(&mut self, protocol_version: u32, robot: &str) -> Result<usize, ControlResponse> {
        if protocol_version != PROTOCOL_VERSION {
            return Err(error(
                ControlErrorKind::ProtocolVersion,
                format!("client speaks protocol {protocol_version}, daemon {PROTOCOL_VERSION}"),
            ));
        }
        let Some(index) = self.config.robots.iter().position(|r| r.name == robot) else {
            let names: Vec<&str> = self.config.robots.iter().map(|r| r.name.as_str()).collect();
            return Err(error(
                ControlErrorKind::UnknownRobot,
                format!("no robot {robot:?}; offered: {names:?}"),
            ));
        };
        self.reap_finished();
        if self.sessions.len() >= self.config.max_sessions {
            return Err(error(
                ControlErrorKind::Capacity,
                format!("{} sessions open, the maximum", self.sessions.len()),
            ));
        }
        Ok(index)
    }

    /// Makes a session of robot `index` from `q0` (its default if `None`): its services and
    /// ports, here, then hands it to the least loaded worker.
    fn start_session(
        &mut self,
        index: usize,
        q0: Option<Vec<f64>>,
        opener: Option<UniqueNodeId>,
    ) -> ControlResponse {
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
        let spec = self.session_spec(id, &r, q0);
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
        info!(session = id, robot = %r.name, service = %spec.service, "session open");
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
            service: spec.service,
            telemetry_service: spec.telemetry_service,
            robot: robot_info(&r),
            budget_us: self.config.budget_us,
            wait: self.config.wait,
            wake_service,
            answer_service: spec.answer_service,
        }))
    }

    /// Session `id` of `robot` from `q0`: its service names under the prefix, the daemon's
    /// budget and echo, the world as it is now.
    fn session_spec(&self, id: u64, robot: &Robot, q0: Vec<f64>) -> SessionSpec {
        let service = format!("{}/session/{id}", self.config.service_prefix);
        SessionSpec {
            id,
            telemetry_service: format!("{service}/telemetry"),
            answer_service: format!("{service}/answer"),
            service,
            robot: robot.clone(),
            q0,
            budget_us: self.config.budget_us,
            echo: self.config.echo,
            world: (*self.world).clone(),
        }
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
