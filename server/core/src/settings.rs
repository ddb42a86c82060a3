//! Settings of the solver core and their validation: the table of task kinds, loss parameters
//! `Ω`, task weights and solver limits.
//!
//! This module imports nothing else of the crate: the robot config, the objective, the solver,
//! the daemon and the evaluation all read it, and it reads none of them.
//!
//! [`TaskKind`] is the one table of task kinds: its order is the order of the per-task arrays
//! ([`PerTask`]: weights, loss parameters, the per-task loss breakdown), of the telemetry's
//! `task_losses` and of the wire protocol's `Task` (checked where the daemon converts it), and its
//! names are the config keys (`tasks.weights.<name>`, `tasks.losses.<name>`).

use std::fmt;
use std::ops::{Index, IndexMut};
use std::time::Duration;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// An invalid setting: its key (as written in a config file), its value and what is wrong.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{key} = {value}: {why}")]
pub struct SettingsError {
    /// The key, e.g. `tasks.weights.position`.
    pub key: String,
    /// The offending value, as written.
    pub value: String,
    /// What is wrong with it.
    pub why: String,
}

impl SettingsError {
    fn new(key: impl Into<String>, value: impl fmt::Display, why: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            value: value.to_string(),
            why: why.into(),
        }
    }
}

/// A loss parameter out of its domain. `Copy`: it is also the answer to a run-time change.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
#[error("loss parameter {name} = {value} is out of range")]
pub struct ParamError {
    /// The parameter's name (`c`, `a1`, `a2`, `m`, `n`, `one_sided_width`).
    pub name: &'static str,
    /// Its value.
    pub value: f64,
}

/// Parameters `Ω` shared by the loss functions (§IV-A, §IV-B).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LossParams {
    /// Gaussian spread `c` (task units).
    pub c: f64,
    /// Wall height `a1`.
    pub a1: f64,
    /// Polynomial severity `a2`.
    pub a2: f64,
    /// Polynomial degree `m` (even, ≥ 2).
    pub m: i32,
    /// Wall steepness `n` (even, ≥ 2).
    pub n: i32,
    /// Half-width `s` of the wall region of a one-sided range (task units).
    pub one_sided_width: f64,
}

impl Default for LossParams {
    fn default() -> Self {
        Self::GROOVE
    }
}

impl LossParams {
    /// The Groove defaults of the authors' code: `c = 0.1`, `a2 = 10`, `m = 2`.
    pub const GROOVE: Self = Self {
        c: 0.1,
        a1: 10.0,
        a2: 10.0,
        m: 2,
        n: 20,
        one_sided_width: 0.05,
    };

    /// Checks the parameters; the error names the bad one.
    pub fn validate(&self) -> Result<(), ParamError> {
        let bad = |name, value| Err(ParamError { name, value });
        for (name, v) in [("c", self.c), ("one_sided_width", self.one_sided_width)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(name, v);
            }
        }
        for (name, v) in [("a1", self.a1), ("a2", self.a2)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(name, v);
            }
        }
        for (name, v) in [("m", self.m), ("n", self.n)] {
            if v < 2 || v % 2 != 0 || v > 64 {
                return bad(name, f64::from(v));
            }
        }
        Ok(())
    }

    /// The wall location `b`, from `1 − exp(−1/bⁿ) = 0.95` (95 % of the wall height at the bounds).
    #[inline]
    pub fn b(&self) -> f64 {
        static TABLE: std::sync::OnceLock<[f64; 33]> = std::sync::OnceLock::new();
        let table = TABLE.get_or_init(|| {
            let mut t = [0.0; 33];
            for (k, b) in t.iter_mut().enumerate().skip(1) {
                *b = wall_location(2 * k as i32);
            }
            t
        });
        match self.n {
            2..=64 if self.n % 2 == 0 => table[(self.n / 2) as usize],
            n => wall_location(n),
        }
    }
}

/// `b` such that `1 − exp(−1/bⁿ) = 0.95`.
pub fn wall_location(n: i32) -> f64 {
    (1.0 / 20f64.ln()).powf(1.0 / f64::from(n))
}

/// The pose tasks' Groove: the authors' with a spread `c` of 0.01 (m or rad) instead of 0.1 and a
/// polynomial severity `a2` of 30 instead of 10.
const POSE_GROOVE: LossParams = LossParams {
    c: 0.01,
    a2: 30.0,
    ..LossParams::GROOVE
};

