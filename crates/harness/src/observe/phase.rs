//! Support-phase events: one log event per change of the planned supporting feet, with the
//! step it belongs to, once per control tick.

use model::Side;
use planner::Support;

use super::{Events, Observer, Step};
use crate::error::HarnessError;
use crate::log::{LogEvent, SupportPhase};

/// Remembers the last support so that each change gives one event.
#[derive(Debug, Default)]
pub(crate) struct PhaseEvents {
    last: Option<Support>,
}

impl Observer for PhaseEvents {
    fn on_tick(&mut self, step: &Step<'_>, events: &mut Events) -> Result<(), HarnessError> {
        // On the support change only (the step index and the support change on different
        // ticks at some step boundaries, which gave 1 ms phases when either one triggered an
        // event).
        let r = step.reference;
        if Some(r.support) == self.last {
            return Ok(());
        }
        let phase = match r.support {
            Support::Double | Support::Flight => SupportPhase::Double,
            Support::Left => SupportPhase::Single {
                support: Side::Left,
            },
            Support::Right => SupportPhase::Single {
                support: Side::Right,
            },
        };
        events.push(
            step.state.t,
            LogEvent::Phase {
                step: r.step,
                phase,
            },
        );
        self.last = Some(r.support);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{hold, standing, step};
    use super::*;

    #[test]
    fn one_event_per_change_of_support_not_per_tick() {
        let (model, mut reference, st) = standing();
        let cmd = hold(&reference);
        let mut phases = PhaseEvents::default();
        let mut events = Events::default();
        for support in [
            Support::Double,
            Support::Double,
            Support::Left,
            Support::Left,
            Support::Double,
        ] {
            reference.support = support;
            phases
                .on_tick(&step(&model, &reference, &cmd, &st, 1), &mut events)
                .unwrap();
        }
        let got: Vec<_> = events
            .as_slice()
            .iter()
            .map(|(_, e)| match e {
                LogEvent::Phase { phase, .. } => *phase,
                other => panic!("not a phase: {other:?}"),
            })
            .collect();
        assert_eq!(
            got,
            [
                SupportPhase::Double,
                SupportPhase::Single {
                    support: Side::Left
                },
                SupportPhase::Double
            ]
        );
    }
}
