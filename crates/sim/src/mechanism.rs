//! A tree of rigid bodies, the simulator's input. [`Mechanism::from_model`] turns a
//! [`RobotModel`] into one; tests and small scenes (a pendulum, a block on the ground) build
//! one by hand, because the model crate only accepts a full 12-joint biped.

use model::{ContactSphere, JointKind, RobotModel, Side};
use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

use crate::error::SimError;

/// How a body is attached to its parent.
#[derive(Debug, Clone, PartialEq)]
pub enum JointSpec {
    /// The root of the tree: free-floating (6 DOF) or welded to the world.
    Root {
        /// `true`: the root is fixed in the world.
        fixed: bool,
    },
    /// One rotational DOF about `axis`.
    Revolute {
        /// Index of the parent body.
        parent: usize,
        /// `parent_from_joint`: the child frame at zero angle, in the parent frame.
        parent_from_joint: Isometry3<f64>,
        /// Rotation axis in the child frame, unit length.
        axis: Unit<Vector3<f64>>,
    },
    /// Rigid attachment.
    Fixed {
        /// Index of the parent body.
        parent: usize,
        /// `parent_from_child`.
        parent_from_joint: Isometry3<f64>,
    },
}

/// One rigid body of a [`Mechanism`].
#[derive(Debug, Clone)]
pub struct BodySpec {
    /// Name (link name for robots).
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass in body-frame axes, kg·m².
    pub inertia: Matrix3<f64>,
    /// Attachment to the parent.
    pub joint: JointSpec,
    /// Contact spheres (the sole spheres of a foot), in the body frame.
    pub spheres: Vec<ContactSphere>,
    /// Side reported in [`crate::ContactPoint::side`] for this body's spheres (robots: the
    /// foot's side; other mechanisms: any).
    pub side: Side,
}

/// A tree of bodies: exactly one [`JointSpec::Root`], listed first; every parent listed before
/// its children.
#[derive(Debug, Clone)]
pub struct Mechanism {
    /// Bodies, root first.
    pub bodies: Vec<BodySpec>,
}

impl Mechanism {
    /// The robot's links as bodies, in [`RobotModel::links`] order (body `i` = link `i`), with
    /// a free-floating trunk, or a trunk welded to the world when `fixed_base`.
    pub fn from_model(model: &RobotModel, fixed_base: bool) -> Mechanism {
        let bodies = model
            .links
            .iter()
            .enumerate()
            .map(|(li, link)| {
                let joint = match link.parent_joint {
                    None => JointSpec::Root { fixed: fixed_base },
                    Some(ji) => {
                        let j = &model.joints[ji];
                        match j.kind {
                            JointKind::Revolute => JointSpec::Revolute {
                                parent: j.parent,
                                parent_from_joint: j.parent_from_joint,
                                axis: j.axis,
                            },
                            JointKind::Fixed => JointSpec::Fixed {
                                parent: j.parent,
                                parent_from_joint: j.parent_from_joint,
                            },
                        }
                    }
                };
                let side = if model.feet[1] == li {
                    Side::Right
                } else {
                    Side::Left
                };
                BodySpec {
                    name: link.name.clone(),
                    mass: link.mass,
                    com: link.com,
                    inertia: link.inertia,
                    joint,
                    spheres: link.contacts.clone(),
                    side,
                }
            })
            .collect();
        Mechanism { bodies }
    }

    /// A single free box-shaped block of `mass` and size `sx × sy × sz` (m), with one contact
    /// sphere of `radius` at each of the four bottom corners (centres `radius` above the bottom
    /// face). The body frame is at the centre of the bottom face.
    pub fn block(mass: f64, sx: f64, sy: f64, sz: f64, radius: f64) -> Mechanism {
        let i = |a: f64, b: f64| mass * (a * a + b * b) / 12.0;
        let spheres = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
            .iter()
            .enumerate()
            .map(|(k, (fx, fy))| ContactSphere {
                name: format!("corner{k}"),
                center: Vector3::new(fx * sx / 2.0, fy * sy / 2.0, radius),
                radius,
            })
            .collect();
        Mechanism {
            bodies: vec![BodySpec {
                name: "block".into(),
                mass,
                com: Vector3::new(0.0, 0.0, sz / 2.0),
                inertia: Matrix3::from_diagonal(&Vector3::new(i(sy, sz), i(sx, sz), i(sx, sy))),
                joint: JointSpec::Root { fixed: false },
                spheres,
                side: Side::Left,
            }],
        }
    }

    /// Index of the parent body, `None` for the root.
    pub fn parent(&self, body: usize) -> Option<usize> {
        match self.bodies[body].joint {
            JointSpec::Root { .. } => None,
            JointSpec::Revolute { parent, .. } | JointSpec::Fixed { parent, .. } => Some(parent),
        }
    }

    /// Indices of the revolute bodies (the child body of each revolute joint), in body order:
    /// the order of the joint vectors of [`crate::World`].
    pub fn revolute_bodies(&self) -> Vec<usize> {
        (0..self.bodies.len())
            .filter(|&b| matches!(self.bodies[b].joint, JointSpec::Revolute { .. }))
            .collect()
    }

    /// Checks the tree structure and the mass properties.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |body: usize, message: &str| SimError::Mechanism {
            body,
            message: message.to_string(),
        };
        if self.bodies.is_empty() {
            return Err(bad(0, "the mechanism has no body"));
        }
        for (b, spec) in self.bodies.iter().enumerate() {
            let is_root = matches!(spec.joint, JointSpec::Root { .. });
            if is_root != (b == 0) {
                return Err(bad(b, "exactly one root, listed first, is required"));
            }
            if let Some(p) = self.parent(b)
                && p >= b
            {
                return Err(bad(b, "the parent must be listed before the child"));
            }
            if !(spec.mass.is_finite() && spec.mass >= 0.0) {
                return Err(bad(b, "mass must be finite and non-negative"));
            }
            if spec.inertia.iter().any(|v| !v.is_finite())
                || spec.com.iter().any(|v| !v.is_finite())
            {
                return Err(bad(b, "inertia and centre of mass must be finite"));
            }
            if spec
                .spheres
                .iter()
                .any(|s| !(s.radius > 0.0 && s.radius.is_finite()))
            {
                return Err(bad(b, "contact sphere radii must be positive"));
            }
        }
        Ok(())
    }
}
