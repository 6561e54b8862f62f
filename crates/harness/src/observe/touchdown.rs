//! Foot touchdowns and lift-offs. A touchdown: the speed at which the foot meets the ground
//! (the plan lands every foot at zero speed, so a touchdown speed is a tracking error of the
//! swing foot, and it is what makes the single-step torque spikes of a heel strike,
//! docs/actuator-sizing.md), the end of the sole that touched first and the foot's angle then.
//! A lift-off: the end of the sole that touched last and the foot's angle then. The paper's
//! foot lands heel first at q_f and leaves toe last at q_b (Section V).

use model::{RobotModel, Side};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use sim::SimState;

use super::{Events, Observer, Step};
use crate::error::HarnessError;

/// How long a foot must have been off the ground for its next contact to count as a
/// touchdown, s (a bounce or a sphere chattering at the edge of contact is not one).
pub const AIRBORNE_TIME: f64 = 0.02;

/// One touchdown.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Touchdown {
    /// Sim time of the first step with contact, s.
    pub t_s: f64,
    /// `"left"` or `"right"`.
    pub foot: String,
    /// Speed into the ground (along the ground normal) of the first touching sole sphere's
    /// contact point, at the start of the step in which it touched, m/s.
    pub normal_speed_m_s: f64,
    /// Speed of the same point along the ground, m/s.
    pub tangential_speed_m_s: f64,
    /// `"heel"` or `"toe"`: the end of the sole the first touching point is on (behind or
    /// ahead of the middle of the foot's sole points).
    pub first_point: String,
    /// θ_a, the foot's angle (paper sign, positive toe up: the angle of the sole's forward
    /// axis above the horizontal), at the step in which it touched, rad.
    pub foot_angle_rad: f64,
    /// The plan's θ_a for this foot at that instant, rad.
    pub planned_foot_angle_rad: f64,
}

/// One lift-off: the last step in which a foot touched before at least [`AIRBORNE_TIME`] in
/// the air.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Liftoff {
    /// Sim time of the last step with contact, s.
    pub t_s: f64,
    /// `"left"` or `"right"`.
    pub foot: String,
    /// `"heel"` or `"toe"`: the end of the sole the last touching point is on.
    pub last_point: String,
    /// θ_a at that step, rad (as [`Touchdown::foot_angle_rad`]).
    pub foot_angle_rad: f64,
    /// The plan's θ_a for this foot at that instant, rad.
    pub planned_foot_angle_rad: f64,
}

/// A foot's mass-centre position, mass-centre velocity and angular velocity, world frame.
type FootMotion = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

/// Watches the feet step by step and records each touchdown.
#[derive(Debug, Clone)]
pub struct TouchdownMeter {
    feet: [usize; 2],
    com_local: [Vector3<f64>; 2],
    /// Per foot: time since the foot last touched, s (None: touching now).
    air_since: [Option<f64>; 2],
    /// Per foot: (mass-centre position, mass-centre velocity, angular velocity) at the end of
    /// the previous step.
    prev: [Option<FootMotion>; 2],
    /// Per foot: the lift-off the previous step would be, if the foot still touched then.
    last_contact: [Option<LastContact>; 2],
    /// Per foot: a lift-off waiting for its airborne time.
    pending: [Option<LastContact>; 2],
    touchdowns: Vec<Touchdown>,
    liftoffs: Vec<Liftoff>,
}

/// θ_a of a foot link: the elevation of its forward (x) axis above the horizontal, rad
/// (positive toe up; the URDF pitch is −θ_a).
fn foot_angle(world_from_foot: &nalgebra::Isometry3<f64>) -> f64 {
    let x = world_from_foot.rotation * Vector3::x();
    x.z.atan2(x.x.hypot(x.y))
}

/// `"heel"` or `"toe"`: where `point` (world) lies along the foot of `side`, against the
/// middle of that foot's sole points.
fn sole_end(st: &SimState, side: Side, foot: usize, point: &Vector3<f64>) -> &'static str {
    let inv = st.world_from_link[foot].inverse();
    let (lo, hi) = st
        .contacts
        .iter()
        .filter(|c| c.side == side)
        .map(|c| (inv * nalgebra::Point3::from(c.position)).x)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    let x = (inv * nalgebra::Point3::from(*point)).x;
    if x < 0.5 * (lo + hi) { "heel" } else { "toe" }
}

