//! The distance limits through the real daemon: answers that keep `self_collision.min_distance`
//! and the world's `min_distance` (reported in `self_distance` and `world_distance`, flagged
//! `ANSWER_DISTANCE_LIMITED` where a limit changed the answer), a reset into collision refused
//! unless asked for, a world update around a link flagged `ANSWER_TOO_CLOSE` until the arm is
//! clear, and one around the base refused.

#[path = "common/daemon.rs"]
mod daemon_process;
#[path = "common/scenes.rs"]
mod scenes;

use std::time::Duration;

use daemon_process::{connect_when_serving, unique_prefix, Daemon};
use nalgebra::Vector3;
use rangedik_client::protocol::{
    Answer, ChainGoal, Change, ObstacleShape, ANSWER_DISTANCE_LIMITED, ANSWER_TOO_CLOSE,
};
use rangedik_client::{Error, Session};
use rangedik_core::robot::Robot;
use scenes::{forearm_middle, tool, ur5_in_collision, INTO_THE_BODY};

const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];
const FREE: f64 = f64::INFINITY;
/// Asks for `p` (position exact, rotation free), stamped tick `k` at 1 kHz.
fn go_to(session: &mut Session, p: Vector3<f64>, k: u64) -> Answer {
    let mut goal = session.goal();
    goal.chains[0] =
        ChainGoal::with_tolerances([p.x, p.y, p.z], IDENTITY, [0.0, 0.0, 0.0, FREE, FREE, FREE]);
    session
        .send_stamped(&goal, 1_000_000 * (k + 1))
        .expect("sent");
    session.wait(Duration::from_secs(5)).expect("an answer")
}

#[test]
fn the_daemons_answers_keep_the_distance_limits() {
    let robot = Robot::builtin_ur5();
    let limit = robot.self_collision.min_distance;
    let prefix = unique_prefix();
    let _daemon = Daemon::start(&prefix, &[]);
    let client = connect_when_serving(&prefix);
    let mut s = client.open_session("ur5", None).unwrap();
    // A debug daemon needs more than the default budget for a full solve.
    s.configure(vec![Change::BudgetMicros(200_000.0)]).unwrap();

    // The tool asked into the body: every answer keeps the self-collision limit.
    let (start, inside) = (tool(&robot, &robot.q0), Vector3::from(INTO_THE_BODY[0].1));
    let mut closest = f64::INFINITY;
    let mut limited = 0;
    let mut probe = robot.objective();
    let mut pairs = Vec::new();
    for k in 0..1500u64 {
        let p = start + (inside - start) * (k as f64 / 1000.0).min(1.0);
        let a = go_to(&mut s, p, k);
        // The reported distance is the answer's own (measured again here from its joints).
        probe.pair_distances(a.joints(), &mut pairs);
        let measured = pairs.iter().copied().fold(f64::INFINITY, f64::min);
        assert!((measured - a.self_distance).abs() < 1e-9, "tick {k}");
        assert!(
            a.self_distance >= limit - 1e-9,
            "tick {k}: {}",
            a.self_distance
        );
        assert_eq!(a.flags & ANSWER_TOO_CLOSE, 0, "tick {k}");
        assert!(a.world_distance.is_nan());
        closest = closest.min(a.self_distance);
        limited += usize::from(a.flags & ANSWER_DISTANCE_LIMITED != 0);
    }
    println!("into the body through the daemon: closest {closest:.5} m, {limited} ticks limited");
    assert!(limited > 100, "the limits acted at {limited} ticks");

    // A reset into collision is refused and changes nothing; asked for, it is taken, and the
    // answers from there are flagged and move the pair apart until it is clear.
    let q = ur5_in_collision(&robot);
    match s.reset(&q) {
        Err(Error::Refused { message, .. }) => {
            assert!(message.contains("too close"), "{message}")
        }
        other => panic!("a reset into collision was not refused: {other:?}"),
    }
    s.reset_too_close(&q).unwrap();
    let hold = tool(&robot, &q);
    let mut distances = Vec::new();
    let mut flagged = 0;
    for k in 0..1200u64 {
        let a = go_to(&mut s, hold, k);
        flagged += usize::from(a.flags & ANSWER_TOO_CLOSE != 0);
        assert_eq!(a.flags & ANSWER_TOO_CLOSE != 0, a.self_distance < limit);
        distances.push(a.self_distance);
    }
    println!(
        "reset into collision: {:.4} m at first, {flagged} ticks flagged, {:.4} m at the end",
        distances[0],
        distances.last().unwrap()
    );
    assert!(distances[0] < 0.0 && flagged > 0);
    assert!(distances
        .windows(2)
        .all(|w| w[1] >= w[0] - 1e-9 || w[0] >= limit));
    assert!(*distances.last().unwrap() >= limit - 1e-9);

    // A sphere put around the forearm: flagged at once, never closer, clear in the end.
    s.reset(&robot.q0).unwrap();
    let middle = forearm_middle(&robot);
    client
        .add_obstacle(
            "around",
            ObstacleShape::Sphere { radius: 0.1 },
            middle.coords.into(),
            IDENTITY,
        )
        .unwrap();
    let hold = tool(&robot, &robot.q0);
    let mut world = Vec::new();
    for k in 0..1500u64 {
        let a = go_to(&mut s, hold, k);
        if k == 0 {
            assert!(a.flags & ANSWER_TOO_CLOSE != 0 && a.world_distance < 0.0);
        }
        world.push(a.world_distance);
    }
    println!(
        "a sphere around the forearm: {:.4} m at first, {:.4} m at the end",
        world[0],
        world.last().unwrap()
    );
    assert!(world
        .windows(2)
        .all(|w| w[1] >= w[0] - 1e-9 || w[0] >= 0.02));
    assert!(*world.last().unwrap() >= 0.02 - 1e-9);

    // One around the base, which no joint moves: refused, naming the base, nothing changed.
    match client.add_obstacle(
        "pillar",
        ObstacleShape::Sphere { radius: 0.08 },
        [0.0, 0.0, 0.05],
        IDENTITY,
    ) {
        Err(Error::Refused { message, .. }) => {
            assert!(
                message.contains("base_link") && message.contains("pillar"),
                "{message}"
            )
        }
        other => panic!("an obstacle around the base was not refused: {other:?}"),
    }
    client.clear_world().unwrap();
}
