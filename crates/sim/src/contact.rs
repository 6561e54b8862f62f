//! Ground contact law (App. C, eqs. 19–21 with ERRATA item 3) and its parameters.
//!
//! Normal force per sphere, penetration δ > 0, penetration velocity v_p (positive while the
//! sphere moves into the ground):
//! - [`NormalLaw::Hertz`] (eq. 20, corrected): F_n = K·δ^1.5·[1 + k·s(v_p)],
//!   K = 0.733·E_m·√R, k = (1 − Cr²)/(1 + Cr²), s = tanh(2.5·v_p/v_t) for |v_p| < v_t and
//!   ±0.99 beyond. The bracket never drops below 1 − 0.99·k > 0: the force is never negative.
//! - [`NormalLaw::SpringDamper`] (eq. 19): F_n = K_f·δ + D_f·δ̇, deliberately not clipped, so
//!   the pulling (negative) force the paper criticises can be shown.
//!
//! Friction (eq. 21, |F_t| ≤ μ·F_n) is a bristle (spring anchor) model that gives true
//! stiction: see [`FrictionParams`].

use nalgebra::Vector3;

use model::Side;

/// The normal-force law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalLaw {
    /// Hertz sphere-on-plane with the Cr-dependent damping bracket (eq. 20, ERRATA 3).
    Hertz,
    /// Linear spring–damper (eq. 19).
    SpringDamper {
        /// K_f: stiffness, N/m.
        k: f64,
        /// D_f: damping, N·s/m.
        d: f64,
    },
}

/// Tangential (friction) model: a bristle anchored on the ground where the sphere first
/// touched. While |F_t| ≤ μ·F_n the sphere sticks: F_t = −k_b·z − c_b·ż with z the tangential
/// displacement from the anchor (pre-sliding displacement at most μ·F_n / k_b). When the trial
/// force exceeds μ·F_n the force is clipped to μ·F_n and the anchor is dragged along
/// (sliding, Coulomb). The anchor is dropped when the sphere leaves the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionParams {
    /// k_b: bristle stiffness per sphere, N/m.
    pub stiffness: f64,
    /// c_b: bristle damping per sphere, N·s/m.
    pub damping: f64,
}

impl Default for FrictionParams {
    fn default() -> Self {
        FrictionParams {
            stiffness: 5.0e4,
            damping: 300.0,
        }
    }
}

/// Parameters of the ground contact. Defaults: a hard rubber sole on a rigid floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParams {
    /// Normal law (default [`NormalLaw::Hertz`]).
    pub model: NormalLaw,
    /// E_m: Young's modulus of the contacting material, Pa (eq. 20). Default 1e7 (hard rubber).
    pub e_m: f64,
    /// C_r: coefficient of restitution (eq. 20). Default 0.5.
    pub cr: f64,
    /// v_t: transition velocity of the damping bracket, m/s (eq. 20). Default 0.1.
    pub v_t: f64,
    /// μ: friction coefficient (eq. 21). Default 0.8 (rubber on concrete or wood).
    pub mu: f64,
    /// Bristle friction regularisation.
    pub friction: FrictionParams,
    /// Treat the damping terms (normal bracket slope and bristle damping) semi-implicitly
    /// through the contact-space inverse inertia (default `true`); `false` is the plain explicit
    /// force, kept to show its time-step limit.
    pub implicit_damping: bool,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams {
            model: NormalLaw::Hertz,
            e_m: 1.0e7,
            cr: 0.5,
            v_t: 0.1,
            mu: 0.8,
            friction: FrictionParams::default(),
            implicit_damping: true,
        }
    }
}

/// The normal force of one sphere and its pieces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalForce {
    /// F_n, N (eq. 20 or 19).
    pub total: f64,
    /// Elastic part: K·δ^1.5 (Hertz) or K_f·δ (spring–damper), N.
    pub elastic: f64,
    /// ∂F_n/∂v_p, N·s/m: the damping slope used by the semi-implicit treatment.
    pub slope: f64,
}

impl ContactParams {
    /// K = 0.733·E_m·√R: the Hertz constant of a sphere of radius `r` on a plane, N/m^1.5.
    pub fn hertz_stiffness(&self, r: f64) -> f64 {
        0.733 * self.e_m * r.sqrt()
    }

    /// k = (1 − Cr²)/(1 + Cr²) (eq. 20, ERRATA 3).
    pub fn damping_factor(&self) -> f64 {
        (1.0 - self.cr * self.cr) / (1.0 + self.cr * self.cr)
    }

    /// s(v_p) and ds/dv_p: tanh(2.5 v_p / v_t) below v_t, ±0.99 at and beyond.
    pub fn bracket(&self, v_p: f64) -> (f64, f64) {
        if v_p.abs() < self.v_t {
            let th = (2.5 * v_p / self.v_t).tanh();
            (th, 2.5 / self.v_t * (1.0 - th * th))
        } else {
            (0.99 * v_p.signum(), 0.0)
        }
    }

