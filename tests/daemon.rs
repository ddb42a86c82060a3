//! The real daemon binary, driven by real SDK clients over real iceoryx2 services.
//!
//! Every test starts its own daemon with a unique service prefix and kills it when done; a
//! watchdog in each wait loop bounds every test. Latency is never asserted here (debug builds
//! miss the 1 ms budget); the benchmark measures it.

mod common;
#[path = "common/daemon.rs"]
mod daemon_process;

use common::output_within;
use daemon_process::circle::{DOWN, UR5_START};
use daemon_process::{
    capacity_refusal, child, child_client, circle_goal, circle_tick, circle_ticks,
    connect_when_serving, daemon_and_client, on_own_session, open_ur5, open_when_room, poll_answer,
    printed_mark, unique_prefix, ur5_config, ConfigFile, Daemon, KillOnDrop, TIMEOUT,
};

use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use rangedik_client::protocol::{
    encode, Answer, ChainGoal, Change, ControlErrorKind, ControlRequest, ControlResponse,
    ErrorCode, GoalUpdate, SolverChoice, Status, Task, ANSWER_PAUSED, MAX_CONTROL_BYTES,
    PROTOCOL_VERSION,
};
use rangedik_client::{Client, Error, Session};

fn assert_valid(session: &Session, answer: &Answer) {
    let robot = &session.info().robot;
    assert_eq!(answer.dof as usize, robot.joints.len());
    for (i, q) in answer.joints().iter().enumerate() {
        assert!(
            q.is_finite() && *q >= robot.lower[i] && *q <= robot.upper[i],
            "joint {i} = {q}"
        );
    }
}

/// The tests whose figures depend on the machine being quiet (CPU shares, motion within a time
/// window) run alone: each takes the lock exclusively, every other test of this file shares it.
static QUIET: std::sync::RwLock<()> = std::sync::RwLock::new(());

fn alone() -> std::sync::RwLockWriteGuard<'static, ()> {
    QUIET.write().unwrap_or_else(|e| e.into_inner())
}

fn shared() -> std::sync::RwLockReadGuard<'static, ()> {
    QUIET.read().unwrap_or_else(|e| e.into_inner())
}

#[test]
fn several_clients_stream_on_their_own_sessions() {
    let _shared = shared();
    let daemon = Daemon::fresh(&[]);
    let threads: Vec<_> = (0..3)
        .map(|c| {
            on_own_session(&daemon.prefix, move |mut session| {
                // Each client its own fixed goal, 2 cm apart.
                let mut goal = session.goal();
                let offset = 0.02 * (c as f64 - 1.0);
                goal.chains[0] = ChainGoal::with_tolerances(
                    [UR5_START[0], UR5_START[1] + offset, UR5_START[2]],
                    DOWN,
                    [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY],
                );
                let mut last = None;
                for _ in 0..150 {
                    // The SDK stamps each update with the real clock, and the arm moves at most
                    // v̄·dt: back to back, a release build's calls are microseconds apart.
                    std::thread::sleep(Duration::from_millis(1));
                    let answer = session.solve(&goal, TIMEOUT).unwrap();
                    assert_eq!(answer.session, session.info().session);
                    assert_ne!(answer.status(), Some(Status::Rejected), "{answer:?}");
                    assert_valid(&session, &answer);
                    last = Some(answer);
                }
                let last = last.unwrap();
                // Each session reached its own goal.
                assert!(
                    last.pose_errors[0][..3].iter().all(|e| e.abs() < 0.003),
                    "{:?}",
                    last.pose_errors[0]
                );
                session.info().session
            })
        })
        .collect();
    let mut ids: Vec<u64> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(ids.len(), 3, "sessions must be distinct");
}

