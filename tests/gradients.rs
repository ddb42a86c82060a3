//! Every task's analytic gradient against central finite differences of its own value, on every
//! shipped robot, at random configurations.

mod common;

use common::{assert_nearly_equal, robot, Rng, ROBOTS};
use nalgebra::{Point3, UnitQuaternion, Vector3};
use rangedik_core::goals::{DofRange, Goals, PoseGoal};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::model::MAX_DOF;
use rangedik_core::objective::Objective;
use rangedik_core::robot::Robot;
use rangedik_core::settings::{PerTask, TaskKind, TaskSettings};
use rangedik_core::tasks::look_at::Camera;
use rangedik_core::tasks::Hessian;

/// Weights with only `tasks` on, each at `w`.
fn weights(tasks: &[(TaskKind, f64)]) -> PerTask<f64> {
    PerTask::from_fn(|k| tasks.iter().find(|(t, _)| *t == k).map_or(0.0, |(_, w)| *w))
}

fn only(task: TaskKind) -> PerTask<f64> {
    weights(&[(task, 1.0)])
}

/// Checks ∇F against central differences at `q`; returns the largest gradient component seen.
fn check(objective: &mut Objective, q: &[f64], label: &str) -> f64 {
    let n = q.len();
    let mut grad = vec![0.0; n];
    objective.eval(q, Some(&mut grad));
    let mut largest: f64 = 0.0;
    for i in 0..n {
        let h = 1e-6;
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[i] += h;
        qm[i] -= h;
        let numeric = (objective.eval(&qp, None) - objective.eval(&qm, None)) / (2.0 * h);
        assert_nearly_equal(
            numeric,
            grad[i],
            1e-4,
            1e-6,
            &format!("{label}, ∂/∂q{i} at {q:?}"),
        );
        largest = largest.max(grad[i].abs());
    }
    largest
}

/// Goals near the configuration `near` so that every loss regime (inside, wall, outside) shows up.
fn goals_near(robot: &Robot, near: &[f64], rng: &mut Rng) -> Goals {
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, near);
    let mut goals = Goals::default();
    for (c, chain) in robot.model.chains.iter().enumerate() {
        let pose = kin.pose(chain.ee_link);
        let offset = Vector3::new(
            rng.uniform(-0.05, 0.05),
            rng.uniform(-0.05, 0.05),
            rng.uniform(-0.05, 0.05),
        );
        let rot = UnitQuaternion::from_scaled_axis(Vector3::new(
            rng.uniform(-0.4, 0.4),
            rng.uniform(-0.4, 0.4),
            rng.uniform(-0.4, 0.4),
        )) * pose.rotation;
        let p = pose.translation.vector + offset;
        let q = rot.as_ref();
        let ranges = [
            DofRange::EXACT,
            DofRange::tolerance(0.03),
            DofRange {
                lower: -0.01,
                upper: 0.04,
                preferred: Some(0.01),
            },
            DofRange::tolerance(0.2),
            DofRange::EXACT,
            DofRange {
                lower: f64::NEG_INFINITY,
                upper: 0.1,
                preferred: None,
            },
        ];
        goals.poses[c] =
            Some(PoseGoal::new(c, [p.x, p.y, p.z], [q.i, q.j, q.k, q.w], ranges).unwrap());
    }
    for (j, v) in robot.model.vars.iter().enumerate() {
        let (lo, hi) = (v.lower.max(-3.0), v.upper.min(3.0));
        let mid = 0.5 * (lo + hi);
        let range = match j % 3 {
            0 => DofRange {
                lower: mid - 0.3,
                upper: mid + 0.3,
                preferred: None,
            },
            1 => DofRange {
                lower: lo,
                upper: hi,
                preferred: Some(mid),
            },
            _ => DofRange {
                lower: mid,
                upper: f64::INFINITY,
                preferred: None,
            },
        };
        goals.set_joint(j, range).unwrap();
    }
    goals
}

fn history_near(q: &[f64], rng: &mut Rng) -> [[f64; MAX_DOF]; 3] {
    let mut h = [[0.0; MAX_DOF]; 3];
    for (k, row) in h.iter_mut().enumerate() {
        for (i, x) in row.iter_mut().enumerate().take(q.len()) {
            *x = q[i] + rng.uniform(-0.05, 0.05) * (k + 1) as f64;
        }
    }
    h
}

