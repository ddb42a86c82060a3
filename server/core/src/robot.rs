//! A robot as the solver needs it: the kinematic model plus the robot config file (TOML) —
//! start configuration, acceleration limits, capsules, skipped pairs, camera, task settings.
//!
//! Parse, then validate: every error names the file, the key and the bad value.

use std::path::Path;
use std::sync::Arc;

use nalgebra::{Point3, Unit, Vector3};
use serde::Deserialize;

pub use crate::files::{invalid_value, parse_toml, read_text, ConfigError};
use crate::model::{ConfigurationError, RobotModel};
use crate::objective::Objective;
use crate::settings::{SettingsError, SolverSettings, TaskSettings};
use crate::solver::MotionGenerator;
use crate::tasks::look_at::Camera;
use crate::tasks::self_collision::{Capsule, SelfCollision};

/// The robots shipped in `config/robots/` (name, robot TOML, URDF), embedded so the binary runs
/// with no files.
pub const BUILTIN_ROBOTS: [(&str, &str, &str); 3] = [
    (
        "ur5",
        include_str!("../../../config/robots/ur5.toml"),
        include_str!("../../../config/robots/ur5.urdf"),
    ),
    (
        "sawyer",
        include_str!("../../../config/robots/sawyer.toml"),
        include_str!("../../../config/robots/sawyer.urdf"),
    ),
    (
        "panda",
        include_str!("../../../config/robots/panda.toml"),
        include_str!("../../../config/robots/panda.urdf"),
    ),
];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    name: String,
    urdf: String,
    base_link: String,
    ee_links: Vec<String>,
    q0: Option<Vec<f64>>,
    acceleration_limits: Option<Vec<f64>>,
    #[serde(default)]
    self_collision: SelfCollisionFile,
    #[serde(default)]
    capsule: Vec<CapsuleFile>,
    camera: Option<CameraFile>,
    /// The base link's position in the world frame (m), for the world's obstacles.
    base_position: Option<[f64; 3]>,
    /// The base link's orientation in the world frame, quaternion x, y, z, w.
    base_quaternion: Option<[f64; 4]>,
    #[serde(default)]
    tasks: TaskSettings,
    #[serde(default)]
    solver: SolverSettings,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SelfCollisionFile {
    #[serde(default = "default_min_distance")]
    min_distance: f64,
    #[serde(default)]
    skip_pairs: Vec<[String; 2]>,
}

fn default_min_distance() -> f64 {
    0.02
}

impl Default for SelfCollisionFile {
    fn default() -> Self {
        Self {
            min_distance: default_min_distance(),
            skip_pairs: Vec::new(),
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CapsuleFile {
    link: String,
    start: [f64; 3],
    end: [f64; 3],
    radius: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraFile {
    link: String,
    #[serde(default)]
    centre: [f64; 3],
    axis: [f64; 3],
}

/// A loaded, validated robot.
#[derive(Clone, Debug)]
pub struct Robot {
    /// Its name.
    pub name: String,
    /// The kinematic model.
    pub model: Arc<RobotModel>,
    /// The starting configuration.
    pub q0: Vec<f64>,
    /// Acceleration limits per joint (rad/s² or m/s²; ∞ when unknown).
    pub acceleration_limits: Vec<f64>,
    /// Capsules, the pairs checked for self-collision and their smallest allowed distance.
    pub self_collision: SelfCollision,
    /// Camera for the look-at task.
    pub camera: Option<Camera>,
    /// Task weights and loss parameters.
    pub tasks: TaskSettings,
    /// Solver settings.
    pub solver: SolverSettings,
    /// The base link's pose in the world frame (identity unless `base_position` or
    /// `base_quaternion` say otherwise).
    pub base: nalgebra::Isometry3<f64>,
    /// The texts it was loaded from (a session recording carries them, to be replayed).
    pub source: Arc<RobotSource>,
}

/// The texts a robot was loaded from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RobotSource {
    /// The config file's name (a path, or `<builtin NAME.toml>`).
    pub file: String,
    /// The config's TOML.
    pub toml: String,
    /// Its URDF's path as the config gives it.
    pub urdf_path: String,
    /// The URDF's text.
    pub urdf: String,
}

impl Robot {
    /// Loads a robot config file; its `urdf` path is relative to the file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = read_text(path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml_str(&text, &path.display().to_string(), |urdf| {
            read_text(&dir.join(urdf))
        })
    }

