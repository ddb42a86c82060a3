//! The distance limits: no answer brings two checked capsules, or a capsule and an obstacle,
//! closer than their `min_distance`, and a pair already too close is never brought closer. Every
//! distance here is computed on the robots' own capsules by `common/geometry.rs` (an exact segment
//! search, and parry3d for boxes), not by the solver's code.

mod common;
#[path = "common/geometry.rs"]
mod geometry;
#[path = "common/scenes.rs"]
mod scenes;

use common::{robot, Rng};
use geometry::{self_distances, smallest, world_distances};
use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rangedik_core::goals::{GoalError, Goals, PoseGoal};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;
use rangedik_core::settings::SolverMethod;
use rangedik_core::solver::{Answer, DistanceLimits, MotionGenerator};
use rangedik_core::world::{Obstacle, Shape, World, WorldError};
use scenes::{forearm_middle, position_goal, tool, INTO_THE_BODY};

const FREE: f64 = f64::INFINITY;
/// The test's geometry and the solver's agree to rounding (1e-12 seen for segments; parry3d's
/// GJK for boxes to a few µm).
const AGREE: f64 = 1e-5;

/// Checks one answer against the invariant, in this tick's world: every pair at or above its
/// limit at the previous answer is at or above it now; every pair below it is no closer. The
/// answer's reported distances and flag agree with parry3d's.
struct Invariant {
    /// The last answer's distances and the world they were measured in (reused when the next
    /// tick's world is the same).
    last: Option<(Vec<f64>, Vec<f64>, World)>,
    self_limit: f64,
    checked_ticks: usize,
    too_close_ticks: usize,
    closest_self: f64,
    closest_world: f64,
}

impl Invariant {
    fn new(robot: &Robot) -> Self {
        Self {
            last: None,
            self_limit: robot.self_collision.min_distance,
            checked_ticks: 0,
            too_close_ticks: 0,
            closest_self: f64::INFINITY,
            closest_world: f64::INFINITY,
        }
    }

    fn check(
        &mut self,
        robot: &Robot,
        world: &World,
        previous: &[f64],
        answer: &Answer,
        tick: usize,
    ) {
        let q = answer.joints();
        for (j, (&x, v)) in q.iter().zip(&robot.model.vars).enumerate() {
            assert!(
                x.is_finite() && x >= v.lower && x <= v.upper,
                "tick {tick}: joint {j} = {x}"
            );
        }
        let (own_before, world_before) = match self.last.take() {
            Some((own, obstacles, w)) if w == *world => (own, obstacles),
            _ => (
                self_distances(robot, previous),
                world_distances(robot, world, previous),
            ),
        };
        let pairs = [
            (
                own_before,
                self_distances(robot, q),
                self.self_limit,
                "self",
            ),
            (
                world_before,
                world_distances(robot, world, q),
                world.min_distance,
                "world",
            ),
        ];
        let mut too_close = false;
        for (before, now, limit, kind) in &pairs {
            for (i, (b, d)) in before.iter().zip(now).enumerate() {
                let floor = if *b >= *limit { *limit } else { *b };
                assert!(
                    *d >= floor - AGREE,
                    "tick {tick}: {kind} pair {i} at {d:.6} m, below its floor {floor:.6} m \
                     (previous answer {b:.6}, limit {limit})"
                );
                too_close |= *d < *limit - AGREE;
            }
        }
        let (own, obstacles) = (smallest(&pairs[0].1), smallest(&pairs[1].1));
        if let Some(reported) = answer.self_distance {
            assert!(
                (reported - own).abs() < AGREE,
                "tick {tick}: self {reported} vs {own}"
            );
        }
        if let Some(reported) = answer.world_distance {
            assert!(
                (reported - obstacles).abs() < AGREE,
                "tick {tick}: world {reported} vs {obstacles}"
            );
        }
        if too_close {
            assert!(answer.too_close, "tick {tick}: too close but not flagged");
        }
        let [(_, own_now, ..), (_, world_now, ..)] = pairs;
        self.last = Some((own_now, world_now, world.clone()));
        self.too_close_ticks += usize::from(answer.too_close);
        self.checked_ticks += 1;
        self.closest_self = self.closest_self.min(own);
        self.closest_world = self.closest_world.min(obstacles);
    }
}

