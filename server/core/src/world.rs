//! The collision world: obstacles in the world frame (spheres, capsules, boxes, half-spaces),
//! read from a world file (TOML) or changed live, and the distance from a robot capsule to each,
//! with the witness point and normal its gradient needs.
//!
//! ```toml
//! min_distance = 0.03            # m, optional, default 0.02
//! [[obstacle]]
//! id = "table"                   # unique
//! shape = "box"                  # "sphere" | "capsule" | "box" | "halfspace"
//! position = [0.5, 0.0, -0.05]   # world frame, m
//! quaternion = [0.0, 0.0, 0.0, 1.0]   # xyzw, optional, default identity
//! half_extents = [0.4, 0.6, 0.05]     # box
//! # radius = 0.1                 # sphere and capsule
//! # half_length = 0.2            # capsule: its segment runs ±half_length along its local z
//! # halfspace: the plane through `position` whose normal is the local +z; free side is +z
//! ```
//!
//! Distances are closed form: point–segment for spheres, segment–segment for capsules, the
//! segment's lower end point for half-spaces, and for boxes the minimum over the robot's segment
//! of the box's signed distance (convex along the segment: a golden-section search in the box
//! frame, then the exact closest point). All are signed: negative when the robot capsule
//! penetrates. By the envelope theorem the gradient of a distance is `nᵀ J_p`, with `p` the
//! witness point on the robot capsule's axis and `n` the unit normal pointing from the obstacle
//! to the robot.

use std::path::Path;

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;

use crate::files::{invalid_value, parse_toml, read_text, ConfigError};
use crate::tasks::self_collision::{placed_distance, PlacedCapsule};

/// The default smallest allowed robot–obstacle distance (m).
pub const DEFAULT_MIN_DISTANCE: f64 = 0.02;
/// The most obstacles a world may hold.
pub const MAX_OBSTACLES: usize = 256;

/// An obstacle's shape, in its own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A ball of this radius about the origin.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A capsule: the segment ±`half_length` along local z, swept by `radius`.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Half the segment length (m).
        half_length: f64,
    },
    /// A box centred on the origin with these half extents along local x, y, z.
    Box {
        /// Half extents (m).
        half_extents: [f64; 3],
    },
    /// The half-space below the local x–y plane; the free side is local +z.
    HalfSpace,
}

impl Shape {
    /// The shape's name in the world file.
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Capsule { .. } => "capsule",
            Shape::Box { .. } => "box",
            Shape::HalfSpace => "halfspace",
        }
    }

    /// Checks the sizes: finite and positive (a capsule's half length may be 0).
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let positive = |key: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((key, format!("{v}: must be finite and > 0")))
            }
        };
        match *self {
            Shape::Sphere { radius } => positive("radius", radius),
            Shape::Capsule {
                radius,
                half_length,
            } => {
                positive("radius", radius)?;
                if half_length.is_finite() && half_length >= 0.0 {
                    Ok(())
                } else {
                    Err((
                        "half_length",
                        format!("{half_length}: must be finite and ≥ 0"),
                    ))
                }
            }
            Shape::Box { half_extents } => half_extents
                .iter()
                .try_for_each(|&h| positive("half_extents", h)),
            Shape::HalfSpace => Ok(()),
        }
    }
}

/// An obstacle: a shape at a pose in the world frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// Unique name.
    pub id: String,
    /// Shape.
    pub shape: Shape,
    /// Pose of the shape's frame in the world frame.
    pub pose: Isometry3<f64>,
}

/// The obstacles and the smallest allowed distance from any robot capsule to any of them.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// Smallest allowed surface distance (m).
    pub min_distance: f64,
    /// Obstacles, ids unique.
    pub obstacles: Vec<Obstacle>,
}

impl Default for World {
    fn default() -> Self {
        Self {
            min_distance: DEFAULT_MIN_DISTANCE,
            obstacles: Vec::new(),
        }
    }
}

