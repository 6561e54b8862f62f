//! `summary.json`: what a run achieved and what each actuator had to deliver.

use std::collections::BTreeMap;

use model::{JOINT_NAMES, NUM_JOINTS};
use serde::{Deserialize, Serialize};

/// Per-joint actuator figures over a run.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct JointSummary {
    /// max |τ|, N m.
    pub peak_torque_nm: f64,
    /// max |q̇|, rad/s.
    pub peak_speed_rad_s: f64,
    /// max |τ q̇|, W.
    pub peak_power_w: f64,
    /// sqrt(mean τ²), N m.
    pub rms_torque_nm: f64,
    /// max |q − q_planned|, rad.
    pub max_tracking_error_rad: f64,
    /// Number of steps at which the commanded torque exceeded the URDF effort limit (clipped
    /// to it with `sim.effort_limit = "clip"`, applied with `"report"`).
    pub saturations: u64,
    /// Peak of |τ| averaged over the moving window `output.peak_window_s` (default 10 ms):
    /// the torque an actuator of that bandwidth must deliver, N m.
    #[serde(default)]
    pub peak_torque_window_nm: f64,
    /// Peak of |q̇| averaged over the same window, rad/s.
    #[serde(default)]
    pub peak_speed_window_rad_s: f64,
    /// 99th percentile of |τ| over the simulator steps, N m.
    #[serde(default)]
    pub p99_torque_nm: f64,
    /// 99th percentile of |q̇|, rad/s.
    #[serde(default)]
    pub p99_speed_rad_s: f64,
    /// Time with |τ| above the URDF effort limit, s.
    #[serde(default)]
    pub time_above_effort_s: f64,
    /// Largest |τ| − effort limit (0 if never above), N m.
    #[serde(default)]
    pub worst_effort_excess_nm: f64,
    /// Time with |q̇| above the URDF velocity limit, s.
    #[serde(default)]
    pub time_above_velocity_s: f64,
    /// |τ| at the step of the peak speed (a point of the torque–speed curve), N m.
    #[serde(default)]
    pub torque_at_peak_speed_nm: f64,
    /// [`JointSummary::peak_torque_window_nm`] over the steady steps only (the plan's periodic
    /// phase, the walking the paper's figures show; the start from rest and the stop often set
    /// the whole-run peak), N m. 0 when the plan has no steady phase.
    #[serde(default)]
    pub peak_torque_window_steady_nm: f64,
    /// [`JointSummary::peak_speed_window_rad_s`] over the steady steps only, rad/s.
    #[serde(default)]
    pub peak_speed_window_steady_rad_s: f64,
    /// The URDF effort limit the figures are compared with, N m.
    #[serde(default)]
    pub effort_limit_nm: f64,
    /// The URDF velocity limit, rad/s.
    #[serde(default)]
    pub velocity_limit_rad_s: f64,
    /// Servo stiffness Kp the run used, N m/rad (the scenario's, or the walking default
    /// limited at this time step: `docs/control.md`).
    #[serde(default)]
    pub servo_kp: f64,
    /// Servo damping Kd the run used, N m s/rad.
    #[serde(default)]
    pub servo_kd: f64,
}

/// The actuator-sizing figures of a run (`docs/actuators.md`), computed from every simulator
/// step.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Sizing {
    /// The samples' spacing: the simulator's time step, s.
    pub sampled_every_s: f64,
    /// Moving window of the windowed figures, s (`output.peak_window_s`).
    pub window_s: f64,
    /// Width of the envelope's speed bands, rad/s (`actuators.band_width`).
    pub band_width_rad_s: f64,
    /// Time in the plan's steady steps, s.
    pub steady_duration_s: f64,
    /// Mass-centre travel over the steady steps, m.
    pub steady_distance_m: f64,
    /// Positive mechanical work of all joints over the steady steps, J.
    pub positive_work_steady_j: f64,
    /// The same per step (steady duration / T_c steps), J.
    pub positive_work_per_step_j: f64,
    /// Positive joint work / (m g distance) over the steady steps, dimensionless.
    pub cost_of_transport: f64,
    /// Per joint.
    pub joints: BTreeMap<String, JointSizing>,
}

