//! Forward kinematics and geometric Jacobians, allocation-free after construction.
//!
//! All quantities are in the base link's frame. Jacobians are 6 × [`MAX_DOF`] with linear rows
//! first, then angular rows; column `j` belongs to joint variable `j` and is zero for variables
//! that do not move the point in question. Only the first `model.dof()` columns are meaningful.

use nalgebra::{Isometry3, Point3, Quaternion, SMatrix, Translation3, UnitQuaternion, Vector3};

use crate::model::{Motion, RobotModel, MAX_DOF};

/// Geometric Jacobian: rows 0..3 linear velocity, rows 3..6 angular velocity.
pub type Jacobian = SMatrix<f64, 6, MAX_DOF>;

/// `r ⊗ (c, s e_k)`: nalgebra's Hamilton product with the turn's two zero imaginary parts left
/// out (each of their products is ±0, and adding ±0 changes nothing but a zero's sign), its
/// remaining terms in nalgebra's order.
#[inline]
fn turn_about_coordinate_axis(r: &Quaternion<f64>, k: usize, c: f64, s: f64) -> Quaternion<f64> {
    let (w, i, j, kk) = (r.w, r.i, r.j, r.k);
    match k {
        // rhs = (w c, i s, j 0, k 0)
        0 => Quaternion::new(
            w * c - i * s,
            w * s + i * c,
            j * c + kk * s,
            -(j * s) + kk * c,
        ),
        // rhs = (w c, i 0, j s, k 0)
        1 => Quaternion::new(w * c - j * s, i * c - kk * s, w * s + j * c, i * s + kk * c),
        // rhs = (w c, i 0, j 0, k s)
        _ => Quaternion::new(
            w * c - kk * s,
            i * c + j * s,
            -(i * s) + j * c,
            w * s + kk * c,
        ),
    }
}

/// `r · (±e_k)`: nalgebra's `UnitQuaternion × Vector3` (`t = 2 v × a`, `t w + v × t + a`)
/// with the products by the axis's zero entries left out, the rest in nalgebra's order (the
/// cross product is cyclic in the indices, so one expression serves the three axes).
#[inline]
fn rotate_coordinate_axis(r: &UnitQuaternion<f64>, k: usize, sign: f64) -> Vector3<f64> {
    match k {
        0 => rotate_axis::<0>(r, sign),
        1 => rotate_axis::<1>(r, sign),
        _ => rotate_axis::<2>(r, sign),
    }
}

/// [`rotate_coordinate_axis`] of the axis `K`, its indices constants.
#[inline(always)]
fn rotate_axis<const K: usize>(r: &UnitQuaternion<f64>, sign: f64) -> Vector3<f64> {
    let (k, k1, k2) = (K, (K + 1) % 3, (K + 2) % 3);
    let (v, w) = (r.as_ref().imag(), r.as_ref().w);
    // t = 2 v × a: t_k = 0, t_k1 = 2 v_k2 σ, t_k2 = −2 v_k1 σ.
    let (t1, t2) = ((v[k2] * sign) * 2.0, (-(v[k1] * sign)) * 2.0);
    let mut out = Vector3::zeros();
    out[k] = (v[k1] * t2 - v[k2] * t1) + sign;
    out[k1] = t1 * w - v[k] * t2;
    out[k2] = t2 * w + v[k] * t1;
    out
}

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
    /// Per link: its joint origin has no rotation (the parent's rotation carries over).
    plain_origin: Vec<bool>,
    /// Per link: its revolute axis as `(k, ±1)` when it is `±e_k` (the turn's quaternion has
    /// one imaginary part, so half its products are by zero).
    coordinate_axis: Vec<Option<(usize, f64)>>,
}

impl KinematicState {
    /// Scratch space for `model`, at the all-zero configuration's layout (call [`Self::update`]).
    pub fn new(model: &RobotModel) -> Self {
        let mut prismatic = [false; MAX_DOF];
        for (p, var) in prismatic.iter_mut().zip(&model.vars) {
            *p = var.prismatic;
        }
        let plain_origin = model
            .links
            .iter()
            .map(|l| l.origin.rotation == UnitQuaternion::identity())
            .collect();
        let coordinate_axis = model
            .links
            .iter()
            .map(|l| match l.motion {
                Motion::Revolute(axis) => (0..3).find_map(|k| {
                    let on_axis = (0..3).all(|i| i == k || axis[i] == 0.0);
                    (on_axis && axis[k].abs() == 1.0).then_some((k, axis[k]))
                }),
                _ => None,
            })
            .collect();
        Self {
            link_poses: vec![Isometry3::identity(); model.links.len()],
            axes: [Vector3::zeros(); MAX_DOF],
            axis_points: [Point3::origin(); MAX_DOF],
            prismatic,
            plain_origin,
            coordinate_axis,
        }
    }

