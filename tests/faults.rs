//! Faults, with the real daemon binary and real client processes: streaming clients SIGKILLed
//! at random moments, the daemon SIGKILLed and restarted, a client that takes every session
//! slot and dies, a dead client that iceoryx2's cleanup cannot remove, a client that dies
//! between opening a session and connecting to it. One test runs them in
//! turn, so that the daemon's threads, file descriptors and the files in /dev/shm can be
//! compared with a baseline (cargo runs test binaries one at a time; no other test of this
//! binary runs beside it). Every wait has a watchdog. Times are printed. The bounds asserted are
//! the (resources back within 5 s of the last kill; the daemon's death noticed within
//! 100 ms and a first answer within 1 s of its restart, in 19 of 20 rounds), with the steady
//! session's budget scaled to the debug build it runs against.

#[path = "common/daemon.rs"]
mod daemon_process;

use std::process::Command;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use daemon_process::{
    capacity_refusal, child, child_client, circle_goal, circle_tick, marked_child, on_own_session,
    open_ur5, open_when_room, print_mark, print_mark_and_wait_to_be_killed, printed_mark,
    unique_prefix, Daemon, TIMEOUT,
};
use rangedik_client::protocol::{Change, Status};
use rangedik_client::Error;

/// The steady session's budget (µs).
const DEBUG_BUDGET_US: f64 = 20_000.0;

/// A small deterministic generator for the random moments.
struct XorShift(u64);

impl XorShift {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n
    }
}

/// What the daemon holds: threads, open file descriptors, and iceoryx2's files in /dev/shm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Resources {
    threads: usize,
    fds: usize,
    shm: usize,
}

fn resources(pid: u32) -> Resources {
    let count = |dir: String| std::fs::read_dir(dir).map_or(0, Iterator::count);
    Resources {
        threads: count(format!("/proc/{pid}/task")),
        fds: count(format!("/proc/{pid}/fd")),
        shm: count("/dev/shm".into()),
    }
}

/// The names behind [`Resources`], and iceoryx2's node and service files, to say what a failed
/// comparison left behind.
struct Names(std::collections::BTreeSet<String>);

impl Names {
    fn of(pid: u32) -> Self {
        let mut names = std::collections::BTreeSet::new();
        let mut add = |dir: &str, label: &dyn Fn(&std::fs::DirEntry) -> String| {
            for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
                names.insert(format!("{dir}/{}", label(&entry)));
            }
        };
        let file_name = |e: &std::fs::DirEntry| e.file_name().to_string_lossy().into_owned();
        add("/dev/shm", &file_name);
        add(&iceoryx2_dir(|global| global.node_dir()), &file_name);
        add(&iceoryx2_dir(|global| global.service_dir()), &file_name);
        add(&format!("/proc/{pid}/fd"), &|e| {
            std::fs::read_link(e.path()).map_or_else(|_| "?".into(), |t| t.display().to_string())
        });
        Self(names)
    }

    /// The names here and not in `before`, and those gone.
    fn since(&self, before: &Self) -> String {
        let came: Vec<_> = self.0.difference(&before.0).collect();
        let went: Vec<_> = before.0.difference(&self.0).collect();
        format!("{came:#?}; gone: {went:#?}")
    }
}

/// A steady client streaming on its own thread until `stop`; counts its answers and those the
/// daemon flagged over budget (`late`), and fails on any error or rejection.
fn steady(
    prefix: String,
    stop: Arc<AtomicBool>,
    answers: Arc<AtomicU64>,
    late: Arc<AtomicU64>,
    slowest_ns: Arc<AtomicU64>,
) -> std::thread::JoinHandle<()> {
    on_own_session(&prefix, move |mut session| {
        // A debug build's solve takes ~20× a release one's: 20 ms here stands for the default
        // 1 ms of a release daemon.
        session
            .configure(vec![Change::BudgetMicros(DEBUG_BUDGET_US)])
            .unwrap();
        let mut k = 0;
        while !stop.load(Ordering::Relaxed) {
            let sent = Instant::now();
            let answer = circle_tick(&mut session, k);
            let round_trip = sent.elapsed().as_nanos() as u64;
            assert_ne!(answer.status(), Some(Status::Rejected));
            answers.fetch_add(1, Ordering::Relaxed);
            late.fetch_add(u64::from(answer.deadline_missed), Ordering::Relaxed);
            slowest_ns.fetch_max(round_trip, Ordering::Relaxed);
            k += 1;
            std::thread::sleep(Duration::from_millis(1));
        }
        session.close().unwrap();
    })
}

