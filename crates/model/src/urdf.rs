//! URDF → [`RobotModel`], with checks that name the file and the element at fault.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::error::ModelError;
use crate::ik::LegGeometry;
use crate::robot::{
    ContactSphere, JOINT_NAMES, Joint, JointKind, LegJoint, Link, NUM_JOINTS, RobotModel, Side,
    SoleGeometry,
};

/// Geometric tolerance for the leg-structure checks, m or unit-vector components.
const GEOM_TOL: f64 = 1e-9;

impl RobotModel {
    /// The shipped Table I biped.
    pub fn default_biped() -> RobotModel {
        match Self::from_urdf_str(crate::DEFAULT_URDF, crate::DEFAULT_URDF_NAME) {
            Ok(m) => m,
            // The embedded asset is checked by the test suite; failing here is a build bug.
            Err(e) => panic!("the embedded default URDF is invalid: {e}"),
        }
    }

    /// Reads a URDF file. Mesh references are resolved relative to the file's folder and
    /// must exist (`package://` and URL references are left to viewers).
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<RobotModel, ModelError> {
        let path = path.as_ref();
        let source_name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
            source_name: source_name.clone(),
            message: e.to_string(),
        })?;
        let model = Self::from_urdf_str(&text, &source_name)?;
        check_meshes(&text, &source_name, path.parent())?;
        Ok(model)
    }

    /// Reads a URDF from text; `source_name` is used in error messages.
    pub fn from_urdf_str(text: &str, source_name: &str) -> Result<RobotModel, ModelError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })?;
        build(robot, text, source_name)
    }
}

fn check_meshes(text: &str, source_name: &str, dir: Option<&Path>) -> Result<(), ModelError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Parse {
        source_name: source_name.to_string(),
        message: e.to_string(),
    })?;
    for link in &robot.links {
        let geoms = link
            .visual
            .iter()
            .map(|v| &v.geometry)
            .chain(link.collision.iter().map(|c| &c.geometry));
        for g in geoms {
            if let urdf_rs::Geometry::Mesh { filename, .. } = g {
                if filename.contains("://") {
                    continue;
                }
                let p = match dir {
                    Some(d) => d.join(filename),
                    None => Path::new(filename).to_path_buf(),
                };
                if !p.is_file() {
                    return Err(ModelError::Structure {
                        source_name: source_name.to_string(),
                        element: format!(
                            "<link name=\"{}\"> <mesh filename=\"{filename}\">",
                            link.name
                        ),
                        message: format!("mesh file {} cannot be read", p.display()),
                    });
                }
            }
        }
    }
    Ok(())
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let rot = UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), rot)
}

