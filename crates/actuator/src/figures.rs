//! The figures that size a joint's actuator, from its torque and speed at every simulator
//! step (`docs/actuators.md` defines each one).
//!
//! Conventions, fixed before any comparison:
//! - **Windowed** values are the trailing moving mean of the signed quantity over `window`
//!   seconds (over the samples so far while the window fills), then its magnitude: the demand
//!   an actuator of that bandwidth sees. **Raw** values are single samples.
//! - **Parts** of a run: `Start` (the plan's start phase), `Steady` (its periodic steps: the
//!   walking the paper's figures show), `Stop` (the end phase and the standing after it). The
//!   thermal figure is the RMS over the steady part; the start and the stop are reported apart.
//! - **Power** p = τ q̇ at the joint: motoring where p > 0 (the actuator drives the joint),
//!   regenerating where p < 0 (the joint drives the actuator). Means are over the steady part.
//! - **Utilisation** of a limit is demand / limit, 1 = at the limit; each comes with the
//!   instant that sets it.

use serde::{Deserialize, Serialize};

use crate::spec::Actuator;

/// Which part of a run a sample belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Part {
    /// The plan's start phase (from rest into the first steps).
    Start,
    /// The plan's steady (periodic) steps.
    Steady,
    /// The plan's end phase and the standing after the plan.
    Stop,
}

/// One joint's samples at every simulator step.
#[derive(Debug, Clone, Copy)]
pub struct Series<'a> {
    /// Simulator time step, s.
    pub dt: f64,
    /// Sample times, s.
    pub t: &'a [f64],
    /// Joint torque τ, N m.
    pub tau: &'a [f64],
    /// Joint speed q̇, rad/s.
    pub qd: &'a [f64],
    /// The part of the run of each sample.
    pub part: &'a [Part],
}

/// A figure and the instant that sets it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct At {
    /// The value.
    pub value: f64,
    /// When, s (the first time it is reached).
    pub t_s: f64,
}

impl At {
    fn max_with(&mut self, v: f64, t: f64) {
        if v > self.value {
            self.value = v;
            self.t_s = t;
        }
    }
}

/// One speed band of the torque–speed envelope.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Lower edge of |q̇|, rad/s (inclusive).
    pub speed_min_rad_s: f64,
    /// Upper edge of |q̇|, rad/s (exclusive).
    pub speed_max_rad_s: f64,
    /// Largest windowed |τ| among the samples whose windowed |q̇| lies in the band, N m.
    pub peak_torque_nm: f64,
    /// When, s.
    pub t_s: f64,
    /// The actuator's peak output torque at the band's upper edge (the band's weakest
    /// speed), N m; absent without an actuator.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator_peak_nm: Option<f64>,
    /// Its continuous output torque at the upper edge, N m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuator_continuous_nm: Option<f64>,
}

/// Mechanical power at the joint.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Power {
    /// Mean of max(p, 0) over the steady part, W.
    pub motoring_mean_w: f64,
    /// Mean of max(−p, 0) over the steady part, W.
    pub regenerating_mean_w: f64,
    /// Largest p, raw.
    pub motoring_peak_w: At,
    /// Largest −p, raw.
    pub regenerating_peak_w: At,
    /// Largest windowed mean of p.
    pub motoring_peak_window_w: At,
    /// Largest windowed mean of −p.
    pub regenerating_peak_window_w: At,
    /// Largest windowed mean of p at a step of the steady part (the peak of the periodic
    /// gait, as the windowed torque and speed peaks `…_window_steady` of the run summary).
    pub motoring_peak_window_steady_w: At,
    /// ∫ max(p, 0) dt over the steady part, J.
    pub positive_work_steady_j: f64,
    /// ∫ max(−p, 0) dt over the steady part, J.
    pub negative_work_steady_j: f64,
}

/// Root-mean-square torque by part, N m (0 for a part with no samples).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Rms {
    /// Over the steady part: the thermal figure.
    pub steady_nm: f64,
    /// Over the start.
    pub start_nm: f64,
    /// Over the stop and the standing after it.
    pub stop_nm: f64,
    /// Over the whole run.
    pub whole_nm: f64,
}

