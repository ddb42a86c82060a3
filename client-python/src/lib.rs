//! The `rangedik` Python package's native module, `rangedik._rangedik`: the Rust SDK wrapped
//! with PyO3 (abi3, CPython >= 3.8). `python/rangedik/__init__.py` re-exports it and
//! `_rangedik.pyi` types it.
//!
//! Objects are tied to the thread that made them (`unsendable`): iceoryx2's ports are not
//! `Send`. The wait for an answer releases the GIL, so other Python threads run meanwhile.

use std::rc::Rc;
use std::time::Duration;

use numpy::{PyArray1, PyArray2};
use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rangedik_client::protocol::{
    Answer as WireAnswer, ChainGoal, ControlErrorKind, ErrorCode, GoalUpdate, LossParams,
    SolverChoice, Status, Task, WaitStrategy, ANSWER_DISTANCE_LIMITED, ANSWER_PAUSED,
    ANSWER_TOO_CLOSE, FLAG_LOOK_AT, MAX_CHAINS, MAX_DOF,
};

create_exception!(
    rangedik,
    Error,
    PyException,
    "A failure talking to the daemon."
);
create_exception!(
    rangedik,
    NotServingError,
    Error,
    "The daemon is not serving: not running, gone, or the session was closed in it."
);
create_exception!(
    rangedik,
    TimeoutError,
    Error,
    "No answer within the timeout."
);
create_exception!(
    rangedik,
    RefusedError,
    Error,
    "The daemon refused the request (unknown robot, no room, a bad value); nothing changed."
);
create_exception!(
    rangedik,
    ClosedError,
    Error,
    "The session or client was closed."
);

fn to_py(e: rangedik_client::Error) -> PyErr {
    use rangedik_client::Error as E;
    let message = e.to_string();
    match e {
        E::NotServing(_) => NotServingError::new_err(message),
        E::Timeout(_) => TimeoutError::new_err(message),
        E::Refused { kind, message } => {
            RefusedError::new_err(format!("{}: {message}", kind_name(kind)))
        }
        E::Ipc(_) | E::Protocol(_) | E::Busy | E::NothingInFlight => Error::new_err(message),
    }
}

fn kind_name(kind: ControlErrorKind) -> &'static str {
    match kind {
        ControlErrorKind::Malformed => "malformed",
        ControlErrorKind::ProtocolVersion => "protocol_version",
        ControlErrorKind::UnknownRobot => "unknown_robot",
        ControlErrorKind::UnknownSession => "unknown_session",
        ControlErrorKind::InvalidValue => "invalid_value",
        ControlErrorKind::Capacity => "capacity",
        ControlErrorKind::Internal => "internal",
    }
}

/// The status names, as the C ABI names them.
fn status_name(status: u32) -> String {
    match Status::from_u32(status) {
        Some(Status::Converged) => "converged".into(),
        Some(Status::IterationCap) => "iteration_cap".into(),
        Some(Status::Budget) => "budget".into(),
        Some(Status::Rejected) => "rejected".into(),
        Some(Status::NumericalFailure) => "numerical_failure".into(),
        None => format!("unknown_{status}"),
    }
}

fn reject_name(error: u32) -> Option<String> {
    let name = match ErrorCode::from_u32(error)? {
        ErrorCode::None => return None,
        ErrorCode::ProtocolVersion => "protocol_version",
        ErrorCode::UnknownSession => "unknown_session",
        ErrorCode::NonFinitePose => "non_finite_pose",
        ErrorCode::NonUnitQuaternion => "non_unit_quaternion",
        ErrorCode::BadRange => "bad_range",
        ErrorCode::WrongDof => "wrong_dof",
        ErrorCode::BadTimeStep => "bad_time_step",
        ErrorCode::UnknownChain => "unknown_chain",
        ErrorCode::BadLookAt => "bad_look_at",
        ErrorCode::BadJointRange => "bad_joint_range",
        ErrorCode::Malformed => "malformed",
    };
    Some(name.into())
}

const TASK_NAMES: [(&str, Task); 10] = [
    ("position", Task::Position),
    ("rotation", Task::Rotation),
    ("velocity", Task::Velocity),
    ("acceleration", Task::Acceleration),
    ("jerk", Task::Jerk),
    ("manipulability", Task::Manipulability),
    ("self_collision", Task::SelfCollision),
    ("look_at", Task::LookAt),
    ("joint", Task::Joint),
    ("world_collision", Task::WorldCollision),
];

