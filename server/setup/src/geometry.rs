//! A URDF's collision geometry as points in each link's frame: mesh vertices (STL, COLLADA, OBJ
//! through `mesh-loader`, with the mesh `scale` and the `<origin>` applied), and points on
//! polyhedra that circumscribe the primitives (box corners; cylinders, spheres and capsules by
//! rings whose radius is raised so that the polygon contains the circle). A capsule containing
//! the points then contains the geometry.

use std::ops::Range;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Vector3};
use rangedik_core::model::isometry_from_pose;

use crate::SetupError;

/// Where `package://NAME/...` paths are looked up, in order: `--package NAME=DIR`, then each
/// entry of `ROS_PACKAGE_PATH` (`ENTRY/NAME`), then a folder named NAME above the URDF.
#[derive(Clone, Debug, Default)]
pub struct Packages {
    /// `NAME=DIR` given on the command line.
    pub given: Vec<(String, PathBuf)>,
    /// The `ROS_PACKAGE_PATH` entries.
    pub ros_package_path: Vec<PathBuf>,
}

impl Packages {
    /// Given packages, with `ROS_PACKAGE_PATH` from the environment.
    pub fn with_environment(given: Vec<(String, PathBuf)>) -> Self {
        let ros_package_path = std::env::var_os("ROS_PACKAGE_PATH")
            .map(|v| std::env::split_paths(&v).collect())
            .unwrap_or_default();
        Self {
            given,
            ros_package_path,
        }
    }
}

/// One link's collision geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkPoints {
    /// The link's name.
    pub link: String,
    /// Points in the link's frame whose convex hull contains its collision geometry.
    pub points: Vec<Point3<f64>>,
    /// The points of each geometry element (a mesh, a primitive) of the link: each element is
    /// held by its own points' convex hull.
    pub pieces: Vec<Range<usize>>,
    /// What they came from, for the config's comments (`mesh meshes/x.stl`, `box`, …).
    pub sources: Vec<String>,
    /// Why the link's visual geometry is used instead of its collision geometry (only with
    /// `visual_fallback`).
    pub fallback: Option<String>,
}

/// Points per ring of a round primitive.
const RING: usize = 32;

/// The collision geometry of every link of `robot` that has some (`urdf` is the URDF's path,
/// for relative mesh paths and the package search). With `visual_fallback`, a link whose
/// collision geometry cannot be used (a mesh not found or unreadable), or that has only visual
/// geometry, gets its visual geometry instead, and [`LinkPoints::fallback`] says why.
pub fn collision_points(
    robot: &urdf_rs::Robot,
    urdf: &Path,
    packages: &Packages,
    visual_fallback: bool,
) -> Result<Vec<LinkPoints>, SetupError> {
    let mut out = Vec::new();
    for link in &robot.links {
        let visuals: Vec<(&urdf_rs::Pose, &urdf_rs::Geometry)> = link
            .visual
            .iter()
            .map(|v| (&v.origin, &v.geometry))
            .collect();
        let collisions: Vec<(&urdf_rs::Pose, &urdf_rs::Geometry)> = link
            .collision
            .iter()
            .map(|c| (&c.origin, &c.geometry))
            .collect();
        let (elements, fallback) = match (collisions.is_empty(), visual_fallback) {
            (true, true) if !visuals.is_empty() => (
                element_points(&visuals, urdf, packages, &link.name)?,
                Some("the link has no collision geometry".to_owned()),
            ),
            (true, _) => continue,
            (false, false) => (
                element_points(&collisions, urdf, packages, &link.name)?,
                None,
            ),
            (false, true) => match element_points(&collisions, urdf, packages, &link.name) {
                Ok(e) => (e, None),
                Err(e) if visuals.is_empty() => return Err(e),
                Err(SetupError::Geometry { what, .. }) => (
                    element_points(&visuals, urdf, packages, &link.name).map_err(|v| {
                        SetupError::Geometry {
                            link: link.name.clone(),
                            what: format!("{what}; and its visual geometry: {v}"),
                        }
                    })?,
                    Some(format!("its collision geometry: {what}")),
                ),
                Err(e) => return Err(e),
            },
        };
        let Elements {
            points,
            sources,
            pieces,
        } = elements;
        out.push(LinkPoints {
            link: link.name.clone(),
            points,
            pieces,
            sources,
            fallback,
        });
    }
    Ok(out)
}

/// A link's geometry elements: their points in the link's frame, a description of each and
/// where each one's points are.
struct Elements {
    points: Vec<Point3<f64>>,
    sources: Vec<String>,
    pieces: Vec<Range<usize>>,
}

