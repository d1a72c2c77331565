//! ZYX Euler angles ↔ unit quaternion, for `/tf`.
//!
//! The attitude (φ, θ, ψ) = (roll, pitch, yaw) is the aerospace ZYX
//! sequence: the body frame is reached from the inertial one by a yaw ψ about
//! z, then a pitch θ about the new y, then a roll φ about the new x, so the
//! rotation taking body coordinates to inertial ones is
//!
//! ```text
//! R = Rz(ψ) · Ry(θ) · Rx(φ),      q = qz(ψ) ⊗ qy(θ) ⊗ qx(φ)
//! ```
//!
//! With half angles c_a = cos(a/2), s_a = sin(a/2):
//!
//! ```text
//! w = cφ cθ cψ + sφ sθ sψ        x = sφ cθ cψ − cφ sθ sψ
//! y = cφ sθ cψ + sφ cθ sψ        z = cφ cθ sψ − sφ sθ cψ
//! ```
//!
//! This q is the orientation of `body` in `world` that
//! `foxglove.FrameTransform.rotation` expects (it maps a point in the child
//! frame to the parent frame). Both frames are z-up (`docs/MODEL.md` §1: body X
//! forward along the lever, Z up; inertial east-north-up), which is also
//! Foxglove's convention, so the 3D panel shows the attitude as flown.
//! w is kept ≥ 0 (q and −q are the same rotation).

/// A unit quaternion in Foxglove's field order x, y, z, w.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quat {
    /// x (i) component.
    pub x: f64,
    /// y (j) component.
    pub y: f64,
    /// z (k) component.
    pub z: f64,
    /// w (real) component.
    pub w: f64,
}

/// q = qz(ψ) ⊗ qy(θ) ⊗ qx(φ), w ≥ 0, from angles in rad.
pub fn from_euler_zyx(roll: f64, pitch: f64, yaw: f64) -> Quat {
    let (sr, cr) = (0.5 * roll).sin_cos();
    let (sp, cp) = (0.5 * pitch).sin_cos();
    let (sy, cy) = (0.5 * yaw).sin_cos();
    let q = Quat {
        w: cr * cp * cy + sr * sp * sy,
        x: sr * cp * cy - cr * sp * sy,
        y: cr * sp * cy + sr * cp * sy,
        z: cr * cp * sy - sr * sp * cy,
    };
    if q.w < 0.0 {
        Quat { x: -q.x, y: -q.y, z: -q.z, w: -q.w }
    } else {
        q
    }
}

/// (φ, θ, ψ) in rad of a unit quaternion: θ ∈ [−π/2, π/2], φ, ψ ∈ (−π, π].
/// The inverse of [`from_euler_zyx`] away from θ = ±π/2 (gimbal lock).
pub fn to_euler_zyx(q: &Quat) -> (f64, f64, f64) {
    let Quat { x, y, z, w } = *q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - x * z)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    (roll, pitch, yaw)
}

/// The rotation matrix R = Rz(ψ)·Ry(θ)·Rx(φ), row-major, built from the
/// elementary rotations (tests compare it with the quaternion's matrix).
pub fn matrix_zyx(roll: f64, pitch: f64, yaw: f64) -> [[f64; 3]; 3] {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
    let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
    let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
    mul(&mul(&rz, &ry), &rx)
}

/// The rotation matrix of a unit quaternion, row-major.
pub fn matrix_of(q: &Quat) -> [[f64; 3]; 3] {
    let Quat { x, y, z, w } = *q;
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

fn mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for (i, row) in c.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn zero_angles_are_the_identity() {
        assert_eq!(from_euler_zyx(0.0, 0.0, 0.0), Quat { x: 0.0, y: 0.0, z: 0.0, w: 1.0 });
    }

    #[test]
    fn a_pure_yaw_turns_about_z() {
        let q = from_euler_zyx(0.0, 0.0, core::f64::consts::FRAC_PI_2);
        let h = core::f64::consts::FRAC_1_SQRT_2;
        approx::assert_abs_diff_eq!(q.z, h, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(q.w, h, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(q.x, 0.0, epsilon = 1e-15);
    }

    proptest! {
        #[test]
        fn quaternion_matrix_is_rz_ry_rx(r in -3.1f64..3.1, p in -1.5f64..1.5, y in -3.1f64..3.1) {
            let q = from_euler_zyx(r, p, y);
            prop_assert!((q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0).abs() < 1e-12);
            let a = matrix_of(&q);
            let b = matrix_zyx(r, p, y);
            for i in 0..3 {
                for j in 0..3 {
                    prop_assert!((a[i][j] - b[i][j]).abs() < 1e-12);
                }
            }
        }

        #[test]
        fn euler_round_trip(r in -3.1f64..3.1, p in -1.5f64..1.5, y in -3.1f64..3.1) {
            let (r2, p2, y2) = to_euler_zyx(&from_euler_zyx(r, p, y));
            prop_assert!((r - r2).abs() < 1e-9 && (p - p2).abs() < 1e-9 && (y - y2).abs() < 1e-9);
        }
    }
}
