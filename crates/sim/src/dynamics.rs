//! The seam between the world ([`crate::World`]: the contact law and its semi-implicit solve,
//! the joint springs, the measurement) and the engines that step the equations of motion of its
//! [`Mechanism`]: gaitlab's tree dynamics (`tree.rs`, the default) and rapier's multibody
//! (`rapier.rs`). The world talks to an engine only through [`Dynamics`]; a third engine is one
//! more file implementing it, a variant of [`Engine`] and an arm in [`build`].

use nalgebra::{DMatrixViewMut, Isometry3, Vector3};

use crate::config::Engine;
use crate::error::SimError;
use crate::mechanism::Mechanism;

/// The equations of motion of one [`Mechanism`], as the world steps them. Indices: `b` a body
/// (the mechanism's body order), `k` a revolute joint (body order, [`Mechanism::revolute_bodies`]).
/// Poses and velocities are world-frame. One step is [`Dynamics::begin_step`], then any number
/// of [`Dynamics::add_force_at_point`] and one [`Dynamics::add_joint_torques`], then
/// [`Dynamics::advance`].
/// An engine is `Any` (a `&dyn Dynamics` upcasts to `&dyn Any`), so that its own tests can reach
/// it through the world.
pub(crate) trait Dynamics: std::any::Any {
    /// Which engine this is.
    fn engine(&self) -> Engine;
    /// Generalised velocity dimension (6 + joints for a free root).
    fn ndofs(&self) -> usize;
    /// Angle of revolute joint `k`, rad (not wrapped).
    fn q(&self, k: usize) -> f64;
    /// Rate of revolute joint `k`, rad/s.
    fn qd(&self, k: usize) -> f64;
    /// World-frame axis of revolute joint `k`.
    fn joint_axis(&self, k: usize) -> Vector3<f64>;
    /// `world_from_body` of body `b`.
    fn body_pose(&self, b: usize) -> Isometry3<f64>;
    /// World position of body `b`'s centre of mass, m.
    fn body_com(&self, b: usize) -> Vector3<f64>;
    /// Linear velocity of body `b`'s centre of mass and its angular velocity.
    fn body_velocity(&self, b: usize) -> (Vector3<f64>, Vector3<f64>);
    /// Velocity of the world point `p` moving with body `b`.
    fn velocity_at_point(&self, b: usize, p: &Vector3<f64>) -> Vector3<f64>;
    /// Sets the velocity of a standalone body (one that belongs to no multibody); `false`, and
    /// nothing changed, for any other body.
    fn set_body_velocity(&mut self, b: usize, lin: &Vector3<f64>, ang: &Vector3<f64>) -> bool;
    /// Sets the free root's mass-centre and angular velocity (ignored for a fixed root) and one
    /// rate per revolute joint (`qd` has one per joint: the world checks it); `false`, and
    /// nothing changed, without a multibody.
    fn set_velocities(&mut self, lin: &Vector3<f64>, ang: &Vector3<f64>, qd: &[f64]) -> bool;
    /// The implicit spring and damper of revolute joint `k` (see [`crate::World::set_joint_spring`]).
    fn set_joint_spring(&mut self, k: usize, kp: f64, q_ref: f64, kd: f64);
    /// The armature of revolute joint `k`, kg m², added to its diagonal of the mass matrix.
    fn set_joint_armature(&mut self, k: usize, a: f64);
    /// Starts a step of length `dt` at the current state: clears the applied loads and prepares
    /// what [`Dynamics::inverse_inertia`] and [`Dynamics::advance`] need. `Err(why)` if the
    /// step cannot be taken (the state is left as it is).
    fn begin_step(&mut self, dt: f64) -> Result<(), &'static str>;
    /// The body-space inverse inertia of `bodies` (6 rows each: mass-centre velocity, angular
    /// velocity) into `wb`, zeroed by the caller: `J_b·M̃⁻¹·J_bᵀ` of the step's augmented mass
    /// matrix for multibody links, `diag(I/m, I_w⁻¹)` for standalone bodies. `false` if not
    /// available for this state (the caller then keeps the explicit damping).
    fn inverse_inertia(&mut self, bodies: &[usize], wb: &mut DMatrixViewMut<'_, f64>) -> bool;
    /// Adds the force `f` acting at the world point `p` of body `b` to this step's loads.
    fn add_force_at_point(&mut self, b: usize, f: &Vector3<f64>, p: &Vector3<f64>);
    /// Adds the joint torques `tau` (one per revolute joint, N·m: on the child, and the opposite
    /// on the parent) to this step's loads.
    fn add_joint_torques(&mut self, tau: &[f64]);
    /// Integrates the step begun by [`Dynamics::begin_step`] under `gravity` (m/s², world).
    fn advance(&mut self, dt: f64, gravity: &Vector3<f64>);
}

/// The engine `engine` for `mech` (validated, `q0` one angle per revolute joint) with the root
/// at `world_from_root`, all velocities zero, stepping at `dt` under `gravity` (m/s², down).
pub(crate) fn build(
    engine: Engine,
    mech: &Mechanism,
    dt: f64,
    gravity: f64,
    world_from_root: &Isometry3<f64>,
    q0: &[f64],
) -> Result<Box<dyn Dynamics>, SimError> {
    Ok(match engine {
        Engine::Tree => Box::new(crate::tree::Tree::for_world(mech, dt, world_from_root, q0)?),
        Engine::Rapier => Box::new(crate::rapier::RapierDyn::new(
            mech,
            dt,
            gravity,
            world_from_root,
            q0,
        )?),
    })
}
