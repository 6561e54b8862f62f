//! Saturation: an event when a joint's commanded torque first exceeds its URDF effort limit,
//! and a warning (a "storm") when it stays above it for [`STORM_TIME`] without a break.

use model::NUM_JOINTS;
use sim::EffortLimit;

use super::{Events, Observer, Step};
use crate::error::HarnessError;
use crate::log::LogEvent;

/// How long a joint must stay saturated without a break to count as a saturation storm, s.
pub const STORM_TIME: f64 = 0.05;

/// Watches every joint's saturation flag step by step.
#[derive(Debug)]
pub(crate) struct SaturationWatch {
    effort_limit: EffortLimit,
    /// Per joint: whether it was saturated in the previous step.
    prev: [bool; NUM_JOINTS],
    /// Per joint: start of the current saturated stretch.
    since: [Option<f64>; NUM_JOINTS],
    /// Per joint: whether the current stretch was already reported as a storm.
    flagged: [bool; NUM_JOINTS],
    /// (joint index, onset time) of every storm so far.
    storms: Vec<(usize, f64)>,
}

impl SaturationWatch {
    /// A watch for a servo whose effort limit does `effort_limit` (the storm message says
    /// "at" the limit for a clip, "above" for a report).
    pub(crate) fn new(effort_limit: EffortLimit) -> SaturationWatch {
        SaturationWatch {
            effort_limit,
            prev: [false; NUM_JOINTS],
            since: [None; NUM_JOINTS],
            flagged: [false; NUM_JOINTS],
            storms: Vec::new(),
        }
    }

    /// The storms: (joint index, onset time s), in the order they were found.
    pub(crate) fn storms(&self) -> &[(usize, f64)] {
        &self.storms
    }

    /// Takes the storms out.
    pub(crate) fn into_storms(self) -> Vec<(usize, f64)> {
        self.storms
    }
}

impl Observer for SaturationWatch {
    fn on_step(&mut self, step: &Step<'_>, events: &mut Events) -> Result<(), HarnessError> {
        let st = step.state;
        for i in 0..NUM_JOINTS {
            if !st.saturated[i] {
                self.since[i] = None;
                self.flagged[i] = false;
                continue;
            }
            let onset = *self.since[i].get_or_insert(st.t);
            if !self.flagged[i] && st.t - onset >= STORM_TIME - 1e-12 {
                self.flagged[i] = true;
                self.storms.push((i, onset));
                events.push(
                    st.t,
                    LogEvent::Warning(format!(
                        "saturation storm: {} {} its {} N m effort limit without a break since t = {onset:.3} s",
                        model::JOINT_NAMES[i],
                        match self.effort_limit {
                            EffortLimit::Clip => "at",
                            EffortLimit::Report => "above",
                        },
                        step.model.actuated_joint(i).effort
                    )),
                );
            }
        }
        for (i, (&now, &before)) in st.saturated.iter().zip(&self.prev).enumerate() {
            if now && !before {
                events.push(
                    st.t,
                    LogEvent::Saturation {
                        joint: i,
                        torque: st.commanded[i],
                    },
                );
            }
        }
        self.prev = st.saturated;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{hold, standing, step};
    use super::*;

    #[test]
    fn one_onset_event_per_stretch_and_a_storm_after_storm_time() {
        let (model, reference, mut st) = standing();
        let cmd = hold(&reference);
        let mut watch = SaturationWatch::new(EffortLimit::Clip);
        let mut events = Events::default();
        // Joint 2 saturated for 60 ms in steps of 1 ms, then free, then 10 ms again.
        let pattern = (0..=60)
            .map(|_| true)
            .chain([false])
            .chain((0..10).map(|_| true));
        for (k, sat) in pattern.enumerate() {
            st.t = k as f64 * 1e-3;
            st.saturated[2] = sat;
            watch
                .on_step(&step(&model, &reference, &cmd, &st, 1), &mut events)
                .unwrap();
        }
        let onsets = events
            .as_slice()
            .iter()
            .filter(|(_, e)| matches!(e, LogEvent::Saturation { joint: 2, .. }))
            .count();
        assert_eq!(onsets, 2);
        assert_eq!(watch.storms(), &[(2, 0.0)]);
        let warnings: Vec<_> = events
            .as_slice()
            .iter()
            .filter_map(|(t, e)| match e {
                LogEvent::Warning(m) => Some((*t, m.clone())),
                _ => None,
            })
            .collect();
        assert_eq!(warnings.len(), 1);
        assert!((warnings[0].0 - STORM_TIME).abs() < 1e-9, "{warnings:?}");
        assert!(warnings[0].1.contains("at its"), "{warnings:?}");
    }
}
