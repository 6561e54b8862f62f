//! The planned whole body at one instant: trunk and foot poses from the hip and foot
//! trajectories, joint angles from the model's analytic leg IK, link frames from that IK
//! ([`Kin::frames`]) or by forward kinematics, and the support polygon of the feet touching the
//! ground.

use model::{IkError, LegArcs, LegFrames, LegJoint, RobotModel, Side, Terrain};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::foot::{Contact, FootState, FootTrajectory};
use crate::hip::{HipTrajectory, Motion3};
use crate::zmp::{LinkFrame, link_frames};

/// Hip and foot states at one instant.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyState {
    pub(crate) hip: Motion3,
    pub(crate) feet: [FootState; 2],
}

/// Anything that yields the hip motion at a time (whole-walk or steady-only).
pub(crate) trait HipSource {
    fn hip_at(&self, t: f64) -> Motion3;
}

impl HipSource for HipTrajectory {
    fn hip_at(&self, t: f64) -> Motion3 {
        self.eval(t)
    }
}

/// Steady hip plus the ground offset being zero (used by the search window).
impl HipSource for crate::hip::SteadyHip {
    fn hip_at(&self, t: f64) -> Motion3 {
        self.eval(t)
    }
}

pub(crate) fn body_at(hip: &impl HipSource, feet: &[FootTrajectory; 2], t: f64) -> BodyState {
    BodyState {
        hip: hip.hip_at(t),
        feet: [feet[0].eval(t), feet[1].eval(t)],
    }
}

/// Sole contact spheres of a foot (centre in the foot frame, radius), and which form the toe
/// and heel edges.
#[derive(Debug, Clone)]
pub(crate) struct SoleSpheres {
    pub(crate) all: Vec<(Vector3<f64>, f64)>,
    pub(crate) is_toe: Vec<bool>,
    pub(crate) is_heel: Vec<bool>,
}

impl SoleSpheres {
    pub(crate) fn new(model: &RobotModel, side: Side) -> Self {
        let c = &model.links[model.feet[side.index()]].contacts;
        let all: Vec<(Vector3<f64>, f64)> = c.iter().map(|s| (s.center, s.radius)).collect();
        let xmax = all.iter().map(|s| s.0.x).fold(f64::NEG_INFINITY, f64::max);
        let xmin = all.iter().map(|s| s.0.x).fold(f64::INFINITY, f64::min);
        let is_toe = all.iter().map(|s| s.0.x > xmax - 1e-9).collect();
        let is_heel = all.iter().map(|s| s.0.x < xmin + 1e-9).collect();
        SoleSpheres {
            all,
            is_toe,
            is_heel,
        }
    }
}

/// Safety margin of the search's IK from the joint limits, rad (the search and the phase
/// tuning sample coarser than the final check, so their optimum keeps this far from a limit).
pub(crate) const IK_SLACK_RAD: f64 = 0.02;
/// Safety margin of the search's IK from the stretched leg, m.
pub(crate) const IK_SLACK_M: f64 = 0.005;

/// Poses, joint angles and frames of the planned body, and its ground contacts.
#[derive(Debug, Clone)]
pub(crate) struct Kin<'m> {
    pub(crate) model: &'m RobotModel,
    pub(crate) terrain: &'m Terrain,
    pub(crate) tolerance: f64,
    /// Safety margin of the IK (rad from joint limits, m from full stretch); zero = exact
    /// ([`Kin::with_slack`]).
    slack: (f64, f64),
    /// Owned by a one-off `Kin`, borrowed from a [`crate::WalkingPattern`] when sampling.
    pub(crate) spheres: std::borrow::Cow<'m, [SoleSpheres; 2]>,
    trunk_com: Vector3<f64>,
    /// The child link of each leg joint, when [`Kin::frames`] may take the link frames from the
    /// closed-form IK ([`RobotModel::leg_ik_frames`]): the model's legs are exactly what it
    /// assumes and it has no link beyond the trunk and the twelve leg links.
    leg_links: Option<[[usize; 6]; 2]>,
    /// The joint limits `slack` leaves, as arcs for [`RobotModel::leg_links_within`] (with
    /// `leg_links`; `None` for limits it cannot take).
    arcs: Option<[LegArcs; 2]>,
}

