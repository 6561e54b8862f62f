//! Analytic 6-DOF leg inverse kinematics.
//!
//! The leg is hip yaw (z) – roll (x) – pitch (y) meeting in the hip centre, a knee (y) `thigh`
//! below it, and ankle pitch (y) – roll (x) meeting in the ankle centre `shin` below the knee.
//! This is the closed form of Kajita et al., *Introduction to Humanoid Robotics* (Springer
//! 2014), §2.5.3: the ankle-to-hip vector in the foot frame gives the knee by the law of
//! cosines and the two ankle angles by its direction; the hip rotation is what remains.

use nalgebra::{Isometry3, Matrix3, Rotation3, Vector3};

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

/// One leg's closed-form solution and its link frames in the trunk frame, indexed like the
/// joints `[hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll]`: `rot[k]` and
/// `origin[k]` are the rotation and origin of the child link of joint `k`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegFrames {
    /// Joint angles, rad (those of [`RobotModel::leg_ik_unlimited`], to the bit).
    pub q: [f64; 6],
    /// `trunk_from_link` rotations.
    pub rot: [Matrix3<f64>; 6],
    /// Link origins in the trunk frame, m.
    pub origin: [Vector3<f64>; 6],
}

/// The closed form's angles and the rotations it forms on the way.
struct ClosedForm {
    q: [f64; 6],
    trunk_from_foot: Rotation3<f64>,
    trunk_from_ankle_pitch: Rotation3<f64>,
    trunk_from_thigh: Rotation3<f64>,
    /// cos and sin of the knee angle (the clamped cosine the angle is taken from, and the sine
    /// the ankle's α is computed with).
    knee_cos_sin: (f64, f64),
}

/// `(x, y) / |(x, y)|`: cos and sin of `atan2(y, x)`; `x`, `y` are entries of a rotation
/// matrix (no overflow to guard against). At the origin (hip roll at ±90°, outside any leg's
/// limits) `(1, 0)`.
fn unit(x: f64, y: f64) -> (f64, f64) {
    let h = (x * x + y * y).sqrt();
    if h == 0.0 { (1.0, 0.0) } else { (x / h, y / h) }
}

