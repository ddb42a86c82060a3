//! The motion generator end to end: tracking with tolerances, joint limits, bad input.

mod common;

use common::{robot, root, Rng, ROBOTS};
use nalgebra::{Isometry3, Vector3};
use rangedik_core::goals::circle_goal;
use rangedik_core::goals::{DofRange, GoalError, Goals, PoseGoal};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;
use rangedik_core::settings::SolverMethod;
use rangedik_core::solver::Status;
use rangedik_eval::track::{parse_goals, summarize, track, MotionLimits};

fn start_pose(robot: &Robot) -> Isometry3<f64> {
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, &robot.q0);
    *kin.pose(robot.model.chains[0].ee_link)
}

/// A 0.1 m circle in the base y–z plane starting at `start`, one revolution per 5 s, at 30 Hz.
fn circle(start: &Isometry3<f64>, tol: [f64; 6], ticks: usize) -> Vec<Goals> {
    let step = 2.0 * std::f64::consts::PI / (5.0 * 30.0);
    (0..ticks)
        .map(|k| circle_goal(start, 0.1, step, tol, k))
        .collect()
}

fn assert_within_limits(robot: &Robot, q: &[f64], label: &str) {
    for (v, x) in robot.model.vars.iter().zip(q) {
        assert!(
            x.is_finite() && *x >= v.lower && *x <= v.upper,
            "{label}: {} = {x} outside [{}, {}]",
            v.name,
            v.lower,
            v.upper
        );
    }
}

#[test]
fn circle_with_mixed_tolerances_has_no_exceedances() {
    for name in ["ur5", "sawyer"] {
        let robot = robot(name);
        let text =
            std::fs::read_to_string(root().join(format!("config/examples/{name}_circle.csv")))
                .unwrap();
        let rows = parse_goals(&text, 1).unwrap();
        assert_eq!(rows.len(), 300);
        let mut generator = robot.motion_generator();
        let tracked = track(&mut generator, &rows);
        let motion = MotionLimits {
            q_start: robot.q0.clone(),
            ..MotionLimits::of(&generator)
        };
        let s = summarize(&tracked, &rows, &motion);
        assert!(s.max_velocity_ratio <= 1.0 + 1e-9 && s.max_acceleration_ratio <= 1.0 + 1e-9);
        println!("{name} mixed tolerances: {s:?}");
        assert_eq!(s.rejected, 0);
        assert_eq!(s.exceedances, 0, "{name}: {s:?}");
        for r in &tracked {
            assert_within_limits(&robot, r.answer.joints(), name);
            assert_ne!(r.answer.status, Status::NumericalFailure);
        }
    }
}

#[test]
fn circle_with_strict_dofs_tracks_them_closely() {
    // x and z exact, y ±2 cm, rotation exact about x and y, free about z (a marker on a board).
    let tol = [0.0, 0.02, 0.0, 0.0, 0.0, f64::INFINITY];
    for name in ["ur5", "sawyer"] {
        let robot = robot(name);
        let goals = circle(&start_pose(&robot), tol, 300);
        let mut generator = robot.motion_generator();
        let (mut pos, mut rot, mut pos_max, mut rot_max, mut exceed) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0);
        for g in &goals {
            let a = generator.step(g, 1.0 / 30.0).unwrap();
            assert_within_limits(&robot, a.joints(), name);
            let e = a.pose_errors[0];
            for i in [0, 2] {
                pos += e[i].abs();
                pos_max = pos_max.max(e[i].abs());
            }
            for i in [3, 4] {
                rot += e[i].abs();
                rot_max = rot_max.max(e[i].abs());
            }
            if e[1].abs() > 0.02 + 1e-9 {
                exceed += 1;
            }
        }
        let (pos_mean, rot_mean) = (pos / 600.0, rot / 600.0);
        println!(
            "{name} strict DoFs: position mean {pos_mean:.2e} m max {pos_max:.2e} m, rotation mean {rot_mean:.2e} rad max {rot_max:.2e} rad"
        );
        assert_eq!(exceed, 0, "{name}: y tolerance exceeded");
        // The Groove's pull makes strict DoFs sub-millimetre on average; where the circle turns
        // the smoothness tasks trade a few millimetres for lower jerk. Bounds loose enough for
        // any tuning that still tracks, tight enough to catch a broken task.
        assert!(
            pos_mean < 1e-3 && pos_max < 1e-2,
            "{name}: position mean {pos_mean}, max {pos_max}"
        );
        assert!(
            rot_mean < 1e-2 && rot_max < 5e-2,
            "{name}: rotation mean {rot_mean}, max {rot_max}"
        );
    }
}

