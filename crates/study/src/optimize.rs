//! `gaitlab optimize`: the walking pattern that needs the smallest actuators
//! (`docs/optimize.md`).
//!
//! A problem names a base scenario, the scenario keys to vary with their bounds, one sizing
//! figure to minimise and the constraints a pattern must meet. The search is CMA-ES (the
//! `cmaes` crate) on the variables scaled to [0, 1] (a point outside is folded back in),
//! seeded, its population evaluated in parallel. An evaluation plans the candidate (a plan the
//! planner refuses, or one whose planned margin is below the constraint, is infeasible without
//! a simulation), simulates it, and reads the figure from the run's summary. An infeasible
//! candidate scores `PENALTY` plus its violation, so that CMA-ES still ranks them.
//!
//! Every evaluation is kept in `DIR/evals/<sha256 of its scenario text>.json`: a rerun replays
//! the same seeded search and reads the evaluations it already has, so a stopped run resumes
//! and a finished one reproduces its outputs byte for byte.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use harness::{HarnessError, LoadedScenario, RunOptions, Summary};
use serde::{Deserialize, Serialize};

/// Score offset of an infeasible candidate (its violation is added).
pub const PENALTY: f64 = 1e6;

/// One decision variable: a numeric scenario key and its bounds.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Variable {
    /// Scenario key (`gait.h_ao`).
    pub key: String,
    /// Lower bound.
    pub min: f64,
    /// Upper bound.
    pub max: f64,
}

/// What to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Figure {
    /// The joint kind's 10 ms-window peak torque (the larger leg), N m.
    PeakTorqueWindow,
    /// The joint kind's RMS torque over the steady steps (the larger leg), N m.
    RmsTorqueSteady,
    /// Positive joint work of the whole robot per metre of steady walking, J/m.
    PositiveWorkPerM,
    /// The largest utilisation over the assigned actuators' four limits.
    MaxUtilisation,
}

/// `[objective]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// The figure.
    pub figure: Figure,
    /// Joint kind for the per-joint figures (`knee`, `hip_pitch`, …).
    #[serde(default)]
    pub joint: Option<String>,
}

/// `[constraints]`: what a pattern must meet; a fall or a divergence is always infeasible.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Constraints {
    /// Smallest planned stability margin, m.
    #[serde(default)]
    pub min_margin_planned: Option<f64>,
    /// Smallest measured stability margin while the plan ran, m.
    #[serde(default)]
    pub min_margin_measured: Option<f64>,
    /// Every assigned actuator passes its verdict.
    #[serde(default)]
    pub actuators_pass: bool,
}

/// `[search]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Search {
    /// Evaluations in all (the search stops at the first generation that reaches it).
    pub evaluations: usize,
    /// CMA-ES population λ (default 4 + ⌊3 ln n⌋).
    #[serde(default)]
    pub population: Option<usize>,
    /// Seed of the search's random numbers.
    #[serde(default)]
    pub seed: u64,
    /// Initial step size as a fraction of each variable's range.
    #[serde(default = "default_sigma")]
    pub sigma: f64,
}

fn default_sigma() -> f64 {
    0.25
}

/// `[confirm]`: the reference and the optimum simulated again after the search, under each
/// engine with these overrides (the search's own walks are short and coarse to be cheap; the
/// claim is made on the full walk at a converged step, on both engines).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Confirm {
    /// `KEY=VALUE` overrides on top of the problem's `set` (e.g. `gait.steps=10`,
    /// `sim.dt=0.000125`).
    #[serde(default)]
    pub set: Vec<String>,
    /// The engines (`sim.engine` values) to confirm on.
    pub engines: Vec<String>,
}

/// A problem file as written.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemFile {
    /// Problem name.
    pub name: String,
    /// What it asks, in a line.
    #[serde(default)]
    pub description: String,
    /// Base scenario, relative to the problem file (default: the built-in default).
    #[serde(default)]
    pub base: Option<String>,
    /// `KEY=VALUE` overrides applied to every candidate (as `--set`).
    #[serde(default)]
    pub set: Vec<String>,
    /// The decision variables.
    pub variable: Vec<Variable>,
    /// What to minimise.
    pub objective: Objective,
    /// What a candidate must meet.
    #[serde(default)]
    pub constraints: Constraints,
    /// How to search.
    pub search: Search,
    /// What to simulate again once the search is done.
    #[serde(default)]
    pub confirm: Option<Confirm>,
}

