//! Client → daemon → client round trip over iceoryx2, at 1 kHz, next to a raw iceoryx2
//! request-response ping-pong of the same message sizes in the same run (its server a process of
//! its own, like the daemon).
//!
//! For each wait strategy (spin, hybrid, block) the real daemon binary is started twice — solving
//! (UR5, full task set, a goal moving along a 5 cm circle) and in echo mode (answers without
//! solving) — and one SDK client streams at 1 kHz for the given time. Printed per run: round trip
//! p50 / p99 / p99.9 / max, and the same for round trip minus the time the daemon spent between
//! receiving the update and sending the answer (its own clock). Every configuration runs once
//! unpinned and once pinned (client on CPU 0, worker or ping-pong server on CPU 1); with
//! `--rounds N` the whole set repeats N times, interleaved, and a summary gives the median and
//! range over rounds and how often the target held.
//!
//! Run: `cargo bench -p rangedik --bench ipc_roundtrip [-- SECONDS] [--rounds N] [--only TEXT]`
//! (default 10 s per run, 1 round; `--only` keeps the runs whose label contains TEXT).

#[path = "../client-sdk/examples/common/mod.rs"]
mod circle;

use rangedik_core::stats::quantiles;

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use clap::ValueEnum;
use iceoryx2::prelude::*;
use rangedik_client::protocol::{Answer, GoalUpdate, WaitStrategy, PROTOCOL_VERSION};
use rangedik_client::Client;

/// Percentiles of one run (µs).
#[derive(Clone, Copy)]
struct Stats {
    p50: f64,
    p99: f64,
    p999: f64,
    max: f64,
}

impl Stats {
    fn of(v: &mut [f64]) -> Self {
        let [p50, p99, p999, max] = quantiles(v, [0.5, 0.99, 0.999, 1.0]);
        Self {
            p50,
            p99,
            p999,
            max,
        }
    }
}

impl std::fmt::Display for Stats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "p50 {:7.1}  p99 {:7.1}  p99.9 {:7.1}  max {:8.1} µs",
            self.p50, self.p99, self.p999, self.max
        )
    }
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

/// A child process (the daemon, or the raw ping-pong server), stopped on drop: SIGTERM (the
/// daemon removes its services), SIGKILL if it has not exited within 5 s.
struct Daemon(Child);

