//! `rangedik eval`: the paper's evaluation.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use rangedik_core::settings::SolverMethod;
use rangedik_eval::apps::App;
use rangedik_eval::obstacles;
use rangedik_eval::scene::Scene;
use rangedik_eval::{EvalSettings, Method, Progress};

/// The arguments of `rangedik eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// Output folder (created if missing).
    #[arg(long)]
    out: PathBuf,
    /// Scene files (robot + board + filling cubes); default: the embedded UR5 and Sawyer.
    #[arg(long)]
    scene: Vec<PathBuf>,
    /// Number of seeds (0, 1, ...); default 10.
    #[arg(long)]
    seeds: Option<u64>,
    /// Goal poses per application run; default 2000.
    #[arg(long)]
    poses: Option<usize>,
    /// CI mode: 1 seed, 300 poses per application.
    #[arg(long)]
    quick: bool,
    /// Only these applications (comma-separated).
    #[arg(long, value_enum, value_delimiter = ',')]
    apps: Vec<App>,
    /// The solver of the RangedIK and RelaxedIK-mode runs (default: newton).
    #[arg(long, value_enum)]
    solver: Option<SolverMethod>,
    /// Only these methods (comma-separated; default all three).
    #[arg(long, value_enum, value_delimiter = ',')]
    methods: Vec<Method>,
}

/// Runs the evaluation and writes its tables and plots.
pub fn run(args: EvalArgs) -> Result<()> {
    let settings = args.settings()?;
    let scenes = args.scenes()?;
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let runs = rangedik_eval::run_all(&scenes, &settings, print_progress)?;
    let command: Vec<String> = std::env::args().collect();
    let header = rangedik_eval::report::header(&command.join(" "), &scenes, &settings, &runs);
    write(
        out,
        "results.md",
        rangedik_eval::report::markdown(&runs, &header),
    )?;
    write(out, "runs.csv", rangedik_eval::report::csv(&runs))?;
    let mut plots = rangedik_eval::plots::write_all(&runs, out)?;
    // Writing among obstacles, whenever writing is evaluated.
    if settings.apps.contains(&App::Writing) {
        plots.extend(obstacle_study(&scenes, &settings, out)?);
    }
    eprintln!(
        "wrote {}: results.md, runs.csv, {}",
        out.display(),
        plots.join(", ")
    );
    Ok(())
}

impl EvalArgs {
    /// The evaluation's settings: quick or full, with the seeds, poses, applications and
    /// methods given.
    fn settings(&self) -> Result<EvalSettings> {
        let mut settings = if self.quick {
            EvalSettings::quick()
        } else {
            EvalSettings::full()
        };
        if let Some(n) = self.seeds {
            if n == 0 {
                bail!("--seeds must be at least 1");
            }
            settings.seeds = (0..n).collect();
        }
        if let Some(p) = self.poses {
            if p < 4 {
                bail!("--poses must be at least 4");
            }
            settings.poses = p;
        }
        if !self.apps.is_empty() {
            settings.apps = self.apps.clone();
        }
        if !self.methods.is_empty() {
            settings.methods = self.methods.clone();
        }
        Ok(settings)
    }

    /// The scenes given (or the embedded ones), with the solver given, if one is.
    fn scenes(&self) -> Result<Vec<Scene>> {
        let mut scenes = if self.scene.is_empty() {
            Scene::builtin()
        } else {
            self.scene
                .iter()
                .map(|p| Scene::load(p))
                .collect::<Result<Vec<_>, _>>()?
        };
        if let Some(method) = self.solver {
            for s in &mut scenes {
                s.robot.solver.method = method;
            }
        }
        Ok(scenes)
    }
}

/// One line on stderr per finished run: its figures and the time left.
fn print_progress(p: Progress<'_>) {
    let m = &p.run.metrics;
    let eta = p.elapsed / p.done as f64 * (p.total - p.done) as f64;
    eprintln!(
        "[{:>4}/{}] {:<7} {:<9} seed {:<2} {:<27} pos {:.2e} m, jerk {:>9.3}, exceeded {:>4}, \
         solve p50 {:>7.1} µs  (ETA {:.0} s)",
        p.done,
        p.total,
        p.run.robot,
        p.run.app.name(),
        p.run.seed,
        p.run.method.name(),
        m.position_error,
        m.jerk,
        m.exceeded,
        m.solve_us_p50,
        eta
    );
}

/// Writing among obstacles: runs the study and writes its table, CSV and plots into `out`;
/// returns the files written (the plots first).
fn obstacle_study(scenes: &[Scene], settings: &EvalSettings, out: &Path) -> Result<Vec<String>> {
    let study = obstacles::run_study(scenes, &settings.seeds, settings.poses, &settings.methods)?;
    write(out, "obstacles.md", obstacles::markdown(&study))?;
    write(out, "obstacles.csv", obstacles::csv(&study))?;
    let mut files = obstacles::plot(&study, out)?;
    files.push("obstacles.md".into());
    files.push("obstacles.csv".into());
    Ok(files)
}

/// Writes `text` to file `name` in `out`.
fn write(out: &Path, name: &str, text: String) -> Result<()> {
    let path = out.join(name);
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
}
