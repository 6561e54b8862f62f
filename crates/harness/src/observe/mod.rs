//! The run loop's observers. The loop in [`crate::run`] steps the controller and the
//! simulator and hands every simulator step, as a [`Step`], to a list of [`Observer`]s; each
//! keeps one figure of the run (joint statistics, touchdowns, saturation storms, the ZMP
//! error, the fall diagnosis, …) or writes one output (the MCAP log, the kept series,
//! progress). An observer that has something to log pushes a [`LogEvent`] into the step's
//! [`Events`]; the log writer, last in the list, writes them before the state they belong to.
//!
//! A new observer (say, an energy meter) is a type in a file of its own here that implements
//! [`Observer`]; `run::simulate` adds it to the list and reads its result at the end. The loop
//! does not change.

mod fall;
mod joints;
mod phase;
mod progress;
mod record;
mod saturation;
mod scene;
mod series;
mod sizing;
mod touchdown;
mod zmp;

use control::ServoCommand;
use model::RobotModel;
use planner::PatternSample;
use sim::SimState;

use crate::error::HarnessError;
use crate::log::LogEvent;

pub(crate) use fall::FallWatch;
pub(crate) use phase::PhaseEvents;
pub(crate) use progress::Progress;
pub(crate) use record::LogWriter;
pub use saturation::STORM_TIME;
pub(crate) use saturation::SaturationWatch;
pub(crate) use scene::scene;
pub(crate) use series::SeriesKeeper;
pub use series::SeriesRow;
pub use sizing::{SAMPLE_COLUMNS, SizingSamples};
pub(crate) use sizing::{SIZING_BYTES_PER_STEP, SizingMeter};
pub use touchdown::{AIRBORNE_TIME, Liftoff, Touchdown, TouchdownMeter};
pub(crate) use zmp::ZmpMeter;

/// What one simulator step hands to the observers.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Step<'a> {
    /// The robot.
    pub(crate) model: &'a RobotModel,
    /// The planned sample the controller tracked in this step's control tick.
    pub(crate) reference: &'a PatternSample,
    /// The servo command of this step: the tick's command, its target ramped to this step with
    /// `sim.servo_target = "ramp"`.
    pub(crate) command: &'a ServoCommand,
    /// The state after the step.
    pub(crate) state: &'a SimState,
    /// The control tick the step belongs to, from 1.
    pub(crate) tick: u64,
    /// Whether the step is the last of its control tick (the state the tick hands on).
    pub(crate) last_of_tick: bool,
    /// Whether the tick is within the planned walk (not the settle time after it).
    pub(crate) in_plan: bool,
}

/// The log events of the steps since the log writer last wrote, in order, with their sim time.
#[derive(Debug, Default)]
pub(crate) struct Events(Vec<(f64, LogEvent)>);

impl Events {
    /// Adds an event at sim time `t`, s.
    pub(crate) fn push(&mut self, t: f64, event: LogEvent) {
        self.0.push((t, event));
    }

    /// Takes the events out, oldest first.
    pub(crate) fn drain(&mut self) -> impl Iterator<Item = (f64, LogEvent)> + '_ {
        self.0.drain(..)
    }

    /// The events held, oldest first.
    #[cfg(test)]
    pub(crate) fn as_slice(&self) -> &[(f64, LogEvent)] {
        &self.0
    }

    /// Drops the events held (nobody writes them: a run without a log).
    pub(crate) fn clear(&mut self) {
        self.0.clear();
    }
}

/// Something that watches the run step by step.
pub(crate) trait Observer {
    /// After every simulator step (`step.last_of_tick` tells the tick's last one).
    fn on_step(&mut self, _step: &Step<'_>, _events: &mut Events) -> Result<(), HarnessError> {
        Ok(())
    }

    /// After the last simulator step of every control tick, when every observer has seen
    /// that step in [`Observer::on_step`].
    fn on_tick(&mut self, _step: &Step<'_>, _events: &mut Events) -> Result<(), HarnessError> {
        Ok(())
    }
}

#[cfg(test)]
pub(crate) mod testing {
    //! A real state of the shipped robot for the observers' tests.
    use super::*;

    /// The shipped robot, its default plan's first sample, and the simulator's state at
    /// t = 0 standing in that sample's posture.
    pub(crate) fn standing() -> (RobotModel, PatternSample, SimState) {
        let model = RobotModel::default_biped();
        let terrain = model::Terrain::flat();
        let pattern = planner::Planner::plan(&model, &planner::GaitParams::default(), &terrain)
            .expect("the default gait plans");
        let s0 = pattern.sample(0.0);
        let sim = sim::Simulation::new(
            &model,
            &terrain,
            sim::SimConfig::default_for(&model),
            s0.world_from_trunk,
            &s0.q,
        )
        .expect("the simulation starts");
        let st = sim.state().clone();
        (model, s0, st)
    }

    /// A step of `state` in tick `tick` (the tick's last step, within the plan).
    pub(crate) fn step<'a>(
        model: &'a RobotModel,
        reference: &'a PatternSample,
        command: &'a ServoCommand,
        state: &'a SimState,
        tick: u64,
    ) -> Step<'a> {
        Step {
            model,
            reference,
            command,
            state,
            tick,
            last_of_tick: true,
            in_plan: true,
        }
    }

    /// The command that holds the reference.
    pub(crate) fn hold(reference: &PatternSample) -> ServoCommand {
        ServoCommand {
            q: reference.q,
            qd: reference.qd,
            tau_ff: None,
        }
    }
}
