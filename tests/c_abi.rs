//! The C ABI (`rangedik-c`) against the real daemon binary: every function called as C calls
//! it, through raw pointers, with the bad inputs C code can pass (NULL, short buffers, NaN,
//! unknown robots, sessions closed in the daemon, a daemon that is gone), and the tick path's
//! allocations counted.

mod common;
#[path = "common/daemon.rs"]
mod daemon_process;

use std::cell::Cell;
use std::ffi::{c_char, CStr, CString};
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use common::alloc::Recording;
use daemon_process::{connect_when_serving, unique_prefix, Daemon};
use rangedik_c::*;
use rangedik_client::protocol::{encode, ControlRequest};

/// tool0 at the UR5's start, pointing down (the SDK examples' circle start).
const START: [f64; 3] = [0.4869, 0.10915, 0.431859];
const DOWN: [f64; 4] = [
    -std::f64::consts::FRAC_1_SQRT_2,
    std::f64::consts::FRAC_1_SQRT_2,
    0.0,
    0.0,
];
const FREE_SPIN: [f64; 6] = [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY];

/// Allocations other than iceoryx2's per-request one.
static COUNTED: AtomicUsize = AtomicUsize::new(0);
static LAST_SIZE: AtomicUsize = AtomicUsize::new(0);
/// iceoryx2 0.10's 48-byte `Rc` in `ChunkMutSharedState::new`, behind the client's `send_copy`
/// (the daemon's answer makes the same one; see `daemon_allocations.rs`).
const ICEORYX2_REQUEST_RC: usize = 48;
static IPC_RCS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

/// The tests of this file run one at a time: each starts a debug daemon, and the allocation
/// count wants an unloaded one.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

fn record(size: usize) {
    if COUNTING.try_with(Cell::get).unwrap_or(false) {
        if size == ICEORYX2_REQUEST_RC {
            IPC_RCS.fetch_add(1, Ordering::Relaxed);
        } else {
            COUNTED.fetch_add(1, Ordering::Relaxed);
            LAST_SIZE.store(size, Ordering::Relaxed);
        }
    }
}

#[global_allocator]
static ALLOCATOR: Recording = Recording(record);

