//! `rangedik serve`: the daemon.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use rangedik_client::protocol::WaitStrategy;

/// The arguments of `rangedik serve`.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// Daemon config TOML (service prefix, robots, budget, wait strategy, CPUs, log level).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the config's service prefix.
    #[arg(long)]
    pub prefix: Option<String>,
    /// Override the config's wait strategy.
    #[arg(long, value_enum)]
    pub wait: Option<WaitStrategy>,
    /// Answer without solving (to measure the IPC path; never for a real robot).
    #[arg(long)]
    pub echo: bool,
    /// Record every session to an MCAP file in this directory (overrides the config's `record`).
    #[arg(long)]
    pub record: Option<PathBuf>,
}

/// Runs the daemon until SIGINT or SIGTERM.
pub fn run(args: ServeArgs) -> Result<()> {
    let ServeArgs {
        config,
        prefix,
        wait,
        echo,
        record,
    } = args;

    let mut config = match config {
        Some(path) => rangedik_daemon::config::ServerConfig::load(&path)?,
        None => rangedik_daemon::config::ServerConfig::embedded_default(),
    };
    if let Some(prefix) = prefix {
        if let Err(why) = rangedik_daemon::config::check_prefix(&prefix) {
            bail!("--prefix {prefix:?}: {why}");
        }
        config.service_prefix = prefix;
    }
    if let Some(wait) = wait {
        config.wait = wait;
    }
    config.echo |= echo;
    if record.is_some() {
        config.record = record;
    }
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
        tracing_subscriber::EnvFilter::new(format!("{},iceoryx2_bb_loggers=warn", config.log_level))
    });
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        // No colour codes in the journal or a log file.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Warn);

    let shutdown = Arc::new(AtomicBool::new(false));
    let flag = shutdown.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("cannot install the SIGINT/SIGTERM handler")?;
    rangedik_daemon::Daemon::new(config, shutdown).run()?;
    Ok(())
}