#[test]
fn bad_inputs_get_clear_errors_and_others_keep_being_served() {
    let _shared = shared();
    let daemon = Daemon::fresh(&[]);
    // A well-behaved client streaming in the background the whole time.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stop2 = stop.clone();
    let served = std::sync::Arc::new(AtomicU32::new(0));
    let served2 = served.clone();
    let good = on_own_session(&daemon.prefix, move |mut session| {
        let mut k = 0;
        while !stop2.load(Ordering::Relaxed) {
            let answer = circle_tick(&mut session, k);
            assert_ne!(answer.status(), Some(Status::Rejected));
            assert_valid(&session, &answer);
            k += 1;
            served2.fetch_add(1, Ordering::Relaxed);
        }
        k
    });
    let start = Instant::now();
    while served.load(Ordering::Relaxed) == 0 {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the good client was never served"
        );
        std::thread::sleep(Duration::from_millis(5));
    }

    let client = daemon.client();
    let mut session = open_ur5(&client);
    let good_answer = circle_tick(&mut session, 0);
    let q_before = good_answer.q;

    let mut cases: Vec<(&str, GoalUpdate, ErrorCode)> = Vec::new();
    let mut g = circle_goal(&session, 1);
    g.chains[0].position[1] = f64::NAN;
    cases.push(("NaN position", g, ErrorCode::NonFinitePose));
    let mut g = circle_goal(&session, 1);
    g.chains[0].lower[2] = 0.1;
    g.chains[0].upper[2] = -0.1;
    cases.push(("l > u", g, ErrorCode::BadRange));
    let mut g = circle_goal(&session, 1);
    g.chains[0].quaternion = [0.0, 0.0, 0.0, 3.0];
    cases.push(("non-unit quaternion", g, ErrorCode::NonUnitQuaternion));
    let mut g = circle_goal(&session, 1);
    g.dof = 7;
    cases.push(("wrong DoF count", g, ErrorCode::WrongDof));
    let mut g = circle_goal(&session, 1);
    g.joint_mask = 1 << 9;
    cases.push(("joint range beyond the DoF", g, ErrorCode::WrongDof));
    let mut g = circle_goal(&session, 1);
    g.session += 12345;
    cases.push(("unknown session", g, ErrorCode::UnknownSession));
    let mut g = circle_goal(&session, 1);
    g.protocol_version = 99;
    cases.push(("protocol version", g, ErrorCode::ProtocolVersion));
    let mut g = circle_goal(&session, 1);
    g.chains[2].active = 1;
    cases.push((
        "goal for a chain the robot lacks",
        g,
        ErrorCode::UnknownChain,
    ));
    let mut g = circle_goal(&session, 1);
    g.flags = 1;
    g.look_at = [0.5, f64::INFINITY, 0.0];
    cases.push(("non-finite look-at target", g, ErrorCode::BadLookAt));
    let mut g = circle_goal(&session, 1);
    g.flags = 0x10;
    cases.push(("unknown flag", g, ErrorCode::Malformed));
    let mut g = circle_goal(&session, 1);
    g.chains[0].active = 7;
    cases.push(("malformed active flag", g, ErrorCode::Malformed));
    for (what, goal, code) in cases {
        let answer = session.solve(&goal, TIMEOUT).unwrap();
        assert_eq!(answer.status(), Some(Status::Rejected), "{what}");
        assert_eq!(answer.error(), Some(code), "{what}");
        assert_eq!(
            answer.q, q_before,
            "{what}: a rejected input moved the robot"
        );
        assert!(answer.q.iter().all(|q| q.is_finite()));
    }
    // A timestamp going backwards is a bad time step.
    let mut g = circle_goal(&session, 2);
    g.sequence = 1000;
    g.timestamp_ns = 1;
    let previous = circle_tick(&mut session, 2);
    session.send_raw(&g).unwrap();
    let answer = session.wait(TIMEOUT).unwrap();
    assert_eq!(answer.error(), Some(ErrorCode::BadTimeStep));
    assert_eq!(
        answer.joints(),
        previous.joints(),
        "a rejected update moved the robot"
    );

    // Control messages: malformed, oversize, trailing bytes, unknown robot, bad q0, unknown session.
    let expect_error = |bytes: &[u8], kind: ControlErrorKind| {
        let reply = client.control_raw(bytes).unwrap();
        match rangedik_client::protocol::decode::<ControlResponse>(&reply).unwrap() {
            ControlResponse::Error { kind: k, message } => {
                assert_eq!(k, kind, "{message}");
                assert!(!message.is_empty());
            }
            other => panic!("expected an error, got {other:?}"),
        }
    };
    expect_error(&[0xff, 0x13, 0x37], ControlErrorKind::Malformed);
    let mut trailing = encode(&ControlRequest::ListRobots);
    trailing.push(0);
    expect_error(&trailing, ControlErrorKind::Malformed);
    expect_error(
        &vec![1u8; MAX_CONTROL_BYTES + 10],
        ControlErrorKind::Malformed,
    );
    let open = |robot: &str, q0: Option<Vec<f64>>| ControlRequest::OpenSession {
        protocol_version: PROTOCOL_VERSION,
        robot: robot.into(),
        q0,
    };
    expect_error(
        &encode(&open("hal9000", None)),
        ControlErrorKind::UnknownRobot,
    );
    expect_error(
        &encode(&open("ur5", Some(vec![0.0; 5]))),
        ControlErrorKind::InvalidValue,
    );
    expect_error(
        &encode(&open("ur5", Some(vec![f64::NAN; 6]))),
        ControlErrorKind::InvalidValue,
    );
    expect_error(
        &encode(&ControlRequest::OpenSession {
            protocol_version: PROTOCOL_VERSION - 1, // an older client
            robot: "ur5".into(),
            q0: None,
        }),
        ControlErrorKind::ProtocolVersion,
    );
    expect_error(
        &encode(&ControlRequest::Close { session: 1 }),
        ControlErrorKind::UnknownSession,
    );
    expect_error(
        &encode(&ControlRequest::Reset {
            session: session.info().session,
            q0: vec![9.0; 6],
            too_close: false,
        }),
        ControlErrorKind::InvalidValue,
    );
    // A bad reconfiguration is refused as a whole.
    let err = session
        .configure(vec![
            Change::Weight(Task::Jerk, 0.1),
            Change::Weight(Task::Position, -1.0),
        ])
        .unwrap_err();
    assert!(
        matches!(err, Error::Refused { kind: ControlErrorKind::InvalidValue, ref message } if message.contains("position")),
        "{err}"
    );

    // The session still works after all that.
    let answer = circle_tick(&mut session, 3);
    assert_ne!(answer.status(), Some(Status::Rejected));
    // The good client is still being served after all of the above.
    let before = served.load(Ordering::Relaxed);
    let start = Instant::now();
    while served.load(Ordering::Relaxed) < before + 3 {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the good client stopped being served"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    stop.store(true, Ordering::Relaxed);
    good.join().unwrap();
}

/// The summed absolute joint difference between two answers (rad).
fn joint_distance(a: &Answer, b: &Answer) -> f64 {
    a.joints()
        .iter()
        .zip(b.joints())
        .map(|(x, y)| (x - y).abs())
        .sum()
}