impl Drop for Daemon {
    fn drop(&mut self) {
        // SAFETY: signals our own child, which has not been reaped yet (`try_wait` below).
        if let Ok(None) = self.0.try_wait() {
            unsafe { libc::kill(self.0.id() as i32, libc::SIGTERM) };
        }
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(5) {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Restricts the calling thread to `cpus` (Linux), as a real-time client would be pinned.
fn set_affinity(cpus: &[usize]) {
    rangedik_daemon::cpu::pin_current_thread(cpus)
        .unwrap_or_else(|e| panic!("cannot pin to CPUs {cpus:?}: {e}"));
}

/// One daemon run: the client's round trip, and the round trip minus the daemon's own time.
fn daemon_run(run: &Run, seconds: f64) -> (Vec<f64>, Vec<f64>, usize) {
    let Run {
        wait, echo, pinned, ..
    } = *run;
    static RUN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RUN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let prefix = format!("rdk_bench_{}_{n}", std::process::id());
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
        wait.to_possible_value()
            .expect("a named wait strategy")
            .get_name(),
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
    // The client waits as the daemon does (a spinning pair is the lowest-latency setup).
    session.set_wait(wait).expect("the session's wait strategy");
    let ticks = (seconds * 1000.0) as usize;
    let (mut rt, mut ipc, mut misses) = (Vec::with_capacity(ticks), Vec::with_capacity(ticks), 0);
    let start = Instant::now();
    for k in 0..ticks {
        let theta = 2.0 * std::f64::consts::PI * k as f64 / 4000.0;
        let goal = circle::ur5_circle_goal(&session, theta);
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
    (rt, ipc, misses)
}

/// The raw ping-pong's server: a process of its own (this binary, `--raw-server NAME [CPU]`),
/// like the daemon, busy-polling until its stdin closes.
fn raw_server(name: &str, cpu: Option<usize>) {
    if let Some(cpu) = cpu {
        set_affinity(&[cpu]);
    }
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stop_on_eof = stop.clone();
    std::thread::spawn(move || {
        let _ = std::io::Read::read_to_end(&mut std::io::stdin(), &mut Vec::new());
        stop_on_eof.store(true, std::sync::atomic::Ordering::Relaxed);
    });
    let node = NodeBuilder::new()
        .config(rangedik_client::load_ipc_config())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let service = node
        .service_builder(&name.try_into().unwrap())
        .request_response::<GoalUpdate, Answer>()
        .open_or_create()
        .unwrap();
    let server = service.server_builder().create().unwrap();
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
        reserved: 0,
        worker_cpu: 0,
        look_at_angle: f64::NAN,
        limited: 0,
        flags: 0,
        world_distance: f64::NAN,
        self_distance: f64::NAN,
    };
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        if let Some(active) = server.receive().unwrap() {
            // Read the whole request, as a server that uses it must (its cache lines cross
            // cores), and answer with a full copy.
            let request = std::hint::black_box(*active.payload());
            let mut a = answer;
            a.sequence = request.sequence;
            active.send_copy(a).unwrap();
        } else {
            std::hint::spin_loop();
        }
    }
}

/// A raw iceoryx2 request-response ping-pong of the same sizes against [`raw_server`] (on
/// `server_cpu` if given).
fn raw_ping_pong(seconds: f64, server_cpu: Option<usize>) -> Vec<f64> {
    static RUN: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = RUN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = format!("rdk_bench_raw_{}_{n}", std::process::id());
    let mut cmd = Command::new(std::env::current_exe().unwrap());
    cmd.args(["--raw-server", &name]).stdin(Stdio::piped());
    if let Some(cpu) = server_cpu {
        cmd.arg(cpu.to_string());
    }
    let mut server = Daemon(cmd.spawn().expect("raw server starts"));
    let node = NodeBuilder::new()
        .config(rangedik_client::load_ipc_config())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let start = Instant::now();
    let service = loop {
        let opened = node
            .service_builder(&name.as_str().try_into().unwrap())
            .request_response::<GoalUpdate, Answer>()
            .open();
        match opened {
            Ok(s) if s.dynamic_config().number_of_servers() > 0 => break s,
            _ => {
                assert!(
                    start.elapsed() < Duration::from_secs(20),
                    "raw server did not come up"
                );
                std::thread::sleep(Duration::from_millis(10));
            }
        }
    };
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
            if let Some(response) = pending.receive().unwrap() {
                std::hint::black_box(*response.payload());
                break;
            }
            assert!(
                sent.elapsed() < Duration::from_secs(1),
                "the raw server stopped answering"
            );
            std::hint::spin_loop();
        }
        rt.push(sent.elapsed().as_secs_f64() * 1e6);
        pace(start, k);
    }
    drop(client);
    drop(service);
    drop(server.0.stdin.take()); // EOF: the server stops and removes its ports
    let _ = server.0.wait();
    rt
}

/// One configuration of the benchmark.
struct Run {
    label: &'static str,
    wait: WaitStrategy,
    echo: bool,
    /// Client on CPU 0, server (session worker or ping-pong thread) on CPU 1.
    pinned: bool,
}

impl Run {
    /// Whether the round-trip target applies (and a raw ping-pong runs right before it).
    fn has_target(&self) -> bool {
        self.wait != WaitStrategy::Block
    }
}

const RUNS: [Run; 12] = {
    const fn run(label: &'static str, wait: WaitStrategy, echo: bool, pinned: bool) -> Run {
        Run {
            label,
            wait,
            echo,
            pinned,
        }
    }
    [
        run("spin, echo", WaitStrategy::Spin, true, false),
        run("spin, solving", WaitStrategy::Spin, false, false),
        run("hybrid, echo", WaitStrategy::Hybrid, true, false),
        run("hybrid, solving", WaitStrategy::Hybrid, false, false),
        run("block, echo", WaitStrategy::Block, true, false),
        run("block, solving", WaitStrategy::Block, false, false),
        run("spin pinned, echo", WaitStrategy::Spin, true, true),
        run("spin pinned, solving", WaitStrategy::Spin, false, true),
        run("hybrid pinned, echo", WaitStrategy::Hybrid, true, true),
        run("hybrid pinned, solving", WaitStrategy::Hybrid, false, true),
        run("block pinned, echo", WaitStrategy::Block, true, true),
        run("block pinned, solving", WaitStrategy::Block, false, true),
    ]
};

/// What one configuration measured: per round, and all rounds' samples pooled.
#[derive(Default)]
struct Outcome {
    /// Round trip − the daemon's receive-to-send time, per round.
    ipc: Vec<Stats>,
    /// The raw ping-pong run just before each, with the same pinning.
    raw: Vec<Stats>,
    pooled_ipc: Vec<f64>,
    pooled_raw: Vec<f64>,
}

fn median(mut v: Vec<f64>) -> f64 {
    quantiles(&mut v, [0.5])[0]
}

