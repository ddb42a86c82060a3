//! Arbitrary bytes as goal updates of one UR5 session (the header made right for the session
//! when the first byte is even, so most inputs reach the solver): never a panic, NaN or joint
//! outside its limits, and the session stays valid from one input to the next
//! (`rangedik_daemon::fuzzing::check_answer`).
#![no_main]

use std::sync::{Mutex, OnceLock};

use libfuzzer_sys::fuzz_target;
use rangedik_core::robot::Robot;
use rangedik_daemon::fuzzing::{check_answer, structured_goal_update, ur5_worker};
use rangedik_daemon::session::SessionWorker;

static SESSION: OnceLock<Mutex<(SessionWorker, Robot)>> = OnceLock::new();

fuzz_target!(|bytes: &[u8]| {
    let session = SESSION.get_or_init(|| Mutex::new(ur5_worker(7)));
    let mut guard = session.lock().unwrap();
    let (worker, robot) = &mut *guard;
    let update = structured_goal_update(bytes, 7, robot.model.dof());
    if let Err(why) = check_answer(worker, robot, &update) {
        panic!("{why}");
    }
});
