//! End-effector pose matching (§IV-C1): position and rotation error per DoF, in the goal frame.
//!
//! `χ_P = {R_gᵀ (p − p_g)}_i`, `∂χ_P/∂q = R_gᵀ J_v`;
//! `χ_R = {log(R_gᵀ R)}_i` (scaled axis), `∂χ_R/∂q = J_l⁻¹(χ_R) R_gᵀ J_ω`.

use nalgebra::{Isometry3, Matrix3, UnitQuaternion, Vector3};

/// Position error of `pose` in the goal frame: `R_gᵀ (p − p_g)`.
#[inline]
pub fn position_error(
    pose: &Isometry3<f64>,
    goal_position: &Vector3<f64>,
    goal_rotation: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    goal_rotation.inverse_transform_vector(&(pose.translation.vector - goal_position))
}

/// Rotation error of `rotation` in the goal frame: the scaled axis of `R_gᵀ R`, angle in [0, π].
#[inline]
pub fn rotation_error(
    rotation: &UnitQuaternion<f64>,
    goal_rotation: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    log_map(&(goal_rotation.inverse() * rotation))
}

/// The scaled axis (axis · angle) of a unit quaternion, taking the shorter rotation.
#[inline]
pub fn log_map(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = q.as_ref();
    let (w, v) = if q.w < 0.0 {
        (-q.w, -q.imag())
    } else {
        (q.w, q.imag())
    };
    let s = v.norm();
    if s < 1e-12 {
        // angle = 2 asin(s) ≈ 2 s; this limit is exact to machine precision here.
        return v * 2.0;
    }
    let angle = 2.0 * s.atan2(w);
    v * (angle / s)
}

/// `[φ]×`, the cross-product matrix.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The inverse of the SO(3) left Jacobian, `J_l⁻¹(φ) = I − ½[φ]× + k [φ]×²`,
/// `k = 1/θ² − cot(θ/2)/(2θ)` (series below θ = 1e-4).
#[inline]
pub fn left_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = phi.norm_squared();
    let theta = theta2.sqrt();
    let k = if theta < 1e-4 {
        1.0 / 12.0 + theta2 / 720.0
    } else {
        1.0 / theta2 - 1.0 / (2.0 * theta * (0.5 * theta).tan())
    };
    let s = skew(phi);
    Matrix3::identity() - s * 0.5 + s * s * k
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_map_inverts_exp() {
        for v in [
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(1e-9, 0.0, -2e-9),
            Vector3::new(0.0, 3.0, 0.0),
            Vector3::new(-1.2, 1.5, 1.0).normalize() * 3.1,
        ] {
            let q = UnitQuaternion::from_scaled_axis(v);
            assert!((log_map(&q) - v).norm() < 1e-12, "{v:?}");
        }
    }

    #[test]
    fn left_jacobian_inverse_matches_finite_differences_of_the_log() {
        // d log(Exp(δ) Exp(φ)) / dδ at δ = 0.
        for phi in [
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(1e-6, 2e-6, 0.0),
            Vector3::new(0.5, 2.0, -1.0).normalize() * 2.9,
        ] {
            let jinv = left_jacobian_inverse(&phi);
            let base = UnitQuaternion::from_scaled_axis(phi);
            let h = 1e-7;
            for k in 0..3 {
                let mut d = Vector3::zeros();
                d[k] = h;
                let plus = log_map(&(UnitQuaternion::from_scaled_axis(d) * base));
                let minus = log_map(&(UnitQuaternion::from_scaled_axis(-d) * base));
                let column = (plus - minus) / (2.0 * h);
                assert!((column - jinv.column(k)).norm() < 1e-6, "{phi:?} col {k}");
            }
        }
    }
}
