//! Forward kinematics and geometric Jacobians, allocation-free after construction.
//!
//! All quantities are in the base link's frame. Jacobians are 6 × [`MAX_DOF`] with linear rows
//! first, then angular rows; column `j` belongs to joint variable `j` and is zero for variables
//! that do not move the point in question. Only the first `model.dof()` columns are meaningful.

use nalgebra::{Isometry3, Point3, Quaternion, SMatrix, Translation3, UnitQuaternion, Vector3};

use crate::model::{Motion, RobotModel, MAX_DOF};

/// Geometric Jacobian: rows 0..3 linear velocity, rows 3..6 angular velocity.
pub type Jacobian = SMatrix<f64, 6, MAX_DOF>;

/// Link poses and joint axes of one configuration.
#[derive(Clone, Debug)]
pub struct KinematicState {
    /// base_from_link for every link of the model.
    pub link_poses: Vec<Isometry3<f64>>,
    /// Each joint variable's unit axis, in the base frame.
    pub axes: [Vector3<f64>; MAX_DOF],
    /// A point on each joint variable's axis (its joint frame origin), in the base frame.
    pub axis_points: [Point3<f64>; MAX_DOF],
    /// Whether each variable is prismatic.
    prismatic: [bool; MAX_DOF],
}

impl KinematicState {
    /// Scratch space for `model`, at the all-zero configuration's layout (call [`Self::update`]).
    pub fn new(model: &RobotModel) -> Self {
        let mut prismatic = [false; MAX_DOF];
        for (p, var) in prismatic.iter_mut().zip(&model.vars) {
            *p = var.prismatic;
        }
        Self {
            link_poses: vec![Isometry3::identity(); model.links.len()],
            axes: [Vector3::zeros(); MAX_DOF],
            axis_points: [Point3::origin(); MAX_DOF],
            prismatic,
        }
    }

    /// Forward kinematics of every link at configuration `q` (length `model.dof()`).
    #[inline(never)]
    pub fn update(&mut self, model: &RobotModel, q: &[f64]) {
        debug_assert_eq!(q.len(), model.dof());
        for (i, link) in model.links.iter().enumerate().skip(1) {
            let parent = link.parent.expect("non-base link has a parent");
            let joint_frame = self.link_poses[parent] * link.origin;
            let pose = match (link.motion, link.var) {
                (Motion::Revolute(axis), Some(v)) => {
                    self.axes[v] = joint_frame.rotation * axis.into_inner();
                    self.axis_points[v] = Point3::from(joint_frame.translation.vector);
                    // The joint frame turned about its axis: the translation stays, the
                    // rotation is R ⊗ (cos(q/2), sin(q/2) a).
                    let (s, c) = (0.5 * q[v]).sin_cos();
                    let turn = Quaternion::from_parts(c, axis.into_inner() * s);
                    let rotation =
                        UnitQuaternion::new_unchecked(joint_frame.rotation.into_inner() * turn);
                    Isometry3::from_parts(joint_frame.translation, rotation)
                }
                (Motion::Prismatic(axis), Some(v)) => {
                    self.axes[v] = joint_frame.rotation * axis.into_inner();
                    self.axis_points[v] = Point3::from(joint_frame.translation.vector);
                    joint_frame * Translation3::from(axis.into_inner() * q[v])
                }
                _ => joint_frame,
            };
            self.link_poses[i] = pose;
        }
    }

    /// base_from_link of link `link`.
    pub fn pose(&self, link: usize) -> &Isometry3<f64> {
        &self.link_poses[link]
    }

    /// Geometric Jacobian of the origin of link `link`.
    pub fn jacobian(&self, model: &RobotModel, link: usize, out: &mut Jacobian) {
        self.jacobian_at(
            model,
            link,
            &Point3::from(self.link_poses[link].translation.vector),
            out,
        );
    }

    /// Geometric Jacobian of a point `point` (base frame) rigidly attached to link `link`. Only
    /// the first `model.dof()` columns are written: the others stay as they are (zero in a
    /// [`Jacobian::zeros`] buffer).
    pub fn jacobian_at(
        &self,
        model: &RobotModel,
        link: usize,
        point: &Point3<f64>,
        out: &mut Jacobian,
    ) {
        let movers = model.links[link].movers;
        for j in 0..model.dof() {
            if movers & (1 << j) == 0 {
                out.fixed_view_mut::<6, 1>(0, j).fill(0.0);
                continue;
            }
            let z = self.axes[j];
            if self.prismatic[j] {
                out.fixed_view_mut::<3, 1>(0, j).copy_from(&z);
                out.fixed_view_mut::<3, 1>(3, j).fill(0.0);
            } else {
                let linear = z.cross(&(point - self.axis_points[j]));
                out.fixed_view_mut::<3, 1>(0, j).copy_from(&linear);
                out.fixed_view_mut::<3, 1>(3, j).copy_from(&z);
            }
        }
    }

    /// Whether variable `j` is prismatic.
    pub fn is_prismatic(&self, j: usize) -> bool {
        self.prismatic[j]
    }
}
