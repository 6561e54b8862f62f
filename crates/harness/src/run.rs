//! `gaitlab run`: scenario → plan → simulation with the joint servo tracking the plan →
//! MCAP log and `summary.json`.

use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use model::{NUM_JOINTS, Side};
use planner::{Planner, WalkingPattern};
use sha2::{Digest, Sha256};
use sim::{Command, SimError, Simulation};

use crate::error::HarnessError;
use crate::log::{LogEvent, LogTick, Recorder, RecorderOptions, SupportPhase};
use crate::output::{PendingFile, write_atomic};
use crate::resolve::{Resolved, resolve};
use crate::scenario::LoadedScenario;
use crate::summary::{JointStats, Summary};
use control::{Controller, OpenLoop, WalkController};

/// What to write and how to report progress.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// MCAP log path (`None`: no log).
    pub mcap: Option<PathBuf>,
    /// `summary.json` path (`None`: not written).
    pub summary: Option<PathBuf>,
    /// Override of the simulated time, s.
    pub duration: Option<f64>,
    /// Set from another thread (Ctrl-C) to stop the run early; the log is still finalised.
    pub stop: Option<&'a AtomicBool>,
    /// Called now and then with (simulated time, total time), s.
    pub progress: Option<&'a (dyn Fn(f64, f64) + Sync)>,
    /// Keep a time series of every joint's torque and speed at this rate (for sweeps), Hz.
    pub series_hz: Option<f64>,
    /// Log every simulator step instead of every control tick (`gaitlab run --every-step`;
    /// for checks of the physics, such as Newton's law on every step).
    pub log_every_step: bool,
}

impl std::fmt::Debug for RunOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("mcap", &self.mcap)
            .field("summary", &self.summary)
            .field("duration", &self.duration)
            .field("series_hz", &self.series_hz)
            .field("log_every_step", &self.log_every_step)
            .finish_non_exhaustive()
    }
}

/// One row of the kept time series.
#[derive(Debug, Clone, Copy)]
pub struct SeriesRow {
    /// Sim time, s.
    pub t: f64,
    /// Applied torques, N m.
    pub tau: [f64; NUM_JOINTS],
    /// Joint speeds, rad/s.
    pub qd: [f64; NUM_JOINTS],
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// What `summary.json` holds.
    pub summary: Summary,
    /// Whether the run was stopped from outside before its end.
    pub interrupted: bool,
    /// The time series asked for by [`RunOptions::series_hz`].
    pub series: Vec<SeriesRow>,
    /// Saturation storms: (joint index, onset time s) of every stretch in which a joint stayed
    /// at its effort limit for [`STORM_TIME`] or longer. Each is also a warning on `/events`.
    pub saturation_storms: Vec<(usize, f64)>,
    /// Things the user should know that did not stop the run (for stderr), such as temporary
    /// files of an earlier run that was killed.
    pub warnings: Vec<String>,
}

/// How long a joint must stay saturated without a break to count as a saturation storm, s.
pub const STORM_TIME: f64 = 0.05;

impl RunOutcome {
    /// One paragraph for stdout.
    pub fn paragraph(&self) -> String {
        let s = &self.summary;
        let knee = &s.joints["l_knee"];
        let mut p = if s.fell {
            format!(
                "{}: FELL at t = {:.3} s after {}/{} steps: {}.",
                s.scenario,
                s.fall_time_s.unwrap_or(0.0),
                s.steps_completed,
                s.steps_planned,
                s.fall_reason.as_deref().unwrap_or("")
            )
        } else {
            format!(
                "{}: walked {}/{} steps, {:.3} m in {:.2} s simulated.",
                s.scenario, s.steps_completed, s.steps_planned, s.distance_m, s.duration_s
            )
        };
        if self.interrupted {
            p.push_str(" Interrupted: the log holds what ran.");
        }
        if let Some(td) = s
            .touchdowns
            .iter()
            .max_by(|a, b| a.normal_speed_m_s.total_cmp(&b.normal_speed_m_s))
        {
            p.push_str(&format!(
                " Hardest touchdown: {} foot at {:.3} m/s, t = {:.3} s.",
                td.foot, td.normal_speed_m_s, td.t_s
            ));
        }
        p.push_str(&format!(
            " Margin planned min {:.4} m, measured min {}; ZMP rms error {}. Left knee peak torque {:.1} N m, peak speed {:.2} rad/s.",
            s.min_margin_planned_m,
            fmt_opt(s.min_margin_measured_m, "m"),
            fmt_opt(s.zmp_rms_error_m, "m"),
            knee.peak_torque_nm,
            knee.peak_speed_rad_s
        ));
        p
    }
}

