//! The `Goal` class: a full goal update built by chained setters.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use rangedik_client::protocol::{ChainGoal, GoalUpdate, FLAG_LOOK_AT, MAX_CHAINS, MAX_DOF};

use crate::args::{check_pose, floats};

/// A full goal: per end effector a pose with per-DoF ranges and preferred values, joint ranges,
/// a look-at target. The setters return the goal, so calls chain.
#[pyclass(module = "rangedik")]
#[derive(Clone)]
pub(crate) struct Goal {
    pub(crate) update: GoalUpdate,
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
