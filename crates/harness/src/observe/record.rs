//! The MCAP log: every control tick (or every simulator step with `--every-step`) handed to
//! the [`Recorder`], after the events the other observers pushed for it. Written under a
//! temporary name and moved into place by [`LogWriter::finish`].

use std::path::Path;

use model::{NUM_JOINTS, RobotModel, Side};
use planner::PatternSample;
use sim::SimState;

use super::{Events, Observer, Step};
use crate::error::HarnessError;
use crate::log::{LogError, LogEvent, LogTick, Recorder, RecorderOptions};
use crate::output::{OutputWriter, PendingFile, leftovers};

/// The log writer; last in the observer list, so that it sees every event of a step.
pub(crate) struct LogWriter {
    pending: PendingFile,
    rec: Recorder<OutputWriter>,
    /// The target path as text, for error messages.
    path: String,
    every_step: bool,
}

impl LogWriter {
    /// Starts a log at `path` and records the start state as a tick at t = 0 (so that a
    /// viewer opened at the start shows the robot). Temporary files that other runs left
    /// beside `path` are named in `warnings`.
    pub(crate) fn start(
        path: &Path,
        model: &RobotModel,
        options: RecorderOptions,
        every_step: bool,
        armature: &[f64; model::NUM_JOINTS],
        state: &SimState,
        reference: &PatternSample,
        scene: &[(crate::log::Topic, Vec<[f64; 3]>)],
        warnings: &mut Vec<String>,
    ) -> Result<LogWriter, HarnessError> {
        for left in leftovers(path) {
            warnings.push(format!(
                "{} is the temporary file of another run writing {} (still running, or killed before it could finish: then it holds that run's log without its index; docs/logging.md says how to recover it)",
                left.display(),
                path.display()
            ));
        }
        let (pending, w) = PendingFile::create(path)?;
        let options = RecorderOptions {
            seekable: w.seekable(),
            ..options
        };
        let mut rec = Recorder::new(w, model, options).map_err(|e| HarnessError::io(path, e))?;
        // The actuators' reflected inertia the simulated joints carry (`[actuators]`), for a
        // reader that rebuilds the dynamics (tools/mujoco_check): written only when non-zero.
        let armature = &armature_metadata(armature);
        if !armature.is_empty() {
            rec.metadata("gaitlab.armature", armature)
                .map_err(|e| HarnessError::io(path, e))?;
        }
        for (topic, points) in scene {
            rec.scene(*topic, points)
                .map_err(|e| HarnessError::io(path, e))?;
        }
        let mut log = LogWriter {
            pending,
            rec,
            path: path.display().to_string(),
            every_step,
        };
        log.record(model, state, reference, None)?;
        Ok(log)
    }

