//! Rapier's reduced-coordinate multibody ([`Engine::Rapier`]) as a [`Dynamics`]: the
//! mechanism's bodies and joints in a rapier3d-f64 `PhysicsWorld`, our ground contact and the
//! joint torques applied to it as external forces each step.
//!
//! Rapier is configured as the project's measurements require (`shared/notes/rapier.md`):
//! one solver iteration, no sleeping, the default multibody joint damping zeroed, no colliders
//! at all (so rapier generates no contact response), user forces reset every step.

use nalgebra::{
    DMatrix, DMatrixViewMut, Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3,
};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    GenericJointBuilder, JointAxesMask, MassProperties, MultibodyIndex, PhysicsWorld,
    RigidBodyBuilder, RigidBodyHandle,
};

use crate::config::Engine;
use crate::convert::{mat_to_g, pose_to_g, pose_to_na, rot_to_g, to_g, to_na};
use crate::dynamics::Dynamics;
use crate::error::SimError;
use crate::mechanism::{JointSpec, Mechanism};

/// A revolute joint as the world drives it.
#[derive(Debug, Clone, Copy)]
struct RevJoint {
    /// Child body index.
    body: usize,
    /// Parent body index.
    parent: usize,
    /// Rotation of the joint frame in the parent body frame (its local X is the axis).
    frame1_rot: Rotation,
    /// Multibody link id of the child.
    link: usize,
}

/// Rapier's multibody as a [`Dynamics`] ([`Engine::Rapier`]).
pub(crate) struct RapierDyn {
    pw: PhysicsWorld,
    handles: Vec<RigidBodyHandle>,
    /// Multibody link id of every body (None: standalone body).
    link_ids: Vec<Option<usize>>,
    mb: Option<MultibodyIndex>,
    joints: Vec<RevJoint>,
    /// Generalised velocity dimension of the multibody (0 without one).
    ndofs: usize,
    fixed_root: bool,
    /// Mass (kg), mass centre (body frame) and inertia about it (body axes) of every body.
    masses: Vec<f64>,
    coms: Vec<Vector3<f64>>,
    inertias: Vec<Matrix3<f64>>,
    /// Scratch of [`Dynamics::inverse_inertia`]: the contact bodies' Jacobian rows (6 per
    /// body) and M⁻¹·Jᵀ.
    jac: DMatrix<f64>,
    minv_jt: DMatrix<f64>,
}

impl RapierDyn {
    /// The multibody holding revolute joint `k` and the joint's link id in it (`None` for a
    /// mechanism without a multibody).
    fn joint_multibody(
        &mut self,
        k: usize,
    ) -> Option<(&mut rapier3d_f64::prelude::Multibody, usize)> {
        let link_id = self.joints[k].link;
        let m = self.pw.multibody_joints.get_multibody_mut(self.mb?)?;
        Some((m, link_id))
    }

    fn multibody(&self) -> Option<&rapier3d_f64::prelude::Multibody> {
        self.mb.map(|i| &self.pw.multibody_joints[i])
    }
}

/// `parent_from_child` of a revolute joint at angle `q`.
fn revolute_transform(
    parent_from_joint: &Isometry3<f64>,
    axis: &nalgebra::Unit<Vector3<f64>>,
    q: f64,
) -> Isometry3<f64> {
    parent_from_joint
        * Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(axis, q),
        )
}