/// A problem ready to run.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The file's content.
    pub file: ProblemFile,
    /// The base scenario with the problem's `set` applied.
    pub base: LoadedScenario,
    /// Where the problem came from, for messages.
    pub source_name: String,
    /// The base scenario's own value of each variable.
    pub start: Vec<f64>,
}

/// The base of a confirmation: `base` with `[confirm]`'s overrides on `engine`.
fn confirm_base(
    base: &LoadedScenario,
    c: &Confirm,
    engine: &str,
) -> Result<LoadedScenario, HarnessError> {
    let mut sets = c.set.clone();
    sets.push(format!("sim.engine={engine:?}"));
    Ok(base.with_overrides(&sets)?)
}

/// One engine's confirmation of the reference and the optimum.
#[derive(Debug, Clone)]
pub struct Confirmation {
    /// The engine.
    pub engine: String,
    /// The reference under the confirmation's settings.
    pub reference: Evaluation,
    /// The optimum under them.
    pub best: Evaluation,
}

/// The outcome of one candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The variables' values, in the problem's order.
    pub x: Vec<f64>,
    /// `walked`, `fell`, `diverged`, `refused` (the planner or a range check), or
    /// `margin` (planned margin below the constraint: not simulated).
    pub outcome: String,
    /// Why it was refused, if it was.
    #[serde(default)]
    pub reason: Option<String>,
    /// The objective's value (null when not simulated).
    pub objective: Option<f64>,
    /// Planned minimum margin, m (null when refused).
    pub margin_planned: Option<f64>,
    /// Measured minimum margin, m.
    pub margin_measured: Option<f64>,
    /// The knee's 10 ms-window peak torque (the larger leg), N m: the Pareto front's x.
    pub knee_peak_window: Option<f64>,
    /// Whether every constraint holds.
    pub feasible: bool,
    /// The score CMA-ES minimised.
    pub score: f64,
}

fn bad(src: &str, msg: impl std::fmt::Display) -> HarnessError {
    HarnessError::input(format!("{src}: {msg}"))
}

/// The joint kinds of a leg, as `[actuators]` and `[servo]` name them.
const KINDS: [&str; 6] = [
    "hip_yaw",
    "hip_roll",
    "hip_pitch",
    "knee",
    "ankle_pitch",
    "ankle_roll",
];

