//! Criterion benchmarks of the solver core: FK, Jacobian, objective + gradient, and one `step`
//! while tracking a goal that moves 0.6 mm per tick, for the UR5 and the Sawyer with the full
//! task set (pose, velocity/acceleration/jerk, every capsule pair, manipulability).
//!
//! Run: `cargo bench -p rangedik-core --bench solver`. Figures: `benches/README.md`.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use rangedik_core::goals::circle_goal;
use rangedik_core::goals::Goals;
use rangedik_core::kinematics::{Jacobian, KinematicState};
use rangedik_core::model::MAX_DOF;
use rangedik_core::robot::Robot;
use rangedik_core::tasks::Hessian;

fn robot(name: &str) -> Robot {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../config/robots/{name}.toml"));
    Robot::load(&path).expect("shipped robot loads")
}

/// The goal at tick `k`: the start pose moved 0.6 mm per tick along a 0.1 m circle in y–z.
fn moving_goal(start: &nalgebra::Isometry3<f64>, k: usize) -> Goals {
    circle_goal(
        start,
        0.1,
        0.0006 / 0.1,
        [0.02, 0.02, 0.05, 0.2, 0.2, 0.2],
        k,
    )
}

fn benches(c: &mut Criterion) {
    for name in ["ur5", "sawyer"] {
        let robot = robot(name);
        let model = robot.model.clone();
        let ee = model.chains[0].ee_link;
        let q0 = robot.q0.clone();
        let mut kin = KinematicState::new(&model);

        c.bench_function(&format!("{name}/fk"), |b| {
            b.iter(|| {
                kin.update(&model, black_box(&q0));
                black_box(kin.pose(ee).translation.x)
            })
        });
        let mut jac = Jacobian::zeros();
        kin.update(&model, &q0);
        c.bench_function(&format!("{name}/fk+jacobian"), |b| {
            b.iter(|| {
                kin.update(&model, black_box(&q0));
                kin.jacobian(&model, ee, &mut jac);
                black_box(jac[(0, 0)])
            })
        });

        let start = *kin.pose(ee);
        let mut objective = robot.objective();
        let mut history = [[0.0; MAX_DOF]; 3];
        for h in &mut history {
            h[..q0.len()].copy_from_slice(&q0);
        }
        objective.set_tick(&moving_goal(&start, 1), &history, 1.0 / 30.0);
        let mut grad = vec![0.0; q0.len()];
        let mut q = q0.clone();
        c.bench_function(&format!("{name}/objective+gradient"), |b| {
            b.iter(|| {
                // Perturb so the evaluation memo never hits.
                q[0] += 1e-12;
                black_box(objective.eval(black_box(&q), Some(&mut grad)))
            })
        });
        let mut hess = Hessian::zeros();
        c.bench_function(&format!("{name}/objective+gradient+Hessian model"), |b| {
            b.iter(|| {
                q[0] += 1e-12;
                black_box(objective.eval_with_hessian(black_box(&q), &mut grad, &mut hess))
            })
        });

        let mut generator = robot.motion_generator();
        let mut k = 0usize;
        // Settle onto the moving goal first, as in steady-state tracking.
        for _ in 0..60 {
            k += 1;
            generator
                .step(&moving_goal(&start, k), 1.0 / 30.0)
                .expect("step");
        }
        c.bench_function(&format!("{name}/step (goal moving 0.6 mm/tick)"), |b| {
            b.iter(|| {
                k += 1;
                black_box(
                    generator
                        .step(&moving_goal(&start, k), 1.0 / 30.0)
                        .expect("step"),
                )
            })
        });
    }
}

criterion_group!(solver, benches);
criterion_main!(solver);
