//! A robot as the solver needs it: the kinematic model plus the robot config file (TOML) —
//! start configuration, acceleration limits, capsules, skipped pairs, camera, task settings.
//!
//! Parse, then validate: every error names the file, the key and the bad value.

use std::path::Path;
use std::sync::Arc;

use nalgebra::{Point3, Unit, Vector3};
use serde::Deserialize;
use thiserror::Error;

use crate::model::{ModelError, RobotModel};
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

/// Why a robot config could not be loaded.
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML does not parse, or has unknown or mistyped keys.
    #[error("{file}: {message}")]
    Toml {
        /// The file.
        file: String,
        /// The parser's message (it names the key and line).
        message: String,
    },
    /// A key has an invalid value.
    #[error("{file}: `{key}` = {value}: {why}")]
    Invalid {
        /// The file.
        file: String,
        /// The key.
        key: String,
        /// The offending value, as written.
        value: String,
        /// What is wrong with it.
        why: String,
    },
    /// The URDF or the chains in it are unusable.
    #[error("{file}: {source}")]
    Model {
        /// The file.
        file: String,
        /// The model error.
        source: ModelError,
    },
}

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

/// Reads a text file, the error naming it.
pub fn read_text(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        file: path.display().to_string(),
        source,
    })
}

/// Parses TOML into `T`, the error naming `file`.
pub fn parse_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &str,
) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::Toml {
        file: file.to_owned(),
        message: e.to_string(),
    })
}

/// An invalid value in `file`.
pub fn invalid_value(file: &str, key: &str, value: String, why: &str) -> ConfigError {
    ConfigError::Invalid {
        file: file.to_owned(),
        key: key.to_owned(),
        value,
        why: why.to_owned(),
    }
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
        let invalid = |key: &str, value: String, why: &str| invalid_value(file, key, value, why);
        let urdf = read_urdf(&raw.urdf)?;
        let ees: Vec<&str> = raw.ee_links.iter().map(String::as_str).collect();
        let model = RobotModel::from_urdf_str(&urdf, &raw.base_link, &ees).map_err(|source| {
            ConfigError::Model {
                file: file.to_owned(),
                source,
            }
        })?;
        let n = model.dof();

        let q0 = match raw.q0 {
            Some(q0) => q0,
            None => model
                .vars
                .iter()
                .map(|v| {
                    if v.lower.is_finite() && v.upper.is_finite() {
                        0.5 * (v.lower + v.upper)
                    } else {
                        0.0_f64.clamp(v.lower, v.upper)
                    }
                })
                .collect(),
        };
        if q0.len() != n {
            return Err(invalid(
                "q0",
                format!("{q0:?}"),
                &format!("has {} values; the chains have {n} joints", q0.len()),
            ));
        }
        if let Err(e) = model.check_configuration(&q0) {
            return Err(invalid("q0", format!("{q0:?}"), &model.describe(&e)));
        }
        let acceleration_limits = raw
            .acceleration_limits
            .unwrap_or_else(|| vec![f64::INFINITY; n]);
        if acceleration_limits.len() != n
            || acceleration_limits.iter().any(|a| a.is_nan() || *a <= 0.0)
        {
            return Err(invalid(
                "acceleration_limits",
                format!("{acceleration_limits:?}"),
                &format!("needs {n} positive values"),
            ));
        }

        let link = |key: &str, name: &str| {
            model
                .link_index(name)
                .ok_or_else(|| invalid(key, format!("{name:?}"), "is not a link on the chains"))
        };
        let mut capsules = Vec::with_capacity(raw.capsule.len());
        for c in &raw.capsule {
            let index = link("capsule.link", &c.link)?;
            if !(c.radius.is_finite() && c.radius > 0.0)
                || c.start.iter().chain(&c.end).any(|v| !v.is_finite())
            {
                return Err(invalid(
                    "capsule",
                    format!("{c:?}"),
                    "needs finite end points and a positive radius",
                ));
            }
            if capsules.iter().any(|k: &Capsule| k.link == index) {
                return Err(invalid(
                    "capsule.link",
                    format!("{:?}", c.link),
                    "has two capsules",
                ));
            }
            capsules.push(Capsule {
                link: index,
                start: Point3::from(c.start),
                end: Point3::from(c.end),
                radius: c.radius,
            });
        }
        let sc = &raw.self_collision;
        if !(sc.min_distance.is_finite() && sc.min_distance >= 0.0) {
            return Err(invalid(
                "self_collision.min_distance",
                sc.min_distance.to_string(),
                "must be finite and ≥ 0",
            ));
        }
        let mut skip = Vec::new();
        for [a, b] in &sc.skip_pairs {
            let (la, lb) = (
                link("self_collision.skip_pairs", a)?,
                link("self_collision.skip_pairs", b)?,
            );
            skip.push((la.min(lb), la.max(lb)));
        }
        let capsule_links: Vec<usize> = capsules.iter().map(|c| c.link).collect();
        let mut collision_pairs = Vec::new();
        for i in 0..capsules.len() {
            for j in i + 1..capsules.len() {
                let (la, lb) = (capsules[i].link, capsules[j].link);
                let adjacent = model.nearest_ancestor_among(la, lb, &capsule_links);
                // Links moved by exactly the same joints never change distance.
                let rigid = model.links[la].movers == model.links[lb].movers;
                if !adjacent && !rigid && !skip.contains(&(la.min(lb), la.max(lb))) {
                    collision_pairs.push((i, j));
                }
            }
        }

        let camera = match raw.camera {
            None => None,
            Some(c) => {
                let index = link("camera.link", &c.link)?;
                let axis = Unit::try_new(Vector3::from(c.axis), 1e-9)
                    .filter(|_| c.axis.iter().chain(&c.centre).all(|v| v.is_finite()))
                    .ok_or_else(|| {
                        invalid(
                            "camera.axis",
                            format!("{:?}", c.axis),
                            "needs a finite, non-zero axis",
                        )
                    })?;
                Some(Camera {
                    link: index,
                    centre: Point3::from(c.centre),
                    axis,
                })
            }
        };
        let settings = |e: SettingsError| invalid(&e.key, e.value, &e.why);
        raw.tasks.validate().map_err(settings)?;
        raw.solver.validate().map_err(settings)?;

        Ok(Self {
            name: raw.name,
            model: Arc::new(model),
            q0,
            acceleration_limits,
            self_collision: SelfCollision {
                capsules,
                pairs: collision_pairs,
                min_distance: sc.min_distance,
            },
            camera,
            tasks: raw.tasks,
            solver: raw.solver,
        })
    }

    /// The objective of this robot with its task settings, at rest at `q0`.
    pub fn objective(&self) -> Objective {
        Objective::new(
            self.model.clone(),
            &self.q0,
            &self.acceleration_limits,
            self.self_collision.clone(),
            self.camera,
            self.tasks,
        )
    }

    /// A motion generator for this robot with its task and solver settings, at rest at `q0`.
    pub fn motion_generator(&self) -> MotionGenerator {
        MotionGenerator::new(self.objective(), &self.q0, self.solver)
            .expect("a loaded robot's q0 is within its limits")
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
