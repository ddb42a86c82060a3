//! Writing among obstacles: the writing application with a 4 cm sphere sweeping across the
//! board's approach, 8 cm in front of it, over the run, and a box beside the board. Every
//! method tracks the same path from the same start; the world is updated every tick for the two
//! that avoid it (RangedIK and the RelaxedIK mode, whose solver has the world-collision tasks).
//! The Eq. 13 DLS baseline has no notion of obstacles; its distances show what not avoiding
//! them looks like.
//!
//! Per run: the smallest robot–world distance and the ticks closer than `min_distance`, measured
//! from the joint trajectory by forward kinematics (not by the solver's report), and the
//! tracking error of the exact position DoFs, against RangedIK on the same path without
//! obstacles.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use plotters::prelude::*;

use super::apps::{generate, App, AppPath, BoardFrame, RATE_HZ};
use super::plots::{legend, plot_error};
use super::scene::Scene;
use super::{start_configuration, EvalError, Method};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::model::MAX_DOF;
use rangedik_core::tasks::world_collision::WorldCollision;
use rangedik_core::world::{Obstacle, Shape, World};

/// The study's smallest allowed distance (m).
pub const MIN_DISTANCE: f64 = 0.02;
/// The sweeping sphere's radius (m).
const SPHERE_RADIUS: f64 = 0.04;
/// How far in front of the board the sphere sweeps (m).
const SPHERE_STANDOFF: f64 = 0.08;

/// One method's run among the obstacles.
#[derive(Clone, Debug)]
pub struct ObstacleRun {
    /// The robot.
    pub robot: String,
    /// The seed.
    pub seed: u64,
    /// The method.
    pub method: Method,
    /// Smallest robot–world distance over the run (m).
    pub min_distance: f64,
    /// Ticks closer than [`MIN_DISTANCE`].
    pub ticks_below: usize,
    /// Ticks in the run.
    pub ticks: usize,
    /// Mean position error of the exact position DoFs (m).
    pub position_error_mean: f64,
    /// Largest (m).
    pub position_error_max: f64,
    /// RangedIK's mean position error on the same path without obstacles (m).
    pub free_position_error_mean: f64,
    /// Per-tick smallest distance (first seed only; empty otherwise).
    pub distances: Vec<f64>,
}

/// The world at tick `k` of `ticks`: the sphere's sweep from beyond one edge of the board to
/// beyond the other, and the box beside the board.
pub fn world_at(frame: &BoardFrame, k: usize, ticks: usize) -> World {
    let s = k as f64 / ticks.saturating_sub(1).max(1) as f64;
    let reach = frame.half[0] + 0.15;
    let sphere = frame.point(-reach + 2.0 * reach * s, 0.0, SPHERE_STANDOFF);
    // 17 cm beyond the board's edge: at 12 cm, the Sawyer with its fitted capsules started one
    // seed's writing 7 mm inside it, a contact no limit can undo at the first tick.
    let beside = frame.point(frame.half[0] + 0.17, 0.0, 0.06);
    let at =
        |p: Vector3<f64>| Isometry3::from_parts(Translation3::from(p), UnitQuaternion::identity());
    let mut world = World {
        min_distance: MIN_DISTANCE,
        obstacles: Vec::with_capacity(2),
    };
    world
        .add(Obstacle {
            id: "sphere".into(),
            shape: Shape::Sphere {
                radius: SPHERE_RADIUS,
            },
            pose: at(sphere),
        })
        .expect("a valid sphere");
    world
        .add(Obstacle {
            id: "box".into(),
            shape: Shape::Box {
                half_extents: [0.05, 0.05, 0.05],
            },
            pose: at(beside),
        })
        .expect("a valid box");
    world
}