/// Declares [`TaskKind`] from one table: variant, config name, default weight, default loss
/// parameters, documentation.
macro_rules! task_table {
    ($($kind:ident, $name:literal, $weight:expr, $loss:expr, $doc:literal;)*) => {
        /// A kind of task (§IV-C). The order is that of every per-task array and of the wire
        /// protocol's `Task`.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum TaskKind {
            $(#[doc = $doc] $kind,)*
        }

        impl TaskKind {
            /// Every kind, in table order.
            pub const ALL: [TaskKind; [$($name),*].len()] = [$(TaskKind::$kind),*];
            /// How many kinds there are.
            pub const COUNT: usize = Self::ALL.len();

            /// The config key (`tasks.weights.<name>`).
            pub const fn name(self) -> &'static str {
                match self {
                    $(TaskKind::$kind => $name,)*
                }
            }

            /// The default weight `w`.
            pub fn default_weight(self) -> f64 {
                match self {
                    $(TaskKind::$kind => $weight,)*
                }
            }

            /// The default loss parameters `Ω`.
            pub fn default_loss(self) -> LossParams {
                match self {
                    $(TaskKind::$kind => $loss,)*
                }
            }
        }
    };
}

// The authors' starting weights (docs/tuning.md has ours); Groove loss parameters
// except where a task's scale differs. The pose Grooves are ten times narrower than the authors'
// (c = 0.01 m and 0.01 rad): near the goal that makes them 100× stiffer against the smoothness
// terms, so a moving goal is followed within micrometres. Beyond a few c the narrow Gaussian no
// longer pulls, so the polynomial is made 3× steeper to keep a goal centimetres away drawing the
// robot in as fast as before (docs/tuning.md has the trade-off measured).
task_table! {
    Position, "position", 50.0, POSE_GROOVE,
        "End-effector position, per DoF in the goal frame (m).";
    Rotation, "rotation", 10.0, POSE_GROOVE,
        "End-effector rotation, per DoF in the goal frame (rad).";
    Velocity, "velocity", 0.7, LossParams::GROOVE,
        "Joint velocity, per joint, scored as the per-tick difference `v·dt` (rad or m).";
    Acceleration, "acceleration", 0.5, LossParams::GROOVE,
        "Joint acceleration, per joint, scored as `a·dt²`.";
    Jerk, "jerk", 0.3, LossParams::GROOVE,
        "Joint jerk, per joint, scored as `j·dt³`.";
    // The authors' manipulability Groove is wide and shallow: c = 0.5, a2 = 0.1.
    Manipulability, "manipulability", 1.0, LossParams { c: 0.5, a2: 0.1, ..LossParams::GROOVE },
        "Yoshikawa manipulability, per chain of 6 or more joints.";
    SelfCollision, "self_collision", 0.01,
        LossParams { one_sided_width: 0.05, ..LossParams::GROOVE },
        "Self-collision: the distance of each checked capsule pair (m), per pair.";
    LookAt, "look_at", 5.0, LossParams::GROOVE,
        "Look-at: the angle between the camera axis and the target (rad).";
    Joint, "joint", 1.0, LossParams { one_sided_width: 0.1, ..LossParams::GROOVE },
        "Joint-space ranges, per joint (rad or m).";
    // Ours (the reference code has it commented out): as self-collision, but with the position
    // task's weight and a wall 2 cm wide, so that it holds against the pose Grooves pulling the
    // robot into an obstacle (docs/world.md has what it does against pose
    // ranges that run through one).
    WorldCollision, "world_collision", WORLD_COLLISION_WEIGHT,
        LossParams { one_sided_width: 0.02, ..LossParams::GROOVE },
        "World collision: the distance of each moving robot capsule to each obstacle (m).";
}

/// The world-collision task's default weight.
const WORLD_COLLISION_WEIGHT: f64 = 50.0;

impl TaskKind {
    /// The kind of this config name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Its position in the table (and in every per-task array).
    pub const fn index(self) -> usize {
        self as usize
    }
}

/// One value per task kind, indexed by [`TaskKind`]: the weights, the loss parameters, the
/// per-task loss breakdown. Serialised as a map from task name to value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PerTask<T>(pub [T; TaskKind::COUNT]);

impl<T> PerTask<T> {
    /// One value per kind from `f`.
    pub fn from_fn(mut f: impl FnMut(TaskKind) -> T) -> Self {
        Self(std::array::from_fn(|i| f(TaskKind::ALL[i])))
    }

    /// `(kind, value)` in table order.
    pub fn iter(&self) -> impl Iterator<Item = (TaskKind, &T)> {
        TaskKind::ALL.into_iter().zip(&self.0)
    }
}

