//! A session worker's steady-state tick — receive a goal update, solve, answer, and the periodic
//! telemetry — allocates nothing of ours. With the default Newton solver the solve allocates
//! nothing at all (an n-float allocation, the size of PANOC's Lipschitz workspace, is counted and
//! must not occur); iceoryx2 0.10 makes two per request, allowed by size: a 24-byte `Arc` in
//! `Server::receive` (`create_active_request`) and a 104-byte `Arc` of a mutex-protected state in
//! `ActiveRequest::loan_uninit` (`ChunkMutSharedState::new`, behind `send_copy`; the worker's
//! ports are `ipc_threadsafe`, made on the control thread). The Sawyer (n = 7, 56 bytes) keeps the
//! three sizes apart. Anything else fails the test.
//!
//! The worker runs in-process (the same `daemon::pool::serve` the daemon's pool threads run) on
//! a thread whose allocations a counting global allocator records while the test switches
//! counting on, after a warm-up; a client port streams to it over iceoryx2, busy-polling (spin
//! mode) and signalling each update on the worker's wake-up event (block mode: the worker waits
//! on the event every tick). The worker notifies the session's answer event after each answer.
//! Both once more with the session recorded (`daemon::recording`): the worker's side of the
//! recording (a tick into the lock-free queue, by value) allocates nothing either, and the file
//! replays bit for bit.

mod common;

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

use common::alloc::Recording;
use rangedik_client::protocol::{ChainGoal, WaitStrategy};
use rangedik_core::robot::Robot;
use rangedik_daemon::pool::{self, Assignment, WorkerSpec};
use rangedik_daemon::session::{self, SessionSpec};
use rangedik_daemon::{recording, replay};

static ON: AtomicBool = AtomicBool::new(false);
static COUNT: AtomicUsize = AtomicUsize::new(0);
static WRONG_SIZE: AtomicUsize = AtomicUsize::new(0);
static IPC_ARCS: AtomicUsize = AtomicUsize::new(0);
static IPC_RCS: AtomicUsize = AtomicUsize::new(0);
/// iceoryx2 0.10's per-request `Arc` in `Server::create_active_request`.
const ICEORYX2_ACTIVE_REQUEST_ARC: usize = 24;
/// iceoryx2 0.10's per-response shared state in `ChunkMutSharedState::new`: for the worker's
/// `ipc_threadsafe` ports, an `Arc` of a mutex-protected state (an `Rc` of 48 bytes for `ipc`).
const ICEORYX2_RESPONSE_RC: usize = 104;
static EXPECTED: AtomicUsize = AtomicUsize::new(0);
static LAST_WRONG: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static WORKER: Cell<bool> = const { Cell::new(false) };
}

fn record(size: usize) {
    if ON.load(Ordering::Relaxed) && WORKER.try_with(Cell::get).unwrap_or(false) {
        if size == EXPECTED.load(Ordering::Relaxed) {
            COUNT.fetch_add(1, Ordering::Relaxed);
        } else if size == ICEORYX2_ACTIVE_REQUEST_ARC {
            IPC_ARCS.fetch_add(1, Ordering::Relaxed);
        } else if size == ICEORYX2_RESPONSE_RC {
            IPC_RCS.fetch_add(1, Ordering::Relaxed);
        } else {
            WRONG_SIZE.fetch_add(1, Ordering::Relaxed);
            LAST_WRONG.store(size, Ordering::Relaxed);
        }
    }
}

#[global_allocator]
static GLOBAL: Recording = Recording(record);

#[test]
fn a_session_tick_allocates_nothing_of_ours() {
    // Busy-polling, and blocking on the session's event between updates (hybrid mode is the two
    // alternating).
    for record in [false, true] {
        for wait in [WaitStrategy::Spin, WaitStrategy::Block] {
            for counter in [&COUNT, &WRONG_SIZE, &IPC_ARCS, &IPC_RCS, &LAST_WRONG] {
                counter.store(0, Ordering::Relaxed);
            }
            session_ticks_allocate_nothing_of_ours(wait, record);
        }
    }
}

