//! Arbitrary bytes on the control service: decoded and handled by a daemon without a pool;
//! never a panic, always an error for what is not a request, and a response that survives
//! encoding (`rangedik_daemon::fuzzing::check_control`).
#![no_main]

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, OnceLock};

use libfuzzer_sys::fuzz_target;
use rangedik_daemon::config::ServerConfig;
use rangedik_daemon::fuzzing::check_control;
use rangedik_daemon::Daemon;

static DAEMON: OnceLock<Mutex<Daemon>> = OnceLock::new();

fuzz_target!(|bytes: &[u8]| {
    let daemon = DAEMON.get_or_init(|| {
        let config = ServerConfig::embedded_default();
        Mutex::new(Daemon::new(config, Arc::new(AtomicBool::new(false))))
    });
    let mut daemon = daemon.lock().unwrap();
    if let Err(why) = check_control(&mut daemon, bytes) {
        panic!("{why}");
    }
});
