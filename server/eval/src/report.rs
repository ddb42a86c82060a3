//! Tables of an evaluation: a Markdown report laid out like the paper's Table II (and one table
//! per application), and a CSV of every run.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use rangedik_core::stats::quantile;

use super::apps::App;
use super::scene::Scene;
use super::{EvalSettings, Method, Run};

/// The head of `results.md`: the command, what ran, the solver and the machine.
pub fn header(command: &str, scenes: &[Scene], settings: &EvalSettings, runs: &[Run]) -> String {
    let solver = scenes.first().map_or("–".to_owned(), |s| {
        format!("{:?}", s.robot.solver.method).to_lowercase()
    });
    format!(
        "# rangedik eval\n\nCommand: `{command}`\n\n{} robot(s), {} application(s), {} seed(s), \
         {} poses per run at 30 Hz, {} method(s): {} runs, {} solves. Solver of the RangedIK and \
         RelaxedIK-mode runs: {solver}. Machine: {}.\n",
        scenes.len(),
        settings.apps.len(),
        settings.seeds.len(),
        settings.poses,
        settings.methods.len(),
        runs.len(),
        runs.iter().map(|r| r.metrics.ticks).sum::<usize>(),
        machine()
    )
}

/// The CPU model, core count and OS, for result headers (the CPU from `/proc/cpuinfo` on
/// Linux).
pub fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cpu}, {cores} cores, {}", std::env::consts::OS)
}

/// Mean and sample standard deviation of the finite values (NaN, NaN if there are none).
pub fn mean_std(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (v.len() - 1) as f64
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// A number with about three significant digits, fixed or scientific as fits.
pub fn fmt3(x: f64) -> String {
    if !x.is_finite() {
        return "–".into();
    }
    let a = x.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&a) {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.2e}")
    }
}

/// One metric of the tables: its column title and how to read it from a run.
pub struct Column {
    /// Column title.
    pub title: &'static str,
    /// File-name key.
    pub key: &'static str,
    /// The per-run value.
    pub value: fn(&Run) -> f64,
    /// Whether lower is better (for the bold marking).
    pub lower_is_better: bool,
    /// Whether the tables show the total over runs (a count) instead of mean ± std.
    pub total: bool,
}

/// The paper's seven metrics and joint movement, in Table II's order.
pub const COLUMNS: [Column; 8] = [
    Column {
        title: "Mean pos. error (m)",
        key: "position_error",
        value: |r| r.metrics.position_error,
        lower_is_better: true,
        total: false,
    },
    Column {
        title: "Mean rot. error (rad)",
        key: "rotation_error",
        value: |r| r.metrics.rotation_error,
        lower_is_better: true,
        total: false,
    },
    Column {
        title: "Mean joint vel. (rad/s)",
        key: "velocity",
        value: |r| r.metrics.velocity,
        lower_is_better: true,
        total: false,
    },
    Column {
        title: "Mean joint acc. (rad/s²)",
        key: "acceleration",
        value: |r| r.metrics.acceleration,
        lower_is_better: true,
        total: false,
    },
    Column {
        title: "Mean joint jerk (rad/s³)",
        key: "jerk",
        value: |r| r.metrics.jerk,
        lower_is_better: true,
        total: false,
    },
    Column {
        title: "Mean manipulability",
        key: "manipulability",
        value: |r| r.metrics.manipulability,
        lower_is_better: false,
        total: false,
    },
    Column {
        title: "# exceed tolerances",
        key: "exceeded",
        value: |r| r.metrics.exceeded as f64,
        lower_is_better: true,
        total: true,
    },
    Column {
        title: "Mean joint movement (rad)",
        key: "movement",
        value: |r| r.metrics.movement,
        lower_is_better: true,
        total: false,
    },
];

