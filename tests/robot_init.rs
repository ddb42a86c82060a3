//! `rangedik robot init` on a URDF written by the test: a 4-joint arm (one continuous) with a
//! cylinder, a box, a binary STL mesh found through `package://`, a sphere, and a capsule on a
//! tool frame fixed below the last joint. The config it writes must load as the daemon loads
//! it, its capsules must hold the geometry (checked here on the true surfaces, not on the points
//! the fitting saw), q0 must be clear, and `track` must follow a circle with it. Bad input gets
//! an error naming what is wrong, and no config.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::{Point3, Vector3};
use rangedik_core::robot::Robot;

const URDF: &str = r#"<?xml version="1.0"?>
<robot name="testarm">
  <link name="base"><collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.08" length="0.1"/></geometry></collision></link>
  <link name="shoulder"><collision><origin xyz="0 0 0.1"/><geometry><box size="0.1 0.1 0.2"/></geometry></collision></link>
  <link name="upper"><collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.04" length="0.4"/></geometry></collision></link>
  <link name="forearm"><collision><origin xyz="0 0 0.01" rpy="0 0 0.3"/><geometry><mesh filename="package://testpkg/meshes/forearm.stl" scale="1 1 2"/></geometry></collision></link>
  <link name="wrist"><collision><geometry><sphere radius="0.04"/></geometry></collision></link>
  <link name="tool"><collision><origin xyz="0 0 0.05"/><geometry><capsule radius="0.02" length="0.06"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="shoulder"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="10"/></joint>
  <joint name="j2" type="revolute"><parent link="shoulder"/><child link="upper"/><origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="2" effort="10"/></joint>
  <joint name="j3" type="revolute"><parent link="upper"/><child link="forearm"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" velocity="2" effort="10"/></joint>
  <joint name="j4" type="continuous"><parent link="forearm"/><child link="wrist"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit velocity="3" effort="10"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="wrist"/><child link="tool"/><origin xyz="0 0 0.04"/></joint>
</robot>
"#;

/// The STL's box: x, y in ±0.03, z in [0, 0.15] (scaled ×2 in z by the URDF).
const MESH_BOX: [f64; 6] = [-0.03, 0.03, -0.03, 0.03, 0.0, 0.15];

