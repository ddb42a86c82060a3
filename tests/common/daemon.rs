//! The real daemon binary as a child process, for the tests of the `rangedik` package (which
//! has the binary): a unique service prefix per daemon, readiness, signals, kill on drop.
#![allow(dead_code)]

use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use rangedik_client::Client;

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
        let start = Instant::now();
        loop {
            if let Ok(c) = Client::connect(&self.prefix) {
                if c.list_robots().is_ok() {
                    return;
                }
            }
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "daemon did not come up"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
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
