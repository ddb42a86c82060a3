//! Tuning probe: tracks a 0.1 m circle (0.6 mm per tick) for 200 ticks and prints mean
//! iterations, objective evaluations and solve time. Override settings from the environment:
//! `TOL`, `GT` (gradient tolerance), `MEM`, and weights `WM`, `WJ`, `WA`, `WV`, `WC`.
//!
//! `cargo run --release -p rangedik-core --example tune -- sawyer` (from the workspace root).

use rangedik_core::goals::circle_goal;
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;
use rangedik_core::settings::TaskKind;
fn main() {
    let env = |k: &str| {
        std::env::var(k)
            .ok()
            .map(|v| v.parse::<f64>().expect("a number"))
    };
    let name = std::env::args().nth(1).unwrap_or("ur5".into());
    let mut robot =
        Robot::load(std::path::Path::new(&format!("config/robots/{name}.toml"))).unwrap();
    if let Some(v) = env("TOL") {
        robot.solver.tolerance = v;
    }
    if let Some(v) = env("WM") {
        robot.tasks.weights[TaskKind::Manipulability] = v;
    }
    if let Some(v) = env("WJ") {
        robot.tasks.weights[TaskKind::Jerk] = v;
    }
    if let Some(v) = env("WA") {
        robot.tasks.weights[TaskKind::Acceleration] = v;
    }
    if let Some(v) = env("WV") {
        robot.tasks.weights[TaskKind::Velocity] = v;
    }
    if let Some(v) = env("WC") {
        robot.tasks.weights[TaskKind::SelfCollision] = v;
    }
    if let Some(v) = env("GT") {
        robot.solver.gradient_tolerance = v;
    }
    if let Some(v) = env("MEM") {
        robot.solver.lbfgs_memory = v as usize;
    }
    let (mut it, mut ev, mut tm) = (0, 0, 0.0);
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, &robot.q0);
    let start = *kin.pose(robot.model.chains[0].ee_link);
    let mut g = robot.motion_generator();
    for k in 1..200 {
        let goal = circle_goal(&start, 0.1, 0.006, [0.02, 0.02, 0.05, 0.2, 0.2, 0.2], k);
        let a = g.step(&goal, 1.0 / 30.0).unwrap();
        it += a.iterations;
        ev += a.evaluations;
        tm += a.solve_time.as_secs_f64() * 1e6;
        if k % 50 == 0 {
            println!(
                "k {k} it {} ev {} {:?} {:.1}us loss {:.4} err {:?}",
                a.iterations,
                a.evaluations,
                a.status,
                a.solve_time.as_secs_f64() * 1e6,
                a.loss,
                &a.pose_errors[0]
            );
        }
    }
    println!(
        "mean it {:.1} ev {:.1} time {:.1}us",
        it as f64 / 199.0,
        ev as f64 / 199.0,
        tm / 199.0
    );
}