/// What is wrong with a change to the world.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WorldError {
    /// Two obstacles with one id.
    #[error("obstacle {0:?}: the id is already in the world")]
    DuplicateId(String),
    /// No obstacle with this id.
    #[error("obstacle {0:?}: no such obstacle")]
    UnknownId(String),
    /// An empty id, or one over 63 bytes.
    #[error("obstacle id {0:?}: must be 1 to 63 bytes")]
    BadId(String),
    /// A size, position or quaternion is unusable.
    #[error("obstacle {id:?}: `{key}` = {why}")]
    Invalid {
        /// The obstacle.
        id: String,
        /// The key.
        key: &'static str,
        /// The value and what is wrong with it.
        why: String,
    },
    /// More than [`MAX_OBSTACLES`].
    #[error("the world is full ({MAX_OBSTACLES} obstacles)")]
    Full,
    /// `min_distance` is not finite and ≥ 0.
    #[error("min_distance = {0}: must be finite and ≥ 0")]
    BadMinDistance(f64),
    /// An obstacle around the robot's base: the base frame's origin, or the axis of a capsule
    /// no joint moves, inside it. No joint could take the base out (a floor or table the base
    /// stands on touches it, and is fine).
    #[error(
        "obstacle {id:?} encloses the base: the axis of {link:?}, which no joint moves, is \
         {depth:.4} m inside it; the robot could never get clear of it"
    )]
    EnclosesBase {
        /// The obstacle.
        id: String,
        /// The base link (or the link of the fixed capsule).
        link: String,
        /// How far inside (m).
        depth: f64,
    },
}

/// A pose from a position and a unit quaternion `[x, y, z, w]` (norm within 1e-6 of 1).
pub fn pose_of(
    position: [f64; 3],
    quaternion: [f64; 4],
) -> Result<Isometry3<f64>, (&'static str, String)> {
    if position.iter().any(|v| !v.is_finite()) {
        return Err(("position", format!("{position:?}: must be finite")));
    }
    let [x, y, z, w] = quaternion;
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if !norm.is_finite() || (norm - 1.0).abs() > 1e-6 {
        return Err((
            "quaternion",
            format!("{quaternion:?}: must be a unit quaternion x, y, z, w (norm {norm})"),
        ));
    }
    Ok(Isometry3::from_parts(
        Translation3::new(position[0], position[1], position[2]),
        UnitQuaternion::new_normalize(q),
    ))
}

impl World {
    /// Checks one obstacle on its own.
    pub fn check_obstacle(obstacle: &Obstacle) -> Result<(), WorldError> {
        if obstacle.id.is_empty() || obstacle.id.len() > 63 {
            return Err(WorldError::BadId(obstacle.id.clone()));
        }
        obstacle
            .shape
            .validate()
            .map_err(|(key, why)| WorldError::Invalid {
                id: obstacle.id.clone(),
                key,
                why,
            })
    }

    /// Adds an obstacle with a new id.
    pub fn add(&mut self, obstacle: Obstacle) -> Result<(), WorldError> {
        Self::check_obstacle(&obstacle)?;
        if self.obstacles.iter().any(|o| o.id == obstacle.id) {
            return Err(WorldError::DuplicateId(obstacle.id));
        }
        if self.obstacles.len() >= MAX_OBSTACLES {
            return Err(WorldError::Full);
        }
        self.obstacles.push(obstacle);
        Ok(())
    }

    /// Moves obstacle `id` to `pose`.
    pub fn move_to(&mut self, id: &str, pose: Isometry3<f64>) -> Result<(), WorldError> {
        let o = self
            .obstacles
            .iter_mut()
            .find(|o| o.id == id)
            .ok_or_else(|| WorldError::UnknownId(id.to_owned()))?;
        o.pose = pose;
        Ok(())
    }

    /// Removes obstacle `id`.
    pub fn remove(&mut self, id: &str) -> Result<Obstacle, WorldError> {
        let i = self
            .obstacles
            .iter()
            .position(|o| o.id == id)
            .ok_or_else(|| WorldError::UnknownId(id.to_owned()))?;
        Ok(self.obstacles.remove(i))
    }

