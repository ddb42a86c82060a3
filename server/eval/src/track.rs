//! Offline tracking of a goal stream: the `rangedik track` command's engine.
//!
//! Goal CSV: a header, then rows `t, (x, y, z, qx, qy, qz, qw, tol_x, tol_y, tol_z, tol_rx,
//! tol_ry, tol_rz) × chains` — base frame, seconds, tolerances as half-widths in the goal frame
//! (`0` exact, `inf` free).

use std::fmt::Write as _;

use thiserror::Error;

use crate::stream::Bounds;
pub use crate::stream::GoalRow;
use rangedik_core::goals::{GoalError, MAX_CHAINS};
use rangedik_core::settings::TaskSettings;
use rangedik_core::solver::{Answer, MotionGenerator, Status};
use rangedik_core::stats::quantiles;

/// Columns per chain in a goal row.
pub const COLUMNS_PER_CHAIN: usize = 13;

/// A malformed goal file.
#[derive(Debug, Error)]
pub enum TrackError {
    /// A row has the wrong number of columns or an unparsable number.
    #[error("goal file line {line}: {what}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// The file has no rows.
    #[error("goal file has no goal rows")]
    Empty,
}

/// Parses a goal CSV for a robot with `chains` chains.
pub fn parse_goals(text: &str, chains: usize) -> Result<Vec<GoalRow>, TrackError> {
    let expected = 1 + COLUMNS_PER_CHAIN * chains;
    let mut rows = Vec::new();
    for (index, line) in text.lines().enumerate().skip(1) {
        let line_no = index + 1;
        if line.trim().is_empty() {
            continue;
        }
        let values: Vec<&str> = line.split(',').map(str::trim).collect();
        if values.len() != expected {
            return Err(TrackError::Parse {
                line: line_no,
                what: format!(
                    "{} columns, expected {expected} (t + 13 per chain × {chains} chains)",
                    values.len()
                ),
            });
        }
        let mut numbers = Vec::with_capacity(expected);
        for v in values {
            numbers.push(v.parse::<f64>().map_err(|_| TrackError::Parse {
                line: line_no,
                what: format!("`{v}` is not a number"),
            })?);
        }
        let mut row = GoalRow {
            t: numbers[0],
            chains: [([0.0; 3], [0.0, 0.0, 0.0, 1.0], [0.0; 6]); MAX_CHAINS],
            count: chains,
        };
        for c in 0..chains {
            let k = 1 + c * COLUMNS_PER_CHAIN;
            let s = &numbers[k..k + COLUMNS_PER_CHAIN];
            row.chains[c] = (
                [s[0], s[1], s[2]],
                [s[3], s[4], s[5], s[6]],
                [s[7], s[8], s[9], s[10], s[11], s[12]],
            );
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(TrackError::Empty);
    }
    Ok(rows)
}

/// One tracked row's outcome.
#[derive(Clone, Copy, Debug)]
pub struct TrackedRow {
    /// The goal row's time.
    pub t: f64,
    /// The answer (for a rejected row: the unchanged configuration, status `Rejected`).
    pub answer: Answer,
    /// The rejection, if any.
    pub rejection: Option<GoalError>,
}

/// Runs the motion generator over the rows. The first row's time step is the second row's
/// spacing (the robot starts at rest at its current configuration).
pub fn track(generator: &mut MotionGenerator, rows: &[GoalRow]) -> Vec<TrackedRow> {
    // The file's median time step is the nominal period: the first row's, and the one a row
    // after a pause (a step beyond `max_dt`, by default 4 × nominal) restarts with.
    let mut steps: Vec<f64> = rows.windows(2).map(|w| w[1].t - w[0].t).collect();
    let [median] = quantiles(&mut steps, [0.5]);
    if median.is_finite() && median > 0.0 {
        let t = *generator.task_settings();
        let tasks = TaskSettings {
            nominal_dt: median,
            // A robot's own max_dt stays, unless it is below the file's period.
            max_dt: if t.max_dt > 0.0 {
                t.max_dt.max(median)
            } else {
                0.0
            },
            ..t
        };
        generator
            .set_tasks(tasks)
            .expect("a positive nominal step with max_dt at or above it is valid");
    }
    let first_dt = generator.task_settings().nominal_dt;
    let mut out = Vec::with_capacity(rows.len());
    for (k, row) in rows.iter().enumerate() {
        let dt = if k == 0 {
            first_dt
        } else {
            row.t - rows[k - 1].t
        };
        let result = row.goals().and_then(|g| generator.step(&g, dt));
        out.push(match result {
            Ok(answer) => TrackedRow {
                t: row.t,
                answer,
                rejection: None,
            },
            Err(e) => TrackedRow {
                t: row.t,
                answer: generator.rejected(),
                rejection: Some(e),
            },
        });
    }
    out
}

/// The output CSV: `t,q0,…,q{n-1},solve_us,iterations,status,evaluations,limited,`
/// `self_distance,world_distance,distance_limited` (distances in m, empty where the robot has no
/// checked pair or the world no obstacle; `distance_limited` 1 where a distance limit changed
/// the answer).
pub fn to_csv(rows: &[TrackedRow], dof: usize) -> String {
    let mut s = String::from("t");
    for i in 0..dof {
        let _ = write!(s, ",q{i}");
    }
    s.push_str(
        ",solve_us,iterations,status,evaluations,limited,self_distance,world_distance,\
         distance_limited\n",
    );
    let distance = |d: Option<f64>| d.map(|d| format!("{d:.6}")).unwrap_or_default();
    for r in rows {
        let _ = write!(s, "{}", r.t);
        for q in r.answer.joints() {
            let _ = write!(s, ",{q:.12}");
        }
        let _ = writeln!(
            s,
            ",{:.3},{},{},{},{},{},{},{}",
            r.answer.solve_time.as_secs_f64() * 1e6,
            r.answer.iterations,
            r.answer.status.as_str(),
            r.answer.evaluations,
            r.answer.limited.count_ones(),
            distance(r.answer.self_distance),
            distance(r.answer.world_distance),
            u8::from(r.answer.distance_limited)
        );
    }
    s
}

/// Summary figures of a tracked stream.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct TrackSummary {
    /// Rows tracked.
    pub rows: usize,
    /// Rows rejected.
    pub rejected: usize,
    /// Rows per status.
    pub converged: usize,
    /// Rows that hit the iteration cap.
    pub iteration_cap: usize,
    /// Rows that hit the time budget.
    pub budget: usize,
    /// Solutions where some ranged DoF was outside its tolerance.
    pub exceedances: usize,
    /// Mean position error over the strict (zero-tolerance) position DoFs (m).
    pub strict_position_mean: f64,
    /// Largest such error (m).
    pub strict_position_max: f64,
    /// Mean rotation error over the strict rotation DoFs (rad).
    pub strict_rotation_mean: f64,
    /// Largest such error (rad).
    pub strict_rotation_max: f64,
    /// Solve time percentiles (µs).
    pub solve_us_p50: f64,
    /// 99th percentile (µs).
    pub solve_us_p99: f64,
    /// Largest (µs).
    pub solve_us_max: f64,
    /// The largest joint speed over its bound `v̄` (by finite differences of the answers; at
    /// most 1).
    pub max_velocity_ratio: f64,
    /// The largest joint acceleration over its bound `ā` (at most 1; 0 without `ā`).
    pub max_acceleration_ratio: f64,
    /// Ticks with some joint held at a velocity or acceleration bound.
    pub limited_ticks: usize,
    /// The smallest robot–obstacle distance over the answered rows (m; NaN without a world).
    pub world_distance_min: f64,
    /// Answered rows closer than a `min_distance` (to an obstacle, or between two capsules).
    pub too_close_ticks: usize,
    /// The smallest self-collision distance over the answered rows (m; NaN without pairs).
    pub self_distance_min: f64,
    /// Answered rows a distance limit changed.
    pub distance_limited_ticks: usize,
}

