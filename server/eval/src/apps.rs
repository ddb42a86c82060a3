//! The four benchmark applications of §V-E, generated from a seed: writing, spraying, wiping and
//! filling water, each a goal stream at 30 Hz with Table I's tolerances in the goal frame.
//!
//! Each application is a path of segments (lines, cubic Bézier curves, dwells), each timed with a
//! minimum-jerk profile so that it starts and ends at rest; the whole path is then time-scaled to
//! span exactly the requested number of poses. Transitions (lifting the marker between strokes,
//! moving between spray points, carrying the cup) are part of the path.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_6};

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use crate::stream::GoalRow;
use rangedik_core::goals::MAX_CHAINS;

use super::scene::{Board, FillingCubes, Scene};

/// The control rate of the benchmark (Hz).
pub const RATE_HZ: f64 = 30.0;

/// A benchmark application.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum App {
    /// Drawing 5 random cubic Bézier curves with a marker on the whiteboard.
    Writing,
    /// Spraying cleaner at points covering the whiteboard.
    Spraying,
    /// Wiping the whiteboard along a lawnmower path with a round eraser.
    Wiping,
    /// Carrying a cup from the table to a faucet and on to its final place.
    Filling,
}

impl App {
    /// All four, in the paper's order.
    pub const ALL: [Self; 4] = [Self::Writing, Self::Spraying, Self::Wiping, Self::Filling];

    /// Its name in tables and files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Writing => "writing",
            Self::Spraying => "spraying",
            Self::Wiping => "wiping",
            Self::Filling => "filling",
        }
    }

    /// Parses a name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|a| a.name() == name)
    }

    /// Table I: half-width tolerances `x, y, z` (m), `rx, ry, rz` (rad) in the goal frame
    /// (`0` exact, `∞` free).
    pub fn tolerances(self) -> [f64; 6] {
        let inf = f64::INFINITY;
        match self {
            Self::Writing => [0.0, 0.0, 0.0, FRAC_PI_6, FRAC_PI_6, inf],
            Self::Spraying => [0.05, 0.05, 0.0, 0.0, 0.0, 0.0],
            Self::Wiping => [0.0, 0.0, 0.0, 0.0, 0.0, inf],
            Self::Filling => [0.05, 0.0, 0.05, 0.0, inf, 0.0],
        }
    }
}