impl Problem {
    /// Reads and checks a problem file: every variable's key must be a number of the base
    /// scenario (or settable there), its bounds finite and increasing, and both bounds must be
    /// accepted by the scenario's own range checks.
    pub fn from_file(path: &Path) -> Result<Problem, HarnessError> {
        let src = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| bad(&src, e))?;
        let file: ProblemFile = toml::from_str(&text).map_err(|e| bad(&src, e))?;
        let base = match &file.base {
            Some(b) => {
                let p = path.parent().unwrap_or(Path::new(".")).join(b);
                LoadedScenario::from_file(&p)?
            }
            None => LoadedScenario::builtin_default(),
        };
        Problem::new(file, base, src)
    }

    /// Checks a parsed problem against its base scenario.
    pub fn new(
        file: ProblemFile,
        base: LoadedScenario,
        source_name: String,
    ) -> Result<Problem, HarnessError> {
        let src = source_name.as_str();
        if file.variable.is_empty() {
            return Err(bad(src, "[[variable]]: at least one variable"));
        }
        let base = base.with_overrides(&file.set)?;
        let o = &file.objective;
        match o.figure {
            Figure::PeakTorqueWindow | Figure::RmsTorqueSteady => match &o.joint {
                Some(j) if KINDS.contains(&j.as_str()) => {}
                _ => {
                    return Err(bad(
                        src,
                        format!(
                            "objective.joint: one of {} for this figure",
                            KINDS.join(", ")
                        ),
                    ));
                }
            },
            Figure::PositiveWorkPerM | Figure::MaxUtilisation => {}
        }
        let s = &file.search;
        if !(1..=100_000).contains(&s.evaluations) {
            return Err(bad(src, "search.evaluations: allowed 1 to 100000"));
        }
        if s.population.is_some_and(|p| !(2..=1000).contains(&p)) {
            return Err(bad(src, "search.population: allowed 2 to 1000"));
        }
        if !(s.sigma > 0.0 && s.sigma <= 1.0) {
            return Err(bad(src, "search.sigma: allowed (0, 1]"));
        }
        // The base with the problem's overrides must itself be a valid scenario, and so must
        // each confirmation of it.
        harness::resolve(&base)?;
        if let Some(c) = &file.confirm {
            if c.engines.is_empty() {
                return Err(bad(
                    src,
                    "confirm.engines: name at least one engine (\"tree\", \"rapier\")",
                ));
            }
            for e in &c.engines {
                harness::resolve(&confirm_base(&base, c, e)?)
                    .map_err(|err| bad(src, format!("[confirm] on engine {e:?}: {err}")))?;
            }
        }
        let base_toml: toml::Table = toml::from_str(&base.text).map_err(|e| bad(src, e))?;
        let mut start = Vec::new();
        for (i, v) in file.variable.iter().enumerate() {
            let at = format!("variable[{i}] ({})", v.key);
            if !(v.min.is_finite() && v.max.is_finite() && v.min < v.max) {
                return Err(bad(
                    src,
                    format!(
                        "{at}: min {} and max {} must be finite with min < max",
                        v.min, v.max
                    ),
                ));
            }
            // Each bound alone must pass the key's own range check (a refusal that names
            // another key, such as h_hmin ≤ h_hmax, is a coupling the search meets as an
            // infeasible candidate).
            for b in [v.min, v.max] {
                let sc = base.with_overrides(&[format!("{}={b}", v.key)])?;
                if let Err(e) = harness::resolve(&sc) {
                    let msg = e.to_string();
                    if msg.contains(&format!("{} =", v.key)) || !msg.contains(" = ") {
                        return Err(bad(src, format!("{at}: the bound {b}: {msg}")));
                    }
                }
            }
            let default = lookup(&base_toml, &v.key)
                .or_else(|| default_value(&v.key))
                .unwrap_or(0.5 * (v.min + v.max));
            start.push(default.clamp(v.min, v.max));
        }
        Ok(Problem {
            file,
            base,
            source_name,
            start,
        })
    }

    /// The scenario of a candidate.
    fn scenario(&self, x: &[f64]) -> Result<LoadedScenario, HarnessError> {
        let sets: Vec<String> = self
            .file
            .variable
            .iter()
            .zip(x)
            .map(|(v, val)| format!("{}={val:?}", v.key))
            .collect();
        Ok(self.base.with_overrides(&sets)?)
    }

    /// Evaluates one candidate (no outputs written).
    pub fn evaluate(&self, x: &[f64], stop: Option<&AtomicBool>) -> Evaluation {
        let mut e = Evaluation {
            x: x.to_vec(),
            outcome: "refused".into(),
            reason: None,
            objective: None,
            margin_planned: None,
            margin_measured: None,
            knee_peak_window: None,
            feasible: false,
            score: PENALTY * 10.0,
        };
        let sc = match self.scenario(x) {
            Ok(s) => s,
            Err(err) => {
                e.reason = Some(err.to_string());
                return e;
            }
        };
        let r = match harness::resolve(&sc) {
            Ok(r) => r,
            Err(err) => {
                e.reason = Some(err.to_string());
                return e;
            }
        };
        // The planner's pattern, its margin read even when negative: a candidate below the
        // margin constraint scores by how far below, so that the search is led back.
        let pattern = match planner::Planner::plan(&r.model, &r.gait, &r.terrain) {
            Ok(p) => p,
            Err(err) => {
                e.reason = Some(err.to_string());
                return e;
            }
        };
        let m = pattern.min_margin();
        e.margin_planned = Some(m);
        let c = &self.file.constraints;
        let lo = c.min_margin_planned.unwrap_or(0.0);
        if m < lo {
            e.outcome = "margin".into();
            e.score = PENALTY * 2.0 + (lo - m);
            return e;
        }
        if let Err(err) = harness::check_plan(&sc, &r, &pattern) {
            e.reason = Some(err.to_string());
            return e;
        }
        let opts = RunOptions {
            stop,
            ..RunOptions::default()
        };
        let out = match harness::simulate(&sc, &r, &pattern, &opts) {
            Ok(o) => o,
            Err(err) => {
                e.reason = Some(err.to_string());
                return e;
            }
        };
        let s = &out.summary;
        e.outcome = s.outcome.clone();
        e.margin_measured = s.min_margin_measured_m;
        e.knee_peak_window = Some(joint_figure(s, "knee", Figure::PeakTorqueWindow));
        e.objective = Some(match self.file.objective.figure {
            Figure::PeakTorqueWindow | Figure::RmsTorqueSteady => joint_figure(
                s,
                self.file.objective.joint.as_deref().unwrap_or("knee"),
                self.file.objective.figure,
            ),
            Figure::PositiveWorkPerM => {
                let z = s.sizing.as_ref();
                z.map_or(f64::NAN, |z| {
                    z.positive_work_steady_j / z.steady_distance_m.max(1e-9)
                })
            }
            Figure::MaxUtilisation => max_utilisation(s),
        });
        let mut violation = 0.0;
        if s.outcome != "walked" {
            violation += 1.0;
        }
        if let Some(lo) = c.min_margin_measured {
            violation += (lo - s.min_margin_measured_m.unwrap_or(f64::NEG_INFINITY)).max(0.0);
        }
        if c.actuators_pass {
            violation += (max_utilisation(s) - 1.0).max(0.0);
        }
        let obj = e.objective.unwrap_or(f64::NAN);
        e.feasible = violation == 0.0 && obj.is_finite();
        e.score = if e.feasible {
            obj
        } else {
            PENALTY + violation.min(PENALTY / 10.0)
        };
        e
    }
}

