//! Multibody zero-moment point (App. A, eqs. 13–14 as corrected by ERRATA item 4).
//!
//! With x forward, y left, z up and the ZMP on the horizontal plane `z = z_ref`:
//!
//! `x_zmp = [Σ m_i (z̈_i + g) x_i − Σ m_i ẍ_i (z_i − z_ref) − Σ L̇_iy] / Σ m_i (z̈_i + g)`
//! `y_zmp = [Σ m_i (z̈_i + g) y_i − Σ m_i ÿ_i (z_i − z_ref) + Σ L̇_ix] / Σ m_i (z̈_i + g)`
//!
//! where L̇_i = I_i ω̇_i + ω_i × I_i ω_i is the rate of change of link i's angular momentum
//! about its own mass centre, in world axes (I_i = R_i I_i^link R_iᵀ). Link accelerations come
//! from the planned motion by central differences of the link poses at `t − h, t, t + h`: the
//! frames the closed-form IK gives in the search, the tuner and the whole-walk check
//! (`Kin::frames`), the forward kinematics of the IK solution in a sampled pattern.

use model::RobotModel;
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

/// Links with an inertia trace below this (kg m²) contribute no angular term: the shipped
/// biped's 0.05 kg joint frames (3e-5 kg m²) move the ZMP by less than 1e-6 m.
const NEGLIGIBLE_INERTIA: f64 = 1e-4;

/// Gravitational acceleration g, m/s² ([`model::STANDARD_GRAVITY`]).
pub const GRAVITY: f64 = model::STANDARD_GRAVITY;

/// One link's mass centre (world) and orientation at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LinkFrame {
    pub(crate) com: Vector3<f64>,
    pub(crate) rot: UnitQuaternion<f64>,
}

/// Mass centre and orientation of every link for a set of link poses.
pub(crate) fn link_frames(model: &RobotModel, poses: &[Isometry3<f64>], out: &mut Vec<LinkFrame>) {
    out.clear();
    for (link, pose) in model.links.iter().zip(poses) {
        out.push(LinkFrame {
            com: (pose * Point3::from(link.com)).coords,
            rot: pose.rotation,
        });
    }
}

/// Rotation vector (axis × angle) of a unit quaternion, by the series of `2 asin(|v|) v / |v|`
/// for small angles (relative error below 1e-9 up to 0.1 rad) and `scaled_axis` beyond.
fn small_rotation_vector(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, v) = (q.w, q.imag());
    let v = if w < 0.0 { -v } else { v };
    let s2 = v.norm_squared();
    if s2 < 2.5e-3 {
        // asin(s)/s = 1 + s²/6 + 3 s⁴/40 + 5 s⁶/112 + …
        v * (2.0 * (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * 5.0 / 112.0))))
    } else {
        q.scaled_axis()
    }
}

/// Multibody ZMP on the plane `z = z_ref` from link frames at `t − h`, `t`, `t + h`
/// (formula in the module documentation). Returns (x, y, z_ref).
pub(crate) fn zmp_from_frames(
    model: &RobotModel,
    prev: &[LinkFrame],
    cur: &[LinkFrame],
    next: &[LinkFrame],
    h: f64,
    z_ref: f64,
) -> Vector3<f64> {
    let (mut nx, mut ny, mut den) = (0.0, 0.0, 0.0);
    for (i, link) in model.links.iter().enumerate() {
        let (a, b, c) = (&prev[i], &cur[i], &next[i]);
        let acc = (c.com - 2.0 * b.com + a.com) / (h * h);
        let m = link.mass;
        let w = m * (acc.z + GRAVITY);
        let p = b.com;
        nx += w * p.x - m * acc.x * (p.z - z_ref);
        ny += w * p.y - m * acc.y * (p.z - z_ref);
        den += w;
        // Angular terms: ω from R(t+h) R(t−h)ᵀ, ω̇ from the two half steps.
        if link.inertia.trace() < NEGLIGIBLE_INERTIA {
            continue;
        }
        let d_plus = small_rotation_vector(&(c.rot * b.rot.inverse()));
        let d_minus = small_rotation_vector(&(b.rot * a.rot.inverse()));
        if d_plus.norm_squared() + d_minus.norm_squared() == 0.0 {
            continue;
        }
        // L̇ = R (I_b ω̇_b + ω_b × I_b ω_b) with ω_b = Rᵀ ω: the same as with I = R I_b Rᵀ.
        let omega_b = b
            .rot
            .inverse_transform_vector(&((d_plus + d_minus) / (2.0 * h)));
        let omega_dot_b = b
            .rot
            .inverse_transform_vector(&((d_plus - d_minus) / (h * h)));
        let ib = &link.inertia;
        let l_dot = b.rot * (ib * omega_dot_b + omega_b.cross(&(ib * omega_b)));
        nx -= l_dot.y;
        ny += l_dot.x;
    }
    Vector3::new(nx / den, ny / den, z_ref)
}