impl<T: Default> Default for PerTask<T> {
    fn default() -> Self {
        Self::from_fn(|_| T::default())
    }
}

impl<T> Index<TaskKind> for PerTask<T> {
    type Output = T;
    #[inline]
    fn index(&self, kind: TaskKind) -> &T {
        &self.0[kind as usize]
    }
}

impl<T> IndexMut<TaskKind> for PerTask<T> {
    #[inline]
    fn index_mut(&mut self, kind: TaskKind) -> &mut T {
        &mut self.0[kind as usize]
    }
}

impl PerTask<f64> {
    /// The sum over all kinds.
    pub fn total(&self) -> f64 {
        self.0.iter().sum()
    }
}

impl<T: Serialize> Serialize for PerTask<T> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(TaskKind::COUNT))?;
        for (kind, value) in self.iter() {
            map.serialize_entry(kind.name(), value)?;
        }
        map.end()
    }
}

/// The names of every task kind, for serde's "expected one of" messages.
const TASK_NAMES: [&str; TaskKind::COUNT] = {
    let mut names = [""; TaskKind::COUNT];
    let mut i = 0;
    while i < TaskKind::COUNT {
        names[i] = TaskKind::ALL[i].name();
        i += 1;
    }
    names
};

/// Deserialises a map from task names to `V`, each entry applied onto the kind's default by
/// `apply`; unknown names are errors.
fn deserialize_per_task<'de, D, T, V>(
    deserializer: D,
    defaults: PerTask<T>,
    apply: fn(&mut T, V),
) -> Result<PerTask<T>, D::Error>
where
    D: Deserializer<'de>,
    V: Deserialize<'de>,
{
    struct PerTaskVisitor<T, V> {
        values: PerTask<T>,
        apply: fn(&mut T, V),
    }
    impl<'de, T, V: Deserialize<'de>> Visitor<'de> for PerTaskVisitor<T, V> {
        type Value = PerTask<T>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a table keyed by task name")
        }
        fn visit_map<A: MapAccess<'de>>(mut self, mut map: A) -> Result<Self::Value, A::Error> {
            while let Some(key) = map.next_key::<String>()? {
                let kind = TaskKind::from_name(&key)
                    .ok_or_else(|| de::Error::unknown_field(&key, &TASK_NAMES))?;
                (self.apply)(&mut self.values[kind], map.next_value()?);
            }
            Ok(self.values)
        }
    }
    deserializer.deserialize_map(PerTaskVisitor {
        values: defaults,
        apply,
    })
}

/// Loss parameters as a config writes them: the keys given replace the task's defaults.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LossPatch {
    c: Option<f64>,
    a1: Option<f64>,
    a2: Option<f64>,
    m: Option<i32>,
    n: Option<i32>,
    one_sided_width: Option<f64>,
}

fn apply_loss_patch(p: &mut LossParams, patch: LossPatch) {
    p.c = patch.c.unwrap_or(p.c);
    p.a1 = patch.a1.unwrap_or(p.a1);
    p.a2 = patch.a2.unwrap_or(p.a2);
    p.m = patch.m.unwrap_or(p.m);
    p.n = patch.n.unwrap_or(p.n);
    p.one_sided_width = patch.one_sided_width.unwrap_or(p.one_sided_width);
}

fn deserialize_weights<'de, D: Deserializer<'de>>(d: D) -> Result<PerTask<f64>, D::Error> {
    deserialize_per_task(d, PerTask::from_fn(TaskKind::default_weight), |w, v| *w = v)
}

fn deserialize_losses<'de, D: Deserializer<'de>>(d: D) -> Result<PerTask<LossParams>, D::Error> {
    deserialize_per_task(
        d,
        PerTask::from_fn(TaskKind::default_loss),
        apply_loss_patch,
    )
}

/// The per-task losses `Σ w f` at a configuration, for telemetry and tests.
pub type TaskLosses = PerTask<f64>;

/// Which tasks run, with what weights and loss parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskSettings {
    /// Weights `w`: pose per DoF, smoothness and joint ranges per joint, manipulability per
    /// chain, self-collision per pair. 0 turns a task off.
    #[serde(deserialize_with = "deserialize_weights")]
    pub weights: PerTask<f64>,
    /// Loss parameters `Ω`; a config's `[tasks.losses.<name>]` replaces the keys it gives.
    #[serde(deserialize_with = "deserialize_losses")]
    pub losses: PerTask<LossParams>,
    /// The time step (s) assumed when none is known yet (the first tick after a reset).
    pub nominal_dt: f64,
    /// The manipulability task's goal value (the paper's Groove at 1, i.e. "more").
    pub manipulability_goal: f64,
    /// The look-at task's cone half-angle (rad); 0 makes it a specific goal.
    pub look_at_cone: f64,
    /// The share of each joint's URDF `<limit velocity>` that answers may use, in (0, 1]: the
    /// hard velocity bound `v̄` of every tick, and the range of the soft velocity task.
    pub velocity_scale: f64,
    /// The longest time step (s) taken as a continuing stream; a longer one is a pause: the
    /// motion restarts at rest at the last answer, over the nominal time step. 0: four times
    /// `nominal_dt`.
    pub max_dt: f64,
}

