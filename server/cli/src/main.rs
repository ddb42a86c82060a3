//! The `rangedik` command: `serve` (the daemon), `fk`, `track`, `eval`, `replay`, `report`, `robot init|check`.

mod eval;
mod fk;
mod replay;
mod report;
mod robot;
mod serve;
mod track;

use anyhow::Result;
use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "rangedik",
    version,
    about = "RangedIK real-time motion generation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the daemon: RangedIK sessions over iceoryx2 (without --config: the embedded UR5).
    Serve(serve::ServeArgs),
    /// Forward kinematics, Jacobian and manipulability of one chain, as JSON.
    Fk(fk::FkArgs),
    /// Run the motion generator over a goal CSV, offline.
    Track(track::TrackArgs),
    /// Reproduce the paper's evaluation: four applications × robots × three methods, with
    /// Markdown tables, a CSV of every run and SVG plots in --out.
    Eval(eval::EvalArgs),
    /// Re-run a session recording through a fresh solver and compare every answer, bit for bit.
    Replay(replay::ReplayArgs),
    /// A session recording's figures as Markdown, and SVG plots over time, in --out.
    Report(report::ReportArgs),
    /// Set up a robot from its URDF.
    Robot {
        #[command(subcommand)]
        command: robot::RobotCommand,
    },
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Serve(args) => serve::run(args),
        Command::Fk(args) => fk::run(args),
        Command::Track(args) => track::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Report(args) => report::run(args),
        Command::Robot { command } => robot::run(command),
    }
}
