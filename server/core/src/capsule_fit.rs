//! A small capsule around a point set: the geometry step of fitting a robot's collision capsules
//! to its links' collision meshes (the `robot init` command builds on it).
//!
//! A capsule is convex, so only the points' convex hull matters ([`fit_capsule`] reduces them
//! to it, with parry's quickhull, and reports its volume). For an axis direction `u` the
//! smallest capsule with that direction is found exactly: its radius is that of the smallest
//! circle enclosing the points projected on the plane normal to `u` (Welzl's algorithm,
//! randomised incremental, expected linear time), its axis through that circle's centre, and its
//! segment as short as containment allows (each end moved in until a point touches its cap:
//! `b = max(tᵢ − √(r² − ρᵢ²))`, `a = min(tᵢ + √(r² − ρᵢ²))` over the points' axial positions
//! `tᵢ` and distances `ρᵢ` from the axis). The direction is searched: 300 directions spread over
//! the half sphere (a Fibonacci lattice) and the hull's three principal axes, then the three
//! best refined by a pattern search on the sphere. The objective is the capsule's volume
//! `πr²L + 4πr³/3`. The result contains every point (checked, and the radius raised to the
//! largest distance if rounding left one a hair outside).
//!
//! [`fit_capsules`] also tries two capsules: the hull cut by a plane normal to one of its
//! principal axes (at 20–80 % of its vertices along it), one capsule fitted to each side's
//! vertices and the points where the hull's edges cross the plane (so the two together hold the
//! whole hull; each cut judged by a coarser search of 40 directions, the best one fitted as
//! above). The best cut is taken when the two capsules' volumes add up to at most
//! [`SPLIT_GAIN`] of the one capsule's.

use nalgebra::{Matrix3, Point2, Point3, SymmetricEigen, Unit, Vector2, Vector3};
use parry3d_f64::math::Vector as PVector;
use parry3d_f64::transformation::try_convex_hull;
use thiserror::Error;

/// Why no capsule can be fitted.
#[derive(Clone, Copy, Debug, Error, PartialEq)]
pub enum FitError {
    /// No points.
    #[error("no points to fit")]
    Empty,
    /// A coordinate is NaN or infinite.
    #[error("a point is not finite")]
    NonFinite,
    /// Every point lies on one line (or is one point): no solid to enclose.
    #[error("every point lies on one line (degenerate geometry: {extent:.3e} m wide at most)")]
    Degenerate {
        /// The largest distance of a point from the best line through them (m).
        extent: f64,
    },
}

/// A fitted capsule: the segment `start`–`end` and the radius, in the points' frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// One end of the segment.
    pub start: Point3<f64>,
    /// The other end (equal to `start` for a sphere).
    pub end: Point3<f64>,
    /// The radius.
    pub radius: f64,
    /// The capsule's volume (m³).
    pub volume: f64,
    /// The volume of the points' convex hull (m³; 0 for flat geometry).
    pub hull_volume: f64,
}

/// One or two capsules that together contain every point (see [`fit_capsules`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Cover {
    /// The capsules (one, or two where that is much tighter).
    pub capsules: Vec<Fit>,
    /// Their volumes added up (m³; an overlap counts twice).
    pub volume: f64,
    /// The volume of the points' convex hull (m³; 0 for flat geometry).
    pub hull_volume: f64,
    /// The volume of the best single capsule (m³).
    pub single_volume: f64,
    /// The volumes of the best two capsules added up, taken or not (m³; ∞ where no cut
    /// leaves points on both sides).
    pub split_volume: f64,
}

