//! The hard motion bounds, checked from the output joints alone: joint velocity and acceleration
//! by finite differences of the answers, against the limits read straight from each shipped
//! robot's URDF (`<limit velocity>`) and TOML (`acceleration_limits`), not from the model or the
//! solver's report.

mod common;

use common::{robot, root, ROBOTS};
use rangedik_core::goals::{Goals, PoseGoal};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;
use rangedik_core::settings::{SolverMethod, TaskSettings};
use rangedik_core::solver::{Answer, MotionGenerator};

/// Velocity and acceleration limits per joint variable, in the model's joint order, from the
/// robot's files.
fn file_limits(name: &str, robot: &Robot) -> (Vec<f64>, Vec<f64>) {
    let dir = root().join("config/robots");
    let text = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
    let config: toml::Value = toml::from_str(&text).unwrap();
    let urdf = urdf_rs::read_file(dir.join(config["urdf"].as_str().unwrap())).unwrap();
    let velocity = robot
        .model
        .vars
        .iter()
        .map(|v| {
            let joint = urdf.joints.iter().find(|j| j.name == v.name).unwrap();
            joint.limit.velocity
        })
        .collect();
    let acceleration = config["acceleration_limits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_float().unwrap())
        .collect();
    (velocity, acceleration)
}

/// The hand's pose at `q` as an exact goal, moved by `offset` (m, base frame).
fn pose_goal(robot: &Robot, q: &[f64], offset: [f64; 3]) -> Goals {
    pose_goal_within(robot, q, offset, [0.0; 6])
}

/// [`pose_goal`] with ± tolerances per DoF.
fn pose_goal_within(robot: &Robot, q: &[f64], offset: [f64; 3], tolerances: [f64; 6]) -> Goals {
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, q);
    let pose = kin.pose(robot.model.chains[0].ee_link);
    let p = pose.translation.vector;
    let r = pose.rotation.as_ref();
    let goal = PoseGoal::with_tolerances(
        0,
        [p.x + offset[0], p.y + offset[1], p.z + offset[2]],
        [r.i, r.j, r.k, r.w],
        tolerances,
    )
    .unwrap();
    Goals::pose(goal)
}

/// Checks every tick of `answers` (one per time step in `dts`, after starting at rest at `q0`)
/// against `scale · v̄` and `ā`; returns the largest |v|/v̄ and |a|/ā seen.
fn check_limits(
    label: &str,
    q0: &[f64],
    answers: &[Answer],
    dts: &[f64],
    velocity: &[f64],
    acceleration: &[f64],
    scale: impl Fn(usize) -> f64,
) -> (f64, f64) {
    let n = q0.len();
    let (mut q_prev, mut v_prev) = (q0.to_vec(), vec![0.0; n]);
    let (mut worst_v, mut worst_a) = (0.0_f64, 0.0_f64);
    for (k, (a, &dt)) in answers.iter().zip(dts).enumerate() {
        let q = a.joints();
        for j in 0..n {
            assert!(
                q[j].is_finite(),
                "{label}: tick {k}: joint {j} is not finite"
            );
            let v = (q[j] - q_prev[j]) / dt;
            let acc = (v - v_prev[j]) / dt;
            let (rv, ra) = (
                v.abs() / (velocity[j] * scale(k)),
                acc.abs() / acceleration[j],
            );
            assert!(
                rv <= 1.0 + 1e-9,
                "{label}: tick {k}: joint {j} at {v} rad/s, limit {}",
                velocity[j] * scale(k)
            );
            assert!(
                ra <= 1.0 + 1e-9,
                "{label}: tick {k}: joint {j} at {acc} rad/s², limit {}",
                acceleration[j]
            );
            worst_v = worst_v.max(rv);
            worst_a = worst_a.max(ra);
            v_prev[j] = v;
            q_prev[j] = q[j];
        }
    }
    (worst_v, worst_a)
}

/// `ticks` steps of `dt` towards one goal.
fn stream(generator: &mut MotionGenerator, goal: &Goals, ticks: usize, dt: f64) -> Vec<Answer> {
    (0..ticks)
        .map(|_| generator.step(goal, dt).unwrap())
        .collect()
}

/// Time for a joint-space trapezoid (rest to rest) over `d` at `v`, `a`.
fn trapezoid_time(d: f64, v: f64, a: f64) -> f64 {
    if d * a <= v * v {
        2.0 * (d / a).sqrt()
    } else {
        d / v + v / a
    }
}

