//! The fall diagnosis: since when each warning sign has held without a break, once per
//! control tick, for the "why did it fall" line of the summary and the log.

use model::NUM_JOINTS;

use super::{Events, Observer, Step};
use crate::error::HarnessError;

/// The measured margin below which the ZMP counts as on the support polygon's edge, m.
const EDGE_MARGIN: f64 = 1e-3;
/// Distance from a joint limit that counts as at the limit, rad.
const LIMIT_MARGIN: f64 = 0.01;

/// The start of the last uninterrupted stretch of each warning sign, in sim time.
#[derive(Debug, Default)]
pub(crate) struct FallWatch {
    /// Measured ZMP on the edge of the support polygon (or no contact) since.
    edge_since: Option<f64>,
    /// A touching sole sphere sliding since.
    slip_since: Option<f64>,
    /// A joint within [`LIMIT_MARGIN`] of its URDF limit since (joint index, time).
    limit_since: Option<(usize, f64)>,
}

/// `since` kept while `on` holds, started at `t` when it begins, cleared when it ends.
fn stretch(on: bool, since: Option<f64>, t: f64) -> Option<f64> {
    if on { since.or(Some(t)) } else { None }
}

impl FallWatch {
    /// The "why did it fall" line, with the time the ZMP first left the support polygon.
    pub(crate) fn describe(&self, first_zmp_exit: Option<f64>) -> String {
        let mut parts = Vec::new();
        match self.edge_since {
            Some(t) => parts.push(format!(
                "the measured ZMP had been on the edge of the support polygon since t = {t:.3} s"
            )),
            None => parts
                .push("the measured ZMP was inside the support polygon until the end".to_string()),
        }
        if let Some(t) = first_zmp_exit {
            parts.push(format!("it first left the support polygon at t = {t:.3} s"));
        }
        match self.slip_since {
            Some(t) => parts.push(format!("a sole was slipping since t = {t:.3} s")),
            None => parts.push("no slip".to_string()),
        }
        match self.limit_since {
            Some((i, t)) => parts.push(format!(
                "{} at its limit since t = {t:.3} s",
                model::JOINT_NAMES[i]
            )),
            None => parts.push("no joint at its limit".to_string()),
        }
        parts.join("; ")
    }
}

impl Observer for FallWatch {
    fn on_tick(&mut self, step: &Step<'_>, _events: &mut Events) -> Result<(), HarnessError> {
        let st = step.state;
        let on_edge = st.margin.is_none_or(|m| m < EDGE_MARGIN);
        self.edge_since = stretch(on_edge, self.edge_since, st.t);
        let slipping = st.contacts.iter().any(|c| c.in_contact && c.sliding);
        self.slip_since = stretch(slipping, self.slip_since, st.t);
        let at_limit = (0..NUM_JOINTS).find(|&i| {
            let j = step.model.actuated_joint(i);
            st.q[i] < j.lower + LIMIT_MARGIN || st.q[i] > j.upper - LIMIT_MARGIN
        });
        self.limit_since = match (at_limit, self.limit_since) {
            (Some(i), None) => Some((i, st.t)),
            (Some(_), since) => since,
            (None, _) => None,
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::{hold, standing, step};
    use super::*;

    #[test]
    fn each_sign_dates_from_the_start_of_its_last_unbroken_stretch() {
        let (model, reference, mut st) = standing();
        let cmd = hold(&reference);
        let mut watch = FallWatch::default();
        let mut events = Events::default();
        let knee = model::JOINT_NAMES
            .iter()
            .position(|n| *n == "l_knee")
            .unwrap();
        let upper = model.actuated_joint(knee).upper;
        let bent = reference.q[knee];
        // Edge at t = 1, inside at 2, edge again from 3; knee at its limit from 2 on.
        for (t, margin, q) in [
            (1.0, 0.0, bent),
            (2.0, 0.05, upper),
            (3.0, 0.0, upper),
            (4.0, 0.0, upper),
        ] {
            st.t = t;
            st.margin = Some(margin);
            st.q[knee] = q;
            watch
                .on_tick(&step(&model, &reference, &cmd, &st, 1), &mut events)
                .unwrap();
        }
        let line = watch.describe(Some(3.5));
        assert!(
            line.contains("edge of the support polygon since t = 3.000 s"),
            "{line}"
        );
        assert!(
            line.contains("first left the support polygon at t = 3.500 s"),
            "{line}"
        );
        assert!(
            line.contains("l_knee at its limit since t = 2.000 s"),
            "{line}"
        );
        assert!(line.contains("no slip"), "{line}");
    }
}
