//! The collision world: capsule–obstacle distances against parry3d, the world-collision task's
//! gradient against finite differences, the world file's errors, and the motion generator
//! keeping clear of obstacles (checked by geometry computed here, not by the solver's code).

mod common;
#[path = "common/geometry.rs"]
mod geometry;

use common::{assert_nearly_equal, robot, Rng, ROBOTS};
use geometry::{ppose, pv};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use parry3d_f64::math::{Pose3, Vector as PVector};
use parry3d_f64::shape::{Ball, Capsule as PCapsule, Cuboid, HalfSpace, Shape as PShape};
use rangedik_core::goals::{DofRange, Goals, PoseGoal};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::model::MAX_DOF;
use rangedik_core::robot::{ConfigError, Robot};
use rangedik_core::settings::{PerTask, TaskKind, TaskSettings};
use rangedik_core::tasks::self_collision::PlacedCapsule;
use rangedik_core::world::{Obstacle, PlacedObstacle, Shape, World};

fn random_pose(rng: &mut Rng, spread: f64) -> Isometry3<f64> {
    let t = Translation3::new(
        rng.uniform(-spread, spread),
        rng.uniform(-spread, spread),
        rng.uniform(-spread, spread),
    );
    let r = UnitQuaternion::from_euler_angles(
        rng.uniform(-3.0, 3.0),
        rng.uniform(-1.5, 1.5),
        rng.uniform(-3.0, 3.0),
    );
    Isometry3::from_parts(t, r)
}

fn placed_capsule(start: Point3<f64>, end: Point3<f64>, radius: f64) -> PlacedCapsule {
    PlacedCapsule {
        start,
        end,
        radius,
        centre: nalgebra::center(&start, &end),
        bound: 0.5 * (end - start).norm() + radius,
    }
}

/// parry3d's signed distance between the robot capsule and the shape at `pose`: its distance
/// query when apart, minus its contact depth when overlapping.
fn parry_signed(c: &PlacedCapsule, shape: &Shape, pose: &Isometry3<f64>) -> f64 {
    let robot = PCapsule::new(pv(&c.start.coords), pv(&c.end.coords), c.radius);
    let identity = Pose3::IDENTITY;
    let other: Box<dyn PShape> = match *shape {
        Shape::Sphere { radius } => Box::new(Ball::new(radius)),
        Shape::Capsule {
            radius,
            half_length,
        } => Box::new(PCapsule::new_z(half_length, radius)),
        Shape::Box { half_extents } => Box::new(Cuboid::new(pv(&Vector3::from(half_extents)))),
        Shape::HalfSpace => Box::new(HalfSpace::new(PVector::new(0.0, 0.0, 1.0))),
    };
    let pose = ppose(pose);
    // The obstacle first: parry3d 0.31's support-map–half-space contact uses the relative pose
    // uninverted when the half-space comes second.
    let d = parry3d_f64::query::distance(&pose, other.as_ref(), &identity, &robot)
        .expect("parry3d supports the pair")
        .distance;
    if d > 0.0 {
        return d;
    }
    let contact = parry3d_f64::query::contact(&pose, other.as_ref(), &identity, &robot, 0.0)
        .expect("parry3d supports the pair")
        .expect("overlapping shapes are in contact");
    contact.dist
}