fn generator(robot: &Robot, limits: DistanceLimits) -> MotionGenerator {
    let mut g = robot.motion_generator();
    g.set_distance_limits(limits);
    g
}

/// The tool asked (position exact, rotation free) along a straight line from where it is at q0
/// to `point` in 1.5 s at 1 kHz, then held there 0.5 s. Returns the closest self distance over
/// the run and the answers.
fn run_to_point(robot: &Robot, limits: DistanceLimits, point: Vector3<f64>) -> (f64, Vec<Answer>) {
    let mut g = generator(robot, limits);
    let start = tool(robot, &robot.q0);
    let world = World::default();
    let mut invariant = Invariant::new(robot);
    let mut previous = robot.q0.clone();
    let mut answers = Vec::new();
    let mut closest = f64::INFINITY;
    let (mut probe, mut pairs) = (robot.objective(), Vec::new());
    for k in 0..2000 {
        let s = (k as f64 / 1500.0).min(1.0);
        let answer = g
            .step(&position_goal(start + (point - start) * s), 1e-3)
            .unwrap();
        if limits == DistanceLimits::Off {
            // Only to show that the scene reaches into the body: the solver's own distances.
            probe.pair_distances(answer.joints(), &mut pairs);
            closest = closest.min(smallest(&pairs));
        } else {
            invariant.check(robot, &world, &previous, &answer, k);
            closest = invariant.closest_self;
        }
        previous = answer.joints().to_vec();
        answers.push(answer);
    }
    (closest, answers)
}

#[test]
fn goals_inside_the_robots_own_body_stop_the_arm_at_min_distance() {
    for (name, point) in INTO_THE_BODY {
        let point = Vector3::from(point);
        let r = robot(name);
        let limit = r.self_collision.min_distance;
        let (soft, _) = run_to_point(&r, DistanceLimits::Off, point);
        assert!(
            soft < limit - 0.01,
            "{name}: the scene must reach into the body ({soft})"
        );
        let (hard, answers) = run_to_point(&r, DistanceLimits::Qp, point);
        let last = answers.last().unwrap();
        let error = (tool(&r, last.joints()) - point).norm();
        let limited = answers.iter().filter(|a| a.distance_limited).count();
        println!(
            "{name}: closest self distance {soft:.4} m without the limits, {hard:.4} m with them \
             (min_distance {limit}); {limited} of {} ticks limited; the tool ends {error:.4} m from \
             the goal",
            answers.len()
        );
        assert!(hard >= limit - AGREE, "{name}: {hard}");
        assert!(limited > 0, "{name}: the limits never acted");
        assert!(!last.too_close);
    }
    // Every optimizer: the same with PANOC (the limits act on whatever the solver answers).
    let mut r = robot("ur5");
    r.solver.method = SolverMethod::Panoc;
    let (hard, answers) = run_to_point(&r, DistanceLimits::Qp, Vector3::from(INTO_THE_BODY[0].1));
    let limited = answers.iter().filter(|a| a.distance_limited).count();
    println!("ur5 with PANOC: closest self distance {hard:.4} m, {limited} ticks limited");
    assert!(hard >= r.self_collision.min_distance - AGREE && limited > 0);
}

/// A tool circle (radius 0.1 m in the base's y–z plane, 4 s a turn at 1 kHz) from where the tool
/// is at q0, its orientation held (rotation about the tool's z free).
fn circle(robot: &Robot, ticks: usize) -> Vec<Goals> {
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, &robot.q0);
    let ee = kin.pose(robot.model.chains[0].ee_link);
    let start = ee.translation.vector;
    let q = ee.rotation.quaternion();
    (0..ticks)
        .map(|k| {
            let theta = 2.0 * std::f64::consts::PI * k as f64 / 4000.0;
            let p = start + Vector3::new(0.0, 0.1 * (theta.cos() - 1.0), 0.1 * theta.sin());
            let goal = PoseGoal::with_tolerances(
                0,
                [p.x, p.y, p.z],
                [q.i, q.j, q.k, q.w],
                [0.0, 0.0, 0.0, 0.0, 0.0, FREE],
            )
            .unwrap();
            Goals::pose(goal)
        })
        .collect()
}