impl<'m> Kin<'m> {
    pub(crate) fn new(model: &'m RobotModel, terrain: &'m Terrain, tolerance: f64) -> Self {
        Kin {
            model,
            terrain,
            tolerance,
            slack: (0.0, 0.0),
            spheres: std::borrow::Cow::Owned(Self::sole_spheres(model)),
            trunk_com: model.links[RobotModel::ROOT].com,
            leg_links: Self::closed_form_links(model),
            arcs: None,
        }
        .with_slack((0.0, 0.0))
    }

    /// This `Kin` with the IK's safety margin `slack` (rad from the joint limits, m from full
    /// stretch; zero = exact).
    pub(crate) fn with_slack(mut self, slack: (f64, f64)) -> Self {
        self.slack = slack;
        let arcs = Side::BOTH.map(|side| self.model.leg_limit_arcs(side, self.shrink()));
        self.arcs = match arcs {
            [Some(l), Some(r)] if self.leg_links.is_some() => Some([l, r]),
            _ => None,
        };
        self
    }

    fn closed_form_links(model: &RobotModel) -> Option<[[usize; 6]; 2]> {
        (model.leg_frames_exact() && model.links.len() == 1 + model::NUM_JOINTS).then(|| {
            Side::BOTH.map(|side| {
                std::array::from_fn(|k| model.joints[model.actuated[side.index() * 6 + k]].child)
            })
        })
    }

    /// The two feet's sole spheres of `model`.
    pub(crate) fn sole_spheres(model: &RobotModel) -> [SoleSpheres; 2] {
        [
            SoleSpheres::new(model, Side::Left),
            SoleSpheres::new(model, Side::Right),
        ]
    }

    /// As [`Kin::new`] with sole spheres computed once (no allocation), for sampling a pattern,
    /// whose link poses come from the forward kinematics: its [`Kin::frames`] is the forward
    /// kinematics' too (no check of the legs for the closed-form frames, no limit arcs, which
    /// would cost every sample more than they save).
    pub(crate) fn with_spheres(
        model: &'m RobotModel,
        terrain: &'m Terrain,
        tolerance: f64,
        spheres: &'m [SoleSpheres; 2],
    ) -> Self {
        Kin {
            model,
            terrain,
            tolerance,
            slack: (0.0, 0.0),
            spheres: std::borrow::Cow::Borrowed(spheres),
            trunk_com: model.links[RobotModel::ROOT].com,
            leg_links: None,
            arcs: None,
        }
    }

    /// Upright trunk whose mass centre is at the hip point.
    pub(crate) fn world_from_trunk(&self, b: &BodyState) -> Isometry3<f64> {
        let p = Vector3::new(b.hip[0][0], b.hip[1][0], b.hip[2][0]) - self.trunk_com;
        Isometry3::from_parts(Translation3::from(p), UnitQuaternion::identity())
    }