#[test]
fn faults_in_turn() {
    killed_clients_leave_nothing_behind();
    a_killed_daemon_is_noticed_and_a_restarted_one_serves_again();
    a_client_hoarding_every_session_is_refused_and_reclaimed_when_it_dies();
    a_session_whose_dead_client_cannot_be_cleaned_up_is_reclaimed();
    a_session_whose_opener_dies_before_it_connects_is_reclaimed();
}

fn killed_clients_leave_nothing_behind() {
    let daemon = Daemon::fresh(&[]);
    let pid = daemon.child.id();
    let stop = Arc::new(AtomicBool::new(false));
    let [answers, late, slowest_ns] = [(); 3].map(|()| Arc::new(AtomicU64::new(0)));
    let streamer = steady(
        daemon.prefix.clone(),
        stop.clone(),
        answers.clone(),
        late.clone(),
        slowest_ns.clone(),
    );
    // The baseline: the daemon serving the steady session, after a first victim came and went
    // (its first connection makes iceoryx2 create the files every client process shares).
    drop(marked_child(
        "streaming_child",
        &daemon.prefix,
        "a victim never streamed",
    ));
    // Settled: unchanged for 6 s, longer than the first victim's session takes to close (1 s
    // without a request, then 2 s without a live client, 4 s if none ever came; looked at
    // every 250 ms).
    let settle = Instant::now();
    let (mut baseline, mut since) = (resources(pid), Instant::now());
    while since.elapsed() < Duration::from_secs(6) {
        assert!(
            settle.elapsed() < Duration::from_secs(30),
            "never settled: {baseline:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
        let now = resources(pid);
        if now != baseline {
            (baseline, since) = (now, Instant::now());
        }
    }
    let names_before = Names::of(pid);
    // 100 victims, four at a time, each SIGKILLed 0–150 ms after it started streaming or
    // 0–100 ms after its start (before it connected, while it opens its session, mid-stream).
    let mut random = XorShift(0x9e37_79b9_7f4a_7c15);
    let mut killed = 0;
    while killed < 100 {
        let mut batch: Vec<_> = (0..4)
            .map(|_| child("streaming_child", &daemon.prefix))
            .collect();
        for victim in &mut batch {
            if random.below(2) == 0 {
                let _ = printed_mark(victim, Duration::from_secs(20));
                std::thread::sleep(Duration::from_millis(random.below(150)));
            } else {
                std::thread::sleep(Duration::from_millis(random.below(100)));
            }
            victim.kill();
            killed += 1;
        }
    }
    let last_kill = Instant::now();
    let before = answers.load(Ordering::Relaxed);
    let back = loop {
        let now = resources(pid);
        if now == baseline {
            break last_kill.elapsed();
        }
        assert!(
            last_kill.elapsed() < Duration::from_secs(20),
            "the daemon holds {now:?} 20 s after the last kill, against {baseline:?} before; \
             what came: {}",
            Names::of(pid).since(&names_before)
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    let (answered, over_budget) = (
        answers.load(Ordering::Relaxed),
        late.load(Ordering::Relaxed),
    );
    let slowest_ms = slowest_ns.load(Ordering::Relaxed) as f64 * 1e-6;
    eprintln!(
        "100 clients SIGKILLed: the daemon was back at its baseline {baseline:?} {:.2} s after the last kill; \
         the steady session had {over_budget} of {answered} answers over its budget, its slowest round trip {slowest_ms:.1} ms",
        back.as_secs_f64()
    );
    assert!(
        back < Duration::from_secs(5),
        "resources back only after {back:?}"
    );
    // The daemon's own time for each answer (receive to send) within the budget: all but at
    // most 1 in 1,000, a worker that the victims' start-ups (four processes at a time on two
    // cores, the daemon at normal priority) kept off its core for a time slice mid-solve. The
    // round trip also waits for the worker's other calls (a victim's session being set up, one
    // iceoryx2 call at a time) and is printed, not bounded.
    assert!(
        over_budget * 1000 <= answered,
        "the steady session went over its budget {over_budget} times in {answered}"
    );
    std::thread::sleep(Duration::from_millis(200));
    assert!(
        answers.load(Ordering::Relaxed) > before,
        "the steady client stalled"
    );
    stop.store(true, Ordering::Relaxed);
    streamer.join().expect("the steady client saw no error");
}

fn a_killed_daemon_is_noticed_and_a_restarted_one_serves_again() {
    let prefix = unique_prefix();
    let mut random = XorShift(0x2545_f491_4f6c_dd1d);
    let (mut notices, mut restarts) = (Vec::new(), Vec::new());
    let mut daemon = Daemon::start(&prefix, &[]);
    for round in 0..20 {
        let client = daemon.client();
        let mut session = open_ur5(&client);
        session
            .set_wait(rangedik_client::protocol::WaitStrategy::Hybrid)
            .unwrap();
        // Stream, and SIGKILL the daemon 20–100 ms in, from another thread.
        let pid = daemon.child.id();
        let delay = Duration::from_millis(20 + random.below(80));
        let killer = std::thread::spawn(move || {
            std::thread::sleep(delay);
            let status = Command::new("kill").args(["-9", &pid.to_string()]).status();
            assert!(status.unwrap().success());
            Instant::now()
        });
        let mut k = 0;
        let failed = loop {
            match session.solve(&circle_goal(&session, k), Duration::from_secs(5)) {
                Ok(_) => k += 1,
                Err(e) => break (Instant::now(), e),
            }
        };
        let killed_at = killer.join().unwrap();
        let notice = failed.0.saturating_duration_since(killed_at);
        assert!(
            matches!(failed.1, Error::NotServing(_)),
            "round {round}: {:?} instead of 'not serving'",
            failed.1
        );
        notices.push(notice);
        drop(session);
        drop(client);
        daemon.child.wait().unwrap();
        // Restart on the same prefix; a client connects anew (`Client::connect`) and opens a
        // session: the time from the restart to its first answer.
        let restart = Instant::now();
        daemon = Daemon::start(&prefix, &[]);
        let client = daemon.client();
        let mut session = open_ur5(&client);
        assert_ne!(
            circle_tick(&mut session, 0).status(),
            Some(Status::Rejected)
        );
        restarts.push(restart.elapsed());
    }
    notices.sort();
    restarts.sort();
    eprintln!(
        "20 daemon SIGKILLs: noticed within {:.1} ms (median {:.1} ms), first answer {:.0} ms after a restart (median {:.0} ms)",
        notices[19].as_secs_f64() * 1e3,
        notices[10].as_secs_f64() * 1e3,
        restarts[19].as_secs_f64() * 1e3,
        restarts[10].as_secs_f64() * 1e3
    );
    // The figures (gone noticed within 100 ms, first answer within 1 s of the restart)
    // in 19 of the 20 rounds; the last may be one stall of a loaded machine, but not a hang.
    assert!(notices[18] < Duration::from_millis(100), "{notices:?}");
    assert!(restarts[18] < Duration::from_secs(1), "{restarts:?}");
    assert!(notices[19] < Duration::from_secs(1), "{notices:?}");
    assert!(restarts[19] < Duration::from_secs(10), "{restarts:?}");
}

fn a_client_hoarding_every_session_is_refused_and_reclaimed_when_it_dies() {
    let daemon = Daemon::with_ur5_config("hoard", "max_sessions = 4");
    let mut hoarder = marked_child(
        "hoarding_child",
        &daemon.prefix,
        "the hoarder never filled up",
    );
    let client = daemon.client();
    let message = capacity_refusal(&client);
    assert!(message.contains("4 sessions open"), "{message}");
    hoarder.kill();
    let killed = Instant::now();
    let mut session = open_when_room(&client, "ur5");
    eprintln!(
        "a dead hoarder's 4 sessions: a new one opens {:.2} s after the kill",
        killed.elapsed().as_secs_f64()
    );
    assert_ne!(
        circle_tick(&mut session, 0).status(),
        Some(Status::Rejected)
    );
    session.close().unwrap();
}

/// A dead client whose node iceoryx2 cannot clean up leaves its port on the session's service
/// (the kill storm made one: a client SIGKILLed while it cleaned up another). Made here on
/// purpose: the victim's node files are moved away before it is killed, so that no cleanup
/// finds it; its session still counts one client. The daemon has room for one session, so a
/// new one opens only once the daemon reclaims the dead one by its client's node. The files are
/// put back afterwards, for the daemon's cleanup to remove.
fn a_session_whose_dead_client_cannot_be_cleaned_up_is_reclaimed() {
    let nodes_dir = iceoryx2_dir(|global| global.node_dir());
    let nodes = || -> std::collections::BTreeSet<std::ffi::OsString> {
        std::fs::read_dir(&nodes_dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect()
    };
    let daemon = Daemon::with_ur5_config("uncleanable", "max_sessions = 1");
    let client = daemon.client();
    let before = nodes();
    let mut victim = marked_child(
        "streaming_child",
        &daemon.prefix,
        "the victim never streamed",
    );
    // Its node: a directory named by its id, and the monitor files beside it.
    let came: Vec<_> = nodes().difference(&before).cloned().collect();
    let id = came
        .iter()
        .map(|name| name.to_string_lossy())
        .min_by_key(|name| name.len());
    assert!(
        id.is_some_and(
            |id| came.len() == 4 && came.iter().all(|n| n.to_string_lossy().contains(&*id))
        ),
        "the victim's node, alone: {came:?}"
    );
    let moved: Vec<_> = came
        .iter()
        .map(|name| MovedAway::new(&std::path::Path::new(&nodes_dir).join(name)))
        .collect();
    victim.kill();
    let killed = Instant::now();
    let session = open_when_room(&client, "ur5");
    eprintln!(
        "a dead client that no cleanup can remove: its session reclaimed, a new one open {:.2} s after the kill",
        killed.elapsed().as_secs_f64()
    );
    drop(moved);
    session.close().unwrap();
}

/// A client SIGKILLed between opening a session and making its first port on it (the kill storm
/// hits this now and then) leaves a session that never had a client, which the worker would
/// keep for twice `ORPHAN_AFTER`. The daemon, with room for one session, reclaims it sooner by
/// the opener's node: a new session opens before the worker's own limit could have freed it.
fn a_session_whose_opener_dies_before_it_connects_is_reclaimed() {
    let daemon = Daemon::with_ur5_config("opener", "max_sessions = 1");
    let client = daemon.client();
    let mut opener = marked_child("opening_child", &daemon.prefix, "the opener never opened");
    opener.kill();
    let killed = Instant::now();
    let mut session = open_when_room(&client, "ur5");
    let reclaimed = killed.elapsed();
    eprintln!(
        "a session whose opener died before it connected: a new one open {:.2} s after the kill",
        reclaimed.as_secs_f64()
    );
    let limit = 2 * rangedik_daemon::session::ORPHAN_AFTER;
    assert!(
        reclaimed < limit,
        "reclaimed {reclaimed:?} after the kill: no sooner than the worker's {limit:?} for a \
         session that never had a client"
    );
    assert_ne!(
        circle_tick(&mut session, 0).status(),
        Some(Status::Rejected)
    );
    session.close().unwrap();
}

/// One of iceoryx2's directories, as the SDK's config has it (`/tmp/iceoryx2/…` by default).
fn iceoryx2_dir(dir: impl Fn(&iceoryx2::config::Global) -> iceoryx2::prelude::Path) -> String {
    dir(&rangedik_client::load_ipc_config().global).to_string()
}

/// A file or directory moved into its parent's parent (renamed `moved-…`) until dropped.
struct MovedAway {
    from: std::path::PathBuf,
    to: std::path::PathBuf,
}

impl MovedAway {
    fn new(from: &std::path::Path) -> Self {
        let name = from.file_name().unwrap().to_string_lossy();
        let to = from
            .parent()
            .unwrap()
            .with_file_name(format!("moved-{name}"));
        std::fs::rename(from, &to).unwrap();
        Self {
            from: from.to_owned(),
            to,
        }
    }
}

impl Drop for MovedAway {
    fn drop(&mut self) {
        let _ = std::fs::rename(&self.to, &self.from);
    }
}

/// Not a test on its own: a streaming victim.
#[test]
#[ignore]
fn streaming_child() {
    let Some(client) = child_client() else {
        return;
    };
    let mut session = open_ur5(&client);
    for k in 0.. {
        if session.solve(&circle_goal(&session, k), TIMEOUT).is_ok() && k == 5 {
            print_mark();
        }
    }
}

/// Not a test on its own: opens a session by a bare control request, makes no port on it, and
/// waits to be killed.
#[test]
#[ignore]
fn opening_child() {
    let Some(client) = child_client() else {
        return;
    };
    let request = rangedik_client::protocol::ControlRequest::OpenSession {
        protocol_version: rangedik_client::protocol::PROTOCOL_VERSION,
        robot: "ur5".into(),
        q0: None,
    };
    let answer = client
        .control_raw(&rangedik_client::protocol::encode(&request))
        .unwrap();
    match rangedik_client::protocol::decode(&answer).unwrap() {
        rangedik_client::protocol::ControlResponse::SessionOpened(_) => {}
        other => panic!("the open was refused: {other:?}"),
    }
    print_mark_and_wait_to_be_killed();
}

/// Not a test on its own: opens sessions until the daemon refuses, then holds them.
#[test]
#[ignore]
fn hoarding_child() {
    let Some(client) = child_client() else {
        return;
    };
    let mut sessions = Vec::new();
    while let Ok(s) = client.open_session("ur5", None) {
        sessions.push(s);
    }
    print_mark_and_wait_to_be_killed();
}
