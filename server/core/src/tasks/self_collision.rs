//! Self-collision avoidance (§IV-C3): the distance between two links' capsules,
//! `χ_c = |a − b| − r_A − r_B` with `a, b` the closest points of the capsules' segments
//! (the segments' closest points, as parry finds them). By the envelope theorem the closest-point
//! parameters are held fixed when differentiating: `∂χ_c/∂q = nᵀ (J_a − J_b)`, `n = (a − b)/|a − b|`.

use nalgebra::{Point3, Vector3};

use super::{weighted_jet, Terms};
use crate::kinematics::KinematicState;
use crate::losses::Goal;
use crate::model::{DofMask, RobotModel, MAX_DOF};
use crate::settings::{TaskKind, TaskSettings};

/// A capsule fixed in a link: segment `[start, end]` in the link frame, and a radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    /// The link it is fixed in.
    pub link: usize,
    /// Segment start, link frame.
    pub start: Point3<f64>,
    /// Segment end, link frame.
    pub end: Point3<f64>,
    /// Radius (m).
    pub radius: f64,
}

/// What an evaluation of the self-collision task found at its configuration.
#[derive(Clone, Debug, Default)]
pub struct Found {
    /// The capsules placed there.
    pub placed: Vec<PlacedCapsule>,
    /// Each pair's distance where it was computed (NaN where the bounding spheres were beyond
    /// the loss's reach).
    pub distances: Vec<f64>,
    /// The nearest pair.
    pub nearest: Nearest,
}

impl Found {
    /// Room for these capsules and pairs.
    pub fn new(own: &SelfCollision) -> Self {
        Self {
            placed: Vec::with_capacity(own.capsules.len()),
            distances: Vec::with_capacity(own.pairs.len()),
            nearest: Nearest::default(),
        }
    }
}

/// At one configuration, the self-collision pair with the smallest distance (or lower bound on
/// it, where its closest points were not needed) and a lower bound on every other pair's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    /// The pair's index (`usize::MAX`: no pairs).
    pub pair: usize,
    /// Its distance, or the lower bound.
    pub distance: f64,
    /// The smallest distance or lower bound of the other pairs (∞ with none).
    pub others: f64,
}

impl Default for Nearest {
    fn default() -> Self {
        Self {
            pair: usize::MAX,
            distance: f64::INFINITY,
            others: f64::INFINITY,
        }
    }
}

impl Nearest {
    /// Pair `i`, at distance (or lower bound) `d`.
    #[inline]
    pub fn add(&mut self, i: usize, d: f64) {
        if d.is_nan() {
            // Nothing known of this pair: nothing may be ruled out by it.
            self.others = f64::NEG_INFINITY;
        } else if d < self.distance {
            self.others = self.others.min(self.distance);
            (self.pair, self.distance) = (i, d);
        } else {
            self.others = self.others.min(d);
        }
    }
}

/// The distance between two capsules and what is needed for its gradient.
#[derive(Clone, Copy, Debug)]
pub struct CapsuleDistance {
    /// Surface-to-surface distance (negative when they overlap).
    pub distance: f64,
    /// Closest point on A's segment, base frame.
    pub point_a: Point3<f64>,
    /// Closest point on B's segment, base frame.
    pub point_b: Point3<f64>,
    /// Unit direction from B to A.
    pub normal: Vector3<f64>,
}