fn text(p: *const c_char) -> String {
    assert!(!p.is_null());
    // SAFETY: the library returns NUL-terminated strings.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

fn new_error() -> rdk_error {
    rdk_error {
        code: 12345,
        message: [0; RDK_MESSAGE_LEN],
    }
}

/// A daemon of its own and a C client of it, for a test that holds [`serial`] until both are gone
/// (the client is the test's to free).
struct Served {
    daemon: Daemon,
    client: *mut rdk_client,
    _serial: std::sync::MutexGuard<'static, ()>,
}

impl Served {
    fn start() -> Self {
        let serial = serial();
        let daemon = Daemon::fresh(&[]);
        let client = connect(&daemon.prefix);
        Self {
            daemon,
            client,
            _serial: serial,
        }
    }

    /// A UR5 session of the client (the test's to close).
    fn ur5(&self) -> *mut rdk_session {
        open(self.client, "ur5")
    }
}

/// Closes `session`, then frees `client`.
///
/// # Safety
/// Both are live handles, neither used again.
unsafe fn close_and_free(session: *mut rdk_session, client: *mut rdk_client) {
    // SAFETY: the caller's contract.
    unsafe {
        rdk_session_close(session);
        rdk_client_free(client);
    }
}

fn connect(prefix: &str) -> *mut rdk_client {
    let prefix = CString::new(prefix).unwrap();
    let mut err = new_error();
    // SAFETY: valid string and error.
    let client = unsafe { rdk_client_connect(prefix.as_ptr(), &mut err) };
    assert!(!client.is_null(), "connect: {}", text(err.message.as_ptr()));
    assert_eq!(err.code, RDK_OK);
    client
}

fn open(client: *mut rdk_client, robot: &str) -> *mut rdk_session {
    let robot = CString::new(robot).unwrap();
    let mut err = new_error();
    // SAFETY: a live client, a valid string and error.
    let session = unsafe { rdk_session_open(client, robot.as_ptr(), &mut err) };
    assert!(!session.is_null(), "open: {}", text(err.message.as_ptr()));
    session
}

fn blank_info() -> rdk_answer_info {
    // SAFETY: plain data; all-zero is a valid value.
    unsafe { std::mem::zeroed() }
}

/// `rdk_session_solve_pose` on `chain` with no tolerances and no timeout, into 6 joints: the
/// pointers as given, NULL or not.
///
/// # Safety
/// Each pointer is NULL or valid (the joints for 6).
unsafe fn solve_pose_raw(
    session: *mut rdk_session,
    chain: u32,
    position: *const f64,
    quaternion: *const f64,
    joints: *mut f64,
    info: *mut rdk_answer_info,
) -> i32 {
    // SAFETY: the caller's contract.
    unsafe {
        rdk_session_solve_pose(
            session,
            chain,
            position,
            quaternion,
            null(),
            0,
            joints,
            6,
            info,
        )
    }
}

/// `rdk_world_add` of the obstacle `id` at `position`, unrotated.
///
/// # Safety
/// `client` is NULL or live, `size` NULL or valid for the shape.
unsafe fn world_add(
    client: *mut rdk_client,
    id: &CStr,
    shape: u32,
    position: [f64; 3],
    size: *const f64,
    err: &mut rdk_error,
) -> i32 {
    let identity = [0.0, 0.0, 0.0, 1.0];
    // SAFETY: the caller's contract; the rest are valid.
    unsafe {
        rdk_world_add(
            client,
            id.as_ptr(),
            shape,
            position.as_ptr(),
            identity.as_ptr(),
            size,
            err,
        )
    }
}

/// Solves the start pose once; returns the code, the joints and the info.
fn solve_start(session: *mut rdk_session, position: [f64; 3]) -> (i32, [f64; 16], rdk_answer_info) {
    let mut joints = [f64::NAN; 16];
    let mut info = blank_info();
    // SAFETY: a live session and valid buffers.
    let code = unsafe {
        rdk_session_solve_pose(
            session,
            0,
            position.as_ptr(),
            DOWN.as_ptr(),
            FREE_SPIN.as_ptr(),
            1_000_000,
            joints.as_mut_ptr(),
            joints.len() as u32,
            &mut info,
        )
    };
    (code, joints, info)
}

#[test]
fn a_c_client_solves_configures_streams_and_reads_telemetry() {
    let served = Served::start();
    let client = served.client;

    // Robots: a short buffer says how long it must be.
    let mut names = [0 as c_char; 256];
    let mut err = new_error();
    // SAFETY: valid buffers.
    let n = unsafe { rdk_client_robots(client, names.as_mut_ptr(), 3, &mut err) };
    assert_eq!(n, RDK_E_ARGUMENT);
    assert!(text(err.message.as_ptr()).contains("bytes needed"));
    // SAFETY: valid buffers.
    let n = unsafe { rdk_client_robots(client, names.as_mut_ptr(), 256, &mut err) };
    assert!(n >= 1, "{}", text(err.message.as_ptr()));
    let listed = text(names.as_ptr());
    assert_eq!(listed.split('\n').count(), n as usize);
    assert!(listed.split('\n').any(|r| r == "ur5"), "{listed}");

    // An unknown robot is refused with the daemon's message.
    let nope = CString::new("no_such_robot").unwrap();
    // SAFETY: valid arguments.
    let s = unsafe { rdk_session_open(client, nope.as_ptr(), &mut err) };
    assert!(s.is_null());
    assert_eq!(err.code, RDK_E_REFUSED);
    // SAFETY: written by the library.
    let message = text(unsafe { rdk_error_message(&err) });
    assert!(message.contains("no_such_robot"), "{message}");

    let session = served.ur5();
    // SAFETY: a live session.
    unsafe {
        assert_eq!(rdk_session_dof(session), 6);
        assert_eq!(rdk_session_chains(session), 1);
        assert!(rdk_session_id(session) > 0);
        assert!(rdk_session_budget_us(session) > 0.0);
    }
    let (mut lower, mut upper, mut q0) = ([0.0; 6], [0.0; 6], [0.0; 6]);
    // SAFETY: valid buffers of 6.
    let code = unsafe {
        rdk_session_joint_limits(
            session,
            lower.as_mut_ptr(),
            upper.as_mut_ptr(),
            q0.as_mut_ptr(),
            6,
        )
    };
    assert_eq!(code, RDK_OK);
    assert!((0..6).all(|j| lower[j] < upper[j] && (lower[j]..=upper[j]).contains(&q0[j])));

    // Track a point 2 cm above the start: converges to micrometres, inside the limits.
    let goal = [START[0], START[1], START[2] + 0.02];
    let mut last = None;
    for _ in 0..200 {
        // The SDK stamps each request with the real clock, and the arm moves at most v̄·dt:
        // back to back, a release build's calls are microseconds apart.
        std::thread::sleep(Duration::from_millis(1));
        let (code, joints, info) = solve_start(session, goal);
        assert_eq!(code, RDK_OK);
        assert_eq!(info.dof, 6);
        assert!(joints[..6]
            .iter()
            .enumerate()
            .all(|(j, q)| q.is_finite() && (lower[j]..=upper[j]).contains(q)));
        assert!(joints[6..].iter().all(|q| q.is_nan()), "wrote past the DoF");
        last = Some(info);
    }
    let info = last.unwrap();
    assert_eq!(text(rdk_status_name(info.status)), "converged");
    let position_error = info.pose_errors[0][..3]
        .iter()
        .map(|e| e * e)
        .sum::<f64>()
        .sqrt();
    assert!(position_error < 1e-4, "position error {position_error}");
    assert!(info.solve_time_ns > 0);

    // A full goal, streamed: send, then poll until the answer comes; a second send while one is
    // in flight is busy.
    let mut g = std::mem::MaybeUninit::<rdk_goal>::uninit();
    // SAFETY: init writes the whole struct.
    let mut g = unsafe {
        assert_eq!(rdk_goal_init(g.as_mut_ptr()), RDK_OK);
        g.assume_init()
    };
    let (lo, hi) = (
        [-0.01, -0.01, 0.0, 0.0, 0.0, f64::NEG_INFINITY],
        [0.01, 0.01, 0.0, 0.0, 0.0, f64::INFINITY],
    );
    let preferred = [0.0, 0.0, f64::NAN, f64::NAN, f64::NAN, f64::NAN];
    // SAFETY: valid arrays.
    unsafe {
        let code = rdk_goal_set_ranges(
            &mut g,
            0,
            goal.as_ptr(),
            DOWN.as_ptr(),
            lo.as_ptr(),
            hi.as_ptr(),
            preferred.as_ptr(),
        );
        assert_eq!(code, RDK_OK);
        assert_eq!(rdk_goal_set_joint_range(&mut g, 5, -1.0, 1.0, 0.0), RDK_OK);
    }
    let mut sequence = 0u64;
    let mut joints = [0.0; 6];
    let mut info = blank_info();
    // SAFETY: live session, valid goal and buffers.
    unsafe {
        assert_eq!(rdk_session_send(session, &g, &mut sequence), RDK_OK);
        assert_eq!(rdk_session_send(session, &g, null_mut()), RDK_E_BUSY);
        assert!(text(rdk_session_last_error(session)).contains("in flight"));
        let start = Instant::now();
        loop {
            match rdk_session_poll(session, joints.as_mut_ptr(), 6, &mut info) {
                RDK_OK => break,
                RDK_PENDING => assert!(start.elapsed() < Duration::from_secs(5), "no answer"),
                other => panic!("poll: {}", text(rdk_code_name(other))),
            }
        }
        assert_eq!(info.sequence, sequence);
        assert_ne!(info.status, RDK_STATUS_REJECTED);
        assert_eq!(
            rdk_session_poll(session, joints.as_mut_ptr(), 6, &mut info),
            RDK_E_NOTHING_IN_FLIGHT
        );
        assert_eq!(
            rdk_session_wait(session, 1000, joints.as_mut_ptr(), 6, &mut info),
            RDK_E_NOTHING_IN_FLIGHT
        );
        // Send then wait, with the caller's own timestamps.
        g.timestamp_ns = 1_000_000_000;
        assert_eq!(rdk_session_send(session, &g, null_mut()), RDK_OK);
        assert_eq!(
            rdk_session_wait(session, 1_000_000, joints.as_mut_ptr(), 6, &mut info),
            RDK_OK
        );
        g.timestamp_ns = 1_001_000_000;
        assert_eq!(
            rdk_session_solve(session, &g, 1_000_000, joints.as_mut_ptr(), 6, &mut info),
            RDK_OK
        );
        assert_ne!(info.status, RDK_STATUS_REJECTED);
        // A timestamp that goes back is the daemon's to reject.
        g.timestamp_ns = 5;
        assert_eq!(
            rdk_session_solve(session, &g, 1_000_000, joints.as_mut_ptr(), 6, &mut info),
            RDK_OK
        );
        assert_eq!(info.status, RDK_STATUS_REJECTED);
        assert_eq!(text(rdk_reject_name(info.error)), "bad_time_step");
    }

    // Configure: a bad value is refused with a message; good ones apply.
    let loss = rdk_loss {
        c: 0.01,
        a1: 1.0,
        a2: 30.0,
        m: 2,
        n: 60,
        one_sided_width: 0.1,
    };
    let change = |kind, task, value| rdk_change {
        kind,
        task,
        value,
        loss,
    };
    // SAFETY: live session and valid arrays.
    unsafe {
        let bad = [change(RDK_CHANGE_WEIGHT, RDK_TASK_JERK, -1.0)];
        assert_eq!(
            rdk_session_configure(session, bad.as_ptr(), 1),
            RDK_E_REFUSED
        );
        assert!(text(rdk_session_last_error(session))
            .to_lowercase()
            .contains("weight"));
        let unknown = [change(42, 0, 0.0)];
        assert_eq!(
            rdk_session_configure(session, unknown.as_ptr(), 1),
            RDK_E_ARGUMENT
        );
        assert_eq!(rdk_session_configure(session, null(), 1), RDK_E_NULL);
        let good = [
            change(RDK_CHANGE_WEIGHT, RDK_TASK_JERK, 2.0),
            change(RDK_CHANGE_BUDGET_US, 0, 800.0),
            change(RDK_CHANGE_LOSS, RDK_TASK_POSITION, 0.0),
            change(RDK_CHANGE_SOLVER, 0, RDK_SOLVER_NEWTON as f64),
        ];
        assert_eq!(
            rdk_session_configure(session, good.as_ptr(), good.len() as u32),
            RDK_OK,
            "{}",
            text(rdk_session_last_error(session))
        );
        assert_eq!(text(rdk_session_last_error(session)), "no error");
        assert!(rdk_session_budget_us(session).is_finite());
        // Reset: the DoF count is checked here.
        assert_eq!(rdk_session_reset(session, q0.as_ptr(), 5), RDK_E_ARGUMENT);
        assert_eq!(rdk_session_reset(session, q0.as_ptr(), 6), RDK_OK);
        assert_eq!(rdk_session_set_wait(session, 7), RDK_E_ARGUMENT);
        for wait in [RDK_WAIT_SPIN, RDK_WAIT_BLOCK, RDK_WAIT_HYBRID] {
            assert_eq!(rdk_session_set_wait(session, wait), RDK_OK);
            assert_eq!(solve_start(session, START).0, RDK_OK);
        }
    }

    // Telemetry arrives within a few publications and counts the answers.
    let mut t: rdk_telemetry = unsafe { std::mem::zeroed() };
    let start = Instant::now();
    loop {
        solve_start(session, START);
        // SAFETY: live session, valid output.
        match unsafe { rdk_session_telemetry(session, &mut t) } {
            RDK_OK if t.answers > 200 => break,
            RDK_OK | RDK_PENDING => {}
            other => panic!("telemetry: {}", text(rdk_code_name(other))),
        }
        assert!(start.elapsed() < Duration::from_secs(10), "no telemetry");
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(t.status_counts.iter().sum::<u64>() <= t.answers);
    assert!(t.latency_p50_ns > 0 && t.latency_p50_ns <= t.latency_max_ns);
    assert_eq!(t.record_drops, 0, "this daemon does not record");

    // SAFETY: live handles, each freed once; the client first (the session keeps it alive).
    unsafe {
        rdk_client_free(client);
        assert_eq!(solve_start(session, START).0, RDK_OK);
        rdk_session_close(session);
    }
}

#[test]
fn bad_arguments_are_error_codes_with_messages() {
    let served = Served::start();
    let (client, session) = (served.client, served.ur5());
    let mut joints = [0.0; 16];
    let mut info = blank_info();
    let solve = |position: [f64; 3],
                 quaternion: [f64; 4],
                 tol: *const f64,
                 len: u32,
                 info: &mut rdk_answer_info,
                 joints: &mut [f64; 16]| {
        // SAFETY: live session; the arrays are valid (or NULL on purpose).
        let code = unsafe {
            rdk_session_solve_pose(
                session,
                0,
                position.as_ptr(),
                quaternion.as_ptr(),
                tol,
                0,
                joints.as_mut_ptr(),
                len,
                info,
            )
        };
        // SAFETY: live session.
        (code, text(unsafe { rdk_session_last_error(session) }))
    };
    let (code, message) = solve(
        [f64::NAN, 0.0, 0.3],
        DOWN,
        null(),
        6,
        &mut info,
        &mut joints,
    );
    assert_eq!(
        (code, message.contains("NaN")),
        (RDK_E_ARGUMENT, true),
        "{message}"
    );
    let (code, message) = solve(START, DOWN, null(), 5, &mut info, &mut joints);
    assert_eq!(
        (code, message.contains("shorter")),
        (RDK_E_ARGUMENT, true),
        "{message}"
    );
    let bad_tol = [0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0];
    assert_eq!(
        solve(START, DOWN, bad_tol.as_ptr(), 6, &mut info, &mut joints).0,
        RDK_E_ARGUMENT
    );
    // A non-unit quaternion is the daemon's to reject: an answer, status rejected, joints kept.
    let (code, _) = solve(
        START,
        [0.0, 0.0, 0.0, 2.0],
        null(),
        6,
        &mut info,
        &mut joints,
    );
    assert_eq!(code, RDK_OK);
    assert_eq!(text(rdk_status_name(info.status)), "rejected");
    assert_eq!(text(rdk_reject_name(info.error)), "non_unit_quaternion");
    assert!(joints[..6].iter().all(|q| q.is_finite()));
    // The exact pose with NULL tolerances, infinite tolerances allowed.
    assert_eq!(
        solve(START, DOWN, null(), 6, &mut info, &mut joints).0,
        RDK_OK
    );
    let all_free = [f64::INFINITY; 6];
    assert_eq!(
        solve(START, DOWN, all_free.as_ptr(), 6, &mut info, &mut joints).0,
        RDK_OK
    );
    // NULLs everywhere.
    // SAFETY: NULL on purpose; valid otherwise.
    unsafe {
        let q = DOWN.as_ptr();
        let p = START.as_ptr();
        let (j, i): (*mut f64, *mut rdk_answer_info) = (joints.as_mut_ptr(), &mut info);
        assert_eq!(solve_pose_raw(null_mut(), 0, p, q, j, i), RDK_E_NULL);
        assert_eq!(solve_pose_raw(session, 0, null(), q, j, i), RDK_E_NULL);
        assert_eq!(solve_pose_raw(session, 0, p, null(), j, i), RDK_E_NULL);
        assert_eq!(solve_pose_raw(session, 0, p, q, null_mut(), i), RDK_E_NULL);
        assert_eq!(solve_pose_raw(session, 0, p, q, j, null_mut()), RDK_OK);
        assert_eq!(solve_pose_raw(session, 9, p, q, j, i), RDK_E_ARGUMENT);
        assert_eq!(
            rdk_session_solve(session, null(), 0, joints.as_mut_ptr(), 6, &mut info),
            RDK_E_NULL
        );
        assert_eq!(rdk_session_send(session, null(), null_mut()), RDK_E_NULL);
        assert_eq!(rdk_session_telemetry(session, null_mut()), RDK_E_NULL);
        assert_eq!(rdk_session_dof(null()), 0);
        assert_eq!(rdk_goal_init(null_mut()), RDK_E_NULL);
        assert_eq!(text(rdk_session_last_error(null())), "(null rdk_session)");
        assert_eq!(text(rdk_error_message(null())), "(null rdk_error)");
        let mut err = new_error();
        assert!(rdk_client_connect(null(), &mut err).is_null());
        assert_eq!(err.code, RDK_E_NULL);
        assert!(rdk_session_open(null_mut(), c"ur5".as_ptr(), &mut err).is_null());
        assert_eq!(err.code, RDK_E_NULL);
        assert!(rdk_session_open(client, null(), null_mut()).is_null());
        let not_utf8 = [0xffu8 as c_char, 0];
        assert!(rdk_session_open(client, not_utf8.as_ptr(), &mut err).is_null());
        assert_eq!(err.code, RDK_E_ARGUMENT);
        assert_eq!(
            rdk_client_robots(null_mut(), null_mut(), 0, &mut err),
            RDK_E_NULL
        );
        rdk_session_close(null_mut());
        rdk_client_free(null_mut());
    }
    // No daemon under a prefix: connect fails with a message.
    let mut err = new_error();
    let missing = CString::new(unique_prefix()).unwrap();
    // SAFETY: valid arguments.
    assert!(unsafe { rdk_client_connect(missing.as_ptr(), &mut err) }.is_null());
    assert_eq!(err.code, RDK_E_NOT_SERVING);
    assert!(text(err.message.as_ptr()).contains("control"));

    // A session closed in the daemon (by another client, here) answers not-serving.
    let other = connect_when_serving(&served.daemon.prefix);
    // SAFETY: live session.
    let id = unsafe { rdk_session_id(session) };
    other
        .control_raw(&encode(&ControlRequest::Close { session: id }))
        .unwrap();
    let start = Instant::now();
    let code = loop {
        let code = solve(START, DOWN, null(), 6, &mut info, &mut joints).0;
        if code != RDK_OK {
            break code;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "the closed session still answers"
        );
    };
    assert_eq!(code, RDK_E_NOT_SERVING);
    // SAFETY: live handles, freed once.
    unsafe { close_and_free(session, client) };
}

#[test]
fn a_killed_daemon_is_not_serving_quickly() {
    let served = Served::start();
    let (client, session) = (served.client, served.ur5());
    assert_eq!(solve_start(session, START).0, RDK_OK);
    served.daemon.signal("-KILL");
    let start = Instant::now();
    let code = loop {
        let (code, _, _) = solve_start(session, START);
        if code != RDK_OK {
            break code;
        }
        assert!(start.elapsed() < Duration::from_secs(5));
    };
    assert_eq!(code, RDK_E_NOT_SERVING);
    assert!(
        start.elapsed() < Duration::from_secs(1),
        "took {:?}",
        start.elapsed()
    );
    // SAFETY: live handles, freed once.
    unsafe { close_and_free(session, client) };
}

#[test]
fn the_tick_path_allocates_nothing_of_ours() {
    let served = Served::start();
    let (client, session) = (served.client, served.ur5());
    for wait in [RDK_WAIT_SPIN, RDK_WAIT_HYBRID, RDK_WAIT_BLOCK] {
        // SAFETY: live session.
        assert_eq!(unsafe { rdk_session_set_wait(session, wait) }, RDK_OK);
        for _ in 0..50 {
            assert_eq!(solve_start(session, START).0, RDK_OK);
        }
        // An answer later than the SDK's liveness period makes the wait ask iceoryx2 whether
        // the daemon lives, which allocates: such ticks (a loaded debug daemon has some) are
        // left out of the count, and most ticks must be on time.
        const TICKS: usize = 500;
        let (mut ours, mut rcs, mut counted_ticks) = (0, 0, 0);
        for k in 0..TICKS {
            let dz = 0.01 * (k as f64 * 0.01).sin();
            COUNTED.store(0, Ordering::Relaxed);
            IPC_RCS.store(0, Ordering::Relaxed);
            let start = Instant::now();
            COUNTING.with(|c| c.set(true));
            let (code, _, _) = solve_start(session, [START[0], START[1], START[2] + dz]);
            COUNTING.with(|c| c.set(false));
            assert_eq!(code, RDK_OK);
            if start.elapsed() < rangedik_client::LIVENESS_PERIOD {
                counted_ticks += 1;
                ours += COUNTED.load(Ordering::Relaxed);
                rcs += IPC_RCS.load(Ordering::Relaxed);
            }
        }
        println!(
            "wait {wait}: {ours} allocations in {counted_ticks} ticks on time, and {rcs} of iceoryx2's"
        );
        assert!(
            counted_ticks >= TICKS / 2,
            "wait {wait}: only {counted_ticks} ticks on time"
        );
        assert_eq!(
            ours,
            0,
            "wait {wait}: the last was {} bytes",
            LAST_SIZE.load(Ordering::Relaxed)
        );
        assert!(
            rcs <= counted_ticks,
            "wait {wait}: {rcs} iceoryx2 allocations in {counted_ticks} ticks"
        );
    }
    // SAFETY: live handles, freed once.
    unsafe { close_and_free(session, client) };
}

#[test]
fn a_c_client_changes_the_collision_world() {
    let served = Served::start();
    let (client, session) = (served.client, served.ur5());
    let identity = [0.0, 0.0, 0.0, 1.0];
    let above = [START[0], START[1], START[2] + 0.3];
    let mut err = new_error();
    // SAFETY: live handles, valid arrays and strings (or NULL on purpose).
    unsafe {
        let (_, _, info) = solve_start(session, START);
        assert!(info.world_distance.is_nan());
        let size = [0.05, 0.0, 0.0];
        let add_ball = |err: &mut rdk_error| {
            world_add(client, c"ball", RDK_SHAPE_SPHERE, above, size.as_ptr(), err)
        };
        let code = add_ball(&mut err);
        assert_eq!(code, RDK_OK, "{}", text(err.message.as_ptr()));
        let (_, _, info) = solve_start(session, START);
        assert!(
            info.world_distance > 0.05 && info.world_distance < 0.3,
            "{}",
            info.world_distance
        );
        assert_eq!(info.too_close, 0);
        // Refused: a duplicate id, a missing size, an unknown shape, NULLs, an unknown id.
        let code = add_ball(&mut err);
        assert_eq!(code, RDK_E_REFUSED);
        assert!(text(rdk_error_message(&err)).contains("ball"));
        let code = world_add(client, c"box", RDK_SHAPE_BOX, above, null(), &mut err);
        assert_eq!(code, RDK_E_NULL);
        let code = world_add(client, c"cone", 9, above, size.as_ptr(), &mut err);
        assert_eq!(code, RDK_E_ARGUMENT);
        assert_eq!(
            rdk_world_move(client, null(), above.as_ptr(), identity.as_ptr(), &mut err),
            RDK_E_NULL
        );
        assert_eq!(
            rdk_world_remove(client, c"nope".as_ptr(), &mut err),
            RDK_E_REFUSED
        );
        assert_eq!(rdk_world_clear(null_mut(), &mut err), RDK_E_NULL);
        assert_eq!(
            rdk_world_set_min_distance(client, -1.0, &mut err),
            RDK_E_REFUSED
        );
        // A floor, moved up, and a larger min_distance: flagged as too close.
        let floor = [0.0, 0.0, -0.5];
        let code = world_add(
            client,
            c"floor",
            RDK_SHAPE_HALFSPACE,
            floor,
            null(),
            &mut err,
        );
        assert_eq!(code, RDK_OK, "{}", text(err.message.as_ptr()));
        assert_eq!(
            rdk_world_move(
                client,
                c"floor".as_ptr(),
                [0.0, 0.0, -0.2].as_ptr(),
                identity.as_ptr(),
                &mut err
            ),
            RDK_OK
        );
        assert_eq!(rdk_world_set_min_distance(client, 1.0, &mut err), RDK_OK);
        let (_, _, info) = solve_start(session, START);
        assert_eq!(info.too_close, 1);
        assert_eq!(rdk_world_remove(client, c"ball".as_ptr(), &mut err), RDK_OK);
        assert_eq!(rdk_world_clear(client, &mut err), RDK_OK);
        let (_, _, info) = solve_start(session, START);
        assert!(info.world_distance.is_nan() && info.too_close == 0);
        close_and_free(session, client);
    }
}
