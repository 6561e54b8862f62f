//! Walking controllers: each control tick, the planned reference and the measured state in,
//! the joint servo's command out.
//!
//! A controller implements [`Controller`]. Two ship: [`WalkController`] (the default: DCM / ZMP
//! stabiliser, swing-foot placement, clearance guard, feed-forward; `docs/control.md`) and
//! [`OpenLoop`] (the planned joint angles and speeds as they are, no feed-forward). A new
//! controller goes in a file of its own here, implements the trait and is chosen in
//! `harness::run` from the scenario's `[control]` keys. Dependencies are one-way:
//! harness → control → {planner, sim} → model.

mod walk;

use model::{NUM_JOINTS, RobotModel};
use planner::PatternSample;
use sim::SimState;

pub use walk::{ControlParams, ControlTerms, WalkController};

/// What a controller asks of the joint servo for the next control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoCommand {
    /// Target joint angles, rad, in [`model::JOINT_NAMES`] order.
    pub q: [f64; NUM_JOINTS],
    /// Target joint speeds, rad/s.
    pub qd: [f64; NUM_JOINTS],
    /// Feed-forward torques added to the PD torque, N m (`None`: none).
    pub tau_ff: Option<[f64; NUM_JOINTS]>,
}

/// A walking controller, called once per control tick.
pub trait Controller {
    /// The servo command for the planned sample `reference` and the measured `state`.
    fn update(
        &mut self,
        model: &RobotModel,
        reference: &PatternSample,
        state: &SimState,
    ) -> ServoCommand;
}

impl Controller for WalkController {
    fn update(
        &mut self,
        model: &RobotModel,
        reference: &PatternSample,
        state: &SimState,
    ) -> ServoCommand {
        let (q, qd) = WalkController::update(self, model, reference, state);
        ServoCommand {
            q,
            qd,
            tau_ff: self.params().feedforward.then(|| *self.tau_ff()),
        }
    }
}

/// Open-loop tracking: the planned joint angles and speeds, nothing else (the scenario's
/// `control.stabilizer = false` with `control.feedforward = false`).
#[derive(Debug, Clone, Copy, Default)]
pub struct OpenLoop;

impl Controller for OpenLoop {
    fn update(
        &mut self,
        _model: &RobotModel,
        reference: &PatternSample,
        _state: &SimState,
    ) -> ServoCommand {
        ServoCommand {
            q: reference.q,
            qd: reference.qd,
            tau_ff: None,
        }
    }
}