fn session_ticks_allocate_nothing_of_ours(wait: WaitStrategy, record: bool) {
    let robot = Robot::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/sawyer.toml"),
    )
    .unwrap();
    let n = robot.model.dof();
    // The start pose of the hand, as the goal stream's centre.
    let mut kin = rangedik_core::kinematics::KinematicState::new(&robot.model);
    kin.update(&robot.model, &robot.q0);
    let pose = *kin.pose(robot.model.chains[0].ee_link);
    let p0 = [pose.translation.x, pose.translation.y, pose.translation.z];
    let r = pose.rotation.as_ref();
    let q0 = [r.i, r.j, r.k, r.w];
    EXPECTED.store(n * 8, Ordering::Relaxed);
    let prefix = format!("rdk_alloc_{}_{wait:?}_{record}", std::process::id());
    let dir = std::env::temp_dir().join(format!("{prefix}_recordings"));
    let recorder = record.then(|| recording::Recorder::start(&dir).unwrap());
    let session_recording = recorder.as_ref().map(|r| {
        r.session(recording::Opening::new(
            1,
            &robot,
            &robot.q0,
            false,
            100_000.0,
            &Default::default(),
        ))
    });
    let service = format!("{prefix}/session/1");
    let spec = SessionSpec {
        id: 1,
        service: service.clone(),
        telemetry_service: format!("{service}/telemetry"),
        answer_service: format!("{service}/answer"),
        q0: robot.q0.clone(),
        robot,
        budget_us: 100_000.0,
        echo: false,
        world: Default::default(),
    };
    let worker_spec = WorkerSpec {
        index: 0,
        wake_service: format!("{prefix}/worker/0/wake"),
        wait,
        spin_us: 0.0,
        max_sessions: 4,
    };
    let wake_service = worker_spec.wake_service.clone();
    let shutdown = Arc::new(AtomicBool::new(false));
    let (commands_tx, commands_rx) = mpsc::channel();
    let (assign, assignments) = mpsc::channel();
    let (worker_ready, worker_started) = mpsc::sync_channel(1);
    let stop = shutdown.clone();
    let worker = std::thread::spawn(move || {
        WORKER.with(|w| w.set(true));
        let load = AtomicUsize::new(1);
        let (retire, _retired) = mpsc::channel();
        pool::serve(
            &worker_spec,
            &stop,
            &assignments,
            &load,
            &retire,
            worker_ready,
        );
    });
    worker_started
        .recv_timeout(Duration::from_secs(10))
        .unwrap()
        .unwrap();
    // The session's ports, made as the control thread makes them.
    let ports = iceoryx2::prelude::NodeBuilder::new()
        .config(rangedik_client::load_ipc_config())
        .signal_handling_mode(iceoryx2::prelude::SignalHandlingMode::Disabled)
        .create::<iceoryx2::service::ipc_threadsafe::Service>()
        .unwrap();
    assign
        .send(Assignment {
            parts: pool::SessionParts::make(&ports, &spec).unwrap(),
            commands: commands_rx,
            finished: Arc::new(AtomicBool::new(false)),
            quiet: Arc::default(),
            recording: session_recording,
        })
        .unwrap();

    // The SDK's session port, opened on the worker's service directly (no control thread here).
    let node = iceoryx2::prelude::NodeBuilder::new()
        .config(rangedik_client::load_ipc_config())
        .signal_handling_mode(iceoryx2::prelude::SignalHandlingMode::Disabled)
        .create::<iceoryx2::prelude::ipc::Service>()
        .unwrap();
    let name: iceoryx2::prelude::ServiceName = service.as_str().try_into().unwrap();
    let port = node
        .service_builder(&name)
        .request_response::<rangedik_client::protocol::GoalUpdate, rangedik_client::protocol::Answer>()
        .open()
        .unwrap()
        .client_builder()
        .create()
        .unwrap();
    // As the SDK does in hybrid and block mode: signal each update on the worker's event.
    let wake_name: iceoryx2::prelude::ServiceName = wake_service.as_str().try_into().unwrap();
    let wake = (wait != WaitStrategy::Spin).then(|| {
        node.service_builder(&wake_name)
            .event()
            .open()
            .unwrap()
            .notifier_builder()
            .create()
            .unwrap()
    });
    let mut solves = 0u64;
    let mut tick = |k: usize| {
        let theta = 0.01 * k as f64;
        let mut goal = rangedik_client::protocol::GoalUpdate::new(1, n as u32);
        goal.sequence = k as u64;
        goal.timestamp_ns = 1 + k as u64 * 2_000_000;
        goal.chains[0] = ChainGoal::with_tolerances(
            [
                p0[0],
                p0[1] + 0.05 * (theta.cos() - 1.0),
                p0[2] + 0.05 * theta.sin(),
            ],
            q0,
            [0.0, 0.02, 0.0, 0.2, 0.2, f64::INFINITY],
        );
        let pending = port.send_copy(goal).unwrap();
        if let Some(wake) = &wake {
            wake.notify().unwrap();
        }
        let start = std::time::Instant::now();
        loop {
            if let Some(answer) = pending.receive().unwrap() {
                assert_eq!(answer.sequence, k as u64);
                solves += 1;
                break;
            }
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "no answer to {k}"
            );
            std::hint::spin_loop();
        }
    };
    for k in 0..50 {
        tick(k);
    }
    ON.store(true, Ordering::Relaxed);
    // Long enough to include several telemetry publications (every 100 ms).
    let start = std::time::Instant::now();
    let mut k = 50;
    while start.elapsed() < Duration::from_millis(400) || k < 250 {
        tick(k);
        k += 1;
    }
    ON.store(false, Ordering::Relaxed);
    let measured = start.elapsed();
    let (count, wrong) = (
        COUNT.load(Ordering::Relaxed),
        WRONG_SIZE.load(Ordering::Relaxed),
    );
    let ticks = k - 50;
    assert_eq!(
        wrong,
        0,
        "{wait:?}: the worker made {wrong} allocations that are not iceoryx2's (last: {} bytes)",
        LAST_WRONG.load(Ordering::Relaxed)
    );
    let (arcs, rcs) = (
        IPC_ARCS.load(Ordering::Relaxed),
        IPC_RCS.load(Ordering::Relaxed),
    );
    // The telemetry publisher's `send_copy` takes the same iceoryx2 path every 100 ms.
    let publications = (measured.as_millis() / 100 + 1) as usize;
    assert!(
        rcs <= ticks + 2 * publications,
        "{rcs} 104-byte allocations in {ticks} ticks and {publications} telemetry samples: more than iceoryx2's one per send"
    );
    assert!(
        arcs <= ticks,
        "{arcs} 24-byte allocations in {ticks} ticks: more than iceoryx2's one per request"
    );
    assert!(
        arcs >= ticks,
        "fewer iceoryx2 request allocations ({arcs}) than ticks ({ticks}): is the counter on?"
    );
    assert_eq!(
        count, 0,
        "{count} {n}-float allocations in {ticks} ticks: the Newton solve allocated"
    );
    let _ = commands_tx.send(session::Command::Close);
    shutdown.store(true, Ordering::Relaxed);
    worker.join().unwrap();
    if let Some(recorder) = recorder {
        recorder.stop();
        let files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        assert_eq!(files.len(), 1, "{files:?}");
        let file = files[0].display().to_string();
        let recorded = replay::Recording::read(&files[0]).unwrap();
        assert_eq!(recorded.closed.as_ref().map(|c| c.dropped), Some(0));
        let report = replay::replay(&recorded, &file).unwrap();
        assert_eq!(report.ticks, k, "{wait:?}: every tick recorded");
        assert_eq!(report.matched, k, "{wait:?}: {report:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