    /// Removes every obstacle.
    pub fn clear(&mut self) {
        self.obstacles.clear();
    }

    /// Reads a world file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = read_text(path)?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// Parses a world file's text; errors name `file`, the obstacle and the key.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, ConfigError> {
        let raw: WorldFile = parse_toml(text, file)?;
        let min_distance = raw.min_distance.unwrap_or(DEFAULT_MIN_DISTANCE);
        if !(min_distance.is_finite() && min_distance >= 0.0) {
            return Err(invalid_value(
                file,
                "min_distance",
                min_distance.to_string(),
                "must be finite and ≥ 0",
            ));
        }
        let mut world = World {
            min_distance,
            obstacles: Vec::with_capacity(raw.obstacle.len()),
        };
        for (i, o) in raw.obstacle.into_iter().enumerate() {
            world.add(o.obstacle(file, i)?).map_err(|e| match e {
                WorldError::DuplicateId(id) => {
                    o.invalid(file, i, "id", format!("{id:?}"), "duplicate id")
                }
                other => o.invalid(file, i, "id", format!("{:?}", o.id), &other.to_string()),
            })?;
        }
        Ok(world)
    }

    /// The obstacles placed in a robot's base frame, whose pose in the world is `base`, into
    /// `out` (cleared first; allocates nothing once it has held them all).
    pub fn place(&self, base: &Isometry3<f64>, out: &mut Vec<PlacedObstacle>) {
        let to_base = base.inverse();
        out.clear();
        out.extend(
            self.obstacles
                .iter()
                .map(|o| PlacedObstacle::new(&o.shape, &(to_base * o.pose))),
        );
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorldFile {
    min_distance: Option<f64>,
    #[serde(default)]
    obstacle: Vec<ObstacleFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObstacleFile {
    id: String,
    shape: String,
    position: [f64; 3],
    quaternion: Option<[f64; 4]>,
    radius: Option<f64>,
    half_length: Option<f64>,
    half_extents: Option<[f64; 3]>,
}

impl ObstacleFile {
    /// An invalid value of key `key` of this obstacle, the `i`-th of `file`.
    fn invalid(&self, file: &str, i: usize, key: &str, value: String, why: &str) -> ConfigError {
        let key = format!("obstacle[{i}] ({:?}).{key}", self.id);
        invalid_value(file, &key, value, why)
    }

    /// The obstacle this entry describes, the `i`-th of `file`, its size and pose checked.
    fn obstacle(&self, file: &str, i: usize) -> Result<Obstacle, ConfigError> {
        let invalid = |key: &str, value: String, why: &str| self.invalid(file, i, key, value, why);
        let shape = self.shape(file, i)?;
        shape
            .validate()
            .map_err(|(key, why)| invalid(key, why, "invalid size"))?;
        let pose = pose_of(
            self.position,
            self.quaternion.unwrap_or([0.0, 0.0, 0.0, 1.0]),
        )
        .map_err(|(key, why)| invalid(key, why, "invalid pose"))?;
        Ok(Obstacle {
            id: self.id.clone(),
            shape,
            pose,
        })
    }

    /// The shape this entry names, from the keys its kind needs; a key it has no use for is
    /// an error.
    fn shape(&self, file: &str, i: usize) -> Result<Shape, ConfigError> {
        let invalid = |key: &str, value: String, why: &str| self.invalid(file, i, key, value, why);
        let need = |key: &str, v: Option<f64>| {
            v.ok_or_else(|| {
                invalid(
                    key,
                    "missing".into(),
                    &format!("a {} needs `{key}`", self.shape),
                )
            })
        };
        let forbid = |key: &str, present: bool| {
            if present {
                Err(invalid(
                    key,
                    "given".into(),
                    &format!("a {} has no `{key}`", self.shape),
                ))
            } else {
                Ok(())
            }
        };
        Ok(match self.shape.as_str() {
            "sphere" => {
                forbid("half_length", self.half_length.is_some())?;
                forbid("half_extents", self.half_extents.is_some())?;
                Shape::Sphere {
                    radius: need("radius", self.radius)?,
                }
            }
            "capsule" => {
                forbid("half_extents", self.half_extents.is_some())?;
                Shape::Capsule {
                    radius: need("radius", self.radius)?,
                    half_length: need("half_length", self.half_length)?,
                }
            }
            "box" => {
                forbid("radius", self.radius.is_some())?;
                forbid("half_length", self.half_length.is_some())?;
                Shape::Box {
                    half_extents: self.half_extents.ok_or_else(|| {
                        invalid(
                            "half_extents",
                            "missing".into(),
                            "a box needs `half_extents`",
                        )
                    })?,
                }
            }
            "halfspace" => {
                forbid("radius", self.radius.is_some())?;
                forbid("half_length", self.half_length.is_some())?;
                forbid("half_extents", self.half_extents.is_some())?;
                Shape::HalfSpace
            }
            other => {
                return Err(invalid(
                    "shape",
                    format!("{other:?}"),
                    "must be \"sphere\", \"capsule\", \"box\" or \"halfspace\"",
                ))
            }
        })
    }
}

/// An obstacle in a robot's base frame, ready for distance queries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlacedObstacle {
    /// Centre and radius.
    Sphere {
        /// Centre.
        centre: Point3<f64>,
        /// Radius.
        radius: f64,
    },
    /// Segment and radius, as a robot capsule is placed.
    Capsule(PlacedCapsule),
    /// Pose of the box frame and half extents.
    Box {
        /// Box frame in the base frame.
        pose: Isometry3<f64>,
        /// Half extents.
        half_extents: Vector3<f64>,
        /// Radius of the bounding sphere about the box centre.
        bound: f64,
    },
    /// A point on the plane and the unit normal of the free side.
    HalfSpace {
        /// A point on the plane.
        point: Point3<f64>,
        /// Unit normal, pointing to the free side.
        normal: Vector3<f64>,
    },
}

/// The signed distance from a robot capsule to an obstacle, with its witness point on the robot
/// capsule's axis and the direction from the obstacle towards the robot at that point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObstacleDistance {
    /// Surface-to-surface distance; when they overlap, minus the depth of the capsule's deepest
    /// point (for a box: the deepest point of its axis, less its radius; this is not the
    /// translation that would separate the two, which can be larger).
    pub distance: f64,
    /// Witness point on the robot capsule's segment, base frame.
    pub point: Point3<f64>,
    /// The distance's derivative with respect to moving the capsule rigidly: the unit normal
    /// from the obstacle to the robot, except where the capsule's axis crosses a box and its
    /// deepest point sits between two faces (then a combination of the two face normals).
    pub normal: Vector3<f64>,
}