fn binary_stl(b: [f64; 6]) -> Vec<u8> {
    let v: Vec<[f32; 3]> = [b[0], b[1]]
        .iter()
        .flat_map(|&x| {
            [b[2], b[3]].into_iter().flat_map(move |y| {
                [b[4], b[5]]
                    .into_iter()
                    .map(move |z| [x as f32, y as f32, z as f32])
            })
        })
        .collect();
    let faces = [
        (0, 1, 3),
        (0, 3, 2),
        (4, 6, 7),
        (4, 7, 5),
        (0, 4, 5),
        (0, 5, 1),
        (2, 3, 7),
        (2, 7, 6),
        (0, 2, 6),
        (0, 6, 4),
        (1, 5, 7),
        (1, 7, 3),
    ];
    let mut out = vec![0u8; 80];
    out.extend_from_slice(&(faces.len() as u32).to_le_bytes());
    for (a, b, c) in faces {
        out.extend_from_slice(&[0u8; 12]);
        for p in [v[a], v[b], v[c]] {
            for x in p {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

/// A scratch folder with the URDF (as given) and the package with its mesh.
fn scene(urdf: &str, mesh: Option<Vec<u8>>) -> (tempdir::Dir, PathBuf) {
    let dir = tempdir::Dir::new();
    std::fs::create_dir_all(dir.path().join("testpkg/meshes")).unwrap();
    if let Some(mesh) = mesh {
        std::fs::write(dir.path().join("testpkg/meshes/forearm.stl"), mesh).unwrap();
    }
    let path = dir.path().join("arm.urdf");
    std::fs::write(&path, urdf).unwrap();
    (dir, path)
}

mod tempdir {
    use std::path::{Path, PathBuf};

    /// A folder removed when dropped.
    pub struct Dir(PathBuf);

    impl Dir {
        pub fn new() -> Self {
            use std::sync::atomic::{AtomicUsize, Ordering};
            static N: AtomicUsize = AtomicUsize::new(0);
            let p = std::env::temp_dir().join(format!(
                "rangedik-init-{}-{}",
                std::process::id(),
                N.fetch_add(1, Ordering::Relaxed)
            ));
            std::fs::create_dir_all(&p).unwrap();
            Self(p)
        }

        pub fn path(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for Dir {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

fn init(dir: &Path, urdf: &Path, extra: &[&str]) -> (std::process::Output, PathBuf) {
    let out = dir.join("arm.toml");
    let output = Command::new(env!("CARGO_BIN_EXE_rangedik"))
        .arg("robot")
        .arg("init")
        .arg(urdf)
        .arg("--out")
        .arg(&out)
        .arg("--package")
        .arg(format!("testpkg={}", dir.join("testpkg").display()))
        .args(["--samples", "2000"])
        .args(extra)
        .output()
        .unwrap();
    (output, out)
}

fn distance_to_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let t = if ab.norm_squared() > 0.0 {
        ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// Dense points on the true surfaces, in the frame of the link that carries each group's
/// capsule (the tool's geometry in the wrist's frame: the fixed joint's 0.04 m).
fn true_surfaces() -> Vec<(&'static str, Vec<Point3<f64>>)> {
    let circle = |r: f64, z: f64, n: usize| -> Vec<Point3<f64>> {
        (0..n)
            .map(|k| {
                let phi = 2.0 * PI * k as f64 / n as f64;
                Point3::new(r * phi.cos(), r * phi.sin(), z)
            })
            .collect()
    };
    let sphere = |r: f64, c: Vector3<f64>| -> Vec<Point3<f64>> {
        let mut out = Vec::new();
        for i in 0..=90 {
            let theta = PI * f64::from(i) / 90.0;
            for k in 0..180 {
                let phi = 2.0 * PI * f64::from(k) / 180.0;
                let v = Vector3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                out.push(Point3::from(c + v * r));
            }
        }
        out
    };
    let mut base = circle(0.08, 0.0, 720);
    base.extend(circle(0.08, 0.1, 720));
    let mut shoulder = Vec::new();
    for x in [-0.05, 0.05] {
        for y in [-0.05, 0.05] {
            for z in [0.0, 0.2] {
                shoulder.push(Point3::new(x, y, z));
            }
        }
    }
    let mut upper = circle(0.04, 0.0, 720);
    upper.extend(circle(0.04, 0.4, 720));
    let (c, s) = (0.3f64.cos(), 0.3f64.sin());
    let mut forearm = Vec::new();
    for x in [MESH_BOX[0], MESH_BOX[1]] {
        for y in [MESH_BOX[2], MESH_BOX[3]] {
            for z in [MESH_BOX[4], MESH_BOX[5]] {
                // scale (1, 1, 2), then the origin: yaw 0.3, up 0.01.
                let (x, y, z) = (x, y, 2.0 * z);
                forearm.push(Point3::new(c * x - s * y, s * x + c * y, z + 0.01));
            }
        }
    }
    let mut wrist = sphere(0.04, Vector3::zeros());
    wrist.extend(sphere(0.02, Vector3::new(0.0, 0.0, 0.04 + 0.05 - 0.03)));
    wrist.extend(sphere(0.02, Vector3::new(0.0, 0.0, 0.04 + 0.05 + 0.03)));
    vec![
        ("base", base),
        ("shoulder", shoulder),
        ("upper", upper),
        ("forearm", forearm),
        ("wrist", wrist),
    ]
}

/// Runs `rangedik track` with `config` over the tool positions `points` (30 Hz) at the fixed
/// orientation `q` (x, y, z, w), rotation tolerance `rotation` (`0` exact, `inf` free); the
/// summary.
fn track_points(
    config: &Path,
    dir: &Path,
    points: &[(f64, f64, f64)],
    q: &nalgebra::Vector4<f64>,
    rotation: &str,
) -> serde_json::Value {
    let mut csv = String::from("t,x,y,z,qx,qy,qz,qw,tol_x,tol_y,tol_z,tol_rx,tol_ry,tol_rz\n");
    for (k, (x, y, z)) in points.iter().enumerate() {
        let t = k as f64 / 30.0;
        let r = rotation;
        csv.push_str(&format!(
            "{t},{x},{y},{z},{},{},{},{},0,0,0,{r},{r},{r}\n",
            q.x, q.y, q.z, q.w
        ));
    }
    let goals = dir.join("circle.csv");
    std::fs::write(&goals, csv).unwrap();
    let track = Command::new(env!("CARGO_BIN_EXE_rangedik"))
        .args(["track", "--robot"])
        .arg(config)
        .arg("--goals")
        .arg(&goals)
        .arg("--out")
        .arg(dir.join("answers.csv"))
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        track.status.success(),
        "{}: {}",
        config.display(),
        String::from_utf8_lossy(&track.stderr)
    );
    serde_json::from_slice(&track.stdout).unwrap()
}

#[test]
fn init_writes_a_config_whose_capsules_hold_the_geometry_and_that_tracks() {
    let (dir, urdf) = scene(URDF, Some(binary_stl(MESH_BOX)));
    let (output, out) = init(dir.path(), &urdf, &[]);
    let log = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "robot init failed: {log}");
    let text = std::fs::read_to_string(&out).unwrap();
    eprintln!("{log}\n{text}");

    let robot = Robot::load(&out).expect("the written config loads");
    assert_eq!(robot.model.dof(), 4);
    // Every point of the true surfaces inside one of its group's capsules.
    let capsules = &robot.self_collision.capsules;
    for (link, points) in true_surfaces() {
        let index = robot.model.link_index(link).unwrap();
        let own: Vec<_> = capsules.iter().filter(|c| c.link == index).collect();
        assert!(!own.is_empty(), "no capsule on {link}");
        let worst = points
            .iter()
            .map(|p| {
                own.iter()
                    .map(|c| distance_to_segment(p, &c.start, &c.end) - c.radius)
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            worst <= 1e-9,
            "{link}: a point {:.3} mm outside its capsules",
            worst * 1e3
        );
    }
    // The wrist's ball with the tool's two small balls 6 and 12 cm out: one capsule around all
    // three would be 4 cm thick for 12 cm; two (the ball, the tool) are much smaller.
    let wrist = robot.model.link_index("wrist").unwrap();
    let on_wrist: Vec<_> = capsules.iter().filter(|c| c.link == wrist).collect();
    assert_eq!(on_wrist.len(), 2, "the wrist group's capsules");
    assert!(
        text.contains("2 capsules:"),
        "the config says why two capsules"
    );
    assert!(
        capsules
            .iter()
            .all(|c| robot.model.links[c.link].name != "tool"),
        "the tool is the wrist's group"
    );

    // q0 is clear: a reset there is not refused.
    let mut generator = robot.motion_generator();
    generator
        .reset(&robot.q0)
        .expect("q0 keeps every checked pair min_distance apart");

    // `track` follows a 3 cm circle around the tool's position at q0 (position exact, rotation
    // free: 4 joints).
    let mut kin = rangedik_core::kinematics::KinematicState::new(&robot.model);
    kin.update(&robot.model, &robot.q0);
    let chain = &robot.model.chains[0];
    let tool = kin.pose(chain.ee_link);
    let p = tool.translation.vector;
    let q = tool.rotation.coords;
    let points: Vec<(f64, f64, f64)> = (0..90)
        .map(|k| {
            let phi = 2.0 * PI * f64::from(k) / 90.0;
            (p.x + 0.03 * (phi.cos() - 1.0), p.y + 0.03 * phi.sin(), p.z)
        })
        .collect();
    let summary = track_points(&out, dir.path(), &points, &q, "inf");
    let worst = summary["strict_position_max"].as_f64().unwrap();
    eprintln!("circle: strict position error max {worst:.2e} m");
    assert!(worst < 1e-3, "the circle is followed within {worst} m");
}

#[test]
fn check_reports_the_fit_and_fails_on_a_link_without_a_capsule() {
    let (dir, urdf) = scene(URDF, Some(binary_stl(MESH_BOX)));
    let (output, out) = init(dir.path(), &urdf, &[]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let check = |config: &Path| {
        Command::new(env!("CARGO_BIN_EXE_rangedik"))
            .args(["robot", "check"])
            .arg(config)
            .arg("--package")
            .arg(format!("testpkg={}", dir.path().join("testpkg").display()))
            .output()
            .unwrap()
    };
    let ok = check(&out);
    let text = String::from_utf8_lossy(&ok.stdout);
    // The picture: three views, each with every capsule and every link's outline.
    let picture = dir.path().join("arm.svg");
    let drawn = Command::new(env!("CARGO_BIN_EXE_rangedik"))
        .args(["robot", "check"])
        .arg(&out)
        .arg("--package")
        .arg(format!("testpkg={}", dir.path().join("testpkg").display()))
        .arg("--svg")
        .arg(&picture)
        .output()
        .unwrap();
    assert!(drawn.status.success());
    let svg = std::fs::read_to_string(&picture).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<g class=\"view\">").count(), 3);
    assert_eq!(
        svg.matches("class=\"capsule\"").count(),
        3 * 6,
        "6 capsules (the wrist group's two) in 3 views"
    );
    assert_eq!(
        svg.matches("class=\"geometry\"").count(),
        3 * 6,
        "6 links with geometry"
    );
    eprintln!("{text}");
    assert!(
        ok.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    for link in ["base", "shoulder", "upper", "forearm", "wrist", "tool"] {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(link) && l.contains(" mm "))
            .unwrap_or_else(|| panic!("no fit line for {link}"));
        assert!(line.contains("(all inside)"), "{line}");
    }
    assert!(text.lines().any(|l| l.starts_with("q0 ")), "{text}");
    // Without the last group's capsules (the wrist's two), the wrist and the tool have geometry
    // that no capsule holds.
    let config = std::fs::read_to_string(&out).unwrap();
    let cut = config.rfind("\n# ").unwrap();
    let broken = dir.path().join("broken.toml");
    std::fs::write(&broken, &config[..cut]).unwrap();
    let bad = check(&broken);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success());
    assert!(
        err.contains("link wrist has collision geometry but no capsule holds it"),
        "{err}"
    );
    assert!(err.contains("link tool"), "{err}");
}

#[test]
fn bad_descriptions_are_errors_naming_what_is_wrong_and_write_nothing() {
    let line_mesh = {
        // Every vertex on one line: no solid.
        let mut stl = vec![0u8; 80];
        stl.extend_from_slice(&1u32.to_le_bytes());
        stl.extend_from_slice(&[0u8; 12]);
        for z in [0.0f32, 0.1, 0.2] {
            for x in [0.0f32, 0.0, z] {
                stl.extend_from_slice(&x.to_le_bytes());
            }
        }
        stl.extend_from_slice(&[0, 0]);
        stl
    };
    /// What is wrong, the URDF, the mesh, extra arguments, what the error must say.
    type Case<'a> = (&'a str, String, Option<Vec<u8>>, Vec<&'a str>, &'a str);
    let cases: Vec<Case> = vec![
        (
            "a missing mesh",
            URDF.into(),
            None,
            vec![],
            "link forearm: mesh package://testpkg/meshes/forearm.stl: not found",
        ),
        (
            "a degenerate mesh",
            URDF.into(),
            Some(line_mesh),
            vec![],
            "link forearm: no capsule fits",
        ),
        (
            "an unknown tip",
            URDF.into(),
            Some(binary_stl(MESH_BOX)),
            vec!["--tip", "nowhere"],
            "nowhere",
        ),
        ("not a URDF", "<robot".into(), None, vec![], "arm.urdf"),
        (
            "NaN in an origin",
            URDF.replace(
                r#"<origin xyz="0 0 0.2"/><geometry><cylinder radius="0.04""#,
                r#"<origin xyz="0 NaN 0.2"/><geometry><cylinder radius="0.04""#,
            ),
            Some(binary_stl(MESH_BOX)),
            vec![],
            "link upper",
        ),
    ];
    for (what, urdf_text, mesh, extra, expected) in cases {
        let (dir, urdf) = scene(&urdf_text, mesh);
        let (output, out) = init(dir.path(), &urdf, &extra);
        let log = String::from_utf8_lossy(&output.stderr);
        assert!(!output.status.success(), "{what}: accepted");
        assert!(
            log.contains(expected),
            "{what}: `{log}` does not say `{expected}`"
        );
        assert!(!log.contains("panicked"), "{what}: {log}");
        assert!(!out.exists(), "{what}: a config was written");
    }
}

/// An SRDF disabling base/forearm (two links apart, checked without it), naming a link the
/// URDF does not have, and one malformed.
const SRDF: &str = r#"<?xml version="1.0"?>
<robot name="testarm">
  <disable_collisions link1="forearm" link2="base" reason="User"/>
  <disable_collisions link1="base" link2="gripper" reason="Never"/>
</robot>
"#;

#[test]
fn srdf_pairs_are_skipped_with_their_reason() {
    let (dir, urdf) = scene(URDF, Some(binary_stl(MESH_BOX)));
    let (plain, out) = init(dir.path(), &urdf, &[]);
    assert!(plain.status.success());
    let without = Robot::load(&out).unwrap();
    let pair = |robot: &Robot, a: &str, b: &str| {
        let (a, b) = (
            robot.model.link_index(a).unwrap(),
            robot.model.link_index(b).unwrap(),
        );
        robot.self_collision.pairs.iter().any(|&(i, j)| {
            let (i, j) = (
                robot.self_collision.capsules[i].link,
                robot.self_collision.capsules[j].link,
            );
            (i, j) == (a, b) || (i, j) == (b, a)
        })
    };
    assert!(
        pair(&without, "base", "forearm"),
        "checked without the SRDF"
    );

    let srdf = dir.path().join("arm.srdf");
    std::fs::write(&srdf, SRDF).unwrap();
    let srdf_arg = srdf.display().to_string();
    let (output, out) = init(dir.path(), &urdf, &["--srdf", &srdf_arg]);
    let log = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{log}");
    assert!(
        log.contains("1 of the SRDF's disabled pairs name a link without a capsule"),
        "{log}"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("#  - base / forearm: srdf: disabled there (User"),
        "{text}"
    );
    let with = Robot::load(&out).unwrap();
    assert!(!pair(&with, "base", "forearm"), "skipped with the SRDF");
    assert_eq!(
        with.self_collision.pairs.len() + 1,
        without.self_collision.pairs.len(),
        "nothing else changed"
    );

    std::fs::write(&srdf, SRDF.replace(r#" link2="base""#, "")).unwrap();
    std::fs::remove_file(&out).unwrap();
    let (bad, out) = init(dir.path(), &urdf, &["--srdf", &srdf_arg]);
    let log = String::from_utf8_lossy(&bad.stderr);
    assert!(!bad.status.success());
    assert!(
        log.contains("arm.srdf") && log.contains("without link2"),
        "{log}"
    );
    assert!(!out.exists());
}

#[test]
fn visual_geometry_stands_in_for_a_missing_mesh_only_when_asked() {
    // The forearm's collision mesh is missing; its visual is a box.
    let urdf_text = URDF.replace(
        r#"<link name="forearm"><collision>"#,
        r#"<link name="forearm"><visual><origin xyz="0 0 0.15"/><geometry><box size="0.06 0.06 0.3"/></geometry></visual><collision>"#,
    );
    let (dir, urdf) = scene(&urdf_text, None);
    let (refused, out) = init(dir.path(), &urdf, &[]);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr)
        .contains("link forearm: mesh package://testpkg/meshes/forearm.stl: not found"));
    assert!(!out.exists());

    let (output, out) = init(dir.path(), &urdf, &["--visual-fallback"]);
    let log = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{log}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("# REVIEW: forearm's VISUAL geometry is used (its collision geometry: mesh package://testpkg/meshes/forearm.stl: not found"),
        "{text}"
    );
    let robot = Robot::load(&out).unwrap();
    let forearm = robot.model.link_index("forearm").unwrap();
    let capsule = robot
        .self_collision
        .capsules
        .iter()
        .find(|c| c.link == forearm)
        .expect("a capsule on the forearm");
    for x in [-0.03, 0.03] {
        for y in [-0.03, 0.03] {
            for z in [0.0, 0.3] {
                let corner = Point3::new(x, y, z);
                let outside =
                    distance_to_segment(&corner, &capsule.start, &capsule.end) - capsule.radius;
                assert!(outside <= 1e-9, "{corner}: {outside}");
            }
        }
    }
    let check = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_rangedik"))
            .args(["robot", "check"])
            .arg(&out)
            .args(extra)
            .output()
            .unwrap()
    };
    let strict = check(&[]);
    assert!(!strict.status.success());
    assert!(String::from_utf8_lossy(&strict.stderr).contains("not found"));
    let lenient = check(&["--visual-fallback"]);
    assert!(
        lenient.status.success(),
        "{}{}",
        String::from_utf8_lossy(&lenient.stdout),
        String::from_utf8_lossy(&lenient.stderr)
    );
}

/// Published arms (tests/fixtures/robots/README.md: sources, licences, how the meshes were
/// reduced to their convex hulls): STL with a box (UR5, fixed tool frame), COLLADA with
/// continuous joints (Kinova Jaco 2), cylinders with STL (Unitree Z1), STL with boxes (Panda).
/// Name, extra arguments, the tip init must pick, the circle's position tolerance (m). The
/// Panda's default tip is its hand, where the two finger branches fork.
const PUBLISHED: [(&str, &[&str], &str, f64); 4] = [
    ("ur5", &[], "ee_link", 1e-3),
    ("kinova", &[], "j2s6s200_end_effector", 1e-3),
    ("z1", &[], "gripperMover", 1e-3),
    ("panda", &[], "panda_hand", 1e-3),
];

/// A fixture mesh's vertices, read here without mesh-loader: binary STL, or the minimal COLLADA
/// of the fixture tool (one `float_array` of positions).
fn fixture_vertices(path: &Path) -> Vec<Point3<f64>> {
    let bytes = std::fs::read(path).unwrap();
    if path.extension().is_some_and(|e| e == "dae") {
        let text = String::from_utf8(bytes).unwrap();
        let start = text.find("<float_array").unwrap();
        let start = start + text[start..].find('>').unwrap() + 1;
        let end = start + text[start..].find("</float_array>").unwrap();
        let values: Vec<f64> = text[start..end]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        return values
            .chunks(3)
            .map(|c| Point3::new(c[0], c[1], c[2]))
            .collect();
    }
    let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    let mut out = Vec::with_capacity(3 * count);
    for t in 0..count {
        let base = 84 + 50 * t + 12;
        for k in 0..3 {
            let f = |i: usize| {
                let o = base + 12 * k + 4 * i;
                f64::from(f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()))
            };
            out.push(Point3::new(f(0), f(1), f(2)));
        }
    }
    out
}

#[test]
fn published_arms_get_capsules_that_hold_their_meshes_and_track_a_circle() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/robots");
    for (name, extra, tip, tolerance) in PUBLISHED {
        let dir = tempdir::Dir::new();
        let source = fixtures.join(name);
        let out = dir.path().join(format!("{name}.toml"));
        let output = Command::new(env!("CARGO_BIN_EXE_rangedik"))
            .args(["robot", "init"])
            .arg(source.join("robot.urdf"))
            .arg("--out")
            .arg(&out)
            .args(extra)
            .output()
            .unwrap();
        let log = String::from_utf8_lossy(&output.stderr);
        assert!(output.status.success(), "{name}: {log}");
        eprintln!("{name}: {}", log.trim());
        let robot = Robot::load(&out).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            robot.model.links[robot.model.chains[0].ee_link].name, tip,
            "{name}'s default tip"
        );

        // Every vertex of every collision mesh inside its group's capsules (the URDF read here
        // for the origins and scales; the group's frames by FK).
        let urdf = urdf_rs::read_file(source.join("robot.urdf")).unwrap();
        let mut kin = rangedik_core::kinematics::KinematicState::new(&robot.model);
        kin.update(&robot.model, &robot.q0);
        let mut worst: f64 = f64::NEG_INFINITY;
        for link in &urdf.links {
            let Some(index) = robot.model.link_index(&link.name) else {
                continue;
            };
            let movers = robot.model.links[index].movers;
            let group: Vec<_> = robot
                .self_collision
                .capsules
                .iter()
                .filter(|c| robot.model.links[c.link].movers == movers)
                .collect();
            for collision in &link.collision {
                let urdf_rs::Geometry::Mesh { filename, scale } = &collision.geometry else {
                    continue;
                };
                assert!(
                    !group.is_empty(),
                    "{name}: {} has a mesh and no capsule",
                    link.name
                );
                let origin = rangedik_core::model::isometry_from_pose(&collision.origin);
                let [sx, sy, sz] = scale.as_ref().map_or([1.0; 3], |s| s.0);
                for v in fixture_vertices(&source.join(filename)) {
                    let p = kin.pose(index) * (origin * Point3::new(v.x * sx, v.y * sy, v.z * sz));
                    let outside = group
                        .iter()
                        .map(|c| {
                            let pose = kin.pose(c.link);
                            distance_to_segment(&p, &(pose * c.start), &(pose * c.end)) - c.radius
                        })
                        .fold(f64::INFINITY, f64::min);
                    worst = worst.max(outside);
                }
            }
        }
        assert!(
            worst <= 1e-6,
            "{name}: a vertex {:.4} mm outside",
            worst * 1e3
        );

        // q0 clear, and a 5 cm circle through the tool at q0 followed (the full pose exact),
        // on the base's side of it (its centre 5 cm from the tool towards the base's z axis),
        // so that it stays inside the arm's reach: one away from the base takes the Jaco
        // through its stretched elbow (manipulability 0 at joint 3 = π) and loses millimetres.
        let tool = kin.pose(robot.model.chains[0].ee_link);
        let inward = -nalgebra::Vector2::new(tool.translation.x, tool.translation.y).normalize();
        robot
            .motion_generator()
            .reset(&robot.q0)
            .unwrap_or_else(|e| panic!("{name}: q0 is not clear: {e}"));
        let (p, q) = (tool.translation.vector, tool.rotation.coords);
        // From the tool, around the centre 5 cm inward: u = −inward (out), v ⟂ u.
        let (u, v) = (-inward, nalgebra::Vector2::new(inward.y, -inward.x));
        let points: Vec<(f64, f64, f64)> = (0..150)
            .map(|k| {
                let phi = 2.0 * PI * f64::from(k) / 150.0;
                let offset = (u * (phi.cos() - 1.0) + v * phi.sin()) * 0.05;
                (p.x + offset.x, p.y + offset.y, p.z)
            })
            .collect();
        let summary = track_points(&out, dir.path(), &points, &q, "0");
        let position = summary["strict_position_max"].as_f64().unwrap();
        let rotation = summary["strict_rotation_max"].as_f64().unwrap();
        eprintln!(
            "{name}: worst vertex {:.4} mm inside, circle position max {position:.2e} m, rotation max {rotation:.2e} rad",
            -worst * 1e3
        );
        assert!(
            position < tolerance,
            "{name}: the circle is followed within {position} m"
        );
    }
}

