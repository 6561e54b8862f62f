//! The kept time series of every joint's torque and speed (for sweeps' plots), every k-th
//! control tick.

use model::NUM_JOINTS;

use super::{Events, Observer, Step};
use crate::error::HarnessError;

/// One row of the kept time series.
#[derive(Debug, Clone, Copy)]
pub struct SeriesRow {
    /// Sim time, s.
    pub t: f64,
    /// Applied torques, N m.
    pub tau: [f64; NUM_JOINTS],
    /// Joint speeds, rad/s.
    pub qd: [f64; NUM_JOINTS],
}

/// Keeps a row every `every` control ticks (none when `every` is `None`).
#[derive(Debug, Default)]
pub(crate) struct SeriesKeeper {
    every: Option<u64>,
    rows: Vec<SeriesRow>,
}

impl SeriesKeeper {
    /// A row at `hz` (rounded to whole ticks of `tick_dt` s, at least every tick); `None`:
    /// keep nothing.
    pub(crate) fn new(hz: Option<f64>, tick_dt: f64) -> SeriesKeeper {
        SeriesKeeper {
            every: hz.map(|hz| (1.0 / (hz * tick_dt)).round().max(1.0) as u64),
            rows: Vec::new(),
        }
    }

    /// The rows kept.
    pub(crate) fn into_rows(self) -> Vec<SeriesRow> {
        self.rows
    }
}

impl Observer for SeriesKeeper {
    fn on_tick(&mut self, step: &Step<'_>, _events: &mut Events) -> Result<(), HarnessError> {
        if self.every.is_some_and(|k| step.tick % k == 0) {
            let st = step.state;
            self.rows.push(SeriesRow {
                t: st.t,
                tau: st.tau,
                qd: st.qd,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{hold, standing, step};
    use super::*;

    #[test]
    fn a_row_every_kth_tick_and_none_when_not_asked() {
        let (model, reference, st) = standing();
        let cmd = hold(&reference);
        let mut events = Events::default();
        // 100 Hz from 1 ms ticks: ticks 10, 20, 30.
        let mut keep = SeriesKeeper::new(Some(100.0), 1e-3);
        let mut none = SeriesKeeper::new(None, 1e-3);
        for n in 1..=35 {
            let s = step(&model, &reference, &cmd, &st, n);
            keep.on_tick(&s, &mut events).unwrap();
            none.on_tick(&s, &mut events).unwrap();
        }
        assert_eq!(keep.into_rows().len(), 3);
        assert!(none.into_rows().is_empty());
    }
}
