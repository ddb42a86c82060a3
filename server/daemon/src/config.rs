//! The daemon's config file (TOML): service prefix, robots, per-session latency budget, wait
//! strategy, log level. Parse, then validate; errors name file, key and value.

use std::path::{Path, PathBuf};

use rangedik_client::protocol::WaitStrategy;
use serde::Deserialize;

use rangedik_core::robot::{
    invalid_value, parse_toml, read_text, ConfigError, Robot, BUILTIN_ROBOTS,
};
use rangedik_core::world::World;

/// A validated daemon config.
#[derive(Clone, Debug)]
pub struct ServerConfig {
    /// Prefix of every service name (`{prefix}/control`, `{prefix}/session/{id}`).
    pub service_prefix: String,
    /// The robots offered.
    pub robots: Vec<Robot>,
    /// Per-session latency budget (µs), from receiving a goal update to sending its answer.
    pub budget_us: f64,
    /// How session workers wait for goal updates.
    pub wait: WaitStrategy,
    /// How long a hybrid worker busy-polls before it blocks (µs).
    pub spin_us: f64,
    /// The most sessions at once.
    pub max_sessions: usize,
    /// Worker threads, each serving many sessions (default: one per entry of `cpus`, or 1).
    pub workers: usize,
    /// CPUs to pin the workers to, round-robin (empty: no pinning).
    pub cpus: Vec<usize>,
    /// `tracing` env-filter directive (overridden by `RUST_LOG`).
    pub log_level: String,
    /// Answer every update with the current configuration without solving (measures the IPC
    /// path; never for a real robot).
    pub echo: bool,
    /// Lock the daemon's memory at start (`mlockall(MCL_CURRENT | MCL_FUTURE)`): no page faults
    /// on the hot path. Needs `LimitMEMLOCK` (systemd) or `ulimit -l` to allow it.
    pub lock_memory: bool,
    /// The collision world every session avoids (from the `world` file; empty by default).
    pub world: World,
    /// Record every session to an MCAP file in this directory ([`crate::recording`]).
    pub record: Option<PathBuf>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ServerFile {
    #[serde(default = "default_prefix")]
    service_prefix: String,
    #[serde(default)]
    robot: Vec<RobotEntry>,
    #[serde(default = "default_budget")]
    budget_us: f64,
    #[serde(default = "default_wait")]
    wait: WaitStrategy,
    #[serde(default = "default_spin")]
    spin_us: f64,
    #[serde(default = "default_max_sessions")]
    max_sessions: usize,
    #[serde(default)]
    workers: Option<usize>,
    #[serde(default)]
    cpus: Vec<usize>,
    #[serde(default = "default_log_level")]
    log_level: String,
    #[serde(default)]
    echo: bool,
    #[serde(default)]
    lock_memory: bool,
    /// A world file (obstacles), relative to this file.
    world: Option<String>,
    /// A directory to record sessions into, relative to this file.
    record: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotEntry {
    /// A robot TOML, relative to this file, or `builtin:NAME` for a shipped robot.
    config: String,
}

/// The most worker threads.
pub const MAX_WORKERS: usize = 64;

/// The latency budgets a session may have (µs): from 50 µs to 1 s.
pub const BUDGET_US: std::ops::RangeInclusive<f64> = 50.0..=1e6;

/// Checks a session latency budget (µs) against [`BUDGET_US`].
pub fn check_budget_us(budget_us: f64) -> Result<(), &'static str> {
    if BUDGET_US.contains(&budget_us) {
        Ok(())
    } else {
        Err("must be between 50 µs and 1 s")
    }
}

fn default_prefix() -> String {
    "rangedik".into()
}
fn default_budget() -> f64 {
    1000.0
}
fn default_wait() -> WaitStrategy {
    WaitStrategy::Hybrid
}
fn default_spin() -> f64 {
    100.0
}
fn default_max_sessions() -> usize {
    64
}
fn default_log_level() -> String {
    "info".into()
}

impl ServerConfig {
    /// The embedded default: the shipped UR5, prefix `rangedik`, 1 ms budget, hybrid waiting.
    pub fn embedded_default() -> Self {
        Self::from_toml_str("", "<embedded default>", Path::new("."))
            .expect("the embedded default is valid")
    }

    /// Loads a config file.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let text = read_text(path)?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml_str(&text, &path.display().to_string(), &dir)
    }

