//! Live collision world: while a UR5 session tracks a 5 cm circle at 100 Hz, a 4 cm sphere
//! sweeps through the arm's workspace, moved by a live world update every tick; then it is
//! removed. Prints the smallest robot–sphere distance the answers reported, the ticks closer than
//! the world's `min_distance`, the tracking error while the sphere is in the way and after, and
//! the round trip of a world update.
//!
//! `cargo run --release -p rangedik-client --example moving_obstacle -- [PREFIX] [SECONDS]`

mod common;

use std::time::{Duration, Instant};

use rangedik_client::protocol::{ObstacleShape, WorldChange, ANSWER_TOO_CLOSE};
use rangedik_client::Client;

const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let prefix = std::env::args().nth(1).unwrap_or_else(|| "rangedik".into());
    let seconds: f64 = std::env::args()
        .nth(2)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(8.0);
    let client = Client::connect(&prefix)?;
    let mut session = client.open_session("ur5", None)?;
    // Start clean (another run may have left the sphere in the daemon's world).
    client
        .update_world(vec![WorldChange::Remove {
            id: "sphere".into(),
        }])
        .ok();
    let sweep = |t: f64| {
        // From 40 cm to one side of the circle to 40 cm to the other, through the tool.
        let s = (t / seconds).clamp(0.0, 1.0);
        [
            common::UR5_START[0],
            common::UR5_START[1] - 0.4 + 0.8 * s,
            common::UR5_START[2] + 0.02,
        ]
    };
    client.add_obstacle(
        "sphere",
        ObstacleShape::Sphere { radius: 0.04 },
        sweep(0.0),
        IDENTITY,
    )?;
    let period = Duration::from_millis(10);
    let ticks = (seconds * 100.0) as usize;
    let (mut closest, mut too_close, mut worst_in_way, mut update_us) =
        (f64::INFINITY, 0usize, 0.0f64, Vec::with_capacity(ticks));
    let start = Instant::now();
    for k in 0..ticks {
        let t = k as f64 * 0.01;
        let sent = Instant::now();
        client.move_obstacle("sphere", sweep(t), IDENTITY)?;
        update_us.push(sent.elapsed().as_secs_f64() * 1e6);
        let theta = 2.0 * std::f64::consts::PI * t / 4.0;
        let answer = session.solve(
            &common::ur5_circle_goal(&session, theta),
            Duration::from_millis(100),
        )?;
        closest = closest.min(answer.world_distance);
        too_close += usize::from(answer.flags & ANSWER_TOO_CLOSE != 0);
        let error = answer.pose_errors[0][..3]
            .iter()
            .map(|e| e * e)
            .sum::<f64>()
            .sqrt();
        worst_in_way = worst_in_way.max(error);
        std::thread::sleep(
            (start + period * (k as u32 + 1)).saturating_duration_since(Instant::now()),
        );
    }
    client.remove_obstacle("sphere")?;
    let mut worst_after = 0.0f64;
    let mut last_distance = 0.0;
    for k in 0..200 {
        let theta = 2.0 * std::f64::consts::PI * (seconds + k as f64 * 0.01) / 4.0;
        let answer = session.solve(
            &common::ur5_circle_goal(&session, theta),
            Duration::from_millis(100),
        )?;
        last_distance = answer.world_distance;
        if k >= 100 {
            let error = answer.pose_errors[0][..3]
                .iter()
                .map(|e| e * e)
                .sum::<f64>()
                .sqrt();
            worst_after = worst_after.max(error);
        }
        std::thread::sleep(period);
    }
    update_us.sort_by(f64::total_cmp);
    println!(
        "{ticks} ticks at 100 Hz with a sphere sweeping through: closest {:.1} mm, {too_close} ticks \
         below min_distance, worst tracking error {:.1} mm; 1 s after its removal {:.3} mm \
         (world distance now {last_distance}); world update round trip p50 {:.0} µs, p99 {:.0} µs",
        closest * 1e3,
        worst_in_way * 1e3,
        worst_after * 1e3,
        update_us[update_us.len() / 2],
        update_us[(update_us.len() - 1) * 99 / 100],
    );
    session.close()?;
    Ok(())
}