#[test]
fn joint_limits_hold_for_unreachable_and_random_goals() {
    for name in ROBOTS {
        let robot = robot(name);
        let mut generator = robot.motion_generator();
        let mut rng = Rng(31337);
        for k in 0..150 {
            // Far outside the workspace every third tick; random orientations.
            let reach = if k % 3 == 0 { 3.0 } else { 0.8 };
            let p = [
                rng.uniform(-reach, reach),
                rng.uniform(-reach, reach),
                rng.uniform(-0.5, reach),
            ];
            let axis = Vector3::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            );
            let q = nalgebra::UnitQuaternion::from_scaled_axis(axis * 2.0);
            let q = q.as_ref();
            let goal = PoseGoal::with_tolerances(0, p, [q.i, q.j, q.k, q.w], [0.0; 6]).unwrap();
            let a = generator.step(&Goals::pose(goal), 1.0 / 30.0).unwrap();
            assert_within_limits(&robot, a.joints(), name);
            assert!(a.loss.is_finite());
        }
    }
}

#[test]
fn bad_input_is_rejected_and_changes_nothing() {
    let robot = robot("ur5");
    let start = start_pose(&robot);
    let goals = circle(&start, [0.02, 0.02, 0.05, 0.2, 0.2, 0.2], 20);
    let mut reference = robot.motion_generator();
    let mut tested = robot.motion_generator();
    let q = start.rotation.as_ref();
    let p = start.translation.vector;
    let bad: Vec<(Result<Goals, GoalError>, f64)> = vec![
        (
            PoseGoal::with_tolerances(0, [f64::NAN, p.y, p.z], [q.i, q.j, q.k, q.w], [0.0; 6])
                .map(Goals::pose),
            1.0 / 30.0,
        ),
        (
            PoseGoal::with_tolerances(0, [p.x, p.y, p.z], [0.0, 0.0, 0.5, 0.5], [0.0; 6])
                .map(Goals::pose),
            1.0 / 30.0,
        ),
        (
            PoseGoal::new(0, [p.x, p.y, p.z], [q.i, q.j, q.k, q.w], {
                let mut r = [DofRange::EXACT; 6];
                r[1] = DofRange {
                    lower: 0.1,
                    upper: -0.1,
                    preferred: None,
                };
                r
            })
            .map(Goals::pose),
            1.0 / 30.0,
        ),
        (Ok(goals[1]), 0.0),
        (Ok(goals[1]), f64::NAN),
        (Ok(goals[1]), -0.1),
        (
            Ok({
                let mut g = goals[1];
                g.poses[1] = g.poses[0];
                g
            }),
            1.0 / 30.0,
        ),
        (
            Ok({
                let mut g = goals[1];
                g.look_at = Some(nalgebra::Point3::new(f64::NAN, 0.0, 0.0));
                g
            }),
            1.0 / 30.0,
        ),
    ];
    for (k, goal) in goals.iter().enumerate() {
        let before = reference.q().to_vec();
        let a = reference.step(goal, 1.0 / 30.0).unwrap();
        // Every bad input before each good one: each must be an error and leave no trace, and
        // the answer to it is where the robot is.
        for (i, (b, dt)) in bad.iter().enumerate() {
            let result = b.and_then(|g| tested.step(&g, *dt));
            assert!(result.is_err(), "bad input {i} at tick {k} was accepted");
            assert_eq!(
                tested.q(),
                &before[..],
                "bad input {i} at tick {k} moved the robot"
            );
            assert_eq!(tested.rejected().joints(), &before[..]);
        }
        let b = tested.step(goal, 1.0 / 30.0).unwrap();
        assert_eq!(
            a.joints(),
            b.joints(),
            "tick {k}: a rejected input changed the state"
        );
    }
    // Wrong DoF count and out-of-limit or NaN start configurations.
    assert_eq!(
        tested.reset(&[0.0; 5]),
        Err(GoalError::WrongDof {
            expected: 6,
            got: 5
        })
    );
    assert!(matches!(
        tested.reset(&[0.0, 0.0, 10.0, 0.0, 0.0, 0.0]),
        Err(GoalError::JointOutOfLimits { joint: 2, .. })
    ));
    assert!(matches!(
        tested.reset(&[f64::NAN; 6]),
        Err(GoalError::JointOutOfLimits { joint: 0, .. })
    ));
    assert_eq!(tested.q(), reference.q());
}