fn world_of(min_distance: f64, obstacles: Vec<Obstacle>) -> World {
    let mut world = World {
        min_distance,
        obstacles: Vec::new(),
    };
    for o in obstacles {
        world.add(o).unwrap();
    }
    world
}

fn obstacle(id: &str, shape: Shape, pose: Isometry3<f64>) -> Obstacle {
    Obstacle {
        id: id.into(),
        shape,
        pose,
    }
}

/// A world of one sphere `id` of `radius` centred at `c`, its `min_distance` 2 cm.
fn sphere_world(id: &str, radius: f64, c: [f64; 3]) -> World {
    let pose = Isometry3::translation(c[0], c[1], c[2]);
    world_of(0.02, vec![obstacle(id, Shape::Sphere { radius }, pose)])
}

/// An obstacle under the circle, 3 cm into the region the limit keeps clear: the
/// closest distance with the limits, and the largest distance of the tool from where it is in
/// the run without the world, over the ticks where that run stays 1 cm clear of the limit.
fn circle_cut_by(name: &str, shape: Shape, min_distance: f64) -> (f64, f64, usize) {
    let r = robot(name);
    let ticks = 4400;
    let goals = circle(&r, ticks);
    let mut free = generator(&r, DistanceLimits::Qp);
    let free_path: Vec<Vec<f64>> = goals
        .iter()
        .map(|g| free.step(g, 1e-3).unwrap().joints().to_vec())
        .collect();
    // The obstacle under the circle's lowest point, first at a trial depth, then moved so that
    // the run without it brings a capsule 3 cm closer than min_distance.
    let bottom = tool(&r, &free_path[3000]);
    let half = match shape {
        Shape::Box { half_extents } => half_extents[2],
        _ => 0.0,
    };
    let at = |z: f64| {
        let pose = Isometry3::translation(bottom.x, bottom.y, z - half);
        world_of(min_distance, vec![obstacle("cut", shape, pose)])
    };
    let clearance = |world: &World| -> Vec<f64> {
        free_path
            .iter()
            .map(|q| smallest(&world_distances(&r, world, q)))
            .collect()
    };
    let mut z = bottom.z - 0.3;
    for _ in 0..6 {
        z += smallest(&clearance(&at(z))) - (min_distance - 0.03);
    }
    let world = at(z);
    let free_clearance = clearance(&world);
    assert!((smallest(&free_clearance) - (min_distance - 0.03)).abs() < 1e-4);
    // Soft alone (the ranged task, as before the limits), for the record.
    let mut soft = generator(&r, DistanceLimits::Off);
    soft.set_world(&world);
    let soft_closest = goals
        .iter()
        .map(|g| {
            smallest(&world_distances(
                &r,
                &world,
                soft.step(g, 1e-3).unwrap().joints(),
            ))
        })
        .fold(f64::INFINITY, f64::min);
    println!("{name}: soft alone, closest {soft_closest:.5} m (min_distance {min_distance})");
    let mut g = generator(&r, DistanceLimits::Qp);
    g.set_world(&world);
    let mut invariant = Invariant::new(&r);
    let mut previous = r.q0.clone();
    let mut worst_clear_error: f64 = 0.0;
    let mut catching_up = 0;
    let mut compared = 0;
    for (k, goal) in goals.iter().enumerate() {
        let answer = g.step(goal, 1e-3).unwrap();
        invariant.check(&r, &world, &previous, &answer, k);
        if free_clearance[k] >= min_distance + 0.01 {
            if answer.limited == 0 {
                // Where the way is clear, the tool is where it is without the world...
                let e = (tool(&r, answer.joints()) - tool(&r, &free_path[k])).norm();
                worst_clear_error = worst_clear_error.max(e);
                compared += 1;
            } else {
                // ...once the motion bounds have let it catch up.
                catching_up += 1;
            }
        }
        previous = answer.joints().to_vec();
    }
    assert_eq!(invariant.too_close_ticks, 0);
    println!(
        "{name}: {compared} clear ticks compared with the run without the world, {catching_up} \
         more at a motion bound, catching up"
    );
    // The Sawyer, held back at the wall, catches up at its acceleration bounds for ~1.2 s.
    assert!(
        compared * 5 > goals.len() * 2,
        "only {compared} of {} ticks compared",
        goals.len()
    );
    (
        invariant.closest_world,
        worst_clear_error,
        invariant.checked_ticks,
    )
}

