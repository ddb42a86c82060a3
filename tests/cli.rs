//! The `rangedik` binary's `fk` and `track` subcommands, and `serve`'s start-up errors.

mod common;

use std::path::Path;
use std::process::{Command, Output};
use std::time::Duration;

use common::{assert_nearly_equal, assert_succeeded, root, run_within, TempDir};

/// `rangedik ARGS…` in the workspace root, run to its end (at most 120 s).
fn rangedik(args: &[&str]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_rangedik"));
    command.args(args).current_dir(root());
    run_within(&mut command, Duration::from_secs(120))
}

/// `rangedik fk` of the third-party URDF's chain from `base_link` to `ee` at `q` (JSON).
fn fk_third_party(ee: &str, q: &str) -> Output {
    let urdf = "tests/data/third_party_arm.urdf";
    rangedik(&[
        "fk",
        "--urdf",
        urdf,
        "--base",
        "base_link",
        "--ee",
        ee,
        "--q",
        q,
    ])
}

/// `rangedik track` of the shipped UR5 config from the goal CSV `goals` into `out`, with `extra`
/// arguments.
fn track(goals: &Path, out: &Path, extra: &[&str]) -> Output {
    let (goals, out) = (goals.to_str().unwrap(), out.to_str().unwrap());
    let robot = ["--robot", "config/robots/ur5.toml"];
    rangedik(
        &[
            &["track"],
            &robot[..],
            &["--goals", goals, "--out", out],
            extra,
        ]
        .concat(),
    )
}

/// The header of the goal CSVs `track` reads.
const GOALS_HEADER: &str = "t,x,y,z,qx,qy,qz,qw,tol_x,tol_y,tol_z,tol_rx,tol_ry,tol_rz\n";

#[test]
fn fk_on_a_third_party_urdf_matches_pinocchio() {
    // Meshes, package:// paths, transmissions, gazebo tags: all ignored, not fatal.
    let fixture: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("tests/fixtures/fk_third_party_right.json")).unwrap(),
    )
    .unwrap();
    for sample in fixture["samples"].as_array().unwrap().iter().take(5) {
        let q = sample["q"].to_string();
        let out = fk_third_party("right_tool", &q);
        assert_succeeded(&out);
        let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for i in 0..3 {
            assert_nearly_equal(
                sample["position"][i].as_f64().unwrap(),
                got["position"][i].as_f64().unwrap(),
                0.0,
                1e-9,
                "position",
            );
        }
        let (a, b) = (&sample["quaternion"], &got["quaternion"]);
        let dot: f64 = (0..4)
            .map(|i| a[i].as_f64().unwrap() * b[i].as_f64().unwrap())
            .sum();
        assert!((dot.abs() - 1.0).abs() < 1e-12, "quaternion {a} vs {b}");
        let rows = got["jacobian"].as_array().unwrap();
        assert_eq!(rows.len(), 6);
        for r in 0..6 {
            for c in 0..rows[r].as_array().unwrap().len() {
                assert_nearly_equal(
                    sample["jacobian"][r][c].as_f64().unwrap(),
                    rows[r][c].as_f64().unwrap(),
                    0.0,
                    1e-9,
                    "jacobian",
                );
            }
        }
        assert_nearly_equal(
            sample["manipulability"].as_f64().unwrap(),
            got["manipulability"].as_f64().unwrap(),
            1e-9,
            1e-12,
            "manipulability",
        );
    }
}