impl PlacedObstacle {
    /// `shape` at `pose` (base frame).
    pub fn new(shape: &Shape, pose: &Isometry3<f64>) -> Self {
        match *shape {
            Shape::Sphere { radius } => PlacedObstacle::Sphere {
                centre: pose.translation.vector.into(),
                radius,
            },
            Shape::Capsule {
                radius,
                half_length,
            } => {
                let axis = pose.rotation * Vector3::z() * half_length;
                let centre: Point3<f64> = pose.translation.vector.into();
                PlacedObstacle::Capsule(PlacedCapsule {
                    start: centre - axis,
                    end: centre + axis,
                    radius,
                    centre,
                    bound: half_length + radius,
                })
            }
            Shape::Box { half_extents } => {
                let h = Vector3::from(half_extents);
                PlacedObstacle::Box {
                    pose: *pose,
                    half_extents: h,
                    bound: h.norm(),
                }
            }
            Shape::HalfSpace => PlacedObstacle::HalfSpace {
                point: pose.translation.vector.into(),
                normal: pose.rotation * Vector3::z(),
            },
        }
    }

    /// A lower bound on the surface distance to the robot capsule `c` (bounding spheres; for a
    /// half-space, the exact distance, which is as cheap).
    #[inline]
    pub fn distance_lower_bound(&self, c: &PlacedCapsule) -> f64 {
        match self {
            PlacedObstacle::Sphere { centre, radius } => {
                (c.centre - centre).norm() - c.bound - radius
            }
            PlacedObstacle::Capsule(o) => c.distance_lower_bound(o),
            PlacedObstacle::Box { pose, bound, .. } => {
                (c.centre.coords - pose.translation.vector).norm() - c.bound - bound
            }
            PlacedObstacle::HalfSpace { point, normal } => {
                normal
                    .dot(&(c.start - point))
                    .min(normal.dot(&(c.end - point)))
                    - c.radius
            }
        }
    }