impl Cover {
    /// The largest distance of a point of `points` outside every capsule (m; ≤ 0 when each
    /// is inside one).
    pub fn worst_outside(&self, points: &[Point3<f64>]) -> f64 {
        points
            .iter()
            .map(|p| {
                self.capsules
                    .iter()
                    .map(|c| distance_to_segment(p, &c.start, &c.end) - c.radius)
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Two capsules replace one when their volumes add up to at most this share of its volume.
pub const SPLIT_GAIN: f64 = 0.7;
/// Where the hull is cut along a principal axis: these quantiles of its vertices.
const CUTS: [f64; 7] = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8];

/// A vertex this close to a cutting plane is on it (m).
const ON_PLANE: f64 = 1e-9;
/// How many directions the search starts from (besides the three principal axes).
const DIRECTIONS: usize = 300;
/// How many directions judge a cut of the split search.
const COARSE_DIRECTIONS: usize = 40;
/// How many of the best starting directions are refined.
const REFINED: usize = 3;
/// Points closer than this to the best line make the geometry a line (m).
const DEGENERATE_EXTENT: f64 = 1e-9;

/// The volume of a capsule of radius `r` and segment length `length`.
pub fn capsule_volume(r: f64, length: f64) -> f64 {
    std::f64::consts::PI * r * r * (length + 4.0 / 3.0 * r)
}

/// The distance from `p` to the segment `a`–`b`.
pub fn distance_to_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// A capsule containing every point of `points`, of small volume (see the module doc).
pub fn fit_capsule(points: &[Point3<f64>]) -> Result<Fit, FitError> {
    fit_searching(points, DIRECTIONS, REFINED)
}

/// [`fit_capsule`] from `directions` starting directions, the `refined` best refined.
fn fit_searching(
    points: &[Point3<f64>],
    directions: usize,
    refined: usize,
) -> Result<Fit, FitError> {
    if points.is_empty() {
        return Err(FitError::Empty);
    }
    if !points
        .iter()
        .all(|p| p.coords.iter().all(|c| c.is_finite()))
    {
        return Err(FitError::NonFinite);
    }
    let axes = principal_axes(points);
    let centroid = centroid(points);
    // The spread about the best line: below the threshold, a line or a point.
    let line = axes[0];
    let extent = points
        .iter()
        .map(|p| {
            let d = p - centroid;
            (d - line.into_inner() * d.dot(&line)).norm()
        })
        .fold(0.0, f64::max);
    if extent < DEGENERATE_EXTENT {
        return Err(FitError::Degenerate { extent });
    }
    let (hull, hull_volume) = hull_of(points);
    let candidates: &[Point3<f64>] = if hull.len() >= 4 { &hull } else { points };

    let mut starts: Vec<(f64, Vector3<f64>)> = fibonacci_half_sphere(directions)
        .into_iter()
        .chain(axes.iter().map(|a| a.into_inner()))
        .map(|u| (capsule_along(candidates, &u).volume(), u))
        .collect();
    starts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<(f64, Vector3<f64>)> = None;
    for &(volume, u) in starts.iter().take(refined) {
        let refined = refine(candidates, u, volume);
        if best.is_none_or(|b| refined.0 < b.0) {
            best = Some(refined);
        }
    }
    let (_, u) = best.expect("at least one direction");
    let along = capsule_along(candidates, &u);
    // Containment of every input point, whatever rounding did in the projections.
    let radius = points
        .iter()
        .map(|p| distance_to_segment(p, &along.start, &along.end))
        .fold(along.radius, f64::max);
    Ok(Fit {
        start: along.start,
        end: along.end,
        radius,
        volume: capsule_volume(radius, (along.end - along.start).norm()),
        hull_volume,
    })
}

/// The capsule of [`fit_capsule`] around every point of `pieces`, or two where they are much
/// tighter (see the module doc). Each piece is a point set whose convex hull is to be held (a
/// mesh, a primitive): the two capsules hold each piece's hull, not the hull of them all, so a
/// wide body on a thin stand can be covered tightly.
pub fn fit_capsules(pieces: &[&[Point3<f64>]]) -> Result<Cover, FitError> {
    let all: Vec<Point3<f64>> = pieces.iter().flat_map(|p| p.iter().copied()).collect();
    let one = fit_capsule(&all)?;
    let mut single = Cover {
        capsules: vec![one],
        volume: one.volume,
        hull_volume: one.hull_volume,
        single_volume: one.volume,
        split_volume: f64::INFINITY,
    };
    let hulls: Vec<Hull> = pieces.iter().map(|p| Hull::of(p)).collect();
    let vertices: Vec<Point3<f64>> = hulls.iter().flat_map(|h| h.vertices.clone()).collect();
    if vertices.len() < 8 {
        return Ok(single);
    }
    // Each cut judged by a coarse fit (fewer directions, one refined), the best fitted fully.
    let mut best_cut: Option<(f64, Unit<Vector3<f64>>, f64)> = None;
    for axis in principal_axes(&vertices) {
        let mut along: Vec<f64> = vertices.iter().map(|p| p.coords.dot(&axis)).collect();
        along.sort_by(f64::total_cmp);
        for q in CUTS {
            let cut = along[((along.len() - 1) as f64 * q) as usize];
            let Some(pair) = split_fit(&hulls, &axis, cut, COARSE_DIRECTIONS, 1) else {
                continue;
            };
            let volume = pair[0].volume + pair[1].volume;
            if best_cut.is_none_or(|b| volume < b.0) {
                best_cut = Some((volume, axis, cut));
            }
        }
    }
    let best = best_cut
        .and_then(|(_, axis, cut)| split_fit(&hulls, &axis, cut, DIRECTIONS, REFINED))
        .map(|pair| (pair[0].volume + pair[1].volume, pair));
    Ok(match best {
        Some((volume, pair)) if volume <= SPLIT_GAIN * one.volume => Cover {
            capsules: pair.to_vec(),
            volume,
            hull_volume: one.hull_volume,
            single_volume: one.volume,
            split_volume: volume,
        },
        Some((volume, _)) => {
            single.split_volume = volume;
            single
        }
        None => single,
    })
}

/// A piece's convex hull: its vertices and, where it has volume, its triangles.
struct Hull {
    vertices: Vec<Point3<f64>>,
    faces: Vec<[u32; 3]>,
}

impl Hull {
    fn of(points: &[Point3<f64>]) -> Self {
        let input: Vec<PVector> = points.iter().map(|p| PVector::new(p.x, p.y, p.z)).collect();
        match try_convex_hull(&input) {
            Ok((vertices, faces)) if vertices.len() >= 4 => Self {
                vertices: vertices
                    .iter()
                    .map(|v| Point3::new(v.x, v.y, v.z))
                    .collect(),
                faces,
            },
            // Flat or tiny: every segment between two points stands in for the edges.
            _ => Self {
                vertices: points.to_vec(),
                faces: (0..points.len() as u32)
                    .flat_map(|i| (i + 1..points.len() as u32).map(move |j| [i, j, j]))
                    .collect(),
            },
        }
    }
}

/// A capsule for each side of the plane `axis · p = cut`: each holds every piece's vertices on
/// its side (a vertex on the plane on both) and the points where the pieces' hull edges cross
/// the plane, so the two hold every piece's hull. A piece on one side goes to that side whole.
fn split_fit(
    hulls: &[Hull],
    axis: &Unit<Vector3<f64>>,
    cut: f64,
    directions: usize,
    refined: usize,
) -> Option<[Fit; 2]> {
    // Within ON_PLANE of the plane is on it (rounding in the projections).
    let side = |p: &Point3<f64>| {
        let s = p.coords.dot(axis) - cut;
        if s.abs() <= ON_PLANE {
            0.0
        } else {
            s
        }
    };
    let (mut below, mut above) = (Vec::new(), Vec::new());
    for h in hulls {
        // A piece with no vertex strictly on one side is wholly held by the other side's
        // capsule (at most a face of it lies on the plane).
        let (low, high) = h.vertices.iter().fold((false, false), |(l, u), p| {
            (l || side(p) < 0.0, u || side(p) > 0.0)
        });
        if !(low && high) {
            if low {
                below.extend(&h.vertices);
            } else {
                above.extend(&h.vertices);
            }
            continue;
        }
        below.extend(h.vertices.iter().filter(|p| side(p) <= 0.0));
        above.extend(h.vertices.iter().filter(|p| side(p) >= 0.0));
        for f in &h.faces {
            for (i, j) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                let (p, q) = (h.vertices[i as usize], h.vertices[j as usize]);
                let (sp, sq) = (side(&p), side(&q));
                // An edge of two faces crosses twice: the same point twice changes nothing.
                if sp * sq < 0.0 {
                    let x = p + (q - p) * (sp / (sp - sq));
                    below.push(x);
                    above.push(x);
                }
            }
        }
    }
    if below.len() < 4 || above.len() < 4 {
        return None;
    }
    Some([
        fit_searching(&below, directions, refined).ok()?,
        fit_searching(&above, directions, refined).ok()?,
    ])
}

/// The smallest capsule with axis direction `u`.
#[derive(Clone, Copy, Debug)]
struct Along {
    start: Point3<f64>,
    end: Point3<f64>,
    radius: f64,
}

impl Along {
    fn volume(&self) -> f64 {
        capsule_volume(self.radius, (self.end - self.start).norm())
    }
}

/// The smallest capsule around `points` whose axis has direction `u` (unit).
fn capsule_along(points: &[Point3<f64>], u: &Vector3<f64>) -> Along {
    let (e1, e2) = plane_basis(u);
    let projected: Vec<Point2<f64>> = points
        .iter()
        .map(|p| Point2::new(p.coords.dot(&e1), p.coords.dot(&e2)))
        .collect();
    let (centre, radius) = enclosing_circle(&projected);
    // The caps: each end moved in until a point touches it.
    let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
    for (p, q) in points.iter().zip(&projected) {
        let t = p.coords.dot(u);
        let rho2 = (q - centre).norm_squared();
        let reach = (radius * radius - rho2).max(0.0).sqrt();
        a = a.min(t + reach);
        b = b.max(t - reach);
    }
    // `a > b`: a sphere does; its centre anywhere in [b, a].
    let (lo, hi) = if a <= b {
        (a, b)
    } else {
        (0.5 * (a + b), 0.5 * (a + b))
    };
    let axis_point = e1 * centre.x + e2 * centre.y;
    Along {
        start: Point3::from(axis_point + u * lo),
        end: Point3::from(axis_point + u * hi),
        radius,
    }
}

/// Pattern search over directions near `u`: steps in the tangent plane, halved when no
/// neighbour is better, down to 1e-4 rad.
fn refine(points: &[Point3<f64>], mut u: Vector3<f64>, mut volume: f64) -> (f64, Vector3<f64>) {
    let mut step: f64 = 0.1;
    while step > 1e-4 {
        let (e1, e2) = plane_basis(&u);
        let mut improved = false;
        for d in [
            e1,
            -e1,
            e2,
            -e2,
            (e1 + e2) / 2f64.sqrt(),
            (e1 - e2) / 2f64.sqrt(),
        ] {
            let candidate = (u + d * step.tan()).normalize();
            let v = capsule_along(points, &candidate).volume();
            if v < volume {
                (u, volume, improved) = (candidate, v, true);
                break;
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    (volume, u)
}

/// Two unit vectors spanning the plane normal to `u`.
fn plane_basis(u: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if u.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = u.cross(&helper).normalize();
    let e2 = u.cross(&e1);
    (e1, e2)
}

/// `count` directions spread evenly over the half sphere `z ≥ 0` (a Fibonacci lattice).
fn fibonacci_half_sphere(count: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|i| {
            let z = (i as f64 + 0.5) / count as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            Vector3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

fn centroid(points: &[Point3<f64>]) -> Point3<f64> {
    let sum = points.iter().fold(Vector3::zeros(), |s, p| s + p.coords);
    Point3::from(sum / points.len() as f64)
}

/// The principal axes of the points (eigenvectors of their covariance), the widest first.
fn principal_axes(points: &[Point3<f64>]) -> [Unit<Vector3<f64>>; 3] {
    let c = centroid(points);
    let covariance = points.iter().fold(Matrix3::zeros(), |m, p| {
        let d = p - c;
        m + d * d.transpose()
    });
    let eigen = SymmetricEigen::new(covariance);
    let mut order = [0, 1, 2];
    order.sort_by(|&i, &j| eigen.eigenvalues[j].total_cmp(&eigen.eigenvalues[i]));
    order.map(|i| Unit::new_normalize(eigen.eigenvectors.column(i).into_owned()))
}

/// The convex hull's vertices and volume; no hull (flat points) gives the points and 0.
fn hull_of(points: &[Point3<f64>]) -> (Vec<Point3<f64>>, f64) {
    let input: Vec<PVector> = points.iter().map(|p| PVector::new(p.x, p.y, p.z)).collect();
    match try_convex_hull(&input) {
        Ok((vertices, faces)) if vertices.len() >= 4 => {
            let vs: Vec<Point3<f64>> = vertices
                .iter()
                .map(|v| Point3::new(v.x, v.y, v.z))
                .collect();
            let origin = vs[0];
            let volume = faces
                .iter()
                .map(|f| {
                    let [a, b, c] = f.map(|i| vs[i as usize] - origin);
                    a.dot(&b.cross(&c)) / 6.0
                })
                .sum::<f64>()
                .abs();
            (vs, volume)
        }
        _ => (points.to_vec(), 0.0),
    }
}

/// The smallest circle enclosing `points`: centre and radius (Welzl's algorithm, iterative, on
/// a fixed pseudo-random order so that the result is repeatable).
fn enclosing_circle(points: &[Point2<f64>]) -> (Point2<f64>, f64) {
    let mut p = points.to_vec();
    // A fixed shuffle (xorshift): the expected linear time needs a random order.
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    for i in (1..p.len()).rev() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        p.swap(i, (state % (i as u64 + 1)) as usize);
    }
    let inside =
        |c: &Point2<f64>, r: f64, q: &Point2<f64>| (q - c).norm() <= r * (1.0 + 1e-12) + 1e-15;
    let (mut c, mut r) = (p[0], 0.0);
    for i in 1..p.len() {
        if inside(&c, r, &p[i]) {
            continue;
        }
        (c, r) = (p[i], 0.0);
        for j in 0..i {
            if inside(&c, r, &p[j]) {
                continue;
            }
            c = nalgebra::center(&p[i], &p[j]);
            r = (p[i] - c).norm();
            for k in 0..j {
                if inside(&c, r, &p[k]) {
                    continue;
                }
                (c, r) = circle_through(&p[i], &p[j], &p[k]);
            }
        }
    }
    (c, r)
}

/// The circle through three points; for (nearly) collinear ones, the circle on the farthest two
/// as diameter.
fn circle_through(a: &Point2<f64>, b: &Point2<f64>, c: &Point2<f64>) -> (Point2<f64>, f64) {
    let (ab, ac) = (b - a, c - a);
    let d = 2.0 * (ab.x * ac.y - ab.y * ac.x);
    let scale = ab.norm_squared().max(ac.norm_squared());
    if d.abs() <= 1e-14 * scale {
        let pairs = [(a, b), (a, c), (b, c)];
        let (p, q) = pairs
            .into_iter()
            .max_by(|x, y| (x.0 - x.1).norm().total_cmp(&(y.0 - y.1).norm()))
            .expect("three pairs");
        let centre = nalgebra::center(p, q);
        return (centre, (p - centre).norm());
    }
    let (b2, c2) = (ab.norm_squared(), ac.norm_squared());
    let offset = Vector2::new(ac.y * b2 - ab.y * c2, ab.x * c2 - ac.x * b2) / d;
    (a + offset, offset.norm())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A deterministic generator in [0, 1).
    fn uniform(seed: &mut u64) -> f64 {
        *seed ^= *seed << 13;
        *seed ^= *seed >> 7;
        *seed ^= *seed << 17;
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    fn contains(fit: &Fit, points: &[Point3<f64>]) -> f64 {
        points
            .iter()
            .map(|p| distance_to_segment(p, &fit.start, &fit.end) - fit.radius)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Points on a cylinder of radius `r` from `a` along `axis` for `length`: its rims and
    /// some of its side.
    fn cylinder(r: f64, length: f64, a: Point3<f64>, axis: Vector3<f64>) -> Vec<Point3<f64>> {
        let u = axis.normalize();
        let (e1, e2) = plane_basis(&u);
        let mut out = Vec::new();
        for k in 0..64 {
            let phi = 2.0 * PI * f64::from(k) / 64.0;
            let radial = (e1 * phi.cos() + e2 * phi.sin()) * r;
            for s in [0.0, 0.3, 0.7, 1.0] {
                out.push(a + u * (s * length) + radial);
            }
        }
        out
    }

    #[test]
    fn a_cylinder_gets_its_own_radius_and_length() {
        let a = Point3::new(0.1, -0.2, 0.3);
        let axis = Vector3::new(0.3, -0.5, 0.8);
        let points = cylinder(0.05, 0.4, a, axis);
        let fit = fit_capsule(&points).unwrap();
        assert!(contains(&fit, &points) <= 1e-12, "a point outside");
        // The cylinder's smallest enclosing capsule: its radius, its axis, its length.
        let optimal = capsule_volume(0.05, 0.4);
        assert!(fit.volume <= optimal * 1.002, "{} vs {optimal}", fit.volume);
        assert!((fit.radius - 0.05).abs() < 1e-3, "radius {}", fit.radius);
        let along = (fit.end - fit.start)
            .normalize()
            .dot(&axis.normalize())
            .abs();
        assert!(along > 0.999, "axis off by {along}");
        // A 64-gon's hull is just inside the cylinder.
        let cylinder_volume = PI * 0.05 * 0.05 * 0.4;
        assert!(fit.hull_volume < cylinder_volume && fit.hull_volume > 0.99 * cylinder_volume);
    }

    #[test]
    fn a_sphere_gets_a_zero_length_segment() {
        let mut seed = 7;
        let centre = Point3::new(0.5, 0.0, -0.1);
        let points: Vec<Point3<f64>> = (0..500)
            .map(|_| {
                let z = 2.0 * uniform(&mut seed) - 1.0;
                let phi = 2.0 * PI * uniform(&mut seed);
                let r = (1.0 - z * z).sqrt();
                centre + Vector3::new(r * phi.cos(), r * phi.sin(), z) * 0.08
            })
            .collect();
        let fit = fit_capsule(&points).unwrap();
        assert!(contains(&fit, &points) <= 1e-12);
        assert!(
            (fit.end - fit.start).norm() < 0.01,
            "length {}",
            (fit.end - fit.start).norm()
        );
        assert!(
            fit.radius <= 0.0801 && fit.radius > 0.079,
            "radius {}",
            fit.radius
        );
    }

    #[test]
    fn a_box_is_contained_and_the_volume_is_near_the_best_known() {
        // A 0.1 × 0.1 × 0.4 box (its 8 corners).
        let mut corners = Vec::new();
        for x in [-0.05, 0.05] {
            for y in [-0.05, 0.05] {
                for z in [-0.2, 0.2] {
                    corners.push(Point3::new(x, y, z));
                }
            }
        }
        let fit = fit_capsule(&corners).unwrap();
        assert!(contains(&fit, &corners) <= 1e-12);
        // Along z: r = 0.0707 and the ends at ±0.2 (the corners are at the radius): volume
        // π r² (0.4 + 4r/3).
        let along_z = capsule_volume(0.05 * 2f64.sqrt(), 0.4);
        assert!(
            fit.volume <= along_z * 1.0001,
            "{} vs {along_z}",
            fit.volume
        );
        assert!(
            (fit.hull_volume - 0.004).abs() < 1e-12,
            "hull {}",
            fit.hull_volume
        );
    }

    #[test]
    fn random_clouds_are_contained() {
        let mut seed = 0x1234_5678;
        for _ in 0..20 {
            let n = 4 + (uniform(&mut seed) * 200.0) as usize;
            let stretch = Vector3::new(
                0.01 + uniform(&mut seed),
                0.01 + uniform(&mut seed) * 0.2,
                0.01 + uniform(&mut seed) * 0.1,
            );
            let points: Vec<Point3<f64>> = (0..n)
                .map(|_| {
                    Point3::new(
                        (uniform(&mut seed) - 0.5) * stretch.x,
                        (uniform(&mut seed) - 0.5) * stretch.y,
                        (uniform(&mut seed) - 0.5) * stretch.z,
                    )
                })
                .collect();
            let fit = fit_capsule(&points).unwrap();
            assert!(contains(&fit, &points) <= 1e-12, "{n} points");
            assert!(
                fit.volume >= fit.hull_volume,
                "a capsule smaller than the hull"
            );
            // Never worse than the capsule along the widest principal axis.
            let pca = capsule_along(&points, &principal_axes(&points)[0]).volume();
            assert!(
                fit.volume <= pca * (1.0 + 1e-9),
                "{} vs PCA {pca}",
                fit.volume
            );
        }
    }

    fn outside_cover(cover: &Cover, points: &[Point3<f64>]) -> f64 {
        cover.worst_outside(points)
    }

    #[test]
    fn a_wide_body_on_a_thin_pedestal_gets_two_capsules_that_hold_its_whole_hull() {
        // A drum 0.3 m across and 0.12 m high on a pedestal 0.16 m across and 0.6 m high (a
        // robot's base on its stand).
        let drum = cylinder(0.15, 0.12, Point3::new(0.0, 0.0, 0.0), Vector3::z());
        let pedestal = cylinder(0.08, 0.6, Point3::new(0.0, 0.0, -0.6), Vector3::z());
        let cover = fit_capsules(&[&drum, &pedestal]).unwrap();
        assert_eq!(cover.capsules.len(), 2, "{cover:?}");
        assert!(cover.volume <= SPLIT_GAIN * cover.single_volume);
        // The two pieces' own volume, against which the cover is measured.
        let solid = PI * (0.15f64.powi(2) * 0.12 + 0.08f64.powi(2) * 0.6);
        assert!(cover.volume >= solid, "smaller than the pieces: {cover:?}");
        let all: Vec<Point3<f64>> = drum.iter().chain(&pedestal).copied().collect();
        assert!(outside_cover(&cover, &all) <= 1e-12);
        // Not only the vertices: points all through each piece (random convex combinations of
        // its points) are inside one of the two.
        let mut seed = 99;
        for points in [&drum, &pedestal] {
            let inner: Vec<Point3<f64>> = (0..20_000)
                .map(|_| {
                    let picks: Vec<(f64, &Point3<f64>)> = (0..4)
                        .map(|_| {
                            let k = (uniform(&mut seed) * points.len() as f64) as usize;
                            (uniform(&mut seed), &points[k.min(points.len() - 1)])
                        })
                        .collect();
                    let total: f64 = picks.iter().map(|(w, _)| w).sum();
                    Point3::from(
                        picks
                            .iter()
                            .fold(Vector3::zeros(), |a, (w, p)| a + p.coords * (w / total)),
                    )
                })
                .collect();
            assert!(outside_cover(&cover, &inner) <= 1e-9);
        }
    }

    #[test]
    fn a_cylinder_keeps_one_capsule() {
        let points = cylinder(0.05, 0.4, Point3::origin(), Vector3::new(1.0, 2.0, 0.5));
        let cover = fit_capsules(&[&points]).unwrap();
        assert_eq!(cover.capsules.len(), 1);
        assert_eq!(cover.capsules[0], fit_capsule(&points).unwrap());
        assert_eq!(cover.volume, cover.single_volume);
    }

    #[test]
    fn bad_point_sets_are_errors() {
        assert_eq!(fit_capsule(&[]), Err(FitError::Empty));
        let nan = [Point3::new(0.0, f64::NAN, 0.0), Point3::origin()];
        assert_eq!(fit_capsule(&nan), Err(FitError::NonFinite));
        let line: Vec<Point3<f64>> = (0..10)
            .map(|i| Point3::new(0.1 * f64::from(i), 0.2 * f64::from(i), 0.0))
            .collect();
        assert!(matches!(
            fit_capsule(&line),
            Err(FitError::Degenerate { .. })
        ));
        assert!(matches!(
            fit_capsule(&[Point3::new(1.0, 2.0, 3.0); 5]),
            Err(FitError::Degenerate { .. })
        ));
    }
}
