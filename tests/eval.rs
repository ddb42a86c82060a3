//! `rangedik eval --quick` (CI's run of the paper's benchmark) and the properties that must hold
//! whatever the seed: RangedIK never exceeds a tolerance, its joint jerk is below the Eq. 13
//! baseline's, nothing is NaN, every output is within the joint limits.

mod common;

use std::collections::HashMap;
use std::process::Command;
use std::time::Duration;

use common::{root, run_within};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::model::MAX_DOF;
use rangedik_eval::apps::{generate, App};
use rangedik_eval::scene::Scene;
use rangedik_eval::track::GoalRow;
use rangedik_eval::{run_method, start_configuration, Method};

#[test]
fn quick_eval_writes_its_tables_and_plots_and_the_claims_hold() {
    let out = std::env::temp_dir().join(format!("rangedik-eval-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut command = Command::new(env!("CARGO_BIN_EXE_rangedik"));
    command
        .args(["eval", "--quick", "--out"])
        .arg(&out)
        .current_dir(root());
    let status = run_within(&mut command, Duration::from_secs(600));
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let progress = String::from_utf8_lossy(&status.stderr);
    assert!(
        progress.contains("[  24/24]"),
        "progress is shown: {progress}"
    );

    let md = std::fs::read_to_string(out.join("results.md")).unwrap();
    assert!(md.contains("| ur5 | RangedIK |") && md.contains("| sawyer | Eq. 13 DLS"));
    for app in App::ALL {
        assert!(md.contains(&format!("## {}", app.name())), "{app:?} table");
    }
    for svg in [
        "bars_jerk.svg",
        "bars_exceeded.svg",
        "bars_movement.svg",
        "jerk_trace.svg",
        "loss_functions.svg",
    ] {
        let text = std::fs::read_to_string(out.join(svg)).unwrap();
        assert!(text.starts_with("<svg") && text.len() > 2000, "{svg}");
    }

    let csv = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let runs: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect();
    assert_eq!(
        runs.len(),
        2 * 4 * 3,
        "2 robots × 4 applications × 3 methods"
    );
    let mut jerk: HashMap<(String, String), Vec<f64>> = HashMap::new();
    for r in &runs {
        let (robot, method) = (r[col("robot")].clone(), r[col("method")].clone());
        let num = |name: &str| r[col(name)].parse::<f64>().unwrap();
        assert_eq!(num("ticks"), 300.0);
        assert_eq!(num("non_finite"), 0.0, "{r:?}");
        assert_eq!(num("limit_violations"), 0.0, "{r:?}");
        if method == "rangedik" {
            assert_eq!(num("exceeded"), 0.0, "RangedIK exceeded a tolerance: {r:?}");
        }
        if method != "eq13_dls" {
            // The motion generator's hard bounds, measured from the trajectory.
            assert!(num("max_velocity_ratio") <= 1.0 + 1e-9, "{r:?}");
            assert!(num("max_acceleration_ratio") <= 1.0 + 1e-9, "{r:?}");
        }
        jerk.entry((robot, method)).or_default().push(num("jerk"));
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    for robot in ["ur5", "sawyer"] {
        let ours = mean(&jerk[&(robot.to_owned(), "rangedik".to_owned())]);
        let baseline = mean(&jerk[&(robot.to_owned(), "eq13_dls".to_owned())]);
        assert!(
            ours < baseline,
            "{robot}: RangedIK mean jerk {ours} is not below the Eq. 13 baseline's {baseline}"
        );
    }

    // Writing among obstacles: the baseline, which ignores them, runs into the sweeping sphere;
    // RangedIK never touches it, and spends fewer ticks inside min_distance.
    let md = std::fs::read_to_string(out.join("obstacles.md")).unwrap();
    assert!(md.contains("| ur5 | RangedIK |"), "{md}");
    for robot in ["ur5", "sawyer"] {
        let svg = std::fs::read_to_string(out.join(format!("obstacles_{robot}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.len() > 2000);
    }
    let csv = std::fs::read_to_string(out.join("obstacles.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2 * 3, "2 robots × 3 methods");
    for robot in ["ur5", "sawyer"] {
        let get = |method: &str, name: &str| -> f64 {
            let r = rows
                .iter()
                .find(|r| r[col("robot")] == robot && r[col("method")] == method)
                .unwrap();
            r[col(name)].parse().unwrap()
        };
        assert!(
            get("eq13_dls", "min_distance_m") < 0.0,
            "{robot}: the scene has no contact to avoid"
        );
        assert!(
            get("rangedik", "min_distance_m") > 0.0,
            "{robot}: RangedIK touched an obstacle"
        );
        assert!(get("rangedik", "ticks_below") < get("eq13_dls", "ticks_below"));
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Every ranged DoF of every tick within its tolerance (plus 1e-9), from the raw trajectory: the
/// hand's pose by forward kinematics (checked against pinocchio in tests/kinematics.rs), its error
/// in the goal frame with nalgebra's own rotation log, not the metrics or the solver code.
fn assert_within_tolerances(scene: &Scene, rows: &[GoalRow], qs: &[[f64; MAX_DOF]], label: &str) {
    let model = &scene.robot.model;
    let mut kin = KinematicState::new(model);
    for (k, (row, q)) in rows.iter().zip(qs).enumerate() {
        kin.update(model, &q[..model.dof()]);
        let (p, r, tol) = row.chains[0];
        let goal_rotation =
            UnitQuaternion::from_quaternion(Quaternion::new(r[3], r[0], r[1], r[2]));
        let pose = kin.pose(model.chains[0].ee_link);
        let ep = goal_rotation.inverse() * (pose.translation.vector - Vector3::from(p));
        let er = (goal_rotation.inverse() * pose.rotation).scaled_axis();
        for (i, e) in ep.iter().chain(er.iter()).enumerate() {
            if tol[i] > 0.0 && tol[i].is_finite() {
                assert!(
                    e.abs() <= tol[i] + 1e-9,
                    "{label}: tick {k}, DoF {i}: error {e} beyond ±{}",
                    tol[i]
                );
            }
        }
    }
}

#[test]
fn every_method_stays_within_the_joint_limits_on_another_seed() {
    // Independent of the metrics code: the raw trajectories against the model's limits, and
    // RangedIK's hand against the tolerances.
    for scene in Scene::builtin() {
        let (lower, upper) = (
            scene.robot.model.lower_limits(),
            scene.robot.model.upper_limits(),
        );
        for app in App::ALL {
            let mut path = generate(app, &scene, 12345, 2000);
            path.rows.truncate(120);
            let q0 = start_configuration(&scene, &path).unwrap();
            for method in Method::ALL {
                let run = run_method(&scene, method, &path, &q0);
                assert_eq!(run.trajectory.len(), 120);
                for q in &run.trajectory {
                    for (j, v) in q[..lower.len()].iter().enumerate() {
                        assert!(
                            v.is_finite() && *v >= lower[j] && *v <= upper[j],
                            "{} {app:?} {method:?}: joint {j} = {v}",
                            scene.robot.name
                        );
                    }
                }
                if method == Method::RangedIk {
                    let label = format!("{} {app:?}", scene.robot.name);
                    assert_within_tolerances(&scene, &path.rows, &run.trajectory, &label);
                }
            }
        }
    }
}