#[test]
fn fk_with_a_robot_config_and_clear_errors() {
    let out = rangedik(&[
        "fk",
        "--robot",
        "config/robots/ur5.toml",
        "--q",
        "[0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966, 0]",
    ]);
    assert_succeeded(&out);
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_nearly_equal(0.4869, got["position"][0].as_f64().unwrap(), 0.0, 1e-9, "x");
    assert_nearly_equal(
        0.0811693,
        got["manipulability"].as_f64().unwrap(),
        1e-6,
        0.0,
        "manipulability",
    );

    let out = rangedik(&["fk", "--robot", "config/robots/ur5.toml", "--q", "[0, 1]"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--q has 2 values; the model has 6"));
    let out = fk_third_party("nope", "[]");
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("`nope`"));
}

/// `rangedik track --json` of the UR5 over `goals` into `out`, which succeeds: its summary.
fn track_ur5(goals: &Path, out: &Path) -> serde_json::Value {
    let run = track(goals, out, &["--json"]);
    assert_succeeded(&run);
    serde_json::from_slice(&run.stdout).unwrap()
}

#[test]
fn track_holds_the_motion_bounds_through_a_30_cm_goal_step_at_1_khz() {
    // The stream: the UR5's start pose, stepping 30 cm sideways at t = 1 s, at 1 kHz.
    let dir = TempDir::new("cli-step");
    let mut goals = String::from(GOALS_HEADER);
    for k in 0..2000 {
        let t = k as f64 * 0.001;
        let y = 0.10915 + if t >= 1.0 { 0.3 } else { 0.0 };
        goals += &format!(
            "{t:.6},0.4869,{y},0.431859,-0.7071067811865476,0.7071067811865475,0,0,0,0,0,0,0,inf\n"
        );
    }
    let (goals_csv, out_csv) = (dir.join("step.csv"), dir.join("out.csv"));
    std::fs::write(&goals_csv, goals).unwrap();
    let summary = track_ur5(&goals_csv, &out_csv);
    let ratio = |key: &str| summary[key].as_f64().unwrap();
    assert!(ratio("max_velocity_ratio") <= 1.0 + 1e-9, "{summary}");
    assert!(ratio("max_acceleration_ratio") <= 1.0 + 1e-9, "{summary}");
    assert!(
        ratio("max_acceleration_ratio") > 0.99,
        "the step is taken at ā: {summary}"
    );
    // The same from out.csv alone: joint speeds by finite differences, under π rad/s (the URDF's).
    let csv = std::fs::read_to_string(&out_csv).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').filter_map(|x| x.parse().ok()).collect())
        .collect();
    let column = csv
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "limited")
        .unwrap();
    let limited: usize = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(column).unwrap().parse::<usize>().unwrap())
        .filter(|&n| n > 0)
        .count();
    assert_eq!(limited as u64, summary["limited_ticks"].as_u64().unwrap());
    assert!(limited > 0);
    for w in rows.windows(2) {
        let dt = w[1][0] - w[0][0];
        for j in 1..=6 {
            let v = (w[1][j] - w[0][j]) / dt;
            assert!(
                v.abs() <= std::f64::consts::PI * (1.0 + 1e-6),
                "t = {}: {v} rad/s",
                w[1][0]
            );
        }
    }
}

#[test]
fn track_writes_the_documented_csv() {
    let dir = TempDir::new("cli-csv");
    let out_csv = dir.join("out.csv");
    let summary = track_ur5(Path::new("config/examples/ur5_circle.csv"), &out_csv);
    assert_eq!(summary["rows"], 300);
    assert_eq!(summary["exceedances"], 0);
    let csv = std::fs::read_to_string(&out_csv).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,q0,q1,q2,q3,q4,q5,solve_us,iterations,status,evaluations,limited,self_distance,\
         world_distance,distance_limited"
    );
    assert_eq!(lines.count(), 300);

    // A malformed goal file names its line; a NaN goal row is rejected, not fatal.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,x\n0,1,2\n").unwrap();
    let out = track(&bad, &out_csv, &[]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("line 2"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let nan = dir.join("nan.csv");
    std::fs::write(
        &nan,
        GOALS_HEADER.to_owned()
            + "0,0.4869,0.10915,0.431859,-0.7071067811865476,0.7071067811865475,0,0,0,0,0,0,0,inf\n\
         0.033333,NaN,0.10915,0.431859,-0.7071067811865476,0.7071067811865475,0,0,0,0,0,0,0,inf\n\
         0.066667,0.4869,0.10915,0.431859,-0.7071067811865476,0.7071067811865475,0,0,0,0,0,0,0,inf\n",
    )
    .unwrap();
    let out = track(&nan, &out_csv, &[]);
    assert_succeeded(&out);
    let csv = std::fs::read_to_string(&out_csv).unwrap();
    let statuses: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(9).unwrap())
        .collect();
    assert_eq!(statuses[1], "rejected");
    assert!(String::from_utf8_lossy(&out.stderr).contains("non-finite"));
    std::fs::remove_dir_all(dir.path()).unwrap();
}