/// A joint kind's figure over both legs (the larger).
fn joint_figure(s: &Summary, kind: &str, f: Figure) -> f64 {
    let Some(z) = &s.sizing else { return f64::NAN };
    ["l_", "r_"]
        .iter()
        .filter_map(|side| z.joints.get(&format!("{side}{kind}")))
        .map(|j| match f {
            Figure::RmsTorqueSteady => j.demand.rms_torque.steady_nm,
            _ => j.demand.peak_torque_window_nm.value,
        })
        .fold(f64::NAN, f64::max)
}

/// The largest utilisation over the assigned actuators (0 without any).
fn max_utilisation(s: &Summary) -> f64 {
    let Some(z) = &s.sizing else { return f64::NAN };
    z.joints
        .values()
        .filter_map(|j| j.verdict.as_ref())
        .map(|v| {
            v.peak
                .ratio
                .max(v.continuous.ratio)
                .max(v.speed.ratio)
                .max(v.power.ratio)
        })
        .fold(0.0, f64::max)
}

/// A dotted key's number in a parsed scenario.
fn lookup(t: &toml::Table, key: &str) -> Option<f64> {
    let (sec, k) = key.split_once('.')?;
    let v = t.get(sec)?.as_table()?.get(k)?;
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// The built-in default's value of a key the base file leaves out.
fn default_value(key: &str) -> Option<f64> {
    let t: toml::Table = toml::from_str(harness::DEFAULT_SCENARIO_TOML).ok()?;
    lookup(&t, key)
}

/// Folds u into [0, 1] (reflection at both ends).
fn fold(u: f64) -> f64 {
    let p = u.rem_euclid(2.0);
    if p > 1.0 { 2.0 - p } else { p }
}

/// What a finished (or stopped) run found.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Every evaluation, in the order the search asked for them (reference first).
    pub evaluations: Vec<Evaluation>,
    /// The reference: the base scenario's own values.
    pub reference: Evaluation,
    /// The best feasible evaluation, if any.
    pub best: Option<Evaluation>,
    /// Evaluations computed in this run (the rest were read back from the folder).
    pub simulated: usize,
    /// Whether it was stopped from outside before the end.
    pub interrupted: bool,
    /// `[confirm]`'s runs, one per engine (empty without it, or interrupted, or with no
    /// feasible optimum).
    pub confirmations: Vec<Confirmation>,
}

/// Options of [`optimize`].
#[derive(Default)]
pub struct OptimizeOptions<'a> {
    /// Called after every generation with (evaluations so far, budget, best score).
    pub progress: Option<&'a (dyn Fn(usize, usize, f64) + Sync)>,
    /// Ctrl-C: stop after the running evaluations.
    pub stop: Option<&'a AtomicBool>,
}

impl std::fmt::Debug for OptimizeOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OptimizeOptions").finish_non_exhaustive()
    }
}

/// The evaluation store of an output folder.
struct Store {
    dir: PathBuf,
    simulated: AtomicUsize,
}