#[test]
fn reconfiguration_mid_stream_applies_between_ticks() {
    let _alone = alone();
    let (_daemon, client) = daemon_and_client(&[]);
    let mut session = open_ur5(&client);
    circle_ticks(&mut session, 0..20);
    session
        .configure(vec![
            Change::Weight(Task::Position, 0.0),
            Change::Weight(Task::Rotation, 0.0),
            Change::Weight(Task::Manipulability, 0.0),
            Change::MaxIterations(50),
            // Room to converge in a loaded debug build: a solve cut short at its start, the
            // constant-velocity prediction, would keep the robot moving.
            Change::BudgetMicros(50_000.0),
        ])
        .unwrap();
    // With only the smoothness tasks left the robot stops following and comes to rest.
    let first = circle_tick(&mut session, 60);
    let mut last = circle_ticks(&mut session, 61..80);
    let moved = joint_distance(&first, &last);
    assert!(
        moved < 0.05,
        "robot kept tracking after its pose weights were set to 0 (moved {moved} rad)"
    );
    assert!(
        last.pose_errors[0][..3].iter().any(|e| e.abs() > 0.005),
        "still tracking: {:?}",
        last.pose_errors[0]
    );
    // A refused request changes nothing, not even its valid part: the pose weights stay 0.
    let err = session
        .configure(vec![
            Change::Weight(Task::Position, 50.0),
            Change::Weight(Task::Rotation, 10.0),
            Change::Weight(Task::Jerk, f64::NAN),
        ])
        .unwrap_err();
    assert!(matches!(err, Error::Refused { .. }), "{err}");
    let before = last;
    last = circle_ticks(&mut session, 80..100);
    let moved = joint_distance(&before, &last);
    assert!(
        moved < 0.05,
        "a refused change took effect (moved {moved} rad)"
    );
    // And back.
    session
        .configure(vec![
            Change::Weight(Task::Position, 50.0),
            Change::Weight(Task::Rotation, 10.0),
        ])
        .unwrap();
    let mut hold = session.goal();
    hold.chains[0] =
        ChainGoal::with_tolerances(UR5_START, DOWN, [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY]);
    let start = Instant::now();
    while !last.pose_errors[0][..3].iter().all(|e| e.abs() < 0.003) {
        last = session.solve(&hold, TIMEOUT).unwrap();
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "did not resume tracking: {last:?}"
        );
    }
    // Settled on it first: the loop above ends at the first tick within 3 mm, the arm maybe
    // still moving from the circle, and overshooting (measured: to 3.6 mm, braking at ā, then
    // back) — a held pose is one the arm has come to rest at.
    loop {
        let before = last;
        last = session.solve(&hold, TIMEOUT).unwrap();
        let at_rest = joint_distance(&before, &last) < 1e-6;
        if at_rest && last.pose_errors[0][..3].iter().all(|e| e.abs() < 5e-4) {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "did not settle on the pose: {last:?}"
        );
    }
    // The optimizer can be switched mid-stream too; both hold the pose.
    for choice in [SolverChoice::Panoc, SolverChoice::Newton] {
        session.configure(vec![Change::Solver(choice)]).unwrap();
        for _ in 0..10 {
            last = session.solve(&hold, TIMEOUT).unwrap();
            assert_valid(&session, &last);
        }
        assert!(
            last.pose_errors[0][..3].iter().all(|e| e.abs() < 0.003),
            "{choice:?} lost the pose: {:?}",
            last.pose_errors[0]
        );
    }
    session.reset(&session.info().robot.q0.clone()).unwrap();
    session.close().unwrap();
}

#[test]
fn a_client_killed_mid_stream_does_not_disturb_the_others() {
    let _shared = shared();
    // Room for two sessions: the victim's and ours.
    let daemon = Daemon::with_ur5_config("kill", "max_sessions = 2");
    // The victim: this test binary re-run as a streaming client, SIGKILLed mid-stream.
    let mut victim = child("streaming_child", &daemon.prefix);
    let client = daemon.client();
    let mut session = open_ur5(&client);
    assert!(
        printed_mark(&mut victim, Duration::from_secs(20)),
        "victim never streamed"
    );
    victim.kill();
    for k in 0..100 {
        let answer = circle_tick(&mut session, k);
        assert_ne!(answer.status(), Some(Status::Rejected));
    }
    // The victim's session still holds the second slot...
    let other = daemon.client();
    capacity_refusal(&other);
    // ...until the daemon's dead-node cleanup and the orphan timeout reclaim it.
    let mut s2 = open_when_room(&other, "ur5");
    assert_ne!(circle_tick(&mut s2, 0).status(), Some(Status::Rejected));
    // Our own session was never disturbed.
    assert_ne!(
        circle_tick(&mut session, 100).status(),
        Some(Status::Rejected)
    );
}

/// Not a test on its own: the victim process of the test above.
#[test]
#[ignore]
fn streaming_child() {
    let Some(client) = child_client() else {
        return;
    };
    use std::io::Write;
    let mut session = open_ur5(&client);
    // `!` once it streams, `+` every 50 answers; a failed solve (a timeout after a SIGSTOP) is
    // a missed tick, as in a control loop: `E`, and on with the next one.
    let mut answers = 0u64;
    for k in 0.. {
        match session.solve(&circle_goal(&session, k), TIMEOUT) {
            Ok(_) => answers += 1,
            Err(_) => print!("E"),
        }
        if answers == 5 {
            print!("!");
        }
        if answers > 0 && answers.is_multiple_of(50) {
            print!("+");
        }
        std::io::stdout().flush().unwrap();
    }
}

#[test]
fn a_client_stopped_mid_request_does_not_disturb_the_others_and_carries_on() {
    let _shared = shared();
    let daemon = Daemon::fresh(&[]);
    let mut victim = child("streaming_child", &daemon.prefix);
    // The victim's output, byte by byte, on a thread (a silent victim cannot block the test).
    let mut out = victim.0.stdout.take().unwrap();
    let (tx, bytes) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        use std::io::Read;
        let mut buf = [0u8; 64];
        while let Ok(n) = out.read(&mut buf) {
            if n == 0 || buf[..n].iter().any(|&b| tx.send(b).is_err()) {
                return;
            }
        }
    });
    let wait_for = |byte: u8, what: &str| {
        let start = Instant::now();
        loop {
            let left = Duration::from_secs(20).saturating_sub(start.elapsed());
            match bytes.recv_timeout(left) {
                Ok(b) if b == byte => return,
                Ok(_) => {}
                Err(_) => panic!("the victim never {what}"),
            }
        }
    };
    wait_for(b'!', "streamed");
    let client = daemon.client();
    let mut session = open_ur5(&client);
    // Stopped while it streams: almost always with a request in flight.
    victim.signal("-STOP");
    let start = Instant::now();
    let mut k = 0;
    while start.elapsed() < Duration::from_secs(2) {
        let answer = circle_tick(&mut session, k);
        assert_valid(&session, &answer);
        assert_ne!(answer.status(), Some(Status::Rejected));
        k += 1;
    }
    victim.signal("-CONT");
    eprintln!("{k} answers while the other client was stopped for 2 s");
    assert!(k >= 20, "only {k} answers in 2 s");
    // Drain what it printed before the stop, then see it answer 100 more after it (two `+`: a
    // stale one printed just before the stop may still be on its way through the pipe).
    while bytes.try_recv().is_ok() {}
    wait_for(b'+', "carried on after SIGCONT");
    wait_for(b'+', "carried on after SIGCONT");
    let answer = circle_tick(&mut session, k);
    assert_ne!(answer.status(), Some(Status::Rejected));
}