/// Rotation about y by the angle of cosine `c` and sine `s`.
fn rot_y(c: f64, s: f64) -> Matrix3<f64> {
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by the angle of cosine `c` and sine `s`.
fn rot_z(c: f64, s: f64) -> Matrix3<f64> {
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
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
        self.check_leg_limits(side, &q)?;
        Ok(q)
    }

    /// The joint-limit check of [`RobotModel::leg_ik`] on one leg's angles.
    pub fn check_leg_limits(&self, side: Side, q: &[f64; 6]) -> Result<(), IkError> {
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
        Ok(())
    }

    /// As [`RobotModel::leg_ik`] without the joint-limit check (reach is still checked).
    pub fn leg_ik_unlimited(
        &self,
        side: Side,
        trunk_from_foot: &Isometry3<f64>,
    ) -> Result<[f64; 6], IkError> {
        self.leg_closed_form(side, trunk_from_foot).map(|c| c.q)
    }

    /// The closed form: the angles, and the rotations it forms on the way (inlined, so a caller
    /// that takes only the angles computes only what they need).
    #[inline(always)]
    fn leg_closed_form(
        &self,
        side: Side,
        trunk_from_foot: &Isometry3<f64>,
    ) -> Result<ClosedForm, IkError> {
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
        let sin_knee = (std::f64::consts::PI - knee).sin();
        let alpha = (a * sin_knee / c).clamp(-1.0, 1.0).asin();
        // With the hip on the −z side of the foot frame (a foot pitched past the vertical of
        // the leg, e.g. a steep toe-off), the ankle pitch takes the other branch below and the
        // roll stays small: sign(r_z) on both keeps them consistent.
        let s = if r.z < 0.0 { -1.0 } else { 1.0 };
        let ankle_roll = (s * r.y).atan2(s * r.z);
        let ankle_pitch = -r.x.atan2(s * (r.y * r.y + r.z * r.z).sqrt()) - alpha;
        let trunk_from_ankle_pitch =
            r7 * Rotation3::from_axis_angle(&Vector3::x_axis(), ankle_roll).inverse();
        let rot = trunk_from_ankle_pitch
            * Rotation3::from_axis_angle(&Vector3::y_axis(), knee + ankle_pitch).inverse();
        let m = rot.matrix();
        let yaw = (-m[(0, 1)]).atan2(m[(1, 1)]);
        let roll = m[(2, 1)].atan2(-m[(0, 1)] * yaw.sin() + m[(1, 1)] * yaw.cos());
        let pitch = (-m[(2, 0)]).atan2(m[(2, 2)]);
        Ok(ClosedForm {
            q: [yaw, roll, pitch, knee, ankle_pitch, ankle_roll],
            trunk_from_foot: r7,
            trunk_from_ankle_pitch,
            trunk_from_thigh: rot,
            knee_cos_sin: (c5, sin_knee),
        })
    }

    /// [`RobotModel::leg_ik_unlimited`] (the same angles, to the bit) and the leg's link frames
    /// in the trunk frame, from the rotations the closed form forms on the way: no forward
    /// kinematics and no further sine or cosine of a joint angle. The frames agree with
    /// [`RobotModel::forward_kinematics`] to rounding when [`RobotModel::leg_frames_exact`]
    /// holds (a test checks 1e-12); otherwise use the forward kinematics.
    pub fn leg_ik_frames(
        &self,
        side: Side,
        trunk_from_foot: &Isometry3<f64>,
        out: &mut LegFrames,
    ) -> Result<(), IkError> {
        let cf = self.leg_closed_form(side, trunk_from_foot)?;
        let thigh = cf.trunk_from_thigh.into_inner();
        // Hip pitch about y: thigh = roll link · R_y(pitch), so roll link = thigh · R_y(pitch)ᵀ;
        // hip roll about x: roll link = yaw link · R_x(roll). cos and sin from the matrix.
        let (cp, sp) = unit(thigh[(2, 2)], -thigh[(2, 0)]);
        let roll_link = thigh * rot_y(cp, sp).transpose();
        let (cy, sy) = unit(roll_link[(1, 1)], -roll_link[(0, 1)]);
        let (ck, sk) = cf.knee_cos_sin;
        out.q = cf.q;
        out.rot = [
            rot_z(cy, sy),
            roll_link,
            thigh,
            thigh * rot_y(ck, sk),
            cf.trunk_from_ankle_pitch.into_inner(),
            cf.trunk_from_foot.into_inner(),
        ];
        let joints = &self.actuated[side.index() * 6..side.index() * 6 + 6];
        // The first joint's parent is the trunk (identity rotation in the trunk frame).
        let mut parent = Vector3::zeros();
        for (k, &ji) in joints.iter().enumerate() {
            let t = self.joints[ji].parent_from_joint.translation.vector;
            parent = if k == 0 {
                t
            } else {
                parent + out.rot[k - 1] * t
            };
            out.origin[k] = parent;
        }
        Ok(())
    }

    /// Whether [`RobotModel::leg_ik_frames`] gives the forward kinematics' link frames: every
    /// leg joint's frame not turned from its parent's and its axis exactly the one the closed
    /// form assumes (the URDF check allows 1e-9), each hip yaw joint on the trunk and each
    /// further joint on the previous one's link (the URDF loader checks the chain too; a model
    /// built or changed in code is checked here).
    pub fn leg_frames_exact(&self) -> bool {
        let axes = [
            Vector3::z(),
            Vector3::x(),
            Vector3::y(),
            Vector3::y(),
            Vector3::y(),
            Vector3::x(),
        ];
        Side::BOTH.iter().all(|side| {
            let chain = &self.actuated[side.index() * 6..side.index() * 6 + 6];
            (0..6).all(|k| {
                let j = &self.joints[chain[k]];
                let parent = if k == 0 {
                    Self::ROOT
                } else {
                    self.joints[chain[k - 1]].child
                };
                j.parent_from_joint.rotation.coords == nalgebra::Vector4::new(0.0, 0.0, 0.0, 1.0)
                    && j.axis.into_inner() == axes[k]
                    && j.parent == parent
            })
        })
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
