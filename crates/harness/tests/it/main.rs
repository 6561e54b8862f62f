//! Integration tests of the harness.

mod control;