/// Opens a UR5 session on `daemon`, has it answered once, and leaves it open.
fn leave_a_session_open(daemon: &Daemon) {
    let client = daemon.client();
    let mut session = open_ur5(&client);
    circle_tick(&mut session, 0);
    std::mem::forget(session);
}

#[test]
fn sigterm_stops_cleanly_and_a_killed_daemon_restarts_on_the_same_names() {
    let _shared = shared();
    let prefix = unique_prefix();
    let mut daemon = Daemon::start(&prefix, &[]);
    leave_a_session_open(&daemon); // shutdown must cope
    let status = daemon.stop("-TERM");
    assert!(status.success(), "daemon exited with {status}");
    assert!(
        Client::connect(&prefix)
            .and_then(|c| c.list_robots())
            .is_err(),
        "services outlived the daemon"
    );

    // kill -9 leaves stale resources; a new daemon on the same prefix must come up and serve.
    let mut daemon = Daemon::start(&prefix, &[]);
    leave_a_session_open(&daemon);
    daemon.stop("-KILL");
    let daemon = Daemon::start(&prefix, &[]);
    let client = daemon.client();
    let mut session = open_ur5(&client);
    let answer = circle_tick(&mut session, 0);
    assert_ne!(answer.status(), Some(Status::Rejected));
}

#[test]
fn telemetry_reports_answers_and_statuses() {
    let _shared = shared();
    let (_daemon, client) = daemon_and_client(&[]);
    let mut session = open_ur5(&client);
    // One iteration and the smallest budget, so solves end early (status `iteration_cap`, or
    // `budget` where 35 µs is too short, as in a debug build) and some answers may leave late
    // (flagged); every seventh update is rejected (NaN).
    session
        .configure(vec![Change::BudgetMicros(50.0), Change::MaxIterations(1)])
        .unwrap();
    let telemetry = session.telemetry().unwrap();
    let start = Instant::now();
    // What the client saw, answer by answer: its status, whether it was flagged late and the
    // daemon's time on it.
    let mut seen: Vec<(u32, bool, u64)> = Vec::new();
    let sample = loop {
        let mut goal = circle_goal(&session, seen.len() * 5);
        if seen.len() % 7 == 6 {
            goal.chains[0].position[0] = f64::NAN;
        }
        let answer = session.solve(&goal, TIMEOUT).unwrap();
        assert_valid(&session, &answer);
        seen.push((
            answer.status,
            answer.deadline_missed == 1,
            answer.solve_time_ns,
        ));
        // Answers are sequential, so a sample reporting n answers covers exactly the first n.
        if let Some(t) = telemetry.latest().unwrap() {
            if t.answers >= 20 {
                break t;
            }
        }
        assert!(start.elapsed() < Duration::from_secs(30), "no telemetry");
    };
    let first = &seen[..sample.answers as usize];
    assert_eq!(sample.session, session.info().session);
    let mut counts = [0u64; 5];
    for (status, _, _) in first {
        counts[*status as usize] += 1;
    }
    assert_eq!(sample.status_counts, counts, "status counts");
    assert!(counts[Status::Rejected as usize] >= 2, "{counts:?}");
    assert!(
        counts[Status::IterationCap as usize] + counts[Status::Budget as usize] > 0,
        "no solve ended early: {counts:?}"
    );
    let misses = first.iter().filter(|(_, late, _)| *late).count() as u64;
    assert_eq!(sample.deadline_misses, misses, "deadline misses");
    // The latency figures against the times the answers carried: the largest exactly, the
    // percentiles within their histogram bucket (1 µs below 100 µs, 10 % above), never below
    // the sample they stand for.
    let mut times: Vec<u64> = first.iter().map(|(_, _, t)| *t).collect();
    times.sort_unstable();
    assert_eq!(sample.latency_max_ns, *times.last().unwrap(), "max latency");
    for (p, got) in [(0.5, sample.latency_p50_ns), (0.99, sample.latency_p99_ns)] {
        let rank = ((times.len() as f64 * p).ceil() as usize).max(1);
        let want = times[rank - 1];
        // (Above 10 ms there is one bucket, reported as the largest sample.)
        let within = got <= want + (want / 10).max(1000)
            || (want >= 10_000_000 && got == sample.latency_max_ns);
        assert!(
            want <= got && within,
            "p{}: telemetry {got} ns, the answers' {want} ns",
            p * 100.0
        );
    }
    assert!(
        sample.task_losses[Task::Position as usize] < 0.0,
        "position loss {:?}",
        sample.task_losses
    );
}

/// The CPUs this process may run on, from `/proc/self/status` (`Cpus_allowed_list`, e.g. `0-1`).
fn allowed_cpus(status: &str) -> Vec<usize> {
    let list = status
        .lines()
        .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
        .expect("Linux /proc status has Cpus_allowed_list");
    rangedik_daemon::cpu::parse_cpu_list(list).expect("a CPU list")
}

/// The CPUs this test process may run on, the last of them, and a daemon (its config file
/// named after `name`) whose session workers are pinned to that one (`cpus = [last]`).
fn daemon_on_our_last_cpu(name: &str) -> (Daemon, Vec<usize>, usize) {
    let ours = allowed_cpus(&std::fs::read_to_string("/proc/self/status").unwrap());
    let cpu = *ours.last().unwrap();
    let daemon = Daemon::with_ur5_config(name, &format!("cpus = [{cpu}]"));
    (daemon, ours, cpu)
}

