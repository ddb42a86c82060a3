//! Session recordings (`serve --record DIR`) made by the real daemon binary for real SDK
//! clients, read back and replayed with `rangedik replay`; a daemon killed while recording; a
//! recorder too slow for its queue; bad record directories and bad files.

mod common;
#[path = "common/daemon.rs"]
mod daemon_process;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::AtomicU64;
use std::sync::Arc;
use std::time::{Duration, Instant};

use common::{assert_succeeded, TempDir};
use daemon_process::{
    circle, circle_goal, connect_when_serving, open_when_room, unique_prefix, Daemon,
};
use rangedik_client::protocol::{Change, ObstacleShape, Status};
use rangedik_daemon::recording::{self, Recorder};
use rangedik_daemon::replay::{replay, Recorded, Recording};

const TIMEOUT: Duration = Duration::from_secs(5);

/// The recordings (`.mcap` files) in `dir`, sorted.
fn recordings(dir: &TempDir) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    files.sort();
    files
}

/// The `rangedik` binary, as a command to give arguments.
fn rangedik() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rangedik"))
}

/// The output of `command`, which must succeed.
fn succeeded(command: &mut Command) -> Output {
    let out = command.output().unwrap();
    assert_succeeded(&out);
    out
}

/// A daemon recording into `dir`, and a client of it.
fn recording_daemon(dir: &TempDir) -> (Daemon, rangedik_client::Client) {
    let daemon = Daemon::fresh(&["--record", dir.path().to_str().unwrap()]);
    let client = connect_when_serving(&daemon.prefix);
    (daemon, client)
}

fn replay_json(file: &Path) -> (std::process::ExitStatus, serde_json::Value, String) {
    let out = rangedik()
        .arg("replay")
        .arg(file)
        .arg("--json")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let json = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    (out.status, json, stderr)
}

/// Streams `ticks` circle goals, 1 ms apart (the SDK stamps each with the real clock).
fn stream(session: &mut rangedik_client::Session, from: usize, ticks: usize) -> Vec<u32> {
    (from..from + ticks)
        .map(|k| {
            std::thread::sleep(Duration::from_millis(1));
            let goal = circle_goal(session, k);
            session.solve(&goal, TIMEOUT).unwrap().status
        })
        .collect()
}

/// Streams `ticks` goals 1 ms apart that jump between two points of the circle a quarter turn
/// apart: each tick's solve starts far from its optimum and takes several evaluations (on the
/// circle itself the linearised model finishes most ticks in one, before any check of the
/// clock), so that a short budget cuts it.
fn stream_jumps(session: &mut rangedik_client::Session, ticks: usize) -> Vec<u32> {
    (0..ticks)
        .map(|k| {
            std::thread::sleep(Duration::from_millis(1));
            let goal = circle_goal(session, if k % 2 == 0 { 0 } else { 78 });
            session.solve(&goal, TIMEOUT).unwrap().status
        })
        .collect()
}

