//! The `rangedik` command: `serve` (the daemon), `fk`, `track`, `eval`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use rangedik_client::protocol::WaitStrategy;
use rangedik_core::kinematics::{Jacobian, KinematicState};
use rangedik_core::model::RobotModel;
use rangedik_core::robot::Robot;
use rangedik_core::settings::SolverMethod;
use rangedik_core::tasks::manipulability::chain_manipulability;
use rangedik_eval::apps::App;
use rangedik_eval::scene::Scene;
use rangedik_eval::{track, EvalSettings, Method};

#[derive(Parser)]
#[command(
    name = "rangedik",
    version,
    about = "RangedIK real-time motion generation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the daemon: RangedIK sessions over iceoryx2 (without --config: the embedded UR5).
    Serve {
        /// Daemon config TOML (service prefix, robots, budget, wait strategy, CPUs, log level).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Override the config's service prefix.
        #[arg(long)]
        prefix: Option<String>,
        /// Override the config's wait strategy.
        #[arg(long, value_enum)]
        wait: Option<WaitStrategy>,
        /// Answer without solving (to measure the IPC path; never for a real robot).
        #[arg(long)]
        echo: bool,
    },
    /// Forward kinematics, Jacobian and manipulability of one chain, as JSON.
    Fk {
        /// A URDF file (with --base and --ee).
        #[arg(long, conflicts_with = "robot")]
        urdf: Option<PathBuf>,
        /// Base link (with --urdf).
        #[arg(long, requires = "urdf")]
        base: Option<String>,
        /// End-effector link: with --urdf, the chain's tip; with --robot, which of its chains.
        #[arg(long)]
        ee: Option<String>,
        /// A robot config TOML instead of --urdf/--base.
        #[arg(long)]
        robot: Option<PathBuf>,
        /// Joint values as a JSON array, one per joint variable of the model.
        #[arg(long)]
        q: String,
    },
    /// Run the motion generator over a goal CSV, offline.
    Track {
        /// Robot config TOML.
        #[arg(long)]
        robot: PathBuf,
        /// Goal CSV: t, then 13 columns per chain (x,y,z,qx,qy,qz,qw,tol_x..tol_rz).
        #[arg(long)]
        goals: PathBuf,
        /// Output CSV: t,q0..,solve_us,iterations,status.
        #[arg(long)]
        out: PathBuf,
        /// Start configuration as a JSON array (default: the robot's q0).
        #[arg(long)]
        q0: Option<String>,
        /// Print the summary as JSON on stdout.
        #[arg(long)]
        json: bool,
        /// A world file (TOML obstacles) to keep clear of.
        #[arg(long)]
        world: Option<PathBuf>,
    },
    /// Reproduce the paper's evaluation: four applications × robots × three methods, with
    /// Markdown tables, a CSV of every run and SVG plots in --out.
    Eval(EvalArgs),
    /// Set up a robot from its URDF.
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
}

