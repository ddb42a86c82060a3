//! Per-tick latency percentiles of `MotionGenerator::step`, the figure criterion's means hide.
//!
//! Tracks a goal moving 0.6 mm per tick along a 0.1 m circle (tolerances 0.02, 0.02, 0.05 m,
//! 0.2, 0.2, 0.2 rad) with the full task set, for 20 000 ticks per robot after 200 warm-up
//! ticks, and prints p50 / p90 / p99 / p99.9 / max of the wall time per step, with the mean
//! iterations and objective evaluations.
//!
//! Each robot runs with the projected Newton solver (the default) and with PANOC.
//!
//! With `world`, each robot runs three times: without obstacles, with 16 of them (a floor,
//! spheres, capsules and boxes on a ring, three beside the tool) all clear of the tracked circle
//! (the cost of the world-collision tasks), and with the three beside the tool moved into the
//! circle's way (what avoiding them costs).
//!
//! Run: `cargo bench -p rangedik-core --bench step_percentiles [-- ROBOT... SOLVER... [world]
//! [limits-off]]` (`world-clear` or `world-inway` alone: one variant, e.g. under
//! `valgrind --tool=callgrind`; `limits-off`: without the hard distance limits, the soft tasks
//! alone). (robots `ur5`, `sawyer`, `panda`; solvers `newton`, `panoc`; default all).

use std::path::Path;
use std::time::Instant;

use nalgebra::{Isometry3, Vector3};
use rangedik_core::goals::circle_goal;
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;
use rangedik_core::settings::SolverMethod;
use rangedik_core::solver::DistanceLimits;
use rangedik_core::stats::quantiles;
use rangedik_core::world::{Obstacle, Shape, World};

const TICKS: usize = 20_000;
const WARM_UP: usize = 200;

fn main() {
    // `cargo bench` passes `--bench`; anything else that is not a flag picks robots and
    // solvers (`sawyer newton`: the Sawyer with Newton only).
    let picked: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let wanted = |all: &[&str], name: &str| {
        !picked.iter().any(|p| all.contains(&p.as_str())) || picked.iter().any(|p| p == name)
    };
    const ROBOTS: [&str; 3] = ["ur5", "sawyer", "panda"];
    for name in ROBOTS {
        if !wanted(&ROBOTS, name) {
            continue;
        }
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../config/robots/{name}.toml"));
        let shipped = Robot::load(&path).expect("shipped robot");
        for method in [SolverMethod::Newton, SolverMethod::Panoc] {
            if !wanted(&["newton", "panoc"], &format!("{method:?}").to_lowercase()) {
                continue;
            }
            let mut robot = shipped.clone();
            robot.solver.method = method;
            let limits = if picked.iter().any(|p| p == "limits-off") {
                DistanceLimits::Off
            } else {
                DistanceLimits::default()
            };
            // `world-clear` or `world-inway` runs that variant alone (for instruction counts).
            let variant = |v: &str| picked.iter().any(|p| p == "world" || p == v);
            if picked.iter().any(|p| p.starts_with("world")) {
                if picked.iter().any(|p| p == "world") {
                    run(name, &robot, None, limits);
                }
                if variant("world-clear") {
                    run(name, &robot, Some(&sixteen_obstacles(&robot, 0.25)), limits);
                }
                if variant("world-inway") {
                    run(name, &robot, Some(&sixteen_obstacles(&robot, 0.05)), limits);
                }
            } else {
                run(name, &robot, None, limits);
            }
        }
    }
}

