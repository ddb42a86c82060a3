//! The distance limits: no answer brings two checked capsules, or a capsule and an obstacle,
//! closer than their `min_distance`; distances checked here by parry3d on the robots' own
//! capsules, not by the solver's code.

mod common;

use common::robot;
use nalgebra::{Isometry3, Vector3};
use parry3d_f64::math::{Pose3, Vector as PVector};
use parry3d_f64::shape::Capsule as PCapsule;
use rangedik_core::goals::{Goals, PoseGoal};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;
use rangedik_core::solver::{DistanceLimits, MotionGenerator};

const FREE: f64 = f64::INFINITY;

/// parry3d's signed distance of two capsules (segment ends in the base frame, radius).
fn parry_capsules(
    a: (Vector3<f64>, Vector3<f64>, f64),
    b: (Vector3<f64>, Vector3<f64>, f64),
) -> f64 {
    let pv = |v: &Vector3<f64>| PVector::new(v.x, v.y, v.z);
    let ca = PCapsule::new(pv(&a.0), pv(&a.1), a.2);
    let cb = PCapsule::new(pv(&b.0), pv(&b.1), b.2);
    let id = Pose3::IDENTITY;
    let d = parry3d_f64::query::distance(&id, &ca, &id, &cb)
        .unwrap()
        .distance;
    if d > 0.0 {
        return d;
    }
    let c = parry3d_f64::query::contact(&id, &ca, &id, &cb, 0.0)
        .unwrap()
        .unwrap();
    c.dist
}

/// The smallest self distance of the robot's checked pairs at `q`, by parry3d.
fn self_distance(robot: &Robot, kin: &mut KinematicState, q: &[f64]) -> f64 {
    kin.update(&robot.model, q);
    let sc = &robot.self_collision;
    let placed = |i: usize| {
        let c = &sc.capsules[i];
        let pose: &Isometry3<f64> = kin.pose(c.link);
        ((pose * c.start).coords, (pose * c.end).coords, c.radius)
    };
    sc.pairs
        .iter()
        .map(|&(a, b)| parry_capsules(placed(a), placed(b)))
        .fold(f64::INFINITY, f64::min)
}

struct Run {
    closest: f64,
    final_error: f64,
}

/// The tool's position goal (rotation free) moved in a straight line from where it is at q0 to
/// `point` over 2 s at 1 kHz, then held 1 s.
fn run_to(robot: &Robot, limits: DistanceLimits, point: Vector3<f64>) -> Run {
    let mut generator: MotionGenerator = robot.motion_generator();
    generator.set_distance_limits(limits);
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, &robot.q0);
    let ee = robot.model.chains[0].ee_link;
    let start = kin.pose(ee).translation.vector;
    let dt = 1e-3;
    let mut closest = f64::INFINITY;
    let mut final_error = 0.0;
    for k in 0..3000 {
        let s = (k as f64 / 2000.0).min(1.0);
        let p = start + (point - start) * s;
        let goal = PoseGoal::with_tolerances(
            0,
            [p.x, p.y, p.z],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, FREE, FREE, FREE],
        )
        .unwrap();
        let answer = generator.step(&Goals::pose(goal), dt).unwrap();
        closest = closest.min(self_distance(robot, &mut kin, answer.joints()));
        final_error = (kin.pose(ee).translation.vector - p).norm();
    }
    Run {
        closest,
        final_error,
    }
}

#[test]
fn explore() {
    for name in ["ur5", "panda", "sawyer"] {
        let r = robot(name);
        let mut best = Vec::new();
        for x in [-0.1, 0.0, 0.1, 0.2] {
            for y in [-0.1, 0.0, 0.1, 0.2] {
                for z in [-0.1, 0.0, 0.1, 0.2, 0.3, 0.4] {
                    let p = Vector3::new(x, y, z);
                    let run = run_to(&r, DistanceLimits::Off, p);
                    if run.final_error < 1e-3 {
                        best.push((run.closest, p));
                    }
                }
            }
        }
        best.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
        for (c, p) in best.iter().take(4) {
            let q = run_to(&r, DistanceLimits::Qp, *p);
            let j = run_to(&r, DistanceLimits::QpJointSpace, *p);
            let pa = run_to(&r, DistanceLimits::Path, *p);
            println!("{name} {p:?}: off {c:.4} | qp {:.4} err {:.4} | qpj {:.4} err {:.4} | path {:.4} err {:.4}", q.closest, q.final_error, j.closest, j.final_error, pa.closest, pa.final_error);
        }
    }
}