#[test]
fn a_wall_cutting_into_a_circle_is_never_crossed() {
    // The Sawyer over a floor (a half-space).
    let (closest, error, ticks) = circle_cut_by("sawyer", Shape::HalfSpace, 0.03);
    println!("sawyer, wall: closest {closest:.5} m (min_distance 0.03), tracking error where clear {:.3} mm over {ticks} ticks", error * 1e3);
    assert!(closest >= 0.03 - AGREE, "{closest}");
    assert!(
        closest < 0.03 + 0.01,
        "the arm never came near the wall: {closest}"
    );
    assert!(
        error < 1e-3,
        "tracking error where the way is clear: {error}"
    );
}

#[test]
fn a_box_cutting_into_a_circle_is_never_entered() {
    let shape = Shape::Box {
        half_extents: [0.2, 0.2, 0.05],
    };
    let (closest, error, ticks) = circle_cut_by("ur5", shape, 0.02);
    println!("ur5, box: closest {closest:.5} m (min_distance 0.02), tracking error where clear {:.3} mm over {ticks} ticks", error * 1e3);
    assert!(closest >= 0.02 - AGREE, "{closest}");
    assert!(
        closest < 0.02 + 0.01,
        "the arm never came near the box: {closest}"
    );
    assert!(
        error < 1e-3,
        "tracking error where the way is clear: {error}"
    );
}

/// The UR5 holding its q0 pose; a sphere flies at `speed` towards the middle of its forearm and
/// stops with its centre on the forearm's axis. The invariant at every tick, the last answer's
/// distance to the sphere.
fn sphere_into_still_arm(speed: f64) -> (Invariant, f64) {
    let r = robot("ur5");
    let q0 = r.q0.clone();
    let hold = position_goal(tool(&r, &q0));
    let middle = forearm_middle(&r).coords;
    let from = middle + Vector3::new(0.0, 0.4, 0.0);
    let mut g = generator(&r, DistanceLimits::Qp);
    let mut invariant = Invariant::new(&r);
    let mut previous = q0;
    let mut last = f64::NAN;
    let dt = 1e-3;
    for k in 0..2500 {
        let travelled = (speed * k as f64 * dt).min(0.4);
        let centre = from + (middle - from) * (travelled / 0.4);
        let world = sphere_world("ball", 0.05, [centre.x, centre.y, centre.z]);
        g.set_world(&world);
        let answer = g.step(&hold, dt).unwrap();
        invariant.check(&r, &world, &previous, &answer, k);
        last = answer.world_distance.unwrap();
        previous = answer.joints().to_vec();
    }
    (invariant, last)
}

#[test]
fn an_obstacle_moving_into_a_still_arm_never_gets_closer_once_too_close() {
    for speed in [0.25, 0.5, 1.0] {
        let (inv, last) = sphere_into_still_arm(speed);
        println!(
            "sphere at {speed} m/s into the UR5's forearm: closest {:.4} m (min_distance 0.02), \
             {} ticks too close, {last:.4} m at the end",
            inv.closest_world, inv.too_close_ticks
        );
        // Once the sphere stopped, the arm got clear of it.
        assert!(last >= 0.02 - AGREE, "{speed} m/s: {last}");
    }
}

#[test]
fn a_world_update_that_encloses_a_link_is_flagged_and_left() {
    let r = robot("ur5");
    let mut g = generator(&r, DistanceLimits::Qp);
    let hold = position_goal(tool(&r, &r.q0));
    let centre = forearm_middle(&r);
    let world = sphere_world("around", 0.1, [centre.x, centre.y, centre.z]);
    g.set_world(&world);
    let mut invariant = Invariant::new(&r);
    let mut previous = r.q0.clone();
    let mut distances = Vec::new();
    let mut cleared_at = None;
    for k in 0..2000 {
        let answer = g.step(&hold, 1e-3).unwrap();
        invariant.check(&r, &world, &previous, &answer, k);
        let d = answer.world_distance.unwrap();
        if k == 0 {
            assert!(answer.too_close && d < 0.0, "first answer: {d}");
        }
        if cleared_at.is_none() && !answer.too_close {
            cleared_at = Some(k);
        }
        distances.push(d);
        previous = answer.joints().to_vec();
    }
    println!(
        "a sphere around the UR5's forearm: {:.4} m at first, clear after {:?} ticks",
        distances[0], cleared_at
    );
    assert!(distances
        .windows(2)
        .all(|w| w[1] >= w[0] - AGREE || w[0] >= 0.02));
    assert!(
        cleared_at.is_some(),
        "the arm never got clear: {:?}",
        distances.last()
    );
}

