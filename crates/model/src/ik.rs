//! Analytic 6-DOF leg inverse kinematics.
//!
//! The leg is hip yaw (z) – roll (x) – pitch (y) meeting in the hip centre, a knee (y) `thigh`
//! below it, and ankle pitch (y) – roll (x) meeting in the ankle centre `shin` below the knee.
//! This is the closed form of Kajita et al., *Introduction to Humanoid Robotics* (Springer
//! 2014), §2.5.3: the ankle-to-hip vector in the foot frame gives the knee by the law of
//! cosines and the two ankle angles by its direction; the hip rotation is what remains.

use nalgebra::{Isometry3, Rotation3, Vector3};

use crate::error::IkError;
use crate::robot::{JOINT_NAMES, LegJoint, NUM_JOINTS, RobotModel, Side};

/// Dimensions of one leg, read from the URDF.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LegGeometry {
    /// Hip-joint centre in the trunk frame, m.
    pub hip_offset: Vector3<f64>,
    /// Hip centre to knee axis (l_th), m.
    pub thigh: f64,
    /// Knee axis to ankle centre (l_sh), m.
    pub shin: f64,
}

impl LegGeometry {
    /// Fully stretched leg length, hip centre to ankle centre, m.
    pub fn reach(&self) -> f64 {
        self.thigh + self.shin
    }
}

/// Tolerance on joint limits, rad.
const LIMIT_TOL: f64 = 1e-9;

impl RobotModel {
    /// Joint angles `[hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll]` that put the
    /// foot link frame at `trunk_from_foot` (relative to the trunk frame), within the URDF limits.
    pub fn leg_ik(
        &self,
        side: Side,
        trunk_from_foot: &Isometry3<f64>,
    ) -> Result<[f64; 6], IkError> {
        let q = self.leg_ik_unlimited(side, trunk_from_foot)?;
        for (k, &angle) in q.iter().enumerate() {
            let i = side.index() * 6 + k;
            let j = self.actuated_joint(i);
            if angle < j.lower - LIMIT_TOL || angle > j.upper + LIMIT_TOL {
                return Err(IkError::JointLimit {
                    joint: JOINT_NAMES[i],
                    angle_rad: angle,
                    lower: j.lower,
                    upper: j.upper,
                });
            }
        }
        Ok(q)
    }

    /// As [`RobotModel::leg_ik`] without the joint-limit check (reach is still checked).
    pub fn leg_ik_unlimited(
        &self,
        side: Side,
        trunk_from_foot: &Isometry3<f64>,
    ) -> Result<[f64; 6], IkError> {
        let leg = &self.legs[side.index()];
        let (a, b) = (leg.thigh, leg.shin);
        let r7 = trunk_from_foot.rotation.to_rotation_matrix();
        let p7 = trunk_from_foot.translation.vector;
        // Ankle-to-hip vector in the foot frame.
        let r = r7.inverse() * (leg.hip_offset - p7);
        let c = r.norm();
        if c > a + b + 1e-12 {
            return Err(IkError::OutOfReach {
                side,
                distance_m: c,
                reach_m: a + b,
            });
        }
        if c < (a - b).abs() + 1e-9 {
            return Err(IkError::TooClose {
                side,
                distance_m: c,
                min_m: (a - b).abs(),
            });
        }
        let c5 = ((c * c - a * a - b * b) / (2.0 * a * b)).clamp(-1.0, 1.0);
        let knee = c5.acos();
        let alpha = (a * (std::f64::consts::PI - knee).sin() / c)
            .clamp(-1.0, 1.0)
            .asin();
        // With the hip on the −z side of the foot frame (a foot pitched past the vertical of
        // the leg, e.g. a steep toe-off), the ankle pitch takes the other branch below and the
        // roll stays small: sign(r_z) on both keeps them consistent.
        let s = if r.z < 0.0 { -1.0 } else { 1.0 };
        let ankle_roll = (s * r.y).atan2(s * r.z);
        let ankle_pitch = -r.x.atan2(s * (r.y * r.y + r.z * r.z).sqrt()) - alpha;
        let rot = r7
            * Rotation3::from_axis_angle(&Vector3::x_axis(), ankle_roll).inverse()
            * Rotation3::from_axis_angle(&Vector3::y_axis(), knee + ankle_pitch).inverse();
        let m = rot.matrix();
        let yaw = (-m[(0, 1)]).atan2(m[(1, 1)]);
        let roll = m[(2, 1)].atan2(-m[(0, 1)] * yaw.sin() + m[(1, 1)] * yaw.cos());
        let pitch = (-m[(2, 0)]).atan2(m[(2, 2)]);
        Ok([yaw, roll, pitch, knee, ankle_pitch, ankle_roll])
    }

    /// Solves both legs and writes a full joint vector.
    pub fn legs_ik(
        &self,
        trunk_from_feet: &[Isometry3<f64>; 2],
    ) -> Result<[f64; NUM_JOINTS], IkError> {
        let mut q = [0.0; NUM_JOINTS];
        for side in Side::BOTH {
            let qs = self.leg_ik(side, &trunk_from_feet[side.index()])?;
            q[LegJoint::HipYaw.index(side)..LegJoint::HipYaw.index(side) + 6].copy_from_slice(&qs);
        }
        Ok(q)
    }
}
