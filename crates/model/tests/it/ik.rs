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

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// The closed form's own link frames are the forward kinematics' of its angles (to 1e-12,
    /// rounding), and its angles are `leg_ik_unlimited`'s to the bit (both take them from one
    /// closed form; that those bits are the earlier releases' is pinned by the golden digest of
    /// the logged default walk, whose joint angles come from `leg_ik`); random targets on both
    /// ankle branches.
    #[test]
    fn closed_form_frames_are_the_forward_kinematics(
        left in any::<bool>(),
        yaw in -0.5f64..0.5, roll in -0.4f64..0.4, pitch in -1.5f64..0.6,
        knee in 0.0f64..2.3, ap in -1.0f64..1.0, ar in -0.4f64..0.4,
    ) {
        let m = model();
        prop_assert!(m.leg_frames_exact());
        let side = if left { Side::Left } else { Side::Right };
        let o = side.index() * 6;
        let mut q = [0.0; 12];
        q[o..o + 6].copy_from_slice(&[yaw, roll, pitch, knee, ap, ar]);
        let target = m.forward_kinematics(&Isometry3::identity(), &q)[m.feet[side.index()]];
        let sol = match m.leg_ik_unlimited(side, &target) {
            Ok(sol) => sol,
            Err(e) => {
                // A stretched leg can round out of reach; then the frames say the same.
                let mut f = model::LegFrames::default();
                prop_assert_eq!(m.leg_ik_frames(side, &target, &mut f), Err(e));
                return Ok(());
            }
        };
        let mut f = model::LegFrames::default();
        m.leg_ik_frames(side, &target, &mut f).expect("the same reach");
        prop_assert_eq!(f.q.map(f64::to_bits), sol.map(f64::to_bits));
        q[o..o + 6].copy_from_slice(&sol);
        let poses = m.forward_kinematics(&Isometry3::identity(), &q);
        for k in 0..6 {
            let li = m.joints[m.actuated[o + k]].child;
            let dr = (f.links.rot[k] - poses[li].rotation.to_rotation_matrix().into_inner()).abs().max();
            let dp = (f.links.origin[k] - poses[li].translation.vector).abs().max();
            prop_assert!(dr < 1e-12 && dp < 1e-12, "link {k}: rotation {dr:e}, origin {dp:e} m");
        }
    }
}

/// Counts of `leg_links_within`'s answers in the property below: accepted, left to the closed
/// form while it accepts (near a limit, an ankle pitch near ±π/2), refused by both.
static ANSWERS: [std::sync::atomic::AtomicUsize; 3] =
    [const { std::sync::atomic::AtomicUsize::new(0) }; 3];

