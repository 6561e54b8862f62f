//! Conversions between nalgebra (the project's vocabulary) and glam (rapier 0.36's math types).

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};

/// nalgebra → glam vector.
pub(crate) fn to_g(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// glam → nalgebra vector.
pub(crate) fn to_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// nalgebra → glam rotation.
pub(crate) fn rot_to_g(q: &UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

/// glam → nalgebra rotation.
pub(crate) fn rot_to_na(q: &Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q.w, q.x, q.y, q.z))
}

/// nalgebra isometry → rapier pose.
pub(crate) fn pose_to_g(iso: &Isometry3<f64>) -> Pose {
    Pose::from_parts(to_g(&iso.translation.vector), rot_to_g(&iso.rotation))
}

/// rapier pose → nalgebra isometry.
pub(crate) fn pose_to_na(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(to_na(p.translation)),
        rot_to_na(&p.rotation),
    )
}

/// nalgebra → glam 3×3 matrix.
pub(crate) fn mat_to_g(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trip() {
        let iso = Isometry3::from_parts(
            Translation3::new(0.1, -0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -0.5, 1.2),
        );
        let back = pose_to_na(&pose_to_g(&iso));
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-15);
        assert!(back.rotation.angle_to(&iso.rotation) < 1e-12);
        let p = Vector3::new(0.4, 0.5, -0.6);
        let a = iso * nalgebra::Point3::from(p);
        let b = pose_to_g(&iso).transform_point(to_g(&p));
        assert!((a.coords - to_na(b)).norm() < 1e-14);
        let m = Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0);
        let g = mat_to_g(&m);
        let v = Vector3::new(1.0, -1.0, 0.5);
        assert!((to_na(g * to_g(&v)) - m * v).norm() < 1e-14);
    }
}
