//! Foot touchdowns: the speed at which each foot meets the ground. The plan lands every foot
//! at zero speed, so a touchdown speed is a tracking error of the swing foot, and it is what
//! makes the single-step torque spikes of a heel strike (docs/actuator-sizing.md).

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
    touchdowns: Vec<Touchdown>,
}

impl TouchdownMeter {
    /// A meter for `model`'s two feet.
    pub fn new(model: &RobotModel) -> TouchdownMeter {
        TouchdownMeter {
            feet: model.feet,
            com_local: model.feet.map(|f| model.links[f].com),
            air_since: [None; 2],
            prev: [None; 2],
            touchdowns: Vec::new(),
        }
    }

    /// Takes the state after one simulator step.
    pub fn observe(&mut self, st: &SimState) {
        for side in Side::BOTH {
            let k = side.index();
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
                        });
                    }
                    self.air_since[k] = None;
                }
                (Some(_), None) => {}
                (None, Some(_)) => {}
                (None, None) => self.air_since[k] = Some(st.t),
            }
            let f = self.feet[k];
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
}

impl Observer for TouchdownMeter {
    fn on_step(&mut self, step: &Step<'_>, _events: &mut Events) -> Result<(), HarnessError> {
        self.observe(step.state);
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
    }
}
