//! The 3D scene of a session recording, in Foxglove's well-known schemas (protobuf, from the
//! `foxglove` crate's message types), so that Foxglove shows the robot following its goals and
//! rerun reads its transforms. Encoded on the recorder thread, never on a worker.
//!
//! | topic | schema | when |
//! | --- | --- | --- |
//! | `/tf` | `foxglove.FrameTransforms` | `world` → each link (forward kinematics of the answer) |
//! | `/joint_states` | `foxglove.JointStates` | each answer's joints, velocities by difference |
//! | `/scene/robot` | `foxglove.SceneUpdate` | once: each capsule as a cylinder and two spheres, locked to its link |
//! | `/scene/goals` | `foxglove.SceneUpdate` | each goal pose with its tolerance box, the look-at target and cone |
//! | `/scene/world` | `foxglove.SceneUpdate` | the obstacles, at the start and on each update |
//!
//! `/tf`, `/joint_states` and `/scene/goals` are written at most every [`SCENE_PERIOD`] of the
//! answers' send times (a viewer needs no more; the wire channels keep every tick).

use std::time::Duration;

use foxglove::messages::{
    scene_entity_deletion, Color, CubePrimitive, CylinderPrimitive, FrameTransform,
    FrameTransforms, JointState, JointStates, Pose, Quaternion, SceneEntity, SceneEntityDeletion,
    SceneUpdate, SpherePrimitive, Timestamp, Vector3,
};
use foxglove::Encode;
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3 as V3};
use rangedik_client::protocol::{self as wire, ObstacleShape, FLAG_LOOK_AT};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;

use crate::recording::RecordedWorld;

/// The least time between two scene samples.
pub const SCENE_PERIOD: Duration = Duration::from_millis(10);

/// The scene's topics.
pub mod topic {
    /// Link transforms.
    pub const TF: &str = "/tf";
    /// Joint states.
    pub const JOINT_STATES: &str = "/joint_states";
    /// The robot's capsules.
    pub const ROBOT: &str = "/scene/robot";
    /// Goals.
    pub const GOALS: &str = "/scene/goals";
    /// Obstacles.
    pub const WORLD: &str = "/scene/world";
}

/// The root frame.
pub const WORLD_FRAME: &str = "world";

/// A schema's name, encoding and bytes, for `mcap::Writer::add_schema`.
pub fn schema<T: Encode>() -> (String, String, Vec<u8>) {
    let s = T::get_schema().expect("the well-known schemas have one");
    (s.name, s.encoding, s.data.into_owned())
}

/// A message's protobuf bytes.
pub fn encode<T: Encode>(message: &T) -> Vec<u8> {
    let mut buf = Vec::with_capacity(message.encoded_len().unwrap_or(256));
    // A Vec grows: encoding into it cannot run out of room.
    let _ = message.encode(&mut buf);
    buf
}