#[test]
fn reset_restarts_from_rest_and_step_is_deterministic() {
    let robot = robot("sawyer");
    let goals = circle(&start_pose(&robot), [0.02, 0.02, 0.05, 0.2, 0.2, 0.2], 30);
    let mut generator = robot.motion_generator();
    let first: Vec<Vec<f64>> = goals
        .iter()
        .map(|g| generator.step(g, 1.0 / 30.0).unwrap().joints().to_vec())
        .collect();
    generator.reset(&robot.q0).unwrap();
    assert_eq!(generator.q(), &robot.q0[..]);
    let second: Vec<Vec<f64>> = goals
        .iter()
        .map(|g| generator.step(g, 1.0 / 30.0).unwrap().joints().to_vec())
        .collect();
    assert_eq!(first, second);
}

#[test]
fn time_budget_returns_the_best_iterate_in_time() {
    let mut robot = robot("sawyer");
    robot.solver.time_budget_us = 1.0; // far too short to converge
    robot.solver.tolerance = 1e-12;
    // Every step's end evaluated: no step on a model's prediction (the linearised model
    // finishes most ticks in one evaluation, before the first check of the clock).
    robot.solver.final_step = 0.0;
    let goals = circle(&start_pose(&robot), [0.0; 6], 60);
    let mut generator = robot.motion_generator();
    let mut budget = 0;
    for g in &goals {
        let a = generator.step(g, 1.0 / 30.0).unwrap();
        assert_within_limits(&robot, a.joints(), "budget");
        if a.status == Status::TimeBudget {
            budget += 1;
        }
    }
    assert!(
        budget > 50,
        "only {budget} of 60 ticks reported the time budget"
    );
}

#[test]
fn a_budget_shorter_than_one_evaluation_still_makes_progress() {
    // 1 µs cannot hold even the first evaluation; each tick must still return a point better
    // than where it started, so that a held goal 2 cm away is reached over ticks.
    for method in [SolverMethod::Newton, SolverMethod::Panoc] {
        let mut robot = robot("ur5");
        robot.solver.time_budget_us = 1.0;
        robot.solver.method = method;
        let start = start_pose(&robot);
        let p = start.translation.vector + Vector3::new(0.0, 0.02, 0.0);
        let q = start.rotation.as_ref();
        let tol = [0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY];
        let goal = Goals::pose(
            PoseGoal::with_tolerances(0, [p.x, p.y, p.z], [q.i, q.j, q.k, q.w], tol).unwrap(),
        );
        let mut generator = robot.motion_generator();
        let mut last = None;
        for _ in 0..300 {
            let a = generator.step(&goal, 1.0 / 30.0).unwrap();
            assert_within_limits(&robot, a.joints(), "tiny budget");
            last = Some(a);
        }
        let error = last.unwrap().pose_errors[0];
        assert!(
            error[..3].iter().all(|e| e.abs() < 1e-3),
            "{method:?}: did not reach the goal under a 1 µs budget: {error:?}"
        );
    }
}