/// What a lift-off records, kept every step without allocating: (t, last sole end, θ_a,
/// planned θ_a).
type LastContact = (f64, &'static str, f64, f64);

impl TouchdownMeter {
    /// A meter for `model`'s two feet.
    pub fn new(model: &RobotModel) -> TouchdownMeter {
        TouchdownMeter {
            feet: model.feet,
            com_local: model.feet.map(|f| model.links[f].com),
            air_since: [None; 2],
            prev: [None; 2],
            last_contact: [None, None],
            pending: [None, None],
            touchdowns: Vec::new(),
            liftoffs: Vec::new(),
        }
    }

    /// Takes the state after one simulator step and the plan's sample it tracked.
    pub fn observe(&mut self, st: &SimState, reference: &planner::PatternSample) {
        for side in Side::BOTH {
            let k = side.index();
            let f = self.feet[k];
            let angle = foot_angle(&st.world_from_link[f]);
            let planned = reference.feet[k].theta_a;
            let touching = st
                .contacts
                .iter()
                .filter(|c| c.side == side && c.in_contact);
            let first = touching
                .clone()
                .max_by(|a, b| a.penetration.total_cmp(&b.penetration));
            match (first, self.air_since[k]) {
                (Some(c), Some(since)) => {
                    if st.t - since >= AIRBORNE_TIME - 1e-12
                        && let Some((com, v, w)) = self.prev[k]
                    {
                        // The contact point's velocity at the start of the step, from the foot's
                        // motion then (the force of this step has already slowed it at t).
                        let u = v + w.cross(&(c.position - com));
                        let un = u.dot(&c.normal);
                        self.touchdowns.push(Touchdown {
                            t_s: st.t,
                            foot: side.to_string(),
                            normal_speed_m_s: (-un).max(0.0),
                            tangential_speed_m_s: (u - un * c.normal).norm(),
                            first_point: sole_end(st, side, f, &c.position).into(),
                            foot_angle_rad: angle,
                            planned_foot_angle_rad: planned,
                        });
                    }
                    // Back on the ground before its airborne time: a bounce, no lift-off.
                    self.pending[k] = None;
                    self.air_since[k] = None;
                }
                (Some(_), None) => {}
                (None, Some(since)) => {
                    if st.t - since >= AIRBORNE_TIME - 1e-12
                        && let Some((t_s, end, angle, planned)) = self.pending[k].take()
                    {
                        self.liftoffs.push(Liftoff {
                            t_s,
                            foot: side.to_string(),
                            last_point: end.into(),
                            foot_angle_rad: angle,
                            planned_foot_angle_rad: planned,
                        });
                    }
                }
                (None, None) => {
                    self.air_since[k] = Some(st.t);
                    self.pending[k] = self.last_contact[k].take();
                }
            }
            // The point that would touch last if the foot left now: the deepest of this step.
            self.last_contact[k] =
                first.map(|c| (st.t, sole_end(st, side, f, &c.position), angle, planned));
            let com = st.world_from_link[f] * nalgebra::Point3::from(self.com_local[k]);
            self.prev[k] = Some((
                com.coords,
                st.link_linear_velocity[f],
                st.link_angular_velocity[f],
            ));
        }
    }

    /// The touchdowns so far, in time order.
    pub fn touchdowns(&self) -> &[Touchdown] {
        &self.touchdowns
    }

    /// The lift-offs so far (each confirmed by its airborne time), in time order.
    pub fn liftoffs(&self) -> &[Liftoff] {
        &self.liftoffs
    }
}

impl Observer for TouchdownMeter {
    fn on_step(&mut self, step: &Step<'_>, _events: &mut Events) -> Result<(), HarnessError> {
        self.observe(step.state, step.reference);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{hold, standing, step};
    use super::*;

    #[test]
    fn a_foot_that_lands_after_an_airborne_stretch_is_one_touchdown_at_its_speed() {
        let (model, reference, standing_state) = standing();
        let cmd = hold(&reference);
        let mut meter = TouchdownMeter::new(&model);
        let left = model.feet[Side::Left.index()];
        // The left foot in the air for 30 ms, falling at 0.2 m/s, then touching.
        let mut air = standing_state.clone();
        for c in air.contacts.iter_mut().filter(|c| c.side == Side::Left) {
            c.in_contact = false;
        }
        air.link_linear_velocity[left] = Vector3::new(0.0, 0.0, -0.2);
        air.link_angular_velocity[left] = Vector3::zeros();
        for k in 0..=30 {
            air.t = 1.0 + k as f64 * 1e-3;
            meter
                .on_step(
                    &step(&model, &reference, &cmd, &air, 1),
                    &mut Events::default(),
                )
                .unwrap();
        }
        let mut down = standing_state.clone();
        down.t = 1.031;
        for c in down.contacts.iter_mut().filter(|c| c.side == Side::Left) {
            c.in_contact = true;
            c.normal = Vector3::z();
        }
        // The deepest point is the left sole point farthest forward in the foot's frame: the
        // touchdown is toe first.
        let inv = down.world_from_link[left].inverse();
        let fwd = |c: &sim::ContactPoint| (inv * nalgebra::Point3::from(c.position)).x;
        let toe = (0..down.contacts.len())
            .filter(|&i| down.contacts[i].side == Side::Left)
            .max_by(|&a, &b| fwd(&down.contacts[a]).total_cmp(&fwd(&down.contacts[b])))
            .unwrap();
        down.contacts[toe].penetration += 1e-3;
        meter
            .on_step(
                &step(&model, &reference, &cmd, &down, 1),
                &mut Events::default(),
            )
            .unwrap();
        let td = meter.touchdowns();
        assert_eq!(td.len(), 1, "{td:?}");
        assert_eq!(td[0].foot, "left");
        assert!((td[0].normal_speed_m_s - 0.2).abs() < 1e-9, "{td:?}");
        assert_eq!(td[0].t_s, 1.031);
        assert_eq!(td[0].first_point, "toe");
        // The standing foot is level: θ_a ≈ 0, and the plan's own angle is recorded beside it.
        assert!(td[0].foot_angle_rad.abs() < 0.01, "{td:?}");
        assert_eq!(td[0].planned_foot_angle_rad, reference.feet[0].theta_a);
    }

    #[test]
    fn a_foot_that_leaves_for_its_airborne_time_is_one_liftoff_and_a_bounce_is_none() {
        let (model, reference, standing_state) = standing();
        let cmd = hold(&reference);
        let mut meter = TouchdownMeter::new(&model);
        let mut feed = |st: &SimState| {
            meter
                .on_step(
                    &step(&model, &reference, &cmd, st, 1),
                    &mut Events::default(),
                )
                .unwrap();
        };
        let mut st = standing_state.clone();
        st.t = 1.0;
        for c in st.contacts.iter_mut().filter(|c| c.side == Side::Left) {
            c.in_contact = true;
        }
        feed(&st);
        // Only the rearmost left point still touches at t = 1.001: the heel leaves last.
        let left = model.feet[Side::Left.index()];
        let inv = st.world_from_link[left].inverse();
        let fwd = |c: &sim::ContactPoint| (inv * nalgebra::Point3::from(c.position)).x;
        let heel = (0..st.contacts.len())
            .filter(|&i| st.contacts[i].side == Side::Left)
            .min_by(|&a, &b| fwd(&st.contacts[a]).total_cmp(&fwd(&st.contacts[b])))
            .unwrap();
        let mut last = st.clone();
        last.t = 1.001;
        for (i, c) in last.contacts.iter_mut().enumerate() {
            if c.side == Side::Left && i != heel {
                c.in_contact = false;
            }
        }
        feed(&last);
        let mut air = st.clone();
        for c in air.contacts.iter_mut().filter(|c| c.side == Side::Left) {
            c.in_contact = false;
        }
        // 10 ms in the air, back down (a bounce), then 30 ms in the air.
        for k in 2..=11 {
            air.t = 1.0 + k as f64 * 1e-3;
            feed(&air);
        }
        st.t = 1.012;
        feed(&st);
        last.t = 1.013;
        feed(&last);
        for k in 14..=45 {
            air.t = 1.0 + k as f64 * 1e-3;
            feed(&air);
        }
        let lo = meter.liftoffs();
        assert_eq!(lo.len(), 1, "{lo:?}");
        assert_eq!((lo[0].t_s, lo[0].foot.as_str()), (1.013, "left"));
        assert_eq!(lo[0].last_point, "heel");
    }
}