impl Store {
    fn key(p: &Problem, x: &[f64]) -> String {
        let text = p
            .scenario(x)
            .map(|s| s.text)
            .unwrap_or_else(|e| e.to_string());
        harness::sha256_hex(format!("{}\n{x:?}", text).as_bytes())
    }

    fn get_or_eval(&self, p: &Problem, x: &[f64], stop: Option<&AtomicBool>) -> Evaluation {
        let path = self.dir.join(format!("{}.json", Self::key(p, x)));
        if let Ok(text) = std::fs::read_to_string(&path)
            && let Ok(e) = serde_json::from_str::<Evaluation>(&text)
            && e.x == x
        {
            return e;
        }
        let e = p.evaluate(x, stop);
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            return e; // an interrupted run is not kept
        }
        self.simulated.fetch_add(1, Ordering::Relaxed);
        if let Ok(text) = serde_json::to_string_pretty(&e) {
            let _ = harness::write_atomic(&path, (text + "\n").as_bytes());
        }
        e
    }
}

/// Runs the search, keeping every evaluation in `out/evals`, and writes the report files.
pub fn optimize(
    p: &Problem,
    out: &Path,
    opts: &OptimizeOptions<'_>,
) -> Result<Outcome, HarnessError> {
    let evals_dir = out.join("evals");
    std::fs::create_dir_all(&evals_dir).map_err(|e| HarnessError::io(&evals_dir, e))?;
    let store = Store {
        dir: evals_dir,
        simulated: AtomicUsize::new(0),
    };
    let vars = &p.file.variable;
    let to_x = |u: &[f64]| -> Vec<f64> {
        vars.iter()
            .zip(u)
            .map(|(v, &u)| v.min + fold(u) * (v.max - v.min))
            .collect()
    };
    let reference = store.get_or_eval(p, &p.start, opts.stop);
    let log: Mutex<Vec<Evaluation>> = Mutex::new(vec![reference.clone()]);
    let u0: Vec<f64> = vars
        .iter()
        .zip(&p.start)
        .map(|(v, s)| (s - v.min) / (v.max - v.min))
        .collect();
    let n = vars.len();
    let lambda = p
        .file
        .search
        .population
        .unwrap_or(4 + (3.0 * (n as f64).ln()).floor() as usize);
    let generation: Mutex<Vec<Evaluation>> = Mutex::new(Vec::new());
    let f = |u: &cmaes::DVector<f64>| -> f64 {
        let x = to_x(u.as_slice());
        let e = store.get_or_eval(p, &x, opts.stop);
        let score = e.score;
        generation.lock().expect("no panic holds the lock").push(e);
        score
    };
    let mut cma = cmaes::CMAESOptions::new(u0, p.file.search.sigma)
        .population_size(lambda)
        .seed(p.file.search.seed)
        .max_function_evals(p.file.search.evaluations)
        .build(f)
        .map_err(|e| bad(&p.source_name, format!("the search cannot start: {e:?}")))?;
    let mut interrupted = false;
    loop {
        if opts.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            interrupted = true;
            break;
        }
        let done = cma.next_parallel();
        // This generation's evaluations in a fixed order (the threads finish in any order).
        let mut g = std::mem::take(&mut *generation.lock().expect("no panic holds the lock"));
        g.sort_by(|a, b| a.x.partial_cmp(&b.x).unwrap_or(std::cmp::Ordering::Equal));
        let mut all = log.lock().expect("no panic holds the lock");
        all.extend(g);
        if let Some(cb) = opts.progress {
            let best = all
                .iter()
                .filter(|e| e.feasible)
                .map(|e| e.score)
                .fold(f64::INFINITY, f64::min);
            cb(all.len() - 1, p.file.search.evaluations, best);
        }
        if done.is_some() || all.len() > p.file.search.evaluations {
            break;
        }
    }
    let evaluations = log.into_inner().expect("no panic holds the lock");
    let best = evaluations
        .iter()
        .filter(|e| e.feasible)
        .min_by(|a, b| a.score.total_cmp(&b.score))
        .cloned();
    // The confirmations, kept in the same store (their scenario texts differ from the
    // search's), so that a rerun reads them back too.
    let mut confirmations = Vec::new();
    if let (Some(c), Some(b), false) = (&p.file.confirm, &best, interrupted) {
        let runs: Vec<(String, usize)> = c
            .engines
            .iter()
            .flat_map(|e| [(e.clone(), 0), (e.clone(), 1)])
            .collect();
        let problems = c
            .engines
            .iter()
            .map(|e| {
                Ok(Problem {
                    base: confirm_base(&p.base, c, e)?,
                    ..p.clone()
                })
            })
            .collect::<Result<Vec<Problem>, HarnessError>>()?;
        use rayon::prelude::*;
        let done: Vec<Evaluation> = runs
            .par_iter()
            .enumerate()
            .map(|(k, (_, which))| {
                let x = if *which == 0 { &p.start } else { &b.x };
                store.get_or_eval(&problems[k / 2], x, opts.stop)
            })
            .collect();
        if !opts.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            for (k, e) in c.engines.iter().enumerate() {
                confirmations.push(Confirmation {
                    engine: e.clone(),
                    reference: done[2 * k].clone(),
                    best: done[2 * k + 1].clone(),
                });
            }
        } else {
            interrupted = true;
        }
    }
    let outcome = Outcome {
        evaluations,
        reference,
        best,
        simulated: store.simulated.load(Ordering::Relaxed),
        interrupted,
        confirmations,
    };
    write_outputs(p, out, &outcome)?;
    Ok(outcome)
}