/// One joint's sizing figures: its demand, and the verdict of its assigned actuator.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct JointSizing {
    /// What the joint asked for.
    pub demand: actuator::Demand,
    /// The assigned actuator's verdict (`[actuators]`), null without one.
    pub verdict: Option<actuator::Verdict>,
}

/// The whole `summary.json`. Keys and their order are part of the interface: the keys of
/// issue 5 plus the two content hashes of issue 7 and the engine of issue 14.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    /// `gaitlab` version that produced it.
    pub gaitlab_version: String,
    /// Scenario name.
    pub scenario: String,
    /// SHA-256 of the scenario text (empty text for the built-in default).
    pub scenario_sha256: String,
    /// SHA-256 of the URDF text.
    pub urdf_sha256: String,
    /// The dynamics engine that stepped the run: `"tree"` or `"rapier"` (`sim.engine`).
    pub sim_engine: String,
    /// Whether the run ended before its time: the robot fell or the simulation diverged
    /// (`outcome` says which).
    pub fell: bool,
    /// How the run ended: `"walked"` (ran its whole time), `"fell"` (trunk too low or too
    /// tilted), `"diverged"` (the divergence watch: a non-physical speed, a non-finite state;
    /// never a walk) or `"interrupted"` (stopped from outside).
    #[serde(default)]
    pub outcome: String,
    /// `search.allow_negative_margin`: whether the scenario asked to run a plan whose planned
    /// margin is negative (refused otherwise).
    #[serde(default)]
    pub allow_negative_margin: bool,
    /// The largest time step the ground contact allows (`sim::contact_step_limit`), s; the
    /// run's `sim.dt` is at most this unless `sim.check_contact_step = false`.
    #[serde(default)]
    pub contact_dt_max_s: Option<f64>,
    /// When it fell or diverged, s.
    pub fall_time_s: Option<f64>,
    /// Why, and what happened before (first ZMP exit from the support polygon, slip, joint
    /// at its limit).
    pub fall_reason: Option<String>,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Trunk x travelled, m.
    pub distance_m: f64,
    /// Steps in the plan.
    pub steps_planned: usize,
    /// Steps whose planned end was reached.
    pub steps_completed: usize,
    /// Minimum planned stability margin over all phases, m.
    pub min_margin_planned_m: f64,
    /// Minimum measured stability margin while the plan ran, m (null if never measured).
    pub min_margin_measured_m: Option<f64>,
    /// RMS of |ZMP measured − ZMP planned| over single and double support, m.
    pub zmp_rms_error_m: Option<f64>,
    /// RMS over the planned single supports of the ZMP's error relative to the stance foot,
    /// |(p − a) − (p_ref − a_ref)| (a: the stance ankle, measured and planned), m: the balance
    /// error without the footholds' drift from the plan (null if no single support).
    #[serde(default)]
    pub zmp_rms_error_stance_m: Option<f64>,
    /// Per joint, keyed by URDF joint name.
    pub joints: BTreeMap<String, JointSummary>,
    /// `sim.effort_limit` of the run: `"clip"` or `"report"`.
    #[serde(default)]
    pub effort_limit: String,
    /// Moving window of the `*_window_*` figures, s.
    #[serde(default)]
    pub peak_window_s: f64,
    /// Every touchdown of a foot after at least [`crate::AIRBORNE_TIME`] in the air, with the
    /// speed at which it met the ground (the plan lands at zero speed).
    #[serde(default)]
    pub touchdowns: Vec<crate::Touchdown>,
    /// Every lift-off of a foot followed by at least [`crate::AIRBORNE_TIME`] in the air: the
    /// end of the sole that left last and the foot's angle then.
    #[serde(default)]
    pub liftoffs: Vec<crate::Liftoff>,
    /// Every lift-off of sole spheres the plan makes, with the share of the weight they still
    /// carry just before on a compliant ground ([`planner::WalkingPattern::liftoff_loads`]):
    /// what a robot that keeps the planned shape must shift at once (`docs/planner.md`).
    #[serde(default)]
    pub planned_liftoffs: Vec<PlannedLiftoff>,
    /// The deepest a pivoting toe or heel is planned below its foothold
    /// ([`planner::WalkingPattern::pivot_dig`]; null when none digs in, as with the fixed
    /// pivot, and in a summary written before it existed).
    #[serde(default)]
    pub planned_pivot_dig: Option<PlannedPivotDig>,
    /// The `--set KEY=VALUE` overrides the run was given (`scenario_sha256` is of the text
    /// with them applied).
    #[serde(default)]
    pub overrides: Vec<String>,
    /// The actuator-sizing figures (null in a summary written before they existed).
    #[serde(default)]
    pub sizing: Option<Sizing>,
}