    /// Foot frame (origin at the ankle centre); URDF pitch is −θ_a.
    pub(crate) fn world_from_foot(f: &FootState) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(f.x[0], f.y, f.z[0]),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -f.theta[0]),
        )
    }

    /// Joint angles of both legs; the error names the leg.
    pub(crate) fn ik(&self, b: &BodyState) -> Result<[f64; 12], (Side, IkError)> {
        let trunk_inv = self.world_from_trunk(b).inverse();
        let mut q = [0.0; 12];
        for side in Side::BOTH {
            let tf = trunk_inv * Self::world_from_foot(&b.feet[side.index()]);
            let qs = self
                .checked_leg(side, &tf, || self.model.leg_ik_unlimited(side, &tf))
                .map_err(|e| (side, e))?;
            let i0 = LegJoint::HipYaw.index(side);
            q[i0..i0 + 6].copy_from_slice(&qs);
        }
        Ok(q)
    }

    /// The mass centre and orientation of every link of the body at `b` (indexed like the
    /// model's links), with the feasibility of [`Kin::ik`] (the same decisions, the same
    /// errors). On a model the closed form fits, the leg frames come with the IK: from
    /// [`RobotModel::leg_links_within`] for a leg certainly inside its limits (no angles), else
    /// from [`RobotModel::leg_ik_frames`] with the angle checks, which decide and name any
    /// error (both agree with the forward kinematics to rounding, tests check 1e-12);
    /// otherwise by forward kinematics into `poses`. After an error `out` holds no meaningful
    /// frames.
    pub(crate) fn frames(
        &self,
        b: &BodyState,
        poses: &mut Vec<Isometry3<f64>>,
        out: &mut Vec<LinkFrame>,
    ) -> Result<(), (Side, IkError)> {
        let wt = self.world_from_trunk(b);
        let Some(leg_links) = &self.leg_links else {
            let q = self.ik(b)?;
            poses.resize(self.model.links.len(), wt);
            self.model.forward_kinematics_into(&wt, &q, poses);
            link_frames(self.model, poses, out);
            return Ok(());
        };
        let trunk_inv = wt.inverse();
        let p = wt.translation.vector;
        let links = &self.model.links;
        out.clear();
        out.resize(
            links.len(),
            LinkFrame {
                com: p + links[RobotModel::ROOT].com,
                rot: UnitQuaternion::identity(),
            },
        );
        let mut leg = LegFrames::default();
        for side in Side::BOTH {
            let tf = trunk_inv * Self::world_from_foot(&b.feet[side.index()]);
            // A leg certainly inside the limits takes the frames without the angles; any
            // other, the closed form with its checks, which decide and name the error.
            let fast = match &self.arcs {
                Some(arcs) => {
                    (self.shrink().is_none() || self.slack_reach(side, &tf).is_ok())
                        && self.model.leg_links_within(
                            side,
                            &tf,
                            &arcs[side.index()],
                            &mut leg.links,
                        )
                }
                None => false,
            };
            if !fast {
                self.checked_leg(side, &tf, || {
                    self.model
                        .leg_ik_frames(side, &tf, &mut leg)
                        .map(|()| leg.q)
                })
                .map_err(|e| (side, e))?;
            }
            // The trunk is upright: the trunk frame's axes are the world's.
            for ((&li, r), o) in leg_links[side.index()]
                .iter()
                .zip(&leg.links.rot)
                .zip(&leg.links.origin)
            {
                out[li] = LinkFrame {
                    com: p + o + r * links[li].com,
                    rot: UnitQuaternion::from_rotation_matrix(
                        &nalgebra::Rotation3::from_matrix_unchecked(*r),
                    ),
                };
            }
        }
        Ok(())
    }

    /// The limits this `Kin` checks, for [`RobotModel::check_leg_limits`]: `leg_ik`'s when
    /// exact, else shrunk by `slack.0`.
    fn shrink(&self) -> Option<f64> {
        (self.slack != (0.0, 0.0)).then_some(self.slack.0)
    }

    /// One leg's closed form `solve` (returning its angles) with this `Kin`'s checks: exact, the
    /// joint limits of [`RobotModel::leg_ik`]; with slack, the shrunk reach before and the
    /// shrunk limits after.
    fn checked_leg(
        &self,
        side: Side,
        tf: &Isometry3<f64>,
        solve: impl FnOnce() -> Result<[f64; 6], IkError>,
    ) -> Result<[f64; 6], IkError> {
        if self.shrink().is_some() {
            self.slack_reach(side, tf)?;
        }
        let q = solve()?;
        self.model.check_leg_limits(side, &q, self.shrink())?;
        Ok(q)
    }

    /// The search's reach check: the hip centre within `slack.1` of the stretched leg.
    fn slack_reach(&self, side: Side, tf: &Isometry3<f64>) -> Result<(), IkError> {
        let leg = &self.model.legs[side.index()];
        let c = (leg.hip_offset - tf.translation.vector).norm();
        let reach = leg.reach() - self.slack.1;
        if c > reach {
            return Err(IkError::OutOfReach {
                side,
                distance_m: c,
                reach_m: reach,
            });
        }
        Ok(())
    }

    /// Bit mask of the touching sole spheres (bit 4 side + sphere) and the lowest points.
    pub(crate) fn touching(
        &self,
        feet: &[FootState; 2],
        mut visit: impl FnMut(usize, [f64; 3]),
    ) -> u32 {
        let mut mask = 0;
        for side in Side::BOTH {
            mask |= self.foot_touching(side, &feet[side.index()], &mut visit);
        }
        mask
    }

    /// The contact state of each foot of [`Kin::contact_points`], without the points.
    pub(crate) fn contacts(&self, feet: &[FootState; 2]) -> [Contact; 2] {
        self.classify(self.touching(feet, |_, _| {}))
    }

    /// Each foot's contact state from the mask of its touching sole spheres.
    pub(crate) fn classify(&self, mask: u32) -> [Contact; 2] {
        let contact = |side: Side| {
            let sp = &self.spheres[side.index()];
            let m = (mask >> (4 * side.index())) & 0xf;
            let set = |v: &Vec<bool>| {
                v.iter()
                    .enumerate()
                    .fold(0u32, |acc, (k, &on)| if on { acc | 1 << k } else { acc })
            };
            if m == 0 {
                Contact::Air
            } else if m == set(&sp.is_toe) {
                Contact::Toe
            } else if m == set(&sp.is_heel) {
                Contact::Heel
            } else {
                Contact::Flat
            }
        };
        [contact(Side::Left), contact(Side::Right)]
    }

    /// [`Kin::touching`] for one foot: its bits (4 side + sphere) of the mask.
    fn foot_touching(
        &self,
        side: Side,
        f: &FootState,
        mut visit: impl FnMut(usize, [f64; 3]),
    ) -> u32 {
        let mut mask = 0;
        if f.contact == Contact::Air {
            return mask;
        }
        let pose = Self::world_from_foot(f);
        for (k, (c, r)) in self.spheres[side.index()].all.iter().enumerate() {
            let w = pose * Point3::from(*c);
            let low = [w.x, w.y, w.z - r];
            if low[2] - self.terrain.height(low[0], low[1]) <= self.tolerance {
                mask |= 1 << (4 * side.index() + k);
                visit(side.index(), low);
            }
        }
        mask
    }

    /// Ground contact points: the lowest points of the sole spheres within the tolerance of
    /// the ground (feet planned in the air excluded). Returns their mean height and the
    /// contact state of each foot.
    pub(crate) fn contact_points(
        &self,
        b: &BodyState,
        out: &mut Vec<[f64; 2]>,
    ) -> (f64, [Contact; 2]) {
        out.clear();
        let mut zsum = 0.0;
        let mask = self.touching(&b.feet, |_, p| {
            out.push([p[0], p[1]]);
            zsum += p[2];
        });
        let z = if out.is_empty() {
            0.0
        } else {
            zsum / out.len() as f64
        };
        (z, self.classify(mask))
    }
}