/// 16 obstacles: a floor under the base, 12 shapes on a ring 1.4 m out at three heights, and
/// three placed `near` from the arm at its start, beside the tool in three directions (at
/// 0.25 m clear of the tracked circle, at 0.05 m in its way).
fn sixteen_obstacles(robot: &Robot, near: f64) -> World {
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, &robot.q0);
    let tool = kin.pose(robot.model.chains[0].ee_link).translation.vector;
    let mut world = World::default();
    let at = |p: Vector3<f64>| Isometry3::translation(p.x, p.y, p.z);
    let add = |world: &mut World, id: String, shape: Shape, p: Vector3<f64>| {
        world
            .add(Obstacle {
                id,
                shape,
                pose: at(p),
            })
            .expect("a valid obstacle");
    };
    add(
        &mut world,
        "floor".into(),
        Shape::HalfSpace,
        Vector3::new(0.0, 0.0, -0.9),
    );
    for k in 0..12 {
        let a = k as f64 * std::f64::consts::TAU / 12.0;
        let p = Vector3::new(1.4 * a.cos(), 1.4 * a.sin(), -0.3 + 0.4 * (k % 3) as f64);
        let shape = match k % 3 {
            0 => Shape::Sphere { radius: 0.08 },
            1 => Shape::Capsule {
                radius: 0.05,
                half_length: 0.2,
            },
            _ => Shape::Box {
                half_extents: [0.1, 0.1, 0.1],
            },
        };
        add(&mut world, format!("ring{k}"), shape, p);
    }
    let close = [
        ("near_ball", Shape::Sphere { radius: 0.03 }, Vector3::z()),
        (
            "near_box",
            Shape::Box {
                half_extents: [0.03, 0.03, 0.03],
            },
            Vector3::y(),
        ),
        (
            "near_pipe",
            Shape::Capsule {
                radius: 0.02,
                half_length: 0.1,
            },
            -Vector3::y(),
        ),
    ];
    let mut objective = robot.objective();
    for (id, shape, direction) in close {
        // Out from the tool along `direction` until the arm is `near` away (bisection).
        let distance = |s: f64, objective: &mut rangedik_core::objective::Objective| {
            let mut one = World::default();
            one.add(Obstacle {
                id: id.into(),
                shape,
                pose: at(tool + direction * s),
            })
            .unwrap();
            objective.set_world(&one);
            objective
                .closest_obstacle(&robot.q0)
                .map_or(f64::INFINITY, |c| c.distance)
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if distance(mid, &mut objective) < near {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        add(&mut world, id.into(), shape, tool + direction * hi);
    }
    world
}

fn run(name: &str, robot: &Robot, world: Option<&World>, limits: DistanceLimits) {
    {
        let mut kin = KinematicState::new(&robot.model);
        kin.update(&robot.model, &robot.q0);
        let start = *kin.pose(robot.model.chains[0].ee_link);
        let goal = |k: usize| circle_goal(&start, 0.1, 0.006, [0.02, 0.02, 0.05, 0.2, 0.2, 0.2], k);
        let mut generator = robot.motion_generator();
        generator.set_distance_limits(limits);
        if let Some(world) = world {
            generator.set_world(world);
        }
        let mut closest = f64::INFINITY;
        for k in 0..WARM_UP {
            generator.step(&goal(k), 1.0 / 30.0).expect("step");
        }
        let mut times = Vec::with_capacity(TICKS);
        let (mut iterations, mut evaluations) = (0usize, 0u64);
        for k in WARM_UP..WARM_UP + TICKS {
            let g = goal(k);
            let t0 = Instant::now();
            let a = generator.step(&g, 1.0 / 30.0).expect("step");
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            iterations += a.iterations;
            evaluations += a.evaluations;
            closest = a.world_distance.map_or(closest, |d| closest.min(d));
        }
        let [p50, p90, p99, p999, max] = quantiles(&mut times, [0.5, 0.9, 0.99, 0.999, 1.0]);
        println!(
            "{name:7} {:6} step: p50 {:7.1} µs  p90 {:7.1}  p99 {:7.1}  p99.9 {:7.1}  max {:7.1}   \
             mean iterations {:.2}, evaluations {:.1} ({} DoF, {} capsule pairs{})",
            format!("{:?}", robot.solver.method).to_lowercase(),
            p50,
            p90,
            p99,
            p999,
            max,
            iterations as f64 / TICKS as f64,
            evaluations as f64 / TICKS as f64,
            robot.model.dof(),
            robot.self_collision.pairs.len(),
            match world {
                Some(w) => format!(", {} obstacles, closest {:.3} m", w.obstacles.len(), closest),
                None => String::new(),
            },
        );
    }
}
