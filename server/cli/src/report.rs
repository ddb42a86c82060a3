//! `rangedik report`: a session recording's figures as a Markdown table, and SVG plots over
//! time (joint positions with their limits, joint velocities against v̄, pose errors against
//! their ranges, solve time against the budget).
//!
//! The figures come from the recorded answers and goal updates alone, with the recorded time
//! steps (the clients' timestamps): velocity, acceleration and jerk by finite differences over
//! the real, uneven steps; exact-DoF errors and range exceedances from each answer's pose errors
//! and held-goal bits against its own update's ranges. The daemon sees no round trip (that is
//! the client's clock), so the table has the daemon's receive-to-send time instead.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use plotters::prelude::*;
use rangedik_client::protocol::{self as wire, Status, ANSWER_TOO_CLOSE};
use rangedik_core::robot::Robot;
use rangedik_core::stats::quantile;
use rangedik_daemon::replay::{Recorded, Recording, Tick};

/// The arguments of `rangedik report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// A session recording.
    pub file: PathBuf,
    /// Where `report.md` and the plots go (created).
    #[arg(long)]
    pub out: PathBuf,
}

/// Writes the report.
pub fn run(args: ReportArgs) -> Result<()> {
    let recording = Recording::read(&args.file)?;
    let h = &recording.header;
    let robot = Robot::from_toml_str(&h.robot_config, &h.robot_file, |_| Ok(h.urdf.clone()))?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let series = Series::of(&recording, &robot);
    let figures = Figures::of(&series, &robot);
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Session {} on {} ({})\n\nDaemon {}, protocol {}; {} ticks over {:.1} s{}.\n",
        h.session,
        h.robot,
        args.file.display(),
        h.daemon_version,
        h.protocol_version,
        series.t.len(),
        series.t.last().copied().unwrap_or(0.0),
        match (&recording.closed, &recording.truncated) {
            (Some(c), _) => format!("; closed, {} events dropped while recording", c.dropped),
            (None, Some(_)) =>
                "; the file ends inside a chunk (the daemon stopped while recording)".into(),
            (None, None) => "; no close record".into(),
        }
    );
    md.push_str(&figures.markdown());
    for (name, draw) in [
        (
            "joints.svg",
            plot_joints as fn(&Series, &Robot, &Path) -> Result<()>,
        ),
        ("velocities.svg", plot_velocities),
        ("pose_errors.svg", plot_pose_errors),
        ("solve_time.svg", plot_solve_time),
    ] {
        draw(&series, &robot, &args.out.join(name))?;
        let _ = writeln!(md, "\n![{name}]({name})");
    }
    let path = args.out.join("report.md");
    std::fs::write(&path, md).with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote {} and 4 plots", path.display());
    Ok(())
}

/// Per tick, in recorded order.
struct Series {
    /// Time since the first tick (s).
    t: Vec<f64>,
    /// Joints.
    q: Vec<Vec<f64>>,
    /// Velocity, acceleration, jerk by finite differences (0 at the first ticks).
    v: Vec<Vec<f64>>,
    a: Vec<Vec<f64>>,
    jerk: Vec<Vec<f64>>,
    /// The ticks themselves.
    ticks: Vec<Tick>,
    /// The session's budget at each tick (µs).
    budget_us: Vec<f64>,
    /// The velocity bound v̄ at each tick (the URDF's limits × velocity_scale).
    velocity_scale: Vec<f64>,
}

impl Series {
    fn of(recording: &Recording, robot: &Robot) -> Self {
        let n = robot.model.dof();
        let mut s = Series {
            t: Vec::new(),
            q: Vec::new(),
            v: Vec::new(),
            a: Vec::new(),
            jerk: Vec::new(),
            ticks: Vec::new(),
            budget_us: Vec::new(),
            velocity_scale: Vec::new(),
        };
        let (mut budget, mut scale) = (
            recording.start.0.budget_us,
            recording.start.0.tasks.velocity_scale,
        );
        let first = recording.ticks().next().map(stamp);
        // The last tick's time, joints, velocity and acceleration.
        let mut last: Option<Previous> = None;
        for event in &recording.events {
            let tick = match event {
                Recorded::Configure(c) => {
                    budget = c.budget_us;
                    scale = c.tasks.velocity_scale;
                    continue;
                }
                Recorded::Reset(_) => {
                    last = None; // at rest again
                    continue;
                }
                Recorded::Tick(t) => t,
                _ => continue,
            };
            let t = (stamp(tick).saturating_sub(first.unwrap_or(0))) as f64 * 1e-9;
            let q: Vec<f64> = tick.answer.q[..n].to_vec();
            let (v, a, j) = match &last {
                Some((t1, q1, v1, a1)) if t > *t1 => {
                    let dt = t - t1;
                    let v: Vec<f64> = (0..n).map(|i| (q[i] - q1[i]) / dt).collect();
                    let a: Vec<f64> = (0..n).map(|i| (v[i] - v1[i]) / dt).collect();
                    let j: Vec<f64> = (0..n).map(|i| (a[i] - a1[i]) / dt).collect();
                    (v, a, j)
                }
                _ => (vec![0.0; n], vec![0.0; n], vec![0.0; n]),
            };
            last = Some((t, q.clone(), v.clone(), a.clone()));
            s.t.push(t);
            s.q.push(q);
            s.v.push(v);
            s.a.push(a);
            s.jerk.push(j);
            s.ticks.push((**tick).clone());
            s.budget_us.push(budget);
            s.velocity_scale.push(scale);
        }
        s
    }
}

