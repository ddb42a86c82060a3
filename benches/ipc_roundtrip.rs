//! Client → daemon → client round trip over iceoryx2, at 1 kHz, next to a raw iceoryx2
//! request-response ping-pong of the same message sizes in the same run.
//!
//! For each wait strategy (spin, hybrid, block) the real daemon binary is started twice — solving
//! (UR5, full task set, a goal moving along a 5 cm circle) and in echo mode (answers without
//! solving) — and one SDK client streams at 1 kHz for the given time. Printed per run: round trip
//! p50 / p99 / p99.9 / max, and the same for round trip minus the time the daemon spent between
//! receiving the update and sending the answer (its own clock).
//!
//! Run: `cargo bench -p rangedik --bench ipc_roundtrip [-- SECONDS]` (default 10 s per run).

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use rangedik_client::protocol::{Answer, ChainGoal, GoalUpdate, PROTOCOL_VERSION};
use rangedik_client::Client;

fn percentiles(v: &mut [f64]) -> String {
    v.sort_by(f64::total_cmp);
    let p = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    format!(
        "p50 {:7.1}  p99 {:7.1}  p99.9 {:7.1}  max {:8.1} µs",
        p(0.5),
        p(0.99),
        p(0.999),
        v[v.len() - 1]
    )
}

/// Waits for the next 1 kHz tick: sleeps most of the gap (freeing the core, as a real control
/// loop would), then spins the last 100 µs.
fn pace(start: Instant, k: usize) {
    let next = start + Duration::from_micros(1000 * (k as u64 + 1));
    if let Some(gap) = next.checked_duration_since(Instant::now()) {
        if gap > Duration::from_micros(150) {
            std::thread::sleep(gap - Duration::from_micros(100));
        }
    }
    while Instant::now() < next {
        std::hint::spin_loop();
    }
}

struct Daemon(Child);

