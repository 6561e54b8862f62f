//! The kept time series of a run, every k-th control tick: every joint's angle (measured and
//! planned), speed and torque, the measured and planned ZMP and margin, and each foot's contact
//! wrench (for sweeps' plots and the Python package's arrays).

use model::NUM_JOINTS;

use super::{Events, Observer, Step};
use crate::error::HarnessError;

/// One row of the kept time series (the state after the tick's last simulator step).
#[derive(Debug, Clone, Copy)]
pub struct SeriesRow {
    /// Sim time, s.
    pub t: f64,
    /// Applied torques, N m.
    pub tau: [f64; NUM_JOINTS],
    /// Joint speeds, rad/s.
    pub qd: [f64; NUM_JOINTS],
    /// Joint angles, rad.
    pub q: [f64; NUM_JOINTS],
    /// The plan's joint angles the controller tracked in this tick, rad.
    pub q_planned: [f64; NUM_JOINTS],
    /// Measured ZMP (x, y) in the world, m (NaN with under 1 N of vertical contact force).
    pub zmp: [f64; 2],
    /// Planned ZMP (x, y), m.
    pub zmp_planned: [f64; 2],
    /// Measured stability margin, m (positive inside the support polygon; NaN as `zmp`).
    pub margin: f64,
    /// Planned stability margin, m.
    pub margin_planned: f64,
    /// Per foot (left, right): contact force and torque about the ankle centre, world axes,
    /// N and N m (fx, fy, fz, mx, my, mz).
    pub foot_wrench: [[f64; 6]; 2],
}

/// Keeps a row every `every` control ticks, or every simulator step (none when `every` is
/// `None`).
#[derive(Debug, Default)]
pub(crate) struct SeriesKeeper {
    every: Option<u64>,
    every_step: bool,
    rows: Vec<SeriesRow>,
}

impl SeriesKeeper {
    /// A row at `hz`: every simulator step of `step_dt` s when `hz` is at least the step
    /// rate, else every whole number of ticks of `tick_dt` s (at least every tick); `None`:
    /// keep nothing.
    pub(crate) fn new(hz: Option<f64>, tick_dt: f64, step_dt: f64) -> SeriesKeeper {
        SeriesKeeper {
            every: hz.map(|hz| (1.0 / (hz * tick_dt)).round().max(1.0) as u64),
            every_step: hz.is_some_and(|hz| hz * step_dt >= 1.0 - 1e-9),
            rows: Vec::new(),
        }
    }

    /// The rows kept.
    pub(crate) fn into_rows(self) -> Vec<SeriesRow> {
        self.rows
    }

    fn keep(&mut self, step: &Step<'_>) {
        {
            let st = step.state;
            let r = step.reference;
            let (zmp, margin) = match (st.zmp, st.margin) {
                (Some(z), Some(m)) => ([z.x, z.y], m),
                _ => ([f64::NAN; 2], f64::NAN),
            };
            let foot_wrench = st
                .foot_wrench_world
                .map(|(f, m)| [f.x, f.y, f.z, m.x, m.y, m.z]);
            self.rows.push(SeriesRow {
                t: st.t,
                tau: st.tau,
                qd: st.qd,
                q: st.q,
                q_planned: r.q,
                zmp,
                zmp_planned: [r.zmp.x, r.zmp.y],
                margin,
                margin_planned: r.margin,
                foot_wrench,
            });
        }
    }
}

impl Observer for SeriesKeeper {
    fn on_step(&mut self, step: &Step<'_>, _events: &mut Events) -> Result<(), HarnessError> {
        if self.every_step {
            self.keep(step);
        }
        Ok(())
    }

    fn on_tick(&mut self, step: &Step<'_>, _events: &mut Events) -> Result<(), HarnessError> {
        if !self.every_step && self.every.is_some_and(|k| step.tick % k == 0) {
            self.keep(step);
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
        let mut keep = SeriesKeeper::new(Some(100.0), 1e-3, 5e-4);
        let mut none = SeriesKeeper::new(None, 1e-3, 5e-4);
        // At the step rate (2 kHz with 0.5 ms steps): every step, not only the ticks.
        let mut all = SeriesKeeper::new(Some(2000.0), 1e-3, 5e-4);
        for n in 1..=35 {
            let s = step(&model, &reference, &cmd, &st, n);
            for k in [&mut keep, &mut none, &mut all] {
                k.on_step(&s, &mut events).unwrap();
                k.on_step(&s, &mut events).unwrap();
                k.on_tick(&s, &mut events).unwrap();
            }
        }
        assert_eq!(keep.into_rows().len(), 3);
        assert_eq!(all.into_rows().len(), 70);
        assert!(none.into_rows().is_empty());
    }
}