/// The default problem (`scenarios/optimize/knee_peak.toml`), embedded at build time; its
/// base, `../level_ground.toml`, is the built-in default scenario.
pub const BUILTIN_KNEE_PEAK: &str = include_str!("../../../scenarios/optimize/knee_peak.toml");

/// `gaitlab bench --only optimize`: the default problem from scratch in `scratch` (its
/// evaluations folder emptied first), timed once; a Markdown table row.
pub fn bench_optimize(scratch: &Path) -> Result<String, HarnessError> {
    let file: ProblemFile =
        toml::from_str(BUILTIN_KNEE_PEAK).map_err(|e| bad("knee_peak.toml (built in)", e))?;
    let p = Problem::new(
        file,
        LoadedScenario::builtin_default(),
        "knee_peak.toml (built in)".into(),
    )?;
    let out = scratch.join("optimize-knee_peak");
    let _ = std::fs::remove_dir_all(&out);
    let t0 = std::time::Instant::now();
    let o = optimize(&p, &out, &OptimizeOptions::default())?;
    let secs = t0.elapsed().as_secs_f64();
    let walks = o
        .evaluations
        .iter()
        .filter(|e| e.objective.is_some())
        .count();
    let change = match (&o.best, o.reference.objective) {
        (Some(b), Some(r)) => format!(
            "knee 10 ms peak {:.1} → {:.1} N m ({:+.1} %)",
            r,
            b.objective.unwrap_or(f64::NAN),
            100.0 * (b.objective.unwrap_or(f64::NAN) - r) / r
        ),
        _ => "no feasible pattern".into(),
    };
    let confirmed = o
        .confirmations
        .iter()
        .map(|c| match (c.reference.objective, c.best.objective) {
            (Some(r), Some(b)) => format!("{} {:+.1} %", c.engine, 100.0 * (b - r) / r),
            _ => format!("{} –", c.engine),
        })
        .collect::<Vec<_>>()
        .join(", ");
    Ok(format!(
        "| optimize: knee_peak, {} evaluations ({walks} simulated walks) and {} confirmations, {} threads | {secs:.1} s | {change}; confirmed: {confirmed} |\n",
        o.evaluations.len(),
        2 * o.confirmations.len(),
        rayon::current_num_threads()
    ))
}

/// The non-dominated feasible evaluations: knee 10 ms peak (smaller is better) against the
/// planned margin (larger is better), sorted by knee peak.
pub fn pareto(evals: &[Evaluation]) -> Vec<&Evaluation> {
    let pts: Vec<&Evaluation> = evals
        .iter()
        .filter(|e| e.outcome == "walked" && e.knee_peak_window.is_some())
        .filter(|e| e.margin_planned.is_some())
        .collect();
    let mut front: Vec<&Evaluation> = pts
        .iter()
        .copied()
        .filter(|a| {
            let (ka, ma) = (a.knee_peak_window.unwrap(), a.margin_planned.unwrap());
            !pts.iter().any(|b| {
                let (kb, mb) = (b.knee_peak_window.unwrap(), b.margin_planned.unwrap());
                (kb <= ka && mb >= ma) && (kb < ka || mb > ma)
            })
        })
        .collect();
    front.sort_by(|a, b| {
        a.knee_peak_window
            .unwrap()
            .total_cmp(&b.knee_peak_window.unwrap())
    });
    front.dedup_by(|a, b| a.x == b.x);
    front
}

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v}"))
}