/// SplitMix64: a small, seeded, portable generator (the same streams on every platform).
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x6a09_e667_f3bc_c909)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[a, b)`.
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }

    /// Uniform in a cube of edge `edge` around `centre`.
    pub fn in_cube(&mut self, centre: &Vector3<f64>, edge: f64) -> Vector3<f64> {
        let h = 0.5 * edge;
        centre
            + Vector3::new(
                self.uniform(-h, h),
                self.uniform(-h, h),
                self.uniform(-h, h),
            )
    }
}

#[derive(Clone, Copy, Debug)]
enum Shape {
    Line(Vector3<f64>, Vector3<f64>),
    Bezier([Vector3<f64>; 4]),
}

impl Shape {
    fn at(&self, s: f64) -> Vector3<f64> {
        match self {
            Self::Line(a, b) => a + (b - a) * s,
            Self::Bezier([p0, p1, p2, p3]) => {
                let r = 1.0 - s;
                p0 * (r * r * r)
                    + p1 * (3.0 * r * r * s)
                    + p2 * (3.0 * r * s * s)
                    + p3 * (s * s * s)
            }
        }
    }

    fn length(&self) -> f64 {
        match self {
            Self::Line(a, b) => (b - a).norm(),
            Self::Bezier(_) => {
                let steps = 64;
                (0..steps)
                    .map(|k| {
                        let (s0, s1) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
                        (self.at(s1) - self.at(s0)).norm()
                    })
                    .sum()
            }
        }
    }
}

/// The shortest segment duration (s): even a tiny move takes this long.
const MIN_SEGMENT_S: f64 = 0.3;

/// A position path: segments, each with a duration, traversed with minimum-jerk timing.
#[derive(Clone, Debug, Default)]
pub struct Path {
    segments: Vec<(Shape, f64)>,
}

impl Path {
    fn end(&self) -> Vector3<f64> {
        self.segments
            .last()
            .map(|(s, _)| s.at(1.0))
            .expect("a path starts with a segment")
    }

    fn start_at(p: Vector3<f64>) -> Self {
        Self {
            segments: vec![(Shape::Line(p, p), MIN_SEGMENT_S)],
        }
    }

    fn push(&mut self, shape: Shape, speed: f64) {
        let duration = (shape.length() / speed).max(MIN_SEGMENT_S);
        self.segments.push((shape, duration));
    }

    /// A straight move to `p` at about `speed` (m/s, average).
    fn line_to(&mut self, p: Vector3<f64>, speed: f64) {
        let a = self.end();
        self.push(Shape::Line(a, p), speed);
    }

    /// A cubic Bézier from the current end through control points `c1, c2` to `p`.
    fn bezier_to(&mut self, c1: Vector3<f64>, c2: Vector3<f64>, p: Vector3<f64>, speed: f64) {
        let a = self.end();
        self.push(Shape::Bezier([a, c1, c2, p]), speed);
    }

    /// Holding still for `seconds`.
    fn dwell(&mut self, seconds: f64) {
        let a = self.end();
        self.segments.push((Shape::Line(a, a), seconds));
    }

    /// The nominal duration (s).
    pub fn duration(&self) -> f64 {
        self.segments.iter().map(|(_, d)| d).sum()
    }

    /// `count` positions at `rate` Hz, the path time-scaled to span them exactly.
    pub fn sample(&self, count: usize, rate: f64) -> Vec<Vector3<f64>> {
        let span = (count.max(2) - 1) as f64 / rate;
        let scale = self.duration() / span;
        let mut out = Vec::with_capacity(count);
        let mut seg = 0;
        let mut seg_start = 0.0;
        for k in 0..count {
            let t = (k as f64 / rate * scale).min(self.duration());
            while seg + 1 < self.segments.len() && t > seg_start + self.segments[seg].1 {
                seg_start += self.segments[seg].1;
                seg += 1;
            }
            let (shape, d) = &self.segments[seg];
            let tau = ((t - seg_start) / d).clamp(0.0, 1.0);
            out.push(shape.at(minimum_jerk(tau)));
        }
        out
    }
}

/// The minimum-jerk time scaling `10τ³ − 15τ⁴ + 6τ⁵`: rest to rest, zero acceleration at both
/// ends.
pub fn minimum_jerk(tau: f64) -> f64 {
    let t3 = tau * tau * tau;
    t3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)
}

/// A whiteboard tilted by `facing` (0 vertical, π/2 horizontal): its centre and its in-plane
/// axes `u` (horizontal edge), `v` and normal `n` (towards the robot), right-handed.
#[derive(Clone, Copy, Debug)]
pub struct BoardFrame {
    /// Centre (m).
    pub centre: Vector3<f64>,
    /// Horizontal in-plane axis.
    pub u: Vector3<f64>,
    /// The other in-plane axis (up the board).
    pub v: Vector3<f64>,
    /// The board's normal, pointing out of its writing side.
    pub n: Vector3<f64>,
    /// Half width and half height (m).
    pub half: [f64; 2],
}

impl BoardFrame {
    /// The board of `board` at facing angle `facing`.
    pub fn new(board: &Board, facing: f64) -> Self {
        let up = Vector3::z();
        let d = Vector3::new(board.centre.x, board.centre.y, 0.0).normalize();
        let n = -d * facing.cos() + up * facing.sin();
        let v = up * facing.cos() + d * facing.sin();
        let u = d.cross(&up);
        Self {
            centre: board.centre,
            u,
            v,
            n,
            half: [0.5 * board.size[0], 0.5 * board.size[1]],
        }
    }

    /// The point at board coordinates `(a, b)` (m from the centre along `u`, `v`), lifted `h`
    /// off the surface along the normal.
    pub fn point(&self, a: f64, b: f64, h: f64) -> Vector3<f64> {
        self.centre + self.u * a + self.v * b + self.n * h
    }

    /// The tool orientation facing the board: tool z into the board (`−n`), tool x along `u`.
    pub fn tool_orientation(&self) -> UnitQuaternion<f64> {
        let r = Matrix3::from_columns(&[self.u, -self.v, -self.n]);
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
    }
}

/// One generated application run: its goal rows and what was drawn for it.
#[derive(Clone, Debug)]
pub struct AppPath {
    /// The application.
    pub app: App,
    /// The seed.
    pub seed: u64,
    /// The goal rows at 30 Hz, with Table I's tolerances.
    pub rows: Vec<GoalRow>,
    /// The whiteboard's facing angle (rad), for the board applications.
    pub facing: Option<f64>,
    /// Nominal path duration before time scaling (s).
    pub nominal_duration: f64,
}

/// Generates application `app` for `scene` from `seed`, as `poses` goal rows at 30 Hz.
pub fn generate(app: App, scene: &Scene, seed: u64, poses: usize) -> AppPath {
    // Each application and seed draws from its own stream.
    let mut rng = Rng::new(seed.wrapping_mul(0x100).wrapping_add(app as u64));
    let (path, orientation, facing) = match app {
        App::Writing | App::Spraying | App::Wiping => {
            let facing = rng.uniform(0.0, FRAC_PI_2);
            let frame = BoardFrame::new(&scene.board, facing);
            let path = match app {
                App::Writing => writing(&frame, &mut rng),
                App::Spraying => spraying(&frame, &mut rng),
                _ => wiping(&frame, &mut rng),
            };
            (path, frame.tool_orientation(), Some(facing))
        }
        App::Filling => {
            let (path, orientation) = filling(&scene.filling, &mut rng);
            (path, orientation, None)
        }
    };
    let q = orientation.as_ref();
    let quaternion = [q.i, q.j, q.k, q.w];
    let tol = app.tolerances();
    let rows = path
        .sample(poses, RATE_HZ)
        .into_iter()
        .enumerate()
        .map(|(k, p)| {
            let mut chains = [([0.0; 3], [0.0, 0.0, 0.0, 1.0], [0.0; 6]); MAX_CHAINS];
            chains[0] = ([p.x, p.y, p.z], quaternion, tol);
            GoalRow {
                t: k as f64 / RATE_HZ,
                chains,
                count: 1,
            }
        })
        .collect();
    AppPath {
        app,
        seed,
        rows,
        facing,
        nominal_duration: path.duration(),
    }
}

/// Margin kept free at the board's edges (m).
const BOARD_MARGIN: f64 = 0.02;
/// Marker lift between strokes (m).
const PEN_LIFT: f64 = 0.03;

/// Writing: 5 cubic Bézier curves with control points uniform on the board; between strokes the
/// marker lifts, travels and comes down again.
fn writing(board: &BoardFrame, rng: &mut Rng) -> Path {
    let [ha, hb] = [board.half[0] - BOARD_MARGIN, board.half[1] - BOARD_MARGIN];
    let on_board = |rng: &mut Rng| (rng.uniform(-ha, ha), rng.uniform(-hb, hb));
    let (a, b) = on_board(rng);
    let mut path = Path::start_at(board.point(a, b, 0.0));
    for stroke in 0..5 {
        if stroke > 0 {
            let (a, b) = on_board(rng);
            let here = path.end();
            path.line_to(here + board.n * PEN_LIFT, 0.05);
            path.line_to(board.point(a, b, PEN_LIFT), 0.1);
            path.line_to(board.point(a, b, 0.0), 0.05);
        }
        let [c1, c2, end] = [on_board(rng), on_board(rng), on_board(rng)];
        path.bezier_to(
            board.point(c1.0, c1.1, 0.0),
            board.point(c2.0, c2.1, 0.0),
            board.point(end.0, end.1, 0.0),
            0.05,
        );
    }
    path
}

/// Spray nozzle distance from the board (m).
const SPRAY_STANDOFF: f64 = 0.10;

/// Spraying: one uniform point in each cell of a 4 × 3 grid over the board (so that the points
/// cover it), visited row by row in alternating directions, with a one-second spray at each.
fn spraying(board: &BoardFrame, rng: &mut Rng) -> Path {
    let (cols, rows) = (4, 3);
    let [ha, hb] = [board.half[0] - BOARD_MARGIN, board.half[1] - BOARD_MARGIN];
    let (wa, wb) = (2.0 * ha / cols as f64, 2.0 * hb / rows as f64);
    let mut points = Vec::with_capacity(cols * rows);
    for r in 0..rows {
        for k in 0..cols {
            let c = if r % 2 == 0 { k } else { cols - 1 - k };
            let a = -ha + wa * (c as f64 + rng.unit());
            let b = -hb + wb * (r as f64 + rng.unit());
            points.push(board.point(a, b, SPRAY_STANDOFF));
        }
    }
    let mut path = Path::start_at(points[0]);
    path.dwell(1.0);
    for p in &points[1..] {
        path.line_to(*p, 0.08);
        path.dwell(1.0);
    }
    path
}

/// Eraser radius (m).
const ERASER_RADIUS: f64 = 0.03;

/// Wiping: a lawnmower path covering the board with the round eraser (passes one eraser radius
/// apart plus overlap), from a random corner, sweeping along a random board axis.
fn wiping(board: &BoardFrame, rng: &mut Rng) -> Path {
    let along_u = rng.unit() < 0.5;
    let flip_a = rng.unit() < 0.5;
    let flip_b = rng.unit() < 0.5;
    let [ha, hb] = [board.half[0] - ERASER_RADIUS, board.half[1] - ERASER_RADIUS];
    // (sweep half-length, cross half-length)
    let (hs, hc) = if along_u { (ha, hb) } else { (hb, ha) };
    let spacing = 1.5 * ERASER_RADIUS;
    let passes = ((2.0 * hc) / spacing).ceil() as usize + 1;
    let point = |s: f64, c: f64| {
        let (mut a, mut b) = if along_u { (s, c) } else { (c, s) };
        if flip_a {
            a = -a;
        }
        if flip_b {
            b = -b;
        }
        board.point(a, b, 0.0)
    };
    let mut path = Path::start_at(point(-hs, -hc));
    for k in 0..passes {
        let c = -hc + 2.0 * hc * k as f64 / (passes - 1) as f64;
        let (from, to) = if k % 2 == 0 { (-hs, hs) } else { (hs, -hs) };
        if k > 0 {
            path.line_to(point(from, c), 0.05);
        }
        path.line_to(point(to, c), 0.06);
    }
    path
}

/// How high the cup is lifted off the table to carry it (m).
const CUP_LIFT: f64 = 0.08;

/// Filling water, three cups: each cup starts at a uniform point of the cup cube, is lifted,
/// carried to the faucet (a uniform point of its cube, one per run) and held there for three
/// seconds, then carried to a uniform point of the place cube and put down; the hand then
/// returns to the next cup. The cup's axis (the goal frame's y) stays vertical; the hand faces
/// away from the base, towards the faucet.
fn filling(cubes: &FillingCubes, rng: &mut Rng) -> (Path, UnitQuaternion<f64>) {
    let up = Vector3::z();
    let faucet = rng.in_cube(&cubes.faucet, cubes.cube);
    let mut path = Path::default();
    for cup in 0..3 {
        let start = rng.in_cube(&cubes.cup, cubes.cube);
        let place = rng.in_cube(&cubes.place, cubes.cube);
        if cup == 0 {
            path = Path::start_at(start);
        } else {
            path.line_to(start + up * CUP_LIFT, 0.1);
            path.line_to(start, 0.05);
        }
        path.dwell(0.5);
        path.line_to(start + up * CUP_LIFT, 0.05);
        path.line_to(faucet, 0.1);
        path.dwell(3.0);
        path.line_to(place + up * CUP_LIFT, 0.1);
        path.line_to(place, 0.05);
        path.dwell(0.5);
        path.line_to(place + up * CUP_LIFT, 0.05);
    }
    let z = Vector3::new(cubes.faucet.x, cubes.faucet.y, 0.0).normalize();
    let y = up;
    let x = y.cross(&z);
    let r = Matrix3::from_columns(&[x, y, z]);
    (
        path,
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        Scene::builtin().remove(0)
    }

    #[test]
    fn paths_have_the_requested_length_and_rate_and_are_seeded() {
        let s = scene();
        for app in App::ALL {
            let a = generate(app, &s, 7, 2000);
            assert_eq!(a.rows.len(), 2000);
            assert!((a.rows[1999].t - 1999.0 / 30.0).abs() < 1e-9);
            let b = generate(app, &s, 7, 2000);
            assert_eq!(a.rows, b.rows, "{app:?} is not reproducible");
            let c = generate(app, &s, 8, 2000);
            assert_ne!(a.rows, c.rows, "{app:?} ignores the seed");
            for r in &a.rows {
                assert_eq!(r.chains[0].2, app.tolerances());
                assert!(r.chains[0].0.iter().all(|v| v.is_finite()));
            }
        }
    }

    #[test]
    fn paths_start_and_end_at_rest_and_move_at_plausible_speeds() {
        let s = scene();
        for seed in 0..5 {
            for app in App::ALL {
                let a = generate(app, &s, seed, 2000);
                let p: Vec<Vector3<f64>> = a
                    .rows
                    .iter()
                    .map(|r| Vector3::from(r.chains[0].0))
                    .collect();
                let speed = |k: usize| (p[k + 1] - p[k]).norm() * RATE_HZ;
                assert!(speed(0) < 1e-3 && speed(1998) < 1e-3, "{app:?}");
                let top = (0..1999).map(speed).fold(0.0, f64::max);
                // Plausible for a marker, a sprayer, an eraser and a cup: a few cm/s, not m/s.
                assert!(
                    top > 0.01 && top < 0.4,
                    "{app:?} seed {seed}: top speed {top}"
                );
            }
        }
    }

    #[test]
    fn board_points_lie_on_the_board_and_the_tool_faces_it() {
        let s = scene();
        for facing in [0.0, 0.4, FRAC_PI_2] {
            let b = BoardFrame::new(&s.board, facing);
            assert!((b.u.cross(&b.v) - b.n).norm() < 1e-12, "right-handed");
            let p = b.point(0.1, -0.05, 0.0);
            assert!((p - b.centre).dot(&b.n).abs() < 1e-12);
            let tool_z = b.tool_orientation() * Vector3::z();
            assert!((tool_z + b.n).norm() < 1e-12);
        }
        // 0 is vertical (normal horizontal), π/2 horizontal (normal up).
        assert!(BoardFrame::new(&s.board, 0.0).n.z.abs() < 1e-12);
        assert!((BoardFrame::new(&s.board, FRAC_PI_2).n.z - 1.0).abs() < 1e-12);
    }

    #[test]
    fn minimum_jerk_is_rest_to_rest() {
        assert_eq!(minimum_jerk(0.0), 0.0);
        assert!((minimum_jerk(1.0) - 1.0).abs() < 1e-15);
        assert!((minimum_jerk(0.5) - 0.5).abs() < 1e-15);
        let h = 1e-6;
        assert!((minimum_jerk(h) - minimum_jerk(0.0)) / h < 1e-6);
        assert!((minimum_jerk(1.0) - minimum_jerk(1.0 - h)) / h < 1e-6);
    }

    #[test]
    fn the_generator_is_uniform_enough() {
        let mut rng = Rng::new(1);
        let n = 100_000;
        let mean = (0..n).map(|_| rng.unit()).sum::<f64>() / n as f64;
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
    }
}
