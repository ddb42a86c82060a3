//! `rangedik robot init` and `rangedik robot check`.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::Subcommand;

/// `rangedik robot …`.
#[derive(Subcommand)]
pub enum RobotCommand {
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
pub struct InitArgs {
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

/// Runs `robot init` or `robot check`.
pub fn run(command: RobotCommand) -> Result<()> {
    match command {
        RobotCommand::Init(args) => init(args),
        RobotCommand::Check {
            config,
            packages,
            visual_fallback,
            svg,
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

fn init(args: InitArgs) -> Result<()> {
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
        report
            .groups
            .iter()
            .map(|g| g.cover.capsules.len())
            .sum::<usize>(),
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