#[test]
fn session_workers_are_pinned_to_the_configured_cpus() {
    let _shared = shared();
    // Pin to the last CPU this test may use; the worker thread's own affinity must be exactly it.
    let (daemon, ours, cpu) = daemon_on_our_last_cpu("pin");
    let client = daemon.client();
    let mut session = open_ur5(&client);
    let answer = circle_tick(&mut session, 1);
    assert_valid(&session, &answer);

    let tasks = format!("/proc/{}/task", daemon.child.id());
    let mut workers = Vec::new();
    for entry in std::fs::read_dir(&tasks).unwrap() {
        let dir = entry.unwrap().path();
        let comm = std::fs::read_to_string(dir.join("comm")).unwrap_or_default();
        if comm.trim().starts_with("worker-") {
            let status = std::fs::read_to_string(dir.join("status")).unwrap();
            workers.push((comm.trim().to_owned(), allowed_cpus(&status)));
        }
    }
    assert_eq!(
        workers.len(),
        1,
        "one worker thread (the default pool): {workers:?}"
    );
    assert_eq!(workers[0].1, vec![cpu], "{workers:?}");
    // The control thread is not pinned: it keeps the affinity it inherited from us.
    let main_status =
        std::fs::read_to_string(format!("/proc/{}/status", daemon.child.id())).unwrap();
    assert_eq!(allowed_cpus(&main_status), ours);
    session.close().unwrap();
}

#[test]
fn a_spinning_worker_never_blocks_while_it_streams() {
    let _shared = shared();
    // No lock waited on, no sleep, no blocking syscall on the hot path: a thread that blocks
    // makes a voluntary context switch, so a worker taking a lock or waiting once per update
    // would show about one per update.
    let (daemon, client) = daemon_and_client(&["--wait", "spin"]);
    let mut session = open_ur5(&client);
    circle_ticks(&mut session, 0..50);
    let tasks = format!("/proc/{}/task", daemon.child.id());
    let worker = std::fs::read_dir(&tasks)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|dir| {
            let comm = std::fs::read_to_string(dir.join("comm")).unwrap_or_default();
            comm.starts_with("worker-")
        })
        .expect("the pool's worker thread");
    let status = worker.join("status").to_string_lossy().into_owned();
    let before = voluntary_switches(&status);
    let updates = 2000;
    for k in 50..50 + updates {
        let answer = circle_tick(&mut session, k);
        assert_ne!(answer.status(), Some(Status::Rejected));
    }
    let switches = voluntary_switches(&status) - before;
    eprintln!("spinning worker: {switches} voluntary context switches in {updates} updates");
    assert!(
        switches <= 10,
        "the worker blocked {switches} times in {updates} updates"
    );
    session.close().unwrap();
}

#[test]
fn timestamps_that_jump_forward_restart_the_motion_at_rest() {
    let _shared = shared();
    let (_daemon, client) = daemon_and_client(&[]);
    let mut session = open_ur5(&client);
    session.configure(vec![Change::NominalDt(0.001)]).unwrap();
    // Every joint of the shipped UR5 has `<limit velocity>` π rad/s.
    let v_max = std::f64::consts::PI;
    let mut far = session.goal();
    far.chains[0] = ChainGoal::with_tolerances(
        [UR5_START[0] - 0.1, UR5_START[1] + 0.2, UR5_START[2] - 0.2],
        DOWN,
        [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY],
    );
    let send = |session: &mut Session, timestamp_ns: u64, sequence: u64| {
        let mut update = far;
        update.sequence = sequence;
        update.timestamp_ns = timestamp_ns;
        session.send_raw(&update).unwrap();
        let a = poll_answer(session, &sequence.to_string());
        assert_eq!(a.sequence, sequence);
        assert_valid(session, &a);
        a
    };
    let mut t = 1_000_000u64;
    let mut last = send(&mut session, t, 1);
    for k in 2..300 {
        t += 1_000_000;
        let a = send(&mut session, t, k);
        for j in 0..6 {
            let v = (a.q[j] - last.q[j]) / 0.001;
            assert!(
                v.abs() <= v_max * (1.0 + 1e-9),
                "tick {k}: joint {j} at {v} rad/s"
            );
        }
        assert_eq!(a.flags & ANSWER_PAUSED, 0);
        last = a;
    }
    assert_ne!(last.limited, 0, "a 30 cm goal is approached at the bounds");
    // 10 s without an update: a pause, the next step from rest over the 1 ms nominal period.
    t += 10_000_000_000;
    let after = send(&mut session, t, 300);
    assert_eq!(after.flags & ANSWER_PAUSED, ANSWER_PAUSED);
    for j in 0..6 {
        let step = (after.q[j] - last.q[j]).abs();
        assert!(
            step <= v_max * 0.001 * (1.0 + 1e-9),
            "joint {j}: {step} rad after the pause"
        );
    }
    // 3 ms is below max_dt (4 × nominal): no pause.
    t += 3_000_000;
    let next = send(&mut session, t, 301);
    assert_eq!(next.flags & ANSWER_PAUSED, 0);
    session.close().unwrap();
}

/// `voluntary_ctxt_switches` of one thread, from its `/proc/.../status`.
fn voluntary_switches(status_path: &str) -> u64 {
    std::fs::read_to_string(status_path)
        .unwrap()
        .lines()
        .find_map(|l| l.strip_prefix("voluntary_ctxt_switches:"))
        .expect("Linux /proc status has voluntary_ctxt_switches")
        .trim()
        .parse()
        .unwrap()
}

#[test]
fn the_control_thread_sleeps_between_requests() {
    let _shared = shared();
    // Polling at 500 Hz used to wake it ~500 times a second, each wake-up landing on a core a
    // session worker or a client spins on. Blocked on the control event, it wakes only for a
    // request and for its periodic checks (every 100 ms).
    let (daemon, client) = daemon_and_client(&[]);
    let status = format!("/proc/{0}/task/{0}/status", daemon.child.id());
    // A rate over the time actually measured (a loaded machine may oversleep): at most 40 a
    // second, where the 100 ms wake period gives about 10 and the old polling about 500.
    let (start, before) = (Instant::now(), voluntary_switches(&status));
    std::thread::sleep(Duration::from_secs(1));
    let idle = voluntary_switches(&status) - before;
    let seconds = start.elapsed().as_secs_f64();
    let rate = idle as f64 / seconds;
    assert!(rate <= 40.0, "{idle} wake-ups in an idle {seconds:.2} s");
    eprintln!("control thread: {idle} wake-ups in an idle {seconds:.2} s");
    for _ in 0..20 {
        assert!(!client.list_robots().unwrap().is_empty());
    }
}

