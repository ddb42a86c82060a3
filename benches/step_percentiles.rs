//! Per-tick latency percentiles of `MotionGenerator::step`, the figure criterion's means hide.
//!
//! Tracks a goal moving 0.6 mm per tick along a 0.1 m circle (tolerances 0.02, 0.02, 0.05 m,
//! 0.2, 0.2, 0.2 rad) with the full task set, for 20 000 ticks per robot after 200 warm-up
//! ticks, and prints p50 / p90 / p99 / p99.9 / max of the wall time per step, with the mean
//! iterations and objective evaluations.
//!
//! Each robot runs with the projected Newton solver (the default) and with PANOC.
//!
//! Run: `cargo bench -p rangedik-core --bench step_percentiles [-- ROBOT... SOLVER...]`
//! (robots `ur5`, `sawyer`, `panda`; solvers `newton`, `panoc`; default all).

use std::path::Path;
use std::time::Instant;

use rangedik_core::goals::circle_goal;
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;
use rangedik_core::settings::SolverMethod;
use rangedik_core::stats::quantiles;

const TICKS: usize = 20_000;
const WARM_UP: usize = 200;

fn main() {
    // `cargo bench` passes `--bench`; anything else that is not a flag picks robots and
    // solvers (`sawyer newton`: the Sawyer with Newton only).
    let picked: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    let wanted = |all: &[&str], name: &str| {
        !picked.iter().any(|p| all.contains(&p.as_str())) || picked.iter().any(|p| p == name)
    };
    const ROBOTS: [&str; 3] = ["ur5", "sawyer", "panda"];
    for name in ROBOTS {
        if !wanted(&ROBOTS, name) {
            continue;
        }
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../config/robots/{name}.toml"));
        let shipped = Robot::load(&path).expect("shipped robot");
        for method in [SolverMethod::Newton, SolverMethod::Panoc] {
            if !wanted(&["newton", "panoc"], &format!("{method:?}").to_lowercase()) {
                continue;
            }
            let mut robot = shipped.clone();
            robot.solver.method = method;
            run(name, &robot);
        }
    }
}

fn run(name: &str, robot: &Robot) {
    {
        let mut kin = KinematicState::new(&robot.model);
        kin.update(&robot.model, &robot.q0);
        let start = *kin.pose(robot.model.chains[0].ee_link);
        let goal = |k: usize| circle_goal(&start, 0.1, 0.006, [0.02, 0.02, 0.05, 0.2, 0.2, 0.2], k);
        let mut generator = robot.motion_generator();
        for k in 0..WARM_UP {
            generator.step(&goal(k), 1.0 / 30.0).expect("step");
        }
        let mut times = Vec::with_capacity(TICKS);
        let (mut iterations, mut evaluations) = (0usize, 0u64);
        for k in WARM_UP..WARM_UP + TICKS {
            let g = goal(k);
            let t0 = Instant::now();
            let a = generator.step(&g, 1.0 / 30.0).expect("step");
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            iterations += a.iterations;
            evaluations += a.evaluations;
        }
        let [p50, p90, p99, p999, max] = quantiles(&mut times, [0.5, 0.9, 0.99, 0.999, 1.0]);
        println!(
            "{name:7} {:6} step: p50 {:7.1} µs  p90 {:7.1}  p99 {:7.1}  p99.9 {:7.1}  max {:7.1}   \
             mean iterations {:.2}, evaluations {:.1} ({} DoF, {} capsule pairs)",
            format!("{:?}", robot.solver.method).to_lowercase(),
            p50,
            p90,
            p99,
            p999,
            max,
            iterations as f64 / TICKS as f64,
            evaluations as f64 / TICKS as f64,
            robot.model.dof(),
            robot.self_collision.pairs.len(),
        );
    }
}
