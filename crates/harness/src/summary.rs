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
    /// Number of steps at which the servo torque was clipped to the URDF effort limit.
    pub saturations: u64,
}

/// The whole `summary.json`. Keys and their order are part of the interface: the keys of
/// issue 5 plus the two content hashes of issue 7.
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
    /// Whether the robot fell (or the simulation diverged).
    pub fell: bool,
    /// When, s.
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
    /// Per joint, keyed by URDF joint name.
    pub joints: BTreeMap<String, JointSummary>,
}

/// Accumulates the per-joint figures step by step.
#[derive(Debug, Clone, Default)]
pub struct JointStats {
    peak_torque: [f64; NUM_JOINTS],
    peak_speed: [f64; NUM_JOINTS],
    peak_power: [f64; NUM_JOINTS],
    sum_sq_torque: [f64; NUM_JOINTS],
    max_err: [f64; NUM_JOINTS],
    saturations: [u64; NUM_JOINTS],
    samples: u64,
}

impl JointStats {
    /// Adds one simulation step.
    pub fn add(
        &mut self,
        tau: &[f64; NUM_JOINTS],
        qd: &[f64; NUM_JOINTS],
        err: &[f64; NUM_JOINTS],
        saturated: &[bool; NUM_JOINTS],
    ) {
        for i in 0..NUM_JOINTS {
            self.peak_torque[i] = self.peak_torque[i].max(tau[i].abs());
            self.peak_speed[i] = self.peak_speed[i].max(qd[i].abs());
            self.peak_power[i] = self.peak_power[i].max((tau[i] * qd[i]).abs());
            self.sum_sq_torque[i] += tau[i] * tau[i];
            self.max_err[i] = self.max_err[i].max(err[i].abs());
            self.saturations[i] += u64::from(saturated[i]);
        }
        self.samples += 1;
    }

    /// The figures keyed by joint name.
    pub fn finish(&self) -> BTreeMap<String, JointSummary> {
        let n = self.samples.max(1) as f64;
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
                    },
                )
            })
            .collect()
    }
}
