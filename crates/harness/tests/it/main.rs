//! Integration tests of the harness.

mod log;
