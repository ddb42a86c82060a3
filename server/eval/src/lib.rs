//! `rangedik eval`: the paper's evaluation (§V) reproduced — four applications × robots × three
//! methods over seeds, with the paper's metrics, tables and plots.
//!
//! - [`apps`]: the four applications as seeded goal streams with Table I's tolerances;
//! - [`scene`]: where they are placed for each robot;
//! - [`baseline`]: the TRAC-IK-style comparison, Eq. 13's error mapping in a DLS loop;
//! - [`metrics`]: §V-F's metrics from the joint trajectories;
//! - [`report`] and [`plots`]: Markdown, CSV and SVG output.
//!
//! Every method starts each run at rest at the same configuration: an exact IK solution of the
//! path's first pose, found from the robot's `q0`.

pub mod apps;
pub mod baseline;
pub mod metrics;
pub mod obstacles;
pub mod plots;
pub mod report;
pub mod scene;
pub mod stream;
pub mod track;

use std::time::Instant;

use thiserror::Error;

use crate::stream::GoalRow;
use rangedik_core::goals::PoseGoal;
use rangedik_core::model::MAX_DOF;

use apps::{generate, App, AppPath, Rng, RATE_HZ};
use baseline::{DlsIk, DlsSettings};
use metrics::{measure, Bounds, RunMetrics};
use scene::Scene;

/// A compared method (§V-B).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Method {
    /// Our motion generator with the tolerances as ranged-goal tasks.
    RangedIk,
    /// The same solver and weights with every pose DoF a specific goal (tolerances ignored).
    RelaxedIk,
    /// Eq. 13's discontinuous error mapping in a damped-least-squares IK, run to convergence.
    Eq13Dls,
}

impl Method {
    /// All three, in the paper's order.
    pub const ALL: [Self; 3] = [Self::RangedIk, Self::RelaxedIk, Self::Eq13Dls];

    /// Its name in tables.
    pub fn name(self) -> &'static str {
        match self {
            Self::RangedIk => "RangedIK",
            Self::RelaxedIk => "RelaxedIK mode",
            Self::Eq13Dls => "Eq. 13 DLS (TRAC-IK-style)",
        }
    }

    /// Its key in CSV files.
    pub fn key(self) -> &'static str {
        match self {
            Self::RangedIk => "rangedik",
            Self::RelaxedIk => "relaxedik",
            Self::Eq13Dls => "eq13_dls",
        }
    }
}