impl RapierDyn {
    /// The rapier multibody of `mech` ([`Engine::Rapier`]).
    pub(crate) fn new(
        mech: &Mechanism,
        dt: f64,
        gravity: f64,
        world_from_root: &Isometry3<f64>,
        q0: &[f64],
    ) -> Result<RapierDyn, SimError> {
        let fixed_root = matches!(mech.bodies[0].joint, JointSpec::Root { fixed: true });
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vector::new(0.0, 0.0, -gravity);
        pw.integration_parameters.dt = dt;
        pw.integration_parameters.num_solver_iterations = 1;

        // Body poses by forward kinematics.
        let n = mech.bodies.len();
        let mut poses = vec![Isometry3::identity(); n];
        let mut qk = 0;
        for (b, spec) in mech.bodies.iter().enumerate() {
            poses[b] = match &spec.joint {
                JointSpec::Root { .. } => *world_from_root,
                JointSpec::Revolute {
                    parent,
                    parent_from_joint,
                    axis,
                } => {
                    let q = q0[qk];
                    qk += 1;
                    poses[*parent] * revolute_transform(parent_from_joint, axis, q)
                }
                JointSpec::Fixed {
                    parent,
                    parent_from_joint,
                } => poses[*parent] * parent_from_joint,
            };
        }
        let mut handles = Vec::with_capacity(n);
        for (b, spec) in mech.bodies.iter().enumerate() {
            let builder = if b == 0 && fixed_root {
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::dynamic()
            };
            let rb = builder
                .pose(pose_to_g(&poses[b]))
                .can_sleep(false)
                .additional_mass_properties(MassProperties::with_inertia_matrix(
                    to_g(&spec.com),
                    spec.mass,
                    mat_to_g(&spec.inertia),
                ))
                .build();
            handles.push(pw.bodies.insert(rb));
        }
        // Joints.
        let mut joint_specs = Vec::new();
        for (b, spec) in mech.bodies.iter().enumerate() {
            let (parent, data) = match &spec.joint {
                JointSpec::Root { .. } => continue,
                JointSpec::Revolute {
                    parent,
                    parent_from_joint,
                    axis,
                } => {
                    let q_axis = UnitQuaternion::rotation_between(&Vector3::x(), axis)
                        .unwrap_or_else(|| {
                            UnitQuaternion::from_axis_angle(
                                &Vector3::z_axis(),
                                std::f64::consts::PI,
                            )
                        });
                    let f1 = Isometry3::from_parts(
                        parent_from_joint.translation,
                        parent_from_joint.rotation * q_axis,
                    );
                    let f2 = Isometry3::from_parts(Translation3::identity(), q_axis);
                    joint_specs.push((b, *parent, rot_to_g(&f1.rotation)));
                    let data = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                        .local_frame1(pose_to_g(&f1))
                        .local_frame2(pose_to_g(&f2))
                        .build();
                    (*parent, data)
                }
                JointSpec::Fixed {
                    parent,
                    parent_from_joint,
                } => {
                    let data = GenericJointBuilder::new(JointAxesMask::LOCKED_FIXED_AXES)
                        .local_frame1(pose_to_g(parent_from_joint))
                        .local_frame2(Pose::IDENTITY)
                        .build();
                    (*parent, data)
                }
            };
            if pw
                .multibody_joints
                .insert(handles[parent], handles[b], data, true)
                .is_none()
            {
                return Err(SimError::Mechanism {
                    body: b,
                    message: "rapier refused the joint".into(),
                });
            }
        }
        let mb = pw
            .multibody_joints
            .rigid_body_link(handles[0])
            .map(|l| l.multibody);
        let link_ids: Vec<Option<usize>> = handles
            .iter()
            .map(|h| pw.multibody_joints.rigid_body_link(*h).map(|l| l.id))
            .collect();
        let mut ndofs = 0;
        let mut joints = Vec::with_capacity(joint_specs.len());
        for (b, parent, frame1_rot) in joint_specs {
            joints.push(RevJoint {
                body: b,
                parent,
                frame1_rot,
                link: link_ids[b].unwrap_or(usize::MAX),
            });
        }
        if let Some(mbi) = mb {
            let bodies = &pw.bodies;
            let Some(m) = pw.multibody_joints.get_multibody_mut(mbi) else {
                return Err(SimError::Mechanism {
                    body: 0,
                    message: "multibody missing after insertion".into(),
                });
            };
            // Resolve the root type (free or fixed) and take the root pose.
            m.forward_kinematics(bodies, true);
            m.damping_mut().fill(0.0);
            ndofs = m.ndofs();
            let mut disp = vec![0.0; ndofs];
            for (k, j) in joints.iter().enumerate() {
                let Some(link) = m.link(j.link) else {
                    return Err(SimError::Mechanism {
                        body: j.body,
                        message: "joint not found in the multibody".into(),
                    });
                };
                disp[link.assembly_id()] = q0[k];
            }
            m.apply_displacements(&disp);
            m.forward_kinematics(bodies, true);
            m.update_rigid_bodies(&mut pw.bodies, true);
        }
        let nbs = mech.bodies.iter().filter(|b| !b.spheres.is_empty()).count();
        Ok(RapierDyn {
            pw,
            handles,
            link_ids,
            mb,
            joints,
            ndofs,
            fixed_root,
            masses: mech.bodies.iter().map(|b| b.mass).collect(),
            coms: mech.bodies.iter().map(|b| b.com).collect(),
            inertias: mech.bodies.iter().map(|b| b.inertia).collect(),
            jac: DMatrix::zeros(6 * nbs, ndofs),
            minv_jt: DMatrix::zeros(ndofs, 6 * nbs),
        })
    }
}