#[test]
fn a_clean_start_and_stop_logs_no_warnings() {
    let _shared = shared();
    // No iceoryx2 config file exists here: the defaults load without iceoryx2's warning, and
    // the signal that stops the daemon is not reported as a failed wait.
    let log = std::env::temp_dir().join(format!("rdk-log-{}.txt", std::process::id()));
    let file = std::fs::File::create(&log).unwrap();
    let mut daemon = Daemon::start_with_stderr(&unique_prefix(), &[], file.into());
    {
        let client = daemon.client();
        let mut session = open_ur5(&client);
        circle_tick(&mut session, 0);
        session.close().unwrap();
    }
    let status = daemon.stop("-INT");
    assert!(status.success(), "daemon exited with {status}");
    let text = std::fs::read_to_string(&log).unwrap();
    let _ = std::fs::remove_file(&log);
    // Ours, and iceoryx2's config warning. (iceoryx2's own cleanup of the dead nodes that other
    // tests' SIGKILLed daemons leave may warn here, and is no concern of this test.)
    let warnings: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("WARN") || l.contains("ERROR"))
        .filter(|l| l.contains("rangedik") || l.contains("config"))
        .collect();
    assert!(warnings.is_empty(), "{warnings:#?}");
}

#[test]
fn a_second_daemon_on_the_same_prefix_refuses_to_start() {
    let _shared = shared();
    let first = Daemon::fresh(&[]);
    let second = Command::new(env!("CARGO_BIN_EXE_rangedik"))
        .args(["serve", "--prefix", &first.prefix])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = output_within(second, Duration::from_secs(20));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the second daemon ran: {stderr}");
    assert!(stderr.contains("already serving"), "{stderr}");
    // The first one is undisturbed.
    let client = first.client();
    let mut session = open_ur5(&client);
    let answer = circle_tick(&mut session, 1);
    assert_valid(&session, &answer);
}

#[test]
fn streaming_with_send_and_poll() {
    let _shared = shared();
    let (_daemon, client) = daemon_and_client(&[]);
    let mut session = open_ur5(&client);
    assert!(session.poll().unwrap().is_none(), "nothing in flight");
    for k in 0..50 {
        let sequence = session.send(&circle_goal(&session, k)).unwrap();
        // One update in flight at a time.
        assert!(matches!(
            session.send(&circle_goal(&session, k)),
            Err(Error::Busy)
        ));
        let answer = poll_answer(&mut session, &format!("update {sequence}"));
        assert_eq!(answer.sequence, sequence);
        assert_valid(&session, &answer);
        assert_ne!(answer.status(), Some(Status::Rejected));
        assert!(answer.look_at_angle.is_nan(), "no look-at target was set");
        assert!(session.poll().unwrap().is_none(), "one answer per update");
    }
    // A wait with nothing in flight is an error at once, not a wait through its timeout.
    let start = Instant::now();
    assert!(matches!(
        session.wait(Duration::from_secs(30)),
        Err(Error::NothingInFlight)
    ));
    assert!(start.elapsed() < Duration::from_secs(15), "waited it out");
}

#[test]
fn shutdown_answers_or_drops_what_is_in_flight() {
    let _shared = shared();
    let mut daemon = Daemon::fresh(&[]);
    let (started_tx, started_rx) = std::sync::mpsc::channel();
    let streamer = on_own_session(&daemon.prefix, move |mut session| {
        let mut answered = 0usize;
        for k in 0.. {
            let result = session.solve(&circle_goal(&session, k), TIMEOUT);
            match result {
                Ok(answer) => {
                    // Whatever is answered during shutdown is a real answer.
                    assert_valid(&session, &answer);
                    answered += 1;
                    if answered == 20 {
                        started_tx.send(()).unwrap();
                    }
                }
                // The daemon went away: the SDK says so instead of hanging.
                Err(Error::NotServing(_) | Error::Timeout(_) | Error::Ipc(_)) => break,
                Err(e) => panic!("unexpected error while the daemon stops: {e}"),
            }
        }
        std::mem::forget(session); // its daemon is gone: nothing to close
        answered
    });
    started_rx.recv_timeout(Duration::from_secs(20)).unwrap();
    let status = daemon.stop("-TERM");
    assert!(status.success(), "daemon exited with {status}");
    let answered = streamer.join().unwrap();
    assert!(answered >= 20);
}

#[test]
fn a_flooding_session_does_not_starve_the_others_on_its_worker() {
    let _shared = shared();
    // One worker serves both sessions. The flooder keeps 24 requests in flight all the time,
    // through six raw iceoryx2 ports on its session's service with four each (the SDK allows
    // one); the other client streams as usual and must get every answer, while the worker
    // takes at most two of the flooder's requests per pass.
    let (_daemon, client) = daemon_and_client(&["--wait", "spin"]);
    let flooded = open_ur5(&client);
    let mut steady = open_ur5(&client);
    let node = iceoryx2::prelude::NodeBuilder::new()
        .config(rangedik_client::load_ipc_config())
        .signal_handling_mode(iceoryx2::prelude::SignalHandlingMode::Disabled)
        .create::<iceoryx2::prelude::ipc::Service>()
        .unwrap();
    let name: iceoryx2::prelude::ServiceName = flooded.info().service.as_str().try_into().unwrap();
    let service = node
        .service_builder(&name)
        .request_response::<GoalUpdate, Answer>()
        .open()
        .unwrap();
    let ports: Vec<_> = (0..6)
        .map(|_| service.client_builder().create().unwrap())
        .collect();
    let mut sequence = 0u64;
    // Tops the flooder's ports up to four requests each, then counts and drops its answers.
    let mut flood = |pending: &mut Vec<_>, answers: &mut usize| {
        while pending.len() < 4 * ports.len() {
            sequence += 1;
            let mut goal = circle_goal(&flooded, sequence as usize);
            goal.sequence = sequence;
            goal.timestamp_ns = sequence * 1_000_000;
            let port = &ports[pending.len() % ports.len()];
            match port.send_copy(goal) {
                Ok(p) => pending.push(p),
                // That port has its four in flight: the others take the next ones.
                Err(_) => break,
            }
        }
        pending.retain(|p| match p.receive().unwrap() {
            Some(_) => {
                *answers += 1;
                false
            }
            None => true,
        });
    };
    let mut pending = Vec::new();
    let mut flooded_answers = 0;
    let mut worst = Duration::ZERO;
    let start = Instant::now();
    for k in 0..300 {
        flood(&mut pending, &mut flooded_answers);
        steady.send(&circle_goal(&steady, k)).unwrap();
        let sent = Instant::now();
        loop {
            if let Some(answer) = steady.poll().unwrap() {
                assert_valid(&steady, &answer);
                worst = worst.max(sent.elapsed());
                break;
            }
            flood(&mut pending, &mut flooded_answers);
            assert!(sent.elapsed() < TIMEOUT, "update {k} starved");
        }
    }
    let elapsed = start.elapsed();
    eprintln!(
        "300 steady answers in {elapsed:?} (worst {worst:?}) beside {flooded_answers} flooded ones"
    );
    // The flooder got its share too, but no more than about two per pass against the steady
    // one's one: answering all 24 of its requests in a pass would give it ~24 per steady answer.
    assert!(flooded_answers >= 300, "{flooded_answers} flooded answers");
    assert!(
        flooded_answers <= 300 * 6,
        "{flooded_answers} flooded answers beside 300 steady ones: the flooder is not bounded per pass"
    );
}