#[test]
fn a_starved_solver_slows_down_rather_than_drifting() {
    // The camera demo (`camera_look_at`: the same goal, target and time steps) on a starved
    // solver: a 1 µs budget cuts every tick after its first improving trial. The target must
    // stay in view and no joint leave its limits. Before a cut-short answer was bounded by
    // staying put, little more than the constant-velocity prediction came back each tick and
    // the robot kept its speed to its joint limits: this test saw the camera 1.48 rad off its
    // target (a debug daemon, in 5 of 12 runs of the example, up to 2.7 rad).
    const BUDGET_US: f64 = 1.0;
    for method in [SolverMethod::Newton, SolverMethod::Panoc] {
        let mut robot = robot("ur5");
        robot.solver.time_budget_us = BUDGET_US;
        robot.solver.method = method;
        robot.tasks.look_at_cone = 0.2;
        let inf = f64::INFINITY;
        let pose = PoseGoal::with_tolerances(
            0,
            [0.4869, 0.10915, 0.431859],
            [
                -std::f64::consts::FRAC_1_SQRT_2,
                std::f64::consts::FRAC_1_SQRT_2,
                0.0,
                0.0,
            ],
            [0.1, 0.1, 0.1, inf, inf, inf],
        )
        .unwrap();
        let mut generator = robot.motion_generator();
        let mut rng = Rng(7);
        let mut worst = 0.0f64;
        for k in 0..300 {
            let t = k as f64 / 100.0;
            let mut goals = Goals::pose(pose);
            goals.look_at = Some(nalgebra::Point3::new(
                0.55 + 0.05 * (1.3 * t).sin(),
                0.1 + 0.2 * (0.8 * t).sin(),
                0.05,
            ));
            // The daemon's first update uses the nominal step, then the client's own clock.
            let dt = if k == 0 {
                1.0 / 30.0
            } else {
                0.010 + 0.002 * rng.next_f64()
            };
            let a = generator.step(&goals, dt).unwrap();
            assert_within_limits(&robot, a.joints(), "starved");
            if k % 10 == 0 {
                // As the daemon's telemetry does every 100 ms.
                let _ = generator.task_losses();
            }
            if k >= 100 {
                worst = worst.max(a.look_at_angle.unwrap());
            }
        }
        assert!(
            worst < 0.2,
            "{method:?}: the target left the 0.2 rad cone (worst {worst} rad)"
        );
    }
}

#[test]
fn a_budget_cut_tick_replays_bit_for_bit_from_its_deadline_check() {
    // A 3 µs budget cuts most ticks of the example circle at some check of the clock, which
    // one depending on the machine's speed. Replayed without a clock, cut at the recorded check,
    // every answer comes back identical; replayed as if never cut, the cut ticks differ.
    let mut robot = robot("ur5");
    robot.solver.time_budget_us = 3.0;
    robot.solver.method = SolverMethod::Newton;
    // Every step's end evaluated, so that ticks take several evaluations (the linearised
    // model finishes most in one, before the first check of the clock).
    robot.solver.final_step = 0.0;
    let mut live = robot.motion_generator();
    let mut rng = Rng(11);
    let mut ticks = Vec::new();
    for goals in circle(&start_pose(&robot), [0.0; 6], 300) {
        let dt = 1.0 / 30.0 + 0.002 * rng.next_f64();
        let answer = live.step(&goals, dt).unwrap();
        ticks.push((goals, dt, answer));
    }
    let cut = ticks.iter().filter(|t| t.2.deadline_check != 0).count();
    assert!(
        cut > 0,
        "no tick was cut short: the test needs a starved solver"
    );
    assert!(ticks
        .iter()
        .all(|t| (t.2.deadline_check != 0) == (t.2.status == Status::TimeBudget)));
    let mut replay = robot.motion_generator();
    let mut unclocked = robot.motion_generator();
    unclocked
        .set_settings(rangedik_core::settings::SolverSettings {
            time_budget_us: 0.0,
            ..robot.solver
        })
        .unwrap();
    let mut differ = 0;
    for (k, (goals, dt, recorded)) in ticks.iter().enumerate() {
        let again = replay
            .replay_step(goals, *dt, recorded.deadline_check)
            .unwrap();
        let bits = |a: &rangedik_core::solver::Answer| a.q.map(f64::to_bits);
        assert_eq!(bits(&again), bits(recorded), "tick {k}");
        assert_eq!(again.status, recorded.status, "tick {k}");
        assert_eq!(again.evaluations, recorded.evaluations, "tick {k}");
        assert_eq!(again.loss.to_bits(), recorded.loss.to_bits(), "tick {k}");
        let free = unclocked.replay_step(goals, *dt, 0).unwrap();
        differ += usize::from(bits(&free) != bits(recorded));
    }
    assert!(
        differ > 0,
        "{cut} cut ticks, and an unclocked replay matched them all"
    );
}
