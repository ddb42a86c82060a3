//! Arbitrary bytes as goal updates of one UR5 session (the header made right for the session
//! when the first byte is even, so most inputs reach the solver): never a panic, NaN or joint
//! outside its limits, and the session stays valid from one input to the next
//! (`rangedik_daemon::fuzzing::check_answer`).
#![no_main]

use std::cell::RefCell;

use libfuzzer_sys::fuzz_target;
use rangedik_core::robot::Robot;
use rangedik_daemon::fuzzing::{check_answer, structured_goal_update, ur5_worker};
use rangedik_daemon::session::SessionWorker;

thread_local! {
    // One session across inputs, so its history and time steps carry over.
    static SESSION: RefCell<(SessionWorker, Robot)> = RefCell::new(ur5_worker(7));
}

fuzz_target!(|bytes: &[u8]| {
    SESSION.with_borrow_mut(|(worker, robot)| {
        let update = structured_goal_update(bytes, 7, robot.model.dof());
        if let Err(why) = check_answer(worker, robot, &update) {
            panic!("{why}");
        }
    });
});