/// The closest points of segments `[a0, a1]` and `[b0, b1]`, as the parameters `(s, t)` of
/// `a0 + s (a1 − a0)` and `b0 + t (b1 − b0)`: Ericson's clamped solve (Real-Time Collision
/// Detection, §5.1.9), with parry's tolerances (`f64::EPSILON` for a point-like segment, and
/// parallel segments when `a e` and `b²` are within 4 ulps) so that it finds the very points
/// parry's `closest_points_segment_segment` does, without its generic vector type and point
/// locations (a third of the instructions; the tests compare the two).
#[inline]
fn closest_parameters(
    a0: &Point3<f64>,
    a1: &Point3<f64>,
    b0: &Point3<f64>,
    b1: &Point3<f64>,
) -> (f64, f64) {
    let eps = f64::EPSILON;
    let (d1, d2, r) = (a1 - a0, b1 - b0, a0 - b0);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    if a <= eps && e <= eps {
        return (0.0, 0.0);
    }
    if a <= eps {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e <= eps {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(&d2);
    let (ae, bb) = (a * e, b * b);
    let denom = ae - bb;
    let mut s = if denom > eps && !within_4_ulps(ae, bb) {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

/// `approx::ulps_eq!(x, y)` for `x − y > f64::EPSILON` (its absolute test already failed):
/// the same sign, and at most 4 representable values apart.
#[inline]
fn within_4_ulps(x: f64, y: f64) -> bool {
    if x.is_sign_negative() != y.is_sign_negative() {
        return false;
    }
    let (i, j) = (x.to_bits() as i64, y.to_bits() as i64);
    i.abs_diff(j) <= 4
}

/// The point at parameter `s` of `[a, b]`, as parry's point location would place it (an end
/// exactly at 0 and 1, else `(1 − s) a + s b`).
#[inline]
fn point_at(a: &Point3<f64>, b: &Point3<f64>, s: f64) -> Point3<f64> {
    if s == 0.0 {
        *a
    } else if s == 1.0 {
        *b
    } else {
        Point3::from(a.coords * (1.0 - s) + b.coords * s)
    }
}

/// A capsule placed in the base frame at the current configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedCapsule {
    /// Segment start, base frame.
    pub start: Point3<f64>,
    /// Segment end, base frame.
    pub end: Point3<f64>,
    /// Radius.
    pub radius: f64,
    /// Centre of a bounding sphere.
    pub centre: Point3<f64>,
    /// Radius of that bounding sphere (half the segment length plus the capsule radius).
    pub bound: f64,
}

impl Capsule {
    /// This capsule in the base frame at the configuration held by `kin`.
    #[inline]
    pub fn place(&self, kin: &KinematicState) -> PlacedCapsule {
        let pose = kin.pose(self.link);
        let (start, end) = (pose * self.start, pose * self.end);
        PlacedCapsule {
            start,
            end,
            radius: self.radius,
            centre: nalgebra::center(&start, &end),
            bound: 0.5 * (end - start).norm() + self.radius,
        }
    }
}

impl PlacedCapsule {
    /// A capsule standing for the bounding sphere of all of `capsules` (a zero-length segment at
    /// the centre of their bounding spheres' centres, its radius and bound reaching every one of
    /// them); for bounding-sphere tests only.
    pub fn enclosing(capsules: &[PlacedCapsule]) -> PlacedCapsule {
        let n = capsules.len().max(1) as f64;
        let centre = Point3::from(
            capsules
                .iter()
                .map(|c| c.centre.coords)
                .sum::<Vector3<f64>>()
                / n,
        );
        let bound = capsules
            .iter()
            .map(|c| (c.centre - centre).norm() + c.bound)
            .fold(0.0, f64::max);
        PlacedCapsule {
            start: centre,
            end: centre,
            radius: bound,
            centre,
            bound,
        }
    }

    /// A lower bound on the surface distance to `other` (from the bounding spheres).
    #[inline]
    pub fn distance_lower_bound(&self, other: &Self) -> f64 {
        (self.centre - other.centre).norm() - self.bound - other.bound
    }
}

/// Distance between capsules `a` and `b` at the configuration held by `kin`.
pub fn capsule_distance(kin: &KinematicState, a: &Capsule, b: &Capsule) -> CapsuleDistance {
    placed_distance(&a.place(kin), &b.place(kin))
}

/// Distance between two placed capsules.
pub fn placed_distance(a: &PlacedCapsule, b: &PlacedCapsule) -> CapsuleDistance {
    let (a0, a1) = (a.start, a.end);
    let (b0, b1) = (b.start, b.end);
    let (s, t) = closest_parameters(&a0, &a1, &b0, &b1);
    let point_a = point_at(&a0, &a1, s);
    let point_b = point_at(&b0, &b1, t);
    let delta = point_a - point_b;
    let gap = delta.norm();
    let normal = if gap > 1e-9 {
        delta / gap
    } else {
        // The segments intersect: no direction from the closest points. Push along the
        // segments' common normal, oriented from B's centre towards A's; for parallel
        // segments, along the part of the centre offset perpendicular to them.
        let (da, db) = (a1 - a0, b1 - b0);
        let centres = Point3::from((a0.coords + a1.coords) * 0.5)
            - Point3::from((b0.coords + b1.coords) * 0.5);
        let common = da.cross(&db);
        let candidate = if common.norm() > 1e-9 {
            common
        } else {
            let axis = if da.norm() > 1e-12 {
                da.normalize()
            } else {
                Vector3::x()
            };
            let perp = centres - axis * axis.dot(&centres);
            if perp.norm() > 1e-9 {
                perp
            } else {
                axis.cross(&Vector3::x())
                    .try_normalize(1e-9)
                    .unwrap_or_else(|| axis.cross(&Vector3::y()))
            }
        };
        let n = candidate.normalize();
        if n.dot(&centres) < 0.0 {
            -n
        } else {
            n
        }
    };
    CapsuleDistance {
        distance: gap - a.radius - b.radius,
        point_a,
        point_b,
        normal,
    }
}

/// Adds `scale · ∂χ_c/∂q` to `grad` for a pair whose distance was computed by
/// [`capsule_distance`]: `nᵀ (J_a − J_b)` with `J_a`, `J_b` the point Jacobians. A joint that
/// moves both links moves the pair rigidly: its two columns give `nᵀ (z × (a − b)) = 0` (`n`
/// along `a − b`), so only the joints that move one of them are summed (the others' two terms
/// cancelled to rounding noise).
pub fn add_distance_gradient(
    kin: &KinematicState,
    model: &RobotModel,
    a: &Capsule,
    b: &Capsule,
    d: &CapsuleDistance,
    scale: f64,
    grad: &mut [f64],
) {
    let (ma, mb) = (model.links[a.link].movers, model.links[b.link].movers);
    let both = ma & mb;
    add_movers_gradient(kin, model, ma & !both, &d.point_a, &d.normal, scale, grad);
    add_movers_gradient(kin, model, mb & !both, &d.point_b, &d.normal, -scale, grad);
}

/// Adds `scale · nᵀ J_p` to `grad`: the rate of change along `normal` of the point `point`
/// fixed in link `link` (both in the base frame, at the configuration `kin` holds).
pub fn add_point_gradient(
    kin: &KinematicState,
    model: &RobotModel,
    link: usize,
    point: &Point3<f64>,
    normal: &Vector3<f64>,
    scale: f64,
    grad: &mut [f64],
) {
    let movers = model.links[link].movers;
    add_movers_gradient(kin, model, movers, point, normal, scale, grad);
}

/// [`add_point_gradient`] over the joints of the bit set `movers` only.
#[inline]
fn add_movers_gradient(
    kin: &KinematicState,
    model: &RobotModel,
    movers: DofMask,
    point: &Point3<f64>,
    normal: &Vector3<f64>,
    scale: f64,
    grad: &mut [f64],
) {
    for (j, g) in grad.iter_mut().enumerate().take(model.dof()) {
        if movers & (1 << j) == 0 {
            continue;
        }
        let z = kin.axes[j];
        let column = if kin.is_prismatic(j) {
            z
        } else {
            z.cross(&(point - kin.axis_points[j]))
        };
        *g += scale * normal.dot(&column);
    }
}

/// A robot's self-collision tasks: its capsules, the pairs checked (non-adjacent, not rigidly
/// attached, not skipped) and the smallest allowed distance. Each pair's distance is a range
/// goal `[min_distance, ∞)` (Swamp).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SelfCollision {
    /// Capsules, one per covered link.
    pub capsules: Vec<Capsule>,
    /// Capsule index pairs checked.
    pub pairs: Vec<(usize, usize)>,
    /// The smallest allowed surface distance of a checked pair (m).
    pub min_distance: f64,
}

impl SelfCollision {
    /// The capsules placed at the configuration `kin` holds, into `placed` (cleared first; its
    /// capacity is kept, so this allocates nothing once it has held them all).
    pub fn place(&self, kin: &KinematicState, placed: &mut Vec<PlacedCapsule>) {
        placed.clear();
        placed.extend(self.capsules.iter().map(|c| c.place(kin)));
    }

    /// Adds every checked pair's task at the configuration `kin` holds: `w f(d)`, and as asked
    /// `w f'(d) ∇d` and `w f''⁺(d) ∇d ∇dᵀ`. `placed` is scratch for the placed capsules;
    /// `distances` gets each pair's distance where it was computed (NaN where the bounding
    /// spheres were beyond the loss's reach).
    pub fn add_terms(
        &self,
        terms: &mut Terms,
        kin: &KinematicState,
        model: &RobotModel,
        settings: &TaskSettings,
        found: &mut Found,
    ) {
        let Found {
            placed,
            distances,
            nearest,
        } = found;
        distances.clear();
        *nearest = Nearest::default();
        let kind = TaskKind::SelfCollision;
        let (weight, loss) = (settings.weights[kind], &settings.losses[kind]);
        if weight == 0.0 || self.pairs.is_empty() {
            return;
        }
        self.place(kin, placed);
        let goal = Goal::Range(self.min_distance, f64::INFINITY);
        // Beyond the one-sided wall region the Swamp is exactly −1 with zero slope, so pairs
        // whose bounding spheres are that far apart need no closest points.
        let flat_beyond = self.min_distance + loss.one_sided_width;
        let n = terms.dof();
        for (i, &(a, b)) in self.pairs.iter().enumerate() {
            let (pa, pb) = (&placed[a], &placed[b]);
            let bound = pa.distance_lower_bound(pb);
            if bound > flat_beyond {
                terms.add_value(kind, -weight);
                distances.push(f64::NAN);
                nearest.add(i, bound);
                continue;
            }
            let d = placed_distance(pa, pb);
            distances.push(d.distance);
            nearest.add(i, d.distance);
            let (f, df, d2f) = weighted_jet(&goal, d.distance, weight, loss);
            terms.add_value(kind, f);
            // A distance's second derivatives: the points' (the reach) and the normal's
            // turning (the reach² over the gap between the segments).
            let gap = d.distance.max(0.0) + 0.01;
            terms.add_neglected(df, terms.reach() * (1.0 + terms.reach() / gap));
            if terms.wants_gradient() && df != 0.0 {
                // ∇d once: the gradient's term, and the Hessian model's when asked for.
                let mut dd = [0.0; MAX_DOF];
                let (ca, cb) = (&self.capsules[a], &self.capsules[b]);
                add_distance_gradient(kin, model, ca, cb, &d, 1.0, &mut dd[..n]);
                terms.add_gradient(df, &dd);
                terms.add_curvature(d2f, &dd);
                terms.add_row(kind, &goal, d.distance, (f, df, d2f), &dd);
            }
        }
    }

    /// The distance of every checked pair at the configuration `kin` holds, into `out`.
    pub fn pair_distances(&self, kin: &KinematicState, out: &mut Vec<f64>) {
        out.clear();
        out.extend(
            self.pairs.iter().map(|&(a, b)| {
                capsule_distance(kin, &self.capsules[a], &self.capsules[b]).distance
            }),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The nearest pair and the bound on the others, whatever the order; a NaN (nothing known
    /// of a pair) bounds nothing.
    #[test]
    fn nearest_keeps_the_smallest_and_the_next() {
        let distances = [0.3, 0.05, 0.2, 0.07, 0.9];
        for start in 0..distances.len() {
            let mut nearest = Nearest::default();
            for k in 0..distances.len() {
                let i = (start + k) % distances.len();
                nearest.add(i, distances[i]);
            }
            assert_eq!(
                (nearest.pair, nearest.distance, nearest.others),
                (1, 0.05, 0.07)
            );
        }
        let mut nearest = Nearest::default();
        for (i, d) in [0.3, f64::NAN, 0.05, 0.2].into_iter().enumerate() {
            nearest.add(i, d);
        }
        assert_eq!((nearest.pair, nearest.distance), (2, 0.05));
        assert_eq!(nearest.others, f64::NEG_INFINITY);
    }
    use parry3d_f64::math::Vector as PVector;
    use parry3d_f64::query::closest_points::closest_points_segment_segment_with_locations_nD;
    use parry3d_f64::shape::SegmentPointLocation;

    fn parry_points(
        a: (Point3<f64>, Point3<f64>),
        b: (Point3<f64>, Point3<f64>),
    ) -> (Point3<f64>, Point3<f64>) {
        let v = |p: &Point3<f64>| PVector::new(p.x, p.y, p.z);
        let (la, lb) = closest_points_segment_segment_with_locations_nD(
            (&v(&a.0), &v(&a.1)),
            (&v(&b.0), &v(&b.1)),
        );
        let at = |p: &(Point3<f64>, Point3<f64>), loc| match loc {
            SegmentPointLocation::OnVertex(0) => p.0,
            SegmentPointLocation::OnVertex(_) => p.1,
            SegmentPointLocation::OnEdge([wa, wb]) => {
                Point3::from(p.0.coords * wa + p.1.coords * wb)
            }
        };
        (at(&a, la), at(&b, lb))
    }

    /// The same closest points as parry's, to the bit: crossing, parallel, collinear,
    /// point-like and touching segments, and pseudo-random ones at capsule scale.
    #[test]
    fn closest_points_are_parrys() {
        let p = Point3::new;
        let mut cases = vec![
            (
                (p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0)),
                (p(0.5, -1.0, 0.2), p(0.5, 1.0, 0.2)),
            ),
            (
                (p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0)),
                (p(0.2, 0.1, 0.0), p(1.2, 0.1, 0.0)),
            ),
            (
                (p(0.0, 0.0, 0.0), p(1.0, 0.0, 0.0)),
                (p(2.0, 0.0, 0.0), p(3.0, 0.0, 0.0)),
            ),
            (
                (p(0.1, 0.2, 0.3), p(0.1, 0.2, 0.3)),
                (p(0.0, 0.0, 0.0), p(0.0, 1.0, 0.0)),
            ),
            (
                (p(0.0, 0.0, 0.0), p(0.0, 0.5, 0.0)),
                (p(0.3, 0.3, 0.3), p(0.3, 0.3, 0.3)),
            ),
            (
                (p(0.1, 0.2, 0.3), p(0.1, 0.2, 0.3)),
                (p(0.4, 0.2, 0.3), p(0.4, 0.2, 0.3)),
            ),
            (
                (p(0.0, 0.0, 0.0), p(1.0, 1.0, 0.0)),
                (p(1.0, 1.0, 0.0), p(2.0, 0.0, 0.5)),
            ),
        ];
        // A linear congruential sequence: repeatable without a dependency.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..20_000 {
            let mut q = [0.0; 13];
            q.iter_mut().for_each(|x| *x = next());
            let (a0, b0) = (p(q[0], q[1], q[2]), p(q[3], q[4], q[5]));
            let d = Vector3::new(q[6], q[7], q[8]);
            let (a1, b1) = if q[12] > 0.2 {
                (a0 + d, p(q[9], q[10], q[11]))
            } else {
                // Nearly parallel: the second segment along the first's direction, nudged.
                let nudge = Vector3::new(1e-12, 0.0, 1e-9 * q[9]);
                (a0 + d, b0 + d * (1.0 + 1e-9 * q[10]) + nudge)
            };
            cases.push(((a0, a1), (b0, b1)));
        }
        for (a, b) in cases {
            let (s, t) = closest_parameters(&a.0, &a.1, &b.0, &b.1);
            let ours = (point_at(&a.0, &a.1, s), point_at(&b.0, &b.1, t));
            assert_eq!(ours, parry_points(a, b), "{a:?} {b:?}");
        }
    }
}
