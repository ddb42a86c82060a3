//! SVG plots of an evaluation (plotters): a bar chart per metric with standard deviations, a
//! joint-jerk trace per method, and the six loss functions' shapes (the paper's Fig. 3).

use std::path::Path;

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::apps::{App, RATE_HZ};
use super::report::{mean_std, Column, COLUMNS};
use super::{EvalError, Method, Run};
use rangedik_core::losses::{gaussian, groove, polynomial, swamp, swamp_groove, wall};
use rangedik_core::settings::LossParams;

const COLOURS: [RGBColor; 3] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
];

fn colour(m: Method) -> RGBColor {
    COLOURS[Method::ALL.iter().position(|&x| x == m).unwrap_or(0)]
}

/// An [`EvalError::Plot`] of `path` with the message of `e`.
pub(crate) fn plot_error(path: &Path, e: impl std::fmt::Display) -> EvalError {
    EvalError::Plot {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// The series legend, upper right.
pub(crate) fn legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    path: &Path,
) -> Result<(), EvalError>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| plot_error(path, e))
}

/// Whether a metric is drawn on a log axis (it spans decades across methods).
fn log_axis(c: &Column) -> bool {
    matches!(
        c.key,
        "position_error" | "rotation_error" | "velocity" | "acceleration" | "jerk"
    )
}

