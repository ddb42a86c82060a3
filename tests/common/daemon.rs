//! The real daemon binary as a child process, for the tests of the `rangedik` package (which
//! has the binary): a unique service prefix per daemon, readiness, signals, kill on drop.
#![allow(dead_code)]

use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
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
