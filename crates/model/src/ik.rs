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

/// One leg's link frames in the trunk frame, indexed like the joints `[hip_yaw, hip_roll,
/// hip_pitch, knee, ankle_pitch, ankle_roll]`: `rot[k]` and `origin[k]` are the rotation and
/// origin of the child link of joint `k`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegLinks {
    /// `trunk_from_link` rotations.
    pub rot: [Matrix3<f64>; 6],
    /// Link origins in the trunk frame, m.
    pub origin: [Vector3<f64>; 6],
}

/// One leg's closed-form solution and its link frames ([`RobotModel::leg_ik_frames`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LegFrames {
    /// Joint angles, rad (those of [`RobotModel::leg_ik_unlimited`], to the bit).
    pub q: [f64; 6],
    /// The link frames.
    pub links: LegLinks,
}

/// One leg's joint limits as arcs, for [`RobotModel::leg_links_within`]: a joint angle θ lies
/// in `[lo, hi]` (an interval inside (−π, π)) exactly when `cos(θ − mid) ≥ cos(w)`, with `mid`
/// and `w` the interval's centre and half-width, so the check needs θ's cosine and sine, not θ.
/// Every threshold is raised by [`ARC_BAND`], so that a leg the check accepts is within the
/// limits whatever the rounding of its cosines and sines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegArcs {
    /// cos and sin of each interval's centre.
    mid: [(f64, f64); 6],
    /// cos of each half-width, plus [`ARC_BAND`].
    threshold: [f64; 6],
}

/// How far inside its arc, in `cos(θ − mid)`, an angle must be for
/// [`RobotModel::leg_links_within`] to accept it: `ARC_BAND / sin(w)` rad inside a limit, at
/// least 1e-9 rad (1.8e-9 rad for a ±0.6 rad joint). Under that function's conditioning guards
/// (each cosine, and the hip-to-ankle distance over the leg, at least 1e-2) its cosines and
/// sines differ from those of the closed form's angles by at most some 5e-12 (rounding of 1e-16
/// amplified at most 1e4 times, by the thigh over the hip-to-ankle distance and by 1/cos α),
/// two hundred times less than the band.
pub const ARC_BAND: f64 = 1e-9;

/// Smallest conditioning (a cosine, or the hip-to-ankle distance over the leg's length) for
/// which [`RobotModel::leg_links_within`] trusts its cosines and sines; a leg below it goes
/// through the closed form with its angles.
const WELL_CONDITIONED: f64 = 1e-2;

impl LegArcs {
    /// The arcs of the intervals `[lo_k, hi_k]`; `None` unless each lies inside
    /// (−π + 0.01, π − 0.01) and is not empty.
    pub fn new(limits: [(f64, f64); 6]) -> Option<LegArcs> {
        let edge = std::f64::consts::PI - 0.01;
        if !limits
            .iter()
            .all(|&(lo, hi)| -edge < lo && lo < hi && hi < edge)
        {
            return None;
        }
        let mid = limits.map(|(lo, hi)| {
            let (s, c) = (0.5 * (lo + hi)).sin_cos();
            (c, s)
        });
        let threshold = limits.map(|(lo, hi)| (0.5 * (hi - lo)).cos() + ARC_BAND);
        Some(LegArcs { mid, threshold })
    }

