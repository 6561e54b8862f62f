//! The planner's one error type.

use model::{IkError, Side};

use crate::hip::HipParams;

/// Everything that can make [`crate::Planner::plan`] fail.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A parameter is out of its valid range.
    #[error("invalid gait parameter {name} = {value}: {reason}")]
    InvalidParams {
        /// Parameter name (the `GaitParams` field).
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// The planned motion is out of the leg's reach or joint limits at some instant.
    #[error("t = {t:.3} s, step {step}, {leg} leg: {source}")]
    Ik {
        /// Time, s.
        t: f64,
        /// Step index (0-based).
        step: usize,
        /// Which leg.
        leg: Side,
        /// The IK's reason, with distances or angles.
        source: IkError,
    },
    /// No hip parameter candidate of the search is kinematically feasible.
    #[error(
        "no feasible hip trajectory: the best candidate (x_sd {:.3}, x_ed {:.3}, y_sd {:.3}, y_ed {:.3}) fails at t = {t:.3} s, step {step}, {leg} leg, {excess_m:.4} beyond the limit (the search keeps {} mm from full stretch and {} rad from joint limits): {source}",
        best.x_sd, best.x_ed, best.y_sd, best.y_ed, 1e3 * crate::body::IK_SLACK_M, crate::body::IK_SLACK_RAD
    )]
    NoFeasibleHip {
        /// The candidate that came closest.
        best: HipParams,
        /// Time of its first failure, s.
        t: f64,
        /// Step index.
        step: usize,
        /// Which leg.
        leg: Side,
        /// How far out of reach (m) or out of the joint limit (rad).
        excess_m: f64,
        /// The IK's reason.
        source: IkError,
    },
    /// A plan whose stability margin is not positive everywhere (only reported by
    /// [`crate::HipHeight::Auto`], which needs a stable walk).
    #[error("H_hmax {h_hmax:.3} m: the margin falls to {min_margin_m:.4} m at t = {t:.3} s")]
    Unstable {
        /// The hip height tried, m.
        h_hmax: f64,
        /// Minimum margin of that plan, m.
        min_margin_m: f64,
        /// When, s.
        t: f64,
    },
    /// [`crate::HipHeight::Auto`] found no feasible hip height down to its lower bound.
    #[error("hip height auto: nothing feasible down to H_hmax = {lowest_h_hmax:.3} m: {source}")]
    NoFeasibleHipHeight {
        /// Lowest H_hmax tried, m.
        lowest_h_hmax: f64,
        /// Why the lowest height failed.
        source: Box<PlanError>,
    },
}

/// How far an IK failure is beyond its limit (m for reach, rad for joint limits).
pub(crate) fn ik_excess(e: &IkError) -> f64 {
    match e {
        IkError::OutOfReach {
            distance_m,
            reach_m,
            ..
        } => distance_m - reach_m,
        IkError::TooClose {
            distance_m, min_m, ..
        } => min_m - distance_m,
        IkError::JointLimit {
            angle_rad,
            lower,
            upper,
            ..
        } => (lower - angle_rad).max(angle_rad - upper),
        _ => f64::INFINITY,
    }
}
