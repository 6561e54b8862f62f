//! Integration tests of the harness.

mod control;
mod log;