#[test]
fn every_task_gradient_matches_finite_differences_on_every_robot() {
    // Every kind of the table; look-at needs a camera and a target and has its own test below,
    // world collision needs obstacles and has its own in tests/world.rs.
    let tasks = TaskKind::ALL
        .into_iter()
        .filter(|k| !matches!(k, TaskKind::LookAt | TaskKind::WorldCollision));
    for name in ROBOTS {
        let robot = robot(name);
        let mut rng = Rng(0x5EED ^ name.len() as u64);
        for task in tasks.clone() {
            let mut nonzero = 0;
            for sample in 0..12 {
                let q = rng.configuration(&robot, 0.05);
                let mut r = robot.clone();
                r.tasks = TaskSettings {
                    weights: only(task),
                    ..robot.tasks
                };
                let mut objective = r.objective();
                let goals = goals_near(&robot, &q, &mut rng);
                // Real-rate and off-rate time steps.
                let dt = if sample % 2 == 0 {
                    1.0 / 30.0
                } else {
                    1.0 / 250.0
                };
                objective.set_tick(&goals, &history_near(&q, &mut rng), dt);
                if check(
                    &mut objective,
                    &q,
                    &format!("{name}/{task:?} sample {sample}"),
                ) > 1e-9
                {
                    nonzero += 1;
                }
            }
            // A test that only ever saw zero gradients would prove nothing.
            assert!(
                nonzero >= 3,
                "{name}/{task:?}: gradient was zero at {} of 12 samples",
                12 - nonzero
            );
        }
    }
}

#[test]
fn self_collision_gradient_is_checked_where_pairs_are_close() {
    // Random configurations rarely bring capsules inside the wall region; search for ones that do.
    for name in ROBOTS {
        let robot = robot(name);
        let mut r = robot.clone();
        r.tasks = TaskSettings {
            weights: only(TaskKind::SelfCollision),
            ..robot.tasks
        };
        let mut objective = r.objective();
        let mut rng = Rng(77);
        let mut close = 0;
        let mut distances = Vec::new();
        for _ in 0..4000 {
            let q = rng.configuration(&robot, 0.01);
            objective.pair_distances(&q, &mut distances);
            if distances
                .iter()
                .any(|d| *d < robot.self_collision.min_distance + 0.04)
            {
                let history = [[0.0; MAX_DOF]; 3];
                objective.set_tick(&Goals::default(), &history, 1.0 / 30.0);
                if check(&mut objective, &q, &format!("{name}/self_collision close")) > 1e-9 {
                    close += 1;
                }
                if close >= 15 {
                    break;
                }
            }
        }
        assert!(
            close >= 15,
            "{name}: only {close} configurations near a collision were found"
        );
    }
}

#[test]
fn look_at_gradient_matches_finite_differences() {
    for name in ROBOTS {
        let mut robot = robot(name);
        let ee = robot.model.chains[0].ee_link;
        robot.camera = Some(Camera {
            link: ee,
            centre: Point3::new(0.01, -0.02, 0.05),
            axis: nalgebra::Unit::new_normalize(Vector3::new(0.1, 0.0, 1.0)),
        });
        let mut r = robot.clone();
        r.tasks = TaskSettings {
            weights: only(TaskKind::LookAt),
            look_at_cone: 0.3,
            ..robot.tasks
        };
        let mut objective = r.objective();
        let mut rng = Rng(99);
        let mut kin = KinematicState::new(&robot.model);
        let mut nonzero = 0;
        for sample in 0..20 {
            let q = rng.configuration(&robot, 0.05);
            kin.update(&robot.model, &q);
            let pose = kin.pose(ee);
            // Targets from inside the cone to well outside it.
            let ahead = pose * Point3::new(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 0.6);
            let goals = Goals {
                look_at: Some(ahead),
                ..Default::default()
            };
            objective.set_tick(&goals, &[[0.0; MAX_DOF]; 3], 1.0 / 30.0);
            if check(
                &mut objective,
                &q,
                &format!("{name}/look_at sample {sample}"),
            ) > 1e-9
            {
                nonzero += 1;
            }
        }
        assert!(nonzero >= 10);
    }
}

#[test]
fn full_objective_gradient_matches_finite_differences() {
    for name in ROBOTS {
        let robot = robot(name);
        let mut objective = robot.objective();
        let mut rng = Rng(4242);
        for sample in 0..10 {
            let q = rng.configuration(&robot, 0.05);
            let goals = goals_near(&robot, &q, &mut rng);
            objective.set_tick(&goals, &history_near(&q, &mut rng), 1.0 / 30.0);
            check(&mut objective, &q, &format!("{name}/full sample {sample}"));
        }
    }
}

