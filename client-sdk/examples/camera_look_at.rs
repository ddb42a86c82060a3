//! The paper's camera-in-hand demonstration: the UR5 carries a camera on its tool flange and
//! keeps a moving target (a hand waving in front of the robot) in view with a ranged look-at task
//! — anywhere in a 0.2 rad cone is fine, centred is preferred — while the tool may move within a
//! 10 cm box around its start and turn freely.
//!
//! Each answer carries the look-at angle at its joint targets; after the first half second the
//! example fails if the target ever leaves the cone.
//!
//! `cargo run -p rangedik-client --example camera_look_at -- [PREFIX]`

mod common;

use std::time::Duration;

use rangedik_client::protocol::{ChainGoal, Change, Task, FLAG_LOOK_AT};
use rangedik_client::Client;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let prefix = std::env::args().nth(1).unwrap_or_else(|| "rangedik".into());
    let client = Client::connect(&prefix)?;
    let mut session = client.open_session("ur5", None)?;
    assert!(
        session.info().robot.has_camera,
        "the UR5 config has a camera on tool0"
    );
    // Ranged look-at: cone of 0.2 rad, preferring the centre.
    const CONE: f64 = 0.2;
    session.configure(vec![Change::LookAtCone(CONE)])?;
    let telemetry = session.telemetry()?;
    let mut goal = session.goal();
    // The tool may wander ±10 cm around its start and turn any way: the camera task decides.
    goal.chains[0] = ChainGoal::with_tolerances(
        common::UR5_START,
        common::DOWN,
        [0.1, 0.1, 0.1, f64::INFINITY, f64::INFINITY, f64::INFINITY],
    );
    goal.flags = FLAG_LOOK_AT;
    let (mut worst, mut out_of_view) = (0.0f64, 0);
    for k in 0..300 {
        let t = k as f64 / 100.0;
        // The hand waves side to side 40 cm below the tool.
        goal.look_at = [
            0.55 + 0.05 * (1.3 * t).sin(),
            0.1 + 0.2 * (0.8 * t).sin(),
            0.05,
        ];
        let answer = session.solve(&goal, Duration::from_millis(100))?;
        // The start pose looks straight down, off the target: give it half a second to turn.
        if k >= 50 {
            worst = worst.max(answer.look_at_angle);
            out_of_view +=
                usize::from(answer.look_at_angle.is_nan() || answer.look_at_angle > CONE);
        }
        if k % 50 == 0 {
            let look_at_loss = telemetry
                .latest()?
                .map(|t| t.task_losses[Task::LookAt as usize]);
            println!(
                "t = {t:.2} s target {:?}: angle {:.3} rad, q = {:?} ({:?}, look-at loss {:?}; −5 is centred)",
                goal.look_at,
                answer.look_at_angle,
                answer
                    .joints()
                    .iter()
                    .map(|q| (q * 1000.0).round() / 1000.0)
                    .collect::<Vec<_>>(),
                answer.status(),
                look_at_loss
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    session.close()?;
    println!(
        "after 0.5 s: the target stayed within {worst:.3} rad of the view axis (cone {CONE} rad); \
         {out_of_view} of 250 answers out of view"
    );
    if out_of_view > 0 {
        return Err(format!("the target left the {CONE} rad cone {out_of_view} times").into());
    }
    Ok(())
}
