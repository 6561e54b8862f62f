//! gaitlab's scenarios: a TOML file (`scenarios/*.toml`, `docs/scenarios.md`) names a robot,
//! the gait, the ground, the contact, the servo, the simulation and the controller. This crate
//! reads it ([`LoadedScenario`], [`ScenarioFile`]: the schema, unknown keys refused) and
//! resolves it ([`resolve`] → [`Resolved`]: every default filled in, every value checked
//! against its range, the message naming the file, line, key and allowed range). It plans and
//! simulates nothing; the harness runs what it resolves.

mod error;
mod file;
mod resolve;

pub use error::{ScenarioError, num_text};
pub use file::{LoadedScenario, ScenarioFile, read_text, toml_error};
pub use resolve::{Resolved, resolve};

/// The built-in default scenario (the paper's Fig. 5), as commented TOML: the text of
/// `scenarios/level_ground.toml`, which `gaitlab run` uses when given no scenario.
pub const DEFAULT_SCENARIO_TOML: &str = include_str!("../../../scenarios/level_ground.toml");