/// A tick's time, joints, velocity and acceleration.
type Previous = (f64, Vec<f64>, Vec<f64>, Vec<f64>);

/// A tick's time: the client's timestamp, or the receive time where it sent none.
fn stamp(t: &Tick) -> u64 {
    if t.update.timestamp_ns != 0 {
        t.update.timestamp_ns
    } else {
        t.received_ns
    }
}

/// The session's figures.
struct Figures {
    ticks: usize,
    rejected: usize,
    position_error: (f64, f64),
    rotation_error: (f64, f64),
    exceeded: usize,
    velocity_ratio: f64,
    acceleration_ratio: f64,
    jerk: f64,
    movement: f64,
    solve_us: (f64, f64, f64),
    deadline_misses: usize,
    budget_cut: usize,
    limited: usize,
    too_close: usize,
}

impl Figures {
    fn of(s: &Series, robot: &Robot) -> Self {
        let chains = robot.model.chains.len();
        let solved: Vec<&Tick> = s
            .ticks
            .iter()
            .filter(|t| t.answer.status != Status::Rejected as u32)
            .collect();
        let (pos, rot) = exact_errors(&solved, chains);
        let (velocity_ratio, acceleration_ratio) = bound_ratios(s, robot);
        let n = robot.model.dof();
        let count = |f: fn(&wire::Answer) -> bool| s.ticks.iter().filter(|t| f(&t.answer)).count();
        Self {
            ticks: s.ticks.len(),
            rejected: s.ticks.len() - solved.len(),
            position_error: mean_max(&pos),
            rotation_error: mean_max(&rot),
            exceeded: ticks_outside(&solved, chains),
            velocity_ratio,
            acceleration_ratio,
            jerk: total_jerk(s, n) / (s.t.len().max(1) * n) as f64,
            movement: movement(s, n),
            solve_us: solve_times(&s.ticks),
            deadline_misses: count(|a| a.deadline_missed != 0),
            budget_cut: count(|a| a.status == Status::Budget as u32),
            limited: count(|a| a.limited != 0),
            too_close: count(|a| a.flags & ANSWER_TOO_CLOSE != 0),
        }
    }

    fn markdown(&self) -> String {
        let rows: [(&str, String); 14] = [
            ("ticks", self.ticks.to_string()),
            ("rejected updates", self.rejected.to_string()),
            (
                "exact-DoF position error, mean / max (m)",
                format!(
                    "{:.3e} / {:.3e}",
                    self.position_error.0, self.position_error.1
                ),
            ),
            (
                "exact-DoF rotation error, mean / max (rad)",
                format!(
                    "{:.3e} / {:.3e}",
                    self.rotation_error.0, self.rotation_error.1
                ),
            ),
            ("ticks outside a range", self.exceeded.to_string()),
            ("largest abs(v) / v̄", format!("{:.3}", self.velocity_ratio)),
            (
                "largest abs(a) / ā",
                format!("{:.3}", self.acceleration_ratio),
            ),
            ("mean abs(jerk) (rad/s³)", format!("{:.4}", self.jerk)),
            ("movement Σ abs(Δq) (rad)", format!("{:.3}", self.movement)),
            (
                "daemon receive-to-send p50 / p99 / max (µs)",
                format!(
                    "{:.1} / {:.1} / {:.1}",
                    self.solve_us.0, self.solve_us.1, self.solve_us.2
                ),
            ),
            ("deadline misses", self.deadline_misses.to_string()),
            ("budget-cut ticks", self.budget_cut.to_string()),
            (
                "ticks with a joint held at v̄ or ā",
                self.limited.to_string(),
            ),
            (
                "ticks too close (self or world)",
                self.too_close.to_string(),
            ),
        ];
        let mut s = String::from("| figure | value |\n| --- | --- |\n");
        for (k, v) in rows {
            let _ = writeln!(s, "| {k} | {v} |");
        }
        s
    }
}

