//! The walking pattern generator of Huang, Yokoi, Kajita et al., "Planning Walking Patterns
//! for a Biped Robot" (IEEE T-RA 2001), sections III–IV and appendices A–B, as pure math on a
//! [`model::RobotModel`] and a [`model::Terrain`].
//!
//! Foot trajectories (eqs. 1–6) and the hip trajectory (eqs. 7–9, plus a lateral spline built
//! the same way) are cubic splines ([`Spline`]); the hip parameters maximise the minimum
//! stability margin of the multibody ZMP (eqs. 11–14) over the steady step; joint angles come
//! from the model's analytic leg IK. See `docs/planner.md`.

mod body;
mod error;
mod foot;
mod hip;
mod params;
mod pattern;
mod phases;
mod search;
mod spline;
mod unload;
mod zmp;

pub use error::PlanError;
pub use foot::Contact;
pub use hip::HipParams;
pub use params::{
    ApexHeight, FootAngle, FootEnds, GaitParams, HipFamily, HipHeight, PivotMode, SearchMethod,
    SearchParams, Stance,
};
pub use pattern::{
    FootPlan, FootSample, MAX_FOOT_ANGLE_RAD, PIVOT_DIG_ROUNDING, PatternSample, PivotDig, Planner,
    SampleScratch, Support, WalkingPattern, foot_trajectories, min_steps, warm_threads,
};
pub use phases::Phase;
pub use spline::{End, Spline, SplineError, solve_cyclic, solve_tridiagonal};
pub use unload::{LiftoffLoad, field_shares};
pub use zmp::{GRAVITY, zmp_from_poses};