    /// Parses a config; robot paths are relative to `dir`.
    pub fn from_toml_str(text: &str, file: &str, dir: &Path) -> Result<Self, ConfigError> {
        let raw: ServerFile = parse_toml(text, file)?;
        if let Err(why) = check_prefix(&raw.service_prefix) {
            return Err(invalid_value(
                file,
                "service_prefix",
                format!("{:?}", raw.service_prefix),
                why,
            ));
        }
        let robots = raw.robots(file, dir)?;
        raw.check_limits(file)?;
        let workers = raw.workers(file)?;
        raw.check_cpus(file)?;
        let world = raw.world(&robots, file, dir)?;
        if let Err(e) = tracing_subscriber::EnvFilter::try_new(&raw.log_level) {
            return Err(invalid_value(
                file,
                "log_level",
                format!("{:?}", raw.log_level),
                &format!("is not a tracing filter ({e})"),
            ));
        }
        Ok(Self {
            service_prefix: raw.service_prefix,
            robots,
            budget_us: raw.budget_us,
            wait: raw.wait,
            spin_us: raw.spin_us,
            max_sessions: raw.max_sessions,
            workers,
            cpus: raw.cpus,
            log_level: raw.log_level,
            echo: raw.echo,
            lock_memory: raw.lock_memory,
            world,
            record: raw.record.map(|d| dir.join(d)),
        })
    }
}

impl ServerFile {
    /// The robots offered, each name once (the shipped UR5 if none is given).
    fn robots(&self, file: &str, dir: &Path) -> Result<Vec<Robot>, ConfigError> {
        let mut robots = Vec::new();
        for entry in &self.robot {
            let robot = entry.robot(file, dir)?;
            if robots.iter().any(|r: &Robot| r.name == robot.name) {
                return Err(invalid_value(
                    file,
                    "robot.config",
                    format!("{:?}", entry.config),
                    "offers a robot name twice",
                ));
            }
            robots.push(robot);
        }
        if robots.is_empty() {
            robots.push(Robot::builtin_ur5());
        }
        Ok(robots)
    }

    /// Checks the latency budget, the busy-poll time and the most sessions at once.
    fn check_limits(&self, file: &str) -> Result<(), ConfigError> {
        let invalid = |key: &str, value: String, why: &str| invalid_value(file, key, value, why);
        if let Err(why) = check_budget_us(self.budget_us) {
            return Err(invalid("budget_us", self.budget_us.to_string(), why));
        }
        if !(self.spin_us.is_finite() && self.spin_us >= 0.0 && self.spin_us <= 1e6) {
            return Err(invalid(
                "spin_us",
                self.spin_us.to_string(),
                "must be between 0 and 1e6",
            ));
        }
        if self.max_sessions == 0 || self.max_sessions > 256 {
            return Err(invalid(
                "max_sessions",
                self.max_sessions.to_string(),
                "must be in 1..=256",
            ));
        }
        Ok(())
    }

    /// The number of worker threads: as given, or one per entry of `cpus` (at least one).
    fn workers(&self, file: &str) -> Result<usize, ConfigError> {
        let workers = self.workers.unwrap_or(self.cpus.len().max(1));
        if !(1..=MAX_WORKERS).contains(&workers) {
            return Err(invalid_value(
                file,
                "workers",
                workers.to_string(),
                &format!("must be in 1..={MAX_WORKERS}"),
            ));
        }
        Ok(workers)
    }

