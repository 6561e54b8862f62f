use model::{IkError, RobotModel, Side};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;

fn model() -> &'static RobotModel {
    static M: std::sync::OnceLock<RobotModel> = std::sync::OnceLock::new();
    M.get_or_init(RobotModel::default_biped)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// FK(IK(target)) = target for targets made by FK of random in-limit angles.
    #[test]
    fn fk_ik_round_trip(
        left in any::<bool>(),
        yaw in -0.5f64..0.5, roll in -0.4f64..0.4, pitch in -1.5f64..0.6,
        knee in 0.05f64..2.3, ap in -1.0f64..1.0, ar in -0.4f64..0.4,
    ) {
        let m = model();
        let side = if left { Side::Left } else { Side::Right };
        let mut q = [0.0; 12];
        let o = side.index() * 6;
        q[o..o + 6].copy_from_slice(&[yaw, roll, pitch, knee, ap, ar]);
        let poses = m.forward_kinematics(&Isometry3::identity(), &q);
        let target = poses[m.feet[side.index()]];
        // Which side of the foot frame the hip is on decides the ankle branch (a foot pitched
        // past the leg's line, as at a steep toe-off, puts it on the −z side).
        let r = target.inverse_transform_vector(&(m.legs[side.index()].hip_offset - target.translation.vector));
        let sol = m.leg_ik_unlimited(side, &target).expect("reachable");
        let mut q2 = [0.0; 12];
        q2[o..o + 6].copy_from_slice(&sol);
        let back = m.forward_kinematics(&Isometry3::identity(), &q2)[m.feet[side.index()]];
        let dp = (back.translation.vector - target.translation.vector).norm();
        let dr = back.rotation.angle_to(&target.rotation);
        prop_assert!(dp < 1e-9 && dr < 1e-9, "dp {dp} dr {dr} q {:?} sol {:?}", &q[o..o + 6], sol);
        // With the hip on the +z side and the knee bent the solution is unique: the angles
        // themselves come back.
        for k in (0..6).filter(|_| r.z > 0.0) {
            prop_assert!((sol[k] - q[o + k]).abs() < 1e-7, "joint {k}: {} vs {}", sol[k], q[o + k]);
        }
    }
}

#[test]
fn out_of_reach_reports_distance() {
    let m = model();
    let target = Isometry3::from_parts(
        Translation3::new(0.0, 0.09, -0.65),
        UnitQuaternion::identity(),
    );
    match m.leg_ik(Side::Left, &target) {
        Err(IkError::OutOfReach {
            distance_m,
            reach_m,
            side,
        }) => {
            assert_eq!(side, Side::Left);
            assert!((distance_m - 0.65).abs() < 1e-12 && (reach_m - 0.6).abs() < 1e-12);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn joint_limit_reports_the_joint() {
    let m = model();
    // A foot turned 1 rad in yaw exceeds the ±0.6 rad hip-yaw limit.
    let target = Isometry3::from_parts(
        Translation3::new(0.0, -0.09, -0.55),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 1.0),
    );
    match m.leg_ik(Side::Right, &target) {
        Err(IkError::JointLimit {
            joint,
            angle_rad,
            upper,
            ..
        }) => {
            assert_eq!(joint, "r_hip_yaw");
            assert!((angle_rad - 1.0).abs() < 1e-9 && upper == 0.6);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn crouch_is_symmetric() {
    let m = model();
    // Feet under the hips, 0.55 m below: knee bent, pitch hip and ankle share the bend.
    for side in Side::BOTH {
        let y = m.legs[side.index()].hip_offset.y;
        let t = Isometry3::from_parts(Translation3::new(0.0, y, -0.55), UnitQuaternion::identity());
        let q = m.leg_ik(side, &t).unwrap();
        let knee = ((0.55f64 * 0.55 - 0.18) / 0.18).acos();
        assert!((q[3] - knee).abs() < 1e-12);
        assert!(
            (q[2] + knee / 2.0).abs() < 1e-12 && (q[4] + knee / 2.0).abs() < 1e-12,
            "{q:?}"
        );
        assert!(q[0].abs() < 1e-12 && q[1].abs() < 1e-12 && q[5].abs() < 1e-12);
    }
}