/// Tick `t`'s active chain goals among the robot's `chains`, with their chain's index.
fn active_goals(t: &Tick, chains: usize) -> impl Iterator<Item = (usize, &wire::ChainGoal)> {
    t.update.chains[..chains.min(wire::MAX_CHAINS)]
        .iter()
        .enumerate()
        .filter(|(_, goal)| goal.active != 0)
}

/// Whether DoF `i` of `goal` is exact (its range a single value).
fn exact(goal: &wire::ChainGoal, i: usize) -> bool {
    goal.lower[i] == goal.upper[i]
}

/// The norm of pose error `e` over the exact DoFs of `goal` in `r`, if there are any.
fn exact_norm(goal: &wire::ChainGoal, e: &[f64; 6], r: std::ops::Range<usize>) -> Option<f64> {
    let sq: f64 = r
        .clone()
        .filter(|&i| exact(goal, i))
        .map(|i| e[i] * e[i])
        .sum();
    r.clone().any(|i| exact(goal, i)).then(|| sq.sqrt())
}

/// The exact-DoF position and rotation error norms of the active goals of the `solved` ticks.
fn exact_errors(solved: &[&Tick], chains: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut pos, mut rot) = (Vec::new(), Vec::new());
    for t in solved {
        for (c, goal) in active_goals(t, chains) {
            let e = t.answer.pose_errors[c];
            pos.extend(exact_norm(goal, &e, 0..3));
            rot.extend(exact_norm(goal, &e, 3..6));
        }
    }
    (pos, rot)
}

/// How many of the `solved` ticks did not hold some ranged DoF of an active goal.
fn ticks_outside(solved: &[&Tick], chains: usize) -> usize {
    solved
        .iter()
        .filter(|t| {
            active_goals(t, chains).any(|(c, goal)| {
                let held = t.answer.goals_held[c];
                (0..6).any(|i| {
                    let ranged = !exact(goal, i) && (goal.upper[i] - goal.lower[i]).is_finite();
                    ranged && held & (1 << i) == 0
                })
            })
        })
        .count()
}

/// The mean and largest of `v` (NaN if it is empty).
fn mean_max(v: &[f64]) -> (f64, f64) {
    if v.is_empty() {
        (f64::NAN, f64::NAN)
    } else {
        (
            v.iter().sum::<f64>() / v.len() as f64,
            v.iter().copied().fold(0.0, f64::max),
        )
    }
}

/// The largest abs(v) / v̄ and abs(a) / ā over the ticks and joints (ā where it is known).
fn bound_ratios(s: &Series, robot: &Robot) -> (f64, f64) {
    let (mut v_ratio, mut a_ratio) = (0.0_f64, 0.0_f64);
    for k in 0..s.t.len() {
        for j in 0..robot.model.dof() {
            let vbar = robot.model.vars[j].velocity * s.velocity_scale[k];
            v_ratio = v_ratio.max(s.v[k][j].abs() / vbar);
            let abar = robot.acceleration_limits[j];
            if abar.is_finite() {
                a_ratio = a_ratio.max(s.a[k][j].abs() / abar);
            }
        }
    }
    (v_ratio, a_ratio)
}

/// Σ abs(jerk) over the ticks and the `n` joints.
fn total_jerk(s: &Series, n: usize) -> f64 {
    let mut jerk = 0.0;
    for k in 0..s.t.len() {
        for j in 0..n {
            jerk += s.jerk[k][j].abs();
        }
    }
    jerk
}

/// Σ abs(Δq) over the ticks and the `n` joints.
fn movement(s: &Series, n: usize) -> f64 {
    let mut movement = 0.0;
    for k in 1..s.t.len() {
        for j in 0..n {
            movement += (s.q[k][j] - s.q[k - 1][j]).abs();
        }
    }
    movement
}

/// The daemon's receive-to-send time over `ticks`: p50, p99 and max (µs; NaN without ticks).
fn solve_times(ticks: &[Tick]) -> (f64, f64, f64) {
    let mut solve: Vec<f64> = ticks
        .iter()
        .map(|t| t.answer.solve_time_ns as f64 * 1e-3)
        .collect();
    solve.sort_by(f64::total_cmp);
    (
        quantile(&solve, 0.5),
        quantile(&solve, 0.99),
        solve.last().copied().unwrap_or(f64::NAN),
    )
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
];