impl std::fmt::Display for TrackSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} rows ({} rejected), {} converged, {} at the iteration cap, {} exceedances; \
             strict-DoF error: position mean {:.3e} m (max {:.3e}), rotation mean {:.3e} rad \
             (max {:.3e}); solve time p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; largest |v|/v̄ \
             {:.3}, |a|/ā {:.3}, {} ticks at a bound",
            self.rows,
            self.rejected,
            self.converged,
            self.iteration_cap,
            self.exceedances,
            self.strict_position_mean,
            self.strict_position_max,
            self.strict_rotation_mean,
            self.strict_rotation_max,
            self.solve_us_p50,
            self.solve_us_p99,
            self.solve_us_max,
            self.max_velocity_ratio,
            self.max_acceleration_ratio,
            self.limited_ticks
        )?;
        if self.self_distance_min.is_finite() {
            write!(
                f,
                "; closest self-collision pair {:.4} m",
                self.self_distance_min
            )?;
        }
        if self.world_distance_min.is_finite() {
            write!(f, "; closest obstacle {:.4} m", self.world_distance_min)?;
        }
        write!(
            f,
            "; {} ticks held by a distance limit, {} below a min_distance",
            self.distance_limited_ticks, self.too_close_ticks
        )
    }
}

/// What a run's joint speeds and accelerations are measured against: where it started (at rest),
/// the nominal time step (of the tick after a pause) and the bounds `v̄`, `ā` per joint.
#[derive(Clone, Debug)]
pub struct MotionLimits {
    /// The configuration the run started at, at rest.
    pub q_start: Vec<f64>,
    /// The nominal time step (s).
    pub nominal_dt: f64,
    /// `v̄` per joint.
    pub velocity: Vec<f64>,
    /// `ā` per joint (∞ where unknown).
    pub acceleration: Vec<f64>,
}