/// Multibody ZMP from link poses (e.g. [`RobotModel::forward_kinematics`]) at `t − h`, `t`,
/// `t + h`, on the plane `z = z_ref`, m.
pub fn zmp_from_poses(
    model: &RobotModel,
    poses: [&[Isometry3<f64>]; 3],
    h: f64,
    z_ref: f64,
) -> Vector3<f64> {
    let mut f = [Vec::new(), Vec::new(), Vec::new()];
    for (k, p) in poses.iter().enumerate() {
        link_frames(model, p, &mut f[k]);
    }
    zmp_from_frames(model, &f[0], &f[1], &f[2], h, z_ref)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    fn small_rotation_vector_matches_scaled_axis() {
        for angle in [1e-9, 1e-4, 0.01, 0.05, 0.099, 0.2, 1.0] {
            let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.8, 0.5));
            let q = UnitQuaternion::from_axis_angle(&axis, angle);
            let e = small_rotation_vector(&q) - q.scaled_axis();
            assert!(e.norm() <= 1e-10 * angle.max(1e-3), "{angle}: {e:?}");
        }
    }

    #[test]
    fn static_posture_zmp_is_com_projection() {
        let m = RobotModel::default_biped();
        let q = [
            0.0, 0.05, -0.3, 0.6, -0.3, -0.05, 0.0, -0.02, -0.2, 0.4, -0.2, 0.02,
        ];
        let pose = Isometry3::from_parts(
            Translation3::new(0.1, 0.02, 0.55),
            UnitQuaternion::from_euler_angles(0.02, 0.05, 0.1),
        );
        let poses = m.forward_kinematics(&pose, &q);
        let z = zmp_from_poses(&m, [&poses, &poses, &poses], 1e-3, 0.0);
        let com = m.center_of_mass(&poses);
        assert!((z.x - com.x).abs() < 1e-12 && (z.y - com.y).abs() < 1e-12);
    }

    #[test]
    fn accelerating_point_mass_shifts_zmp_back() {
        // Whole robot translated with constant acceleration a: x_zmp = x_com − a (z_com) / g.
        let m = RobotModel::default_biped();
        let q = [0.0; 12];
        let a = 0.7;
        let h = 1e-3;
        let at =
            |t: f64| m.forward_kinematics(&Isometry3::translation(0.5 * a * t * t, 0.0, 0.8), &q);
        let (p0, p1, p2) = (at(-h), at(0.0), at(h));
        let z = zmp_from_poses(&m, [&p0, &p1, &p2], h, 0.0);
        let com = m.center_of_mass(&p1);
        let expect = com.x - a * com.z / GRAVITY;
        assert!((z.x - expect).abs() < 1e-6, "{} vs {}", z.x, expect);
    }

    #[test]
    fn rigid_spin_about_com_matches_newton_euler() {
        // The whole robot spun rigidly about its mass centre c from rest with angular
        // acceleration α about axis k: the ground moment is Ḣ_c = I_c α, so
        // x_zmp = c_x − I_yy α / (M g) for k = y and y_zmp = c_y + I_xx α / (M g) for k = x.
        let m = RobotModel::default_biped();
        let q = [
            0.0, 0.05, -0.3, 0.6, -0.3, -0.05, 0.0, -0.02, -0.2, 0.4, -0.2, 0.02,
        ];
        let base = m.forward_kinematics(&Isometry3::translation(0.0, 0.0, 0.9), &q);
        let c = m.center_of_mass(&base);
        let mass = m.total_mass();
        let h = 1e-3;
        let alpha = 3.0;
        for (axis, k) in [(Vector3::y_axis(), 1usize), (Vector3::x_axis(), 0usize)] {
            let at = |t: f64| {
                let r = UnitQuaternion::from_axis_angle(&axis, 0.5 * alpha * t * t);
                let about_c = Isometry3::from_parts(Translation3::from(c), r)
                    * Isometry3::from_parts(Translation3::from(-c), UnitQuaternion::identity());
                let pose = about_c * Isometry3::translation(0.0, 0.0, 0.9);
                m.forward_kinematics(&pose, &q)
            };
            let (p0, p1, p2) = (at(-h), at(0.0), at(h));
            let z = zmp_from_poses(&m, [&p0, &p1, &p2], h, 0.0);
            // Inertia tensor of the whole body about c (parallel axis theorem); Ḣ_c = I_c α.
            let mut ic = nalgebra::Matrix3::zeros();
            for (i, link) in m.links.iter().enumerate() {
                let r = base[i].rotation.to_rotation_matrix();
                let iw = r.matrix() * link.inertia * r.matrix().transpose();
                let d = m.link_com_world(i, &base) - c;
                ic += iw
                    + link.mass
                        * (nalgebra::Matrix3::identity() * d.norm_squared() - d * d.transpose());
            }
            let hdot = ic.column(k) * alpha;
            let ex = c.x - hdot.y / (mass * GRAVITY);
            let ey = c.y + hdot.x / (mass * GRAVITY);
            assert!((z.x - ex).abs() < 1e-6, "axis {k}: x {} vs {}", z.x, ex);
            assert!((z.y - ey).abs() < 1e-6, "axis {k}: y {} vs {}", z.y, ey);
            assert!((ex - c.x).abs() + (ey - c.y).abs() > 1e-3);
        }
    }
}