/// utime + stime of process `pid` (s), from `/proc/PID/stat` (clock ticks of 10 ms).
fn process_cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    let rest = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = fields[11].parse::<u64>().unwrap() + fields[12].parse::<u64>().unwrap();
    // SAFETY: sysconf has no preconditions.
    let per_second = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    ticks as f64 / per_second
}

/// CPU time of the calling thread (s), by getrusage(RUSAGE_THREAD).
fn thread_cpu_seconds() -> f64 {
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `usage` is a valid rusage the call fills in.
    assert_eq!(
        unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut usage) },
        0
    );
    let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    seconds(usage.ru_utime) + seconds(usage.ru_stime)
}

#[test]
fn an_idle_daemon_with_open_sessions_sleeps() {
    let _shared = shared();
    // Eight sessions, each answered once, then no traffic: the pool's worker blocks after the
    // hybrid window and wakes every 50 ms to look at its sessions, the control thread every
    // 100 ms. The target is < 1 % of a core; this debug daemon is held to 5 %.
    let (daemon, client) = daemon_and_client(&[]);
    let mut sessions: Vec<_> = (0..8).map(|_| open_ur5(&client)).collect();
    for s in &mut sessions {
        let answer = circle_tick(s, 1);
        assert_valid(s, &answer);
    }
    // Past the transient after the last request: 1 s later each session counts as quiet, and
    // the control thread's next dead-node pass (at most 2 s after that) looks once at its
    // clients' nodes, ~130 ms of this debug daemon's CPU for the eight. Measured in that window,
    // the share was 4.3–5.0 %; after it, 0.7 %.
    std::thread::sleep(Duration::from_millis(3500));
    let pid = daemon.child.id();
    let (before, start) = (process_cpu_seconds(pid), Instant::now());
    std::thread::sleep(Duration::from_secs(3));
    let share = (process_cpu_seconds(pid) - before) / start.elapsed().as_secs_f64();
    eprintln!(
        "idle daemon with 8 sessions: {:.2} % of a core",
        100.0 * share
    );
    assert!(
        share < 0.05,
        "idle daemon uses {:.1} % of a core",
        100.0 * share
    );
}

#[test]
fn a_client_waiting_in_block_or_hybrid_mode_does_not_take_a_core() {
    let _alone = alone();
    // The daemon blocks too (one OS wake-up per update on each side), and a debug daemon takes
    // a few hundred µs per solve: a client that sleeps on its answer event spends a fraction of
    // that waiting on the CPU, one that spins most of it.
    let daemon = Daemon::fresh(&["--wait", "block"]);
    let mut client = daemon.client();
    client.set_wait(
        rangedik_client::protocol::WaitStrategy::Hybrid,
        rangedik_client::DEFAULT_SPIN,
    );
    let mut session = open_ur5(&client);
    use rangedik_client::protocol::WaitStrategy;
    assert_eq!(session.wait_strategy(), WaitStrategy::Hybrid);
    // Against the spinning wait of the same round (on an idle machine ~80 % of the wait; less
    // when other tests take the cores, since it yields after 200 µs): a wait that polled all
    // along would be as busy as it. A round whose spinning wait got under 30 % of the CPU says
    // too little (the machine is too busy to tell), and is measured again, up to three times;
    // the last one is judged whatever it is.
    let mut shares = Vec::new();
    for round in 0..3 {
        shares.clear();
        for wait in [
            WaitStrategy::Spin,
            WaitStrategy::Hybrid,
            WaitStrategy::Block,
        ] {
            session.set_wait(wait).unwrap();
            let (mut waited, mut cpu) = (0.0, 0.0);
            for k in 0..300 {
                // Goals jumping a quarter turn of the circle: each solve takes several
                // evaluations (on the circle itself one, and the hybrid wait's fixed spin would
                // be half of a wait).
                let jump = if k % 2 == 0 { 0 } else { 78 };
                session.send(&circle_goal(&session, jump)).unwrap();
                let (t0, c0) = (Instant::now(), thread_cpu_seconds());
                let answer = session.wait(TIMEOUT).unwrap();
                (waited, cpu) = (
                    waited + t0.elapsed().as_secs_f64(),
                    cpu + thread_cpu_seconds() - c0,
                );
                assert_valid(&session, &answer);
            }
            eprintln!(
                "round {round}, {wait:?}: waited {:.1} ms, on the CPU {:.1} ms ({:.0} %)",
                waited * 1e3,
                cpu * 1e3,
                100.0 * cpu / waited
            );
            shares.push(cpu / waited);
        }
        if shares[0] >= 0.3 {
            break;
        }
    }
    let spin = shares[0];
    assert!(spin > 0.0, "the spinning wait took no CPU time: {shares:?}");
    assert!(shares[2] < 0.5 * spin, "a blocking wait sleeps: {shares:?}");
    assert!(
        shares[1] < 0.5 * spin,
        "a hybrid wait sleeps after its spin: {shares:?}"
    );
}