fn fmt_opt(v: Option<f64>, unit: &str) -> String {
    v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.4} {unit}"))
}

/// The measured margin below which the ZMP counts as on the support polygon's edge, m.
const EDGE_MARGIN: f64 = 1e-3;
/// Distance from a joint limit that counts as at the limit, rad.
const LIMIT_MARGIN: f64 = 0.01;

/// What was going on before a fall: the start of the last uninterrupted stretch of each
/// warning sign, in sim time.
#[derive(Debug, Default)]
struct FallDiagnosis {
    /// Measured ZMP on the edge of the support polygon (or no contact) since.
    edge_since: Option<f64>,
    /// A touching sole sphere sliding since.
    slip_since: Option<f64>,
    /// A joint within [`LIMIT_MARGIN`] of its URDF limit since (joint index, time).
    limit_since: Option<(usize, f64)>,
}

impl FallDiagnosis {
    /// The "why did it fall" line.
    fn describe(&self, first_zmp_exit: Option<f64>) -> String {
        let mut parts = Vec::new();
        match self.edge_since {
            Some(t) => parts.push(format!(
                "the measured ZMP had been on the edge of the support polygon since t = {t:.3} s"
            )),
            None => parts
                .push("the measured ZMP was inside the support polygon until the end".to_string()),
        }
        if let Some(t) = first_zmp_exit {
            parts.push(format!("it first left the support polygon at t = {t:.3} s"));
        }
        match self.slip_since {
            Some(t) => parts.push(format!("a sole was slipping since t = {t:.3} s")),
            None => parts.push("no slip".to_string()),
        }
        match self.limit_since {
            Some((i, t)) => parts.push(format!(
                "{} at its limit since t = {t:.3} s",
                model::JOINT_NAMES[i]
            )),
            None => parts.push("no joint at its limit".to_string()),
        }
        parts.join("; ")
    }
}

/// SHA-256 of bytes as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// Plans a resolved scenario.
pub fn plan(sc: &LoadedScenario, r: &Resolved) -> Result<WalkingPattern, HarnessError> {
    let pattern =
        Planner::plan(&r.model, &r.gait, &r.terrain).map_err(|error| HarnessError::Plan {
            source_name: sc.source_name.clone(),
            error: Box::new(error),
        })?;
    check_swing_clearance(sc, r, &pattern)?;
    Ok(pattern)
}

/// How far a swinging sole sphere may dip below the ground under it before the plan is
/// rejected, m. A few millimetres happen where a sloped foothold patch ends (the simulator's
/// controller lifts the foot there); an obstacle that H_ao does not clear gives centimetres.
const SWING_DIP_TOLERANCE: f64 = 0.005;

/// Rejects a plan whose swing foot passes through the ground or an obstacle (H_ao too low).
fn check_swing_clearance(
    sc: &LoadedScenario,
    r: &Resolved,
    pattern: &WalkingPattern,
) -> Result<(), HarnessError> {
    let model = &r.model;
    // The feet only, at 200 Hz over the whole walk (a full `sample` would also solve the IK
    // and the ZMP: 40 % of the planning time).
    for t in pattern.sample_times(200.0) {
        let feet = pattern.feet_at(t);
        for side in Side::BOTH {
            let foot = &feet[side.index()];
            if foot.contact != planner::Contact::Air {
                continue;
            }
            for c in &model.links[model.feet[side.index()]].contacts {
                let p = foot.world_from_foot * nalgebra::Point3::from(c.center);
                let ground = r.terrain.height(p.x, p.y);
                let dip = ground - (p.z - c.radius);
                if dip > SWING_DIP_TOLERANCE {
                    return Err(HarnessError::input(format!(
                        "{}: gait.h_ao = {} m is too low: the {side} swing foot's sole passes {:.1} mm below the ground at t = {:.3} s, x = {:.3} m (ground height {:.3} m): raise h_ao",
                        sc.source_name,
                        r.gait.h_ao,
                        dip * 1e3,
                        t,
                        p.x,
                        ground
                    )));
                }
            }
        }
    }
    Ok(())
}