fn task_of(name: &str) -> PyResult<Task> {
    TASK_NAMES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, t)| *t)
        .ok_or_else(|| {
            let names: Vec<_> = TASK_NAMES.iter().map(|(n, _)| *n).collect();
            PyValueError::new_err(format!(
                "unknown task {name:?}; tasks: {}",
                names.join(", ")
            ))
        })
}

fn wait_of(name: &str) -> PyResult<WaitStrategy> {
    match name {
        "spin" => Ok(WaitStrategy::Spin),
        "hybrid" => Ok(WaitStrategy::Hybrid),
        "block" => Ok(WaitStrategy::Block),
        _ => Err(PyValueError::new_err(format!(
            "wait must be \"spin\", \"hybrid\" or \"block\", not {name:?}"
        ))),
    }
}

/// `N` floats from any sequence (a list, a tuple, a numpy array).
fn floats<const N: usize>(what: &str, values: &Bound<'_, PyAny>) -> PyResult<[f64; N]> {
    let v: Vec<f64> = values
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{what} must be a sequence of {N} floats")))?;
    v.try_into().map_err(|v: Vec<f64>| {
        PyValueError::new_err(format!("{what} must have {N} values, not {}", v.len()))
    })
}

fn quaternion_or_identity(q: Option<&Bound<'_, PyAny>>) -> PyResult<[f64; 4]> {
    q.map_or(Ok([0.0, 0.0, 0.0, 1.0]), |q| floats::<4>("quaternion", q))
}

fn timeout_of(seconds: f64) -> PyResult<Duration> {
    if seconds.is_finite() && seconds > 0.0 {
        Ok(Duration::from_secs_f64(seconds))
    } else {
        Err(PyValueError::new_err(format!(
            "timeout must be a positive number of seconds, not {seconds}"
        )))
    }
}

/// A connection to the daemon serving under `prefix`.
#[pyclass(module = "rangedik", unsendable)]
struct Client {
    inner: Option<Rc<rangedik_client::Client>>,
    prefix: String,
}

impl Client {
    fn inner(&self) -> PyResult<&Rc<rangedik_client::Client>> {
        self.inner
            .as_ref()
            .ok_or_else(|| ClosedError::new_err("the client is closed"))
    }
}

#[pymethods]
impl Client {
    #[new]
    #[pyo3(signature = (prefix = "rangedik"))]
    fn new(prefix: &str) -> PyResult<Self> {
        let client = rangedik_client::Client::connect(prefix).map_err(to_py)?;
        Ok(Self {
            inner: Some(Rc::new(client)),
            prefix: prefix.to_owned(),
        })
    }

    /// The service prefix.
    #[getter]
    fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The names of the robots the daemon offers.
    fn robots(&self) -> PyResult<Vec<String>> {
        let robots = self.inner()?.list_robots().map_err(to_py)?;
        Ok(robots.into_iter().map(|r| r.name).collect())
    }

    /// Opens a session on `robot`, at rest at `q0` (the robot's configured start if None).
    #[pyo3(signature = (robot, q0 = None))]
    fn open_session(&self, robot: &str, q0: Option<Vec<f64>>) -> PyResult<Session> {
        let rc = Rc::clone(self.inner()?);
        // SAFETY: the session borrows the Client inside the Rc, whose heap place does not move;
        // the Session object holds a clone of the Rc and drops the session before it.
        let borrowed: &'static rangedik_client::Client = unsafe { &*Rc::as_ptr(&rc) };
        let session = borrowed.open_session(robot, q0.as_deref()).map_err(to_py)?;
        Ok(Session {
            open: Some(Open {
                telemetry: None,
                session,
                _client: rc,
            }),
            in_flight: false,
        })
    }

