//! Robot config files: the shipped ones load, bad ones fail naming file, key and value.

mod common;

use common::{root, ROBOTS};
use rangedik_core::robot::{ConfigError, Robot};

fn load_str(text: &str) -> Result<Robot, ConfigError> {
    let urdf = std::fs::read_to_string(root().join("config/robots/ur5.urdf")).unwrap();
    Robot::from_toml_str(text, "test.toml", |_| Ok(urdf))
}

const GOOD: &str = r#"
name = "ur5"
urdf = "ur5.urdf"
base_link = "base_link"
ee_links = ["tool0"]
"#;

#[test]
fn shipped_robots_load_with_capsules_and_pairs() {
    for name in ROBOTS {
        let robot = common::robot(name);
        assert_eq!(robot.name, name);
        assert!(
            robot.self_collision.capsules.len() >= 7,
            "{name}: {} capsules",
            robot.self_collision.capsules.len()
        );
        assert!(!robot.self_collision.pairs.is_empty());
        // Adjacent links are never checked.
        for (a, b) in robot.collision_pair_names() {
            assert_ne!(a, b);
        }
    }
    let builtin = Robot::builtin_ur5();
    assert_eq!(builtin.model.dof(), 6);
    assert_eq!(
        builtin.self_collision.pairs,
        common::robot("ur5").self_collision.pairs
    );
}

#[test]
fn bad_values_name_the_key() {
    assert!(load_str(GOOD).is_ok());
    let cases = [
        (format!("{GOOD}q0 = [0.0, 1.0]"), "`q0`"),
        (format!("{GOOD}q0 = [0.0, 0.0, 9.0, 0.0, 0.0, 0.0]"), "elbow_joint"),
        (format!("{GOOD}acceleration_limits = [1.0, -1.0, 1.0, 1.0, 1.0, 1.0]"), "`acceleration_limits`"),
        (format!("{GOOD}[[capsule]]\nlink = \"nope\"\nstart = [0,0,0]\nend = [0,0,1]\nradius = 0.1"), "`capsule.link` = \"nope\""),
        (format!("{GOOD}[[capsule]]\nlink = \"forearm_link\"\nstart = [0,0,0]\nend = [0,0,1]\nradius = -0.1"), "positive radius"),
        (format!("{GOOD}[tasks.weights]\nposition = -1.0"), "`tasks.weights.position`"),
        (format!("{GOOD}[tasks.losses.jerk]\nn = 3"), "`tasks.losses.jerk`"),
        (format!("{GOOD}[solver]\nmax_iterations = 0"), "`solver.max_iterations`"),
        (format!("{GOOD}colour = \"red\""), "unknown field `colour`"),
        (format!("{GOOD}[tasks.weights]\nposiiton = 1.0"), "unknown field `posiiton`"),
        (GOOD.replace("tool0", "tool9"), "`tool9`"),
    ];
    for (text, needle) in cases {
        let err = load_str(&text).unwrap_err().to_string();
        assert!(
            err.starts_with("test.toml"),
            "error does not name the file: {err}"
        );
        assert!(
            err.contains(needle),
            "error `{err}` does not contain `{needle}`"
        );
    }
    let err = Robot::load(&root().join("config/robots/missing.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.toml"), "{err}");
}
