//! The distance limits' test scenes, shared by the solver's tests, the daemon's test and the
//! bench (each takes this file with `#[path]`): the tool's position, a position goal with the
//! rotation free, the points the tool is asked to through each robot's own body, the UR5's
//! forearm, and a UR5 configuration in self-collision.
#![allow(dead_code)]

use nalgebra::{Point3, Vector3};
use rangedik_core::goals::{Goals, PoseGoal};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;
use rangedik_core::solver::DistanceLimits;

/// Per shipped robot, a point its tool reaches exactly without the limits, through its own body
/// (the deepest of a grid scanned around each base).
pub const INTO_THE_BODY: [(&str, [f64; 3]); 3] = [
    ("ur5", [-0.1, 0.1, 0.1]),
    ("panda", [-0.1, 0.0, 0.1]),
    ("sawyer", [0.0, 0.0, 0.1]),
];

/// The tool frame's position at `q`.
pub fn tool(robot: &Robot, q: &[f64]) -> Vector3<f64> {
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, q);
    kin.pose(robot.model.chains[0].ee_link).translation.vector
}

/// The tool at `p`, position exact, rotation free.
pub fn position_goal(p: Vector3<f64>) -> Goals {
    let free = f64::INFINITY;
    let goal = PoseGoal::with_tolerances(
        0,
        [p.x, p.y, p.z],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, free, free, free],
    )
    .expect("a valid goal");
    Goals::pose(goal)
}

/// The middle of the UR5's forearm capsule at q0.
pub fn forearm_middle(r: &Robot) -> Point3<f64> {
    let mut kin = KinematicState::new(&r.model);
    kin.update(&r.model, &r.q0);
    let forearm = r
        .self_collision
        .capsules
        .iter()
        .find(|c| r.model.links[c.link].name == "forearm_link")
        .expect("the UR5 has a forearm capsule");
    let link = kin.pose(forearm.link);
    nalgebra::center(&(link * forearm.start), &(link * forearm.end))
}

/// The UR5 with its wrist inside its shoulder: the tool pulled through its own body (1 s at
/// 1 kHz, then held 0.5 s) by the solver with the limits off.
pub fn ur5_in_collision(r: &Robot) -> Vec<f64> {
    let mut g = r.motion_generator();
    g.set_distance_limits(DistanceLimits::Off);
    let (start, inside) = (tool(r, &r.q0), Vector3::from(INTO_THE_BODY[0].1));
    let mut q = Vec::new();
    for k in 0..1500 {
        let p = start + (inside - start) * (k as f64 / 1000.0).min(1.0);
        q = g.step(&position_goal(p), 1e-3).unwrap().joints().to_vec();
    }
    q
}
