//! Look-at (the paper's camera-in-hand demonstration, §VI): the angle between a camera link's
//! view axis `v` and the direction `u` from the camera centre `c` to a target `t`,
//! `θ = atan2(|v × u|, v · u)`, with
//! `dθ = −(uᵀ dv + vᵀ du)/sin θ`, `dv = ω × v`, `du = −(I − u uᵀ) J_c dq / |t − c|`.
//!
//! `θ ≥ 0` has a kink at 0; composed with an even loss whose derivative vanishes at 0 (a range
//! `[−cone, cone]` preferring 0, or a Groove at 0) the objective is smooth there, and the
//! gradient is taken as 0 where `sin θ` vanishes.

use nalgebra::{Point3, Unit, Vector3};

use super::{weighted_jet, Terms};
use crate::kinematics::KinematicState;
use crate::losses::Goal;
use crate::model::{RobotModel, MAX_DOF};
use crate::settings::{TaskKind, TaskSettings};

/// A camera fixed in a link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The link the camera is fixed in.
    pub link: usize,
    /// Optical centre, link frame.
    pub centre: Point3<f64>,
    /// View axis, link frame.
    pub axis: Unit<Vector3<f64>>,
}

/// The look-at angle (rad) and, if `grad` is given, `∂θ/∂q` written into it (overwritten).
pub fn look_at_angle(
    kin: &KinematicState,
    model: &RobotModel,
    camera: &Camera,
    target: &Point3<f64>,
    grad: Option<&mut [f64]>,
) -> f64 {
    let pose = kin.pose(camera.link);
    let c = pose * camera.centre;
    let v = pose.rotation * camera.axis.into_inner();
    let to_target = target - c;
    let r = to_target.norm();
    if r < 1e-9 {
        if let Some(g) = grad {
            g.iter_mut().for_each(|x| *x = 0.0);
        }
        return 0.0;
    }
    let u = to_target / r;
    let sin = v.cross(&u).norm();
    let cos = v.dot(&u);
    let theta = sin.atan2(cos);
    if let Some(grad) = grad {
        grad.iter_mut().for_each(|x| *x = 0.0);
        if sin < 1e-12 {
            return theta;
        }
        let movers = model.links[camera.link].movers;
        for (j, g) in grad.iter_mut().enumerate().take(model.dof()) {
            if movers & (1 << j) == 0 {
                continue;
            }
            let z = kin.axes[j];
            let (dv, dc) = if kin.is_prismatic(j) {
                (Vector3::zeros(), z)
            } else {
                (z.cross(&v), z.cross(&(c - kin.axis_points[j])))
            };
            let du = -(dc - u * u.dot(&dc)) / r;
            *g = -(u.dot(&dv) + v.dot(&du)) / sin;
        }
    }
    theta
}

/// The look-at goal: within `[−cone, cone]` preferring 0 (Swamp Groove), or exactly 0 (Groove)
/// for a cone of 0.
pub fn goal(settings: &TaskSettings) -> Goal {
    let cone = settings.look_at_cone;
    if cone > 0.0 {
        Goal::RangePreferred(-cone, cone, 0.0)
    } else {
        Goal::Specific(0.0)
    }
}

/// Adds the look-at task at the configuration `kin` holds: `w f(θ)`, and as asked `w f'(θ) ∇θ`
/// and `w f''⁺(θ) ∇θ ∇θᵀ`; `scratch` receives `∇θ`.
pub fn add_terms(
    terms: &mut Terms,
    kin: &KinematicState,
    model: &RobotModel,
    camera: &Camera,
    target: &Point3<f64>,
    settings: &TaskSettings,
    scratch: &mut [f64; MAX_DOF],
) {
    let kind = TaskKind::LookAt;
    let n = terms.dof();
    let grad = terms.wants_gradient().then_some(&mut scratch[..n]);
    let theta = look_at_angle(kin, model, camera, target, grad);
    let (w, loss) = (settings.weights[kind], &settings.losses[kind]);
    let (f, df, d2f) = weighted_jet(&goal(settings), theta, w, loss);
    terms.add_value(kind, f);
    // The angle's second derivatives grow as the target nears the camera: bounded for a
    // target at least a tenth of the reach away.
    terms.add_neglected(df, 10.0 * terms.reach());
    terms.add_gradient(df, &scratch[..n]);
    terms.add_curvature(d2f, &scratch[..]);
    if terms.wants_hessian() {
        terms.add_row(kind, &goal(settings), theta, (f, df, d2f), scratch);
    }
}
