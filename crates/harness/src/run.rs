//! `gaitlab run`: scenario → plan → simulation with the joint servo tracking the plan →
//! MCAP log and `summary.json`.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use model::Side;
use planner::{Planner, WalkingPattern};
use sha2::{Digest, Sha256};
use sim::{Command, SimError, Simulation};

use crate::error::HarnessError;
use crate::log::RecorderOptions;
use crate::observe::{
    Events, FallWatch, LogWriter, Observer, PhaseEvents, Progress, SIZING_BYTES_PER_STEP,
    SaturationWatch, SeriesKeeper, SeriesRow, SizingMeter, Step, TouchdownMeter, ZmpMeter,
};
use crate::output::write_atomic;
use crate::summary::{JointStats, Summary};
use control::{Controller, OpenLoop, WalkController};
use scenario::LoadedScenario;
use scenario::num_text;
use scenario::{Resolved, resolve};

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

/// The result of a run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// What `summary.json` holds.
    pub summary: Summary,
    /// Whether the run was stopped from outside before its end.
    pub interrupted: bool,
    /// The time series asked for by [`RunOptions::series_hz`].
    pub series: Vec<SeriesRow>,
    /// The sizing figures' inputs: every simulator step's time, part of the run, joint
    /// torques and speeds ([`crate::SizingSamples::to_bytes`] writes them for a reader).
    pub sizing_samples: crate::SizingSamples,
    /// Saturation storms: (joint index, onset time s) of every stretch in which a joint stayed
    /// at its effort limit for [`crate::STORM_TIME`] or longer. Each is also a warning on `/events`.
    pub saturation_storms: Vec<(usize, f64)>,
    /// Things the user should know that did not stop the run (for stderr), such as temporary
    /// files of an earlier run that was killed.
    pub warnings: Vec<String>,
}

