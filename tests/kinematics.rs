//! Forward kinematics, Jacobians and manipulability against pinocchio fixtures
//! (`tools/gen_fk_fixtures.py`), to 1e-9.

mod common;

use common::{assert_nearly_equal, root};
use nalgebra::UnitQuaternion;
use rangedik_core::kinematics::{Jacobian, KinematicState};
use rangedik_core::model::RobotModel;
use rangedik_core::tasks::manipulability::{chain_manipulability, manipulability};
use serde::Deserialize;

#[derive(Deserialize)]
struct Fixture {
    generator: String,
    urdf: String,
    base_link: String,
    ee_link: String,
    joint_names: Vec<String>,
    manipulability_kind: Option<String>,
    samples: Vec<Sample>,
}

#[derive(Deserialize)]
struct Sample {
    q: Vec<f64>,
    position: [f64; 3],
    quaternion: [f64; 4],
    jacobian: Vec<Vec<f64>>,
    manipulability: f64,
}

/// Checks one fixture file; the model is built with all of `ees` (to test shared-joint chains).
fn check_fixture(file: &str, ees: &[&str]) {
    let text = std::fs::read_to_string(root().join("tests/fixtures").join(file)).unwrap();
    let fx: Fixture = serde_json::from_str(&text).unwrap();
    assert!(
        fx.generator.starts_with("pinocchio"),
        "{file} was not made by pinocchio"
    );
    let urdf = std::fs::read_to_string(root().join(&fx.urdf)).unwrap();
    let model = RobotModel::from_urdf_str(&urdf, &fx.base_link, ees).unwrap();
    let chain_index = ees.iter().position(|e| *e == fx.ee_link).unwrap();
    let chain = &model.chains[chain_index];
    let names: Vec<&str> = chain
        .vars
        .iter()
        .map(|&v| model.vars[v].name.as_str())
        .collect();
    assert_eq!(names, fx.joint_names, "{file}: chain joints");
    assert!(fx.samples.len() >= 20, "{file}: too few samples");

    let mut kin = KinematicState::new(&model);
    let mut jac = Jacobian::zeros();
    for (s, sample) in fx.samples.iter().enumerate() {
        // Joints of other chains stay at 0: they must not affect this chain.
        let mut q = vec![0.0; model.dof()];
        for (&v, &x) in chain.vars.iter().zip(&sample.q) {
            q[v] = x;
        }
        kin.update(&model, &q);
        let label = |what: &str| format!("{file} sample {s}: {what}");
        let pose = kin.pose(chain.ee_link);
        for i in 0..3 {
            assert_nearly_equal(
                sample.position[i],
                pose.translation.vector[i],
                0.0,
                1e-9,
                &label("position"),
            );
        }
        let [x, y, z, w] = sample.quaternion;
        let expected = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        assert!(
            expected.angle_to(&pose.rotation) < 1e-9,
            "{}",
            label("rotation")
        );
        kin.jacobian(&model, chain.ee_link, &mut jac);
        for r in 0..6 {
            for (c, &v) in chain.vars.iter().enumerate() {
                assert_nearly_equal(
                    sample.jacobian[r][c],
                    jac[(r, v)],
                    0.0,
                    1e-9,
                    &label(&format!("J[{r}][{c}]")),
                );
            }
        }
        // Columns of joints off the chain are zero.
        for v in 0..model.dof() {
            if !chain.vars.contains(&v) {
                assert!(jac.column(v).norm() == 0.0, "{}", label("off-chain column"));
            }
        }
        // The fixture says which measure pinocchio's side computed; ours picks by the chain.
        assert_eq!(
            fx.manipulability_kind.as_deref() == Some("JtJ"),
            chain.vars.len() < 6,
            "{}",
            label("manipulability kind")
        );
        let m = chain_manipulability(&jac, chain);
        if chain.vars.len() >= 6 {
            let full = manipulability(&jac);
            assert!(
                (m - full).abs() <= 1e-12 * full.max(1e-300),
                "{m} vs {full}"
            );
        }
        assert_nearly_equal(
            sample.manipulability,
            m,
            1e-9,
            1e-9,
            &label("manipulability"),
        );
    }
}

#[test]
fn ur5_matches_pinocchio() {
    check_fixture("fk_ur5.json", &["tool0"]);
}

#[test]
fn sawyer_matches_pinocchio() {
    check_fixture("fk_sawyer.json", &["right_hand"]);
}

#[test]
fn panda_matches_pinocchio() {
    check_fixture("fk_panda.json", &["panda_link8"]);
}

#[test]
fn third_party_arm_with_shared_torso_matches_pinocchio() {
    // Prismatic lift, continuous torso, un-normalised axes, two chains sharing two joints.
    check_fixture("fk_third_party_left.json", &["left_tool", "right_tool"]);
    check_fixture("fk_third_party_right.json", &["left_tool", "right_tool"]);
}

#[test]
fn shipped_robots_hit_the_published_reference_poses() {
    // ROBOT_FACTS.md: independent of the fixtures.
    type Case = (
        &'static str,
        &'static str,
        &'static str,
        Vec<f64>,
        [f64; 3],
        f64,
    );
    let cases: [Case; 3] = [
        (
            "config/robots/ur5.urdf",
            "base_link",
            "tool0",
            vec![
                0.0,
                -std::f64::consts::FRAC_PI_2,
                std::f64::consts::FRAC_PI_2,
                -std::f64::consts::FRAC_PI_2,
                -std::f64::consts::FRAC_PI_2,
                0.0,
            ],
            [0.4869, 0.10915, 0.431859],
            1e-6,
        ),
        (
            "config/robots/sawyer.urdf",
            "base_link",
            "right_hand",
            vec![0.0; 7],
            [1.0155, 0.1603, 0.3170],
            1e-4,
        ),
        (
            "config/robots/panda.urdf",
            "panda_link0",
            "panda_link8",
            vec![0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0],
            [0.5477, 0.0, 0.6515],
            1e-4,
        ),
    ];
    for (urdf, base, ee, q, p, tol) in cases {
        let text = std::fs::read_to_string(root().join(urdf)).unwrap();
        let model = RobotModel::from_urdf_str(&text, base, &[ee]).unwrap();
        let mut kin = KinematicState::new(&model);
        kin.update(&model, &q);
        let got = kin.pose(model.chains[0].ee_link).translation.vector;
        for i in 0..3 {
            assert_nearly_equal(
                p[i],
                got[i],
                0.0,
                tol,
                &format!("{urdf} reference position"),
            );
        }
    }
}

#[test]
fn model_errors_are_clear() {
    let text = std::fs::read_to_string(root().join("config/robots/ur5.urdf")).unwrap();
    let err = RobotModel::from_urdf_str(&text, "base_link", &["nope"]).unwrap_err();
    assert!(err.to_string().contains("`nope`"), "{err}");
    let err = RobotModel::from_urdf_str(&text, "tool0", &["base_link"]).unwrap_err();
    assert!(err.to_string().contains("not below base link"), "{err}");
    let err = RobotModel::from_urdf_str("<robot", "a", &["b"]).unwrap_err();
    assert!(err.to_string().contains("cannot parse URDF"), "{err}");
}