impl Drop for Daemon {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Pins the calling thread to `cpu` (Linux), as a real-time client would be.
fn pin_to_cpu(cpu: usize) {
    let mut mask = [0u64; 16];
    mask[cpu / 64] |= 1 << (cpu % 64);
    unsafe extern "C" {
        fn sched_setaffinity(pid: i32, size: usize, mask: *const u64) -> i32;
    }
    // SAFETY: `mask` is a valid cpu_set_t-sized buffer that outlives the call.
    let rc = unsafe { sched_setaffinity(0, std::mem::size_of_val(&mask), mask.as_ptr()) };
    assert_eq!(rc, 0, "cannot pin to CPU {cpu}");
}

fn daemon_run(wait: &str, echo: bool, seconds: f64, pinned: bool) {
    let prefix = format!("rdk_bench_{}_{wait}_{echo}_{pinned}", std::process::id());
    // Pinned: the session worker on CPU 1 (the daemon's `cpus`), this client on CPU 0.
    let config = std::env::temp_dir().join(format!("{prefix}.toml"));
    std::fs::write(&config, if pinned { "cpus = [1]\n" } else { "" }).unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rangedik"));
    cmd.args([
        "serve",
        "--config",
        config.to_str().unwrap(),
        "--prefix",
        &prefix,
        "--wait",
        wait,
    ])
    .env("RUST_LOG", "warn")
    .stdout(Stdio::null());
    if echo {
        cmd.arg("--echo");
    }
    let _daemon = Daemon(cmd.spawn().expect("daemon starts"));
    let start = Instant::now();
    let client = loop {
        if let Ok(c) = Client::connect(&prefix) {
            if c.list_robots().is_ok() {
                break c;
            }
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "daemon did not come up"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut session = client.open_session("ur5", None).expect("session");
    let ticks = (seconds * 1000.0) as usize;
    let (mut rt, mut ipc, mut misses) = (Vec::with_capacity(ticks), Vec::with_capacity(ticks), 0);
    let start = Instant::now();
    for k in 0..ticks {
        let theta = 2.0 * std::f64::consts::PI * k as f64 / 4000.0;
        let mut goal = session.goal();
        goal.chains[0] = ChainGoal::with_tolerances(
            [
                0.4869,
                0.10915 + 0.05 * (theta.cos() - 1.0),
                0.431859 + 0.05 * theta.sin(),
            ],
            [
                -std::f64::consts::FRAC_1_SQRT_2,
                std::f64::consts::FRAC_1_SQRT_2,
                0.0,
                0.0,
            ],
            [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY],
        );
        let sent = Instant::now();
        let answer = session
            .solve(&goal, Duration::from_millis(100))
            .expect("answer");
        let total = sent.elapsed().as_secs_f64() * 1e6;
        rt.push(total);
        ipc.push(total - answer.solve_time_ns as f64 * 1e-3);
        misses += usize::from(answer.deadline_missed == 1);
        pace(start, k);
    }
    let _ = std::fs::remove_file(&config);
    let mode = if echo { "echo " } else { "solve" };
    let wait = if pinned {
        format!("{wait} pinned")
    } else {
        wait.to_owned()
    };
    println!(
        "{wait:13} {mode} round trip          {}  ({misses} deadline misses)",
        percentiles(&mut rt)
    );
    println!(
        "{wait:13} {mode} round trip − daemon {}",
        percentiles(&mut ipc)
    );
}

fn raw_ping_pong(seconds: f64) {
    let name = format!("rdk_bench_raw_{}", std::process::id());
    let server_name = name.clone();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stop2 = stop.clone();
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let server = std::thread::spawn(move || {
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .unwrap();
        let service = node
            .service_builder(&server_name.as_str().try_into().unwrap())
            .request_response::<GoalUpdate, Answer>()
            .open_or_create()
            .unwrap();
        let server = service.server_builder().create().unwrap();
        ready_tx.send(()).unwrap();
        let answer = Answer {
            protocol_version: PROTOCOL_VERSION,
            status: 0,
            session: 0,
            sequence: 0,
            q: [0.0; 16],
            dof: 6,
            iterations: 0,
            solve_time_ns: 0,
            loss: 0.0,
            pose_errors: [[0.0; 6]; 4],
            goals_held: [0; 4],
            error: 0,
            error_detail: 0,
            deadline_missed: 0,
            reserved: [0; 3],
        };
        while !stop2.load(std::sync::atomic::Ordering::Relaxed) {
            if let Some(active) = server.receive().unwrap() {
                let mut a = answer;
                a.sequence = active.payload().sequence;
                active.send_copy(a).unwrap();
            } else {
                std::hint::spin_loop();
            }
        }
    });
    ready_rx.recv().unwrap();
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let service = node
        .service_builder(&name.as_str().try_into().unwrap())
        .request_response::<GoalUpdate, Answer>()
        .open()
        .unwrap();
    let client = service.client_builder().create().unwrap();
    let ticks = (seconds * 1000.0) as usize;
    let mut rt = Vec::with_capacity(ticks);
    let start = Instant::now();
    let mut update = GoalUpdate::new(0, 6);
    for k in 0..ticks {
        update.sequence = k as u64;
        let sent = Instant::now();
        let pending = client.send_copy(update).unwrap();
        loop {
            if pending.receive().unwrap().is_some() {
                break;
            }
            std::hint::spin_loop();
        }
        rt.push(sent.elapsed().as_secs_f64() * 1e6);
        pace(start, k);
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    server.join().unwrap();
    println!(
        "raw iceoryx2 ping-pong ({} B → {} B), busy-poll    {}",
        std::mem::size_of::<GoalUpdate>(),
        std::mem::size_of::<Answer>(),
        percentiles(&mut rt)
    );
}

fn main() {
    let seconds: f64 = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .map(|s| s.parse().expect("seconds"))
        .unwrap_or(10.0);
    raw_ping_pong(seconds);
    for wait in ["spin", "hybrid", "block"] {
        for echo in [true, false] {
            daemon_run(wait, echo, seconds, false);
        }
    }
    raw_ping_pong(seconds);
    // The deployment setup: session worker and client pinned to cores of their own.
    if std::thread::available_parallelism().map_or(1, |n| n.get()) >= 2 {
        pin_to_cpu(0);
        for wait in ["spin", "hybrid"] {
            for echo in [true, false] {
                daemon_run(wait, echo, seconds, true);
            }
        }
    }
}