    /// Adds obstacle `id` to the daemon's collision world (world frame): `shape` is "sphere"
    /// (`radius`), "capsule" (`radius`, `half_length`, along its local z), "box"
    /// (`half_extents`) or "halfspace" (the free side is local +z). Every session avoids it from
    /// its next tick on.
    #[pyo3(signature = (id, shape, position, quaternion = None, *, radius = None,
        half_length = None, half_extents = None))]
    #[allow(clippy::too_many_arguments)]
    fn add_obstacle(
        &self,
        id: &str,
        shape: &str,
        position: &Bound<'_, PyAny>,
        quaternion: Option<&Bound<'_, PyAny>>,
        radius: Option<f64>,
        half_length: Option<f64>,
        half_extents: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        use rangedik_client::protocol::{ObstacleShape, WorldChange};
        let need = |what: &str, v: Option<f64>| {
            v.ok_or_else(|| PyValueError::new_err(format!("a {shape} needs {what}=")))
        };
        let shape = match shape {
            "sphere" => ObstacleShape::Sphere {
                radius: need("radius", radius)?,
            },
            "capsule" => ObstacleShape::Capsule {
                radius: need("radius", radius)?,
                half_length: need("half_length", half_length)?,
            },
            "box" => ObstacleShape::Box {
                half_extents: floats::<3>(
                    "half_extents",
                    half_extents
                        .ok_or_else(|| PyValueError::new_err("a box needs half_extents="))?,
                )?,
            },
            "halfspace" => ObstacleShape::HalfSpace,
            other => {
                return Err(PyValueError::new_err(format!(
                    "shape must be \"sphere\", \"capsule\", \"box\" or \"halfspace\", not {other:?}"
                )))
            }
        };
        let change = WorldChange::Add {
            id: id.to_owned(),
            shape,
            position: floats::<3>("position", position)?,
            quaternion: quaternion_or_identity(quaternion)?,
        };
        self.inner()?.update_world(vec![change]).map_err(to_py)
    }

    /// Moves obstacle `id` (world frame).
    #[pyo3(signature = (id, position, quaternion = None))]
    fn move_obstacle(
        &self,
        id: &str,
        position: &Bound<'_, PyAny>,
        quaternion: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let change = rangedik_client::protocol::WorldChange::Move {
            id: id.to_owned(),
            position: floats::<3>("position", position)?,
            quaternion: quaternion_or_identity(quaternion)?,
        };
        self.inner()?.update_world(vec![change]).map_err(to_py)
    }

    /// Removes obstacle `id`.
    fn remove_obstacle(&self, id: &str) -> PyResult<()> {
        self.inner()?.remove_obstacle(id).map_err(to_py)
    }

    /// Removes every obstacle.
    fn clear_world(&self) -> PyResult<()> {
        self.inner()?.clear_world().map_err(to_py)
    }

    /// The smallest allowed robot–obstacle distance (m).
    fn set_min_distance(&self, min_distance: f64) -> PyResult<()> {
        let change = rangedik_client::protocol::WorldChange::MinDistance(min_distance);
        self.inner()?.update_world(vec![change]).map_err(to_py)
    }

    /// Releases the connection (sessions still open keep it until they close).
    fn close(&mut self) {
        self.inner = None;
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_args))]
    fn __exit__(&mut self, _args: &Bound<'_, pyo3::types::PyTuple>) {
        self.close();
    }

    fn __repr__(&self) -> String {
        let state = if self.inner.is_some() {
            "open"
        } else {
            "closed"
        };
        format!("rangedik.Client(prefix={:?}) [{state}]", self.prefix)
    }
}

/// An open session's parts, dropped in field order: the telemetry subscriber and the session
/// before the client they borrow.
struct Open {
    telemetry: Option<rangedik_client::TelemetryReader>,
    session: rangedik_client::Session<'static>,
    _client: Rc<rangedik_client::Client>,
}

/// Lets the session cross into `Python::detach`: the object is `unsendable`, so no other thread
/// can touch it while this one waits without the GIL.
struct AssertSend<T>(T);
// SAFETY: see above: only the thread that owns the (unsendable) object uses the value.
unsafe impl<T> Send for AssertSend<T> {}

/// An open session on one robot: its own solver state and history in the daemon.
#[pyclass(module = "rangedik", unsendable)]
struct Session {
    open: Option<Open>,
    in_flight: bool,
}

impl Session {
    fn open(&self) -> PyResult<&Open> {
        self.open
            .as_ref()
            .ok_or_else(|| ClosedError::new_err("the session is closed"))
    }

    fn open_mut(&mut self) -> PyResult<&mut Open> {
        self.open
            .as_mut()
            .ok_or_else(|| ClosedError::new_err("the session is closed"))
    }

    fn info(&self) -> PyResult<&rangedik_client::protocol::SessionInfo> {
        Ok(self.open()?.session.info())
    }

    fn send_update(&mut self, update: &GoalUpdate) -> PyResult<u64> {
        if self.in_flight {
            return Err(Error::new_err(
                "a goal update is already in flight: poll() or wait() for it first",
            ));
        }
        let open = self.open_mut()?;
        let sequence = if update.timestamp_ns == 0 {
            open.session.send(update)
        } else {
            open.session.send_stamped(update, update.timestamp_ns)
        }
        .map_err(to_py)?;
        self.in_flight = true;
        Ok(sequence)
    }

    fn wait_answer(&mut self, py: Python<'_>, timeout: Duration) -> PyResult<Answer> {
        if !self.in_flight {
            return Err(Error::new_err("no goal update is in flight"));
        }
        self.in_flight = false;
        let chains = self.info()?.robot.end_effectors.len();
        let open = AssertSend(self.open_mut()?);
        let result = py.detach(move || {
            let open = open;
            open.0.session.wait(timeout)
        });
        Ok(Answer::new(&result.map_err(to_py)?, chains))
    }
}