/// Accumulates the per-joint figures step by step.
#[derive(Debug, Clone)]
pub struct JointStats {
    peak_torque: [f64; NUM_JOINTS],
    peak_speed: [f64; NUM_JOINTS],
    torque_at_peak_speed: [f64; NUM_JOINTS],
    peak_power: [f64; NUM_JOINTS],
    sum_sq_torque: [f64; NUM_JOINTS],
    max_err: [f64; NUM_JOINTS],
    saturations: [u64; NUM_JOINTS],
    samples: u64,
    dt: f64,
    effort: [f64; NUM_JOINTS],
    velocity: [f64; NUM_JOINTS],
    above_effort: [u64; NUM_JOINTS],
    above_velocity: [u64; NUM_JOINTS],
    worst_excess: [f64; NUM_JOINTS],
    /// The last `window` samples of τ and q̇ (a ring) and their running sums.
    ring: Vec<([f64; NUM_JOINTS], [f64; NUM_JOINTS])>,
    ring_pos: usize,
    sum_tau: [f64; NUM_JOINTS],
    sum_qd: [f64; NUM_JOINTS],
    peak_tau_window: [f64; NUM_JOINTS],
    peak_qd_window: [f64; NUM_JOINTS],
    peak_tau_window_steady: [f64; NUM_JOINTS],
    peak_qd_window_steady: [f64; NUM_JOINTS],
    /// Every |τ| and |q̇|, for the percentiles.
    abs_tau: Vec<[f32; NUM_JOINTS]>,
    abs_qd: Vec<[f32; NUM_JOINTS]>,
}

impl JointStats {
    /// Statistics of steps of `dt` (s), with peaks also taken over a moving window of
    /// `window_s` (at least one step), against the URDF `effort` (N m) and `velocity` (rad/s)
    /// limits.
    pub fn new(
        dt: f64,
        window_s: f64,
        effort: [f64; NUM_JOINTS],
        velocity: [f64; NUM_JOINTS],
    ) -> JointStats {
        let window = ((window_s / dt).round() as usize).max(1);
        JointStats {
            peak_torque: [0.0; NUM_JOINTS],
            peak_speed: [0.0; NUM_JOINTS],
            torque_at_peak_speed: [0.0; NUM_JOINTS],
            peak_power: [0.0; NUM_JOINTS],
            sum_sq_torque: [0.0; NUM_JOINTS],
            max_err: [0.0; NUM_JOINTS],
            saturations: [0; NUM_JOINTS],
            samples: 0,
            dt,
            effort,
            velocity,
            above_effort: [0; NUM_JOINTS],
            above_velocity: [0; NUM_JOINTS],
            worst_excess: [0.0; NUM_JOINTS],
            ring: vec![([0.0; NUM_JOINTS], [0.0; NUM_JOINTS]); window],
            ring_pos: 0,
            sum_tau: [0.0; NUM_JOINTS],
            sum_qd: [0.0; NUM_JOINTS],
            peak_tau_window: [0.0; NUM_JOINTS],
            peak_qd_window: [0.0; NUM_JOINTS],
            peak_tau_window_steady: [0.0; NUM_JOINTS],
            peak_qd_window_steady: [0.0; NUM_JOINTS],
            abs_tau: Vec::new(),
            abs_qd: Vec::new(),
        }
    }

    /// Reserves room for `steps` more steps (the percentiles keep every sample), so that
    /// [`JointStats::add`] does not allocate in a run loop of known length.
    pub fn reserve(&mut self, steps: usize) {
        self.abs_tau.reserve(steps);
        self.abs_qd.reserve(steps);
    }

