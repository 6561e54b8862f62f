//! Forward kinematics and whole-body centre of mass.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::robot::{NUM_JOINTS, RobotModel};

/// The identity rotation's quaternion coordinates (i, j, k, w), exactly.
const IDENTITY_COORDS: nalgebra::Vector4<f64> = nalgebra::Vector4::new(0.0, 0.0, 0.0, 1.0);

/// `world_from_link` for every link, indexed like [`RobotModel::links`].
pub type LinkPoses = Vec<Isometry3<f64>>;

impl RobotModel {
    /// Link poses for a trunk pose and a joint vector (order of [`crate::JOINT_NAMES`]).
    pub fn forward_kinematics(
        &self,
        world_from_trunk: &Isometry3<f64>,
        q: &[f64; NUM_JOINTS],
    ) -> LinkPoses {
        let mut out = vec![Isometry3::identity(); self.links.len()];
        self.forward_kinematics_into(world_from_trunk, q, &mut out);
        out
    }

    /// As [`RobotModel::forward_kinematics`], into a caller's buffer (no allocation).
    ///
    /// # Panics
    /// If `out` is shorter than the number of links.
    pub fn forward_kinematics_into(
        &self,
        world_from_trunk: &Isometry3<f64>,
        q: &[f64; NUM_JOINTS],
        out: &mut [Isometry3<f64>],
    ) {
        out[Self::ROOT] = *world_from_trunk;
        for (li, link) in self.links.iter().enumerate().skip(1) {
            let Some(ji) = link.parent_joint else {
                continue;
            };
            let j = &self.joints[ji];
            out[li] = out[j.parent] * self.joint_transform(ji, q);
        }
    }

    /// `parent_from_child` of joint `ji` at the joint vector `q`.
    pub fn joint_transform(&self, ji: usize, q: &[f64; NUM_JOINTS]) -> Isometry3<f64> {
        let j = &self.joints[ji];
        match j.actuated {
            Some(i) => {
                let turn = UnitQuaternion::from_axis_angle(&j.axis, q[i]);
                // A joint frame not turned from its parent's (every joint of the shipped biped):
                // the product with the identity rotation, exact, is left out; same bits.
                if j.parent_from_joint.rotation.coords == IDENTITY_COORDS {
                    Isometry3::from_parts(j.parent_from_joint.translation, turn)
                } else {
                    j.parent_from_joint * Isometry3::from_parts(Translation3::identity(), turn)
                }
            }
            None => j.parent_from_joint,
        }
    }

    /// Whole-body centre of mass in the world frame for the given link poses, m.
    pub fn center_of_mass(&self, world_from_link: &[Isometry3<f64>]) -> Vector3<f64> {
        let mut sum = Vector3::zeros();
        let mut m = 0.0;
        for (link, pose) in self.links.iter().zip(world_from_link) {
            sum += link.mass * (pose * nalgebra::Point3::from(link.com)).coords;
            m += link.mass;
        }
        sum / m
    }

    /// World-frame position of a link's centre of mass, m.
    pub fn link_com_world(&self, li: usize, world_from_link: &[Isometry3<f64>]) -> Vector3<f64> {
        (world_from_link[li] * nalgebra::Point3::from(self.links[li].com)).coords
    }
}