/// Bars of one metric: a group per robot and application, a bar per method (mean over seeds)
/// with its standard deviation.
pub fn metric_bars(runs: &[Run], column: &Column, path: &Path) -> Result<(), EvalError> {
    let groups = groups(runs);
    let methods: Vec<Method> = Method::ALL
        .into_iter()
        .filter(|m| runs.iter().any(|r| r.method == *m))
        .collect();
    let bars = bars(runs, &groups, &methods, column);
    let (bottom, top) = value_range(&bars);
    let root = SVGBackend::new(path, (1100, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let labels: Vec<String> = groups
        .iter()
        .map(|(r, a)| format!("{r} {}", a.name()))
        .collect();
    let x_range = -0.5..groups.len() as f64 - 0.5;
    let caption = format!("{} (mean ± std over seeds)", column.title);
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(caption, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(80);
    if log_axis(column) {
        let floor = bottom / 3.0;
        let mut chart = builder
            .build_cartesian_2d(x_range, (floor..top * 3.0).log_scale())
            .map_err(|e| plot_error(path, e))?;
        draw_mesh(&mut chart, &labels, column.title, path)?;
        draw_bars(&mut chart, &bars, &methods, floor, path)?;
    } else {
        let mut chart = builder
            .build_cartesian_2d(x_range, 0.0..(top * 1.15).max(1.0e-9))
            .map_err(|e| plot_error(path, e))?;
        draw_mesh(&mut chart, &labels, column.title, path)?;
        draw_bars(&mut chart, &bars, &methods, 0.0, path)?;
    }
    root.present().map_err(|e| plot_error(path, e))
}

/// One bar of a metric: a method's mean and standard deviation over seeds in one group.
struct Bar {
    /// The group's index.
    group: usize,
    method: Method,
    mean: f64,
    std: f64,
}

/// The (robot, application) groups of `runs`, in the order they first appear.
fn groups(runs: &[Run]) -> Vec<(String, App)> {
    let mut groups: Vec<(String, App)> = Vec::new();
    for r in runs {
        if !groups.iter().any(|(n, a)| *n == r.robot && *a == r.app) {
            groups.push((r.robot.clone(), r.app));
        }
    }
    groups
}

/// The bars of `column`, per group and method, where the mean is finite.
fn bars(runs: &[Run], groups: &[(String, App)], methods: &[Method], column: &Column) -> Vec<Bar> {
    let mut bars = Vec::new();
    for (g, (robot, app)) in groups.iter().enumerate() {
        for &m in methods {
            let (mean, std) = mean_std(
                runs.iter()
                    .filter(|r| r.robot == *robot && r.app == *app && r.method == m)
                    .map(|r| (column.value)(r)),
            );
            if mean.is_finite() {
                bars.push(Bar {
                    group: g,
                    method: m,
                    mean,
                    std,
                });
            }
        }
    }
    bars
}

/// The smallest positive mean and the highest mean plus deviation of `bars` (the axis' extent).
fn value_range(bars: &[Bar]) -> (f64, f64) {
    let top = bars
        .iter()
        .map(|b| b.mean + b.std)
        .fold(0.0_f64, f64::max)
        .max(1e-12);
    let bottom = bars
        .iter()
        .map(|b| b.mean)
        .filter(|v| *v > 0.0)
        .fold(top, f64::min);
    (bottom, top)
}

/// The mesh of a bar chart: the groups' `labels` under the x axis, `title` along the y axis.
fn draw_mesh<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    labels: &[String],
    title: &str,
    path: &Path,
) -> Result<(), EvalError>
where
    DB: DrawingBackend + 'a,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let label_fmt = |x: &f64| {
        let g = x.round();
        if (x - g).abs() < 1e-6 && g >= 0.0 && (g as usize) < labels.len() {
            labels[g as usize].clone()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(labels.len())
        .x_label_formatter(&label_fmt)
        .y_desc(title)
        .draw()
        .map_err(|e| plot_error(path, e))
}

/// The bars from `floor` up, a series per method with its error bars, and the legend.
fn draw_bars<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    bars: &[Bar],
    methods: &[Method],
    floor: f64,
    path: &Path,
) -> Result<(), EvalError>
where
    DB: DrawingBackend + 'a,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let width = 0.8 / methods.len().max(1) as f64;
    let x_of = |g: usize, k: usize| g as f64 - 0.4 + width * k as f64;
    for &m in methods {
        let k = methods.iter().position(|&x| x == m).unwrap_or(0);
        let style = colour(m).filled();
        chart
            .draw_series(bars.iter().filter(|b| b.method == m).map(|b| {
                Rectangle::new(
                    [
                        (x_of(b.group, k), floor),
                        (x_of(b.group, k) + width, b.mean),
                    ],
                    style,
                )
            }))
            .map_err(|e| plot_error(path, e))?
            .label(m.name())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], style));
        chart
            .draw_series(
                bars.iter()
                    .filter(|b| b.method == m && b.std > 0.0)
                    .map(|b| {
                        let x = x_of(b.group, k) + 0.5 * width;
                        ErrorBar::new_vertical(
                            x,
                            (b.mean - b.std).max(floor),
                            b.mean,
                            b.mean + b.std,
                            BLACK.stroke_width(1),
                            6,
                        )
                    }),
            )
            .map_err(|e| plot_error(path, e))?;
    }
    legend(chart, path)
}