#[test]
fn a_recorded_session_replays_bit_for_bit() {
    let dir = TempDir::new("rec-replay");
    let (mut daemon, client) = recording_daemon(&dir);
    let mut session = open_when_room(&client, "ur5");
    let q0 = session.info().robot.q0.clone();
    let mut statuses = stream(&mut session, 0, 60);
    // A 50 µs budget (the solver gets part of it): a debug daemon cuts most jumping ticks short.
    session.configure(vec![Change::BudgetMicros(50.0)]).unwrap();
    statuses.extend(stream_jumps(&mut session, 40));
    session
        .configure(vec![Change::BudgetMicros(1000.0)])
        .unwrap();
    client
        .add_obstacle(
            "ball",
            ObstacleShape::Sphere { radius: 0.05 },
            [0.3, -0.5, 0.3],
            [0.0, 0.0, 0.0, 1.0],
        )
        .unwrap();
    statuses.extend(stream(&mut session, 100, 20));
    session.reset(&q0).unwrap();
    statuses.extend(stream(&mut session, 0, 20));
    drop(session);
    // The worker closes the session (its close record) before the daemon stops.
    std::thread::sleep(Duration::from_millis(300));
    daemon.signal("-INT");
    assert!(daemon.wait_exit(Duration::from_secs(20)).success());

    let files = recordings(&dir);
    assert_eq!(files.len(), 1, "one file per session: {files:?}");
    let recorded = Recording::read(&files[0]).unwrap();
    assert_eq!(recorded.header.robot, "ur5");
    assert_eq!(recorded.ticks().count(), 140);
    assert_eq!(
        recorded.closed.as_ref().map(|c| (c.ticks, c.dropped)),
        Some((140, 0))
    );
    let count = |f: fn(&Recorded) -> bool| recorded.events.iter().filter(|e| f(e)).count();
    assert_eq!(count(|e| matches!(e, Recorded::Configure(_))), 2);
    assert_eq!(count(|e| matches!(e, Recorded::World(_))), 1);
    assert_eq!(count(|e| matches!(e, Recorded::Reset(_))), 1);
    // The recorded answers are the ones the client got.
    let got: Vec<u32> = recorded.ticks().map(|t| t.answer.status).collect();
    assert_eq!(got, statuses);
    let cut = statuses
        .iter()
        .filter(|&&s| s == Status::Budget as u32)
        .count();
    if cfg!(debug_assertions) {
        assert!(
            cut > 0,
            "a debug daemon on a 50 µs budget cut no tick short"
        );
    }

    let (status, json, stderr) = replay_json(&files[0]);
    assert!(status.success(), "{stderr}\n{json}");
    assert_eq!(json["ticks"], 140, "{json}");
    assert_eq!(json["matched"], 140, "{json}");
    assert_eq!(json["budget_cut_replayed"], cut, "{json}");
    assert_eq!(json["closed"], true);
    eprintln!("{json}");

    // Exported as `track`'s goal and output CSVs, which `track` runs on.
    let (goals, out) = (dir.join("goals.csv"), dir.join("answers.csv"));
    succeeded(
        rangedik()
            .arg("replay")
            .arg(&files[0])
            .arg("--goals")
            .arg(&goals)
            .arg("--out")
            .arg(&out),
    );
    let answers = std::fs::read_to_string(&out).unwrap();
    assert_eq!(answers.lines().count(), 141, "a header and 140 rows");
    let first = answers.lines().nth(1).unwrap();
    let q: Vec<f64> = first
        .split(',')
        .skip(1)
        .take(6)
        .map(|v| v.parse().unwrap())
        .collect();
    let recorded_q = recorded.ticks().next().unwrap().answer.q;
    for (a, b) in q.iter().zip(recorded_q) {
        assert!((a - b).abs() < 1e-11, "{a} vs {b}");
    }
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/ur5.toml");
    let track = succeeded(
        rangedik()
            .args(["track", "--robot"])
            .arg(&config)
            .arg("--goals")
            .arg(&goals)
            .arg("--out")
            .arg(dir.join("tracked.csv"))
            .arg("--json"),
    );
    let summary: serde_json::Value = serde_json::from_slice(&track.stdout).unwrap();
    assert_eq!(summary["rows"], 140, "{summary}");

    // The report: its table from the recording, and the four plots.
    let report_dir = dir.join("report");
    succeeded(
        rangedik()
            .arg("report")
            .arg(&files[0])
            .arg("--out")
            .arg(&report_dir),
    );
    let md = std::fs::read_to_string(report_dir.join("report.md")).unwrap();
    assert!(md.contains("| ticks | 140 |"), "{md}");
    assert!(
        md.contains(&format!("| budget-cut ticks | {cut} |")),
        "{md}"
    );
    assert!(md.contains("| ticks outside a range | 0 |"), "{md}");
    for plot in [
        "joints.svg",
        "velocities.svg",
        "pose_errors.svg",
        "solve_time.svg",
    ] {
        let svg = std::fs::read_to_string(report_dir.join(plot)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("<polyline"),
            "{plot}"
        );
        assert!(md.contains(&format!("({plot})")), "{md}");
    }
}