#[test]
fn a_30_cm_goal_step_moves_within_the_limits_and_settles() {
    let mut slow = Vec::new();
    for name in ROBOTS {
        let shipped = robot(name);
        let (velocity, acceleration) = file_limits(name, &shipped);
        for (rate, method) in [
            (1000.0, SolverMethod::Newton),
            (30.0, SolverMethod::Newton),
            (1000.0, SolverMethod::Panoc),
            (30.0, SolverMethod::Panoc),
        ] {
            let label = format!("{name} {rate} Hz {method:?}");
            let mut r = shipped.clone();
            r.solver.method = method;
            r.tasks.nominal_dt = 1.0 / rate;
            let mut generator = r.motion_generator();
            let hold = pose_goal(&r, &r.q0, [0.0, 0.0, 0.0]);
            // 30 cm sideways and towards the base: reachable for all three from their q0.
            let stepped = pose_goal(&r, &r.q0, [-0.1, 0.2, -0.2]);
            let dt = 1.0 / rate;
            let before = (0.1 * rate) as usize;
            let ticks = before + (4.0 * rate) as usize;
            let mut answers = Vec::with_capacity(ticks);
            for k in 0..ticks {
                let goal = if k < before { &hold } else { &stepped };
                answers.push(generator.step(goal, dt).unwrap());
            }
            let dts = vec![dt; ticks];
            let (worst_v, worst_a) = check_limits(
                &label,
                &r.q0,
                &answers,
                &dts,
                &velocity,
                &acceleration,
                |_| 1.0,
            );
            let limited = answers.iter().filter(|a| a.limited != 0).count();
            assert!(limited > 0, "{label}: a 30 cm step never met a bound");
            // Back on the goal within twice the time a trapezoid needs per joint (from the
            // start to where the robot settled).
            let last = answers.last().unwrap();
            let trapezoid = (0..r.model.dof())
                .map(|j| trapezoid_time((last.q[j] - r.q0[j]).abs(), velocity[j], acceleration[j]))
                .fold(0.0, f64::max);
            let error = |a: &Answer| {
                a.pose_errors[0][..3]
                    .iter()
                    .map(|e| e * e)
                    .sum::<f64>()
                    .sqrt()
            };
            let settled = answers[before..]
                .iter()
                .position(|a| error(a) < 1e-3)
                .map(|k| k as f64 * dt);
            eprintln!(
                "{label}: max |v|/v̄ {worst_v:.3}, |a|/ā {worst_a:.3}, {limited} limited ticks, \
                 trapezoid {trapezoid:.3} s, under 1 mm after {settled:?} s"
            );
            let settled = settled.unwrap_or_else(|| panic!("{label}: never back under 1 mm"));
            // Both solvers within twice the trapezoid's time (plus two ticks of sampling).
            let factor = 2.0;
            if settled > factor * trapezoid + 2.0 * dt {
                slow.push(format!(
                    "{label}: {settled:.3} s, trapezoid {trapezoid:.3} s"
                ));
            }
        }
    }
    assert!(slow.is_empty(), "under 1 mm too late: {slow:#?}");
}

#[test]
fn after_a_pause_the_motion_restarts_at_rest() {
    let r = robot("ur5");
    let (velocity, acceleration) = file_limits("ur5", &r);
    let mut tasks = r.tasks;
    tasks.nominal_dt = 0.001;
    let mut r = r.clone();
    r.tasks = tasks;
    let mut generator = r.motion_generator();
    let far = pose_goal(&r, &r.q0, [-0.1, 0.2, -0.2]);
    // Moving at full speed towards a far goal...
    let mut last = generator.step(&far, 0.001).unwrap();
    for _ in 0..300 {
        last = generator.step(&far, 0.001).unwrap();
    }
    assert!(last.limited != 0, "still moving at a bound");
    assert!(!last.paused);
    // ...then 5 s without an update: the next step starts from rest, over the nominal period.
    let before = last.q;
    let after = generator.step(&far, 5.0).unwrap();
    assert!(after.paused);
    for j in 0..r.model.dof() {
        let step = (after.q[j] - before[j]).abs();
        assert!(
            step <= velocity[j] * 0.001 * (1.0 + 1e-9),
            "joint {j}: {step} rad"
        );
        assert!(
            step <= acceleration[j] * 1e-6 * (1.0 + 1e-9),
            "joint {j} from rest: {step}"
        );
    }
    // A long step below max_dt (4 × nominal) is no pause.
    let next = generator.step(&far, 0.003).unwrap();
    assert!(!next.paused);
}