/// Per robot and method, the largest joint speed and acceleration over the robot's bounds
/// (`v̄`: URDF × `velocity_scale`; `ā`: `acceleration_limits`) in any run, and the ticks the
/// motion generator held a joint at a bound.
pub fn bounds_table(runs: &[&Run]) -> String {
    let mut s = String::from(
        "\n## Motion bounds\n\n| Robot | Method | max \\|v\\|/v̄ | max \\|a\\|/ā | ticks at a bound |\n\
         |---|---|---|---|---|\n",
    );
    for (robot, methods) in by_robot_method(runs.iter().copied()) {
        for (m, rs) in &methods {
            let worst = |f: fn(&Run) -> f64| rs.iter().map(|r| f(r)).fold(0.0, f64::max);
            let limited: usize = rs.iter().map(|r| r.metrics.limited_ticks).sum();
            let _ = writeln!(
                s,
                "| {robot} | {} | {:.3} | {:.3} | {limited} |",
                m.name(),
                worst(|r| r.metrics.max_velocity_ratio),
                worst(|r| r.metrics.max_acceleration_ratio),
            );
        }
    }
    s.push_str(
        "\nBy finite differences of the joint trajectories at 30 Hz. The Eq. 13 baseline has no \
         bounds; it is measured against the same ones.\n",
    );
    s
}

/// Runs grouped by robot (in first-seen order), then method.
fn by_robot_method<'a>(
    runs: impl Iterator<Item = &'a Run>,
) -> Vec<(String, BTreeMap<Method, Vec<&'a Run>>)> {
    let mut out: Vec<(String, BTreeMap<Method, Vec<&'a Run>>)> = Vec::new();
    for r in runs {
        let i = match out.iter().position(|(name, _)| *name == r.robot) {
            Some(i) => i,
            None => {
                out.push((r.robot.clone(), BTreeMap::new()));
                out.len() - 1
            }
        };
        out[i].1.entry(r.method).or_default().push(r);
    }
    out
}

/// Solve-time p50 and p99 over every tick of `runs` (µs).
fn solve_percentiles(runs: &[&Run]) -> (f64, f64) {
    let mut t: Vec<f64> = runs
        .iter()
        .flat_map(|r| r.solve_us.iter().copied())
        .collect();
    t.sort_by(f64::total_cmp);
    (quantile(&t, 0.5), quantile(&t, 0.99))
}

/// A Table II-style Markdown table of `runs`: per robot and method, each metric's mean ± std
/// over the runs (the exceedance column is the total count), best value in bold.
pub fn table(runs: &[&Run]) -> String {
    let mut s = String::from("| Robot | Method |");
    for c in &COLUMNS {
        let _ = write!(s, " {} |", c.title);
    }
    s.push_str(" Solve p50 / p99 (µs) |\n|---|---|");
    for _ in &COLUMNS {
        s.push_str("---|");
    }
    s.push_str("---|\n");
    for (robot, methods) in by_robot_method(runs.iter().copied()) {
        let stats: Vec<(Method, Vec<(f64, f64)>)> = methods
            .iter()
            .map(|(m, rs)| {
                let cols = COLUMNS
                    .iter()
                    .map(|c| {
                        let values = rs.iter().map(|r| (c.value)(r));
                        if c.total {
                            (values.sum(), f64::NAN)
                        } else {
                            mean_std(values)
                        }
                    })
                    .collect();
                (*m, cols)
            })
            .collect();
        for (m, cols) in &stats {
            let _ = write!(s, "| {robot} | {} |", m.name());
            for (k, (mean, std)) in cols.iter().enumerate() {
                let best = stats
                    .iter()
                    .map(|(_, c)| c[k].0)
                    .filter(|v| v.is_finite())
                    .fold(None, |acc: Option<f64>, v| {
                        Some(match acc {
                            None => v,
                            Some(a) if COLUMNS[k].lower_is_better => a.min(v),
                            Some(a) => a.max(v),
                        })
                    });
                let cell = if std.is_nan() {
                    fmt3(*mean)
                } else {
                    format!("{} ± {}", fmt3(*mean), fmt3(*std))
                };
                if stats.len() > 1 && mean.is_finite() && best == Some(*mean) {
                    let _ = write!(s, " **{cell}** |");
                } else {
                    let _ = write!(s, " {cell} |");
                }
            }
            let (p50, p99) = solve_percentiles(&methods[m]);
            let _ = writeln!(s, " {} / {} |", fmt3(p50), fmt3(p99));
        }
    }
    s
}

/// The ratio of RangedIK's to RelaxedIK mode's mean of `value` per robot.
pub fn ratios(runs: &[Run], value: fn(&Run) -> f64) -> Vec<(String, f64)> {
    by_robot_method(runs.iter())
        .into_iter()
        .filter_map(|(robot, m)| {
            let a = mean_std(m.get(&Method::RangedIk)?.iter().map(|r| value(r))).0;
            let b = mean_std(m.get(&Method::RelaxedIk)?.iter().map(|r| value(r))).0;
            Some((robot, a / b))
        })
        .collect()
}

/// The whole Markdown report: a header saying how it was made, the overall table, the
/// RangedIK / RelaxedIK ratios, and one table per application.
pub fn markdown(runs: &[Run], header: &str) -> String {
    let mut s = String::from(header);
    s.push_str("\n## All applications (Table II layout)\n\n");
    let all: Vec<&Run> = runs.iter().collect();
    s.push_str(&table(&all));
    s.push_str(
        "\nMeans ± standard deviations over runs (each run: one application, one seed); \
         \"# exceed\" is the total count of ticks with a DoF outside its tolerance. \
         Position and rotation errors are measured only in the DoFs without tolerance \
         (writing has no such rotation DoF). Solve times are percentiles over all ticks.\n",
    );
    s.push_str(&bounds_table(&all));
    s.push_str("\n## RangedIK / RelaxedIK-mode ratios (paper: jerk ≤ 0.67, movement ≤ 0.83)\n\n");
    s.push_str(
        "| Robot | jerk | joint movement | acceleration | velocity |\n|---|---|---|---|---|\n",
    );
    let jerk = ratios(runs, |r| r.metrics.jerk);
    let movement = ratios(runs, |r| r.metrics.movement);
    let acc = ratios(runs, |r| r.metrics.acceleration);
    let vel = ratios(runs, |r| r.metrics.velocity);
    for (i, (robot, j)) in jerk.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {robot} | {:.3} | {:.3} | {:.3} | {:.3} |",
            j, movement[i].1, acc[i].1, vel[i].1
        );
    }
    for app in App::ALL {
        let rs: Vec<&Run> = runs.iter().filter(|r| r.app == app).collect();
        if rs.is_empty() {
            continue;
        }
        let _ = write!(s, "\n## {}\n\n", app.name());
        s.push_str(&table(&rs));
    }
    s
}

