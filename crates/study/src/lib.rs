//! Studies over many runs of the harness's pipeline: [`mod@sweep`] (`gaitlab sweep`, grids
//! over scenario keys with their sizing tables and plots, the paper's Figs. 7–9),
//! [`mod@optimize`] (`gaitlab optimize`, the walking pattern that needs the smallest
//! actuators), [`mod@claims`] (`gaitlab claims`, a paper's claims on one fixed metric set with
//! their robustness) and `gaitlab bench`'s study rows. It depends on the harness, never the other way.

pub mod bench;
pub mod claims;
pub mod optimize;
pub mod sweep;

pub use bench::{bench_studies, load_studies};
pub use claims::{Claims, ClaimsOptions, run_claims};
pub use optimize::{OptimizeOptions, Outcome, Problem, optimize};
pub use sweep::{
    BUILTIN_STUDIES, Case, MAX_CASES, PLOT_CASES, SIZING_SAMPLES, Shard, Sweep, SweepOptions,
    finalize, merge, run_sweep,
};