proptest! {
    #![proptest_config(ProptestConfig { cases: 4000, ..ProptestConfig::default() })]

    /// Where `leg_links_within` accepts a leg, the closed form with its angles accepts it too,
    /// each angle at least half of [`model::ARC_BAND`] inside its interval, with the exact
    /// limits and with shrunk ones, and the frames agree to 1e-12. Random legs on both ankle
    /// branches; in two thirds of them one joint is put within 1e-8 rad of a limit, inside or
    /// outside; some out of reach. Run by the test below, which counts the answers.
    fn angle_free_frames_accept_only_what_the_closed_form_accepts(
        left in any::<bool>(),
        yaw in -0.7f64..0.7, roll in -0.7f64..0.7, pitch in -2.3f64..1.1,
        knee in 0.0f64..2.7, ap in -1.8f64..1.8, ar in -0.7f64..0.7,
        pinned in 0usize..9, at_upper in any::<bool>(), inside in -1e-8f64..1e-8,
        stretch in prop_oneof![3 => Just(0.0), 1 => 0.0f64..0.01],
        shrunk in any::<bool>(),
    ) {
        let m = model();
        let side = if left { Side::Left } else { Side::Right };
        let o = side.index() * 6;
        let shrink = shrunk.then_some(0.02);
        // The intervals the closed form's angles are checked against.
        let limits: [(f64, f64); 6] =
            std::array::from_fn(|k| m.leg_limit_interval(side, k, shrink));
        let mut leg = [yaw, roll, pitch, knee, ap, ar];
        if pinned < 6 {
            let (lo, hi) = limits[pinned];
            leg[pinned] = if at_upper { hi - inside } else { lo + inside };
        }
        let mut q = [0.0; 12];
        q[o..o + 6].copy_from_slice(&leg);
        let mut target = m.forward_kinematics(&Isometry3::identity(), &q)[m.feet[side.index()]];
        target.translation.vector.z -= stretch;
        let arcs = m.leg_limit_arcs(side, shrink).expect("the biped's limits are arcs");
        let mut links = model::LegLinks::default();
        let fast = m.leg_links_within(side, &target, &arcs, &mut links);
        let mut f = model::LegFrames::default();
        let exact = m.leg_ik_frames(side, &target, &mut f).map(|()| {
            (0..6).all(|k| limits[k].0 <= f.q[k] && f.q[k] <= limits[k].1)
        });
        // The limit check as `leg_ik` and the search's slack make it, on the same angles.
        if let Ok(within) = &exact {
            prop_assert_eq!(*within, m.check_leg_limits(side, &f.q, shrink).is_ok());
        }
        let answer = match (fast, exact == Ok(true)) {
            (true, true) => 0,
            (false, true) => 1,
            (false, false) => 2,
            (true, false) => {
                return Err(TestCaseError::fail(format!("accepted {leg:?} the closed form refuses: {exact:?}")));
            }
        };
        ANSWERS[answer].fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        if fast {
            let band = 0.5 * model::ARC_BAND;
            for (k, &(lo, hi)) in limits.iter().enumerate() {
                prop_assert!(lo + band <= f.q[k] && f.q[k] <= hi - band,
                    "joint {k} accepted at {} rad, within {band:e} of [{lo}, {hi}]", f.q[k]);
                let dr = (links.rot[k] - f.links.rot[k]).abs().max();
                let dp = (links.origin[k] - f.links.origin[k]).abs().max();
                prop_assert!(dr < 1e-12 && dp < 1e-12, "link {k}: rotation {dr:e}, origin {dp:e} m");
            }
        }
    }
}

/// The property above, whose cases cover every answer: accepted, left to the closed form,
/// refused (shares of all the cases run, so that `PROPTEST_CASES` may change their number).
#[test]
fn angle_free_frames_are_the_closed_forms_where_they_accept() {
    angle_free_frames_accept_only_what_the_closed_form_accepts();
    let n = ANSWERS
        .each_ref()
        .map(|a| a.load(std::sync::atomic::Ordering::Relaxed) as f64);
    let all: f64 = n.iter().sum();
    eprintln!("accepted, left to the closed form, refused: {n:?}");
    assert!(
        n[0] > 0.1 * all && n[1] > 0.01 * all && n[2] > 0.1 * all,
        "accepted, left, refused: {n:?}"
    );
}

/// The closed-form frames are claimed only for legs exactly as the closed form assumes: a joint
/// frame turned from its parent's, an axis off by the URDF check's own tolerance, a hip off the
/// trunk or a chain out of order is not.
#[test]
fn closed_form_frames_need_the_exact_leg() {
    let m = model();
    assert!(m.leg_frames_exact());
    let knee = m.actuated[3];
    let mut turned = m.clone();
    turned.joints[knee].parent_from_joint.rotation =
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 1e-10);
    assert!(!turned.leg_frames_exact());
    let mut tilted = m.clone();
    tilted.joints[knee].axis = nalgebra::Unit::new_normalize(Vector3::new(1e-10, 1.0, 0.0));
    assert!(!tilted.leg_frames_exact());
    // The hip yaw joint on another link than the trunk, and a chain out of order.
    let mut offroot = m.clone();
    let hip_yaw = m.actuated[0];
    offroot.joints[hip_yaw].parent = m.joints[m.actuated[6]].child;
    assert!(!offroot.leg_frames_exact());
    let mut unchained = m.clone();
    unchained.joints[knee].parent = m.joints[m.actuated[0]].child;
    assert!(!unchained.leg_frames_exact());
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