/// The points of a link's geometry elements (each with its `<origin>`) in the link's frame.
fn element_points(
    elements: &[(&urdf_rs::Pose, &urdf_rs::Geometry)],
    urdf: &Path,
    packages: &Packages,
    link: &str,
) -> Result<Elements, SetupError> {
    let mut points = Vec::new();
    let mut sources = Vec::new();
    let mut pieces = Vec::new();
    for (pose, geometry) in elements {
        let origin = isometry_from_pose(pose);
        if !origin.translation.vector.iter().all(|v| v.is_finite())
            || !origin.rotation.coords.iter().all(|v| v.is_finite())
        {
            return Err(SetupError::Geometry {
                link: link.to_owned(),
                what: "an <origin> is not finite".into(),
            });
        }
        let (local, source) = geometry_points(geometry, urdf, packages, link)?;
        let first = points.len();
        points.extend(local.iter().map(|p| origin * p));
        pieces.push(first..points.len());
        sources.push(source);
    }
    Ok(Elements {
        points,
        sources,
        pieces,
    })
}

/// One geometry's points in its own frame, and a description.
fn geometry_points(
    geometry: &urdf_rs::Geometry,
    urdf: &Path,
    packages: &Packages,
    link: &str,
) -> Result<(Vec<Point3<f64>>, String), SetupError> {
    let bad = |what: String| SetupError::Geometry {
        link: link.to_owned(),
        what,
    };
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(bad(format!("{name} {v} must be finite and positive")))
        }
    };
    Ok(match geometry {
        urdf_rs::Geometry::Box { size } => {
            let [x, y, z] = size.0;
            let (x, y, z) = (
                positive("box x", x)?,
                positive("box y", y)?,
                positive("box z", z)?,
            );
            (box_corners(x, y, z), format!("box {x} × {y} × {z}"))
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            let (r, l) = (
                positive("cylinder radius", *radius)?,
                positive("cylinder length", *length)?,
            );
            let mut points = ring(r, -0.5 * l);
            points.extend(ring(r, 0.5 * l));
            (points, format!("cylinder r {r} × {l}"))
        }
        urdf_rs::Geometry::Sphere { radius } => {
            let r = positive("sphere radius", *radius)?;
            (ball(r, Vector3::zeros()), format!("sphere r {r}"))
        }
        urdf_rs::Geometry::Capsule { radius, length } => {
            let (r, l) = (
                positive("capsule radius", *radius)?,
                positive("capsule length", *length)?,
            );
            let mut points = ball(r, Vector3::z() * (-0.5 * l));
            points.extend(ball(r, Vector3::z() * (0.5 * l)));
            (points, format!("capsule r {r} × {l}"))
        }
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let points = mesh_points(filename, scale.as_ref(), urdf, packages, link)?;
            (points, format!("mesh {filename}"))
        }
    })
}

/// The corners of a box of sides `x`, `y`, `z` centred on the origin.
fn box_corners(x: f64, y: f64, z: f64) -> Vec<Point3<f64>> {
    let mut corners = Vec::with_capacity(8);
    for sx in [-0.5, 0.5] {
        for sy in [-0.5, 0.5] {
            for sz in [-0.5, 0.5] {
                corners.push(Point3::new(sx * x, sy * y, sz * z));
            }
        }
    }
    corners
}

/// The vertices of mesh `filename` (found as [`resolve`] finds it), scaled by `scale`.
fn mesh_points(
    filename: &str,
    scale: Option<&urdf_rs::Vec3>,
    urdf: &Path,
    packages: &Packages,
    link: &str,
) -> Result<Vec<Point3<f64>>, SetupError> {
    let bad = |what: String| SetupError::Geometry {
        link: link.to_owned(),
        what,
    };
    let path = resolve(filename, urdf, packages).ok_or_else(|| {
        bad(format!(
            "mesh {filename}: not found (give --package NAME=DIR for package:// paths)"
        ))
    })?;
    let scene = mesh_loader::Loader::default()
        .load(&path)
        .map_err(|e| bad(format!("mesh {} cannot be read: {e}", path.display())))?;
    let [sx, sy, sz] = scale.map_or([1.0; 3], |s| s.0);
    let points: Vec<Point3<f64>> = scene
        .meshes
        .iter()
        .flat_map(|m| m.vertices.iter())
        .map(|v| {
            Point3::new(
                f64::from(v[0]) * sx,
                f64::from(v[1]) * sy,
                f64::from(v[2]) * sz,
            )
        })
        .collect();
    if points.is_empty() {
        return Err(bad(format!("mesh {} has no vertices", path.display())));
    }
    if !points
        .iter()
        .all(|p| p.coords.iter().all(|c| c.is_finite()))
    {
        return Err(bad(format!(
            "mesh {} has a vertex that is not finite",
            path.display()
        )));
    }
    Ok(points)
}