impl Default for TaskSettings {
    fn default() -> Self {
        Self {
            weights: PerTask::from_fn(TaskKind::default_weight),
            losses: PerTask::from_fn(TaskKind::default_loss),
            nominal_dt: 1.0 / 30.0,
            manipulability_goal: 1.0,
            look_at_cone: 0.2,
            velocity_scale: 1.0,
            max_dt: 0.0,
        }
    }
}

impl TaskSettings {
    /// Checks every value; the error's key is as in a robot config (`tasks.…`).
    pub fn validate(&self) -> Result<(), SettingsError> {
        for (kind, &w) in self.weights.iter() {
            if !(w.is_finite() && w >= 0.0) {
                let key = format!("tasks.weights.{}", kind.name());
                return Err(SettingsError::new(key, w, "must be finite and ≥ 0"));
            }
        }
        for (kind, p) in self.losses.iter() {
            if let Err(e) = p.validate() {
                let key = format!("tasks.losses.{}", kind.name());
                return Err(SettingsError::new(key, format!("{p:?}"), e.to_string()));
            }
        }
        if !(self.nominal_dt.is_finite() && self.nominal_dt > 0.0) {
            let why = "must be positive";
            return Err(SettingsError::new("tasks.nominal_dt", self.nominal_dt, why));
        }
        if !self.manipulability_goal.is_finite() {
            let (key, v) = ("tasks.manipulability_goal", self.manipulability_goal);
            return Err(SettingsError::new(key, v, "must be finite"));
        }
        let cone = self.look_at_cone;
        if !(cone.is_finite() && (0.0..std::f64::consts::PI).contains(&cone)) {
            return Err(SettingsError::new(
                "tasks.look_at_cone",
                cone,
                "must be in [0, π)",
            ));
        }
        let scale = self.velocity_scale;
        if !(scale > 0.0 && scale <= 1.0) {
            return Err(SettingsError::new(
                "tasks.velocity_scale",
                scale,
                "must be in (0, 1]",
            ));
        }
        let max_dt = self.max_dt;
        if !(max_dt.is_finite() && max_dt >= 0.0) {
            let why = "must be finite and ≥ 0 (0: four times nominal_dt)";
            return Err(SettingsError::new("tasks.max_dt", max_dt, why));
        }
        if max_dt > 0.0 && max_dt < self.nominal_dt {
            let why = format!("must be at least nominal_dt ({} s)", self.nominal_dt);
            return Err(SettingsError::new("tasks.max_dt", max_dt, why));
        }
        Ok(())
    }

    /// The longest time step taken as a continuing stream (see [`Self::max_dt`]).
    pub fn pause_after(&self) -> f64 {
        if self.max_dt > 0.0 {
            self.max_dt
        } else {
            4.0 * self.nominal_dt
        }
    }
}

/// Which optimizer solves each tick (`newton` or `panoc` in configs and on the command line).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum SolverMethod {
    /// Projected Gauss–Newton: Newton steps on the loss-curvature model of the Hessian over the
    /// joints not held at a bound, with a projected Armijo line search.
    Newton,
    /// PANOC (optimization_engine): L-BFGS directions on the gradient alone, as in the paper's
    /// prototype.
    Panoc,
}

/// The most PANOC solves per tick (see [`SolverSettings::gradient_tolerance`]).
pub const MAX_RESTARTS: usize = 3;