/// Why an evaluation could not run.
#[derive(Debug, Error)]
pub enum EvalError {
    /// A path's first pose has no exact IK solution from the robot's `q0`.
    #[error(
        "{robot} {app} seed {seed}: the path's first pose is unreachable (IK residual {residual:.3e}); move the scene's board or cubes into the workspace"
    )]
    Unreachable {
        /// The robot.
        robot: String,
        /// The application.
        app: &'static str,
        /// The seed.
        seed: u64,
        /// The best residual found.
        residual: f64,
    },
    /// An output file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A plot could not be drawn.
    #[error("plot {path}: {message}")]
    Plot {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalSettings {
    /// Seeds, one run per application and method each.
    pub seeds: Vec<u64>,
    /// Goal poses per application run (the paper: 2,000). Shorter runs are the first `poses`
    /// of the 2,000-pose path, so they move at the same speed.
    pub poses: usize,
    /// Applications.
    pub apps: Vec<App>,
    /// Methods.
    pub methods: Vec<Method>,
}

/// The paper's path length.
pub const FULL_POSES: usize = 2000;

impl EvalSettings {
    /// The full benchmark: 10 seeds, 2,000 poses, all applications and methods.
    pub fn full() -> Self {
        Self {
            seeds: (0..10).collect(),
            poses: FULL_POSES,
            apps: App::ALL.to_vec(),
            methods: Method::ALL.to_vec(),
        }
    }

    /// CI's quick mode: 1 seed, 300 poses per application.
    pub fn quick() -> Self {
        Self {
            seeds: vec![0],
            poses: 300,
            ..Self::full()
        }
    }
}

/// One run: a robot, an application, a seed and a method.
#[derive(Clone, Debug)]
pub struct Run {
    /// The robot's name.
    pub robot: String,
    /// The application.
    pub app: App,
    /// The seed.
    pub seed: u64,
    /// The method.
    pub method: Method,
    /// The whiteboard's facing angle, for board applications (rad).
    pub facing: Option<f64>,
    /// The metrics.
    pub metrics: RunMetrics,
    /// Per-tick solve times (µs).
    pub solve_us: Vec<f64>,
    /// Per-tick joint jerk norm (rad/s³).
    pub jerk_trace: Vec<f64>,
    /// The joint trajectory (one configuration per tick; the first `dof` values are used).
    pub trajectory: Vec<[f64; MAX_DOF]>,
    /// Ticks the method rejected its input or failed numerically (kept the previous solution).
    pub failures: usize,
}

/// An exact IK solution of the path's first pose from the robot's `q0` (then from a few
/// deterministic perturbations of it), the first that keeps the self-collision limit, or if
/// none of 16 does, the clearest: the start configuration shared by all methods (RangedIK's
/// runs then start too close, and move the pair apart).
pub fn start_configuration(scene: &Scene, path: &AppPath) -> Result<Vec<f64>, EvalError> {
    let robot = &scene.robot;
    let (p, q, _) = path.rows[0].chains[0];
    let goal = PoseGoal::with_tolerances(0, p, q, [0.0; 6]).expect("generated goals are valid");
    let settings = DlsSettings {
        max_iterations: 2000,
        ..DlsSettings::default()
    };
    let mut ik = DlsIk::new(robot.model.clone(), 0, settings);
    let mut rng = Rng::new(path.seed);
    let mut best = f64::INFINITY;
    let mut clearest: Option<(f64, Vec<f64>)> = None;
    for attempt in 0..16 {
        let mut seed_q = robot.q0.clone();
        if attempt > 0 {
            for v in &mut seed_q {
                *v += rng.uniform(-0.5, 0.5);
            }
        }
        let out = ik.solve(&mut seed_q, &goal, &[0.0; 6]);
        if out.converged {
            let m = robot.clearance_at(&seed_q, &rangedik_core::world::World::default());
            if m.holds {
                return Ok(seed_q);
            }
            if clearest.as_ref().is_none_or(|(d, _)| m.own > *d) {
                clearest = Some((m.own, seed_q));
            }
            continue;
        }
        best = best.min(out.residual);
    }
    if let Some((_, q)) = clearest {
        return Ok(q);
    }
    Err(EvalError::Unreachable {
        robot: robot.name.clone(),
        app: path.app.name(),
        seed: path.seed,
        residual: best,
    })
}

/// Runs `method` over `path` from `q_start`.
pub fn run_method(scene: &Scene, method: Method, path: &AppPath, q_start: &[f64]) -> Run {
    let robot = &scene.robot;
    let mut trajectory = Vec::with_capacity(path.rows.len());
    let mut solve_us = Vec::with_capacity(path.rows.len());
    let mut failures = 0;
    let mut limited_ticks = 0;
    match method {
        Method::RangedIk | Method::RelaxedIk => {
            let rows: Vec<GoalRow> = if method == Method::RelaxedIk {
                path.rows
                    .iter()
                    .map(|r| {
                        let mut r = *r;
                        r.chains[0].2 = [0.0; 6];
                        r
                    })
                    .collect()
            } else {
                path.rows.clone()
            };
            let mut generator = robot.motion_generator();
            generator
                .reset_too_close(q_start)
                .expect("the start configuration is within the joint limits");
            for r in track::track(&mut generator, &rows) {
                if r.rejection.is_some()
                    || r.answer.status == rangedik_core::solver::Status::NumericalFailure
                {
                    failures += 1;
                }
                trajectory.push(r.answer.q);
                solve_us.push(r.answer.solve_time.as_secs_f64() * 1e6);
                limited_ticks += usize::from(r.answer.limited != 0);
            }
        }
        Method::Eq13Dls => {
            (trajectory, solve_us, failures) = dls_trajectory(scene, path, q_start);
        }
    }
    let dt = 1.0 / RATE_HZ;
    // The bounds the motion generator works to; the baseline is measured against the same.
    let scale = robot.tasks.velocity_scale;
    let velocity: Vec<f64> = robot
        .model
        .vars
        .iter()
        .map(|v| v.velocity * scale)
        .collect();
    let bounds = Bounds {
        velocity: &velocity,
        acceleration: &robot.acceleration_limits,
    };
    let (mut metrics, jerk_trace) = measure(
        &robot.model,
        &path.rows,
        q_start,
        &trajectory,
        &solve_us,
        dt,
        bounds,
    );
    metrics.limited_ticks = limited_ticks;
    Run {
        robot: robot.name.clone(),
        app: path.app,
        seed: path.seed,
        method,
        facing: path.facing,
        metrics,
        solve_us,
        jerk_trace,
        trajectory,
        failures,
    }
}

/// The Eq. 13 DLS baseline over `path` from `q_start`: the joint trajectory, the solve time per
/// tick (µs) and the ticks it did not converge.
pub fn dls_trajectory(
    scene: &Scene,
    path: &AppPath,
    q_start: &[f64],
) -> (Vec<[f64; MAX_DOF]>, Vec<f64>, usize) {
    let robot = &scene.robot;
    let n = robot.model.dof();
    let mut ik = DlsIk::new(robot.model.clone(), 0, DlsSettings::default());
    let mut q = [0.0; MAX_DOF];
    q[..n].copy_from_slice(q_start);
    let (mut trajectory, mut solve_us, mut failures) = (
        Vec::with_capacity(path.rows.len()),
        Vec::with_capacity(path.rows.len()),
        0,
    );
    for row in &path.rows {
        let (p, quat, tol) = row.chains[0];
        let start = Instant::now();
        let goal =
            PoseGoal::with_tolerances(0, p, quat, [0.0; 6]).expect("generated goals are valid");
        let out = ik.solve(&mut q[..n], &goal, &tol);
        solve_us.push(start.elapsed().as_secs_f64() * 1e6);
        failures += usize::from(!out.converged);
        trajectory.push(q);
    }
    (trajectory, solve_us, failures)
}

/// Progress of a long evaluation.
#[derive(Clone, Copy, Debug)]
pub struct Progress<'a> {
    /// Runs finished.
    pub done: usize,
    /// Runs in all.
    pub total: usize,
    /// The run just finished.
    pub run: &'a Run,
    /// Seconds since the start.
    pub elapsed: f64,
}

/// Runs every scene × application × seed × method. Trajectories and jerk traces are dropped
/// after measuring, except for the first seed's, which the plots use.
pub fn run_all(
    scenes: &[Scene],
    settings: &EvalSettings,
    mut progress: impl FnMut(Progress<'_>),
) -> Result<Vec<Run>, EvalError> {
    let total = scenes.len() * settings.apps.len() * settings.seeds.len() * settings.methods.len();
    let start = Instant::now();
    let mut runs = Vec::with_capacity(total);
    for scene in scenes {
        for &app in &settings.apps {
            for &seed in &settings.seeds {
                let mut path = generate(app, scene, seed, FULL_POSES.max(settings.poses));
                path.rows.truncate(settings.poses);
                let q_start = start_configuration(scene, &path)?;
                for &method in &settings.methods {
                    let mut run = run_method(scene, method, &path, &q_start);
                    if seed != settings.seeds[0] {
                        run.trajectory = Vec::new();
                        run.jerk_trace = Vec::new();
                    }
                    runs.push(run);
                    progress(Progress {
                        done: runs.len(),
                        total,
                        run: runs.last().expect("just pushed"),
                        elapsed: start.elapsed().as_secs_f64(),
                    });
                }
            }
        }
    }
    Ok(runs)
}
