//! Where the benchmark applications are placed for one robot: a scene file (TOML) naming the
//! robot config, the whiteboard and the three filling cubes, all in the robot's base frame.

use std::path::Path;

use nalgebra::Vector3;
use serde::Deserialize;

use rangedik_core::robot::{invalid_value, parse_toml, read_text, ConfigError, Robot};

/// The UR5 scene shipped in `config/eval/`, embedded.
pub const BUILTIN_UR5_SCENE: &str = include_str!("../../../config/eval/ur5.toml");
/// The Sawyer scene shipped in `config/eval/`, embedded.
pub const BUILTIN_SAWYER_SCENE: &str = include_str!("../../../config/eval/sawyer.toml");

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    robot: String,
    board: BoardFile,
    filling: FillingFile,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoardFile {
    centre: [f64; 3],
    size: [f64; 2],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FillingFile {
    cup: [f64; 3],
    faucet: [f64; 3],
    place: [f64; 3],
    #[serde(default = "default_cube")]
    cube: f64,
}

fn default_cube() -> f64 {
    0.2
}

/// A whiteboard: its centre and size. It faces the robot — its normal points back towards the
/// base's z axis — and is tilted about its horizontal edge by each run's facing angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Board {
    /// Centre, base frame (m).
    pub centre: Vector3<f64>,
    /// Width (along the horizontal edge) and height (m).
    pub size: [f64; 2],
}

/// The filling application's sampling domains: cube centres and edge length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FillingCubes {
    /// Where the empty cup starts.
    pub cup: Vector3<f64>,
    /// The faucet.
    pub faucet: Vector3<f64>,
    /// Where the full cup is put down.
    pub place: Vector3<f64>,
    /// Edge length of each cube (m).
    pub cube: f64,
}

/// A robot and where its benchmark applications are placed.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The robot.
    pub robot: Robot,
    /// The whiteboard of writing, spraying and wiping.
    pub board: Board,
    /// The filling domains.
    pub filling: FillingCubes,
}

impl Scene {
    /// Loads a scene file; its `robot` path is relative to the file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = read_text(path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml_str(&text, &path.display().to_string(), |robot| {
            Robot::load(&dir.join(robot))
        })
    }

    /// The embedded scenes: the shipped UR5 and Sawyer.
    pub fn builtin() -> Vec<Self> {
        let ur5 = Self::from_toml_str(BUILTIN_UR5_SCENE, "<builtin eval/ur5.toml>", |_| {
            Ok(Robot::builtin_ur5())
        })
        .expect("the embedded UR5 scene is valid");
        let sawyer =
            Self::from_toml_str(BUILTIN_SAWYER_SCENE, "<builtin eval/sawyer.toml>", |_| {
                Ok(Robot::builtin("sawyer").expect("the Sawyer is embedded"))
            })
            .expect("the embedded Sawyer scene is valid");
        vec![ur5, sawyer]
    }

    /// Parses a scene; `load_robot` turns its `robot` value into a robot.
    pub fn from_toml_str(
        text: &str,
        file: &str,
        load_robot: impl FnOnce(&str) -> Result<Robot, ConfigError>,
    ) -> Result<Self, ConfigError> {
        let raw: SceneFile = parse_toml(text, file)?;
        let finite = |key: &str, v: &[f64]| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(invalid_value(file, key, format!("{v:?}"), "must be finite"))
            }
        };
        finite("board.centre", &raw.board.centre)?;
        finite("filling.cup", &raw.filling.cup)?;
        finite("filling.faucet", &raw.filling.faucet)?;
        finite("filling.place", &raw.filling.place)?;
        if !raw.board.size.iter().all(|s| s.is_finite() && *s > 0.0) {
            return Err(invalid_value(
                file,
                "board.size",
                format!("{:?}", raw.board.size),
                "needs two positive lengths",
            ));
        }
        let [x, y, _] = raw.board.centre;
        if x.hypot(y) < 0.1 {
            return Err(invalid_value(
                file,
                "board.centre",
                format!("{:?}", raw.board.centre),
                "must be at least 0.1 m from the base's z axis (the board faces the robot)",
            ));
        }
        if !(raw.filling.cube.is_finite() && raw.filling.cube > 0.0) {
            return Err(invalid_value(
                file,
                "filling.cube",
                raw.filling.cube.to_string(),
                "must be positive",
            ));
        }
        let robot = load_robot(&raw.robot)?;
        if robot.model.chains.len() != 1 {
            return Err(invalid_value(
                file,
                "robot",
                format!("{:?}", raw.robot),
                "the benchmark drives one end effector; this robot has several chains",
            ));
        }
        Ok(Self {
            robot,
            board: Board {
                centre: Vector3::from(raw.board.centre),
                size: raw.board.size,
            },
            filling: FillingCubes {
                cup: Vector3::from(raw.filling.cup),
                faucet: Vector3::from(raw.filling.faucet),
                place: Vector3::from(raw.filling.place),
                cube: raw.filling.cube,
            },
        })
    }
}