/// `rangedik robot …`.
#[derive(Subcommand)]
enum RobotCommand {
    /// Write a robot config from a URDF: capsules fitted to the collision geometry, the
    /// self-collision pairs to skip found by sampling, a start configuration.
    Init(InitArgs),
    /// Load a robot config as the daemon would and report on it: chains, joints, capsules and
    /// how well they hold the URDF's collision geometry, checked pairs, the clearance at q0.
    /// Exits non-zero, with the reasons, when something is wrong.
    Check {
        /// The robot config.
        config: PathBuf,
        /// Where `package://NAME/...` mesh paths are: NAME=DIR.
        #[arg(long = "package", value_parser = parse_package)]
        packages: Vec<(String, PathBuf)>,
        /// Use a link's visual geometry where its collision geometry is missing or unreadable
        /// (as the config's `robot init --visual-fallback` did).
        #[arg(long)]
        visual_fallback: bool,
        /// Also draw the capsules over the links' geometry at q0 (front, side, top) into this
        /// SVG file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
}

/// The arguments of `rangedik robot init`.
#[derive(clap::Args)]
struct InitArgs {
    /// The URDF file.
    urdf: PathBuf,
    /// The robot config to write.
    #[arg(long)]
    out: PathBuf,
    /// The base link (default: the URDF's root).
    #[arg(long)]
    base: Option<String>,
    /// A tip link; several make several chains (default: the leaf with the most movable
    /// joints).
    #[arg(long = "tip")]
    tips: Vec<String>,
    /// Where `package://NAME/...` mesh paths are: NAME=DIR (then ROS_PACKAGE_PATH, then a folder
    /// named NAME above the URDF).
    #[arg(long = "package", value_parser = parse_package)]
    packages: Vec<(String, PathBuf)>,
    /// Random configurations for the self-collision pairs.
    #[arg(long, default_value_t = 10_000)]
    samples: usize,
    /// The self-collision min_distance (m).
    #[arg(long, default_value_t = 0.02)]
    min_distance: f64,
    /// A MoveIt SRDF: the link pairs its `<disable_collisions>` name are skipped too (a
    /// capsule pair where every pair of their links is disabled).
    #[arg(long)]
    srdf: Option<PathBuf>,
    /// Where a link's collision mesh cannot be found or read, or it has only visual geometry,
    /// fit its visual geometry (the config marks it REVIEW) instead of stopping.
    #[arg(long)]
    visual_fallback: bool,
}

fn parse_package(text: &str) -> Result<(String, PathBuf), String> {
    let (name, dir) = text
        .split_once('=')
        .ok_or_else(|| format!("--package takes NAME=DIR, got `{text}`"))?;
    Ok((name.to_owned(), PathBuf::from(dir)))
}

fn robot_init(args: InitArgs) -> Result<()> {
    if !(args.min_distance.is_finite() && args.min_distance >= 0.0) {
        bail!("--min-distance must be finite and ≥ 0");
    }
    let options = rangedik_setup::init::InitOptions {
        urdf: args.urdf,
        out: args.out.clone(),
        base: args.base,
        tips: args.tips,
        packages: rangedik_setup::geometry::Packages::with_environment(args.packages),
        samples: args.samples,
        min_distance: args.min_distance,
        srdf: args.srdf,
        visual_fallback: args.visual_fallback,
    };
    let report = rangedik_setup::init::init(&options)?;
    // The config is checked as the daemon will load it before anything is written.
    let check = args.out.with_extension("toml.check");
    std::fs::write(&check, &report.toml)
        .with_context(|| format!("cannot write {}", check.display()))?;
    let loaded = rangedik_core::robot::Robot::load(&check);
    let _ = std::fs::remove_file(&check);
    loaded.with_context(|| "the written config does not load (a bug in robot init)")?;
    std::fs::write(&args.out, &report.toml)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    eprintln!(
        "wrote {}: {} capsules, {} checked pairs, {} skipped beyond {} adjacent, q0 clearance {:.1} mm, {:.2} s",
        args.out.display(),
        report.capsules.len(),
        report.checked.len(),
        report.skipped.len(),
        report.adjacent,
        report.q0_clearance * 1e3,
        report.seconds
    );
    if report.srdf_unused > 0 {
        eprintln!(
            "note: {} of the SRDF's disabled pairs name a link without a capsule here, or two links of one capsule",
            report.srdf_unused
        );
    }
    Ok(())
}

/// The arguments of `rangedik eval`.
#[derive(clap::Args)]
struct EvalArgs {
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

fn parse_q(text: &str) -> Result<Vec<f64>> {
    let q: Vec<f64> = serde_json::from_str(text)
        .with_context(|| format!("--q must be a JSON array of numbers, got `{text}`"))?;
    Ok(q)
}

fn fk(
    urdf: Option<PathBuf>,
    base: Option<String>,
    ee: Option<String>,
    robot: Option<PathBuf>,
    q: &str,
) -> Result<()> {
    let (model, chain) = match (urdf, robot) {
        (Some(urdf), None) => {
            let (Some(base), Some(ee)) = (base, ee) else {
                bail!("--urdf needs --base and --ee");
            };
            let text = std::fs::read_to_string(&urdf)
                .with_context(|| format!("cannot read {}", urdf.display()))?;
            let model = RobotModel::from_urdf_str(&text, &base, &[&ee])
                .with_context(|| format!("{}", urdf.display()))?;
            (model, 0)
        }
        (None, Some(path)) => {
            let robot = Robot::load(&path)?;
            let model = (*robot.model).clone();
            let chain = match ee {
                None => 0,
                Some(name) => model
                    .chains
                    .iter()
                    .position(|c| model.links[c.ee_link].name == name)
                    .with_context(|| {
                        format!("`{name}` is not an end effector of {}", path.display())
                    })?,
            };
            (model, chain)
        }
        _ => bail!("give either --urdf FILE --base LINK --ee LINK, or --robot ROBOT.toml"),
    };
    let q = parse_q(q)?;
    if q.len() != model.dof() {
        bail!(
            "--q has {} values; the model has {} joint variables ({})",
            q.len(),
            model.dof(),
            model
                .vars
                .iter()
                .map(|v| v.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(bad) = q.iter().position(|v| !v.is_finite()) {
        bail!("--q[{bad}] is not finite");
    }
    let mut kin = KinematicState::new(&model);
    kin.update(&model, &q);
    let chain = &model.chains[chain];
    let pose = kin.pose(chain.ee_link);
    let mut jacobian = Jacobian::zeros();
    kin.jacobian(&model, chain.ee_link, &mut jacobian);
    let quat = pose.rotation.as_ref();
    let out = serde_json::json!({
        "position": [pose.translation.x, pose.translation.y, pose.translation.z],
        "quaternion": [quat.i, quat.j, quat.k, quat.w],
        "jacobian": (0..6)
            .map(|r| chain.vars.iter().map(|&v| jacobian[(r, v)]).collect::<Vec<_>>())
            .collect::<Vec<_>>(),
        "manipulability": chain_manipulability(&jacobian, chain),
        "joint_names": chain.vars.iter().map(|&v| model.vars[v].name.clone()).collect::<Vec<_>>(),
    });
    println!("{out}");
    Ok(())
}

fn run_track(
    robot: PathBuf,
    goals: PathBuf,
    out: PathBuf,
    q0: Option<String>,
    json: bool,
    world: Option<PathBuf>,
) -> Result<()> {
    let robot = Robot::load(&robot)?;
    let world = world
        .map(|w| rangedik_core::world::World::load(&w))
        .transpose()?;
    let text = std::fs::read_to_string(&goals)
        .with_context(|| format!("cannot read {}", goals.display()))?;
    let rows = track::parse_goals(&text, robot.model.chains.len())
        .with_context(|| goals.display().to_string())?;
    let mut generator = robot.motion_generator();
    if let Some(world) = &world {
        robot.check_world(world)?;
        generator.set_world(world);
    }
    if let Some(q0) = q0 {
        generator
            .reset(&parse_q(&q0)?)
            .map_err(|e| anyhow::anyhow!("--q0: {e}"))?;
    }
    let q_start = generator.q().to_vec();
    let tracked = track::track(&mut generator, &rows);
    let motion = track::MotionLimits {
        q_start,
        ..track::MotionLimits::of(&generator)
    };
    std::fs::write(&out, track::to_csv(&tracked, robot.model.dof()))
        .with_context(|| format!("cannot write {}", out.display()))?;
    for r in tracked.iter().filter(|r| r.rejection.is_some()) {
        eprintln!("t = {}: rejected: {}", r.t, r.rejection.unwrap());
    }
    let summary = track::summarize(&tracked, &rows, &motion);
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        eprintln!("{summary}");
    }
    Ok(())
}

fn run_eval(args: EvalArgs) -> Result<()> {
    let EvalArgs {
        out,
        scene: scenes,
        seeds,
        poses,
        quick,
        apps,
        solver: method,
        methods,
    } = args;
    let mut settings = if quick {
        EvalSettings::quick()
    } else {
        EvalSettings::full()
    };
    if let Some(n) = seeds {
        if n == 0 {
            bail!("--seeds must be at least 1");
        }
        settings.seeds = (0..n).collect();
    }
    if let Some(p) = poses {
        if p < 4 {
            bail!("--poses must be at least 4");
        }
        settings.poses = p;
    }
    if !apps.is_empty() {
        settings.apps = apps;
    }
    if !methods.is_empty() {
        settings.methods = methods;
    }
    let mut scenes = if scenes.is_empty() {
        Scene::builtin()
    } else {
        scenes
            .iter()
            .map(|p| Scene::load(p))
            .collect::<Result<Vec<_>, _>>()?
    };
    if let Some(method) = method {
        for s in &mut scenes {
            s.robot.solver.method = method;
        }
    }
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let runs = rangedik_eval::run_all(&scenes, &settings, |p| {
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
    })?;
    let command: Vec<String> = std::env::args().collect();
    let header = rangedik_eval::report::header(&command.join(" "), &scenes, &settings, &runs);
    let write = |name: &str, text: String| {
        let path = out.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
    };
    write(
        "results.md",
        rangedik_eval::report::markdown(&runs, &header),
    )?;
    write("runs.csv", rangedik_eval::report::csv(&runs))?;
    let mut plots = rangedik_eval::plots::write_all(&runs, &out)?;
    // Writing among obstacles, whenever writing is evaluated.
    if settings.apps.contains(&App::Writing) {
        use rangedik_eval::obstacles;
        let study =
            obstacles::run_study(&scenes, &settings.seeds, settings.poses, &settings.methods)?;
        write("obstacles.md", obstacles::markdown(&study))?;
        write("obstacles.csv", obstacles::csv(&study))?;
        plots.extend(obstacles::plot(&study, &out)?);
        plots.push("obstacles.md".into());
        plots.push("obstacles.csv".into());
    }
    eprintln!(
        "wrote {}: results.md, runs.csv, {}",
        out.display(),
        plots.join(", ")
    );
    Ok(())
}

fn serve(
    config: Option<PathBuf>,
    prefix: Option<String>,
    wait: Option<WaitStrategy>,
    echo: bool,
) -> Result<()> {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;

    let mut config = match config {
        Some(path) => rangedik_daemon::config::ServerConfig::load(&path)?,
        None => rangedik_daemon::config::ServerConfig::embedded_default(),
    };
    if let Some(prefix) = prefix {
        if let Err(why) = rangedik_daemon::config::check_prefix(&prefix) {
            bail!("--prefix {prefix:?}: {why}");
        }
        config.service_prefix = prefix;
    }
    if let Some(wait) = wait {
        config.wait = wait;
    }
    config.echo |= echo;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
        tracing_subscriber::EnvFilter::new(format!("{},iceoryx2_bb_loggers=warn", config.log_level))
    });
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        // No colour codes in the journal or a log file.
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Warn);