/// A CSV with one line per run.
pub fn csv(runs: &[Run]) -> String {
    let mut s = String::from(
        "robot,app,seed,method,facing,ticks,position_error,rotation_error,velocity,\
         acceleration,jerk,manipulability,exceeded,movement,limit_violations,non_finite,\
         failures,position_error_max,solve_us_p50,solve_us_p99,max_velocity_ratio,\
         max_acceleration_ratio,limited_ticks\n",
    );
    for r in runs {
        let m = &r.metrics;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{},{:e},{},{},{},{:e},{:.3},{:.3},{:.6},\
             {:.6},{}",
            r.robot,
            r.app.name(),
            r.seed,
            r.method.key(),
            r.facing.map_or(String::new(), |f| format!("{f:.6}")),
            m.ticks,
            m.position_error,
            m.rotation_error,
            m.velocity,
            m.acceleration,
            m.jerk,
            m.manipulability,
            m.exceeded,
            m.movement,
            m.limit_violations,
            m.non_finite,
            r.failures,
            m.position_error_max,
            m.solve_us_p50,
            m.solve_us_p99,
            m.max_velocity_ratio,
            m.max_acceleration_ratio,
            m.limited_ticks
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_and_number_format() {
        let (m, s) = mean_std([1.0, 2.0, 3.0, f64::NAN]);
        assert_eq!(m, 2.0);
        assert!((s - 1.0).abs() < 1e-15);
        assert!(mean_std([f64::NAN]).0.is_nan());
        assert_eq!(fmt3(0.0021), "0.00210");
        assert_eq!(fmt3(16.747), "16.7");
        assert_eq!(fmt3(115.536), "116");
        assert_eq!(fmt3(1.8e-6), "1.80e-6");
        assert_eq!(fmt3(f64::NAN), "–");
    }
}
