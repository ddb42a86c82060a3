//! The distance limits side by side: what they cost where nothing is near, and the mechanisms
//! compared where they act.
//!
//! 1. **Nothing near**: the eval's paper applications (4 applications × 3 seeds × 2,000 poses
//!    at 30 Hz, per robot), each path tracked with the limits off and on, interleaved path by
//!    path: step p50 / p99 per mode, and the largest joint difference between the two runs'
//!    answers (0 when the limits never act).
//! 2. **Where they act**: the tool asked into the robot's own body (UR5, Panda, Sawyer, 2 s at
//!    1 kHz), and a sphere flying at 0.5 m/s into the UR5's still forearm (2.5 s at 1 kHz), with
//!    each mechanism of `DistanceLimits` (and `Off`, the soft tasks alone): the closest self and
//!    world distances, the tool's mean distance from its goal, mean |jerk|, step p50 / p99.
//!
//! Run: `cargo bench -p rangedik-eval --bench distance_limits [-- near|act]`.

use std::time::Instant;

#[path = "../tests/common/scenes.rs"]
mod scenes;

use nalgebra::{Isometry3, Vector3};
use rangedik_core::robot::Robot;
use rangedik_core::solver::{Answer, DistanceLimits, MotionGenerator};
use rangedik_core::stats::quantiles;
use rangedik_core::world::{Obstacle, Shape, World};
use rangedik_eval::apps::{generate, App};
use rangedik_eval::scene::Scene;
use rangedik_eval::{start_configuration, track};
use scenes::{forearm_middle, position_goal, tool, INTO_THE_BODY};

fn main() {
    let picked: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let wanted = |part: &str| picked.is_empty() || picked.iter().any(|p| p == part);
    if wanted("near") {
        nothing_near();
    }
    if wanted("act") {
        where_they_act();
    }
}

fn nothing_near() {
    println!("== nothing near: the eval's paper applications, limits off vs on, interleaved");
    for scene in Scene::builtin() {
        let mut times = [Vec::new(), Vec::new()];
        let mut largest_difference: f64 = 0.0;
        let mut limited = 0usize;
        let mut ticks = 0usize;
        for app in App::ALL {
            for seed in 0..3 {
                let path = generate(app, &scene, seed, 2000);
                let Ok(q_start) = start_configuration(&scene, &path) else {
                    continue;
                };
                let mut answers: [Vec<Answer>; 2] = [Vec::new(), Vec::new()];
                for (m, limits) in [DistanceLimits::Off, DistanceLimits::Qp]
                    .into_iter()
                    .enumerate()
                {
                    let mut g = scene.robot.motion_generator();
                    g.set_distance_limits(limits);
                    g.reset_too_close(&q_start).expect("within the limits");
                    for r in track::track(&mut g, &path.rows) {
                        // Wall time of the whole tick as the solver measures it.
                        times[m].push(r.answer.solve_time.as_secs_f64() * 1e6);
                        answers[m].push(r.answer);
                    }
                }
                let before = limited;
                let mut soft_closest = f64::INFINITY;
                for (a, b) in answers[0].iter().zip(&answers[1]) {
                    for (x, y) in a.joints().iter().zip(b.joints()) {
                        largest_difference = largest_difference.max((x - y).abs());
                    }
                    limited += usize::from(b.distance_limited);
                    ticks += 1;
                    let _ = a;
                }
                if limited > before {
                    let mut probe = scene.robot.objective();
                    let mut own = Vec::new();
                    for a in &answers[0] {
                        probe.pair_distances(a.joints(), &mut own);
                        soft_closest = own.iter().copied().fold(soft_closest, f64::min);
                    }
                    println!(
                        "{:7} {} seed {seed}: {} ticks limited; without the limits the closest \
                         pair comes to {soft_closest:.4} m",
                        scene.robot.name,
                        app.name(),
                        limited - before
                    );
                }
            }
        }
        for (m, name) in ["off", "qp"].iter().enumerate() {
            let [p50, p99] = quantiles(&mut times[m], [0.5, 0.99]);
            println!(
                "{:7} limits {name:3}: step p50 {p50:6.2} µs  p99 {p99:6.2} µs",
                scene.robot.name
            );
        }
        println!(
            "{:7} {ticks} ticks, {limited} limited; largest joint difference between the runs \
             {largest_difference:.3e} rad",
            scene.robot.name
        );
    }
}