/// Runs the study over `scenes`, `seeds` and `methods`, `poses` ticks each.
pub fn run_study(
    scenes: &[Scene],
    seeds: &[u64],
    poses: usize,
    methods: &[Method],
) -> Result<Vec<ObstacleRun>, EvalError> {
    let mut out = Vec::new();
    for scene in scenes {
        for &seed in seeds {
            let mut path = generate(App::Writing, scene, seed, super::FULL_POSES.max(poses));
            path.rows.truncate(poses);
            let q_start = start_configuration(scene, &path)?;
            let frame = BoardFrame::new(&scene.board, path.facing.expect("writing has a board"));
            let free = trajectory(scene, Method::RangedIk, &path, &q_start, None);
            let free_error = position_errors(scene, &path, &free).0;
            for &method in methods {
                let q = trajectory(scene, method, &path, &q_start, Some(&frame));
                let distances = distances(scene, &frame, &q);
                let (mean, max) = position_errors(scene, &path, &q);
                out.push(ObstacleRun {
                    robot: scene.robot.name.clone(),
                    seed,
                    method,
                    min_distance: distances.iter().copied().fold(f64::INFINITY, f64::min),
                    ticks_below: distances.iter().filter(|&&d| d < MIN_DISTANCE).count(),
                    ticks: q.len(),
                    position_error_mean: mean,
                    position_error_max: max,
                    free_position_error_mean: free_error,
                    distances: if seed == seeds[0] {
                        distances
                    } else {
                        Vec::new()
                    },
                });
            }
        }
    }
    Ok(out)
}

/// The joint trajectory of `method` over `path`, with the moving world when `frame` is given
/// (the DLS baseline ignores it).
fn trajectory(
    scene: &Scene,
    method: Method,
    path: &AppPath,
    q_start: &[f64],
    frame: Option<&BoardFrame>,
) -> Vec<[f64; MAX_DOF]> {
    let robot = &scene.robot;
    let ticks = path.rows.len();
    let mut out = Vec::with_capacity(ticks);
    match method {
        Method::RangedIk | Method::RelaxedIk => {
            let mut generator = robot.motion_generator();
            generator
                .reset_too_close(q_start)
                .expect("the start is within the joint limits");
            for (k, row) in path.rows.iter().enumerate() {
                if let Some(frame) = frame {
                    generator.set_world(&world_at(frame, k, ticks));
                }
                let mut row = *row;
                if method == Method::RelaxedIk {
                    row.chains[0].2 = [0.0; 6];
                }
                let goals = row.goals().expect("generated goals are valid");
                let answer = generator.step(&goals, 1.0 / RATE_HZ).expect("valid goals");
                out.push(answer.q);
            }
        }
        Method::Eq13Dls => out = super::dls_trajectory(scene, path, q_start).0,
    }
    out
}

/// The smallest robot–world distance per tick, by forward kinematics of the trajectory.
fn distances(scene: &Scene, frame: &BoardFrame, q: &[[f64; MAX_DOF]]) -> Vec<f64> {
    let robot = &scene.robot;
    let n = robot.model.dof();
    let mut kin = KinematicState::new(&robot.model);
    let mut world = WorldCollision::new(&robot.model, &robot.self_collision.capsules, robot.base);
    let ticks = q.len();
    q.iter()
        .enumerate()
        .map(|(k, q)| {
            world.set_world(&world_at(frame, k, ticks));
            kin.update(&robot.model, &q[..n]);
            world.closest(&kin).map_or(f64::INFINITY, |c| c.distance)
        })
        .collect()
}

/// Mean and largest position error (m) of the tool against the path (writing's position DoFs
/// are exact).
fn position_errors(scene: &Scene, path: &AppPath, q: &[[f64; MAX_DOF]]) -> (f64, f64) {
    let robot = &scene.robot;
    let n = robot.model.dof();
    let ee = robot.model.chains[0].ee_link;
    let mut kin = KinematicState::new(&robot.model);
    let errors: Vec<f64> = q
        .iter()
        .zip(&path.rows)
        .map(|(q, row)| {
            kin.update(&robot.model, &q[..n]);
            (kin.pose(ee).translation.vector - Vector3::from(row.chains[0].0)).norm()
        })
        .collect();
    let mean = errors.iter().sum::<f64>() / errors.len().max(1) as f64;
    (mean, errors.iter().copied().fold(0.0, f64::max))
}