/// The Gauss–Newton model `H` at `q` against central differences of the analytic gradient.
fn fd_hessian(objective: &mut Objective, q: &[f64]) -> Vec<Vec<f64>> {
    let n = q.len();
    let h = 1e-6;
    (0..n)
        .map(|i| {
            let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
            qp[i] += h;
            qm[i] -= h;
            let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
            objective.eval(&qp, Some(&mut gp));
            objective.eval(&qm, Some(&mut gm));
            (0..n).map(|j| (gp[j] - gm[j]) / (2.0 * h)).collect()
        })
        .collect()
}

#[test]
fn gauss_newton_model_is_exact_where_it_should_be_and_consistent_everywhere() {
    for name in ROBOTS {
        let robot = robot(name);
        let n = robot.model.dof();
        let mut rng = Rng(77);
        for sample in 0..5 {
            let q = rng.configuration(&robot, 0.05);
            let label = format!("{name} sample {sample}");
            let mut grad = vec![0.0; n];
            let mut hess = Hessian::zeros();

            // 1. Everywhere: value and gradient are `eval`'s; H is symmetric and PSD.
            let mut objective = robot.objective();
            let goals = goals_near(&robot, &q, &mut rng);
            objective.set_tick(&goals, &history_near(&q, &mut rng), 1.0 / 30.0);
            let f = objective.eval_with_hessian(&q, &mut grad, &mut hess);
            let mut g_ref = vec![0.0; n];
            let f_ref = objective.eval(&q, Some(&mut g_ref));
            assert_nearly_equal(f_ref, f, 1e-12, 1e-12, &label);
            for j in 0..n {
                assert_nearly_equal(g_ref[j], grad[j], 1e-12, 1e-12, &label);
            }
            let h = hess.view((0, 0), (n, n)).into_owned();
            assert!(
                (&h - h.transpose()).amax() <= 1e-9 * (1.0 + h.amax()),
                "{label}: asymmetric"
            );
            let eig = nalgebra::SymmetricEigen::new(h.clone()).eigenvalues;
            assert!(
                eig.min() >= -1e-9 * (1.0 + h.amax()),
                "{label}: not PSD {eig}"
            );

            // 2. The smoothness tasks are linear in q, so where their losses are convex (small
            // tick differences: inside the Gaussians' spread, short of the walls) the model is
            // the exact Hessian.
            objective.set_settings(TaskSettings {
                weights: weights(&[
                    (TaskKind::Velocity, 0.7),
                    (TaskKind::Acceleration, 0.5),
                    (TaskKind::Jerk, 0.3),
                ]),
                ..TaskSettings::default()
            });
            let mut history = [[0.0; MAX_DOF]; 3];
            for (k, row) in history.iter_mut().enumerate() {
                for (i, x) in row.iter_mut().enumerate().take(n) {
                    *x = q[i] + rng.uniform(-1e-3, 1e-3) * (k + 1) as f64;
                }
            }
            objective.set_tick(&goals, &history, 1.0 / 30.0);
            objective.eval_with_hessian(&q, &mut grad, &mut hess);
            let numeric = fd_hessian(&mut objective, &q);
            for i in 0..n {
                for j in 0..n {
                    assert_nearly_equal(numeric[i][j], hess[(i, j)], 1e-4, 1e-4, &label);
                }
            }

            // 3. Pose tasks at a zero residual (goal = the current pose, exact): the loss slopes
            // vanish, so the dropped ∇²χ terms do too and the model is the exact Hessian.
            let mut kin = KinematicState::new(&robot.model);
            kin.update(&robot.model, &q);
            let mut exact = Goals::default();
            for (c, chain) in robot.model.chains.iter().enumerate() {
                let pose = kin.pose(chain.ee_link);
                let r = pose.rotation.as_ref();
                let p = pose.translation.vector;
                exact.poses[c] = Some(
                    PoseGoal::new(
                        c,
                        [p.x, p.y, p.z],
                        [r.i, r.j, r.k, r.w],
                        [DofRange::EXACT; 6],
                    )
                    .unwrap(),
                );
            }
            objective.set_settings(TaskSettings {
                weights: weights(&[(TaskKind::Position, 50.0), (TaskKind::Rotation, 10.0)]),
                ..TaskSettings::default()
            });
            objective.set_tick(&exact, &history_near(&q, &mut rng), 1.0 / 30.0);
            objective.eval_with_hessian(&q, &mut grad, &mut hess);
            let numeric = fd_hessian(&mut objective, &q);
            let scale = hess.view((0, 0), (n, n)).amax();
            for i in 0..n {
                for j in 0..n {
                    assert_nearly_equal(numeric[i][j], hess[(i, j)], 1e-4, 1e-5 * scale, &label);
                }
            }
        }
    }
}

