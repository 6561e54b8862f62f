//! Integration tests of the planner on the shipped Table I biped.

mod plan;
mod rough;