/// A UR5 configuration with the wrist inside the shoulder (the tool pulled to a point through its
/// own body without the limits).
/// A UR5 configuration in self-collision, checked here.
fn ur5_in_collision() -> Vec<f64> {
    let r = robot("ur5");
    let q = scenes::ur5_in_collision(&r);
    let d = smallest(&self_distances(&r, &q));
    assert!(d < 0.0);
    println!("UR5 in self-collision at {q:?} ({d:.4} m)");
    q
}

#[test]
fn a_reset_into_collision_is_refused_unless_asked_for() {
    let r = robot("ur5");
    let q = ur5_in_collision();
    let mut g = generator(&r, DistanceLimits::Qp);
    let e = g.reset(&q).unwrap_err();
    assert!(
        matches!(e, GoalError::TooClose { own, .. } if own < 0.0),
        "{e:?}"
    );
    assert!(e.to_string().contains("too close"), "{e}");
    assert_eq!(g.q(), &r.q0[..], "a refused reset changes nothing");
    // Asked for, it is taken, and the answers from there move the pair apart, flagged.
    g.reset_too_close(&q).unwrap();
    let hold = position_goal(tool(&r, &q));
    let world = World::default();
    let mut invariant = Invariant::new(&r);
    let mut previous = q.clone();
    let mut first = None;
    for k in 0..1000 {
        let answer = g.step(&hold, 1e-3).unwrap();
        invariant.check(&r, &world, &previous, &answer, k);
        first.get_or_insert(answer);
        previous = answer.joints().to_vec();
    }
    let first = first.unwrap();
    assert!(first.too_close && first.self_distance.unwrap() < 0.0);
    println!(
        "reset into collision: {:.4} m at first, {:.4} m after 1 s",
        first.self_distance.unwrap(),
        invariant
            .closest_self
            .max(smallest(&self_distances(&r, &previous)))
    );
    assert!(smallest(&self_distances(&r, &previous)) >= r.self_collision.min_distance - AGREE);
}

#[test]
fn bad_distance_inputs_are_clear_errors() {
    let root = common::root().join("config/robots");
    let text = std::fs::read_to_string(root.join("ur5.toml")).unwrap();
    let urdf = std::fs::read_to_string(root.join("ur5.urdf")).unwrap();
    let load = |text: &str| Robot::from_toml_str(text, "ur5.toml", |_| Ok(urdf.clone()));
    // A q0 in collision names the pair.
    let q = ur5_in_collision();
    let q0_line = text.lines().find(|l| l.starts_with("q0 =")).unwrap();
    let bad = text.replace(q0_line, &format!("q0 = {q:?}"));
    let e = load(&bad).unwrap_err().to_string();
    assert!(
        e.contains("q0") && e.contains("self-collision") && e.contains("min_distance"),
        "{e}"
    );
    // A negative or NaN min_distance.
    for v in ["-0.01", "nan"] {
        let bad = text.replace("min_distance = 0.02", &format!("min_distance = {v}"));
        let e = load(&bad).unwrap_err().to_string();
        assert!(e.contains("self_collision.min_distance"), "{v}: {e}");
    }
    // A world update around the base is refused; a floor the base stands on is not.
    let r = robot("ur5");
    let world = sphere_world("pillar", 0.08, [0.0, 0.0, 0.05]);
    let floor = world_of(
        0.02,
        vec![obstacle("floor", Shape::HalfSpace, Isometry3::identity())],
    );
    r.check_world(&floor).unwrap();
    let raised = world_of(
        0.02,
        vec![obstacle(
            "floor",
            Shape::HalfSpace,
            Isometry3::translation(0.0, 0.0, 0.005),
        )],
    );
    assert!(
        r.check_world(&raised).is_err(),
        "a floor over the base's origin"
    );
    let e = r.check_world(&world).unwrap_err();
    assert!(
        matches!(e, WorldError::EnclosesBase { ref id, .. } if id == "pillar"),
        "{e:?}"
    );
    assert!(e.to_string().contains("base_link"), "{e}");
    let far = sphere_world("far", 0.05, [1.0, 1.0, 0.0]);
    r.check_world(&far).unwrap();
}