#[pymethods]
impl Session {
    /// The robot's number of joints.
    #[getter]
    fn dof(&self) -> PyResult<usize> {
        Ok(self.info()?.robot.joints.len())
    }

    /// The session's id in the daemon.
    #[getter]
    fn id(&self) -> PyResult<u64> {
        Ok(self.info()?.session)
    }

    /// The robot's name.
    #[getter]
    fn robot(&self) -> PyResult<String> {
        Ok(self.info()?.robot.name.clone())
    }

    /// Joint names, in joint-vector order.
    #[getter]
    fn joint_names(&self) -> PyResult<Vec<String>> {
        Ok(self.info()?.robot.joints.clone())
    }

    /// End-effector link names, in chain order.
    #[getter]
    fn end_effectors(&self) -> PyResult<Vec<String>> {
        Ok(self.info()?.robot.end_effectors.clone())
    }

    /// Lower joint limits.
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, &self.info()?.robot.lower))
    }

    /// Upper joint limits.
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, &self.info()?.robot.upper))
    }

    /// The robot's configured start configuration.
    #[getter]
    fn q0<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(PyArray1::from_slice(py, &self.info()?.robot.q0))
    }

    /// The latency budget the session opened with (µs).
    #[getter]
    fn budget_us(&self) -> PyResult<f64> {
        Ok(self.info()?.budget_us)
    }

    /// Whether the session is open.
    #[getter]
    fn closed(&self) -> bool {
        self.open.is_none()
    }

    /// Solves a pose goal for end effector `chain` (the others free) and returns the answer.
    /// `tolerances`: ± per DoF in the goal frame (x, y, z in m, rx, ry, rz in rad; 0 exact,
    /// `math.inf` free); None: exact. `timeout` in seconds.
    #[pyo3(signature = (position, quaternion, tolerances = None, chain = 0, timeout = 0.01))]
    fn solve(
        &mut self,
        py: Python<'_>,
        position: &Bound<'_, PyAny>,
        quaternion: &Bound<'_, PyAny>,
        tolerances: Option<&Bound<'_, PyAny>>,
        chain: usize,
        timeout: f64,
    ) -> PyResult<Answer> {
        let position = floats::<3>("position", position)?;
        let quaternion = floats::<4>("quaternion", quaternion)?;
        let tol = match tolerances {
            None => [0.0; 6],
            Some(t) => floats::<6>("tolerances", t)?,
        };
        check_pose(&position, &quaternion)?;
        if tol.iter().any(|t| t.is_nan() || *t < 0.0) {
            return Err(PyValueError::new_err(
                "a tolerance is NaN or negative (0 is exact, math.inf free)",
            ));
        }
        let timeout = timeout_of(timeout)?;
        let info = self.info()?;
        let chains = info.robot.end_effectors.len();
        if chain >= chains {
            return Err(PyValueError::new_err(format!(
                "chain {chain}: the robot has {chains} end effector(s)"
            )));
        }
        let mut update = GoalUpdate::new(info.session, info.robot.joints.len() as u32);
        update.chains[chain] = ChainGoal::with_tolerances(position, quaternion, tol);
        self.send_update(&update)?;
        self.wait_answer(py, timeout)
    }

    /// Sends a full `Goal` and returns its answer.
    #[pyo3(signature = (goal, timeout = 0.01))]
    fn solve_goal(&mut self, py: Python<'_>, goal: &Goal, timeout: f64) -> PyResult<Answer> {
        let timeout = timeout_of(timeout)?;
        let update = self.update_of(goal)?;
        self.send_update(&update)?;
        self.wait_answer(py, timeout)
    }

    /// Streaming: sends a full `Goal` without waiting; returns its sequence number.
    fn send(&mut self, goal: &Goal) -> PyResult<u64> {
        let update = self.update_of(goal)?;
        self.send_update(&update)
    }

    /// Streaming: the answer to the update in flight if it has come, else None.
    fn poll(&mut self) -> PyResult<Option<Answer>> {
        if !self.in_flight {
            return Err(Error::new_err("no goal update is in flight"));
        }
        let chains = self.info()?.robot.end_effectors.len();
        match self.open_mut()?.session.poll() {
            Ok(Some(a)) => {
                self.in_flight = false;
                Ok(Some(Answer::new(&a, chains)))
            }
            Ok(None) => Ok(None),
            Err(e) => {
                self.in_flight = false;
                Err(to_py(e))
            }
        }
    }

    /// Streaming: waits for the answer to the update in flight (seconds).
    #[pyo3(signature = (timeout = 0.01))]
    fn wait(&mut self, py: Python<'_>, timeout: f64) -> PyResult<Answer> {
        let timeout = timeout_of(timeout)?;
        self.wait_answer(py, timeout)
    }

    /// Changes the session's tasks and settings together, between two ticks, or not at all.
    /// `weights`: task name -> weight (0 switches it off); `losses`: task name -> dict of
    /// `c`, `a1`, `a2`, `m`, `n`, `one_sided_width`; the rest are single settings. Task names:
    /// position, rotation, velocity, acceleration, jerk, manipulability, self_collision,
    /// look_at, joint, world_collision.
    #[pyo3(signature = (*, weights = None, losses = None, budget_us = None, solver = None,
        max_iterations = None, nominal_dt = None, max_dt = None, velocity_scale = None,
        look_at_cone = None, manipulability_goal = None))]
    #[allow(clippy::too_many_arguments)]
    fn configure(
        &self,
        weights: Option<&Bound<'_, PyDict>>,
        losses: Option<&Bound<'_, PyDict>>,
        budget_us: Option<f64>,
        solver: Option<&str>,
        max_iterations: Option<u32>,
        nominal_dt: Option<f64>,
        max_dt: Option<f64>,
        velocity_scale: Option<f64>,
        look_at_cone: Option<f64>,
        manipulability_goal: Option<f64>,
    ) -> PyResult<()> {
        use rangedik_client::protocol::Change;
        let mut changes = Vec::new();
        if let Some(weights) = weights {
            for (task, weight) in weights.iter() {
                changes.push(Change::Weight(
                    task_of(&task.extract::<String>()?)?,
                    weight.extract()?,
                ));
            }
        }
        if let Some(losses) = losses {
            for (task, params) in losses.iter() {
                let task = task_of(&task.extract::<String>()?)?;
                let p = params.cast::<PyDict>().map_err(|_| {
                    PyValueError::new_err(
                        "losses: each value is a dict of c, a1, a2, m, n, one_sided_width",
                    )
                })?;
                let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
                    p.get_item(key)?
                        .ok_or_else(|| PyValueError::new_err(format!("losses: missing {key:?}")))
                };
                changes.push(Change::Loss(
                    task,
                    LossParams {
                        c: get("c")?.extract()?,
                        a1: get("a1")?.extract()?,
                        a2: get("a2")?.extract()?,
                        m: get("m")?.extract()?,
                        n: get("n")?.extract()?,
                        one_sided_width: get("one_sided_width")?.extract()?,
                    },
                ));
            }
        }
        let scalars = [
            (budget_us, Change::BudgetMicros as fn(f64) -> Change),
            (nominal_dt, Change::NominalDt),
            (max_dt, Change::MaxDt),
            (velocity_scale, Change::VelocityScale),
            (look_at_cone, Change::LookAtCone),
            (manipulability_goal, Change::ManipulabilityGoal),
        ];
        changes.extend(scalars.into_iter().filter_map(|(v, f)| v.map(f)));
        if let Some(n) = max_iterations {
            changes.push(Change::MaxIterations(n));
        }
        if let Some(solver) = solver {
            changes.push(Change::Solver(match solver {
                "newton" => SolverChoice::Newton,
                "panoc" => SolverChoice::Panoc,
                _ => {
                    return Err(PyValueError::new_err(format!(
                        "solver must be \"newton\" or \"panoc\", not {solver:?}"
                    )))
                }
            }));
        }
        if changes.is_empty() {
            return Ok(());
        }
        self.open()?.session.configure(changes).map_err(to_py)
    }

    /// Restarts the session at rest at `q0`. Refused where a distance is below its limit,
    /// unless `too_close` is true: then the answers from there move the pair apart, flagged.
    #[pyo3(signature = (q0, too_close = false))]
    fn reset(&mut self, q0: Vec<f64>, too_close: bool) -> PyResult<()> {
        let dof = self.info()?.robot.joints.len();
        if q0.len() != dof {
            return Err(PyValueError::new_err(format!(
                "q0 has {} values; the robot has {dof} joints",
                q0.len()
            )));
        }
        self.in_flight = false;
        let session = &self.open()?.session;
        if too_close {
            session.reset_too_close(&q0).map_err(to_py)
        } else {
            session.reset(&q0).map_err(to_py)
        }
    }

    /// How waits wait for answers: "spin", "hybrid" (default) or "block".
    fn set_wait(&mut self, wait: &str) -> PyResult<()> {
        let wait = wait_of(wait)?;
        self.open_mut()?.session.set_wait(wait).map_err(to_py)
    }

    /// The newest telemetry sample (a dict), waiting up to `timeout` seconds for one (the
    /// daemon publishes about every 100 ms); None if none came.
    #[pyo3(signature = (timeout = 0.5))]
    fn telemetry<'py>(
        &mut self,
        py: Python<'py>,
        timeout: f64,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let deadline =
            std::time::Instant::now() + Duration::from_secs_f64(timeout.clamp(0.0, 60.0));
        let open = self.open_mut()?;
        if open.telemetry.is_none() {
            open.telemetry = Some(open.session.telemetry().map_err(to_py)?);
        }
        let reader = open.telemetry.as_ref().expect("subscribed above");
        let t = loop {
            if let Some(t) = reader.latest().map_err(to_py)? {
                break t;
            }
            if std::time::Instant::now() >= deadline {
                return Ok(None);
            }
            py.check_signals()?;
            std::thread::sleep(Duration::from_millis(5));
        };
        let d = PyDict::new(py);
        d.set_item("answers", t.answers)?;
        d.set_item("deadline_misses", t.deadline_misses)?;
        // Recorded events dropped by a recording daemon's full queue (0 when not recording).
        d.set_item("record_drops", t.record_drops)?;
        let counts = PyDict::new(py);
        for (status, count) in t.status_counts.iter().enumerate() {
            counts.set_item(status_name(status as u32), count)?;
        }
        d.set_item("status_counts", counts)?;
        d.set_item("latency_p50_ns", t.latency_p50_ns)?;
        d.set_item("latency_p99_ns", t.latency_p99_ns)?;
        d.set_item("latency_max_ns", t.latency_max_ns)?;
        let losses = PyDict::new(py);
        for ((name, _), loss) in TASK_NAMES.iter().zip(t.task_losses) {
            losses.set_item(name, loss)?;
        }
        d.set_item("task_losses", losses)?;
        Ok(Some(d))
    }

    /// Closes the session in the daemon (again, or with the daemon gone: nothing).
    fn close(&mut self) -> PyResult<()> {
        let Some(Open {
            telemetry,
            session,
            _client,
        }) = self.open.take()
        else {
            return Ok(());
        };
        self.in_flight = false;
        drop(telemetry);
        match session.close() {
            // A daemon that is gone took the session with it.
            Ok(()) | Err(rangedik_client::Error::NotServing(_)) => Ok(()),
            Err(e) => Err(to_py(e)),
        }
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    /// Closes the session; when an exception is already on its way out of the `with` block, a
    /// failure to close (the daemon gone) does not replace it.
    #[pyo3(signature = (exc_type, _exc, _tb))]
    fn __exit__(
        &mut self,
        exc_type: &Bound<'_, PyAny>,
        _exc: &Bound<'_, PyAny>,
        _tb: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let closed = self.close();
        if exc_type.is_none() {
            closed
        } else {
            Ok(())
        }
    }

    fn __repr__(&self) -> String {
        match &self.open {
            Some(o) => {
                let i = o.session.info();
                format!(
                    "rangedik.Session(robot={:?}, id={}, dof={})",
                    i.robot.name,
                    i.session,
                    i.robot.joints.len()
                )
            }
            None => "rangedik.Session [closed]".into(),
        }
    }
}