    /// A shipped robot, embedded in the binary (`ur5`, `sawyer`, `panda`); `None` for another
    /// name.
    pub fn builtin(name: &str) -> Option<Self> {
        let (_, toml, urdf) = BUILTIN_ROBOTS.iter().find(|(n, _, _)| *n == name)?;
        let robot = Self::from_toml_str(toml, &format!("<builtin {name}.toml>"), |_| {
            Ok((*urdf).to_owned())
        })
        .expect("the embedded robot configs are valid");
        Some(robot)
    }

    /// The embedded UR5.
    pub fn builtin_ur5() -> Self {
        Self::builtin("ur5").expect("the UR5 is embedded")
    }

    /// Parses a robot config; `read_urdf` turns its `urdf` value into URDF text.
    pub fn from_toml_str(
        text: &str,
        file: &str,
        read_urdf: impl FnOnce(&str) -> Result<String, ConfigError>,
    ) -> Result<Self, ConfigError> {
        let raw: RobotFile = parse_toml(text, file)?;
        let urdf = read_urdf(&raw.urdf)?;
        let source = Arc::new(RobotSource {
            file: file.to_owned(),
            toml: text.to_owned(),
            urdf_path: raw.urdf.clone(),
            urdf: urdf.clone(),
        });
        let ees: Vec<&str> = raw.ee_links.iter().map(String::as_str).collect();
        let model = RobotModel::from_urdf_str(&urdf, &raw.base_link, &ees).map_err(|source| {
            ConfigError::Model {
                file: file.to_owned(),
                source,
            }
        })?;
        let check = Check {
            file,
            model: &model,
        };
        let q0 = check.q0(raw.q0)?;
        let acceleration_limits = check.acceleration_limits(raw.acceleration_limits)?;
        let capsules = check.capsules(&raw.capsule)?;
        let self_collision = check.self_collision(capsules, &raw.self_collision)?;
        check.clear_at_q0(&q0, &self_collision)?;
        let camera = raw.camera.as_ref().map(|c| check.camera(c)).transpose()?;
        let base = crate::world::pose_of(
            raw.base_position.unwrap_or([0.0; 3]),
            raw.base_quaternion.unwrap_or([0.0, 0.0, 0.0, 1.0]),
        )
        .map_err(|(key, why)| check.invalid(&format!("base_{key}"), why, "invalid base pose"))?;
        let settings = |e: SettingsError| invalid_value(file, &e.key, e.value, &e.why);
        raw.tasks.validate().map_err(settings)?;
        raw.solver.validate().map_err(settings)?;
        Ok(Self {
            name: raw.name,
            model: Arc::new(model),
            q0,
            acceleration_limits,
            self_collision,
            camera,
            tasks: raw.tasks,
            solver: raw.solver,
            base,
            source,
        })
    }

    /// The objective of this robot with its task settings, at rest at `q0`.
    pub fn objective(&self) -> Objective {
        let mut objective = Objective::new(
            self.model.clone(),
            &self.q0,
            &self.acceleration_limits,
            self.self_collision.clone(),
            self.camera,
            self.tasks,
        );
        objective.set_base(self.base);
        objective
    }

    /// A motion generator for this robot with its task and solver settings, at rest at `q0`.
    pub fn motion_generator(&self) -> MotionGenerator {
        MotionGenerator::new(self.objective(), &self.q0, self.solver)
            .expect("a loaded robot's q0 is within its limits")
    }