/// The joint-jerk norm over time of one run per method (those with a trace).
pub fn jerk_traces(runs: &[&Run], path: &Path) -> Result<(), EvalError> {
    let root = SVGBackend::new(path, (1100, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let Some(first) = runs.first() else {
        return root.present().map_err(|e| plot_error(path, e));
    };
    let floor = 1e-3;
    let top = runs
        .iter()
        .flat_map(|r| r.jerk_trace.iter().copied())
        .fold(1.0_f64, f64::max);
    let duration = first.jerk_trace.len() as f64 / RATE_HZ;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Joint jerk ‖j‖, {} {} seed {}",
                first.robot,
                first.app.name(),
                first.seed
            ),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..duration, (floor..top * 2.0).log_scale())
        .map_err(|e| plot_error(path, e))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("joint jerk norm (rad/s³)")
        .draw()
        .map_err(|e| plot_error(path, e))?;
    for r in runs {
        let c = colour(r.method);
        chart
            .draw_series(LineSeries::new(
                r.jerk_trace
                    .iter()
                    .enumerate()
                    .map(|(k, j)| (k as f64 / RATE_HZ, j.max(floor))),
                c.stroke_width(1),
            ))
            .map_err(|e| plot_error(path, e))?
            .label(r.method.name())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    legend(&mut chart, path)?;
    root.present().map_err(|e| plot_error(path, e))
}

/// The six loss functions of §IV-A/B, as the solver evaluates them (the paper's Fig. 3).
pub fn loss_shapes(path: &Path) -> Result<(), EvalError> {
    let p = LossParams {
        c: 0.2,
        a1: 1.0,
        a2: 1.0,
        ..LossParams::GROOVE
    };
    type Shape = (&'static str, Box<dyn Fn(f64) -> f64>);
    let shapes: [Shape; 6] = [
        (
            "Gaussian (Eq. 6), g = 0",
            Box::new(move |x| gaussian(x, 0.0, p.c).0),
        ),
        (
            "Wall (Eq. 7), [l, u] = [−1, 1]",
            Box::new(move |x| wall(x, -1.0, 1.0, &p).0),
        ),
        (
            "Polynomial (Eq. 8), g = 0",
            Box::new(move |x| polynomial(x, 0.0, p.a2, p.m).0),
        ),
        (
            "Groove (Eq. 9), g = 0",
            Box::new(move |x| groove(x, 0.0, &p).0),
        ),
        (
            "Swamp (Eq. 10), [−1, 1]",
            Box::new(move |x| swamp(x, -1.0, 1.0, &p).0),
        ),
        (
            "Swamp Groove (Eq. 11), [−1, 1], g = 0.5",
            Box::new(move |x| swamp_groove(x, -1.0, 1.0, 0.5, &p).0),
        ),
    ];
    let root = SVGBackend::new(path, (1200, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let panels = root.split_evenly((2, 3));
    for (panel, (title, f)) in panels.iter().zip(&shapes) {
        let xs: Vec<f64> = (0..=600).map(|k| -1.5 + 3.0 * k as f64 / 600.0).collect();
        let ys: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
        let lo = ys.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = ys.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let pad = 0.08 * (hi - lo).max(1e-9);
        let mut chart = ChartBuilder::on(panel)
            .caption(*title, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(28)
            .y_label_area_size(44)
            .build_cartesian_2d(-1.5..1.5, (lo - pad)..(hi + pad))
            .map_err(|e| plot_error(path, e))?;
        chart
            .configure_mesh()
            .x_desc("χ")
            .draw()
            .map_err(|e| plot_error(path, e))?;
        chart
            .draw_series(LineSeries::new(
                xs.iter().copied().zip(ys.iter().copied()),
                COLOURS[0].stroke_width(2),
            ))
            .map_err(|e| plot_error(path, e))?;
    }
    root.present().map_err(|e| plot_error(path, e))
}

/// All plots of `runs` into `dir`; returns the files written.
pub fn write_all(runs: &[Run], dir: &Path) -> Result<Vec<String>, EvalError> {
    let mut files = Vec::new();
    for c in &COLUMNS {
        let name = format!("bars_{}.svg", c.key);
        metric_bars(runs, c, &dir.join(&name))?;
        files.push(name);
    }
    // One jerk trace per method: the first robot's spraying run of the first seed, where Eq. 13's
    // discontinuity shows (or else the first run that has a trace).
    let traced = |r: &&Run| !r.jerk_trace.is_empty();
    let pick = runs
        .iter()
        .filter(traced)
        .find(|r| r.app == App::Spraying)
        .or_else(|| runs.iter().find(traced));
    if let Some(pick) = pick {
        let traced: Vec<&Run> = runs
            .iter()
            .filter(|r| {
                r.robot == pick.robot
                    && r.app == pick.app
                    && r.seed == pick.seed
                    && !r.jerk_trace.is_empty()
            })
            .collect();
        jerk_traces(&traced, &dir.join("jerk_trace.svg"))?;
        files.push("jerk_trace.svg".into());
    }
    loss_shapes(&dir.join("loss_functions.svg"))?;
    files.push("loss_functions.svg".into());
    Ok(files)
}
