//! Progress reports to the caller (the command line's progress line), every 0.1 s simulated.

use super::{Events, Observer, Step};
use crate::error::HarnessError;

/// Simulated time between two reports, s.
const EVERY_S: f64 = 0.1;

/// Calls `report(simulated time, total time)` every [`EVERY_S`] of simulated time.
pub(crate) struct Progress<'a> {
    every: u64,
    total: f64,
    report: Option<&'a (dyn Fn(f64, f64) + Sync)>,
}

impl<'a> Progress<'a> {
    /// Reports of a run of `total` s in control ticks of `tick_dt` s.
    pub(crate) fn new(
        report: Option<&'a (dyn Fn(f64, f64) + Sync)>,
        tick_dt: f64,
        total: f64,
    ) -> Progress<'a> {
        Progress {
            every: (EVERY_S / tick_dt).round().max(1.0) as u64,
            total,
            report,
        }
    }
}

impl Observer for Progress<'_> {
    fn on_tick(&mut self, step: &Step<'_>, _events: &mut Events) -> Result<(), HarnessError> {
        if step.tick % self.every == 0
            && let Some(report) = self.report
        {
            report(step.state.t, self.total);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{hold, standing, step};
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn reports_every_tenth_of_a_second() {
        let (model, reference, mut st) = standing();
        let cmd = hold(&reference);
        let seen = Mutex::new(Vec::new());
        let report = |t: f64, total: f64| seen.lock().unwrap().push((t, total));
        let mut progress = Progress::new(Some(&report), 1e-3, 2.0);
        for n in 1..=250 {
            st.t = n as f64 * 1e-3;
            progress
                .on_tick(
                    &step(&model, &reference, &cmd, &st, n),
                    &mut Events::default(),
                )
                .unwrap();
        }
        let seen = seen.into_inner().unwrap();
        assert_eq!(seen.len(), 2);
        assert!(
            (seen[1].0 - 0.2).abs() < 1e-12 && seen[1].1 == 2.0,
            "{seen:?}"
        );
    }
}