impl Dynamics for RapierDyn {
    fn engine(&self) -> Engine {
        Engine::Rapier
    }

    fn ndofs(&self) -> usize {
        self.ndofs
    }

    fn q(&self, k: usize) -> f64 {
        let j = &self.joints[k];
        self.multibody()
            .and_then(|m| m.link(j.link))
            .map_or(0.0, |l| l.joint().coords()[3])
    }

    fn qd(&self, k: usize) -> f64 {
        let j = &self.joints[k];
        self.multibody()
            .and_then(|m| m.link(j.link).map(|l| m.joint_velocity(l)[0]))
            .unwrap_or(0.0)
    }

    fn joint_axis(&self, k: usize) -> Vector3<f64> {
        let j = &self.joints[k];
        let rp = *self.pw.bodies[self.handles[j.parent]].rotation();
        to_na((rp * j.frame1_rot) * Vector::X)
    }

    fn body_pose(&self, b: usize) -> Isometry3<f64> {
        pose_to_na(self.pw.bodies[self.handles[b]].position())
    }

    fn body_com(&self, b: usize) -> Vector3<f64> {
        self.body_pose(b)
            .transform_point(&nalgebra::Point3::from(self.coms[b]))
            .coords
    }

    fn body_velocity(&self, b: usize) -> (Vector3<f64>, Vector3<f64>) {
        let rb = &self.pw.bodies[self.handles[b]];
        (to_na(rb.linvel()), to_na(rb.angvel()))
    }

    fn velocity_at_point(&self, b: usize, p: &Vector3<f64>) -> Vector3<f64> {
        to_na(self.pw.bodies[self.handles[b]].velocity_at_point(to_g(p)))
    }

    fn set_body_velocity(&mut self, b: usize, lin: &Vector3<f64>, ang: &Vector3<f64>) -> bool {
        if self.link_ids[b].is_some() {
            return false;
        }
        match self.pw.bodies.get_mut(self.handles[b]) {
            Some(rb) => {
                rb.set_linvel(to_g(lin), true);
                rb.set_angvel(to_g(ang), true);
                true
            }
            None => false,
        }
    }

    /// The bodies' velocities ([`Dynamics::body_velocity`]) follow at the next step.
    fn set_velocities(&mut self, lin: &Vector3<f64>, ang: &Vector3<f64>, qd: &[f64]) -> bool {
        let free_root = !self.fixed_root;
        let Some(mbi) = self.mb else {
            return false;
        };
        let Some(m) = self.pw.multibody_joints.get_multibody_mut(mbi) else {
            return false;
        };
        let mut ids = Vec::with_capacity(qd.len());
        for j in &self.joints {
            match m.link(j.link) {
                Some(l) => ids.push(l.assembly_id()),
                None => return false,
            }
        }
        let mut v = m.generalized_velocity_mut();
        if free_root {
            for r in 0..3 {
                v[r] = lin[r];
                v[3 + r] = ang[r];
            }
        }
        for (&id, &rate) in ids.iter().zip(qd) {
            v[id] = rate;
        }
        true
    }

    fn set_joint_spring(&mut self, k: usize, kp: f64, q_ref: f64, kd: f64) {
        let Some((m, link_id)) = self.joint_multibody(k) else {
            return;
        };
        let Some(link) = m.link_mut(link_id) else {
            return;
        };
        link.joint.set_spring(3, kp, q_ref);
        let aid = link.assembly_id();
        m.damping_mut()[aid] = kd;
    }

    fn set_joint_armature(&mut self, k: usize, a: f64) {
        let Some((m, link_id)) = self.joint_multibody(k) else {
            return;
        };
        let Some(aid) = m.link(link_id).map(|l| l.assembly_id()) else {
            return;
        };
        m.armature_mut()[aid] = a;
    }

    fn begin_step(&mut self, _dt: f64) -> Result<(), &'static str> {
        for (_, rb) in self.pw.bodies.iter_mut() {
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        Ok(())
    }