/// config/robots: the shipped robots, with capsules `robot init` fitted to the published meshes
/// of their URDFs (tools/regenerate_robots.py). `robot check` passes on each (every
/// vertex inside, q0 clear), and the example circles are tracked inside their tolerances.
#[test]
fn the_shipped_robots_pass_check_and_track() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for name in ["ur5", "sawyer", "panda"] {
        let config = root.join(format!("config/robots/{name}.toml"));
        let check = Command::new(env!("CARGO_BIN_EXE_rangedik"))
            .args(["robot", "check"])
            .arg(&config)
            .output()
            .unwrap();
        let report = String::from_utf8_lossy(&check.stdout);
        assert!(
            check.status.success(),
            "{name}: {report}{}",
            String::from_utf8_lossy(&check.stderr)
        );
        let fits = report.lines().filter(|l| l.contains(" mm (all inside)"));
        assert!(fits.count() >= 7, "{name}: {report}");
        let goals = root.join(format!("config/examples/{name}_circle.csv"));
        if !goals.exists() {
            continue;
        }
        let dir = tempdir::Dir::new();
        let track = Command::new(env!("CARGO_BIN_EXE_rangedik"))
            .args(["track", "--robot"])
            .arg(&config)
            .arg("--goals")
            .arg(&goals)
            .arg("--out")
            .arg(dir.path().join("answers.csv"))
            .arg("--json")
            .output()
            .unwrap();
        assert!(track.status.success(), "{name}");
        let summary: serde_json::Value = serde_json::from_slice(&track.stdout).unwrap();
        assert_eq!(summary["rows"], 300, "{name}");
        assert_eq!(summary["exceedances"], 0, "{name}: {summary}");
        assert_eq!(summary["too_close_ticks"], 0, "{name}: {summary}");
    }
}
