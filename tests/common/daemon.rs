//! The real daemon binary as a child process, for the tests of the `rangedik` package (which
//! has the binary): a unique service prefix per daemon, readiness, signals, kill on drop; UR5
//! sessions on it streaming the SDK examples' circle; client processes to kill.
#![allow(dead_code)]

use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rangedik_client::protocol::{Answer, ControlErrorKind, GoalUpdate};
use rangedik_client::{Client, Error, Session};

/// The UR5 start pose and the circle the SDK examples stream.
#[path = "../../client-sdk/examples/common/mod.rs"]
pub mod circle;

/// How long a test waits for one answer.
pub const TIMEOUT: Duration = Duration::from_secs(2);

static COUNTER: AtomicU32 = AtomicU32::new(0);

pub fn unique_prefix() -> String {
    format!(
        "rdk_test_{}_{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    )
}

/// A daemon process, killed on drop.
pub struct Daemon {
    pub child: Child,
    pub prefix: String,
    /// The config file it was started with, if [`Daemon::with_ur5_config`] wrote one (removed
    /// after the daemon is killed).
    config: Option<ConfigFile>,
}

impl Daemon {
    /// A daemon on a prefix of its own ([`unique_prefix`]), with `extra` arguments to `serve`.
    pub fn fresh(extra: &[&str]) -> Self {
        Self::start(&unique_prefix(), extra)
    }

    /// A daemon on a prefix of its own, started with `--config` of a file ([`ConfigFile`] named
    /// after `name`) that serves the built-in UR5 after the top-level `settings`
    /// ([`ur5_config`]). The file lives as long as the daemon.
    pub fn with_ur5_config(name: &str, settings: &str) -> Self {
        let config = ConfigFile::new(name, &ur5_config(settings));
        let mut daemon = Self::fresh(&["--config", config.arg()]);
        daemon.config = Some(config);
        daemon
    }

    pub fn start(prefix: &str, extra: &[&str]) -> Self {
        Self::start_with_stderr(prefix, extra, Stdio::inherit())
    }

    pub fn start_with_stderr(prefix: &str, extra: &[&str], stderr: Stdio) -> Self {
        let child = Command::new(env!("CARGO_BIN_EXE_rangedik"))
            .args(["serve", "--prefix", prefix])
            .args(extra)
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(stderr)
            .spawn()
            .expect("daemon starts");
        let daemon = Self {
            child,
            prefix: prefix.to_owned(),
            config: None,
        };
        daemon.wait_until_serving();
        daemon
    }

    pub fn wait_until_serving(&self) {
        connect_when_serving(&self.prefix);
    }

    pub fn signal(&self, signal: &str) {
        send_signal(self.child.id(), signal);
    }

    pub fn wait_exit(&mut self, timeout: Duration) -> ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(start.elapsed() < timeout, "daemon did not exit");
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Sends `signal` (`-TERM`, `-INT`, `-KILL`) and waits for the daemon to exit (at most 10 s).
    pub fn stop(&mut self, signal: &str) -> ExitStatus {
        self.signal(signal);
        self.wait_exit(Duration::from_secs(10))
    }

    /// A client of this daemon (which is serving: [`Daemon::start`] waited for it).
    pub fn client(&self) -> Client {
        Client::connect(&self.prefix).unwrap()
    }
}

/// Sends `signal` to process `pid` with kill(1); a failed kill fails the test.
pub fn send_signal(pid: u32, signal: &str) {
    let status = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// A daemon on a prefix of its own ([`Daemon::fresh`]) and a client of it.
pub fn daemon_and_client(extra: &[&str]) -> (Daemon, Client) {
    let daemon = Daemon::fresh(extra);
    let client = daemon.client();
    (daemon, client)
}

/// A daemon config that serves the built-in UR5, after the top-level `settings` (TOML lines such
/// as `max_sessions = 2`).
pub fn ur5_config(settings: &str) -> String {
    format!("{settings}\n[[robot]]\nconfig = \"builtin:ur5\"\n")
}

/// A child process killed when the test is done with it, or panics.
pub struct KillOnDrop(pub Child);

impl KillOnDrop {
    /// Sends `signal` (`-STOP`, `-CONT`) to the child.
    pub fn signal(&self, signal: &str) {
        send_signal(self.0.id(), signal);
    }

    /// SIGKILLs the child and reaps it, now (either failing fails the test).
    pub fn kill(&mut self) {
        self.0.kill().unwrap();
        self.0.wait().unwrap();
    }
}

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A client of the daemon serving `prefix`, once it answers (at most 20 s).
pub fn connect_when_serving(prefix: &str) -> Client {
    let start = Instant::now();
    loop {
        if let Ok(c) = Client::connect(prefix) {
            if c.list_robots().is_ok() {
                return c;
            }
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "daemon on {prefix} did not come up"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A session on `robot`, once the daemon has room for it again (its capacity refusals retried
/// every 50 ms, at most 20 s).
pub fn open_when_room<'c>(client: &'c Client, robot: &str) -> Session<'c> {
    let start = Instant::now();
    loop {
        match client.open_session(robot, None) {
            Ok(s) => return s,
            Err(Error::Refused {
                kind: ControlErrorKind::Capacity,
                ..
            }) => {
                assert!(
                    start.elapsed() < Duration::from_secs(20),
                    "no session slot came free in 20 s"
                );
                std::thread::sleep(Duration::from_millis(50));
            }
            Err(e) => panic!("{e}"),
        }
    }
}

/// A UR5 session of `client`, the daemon's defaults.
pub fn open_ur5(client: &Client) -> Session<'_> {
    client.open_session("ur5", None).unwrap()
}

/// Runs `body` on a thread of its own with a UR5 session of its own client of the daemon at
/// `prefix`.
pub fn on_own_session<T: Send + 'static>(
    prefix: &str,
    body: impl FnOnce(Session) -> T + Send + 'static,
) -> std::thread::JoinHandle<T> {
    let prefix = prefix.to_owned();
    std::thread::spawn(move || {
        let client = Client::connect(&prefix).unwrap();
        body(open_ur5(&client))
    })
}

/// Tick `k` of the SDK examples' circle (0.02 rad a tick) for `session`.
pub fn circle_goal(session: &Session, k: usize) -> GoalUpdate {
    circle::ur5_circle_goal(session, 0.02 * k as f64)
}

/// The answer to tick `k` of the circle, solved within [`TIMEOUT`].
pub fn circle_tick(session: &mut Session, k: usize) -> Answer {
    let goal = circle_goal(session, k);
    session.solve(&goal, TIMEOUT).unwrap()
}

/// The answer to the last of the circle's ticks `ks` (each solved within [`TIMEOUT`]).
pub fn circle_ticks(session: &mut Session, ks: std::ops::Range<usize>) -> Answer {
    ks.map(|k| circle_tick(session, k))
        .last()
        .expect("at least one tick")
}

/// The answer to the update in flight, polled for (yielding in between) for at most
/// [`TIMEOUT`]; `what` names the update when none comes.
pub fn poll_answer(session: &mut Session, what: &str) -> Answer {
    let start = Instant::now();
    loop {
        if let Some(answer) = session.poll().unwrap() {
            return answer;
        }
        assert!(start.elapsed() < TIMEOUT, "no answer to {what}");
        std::thread::yield_now();
    }
}

/// The message of the daemon's capacity refusal of a UR5 session to `client`: a session or any
/// other error fails the test.
pub fn capacity_refusal(client: &Client) -> String {
    match client.open_session("ur5", None) {
        Err(Error::Refused {
            kind: ControlErrorKind::Capacity,
            message,
        }) => message,
        Err(e) => panic!("expected a capacity refusal, got {e}"),
        Ok(_) => panic!("expected a capacity refusal, got a session"),
    }
}

/// Spawns this test binary as a client process running the ignored test `test` (a child such
/// as `streaming_child`), which reads the daemon's prefix from `RANGEDIK_CHILD_PREFIX`.
pub fn child(test: &str, prefix: &str) -> KillOnDrop {
    KillOnDrop(
        Command::new(std::env::current_exe().unwrap())
            .args(["--exact", test, "--nocapture", "--ignored"])
            .env("RANGEDIK_CHILD_PREFIX", prefix)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    )
}

/// [`child`], once it has printed its `!` (within 20 s; otherwise the test fails, saying
/// `never`).
pub fn marked_child(test: &str, prefix: &str, never: &str) -> KillOnDrop {
    let mut process = child(test, prefix);
    assert!(
        printed_mark(&mut process, Duration::from_secs(20)),
        "{never}"
    );
    process
}

/// In a child process (a test run by [`child`]): a client of the daemon; `None` when the test
/// runs on its own (`--ignored`), and has nothing to do.
pub fn child_client() -> Option<Client> {
    let prefix = std::env::var("RANGEDIK_CHILD_PREFIX").ok()?;
    Some(Client::connect(&prefix).unwrap())
}

/// In a child process: prints the `!` that [`printed_mark`] waits for.
pub fn print_mark() {
    print!("!");
    std::io::stdout().flush().unwrap();
}

/// In a child process: prints its `!` and holds what it has until it is killed.
pub fn print_mark_and_wait_to_be_killed() -> ! {
    print_mark();
    loop {
        std::thread::sleep(Duration::from_secs(1));
    }
}

/// Whether the child printed `!` within `timeout` (read on a thread: a silent child cannot
/// block the test). Takes the child's stdout.
pub fn printed_mark(victim: &mut KillOnDrop, timeout: Duration) -> bool {
    let mut out = victim.0.stdout.take().unwrap();
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let mut buf = [0u8; 64];
        while let Ok(n) = out.read(&mut buf) {
            if n == 0 || buf[..n].contains(&b'!') {
                let _ = tx.send(n > 0);
                return;
            }
        }
    });
    rx.recv_timeout(timeout) == Ok(true)
}

/// A daemon config file in a directory of its own, removed on drop.
pub struct ConfigFile {
    dir: PathBuf,
    /// The file (`server.toml`).
    pub path: PathBuf,
}

impl ConfigFile {
    /// Writes `text` as `server.toml` in a fresh directory named after `name` and this process.
    pub fn new(name: &str, text: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("rdk-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("server.toml");
        std::fs::write(&path, text).unwrap();
        Self { dir, path }
    }

    /// The path as a command-line argument.
    pub fn arg(&self) -> &str {
        self.path.to_str().expect("a UTF-8 temp path")
    }
}

impl Drop for ConfigFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