impl Session {
    fn update_of(&self, goal: &Goal) -> PyResult<GoalUpdate> {
        let info = self.info()?;
        let mut u = goal.update;
        u.session = info.session;
        u.dof = info.robot.joints.len() as u32;
        Ok(u)
    }
}

fn check_pose(position: &[f64; 3], quaternion: &[f64; 4]) -> PyResult<()> {
    if position.iter().chain(quaternion).any(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(
            "the position or quaternion has a NaN or infinite value",
        ));
    }
    Ok(())
}

/// A full goal: per end effector a pose with per-DoF ranges and preferred values, joint ranges,
/// a look-at target. The setters return the goal, so calls chain.
#[pyclass(module = "rangedik")]
#[derive(Clone)]
struct Goal {
    update: GoalUpdate,
}

#[pymethods]
impl Goal {
    #[new]
    fn new() -> Self {
        Self {
            update: GoalUpdate::new(0, 0),
        }
    }

    /// End effector `chain` at a pose, ± `tolerances` per DoF in the goal frame (None: exact).
    #[pyo3(signature = (chain, position, quaternion, tolerances = None))]
    fn pose<'py>(
        slf: PyRefMut<'py, Self>,
        chain: usize,
        position: &Bound<'_, PyAny>,
        quaternion: &Bound<'_, PyAny>,
        tolerances: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let tol = match tolerances {
            None => [0.0; 6],
            Some(t) => floats::<6>("tolerances", t)?,
        };
        if tol.iter().any(|t| t.is_nan() || *t < 0.0) {
            return Err(PyValueError::new_err("a tolerance is NaN or negative"));
        }
        let lower = tol.map(|t| -t);
        Self::ranges(
            slf,
            chain,
            position,
            quaternion,
            lower.to_vec(),
            tol.to_vec(),
            None,
        )
    }

    /// End effector `chain` at a pose with a range `[lower[i], upper[i]]` per DoF in the goal
    /// frame and optional preferred values (None or NaN entries: none).
    #[pyo3(signature = (chain, position, quaternion, lower, upper, preferred = None))]
    fn ranges<'py>(
        mut slf: PyRefMut<'py, Self>,
        chain: usize,
        position: &Bound<'_, PyAny>,
        quaternion: &Bound<'_, PyAny>,
        lower: Vec<f64>,
        upper: Vec<f64>,
        preferred: Option<Vec<f64>>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        if chain >= MAX_CHAINS {
            return Err(PyValueError::new_err(format!(
                "chain must be < {MAX_CHAINS}"
            )));
        }
        let position = floats::<3>("position", position)?;
        let quaternion = floats::<4>("quaternion", quaternion)?;
        check_pose(&position, &quaternion)?;
        let six = |what: &str, v: Vec<f64>| -> PyResult<[f64; 6]> {
            v.try_into()
                .map_err(|_| PyValueError::new_err(format!("{what} must have 6 values")))
        };
        slf.update.chains[chain] = ChainGoal {
            position,
            quaternion,
            lower: six("lower", lower)?,
            upper: six("upper", upper)?,
            preferred: six("preferred", preferred.unwrap_or(vec![f64::NAN; 6]))?,
            active: 1,
            reserved: [0; 7],
        };
        Ok(slf)
    }

    /// Leaves end effector `chain` free.
    fn free(mut slf: PyRefMut<'_, Self>, chain: usize) -> PyResult<PyRefMut<'_, Self>> {
        if chain >= MAX_CHAINS {
            return Err(PyValueError::new_err(format!(
                "chain must be < {MAX_CHAINS}"
            )));
        }
        slf.update.chains[chain] = ChainGoal::NONE;
        Ok(slf)
    }

    /// Joint `joint` within `[lower, upper]`, preferably at `preferred`.
    #[pyo3(signature = (joint, lower, upper, preferred = None))]
    fn joint_range(
        mut slf: PyRefMut<'_, Self>,
        joint: usize,
        lower: f64,
        upper: f64,
        preferred: Option<f64>,
    ) -> PyResult<PyRefMut<'_, Self>> {
        if joint >= MAX_DOF {
            return Err(PyValueError::new_err(format!("joint must be < {MAX_DOF}")));
        }
        let u = &mut slf.update;
        u.joint_mask |= 1 << joint;
        u.joint_lower[joint] = lower;
        u.joint_upper[joint] = upper;
        u.joint_preferred[joint] = preferred.unwrap_or(f64::NAN);
        Ok(slf)
    }

    /// Points the robot's camera at `target` (base frame, m); None clears it.
    #[pyo3(signature = (target))]
    fn look_at<'py>(
        mut slf: PyRefMut<'py, Self>,
        target: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        match target {
            Some(t) => {
                slf.update.look_at = floats::<3>("target", t)?;
                slf.update.flags |= FLAG_LOOK_AT;
            }
            None => slf.update.flags &= !FLAG_LOOK_AT,
        }
        Ok(slf)
    }

    /// The caller's timestamp (ns, any monotonic clock) the daemon takes the time step from;
    /// 0 (default): stamped when sent.
    #[getter]
    fn get_timestamp_ns(&self) -> u64 {
        self.update.timestamp_ns
    }

    #[setter]
    fn set_timestamp_ns(&mut self, t: u64) {
        self.update.timestamp_ns = t;
    }

    fn __repr__(&self) -> String {
        let active: Vec<_> = (0..MAX_CHAINS)
            .filter(|&c| self.update.chains[c].active != 0)
            .collect();
        format!(
            "rangedik.Goal(chains={active:?}, joint_mask={:#x}, look_at={})",
            self.update.joint_mask,
            self.update.flags & FLAG_LOOK_AT != 0
        )
    }
}