/// One random scene: a goal random walk, obstacles placed and moved at random, a live update
/// (add, move, remove) now and then; the invariant checked at every tick.
fn random_scene(name: &str, seed: u64, ticks: usize) -> Invariant {
    let r = robot(name);
    let mut rng = Rng(seed);
    let mut g = generator(&r, DistanceLimits::Qp);
    let start = tool(&r, &r.q0);
    let reach = start.norm().max(0.3);
    let mut target = start;
    let mut world = World {
        min_distance: rng.uniform(0.005, 0.04),
        obstacles: Vec::new(),
    };
    let random_obstacle = |rng: &mut Rng, id: usize| {
        let centre = Vector3::new(
            rng.uniform(-reach, reach),
            rng.uniform(-reach, reach),
            rng.uniform(0.0, reach + 0.3),
        );
        // No boxes: overlapping, a box's depth is defined two ways (the solver's deepest axis
        // point, parry3d's separating translation); spheres and capsules have one.
        let shape = match id % 2 {
            0 => Shape::Sphere {
                radius: rng.uniform(0.03, 0.12),
            },
            _ => Shape::Capsule {
                radius: rng.uniform(0.02, 0.08),
                half_length: rng.uniform(0.05, 0.2),
            },
        };
        let rotation = UnitQuaternion::from_euler_angles(
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.5, 1.5),
            rng.uniform(-3.0, 3.0),
        );
        obstacle(
            &format!("o{id}"),
            shape,
            Isometry3::from_parts(centre.into(), rotation),
        )
    };
    let mut next_id = 0;
    let mut invariant = Invariant::new(&r);
    let mut previous = r.q0.clone();
    for k in 0..ticks {
        // Live updates: a new obstacle, a moved one, a removed one.
        if k % 50 == 0 {
            let o = random_obstacle(&mut rng, next_id);
            next_id += 1;
            let mut trial = world.clone();
            trial.add(o).unwrap();
            if r.check_world(&trial).is_ok() {
                world = trial;
            }
        }
        if k % 10 == 5 && !world.obstacles.is_empty() {
            let i =
                (rng.next_f64() * world.obstacles.len() as f64) as usize % world.obstacles.len();
            let step = Vector3::new(
                rng.uniform(-0.01, 0.01),
                rng.uniform(-0.01, 0.01),
                rng.uniform(-0.01, 0.01),
            );
            let mut trial = world.clone();
            let pose = Isometry3::from_parts(
                (trial.obstacles[i].pose.translation.vector + step).into(),
                trial.obstacles[i].pose.rotation,
            );
            let id = trial.obstacles[i].id.clone();
            trial.move_to(&id, pose).unwrap();
            if r.check_world(&trial).is_ok() {
                world = trial;
            }
        }
        if k % 170 == 169 && !world.obstacles.is_empty() {
            let id = world.obstacles[0].id.clone();
            world.remove(&id).unwrap();
        }
        g.set_world(&world);
        // The goal wanders, sometimes through the robot's own body.
        target += Vector3::new(
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        ) * 0.004;
        if target.norm() > reach {
            target *= reach / target.norm();
        }
        let dt = if rng.next_f64() < 0.5 { 1e-3 } else { 4e-3 };
        let answer = g.step(&position_goal(target), dt).unwrap();
        invariant.check(&r, &world, &previous, &answer, k);
        previous = answer.joints().to_vec();
    }
    invariant
}

proptest! {
    // 12 random scenes a run in release, 4 in a debug build (~10 s each there);
    // RANGEDIK_PROPTEST_CASES=N for a longer soak (150 passed in release).
    #![proptest_config(ProptestConfig {
        cases: std::env::var("RANGEDIK_PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(if cfg!(debug_assertions) { 4 } else { 12 }),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_goals_obstacles_and_updates_keep_the_invariant(seed in any::<u64>(), robot in 0usize..3) {
        let name = ["ur5", "panda", "sawyer"][robot];
        let inv = random_scene(name, seed, 600);
        prop_assert_eq!(inv.checked_ticks, 600);
    }
}
