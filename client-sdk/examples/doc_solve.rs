//! The Rust snippet of README.md and docs/clients.md as a program: one UR5 pose, the tool free
//! to spin about its axis, solved once against a daemon on the default prefix. Each line of the
//! snippets is here, in order (`tools/doc_blocks.py` checks it and runs this).
//!
//! `cargo run -p rangedik-client --example doc_solve`

use std::time::Duration;

use rangedik_client::protocol::ChainGoal;
use rangedik_client::Client;

// Laid out as the documents show it, with their numbers as a reader types them.
#[rustfmt::skip]
#[allow(clippy::approx_constant)]
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let client = Client::connect("rangedik")?;
    let mut session = client.open_session("ur5", None)?;            // its own solver state and history
    let mut goal = session.goal();
    goal.chains[0] = ChainGoal::with_tolerances(
        [0.45, 0.11, 0.45], [-0.7071068, 0.7071068, 0.0, 0.0],        // position, quaternion xyzw
        [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY]);                     // ± per DoF in the goal frame
    let answer = session.solve(&goal, Duration::from_millis(10))?;   // or send() + poll() to stream
    println!("{:?} {:?} {} ns", answer.joints(), answer.status(), answer.solve_time_ns);
    if !answer.joints().iter().all(|q| q.is_finite()) {
        return Err("an answer with a non-finite joint".into());
    }
    Ok(())
}