/// The instants in `[t0, t1]` where the support polygon is smallest around a change of the
/// contacts: just after a sole sphere stops touching the ground (lift-off) and just before one
/// starts to (landing; the front toe coming down after a heel strike). Between the samples of a
/// regular grid the margin can dip at either, and both the search and the whole-walk check
/// must see the dip. Contacts depend on the feet only; each swing's lift-off window
/// `[kT_c, kT_c + T_d + 0.1 s]` and landing window `[(k+1)T_c − 0.1 s, (k+1)T_c + T_d]` are
/// scanned at 1 ms and each change refined by bisection to 1 µs.
pub(crate) fn contact_changes(
    kin: &Kin<'_>,
    feet: &[FootTrajectory; 2],
    t0: f64,
    t1: f64,
) -> Vec<f64> {
    // A foot planned in the air touches nothing (as in `foot_touching`): its state is not
    // needed (the scan's windows reach 0.1 s into the swing).
    let mask = |side: usize, t: f64| {
        if feet[side].contact_at(t) == Contact::Air {
            0
        } else {
            kin.foot_touching(Side::BOTH[side], &feet[side].eval(t), |_, _| {})
        }
    };
    let mut out = Vec::new();
    for (side, foot) in feet.iter().enumerate() {
        for s in &foot.swings {
            let windows = [(s.t0, s.knots[1] + 0.1), (s.knots[3] - 0.1, s.knots[4])];
            for (a, b) in windows {
                let (a, b) = (a.max(t0), b.min(t1));
                if b <= a {
                    continue;
                }
                let n = ((b - a) / 1e-3).ceil() as usize;
                let mut prev = mask(side, a);
                for i in 1..=n {
                    let t = (a + i as f64 * 1e-3).min(b);
                    let m = mask(side, t);
                    // A contact lost: the first instant without it; gained: the last without.
                    for (change, lost) in [(prev & !m, true), (m & !prev, false)] {
                        if change == 0 {
                            continue;
                        }
                        let (mut lo, mut hi) = (t - 1e-3, t);
                        while hi - lo > 1e-6 {
                            let mid = 0.5 * (lo + hi);
                            if mask(side, mid) & change == prev & change {
                                lo = mid;
                            } else {
                                hi = mid;
                            }
                        }
                        out.push(if lost { hi } else { lo });
                    }
                    prev = m;
                }
            }
        }
    }
    out.sort_by(f64::total_cmp);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::GaitParams;
    use crate::pattern::Planner;

    /// [`Kin::frames`] by the closed form gives the forward kinematics' frames (1e-12 m, 1e-12
    /// in the quaternion, up to its sign) and the same IK errors, exact and with the search's
    /// slack, over the default plan's bodies and bodies raised out of reach.
    #[test]
    fn closed_form_frames_are_the_forward_kinematics_frames() {
        let model = RobotModel::default_biped();
        let terrain = Terrain::flat();
        let gait = GaitParams::for_model(&model);
        let pattern = Planner::plan(&model, &gait, &terrain).expect("the default plan");
        let (mut poses, mut a, mut b) = (Vec::new(), Vec::new(), Vec::new());
        let (mut compared, mut out_of_reach, mut at_limit) = (0, 0, 0);
        for slack in [(0.0, 0.0), (IK_SLACK_RAD, IK_SLACK_M)] {
            let fast = Kin::new(&model, &terrain, gait.contact_tolerance).with_slack(slack);
            assert!(fast.leg_links.is_some() && fast.arcs.is_some());
            let mut reference = fast.clone();
            (reference.leg_links, reference.arcs) = (None, None);
            for i in 0..=2000 {
                let t = pattern.duration() * i as f64 / 2000.0;
                let mut body = pattern.body(t);
                // Of every five bodies one raised by up to 15 cm (some out of reach), one moved
                // sideways and one lowered and moved forward or back (some past a limit).
                let u = (i % 9) as f64 / 4.0 - 1.0;
                match i % 5 {
                    0 => body.hip[2][0] += 0.15 * (i % 7) as f64 / 6.0,
                    1 => body.hip[1][0] += 0.3 * u,
                    2 => {
                        body.hip[2][0] -= 0.1;
                        body.hip[0][0] += 0.3 * u;
                    }
                    _ => {}
                }
                let ra = fast.frames(&body, &mut poses, &mut a);
                let rb = reference.frames(&body, &mut poses, &mut b);
                assert_eq!(ra, rb, "t = {t}");
                match &ra {
                    Err((_, IkError::OutOfReach { .. })) => out_of_reach += 1,
                    Err((_, IkError::JointLimit { .. })) => at_limit += 1,
                    Err(e) => panic!("unexpected {e:?}"),
                    Ok(()) => compared += 1,
                }
                if ra.is_err() {
                    continue;
                }
                assert_eq!(a.len(), model.links.len());
                assert_eq!(b.len(), model.links.len());
                for (fa, fb) in a.iter().zip(&b) {
                    let dq = (fa.rot.coords - fb.rot.coords)
                        .abs()
                        .max()
                        .min((fa.rot.coords + fb.rot.coords).abs().max());
                    assert!(
                        (fa.com - fb.com).abs().max() < 1e-12 && dq < 1e-12,
                        "t = {t}: {fa:?} vs {fb:?}"
                    );
                }
            }
        }
        assert!(
            compared > 2000 && out_of_reach > 100 && at_limit > 40,
            "{compared} compared, {out_of_reach} out of reach, {at_limit} at a limit"
        );
    }

    /// A model the closed form does not fit exactly, or one with a link beyond the legs, is
    /// evaluated by the forward kinematics.
    #[test]
    fn other_models_take_the_forward_kinematics() {
        let model = RobotModel::default_biped();
        let terrain = Terrain::flat();
        assert!(Kin::new(&model, &terrain, 1e-3).leg_links.is_some());
        let mut tilted = model.clone();
        let knee = tilted.actuated[3];
        tilted.joints[knee].axis = nalgebra::Unit::new_normalize(Vector3::new(1e-10, 1.0, 0.0));
        assert!(Kin::new(&tilted, &terrain, 1e-3).leg_links.is_none());
        let mut extra = model.clone();
        extra.links.push(extra.links[RobotModel::ROOT].clone());
        assert!(Kin::new(&extra, &terrain, 1e-3).leg_links.is_none());
    }
}
