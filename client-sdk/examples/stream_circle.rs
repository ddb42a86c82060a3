//! Streams a UR5 session along a 5 cm circle at 1 kHz for 5 s (tool pointing down, free to spin
//! about its axis) and prints the round-trip percentiles and the daemon's own timing.
//!
//! `cargo run --release -p rangedik-client --example stream_circle -- [PREFIX] [SECONDS]`

mod common;

use std::time::{Duration, Instant};

use rangedik_client::protocol::Status;
use rangedik_client::Client;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let prefix = std::env::args().nth(1).unwrap_or_else(|| "rangedik".into());
    let seconds: f64 = std::env::args()
        .nth(2)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(5.0);
    let client = Client::connect(&prefix)?;
    let mut session = client.open_session("ur5", None)?;
    let period = Duration::from_millis(1);
    let ticks = (seconds * 1000.0) as usize;
    let (mut round_trips, mut daemon) = (Vec::with_capacity(ticks), Vec::with_capacity(ticks));
    let (mut misses, mut rejected, mut worst_error) = (0, 0, 0.0f64);
    let start = Instant::now();
    for k in 0..ticks {
        let t = k as f64 * 1e-3;
        let theta = 2.0 * std::f64::consts::PI * t / 4.0; // one revolution per 4 s
        let goal = common::ur5_circle_goal(&session, theta);
        let sent = Instant::now();
        let answer = session.solve(&goal, Duration::from_millis(100))?;
        round_trips.push(sent.elapsed().as_secs_f64() * 1e6);
        daemon.push(answer.solve_time_ns as f64 * 1e-3);
        misses += usize::from(answer.deadline_missed == 1);
        rejected += usize::from(answer.status() == Some(Status::Rejected));
        if k > 1000 {
            worst_error = answer.pose_errors[0][..3]
                .iter()
                .fold(worst_error, |w, e| w.max(e.abs()));
        }
        // Pace at 1 kHz.
        let next = start + period * (k as u32 + 1);
        while Instant::now() < next {
            std::hint::spin_loop();
        }
    }
    // Nearest rank on (len − 1) · p, as the server's `rangedik_core::stats` (an SDK example
    // depends on the SDK alone).
    let pct = |v: &mut Vec<f64>, p: f64| {
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * p).round() as usize]
    };
    println!(
        "{ticks} ticks at 1 kHz: round trip p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; in the daemon p50 {:.1} µs, p99 {:.1} µs; \
         {misses} deadline misses, {rejected} rejected, worst exact-DoF error after 1 s {:.2} mm",
        pct(&mut round_trips, 0.5),
        pct(&mut round_trips, 0.99),
        pct(&mut round_trips, 1.0),
        pct(&mut daemon, 0.5),
        pct(&mut daemon, 0.99),
        worst_error * 1e3
    );
    session.close()?;
    Ok(())
}
