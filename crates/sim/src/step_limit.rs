//! The largest time step the ground contact allows (checked before a run starts).
//!
//! The contact is a stiff spring between the ground and a light body: the foot. Linearised at
//! its static load F* (the robot's weight shared by one foot's sole spheres), a Hertz sphere
//! (eq. 20) has the stiffness k = dF/dδ = 1.5·K·δ*^0.5 = 1.5·K^(2/3)·F*^(1/3), the spring
//! law (eq. 19) k = K_f. On the lightest point it acts on — the effective mass of the foot at
//! a sole sphere, m_eff = 1 / (1/m + (r × n)ᵀ I⁻¹ (r × n)), the free foot's (lighter than the
//! foot held by its ankle) — it rings at ω = √(k / m_eff). Semi-implicit Euler is stable below
//! ω·dt = 2 but a touchdown is only resolved with several steps per period: the check asks
//! for [`STEPS_PER_CONTACT_PERIOD`] steps per period 2π/ω. With the default rubber sole
//! (E_m = 1e7 Pa) that is dt ≤ 0.69 ms; with E_m = 1e9 Pa, 0.15 ms (`docs/contact.md`, where
//! the runs that motivate the rule are measured).

use model::RobotModel;
use nalgebra::Vector3;

use crate::contact::{ContactParams, NormalLaw};

/// Steps per period of the sole's contact oscillation that a run needs: dt ≤ T_n / 20.
pub const STEPS_PER_CONTACT_PERIOD: f64 = 20.0;

/// The contact's natural oscillation on the robot and the largest time step it allows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactStepLimit {
    /// Static load per sole sphere: the weight over one foot's spheres, N.
    pub load_n: f64,
    /// Linearised normal stiffness per sphere at that load, N/m.
    pub stiffness_n_m: f64,
    /// The smallest effective mass of a foot at one of its sole spheres, kg.
    pub effective_mass_kg: f64,
    /// Natural angular frequency √(k / m_eff), rad/s.
    pub omega_rad_s: f64,
    /// Its period 2π/ω, s.
    pub period_s: f64,
    /// The largest allowed time step, period / [`STEPS_PER_CONTACT_PERIOD`], s.
    pub dt_max_s: f64,
}

/// The contact step limit of `model` on `contact` under gravity `g` (m/s²); `None` for a
/// model without sole spheres. Without gravity the static load is taken at standard gravity
/// (a foot pressed against the ground still rings).
pub fn contact_step_limit(
    model: &RobotModel,
    contact: &ContactParams,
    g: f64,
) -> Option<ContactStepLimit> {
    let g = if g > 0.0 { g } else { model::STANDARD_GRAVITY };
    let weight = model.total_mass() * g;
    let mut worst: Option<ContactStepLimit> = None;
    for &foot in &model.feet {
        let link = &model.links[foot];
        let n_spheres = link.contacts.len();
        if n_spheres == 0 || link.mass <= 0.0 {
            continue;
        }
        let load = weight / n_spheres as f64;
        let inv_inertia = link.inertia.try_inverse()?;
        for s in &link.contacts {
            // The contact point: the sphere's bottom, on the foot's own −z (a flat foot).
            let r = s.center - Vector3::new(0.0, 0.0, s.radius) - link.com;
            let rn = r.cross(&Vector3::z());
            let m_eff = 1.0 / (1.0 / link.mass + rn.dot(&(inv_inertia * rn)));
            let k = match contact.model {
                NormalLaw::Hertz => {
                    1.5 * contact.hertz_stiffness(s.radius).powf(2.0 / 3.0) * load.cbrt()
                }
                NormalLaw::SpringDamper { k, .. } => k,
            };
            let omega = (k / m_eff).sqrt();
            let period = std::f64::consts::TAU / omega;
            let limit = ContactStepLimit {
                load_n: load,
                stiffness_n_m: k,
                effective_mass_kg: m_eff,
                omega_rad_s: omega,
                period_s: period,
                dt_max_s: period / STEPS_PER_CONTACT_PERIOD,
            };
            if worst.is_none_or(|w| limit.dt_max_s < w.dt_max_s) {
                worst = Some(limit);
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped robot by hand, from the URDF's foot typed in: 3.3 kg, ixx 0.005 and
    /// iyy 0.01 kg m², spheres of 2 cm at x = 0.13 / −0.1 m, y = ±0.06 m, mass centre at
    /// x = 0.015 m (the heights drop out of r × z).
    #[test]
    fn the_shipped_robot_against_a_hand_calculation() {
        let model = RobotModel::default_biped();
        let c = ContactParams::default();
        let lim = contact_step_limit(&model, &c, model::STANDARD_GRAVITY).expect("has soles");
        let foot = &model.links[model.feet[0]];
        let weight = model.total_mass() * model::STANDARD_GRAVITY;
        let load = weight / foot.contacts.len() as f64;
        assert!((lim.load_n - load).abs() < 1e-9);
        // Hertz: K = 0.733 E √R; k = 1.5 K^(2/3) F^(1/3).
        let k_hertz = 0.733 * 1e7 * 0.02f64.sqrt();
        let k = 1.5 * k_hertz.powf(2.0 / 3.0) * load.powf(1.0 / 3.0);
        assert!((lim.stiffness_n_m - k).abs() < 1e-6 * k);
        // The lightest point: the one farthest from the mass centre, in the pitch and roll
        // inertia, with the foot's own numbers typed in.
        let m_eff_of = |x: f64, y: f64| {
            let (rx, ry) = (x - 0.015, y);
            1.0 / (1.0 / 3.3 + ry * ry / 0.005 + rx * rx / 0.01)
        };
        let m_min = [(0.13, 0.06), (0.13, -0.06), (-0.1, 0.06), (-0.1, -0.06)]
            .into_iter()
            .map(|(x, y)| m_eff_of(x, y))
            .fold(f64::INFINITY, f64::min);
        assert!(
            (lim.effective_mass_kg - m_min).abs() < 1e-9,
            "{} vs {m_min}",
            lim.effective_mass_kg
        );
        let omega = (k / m_min).sqrt();
        assert!((lim.dt_max_s - std::f64::consts::TAU / omega / 20.0).abs() < 1e-15);
        // The default step is inside the limit, and the limit scales as E^(-1/3).
        assert!(crate::DEFAULT_DT < lim.dt_max_s);
        let stiff = ContactParams { e_m: 1e9, ..c };
        let lim9 = contact_step_limit(&model, &stiff, model::STANDARD_GRAVITY).expect("has soles");
        let ratio = lim.dt_max_s / lim9.dt_max_s;
        assert!((ratio - 100f64.powf(1.0 / 3.0)).abs() < 1e-9, "{ratio}");
        assert!(lim9.dt_max_s < 2.5e-4 && lim9.dt_max_s > 1.25e-4);
    }

    #[test]
    fn the_spring_law_uses_its_own_stiffness() {
        let model = RobotModel::default_biped();
        let c = ContactParams {
            model: NormalLaw::SpringDamper { k: 1e6, d: 100.0 },
            ..ContactParams::default()
        };
        let lim = contact_step_limit(&model, &c, 0.0).expect("has soles");
        assert_eq!(lim.stiffness_n_m, 1e6);
        assert!((lim.omega_rad_s - (1e6 / lim.effective_mass_kg).sqrt()).abs() < 1e-9);
    }
}