    /// Checks that no obstacle of `world` encloses the robot's base: the base frame's origin,
    /// or the axis of a capsule no joint moves, inside an obstacle (a floor or a table the base
    /// stands on may touch it).
    pub fn check_world(&self, world: &crate::world::World) -> Result<(), crate::world::WorldError> {
        use crate::tasks::self_collision::{Capsule, PlacedCapsule};
        let mut kin = crate::kinematics::KinematicState::new(&self.model);
        kin.update(&self.model, &self.q0);
        // The base origin as a point capsule, then each fixed capsule's axis (radius 0).
        let origin = Capsule {
            link: 0,
            start: nalgebra::Point3::origin(),
            end: nalgebra::Point3::origin(),
            radius: 0.0,
        };
        let fixed = self
            .self_collision
            .capsules
            .iter()
            .filter(|c| self.model.links[c.link].movers == 0)
            .map(|c| Capsule { radius: 0.0, ..*c });
        let axes: Vec<(String, PlacedCapsule)> = std::iter::once(origin)
            .chain(fixed)
            .map(|c| (self.model.links[c.link].name.clone(), c.place(&kin)))
            .collect();
        let base_from_world = self.base.inverse();
        for obstacle in &world.obstacles {
            let placed = crate::world::PlacedObstacle::new(
                &obstacle.shape,
                &(base_from_world * obstacle.pose),
            );
            for (link, axis) in &axes {
                let d = placed.distance(axis).distance;
                if d < -1e-9 {
                    return Err(crate::world::WorldError::EnclosesBase {
                        id: obstacle.id.clone(),
                        link: link.clone(),
                        depth: -d,
                    });
                }
            }
        }
        Ok(())
    }

    /// The distance limits at `q` in `world`: the smallest self and world distances, and
    /// whether both keep their `min_distance`.
    pub fn clearance_at(
        &self,
        q: &[f64],
        world: &crate::world::World,
    ) -> crate::clearance::Measure {
        let mut objective = self.objective();
        objective.set_world(world);
        let mut clearance =
            crate::clearance::Clearance::new(objective.self_collision(), objective.world());
        objective.measure_clearance(q, &mut clearance, &[])
    }

    /// The link names of each checked collision pair.
    pub fn collision_pair_names(&self) -> Vec<(String, String)> {
        let sc = &self.self_collision;
        sc.pairs
            .iter()
            .map(|&(a, b)| {
                (
                    self.model.links[sc.capsules[a].link].name.clone(),
                    self.model.links[sc.capsules[b].link].name.clone(),
                )
            })
            .collect()
    }
}

/// The checks of a robot config's sections against its model; each error names the file, the
/// key and the value.
struct Check<'a> {
    file: &'a str,
    model: &'a RobotModel,
}