    /// The signed distance from the robot capsule `c` to this obstacle.
    pub fn distance(&self, c: &PlacedCapsule) -> ObstacleDistance {
        match self {
            PlacedObstacle::Sphere { centre, radius } => {
                let point = closest_on_segment(&c.start, &c.end, centre);
                let (gap, normal) = gap_and_normal(&point, centre, c);
                ObstacleDistance {
                    distance: gap - c.radius - radius,
                    point,
                    normal,
                }
            }
            PlacedObstacle::Capsule(o) => {
                let d = placed_distance(c, o);
                ObstacleDistance {
                    distance: d.distance,
                    point: d.point_a,
                    normal: d.normal,
                }
            }
            PlacedObstacle::HalfSpace { point, normal } => {
                let (s0, s1) = (normal.dot(&(c.start - point)), normal.dot(&(c.end - point)));
                // Parallel to the plane: the midpoint (any point gives the same distance and
                // normal; the midpoint keeps the gradient symmetric).
                let witness = if (s0 - s1).abs() <= 1e-12 {
                    nalgebra::center(&c.start, &c.end)
                } else if s0 < s1 {
                    c.start
                } else {
                    c.end
                };
                ObstacleDistance {
                    distance: s0.min(s1) - c.radius,
                    point: witness,
                    normal: *normal,
                }
            }
            PlacedObstacle::Box {
                pose, half_extents, ..
            } => segment_box_distance(c, pose, half_extents),
        }
    }
}

/// The closest point of segment `[a, b]` to `p`.
#[inline]
pub fn closest_on_segment(a: &Point3<f64>, b: &Point3<f64>, p: &Point3<f64>) -> Point3<f64> {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 <= 1e-24 {
        return *a;
    }
    let t = ((p - a).dot(&ab) / len2).clamp(0.0, 1.0);
    a + ab * t
}

/// `|p − q|` and the unit direction from `q` to `p`; where they coincide, a direction
/// perpendicular to the capsule's axis (any is as good; this one is deterministic).
fn gap_and_normal(p: &Point3<f64>, q: &Point3<f64>, c: &PlacedCapsule) -> (f64, Vector3<f64>) {
    let delta = p - q;
    let gap = delta.norm();
    if gap > 1e-12 {
        return (gap, delta / gap);
    }
    let axis = (c.end - c.start)
        .try_normalize(1e-12)
        .unwrap_or(Vector3::z());
    let n = axis
        .cross(&Vector3::x())
        .try_normalize(1e-9)
        .unwrap_or_else(|| axis.cross(&Vector3::y()).normalize());
    (0.0, n)
}

/// The signed distance from point `p` (box frame) to the box `[-h, h]`, with the closest surface
/// point's outward normal (box frame).
#[inline]
fn box_signed_distance(p: &Vector3<f64>, h: &Vector3<f64>) -> (f64, Vector3<f64>) {
    let q = p.abs() - h;
    let outside = Vector3::new(q.x.max(0.0), q.y.max(0.0), q.z.max(0.0));
    let out_norm = outside.norm();
    if out_norm > 0.0 {
        let n = Vector3::new(
            outside.x * p.x.signum(),
            outside.y * p.y.signum(),
            outside.z * p.z.signum(),
        ) / out_norm;
        return (out_norm, n);
    }
    // Inside (or on the surface): the nearest face.
    let i = q.imax();
    let mut n = Vector3::zeros();
    n[i] = if p[i] >= 0.0 { 1.0 } else { -1.0 };
    (q[i], n)
}