fn write_outputs(p: &Problem, out: &Path, o: &Outcome) -> Result<(), HarnessError> {
    let keys: Vec<&str> = p.file.variable.iter().map(|v| v.key.as_str()).collect();
    let mut csv = String::from("index,");
    for k in &keys {
        let _ = write!(csv, "{k},");
    }
    csv.push_str(
        "outcome,objective,feasible,score,margin_planned_m,margin_measured_m,knee_peak_window_nm\n",
    );
    for (i, e) in o.evaluations.iter().enumerate() {
        let _ = write!(csv, "{i},");
        for x in &e.x {
            let _ = write!(csv, "{x},");
        }
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{}",
            e.outcome,
            num(e.objective),
            e.feasible,
            e.score,
            num(e.margin_planned),
            num(e.margin_measured),
            num(e.knee_peak_window)
        );
    }
    harness::write_atomic(&out.join("evaluations.csv"), csv.as_bytes())?;
    let front = pareto(&o.evaluations);
    let mut pc = String::from("knee_peak_window_nm,margin_planned_m,");
    pc.push_str(&keys.join(","));
    pc.push('\n');
    for e in &front {
        let _ = write!(
            pc,
            "{},{}",
            e.knee_peak_window.unwrap_or(f64::NAN),
            e.margin_planned.unwrap_or(f64::NAN)
        );
        for x in &e.x {
            let _ = write!(pc, ",{x}");
        }
        pc.push('\n');
    }
    harness::write_atomic(&out.join("pareto.csv"), pc.as_bytes())?;
    let walked: Vec<(f64, f64)> = o
        .evaluations
        .iter()
        .filter(|e| e.outcome == "walked")
        .filter_map(|e| Some((e.knee_peak_window?, 1000.0 * e.margin_planned?)))
        .collect();
    let mut dots = harness::plot::Series::line("every walking candidate", walked);
    dots.dots = true;
    let chart = harness::plot::Chart {
        title: format!("{}: knee peak torque against planned margin", p.file.name),
        x_label: "knee peak torque, 10 ms window, N m".into(),
        y_label: "planned minimum margin, mm".into(),
        series: vec![
            dots,
            harness::plot::Series::line(
                "Pareto front",
                front
                    .iter()
                    .map(|e| {
                        (
                            e.knee_peak_window.unwrap_or(f64::NAN),
                            1000.0 * e.margin_planned.unwrap_or(f64::NAN),
                        )
                    })
                    .collect(),
            ),
            {
                let mut r = harness::plot::Series::line(
                    "the base pattern (reference)",
                    vec![(
                        o.reference.knee_peak_window.unwrap_or(f64::NAN),
                        1000.0 * o.reference.margin_planned.unwrap_or(f64::NAN),
                    )],
                );
                r.dots = true;
                r
            },
        ],
        equal_axes: false,
    };
    harness::write_atomic(&out.join("pareto.svg"), chart.to_svg().as_bytes())?;
    harness::write_atomic(&out.join("report.md"), report(p, o).as_bytes())?;
    Ok(())
}

