//! The `Client` class: the connection to the daemon, the sessions it opens and the daemon's
//! collision world.

use std::rc::Rc;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::args::{floats, quaternion_or_identity};
use crate::errors::{to_py, ClosedError};
use crate::session::Session;

/// A connection to the daemon serving under `prefix`.
#[pyclass(module = "rangedik", unsendable)]
pub(crate) struct Client {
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
        Ok(Session::opened(session, rc))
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
