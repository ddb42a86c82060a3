//! The collision world through the real daemon: a world file in the daemon's config, and live
//! updates (add, move, remove, clear, min_distance) over the control service, in effect at the
//! next tick of every session, refused as a whole when any change is bad.

#[path = "common/daemon.rs"]
mod daemon_process;

use std::time::Duration;

use daemon_process::circle::{ur5_circle_goal, UR5_START};
use daemon_process::{connect_when_serving, open_ur5, unique_prefix, ConfigFile, Daemon};
use rangedik_client::protocol::{Change, ObstacleShape, WorldChange, ANSWER_TOO_CLOSE};
use rangedik_client::{Error, Session};

const IDENTITY: [f64; 4] = [0.0, 0.0, 0.0, 1.0];

fn tick(session: &mut Session, k: usize) -> rangedik_client::protocol::Answer {
    let theta = 2.0 * std::f64::consts::PI * k as f64 * 0.01 / 4.0;
    let goal = ur5_circle_goal(session, theta);
    session
        .solve(&goal, Duration::from_secs(2))
        .expect("an answer")
}

#[test]
fn live_world_updates_reach_every_session_at_its_next_tick() {
    let prefix = unique_prefix();
    let _daemon = Daemon::start(&prefix, &[]);
    let client = connect_when_serving(&prefix);
    let mut a = open_ur5(&client);
    let mut b = open_ur5(&client);
    // A debug daemon needs more than the default 1 ms to converge; a budget-cut answer could
    // stop short of clearing the obstacle.
    for s in [&a, &b] {
        s.configure(vec![Change::BudgetMicros(200_000.0)]).unwrap();
    }
    // No world: NaN distances.
    assert!(tick(&mut a, 0).world_distance.is_nan());

    // A sphere 30 cm above the tool: every session's next answer measures it.
    let above = [UR5_START[0], UR5_START[1], UR5_START[2] + 0.3];
    client
        .add_obstacle(
            "ball",
            ObstacleShape::Sphere { radius: 0.05 },
            above,
            IDENTITY,
        )
        .unwrap();
    for s in [&mut a, &mut b] {
        let d = tick(s, 1).world_distance;
        assert!(d.is_finite() && d > 0.05 && d < 0.3, "distance {d}");
    }

    // Made smaller and moved onto the circle, half a turn ahead of the tool (clear of the arm
    // where it is): the arm keeps clear of it, every answer says how far it is.
    let on_path = [UR5_START[0], UR5_START[1] - 0.1, UR5_START[2]];
    client.remove_obstacle("ball").unwrap();
    client
        .add_obstacle(
            "ball",
            ObstacleShape::Sphere { radius: 0.03 },
            on_path,
            IDENTITY,
        )
        .unwrap();
    let mut closest = f64::INFINITY;
    for k in 2..400 {
        let answer = tick(&mut a, k);
        closest = closest.min(answer.world_distance);
        assert_eq!(
            answer.flags & ANSWER_TOO_CLOSE != 0,
            answer.world_distance < 0.02
        );
    }
    println!("closest {closest:.4} m");
    assert!(closest >= 0.02 - 0.001, "came within {closest} m");

    // A batch with one bad change is refused whole: the valid add before it did not happen.
    let batch = vec![
        WorldChange::Add {
            id: "box".into(),
            shape: ObstacleShape::Box {
                half_extents: [0.1, 0.1, 0.1],
            },
            position: [2.0, 0.0, 0.0],
            quaternion: IDENTITY,
        },
        WorldChange::Add {
            id: "ball".into(),
            shape: ObstacleShape::Sphere { radius: 0.1 },
            position: [0.0; 3],
            quaternion: IDENTITY,
        },
    ];
    match client.update_world(batch) {
        Err(Error::Refused { message, .. }) => {
            assert!(
                message.contains("world change 1") && message.contains("\"ball\""),
                "{message}"
            )
        }
        other => panic!("a duplicate id was not refused: {other:?}"),
    }
    for (change, words) in [
        (
            WorldChange::Remove { id: "nope".into() },
            "no such obstacle",
        ),
        (
            WorldChange::Move {
                id: "ball".into(),
                position: [0.0; 3],
                quaternion: [0.0, 0.0, 0.0, 2.0],
            },
            "quaternion",
        ),
        (
            WorldChange::Add {
                id: "tiny".into(),
                shape: ObstacleShape::Capsule {
                    radius: -1.0,
                    half_length: 0.1,
                },
                position: [0.0; 3],
                quaternion: IDENTITY,
            },
            "radius",
        ),
        (WorldChange::MinDistance(f64::NAN), "min_distance"),
    ] {
        match client.update_world(vec![change]) {
            Err(Error::Refused { message, .. }) => assert!(message.contains(words), "{message}"),
            other => panic!("not refused: {other:?}"),
        }
    }
    // The refused batch's valid first change did not happen: there is no "box" to remove.
    assert!(matches!(
        client.remove_obstacle("box"),
        Err(Error::Refused { .. })
    ));

    // A larger min_distance flags the answers that are now too close.
    client
        .update_world(vec![WorldChange::MinDistance(0.5)])
        .unwrap();
    let answer = tick(&mut b, 500);
    assert!(answer.world_distance < 0.5 && answer.flags & ANSWER_TOO_CLOSE != 0);

    // Removed: the next tick has no world again; a session opened now starts without it.
    client.clear_world().unwrap();
    assert!(tick(&mut a, 501).world_distance.is_nan());
    assert!(tick(&mut b, 502).world_distance.is_nan());
    client
        .add_obstacle(
            "floor",
            ObstacleShape::HalfSpace,
            [0.0, 0.0, -0.2],
            IDENTITY,
        )
        .unwrap();
    let mut c = open_ur5(&client);
    let d = tick(&mut c, 0).world_distance;
    assert!(
        d.is_finite(),
        "a new session starts with the daemon's current world"
    );
}

#[test]
fn the_daemons_world_file_is_in_effect_from_the_first_tick() {
    let world = "min_distance = 0.04\n\
                 [[obstacle]]\nid = \"wall\"\nshape = \"box\"\nposition = [0.0, 0.6, 0.5]\n\
                 half_extents = [1.0, 0.02, 0.5]\n";
    let config = ConfigFile::new("world", "world = \"world.toml\"\n");
    std::fs::write(config.path.with_file_name("world.toml"), world).unwrap();
    let prefix = unique_prefix();
    let _daemon = Daemon::start(&prefix, &["--config", config.arg()]);
    let client = connect_when_serving(&prefix);
    let mut s = open_ur5(&client);
    let d = tick(&mut s, 0).world_distance;
    // The wall is 0.6 m to the side of the base; the arm at its start is well clear.
    assert!(d.is_finite() && d > 0.04 && d < 0.6, "distance {d}");

    // A broken world file stops the daemon from starting, naming the file and the key.
    let bad = ConfigFile::new("bad-world", "world = \"world.toml\"\n");
    std::fs::write(
        bad.path.with_file_name("world.toml"),
        "[[obstacle]]\nid = \"x\"\nshape = \"sphere\"\nposition = [0.0, 0.0, 0.0]\n",
    )
    .unwrap();
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_rangedik"))
        .args(["serve", "--prefix", &unique_prefix(), "--config", bad.arg()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(
        stderr.contains("world.toml") && stderr.contains("radius"),
        "{stderr}"
    );
}