    /// From the multibody's body Jacobians and its factorised augmented mass matrix (the one of
    /// the previous step: rapier builds it inside its step).
    fn inverse_inertia(&mut self, bodies: &[usize], wb: &mut DMatrixViewMut<'_, f64>) -> bool {
        let nd = self.ndofs;
        let n6 = 6 * bodies.len();
        if nd > 0 {
            let Some(mbi) = self.mb else {
                return false;
            };
            let mbody = &self.pw.multibody_joints[mbi];
            for (k, &body) in bodies.iter().enumerate() {
                match self.link_ids[body] {
                    Some(lid) => {
                        let bj = mbody.body_jacobian(lid);
                        if bj.ncols() != nd {
                            return false;
                        }
                        self.jac.view_mut((6 * k, 0), (6, nd)).copy_from(bj);
                    }
                    None => self.jac.rows_mut(6 * k, 6).fill(0.0),
                }
            }
            let jac = self.jac.rows(0, n6);
            let mut x = self.minv_jt.columns_mut(0, n6);
            x.tr_copy_from(&jac);
            if !mbody.inv_augmented_mass().solve_mut(&mut x) {
                return false;
            }
            let x = self.minv_jt.columns(0, n6);
            wb.gemm(1.0, &jac, &x, 0.0);
        }
        // Standalone bodies (no multibody): diag(1/m, I_w⁻¹).
        for (k, &bi) in bodies.iter().enumerate() {
            if self.link_ids[bi].is_some() || self.masses[bi] <= 0.0 {
                continue;
            }
            let rot = self.body_pose(bi).rotation.to_rotation_matrix();
            let iw = rot.matrix() * self.inertias[bi] * rot.matrix().transpose();
            let Some(iinv) = iw.try_inverse() else {
                continue;
            };
            for r in 0..3 {
                wb[(6 * k + r, 6 * k + r)] = 1.0 / self.masses[bi];
                for c in 0..3 {
                    wb[(6 * k + 3 + r, 6 * k + 3 + c)] = iinv[(r, c)];
                }
            }
        }
        true
    }

    fn add_force_at_point(&mut self, b: usize, f: &Vector3<f64>, p: &Vector3<f64>) {
        if let Some(rb) = self.pw.bodies.get_mut(self.handles[b]) {
            rb.add_force_at_point(to_g(f), to_g(p), false);
        }
    }

    fn add_joint_torques(&mut self, tau: &[f64]) {
        for (k, j) in self.joints.iter().enumerate() {
            let rp = *self.pw.bodies[self.handles[j.parent]].rotation();
            let a = (rp * j.frame1_rot) * Vector::X;
            if let Some(rb) = self.pw.bodies.get_mut(self.handles[j.body]) {
                rb.add_torque(a * tau[k], false);
            }
            if !(j.parent == 0 && self.fixed_root)
                && let Some(rb) = self.pw.bodies.get_mut(self.handles[j.parent])
            {
                rb.add_torque(-a * tau[k], false);
            }
        }
    }