/// The target: round trip − daemon p99 ≤ 5 µs, and ≤ 1.5× the raw ping-pong's p99.
const TARGET_P99_US: f64 = 5.0;
const TARGET_RATIO: f64 = 1.5;

fn main() {
    // `[SECONDS] [--rounds N] [--only TEXT]` (runs whose label contains TEXT); cargo bench
    // also passes `--bench`.
    let (mut seconds, mut rounds, mut only) = (10.0f64, 1usize, None::<String>);
    let mut args = std::env::args().skip(1);
    if std::env::args().nth(1).as_deref() == Some("--raw-server") {
        let name = std::env::args().nth(2).expect("--raw-server NAME [CPU]");
        let cpu = std::env::args().nth(3).map(|c| c.parse().expect("CPU"));
        return raw_server(&name, cpu);
    }
    while let Some(arg) = args.next() {
        if arg == "--rounds" {
            rounds = args
                .next()
                .and_then(|n| n.parse().ok())
                .expect("--rounds N");
        } else if arg == "--only" {
            only = Some(args.next().expect("--only TEXT"));
        } else if !arg.starts_with('-') {
            seconds = arg.parse().expect("SECONDS");
        }
    }
    let all_cpus: Vec<usize> =
        (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect();
    let can_pin = all_cpus.len() >= 2;
    println!(
        "{} B → {} B at 1 kHz, {seconds} s per run, {rounds} round(s); \
         \"− daemon\" = round trip − the daemon's receive-to-send time; each spin/hybrid run \
         follows a raw ping-pong run with the same pinning",
        std::mem::size_of::<GoalUpdate>(),
        std::mem::size_of::<Answer>()
    );
    let mut results: Vec<Outcome> = RUNS.iter().map(|_| Outcome::default()).collect();
    for round in 0..rounds {
        for (run, out) in RUNS.iter().zip(&mut results) {
            if (run.pinned && !can_pin) || only.as_ref().is_some_and(|t| !run.label.contains(t)) {
                continue;
            }
            set_affinity(if run.pinned { &[0] } else { &all_cpus });
            if run.has_target() {
                let mut raw = raw_ping_pong(seconds, run.pinned.then_some(1));
                let s = Stats::of(&mut raw);
                let label = if run.pinned {
                    "raw ping-pong, pinned"
                } else {
                    "raw ping-pong"
                };
                println!("[{round}] {label:24} round trip          {s}");
                out.raw.push(s);
                out.pooled_raw.extend(raw);
            }
            let (mut rt, mut ipc, misses) = daemon_run(run, seconds);
            let s = Stats::of(&mut ipc);
            println!(
                "[{round}] {:24} round trip          {}  ({misses} deadline misses)",
                run.label,
                Stats::of(&mut rt)
            );
            println!("[{round}] {:24} round trip − daemon {s}", run.label);
            out.ipc.push(s);
            out.pooled_ipc.extend(ipc);
        }
    }
    set_affinity(&all_cpus);
    println!(
        "\nround trip − daemon, µs: all rounds' samples pooled; p99 per round: median [min–max]; \
         raw: the paired runs, pooled"
    );
    println!(
        "{:24} {:>6} {:>6} {:>8} {:>18} {:>8} {:>8}  p99 ≤ {TARGET_P99_US} µs  p99 ≤ {TARGET_RATIO}× raw",
        "", "p50", "p99", "p99.9", "p99 per round", "raw p50", "raw p99"
    );
    for (run, out) in RUNS.iter().zip(&mut results) {
        if out.ipc.is_empty() {
            continue;
        }
        let pooled = Stats::of(&mut out.pooled_ipc);
        let p99: Vec<f64> = out.ipc.iter().map(|s| s.p99).collect();
        let (lo, hi) = p99.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
        let mut line = format!(
            "{:24} {:6.1} {:6.1} {:8.1} {:6.1} [{lo:4.1}–{hi:4.1}]",
            run.label,
            pooled.p50,
            pooled.p99,
            pooled.p999,
            median(p99.clone()),
        );
        if run.has_target() {
            let raw = Stats::of(&mut out.pooled_raw);
            let absolute = p99.iter().filter(|&&x| x <= TARGET_P99_US).count();
            let relative = p99
                .iter()
                .zip(&out.raw)
                .filter(|(x, raw)| **x <= TARGET_RATIO * raw.p99)
                .count();
            let n = p99.len();
            line += &format!(
                " {:8.1} {:8.1}  {absolute:>5} of {n:<5} {relative:>6} of {n}",
                raw.p50, raw.p99
            );
        }
        println!("{line}");
    }
}