/// The demand at the joint, independent of any actuator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Demand {
    /// Largest |τ|, raw, N m.
    pub peak_torque_nm: At,
    /// Largest windowed |τ|, N m.
    pub peak_torque_window_nm: At,
    /// Largest |q̇|, raw, rad/s.
    pub peak_speed_rad_s: At,
    /// Largest windowed |q̇|, rad/s.
    pub peak_speed_window_rad_s: At,
    /// RMS torque by part.
    pub rms_torque: Rms,
    /// Mechanical power.
    pub power: Power,
    /// Width of the envelope's speed bands, rad/s.
    pub band_width_rad_s: f64,
    /// Torque–speed envelope: per speed band, the largest windowed torque (windowed
    /// operating points, bands from 0 to the largest windowed speed).
    pub envelope: Vec<Band>,
}

/// How close the demand comes to one limit of the actuator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Utilisation {
    /// Demand / limit (1 = at the limit).
    pub ratio: f64,
    /// The instant that sets it, s (null for a figure over a part, such as the RMS).
    pub t_s: Option<f64>,
    /// What limits: which curve or rating.
    pub limit: String,
}

/// The verdict of one actuator on one joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// The actuator's name.
    pub actuator: String,
    /// All four utilisations at most 1.
    pub pass: bool,
    /// Windowed motor torque against the motor's peak envelope at its speed (over the samples
    /// within the top speed; beyond it, `speed` fails), or the windowed
    /// gearbox output torque (the joint torque less the simulated armature's share) against
    /// its peak, whichever is higher.
    pub peak: Utilisation,
    /// Steady-part RMS of the motor torque against its continuous torque, or of the gearbox's
    /// output torque against its rating, whichever is higher.
    pub continuous: Utilisation,
    /// Windowed |q̇| against the actuator's top joint speed.
    pub speed: Utilisation,
    /// Windowed motor mechanical power against the motor's largest power on its envelope.
    pub power: Utilisation,
    /// Reflected inertia J_r N² the joint carries, kg m².
    pub reflected_inertia_kg_m2: f64,
    /// Largest windowed motor torque, N m (rotor inertia and gearbox losses included).
    pub motor_peak_torque_nm: f64,
    /// Steady-part RMS motor torque, N m.
    pub motor_rms_torque_steady_nm: f64,
    /// Mean copper loss (τ_m / k_t)² R over the steady part, W (null without k_t and R).
    pub copper_loss_mean_w: Option<f64>,
    /// Mean electrical input power (motor mechanical power + copper loss) over the steady
    /// part, W (null without k_t and R).
    pub electrical_mean_w: Option<f64>,
    /// The actuator's joint-side curves for plots: (joint speed rad/s, peak N m, continuous
    /// N m) at 33 speeds from 0 to its top speed.
    pub output_curve: Vec<[f64; 3]>,
    /// Largest winding temperature rise of the first-order thermal model
    /// R_th P_cu filtered by τ_th over the run, K (null without R_th, τ_th, k_t, R).
    pub winding_rise_k: Option<f64>,
}

/// The trailing moving mean of `x` over `n` samples (over the samples so far at the start).
pub fn window_mean(x: &[f64], n: usize) -> Vec<f64> {
    let n = n.max(1);
    let mut out = Vec::with_capacity(x.len());
    let mut sum = 0.0;
    for (k, &v) in x.iter().enumerate() {
        sum += v;
        if k >= n {
            sum -= x[k - n];
        }
        out.push(sum / (k + 1).min(n) as f64);
    }
    out
}

fn window_len(dt: f64, window: f64) -> usize {
    ((window / dt).round() as usize).max(1)
}

