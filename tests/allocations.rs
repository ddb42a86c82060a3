//! `MotionGenerator::step` allocates nothing of ours.
//!
//! A counting global allocator records every allocation made on this thread while counting is
//! on. With the default projected Newton solver a tick allocates nothing at all. With PANOC,
//! optimization_engine 0.12 allocates exactly one `n`-float workspace per solve, for its local
//! Lipschitz estimator (`LipschitzEstimator::new` in `lipschitz_estimator.rs`); that
//! allocation, of exactly `n · 8` bytes, once per PANOC solve (a tick runs at most
//! `MAX_RESTARTS` solves), is allowed and nothing else.

mod common;

use std::cell::{Cell, RefCell};

use common::alloc::Recording;
use common::{robot, ROBOTS};
use rangedik_core::goals::circle_goal;
use rangedik_core::goals::{Goals, PoseGoal};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::settings::{SolverMethod, MAX_RESTARTS};
use rangedik_core::world::{Obstacle, Shape, World};

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static SIZES: RefCell<[usize; 64]> = const { RefCell::new([0; 64]) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn record(size: usize) {
    // `try_with`: thread-locals may be gone during thread teardown.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            on.set(false); // no recursion while recording
            COUNT.with(|c| {
                let k = c.get();
                SIZES.with(|s| {
                    if k < 64 {
                        s.borrow_mut()[k] = size;
                    }
                });
                c.set(k + 1);
            });
            on.set(true);
        }
    });
}

#[global_allocator]
static GLOBAL: Recording = Recording(record);

/// Runs `f` with counting on; returns the sizes of the allocations it made.
fn allocations_of(f: impl FnOnce()) -> Vec<usize> {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|on| on.set(true));
    f();
    COUNTING.with(|on| on.set(false));
    let n = COUNT.with(Cell::get);
    SIZES.with(|s| s.borrow()[..n.min(64)].to_vec())
}

#[test]
fn newton_step_allocates_nothing_and_panoc_only_its_lipschitz_workspace() {
    for (name, method) in ROBOTS
        .iter()
        .flat_map(|r| [(r, SolverMethod::Newton), (r, SolverMethod::Panoc)])
    {
        let mut robot = robot(name);
        robot.solver.method = method;
        let n = robot.model.dof();
        let mut kin = KinematicState::new(&robot.model);
        kin.update(&robot.model, &robot.q0);
        let start = *kin.pose(robot.model.chains[0].ee_link);
        let tol = [0.0, 0.02, 0.0, 0.2, 0.2, f64::INFINITY];
        let goals: Vec<Goals> = (0..100)
            .map(|k| circle_goal(&start, 0.1, 0.006, tol, k))
            .collect();
        let mut generator = robot.motion_generator();
        // The counted ticks must be real work: each evaluates the objective, and the stream is
        // tracked (every DoF goal held at most ticks), else zero allocations would prove little.
        let mut held = 0;
        for g in &goals {
            let sizes = allocations_of(|| {
                let a = generator.step(g, 1.0 / 30.0).unwrap();
                assert!(a.evaluations >= 1, "{name}: {a:?}");
                held += usize::from(a.goals_held[0] == 0b11_1111);
            });
            match method {
                SolverMethod::Newton => {
                    assert!(sizes.is_empty(), "{name}: Newton step allocated {sizes:?}")
                }
                SolverMethod::Panoc => assert!(
                    (1..=MAX_RESTARTS).contains(&sizes.len()) && sizes.iter().all(|&s| s == n * 8),
                    "{name}: step allocated {sizes:?} (allowed: one {n}-float PANOC workspace per solve)"
                ),
            }
        }
        // A rejected goal allocates nothing at all.
        let mut bad = goals[0];
        bad.poses[3] = bad.poses[0];
        let sizes = allocations_of(|| {
            assert!(generator.step(&bad, 1.0 / 30.0).is_err());
        });
        assert!(
            sizes.is_empty(),
            "{name}: a rejected step allocated {sizes:?}"
        );
        assert!(
            held >= 90,
            "{name}/{method:?}: the goals held at {held} of 100 ticks"
        );
    }
}

#[test]
fn a_step_held_by_the_distance_limits_allocates_nothing() {
    // The tool asked into the UR5's own body, and a sphere over the way: the ticks where the
    // limits correct the answer (rows, QP, exact checks, path search) allocate nothing either.
    let robot = robot("ur5");
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, &robot.q0);
    let start = kin.pose(robot.model.chains[0].ee_link).translation.vector;
    let inside = nalgebra::Vector3::new(-0.1, 0.1, 0.1);
    let mut generator = robot.motion_generator();
    let mut world = World::default();
    world
        .add(Obstacle {
            id: "ball".into(),
            shape: Shape::Sphere { radius: 0.05 },
            pose: nalgebra::Isometry3::translation(0.25, 0.25, 0.3),
        })
        .unwrap();
    generator.set_world(&world);
    let free = f64::INFINITY;
    let mut limited = 0;
    for k in 0..1500 {
        let p = start + (inside - start) * (k as f64 / 1000.0).min(1.0);
        let goal = PoseGoal::with_tolerances(
            0,
            [p.x, p.y, p.z],
            [0.0, 0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0, free, free, free],
        )
        .unwrap();
        let goals = Goals::pose(goal);
        let sizes = allocations_of(|| {
            let a = generator.step(&goals, 1e-3).unwrap();
            limited += usize::from(a.distance_limited);
        });
        assert!(sizes.is_empty(), "tick {k}: allocated {sizes:?}");
    }
    assert!(limited > 100, "the limits acted at {limited} ticks only");
}

#[test]
fn the_counter_counts() {
    // Guard against a test that cannot fail: a Vec allocation must be seen.
    let sizes = allocations_of(|| {
        let v: Vec<u64> = Vec::with_capacity(3);
        std::hint::black_box(&v);
    });
    assert_eq!(sizes, vec![24]);
}
