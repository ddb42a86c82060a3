//! `rangedik robot check`: a robot config loaded as the daemon loads it, and a report of what it
//! holds — the chains, the joints and their limits, the capsules with how well they hold each
//! link's collision geometry (the worst geometry point outside its group's capsules, the
//! capsules' volume against the geometry's convex hull), the checked and unchecked pairs, and
//! the clearance at q0 — with the problems that make it unfit for use.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::Point3;
use rangedik_core::capsule_fit::{capsule_volume, distance_to_segment, fit_capsule};
use rangedik_core::kinematics::KinematicState;
use rangedik_core::robot::Robot;
use rangedik_core::tasks::self_collision::placed_distance;

use crate::geometry::{collision_points, moved, read_urdf, LinkPoints, Packages};
use crate::SetupError;

/// What `robot check` found.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// The report's text.
    pub text: String,
    /// What makes the config unfit (empty: none).
    pub problems: Vec<String>,
    /// Per link with geometry: its name, the worst point outside its group's capsules (m; ≤ 0
    /// inside), the group's capsule volume over its convex hull's.
    pub fits: Vec<(String, f64, f64)>,
    /// The smallest distance of a checked pair at q0 (m; ∞ with none).
    pub q0_clearance: f64,
    /// A picture of the capsules over the links' geometry outlines at q0 in three views
    /// (front x–z, side y–z, top x–y of the base frame), as SVG.
    pub svg: String,
}

/// Loads `config` (with `packages` for its URDF's meshes; with `visual_fallback`, visual
/// geometry where the collision geometry is missing, as `robot init --visual-fallback` does) and
/// reports on it.
pub fn check(
    config: &Path,
    packages: &Packages,
    visual_fallback: bool,
) -> Result<CheckReport, SetupError> {
    let file = config.display().to_string();
    let robot = Robot::load(config).map_err(|e| SetupError::Chain(e.to_string()))?;
    let geometry = load_geometry(config, packages, visual_fallback)?;
    let mut kin = KinematicState::new(&robot.model);
    kin.update(&robot.model, &robot.q0);

    let mut out = String::new();
    let mut problems = Vec::new();
    describe_joints(&mut out, &robot, &file);
    let fits = capsule_fits(&mut out, &mut problems, &robot, &kin, &geometry);
    let q0_clearance = clearance(&mut out, &mut problems, &robot, &kin);
    if problems.is_empty() {
        let _ = writeln!(out, "ok");
    } else {
        for p in &problems {
            let _ = writeln!(out, "PROBLEM: {p}");
        }
    }
    Ok(CheckReport {
        text: out,
        problems,
        fits,
        q0_clearance,
        svg: picture(&robot, &kin, &geometry),
    })
}

/// The collision geometry of the URDF that `config` names (its `urdf` key, relative to it).
fn load_geometry(
    config: &Path,
    packages: &Packages,
    visual_fallback: bool,
) -> Result<Vec<LinkPoints>, SetupError> {
    let file = config.display().to_string();
    let text = std::fs::read_to_string(config).map_err(|e| SetupError::Urdf {
        file: file.clone(),
        why: e.to_string(),
    })?;
    let urdf_value = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("urdf").map(str::trim))
        .and_then(|l| l.strip_prefix('='))
        .map(|v| v.trim().trim_matches('"').to_owned())
        .ok_or_else(|| SetupError::Urdf {
            file,
            why: "no `urdf` key".into(),
        })?;
    let urdf = config.parent().unwrap_or(Path::new(".")).join(urdf_value);
    let parsed = read_urdf(&urdf)?;
    collision_points(&parsed, &urdf, packages, visual_fallback)
}

/// The report's head: the robot, its chains, and its joints with their limits.
fn describe_joints(out: &mut String, robot: &Robot, file: &str) {
    let model = &robot.model;
    let _ = writeln!(out, "robot {} ({file}): {} joints", robot.name, model.dof());
    for chain in &model.chains {
        let names: Vec<&str> = chain
            .vars
            .iter()
            .map(|&v| model.vars[v].name.as_str())
            .collect();
        let _ = writeln!(
            out,
            "  chain to {}: {}",
            model.links[chain.ee_link].name,
            names.join(", ")
        );
    }
    for (v, a) in model.vars.iter().zip(&robot.acceleration_limits) {
        let _ = writeln!(
            out,
            "  joint {:<16} [{:>8.4}, {:>8.4}]  v̄ {:>6.3}  ā {:>6.3}",
            v.name, v.lower, v.upper, v.velocity, a
        );
    }
}