fn timestamp(ns: u64) -> Timestamp {
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn vector(v: &V3<f64>) -> Vector3 {
    Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn quaternion(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

fn pose(p: &Isometry3<f64>) -> Pose {
    Pose {
        position: Some(vector(&p.translation.vector)),
        orientation: Some(quaternion(&p.rotation)),
    }
}

fn colour(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

/// A capsule of radius `r` from `a` to `b`: a cylinder along the segment and a sphere at each
/// end (Foxglove has no capsule primitive).
fn capsule(entity: &mut SceneEntity, a: &Point3<f64>, b: &Point3<f64>, r: f64, c: Option<Color>) {
    let axis = b - a;
    let length = axis.norm();
    let rotation = UnitQuaternion::rotation_between(&V3::z(), &axis)
        .or_else(|| {
            (length > 0.0)
                .then(|| UnitQuaternion::from_axis_angle(&V3::x_axis(), std::f64::consts::PI))
        })
        .unwrap_or_else(UnitQuaternion::identity);
    let centre = nalgebra::center(a, b);
    entity.cylinders.push(CylinderPrimitive {
        pose: Some(pose(&Isometry3::from_parts(centre.coords.into(), rotation))),
        size: Some(Vector3 {
            x: 2.0 * r,
            y: 2.0 * r,
            z: length,
        }),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: c,
    });
    for end in [a, b] {
        entity.spheres.push(SpherePrimitive {
            pose: Some(pose(&Isometry3::translation(end.x, end.y, end.z))),
            size: Some(Vector3 {
                x: 2.0 * r,
                y: 2.0 * r,
                z: 2.0 * r,
            }),
            color: c,
        });
    }
}

fn entity(at: u64, frame: &str, id: String, frame_locked: bool) -> SceneEntity {
    SceneEntity {
        timestamp: Some(timestamp(at)),
        frame_id: frame.to_owned(),
        id,
        lifetime: Some(foxglove::messages::Duration::new(0, 0)),
        frame_locked,
        ..Default::default()
    }
}

/// The robot's capsules, each locked to its link's frame.
pub fn robot_scene(at: u64, robot: &Robot) -> SceneUpdate {
    let model = &robot.model;
    let entities = robot
        .self_collision
        .capsules
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let link = &model.links[c.link].name;
            let mut e = entity(at, link, format!("capsule/{k}/{link}"), true);
            capsule(
                &mut e,
                &c.start,
                &c.end,
                c.radius,
                colour(0.16, 0.44, 0.86, 0.45),
            );
            e
        })
        .collect();
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// The obstacles, replacing the ones before.
pub fn world_scene(at: u64, world: &RecordedWorld) -> SceneUpdate {
    let grey = colour(0.55, 0.55, 0.55, 0.6);
    let entities = world
        .obstacles
        .iter()
        .map(|(id, shape, t, q)| {
            let placed = Isometry3::from_parts(
                nalgebra::Translation3::new(t[0], t[1], t[2]),
                UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2])),
            );
            let mut e = entity(at, WORLD_FRAME, format!("obstacle/{id}"), false);
            let cube = |size: Vector3, at: Isometry3<f64>| CubePrimitive {
                pose: Some(pose(&at)),
                size: Some(size),
                color: grey,
            };
            match *shape {
                ObstacleShape::Sphere { radius } => e.spheres.push(SpherePrimitive {
                    pose: Some(pose(&placed)),
                    size: Some(Vector3 {
                        x: 2.0 * radius,
                        y: 2.0 * radius,
                        z: 2.0 * radius,
                    }),
                    color: grey,
                }),
                ObstacleShape::Capsule {
                    radius,
                    half_length,
                } => capsule(
                    &mut e,
                    &(placed * Point3::new(0.0, 0.0, -half_length)),
                    &(placed * Point3::new(0.0, 0.0, half_length)),
                    radius,
                    grey,
                ),
                ObstacleShape::Box { half_extents: h } => e.cubes.push(cube(
                    Vector3 {
                        x: 2.0 * h[0],
                        y: 2.0 * h[1],
                        z: 2.0 * h[2],
                    },
                    placed,
                )),
                // A half-space drawn as a 4 m square slab just below its plane.
                ObstacleShape::HalfSpace => e.cubes.push(cube(
                    Vector3 {
                        x: 4.0,
                        y: 4.0,
                        z: 0.002,
                    },
                    placed * Isometry3::translation(0.0, 0.0, -0.001),
                )),
            }
            e
        })
        .collect();
    replacing_all(at, entities)
}

/// An update that replaces every entity of its topic with `entities`.
fn replacing_all(at: u64, entities: Vec<SceneEntity>) -> SceneUpdate {
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: Some(timestamp(at)),
            r#type: scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities,
    }
}

/// The robot's state for the scene: its kinematics and the last sample.
pub struct SceneState {
    robot: Robot,
    kin: KinematicState,
    /// The last sample's time and joints (for velocities).
    last: Option<(u64, [f64; wire::MAX_DOF])>,
}

/// One sample of the moving scene.
pub struct Sample {
    /// `/tf`.
    pub transforms: FrameTransforms,
    /// `/joint_states`.
    pub joints: JointStates,
    /// `/scene/goals`.
    pub goals: SceneUpdate,
}