    /// Gravity and the time step are rapier's own, set at construction.
    fn advance(&mut self, _dt: f64, _gravity: &Vector3<f64>) {
        self.pw.step();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::World;
    use crate::contact::ContactParams;
    use model::{RobotModel, Terrain};

    /// The joint-space mass matrix M that rapier builds (and factorises) each step is the
    /// kinetic-energy metric of the robot: ½·vᵀ·M·v equals Σ ½·m·|v_c|² + ½·ωᵀ·I_w·ω over the
    /// links, with the link velocities from rapier's own velocity recursion (not from M or the
    /// Jacobians), and M equals Σ Jᵀ·diag(m, I_w)·J assembled densely from the link Jacobians.
    /// This pins the sparse mass-matrix assembly of `vendor/rapier3d-f64` (vendor/README.md).
    #[test]
    fn mass_matrix_is_the_kinetic_energy_metric() {
        let model = RobotModel::default_biped();
        let mech = Mechanism::from_model(&model, false);
        let nq = mech.revolute_bodies().len();
        let q0: Vec<f64> = (0..nq).map(|k| 0.4 * ((k as f64) * 1.7).sin()).collect();
        // No gravity, far above the ground, a tiny step: M is the one of this configuration.
        let dt = 1e-9;
        let root = Isometry3::from_parts(
            Translation3::new(0.1, -0.2, 3.0),
            UnitQuaternion::from_euler_angles(0.3, -0.2, 0.5),
        );
        let mut w = World::new_with(
            Engine::Rapier,
            &mech,
            &Terrain::flat(),
            ContactParams::default(),
            dt,
            0.0,
            &root,
            &q0,
        )
        .unwrap();
        let nd = w.ndofs();
        let v: Vec<f64> = (0..nd)
            .map(|k| 1.5 * ((k as f64) * 2.3 + 0.4).cos())
            .collect();
        {
            let r = w.engine_mut::<RapierDyn>();
            let mbi = r.mb.unwrap();
            r.pw.multibody_joints
                .get_multibody_mut(mbi)
                .unwrap()
                .generalized_velocity_mut()
                .copy_from_slice(&v);
        }
        w.step(&vec![0.0; nq]);

        let r = w.engine_ref::<RapierDyn>();
        let mbody = r.multibody().unwrap();
        // No kinematic dofs: the solver's dof order is the multibody's.
        let m = mbody.augmented_mass().clone();
        assert!(
            mbody.inv_augmented_mass().is_cholesky(),
            "M was factorised by LU"
        );
        assert_eq!(m.nrows(), nd);
        let scale = m.amax();
        assert!(
            (&m - m.transpose()).amax() <= 1e-12 * scale,
            "M is not symmetric"
        );
        assert!(m.clone().cholesky().is_some(), "M is not positive definite");

        let vd = nalgebra::DVector::from_column_slice(&v);
        let two_ke_m = vd.dot(&(&m * &vd));
        let mut two_ke = 0.0;
        let mut dense = DMatrix::<f64>::zeros(nd, nd);
        for b in 0..w.num_bodies() {
            let (vc, om) = w.body_velocity(b);
            let mass = w.body_mass(b);
            let iw = w.body_inertia_world(b);
            two_ke += mass * vc.norm_squared() + om.dot(&(iw * om));
            let j = mbody.body_jacobian(r.link_ids[b].unwrap());
            let mut mb = DMatrix::<f64>::zeros(6, 6);
            for r in 0..3 {
                mb[(r, r)] = mass;
                for c in 0..3 {
                    mb[(3 + r, 3 + c)] = iw[(r, c)];
                }
            }
            dense += j.transpose() * &mb * j;
        }
        let rel = (two_ke_m - two_ke).abs() / two_ke;
        assert!(
            rel < 1e-7,
            "vᵀMv = {two_ke_m}, 2·KE = {two_ke}: relative {rel:e}"
        );
        let rel_m = (&m - &dense).amax() / scale;
        assert!(
            rel_m < 1e-7,
            "M differs from Σ JᵀMJ by {rel_m:e} (relative)"
        );
    }

    /// The vendored rapier factorises the symmetric positive definite augmented mass matrix by
    /// Cholesky (vendor/README.md, item 7); its solves equal an LU solve of the same matrix to
    /// 1e-12 relative, on the walking robot standing on the ground (contacts, damping, servo).
    #[test]
    fn cholesky_solves_of_the_mass_matrix_match_lu() {
        let model = RobotModel::default_biped();
        let mech = Mechanism::from_model(&model, false);
        let nq = mech.revolute_bodies().len();
        let q0: Vec<f64> = (0..nq).map(|k| 0.3 * ((k as f64) * 1.3).sin()).collect();
        let root = Isometry3::translation(0.0, 0.0, 0.9);
        let mut w = World::new_with(
            Engine::Rapier,
            &mech,
            &Terrain::flat(),
            ContactParams::default(),
            5e-4,
            crate::STANDARD_GRAVITY,
            &root,
            &q0,
        )
        .unwrap();
        for k in 0..200 {
            let tau: Vec<f64> = (0..nq).map(|i| 5.0 * ((i + k) as f64).sin()).collect();
            w.step(&tau);
        }
        let r = w.engine_ref::<RapierDyn>();
        let mbody = r.multibody().unwrap();
        let factor = mbody.inv_augmented_mass();
        assert!(factor.is_cholesky());
        let m = mbody.augmented_mass().clone();
        let nd = m.nrows();
        let b = DMatrix::<f64>::from_fn(nd, 7, |i, j| ((i * 7 + j) as f64 * 0.37).cos());
        let mut x = b.clone();
        assert!(factor.solve_mut(&mut x));
        let x_lu = m.clone().lu().solve(&b).unwrap();
        let rel = (&x - &x_lu).amax() / x_lu.amax();
        println!(
            "Cholesky vs LU solve of M (n = {nd}): largest difference {rel:.2e} of the largest entry"
        );
        assert!(rel <= 1e-12, "{rel}");
        // And it solves M x = b.
        assert!((&m * &x - &b).amax() <= 1e-9 * b.amax() * m.amax());
    }
}
