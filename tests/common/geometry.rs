//! Distances on a robot's own capsules computed here (segments by golden-section search, planes
//! analytically) and by parry3d (boxes), for checking the solver's distance limits with geometry
//! that is not the solver's.
#![allow(dead_code)]

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::{Pose3, Rot3, Vector as PVector};
use parry3d_f64::shape::{Capsule as PCapsule, Cuboid, Shape as PShape};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;
use rangedik_core::world::{Shape, World};

/// nalgebra's vector as parry3d's.
pub fn pv(v: &Vector3<f64>) -> PVector {
    PVector::new(v.x, v.y, v.z)
}

/// nalgebra's isometry as parry3d's pose.
pub fn ppose(iso: &Isometry3<f64>) -> Pose3 {
    let q = iso.rotation.quaternion();
    Pose3::from_parts(
        pv(&iso.translation.vector),
        Rot3::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// parry3d's signed distance of two shapes at their poses: its distance query when apart, minus
/// its contact depth when overlapping.
fn signed(p1: &Pose3, s1: &dyn PShape, p2: &Pose3, s2: &dyn PShape) -> f64 {
    let d = parry3d_f64::query::distance(p1, s1, p2, s2)
        .expect("parry3d supports the pair")
        .distance;
    if d > 0.0 {
        return d;
    }
    parry3d_f64::query::contact(p1, s1, p2, s2, 0.0)
        .expect("parry3d supports the pair")
        .expect("overlapping shapes are in contact")
        .dist
}

/// A robot's capsules in the world frame at one configuration.
pub struct Placed {
    /// Per capsule: segment ends (world frame), radius, whether a joint moves it.
    pub capsules: Vec<(Point3<f64>, Point3<f64>, f64, bool)>,
}

/// The robot's capsules at `q`, placed with the robot's FK and base pose.
pub fn place(robot: &Robot, q: &[f64]) -> Placed {
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, q);
    let capsules = robot
        .self_collision
        .capsules
        .iter()
        .map(|c| {
            let link = kin.pose(c.link);
            (
                robot.base * (link * c.start),
                robot.base * (link * c.end),
                c.radius,
                robot.model.links[c.link].movers != 0,
            )
        })
        .collect();
    Placed { capsules }
}

fn capsule_shape(c: &(Point3<f64>, Point3<f64>, f64, bool)) -> PCapsule {
    PCapsule::new(pv(&c.0.coords), pv(&c.1.coords), c.2)
}

/// The distance between segments `[a0, a1]` and `[b0, b1]`: a golden-section search along the
/// first of the (convex) distance from its point to the second segment, which is clamped
/// projection. Independent of parry3d's and the solver's closest-point code, and exact to
/// ~1e-12 (parry3d's GJK on two capsules was measured 13 µm off on the UR5's wrist pairs).
pub fn segment_segment(
    a0: &Point3<f64>,
    a1: &Point3<f64>,
    b0: &Point3<f64>,
    b1: &Point3<f64>,
) -> f64 {
    let at = |t: f64| {
        let x = a0 + (a1 - a0) * t;
        let pq = b1 - b0;
        let u = ((x - b0).dot(&pq) / pq.norm_squared().max(1e-300)).clamp(0.0, 1.0);
        (x - (b0 + pq * u)).norm()
    };
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let g = (5.0_f64.sqrt() - 1.0) / 2.0;
    let (mut m1, mut m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut f1, mut f2) = (at(m1), at(m2));
    for _ in 0..64 {
        if f1 <= f2 {
            hi = m2;
            m2 = m1;
            f2 = f1;
            m1 = hi - g * (hi - lo);
            f1 = at(m1);
        } else {
            lo = m1;
            m1 = m2;
            f1 = f2;
            m2 = lo + g * (hi - lo);
            f2 = at(m2);
        }
    }
    at(0.5 * (lo + hi)).min(at(0.0)).min(at(1.0))
}

/// Every checked self-collision pair's distance at `q`, in the robot's pair order.
pub fn self_distances(robot: &Robot, q: &[f64]) -> Vec<f64> {
    let placed = place(robot, q);
    robot
        .self_collision
        .pairs
        .iter()
        .map(|&(a, b)| {
            let (ca, cb) = (&placed.capsules[a], &placed.capsules[b]);
            segment_segment(&ca.0, &ca.1, &cb.0, &cb.1) - ca.2 - cb.2
        })
        .collect()
}

/// Every moving capsule's distance to every obstacle of `world` at `q` (capsule-major).
pub fn world_distances(robot: &Robot, world: &World, q: &[f64]) -> Vec<f64> {
    let placed = place(robot, q);
    let id = Pose3::IDENTITY;
    let mut out = Vec::new();
    for c in placed.capsules.iter().filter(|c| c.3) {
        let capsule = capsule_shape(c);
        for o in &world.obstacles {
            let centre = Point3::from(o.pose.translation.vector);
            let d = match o.shape {
                // Spheres, capsules and half-spaces exactly, here; boxes by parry3d.
                Shape::Sphere { radius } => {
                    segment_segment(&c.0, &c.1, &centre, &centre) - c.2 - radius
                }
                Shape::Capsule {
                    radius,
                    half_length,
                } => {
                    let axis = o.pose.rotation * Vector3::z() * half_length;
                    segment_segment(&c.0, &c.1, &(centre - axis), &(centre + axis)) - c.2 - radius
                }
                Shape::HalfSpace => {
                    let n = o.pose.rotation * Vector3::z();
                    n.dot(&(c.0 - centre)).min(n.dot(&(c.1 - centre))) - c.2
                }
                Shape::Box { half_extents } => {
                    let cuboid = Cuboid::new(pv(&Vector3::from(half_extents)));
                    signed(&ppose(&o.pose), &cuboid, &id, &capsule)
                }
            };
            out.push(d);
        }
    }
    out
}

/// The smallest of `distances` (∞ for none).
pub fn smallest(distances: &[f64]) -> f64 {
    distances.iter().copied().fold(f64::INFINITY, f64::min)
}