/// The capsules, and each link with geometry against its rigid group's capsules at q0: the
/// worst geometry point outside them and their volume over the group's hull. A link whose
/// geometry no capsule holds, or sticks out of them, is a problem.
fn capsule_fits(
    out: &mut String,
    problems: &mut Vec<String>,
    robot: &Robot,
    kin: &KinematicState,
    geometry: &[LinkPoints],
) -> Vec<(String, f64, f64)> {
    let model = &robot.model;
    let own = &robot.self_collision;
    let _ = writeln!(out, "capsules ({}):", own.capsules.len());
    for c in &own.capsules {
        let length = (c.end - c.start).norm();
        let _ = writeln!(
            out,
            "  {:<20} radius {:.4} m, length {:.4} m, volume {:.3e} m³",
            model.links[c.link].name,
            c.radius,
            length,
            capsule_volume(c.radius, length)
        );
    }
    let mut fits = Vec::new();
    let _ = writeln!(out, "geometry against the capsules (worst point outside; capsule volume / hull volume of the group):");
    for g in geometry {
        let Some(link) = model.link_index(&g.link) else {
            continue; // not on a chain: not the solver's
        };
        let Some((worst, ratio)) = group_fit(robot, kin, geometry, g, link) else {
            problems.push(format!(
                "link {} has collision geometry but no capsule holds it",
                g.link
            ));
            continue;
        };
        let _ = writeln!(
            out,
            "  {:<20} {:>9.3} mm {}  {:>5.2}×",
            g.link,
            worst.max(0.0) * 1e3,
            if worst <= 1e-9 {
                "(all inside)"
            } else {
                "OUTSIDE     "
            },
            ratio
        );
        if worst > 1e-6 {
            problems.push(format!(
                "link {}: geometry {:.3} mm outside its capsules",
                g.link,
                worst * 1e3
            ));
        }
        fits.push((g.link.clone(), worst, ratio));
    }
    fits
}