impl RunOutcome {
    /// One paragraph for stdout.
    pub fn paragraph(&self) -> String {
        let s = &self.summary;
        let knee = &s.joints["l_knee"];
        let mut p = if s.fell {
            format!(
                "{}: {} at t = {:.3} s after {}/{} steps: {}.",
                s.scenario,
                if s.outcome == "diverged" {
                    "DIVERGED (the simulation left physics; not a walk)"
                } else {
                    "FELL"
                },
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
    check_plan(sc, r, &pattern)?;
    Ok(pattern)
}

/// The checks [`plan`] makes of a pattern the planner returned: the swing clears the ground and
/// the planned margin is not negative (unless the scenario allows it).
pub fn check_plan(
    sc: &LoadedScenario,
    r: &Resolved,
    pattern: &WalkingPattern,
) -> Result<(), HarnessError> {
    check_swing_clearance(sc, r, pattern)?;
    check_margin(sc, r, pattern)
}

/// The largest negative planned margin that counts as zero, m: the rounding of the margin's
/// own arithmetic (nanometres), not a tolerance of the method.
const MARGIN_ROUNDING: f64 = 1e-9;

/// Refuses a plan whose planned minimum ZMP margin is negative: the planned ZMP leaves the
/// support polygon, so the pattern cannot balance by itself (the paper's premise), unless the
/// scenario asks for it with `search.allow_negative_margin = true`.
fn check_margin(
    sc: &LoadedScenario,
    r: &Resolved,
    pattern: &WalkingPattern,
) -> Result<(), HarnessError> {
    let m = pattern.min_margin();
    if m >= -MARGIN_ROUNDING || r.allow_negative_margin {
        return Ok(());
    }
    let t = pattern.min_margin_time();
    Err(HarnessError::Infeasible {
        message: format!(
            "{}: the plan cannot balance: its planned ZMP leaves the support polygon, minimum margin {:.2} mm at t = {t:.3} s ({}); change the gait (a shorter step, a longer T_c or T_d, a lower hip) or set search.allow_negative_margin = true to run it anyway",
            sc.source_name,
            m * 1e3,
            phase_at(pattern, t)
        ),
    })
}

/// The phase of the plan at `t`, in words: start / steady / end, the step, and the support.
pub(crate) fn phase_at(pattern: &WalkingPattern, t: f64) -> String {
    let (t_a, t_b) = pattern.steady_interval();
    let phase = if t < t_a {
        "start phase"
    } else if t <= t_b {
        "steady phase"
    } else {
        "end phase"
    };
    let k = (0..pattern.steps())
        .rev()
        .find(|&k| pattern.step_time(k) <= t + 1e-12);
    let feet = pattern.feet_at(t);
    let air = |i: usize| feet[i].contact == planner::Contact::Air;
    let support = match (air(Side::Left.index()), air(Side::Right.index())) {
        (false, false) => "double support",
        (true, false) => "single support on the right foot",
        (false, true) => "single support on the left foot",
        (true, true) => "both feet in the air",
    };
    match k {
        Some(k) => format!("{phase}, step {} of {}, {support}", k + 1, pattern.steps()),
        None => format!("{phase}, before the first step, {support}"),
    }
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
                    return Err(HarnessError::Infeasible {
                        message: format!(
                            "{}: gait.h_ao = {} m is too low: the {side} swing foot's sole passes {:.1} mm below the ground at t = {:.3} s, x = {:.3} m (ground height {:.3} m): raise h_ao",
                            sc.source_name,
                            r.gait.h_ao,
                            dip * 1e3,
                            t,
                            p.x,
                            ground
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

/// Refuses, before any work, an output that cannot be written (a folder, a path under a
/// file, a name too long; `crate::output::check_target`) and a log and a summary that name
/// the same file (the summary would replace the log).
fn check_outputs(opts: &RunOptions<'_>) -> Result<(), HarnessError> {
    for p in opts.mcap.iter().chain(&opts.summary) {
        crate::output::check_target(p)?;
    }
    if let (Some(a), Some(b)) = (&opts.mcap, &opts.summary) {
        // The file each path ends at: links followed, `..` and the folder's own links
        // resolved through the folder that exists.
        let file = |p: &PathBuf| {
            let end = match crate::output::resolve_target(p) {
                Ok(crate::output::Target::File(f)) => f,
                _ => p.clone(),
            };
            let abs = std::path::absolute(&end).unwrap_or(end);
            match (
                abs.parent().and_then(|d| std::fs::canonicalize(d).ok()),
                abs.file_name(),
            ) {
                (Some(d), Some(n)) => d.join(n),
                _ => abs,
            }
        };
        if file(a) == file(b) {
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

/// The run's clock: the simulator step, the control tick, how many ticks.
#[derive(Debug, Clone, Copy)]
struct Clock {
    /// Simulator steps per control tick.
    substeps: u64,
    /// Control period, s.
    tick_dt: f64,
    /// Control ticks to run.
    n_ticks: u64,
    /// Simulated time to run, s.
    total: f64,
    /// End of the plan, s (the reference holds its last sample after it).
    plan_end: f64,
    /// Simulator step, s.
    dt: f64,
    /// The servo target ramps through a tick (`sim.servo_target = "ramp"`).
    ramp: bool,
}

impl Clock {
    fn new(r: &Resolved, pattern: &WalkingPattern, opts: &RunOptions<'_>) -> Clock {
        let plan_end = pattern.duration();
        let total = opts.duration.or(r.duration).unwrap_or(plan_end + r.settle);
        // The controller ticks (and the log records) every `substeps` simulator steps.
        let substeps = (r.control_period / r.sim.dt).round().max(1.0) as u64;
        let tick_dt = substeps as f64 * r.sim.dt;
        Clock {
            substeps,
            tick_dt,
            n_ticks: (total / tick_dt).round() as u64,
            total,
            plan_end,
            dt: r.sim.dt,
            ramp: r.servo_ramp,
        }
    }
}

/// Log bytes per logged control tick (or step with `--every-step`), for the estimate before a
/// run: the default walk's log holds 1.40 kB per tick (16.47 MB for 11 800 ticks) and its
/// every-step log 1.29 kB per step; 1.5 kB bounds both.
const LOG_BYTES_PER_RECORD: f64 = 1500.0;

/// Bytes the run's statistics keep per simulator step: |τ| and |q̇| of 12 joints as f32 for
/// the percentiles ([`JointStats`]).
const STATS_BYTES_PER_STEP: f64 = 96.0;

/// The work a run asks for, estimated before it starts, against `[limits]`: refused with the
/// estimate and the key to raise. Computed in floating point, so no value of `sim.dt` or of
/// the duration overflows it.
pub fn check_work(
    sc: &LoadedScenario,
    r: &Resolved,
    total: f64,
    opts: &RunOptions<'_>,
) -> Result<(), HarnessError> {
    let steps = (total / r.sim.dt).ceil();
    let window = (r.peak_window_s / r.sim.dt).round();
    let memory = (STATS_BYTES_PER_STEP + SIZING_BYTES_PER_STEP) * steps + 2.0 * 8.0 * 12.0 * window;
    let ticks = (total / r.control_period.max(r.sim.dt)).ceil();
    let records = if opts.log_every_step { steps } else { ticks };
    let log = if opts.mcap.is_some() {
        LOG_BYTES_PER_RECORD * records
    } else {
        0.0
    };
    let l = &r.limits;
    let what = format!(
        "{} s simulated at sim.dt = {} s is {} simulator steps, about {} GB of memory and a {} GB log",
        num_text(total),
        num_text(r.sim.dt),
        num_text(steps),
        num_text(memory / 1e9),
        num_text(log / 1e9)
    );
    let refuse = |over: &str, key: &str, limit: f64| {
        Err(HarnessError::input(format!(
            "{}: the run is too large: {what}; {over} beyond limits.{key} = {limit:e}: shorten the run, raise sim.dt, or raise limits.{key} in the scenario's [limits] table",
            sc.source_name
        )))
    };
    if steps.is_nan() || steps > l.max_steps {
        return refuse("the steps are", "max_steps", l.max_steps);
    }
    if memory.is_nan() || memory > l.max_memory_bytes {
        return refuse("the memory is", "max_memory_bytes", l.max_memory_bytes);
    }
    if log.is_nan() || log > l.max_log_bytes {
        return refuse("the log is", "max_log_bytes", l.max_log_bytes);
    }
    Ok(())
}

/// How the step loop ended.
#[derive(Debug, Default)]
struct LoopEnd {
    /// The simulator's fall or divergence: (time s, reason).
    fall: Option<(f64, String)>,
    /// Whether that end was a divergence (a non-physical state), not a fall.
    diverged: bool,
    /// Stopped from outside.
    interrupted: bool,
}

/// The run loop: every control tick the reference is sampled and the controller asked for a
/// command; every simulator step of the tick is handed to the observers, then the tick's
/// end. Events the observers push are written by the log writer (the last observer) and
/// dropped at the end of each tick; those of a tick a fall cut short stay in `events`.
#[allow(clippy::too_many_arguments)]
fn step_loop(
    model: &model::RobotModel,
    pattern: &WalkingPattern,
    clock: Clock,
    simulation: &mut Simulation,
    controller: &mut dyn Controller,
    stop: Option<&AtomicBool>,
    observers: &mut [&mut dyn Observer],
    events: &mut Events,
) -> Result<LoopEnd, HarnessError> {
    let mut scratch = planner::SampleScratch::default();
    let mut reference = pattern.sample(0.0);
    for n in 1..=clock.n_ticks {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            return Ok(LoopEnd {
                interrupted: true,
                ..LoopEnd::default()
            });
        }
        let t_tick = n as f64 * clock.tick_dt;
        pattern.sample_into(t_tick.min(clock.plan_end), &mut scratch, &mut reference);
        let command = controller.update(model, &reference, simulation.state());
        let in_plan = t_tick <= clock.plan_end + 1e-12;
        let mut step_command = command;
        for sub in 0..clock.substeps {
            if clock.ramp {
                // The target the tick's command would have at the end of this step, moving
                // with the commanded speed: the tick's own target at the tick's last step.
                let ahead = (sub + 1) as f64 * clock.dt - clock.tick_dt;
                for i in 0..model::NUM_JOINTS {
                    step_command.q[i] = command.q[i] + command.qd[i] * ahead;
                }
            }
            let state = match simulation.step(Command::Servo {
                q: &step_command.q,
                qd: &step_command.qd,
                tau_ff: step_command.tau_ff.as_ref(),
            }) {
                Ok(state) => state,
                Err(e) => {
                    let (fall, diverged) = match e {
                        SimError::Fell { t, reason } => ((t, reason), false),
                        SimError::Diverged { t, reason } => ((t, reason), true),
                        e => ((simulation.state().t, e.to_string()), true),
                    };
                    return Ok(LoopEnd {
                        fall: Some(fall),
                        diverged,
                        interrupted: false,
                    });
                }
            };
            let step = Step {
                model,
                reference: &reference,
                command: &step_command,
                state,
                tick: n,
                last_of_tick: sub + 1 == clock.substeps,
                in_plan,
            };
            for o in observers.iter_mut() {
                o.on_step(&step, events)?;
            }
        }
        let step = Step {
            model,
            reference: &reference,
            command: &step_command,
            state: simulation.state(),
            tick: n,
            last_of_tick: true,
            in_plan,
        };
        for o in observers.iter_mut() {
            o.on_tick(&step, events)?;
        }
        events.clear();
    }
    Ok(LoopEnd::default())
}

/// The controller the scenario's `[control]` keys choose: open-loop tracking is its own
/// controller; any stabiliser or feed-forward is the walking controller's
/// (`control.stabilizer`, `control.feedforward`).
fn controller_for(r: &Resolved, tick_dt: f64) -> Box<dyn Controller> {
    if !r.control.enabled && !r.control.feedforward {
        Box::new(OpenLoop)
    } else {
        Box::new(
            WalkController::new(&r.model, r.control, tick_dt, r.sim.gravity)
                .with_terrain(&r.terrain),
        )
    }
}

/// The observers of a run (crate::observe), each one figure or output of it. A new one is a
/// field here, an entry of [`RunObservers::list`] and, if it has a figure, a line of
/// [`summarize`]; the step loop does not change.
struct RunObservers<'a> {
    stats: JointStats,
    sizing: SizingMeter,
    touchdowns: TouchdownMeter,
    saturation: SaturationWatch,
    zmp: ZmpMeter,
    fall_watch: FallWatch,
    phases: PhaseEvents,
    series: SeriesKeeper,
    progress: Progress<'a>,
    log: Option<LogWriter>,
}

impl<'a> RunObservers<'a> {
    fn new(
        r: &Resolved,
        clock: Clock,
        opts: &RunOptions<'a>,
        log: Option<LogWriter>,
    ) -> RunObservers<'a> {
        let model = &r.model;
        let mut stats = JointStats::new(
            r.sim.dt,
            r.peak_window_s,
            std::array::from_fn(|i| model.actuated_joint(i).effort),
            std::array::from_fn(|i| model.actuated_joint(i).velocity),
        );
        stats.reserve((clock.n_ticks * clock.substeps) as usize);
        RunObservers {
            stats,
            sizing: SizingMeter::new(r.sim.dt, (clock.n_ticks * clock.substeps) as usize),
            touchdowns: TouchdownMeter::new(model),
            saturation: SaturationWatch::new(r.sim.effort_limit),
            zmp: ZmpMeter::default(),
            fall_watch: FallWatch::default(),
            phases: PhaseEvents::default(),
            series: SeriesKeeper::new(opts.series_hz, clock.tick_dt, clock.dt),
            progress: Progress::new(opts.progress, clock.tick_dt, clock.total),
            log,
        }
    }

    /// Every observer, in the order they see a step; the log writer last, so that it writes
    /// the events the others pushed for a step before the step itself.
    fn list(&mut self) -> Vec<&mut dyn Observer> {
        let mut list: Vec<&mut dyn Observer> = vec![
            &mut self.stats,
            &mut self.sizing,
            &mut self.touchdowns,
            &mut self.saturation,
            &mut self.zmp,
            &mut self.fall_watch,
            &mut self.phases,
            &mut self.series,
            &mut self.progress,
        ];
        if let Some(log) = self.log.as_mut() {
            list.push(log);
        }
        list
    }

    /// The "why did it fall" line after the simulator's `reason`.
    fn why_it_fell(&self, reason: &str) -> String {
        let mut why = format!(
            "{reason}; {}",
            self.fall_watch.describe(self.zmp.first_exit())
        );
        if let Some((i, t)) = self.saturation.storms().last() {
            why.push_str(&format!(
                "; saturation storm of {} since t = {t:.3} s",
                model::JOINT_NAMES[*i]
            ));
        }
        why
    }
}

/// What the run measured, for its summary.
struct Measured<'a> {
    /// End of the run, s.
    t_end: f64,
    /// Time of the fall, s.
    fall_time: Option<f64>,
    /// How the run ended: `walked`, `fell`, `diverged` or `interrupted`.
    outcome: &'static str,
    /// The "why did it fall" line.
    fall_reason: Option<String>,
    /// Distance the trunk travelled forward, m.
    distance: f64,
    /// The observers, with their figures.
    observers: &'a RunObservers<'a>,
}

/// The summary of a run of `pattern`.
fn summarize(
    sc: &LoadedScenario,
    r: &Resolved,
    pattern: &WalkingPattern,
    m: Measured<'_>,
) -> Summary {
    let model = &r.model;
    // Step k is complete once its swing foot is down flat: T_c + T_d after its heel-off.
    let t_done = m.fall_time.unwrap_or(m.t_end);
    let g = pattern.gait();
    let steps_completed = (0..pattern.steps())
        .filter(|&k| pattern.step_time(k) + g.tc + g.td <= t_done + 1e-9)
        .count();
    let mut joints = m.observers.stats.finish();
    for (i, name) in model::JOINT_NAMES.iter().enumerate() {
        if let Some(js) = joints.get_mut(*name) {
            js.servo_kp = r.sim.gains.kp[i];
            js.servo_kd = r.sim.gains.kd[i];
        }
    }
    Summary {
        gaitlab_version: env!("CARGO_PKG_VERSION").to_string(),
        scenario: r.name.clone(),
        scenario_sha256: sha256_hex(sc.text.as_bytes()),
        urdf_sha256: sha256_hex(model.urdf.as_bytes()),
        sim_engine: r.sim.engine.name().to_string(),
        fell: m.fall_time.is_some(),
        outcome: m.outcome.to_string(),
        allow_negative_margin: r.allow_negative_margin,
        contact_dt_max_s: r.contact_dt_max,
        fall_time_s: m.fall_time,
        fall_reason: m.fall_reason,
        duration_s: m.t_end,
        distance_m: m.distance,
        steps_planned: pattern.steps(),
        steps_completed,
        min_margin_planned_m: pattern.min_margin(),
        min_margin_measured_m: m.observers.zmp.min_margin(),
        zmp_rms_error_m: m.observers.zmp.rms_error(),
        zmp_rms_error_stance_m: m.observers.zmp.rms_stance_error(),
        joints,
        effort_limit: match r.sim.effort_limit {
            sim::EffortLimit::Clip => "clip",
            sim::EffortLimit::Report => "report",
        }
        .to_string(),
        peak_window_s: r.peak_window_s,
        touchdowns: m.observers.touchdowns.touchdowns().to_vec(),
        liftoffs: m.observers.touchdowns.liftoffs().to_vec(),
        planned_liftoffs: pattern.liftoff_loads().iter().map(Into::into).collect(),
        planned_pivot_dig: pattern.pivot_dig().map(Into::into),
        overrides: sc.overrides.clone(),
        sizing: Some(m.observers.sizing.finish(
            r.peak_window_s,
            r.band_width,
            &r.actuators,
            &r.sim.armature,
            model.total_mass(),
            g.tc,
        )),
    }
}

/// Simulates a planned pattern and writes the outputs.
pub fn simulate(
    sc: &LoadedScenario,
    r: &Resolved,
    pattern: &WalkingPattern,
    opts: &RunOptions<'_>,
) -> Result<RunOutcome, HarnessError> {
    let model = &r.model;
    let clock = Clock::new(r, pattern, opts);
    check_work(sc, r, clock.total, opts)?;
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
    let log = match &opts.mcap {
        Some(path) => {
            let mut ro = RecorderOptions::default();
            ro.tf_rate_hz = r.log_rate_hz.or(ro.tf_rate_hz);
            let (st, every_step) = (simulation.state(), opts.log_every_step);
            let log = LogWriter::start(
                path,
                model,
                ro,
                every_step,
                &r.sim.armature,
                st,
                &s0,
                &crate::observe::scene(model, pattern, &r.terrain),
                &mut warnings,
            )?;
            Some(log)
        }
        None => None,
    };
    let mut obs = RunObservers::new(r, clock, opts, log);
    let x0 = simulation.state().world_from_link[model::RobotModel::ROOT]
        .translation
        .x;
    let mut controller = controller_for(r, clock.tick_dt);
    let mut events = Events::default();
    let end = step_loop(
        model,
        pattern,
        clock,
        &mut simulation,
        controller.as_mut(),
        opts.stop,
        &mut obs.list(),
        &mut events,
    )?;

    let st = simulation.state();
    let t_end = st.t;
    let fall_reason = end.fall.as_ref().map(|(_, reason)| obs.why_it_fell(reason));
    if let Some(log) = obs.log.take() {
        let fall = end.fall.as_ref().map(|f| f.0).zip(fall_reason.as_deref());
        log.finish(&mut events, fall, end.interrupted.then_some(t_end))?;
    }
    let measured = Measured {
        t_end,
        fall_time: end.fall.as_ref().map(|f| f.0),
        outcome: match (&end.fall, end.diverged, end.interrupted) {
            (Some(_), true, _) => "diverged",
            (Some(_), false, _) => "fell",
            (None, _, true) => "interrupted",
            (None, _, false) => "walked",
        },
        fall_reason,
        distance: st.world_from_link[model::RobotModel::ROOT].translation.x - x0,
        observers: &obs,
    };
    let summary = summarize(sc, r, pattern, measured);
    if let Some(path) = &opts.summary {
        let mut text =
            serde_json::to_string_pretty(&summary).map_err(|e| HarnessError::io(path, e))?;
        text.push('\n');
        write_atomic(path, text.as_bytes())?;
    }
    Ok(RunOutcome {
        summary,
        interrupted: end.interrupted,
        series: obs.series.into_rows(),
        sizing_samples: obs.sizing.into_samples(),
        saturation_storms: obs.saturation.into_storms(),
        warnings,
    })
}
