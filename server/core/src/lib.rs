//! rangedik-core: the RangedIK method (Wang, Praveena, Rakita, Gleicher) as a real-time motion
//! generator.
//!
//! The math — [`model`], [`kinematics`], [`losses`], [`tasks`], [`objective`], [`solver`], with
//! the hard motion bounds of each tick in [`bounds`] and every setting in [`settings`] — imports
//! no IPC and allocates nothing per tick after construction; the `rangedik-daemon` crate serves
//! it over iceoryx2.
//!
//! ```no_run
//! use rangedik_core::{goals::{Goals, PoseGoal}, robot::Robot, solver::MotionGenerator};
//! let robot = Robot::builtin_ur5();
//! let mut generator = robot.motion_generator();
//! let goal = PoseGoal::with_tolerances(0, [0.45, 0.1, 0.45], [0.0, 0.7071068, 0.0, 0.7071068],
//!     [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY]).unwrap();
//! let answer = generator.step(&Goals::pose(goal), 1.0 / 30.0).unwrap();
//! println!("{:?} {:?}", answer.joints(), answer.status);
//! ```

pub mod bounds;
pub mod capsule_fit;
pub mod clearance;
pub mod files;
pub mod goals;
pub mod kinematics;
pub mod least_distance;
pub mod losses;
pub mod model;
pub mod objective;
pub mod robot;
pub mod settings;
pub mod solver;
pub mod stats;
pub mod tasks;
pub mod world;