fn robot(name: &str) -> Robot {
    Robot::builtin(name).expect("a shipped robot")
}

/// One scene's figures for one mechanism.
struct Figures {
    closest_self: f64,
    closest_world: f64,
    tool_error: f64,
    jerk: f64,
    times: Vec<f64>,
}

/// Runs `ticks` ticks at 1 kHz; each tick's goal and world from the closures.
fn scene(
    robot: &Robot,
    limits: DistanceLimits,
    ticks: usize,
    goal: impl Fn(usize) -> Vector3<f64>,
    world: impl Fn(usize) -> Option<World>,
) -> Figures {
    let mut g: MotionGenerator = robot.motion_generator();
    g.set_distance_limits(limits);
    let dt = 1e-3;
    let mut f = Figures {
        closest_self: f64::INFINITY,
        closest_world: f64::INFINITY,
        tool_error: 0.0,
        jerk: 0.0,
        times: Vec::with_capacity(ticks),
    };
    let mut history: Vec<Vec<f64>> = vec![robot.q0.clone(); 3];
    let mut own = Vec::new();
    // Distances measured on an objective of its own (the generator's is not touched).
    let mut probe = robot.objective();
    for k in 0..ticks {
        if let Some(w) = world(k) {
            g.set_world(&w);
            probe.set_world(&w);
        }
        let target = goal(k);
        let t0 = Instant::now();
        let a = g.step(&position_goal(target), dt).expect("step");
        f.times.push(t0.elapsed().as_secs_f64() * 1e6);
        probe.pair_distances(a.joints(), &mut own);
        let self_min = own.iter().copied().fold(f64::INFINITY, f64::min);
        f.closest_self = f.closest_self.min(self_min);
        if let Some(d) = probe.closest_obstacle(a.joints()) {
            f.closest_world = f.closest_world.min(d.distance);
        }
        f.tool_error += (tool(robot, a.joints()) - target).norm() / ticks as f64;
        let q = a.joints();
        let jerk: f64 = (0..q.len())
            .map(|j| {
                let d3 = q[j] - 3.0 * history[0][j] + 3.0 * history[1][j] - history[2][j];
                (d3 / (dt * dt * dt)).abs()
            })
            .sum::<f64>()
            / q.len() as f64;
        f.jerk += jerk / ticks as f64;
        history.rotate_right(1);
        history[0] = q.to_vec();
    }
    f
}

fn where_they_act() {
    println!("== where the limits act: each mechanism on the same scenes");
    let modes = [
        DistanceLimits::Qp,
        DistanceLimits::QpJointSpace,
        DistanceLimits::Path,
        DistanceLimits::Off,
    ];
    let report = |label: &str, limits: DistanceLimits, mut f: Figures| {
        let [p50, p99] = quantiles(&mut f.times, [0.5, 0.99]);
        println!(
            "{label:24} {:14} closest self {:7.4} world {:7.4} m; tool from goal {:6.4} m; \
             mean |jerk| {:9.1} rad/s³; step p50 {p50:6.2} µs p99 {p99:6.2} µs",
            format!("{limits:?}"),
            f.closest_self,
            f.closest_world,
            f.tool_error,
            f.jerk,
        );
    };
    for (name, point) in INTO_THE_BODY {
        let point = Vector3::from(point);
        let r = robot(name);
        let start = tool(&r, &r.q0);
        for limits in modes {
            let goal = |k: usize| start + (point - start) * (k as f64 / 1500.0).min(1.0);
            let f = scene(&r, limits, 2000, goal, |_| None);
            report(&format!("{name} into its body"), limits, f);
        }
    }
    let r = robot("ur5");
    let hold = tool(&r, &r.q0);
    let middle = forearm_middle(&r).coords;
    for limits in modes {
        let world = |k: usize| {
            let travelled = (0.5e-3 * k as f64).min(0.4);
            let c = middle + Vector3::new(0.0, 0.4 - travelled, 0.0);
            let mut w = World::default();
            w.add(Obstacle {
                id: "ball".into(),
                shape: Shape::Sphere { radius: 0.05 },
                pose: Isometry3::translation(c.x, c.y, c.z),
            })
            .expect("a valid obstacle");
            Some(w)
        };
        let f = scene(&r, limits, 2500, |_| hold, world);
        report("ur5, sphere at 0.5 m/s", limits, f);
    }
}