#[test]
fn a_killed_daemon_leaves_a_readable_recording() {
    let dir = TempDir::new("rec-killed");
    let (mut daemon, client) = recording_daemon(&dir);
    let mut session = open_when_room(&client, "ur5");
    // Over a second of ticks, so that chunks were closed and written before the kill.
    let start = Instant::now();
    let mut sent = 0;
    while start.elapsed() < Duration::from_millis(1500) {
        sent += stream(&mut session, sent, 10).len();
    }
    // Readable while the session runs: the chunks closed so far hold the header and ticks.
    let files = recordings(&dir);
    assert_eq!(files.len(), 1);
    let live = Recording::read(&files[0]).unwrap();
    assert!(live.closed.is_none());
    let live_ticks = live.ticks().count();
    assert!(live_ticks > 0, "nothing readable after {sent} ticks");
    daemon.signal("-KILL");
    let _ = daemon.wait_exit(Duration::from_secs(10));
    std::mem::forget(session); // its daemon is gone

    let files = recordings(&dir);
    assert_eq!(files.len(), 1);
    let bytes = std::fs::read(&files[0]).unwrap();
    let recorded = Recording::read(&files[0]).unwrap();
    assert!(recorded.closed.is_none(), "a killed daemon wrote no close");
    let read = recorded.ticks().count();
    assert!(
        read >= live_ticks && read <= sent,
        "{read} of {sent} ticks readable"
    );
    eprintln!(
        "killed after {sent} ticks: {read} readable, {} lost ({} bytes on disk)",
        sent - read,
        bytes.len()
    );
    let report = replay(&recorded, "killed").unwrap();
    assert_eq!(report.ticks, read);
    assert_eq!(report.matched, read, "{report:?}");
    // The CLI says so, and it is not an error.
    let out = succeeded(rangedik().arg("replay").arg(&files[0]));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("the daemon stopped while recording") || text.contains("has no close"),
        "{text}"
    );
}

#[test]
fn a_full_queue_drops_ticks_and_counts_them_without_waiting() {
    let dir = TempDir::new("rec-full");
    let robot = rangedik_core::robot::Robot::builtin_ur5();
    // A recorder that takes 2 ms per event: the queue (4096 events) fills.
    let delay = Arc::new(AtomicU64::new(2_000_000));
    let recorder = Recorder::start_with_delay(dir.path(), Arc::clone(&delay)).unwrap();
    let spec = rangedik_daemon::session::SessionSpec {
        id: 7,
        service: String::new(),
        telemetry_service: String::new(),
        answer_service: String::new(),
        q0: robot.q0.clone(),
        budget_us: 100_000.0,
        echo: false,
        world: Default::default(),
        robot: robot.clone(),
    };
    let mut recording = recorder.session(recording::Opening::new(
        7,
        &robot,
        &robot.q0,
        false,
        100_000.0,
        &Default::default(),
    ));
    let mut worker = rangedik_daemon::session::SessionWorker::new(&spec).unwrap();
    let ticks = 6000;
    let mut slowest = Duration::ZERO;
    for k in 0..ticks {
        let mut update = rangedik_client::protocol::GoalUpdate::new(7, 6);
        update.sequence = k;
        update.timestamp_ns = 1 + k * 1_000_000;
        update.chains[0] = rangedik_client::protocol::ChainGoal::with_tolerances(
            [
                circle::UR5_START[0],
                circle::UR5_START[1],
                circle::UR5_START[2] + 0.01 * (k as f64 * 0.01).sin(),
            ],
            circle::DOWN,
            [0.0, 0.0, 0.0, 0.1, 0.1, f64::INFINITY],
        );
        let received = Instant::now();
        let answer = worker.answer(&update, received);
        let before = Instant::now();
        recording.tick(received, &update, &answer, worker.last_deadline_check());
        slowest = slowest.max(before.elapsed());
    }
    let dropped = recording.dropped();
    assert!(
        dropped > 0,
        "a 2 ms-per-event recorder kept up with {ticks} ticks"
    );
    // The rest at full speed.
    delay.store(0, std::sync::atomic::Ordering::Relaxed);
    recording.close(Duration::from_secs(5));
    recorder.stop();
    eprintln!("{ticks} ticks, {dropped} dropped; the slowest hand-over took {slowest:?}");

    let files = recordings(&dir);
    let recorded = Recording::read(&files[0]).unwrap();
    let closed = recorded.closed.clone().expect("the close is never dropped");
    assert_eq!((closed.ticks, closed.dropped), (ticks, dropped));
    assert_eq!(recorded.ticks().count() as u64 + dropped, ticks);
    // The ticks before the first drop replay bit for bit; the comparison stops at the gap.
    let report = replay(&recorded, "full").unwrap();
    let gap = report.gap_at.expect("the gap is found");
    assert!(gap > 0);
    assert_eq!(report.matched, gap, "{report:?}");
}