/// Hands one simulator state and the planned reference it tracks to the recorder.
fn record_tick<W: Write + std::io::Seek + Send + 'static>(
    rec: &mut Recorder<W>,
    model: &model::RobotModel,
    st: &sim::SimState,
    reference: &planner::PatternSample,
    poly_buf: &mut Vec<[f64; 2]>,
) -> Result<(), crate::log::LogError> {
    poly_buf.clear();
    poly_buf.extend(st.support_polygon.iter().map(|v| [v.x, v.y]));
    // The simulator gives foot wrenches in world axes; the log wants each foot's frame.
    let foot_wrench_in_foot = [Side::Left, Side::Right].map(|side| {
        let (f, m) = st.foot_wrench_world[side.index()];
        let r = st.world_from_link[model.feet[side.index()]].rotation;
        (
            r.inverse_transform_vector(&f),
            r.inverse_transform_vector(&m),
        )
    });
    rec.tick(&LogTick {
        t: st.t,
        world_from_link: &st.world_from_link,
        q: &st.q,
        qd: &st.qd,
        tau: &st.tau,
        q_planned: &reference.q,
        qd_planned: &reference.qd,
        zmp_measured: st.zmp,
        zmp_planned: reference.zmp,
        foot_wrench_in_foot,
        support_polygon_measured: poly_buf.as_slice(),
        support_polygon_planned: reference.support_polygon.as_slice(),
        margin_measured: st.margin,
        margin_planned: reference.margin,
    })
}

/// Refuses a log and a summary that name the same file (the summary would replace the log).
fn check_outputs(opts: &RunOptions<'_>) -> Result<(), HarnessError> {
    if let (Some(a), Some(b)) = (&opts.mcap, &opts.summary) {
        let abs = |p: &PathBuf| std::path::absolute(p).unwrap_or_else(|_| p.clone());
        if abs(a) == abs(b) {
            return Err(HarnessError::input(format!(
                "the MCAP log and the summary are both {}: give them different files",
                a.display()
            )));
        }
    }
    Ok(())
}

/// Runs a scenario end to end. Bad input fails before any file is created.
pub fn run(sc: &LoadedScenario, opts: &RunOptions<'_>) -> Result<RunOutcome, HarnessError> {
    check_outputs(opts)?;
    let r = resolve(sc)?;
    let pattern = plan(sc, &r)?;
    simulate(sc, &r, &pattern, opts)
}