/// How the capsules of `link`'s rigid group hold its geometry `g` at the pose `kin` holds: the
/// worst point outside them (m; ≤ 0 inside) and their volume over the hull of all the group's
/// geometry; `None` when the group has no capsule.
fn group_fit(
    robot: &Robot,
    kin: &KinematicState,
    geometry: &[LinkPoints],
    g: &LinkPoints,
    link: usize,
) -> Option<(f64, f64)> {
    let model = &robot.model;
    let movers = model.links[link].movers;
    let group: Vec<_> = robot
        .self_collision
        .capsules
        .iter()
        .filter(|c| model.links[c.link].movers == movers)
        .collect();
    if group.is_empty() {
        return None;
    }
    let worst = moved(&g.points, kin.pose(link))
        .iter()
        .map(|p| {
            group
                .iter()
                .map(|c| {
                    let pose = kin.pose(c.link);
                    distance_to_segment(p, &(pose * c.start), &(pose * c.end)) - c.radius
                })
                .fold(f64::INFINITY, f64::min)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let group_points: Vec<Point3<f64>> = geometry
        .iter()
        .filter_map(|h| model.link_index(&h.link).map(|l| (h, l)))
        .filter(|(_, l)| model.links[*l].movers == movers)
        .flat_map(|(h, l)| moved(&h.points, kin.pose(l)))
        .collect();
    let hull = fit_capsule(&group_points).map_or(0.0, |f| f.hull_volume);
    let volume: f64 = group
        .iter()
        .map(|c| capsule_volume(c.radius, (c.end - c.start).norm()))
        .sum();
    let ratio = if hull > 0.0 { volume / hull } else { f64::NAN };
    Some((worst, ratio))
}

/// The checked and unchecked pairs and the smallest distance of a checked pair at q0 (∞ with
/// none); closer than `min_distance` is a problem.
fn clearance(
    out: &mut String,
    problems: &mut Vec<String>,
    robot: &Robot,
    kin: &KinematicState,
) -> f64 {
    let model = &robot.model;
    let own = &robot.self_collision;
    let name = |i: usize| model.links[own.capsules[i].link].name.as_str();
    let placed: Vec<_> = own.capsules.iter().map(|c| c.place(kin)).collect();
    let mut q0_clearance = f64::INFINITY;
    let mut closest = String::new();
    for &(i, j) in &own.pairs {
        let d = placed_distance(&placed[i], &placed[j]).distance;
        if d < q0_clearance {
            q0_clearance = d;
            closest = format!("{} / {}", name(i), name(j));
        }
    }
    let all = own.capsules.len() * own.capsules.len().saturating_sub(1) / 2;
    let _ = writeln!(
        out,
        "pairs: {} checked, {} not (adjacent, moved together, or skip_pairs)",
        own.pairs.len(),
        all - own.pairs.len()
    );
    for &(i, j) in &own.pairs {
        let _ = writeln!(out, "  checked {} / {}", name(i), name(j));
    }
    let _ = writeln!(
        out,
        "q0 {:?}: closest checked pair {} at {:.1} mm (min_distance {:.1} mm)",
        robot.q0,
        if closest.is_empty() { "none" } else { &closest },
        q0_clearance * 1e3,
        own.min_distance * 1e3
    );
    if q0_clearance < own.min_distance {
        problems.push(format!("q0: {closest} is closer than min_distance"));
    }
    q0_clearance
}

/// The picture of the capsules over the links' geometry at the pose `kin` holds.
fn picture(robot: &Robot, kin: &KinematicState, geometry: &[LinkPoints]) -> String {
    let model = &robot.model;
    let outlines: Vec<Vec<Point3<f64>>> = geometry
        .iter()
        .filter_map(|g| {
            model
                .link_index(&g.link)
                .map(|l| moved(&g.points, kin.pose(l)))
        })
        .collect();
    let segments: Vec<(Point3<f64>, Point3<f64>, f64)> = robot
        .self_collision
        .capsules
        .iter()
        .map(|c| {
            let pose = kin.pose(c.link);
            (pose * c.start, pose * c.end, c.radius)
        })
        .collect();
    svg(&robot.name, &outlines, &segments)
}

/// Three orthographic views side by side: each link's geometry as the outline of its
/// projection (grey), each capsule as its projection, a stadium of its radius (blue).
fn svg(
    name: &str,
    outlines: &[Vec<Point3<f64>>],
    capsules: &[(Point3<f64>, Point3<f64>, f64)],
) -> String {
    const SIZE: f64 = 360.0;
    const MARGIN: f64 = 20.0;
    let views: [(&str, usize, usize); 3] = [
        ("front (x–z)", 0, 2),
        ("side (y–z)", 1, 2),
        ("top (x–y)", 0, 1),
    ];
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\">\n<title>{name}: capsules over the collision geometry at q0</title>\n",
        3.0 * (SIZE + 2.0 * MARGIN),
        SIZE + 3.0 * MARGIN
    );
    for (v, (label, h, w)) in views.iter().enumerate() {
        // The view's extent: every point and every capsule's reach.
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut grow = |x: f64, y: f64, r: f64| {
            lo = [lo[0].min(x - r), lo[1].min(y - r)];
            hi = [hi[0].max(x + r), hi[1].max(y + r)];
        };
        for p in outlines.iter().flatten() {
            grow(p[*h], p[*w], 0.0);
        }
        for (a, b, r) in capsules {
            grow(a[*h], a[*w], *r);
            grow(b[*h], b[*w], *r);
        }
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-6);
        let scale = SIZE / span;
        let x0 = v as f64 * (SIZE + 2.0 * MARGIN) + MARGIN;
        let to = |x: f64, y: f64| {
            (
                x0 + (x - lo[0]) * scale,
                2.0 * MARGIN + SIZE - (y - lo[1]) * scale,
            )
        };
        let _ = writeln!(
            out,
            "<g class=\"view\"><text x=\"{x0}\" y=\"{}\" font-size=\"14\">{label}</text>",
            MARGIN
        );
        for points in outlines {
            let projected: Vec<(f64, f64)> = points.iter().map(|p| to(p[*h], p[*w])).collect();
            let hull = hull_2d(&projected);
            let path: Vec<String> = hull.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
            let _ = writeln!(
                out,
                "<polygon class=\"geometry\" points=\"{}\" fill=\"#ddd\" stroke=\"#666\"/>",
                path.join(" ")
            );
        }
        for (a, b, r) in capsules {
            let (pa, pb) = (to(a[*h], a[*w]), to(b[*h], b[*w]));
            let _ = writeln!(
                out,
                "<line class=\"capsule\" x1=\"{:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"#2a6fdb\" stroke-opacity=\"0.35\" stroke-width=\"{:.1}\" stroke-linecap=\"round\"/>",
                pa.0, pa.1, pb.0, pb.1, 2.0 * r * scale
            );
        }
        out.push_str("</g>\n");
    }
    out.push_str("</svg>\n");
    out
}

/// The convex hull of 2-D points (Andrew's monotone chain), counter-clockwise.
fn hull_2d(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut p = points.to_vec();
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let ordered: Vec<(f64, f64)> = if pass == 0 {
            p.clone()
        } else {
            p.iter().rev().copied().collect()
        };
        for q in ordered {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}
