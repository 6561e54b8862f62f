//! The walking pattern generator of Huang, Yokoi, Kajita et al., "Planning Walking Patterns
//! for a Biped Robot" (IEEE T-RA 2001), sections III–IV and appendices A–B, as pure math on a
//! [`model::RobotModel`] and a [`model::Terrain`].
//!
//! Foot trajectories (eqs. 1–6) and the hip trajectory (eqs. 7–9, plus a lateral spline built
//! the same way) are cubic splines ([`Spline`]); the hip parameters maximise the minimum
//! stability margin of the multibody ZMP (eqs. 11–14) over the steady step; joint angles come
//! from the model's analytic leg IK. See `docs/planner.md`.

mod spline;

pub use spline::{End, Spline, SplineError, solve_cyclic, solve_tridiagonal};