    /// Adds one simulation step.
    pub fn add(
        &mut self,
        tau: &[f64; NUM_JOINTS],
        qd: &[f64; NUM_JOINTS],
        err: &[f64; NUM_JOINTS],
        saturated: &[bool; NUM_JOINTS],
        steady: bool,
    ) {
        let window = self.ring.len();
        let (old_tau, old_qd) = self.ring[self.ring_pos];
        // Until the window has filled, the mean is over the samples so far.
        let n = (self.samples as usize + 1).min(window) as f64;
        for i in 0..NUM_JOINTS {
            self.peak_torque[i] = self.peak_torque[i].max(tau[i].abs());
            if qd[i].abs() > self.peak_speed[i] {
                self.peak_speed[i] = qd[i].abs();
                self.torque_at_peak_speed[i] = tau[i].abs();
            }
            self.peak_power[i] = self.peak_power[i].max((tau[i] * qd[i]).abs());
            self.sum_sq_torque[i] += tau[i] * tau[i];
            self.max_err[i] = self.max_err[i].max(err[i].abs());
            self.saturations[i] += u64::from(saturated[i]);
            let excess = tau[i].abs() - self.effort[i];
            if excess > 0.0 {
                self.above_effort[i] += 1;
                self.worst_excess[i] = self.worst_excess[i].max(excess);
            }
            self.above_velocity[i] += u64::from(qd[i].abs() > self.velocity[i]);
            self.sum_tau[i] += tau[i] - old_tau[i];
            self.sum_qd[i] += qd[i] - old_qd[i];
            self.peak_tau_window[i] = self.peak_tau_window[i].max((self.sum_tau[i] / n).abs());
            self.peak_qd_window[i] = self.peak_qd_window[i].max((self.sum_qd[i] / n).abs());
            if steady {
                let (t, q) = ((self.sum_tau[i] / n).abs(), (self.sum_qd[i] / n).abs());
                self.peak_tau_window_steady[i] = self.peak_tau_window_steady[i].max(t);
                self.peak_qd_window_steady[i] = self.peak_qd_window_steady[i].max(q);
            }
        }
        self.ring[self.ring_pos] = (*tau, *qd);
        self.ring_pos = (self.ring_pos + 1) % window;
        self.abs_tau.push(tau.map(|v| v.abs() as f32));
        self.abs_qd.push(qd.map(|v| v.abs() as f32));
        self.samples += 1;
    }