/// The daemon's answer to one goal.
#[pyclass(module = "rangedik", frozen)]
struct Answer {
    wire: WireAnswer,
    chains: usize,
}

impl Answer {
    fn new(wire: &WireAnswer, chains: usize) -> Self {
        Self {
            wire: *wire,
            chains: chains.min(MAX_CHAINS),
        }
    }
}

#[pymethods]
impl Answer {
    /// The joint targets (numpy float64, one per joint). Never NaN, always within the limits.
    #[getter]
    fn joints<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.wire.joints())
    }

    /// "converged", "iteration_cap", "budget", "rejected" or "numerical_failure".
    #[getter]
    fn status(&self) -> String {
        status_name(self.wire.status)
    }

    /// Receive-to-send time in the daemon (ns).
    #[getter]
    fn solve_time_ns(&self) -> u64 {
        self.wire.solve_time_ns
    }

    /// Per end effector: position (m) and rotation (rad) error per DoF in the goal frame
    /// (numpy, shape chains × 6).
    #[getter]
    fn pose_errors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self.wire.pose_errors[..self.chains]
            .iter()
            .map(|r| r.to_vec())
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| Error::new_err(e.to_string()))
    }

    /// Per end effector: which of its six DoF ranges hold.
    #[getter]
    fn goals_held(&self) -> Vec<[bool; 6]> {
        self.wire.goals_held[..self.chains]
            .iter()
            .map(|&bits| std::array::from_fn(|i| bits & (1 << i) != 0))
            .collect()
    }

    /// Why the daemon rejected the goal (e.g. "non_unit_quaternion"), or None.
    #[getter]
    fn error(&self) -> Option<String> {
        reject_name(self.wire.error)
    }

    /// Where the rejected input is (a chain, chain · 8 + DoF, or a joint).
    #[getter]
    fn error_detail(&self) -> u32 {
        self.wire.error_detail
    }

    /// The sequence number of the update this answers.
    #[getter]
    fn sequence(&self) -> u64 {
        self.wire.sequence
    }

    /// Solver iterations.
    #[getter]
    fn iterations(&self) -> u32 {
        self.wire.iterations
    }

    /// The objective's value at the answer (NaN when rejected).
    #[getter]
    fn loss(&self) -> f64 {
        self.wire.loss
    }

    /// True when the answer left after the session's latency budget.
    #[getter]
    fn deadline_missed(&self) -> bool {
        self.wire.deadline_missed != 0
    }

    /// Indices of the joints held at their velocity or acceleration bound this tick.
    #[getter]
    fn limited(&self) -> Vec<usize> {
        (0..MAX_DOF)
            .filter(|j| self.wire.limited & (1 << j) != 0)
            .collect()
    }

    /// True when the stream had paused and this tick restarted at rest.
    #[getter]
    fn paused(&self) -> bool {
        self.wire.flags & ANSWER_PAUSED != 0
    }

    /// The look-at angle (rad) at the answer; NaN without a look-at target.
    #[getter]
    fn look_at_angle(&self) -> f64 {
        self.wire.look_at_angle
    }

    /// The smallest robot–obstacle distance at the answer (m; negative: overlap); NaN when the
    /// daemon's world has no obstacles.
    #[getter]
    fn world_distance(&self) -> f64 {
        self.wire.world_distance
    }

    /// The smallest distance of a checked self-collision pair at the answer (m; negative:
    /// overlap); NaN when the robot has no checked pair.
    #[getter]
    fn self_distance(&self) -> f64 {
        self.wire.self_distance
    }

    /// True when `world_distance` is below the world's `min_distance` or `self_distance` below
    /// the robot's `self_collision.min_distance` (it was already that close: this answer moves
    /// the pair apart, never closer).
    #[getter]
    fn too_close(&self) -> bool {
        self.wire.flags & ANSWER_TOO_CLOSE != 0
    }

    /// True when a distance limit changed this answer.
    #[getter]
    fn distance_limited(&self) -> bool {
        self.wire.flags & ANSWER_DISTANCE_LIMITED != 0
    }

    fn __repr__(&self) -> String {
        format!(
            "rangedik.Answer(status={:?}, joints={:?}, solve_time_ns={})",
            self.status(),
            self.wire.joints(),
            self.wire.solve_time_ns
        )
    }
}

#[pymodule]
fn _rangedik(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Client>()?;
    m.add_class::<Session>()?;
    m.add_class::<Goal>()?;
    m.add_class::<Answer>()?;
    let py = m.py();
    m.add("Error", py.get_type::<Error>())?;
    m.add("NotServingError", py.get_type::<NotServingError>())?;
    m.add("TimeoutError", py.get_type::<TimeoutError>())?;
    m.add("RefusedError", py.get_type::<RefusedError>())?;
    m.add("ClosedError", py.get_type::<ClosedError>())?;
    m.add("TASKS", TASK_NAMES.map(|(n, _)| n).to_vec())?;
    Ok(())
}