/// Simulates a planned pattern and writes the outputs.
pub fn simulate(
    sc: &LoadedScenario,
    r: &Resolved,
    pattern: &WalkingPattern,
    opts: &RunOptions<'_>,
) -> Result<RunOutcome, HarnessError> {
    let model = &r.model;
    let dt = r.sim.dt;
    let plan_end = pattern.duration();
    let total = opts.duration.or(r.duration).unwrap_or(plan_end + r.settle);
    // The controller ticks (and the log records) every `substeps` simulator steps.
    let substeps = (r.control_period / dt).round().max(1.0) as u64;
    let tick_dt = substeps as f64 * dt;
    let n_ticks = (total / tick_dt).round() as u64;
    let s0 = pattern.sample(0.0);
    let mut simulation =
        Simulation::new(model, &r.terrain, r.sim.clone(), s0.world_from_trunk, &s0.q).map_err(
            |e| {
                HarnessError::input(format!(
                    "{}: cannot start the simulation: {e}",
                    sc.source_name
                ))
            },
        )?;

    check_outputs(opts)?;
    let mut warnings = Vec::new();
    let mut log = match &opts.mcap {
        Some(path) => {
            for left in crate::output::leftovers(path) {
                warnings.push(format!(
                    "{} is the temporary file of another run writing {} (still running, or killed before it could finish: then it holds that run's log without its index; docs/logging.md says how to recover it)",
                    left.display(),
                    path.display()
                ));
            }
            let (pending, w) = PendingFile::create(path)?;
            let mut ro = RecorderOptions::default();
            if let Some(rate) = r.log_rate_hz {
                ro.tf_rate_hz = Some(rate);
            }
            let rec = Recorder::new(w, model, ro).map_err(|e| HarnessError::io(path, e))?;
            Some((pending, rec))
        }
        None => None,
    };
    let log_err = |e: crate::log::LogError| HarnessError::Io {
        path: opts
            .mcap
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_default(),
        message: e.to_string(),
    };

    let mut touchdowns = crate::TouchdownMeter::new(model);
    let mut stats = JointStats::new(
        dt,
        r.peak_window_s,
        std::array::from_fn(|i| model.actuated_joint(i).effort),
        std::array::from_fn(|i| model.actuated_joint(i).velocity),
    );
    stats.reserve((n_ticks * substeps) as usize);
    let mut min_margin_measured: Option<f64> = None;
    let mut zmp_sq = 0.0;
    let mut zmp_n = 0u64;
    let mut fall: Option<(f64, String)> = None;
    let mut first_zmp_exit: Option<f64> = None;
    let mut diag = FallDiagnosis::default();
    let mut interrupted = false;
    let x0 = simulation.state().world_from_link[model::RobotModel::ROOT]
        .translation
        .x;
    let mut last_support = None;
    let mut prev_sat = [false; NUM_JOINTS];
    let mut sat_since: [Option<f64>; NUM_JOINTS] = [None; NUM_JOINTS];
    let mut storm_flagged = [false; NUM_JOINTS];
    let mut storms: Vec<(usize, f64)> = Vec::new();
    let series_every = opts
        .series_hz
        .map(|hz| (1.0 / (hz * tick_dt)).round().max(1.0) as u64);
    let mut series = Vec::new();
    let mut poly_buf: Vec<[f64; 2]> = Vec::with_capacity(16);
    let progress_every = (0.1 / tick_dt).round().max(1.0) as u64;

    // Open-loop tracking is its own controller; any stabiliser or feed-forward is the walking
    // controller's (scenario keys `control.stabilizer`, `control.feedforward`).
    let mut controller: Box<dyn Controller> = if !r.control.enabled && !r.control.feedforward {
        Box::new(OpenLoop)
    } else {
        Box::new(
            WalkController::new(model, r.control, tick_dt, r.sim.gravity).with_terrain(&r.terrain),
        )
    };
    // The planned reference of each tick, sampled into reused buffers.
    let mut sample_scratch = planner::SampleScratch::default();
    let mut reference = pattern.sample(0.0);
    // The start as a tick at t = 0, so that a viewer opened at the start shows the robot.
    if let Some((_, rec)) = log.as_mut() {
        record_tick(rec, model, simulation.state(), &reference, &mut poly_buf).map_err(log_err)?;
    }
    'ticks: for n in 1..=n_ticks {
        if opts.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            interrupted = true;
            break;
        }
        let t_ref = (n as f64 * tick_dt).min(plan_end);
        pattern.sample_into(t_ref, &mut sample_scratch, &mut reference);
        let cmd = controller.update(model, &reference, simulation.state());
        let (q_cmd, qd_cmd, tau_ff) = (cmd.q, cmd.qd, cmd.tau_ff);
        for sub in 0..substeps {
            let result = simulation.step(Command::Servo {
                q: &q_cmd,
                qd: &qd_cmd,
                tau_ff: tau_ff.as_ref(),
            });
            let st = match result {
                Ok(st) => st,
                Err(SimError::Fell { t, reason } | SimError::Diverged { t, reason }) => {
                    fall = Some((t, reason));
                    break 'ticks;
                }
                Err(e) => {
                    fall = Some((simulation.state().t, e.to_string()));
                    break 'ticks;
                }
            };
            // Servo tracking error: measured minus commanded (the planned angles corrected by
            // the stabiliser).
            let err: [f64; NUM_JOINTS] = std::array::from_fn(|i| st.q[i] - q_cmd[i]);
            stats.add(&st.tau, &st.qd, &err, &st.saturated);
            touchdowns.observe(st);
            for i in 0..NUM_JOINTS {
                if st.saturated[i] {
                    if sat_since[i].is_none() {
                        sat_since[i] = Some(st.t);
                    }
                    let onset = sat_since[i].unwrap_or(st.t);
                    if !storm_flagged[i] && st.t - onset >= STORM_TIME - 1e-12 {
                        storm_flagged[i] = true;
                        storms.push((i, onset));
                        if let Some((_, rec)) = log.as_mut() {
                            let msg = format!(
                                "saturation storm: {} {} its {} N m effort limit without a break since t = {onset:.3} s",
                                model::JOINT_NAMES[i],
                                match r.sim.effort_limit {
                                    sim::EffortLimit::Clip => "at",
                                    sim::EffortLimit::Report => "above",
                                },
                                model.actuated_joint(i).effort
                            );
                            rec.event(st.t, &LogEvent::Warning(msg)).map_err(log_err)?;
                        }
                    }
                } else {
                    sat_since[i] = None;
                    storm_flagged[i] = false;
                }
            }
            if let Some((_, rec)) = log.as_mut() {
                for (i, (&now, &before)) in st.saturated.iter().zip(&prev_sat).enumerate() {
                    if now && !before {
                        rec.event(
                            st.t,
                            &LogEvent::Saturation {
                                joint: i,
                                torque: st.commanded[i],
                            },
                        )
                        .map_err(log_err)?;
                    }
                }
            }
            prev_sat = st.saturated;
            // Every simulator step but the tick's last (logged below with the tick's events).
            if opts.log_every_step
                && sub + 1 < substeps
                && let Some((_, rec)) = log.as_mut()
            {
                record_tick(rec, model, st, &reference, &mut poly_buf).map_err(log_err)?;
            }
        }
        let st = simulation.state();
        let in_plan = n as f64 * tick_dt <= plan_end + 1e-12;
        if in_plan {
            if let Some(m) = st.margin {
                min_margin_measured = Some(min_margin_measured.map_or(m, |v| v.min(m)));
                if m < 0.0 && first_zmp_exit.is_none() {
                    first_zmp_exit = Some(st.t);
                }
            }
        }
        // For the "why did it fall" line: since when the measured ZMP has been on the edge of
        // the support polygon, a sole sphere has been sliding, a joint has been at its limit.
        {
            let on_edge = st.margin.is_none_or(|m| m < EDGE_MARGIN);
            diag.edge_since = if on_edge {
                diag.edge_since.or(Some(st.t))
            } else {
                None
            };
            let slipping = st.contacts.iter().any(|c| c.in_contact && c.sliding);
            diag.slip_since = if slipping {
                diag.slip_since.or(Some(st.t))
            } else {
                None
            };
            let at_limit = (0..NUM_JOINTS).find(|&i| {
                let j = model.actuated_joint(i);
                st.q[i] < j.lower + LIMIT_MARGIN || st.q[i] > j.upper - LIMIT_MARGIN
            });
            diag.limit_since = match (at_limit, diag.limit_since) {
                (Some(i), None) => Some((i, st.t)),
                (Some(_), since) => since,
                (None, _) => None,
            };
        }
        if in_plan {
            if let Some(z) = st.zmp {
                let d = z - reference.zmp;
                zmp_sq += d.x * d.x + d.y * d.y;
                zmp_n += 1;
            }
        }
        if let Some((_, rec)) = log.as_mut() {
            // One event per change of the supporting feet, with the step it belongs to (the
            // step index and the support change on different ticks at some step boundaries,
            // which gave 1 ms phases when either one triggered an event).
            if Some(reference.support) != last_support {
                let phase = match reference.support {
                    planner::Support::Double | planner::Support::Flight => SupportPhase::Double,
                    planner::Support::Left => SupportPhase::Single {
                        support: Side::Left,
                    },
                    planner::Support::Right => SupportPhase::Single {
                        support: Side::Right,
                    },
                };
                rec.event(
                    st.t,
                    &LogEvent::Phase {
                        step: reference.step,
                        phase,
                    },
                )
                .map_err(log_err)?;
                last_support = Some(reference.support);
            }
            record_tick(rec, model, st, &reference, &mut poly_buf).map_err(log_err)?;
        }
        if series_every.is_some_and(|k| n % k == 0) {
            series.push(SeriesRow {
                t: st.t,
                tau: st.tau,
                qd: st.qd,
            });
        }
        if n % progress_every == 0 {
            if let Some(p) = opts.progress {
                p(st.t, total);
            }
        }
    }

    let st = simulation.state();
    let t_end = st.t;
    // Step k is complete once its swing foot is down flat: T_c + T_d after its heel-off.
    let t_done = fall.as_ref().map_or(t_end, |f| f.0);
    let g = pattern.gait();
    let steps_completed = (0..pattern.steps())
        .filter(|&k| pattern.step_time(k) + g.tc + g.td <= t_done + 1e-9)
        .count();
    let fall_reason = fall.as_ref().map(|(_, reason)| {
        let mut why = format!("{reason}; {}", diag.describe(first_zmp_exit));
        if let Some((i, t)) = storms.last() {
            why.push_str(&format!(
                "; saturation storm of {} since t = {t:.3} s",
                model::JOINT_NAMES[*i]
            ));
        }
        why
    });
    if let Some((pending, mut rec)) = log.take() {
        if let Some((t, reason)) = &fall {
            rec.event(
                *t,
                &LogEvent::Fall {
                    reason: fall_reason.clone().unwrap_or_else(|| reason.clone()),
                },
            )
            .map_err(log_err)?;
        }
        if interrupted {
            rec.event(t_end, &LogEvent::Info("run interrupted".into()))
                .map_err(log_err)?;
        }
        let mut w = rec.finish().map_err(log_err)?;
        w.flush()
            .map_err(|e| HarnessError::io(pending.target(), e))?;
        drop(w);
        pending.commit()?;
    }
    let summary = Summary {
        gaitlab_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario: r.name.clone(),
        scenario_sha256: sha256_hex(sc.text.as_bytes()),
        urdf_sha256: sha256_hex(model.urdf.as_bytes()),
        fell: fall.is_some(),
        fall_time_s: fall.as_ref().map(|f| f.0),
        fall_reason,
        duration_s: t_end,
        distance_m: st.world_from_link[model::RobotModel::ROOT].translation.x - x0,
        steps_planned: pattern.steps(),
        steps_completed,
        min_margin_planned_m: pattern.min_margin(),
        min_margin_measured_m: min_margin_measured,
        zmp_rms_error_m: (zmp_n > 0).then(|| (zmp_sq / zmp_n as f64).sqrt()),
        joints: {
            let mut j = stats.finish();
            for (i, name) in model::JOINT_NAMES.iter().enumerate() {
                if let Some(js) = j.get_mut(*name) {
                    js.servo_kp = r.sim.gains.kp[i];
                    js.servo_kd = r.sim.gains.kd[i];
                }
            }
            j
        },
        effort_limit: match r.sim.effort_limit {
            sim::EffortLimit::Clip => "clip",
            sim::EffortLimit::Report => "report",
        }
        .to_string(),
        peak_window_s: r.peak_window_s,
        touchdowns: touchdowns.touchdowns().to_vec(),
        overrides: sc.overrides.clone(),
    };
    if let Some(path) = &opts.summary {
        let mut text =
            serde_json::to_string_pretty(&summary).map_err(|e| HarnessError::io(path, e))?;
        text.push('\n');
        write_atomic(path, text.as_bytes())?;
    }
    Ok(RunOutcome {
        summary,
        interrupted,
        series,
        saturation_storms: storms,
        warnings,
    })
}