impl Check<'_> {
    fn invalid(&self, key: &str, value: String, why: &str) -> ConfigError {
        invalid_value(self.file, key, value, why)
    }

    /// The index of the link `name`, which must be on the chains.
    fn link(&self, key: &str, name: &str) -> Result<usize, ConfigError> {
        self.model
            .link_index(name)
            .ok_or_else(|| self.invalid(key, format!("{name:?}"), "is not a link on the chains"))
    }

    /// `q0`, or the middle of each joint's limits (0 clamped into them where unbounded).
    fn q0(&self, q0: Option<Vec<f64>>) -> Result<Vec<f64>, ConfigError> {
        let q0 = q0.unwrap_or_else(|| {
            self.model
                .vars
                .iter()
                .map(|v| {
                    if v.lower.is_finite() && v.upper.is_finite() {
                        0.5 * (v.lower + v.upper)
                    } else {
                        0.0_f64.clamp(v.lower, v.upper)
                    }
                })
                .collect()
        });
        match self.model.check_configuration(&q0) {
            Ok(()) => Ok(q0),
            Err(ConfigurationError::WrongDof { expected, got }) => Err(self.invalid(
                "q0",
                format!("{q0:?}"),
                &format!("has {got} values; the chains have {expected} joints"),
            )),
            Err(e) => Err(self.invalid("q0", format!("{q0:?}"), &self.model.describe(&e))),
        }
    }

    /// One positive limit per joint, or ∞ for all.
    fn acceleration_limits(&self, limits: Option<Vec<f64>>) -> Result<Vec<f64>, ConfigError> {
        let n = self.model.dof();
        let limits = limits.unwrap_or_else(|| vec![f64::INFINITY; n]);
        if limits.len() != n || limits.iter().any(|a| a.is_nan() || *a <= 0.0) {
            return Err(self.invalid(
                "acceleration_limits",
                format!("{limits:?}"),
                &format!("needs {n} positive values"),
            ));
        }
        Ok(limits)
    }

    /// Capsules (a link may have several) with finite end points and a positive radius.
    fn capsules(&self, raw: &[CapsuleFile]) -> Result<Vec<Capsule>, ConfigError> {
        let mut capsules = Vec::with_capacity(raw.len());
        for c in raw {
            let index = self.link("capsule.link", &c.link)?;
            if !(c.radius.is_finite() && c.radius > 0.0)
                || c.start.iter().chain(&c.end).any(|v| !v.is_finite())
            {
                return Err(self.invalid(
                    "capsule",
                    format!("{c:?}"),
                    "needs finite end points and a positive radius",
                ));
            }
            capsules.push(Capsule {
                link: index,
                start: Point3::from(c.start),
                end: Point3::from(c.end),
                radius: c.radius,
            });
        }
        Ok(capsules)
    }

    /// `q0` keeps every checked pair at least `min_distance` apart.
    fn clear_at_q0(&self, q0: &[f64], sc: &SelfCollision) -> Result<(), ConfigError> {
        let mut kin = crate::kinematics::KinematicState::new(self.model);
        kin.update(self.model, q0);
        let mut distances = Vec::new();
        sc.pair_distances(&kin, &mut distances);
        for (&(a, b), &d) in sc.pairs.iter().zip(&distances) {
            if d < sc.min_distance {
                let name = |i: usize| &self.model.links[sc.capsules[i].link].name;
                return Err(self.invalid(
                    "q0",
                    format!("{q0:?}"),
                    &format!(
                        "is in self-collision: the capsules of {:?} and {:?} are {d:.4} m apart, \
                         below self_collision.min_distance = {} (move q0, or skip the pair)",
                        name(a),
                        name(b),
                        sc.min_distance
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The pairs to check: every two capsules but adjacent ones (no capsule-carrying link
    /// between them on the tree), rigidly attached ones (moved by exactly the same joints, so
    /// their distance never changes) and the skipped ones.
    fn self_collision(
        &self,
        capsules: Vec<Capsule>,
        raw: &SelfCollisionFile,
    ) -> Result<SelfCollision, ConfigError> {
        if !(raw.min_distance.is_finite() && raw.min_distance >= 0.0) {
            return Err(self.invalid(
                "self_collision.min_distance",
                raw.min_distance.to_string(),
                "must be finite and ≥ 0",
            ));
        }
        let mut skip = Vec::new();
        for [a, b] in &raw.skip_pairs {
            let key = "self_collision.skip_pairs";
            let (la, lb) = (self.link(key, a)?, self.link(key, b)?);
            skip.push((la.min(lb), la.max(lb)));
        }
        let model = self.model;
        let capsule_links: Vec<usize> = capsules.iter().map(|c| c.link).collect();
        let mut pairs = Vec::new();
        for i in 0..capsules.len() {
            for j in i + 1..capsules.len() {
                let (la, lb) = (capsules[i].link, capsules[j].link);
                let adjacent = model.nearest_ancestor_among(la, lb, &capsule_links);
                let rigid = model.links[la].movers == model.links[lb].movers;
                if !adjacent && !rigid && !skip.contains(&(la.min(lb), la.max(lb))) {
                    pairs.push((i, j));
                }
            }
        }
        Ok(SelfCollision {
            capsules,
            pairs,
            min_distance: raw.min_distance,
        })
    }

    /// A camera on a link of the chains with a finite centre and a finite, non-zero axis.
    fn camera(&self, c: &CameraFile) -> Result<Camera, ConfigError> {
        let link = self.link("camera.link", &c.link)?;
        let axis = Unit::try_new(Vector3::from(c.axis), 1e-9)
            .filter(|_| c.axis.iter().chain(&c.centre).all(|v| v.is_finite()))
            .ok_or_else(|| {
                let value = format!("{:?}", c.axis);
                self.invalid("camera.axis", value, "needs a finite, non-zero axis")
            })?;
        Ok(Camera {
            link,
            centre: Point3::from(c.centre),
            axis,
        })
    }
}
