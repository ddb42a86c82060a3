//! Arbitrary bytes on the control service: decoded and handled by a daemon without a pool;
//! never a panic, always an error for what is not a request, and a response that survives
//! encoding (`rangedik_daemon::fuzzing::check_control`).
#![no_main]

use std::cell::RefCell;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use libfuzzer_sys::fuzz_target;
use rangedik_daemon::config::ServerConfig;
use rangedik_daemon::fuzzing::check_control;
use rangedik_daemon::Daemon;

thread_local! {
    // The daemon's state is not `Send` (its pool's iceoryx2 ports); libFuzzer runs the target
    // on one thread.
    static DAEMON: RefCell<Daemon> = RefCell::new(Daemon::new(
        ServerConfig::embedded_default(),
        Arc::new(AtomicBool::new(false)),
    ));
}

fuzz_target!(|bytes: &[u8]| {
    DAEMON.with_borrow_mut(|daemon| {
        if let Err(why) = check_control(daemon, bytes) {
            panic!("{why}");
        }
    });
});