/// A polygon of `RING` points around the z axis at height `z` that contains the circle of
/// radius `r` (its inscribed circle).
fn ring(r: f64, z: f64) -> Vec<Point3<f64>> {
    let circumscribed = r / (std::f64::consts::PI / RING as f64).cos();
    (0..RING)
        .map(|k| {
            let phi = 2.0 * std::f64::consts::PI * k as f64 / RING as f64;
            Point3::new(circumscribed * phi.cos(), circumscribed * phi.sin(), z)
        })
        .collect()
}

/// Points whose hull contains the ball of radius `r` at `centre`: a latitude–longitude grid
/// (12 bands, `RING` meridians) on a sphere raised by `1/(cos(Δθ/2)·cos(Δφ/2))`, so that each
/// face of the grid's hull stays outside the ball.
fn ball(r: f64, centre: Vector3<f64>) -> Vec<Point3<f64>> {
    use std::f64::consts::PI;
    let bands = 12usize;
    let (d_theta, d_phi) = (PI / bands as f64, 2.0 * PI / RING as f64);
    let raised = r / ((0.5 * d_theta).cos() * (0.5 * d_phi).cos());
    let mut out = vec![
        Point3::from(centre + Vector3::z() * raised),
        Point3::from(centre - Vector3::z() * raised),
    ];
    for i in 1..bands {
        let theta = d_theta * i as f64;
        for k in 0..RING {
            let phi = d_phi * k as f64;
            let v = Vector3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            out.push(Point3::from(centre + v * raised));
        }
    }
    out
}

/// A mesh file name as a path: `package://NAME/REST` (see [`Packages`]), `file://PATH`,
/// absolute, or relative to the URDF's folder. `None` if no candidate exists.
pub fn resolve(filename: &str, urdf: &Path, packages: &Packages) -> Option<PathBuf> {
    let urdf_dir = urdf.parent().unwrap_or(Path::new("."));
    if let Some(rest) = filename.strip_prefix("package://") {
        let (name, rest) = rest.split_once('/')?;
        let mut candidates: Vec<PathBuf> = packages
            .given
            .iter()
            .filter(|(n, _)| n == name)
            .map(|(_, dir)| dir.join(rest))
            .collect();
        candidates.extend(
            packages
                .ros_package_path
                .iter()
                .map(|e| e.join(name).join(rest)),
        );
        for ancestor in urdf_dir.ancestors() {
            if ancestor.file_name().is_some_and(|f| f == name) {
                candidates.push(ancestor.join(rest));
            }
            candidates.push(ancestor.join(name).join(rest));
        }
        return candidates.into_iter().find(|p| p.is_file());
    }
    let path = match filename.strip_prefix("file://") {
        Some(p) => PathBuf::from(p),
        None => PathBuf::from(filename),
    };
    let path = if path.is_absolute() {
        path
    } else {
        urdf_dir.join(path)
    };
    path.is_file().then_some(path)
}

/// The URDF at `path`, read and parsed.
pub fn read_urdf(path: &Path) -> Result<urdf_rs::Robot, SetupError> {
    let unreadable = |why: String| SetupError::Urdf {
        file: path.display().to_string(),
        why,
    };
    let text = std::fs::read_to_string(path).map_err(|e| unreadable(e.to_string()))?;
    urdf_rs::read_from_string(&text).map_err(|e| unreadable(e.to_string()))
}

/// The points of `link`'s geometry moved by `pose` (its frame in another's).
pub fn moved(points: &[Point3<f64>], pose: &Isometry3<f64>) -> Vec<Point3<f64>> {
    points.iter().map(|p| pose * p).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_primitives_are_circumscribed() {
        // Every direction's support of the point set reaches at least the radius.
        let points = ball(0.1, Vector3::zeros());
        let hull_reach = |d: Vector3<f64>| {
            points
                .iter()
                .map(|p| p.coords.dot(&d))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let mut worst: f64 = f64::INFINITY;
        for i in 0..2000 {
            let z = -1.0 + 2.0 * (i as f64 + 0.5) / 2000.0;
            let phi = 2.4 * i as f64;
            let rxy = (1.0 - z * z).sqrt();
            let d = Vector3::new(rxy * phi.cos(), rxy * phi.sin(), z);
            worst = worst.min(hull_reach(d));
        }
        assert!(worst >= 0.1, "a direction reaches only {worst}");
        let ring = ring(0.05, 0.0);
        for i in 0..1000 {
            let phi = 2.0 * std::f64::consts::PI * i as f64 / 1000.0;
            let d = Vector3::new(phi.cos(), phi.sin(), 0.0);
            let reach = ring
                .iter()
                .map(|p| p.coords.dot(&d))
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(reach >= 0.05 - 1e-15, "{reach}");
        }
    }
}