/// The capsule–box distance: the minimum over the capsule's segment of the box's signed distance
/// (convex along the segment), by golden-section search in the box frame.
fn segment_box_distance(
    c: &PlacedCapsule,
    pose: &Isometry3<f64>,
    h: &Vector3<f64>,
) -> ObstacleDistance {
    let a = pose.inverse_transform_point(&c.start).coords;
    let b = pose.inverse_transform_point(&c.end).coords;
    let ab = b - a;
    let sd = |t: f64| box_signed_distance(&(a + ab * t), h).0;
    // Golden-section search on [0, 1]; 48 steps shrink the interval below 1e-10.
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    if ab.norm_squared() > 1e-24 {
        let mut x1 = hi - INV_PHI * (hi - lo);
        let mut x2 = lo + INV_PHI * (hi - lo);
        let (mut f1, mut f2) = (sd(x1), sd(x2));
        for _ in 0..48 {
            if f1 <= f2 {
                hi = x2;
                (x2, f2) = (x1, f1);
                x1 = hi - INV_PHI * (hi - lo);
                f1 = sd(x1);
            } else {
                lo = x1;
                (x1, f1) = (x2, f2);
                x2 = lo + INV_PHI * (hi - lo);
                f2 = sd(x2);
            }
        }
    }
    let mut t = 0.5 * (lo + hi);
    // The end points are candidates too (a minimum at an end, or a flat stretch).
    for end in [0.0, 1.0] {
        if sd(end) < sd(t) {
            t = end;
        }
    }
    let local = a + ab * t;
    let (distance, mut n) = box_signed_distance(&local, h);
    if distance < 0.0 && t > 0.0 && t < 1.0 {
        n = inside_kink_direction(&local, h, &ab).unwrap_or(n);
    }
    ObstacleDistance {
        distance: distance - c.radius,
        point: pose * Point3::from(local),
        normal: pose.rotation * n,
    }
}