impl SceneState {
    /// The scene of `robot`.
    pub fn new(robot: Robot) -> Self {
        let kin = KinematicState::new(&robot.model);
        Self {
            robot,
            kin,
            last: None,
        }
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// A sample at `at` (ns) if [`SCENE_PERIOD`] has passed since the last one.
    pub fn sample(
        &mut self,
        at: u64,
        update: &wire::GoalUpdate,
        answer: &wire::Answer,
        look_at_cone: f64,
    ) -> Option<Sample> {
        let period = SCENE_PERIOD.as_nanos() as u64;
        if self.last.is_some_and(|(t, _)| at < t + period) {
            return None;
        }
        let model = &self.robot.model;
        let n = model.dof();
        self.kin.update(model, &answer.q[..n]);
        let base = self.robot.base;
        let transforms = model
            .links
            .iter()
            .enumerate()
            .map(|(i, link)| {
                let p = base * self.kin.pose(i);
                FrameTransform {
                    timestamp: Some(timestamp(at)),
                    parent_frame_id: WORLD_FRAME.to_owned(),
                    child_frame_id: link.name.clone(),
                    translation: Some(vector(&p.translation.vector)),
                    rotation: Some(quaternion(&p.rotation)),
                }
            })
            .collect();
        let velocity = |j: usize| {
            self.last.and_then(|(t, q)| {
                let dt = (at - t) as f64 * 1e-9;
                (dt > 0.0).then(|| (answer.q[j] - q[j]) / dt)
            })
        };
        let joints = JointStates {
            timestamp: Some(timestamp(at)),
            joints: model
                .vars
                .iter()
                .enumerate()
                .map(|(j, v)| JointState {
                    name: v.name.clone(),
                    position: Some(answer.q[j]),
                    velocity: velocity(j),
                    ..Default::default()
                })
                .collect(),
        };
        self.last = Some((at, answer.q));
        let goals = self.goals(at, update, look_at_cone);
        Some(Sample {
            transforms: FrameTransforms { transforms },
            joints,
            goals,
        })
    }

    /// Each active chain's goal as a box of its translational range at the goal pose (a 5 mm
    /// cube where exact, 2 m across where free), and the look-at target with the camera's cone.
    fn goals(&self, at: u64, update: &wire::GoalUpdate, look_at_cone: f64) -> SceneUpdate {
        let model = &self.robot.model;
        let base_frame = &model.links[0].name;
        let mut entities = Vec::new();
        let chains = model.chains.len().min(wire::MAX_CHAINS);
        for (c, goal) in update.chains[..chains].iter().enumerate() {
            if goal.active == 0 {
                continue;
            }
            entities.push(goal_box(at, base_frame, c, goal));
        }
        if update.flags & FLAG_LOOK_AT != 0 {
            entities.extend(self.look_at(at, base_frame, update, look_at_cone));
        }
        replacing_all(at, entities)
    }

    /// The look-at target as a small sphere and the cone of equally good view axes from the
    /// camera, if the robot has one.
    fn look_at(
        &self,
        at: u64,
        base_frame: &str,
        update: &wire::GoalUpdate,
        look_at_cone: f64,
    ) -> Option<SceneEntity> {
        let camera = self.robot.camera.as_ref()?;
        let target = Point3::from(update.look_at);
        let mut e = entity(at, base_frame, "look_at".into(), false);
        e.spheres.push(SpherePrimitive {
            pose: Some(pose(&Isometry3::translation(target.x, target.y, target.z))),
            size: Some(Vector3 {
                x: 0.02,
                y: 0.02,
                z: 0.02,
            }),
            color: colour(0.84, 0.15, 0.16, 0.9),
        });
        // The cone of equally good view axes: apex at the camera, as long as the target is
        // far, its half-angle the session's look_at_cone.
        let cam = self.kin.pose(camera.link);
        let apex = cam * camera.centre;
        let axis = cam.rotation * camera.axis.into_inner();
        let length = (target - apex).norm().max(0.05);
        let radius = length * look_at_cone.tan().min(10.0);
        let rotation = UnitQuaternion::rotation_between(&V3::z(), &axis)
            .unwrap_or_else(UnitQuaternion::identity);
        let middle = apex + axis * (0.5 * length);
        e.cylinders.push(CylinderPrimitive {
            pose: Some(pose(&Isometry3::from_parts(middle.coords.into(), rotation))),
            size: Some(Vector3 {
                x: 2.0 * radius,
                y: 2.0 * radius,
                z: length,
            }),
            // Narrow at the camera (bottom, −z), wide at the target's distance.
            bottom_scale: 0.0,
            top_scale: 1.0,
            color: colour(0.84, 0.15, 0.16, 0.15),
        });
        Some(e)
    }
}

/// Chain `c`'s goal as a box of its translational range at the goal pose (a 5 mm cube where
/// exact, 2 m across where free).
fn goal_box(at: u64, base_frame: &str, c: usize, goal: &wire::ChainGoal) -> SceneEntity {
    let p = goal.position;
    let q = goal.quaternion;
    let rotation =
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2]));
    let extent = |i: usize| {
        let w = goal.upper[i] - goal.lower[i];
        if w.is_finite() {
            w.max(0.005)
        } else {
            2.0
        }
    };
    let centre = |i: usize| {
        let (l, u) = (goal.lower[i], goal.upper[i]);
        if (u - l).is_finite() {
            0.5 * (l + u)
        } else {
            0.0
        }
    };
    let frame = Isometry3::from_parts(nalgebra::Translation3::new(p[0], p[1], p[2]), rotation);
    let boxed = frame * Isometry3::translation(centre(0), centre(1), centre(2));
    let mut e = entity(at, base_frame, format!("goal/{c}"), false);
    e.cubes.push(CubePrimitive {
        pose: Some(pose(&boxed)),
        size: Some(Vector3 {
            x: extent(0),
            y: extent(1),
            z: extent(2),
        }),
        color: colour(0.17, 0.63, 0.17, 0.3),
    });
    e
}