    /// The figures keyed by joint name.
    pub fn finish(&self) -> BTreeMap<String, JointSummary> {
        let n = self.samples.max(1) as f64;
        let p99 = |rows: &[[f32; NUM_JOINTS]], i: usize| -> f64 {
            let mut v: Vec<f32> = rows.iter().map(|r| r[i]).collect();
            if v.is_empty() {
                return 0.0;
            }
            let k = ((v.len() - 1) as f64 * 0.99).round() as usize;
            let (_, x, _) = v.select_nth_unstable_by(k, f32::total_cmp);
            f64::from(*x)
        };
        (0..NUM_JOINTS)
            .map(|i| {
                (
                    JOINT_NAMES[i].to_string(),
                    JointSummary {
                        peak_torque_nm: self.peak_torque[i],
                        peak_speed_rad_s: self.peak_speed[i],
                        peak_power_w: self.peak_power[i],
                        rms_torque_nm: (self.sum_sq_torque[i] / n).sqrt(),
                        max_tracking_error_rad: self.max_err[i],
                        saturations: self.saturations[i],
                        peak_torque_window_nm: self.peak_tau_window[i],
                        peak_speed_window_rad_s: self.peak_qd_window[i],
                        p99_torque_nm: p99(&self.abs_tau, i),
                        p99_speed_rad_s: p99(&self.abs_qd, i),
                        time_above_effort_s: self.above_effort[i] as f64 * self.dt,
                        worst_effort_excess_nm: self.worst_excess[i],
                        time_above_velocity_s: self.above_velocity[i] as f64 * self.dt,
                        torque_at_peak_speed_nm: self.torque_at_peak_speed[i],
                        peak_torque_window_steady_nm: self.peak_tau_window_steady[i],
                        peak_speed_window_steady_rad_s: self.peak_qd_window_steady[i],
                        effort_limit_nm: self.effort[i],
                        velocity_limit_rad_s: self.velocity[i],
                        servo_kp: 0.0,
                        servo_kd: 0.0,
                    },
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A single-step spike of 100 N m among zeros: the raw peak is the spike, the 10-step
    /// window's peak is a tenth of it; time above a 50 N m limit is one step, the worst excess
    /// 50 N m; a ramp of |q̇| gives its 99th percentile and the torque at its peak speed.
    #[test]
    fn window_peak_percentile_and_limits() {
        let dt = 1e-3;
        let mut st = JointStats::new(dt, 0.01, [50.0; NUM_JOINTS], [0.5; NUM_JOINTS]);
        for k in 0..1000 {
            let mut tau = [0.0; NUM_JOINTS];
            if k == 500 {
                tau[3] = -100.0;
            }
            let qd = [k as f64 / 1000.0; NUM_JOINTS];
            // Steps 400..600 are "steady": the spike at 500 counts there too.
            st.add(
                &tau,
                &qd,
                &[0.0; NUM_JOINTS],
                &[false; NUM_JOINTS],
                (400..600).contains(&k),
            );
        }
        let j = st.finish()["l_knee"];
        assert_eq!(j.peak_torque_nm, 100.0);
        assert!((j.peak_torque_window_nm - 10.0).abs() < 1e-12, "{j:?}");
        assert!((j.time_above_effort_s - dt).abs() < 1e-15);
        assert_eq!(j.worst_effort_excess_nm, 50.0);
        assert!((j.p99_speed_rad_s - 0.989).abs() < 1e-6, "{j:?}");
        // 0.501 ... 0.999 rad/s: 499 steps above the 0.5 rad/s limit.
        assert!((j.time_above_velocity_s - 0.499).abs() < 1e-9, "{j:?}");
        assert_eq!(j.torque_at_peak_speed_nm, 0.0);
        assert!((j.peak_speed_window_rad_s - 0.9945).abs() < 1e-9, "{j:?}");
        // Over the steady steps only: the same windowed spike, the speed of step 599.
        assert!(
            (j.peak_torque_window_steady_nm - 10.0).abs() < 1e-12,
            "{j:?}"
        );
        assert!(
            (j.peak_speed_window_steady_rad_s - 0.5945).abs() < 1e-9,
            "{j:?}"
        );
        // The other joints saw no torque at all.
        assert_eq!(st.finish()["l_hip_yaw"].peak_torque_window_nm, 0.0);
    }
}

/// The deepest planned pivot dig ([`planner::PivotDig`]) as the summary records it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PlannedPivotDig {
    /// Planned instant, s.
    pub t_s: f64,
    /// `"left"` or `"right"`.
    pub foot: String,
    /// `"toe"` (pivoting from heel-off to toe-off) or `"heel"` (from heel strike to flat).
    pub edge: String,
    /// Depth of the edge's sphere centre below its resting place along the foothold normal,
    /// m (positive).
    pub depth_m: f64,
}

impl From<planner::PivotDig> for PlannedPivotDig {
    fn from(d: planner::PivotDig) -> Self {
        PlannedPivotDig {
            t_s: d.t,
            foot: d.side.to_string(),
            edge: if d.toe { "toe" } else { "heel" }.to_string(),
            depth_m: d.depth,
        }
    }
}

/// One planned lift-off ([`planner::LiftoffLoad`]) as the summary records it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct PlannedLiftoff {
    /// Planned instant the spheres leave the ground, s.
    pub t_s: f64,
    /// `"left"` or `"right"`.
    pub foot: String,
    /// `"heel-off"` (flat to toe), `"toe-off"` (toe to air), `"lift-off"` (flat to air),
    /// `"heel lift-off"` (heel to air) or `"partial"` (some spheres of a foot that keeps
    /// touching, on uneven ground).
    pub kind: String,
    /// Share of the vertical ground reaction the leaving spheres carry just before, in the
    /// quasi-static field of equal springs; null if the planned ZMP is then outside the
    /// touching points.
    pub load_share: Option<f64>,
}

impl From<&planner::LiftoffLoad> for PlannedLiftoff {
    fn from(l: &planner::LiftoffLoad) -> Self {
        use planner::Contact::{Air, Flat, Heel, Toe};
        let kind = match (l.before, l.after) {
            (Flat, Toe) => "heel-off",
            (Toe, Air) => "toe-off",
            (Flat, Air) => "lift-off",
            (Heel, Air) => "heel lift-off",
            _ => "partial",
        };
        PlannedLiftoff {
            t_s: l.t,
            foot: l.side.to_string(),
            kind: kind.to_string(),
            load_share: l.share,
        }
    }
}
