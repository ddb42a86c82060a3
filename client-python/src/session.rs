//! The `Session` class: one robot's session in the daemon, its goals, answers, settings and
//! telemetry.

use std::rc::Rc;
use std::time::Duration;

use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rangedik_client::protocol::{ChainGoal, GoalUpdate, LossParams, SolverChoice};

use crate::answer::Answer;
use crate::args::{check_pose, floats, task_of, timeout_of, wait_of};
use crate::errors::{to_py, ClosedError, Error};
use crate::goal::Goal;
use crate::telemetry;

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
pub(crate) struct Session {
    open: Option<Open>,
    in_flight: bool,
}

impl Session {
    /// A session just opened on `client`, which it keeps until it closes.
    pub(crate) fn opened(
        session: rangedik_client::Session<'static>,
        client: Rc<rangedik_client::Client>,
    ) -> Self {
        Self {
            open: Some(Open {
                telemetry: None,
                session,
                _client: client,
            }),
            in_flight: false,
        }
    }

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

    /// The newest telemetry sample (a dict), waiting up to `timeout` seconds for one; None if
    /// none came. The daemon publishes one per 100 ms of answered ticks, and the first call
    /// subscribes: samples come from the ticks after it (call it once before streaming).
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
        match telemetry::latest_by(py, reader, deadline)? {
            Some(t) => Ok(Some(telemetry::dict_of(py, &t)?)),
            None => Ok(None),
        }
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
