//! Integration tests of the simulator against physics with known answers.

mod bodies;
mod common;
mod conservation;
mod robot;