#[test]
fn a_hybrid_client_on_its_workers_cpu_sleeps_at_once_instead_of_polling() {
    let _alone = alone();
    // The worker and this thread share one CPU. A client that polled there for its spin time
    // would hold the worker off the CPU it needs to answer until the scheduler preempted it;
    // one that sees (from the last answer) that it runs on the worker's CPU sleeps at once.
    let (daemon, ours, cpu) = daemon_on_our_last_cpu("shared_cpu");
    rangedik_daemon::cpu::pin_current_thread(&[cpu]).unwrap();
    let mut client = daemon.client();
    client.set_wait(
        rangedik_client::protocol::WaitStrategy::Hybrid,
        Duration::from_millis(20),
    );
    let mut session = open_ur5(&client);
    let first = circle_tick(&mut session, 0);
    assert_eq!(
        usize::from(first.worker_cpu),
        cpu + 1,
        "the worker's CPU, plus 1"
    );
    let (mut waited, mut busy) = (0.0, 0.0);
    for k in 1..200 {
        session.send(&circle_goal(&session, k)).unwrap();
        let (t0, c0) = (Instant::now(), thread_cpu_seconds());
        let answer = session.wait(TIMEOUT).unwrap();
        waited += t0.elapsed().as_secs_f64();
        busy += thread_cpu_seconds() - c0;
        assert_valid(&session, &answer);
        assert_eq!(usize::from(answer.worker_cpu), cpu + 1);
    }
    rangedik_daemon::cpu::pin_current_thread(&ours).unwrap();
    eprintln!(
        "on the worker's CPU: waited {:.1} ms, on the CPU {:.1} ms",
        waited * 1e3,
        busy * 1e3
    );
    assert!(
        busy < 0.3 * waited,
        "a hybrid client on its worker's CPU polled: {:.1} of {:.1} ms on the CPU",
        busy * 1e3,
        waited * 1e3
    );
    session.close().unwrap();
}

#[test]
fn the_daemon_serves_without_network_or_new_privileges_and_with_locked_memory() {
    let _shared = shared();
    // What the systemd unit's sandbox takes away that can be tried without systemd: the
    // network (a network namespace of its own, as PrivateNetwork=yes) and new privileges
    // (no_new_privs, as NoNewPrivileges=yes), with `lock_memory = true` (mlockall) where the
    // memory-lock limit allows it (root here). The filesystem and system-call settings need
    // systemd itself; CI checks the unit with `systemd-analyze verify`.
    let can_unshare = Command::new("unshare")
        .args(["--net", "true"])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if !can_unshare {
        eprintln!("skipped: `unshare --net` is not permitted here (it needs CAP_SYS_ADMIN)");
        return;
    }
    // SAFETY: geteuid has no preconditions.
    let root = unsafe { libc::geteuid() } == 0;
    let config = ConfigFile::new("sandbox", &ur5_config(&format!("lock_memory = {root}")));
    let prefix = unique_prefix();
    let _daemon = KillOnDrop(
        Command::new("unshare")
            .args(["--net", "--", "setpriv", "--no-new-privs"])
            .arg(env!("CARGO_BIN_EXE_rangedik"))
            .args(["serve", "--prefix", &prefix, "--config", config.arg()])
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .spawn()
            .expect("unshare and setpriv (util-linux) run the daemon"),
    );
    let client = connect_when_serving(&prefix);
    let mut session = open_ur5(&client);
    for k in 0..20 {
        let answer = circle_tick(&mut session, k);
        assert_valid(&session, &answer);
        assert_ne!(answer.status(), Some(Status::Rejected));
    }
    session.close().unwrap();
}

#[test]
fn opening_and_closing_sessions_does_not_stall_a_streaming_one() {
    let _alone = alone();
    // One worker. A steady client streams without pause and stamps every answer; another opens
    // and closes a session ten times. The control thread makes a new session's ports and drops a
    // closed one's, so the worker goes on answering: the steady client's longest wait during an
    // open is a small share of the open (what is left is the two cores shared by four busy
    // threads). When the worker made the ports in one go, it answered nothing for the whole
    // setup: the longest wait was most of the open.
    let daemon = Daemon::fresh(&["--wait", "spin"]);
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let streaming = std::sync::Arc::new(std::sync::Barrier::new(2));
    let steady = {
        let (stop, streaming) = (stop.clone(), streaming.clone());
        on_own_session(&daemon.prefix, move |mut session| {
            let mut answered = Vec::with_capacity(1 << 16);
            circle_tick(&mut session, 0);
            streaming.wait();
            let mut k = 1;
            while !stop.load(Ordering::Relaxed) {
                circle_tick(&mut session, k);
                answered.push(Instant::now());
                k += 1;
            }
            answered
        })
    };
    streaming.wait();
    let client = daemon.client();
    let mut opens = Vec::new();
    for _ in 0..10 {
        let start = Instant::now();
        let session = open_ur5(&client);
        opens.push((start, Instant::now()));
        session.close().unwrap();
        std::thread::sleep(Duration::from_millis(30));
    }
    stop.store(true, Ordering::Relaxed);
    let answered = steady.join().unwrap();
    // Per open: its length, and the steady client's longest wait for an answer within it.
    let mut ratios: Vec<f64> = opens
        .iter()
        .map(|&(start, end)| {
            let mut last = start;
            let mut longest = Duration::ZERO;
            for &t in answered.iter().filter(|&&t| t > start) {
                longest = longest.max(t.min(end) - last);
                if t >= end {
                    break;
                }
                last = t;
            }
            longest.as_secs_f64() / (end - start).as_secs_f64()
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    let median = ratios[ratios.len() / 2];
    let lengths: Vec<String> = opens
        .iter()
        .map(|(s, e)| format!("{:.1}", (*e - *s).as_secs_f64() * 1e3))
        .collect();
    eprintln!(
        "opens of {} ms; the streaming session's longest wait in each, as a share of it: {ratios:.2?}",
        lengths.join(", ")
    );
    assert!(
        median < 0.3,
        "the streaming session waited {median:.2} of a session's open (median of 10)"
    );
}