    /// Normal force at penetration `delta` (m, > 0) and penetration velocity `v_p` (m/s) for a
    /// sphere of radius `r` (m).
    pub fn normal_force(&self, r: f64, delta: f64, v_p: f64) -> NormalForce {
        match self.model {
            NormalLaw::Hertz => {
                let elastic = self.hertz_stiffness(r) * delta.powf(1.5);
                let k = self.damping_factor();
                let (s, ds) = self.bracket(v_p);
                NormalForce {
                    total: (elastic * (1.0 + k * s)).max(0.0),
                    elastic,
                    slope: elastic * k * ds,
                }
            }
            NormalLaw::SpringDamper { k, d } => NormalForce {
                total: k * delta + d * v_p,
                elastic: k * delta,
                slope: d,
            },
        }
    }

    /// Damping part of the normal force, F_n − elastic, and its slope ∂/∂v_p, for an elastic
    /// part `elastic` (N) at penetration velocity `v_p` (m/s).
    pub fn damping_force(&self, elastic: f64, v_p: f64) -> (f64, f64) {
        match self.model {
            NormalLaw::Hertz => {
                let k = self.damping_factor();
                let (s, ds) = self.bracket(v_p);
                (elastic * k * s, elastic * k * ds)
            }
            NormalLaw::SpringDamper { d, .. } => (d * v_p, d),
        }
    }

    /// Static penetration of one sphere of radius `r` carrying `load` N: the δ* with
    /// elastic force = load, m. Hertz: δ* = (load / K)^(2/3).
    pub fn static_penetration(&self, r: f64, load: f64) -> f64 {
        match self.model {
            NormalLaw::Hertz => (load / self.hertz_stiffness(r)).powf(2.0 / 3.0),
            NormalLaw::SpringDamper { k, .. } => load / k,
        }
    }
}

/// One contact sphere's measurement at a step. One entry per sphere of the mechanism, always
/// present (`in_contact` false and zero force when the sphere is off the ground).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPoint {
    /// Foot (the body's [`crate::BodySpec::side`]).
    pub side: Side,
    /// Index of the sphere in its body's sphere list ([`model::Link::contacts`] order).
    pub sphere: usize,
    /// Body (link) index carrying the sphere.
    pub body: usize,
    /// Whether the sphere penetrates the ground.
    pub in_contact: bool,
    /// Where the force is applied: the projection of the sphere centre on the ground plane,
    /// world frame, m.
    pub position: Vector3<f64>,
    /// δ: penetration depth, m (negative: clearance above the ground).
    pub penetration: f64,
    /// Upward unit normal of the ground under the sphere.
    pub normal: Vector3<f64>,
    /// Contact force on the robot, world frame, N (normal + friction).
    pub force: Vector3<f64>,
    /// Whether friction was saturated at μ·F_n (sliding) at this step.
    pub sliding: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hertz_bracket_limits_and_sign() {
        let p = ContactParams::default();
        let k = p.damping_factor();
        assert!((k - 0.6).abs() < 1e-12);
        let f0 = p.normal_force(0.02, 1e-3, 0.0);
        assert!((f0.total - f0.elastic).abs() < 1e-12);
        // Fast approach / separation: 1 ± 0.99 k.
        let fa = p.normal_force(0.02, 1e-3, 5.0);
        let fs = p.normal_force(0.02, 1e-3, -5.0);
        assert!((fa.total / f0.elastic - (1.0 + 0.99 * k)).abs() < 1e-12);
        assert!((fs.total / f0.elastic - (1.0 - 0.99 * k)).abs() < 1e-12);
        assert!(fs.total > 0.0);
        // Slope is the derivative of the tanh branch.
        let h = 1e-7;
        let num = (p.normal_force(0.02, 1e-3, 0.03 + h).total
            - p.normal_force(0.02, 1e-3, 0.03 - h).total)
            / (2.0 * h);
        let an = p.normal_force(0.02, 1e-3, 0.03).slope;
        assert!((num - an).abs() < 1e-5 * an.abs());
    }

    #[test]
    fn spring_damper_goes_negative() {
        let p = ContactParams {
            model: NormalLaw::SpringDamper { k: 1e5, d: 1e3 },
            ..ContactParams::default()
        };
        assert!(p.normal_force(0.02, 1e-3, -1.0).total < 0.0);
    }

    #[test]
    fn static_penetration_inverts_hertz() {
        let p = ContactParams::default();
        let d = p.static_penetration(0.02, 100.0);
        assert!((p.normal_force(0.02, d, 0.0).total - 100.0).abs() < 1e-9);
    }
}