/// The distance between the robot capsule's segment and `[p, q]` less the robot's radius: a
/// golden-section search along the robot's segment of the point–segment distance (convex).
fn segment_segment_reference(c: &PlacedCapsule, p: &Point3<f64>, q: &Point3<f64>) -> f64 {
    let at = |t: f64| {
        let x = c.start + (c.end - c.start) * t;
        let pq = q - p;
        let u = ((x - p).dot(&pq) / pq.norm_squared().max(1e-300)).clamp(0.0, 1.0);
        (x - (p + pq * u)).norm()
    };
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..200 {
        let (m1, m2) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if at(m1) <= at(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    at(0.5 * (lo + hi)).min(at(0.0)).min(at(1.0)) - c.radius
}

#[test]
fn capsule_obstacle_distances_match_parry3d() {
    let mut rng = Rng(2026);
    let shapes = [
        Shape::Sphere { radius: 0.08 },
        Shape::Capsule {
            radius: 0.05,
            half_length: 0.15,
        },
        Shape::Box {
            half_extents: [0.1, 0.2, 0.05],
        },
        Shape::HalfSpace,
    ];
    let mut checked = [[0usize; 2]; 4];
    for _ in 0..4000 {
        let a = Point3::new(
            rng.uniform(-0.4, 0.4),
            rng.uniform(-0.4, 0.4),
            rng.uniform(-0.4, 0.4),
        );
        let b = a + Vector3::new(
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
        );
        let c = placed_capsule(a, b, rng.uniform(0.01, 0.08));
        for (k, shape) in shapes.iter().enumerate() {
            let pose = random_pose(&mut rng, 0.2);
            let ours = PlacedObstacle::new(shape, &pose).distance(&c);
            let theirs = parry_signed(&c, shape, &pose);
            let message = format!(
                "{shape:?} at {pose:?}, capsule {c:?}: ours {}, parry3d {theirs}",
                ours.distance
            );
            if let Shape::Capsule {
                radius,
                half_length,
            } = *shape
            {
                // Exactly, by a search of our own along the robot's segment.
                let axis = pose.rotation * Vector3::z() * half_length;
                let centre = Point3::from(pose.translation.vector);
                let reference =
                    segment_segment_reference(&c, &(centre - axis), &(centre + axis)) - radius;
                assert!(
                    (ours.distance - reference).abs() <= 1e-9,
                    "{message}; reference {reference}"
                );
            }
            if theirs >= 0.0 {
                // parry3d's GJK stops within some µm on curved pairs (ours is closed form, or
                // a 1e-10 golden-section search for boxes).
                assert!((ours.distance - theirs).abs() <= 5e-5, "{message}");
            } else if matches!(shape, Shape::Box { .. }) {
                // Inside a box ours is the depth of the axis's deepest point; parry3d's is the
                // separating translation, at least as deep.
                assert!(
                    ours.distance < 1e-9 && ours.distance >= theirs - 1e-6,
                    "{message}"
                );
            } else {
                // parry3d's depth comes from EPA, good to ~1e-6.
                assert!((ours.distance - theirs).abs() <= 1e-5, "{message}");
            }
            // The witness point is on the segment; the normal is a unit vector but where the
            // axis crosses a box edge-on (a combination of two face normals).
            if !matches!(shape, Shape::Box { .. }) || ours.distance > 0.0 {
                assert!((ours.normal.norm() - 1.0).abs() < 1e-9, "{message}");
            }
            let on_segment =
                (ours.point - a).cross(&(b - a)).norm() <= 1e-9 * (b - a).norm().max(1.0);
            assert!(
                on_segment,
                "{shape:?}: witness {:?} is off the segment",
                ours.point
            );
            checked[k][usize::from(theirs < 0.0)] += 1;
        }
    }
    for (shape, [apart, overlapping]) in shapes.iter().zip(checked) {
        assert!(
            apart > 100 && overlapping > 100,
            "{shape:?}: {apart} apart, {overlapping} overlapping"
        );
    }
}

fn only_world(robot: &Robot) -> Robot {
    let mut r = robot.clone();
    r.tasks = TaskSettings {
        weights: PerTask::from_fn(|k| {
            if k == TaskKind::WorldCollision {
                1.0
            } else {
                0.0
            }
        }),
        ..robot.tasks
    };
    r
}

fn obstacle(id: &str, shape: Shape, pose: Isometry3<f64>) -> Obstacle {
    Obstacle {
        id: id.into(),
        shape,
        pose,
    }
}

#[test]
fn world_collision_gradient_matches_finite_differences_near_obstacles() {
    for name in ROBOTS {
        let robot = only_world(&robot(name));
        let mut objective = robot.objective();
        let mut kin = KinematicState::new(&robot.model);
        let mut rng = Rng(11);
        let mut checked = 0;
        for _ in 0..400 {
            let q = rng.configuration(&robot, 0.01);
            kin.update(&robot.model, &q);
            // Obstacles near a random point of a random moving capsule, so the pairs are in
            // the wall region or overlapping.
            let capsules = &objective.world().capsules;
            let capsule =
                capsules[(rng.next_f64() * capsules.len() as f64) as usize % capsules.len()];
            let placed = capsule.place(&kin);
            let t = rng.next_f64();
            let near = placed.start + (placed.end - placed.start) * t;
            let offset = Vector3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            )
            .normalize()
                * (placed.radius + rng.uniform(0.0, 0.06));
            let at = |p: Point3<f64>, rng: &mut Rng| {
                Isometry3::from_parts(Translation3::from(p.coords), random_pose(rng, 0.0).rotation)
            };
            let floor = Isometry3::from_parts(
                Translation3::from((near - offset * 1.2).coords),
                UnitQuaternion::rotation_between(&Vector3::z(), &offset)
                    .unwrap_or_else(UnitQuaternion::identity),
            );
            let candidates = [
                obstacle(
                    "ball",
                    Shape::Sphere { radius: 0.03 },
                    at(near + offset * 1.6, &mut rng),
                ),
                obstacle(
                    "box",
                    Shape::Box {
                        half_extents: [0.04, 0.05, 0.03],
                    },
                    at(near - offset * 1.8, &mut rng),
                ),
                obstacle(
                    "pipe",
                    Shape::Capsule {
                        radius: 0.02,
                        half_length: 0.1,
                    },
                    at(near + offset.cross(&Vector3::z()) * 2.0, &mut rng),
                ),
                obstacle("floor", Shape::HalfSpace, floor),
            ];
            let mut world = World::default();
            world.add(candidates[checked % 4].clone()).unwrap();
            objective.set_world(&world);
            objective.set_tick(&Goals::default(), &[[0.0; MAX_DOF]; 3], 1.0 / 30.0);
            let n = q.len();
            let mut grad = vec![0.0; n];
            objective.eval(&q, Some(&mut grad));
            if grad.iter().all(|g| g.abs() < 1e-9) {
                continue;
            }
            for i in 0..n {
                // A box's distance comes from a search along the segment, to 1e-10 of its
                // length: differences over 2h = 2e-6 would carry that noise as ~5e-4 (as much
                // as a small derivative); over 2e-4 it is 5e-6, and the truncation error too.
                let h = match world.obstacles[0].shape {
                    Shape::Box { .. } => 1e-4,
                    _ => 1e-6,
                };
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let numeric = (objective.eval(&qp, None) - objective.eval(&qm, None)) / (2.0 * h);
                let label = format!("{name}, {:?}: ∂/∂q{i} at {q:?}", world.obstacles[0].shape);
                let rel = match world.obstacles[0].shape {
                    Shape::Box { .. } => 1e-3,
                    _ => 1e-4,
                };
                assert_nearly_equal(numeric, grad[i], rel, 1e-5, &label);
            }
            checked += 1;
            if checked >= 25 {
                break;
            }
        }
        assert!(
            checked >= 25,
            "{name}: only {checked} configurations with a gradient"
        );
    }
}

#[test]
fn world_file_errors_name_the_file_the_obstacle_and_the_key() {
    let ok = r#"
min_distance = 0.03
[[obstacle]]
id = "table"
shape = "box"
position = [0.5, 0.0, -0.05]
quaternion = [0.0, 0.0, 0.0, 1.0]
half_extents = [0.4, 0.6, 0.05]
[[obstacle]]
id = "ball"
shape = "sphere"
position = [0.4, 0.2, 0.3]
radius = 0.1
[[obstacle]]
id = "pole"
shape = "capsule"
position = [0.0, 0.6, 0.5]
radius = 0.05
half_length = 0.5
[[obstacle]]
id = "floor"
shape = "halfspace"
position = [0.0, 0.0, -0.1]
"#;
    let world = World::from_toml(ok, "w.toml").unwrap();
    assert_eq!(world.min_distance, 0.03);
    assert_eq!(world.obstacles.len(), 4);
    assert_eq!(
        world.obstacles[2].shape,
        Shape::Capsule {
            radius: 0.05,
            half_length: 0.5
        }
    );
    assert_eq!(
        World::from_toml("", "empty.toml").unwrap(),
        World::default()
    );

    let obstacle =
        |body: &str| format!("[[obstacle]]\nid = \"x\"\nposition = [0.0, 0.0, 0.0]\n{body}");
    let cases = [
        (
            obstacle("shape = \"sphere\"\nradius = 0.1\ncolour = 1"),
            "colour",
        ),
        (obstacle("shape = \"sphere\""), "radius"),
        (obstacle("shape = \"capsule\"\nradius = 0.1"), "half_length"),
        (obstacle("shape = \"box\""), "half_extents"),
        (
            obstacle("shape = \"box\"\nhalf_extents = [0.1, -0.1, 0.1]"),
            "half_extents",
        ),
        (
            obstacle("shape = \"sphere\"\nradius = 0.1\nhalf_extents = [1.0, 1.0, 1.0]"),
            "half_extents",
        ),
        (obstacle("shape = \"cone\""), "shape"),
        (
            obstacle("shape = \"sphere\"\nradius = 0.1\nquaternion = [0.0, 0.0, 0.0, 2.0]"),
            "quaternion",
        ),
        (
            format!(
                "{}\n{}",
                obstacle("shape = \"halfspace\""),
                obstacle("shape = \"halfspace\"")
            ),
            "id",
        ),
        ("min_distance = -1.0".to_owned(), "min_distance"),
    ];
    for (text, key) in cases {
        let e = World::from_toml(&text, "bad_world.toml").unwrap_err();
        let message = e.to_string();
        assert!(message.contains("bad_world.toml"), "{message}");
        assert!(message.contains(key), "{key}: {message}");
        if key != "colour" && key != "min_distance" {
            assert!(message.contains("\"x\""), "names the obstacle: {message}");
        }
        assert!(matches!(
            e,
            ConfigError::Toml { .. } | ConfigError::Invalid { .. }
        ));
    }
}

/// The smallest distance from the robot's moving capsules to a box, computed here: the capsule
/// axes sampled every 0.5 mm, each sample's distance to the box by clamping in the box frame.
fn independent_box_distance(
    robot: &Robot,
    q: &[f64],
    pose: &Isometry3<f64>,
    half: &Vector3<f64>,
) -> f64 {
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, q);
    let mut best = f64::INFINITY;
    for c in &robot.self_collision.capsules {
        if robot.model.links[c.link].movers == 0 {
            continue;
        }
        let link = kin.pose(c.link);
        let (a, b) = (robot.base * (link * c.start), robot.base * (link * c.end));
        let samples = ((b - a).norm() / 0.0005).ceil().max(1.0) as usize;
        for k in 0..=samples {
            let p = pose.inverse_transform_point(&(a + (b - a) * (k as f64 / samples as f64)));
            let clamped = Vector3::new(
                p.x.clamp(-half.x, half.x),
                p.y.clamp(-half.y, half.y),
                p.z.clamp(-half.z, half.z),
            );
            let outside = (p.coords - clamped).norm();
            let inside = (half - p.coords.abs()).min();
            let d = if outside > 0.0 { outside } else { -inside };
            best = best.min(d - c.radius);
        }
    }
    best
}