#[test]
fn a_record_directory_that_cannot_be_written_stops_the_daemon_with_the_reason() {
    let file = std::env::temp_dir().join(format!("rdk-rec-notadir-{}", std::process::id()));
    std::fs::write(&file, b"a file, not a directory").unwrap();
    let below = file.join("recordings");
    let out = rangedik()
        .args(["serve", "--prefix", &unique_prefix(), "--record"])
        .arg(&below)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&file);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("record directory") && err.contains("cannot be created"),
        "{err}"
    );
}

#[test]
fn replay_refuses_foreign_and_damaged_files_with_a_reason() {
    let dir = TempDir::new("rec-bad");
    let foreign = dir.join("foreign.mcap");
    std::fs::write(&foreign, b"not an MCAP file at all").unwrap();
    let (status, _, err) = replay_json(&foreign);
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("not a rangedik session recording"), "{err}");
    // An MCAP file cut inside its header message.
    let mut bytes = mcap::MAGIC.to_vec();
    bytes.extend_from_slice(&[0x01, 0xff, 0, 0, 0, 0, 0, 0, 0]);
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, bytes).unwrap();
    let (status, _, err) = replay_json(&cut);
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("not a rangedik session recording"), "{err}");
    let missing = dir.join("missing.mcap");
    let (status, _, err) = replay_json(&missing);
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("missing.mcap"), "{err}");
}

/// Writes an MCAP file of `(topic, encoding, bytes)` messages, in order.
fn write_mcap(path: &Path, messages: &[(&str, &str, Vec<u8>)]) {
    let mut writer = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(path).unwrap(),
    ))
    .unwrap();
    for (k, (topic, encoding, data)) in messages.iter().enumerate() {
        let channel = writer
            .add_channel(0, topic, encoding, &Default::default())
            .unwrap();
        let t = k as u64 + 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: t as u32,
            log_time: t,
            publish_time: t,
        };
        writer.write_to_known_channel(&header, data).unwrap();
    }
    writer.finish().unwrap();
}

#[test]
fn a_recording_with_settings_the_daemon_would_refuse_is_an_error_not_a_panic() {
    let dir = TempDir::new("rec-settings");
    let robot = rangedik_core::robot::Robot::builtin_ur5();
    let header = serde_json::to_vec(&recording::header(1, &robot, &robot.q0, false)).unwrap();
    let world = bincode(&recording::RecordedWorld::of(&Default::default()));
    for (what, start) in [
        (
            "solver.tolerance",
            recording::Configured {
                tasks: robot.tasks,
                solver: rangedik_core::settings::SolverSettings {
                    tolerance: -1.0,
                    ..robot.solver
                },
                budget_us: 1000.0,
            },
        ),
        (
            "budget_us",
            recording::Configured {
                tasks: robot.tasks,
                solver: robot.solver,
                budget_us: 1e300,
            },
        ),
    ] {
        let path = dir.join("bad.mcap");
        write_mcap(
            &path,
            &[
                (recording::topic::SESSION, "json", header.clone()),
                (recording::topic::CONFIGURE, "bincode", bincode(&start)),
                (recording::topic::WORLD, "bincode", world.clone()),
            ],
        );
        let (status, _, err) = replay_json(&path);
        assert_eq!(status.code(), Some(1), "{what}: {err}");
        assert!(
            err.contains("start settings") && err.contains(what),
            "{err}"
        );
    }
}

/// bincode, as the recorder writes it.
fn bincode<T: serde::Serialize>(value: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(value, bincode::config::standard()).unwrap()
}

#[test]
fn a_recording_of_another_protocol_version_is_refused_with_both_versions() {
    let dir = TempDir::new("rec-version");
    let robot = rangedik_core::robot::Robot::builtin_ur5();
    let mut header = recording::header(1, &robot, &robot.q0, false);
    header.protocol_version = 999;
    let path = dir.join("old.mcap");
    write_mcap(
        &path,
        &[(
            recording::topic::SESSION,
            "json",
            serde_json::to_vec(&header).unwrap(),
        )],
    );
    let (status, _, err) = replay_json(&path);
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(
        err.contains("protocol 999")
            && err.contains(&format!(
                "protocol {}",
                rangedik_client::protocol::PROTOCOL_VERSION
            )),
        "{err}"
    );
}