fn rms_where(x: &[f64], part: &[Part], want: Option<Part>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (v, p) in x.iter().zip(part) {
        if want.is_none_or(|w| w == *p) {
            s += v * v;
            n += 1;
        }
    }
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

/// The joint's demand over a run, windowed over `window` s, envelope bands `band` rad/s wide.
pub fn demand(s: &Series<'_>, window: f64, band: f64) -> Demand {
    let n = window_len(s.dt, window);
    let tau_w = window_mean(s.tau, n);
    let qd_w = window_mean(s.qd, n);
    let p: Vec<f64> = s.tau.iter().zip(s.qd).map(|(a, b)| a * b).collect();
    let p_w = window_mean(&p, n);
    let (mut pt, mut ptw, mut ps, mut psw) =
        (At::default(), At::default(), At::default(), At::default());
    let mut pow = Power::default();
    let mut steady = 0usize;
    for k in 0..s.t.len() {
        let t = s.t[k];
        pt.max_with(s.tau[k].abs(), t);
        ptw.max_with(tau_w[k].abs(), t);
        ps.max_with(s.qd[k].abs(), t);
        psw.max_with(qd_w[k].abs(), t);
        pow.motoring_peak_w.max_with(p[k], t);
        pow.regenerating_peak_w.max_with(-p[k], t);
        pow.motoring_peak_window_w.max_with(p_w[k], t);
        pow.regenerating_peak_window_w.max_with(-p_w[k], t);
        if s.part[k] == Part::Steady {
            steady += 1;
            pow.motoring_peak_window_steady_w.max_with(p_w[k], t);
            pow.positive_work_steady_j += p[k].max(0.0) * s.dt;
            pow.negative_work_steady_j += (-p[k]).max(0.0) * s.dt;
        }
    }
    if steady > 0 {
        let dur = steady as f64 * s.dt;
        pow.motoring_mean_w = pow.positive_work_steady_j / dur;
        pow.regenerating_mean_w = pow.negative_work_steady_j / dur;
    }
    let nb = ((psw.value / band).floor() as usize) + 1;
    let mut envelope: Vec<Band> = (0..nb)
        .map(|b| Band {
            speed_min_rad_s: b as f64 * band,
            speed_max_rad_s: (b + 1) as f64 * band,
            peak_torque_nm: 0.0,
            t_s: 0.0,
            actuator_peak_nm: None,
            actuator_continuous_nm: None,
        })
        .collect();
    for k in 0..s.t.len() {
        let b = ((qd_w[k].abs() / band).floor() as usize).min(nb - 1);
        let e = &mut envelope[b];
        if tau_w[k].abs() > e.peak_torque_nm {
            e.peak_torque_nm = tau_w[k].abs();
            e.t_s = s.t[k];
        }
    }
    Demand {
        peak_torque_nm: pt,
        peak_torque_window_nm: ptw,
        peak_speed_rad_s: ps,
        peak_speed_window_rad_s: psw,
        rms_torque: Rms {
            steady_nm: rms_where(s.tau, s.part, Some(Part::Steady)),
            start_nm: rms_where(s.tau, s.part, Some(Part::Start)),
            stop_nm: rms_where(s.tau, s.part, Some(Part::Stop)),
            whole_nm: rms_where(s.tau, s.part, None),
        },
        power: pow,
        band_width_rad_s: band,
        envelope,
    }
}

/// The joint's demand set against actuator `a` (window as [`demand`]); fills the envelope's
/// actuator columns of `d`. `sim_armature` is the reflected inertia the simulated joint
/// already carried, kg m² (0 when the actuator was not in the dynamics): the gearbox then
/// carries τ − sim_armature·α, the rotor's own share being the motor's J_r N α.
pub fn verdict(
    s: &Series<'_>,
    window: f64,
    a: &Actuator,
    sim_armature: f64,
    d: &mut Demand,
) -> Verdict {
    let n = window_len(s.dt, window);
    let g = &a.gearbox;
    // Joint acceleration by central differences of q̇ (one-sided at the ends).
    let len = s.qd.len();
    let acc: Vec<f64> = (0..len)
        .map(|k| {
            if len < 2 {
                0.0
            } else if k == 0 {
                (s.qd[1] - s.qd[0]) / s.dt
            } else if k == len - 1 {
                (s.qd[k] - s.qd[k - 1]) / s.dt
            } else {
                (s.qd[k + 1] - s.qd[k - 1]) / (2.0 * s.dt)
            }
        })
        .collect();
    let tau_out: Vec<f64> = (0..len).map(|k| s.tau[k] - sim_armature * acc[k]).collect();
    let tm: Vec<f64> = (0..len)
        .map(|k| a.motor_torque(tau_out[k], s.qd[k], acc[k]))
        .collect();
    let tm_w = window_mean(&tm, n);
    let tau_w = window_mean(&tau_out, n);
    let qd_w = window_mean(s.qd, n);
    let pm: Vec<f64> = (0..len).map(|k| tm[k] * s.qd[k] * g.ratio).collect();
    let pm_w = window_mean(&pm, n);
    let top = a.max_output_speed();
    let p_max = a.motor_max_power();
    let mut peak_motor = (0.0f64, 0.0f64);
    let mut peak_gear = (0.0f64, 0.0f64);
    let mut speed = (0.0f64, 0.0f64);
    let mut power = (0.0f64, 0.0f64);
    let mut motor_peak_torque = 0.0f64;
    let worse = |best: &mut (f64, f64), r: f64, t: f64| {
        if r > best.0 {
            *best = (r, t);
        }
    };
    for k in 0..len {
        let t = s.t[k];
        let w_m = qd_w[k] * g.ratio;
        // Beyond the top speed the envelope is zero: that sample fails the speed limit, and
        // the peak-torque utilisation is taken where the motor still has an envelope.
        let avail = a.motor_peak_at(w_m);
        if avail > 0.0 {
            worse(&mut peak_motor, tm_w[k].abs() / avail, t);
        }
        worse(&mut peak_gear, tau_w[k].abs() / g.peak_output_torque_nm, t);
        worse(&mut speed, qd_w[k].abs() / top, t);
        worse(&mut power, pm_w[k].abs() / p_max, t);
        motor_peak_torque = motor_peak_torque.max(tm_w[k].abs());
    }
    let motor_rms = rms_where(&tm, s.part, Some(Part::Steady));
    let joint_rms = rms_where(&tau_out, s.part, Some(Part::Steady));
    let cont_motor = motor_rms / a.motor.continuous_torque_nm;
    let cont_gear = joint_rms / g.rated_output_torque_nm;
    let peak = if peak_motor.0 >= peak_gear.0 {
        Utilisation {
            ratio: peak_motor.0,
            t_s: Some(peak_motor.1),
            limit: "motor peak torque–speed envelope".into(),
        }
    } else {
        Utilisation {
            ratio: peak_gear.0,
            t_s: Some(peak_gear.1),
            limit: "gearbox peak output torque".into(),
        }
    };
    let continuous = if cont_motor >= cont_gear {
        Utilisation {
            ratio: cont_motor,
            t_s: None,
            limit: "motor continuous torque (steady RMS)".into(),
        }
    } else {
        Utilisation {
            ratio: cont_gear,
            t_s: None,
            limit: "gearbox rated output torque (steady RMS)".into(),
        }
    };
    let speed = Utilisation {
        ratio: speed.0,
        t_s: Some(speed.1),
        limit: "top joint speed".into(),
    };
    let power = Utilisation {
        ratio: power.0,
        t_s: Some(power.1),
        limit: "motor power on its envelope".into(),
    };
    let (mut copper, mut electrical, mut rise) = (None, None, None);
    if let (Some(kt), Some(r)) = (a.motor.torque_constant_nm_a, a.motor.resistance_ohm) {
        let pcu: Vec<f64> = tm.iter().map(|x| (x / kt).powi(2) * r).collect();
        let (mut sc, mut se, mut ns) = (0.0, 0.0, 0usize);
        for k in 0..len {
            if s.part[k] == Part::Steady {
                sc += pcu[k];
                se += pcu[k] + pm[k];
                ns += 1;
            }
        }
        if ns > 0 {
            copper = Some(sc / ns as f64);
            electrical = Some(se / ns as f64);
        }
        if let (Some(rth), Some(tth)) = (
            a.motor.thermal_resistance_k_w,
            a.motor.thermal_time_constant_s,
        ) {
            // dT/dt = (R_th P_cu − T) / τ_th, exact for P_cu held over each step.
            let decay = (-s.dt / tth).exp();
            let (mut temp, mut top_rise) = (0.0f64, 0.0f64);
            for &p in &pcu {
                temp = rth * p + (temp - rth * p) * decay;
                top_rise = top_rise.max(temp);
            }
            rise = Some(top_rise);
        }
    }
    for b in &mut d.envelope {
        b.actuator_peak_nm = Some(a.output_peak_at(b.speed_max_rad_s));
        b.actuator_continuous_nm = Some(a.output_continuous_at(b.speed_max_rad_s));
    }
    let pass = [peak.ratio, continuous.ratio, speed.ratio, power.ratio]
        .iter()
        .all(|r| *r <= 1.0);
    Verdict {
        actuator: a.name.clone(),
        pass,
        peak,
        continuous,
        speed,
        power,
        reflected_inertia_kg_m2: a.reflected_inertia(),
        motor_peak_torque_nm: motor_peak_torque,
        motor_rms_torque_steady_nm: motor_rms,
        output_curve: (0..=32)
            .map(|k| {
                // Just inside the top speed at the last point, where the envelope still holds.
                let w = top * (k as f64 / 32.0) * if k == 32 { 1.0 - 1e-9 } else { 1.0 };
                [w, a.output_peak_at(w), a.output_continuous_at(w)]
            })
            .collect(),
        copper_loss_mean_w: copper,
        electrical_mean_w: electrical,
        winding_rise_k: rise,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::tests::example;

    /// A sine τ = A sin ωt, q̇ = B sin ωt over whole periods: RMS A/√2; power p = AB sin²,
    /// mean AB/2, all motoring; peak AB.
    #[test]
    fn a_sine_gives_its_rms_and_its_power() {
        let dt = 1e-3;
        let n = 4000; // 4 s of a 1 Hz sine
        let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
        let w = 2.0 * std::f64::consts::PI;
        let tau: Vec<f64> = t.iter().map(|t| 100.0 * (w * t).sin()).collect();
        let qd: Vec<f64> = t.iter().map(|t| 2.0 * (w * t).sin()).collect();
        let part: Vec<Part> = (0..n)
            .map(|k| match k {
                0..1000 => Part::Start,
                1000..3000 => Part::Steady,
                _ => Part::Stop,
            })
            .collect();
        let s = Series {
            dt,
            t: &t,
            tau: &tau,
            qd: &qd,
            part: &part,
        };
        let d = demand(&s, 0.001, 0.5);
        assert!(
            (d.rms_torque.steady_nm - 100.0 / 2f64.sqrt()).abs() < 1e-9,
            "{:?}",
            d.rms_torque
        );
        assert!((d.rms_torque.start_nm - 100.0 / 2f64.sqrt()).abs() < 1e-9);
        assert!(
            (d.power.motoring_mean_w - 100.0).abs() < 1e-9,
            "{:?}",
            d.power
        );
        assert_eq!(d.power.regenerating_mean_w, 0.0);
        assert!((d.power.motoring_peak_w.value - 200.0).abs() < 1e-6);
        // Positive work over the 2 s steady part: 100 W · 2 s.
        assert!((d.power.positive_work_steady_j - 200.0).abs() < 1e-9);
        assert!((d.peak_torque_nm.value - 100.0).abs() < 1e-6);
        assert!((d.peak_torque_nm.t_s - 0.25).abs() < 1e-12);
    }

    /// Opposite signs regenerate; the envelope keeps the largest torque per speed band.
    #[test]
    fn regeneration_and_the_envelope() {
        let dt = 0.01;
        let t = [0.0, 0.01, 0.02, 0.03];
        let tau = [10.0, -20.0, 30.0, 5.0];
        let qd = [0.2, 0.7, 0.4, 1.6];
        let part = [Part::Steady; 4];
        let s = Series {
            dt,
            t: &t,
            tau: &tau,
            qd: &qd,
            part: &part,
        };
        let d = demand(&s, dt, 0.5);
        // p = 2, −14, 12, 8: motoring mean (2 + 12 + 8)/4, regenerating 14/4.
        assert!((d.power.motoring_mean_w - 5.5).abs() < 1e-12);
        assert!((d.power.regenerating_mean_w - 3.5).abs() < 1e-12);
        assert_eq!(
            d.power.regenerating_peak_w,
            At {
                value: 14.0,
                t_s: 0.01
            }
        );
        // Bands [0, .5): 30 at 0.4 rad/s; [.5, 1): 20; [1, 1.5): none; [1.5, 2): 5.
        let e: Vec<f64> = d.envelope.iter().map(|b| b.peak_torque_nm).collect();
        assert_eq!(e, vec![30.0, 20.0, 0.0, 5.0]);
    }

    #[test]
    fn the_window_is_a_trailing_mean() {
        assert_eq!(
            window_mean(&[3.0, 0.0, 0.0, 6.0], 2),
            vec![3.0, 1.5, 0.0, 3.0]
        );
    }

    /// `n` steady samples, `dt` apart, of a constant torque and speed.
    struct Constant {
        dt: f64,
        t: Vec<f64>,
        tau: Vec<f64>,
        qd: Vec<f64>,
        part: Vec<Part>,
    }

    impl Constant {
        fn new(n: usize, dt: f64, tau: f64, qd: f64) -> Constant {
            Constant {
                dt,
                t: (0..n).map(|k| k as f64 * dt).collect(),
                tau: vec![tau; n],
                qd: vec![qd; n],
                part: vec![Part::Steady; n],
            }
        }

        fn series(&self) -> Series<'_> {
            Series {
                dt: self.dt,
                t: &self.t,
                tau: &self.tau,
                qd: &self.qd,
                part: &self.part,
            }
        }
    }

    /// The verdict on the example actuator (N 100, η 0.8, τ_peak 2, τ_cont 0.5, line 4 N m to
    /// 400 rad/s, gearbox 60 / 150 N m): a constant 60 N m at 1 rad/s, motoring.
    #[test]
    fn a_verdict_by_hand() {
        let a = example();
        let c = Constant::new(1000, 1e-3, 60.0, 1.0);
        let s = c.series();
        let mut d = demand(&s, 0.01, 0.5);
        let v = verdict(&s, 0.01, &a, 0.0, &mut d);
        // Motor torque 60 / (100·0.8) = 0.75 N m at 100 rad/s where 2 N m is available.
        assert!((v.motor_peak_torque_nm - 0.75).abs() < 1e-12);
        // Gearbox peak: 60 / 150 = 0.4 > 0.375: the gearbox sets the peak.
        assert!(
            (v.peak.ratio - 0.4).abs() < 1e-12 && v.peak.limit.contains("gearbox"),
            "{v:?}"
        );
        // Continuous: motor 0.75 / 0.5 = 1.5 > gearbox 60 / 60 = 1.
        assert!((v.continuous.ratio - 1.5).abs() < 1e-12 && v.continuous.limit.contains("motor"));
        assert!(!v.pass);
        // Speed 1 / 4; power 0.75·100 = 75 W of 400 W.
        assert!((v.speed.ratio - 0.25).abs() < 1e-12);
        assert!((v.power.ratio - 75.0 / 400.0).abs() < 1e-9, "{v:?}");
        // Copper loss (0.75 / 0.1)² · 0.5 = 28.125 W; electrical 75 + 28.125.
        assert!((v.copper_loss_mean_w.unwrap() - 28.125).abs() < 1e-9);
        assert!((v.electrical_mean_w.unwrap() - 103.125).abs() < 1e-9);
        // Envelope band [1, 1.5): the actuator's peak at 1.5 rad/s is min(150, 100·0.8·
        // min(2, 4(1 − 150/400) = 2.5)) = 150.
        let b = d.envelope.last().unwrap();
        assert_eq!(b.actuator_peak_nm, Some(150.0));
        assert_eq!(b.actuator_continuous_nm, Some(40.0));
    }

    /// The first-order winding model reaches R_th P_cu (1 − e^{−t/τ}).
    #[test]
    fn the_winding_heats_as_a_first_order_lag() {
        let mut a = example();
        a.motor.thermal_resistance_k_w = Some(2.0);
        a.motor.thermal_time_constant_s = Some(1.0);
        // 40 N m at rest: motor 0.5 N m, 5 A, 12.5 W of copper loss.
        let c = Constant::new(2000, 1e-3, 40.0, 0.0);
        let s = c.series();
        let mut d = demand(&s, 0.01, 0.5);
        let v = verdict(&s, 0.01, &a, 0.0, &mut d);
        let want = 2.0 * 12.5 * (1.0 - (-2.0f64).exp());
        assert!((v.winding_rise_k.unwrap() - want).abs() < 1e-9, "{v:?}");
    }
}