#[test]
fn serve_refuses_bad_arguments_and_configs_with_clear_errors() {
    let dir = TempDir::new("cli-serve");
    let bad = dir.join("server.toml");
    std::fs::write(&bad, "budget_us = 10\n").unwrap();
    for (args, needle) in [
        (
            vec!["serve", "--prefix", "has space"],
            "--prefix \"has space\"",
        ),
        (vec!["serve", "--wait", "sometimes"], "--wait"),
        (
            vec!["serve", "--config", bad.to_str().unwrap()],
            "server.toml: `budget_us` = 10",
        ),
        (
            vec!["serve", "--config", "/nonexistent/server.toml"],
            "/nonexistent/server.toml",
        ),
    ] {
        let out = rangedik(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} ran");
        assert!(
            stderr.contains(needle),
            "{args:?}: `{stderr}` lacks `{needle}`"
        );
    }
}

#[test]
fn track_keeps_the_distance_limits_into_the_body_and_at_a_world_file() {
    // The tool asked (position exact, rotation free) from its start into the UR5's own
    // shoulder, at 1 kHz, past a sphere of a world file: every output row keeps both limits.
    let dir = TempDir::new("cli-limits");
    let (start, inside) = ([0.4869, 0.10915, 0.431859], [-0.1, 0.1, 0.1]);
    let mut goals = String::from(GOALS_HEADER);
    for k in 0..1500 {
        let s = (k as f64 / 1000.0).min(1.0);
        let p: Vec<f64> = (0..3)
            .map(|i| start[i] + (inside[i] - start[i]) * s)
            .collect();
        goals += &format!(
            "{:.6},{},{},{},0,0,0,1,0,0,0,inf,inf,inf\n",
            k as f64 * 0.001,
            p[0],
            p[1],
            p[2]
        );
    }
    let (goals_csv, out_csv, world) = (
        dir.join("into_body.csv"),
        dir.join("out.csv"),
        dir.join("world.toml"),
    );
    std::fs::write(&goals_csv, goals).unwrap();
    std::fs::write(
        &world,
        "min_distance = 0.03\n[[obstacle]]\nid = \"ball\"\nshape = \"sphere\"\n\
         position = [0.25, 0.2, 0.3]\nradius = 0.05\n",
    )
    .unwrap();
    let run_track = || {
        track(
            &goals_csv,
            &out_csv,
            &["--world", world.to_str().unwrap(), "--json"],
        )
    };
    let run = run_track();
    assert_succeeded(&run);
    let summary: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let csv = std::fs::read_to_string(&out_csv).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (own, obstacle, limited) = (
        column("self_distance"),
        column("world_distance"),
        column("distance_limited"),
    );
    let (mut closest_self, mut closest_world, mut limited_rows) = (f64::INFINITY, f64::INFINITY, 0);
    for line in csv.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let (d_self, d_world): (f64, f64) = (
            cells[own].parse().unwrap(),
            cells[obstacle].parse().unwrap(),
        );
        assert!(d_self >= 0.02 - 1e-6, "{line}");
        assert!(d_world >= 0.03 - 1e-6, "{line}");
        closest_self = closest_self.min(d_self);
        closest_world = closest_world.min(d_world);
        limited_rows += usize::from(cells[limited] == "1");
    }
    println!("track: closest self {closest_self:.5} m, world {closest_world:.5} m, {limited_rows} rows limited");
    assert!(
        limited_rows > 100,
        "the limits acted at {limited_rows} rows"
    );
    assert_eq!(summary["distance_limited_ticks"], limited_rows);
    assert!((summary["self_distance_min"].as_f64().unwrap() - closest_self).abs() < 1e-6);
    assert_eq!(summary["too_close_ticks"], 0);

    // A world file around the base is refused, naming it.
    std::fs::write(
        &world,
        "[[obstacle]]\nid = \"pillar\"\nshape = \"sphere\"\nposition = [0.0, 0.0, 0.05]\n\
         radius = 0.08\n",
    )
    .unwrap();
    let run = run_track();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(
        stderr.contains("pillar") && stderr.contains("base_link"),
        "{stderr}"
    );
}