impl MotionLimits {
    /// The limits a generator runs with, from its current configuration.
    pub fn of(generator: &MotionGenerator) -> Self {
        let (velocity, acceleration) = generator.motion_limits();
        Self {
            q_start: generator.q().to_vec(),
            nominal_dt: generator.task_settings().nominal_dt,
            velocity: velocity.to_vec(),
            acceleration: acceleration.to_vec(),
        }
    }

    /// The largest |v|/v̄ and |a|/ā over the answered rows, by finite differences over the
    /// rows' times (after a pause: from rest, over the nominal step).
    pub fn ratios(&self, rows: &[TrackedRow]) -> (f64, f64) {
        let n = self.q_start.len();
        let (mut q, mut v) = (self.q_start.clone(), vec![0.0; n]);
        let (mut t_prev, mut worst_v, mut worst_a) = (None::<f64>, 0.0_f64, 0.0_f64);
        let bounds = Bounds {
            velocity: &self.velocity,
            acceleration: &self.acceleration,
        };
        for r in rows.iter().filter(|r| r.rejection.is_none()) {
            let dt = match (t_prev, r.answer.paused) {
                (Some(t), false) => r.t - t,
                _ => self.nominal_dt,
            };
            if r.answer.paused {
                v.fill(0.0);
            }
            for (j, &x) in r.answer.joints().iter().enumerate() {
                let vj = (x - q[j]) / dt;
                let (v_ratio, a_ratio) = bounds.ratios(j, vj, (vj - v[j]) / dt);
                (worst_v, worst_a) = (worst_v.max(v_ratio), worst_a.max(a_ratio));
                (q[j], v[j]) = (x, vj);
            }
            t_prev = Some(r.t);
        }
        (worst_v, worst_a)
    }
}

/// Computes the summary. Exceedance: a DoF with a finite nonzero tolerance `h` whose error
/// exceeds `h` (by more than 1e-9).
pub fn summarize(rows: &[TrackedRow], goals: &[GoalRow], motion: &MotionLimits) -> TrackSummary {
    let mut s = TrackSummary {
        rows: rows.len(),
        ..Default::default()
    };
    (s.max_velocity_ratio, s.max_acceleration_ratio) = motion.ratios(rows);
    s.limited_ticks = rows.iter().filter(|r| r.answer.limited != 0).count();
    s.world_distance_min = rows
        .iter()
        .filter_map(|r| r.answer.world_distance)
        .fold(f64::NAN, f64::min);
    s.too_close_ticks = rows.iter().filter(|r| r.answer.too_close).count();
    s.self_distance_min = rows
        .iter()
        .filter_map(|r| r.answer.self_distance)
        .fold(f64::NAN, f64::min);
    s.distance_limited_ticks = rows.iter().filter(|r| r.answer.distance_limited).count();
    let (mut pos_sum, mut pos_n, mut rot_sum, mut rot_n) = (0.0, 0usize, 0.0, 0usize);
    let mut times = Vec::with_capacity(rows.len());
    for (r, g) in rows.iter().zip(goals) {
        match r.answer.status {
            Status::Rejected => {
                s.rejected += 1;
                continue;
            }
            Status::Converged => s.converged += 1,
            Status::IterationCap => s.iteration_cap += 1,
            Status::TimeBudget => s.budget += 1,
            Status::NumericalFailure => {}
        }
        times.push(r.answer.solve_time.as_secs_f64() * 1e6);
        let mut exceeded = false;
        for c in 0..g.count {
            let tol = g.chains[c].2;
            for (i, (e, h)) in r.answer.pose_errors[c].iter().zip(&tol).enumerate() {
                let (e, h) = (e.abs(), h.abs());
                if h == 0.0 {
                    if i < 3 {
                        pos_sum += e;
                        pos_n += 1;
                        s.strict_position_max = s.strict_position_max.max(e);
                    } else {
                        rot_sum += e;
                        rot_n += 1;
                        s.strict_rotation_max = s.strict_rotation_max.max(e);
                    }
                } else if h.is_finite() && e > h + 1e-9 {
                    exceeded = true;
                }
            }
        }
        if exceeded {
            s.exceedances += 1;
        }
    }
    s.strict_position_mean = if pos_n > 0 {
        pos_sum / pos_n as f64
    } else {
        0.0
    };
    s.strict_rotation_mean = if rot_n > 0 {
        rot_sum / rot_n as f64
    } else {
        0.0
    };
    [s.solve_us_p50, s.solve_us_p99, s.solve_us_max] = quantiles(&mut times, [0.5, 0.99, 1.0]);
    s
}
