//! Shared helpers for the solver-core integration tests.
#![allow(dead_code)]

pub mod alloc;

use std::path::{Path, PathBuf};

use rangedik_core::robot::Robot;

/// The output of `child` once it exits, its stdout and stderr read on threads so a full pipe
/// cannot stall it; a child still running after `timeout` is killed and the test fails.
pub fn output_within(
    mut child: std::process::Child,
    timeout: std::time::Duration,
) -> std::process::Output {
    use std::io::Read;
    fn drain(pipe: Option<impl Read + Send + 'static>) -> std::thread::JoinHandle<Vec<u8>> {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(mut pipe) = pipe {
                let _ = pipe.read_to_end(&mut bytes);
            }
            bytes
        })
    }
    let (stdout, stderr) = (drain(child.stdout.take()), drain(child.stderr.take()));
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the process did not exit within {timeout:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    };
    std::process::Output {
        status,
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    }
}

/// Runs `command` with piped output under [`output_within`].
pub fn run_within(
    command: &mut std::process::Command,
    timeout: std::time::Duration,
) -> std::process::Output {
    use std::process::Stdio;
    let child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the process starts");
    output_within(child, timeout)
}

/// A fresh directory `rdk-{name}-{pid}` in the temp dir (emptied if a run before left it),
/// removed on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("rdk-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    /// A path in the directory.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Fails the test, with the process's stderr, unless it succeeded.
pub fn assert_succeeded(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A shipped robot config.
pub fn robot(name: &str) -> Robot {
    Robot::load(&root().join(format!("config/robots/{name}.toml"))).expect("shipped robot loads")
}

/// Shipped robot names.
pub const ROBOTS: [&str; 3] = ["ur5", "sawyer", "panda"];

/// A small deterministic generator (SplitMix64), so tests need no RNG crate state.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// A configuration uniform within the joint limits (continuous joints in [−π, π]),
    /// kept `margin` inside them.
    pub fn configuration(&mut self, robot: &Robot, margin: f64) -> Vec<f64> {
        robot
            .model
            .vars
            .iter()
            .map(|v| {
                let lo = if v.lower.is_finite() {
                    v.lower
                } else {
                    -std::f64::consts::PI
                };
                let hi = if v.upper.is_finite() {
                    v.upper
                } else {
                    std::f64::consts::PI
                };
                self.uniform(lo + margin, hi - margin)
            })
            .collect()
    }
}

/// `|a − b| ≤ abs + rel·max(|a|, |b|)`, with a message naming what is compared.
pub fn assert_nearly_equal(expected: f64, got: f64, rel: f64, abs: f64, label: &str) {
    let tol = abs + rel * expected.abs().max(got.abs());
    assert!(
        (expected - got).abs() <= tol,
        "{label}: expected {expected}, got {got} (diff {:e}, tol {tol:e})",
        (expected - got).abs()
    );
}