    let shutdown = Arc::new(AtomicBool::new(false));
    let flag = shutdown.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("cannot install the SIGINT/SIGTERM handler")?;
    rangedik_daemon::Daemon::new(config, shutdown).run()?;
    Ok(())
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Serve {
            config,
            prefix,
            wait,
            echo,
        } => serve(config, prefix, wait, echo),
        Command::Fk {
            urdf,
            base,
            ee,
            robot,
            q,
        } => fk(urdf, base, ee, robot, &q),
        Command::Track {
            robot,
            goals,
            out,
            q0,
            json,
            world,
        } => run_track(robot, goals, out, q0, json, world),
        Command::Eval(args) => run_eval(args),
        Command::Robot {
            command: RobotCommand::Init(args),
        } => robot_init(args),
        Command::Robot {
            command:
                RobotCommand::Check {
                    config,
                    packages,
                    visual_fallback,
                    svg,
                },
        } => {
            let packages = rangedik_setup::geometry::Packages::with_environment(packages);
            let report = rangedik_setup::check::check(&config, &packages, visual_fallback)?;
            print!("{}", report.text);
            if let Some(path) = svg {
                std::fs::write(&path, &report.svg)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            if !report.problems.is_empty() {
                bail!("{}: {}", config.display(), report.problems.join("; "));
            }
            Ok(())
        }
    }
}