#[test]
fn lowering_the_velocity_scale_while_moving_brakes_at_the_acceleration_limit() {
    for method in [SolverMethod::Newton, SolverMethod::Panoc] {
        let mut r = robot("sawyer");
        r.solver.method = method;
        r.tasks.nominal_dt = 0.001;
        let (velocity, acceleration) = file_limits("sawyer", &r);
        let mut generator: MotionGenerator = r.motion_generator();
        let far = pose_goal(&r, &r.q0, [-0.1, 0.2, -0.2]);
        let (mut answers, mut dts) = (Vec::new(), Vec::new());
        let mut scales = Vec::new();
        for k in 0..1500 {
            if k == 400 {
                let tasks = TaskSettings {
                    velocity_scale: 0.1,
                    ..*generator.task_settings()
                };
                generator.set_tasks(tasks).unwrap();
            }
            answers.push(generator.step(&far, 0.001).unwrap());
            dts.push(0.001);
            scales.push(if k < 400 { 1.0 } else { 0.1 });
        }
        // While braking the velocity is above the new limit but falls at ā at most; once under
        // it, it stays.
        let label = format!("sawyer {method:?}");
        let n = r.model.dof();
        let mut under_since = vec![None; n];
        let speed = |k: usize, j: usize| (answers[k].q[j] - answers[k - 1].q[j]).abs() / 0.001;
        for k in 401..answers.len() {
            for j in 0..n {
                let v = speed(k, j);
                if v <= 0.1 * velocity[j] * (1.0 + 1e-9) {
                    under_since[j].get_or_insert(k);
                } else {
                    assert!(
                        under_since[j].is_none(),
                        "{label}: joint {j} sped up again at {k}"
                    );
                }
            }
        }
        // Every joint is under the lowered limit within the braking time from full speed.
        let braking = (0..n)
            .map(|j| 0.9 * velocity[j] / acceleration[j])
            .fold(0.0, f64::max);
        for (j, since) in under_since.iter().enumerate() {
            let since = since.unwrap_or_else(|| panic!("{label}: joint {j} never slowed down"));
            assert!(
                (since - 400) as f64 * 0.001 <= braking + 0.002,
                "{label}: joint {j} under the new limit only after {} ticks",
                since - 400
            );
        }
        // And the acceleration bound held throughout (the velocity check is the one above).
        check_limits(
            &label,
            &r.q0,
            &answers,
            &dts,
            &velocity,
            &acceleration,
            |k| {
                if k < 400 {
                    1.0
                } else {
                    f64::INFINITY
                }
            },
        );
        assert!(scales.len() == answers.len());
    }
}

#[test]
fn a_starved_solver_keeps_the_bounds() {
    // The UR5 case: a position goal 5 cm up, any orientation, at 30 Hz — where the joint-by-joint
    // way to the target strays across the narrow position Groove, so that the whole move is
    // worse than staying and only a shorter one improves.
    let free = f64::INFINITY;
    for (name, rate, offset, rotation, method) in [
        (
            "panda",
            1000.0,
            [-0.1, 0.2, -0.2],
            0.0,
            SolverMethod::Newton,
        ),
        ("panda", 1000.0, [-0.1, 0.2, -0.2], 0.0, SolverMethod::Panoc),
        ("ur5", 30.0, [0.0, 0.0, 0.05], free, SolverMethod::Newton),
        ("ur5", 30.0, [0.0, 0.0, 0.05], free, SolverMethod::Panoc),
    ] {
        let mut r = robot(name);
        r.solver.method = method;
        r.solver.time_budget_us = 1.0;
        r.tasks.nominal_dt = 1.0 / rate;
        let (velocity, acceleration) = file_limits(name, &r);
        let mut generator = r.motion_generator();
        let tolerances = [0.0, 0.0, 0.0, rotation, rotation, rotation];
        let far = pose_goal_within(&r, &r.q0, offset, tolerances);
        let answers = stream(&mut generator, &far, 2000, 1.0 / rate);
        let label = format!("{name} {rate} Hz 1 µs budget {method:?}");
        check_limits(
            &label,
            &r.q0,
            &answers,
            &vec![1.0 / rate; 2000],
            &velocity,
            &acceleration,
            |_| 1.0,
        );
        // Starved, it still makes its way towards the goal (one improving trial a tick), from
        // the first tick on.
        assert_ne!(
            answers[0].joints(),
            &r.q0[..],
            "{label}: the first tick stayed"
        );
        let error = |a: &Answer| {
            a.pose_errors[0][..3]
                .iter()
                .map(|e| e * e)
                .sum::<f64>()
                .sqrt()
        };
        let (first, last) = (error(&answers[0]), error(&answers[1999]));
        eprintln!(
            "{label}: position error {first:.3} m at the first tick, {last:.4} m at the last"
        );
        assert!(last < 0.5 * first, "{label}: {first} m → {last} m");
    }
}

/// Velocity sign changes per joint (a wandering or oscillating answer changes direction often),
/// ignoring speeds below `floor` (rad/s).
fn direction_changes(answers: &[Answer], dt: f64, floor: f64) -> Vec<usize> {
    let n = answers[0].dof;
    (0..n)
        .map(|j| {
            let mut last = 0.0_f64;
            let mut changes = 0;
            for w in answers.windows(2) {
                let v = (w[1].q[j] - w[0].q[j]) / dt;
                if v.abs() < floor {
                    continue;
                }
                if last != 0.0 && v.signum() != last.signum() {
                    changes += 1;
                }
                last = v;
            }
            changes
        })
        .collect()
}