/// tool0 at `position`, pointing straight down (exact), free to spin about its axis.
fn down_goal(position: [f64; 3]) -> Goals {
    let down = [
        -std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
        0.0,
        0.0,
    ];
    let mut ranges = [DofRange::EXACT; 6];
    ranges[5] = DofRange::FREE;
    let mut goals = Goals::default();
    goals.poses[0] = Some(PoseGoal::new(0, position, down, ranges).unwrap());
    goals
}

fn circle_goal(robot: &Robot, theta: f64) -> Goals {
    let centre = [0.4869, 0.10915 - 0.1, 0.431859];
    let position = [
        centre[0],
        centre[1] + 0.1 * theta.cos(),
        centre[2] + 0.1 * theta.sin(),
    ];
    let _ = robot;
    down_goal(position)
}

#[test]
fn a_box_moved_into_a_tracked_circle_is_kept_clear_and_tracking_resumes() {
    let robot = robot("ur5");
    let mut generator = robot.motion_generator();
    let dt = 1.0 / 100.0;
    let half = Vector3::new(0.05, 0.05, 0.05);
    // The box sits 3 cm over the circle's top (the wrist housings rise 0.18 m over the tool),
    // at first far to the side.
    let inside = Isometry3::translation(0.4869 + 0.02, 0.00915, 0.431859 + 0.13);
    let away = Isometry3::translation(1.5, 1.5, 1.5);
    let box_world = |pose: Isometry3<f64>| {
        let mut w = World {
            min_distance: 0.02,
            obstacles: Vec::new(),
        };
        w.add(obstacle(
            "box",
            Shape::Box {
                half_extents: [half.x, half.y, half.z],
            },
            pose,
        ))
        .unwrap();
        w
    };
    generator.set_world(&box_world(away));
    let mut closest = f64::INFINITY;
    let mut worst_tracking_while_free: f64 = 0.0;
    let mut worst_tracking_while_blocked: f64 = 0.0;
    let mut too_close_ticks = 0;
    let ticks = 1200;
    for k in 0..ticks {
        let theta = 2.0 * std::f64::consts::PI * (k as f64 * dt) / 4.0;
        // Seconds 3–8: the box is in the path; before and after, away.
        if k == 300 {
            generator.set_world(&box_world(inside));
        }
        if k == 800 {
            generator.set_world(&box_world(away));
        }
        let answer = generator.step(&circle_goal(&robot, theta), dt).unwrap();
        let q = answer.joints();
        if (300..800).contains(&k) {
            let d = independent_box_distance(&robot, q, &inside, &half);
            if k == 300 {
                // Moved in clear of the arm (the limit keeps a distance; it cannot undo one
                // already lost) while the tool is at the circle's bottom.
                assert!(d >= 0.02, "the box came in {d} m from the arm");
            }
            closest = closest.min(d);
            too_close_ticks += usize::from(answer.too_close);
            let reported = answer.world_distance.unwrap();
            assert!(
                (reported - d).abs() < 1e-3,
                "tick {k}: reported {reported}, measured {d}"
            );
        }
        let error = answer.pose_errors[0][..3]
            .iter()
            .map(|e| e * e)
            .sum::<f64>()
            .sqrt();
        if (200..300).contains(&k) || k >= 1000 {
            worst_tracking_while_free = worst_tracking_while_free.max(error);
        }
        if (300..800).contains(&k) {
            worst_tracking_while_blocked = worst_tracking_while_blocked.max(error);
        }
    }
    println!(
        "closest {closest:.4} m, {too_close_ticks} ticks below min_distance, tracking error \
         while free {worst_tracking_while_free:.2e} m, while blocked {worst_tracking_while_blocked:.3} m"
    );
    // The box was in the way: the tool left the circle to keep clear of it.
    assert!(
        worst_tracking_while_blocked > 0.01,
        "tracking error while blocked {worst_tracking_while_blocked}"
    );
    assert!(
        closest >= 0.02 - 0.001,
        "the robot came within {closest} m of the box"
    );
    assert!(
        worst_tracking_while_free < 1e-4,
        "tracking error while free {worst_tracking_while_free}"
    );
}