fn build(robot: urdf_rs::Robot, text: &str, src: &str) -> Result<RobotModel, ModelError> {
    let structure = |element: String, message: String| ModelError::Structure {
        source_name: src.to_string(),
        element,
        message,
    };
    // Link names → URDF index, duplicates rejected.
    let mut link_by_name: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_by_name.insert(l.name.as_str(), i).is_some() {
            return Err(structure(
                format!("<link name=\"{}\">", l.name),
                "duplicate link name".into(),
            ));
        }
    }
    // Parent joint of every URDF link.
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        let el = format!("<joint name=\"{}\">", j.name);
        let &p = link_by_name.get(j.parent.link.as_str()).ok_or_else(|| {
            structure(
                el.clone(),
                format!("parent link \"{}\" does not exist", j.parent.link),
            )
        })?;
        let &c = link_by_name.get(j.child.link.as_str()).ok_or_else(|| {
            structure(
                el.clone(),
                format!("child link \"{}\" does not exist", j.child.link),
            )
        })?;
        if parent_joint[c].is_some() {
            return Err(structure(
                el,
                format!("link \"{}\" has two parent joints", j.child.link),
            ));
        }
        parent_joint[c] = Some(ji);
        children[p].push(ji);
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots
            .iter()
            .map(|&i| robot.links[i].name.as_str())
            .collect();
        return Err(structure(
            "<robot>".into(),
            format!("the links must form one tree with one root; roots found: {names:?}"),
        ));
    }
    // The 12 leg joints, by name.
    let mut joint_by_name: BTreeMap<&str, usize> = BTreeMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        if joint_by_name.insert(j.name.as_str(), ji).is_some() {
            return Err(structure(
                format!("<joint name=\"{}\">", j.name),
                "duplicate joint name".into(),
            ));
        }
    }
    let mut urdf_actuated = [0usize; NUM_JOINTS];
    for (i, name) in JOINT_NAMES.iter().enumerate() {
        let &ji = joint_by_name
            .get(name)
            .ok_or_else(|| ModelError::MissingJoint {
                source_name: src.to_string(),
                joint: (*name).to_string(),
            })?;
        if robot.joints[ji].joint_type != urdf_rs::JointType::Revolute {
            return Err(ModelError::JointType {
                source_name: src.to_string(),
                joint: (*name).to_string(),
                found: format!("{:?}", robot.joints[ji].joint_type).to_lowercase(),
                expected: "leg joints must be revolute with <limit>".into(),
            });
        }
        urdf_actuated[i] = ji;
    }
    for j in &robot.joints {
        let is_leg = JOINT_NAMES.contains(&j.name.as_str());
        if !is_leg && j.joint_type != urdf_rs::JointType::Fixed {
            return Err(ModelError::JointType {
                source_name: src.to_string(),
                joint: j.name.clone(),
                found: format!("{:?}", j.joint_type).to_lowercase(),
                expected: "gaitlab drives exactly the 12 leg joints; any other joint must be fixed"
                    .into(),
            });
        }
    }
    // Topological order: depth first from the root, children in file order, so each leg's
    // links are contiguous.
    let mut order = Vec::with_capacity(robot.links.len());
    let mut stack = vec![roots[0]];
    while let Some(u) = stack.pop() {
        order.push(u);
        for &ji in children[u].iter().rev() {
            stack.push(link_by_name[robot.joints[ji].child.link.as_str()]);
        }
    }
    let mut new_index = vec![usize::MAX; robot.links.len()];
    for (ni, &ui) in order.iter().enumerate() {
        new_index[ui] = ni;
    }
    // Joints in the order of their child links.
    let mut joints = Vec::with_capacity(robot.joints.len());
    let mut joint_new_index = vec![usize::MAX; robot.joints.len()];
    for &ui in order.iter().skip(1) {
        let ji = parent_joint[ui].unwrap_or(usize::MAX);
        let j = &robot.joints[ji];
        let actuated = JOINT_NAMES.iter().position(|n| *n == j.name);
        let kind = if actuated.is_some() {
            JointKind::Revolute
        } else {
            JointKind::Fixed
        };
        let el = || format!("<joint name=\"{}\">", j.name);
        let axis_v = Vector3::new(j.axis.xyz[0], j.axis.xyz[1], j.axis.xyz[2]);
        let axis = if kind == JointKind::Revolute {
            Unit::try_new(axis_v, 1e-12)
                .ok_or_else(|| structure(el(), "<axis> has zero length".into()))?
        } else {
            Vector3::x_axis()
        };
        let (lower, upper, effort, velocity) = (
            j.limit.lower,
            j.limit.upper,
            j.limit.effort,
            j.limit.velocity,
        );
        if kind == JointKind::Revolute {
            if !lower.is_finite() || !upper.is_finite() || lower >= upper {
                return Err(structure(
                    el(),
                    format!("<limit> needs lower < upper, got [{lower}, {upper}] rad"),
                ));
            }
            if !effort.is_finite() || effort <= 0.0 {
                return Err(structure(
                    el(),
                    format!("<limit effort> must be positive (N·m), got {effort}"),
                ));
            }
            if !velocity.is_finite() || velocity <= 0.0 {
                return Err(structure(
                    el(),
                    format!("<limit velocity> must be positive (rad/s), got {velocity}"),
                ));
            }
        }
        joint_new_index[ji] = joints.len();
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent: new_index[link_by_name[j.parent.link.as_str()]],
            child: new_index[ui],
            parent_from_joint: pose(&j.origin),
            axis,
            lower,
            upper,
            effort,
            velocity,
            actuated,
        });
    }
    let actuated = urdf_actuated.map(|ji| joint_new_index[ji]);

    // Links: inertials (rpy applied), contacts on the feet.
    let feet_urdf = [Side::Left, Side::Right].map(|s| {
        link_by_name[robot.joints[urdf_actuated[LegJoint::AnkleRoll.index(s)]]
            .child
            .link
            .as_str()]
    });
    let mut walking = vec![false; robot.links.len()];
    walking[roots[0]] = true;
    for &ji in &urdf_actuated {
        walking[link_by_name[robot.joints[ji].child.link.as_str()]] = true;
    }
    let mut links = Vec::with_capacity(order.len());
    for &ui in &order {
        let l = &robot.links[ui];
        let inr = &l.inertial;
        let i = &inr.inertia;
        let local = Matrix3::new(
            i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
        );
        let missing = inr.mass.value == 0.0 && local.iter().all(|v| *v == 0.0);
        let err = |message: String| ModelError::Inertial {
            source_name: src.to_string(),
            link: l.name.clone(),
            message,
        };
        if walking[ui] && missing {
            return Err(err(
                "has no <inertial>: every link of the trunk and legs needs mass and inertia".into(),
            ));
        }
        let mass = inr.mass.value;
        if !mass.is_finite() || mass < 0.0 || (walking[ui] && mass <= 0.0) {
            return Err(err(format!(
                "<mass value> must be positive (kg), got {mass}"
            )));
        }
        if !missing && !positive_definite(&local) {
            return Err(err(format!(
                "<inertia> must be symmetric positive definite (kg·m²), got ixx {} iyy {} izz {} ixy {} ixz {} iyz {}",
                i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz
            )));
        }
        if !missing && let Some((a, b, c)) = triangle_violation(&local) {
            return Err(err(format!(
                "<inertia> is not that of a rigid body: its principal moments {a:.6e}, {b:.6e} and {c:.6e} kg·m² break the triangle inequality (each must be at most the sum of the other two), got ixx {} iyy {} izz {} ixy {} ixz {} iyz {}",
                i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz
            )));
        }
        let rot =
            Rotation3::from_euler_angles(inr.origin.rpy[0], inr.origin.rpy[1], inr.origin.rpy[2]);
        let inertia = rot.matrix() * local * rot.matrix().transpose();
        let com = Vector3::new(inr.origin.xyz[0], inr.origin.xyz[1], inr.origin.xyz[2]);
        let mut contacts = Vec::new();
        if feet_urdf.contains(&ui) {
            for (ci, c) in l.collision.iter().enumerate() {
                match c.geometry {
                    urdf_rs::Geometry::Sphere { radius } if radius > 0.0 && radius.is_finite() => {
                        contacts.push(ContactSphere {
                            name: c
                                .name
                                .clone()
                                .unwrap_or_else(|| format!("{}_sphere{ci}", l.name)),
                            center: Vector3::new(c.origin.xyz[0], c.origin.xyz[1], c.origin.xyz[2]),
                            radius,
                        })
                    }
                    _ => {
                        return Err(ModelError::Sole {
                            source_name: src.to_string(),
                            link: l.name.clone(),
                            message: format!(
                                "collision {ci} is not a sphere of positive radius: gaitlab reads the sole contact as <collision> spheres"
                            ),
                        });
                    }
                }
            }
            if contacts.len() < 3 {
                return Err(ModelError::Sole {
                    source_name: src.to_string(),
                    link: l.name.clone(),
                    message: format!(
                        "has {} sole contact spheres; at least 3 (4 corners recommended) are needed",
                        contacts.len()
                    ),
                });
            }
        }
        links.push(Link {
            name: l.name.clone(),
            parent_joint: parent_joint[ui].map(|ji| joint_new_index[ji]),
            mass,
            com,
            inertia,
            contacts,
        });
    }
    let feet = feet_urdf.map(|u| new_index[u]);
    let mut legs = [LegGeometry::default(); 2];
    let mut soles = [SoleGeometry {
        l_an: 0.0,
        l_ab: 0.0,
        l_af: 0.0,
        half_width: 0.0,
        edge_radius: 0.0,
        y_center: 0.0,
    }; 2];
    for side in Side::BOTH {
        legs[side.index()] = leg_geometry(&joints, &actuated, side, src)?;
        soles[side.index()] = sole_geometry(&links[feet[side.index()]]);
    }
    Ok(RobotModel {
        name: robot.name.clone(),
        source_name: src.to_string(),
        urdf: text.to_string(),
        links,
        joints,
        actuated,
        feet,
        legs,
        soles,
    })
}