    /// Checks that each of `cpus` is an online CPU (or, when which are online is unknown, a
    /// plausible CPU index).
    fn check_cpus(&self, file: &str) -> Result<(), ConfigError> {
        let online = crate::cpu::online_cpus();
        for &cpu in &self.cpus {
            match &online {
                Some(online) if !online.contains(&cpu) => {
                    return Err(invalid_value(
                        file,
                        "cpus",
                        cpu.to_string(),
                        &format!("is not an online CPU (online: {online:?})"),
                    ));
                }
                None if cpu >= 1024 => {
                    return Err(invalid_value(
                        file,
                        "cpus",
                        cpu.to_string(),
                        "is not a CPU index",
                    ));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// The collision world (empty without a `world` file), checked against each of `robots`.
    fn world(&self, robots: &[Robot], file: &str, dir: &Path) -> Result<World, ConfigError> {
        let world = match &self.world {
            Some(path) => World::load(&dir.join(path))?,
            None => World::default(),
        };
        for robot in robots {
            if let Err(e) = robot.check_world(&world) {
                let world_file = self.world.as_deref().unwrap_or("world");
                return Err(invalid_value(
                    file,
                    "world",
                    format!("{world_file:?}"),
                    &format!("robot {}: {e}", robot.name),
                ));
            }
        }
        Ok(world)
    }
}

impl RobotEntry {
    /// The robot this entry names: a built-in one, or one loaded from a file under `dir`.
    fn robot(&self, file: &str, dir: &Path) -> Result<Robot, ConfigError> {
        if let Some(name) = self.config.strip_prefix("builtin:") {
            Robot::builtin(name).ok_or_else(|| {
                let names: Vec<&str> = BUILTIN_ROBOTS.iter().map(|(n, _, _)| *n).collect();
                invalid_value(
                    file,
                    "robot.config",
                    format!("{:?}", self.config),
                    &format!("no such built-in robot; built in: {names:?}"),
                )
            })
        } else {
            let path: PathBuf = dir.join(&self.config);
            Robot::load(&path)
        }
    }
}

/// Checks a service prefix: 1 to 160 printable ASCII characters, no spaces.
pub fn check_prefix(prefix: &str) -> Result<(), &'static str> {
    if prefix.is_empty() || prefix.len() > 160 || !prefix.bytes().all(|b| b.is_ascii_graphic()) {
        return Err("must be 1 to 160 printable ASCII characters without spaces");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config")
    }

    fn parse(text: &str) -> Result<ServerConfig, ConfigError> {
        ServerConfig::from_toml_str(text, "server.toml", &dir())
    }

    #[test]
    fn defaults_and_the_shipped_example_are_valid() {
        let c = ServerConfig::embedded_default();
        assert_eq!(c.service_prefix, "rangedik");
        assert_eq!(c.robots.len(), 1);
        assert_eq!(c.robots[0].name, "ur5");
        assert_eq!(c.budget_us, 1000.0);
        assert_eq!(c.wait, WaitStrategy::Hybrid);
        let shipped = ServerConfig::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../deploy/server.toml"),
        )
        .unwrap();
        assert_eq!(shipped.service_prefix, "rangedik");
        let two = parse(
            "[[robot]]\nconfig = \"robots/sawyer.toml\"\n[[robot]]\nconfig = \"builtin:ur5\"\n",
        )
        .unwrap();
        let names: Vec<&str> = two.robots.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["sawyer", "ur5"]);
        // Every shipped robot is built in, identical to its files.
        let built_in = parse(
            "[[robot]]\nconfig = \"builtin:sawyer\"\n[[robot]]\nconfig = \"builtin:panda\"\n",
        )
        .unwrap();
        for (robot, file) in built_in
            .robots
            .iter()
            .zip(["robots/sawyer.toml", "robots/panda.toml"])
        {
            let from_file = Robot::load(&dir().join(file)).unwrap();
            assert_eq!(robot.name, from_file.name);
            assert_eq!(robot.model.dof(), from_file.model.dof());
            assert_eq!(robot.q0, from_file.q0);
            assert_eq!(robot.model.lower_limits(), from_file.model.lower_limits());
        }
    }

    #[test]
    fn invalid_values_name_file_key_and_value() {
        for (text, needle) in [
            ("budget_us = 10", "`budget_us` = 10"),
            ("wait = \"sometimes\"", "unknown variant `sometimes`"),
            ("service_prefix = \"has space\"", "`service_prefix`"),
            ("max_sessions = 0", "`max_sessions` = 0"),
            ("workers = 0", "`workers` = 0"),
            ("workers = 65", "`workers` = 65"),
            ("cpus = [5000]", "`cpus` = 5000"),
            ("log_level = \"info,[\"", "`log_level` = \"info,[\""),
            ("colour = 1", "unknown field `colour`"),
            ("[[robot]]\nconfig = \"robots/nope.toml\"", "nope.toml"),
            (
                "[[robot]]\nconfig = \"builtin:kuka\"",
                "`robot.config` = \"builtin:kuka\"",
            ),
            (
                "[[robot]]\nconfig = \"builtin:ur5\"\n[[robot]]\nconfig = \"builtin:ur5\"",
                "twice",
            ),
        ] {
            let err = parse(text).unwrap_err().to_string();
            assert!(err.contains(needle), "`{err}` does not contain `{needle}`");
            if !needle.contains("nope") {
                assert!(
                    err.starts_with("server.toml"),
                    "`{err}` does not name the file"
                );
            }
        }
    }
}
