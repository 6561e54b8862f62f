//! Per-joint statistics for the summary: [`JointStats`] fed every simulator step.

use model::NUM_JOINTS;

use super::{Events, Observer, Step};
use crate::error::HarnessError;
use crate::summary::JointStats;

impl Observer for JointStats {
    fn on_step(&mut self, step: &Step<'_>, _events: &mut Events) -> Result<(), HarnessError> {
        let st = step.state;
        // Servo tracking error: measured minus commanded (the planned angles corrected by the
        // stabiliser).
        let err: [f64; NUM_JOINTS] = std::array::from_fn(|i| st.q[i] - step.command.q[i]);
        let steady = step.in_plan && step.reference.phase == planner::Phase::Steady;
        self.add(&st.tau, &st.qd, &err, &st.saturated, steady);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{hold, standing, step};
    use super::*;

    #[test]
    fn the_tracking_error_is_measured_minus_commanded() {
        let (model, reference, mut st) = standing();
        let mut cmd = hold(&reference);
        cmd.q[3] += 0.25;
        st.tau[3] = 12.0;
        let mut stats = JointStats::new(1e-3, 1e-3, [100.0; NUM_JOINTS], [10.0; NUM_JOINTS]);
        stats
            .on_step(
                &step(&model, &reference, &cmd, &st, 1),
                &mut Events::default(),
            )
            .unwrap();
        let j = stats.finish();
        let name = model::JOINT_NAMES[3];
        assert!(
            (j[name].max_tracking_error_rad - 0.25).abs() < 1e-9,
            "{:?}",
            j[name]
        );
        assert_eq!(j[name].peak_torque_nm, 12.0);
    }
}