/// One chart: `lines` (label, points) in colours, `dashed` (label, points) in grey.
fn chart(
    path: &Path,
    title: &str,
    y: &str,
    lines: &[(String, Vec<(f64, f64)>)],
    limits: &[Vec<(f64, f64)>],
) -> Result<()> {
    let fail = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: {e}", path.display());
    let root = SVGBackend::new(path, (1100, 440)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let all = lines
        .iter()
        .flat_map(|(_, p)| p)
        .chain(limits.iter().flatten());
    let (mut x1, mut y0, mut y1) = (1e-3_f64, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, v) in all {
        if v.is_finite() {
            x1 = x1.max(x);
            y0 = y0.min(v);
            y1 = y1.max(v);
        }
    }
    if y0.partial_cmp(&y1) != Some(std::cmp::Ordering::Less) {
        (y0, y1) = (y0.min(0.0) - 1.0, y1.max(0.0) + 1.0);
    }
    let pad = 0.05 * (y1 - y0);
    let mut c = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..x1, (y0 - pad)..(y1 + pad))
        .map_err(|e| fail(&e))?;
    c.configure_mesh()
        .x_desc("time (s)")
        .y_desc(y)
        .draw()
        .map_err(|e| fail(&e))?;
    for l in limits {
        let finite = l.iter().copied().filter(|(_, v)| v.is_finite());
        c.draw_series(LineSeries::new(finite, BLACK.mix(0.35).stroke_width(1)))
            .map_err(|e| fail(&e))?;
    }
    for (k, (label, points)) in lines.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        let finite = points.iter().copied().filter(|(_, v)| v.is_finite());
        c.draw_series(LineSeries::new(finite, colour.stroke_width(1)))
            .map_err(|e| fail(&e))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}

fn plot_joints(s: &Series, robot: &Robot, path: &Path) -> Result<()> {
    let vars = &robot.model.vars;
    let lines: Vec<_> = vars
        .iter()
        .enumerate()
        .map(|(j, v)| {
            (
                v.name.clone(),
                s.t.iter().zip(&s.q).map(|(t, q)| (*t, q[j])).collect(),
            )
        })
        .collect();
    let end = s.t.last().copied().unwrap_or(0.0);
    let limits: Vec<Vec<(f64, f64)>> = vars
        .iter()
        .flat_map(|v| [v.lower, v.upper])
        .filter(|l| l.is_finite())
        .map(|l| vec![(0.0, l), (end, l)])
        .collect();
    chart(
        path,
        "Joint positions (grey: limits)",
        "q (rad or m)",
        &lines,
        &limits,
    )
}

fn plot_velocities(s: &Series, robot: &Robot, path: &Path) -> Result<()> {
    let lines: Vec<_> = robot
        .model
        .vars
        .iter()
        .enumerate()
        .map(|(j, var)| {
            let points = (0..s.t.len())
                .map(|k| (s.t[k], s.v[k][j] / (var.velocity * s.velocity_scale[k])))
                .collect();
            (var.name.clone(), points)
        })
        .collect();
    let end = s.t.last().copied().unwrap_or(0.0);
    let limits = vec![vec![(0.0, 1.0), (end, 1.0)], vec![(0.0, -1.0), (end, -1.0)]];
    chart(
        path,
        "Joint velocities over their bound v̄ (grey: ±1)",
        "v / v̄",
        &lines,
        &limits,
    )
}

fn plot_pose_errors(s: &Series, _robot: &Robot, path: &Path) -> Result<()> {
    const NAMES: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];
    let mut lines = Vec::new();
    let mut limits = Vec::new();
    for (i, name) in NAMES.iter().enumerate() {
        // A DoF free on every tick says nothing against a range (and its error, up to π,
        // would hide the others).
        let free = |t: &Tick| {
            let c = &t.update.chains[0];
            c.active == 0 || (c.upper[i] - c.lower[i]).is_infinite()
        };
        if s.ticks.iter().all(free) {
            continue;
        }
        let at = |f: &dyn Fn(&Tick) -> f64| -> Vec<(f64, f64)> {
            s.t.iter()
                .zip(&s.ticks)
                .map(|(t, tick)| (*t, f(tick)))
                .collect()
        };
        lines.push((
            format!("chain 0 {name} (m or rad)"),
            at(&|t: &Tick| t.answer.pose_errors[0][i]),
        ));
        limits.push(at(&|t: &Tick| t.update.chains[0].lower[i]));
        limits.push(at(&|t: &Tick| t.update.chains[0].upper[i]));
    }
    chart(
        path,
        "Pose errors in the goal frame, chain 0, its constrained DoFs (grey: each tick's range)",
        "error",
        &lines,
        &limits,
    )
}

fn plot_solve_time(s: &Series, _robot: &Robot, path: &Path) -> Result<()> {
    let lines = vec![(
        "receive to send".to_owned(),
        s.t.iter()
            .zip(&s.ticks)
            .map(|(t, tick)| (*t, tick.answer.solve_time_ns as f64 * 1e-3))
            .collect(),
    )];
    let budget = vec![s
        .t
        .iter()
        .copied()
        .zip(s.budget_us.iter().copied())
        .collect()];
    chart(
        path,
        "Daemon time per tick (grey: the session's budget)",
        "µs",
        &lines,
        &budget,
    )
}