    /// Forward kinematics of every link at configuration `q` (length `model.dof()`).
    #[inline(never)]
    pub fn update(&mut self, model: &RobotModel, q: &[f64]) {
        debug_assert_eq!(q.len(), model.dof());
        for (i, link) in model.links.iter().enumerate().skip(1) {
            let parent = link.parent.expect("non-base link has a parent");
            // Without a rotation in the origin, the product is the translation's alone (the
            // same floating-point operations: a product by the identity quaternion is exact).
            let joint_frame = if self.plain_origin[i] {
                self.link_poses[parent] * link.origin.translation
            } else {
                self.link_poses[parent] * link.origin
            };
            let pose = match (link.motion, link.var) {
                (Motion::Revolute(axis), Some(v)) => {
                    self.axes[v] = match self.coordinate_axis[i] {
                        Some((k, sign)) => rotate_coordinate_axis(&joint_frame.rotation, k, sign),
                        None => joint_frame.rotation * axis.into_inner(),
                    };
                    self.axis_points[v] = Point3::from(joint_frame.translation.vector);
                    // The joint frame turned about its axis: the translation stays, the
                    // rotation is R ⊗ (cos(q/2), sin(q/2) a).
                    let (s, c) = (0.5 * q[v]).sin_cos();
                    let r = joint_frame.rotation.into_inner();
                    let turned = match self.coordinate_axis[i] {
                        Some((k, sign)) => turn_about_coordinate_axis(&r, k, c, sign * s),
                        None => r * Quaternion::from_parts(c, axis.into_inner() * s),
                    };
                    let rotation = UnitQuaternion::new_unchecked(turned);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Robot;

    /// The link poses of `q` by the plain products (every origin as an isometry, every turn as
    /// a full quaternion): what `update` computes with its zero products left out.
    fn plain_poses(model: &RobotModel, q: &[f64]) -> Vec<Isometry3<f64>> {
        let mut poses = vec![Isometry3::identity(); model.links.len()];
        for (i, link) in model.links.iter().enumerate().skip(1) {
            let joint_frame = poses[link.parent.unwrap()] * link.origin;
            poses[i] = match (link.motion, link.var) {
                (Motion::Revolute(axis), Some(v)) => {
                    let (s, c) = (0.5 * q[v]).sin_cos();
                    let turn = Quaternion::from_parts(c, axis.into_inner() * s);
                    let rotation =
                        UnitQuaternion::new_unchecked(joint_frame.rotation.into_inner() * turn);
                    Isometry3::from_parts(joint_frame.translation, rotation)
                }
                (Motion::Prismatic(axis), Some(v)) => {
                    joint_frame * Translation3::from(axis.into_inner() * q[v])
                }
                _ => joint_frame,
            };
        }
        poses
    }

    /// Each coordinate axis, either sign, against the full product (the shipped URDFs turn
    /// about y and z only).
    #[test]
    fn a_turn_about_a_coordinate_axis_is_the_full_product_to_the_bit() {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..2_000 {
            let r = Quaternion::new(next(), next(), next(), next());
            let (s, c) = (4.0 * next()).sin_cos();
            for k in 0..3 {
                for sign in [1.0, -1.0] {
                    let mut axis = Vector3::zeros();
                    axis[k] = sign;
                    let full = r * Quaternion::from_parts(c, axis * s);
                    assert_eq!(
                        turn_about_coordinate_axis(&r, k, c, sign * s),
                        full,
                        "{k} {sign}"
                    );
                }
            }
        }
    }

    /// Each coordinate axis, either sign, turned by a unit quaternion as nalgebra turns it.
    #[test]
    fn a_coordinate_axis_is_turned_as_nalgebra_turns_it_to_the_bit() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..2_000 {
            let r = UnitQuaternion::new_normalize(Quaternion::new(next(), next(), next(), next()));
            for k in 0..3 {
                for sign in [1.0, -1.0] {
                    let mut axis = Vector3::zeros();
                    axis[k] = sign;
                    assert_eq!(rotate_coordinate_axis(&r, k, sign), r * axis, "{k} {sign}");
                }
            }
        }
    }

    /// To the bit (a zero's sign aside: `==` on floats) on the shipped robots, whose URDFs have
    /// origins with and without rotations and axes along ±x, ±y and ±z.
    #[test]
    fn update_is_the_plain_products_to_the_bit() {
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        for name in ["ur5", "sawyer", "panda"] {
            let robot = Robot::builtin(name).unwrap();
            let model = &robot.model;
            let mut kin = KinematicState::new(model);
            for _ in 0..200 {
                let q: Vec<f64> = (0..model.dof())
                    .map(|_| {
                        state = state
                            .wrapping_mul(6_364_136_223_846_793_005)
                            .wrapping_add(1);
                        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 12.0
                    })
                    .collect();
                kin.update(model, &q);
                assert_eq!(kin.link_poses, plain_poses(model, &q), "{name} {q:?}");
                let plain = plain_poses(model, &q);
                for (i, link) in model.links.iter().enumerate().skip(1) {
                    if let (Motion::Revolute(axis), Some(v)) = (link.motion, link.var) {
                        let frame = plain[link.parent.unwrap()] * link.origin;
                        assert_eq!(
                            kin.axes[v],
                            frame.rotation * axis.into_inner(),
                            "{name} {i}"
                        );
                    }
                }
            }
        }
    }
}
