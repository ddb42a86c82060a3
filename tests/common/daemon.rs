//! The real daemon binary as a child process, for the tests of the `rangedik` package (which
//! has the binary): a unique service prefix per daemon, readiness, signals, kill on drop.
#![allow(dead_code)]

use std::io::Read;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rangedik_client::protocol::ControlErrorKind;
use rangedik_client::{Client, Error, Session};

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
}

impl Daemon {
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
        };
        daemon.wait_until_serving();
        daemon
    }

    pub fn wait_until_serving(&self) {
        connect_when_serving(&self.prefix);
    }

    pub fn signal(&self, signal: &str) {
        let status = Command::new("kill")
            .args([signal, &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
    }

    pub fn wait_exit(&mut self, timeout: Duration) -> std::process::ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            assert!(start.elapsed() < timeout, "daemon did not exit");
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// A child process killed when the test is done with it, or panics.
pub struct KillOnDrop(pub Child);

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