#[test]
fn a_floor_the_goal_dips_under_stops_the_tool() {
    let robot = robot("ur5");
    let mut generator = robot.motion_generator();
    // The UR5 on a 3 cm mounting plate: the floor 3 cm under its base link's origin (its
    // shoulder capsule, a near-sphere around the shoulder housing, dips 3.5 mm under the base
    // plane, and only the first joint moves it: on the floor itself it could never be clear).
    let floor = -0.03;
    let mut world = World {
        min_distance: 0.02,
        obstacles: Vec::new(),
    };
    world
        .add(obstacle(
            "floor",
            Shape::HalfSpace,
            Isometry3::translation(0.0, 0.0, floor),
        ))
        .unwrap();
    generator.set_world(&world);
    let dt = 1.0 / 100.0;
    let mut lowest = f64::INFINITY;
    let mut tool_lowest = f64::INFINITY;
    let mut kin = KinematicState::new(&robot.model);
    let ee = robot.model.chains[0].ee_link;
    for k in 0..700 {
        // The goal sinks from 0.43 m to 0.1 m under the floor, and stays there.
        let z = (0.431859 - 0.001 * k as f64).max(-0.1);
        let answer = generator
            .step(&down_goal([0.4869, 0.10915, z]), dt)
            .unwrap();
        kin.update(&robot.model, answer.joints());
        tool_lowest = tool_lowest.min(kin.pose(ee).translation.z - floor);
        // The lowest point of every moving capsule's surface, from the kinematics alone.
        for c in &robot.self_collision.capsules {
            if robot.model.links[c.link].movers == 0 {
                continue;
            }
            let link = kin.pose(c.link);
            let low = (link * c.start).z.min((link * c.end).z) - c.radius - floor;
            lowest = lowest.min(low);
        }
    }
    println!(
        "lowest capsule surface {lowest:.4} m, tool frame at {tool_lowest:.4} m over the floor"
    );
    assert!(lowest >= 0.02 - 0.001, "a capsule went down to {lowest}");
    // The tool did go down towards the goal: it stopped near the floor, not up at the start.
    assert!(tool_lowest < 0.2, "the tool stayed at {tool_lowest}");
}