/// The Newton solve's linearised model at a step `d` from the last evaluation at `q`:
/// `F + gᵀd + ½ dᵀHd` plus the rows' correction, with its gradient and Hessian model.
fn linearised_model(
    objective: &Objective,
    q: &[f64],
    (f, grad, hess): (f64, &[f64], &Hessian),
    d: &[f64; MAX_DOF],
) -> (f64, [f64; MAX_DOF], Hessian) {
    let n = q.len();
    let mut g = [0.0; MAX_DOF];
    let mut h = *hess;
    let mut quadratic = 0.0;
    for r in 0..n {
        let hd: f64 = (0..n).map(|c| hess[(r, c)] * d[c]).sum();
        g[r] = grad[r] + hd;
        quadratic += d[r] * (grad[r] + 0.5 * hd);
    }
    let correction = objective
        .linearised(q, d, Some((&mut g, &mut h)))
        .expect("the last evaluation was at q, with a Hessian model");
    (f + quadratic + correction, g, h)
}

#[test]
fn linearised_model_derivatives_match_finite_differences_and_its_error_is_the_kinematics() {
    // Every task with rows (pose, joint ranges, self-collision) and those without (smoothness,
    // manipulability), goals in every loss regime; steps of 1e-3 rad.
    for name in ROBOTS {
        let robot = robot(name);
        let mut rng = Rng(0x11EA ^ name.len() as u64);
        let n = robot.model.dof();
        let (mut closer, mut curved) = (0, 0);
        for sample in 0..80 {
            let q = rng.configuration(&robot, 0.05);
            let mut objective = robot.objective();
            let goals = goals_near(&robot, &q, &mut rng);
            objective.set_tick(&goals, &history_near(&q, &mut rng), 1.0 / 30.0);
            let (mut grad, mut hess) = (vec![0.0; n], Hessian::zeros());
            let f = objective.eval_with_hessian(&q, &mut grad, &mut hess);
            let at = (f, &grad[..], &hess);
            let mut d = [0.0; MAX_DOF];
            for x in &mut d[..n] {
                *x = rng.uniform(-1e-3, 1e-3);
            }
            let (m, g, h) = linearised_model(&objective, &q, at, &d);
            // Its gradient against central differences of its value.
            for i in 0..n {
                let e = 1e-7;
                let (mut dp, mut dm) = (d, d);
                dp[i] += e;
                dm[i] -= e;
                let (mp, _, _) = linearised_model(&objective, &q, at, &dp);
                let (mm, _, _) = linearised_model(&objective, &q, at, &dm);
                let label = format!("{name} sample {sample}, ∂m/∂d{i}");
                assert_nearly_equal((mp - mm) / (2.0 * e), g[i], 1e-4, 1e-6, &label);
                assert!(h[(i, i)].is_finite() && h[(i, i)] >= 0.0, "{label}: H_ii");
            }
            // Its value against the objective: off by at most the kinematics' curvature it
            // leaves out (the bound), plus the smoothness and manipulability losses' third order.
            let step: Vec<f64> = (0..n).map(|j| q[j] + d[j]).collect();
            let l1: f64 = d[..n].iter().map(|x| x.abs()).sum();
            let bound = objective.model_error_bound(&q, l1).expect("at q");
            let gauss_newton = f
                + (0..n).map(|j| grad[j] * d[j]).sum::<f64>()
                + 0.5
                    * (0..n)
                        .map(|r| d[r] * (0..n).map(|c| hess[(r, c)] * d[c]).sum::<f64>())
                        .sum::<f64>();
            let truth = objective.value(&step);
            let (error, gn_error) = ((truth - m).abs(), (truth - gauss_newton).abs());
            assert!(
                error <= bound + 1e-9,
                "{name} sample {sample}: the linearised model is off by {error:e}, beyond the \
                 kinematics' bound {bound:e}"
            );
            if gn_error > bound {
                // The Gauss–Newton model off by more than the kinematics can make it: a loss
                // curving within the step, which the linearised model follows.
                curved += 1;
                if error < 0.1 * gn_error {
                    closer += 1;
                }
            }
        }
        assert!(
            curved >= 2,
            "{name}: only {curved} samples with a curving loss"
        );
        assert_eq!(
            closer, curved,
            "{name}: linearised model not closer at every curved sample"
        );
    }
}
