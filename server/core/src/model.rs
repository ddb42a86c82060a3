//! Robot model: one or more serial chains read from a URDF.
//!
//! The model keeps only the links on the paths from the base link to the end-effector links, in
//! topological order (a parent always before its children), so forward kinematics is one pass
//! over a flat array. Joint variables are numbered in the order they first appear along the
//! chains; chains may share joints (a torso in front of two arms).
//!
//! Meshes, `package://` references, transmissions, gazebo tags and inertials play no part in
//! kinematics and are ignored.

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use thiserror::Error;

/// The largest number of joint variables a model may have.
///
/// Kinematic scratch space (Jacobians, masks) is sized by this at compile time.
pub const MAX_DOF: usize = 16;

/// A set of joint variables, as a bit mask over variable indices.
pub type DofMask = u32;

/// What can go wrong while building a model.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The URDF text could not be parsed.
    #[error("cannot parse URDF: {0}")]
    Urdf(String),
    /// A named link does not exist in the URDF.
    #[error("link `{0}` is not in the URDF")]
    UnknownLink(String),
    /// The end-effector link does not descend from the base link.
    #[error("end-effector link `{ee}` is not below base link `{base}`")]
    NotBelowBase {
        /// The base link.
        base: String,
        /// The end-effector link.
        ee: String,
    },
    /// A joint on a chain is of a type we cannot solve for.
    #[error("joint `{joint}` is of type {kind}, which a serial chain cannot hold")]
    UnsupportedJoint {
        /// The joint's name.
        joint: String,
        /// Its URDF type.
        kind: &'static str,
    },
    /// A joint has invalid limits or axis.
    #[error("joint `{joint}`: {what}")]
    BadJoint {
        /// The joint's name.
        joint: String,
        /// What is wrong.
        what: String,
    },
    /// More joint variables than [`MAX_DOF`].
    #[error("the chains have {0} joint variables; at most {MAX_DOF} are supported")]
    TooManyDof(usize),
    /// No end-effector link was given.
    #[error("at least one end-effector link is needed")]
    NoChains,
}

/// A joint vector that does not fit the model. `Copy`, so it can travel on the hot path.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum ConfigurationError {
    /// A joint vector of the wrong length.
    #[error("expected {expected} joint values, got {got}")]
    WrongDof {
        /// The model's DoF.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// A value that is NaN or outside its joint's limits.
    #[error("joint {joint}: value {value} is NaN or outside [{lower}, {upper}]")]
    OutOfLimits {
        /// The joint variable.
        joint: usize,
        /// The value.
        value: f64,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
}

/// How a link moves relative to its parent, after the fixed joint origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// Rigidly attached.
    Fixed,
    /// Rotation about a unit axis in the joint frame.
    Revolute(Unit<Vector3<f64>>),
    /// Translation along a unit axis in the joint frame.
    Prismatic(Unit<Vector3<f64>>),
}

/// One link of the model, with the joint that connects it to its parent.
#[derive(Clone, Debug)]
pub struct Link {
    /// The URDF link name.
    pub name: String,
    /// Index of the parent link; `None` only for the base.
    pub parent: Option<usize>,
    /// The URDF name of the joint from the parent (empty for the base).
    pub joint_name: String,
    /// Parent frame → joint frame.
    pub origin: Isometry3<f64>,
    /// The joint's motion.
    pub motion: Motion,
    /// The joint variable that drives this link's joint, if it moves.
    pub var: Option<usize>,
    /// Every variable that moves this link (its own and its ancestors').
    pub movers: DofMask,
}

/// One joint variable of the model.
#[derive(Clone, Debug)]
pub struct JointVar {
    /// The URDF joint name.
    pub name: String,
    /// The link this joint moves.
    pub link: usize,
    /// Lower position limit (rad or m); `-inf` for a continuous joint.
    pub lower: f64,
    /// Upper position limit; `+inf` for a continuous joint.
    pub upper: f64,
    /// Velocity limit (rad/s or m/s); `+inf` when the URDF gives none.
    pub velocity: f64,
    /// Prismatic (true) or revolute/continuous (false).
    pub prismatic: bool,
}

/// One serial chain: base link to an end-effector link.
#[derive(Clone, Debug)]
pub struct Chain {
    /// Index of the end-effector link.
    pub ee_link: usize,
    /// The variables on this chain, base to tip.
    pub vars: Vec<usize>,
    /// The same as a mask.
    pub mask: DofMask,
}