#[test]
fn a_goal_out_of_reach_is_approached_within_the_limits_and_reported() {
    for name in ROBOTS {
        let mut r = robot(name);
        r.tasks.nominal_dt = 0.001;
        let (velocity, acceleration) = file_limits(name, &r);
        let mut generator = r.motion_generator();
        // 1 m beyond the start, straight out: out of every shipped arm's reach.
        let far = pose_goal(&r, &r.q0, [1.5, 0.0, 0.0]);
        let answers = stream(&mut generator, &far, 3000, 0.001);
        let label = format!("{name} out of reach");
        check_limits(
            &label,
            &r.q0,
            &answers,
            &vec![0.001; 3000],
            &velocity,
            &acceleration,
            |_| 1.0,
        );
        // It comes to rest, stretched out, without oscillating: over the last 0.1 s it moves
        // less than 0.1 mrad (a mean speed under 1e-3 rad/s), and no tick of it faster than
        // 0.01 rad/s. (Stretched out, the optimum is flat along the arm's singular direction:
        // a tick's answer can move a few µrad as the solve lands elsewhere on that floor.)
        let speed = |a: &Answer, b: &Answer| {
            (0..r.model.dof())
                .map(|j| (a.q[j] - b.q[j]).abs() / 0.001)
                .fold(0.0, f64::max)
        };
        let last = &answers[2999];
        let mean = speed(last, &answers[2899]) / 100.0;
        let fastest = (2900..3000)
            .map(|k| speed(&answers[k], &answers[k - 1]))
            .fold(0.0, f64::max);
        eprintln!(
            "{label}: over the last 0.1 s, mean speed {mean:.2e}, fastest tick {fastest:.2e} rad/s"
        );
        assert!(mean < 1e-3, "{label}: still moving at {mean} rad/s");
        assert!(fastest < 1e-2, "{label}: a tick at {fastest} rad/s");
        let changes = direction_changes(&answers, 0.001, 0.05);
        assert!(
            changes.iter().all(|&c| c <= 3),
            "{label}: direction changes {changes:?}"
        );
        // The answer reports where the hand is: its pose error is the hand's offset from the
        // goal, in the goal frame, by forward kinematics of the answer.
        let mut kin = KinematicState::new(&r.model);
        kin.update(&r.model, last.joints());
        let hand = kin.pose(r.model.chains[0].ee_link);
        let goal = far.poses[0].unwrap();
        let offset = goal.orientation.inverse() * (hand.translation.vector - goal.position);
        for i in 0..3 {
            assert!(
                (last.pose_errors[0][i] - offset[i]).abs() < 1e-9,
                "{label}: DoF {i}"
            );
        }
        let distance = offset.norm();
        assert!(
            distance > 0.5,
            "{label}: {distance} m from a goal out of reach"
        );
        eprintln!("{label}: rests {distance:.3} m short, direction changes {changes:?}");
    }
}

#[test]
fn a_stream_through_the_ur5_wrist_singularity_keeps_the_limits_without_oscillating() {
    // The wrist is singular where wrist_2 (joint 4) is 0: joints 3 and 5 line up. The goals are
    // the poses of a joint-space sweep of joint 4 from −0.4 to 0.4 rad in 2 s, at 1 kHz.
    let mut r = robot("ur5");
    r.tasks.nominal_dt = 0.001;
    let (velocity, acceleration) = file_limits("ur5", &r);
    let mut q_start = r.q0.clone();
    q_start[4] = -0.4;
    let mut generator = r.motion_generator();
    generator.reset(&q_start).unwrap();
    let ticks = 2000;
    let answers: Vec<Answer> = (0..ticks)
        .map(|k| {
            let mut q = q_start.clone();
            q[4] = -0.4 + 0.8 * k as f64 / (ticks - 1) as f64;
            generator.step(&pose_goal(&r, &q, [0.0; 3]), 0.001).unwrap()
        })
        .collect();
    check_limits(
        "ur5 wrist",
        &q_start,
        &answers,
        &vec![0.001; ticks],
        &velocity,
        &acceleration,
        |_| 1.0,
    );
    let changes = direction_changes(&answers, 0.001, 0.05);
    let worst = answers
        .iter()
        .map(|a| {
            a.pose_errors[0][..3]
                .iter()
                .map(|e| e * e)
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    eprintln!("ur5 wrist: direction changes {changes:?}, worst position error {worst:.2e} m");
    assert!(
        changes.iter().all(|&c| c <= 3),
        "ur5 wrist: direction changes {changes:?}"
    );
    assert!(worst < 0.01, "ur5 wrist: {worst} m off the stream");
}
