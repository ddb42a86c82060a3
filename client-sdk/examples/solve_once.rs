//! Opens a UR5 session on a running daemon and asks, at 250 Hz, for one pose 2 cm from the start
//! with the tool free to spin about its axis, until the robot is there; prints each answer.
//!
//! `cargo run -p rangedik-client --example solve_once -- [PREFIX]` (default prefix `rangedik`).

mod common;

use std::time::Duration;

use rangedik_client::protocol::ChainGoal;
use rangedik_client::Client;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let prefix = std::env::args().nth(1).unwrap_or_else(|| "rangedik".into());
    let client = Client::connect(&prefix)?;
    let robots = client.list_robots()?;
    println!(
        "robots: {:?}",
        robots.iter().map(|r| &r.name).collect::<Vec<_>>()
    );
    let mut session = client.open_session("ur5", None)?;
    println!(
        "session {} on {}, budget {} µs, {:?}",
        session.info().session,
        session.info().service,
        session.info().budget_us,
        session.info().wait
    );
    let mut goal = session.goal();
    // The UR5's start pose (tool0 pointing down), 2 cm further out along x.
    goal.chains[0] = ChainGoal::with_tolerances(
        [
            common::UR5_START[0] + 0.02,
            common::UR5_START[1],
            common::UR5_START[2],
        ],
        common::DOWN,
        [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY],
    );
    let mut reached = false;
    for _ in 0..500 {
        let answer = session.solve(&goal, Duration::from_millis(100))?;
        println!(
            "q = {:?}\nstatus {:?}, {} iterations, {:.1} µs in the daemon, position error {:?} m, deadline missed: {}",
            answer.joints(),
            answer.status(),
            answer.iterations,
            answer.solve_time_ns as f64 * 1e-3,
            &answer.pose_errors[0][..3],
            answer.deadline_missed == 1
        );
        if answer.pose_errors[0][..3].iter().all(|e| e.abs() < 1e-3) {
            reached = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(4));
    }
    session.close()?;
    if !reached {
        return Err("the tool did not reach the goal within 1 mm in 500 updates".into());
    }
    Ok(())
}