/// The principal moments (ascending) of a positive definite inertia whose largest exceeds the
/// sum of the other two — no mass distribution has such an inertia (I_c = ∫(x² + y²) dm ≤
/// ∫(y² + z²) + (x² + z²) dm = I_a + I_b) — or `None` (equality, a flat body, is allowed to a
/// relative 1e-9).
fn triangle_violation(m: &Matrix3<f64>) -> Option<(f64, f64, f64)> {
    let mut e: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
    e.sort_by(f64::total_cmp);
    let (a, b, c) = (e[0], e[1], e[2]);
    (c > (a + b) * (1.0 + 1e-9)).then_some((a, b, c))
}

fn positive_definite(m: &Matrix3<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
        && m[(0, 0)] > 0.0
        && m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)] > 0.0
        && m.determinant() > 0.0
}

/// Checks the structure the analytic IK relies on and measures the leg.
fn leg_geometry(
    joints: &[Joint],
    actuated: &[usize; NUM_JOINTS],
    side: Side,
    src: &str,
) -> Result<LegGeometry, ModelError> {
    let j = |lj: LegJoint| &joints[actuated[lj.index(side)]];
    let bad = |joint: &Joint, message: String| ModelError::LegGeometry {
        source_name: src.to_string(),
        joint: joint.name.clone(),
        message,
    };
    let chain = [
        (LegJoint::HipYaw, Vector3::z()),
        (LegJoint::HipRoll, Vector3::x()),
        (LegJoint::HipPitch, Vector3::y()),
        (LegJoint::Knee, Vector3::y()),
        (LegJoint::AnklePitch, Vector3::y()),
        (LegJoint::AnkleRoll, Vector3::x()),
    ];
    for (k, (lj, axis)) in chain.iter().enumerate() {
        let jt = j(*lj);
        if (jt.axis.into_inner() - axis).norm() > GEOM_TOL {
            return Err(bad(
                jt,
                format!(
                    "axis must be {:?} for the analytic leg IK, got {:?}",
                    axis.as_slice(),
                    jt.axis.as_slice()
                ),
            ));
        }
        if jt.parent_from_joint.rotation.angle() > GEOM_TOL {
            return Err(bad(
                jt,
                "origin rpy must be zero for the analytic leg IK".into(),
            ));
        }
        if k > 0 && jt.parent != j(chain[k - 1].0).child {
            return Err(bad(
                jt,
                format!(
                    "parent link must be the child of {}",
                    j(chain[k - 1].0).name
                ),
            ));
        }
        let t = jt.parent_from_joint.translation.vector;
        let ok = match lj {
            LegJoint::HipYaw => true,
            LegJoint::Knee | LegJoint::AnklePitch => {
                t.x.abs() < GEOM_TOL && t.y.abs() < GEOM_TOL && t.z < 0.0
            }
            _ => t.norm() < GEOM_TOL,
        };
        if !ok {
            return Err(bad(
                jt,
                "origin xyz must be 0 (hip and ankle axes meet in one point) or straight down (0 0 -l) for knee and ankle pitch".into(),
            ));
        }
    }
    if j(LegJoint::HipYaw).parent != RobotModel::ROOT {
        return Err(bad(
            j(LegJoint::HipYaw),
            "parent must be the root link (trunk)".into(),
        ));
    }
    Ok(LegGeometry {
        hip_offset: j(LegJoint::HipYaw).parent_from_joint.translation.vector,
        thigh: -j(LegJoint::Knee).parent_from_joint.translation.vector.z,
        shin: -j(LegJoint::AnklePitch)
            .parent_from_joint
            .translation
            .vector
            .z,
    })
}

fn sole_geometry(foot: &Link) -> SoleGeometry {
    let c = &foot.contacts;
    let lowest = c
        .iter()
        .map(|s| s.center.z - s.radius)
        .fold(f64::INFINITY, f64::min);
    let xmax = c
        .iter()
        .map(|s| s.center.x)
        .fold(f64::NEG_INFINITY, f64::max);
    let xmin = c.iter().map(|s| s.center.x).fold(f64::INFINITY, f64::min);
    let ymax = c
        .iter()
        .map(|s| s.center.y)
        .fold(f64::NEG_INFINITY, f64::max);
    let ymin = c.iter().map(|s| s.center.y).fold(f64::INFINITY, f64::min);
    SoleGeometry {
        l_an: -lowest,
        l_ab: -xmin,
        l_af: xmax,
        half_width: 0.5 * (ymax - ymin),
        y_center: 0.5 * (ymax + ymin),
        // The spheres at the lowest level are the ones the sole stands and pivots on.
        edge_radius: c
            .iter()
            .filter(|s| (s.center.z - s.radius - lowest).abs() < 1e-9)
            .map(|s| s.radius)
            .fold(0.0, f64::max),
    }
}