    fn error(&self, e: LogError) -> HarnessError {
        HarnessError::Io {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    /// Writes the events held, oldest first.
    fn write_events(&mut self, events: &mut Events) -> Result<(), HarnessError> {
        for (t, ev) in events.drain() {
            self.rec.event(t, &ev).map_err(|e| self.error(e))?;
        }
        Ok(())
    }

    /// Hands one simulator state and the planned reference it tracks to the recorder.
    /// Logs the state `st` beside the planned sample `reference` and the feed-forward torques
    /// `tau_ff` the controller sent with it (`None`: none, or no command yet at t = 0).
    fn record(
        &mut self,
        model: &RobotModel,
        st: &SimState,
        reference: &PatternSample,
        tau_ff: Option<&[f64; NUM_JOINTS]>,
    ) -> Result<(), HarnessError> {
        // The simulator gives foot wrenches in world axes; the log wants each foot's frame.
        let foot_wrench_in_foot = Side::BOTH.map(|side| {
            let (f, m) = st.foot_wrench_world[side.index()];
            let r = st.world_from_link[model.feet[side.index()]].rotation;
            (
                r.inverse_transform_vector(&f),
                r.inverse_transform_vector(&m),
            )
        });
        self.rec
            .tick(&LogTick {
                t: st.t,
                world_from_link: &st.world_from_link,
                q: &st.q,
                qd: &st.qd,
                tau: &st.tau,
                q_planned: &reference.q,
                qd_planned: &reference.qd,
                tau_planned: tau_ff,
                zmp_measured: st.zmp,
                zmp_planned: reference.zmp,
                foot_wrench_in_foot,
                support_polygon_measured: st.support_polygon.as_slice(),
                support_polygon_planned: reference.support_polygon.as_slice(),
                margin_measured: st.margin,
                margin_planned: reference.margin,
            })
            .map_err(|e| self.error(e))
    }

    /// Writes the events left over (those of a tick a fall cut short), then the fall at its
    /// time with its reason and the interruption, and moves the finished log into place.
    pub(crate) fn finish(
        mut self,
        events: &mut Events,
        fall: Option<(f64, &str)>,
        interrupted_at: Option<f64>,
    ) -> Result<(), HarnessError> {
        self.write_events(events)?;
        if let Some((t, reason)) = fall {
            let ev = LogEvent::Fall {
                reason: reason.to_string(),
            };
            self.rec.event(t, &ev).map_err(|e| self.error(e))?;
        }
        if let Some(t) = interrupted_at {
            let ev = LogEvent::Info("run interrupted".into());
            self.rec.event(t, &ev).map_err(|e| self.error(e))?;
        }
        let LogWriter {
            pending, rec, path, ..
        } = self;
        let w = rec.finish().map_err(|e| HarnessError::Io {
            path,
            message: e.to_string(),
        })?;
        pending.finish(w, false)
    }
}

/// Joint name → armature (kg m², Rust's shortest round-trip decimal), empty when all are zero.
fn armature_metadata(
    armature: &[f64; model::NUM_JOINTS],
) -> std::collections::BTreeMap<String, String> {
    if armature.iter().all(|a| *a == 0.0) {
        return Default::default();
    }
    model::JOINT_NAMES
        .iter()
        .zip(armature)
        .map(|(n, a)| (n.to_string(), format!("{a:?}")))
        .collect()
}

impl Observer for LogWriter {
    fn on_step(&mut self, step: &Step<'_>, events: &mut Events) -> Result<(), HarnessError> {
        // Every simulator step but the tick's last (that one is written with the tick).
        if self.every_step && !step.last_of_tick {
            self.write_events(events)?;
            self.record(
                step.model,
                step.state,
                step.reference,
                step.command.tau_ff.as_ref(),
            )?;
        }
        Ok(())
    }

    fn on_tick(&mut self, step: &Step<'_>, events: &mut Events) -> Result<(), HarnessError> {
        self.write_events(events)?;
        self.record(
            step.model,
            step.state,
            step.reference,
            step.command.tau_ff.as_ref(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{hold, standing, step};
    use super::*;

    #[test]
    fn events_are_written_before_the_tick_and_the_log_lands_complete() {
        let (model, reference, mut st) = standing();
        let cmd = hold(&reference);
        let dir = std::env::temp_dir().join(format!("gaitlab-record-{}", std::process::id()));
        let path = dir.join("t.mcap");
        let mut warnings = Vec::new();
        let mut log = LogWriter::start(
            &path,
            &model,
            RecorderOptions::default(),
            false,
            &[0.0; model::NUM_JOINTS],
            &st,
            &reference,
            &[],
            &mut warnings,
        )
        .unwrap();
        assert!(
            !path.exists(),
            "the log is under its temporary name until finished"
        );
        let mut events = Events::default();
        st.t = 1e-3;
        events.push(st.t, LogEvent::Info("hello".into()));
        let s = step(&model, &reference, &cmd, &st, 1);
        log.on_step(&s, &mut events).unwrap();
        assert_eq!(events.as_slice().len(), 1, "not written before the tick");
        log.on_tick(&s, &mut events).unwrap();
        assert!(events.as_slice().is_empty());
        log.finish(&mut events, Some((1e-3, "test")), None).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().expect("indexed");
        let stats = summary.stats.expect("statistics");
        // Two ticks (t = 0 and 1 ms) on every per-tick topic, and two events.
        let events_channel = summary
            .channels
            .values()
            .find(|c| c.topic == "/events")
            .expect("an /events channel");
        assert_eq!(stats.channel_message_counts[&events_channel.id], 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
