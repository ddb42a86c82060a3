//! Robot config files: the shipped ones load, bad ones fail naming file, key and value.

mod common;

use std::collections::{BTreeMap, BTreeSet};

use common::{root, ROBOTS};
use rangedik_core::robot::{ConfigError, Robot};

/// The self-collision pairs of a shipped robot, worked out from its URDF and TOML alone (not
/// through the model): every two capsule links except adjacent ones (one is the other's nearest
/// capsule-carrying ancestor), rigidly attached ones (the same moving joints between them and the
/// base) and the skipped pairs.
fn expected_pairs(name: &str) -> BTreeSet<(String, String)> {
    let dir = root().join("config/robots");
    let config: toml::Value =
        toml::from_str(&std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap())
            .unwrap();
    let urdf = urdf_rs::read_file(dir.join(config["urdf"].as_str().unwrap())).unwrap();
    // child link → (parent link, whether the joint moves).
    let parent: BTreeMap<String, (String, bool)> = urdf
        .joints
        .iter()
        .map(|j| {
            let moves = !matches!(j.joint_type, urdf_rs::JointType::Fixed);
            (j.child.link.clone(), (j.parent.link.clone(), moves))
        })
        .collect();
    let links: Vec<String> = config["capsule"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["link"].as_str().unwrap().to_owned())
        .collect();
    let ancestors = |link: &str| {
        let mut out = Vec::new();
        let mut at = link.to_owned();
        while let Some((p, moves)) = parent.get(&at) {
            out.push((p.clone(), *moves));
            at = p.clone();
        }
        out
    };
    let nearest_capsule_ancestor = |link: &str| {
        ancestors(link)
            .into_iter()
            .map(|(p, _)| p)
            .find(|p| links.contains(p))
    };
    let moving_joints = |link: &str| {
        let mut at = link.to_owned();
        let mut joints = BTreeSet::new();
        while let Some((p, moves)) = parent.get(&at) {
            if *moves {
                joints.insert(at.clone()); // the joint into `at`, named by its child link
            }
            at = p.clone();
        }
        joints
    };
    let skipped: BTreeSet<(String, String)> = config["self_collision"]["skip_pairs"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|p| {
            let (a, b) = (p[0].as_str().unwrap(), p[1].as_str().unwrap());
            [(a.to_owned(), b.to_owned()), (b.to_owned(), a.to_owned())]
        })
        .collect();
    let mut pairs = BTreeSet::new();
    for (i, a) in links.iter().enumerate() {
        for b in &links[i + 1..] {
            let adjacent = nearest_capsule_ancestor(a).as_ref() == Some(b)
                || nearest_capsule_ancestor(b).as_ref() == Some(a);
            let rigid = moving_joints(a) == moving_joints(b);
            if !adjacent && !rigid && !skipped.contains(&(a.clone(), b.clone())) {
                pairs.insert((a.clone(), b.clone()));
            }
        }
    }
    pairs
}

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
        assert_eq!(
            robot
                .collision_pair_names()
                .into_iter()
                .collect::<BTreeSet<_>>(),
            expected_pairs(name),
            "{name}: checked pairs"
        );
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