/// The study's Markdown table: per robot and method, the seeds' worst smallest distance, the
/// ticks below `min_distance` over all seeds, and the tracking error with and without obstacles.
pub fn markdown(runs: &[ObstacleRun]) -> String {
    let mut s = String::from(
        "# Writing among obstacles\n\n\
         The writing application with a 4 cm sphere sweeping across the board 8 cm in front of \
         it and a 10 cm box beside it (`min_distance` 2 cm). Distances from the joint \
         trajectories by forward kinematics; position error of the exact position DoFs.\n\n\
         | robot | method | seeds | smallest distance (mm) | ticks below 2 cm | position error mean (mm) | max (mm) | RangedIK without obstacles, mean (mm) |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let mut robots: Vec<&str> = runs.iter().map(|r| r.robot.as_str()).collect();
    robots.dedup();
    for robot in robots {
        for method in Method::ALL {
            let these: Vec<&ObstacleRun> = runs
                .iter()
                .filter(|r| r.robot == robot && r.method == method)
                .collect();
            if these.is_empty() {
                continue;
            }
            let k = these.len() as f64;
            let min = these
                .iter()
                .map(|r| r.min_distance)
                .fold(f64::INFINITY, f64::min);
            let below: usize = these.iter().map(|r| r.ticks_below).sum();
            let ticks: usize = these.iter().map(|r| r.ticks).sum();
            let mean = these.iter().map(|r| r.position_error_mean).sum::<f64>() / k;
            let max = these
                .iter()
                .map(|r| r.position_error_max)
                .fold(0.0, f64::max);
            let free = these
                .iter()
                .map(|r| r.free_position_error_mean)
                .sum::<f64>()
                / k;
            let _ = writeln!(
                s,
                "| {robot} | {} | {} | {:.1} | {below} of {ticks} | {:.3} | {:.1} | {:.4} |",
                method.name(),
                these.len(),
                min * 1e3,
                mean * 1e3,
                max * 1e3,
                free * 1e3,
            );
        }
    }
    s
}

/// One CSV row per run.
pub fn csv(runs: &[ObstacleRun]) -> String {
    let mut s = String::from(
        "robot,seed,method,min_distance_m,ticks_below,ticks,position_error_mean_m,position_error_max_m,free_position_error_mean_m\n",
    );
    for r in runs {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            r.robot,
            r.seed,
            r.method.key(),
            r.min_distance,
            r.ticks_below,
            r.ticks,
            r.position_error_mean,
            r.position_error_max,
            r.free_position_error_mean
        );
    }
    s
}

/// The smallest distance over time of each method, one plot per robot (first seed).
pub fn plot(runs: &[ObstacleRun], dir: &Path) -> Result<Vec<String>, EvalError> {
    let mut files = Vec::new();
    let mut robots: Vec<&str> = runs.iter().map(|r| r.robot.as_str()).collect();
    robots.dedup();
    for robot in robots {
        let these: Vec<&ObstacleRun> = runs
            .iter()
            .filter(|r| r.robot == robot && !r.distances.is_empty())
            .collect();
        if these.is_empty() {
            continue;
        }
        let name = format!("obstacles_{robot}.svg");
        plot_robot(robot, &these, &dir.join(&name))?;
        files.push(name);
    }
    Ok(files)
}

/// One robot's plot at `path`: the smallest distance over time of each of its runs `these` (at
/// least one, all with distances), against [`MIN_DISTANCE`].
fn plot_robot(robot: &str, these: &[&ObstacleRun], path: &Path) -> Result<(), EvalError> {
    let first = these[0];
    let root = SVGBackend::new(path, (1100, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let duration = first.distances.len() as f64 / RATE_HZ;
    let (low, high) = distance_range(these);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Smallest robot–obstacle distance, {robot} writing, seed {}",
                first.seed
            ),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..duration, (low - 0.01)..high)
        .map_err(|e| plot_error(path, e))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("distance (m)")
        .draw()
        .map_err(|e| plot_error(path, e))?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, MIN_DISTANCE), (duration, MIN_DISTANCE)],
            BLACK.stroke_width(1),
        ))
        .map_err(|e| plot_error(path, e))?
        .label("min_distance")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.stroke_width(1)));
    for (i, r) in these.iter().enumerate() {
        let c = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(
                r.distances
                    .iter()
                    .enumerate()
                    .map(|(k, d)| (k as f64 / RATE_HZ, d.min(high))),
                c.stroke_width(1),
            ))
            .map_err(|e| plot_error(path, e))?
            .label(r.method.name())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    legend(&mut chart, path)?;
    root.present().map_err(|e| plot_error(path, e))
}

/// The distance axis' extent over the runs `these`: from their smallest distance (at most 0)
/// to their largest (at least 0.1 m, at most 0.5 m).
fn distance_range(these: &[&ObstacleRun]) -> (f64, f64) {
    let distances = || these.iter().flat_map(|r| r.distances.iter().copied());
    let low = distances().fold(0.0_f64, f64::min);
    let high = distances().fold(0.1_f64, f64::max).min(0.5);
    (low, high)
}