/// `report.md`: the optimum beside the reference.
pub fn report(p: &Problem, o: &Outcome) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {}\n\n{}\n", p.file.name, p.file.description);
    let obj = &p.file.objective;
    let _ = writeln!(
        s,
        "Objective: minimise {:?}{}. Constraints: {}a walk without a fall. {} evaluations{}, CMA-ES, population {}, seed {}.\n",
        obj.figure,
        obj.joint
            .as_deref()
            .map(|j| format!(" of the {j}"))
            .unwrap_or_default(),
        match p.file.constraints.min_margin_planned {
            Some(m) => format!("planned margin ≥ {:.1} mm, ", 1000.0 * m),
            None => String::new(),
        },
        o.evaluations.len(),
        if o.interrupted { " (interrupted)" } else { "" },
        p.file
            .search
            .population
            .map_or("default".into(), |l| l.to_string()),
        p.file.search.seed
    );
    let _ = writeln!(s, "| | reference (the base scenario) | optimum |");
    let _ = writeln!(s, "|---|---|---|");
    let best = o.best.as_ref();
    for (i, v) in p.file.variable.iter().enumerate() {
        let _ = writeln!(
            s,
            "| `{}` | {} | {} |",
            v.key,
            o.reference.x[i],
            best.map_or("–".into(), |b| format!("{:.4}", b.x[i]))
        );
    }
    let row = |s: &mut String, name: &str, f: &dyn Fn(&Evaluation) -> Option<f64>, scale: f64| {
        let r = f(&o.reference);
        let b = best.and_then(f);
        let change = match (r, b) {
            (Some(r), Some(b)) if r != 0.0 => format!(" ({:+.1} %)", 100.0 * (b - r) / r),
            _ => String::new(),
        };
        let _ = writeln!(
            s,
            "| {name} | {} | {}{change} |",
            r.map_or("–".into(), |v| format!("{:.2}", v * scale)),
            b.map_or("–".into(), |v| format!("{:.2}", v * scale))
        );
    };
    row(&mut s, "objective", &|e| e.objective, 1.0);
    row(
        &mut s,
        "knee peak torque, 10 ms window, N m",
        &|e| e.knee_peak_window,
        1.0,
    );
    row(
        &mut s,
        "planned minimum margin, mm",
        &|e| e.margin_planned,
        1000.0,
    );
    row(
        &mut s,
        "measured minimum margin, mm",
        &|e| e.margin_measured,
        1000.0,
    );
    let _ = writeln!(s, "\nOutcomes: {}.\n", outcome_counts(&o.evaluations));
    if let (Some(c), false) = (&p.file.confirm, o.confirmations.is_empty()) {
        let _ = writeln!(
            s,
            "Confirmed: the reference and the optimum simulated again with {}.\n",
            if c.set.is_empty() {
                "the search's settings".to_string()
            } else {
                format!("`{}`", c.set.join("`, `"))
            }
        );
        let _ = writeln!(
            s,
            "| engine | reference: objective | optimum: objective | change | optimum: outcome, measured margin |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for k in &o.confirmations {
            let (r, b) = (k.reference.objective, k.best.objective);
            let change = match (r, b) {
                (Some(r), Some(b)) if r != 0.0 => format!("{:+.1} %", 100.0 * (b - r) / r),
                _ => "–".into(),
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {change} | {}, {} |",
                k.engine,
                r.map_or("–".into(), |v| format!("{v:.2}")),
                b.map_or("–".into(), |v| format!("{v:.2}")),
                k.best.outcome,
                k.best
                    .margin_measured
                    .map_or("–".into(), |m| format!("{:.1} mm", 1e3 * m))
            );
        }
        let _ = writeln!(s);
    }
    s
}

fn outcome_counts(evals: &[Evaluation]) -> String {
    let mut c: BTreeMap<&str, usize> = BTreeMap::new();
    for e in evals {
        *c.entry(e.outcome.as_str()).or_default() += 1;
    }
    c.iter()
        .map(|(k, v)| format!("{v} {k}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fold_reflects_into_the_unit_interval() {
        for (u, want) in [
            (0.3, 0.3),
            (1.2, 0.8),
            (-0.25, 0.25),
            (2.5, 0.5),
            (-1.5, 0.5),
        ] {
            assert!((fold(u) - want).abs() < 1e-12, "{u}: {}", fold(u));
        }
    }

    fn ev(k: f64, m: f64) -> Evaluation {
        Evaluation {
            x: vec![k, m],
            outcome: "walked".into(),
            reason: None,
            objective: Some(k),
            margin_planned: Some(m),
            margin_measured: None,
            knee_peak_window: Some(k),
            feasible: true,
            score: k,
        }
    }

    /// (100, 0.03) and (90, 0.02) trade off; (110, 0.02) is dominated by both.
    #[test]
    fn the_pareto_front_keeps_the_trade_offs() {
        let e = [
            ev(100.0, 0.03),
            ev(110.0, 0.02),
            ev(90.0, 0.02),
            ev(95.0, 0.01),
        ];
        let f: Vec<f64> = pareto(&e)
            .iter()
            .map(|e| e.knee_peak_window.unwrap())
            .collect();
        assert_eq!(f, vec![90.0, 100.0]);
    }
}