/// The kinematic model: links in topological order, joint variables, chains.
#[derive(Clone, Debug)]
pub struct RobotModel {
    /// Links; `links[0]` is the base link.
    pub links: Vec<Link>,
    /// Joint variables, in the order of the solver's joint vector.
    pub vars: Vec<JointVar>,
    /// The chains, in the order their end effectors were given.
    pub chains: Vec<Chain>,
}

/// A URDF `<origin>` (xyz, then roll-pitch-yaw about fixed axes) as an isometry.
pub fn isometry_from_pose(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}

fn joint_kind_name(kind: &urdf_rs::JointType) -> &'static str {
    match kind {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

impl RobotModel {
    /// Parses URDF text and builds the chains from `base` to each of `end_effectors`.
    pub fn from_urdf_str(
        urdf: &str,
        base: &str,
        end_effectors: &[&str],
    ) -> Result<Self, ModelError> {
        let robot = urdf_rs::read_from_string(urdf).map_err(|e| ModelError::Urdf(e.to_string()))?;
        Self::from_urdf(&robot, base, end_effectors)
    }

    /// Builds the chains from `base` to each of `end_effectors` of a parsed URDF.
    pub fn from_urdf(
        robot: &urdf_rs::Robot,
        base: &str,
        end_effectors: &[&str],
    ) -> Result<Self, ModelError> {
        if end_effectors.is_empty() {
            return Err(ModelError::NoChains);
        }
        let link_exists = |name: &str| robot.links.iter().any(|l| l.name == name);
        if !link_exists(base) {
            return Err(ModelError::UnknownLink(base.to_owned()));
        }
        let mut links = vec![Link {
            name: base.to_owned(),
            parent: None,
            joint_name: String::new(),
            origin: Isometry3::identity(),
            motion: Motion::Fixed,
            var: None,
            movers: 0,
        }];
        let mut vars: Vec<JointVar> = Vec::new();
        let mut chains = Vec::new();

        for &ee in end_effectors {
            if !link_exists(ee) {
                return Err(ModelError::UnknownLink(ee.to_owned()));
            }
            let path = Self::path_to(robot, base, ee)?;
            let ee_link = Self::add_path(&mut links, &mut vars, path)?;
            let mask = links[ee_link].movers;
            chains.push(Chain {
                ee_link,
                vars: (0..vars.len()).filter(|v| mask & (1 << v) != 0).collect(),
                mask,
            });
        }
        Ok(Self {
            links,
            vars,
            chains,
        })
    }

    /// The joints from link `base` down to link `ee`, base first.
    fn path_to<'a>(
        robot: &'a urdf_rs::Robot,
        base: &str,
        ee: &str,
    ) -> Result<Vec<&'a urdf_rs::Joint>, ModelError> {
        let parent_joint = |child: &str| robot.joints.iter().find(|j| j.child.link == child);
        let mut path = Vec::new();
        let mut current = ee.to_owned();
        while current != base {
            let Some(joint) = parent_joint(&current) else {
                return Err(ModelError::NotBelowBase {
                    base: base.to_owned(),
                    ee: ee.to_owned(),
                });
            };
            if path.len() > robot.joints.len() {
                return Err(ModelError::Urdf(format!(
                    "kinematic loop through `{current}`"
                )));
            }
            path.push(joint);
            current = joint.parent.link.clone();
        }
        path.reverse();
        Ok(path)
    }

    /// Appends the links of `path` not yet in `links`, and their joint variables to `vars`;
    /// returns the index of the path's last link.
    fn add_path(
        links: &mut Vec<Link>,
        vars: &mut Vec<JointVar>,
        path: Vec<&urdf_rs::Joint>,
    ) -> Result<usize, ModelError> {
        let mut parent = 0usize;
        for joint in path {
            if let Some(existing) = links.iter().position(|l| l.name == joint.child.link) {
                parent = existing;
                continue;
            }
            let motion = Self::motion_of(joint)?;
            let var = if motion == Motion::Fixed {
                None
            } else {
                vars.push(Self::joint_var(joint, motion, links.len())?);
                if vars.len() > MAX_DOF {
                    return Err(ModelError::TooManyDof(vars.len()));
                }
                Some(vars.len() - 1)
            };
            let movers = links[parent].movers | var.map_or(0, |v| 1 << v);
            links.push(Link {
                name: joint.child.link.clone(),
                parent: Some(parent),
                joint_name: joint.name.clone(),
                origin: isometry_from_pose(&joint.origin),
                motion,
                var,
                movers,
            });
            parent = links.len() - 1;
        }
        Ok(parent)
    }

    /// The variable of a moving `joint` with motion `motion`, which moves link number `link`.
    fn joint_var(
        joint: &urdf_rs::Joint,
        motion: Motion,
        link: usize,
    ) -> Result<JointVar, ModelError> {
        let (lower, upper) = match joint.joint_type {
            urdf_rs::JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
            _ => (joint.limit.lower, joint.limit.upper),
        };
        if lower.is_nan() || upper.is_nan() || lower > upper {
            return Err(ModelError::BadJoint {
                joint: joint.name.clone(),
                what: format!("lower limit {lower} is above upper limit {upper}"),
            });
        }
        let velocity = if joint.limit.velocity > 0.0 {
            joint.limit.velocity
        } else {
            f64::INFINITY
        };
        Ok(JointVar {
            name: joint.name.clone(),
            link,
            lower,
            upper,
            velocity,
            prismatic: matches!(motion, Motion::Prismatic(_)),
        })
    }

    fn motion_of(joint: &urdf_rs::Joint) -> Result<Motion, ModelError> {
        let axis = || {
            let [x, y, z] = joint.axis.xyz.0;
            let v = Vector3::new(x, y, z);
            Unit::try_new(v, 1e-12).ok_or_else(|| ModelError::BadJoint {
                joint: joint.name.clone(),
                what: format!("axis {v:?} has no direction"),
            })
        };
        match joint.joint_type {
            urdf_rs::JointType::Fixed => Ok(Motion::Fixed),
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                Ok(Motion::Revolute(axis()?))
            }
            urdf_rs::JointType::Prismatic => Ok(Motion::Prismatic(axis()?)),
            ref other => Err(ModelError::UnsupportedJoint {
                joint: joint.name.clone(),
                kind: joint_kind_name(other),
            }),
        }
    }

    /// The number of joint variables.
    pub fn dof(&self) -> usize {
        self.vars.len()
    }

    /// The index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Checks a joint vector: one value per variable, each within its limits (so not NaN).
    pub fn check_configuration(&self, q: &[f64]) -> Result<(), ConfigurationError> {
        if q.len() != self.dof() {
            return Err(ConfigurationError::WrongDof {
                expected: self.dof(),
                got: q.len(),
            });
        }
        for (joint, (v, &value)) in self.vars.iter().zip(q).enumerate() {
            if !(value >= v.lower && value <= v.upper) {
                return Err(ConfigurationError::OutOfLimits {
                    joint,
                    value,
                    lower: v.lower,
                    upper: v.upper,
                });
            }
        }
        Ok(())
    }

    /// `e` in words, naming the joint: `elbow_joint = 9 is NaN or outside [-3.14, 3.14]`.
    pub fn describe(&self, e: &ConfigurationError) -> String {
        match *e {
            ConfigurationError::WrongDof { expected, got } => {
                format!("{got} values, the robot has {expected} joints")
            }
            ConfigurationError::OutOfLimits {
                joint,
                value,
                lower,
                upper,
            } => format!(
                "{} = {value} is NaN or outside [{lower}, {upper}]",
                self.vars[joint].name
            ),
        }
    }

    /// Lower joint limits, one per variable.
    pub fn lower_limits(&self) -> Vec<f64> {
        self.vars.iter().map(|v| v.lower).collect()
    }

    /// Upper joint limits, one per variable.
    pub fn upper_limits(&self) -> Vec<f64> {
        self.vars.iter().map(|v| v.upper).collect()
    }

    /// True when `a` is the nearest ancestor of `b` among `candidates`, or the reverse.
    pub fn nearest_ancestor_among(&self, a: usize, b: usize, candidates: &[usize]) -> bool {
        let nearest = |mut link: usize| {
            while let Some(p) = self.links[link].parent {
                if candidates.contains(&p) {
                    return Some(p);
                }
                link = p;
            }
            None
        };
        nearest(b) == Some(a) || nearest(a) == Some(b)
    }
}