/// Inside a box the signed distance is the largest of the six face distances `±pᵢ − hᵢ`, and
/// along a segment that crosses the box its minimum usually sits where two faces tie (two axes,
/// or the two faces of one axis at its middle): a kink, where no single face normal is the
/// derivative. There the minimum moves with the segment as `λ n₊ + (1 − λ) n₋`, the tied faces'
/// normals combined so that the slope along the segment vanishes (`λ a₊ + (1 − λ) a₋ = 0`,
/// `aₖ = nₖ · (b − a)`). `None` away from a kink.
fn inside_kink_direction(
    p: &Vector3<f64>,
    h: &Vector3<f64>,
    ab: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let faces = (0..6).map(|k| {
        let (i, s) = (k / 2, if k % 2 == 0 { 1.0 } else { -1.0 });
        let mut n = Vector3::zeros();
        n[i] = s;
        (s * p[i] - h[i], n, s * ab[i])
    });
    let top = faces
        .clone()
        .map(|(v, _, _)| v)
        .fold(f64::NEG_INFINITY, f64::max);
    let eps = 1e-9 * (1.0 + ab.norm());
    let active = faces.filter(|(v, _, _)| *v >= top - eps);
    // The tied faces rising and falling fastest along the segment: (normal, slope).
    type Face = Option<(Vector3<f64>, f64)>;
    let (mut rising, mut falling): (Face, Face) = (None, None);
    for (_, n, slope) in active {
        if slope > 0.0 && rising.is_none_or(|(_, a)| slope > a) {
            rising = Some((n, slope));
        }
        if slope < 0.0 && falling.is_none_or(|(_, a)| slope < a) {
            falling = Some((n, slope));
        }
    }
    let ((n1, a1), (n2, a2)) = (rising?, falling?);
    let lambda = -a2 / (a1 - a2);
    Some(n1 * lambda + n2 * (1.0 - lambda))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn capsule(start: [f64; 3], end: [f64; 3], radius: f64) -> PlacedCapsule {
        let (start, end) = (Point3::from(start), Point3::from(end));
        PlacedCapsule {
            start,
            end,
            radius,
            centre: nalgebra::center(&start, &end),
            bound: 0.5 * (end - start).norm() + radius,
        }
    }

    #[test]
    fn box_distance_outside_inside_and_along_edges() {
        let b = PlacedObstacle::new(
            &Shape::Box {
                half_extents: [0.1, 0.2, 0.3],
            },
            &Isometry3::identity(),
        );
        // Parallel to the x face, 0.15 beyond it, radius 0.05: distance 0.1 from the face.
        let c = capsule([0.25, -0.1, 0.0], [0.25, 0.1, 0.0], 0.05);
        let d = b.distance(&c);
        assert!((d.distance - 0.1).abs() < 1e-9, "{d:?}");
        assert!((d.normal - Vector3::x()).norm() < 1e-9);
        // Crossing the box through its centre: depth = the smallest half extent.
        let c = capsule([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.01);
        let d = b.distance(&c);
        assert!((d.distance + 0.11).abs() < 1e-9, "{d:?}");
        // Past a corner: the distance to the corner.
        let c = capsule([0.2, 0.3, 0.4], [0.3, 0.4, 0.5], 0.0);
        let d = b.distance(&c);
        let expected = (Vector3::<f64>::new(0.2, 0.3, 0.4) - Vector3::new(0.1, 0.2, 0.3)).norm();
        assert!((d.distance - expected).abs() < 1e-9, "{d:?}");
    }

    #[test]
    fn halfspace_sphere_and_capsule_distances() {
        let floor = PlacedObstacle::new(&Shape::HalfSpace, &Isometry3::identity());
        let c = capsule([0.0, 0.0, 0.3], [0.1, 0.0, 0.1], 0.05);
        let d = floor.distance(&c);
        assert!((d.distance - 0.05).abs() < 1e-12 && d.point == c.end && d.normal == Vector3::z());
        let ball = PlacedObstacle::new(
            &Shape::Sphere { radius: 0.1 },
            &Isometry3::translation(0.0, 0.5, 0.0),
        );
        let c = capsule([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05);
        let d = ball.distance(&c);
        assert!((d.distance - 0.35).abs() < 1e-12 && (d.normal + Vector3::y()).norm() < 1e-12);
        let pipe = PlacedObstacle::new(
            &Shape::Capsule {
                radius: 0.02,
                half_length: 0.5,
            },
            &Isometry3::translation(0.0, 0.3, 0.0),
        );
        let d = pipe.distance(&c);
        assert!((d.distance - (0.3 - 0.07)).abs() < 1e-12, "{d:?}");
        assert!((d.normal + Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn world_updates_check_ids_and_sizes() {
        let mut w = World::default();
        let o = |id: &str, radius| Obstacle {
            id: id.into(),
            shape: Shape::Sphere { radius },
            pose: Isometry3::identity(),
        };
        w.add(o("a", 0.1)).unwrap();
        assert_eq!(w.add(o("a", 0.1)), Err(WorldError::DuplicateId("a".into())));
        assert!(matches!(
            w.add(o("b", -1.0)),
            Err(WorldError::Invalid { key: "radius", .. })
        ));
        assert!(matches!(w.add(o("", 1.0)), Err(WorldError::BadId(_))));
        w.move_to("a", Isometry3::translation(1.0, 0.0, 0.0))
            .unwrap();
        assert_eq!(w.obstacles[0].pose.translation.x, 1.0);
        assert!(matches!(
            w.move_to("z", Isometry3::identity()),
            Err(WorldError::UnknownId(_))
        ));
        w.remove("a").unwrap();
        assert!(w.obstacles.is_empty());
    }
}
