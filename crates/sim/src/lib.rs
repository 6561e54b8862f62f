//! The gaitlab simulator: a [`model::RobotModel`] in rapier3d-f64 with the paper's ground
//! contact (App. C), driven by known joint torques or a joint servo, and measured.
//!
//! Layers: [`Mechanism`] (a tree of rigid bodies) → [`World`] (rapier multibody + our contact
//! law + exact joint torques) → [`Simulation`] (the 12-joint robot: servo, saturation,
//! measurement, fall detection). Tests and small scenes use [`World`] directly.

mod config;
mod contact;
mod convert;
mod dense;
mod dynamics;
mod error;
mod mechanism;
mod rapier;
mod servo;
mod simulation;
mod sole;
mod state;
mod step_limit;
mod tree;
mod world;

pub use config::{
    DEFAULT_DT, EffortLimit, Engine, FallLimits, STANDARD_GRAVITY, ServoMode, SimConfig,
};
pub use servo::{ARMATURE_DAMPING_RATIO, Command, ServoGains, joint_inertia};
pub use simulation::{Simulation, foot_contacts};
pub use sole::{LayerSole, Shape, Sole, SolePoint, link_sole_points, sole_points, sole_rectangle};
pub use state::SimState;
pub use step_limit::{ContactStepLimit, STEPS_PER_CONTACT_PERIOD, contact_step_limit};

pub use contact::{ContactParams, ContactPoint, FrictionParams, NormalForce, NormalLaw};
pub use error::SimError;
pub use mechanism::{BodySpec, JointSpec, Mechanism};
pub use world::World;
