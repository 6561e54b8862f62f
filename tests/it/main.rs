//! Cross-crate integration tests: scenario files, bad input, runs, logs, determinism, sweeps.

mod input;
mod newton;
mod run;
mod trust;
mod zmp;