/// Solver limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSettings {
    /// The optimizer.
    pub method: SolverMethod,
    /// Newton: converged when the largest joint step of a Newton step is below this (rad or m).
    pub step_tolerance: f64,
    /// Newton: a Newton step whose largest joint move is below this ends the solve, its end
    /// checked by the objective's value alone (no derivatives there); 0: every step's end gets
    /// the derivatives, until a step is below `step_tolerance` (rad or m).
    pub final_step: f64,
    /// PANOC only: its tolerance on ‖γ · fixed-point residual‖.
    pub tolerance: f64,
    /// Iteration cap per tick.
    pub max_iterations: usize,
    /// Time budget per tick in µs (0: none). The best iterate found in time is returned.
    pub time_budget_us: f64,
    /// PANOC only: L-BFGS memory length.
    pub lbfgs_memory: usize,
    /// PANOC only: it is restarted (up to [`MAX_RESTARTS`] solves a tick) while the unit-step
    /// projected gradient `‖q − Π(q − ∇F)‖` is above this.
    pub gradient_tolerance: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        Self {
            method: SolverMethod::Newton,
            step_tolerance: 1e-7,
            final_step: 5e-5,
            tolerance: 1e-6,
            max_iterations: 100,
            time_budget_us: 0.0,
            lbfgs_memory: 5,
            gradient_tolerance: 1e-2,
        }
    }
}

impl SolverSettings {
    /// Checks every value; the error's key is as in a robot config (`solver.…`).
    pub fn validate(&self) -> Result<(), SettingsError> {
        for (key, v) in [
            ("solver.tolerance", self.tolerance),
            ("solver.step_tolerance", self.step_tolerance),
            ("solver.gradient_tolerance", self.gradient_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SettingsError::new(key, v, "must be positive"));
            }
        }
        if self.max_iterations == 0 {
            return Err(SettingsError::new(
                "solver.max_iterations",
                0,
                "must be at least 1",
            ));
        }
        if !(self.final_step.is_finite() && self.final_step >= 0.0) {
            let why = "must be finite and ≥ 0";
            return Err(SettingsError::new(
                "solver.final_step",
                self.final_step,
                why,
            ));
        }
        let budget = self.time_budget_us;
        if !(budget.is_finite() && budget >= 0.0) {
            let why = "must be finite and ≥ 0";
            return Err(SettingsError::new("solver.time_budget_us", budget, why));
        }
        if !(1..=64).contains(&self.lbfgs_memory) {
            let (key, v) = ("solver.lbfgs_memory", self.lbfgs_memory);
            return Err(SettingsError::new(key, v, "must be in 1..=64"));
        }
        Ok(())
    }

    /// The time budget, if any.
    pub fn budget(&self) -> Option<Duration> {
        (self.time_budget_us > 0.0).then(|| Duration::from_secs_f64(self.time_budget_us * 1e-6))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_index_order_with_unique_names() {
        for (i, kind) in TaskKind::ALL.into_iter().enumerate() {
            assert_eq!(kind.index(), i);
            assert_eq!(TaskKind::from_name(kind.name()), Some(kind));
            assert!(kind.default_loss().validate().is_ok(), "{kind:?}");
        }
        assert_eq!(TASK_NAMES.len(), TaskKind::COUNT);
    }

    #[test]
    fn a_partial_loss_table_keeps_the_tasks_other_defaults() {
        #[derive(Deserialize)]
        struct File {
            tasks: TaskSettings,
        }
        let text = "[tasks.weights]\njerk = 2.0\n[tasks.losses.manipulability]\nn = 4\n";
        let file: File = toml::from_str(text).unwrap();
        let t = file.tasks;
        assert_eq!(t.weights[TaskKind::Jerk], 2.0);
        assert_eq!(t.weights[TaskKind::Position], 50.0);
        let m = t.losses[TaskKind::Manipulability];
        assert_eq!((m.n, m.c, m.a2), (4, 0.5, 0.1));
        let err = toml::from_str::<File>("[tasks.weights]\nposiiton = 1.0\n")
            .err()
            .unwrap();
        assert!(
            err.to_string().contains("unknown field `posiiton`"),
            "{err}"
        );
        let err = toml::from_str::<File>("[tasks.losses.jerk]\nq = 1\n")
            .err()
            .unwrap();
        assert!(err.to_string().contains("unknown field `q`"), "{err}");
    }

    #[test]
    fn validation_names_the_key() {
        let mut t = TaskSettings::default();
        t.weights[TaskKind::LookAt] = -1.0;
        assert_eq!(t.validate().unwrap_err().key, "tasks.weights.look_at");
        let mut t = TaskSettings::default();
        t.losses[TaskKind::Jerk].n = 3;
        let e = t.validate().unwrap_err();
        assert_eq!(e.key, "tasks.losses.jerk");
        assert!(e.why.contains("n = 3"), "{e}");
        let s = SolverSettings {
            lbfgs_memory: 0,
            ..SolverSettings::default()
        };
        assert_eq!(s.validate().unwrap_err().key, "solver.lbfgs_memory");
    }
}
