//! `rangedik fk`: forward kinematics, Jacobian and manipulability of one chain, as JSON.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use rangedik_core::kinematics::{Jacobian, KinematicState};
use rangedik_core::model::RobotModel;
use rangedik_core::robot::Robot;
use rangedik_core::tasks::manipulability::chain_manipulability;

/// The arguments of `rangedik fk`.
#[derive(clap::Args)]
pub struct FkArgs {
    /// A URDF file (with --base and --ee).
    #[arg(long, conflicts_with = "robot")]
    pub urdf: Option<PathBuf>,
    /// Base link (with --urdf).
    #[arg(long, requires = "urdf")]
    pub base: Option<String>,
    /// End-effector link: with --urdf, the chain's tip; with --robot, which of its chains.
    #[arg(long)]
    pub ee: Option<String>,
    /// A robot config TOML instead of --urdf/--base.
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Joint values as a JSON array, one per joint variable of the model.
    #[arg(long)]
    pub q: String,
}

/// A joint vector given as a JSON array.
pub fn parse_q(text: &str) -> Result<Vec<f64>> {
    let q: Vec<f64> = serde_json::from_str(text)
        .with_context(|| format!("--q must be a JSON array of numbers, got `{text}`"))?;
    Ok(q)
}

/// Prints the chain's pose, Jacobian and manipulability at `q`.
pub fn run(args: FkArgs) -> Result<()> {
    let FkArgs {
        urdf,
        base,
        ee,
        robot,
        q,
    } = args;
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
    let q = parse_q(&q)?;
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