    /// Whether every angle of cosine and sine `cs[k]` is inside its arc by the band.
    fn contain(&self, cs: &[(f64, f64); 6]) -> bool {
        (0..6).all(|k| {
            let ((c, s), (cm, sm)) = (cs[k], self.mid[k]);
            c * cm + s * sm >= self.threshold[k]
        })
    }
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

/// Rotation about x by the angle of cosine `c` and sine `s`.
fn rot_x(c: f64, s: f64) -> Matrix3<f64> {
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by the angle of cosine `c` and sine `s`.
fn rot_y(c: f64, s: f64) -> Matrix3<f64> {
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by the angle of cosine `c` and sine `s`.
fn rot_z(c: f64, s: f64) -> Matrix3<f64> {
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Tolerance of [`RobotModel::leg_ik`] on the joint limits, rad.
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
        self.check_leg_limits(side, &q, None)?;
        Ok(q)
    }

    /// The interval joint `k` of one leg (`[hip_yaw, …, ankle_roll]`) is checked against:
    /// [`RobotModel::leg_ik`]'s `[lower − tol, upper + tol]` for `shrink` `None` (tol 1e-9
    /// rad), `[lower + x, upper − x]` for `Some(x)` (the search's safety margin).
    pub fn leg_limit_interval(&self, side: Side, k: usize, shrink: Option<f64>) -> (f64, f64) {
        let j = self.actuated_joint(side.index() * 6 + k);
        match shrink {
            None => (j.lower - LIMIT_TOL, j.upper + LIMIT_TOL),
            Some(x) => (j.lower + x, j.upper - x),
        }
    }

    /// The joint-limit check on one leg's angles, against [`RobotModel::leg_limit_interval`]
    /// (`None`: [`RobotModel::leg_ik`]'s). The error names the first joint outside and its
    /// limits: the URDF's for `None`, the shrunk ones for `Some`.
    pub fn check_leg_limits(
        &self,
        side: Side,
        q: &[f64; 6],
        shrink: Option<f64>,
    ) -> Result<(), IkError> {
        for (k, &angle) in q.iter().enumerate() {
            let (lo, hi) = self.leg_limit_interval(side, k, shrink);
            if angle < lo || angle > hi {
                let i = side.index() * 6 + k;
                let j = self.actuated_joint(i);
                let (lower, upper) = if shrink.is_some() {
                    (lo, hi)
                } else {
                    (j.lower, j.upper)
                };
                return Err(IkError::JointLimit {
                    joint: JOINT_NAMES[i],
                    angle_rad: angle,
                    lower,
                    upper,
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
        out.q = cf.q;
        self.links_from(
            side,
            cf.trunk_from_thigh.into_inner(),
            cf.knee_cos_sin,
            cf.trunk_from_ankle_pitch.into_inner(),
            cf.trunk_from_foot.into_inner(),
            &mut out.links,
        );
        Ok(())
    }

    /// The leg's link frames from the thigh's, the ankle-pitch link's and the foot's rotations
    /// and the knee's cosine and sine; returns the cosines and sines of hip yaw, roll and pitch
    /// and the smaller of the two conditionings of their `unit` (cos of the hip roll, twice).
    #[inline(always)]
    fn links_from(
        &self,
        side: Side,
        thigh: Matrix3<f64>,
        (ck, sk): (f64, f64),
        ankle_pitch: Matrix3<f64>,
        foot: Matrix3<f64>,
        out: &mut LegLinks,
    ) -> ([(f64, f64); 3], f64) {
        // Hip pitch about y: thigh = roll link · R_y(pitch), so roll link = thigh · R_y(pitch)ᵀ;
        // hip roll about x: roll link = yaw link · R_x(roll). cos and sin from the matrix.
        let hp = (thigh[(2, 2)] * thigh[(2, 2)] + thigh[(2, 0)] * thigh[(2, 0)]).sqrt();
        let (cp, sp) = unit(thigh[(2, 2)], -thigh[(2, 0)]);
        let roll_link = thigh * rot_y(cp, sp).transpose();
        let hy =
            (roll_link[(1, 1)] * roll_link[(1, 1)] + roll_link[(0, 1)] * roll_link[(0, 1)]).sqrt();
        let (cy, sy) = unit(roll_link[(1, 1)], -roll_link[(0, 1)]);
        // R_z(yaw)ᵀ · roll link = R_x(roll): its (1, 1) and (2, 1) entries.
        let roll = (
            -sy * roll_link[(0, 1)] + cy * roll_link[(1, 1)],
            roll_link[(2, 1)],
        );
        out.rot = [
            rot_z(cy, sy),
            roll_link,
            thigh,
            thigh * rot_y(ck, sk),
            ankle_pitch,
            foot,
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
        ([(cy, sy), roll, (cp, sp)], hp.min(hy))
    }

    /// The leg's link frames, as [`RobotModel::leg_ik_frames`] gives them, when the leg is
    /// certainly within reach and within `arcs`: `true` then, and `out` holds the frames;
    /// `false` when it is not, or too close to a limit or too ill-conditioned to tell (then
    /// `out` is meaningless and the caller asks [`RobotModel::leg_ik_frames`]).
    ///
    /// The same closed form with the angles left out: each joint's cosine and sine come from
    /// square roots and products (the knee's sine is `√((1 − c)(1 + c))` of its cosine, the
    /// ankle pitch's by the sum of two angles, the hip's from the thigh's matrix), with no
    /// `acos`, `asin`, `atan2` or `sin_cos`, and the limits are checked on them ([`LegArcs`]).
    /// The reach checks are `leg_ik_frames`'s; where this accepts a leg, `leg_ik_frames`
    /// followed by the limit check of the same intervals accepts it too (its angles are
    /// inside by at least [`ARC_BAND`] up to rounding), and the frames agree to rounding
    /// (tests check both). An ankle pitch with cos θ < 1e-2 (|θ| above about 1.56 rad, and
    /// where the closed form's angle need not lie in (−π, π]) is left to `leg_ik_frames`.
    pub fn leg_links_within(
        &self,
        side: Side,
        trunk_from_foot: &Isometry3<f64>,
        arcs: &LegArcs,
        out: &mut LegLinks,
    ) -> bool {
        let leg = &self.legs[side.index()];
        let (a, b) = (leg.thigh, leg.shin);
        let r7 = trunk_from_foot.rotation.to_rotation_matrix().into_inner();
        let p7 = trunk_from_foot.translation.vector;
        // Ankle-to-hip vector in the foot frame; the reach checks of `leg_closed_form`, each
        // moved inwards by at least 1e-12 m so that a last-bit difference cannot flip them.
        let r = r7.transpose() * (leg.hip_offset - p7);
        let c = r.norm();
        if c > a + b || c < (a - b).abs() + 2e-9 || c < WELL_CONDITIONED * (a + b) {
            return false;
        }
        let ck = ((c * c - a * a - b * b) / (2.0 * a * b)).clamp(-1.0, 1.0);
        let sk = ((1.0 - ck) * (1.0 + ck)).sqrt();
        let s_alpha = (a * sk / c).clamp(-1.0, 1.0);
        let c_alpha = ((1.0 - s_alpha) * (1.0 + s_alpha)).sqrt();
        let s = if r.z < 0.0 { -1.0 } else { 1.0 };
        let rho = (r.y * r.y + r.z * r.z).sqrt();
        if c_alpha < WELL_CONDITIONED || rho < WELL_CONDITIONED * c {
            return false;
        }
        // Ankle roll atan2(s r_y, s r_z); ankle pitch −β − α with β = atan2(r_x, s ρ).
        let roll = (s * r.z / rho, s * r.y / rho);
        let (cb, sb) = (s * rho / c, r.x / c);
        let pitch = (cb * c_alpha - sb * s_alpha, -(sb * c_alpha + cb * s_alpha));
        if pitch.0 < WELL_CONDITIONED {
            return false;
        }
        let ankle_pitch = r7 * rot_x(roll.0, roll.1).transpose();
        // knee + ankle pitch
        let (cs, ss) = (ck * pitch.0 - sk * pitch.1, sk * pitch.0 + ck * pitch.1);
        let thigh = ankle_pitch * rot_y(cs, ss).transpose();
        let (hip, conditioning) = self.links_from(side, thigh, (ck, sk), ankle_pitch, r7, out);
        conditioning >= WELL_CONDITIONED
            && arcs.contain(&[hip[0], hip[1], hip[2], (ck, sk), pitch, roll])
    }

    /// The intervals of [`RobotModel::check_leg_limits`] as arcs; `None` where
    /// [`LegArcs::new`] is.
    pub fn leg_limit_arcs(&self, side: Side, shrink: Option<f64>) -> Option<LegArcs> {
        LegArcs::new(std::array::from_fn(|k| {
            self.leg_limit_interval(side, k, shrink)
        }))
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
