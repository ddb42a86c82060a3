//! `rangedik track`: the motion generator over a goal CSV, offline.

use std::path::PathBuf;

use anyhow::{Context, Result};
use rangedik_core::robot::Robot;
use rangedik_eval::track;

use crate::fk::parse_q;

/// The arguments of `rangedik track`.
#[derive(clap::Args)]
pub struct TrackArgs {
    /// Robot config TOML.
    #[arg(long)]
    pub robot: PathBuf,
    /// Goal CSV: t, then 13 columns per chain (x,y,z,qx,qy,qz,qw,tol_x..tol_rz).
    #[arg(long)]
    pub goals: PathBuf,
    /// Output CSV: t,q0..,solve_us,iterations,status.
    #[arg(long)]
    pub out: PathBuf,
    /// Start configuration as a JSON array (default: the robot's q0).
    #[arg(long)]
    pub q0: Option<String>,
    /// Print the summary as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// A world file (TOML obstacles) to keep clear of.
    #[arg(long)]
    pub world: Option<PathBuf>,
}

/// Tracks the goals, writes the answers and prints the summary.
pub fn run(args: TrackArgs) -> Result<()> {
    let TrackArgs {
        robot,
        goals,
        out,
        q0,
        json,
        world,
    } = args;
    let robot = Robot::load(&robot)?;
    let world = world
        .map(|w| rangedik_core::world::World::load(&w))
        .transpose()?;
    let text = std::fs::read_to_string(&goals)
        .with_context(|| format!("cannot read {}", goals.display()))?;
    let rows = track::parse_goals(&text, robot.model.chains.len())
        .with_context(|| goals.display().to_string())?;
    let mut generator = robot.motion_generator();
    if let Some(world) = &world {
        robot.check_world(world)?;
        generator.set_world(world);
    }
    if let Some(q0) = q0 {
        generator
            .reset(&parse_q(&q0)?)
            .map_err(|e| anyhow::anyhow!("--q0: {e}"))?;
    }
    let q_start = generator.q().to_vec();
    let tracked = track::track(&mut generator, &rows);
    let motion = track::MotionLimits {
        q_start,
        ..track::MotionLimits::of(&generator)
    };
    std::fs::write(&out, track::to_csv(&tracked, robot.model.dof()))
        .with_context(|| format!("cannot write {}", out.display()))?;
    for r in tracked.iter().filter(|r| r.rejection.is_some()) {
        eprintln!("t = {}: rejected: {}", r.t, r.rejection.unwrap());
    }
    let summary = track::summarize(&tracked, &rows, &motion);
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        eprintln!("{summary}");
    }
    Ok(())
}
