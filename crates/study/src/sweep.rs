//! `gaitlab sweep`: a base scenario and a grid over any of its keys; every case planned and
//! simulated (in parallel, one simulation per thread), then tables and plots for sizing the
//! actuators (the paper's Figs. 7–9).
//!
//! Layout of the output folder:
//! - `cases/<id>/summary.json`, `cases/<id>/series.csv` (100 Hz torque and speed of every
//!   joint), `cases/<id>/case.toml` (the scenario the case ran), optional `run.mcap`;
//! - `summary.csv`, `peak_torque.svg`, `peak_speed.svg` (every step) and
//!   `peak_torque_window.svg`, `peak_speed_window.svg` (over `output.peak_window_s`), `timeseries_<joint>.svg`,
//!   `torque_speed_<joint>.svg`, written by [`finalize`] from the case files alone, so that a
//!   merge of shards gives the same bytes as one unsharded run.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use model::{JOINT_NAMES, NUM_JOINTS};
use serde::Deserialize;

use harness::HarnessError;
use harness::LoadedScenario;
use harness::Summary;
use harness::plot::{BarChart, Chart, Series};
use harness::write_atomic;
use harness::{RunOptions, run};

/// Most cases a sweep may have.
pub const MAX_CASES: usize = 10_000;

/// `[[axis]]` of a sweep file: one scenario key and its values.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Axis {
    /// Dotted scenario key, e.g. `gait.h_ao`; a table key (e.g. `gait`) takes inline-table
    /// values whose keys are swept together.
    pub key: String,
    /// Explicit values.
    pub values: Option<Vec<toml::Value>>,
    /// `[start, stop, step]`: start, start + step, … up to stop (included within 1e-9).
    pub range: Option<Vec<f64>>,
}

/// A sweep file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SweepFile {
    /// Study name.
    pub name: Option<String>,
    /// What the study shows (documentation only).
    #[allow(dead_code, reason = "read by people, not by the code")]
    pub description: Option<String>,
    /// Base scenario, relative to the sweep file (default: the built-in default).
    pub base: Option<PathBuf>,
    /// Write an MCAP log per case (default false).
    #[serde(default)]
    pub mcap: bool,
    /// Joints whose time series are plotted (default: left hip pitch, knee, ankle pitch).
    pub plot_joints: Option<Vec<String>>,
    /// Scenario keys set in every case, on top of the base (a table like a scenario's, e.g.
    /// `[set.sim] effort_limit = "report"`).
    pub set: Option<toml::Table>,
    /// The grid axes (cross product; the first axis varies slowest).
    pub axis: Vec<Axis>,
}

/// One case of a sweep.
#[derive(Debug, Clone)]
pub struct Case {
    /// Index in the full grid.
    pub index: usize,
    /// `c0000`, `c0001`, …
    pub id: String,
    /// (key, value as TOML text) per axis.
    pub values: Vec<(String, String)>,
    /// The scenario text the case runs.
    pub scenario_text: String,
}

/// A sweep file read and expanded.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Study name.
    pub name: String,
    /// File it came from.
    pub source_name: String,
    /// Folder of the base scenario (relative paths in it resolve from there).
    pub base_dir: PathBuf,
    /// Per-case MCAP logs.
    pub mcap: bool,
    /// Joints whose time series are plotted.
    pub plot_joints: Vec<String>,
    /// Axis keys, in order.
    pub keys: Vec<String>,
    /// All cases.
    pub cases: Vec<Case>,
    /// The study's identity: SHA-256 of the resolved sweep (name, columns, plotted joints,
    /// logs, and every case's id and scenario text). Each case folder records it, so that a
    /// folder never mixes two studies.
    pub id: String,
}

fn set_dotted(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut t = table;
    for p in &parts[..parts.len() - 1] {
        let entry = t
            .entry((*p).to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{p}` is not a table"))?;
    }
    let last = parts[parts.len() - 1];
    // A table value is merged into an existing table (several keys swept together).
    match (t.get_mut(last), value) {
        (Some(toml::Value::Table(existing)), toml::Value::Table(new)) => {
            for (k, v) in new {
                existing.insert(k, v);
            }
        }
        (_, value) => {
            t.insert(last.to_string(), value);
        }
    }
    Ok(())
}

/// `over` merged into `base`, table by table (its values win).
fn merge_table(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_table(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// The keys to set in a case, from its scenario and resolved settings: dotted key and value.
pub type CaseSets<'a> =
    dyn Fn(&LoadedScenario, &harness::Resolved) -> Vec<(String, toml::Value)> + 'a;

/// Reads the base scenario a sweep names: its text and folder, or why not.
type BaseLoader<'a> = dyn Fn(&Path) -> Result<(String, PathBuf), String> + 'a;

/// The paper's three actuator studies (Figs. 7–9), embedded at build time.
pub const BUILTIN_STUDIES: [(&str, &str); 3] = [
    (
        "fig7_foot_clearance",
        include_str!("../../../scenarios/sweeps/fig7_foot_clearance.toml"),
    ),
    (
        "fig8_hip_height",
        include_str!("../../../scenarios/sweeps/fig8_hip_height.toml"),
    ),
    (
        "fig9_foot_angle",
        include_str!("../../../scenarios/sweeps/fig9_foot_angle.toml"),
    ),
];

impl Sweep {
    /// Reads a sweep file and expands its grid; every case's scenario is parsed and checked
    /// here, so a bad key or value fails before anything runs.
    pub fn from_file(path: &Path) -> Result<Sweep, HarnessError> {
        let src = path.display().to_string();
        let text = harness::read_text(path, "sweep file")?;
        let dir = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::parse(&text, src, &stem, &|b: &Path| {
            let p = dir.join(b);
            let same = |x: &Path| std::fs::canonicalize(x).ok();
            if same(&p).is_some() && same(&p) == same(path) {
                return Err("names this sweep file itself: base must name a scenario file".into());
            }
            let t = harness::read_text(&p, "base scenario").map_err(|e| e.to_string())?;
            let d = p
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from("."));
            Ok((t, d))
        })
    }

    /// One of the paper's three studies as embedded in the binary (`scenarios/sweeps/NAME.toml`,
    /// whose base is the built-in default scenario), so that `gaitlab bench` runs anywhere.
    pub fn builtin(name: &str) -> Result<Sweep, HarnessError> {
        let text = BUILTIN_STUDIES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .ok_or_else(|| {
                HarnessError::input(format!(
                    "no built-in study \"{name}\" (one of {})",
                    BUILTIN_STUDIES.map(|(n, _)| n).join(", ")
                ))
            })?;
        let src = format!("<built-in study: scenarios/sweeps/{name}.toml>");
        Self::parse(text, src, name, &|b: &Path| {
            if b == Path::new("../level_ground.toml") {
                Ok((
                    harness::DEFAULT_SCENARIO_TOML.to_string(),
                    PathBuf::from("."),
                ))
            } else {
                Err("a built-in study can only build on ../level_ground.toml".into())
            }
        })
    }

    /// One scenario file as a study of one case (`c0000`, no axis), so that a comparison can
    /// run a shipped scenario as it runs a sweep. The case runs the file as written.
    pub fn single(path: &Path) -> Result<Sweep, HarnessError> {
        let sc = LoadedScenario::from_file(path)?;
        let r = harness::resolve(&sc)?;
        let total = r.duration.unwrap_or(r.gait.planned_duration() + r.settle);
        harness::check_work(&sc, &r, total, &RunOptions::default())?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let scenario_text = harness::read_text(path, "scenario file")?;
        let cases = vec![Case {
            index: 0,
            id: "c0000".into(),
            values: Vec::new(),
            scenario_text,
        }];
        let plot_joints: Vec<String> = ["l_hip_pitch", "l_knee", "l_ankle_pitch"]
            .map(String::from)
            .to_vec();
        let id = study_id(&name, &[], &plot_joints, false, &cases);
        Ok(Sweep {
            name,
            source_name: path.display().to_string(),
            base_dir: sc.base_dir.clone(),
            mcap: false,
            plot_joints,
            keys: Vec::new(),
            cases,
            id,
        })
    }

    /// The same study with keys set in every case on top of its own (`sets(case)`: dotted key
    /// and value per key; they win over the file's `[set]` and the axis values), each case
    /// checked again like a scenario file; `what` names the change in messages. The study's
    /// identity changes with the texts.
    pub fn with_case_sets(&self, what: &str, sets: &CaseSets<'_>) -> Result<Sweep, HarnessError> {
        let mut out = self.clone();
        for c in &mut out.cases {
            let case_name = format!("{} case {} ({what})", self.source_name, c.id);
            let mut sc = LoadedScenario::from_str(&c.scenario_text, &case_name)?;
            sc.base_dir = self.base_dir.clone();
            let r = harness::resolve(&sc)?;
            let mut t: toml::Table = toml::from_str(&c.scenario_text).map_err(|e| {
                HarnessError::input(format!("{case_name}: {}", e.message().trim_end()))
            })?;
            for (key, v) in sets(&sc, &r) {
                set_dotted(&mut t, &key, v)
                    .map_err(|e| HarnessError::input(format!("{case_name}: {key}: {e}")))?;
            }
            c.scenario_text = toml::to_string(&t)
                .map_err(|e| HarnessError::input(format!("{case_name}: {e}")))?;
            let mut sc = LoadedScenario::from_str(&c.scenario_text, &case_name)?;
            sc.base_dir = self.base_dir.clone();
            let r = harness::resolve(&sc)?;
            let total = r.duration.unwrap_or(r.gait.planned_duration() + r.settle);
            harness::check_work(&sc, &r, total, &RunOptions::default())?;
        }
        out.id = study_id(&out.name, &out.keys, &out.plot_joints, out.mcap, &out.cases);
        Ok(out)
    }

    /// Parses sweep text; `load_base` reads the file named by `base` (relative to the sweep
    /// file) and returns its text and folder.
    fn parse(
        text: &str,
        src: String,
        stem: &str,
        load_base: &BaseLoader<'_>,
    ) -> Result<Sweep, HarnessError> {
        let file: SweepFile = toml::from_str(text).map_err(|e| {
            HarnessError::input(format!("{src}: {}", harness::toml_error(text, &e)))
        })?;
        let (base_text, base_dir) = match &file.base {
            Some(b) => load_base(b)
                .map_err(|e| HarnessError::input(format!("{src}: base = {}: {e}", b.display())))?,
            None => (
                harness::DEFAULT_SCENARIO_TOML.to_string(),
                PathBuf::from("."),
            ),
        };
        // The base is a scenario of its own: parsed and checked as one, so that a bad key or
        // value in it is named with its file and line.
        let base_name = match &file.base {
            Some(b) => format!(
                "{src}: base = {}",
                base_dir.join(b.file_name().unwrap_or_default()).display()
            ),
            None => format!("{src}: base = <built-in default>"),
        };
        let mut base_sc = LoadedScenario::from_str(&base_text, &base_name)?;
        base_sc.base_dir = base_dir.clone();
        harness::resolve(&base_sc)?;
        let mut base: toml::Table = toml::from_str(&base_text)
            .map_err(|e| HarnessError::input(format!("{base_name}: {}", e.message().trim_end())))?;
        if let Some(set) = &file.set {
            merge_table(&mut base, set);
        }
        if file.axis.is_empty() {
            return Err(HarnessError::input(format!(
                "{src}: a sweep needs at least one [[axis]]"
            )));
        }
        let mut axes: Vec<(String, Vec<toml::Value>)> = Vec::new();
        for (i, a) in file.axis.iter().enumerate() {
            let word = |p: &str| {
                !p.is_empty()
                    && p.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            };
            if !a.key.split('.').all(word) {
                return Err(HarnessError::input(format!(
                    "{src}: axis[{i}]: key = \"{}\" is not a scenario key: give a dotted key such as gait.h_ao (or a table key such as gait with inline-table values)",
                    a.key
                )));
            }
            if let Some(j) = file.axis[..i].iter().position(|b| b.key == a.key) {
                return Err(HarnessError::input(format!(
                    "{src}: axis[{i}] and axis[{j}] both sweep key = \"{}\": one [[axis]] per key (sweep several keys together with a table key and inline-table values)",
                    a.key
                )));
            }
            axes.push((a.key.clone(), axis_values(&src, i, a)?));
        }
        let total = axes
            .iter()
            .try_fold(1usize, |acc, (_, v)| acc.checked_mul(v.len()))
            .unwrap_or(usize::MAX);
        if total > MAX_CASES {
            return Err(HarnessError::input(format!(
                "{src}: the grid has {total} cases, allowed at most {MAX_CASES}"
            )));
        }
        let name = file.name.as_deref().unwrap_or("sweep");
        let mut cases = Vec::with_capacity(total);
        for index in 0..total {
            cases.push(grid_case(
                &src, &base, &base_dir, &axes, name, index, file.mcap,
            )?);
        }
        let plot_joints = file.plot_joints.clone().unwrap_or_else(|| {
            vec![
                "l_hip_pitch".into(),
                "l_knee".into(),
                "l_ankle_pitch".into(),
            ]
        });
        for j in &plot_joints {
            if !JOINT_NAMES.contains(&j.as_str()) {
                return Err(HarnessError::input(format!(
                    "{src}: plot_joints: unknown joint \"{j}\" (one of {})",
                    JOINT_NAMES.join(", ")
                )));
            }
        }
        let name = file.name.clone().unwrap_or_else(|| stem.to_string());
        let keys = column_keys(&cases);
        let id = study_id(&name, &keys, &plot_joints, file.mcap, &cases);
        Ok(Sweep {
            name,
            source_name: src,
            base_dir,
            mcap: file.mcap,
            plot_joints,
            keys,
            cases,
            id,
        })
    }
}

/// The values of sweep axis `i`: its `values` list, or its `range = [start, stop, step]`
/// (at most [`MAX_CASES`] values, each rounded to 12 significant digits).
fn axis_values(src: &str, i: usize, a: &Axis) -> Result<Vec<toml::Value>, HarnessError> {
    Ok(match (&a.values, a.range.as_deref()) {
        (Some(v), None) if !v.is_empty() => v.clone(),
        (None, Some(r)) if r.len() != 3 => {
            return Err(HarnessError::input(format!(
                "{src}: axis[{i}] ({}): range has {} numbers: give range = [start, stop, step]",
                a.key,
                r.len()
            )));
        }
        (None, Some(&[start, stop, step])) => {
            if !(step.is_finite()
                && step > 0.0
                && start.is_finite()
                && stop.is_finite()
                && stop >= start)
            {
                return Err(HarnessError::input(format!(
                    "{src}: axis[{i}] ({}): range = [start, stop, step] needs step > 0 and stop >= start",
                    a.key
                )));
            }
            // Counted in floating point, so that no range overflows the count.
            let count = ((stop - start) / step + 1e-9).floor() + 1.0;
            if !(count >= 1.0 && count <= MAX_CASES as f64) {
                return Err(HarnessError::input(format!(
                    "{src}: axis[{i}] ({}): range = [{start}, {stop}, {step}] has {} values, allowed 1 to {MAX_CASES}",
                    a.key,
                    harness::num_text(count)
                )));
            }
            let n = count as usize;
            // Rounded to 12 significant digits: 0.145, not 0.14500000000000002, in the
            // case labels and scenario text.
            (0..n)
                .map(|k| toml::Value::Float(round_12(start + k as f64 * step, start, stop)))
                .collect()
        }
        _ => {
            return Err(HarnessError::input(format!(
                "{src}: axis[{i}] ({}): give either a non-empty `values` list or `range = [start, stop, step]`",
                a.key
            )));
        }
    })
}

/// A range value `v` rounded to 12 significant digits of the range's magnitude (the larger of
/// |start| and |stop|), so that a value near zero of a range through zero is 0, not 5.55e-17.
fn round_12(v: f64, start: f64, stop: f64) -> f64 {
    let mag = start.abs().max(stop.abs());
    if mag == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(11 - mag.log10().floor() as i32);
    (v * scale).round() / scale
}

/// Case `index` of the grid (the last axis varies fastest): the base scenario with the
/// case's axis values set, checked like a scenario file.
fn grid_case(
    src: &str,
    base: &toml::Table,
    base_dir: &Path,
    axes: &[(String, Vec<toml::Value>)],
    name: &str,
    index: usize,
    mcap: bool,
) -> Result<Case, HarnessError> {
    let mut rem = index;
    let mut pick = vec![0usize; axes.len()];
    for k in (0..axes.len()).rev() {
        pick[k] = rem % axes[k].1.len();
        rem /= axes[k].1.len();
    }
    let mut t = base.clone();
    let mut values = Vec::new();
    for (k, (key, vals)) in axes.iter().enumerate() {
        let v = vals[pick[k]].clone();
        set_dotted(&mut t, key, v.clone())
            .map_err(|e| HarnessError::input(format!("{src}: axis key {key}: {e}")))?;
        // A table value sweeps several keys together: one column per sub-key.
        match &v {
            toml::Value::Table(t) => {
                for (sub, sv) in t {
                    values.push((format!("{key}.{sub}"), value_text(sv)));
                }
            }
            _ => values.push((key.clone(), value_text(&v))),
        }
    }
    for (k, (key, _)) in values.iter().enumerate() {
        if values[..k].iter().any(|(other, _)| other == key) {
            return Err(HarnessError::input(format!(
                "{src}: two axes set {key}: one [[axis]] per key"
            )));
        }
    }
    let id = format!("c{index:04}");
    t.insert("name".into(), toml::Value::String(format!("{name}-{id}")));
    let scenario_text =
        toml::to_string(&t).map_err(|e| HarnessError::input(format!("{src}: {e}")))?;
    let case_name = format!(
        "{src} case {id} ({})",
        values
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut sc = LoadedScenario::from_str(&scenario_text, &case_name)?;
    sc.base_dir = base_dir.to_path_buf();
    let r = harness::resolve(&sc)?;
    // The work of the case, refused here before any case runs.
    let total = r.duration.unwrap_or(r.gait.planned_duration() + r.settle);
    let opts = RunOptions {
        mcap: mcap.then(|| PathBuf::from("run.mcap")),
        ..RunOptions::default()
    };
    harness::check_work(&sc, &r, total, &opts)?;
    Ok(Case {
        index,
        id,
        values,
        scenario_text,
    })
}

/// The study's identity ([`Sweep::id`]): SHA-256 over its name, columns, plotted joints,
/// logs flag and every case's id and scenario text, each length-prefixed.
fn study_id(
    name: &str,
    keys: &[String],
    plot_joints: &[String],
    mcap: bool,
    cases: &[Case],
) -> String {
    let mut text = String::new();
    let mut part = |s: &str| {
        let _ = write!(text, "{}:{s};", s.len());
    };
    part(name);
    keys.iter().for_each(|k| part(k));
    part("|");
    plot_joints.iter().for_each(|j| part(j));
    part(if mcap { "mcap" } else { "no-mcap" });
    for c in cases {
        part(&c.id);
        part(&c.scenario_text);
    }
    harness::sha256_hex(text.as_bytes())
}

/// A swept value as table text: strings without their TOML quotes.
fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The swept keys as table columns, in order of first appearance.
fn column_keys(cases: &[Case]) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for c in cases {
        for (k, _) in &c.values {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    keys
}

/// `--shard I/N`: which cases this process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// I, from 0.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` with 0 ≤ I < N.
    pub fn parse(s: &str) -> Result<Shard, HarnessError> {
        let bad = || {
            HarnessError::input(format!(
                "--shard {s}: expected I/N with 0 <= I < N, e.g. 0/4"
            ))
        };
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

/// How a sweep runs.
#[derive(Clone, Copy)]
pub struct SweepOptions<'a> {
    /// Worker threads (one simulation each).
    pub jobs: usize,
    /// Only every N-th case from I.
    pub shard: Option<Shard>,
    /// Called after each case with (cases done, cases to run).
    pub progress: Option<&'a (dyn Fn(usize, usize) + Sync)>,
    /// Set from another thread (Ctrl-C, SIGTERM) to stop: no new case starts, the running
    /// ones stop and are left incomplete, and a rerun of the same command resumes.
    pub stop: Option<&'a std::sync::atomic::AtomicBool>,
}

impl std::fmt::Debug for SweepOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SweepOptions")
            .field("jobs", &self.jobs)
            .field("shard", &self.shard)
            .finish_non_exhaustive()
    }
}

/// Runs the sweep's cases (or this shard's) into `out`, then writes the tables and plots of
/// what `out` holds. Returns a short report.
pub fn run_sweep(
    sweep: &Sweep,
    out: &Path,
    opts: &SweepOptions<'_>,
) -> Result<String, HarnessError> {
    harness::check_folder(out)?;
    check_study_folder(sweep, out)?;
    let mine: Vec<&Case> = sweep
        .cases
        .iter()
        .filter(|c| opts.shard.is_none_or(|s| c.index % s.count == s.index))
        .collect();
    // A case already complete in this folder (same study, checked) is not run again: an
    // interrupted sweep resumes where it stopped.
    let todo: Vec<&Case> = mine
        .iter()
        .copied()
        .filter(|c| !case_complete(&out.join("cases").join(&c.id)))
        .collect();
    write_manifest(sweep, out)?;
    let stopped = || opts.stop.is_some_and(|s| s.load(Ordering::Relaxed));
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let first_error: Mutex<Option<HarnessError>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..opts.jobs.max(1).min(todo.len().max(1)) {
            scope.spawn(|| {
                loop {
                    if stopped() {
                        break;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(case) = todo.get(k) else { break };
                    if let Err(e) = run_case(sweep, case, out, opts.stop) {
                        let mut g = first_error.lock().unwrap_or_else(|p| p.into_inner());
                        g.get_or_insert(e);
                    }
                    let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                    if let Some(p) = opts.progress {
                        p(d, todo.len());
                    }
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    if stopped() {
        let left = mine
            .iter()
            .filter(|c| !case_complete(&out.join("cases").join(&c.id)))
            .count();
        return Err(HarnessError::RunFailed {
            message: format!(
                "{}: interrupted with {left} of {} cases not done; the finished ones are kept in {}: rerun the same command to resume",
                sweep.source_name,
                mine.len(),
                out.display()
            ),
        });
    }
    let Some(shard) = opts.shard else {
        return finalize(out);
    };
    // Shards of one study may share a folder (job arrays often do): each writes only its own
    // cases, and the shard that finds every case of the study complete writes the tables. At
    // least one does: each shard looks after its own cases are complete, so the last to look
    // sees all of them. Two that both see them write the same bytes.
    let missing = missing_cases(out, &read_manifest(out)?);
    if missing.is_empty() {
        let report = finalize(out)?;
        return Ok(format!(
            "shard {}/{}: {} cases run; every case of the study is in {}, tables written\n{report}",
            shard.index,
            shard.count,
            todo.len(),
            out.display()
        ));
    }
    Ok(format!(
        "shard {}/{}: {} cases run into {}; {} of {} cases of the study are not there yet (first: {}). The tables are written by the shard that completes the study in this folder, or by `gaitlab sweep merge` over the shards' folders.",
        shard.index,
        shard.count,
        todo.len(),
        out.display(),
        missing.len(),
        sweep.cases.len(),
        missing[0]
    ))
}

/// The file in each case folder that ties it to its study: the study's identity, the case's
/// id, index and grid point, and the SHA-256 of the scenario text it runs.
const CASE_JSON: &str = "case.json";

/// What [`CASE_JSON`] holds.
#[derive(Debug, serde::Serialize, Deserialize)]
struct CaseRecord {
    /// [`Sweep::id`].
    study_sha256: String,
    /// `c0000`, …
    id: String,
    /// Index in the full grid.
    index: usize,
    /// The grid point: (column, value as text) per swept key.
    values: Vec<(String, String)>,
    /// SHA-256 of `case.toml`.
    scenario_sha256: String,
}

/// The text of a case's [`CASE_JSON`].
fn case_record(sweep: &Sweep, case: &Case) -> String {
    let r = CaseRecord {
        study_sha256: sweep.id.clone(),
        id: case.id.clone(),
        index: case.index,
        values: case.values.clone(),
        scenario_sha256: harness::sha256_hex(case.scenario_text.as_bytes()),
    };
    let mut text = serde_json::to_string_pretty(&r).unwrap_or_default();
    text.push('\n');
    text
}

/// Refuses to run `sweep` into a folder that holds another study: a `sweep.json` of another
/// study, or a case folder that is not one of this study's (another study's shard, a case
/// from an older gaitlab without its record, an edited record).
fn check_study_folder(sweep: &Sweep, out: &Path) -> Result<(), HarnessError> {
    if let Ok(text) = std::fs::read_to_string(out.join("sweep.json")) {
        let m: ManifestIn = serde_json::from_str(&text).map_err(|e| {
            HarnessError::input(format!(
                "{}: not a study's sweep.json ({e}): use another output folder",
                out.join("sweep.json").display()
            ))
        })?;
        if m.study_sha256 != sweep.id {
            return Err(HarnessError::input(format!(
                "{}: the folder holds another study (\"{}\", study_sha256 {}), not {} (\"{}\", study_sha256 {}): write each study into its own folder",
                out.display(),
                m.name,
                short(&m.study_sha256),
                sweep.source_name,
                sweep.name,
                short(&sweep.id)
            )));
        }
    }
    let cases = out.join("cases");
    let Ok(rd) = std::fs::read_dir(&cases) else {
        return Ok(());
    };
    let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for dir in entries {
        let name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let Some(case) = sweep.cases.iter().find(|c| c.id == name) else {
            return Err(HarnessError::input(format!(
                "{}: case {name} is not a case of {} ({} cases): the folder holds another study; write each study into its own folder",
                dir.display(),
                sweep.source_name,
                sweep.cases.len()
            )));
        };
        // A case folder made but not yet written (a run killed at its start) is redone.
        if !dir.join(CASE_JSON).exists() && !case_complete(&dir) {
            continue;
        }
        let rec = read_case_record(&dir)?;
        if rec.study_sha256 != sweep.id || rec.index != case.index {
            return Err(HarnessError::input(format!(
                "{}: case {name} belongs to another study (study_sha256 {}, not {}'s {}): write each study into its own folder",
                dir.display(),
                short(&rec.study_sha256),
                sweep.source_name,
                short(&sweep.id)
            )));
        }
    }
    Ok(())
}

/// The first 12 hex digits of a hash, for messages.
fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}

fn read_case_record(dir: &Path) -> Result<CaseRecord, HarnessError> {
    let p = dir.join(CASE_JSON);
    let text = std::fs::read_to_string(&p).map_err(|e| {
        HarnessError::input(format!(
            "{}: {e}: the case has no record of its study (written by another program, or by a gaitlab before 0.2): run the study again into a new folder",
            p.display()
        ))
    })?;
    serde_json::from_str(&text)
        .map_err(|e| HarnessError::input(format!("{}: not a case record: {e}", p.display())))
}

/// Checks a finished case against its study before its figures are used: its record names
/// the study and this case, its `case.toml` and `summary.json` are the scenario it recorded,
/// and its `series.csv` is whole (every row of the header's width, ending in a newline).
fn check_case(out: &Path, m: &ManifestIn, id: &str) -> Result<(), HarnessError> {
    let dir = out.join("cases").join(id);
    let rec = read_case_record(&dir)?;
    let bad = |what: String| HarnessError::input(format!("{}: case {id}: {what}", dir.display()));
    if m.study_sha256.is_empty() || rec.study_sha256 != m.study_sha256 || rec.id != id {
        return Err(bad(format!(
            "belongs to another study (its record: study_sha256 {}, id {}; the folder's sweep.json: {})",
            short(&rec.study_sha256),
            rec.id,
            short(&m.study_sha256)
        )));
    }
    let toml_text =
        std::fs::read(dir.join("case.toml")).map_err(|e| bad(format!("case.toml: {e}")))?;
    if harness::sha256_hex(&toml_text) != rec.scenario_sha256 {
        return Err(bad(
            "case.toml is not the scenario the case ran (edited after the run): run the case again"
                .into(),
        ));
    }
    if dir.join("error.txt").is_file() {
        return Ok(());
    }
    let text = std::fs::read_to_string(dir.join("summary.json")).map_err(|e| {
        bad(format!(
            "summary.json: {e} (the case did not finish: run it again)"
        ))
    })?;
    let sm: Summary = serde_json::from_str(&text)
        .map_err(|e| bad(format!("summary.json is not a run summary: {e}")))?;
    if sm.scenario_sha256 != rec.scenario_sha256 {
        return Err(bad(
            "summary.json is of another scenario than case.toml: run the case again".into(),
        ));
    }
    let series = dir.join("series.csv");
    {
        let text = std::fs::read_to_string(&series).map_err(|e| {
            bad(format!(
                "series.csv: {e} (the case did not finish: run it again)"
            ))
        })?;
        let width = 1 + 2 * NUM_JOINTS;
        if !text.ends_with('\n') {
            return Err(bad(
                "series.csv is truncated (its last row has no end)".into()
            ));
        }
        for (n, line) in text.lines().enumerate() {
            let fields: Vec<&str> = line.split(',').collect();
            let ok = fields.len() == width
                && (n == 0 || fields.iter().all(|f| f.parse::<f64>().is_ok()));
            if !ok {
                return Err(bad(format!(
                    "series.csv line {} is malformed (expected {width} numbers): the file is damaged; run the case again",
                    n + 1
                )));
            }
        }
    }
    Ok(())
}

/// A case folder is complete when its last file is there: `series.csv` after a simulation,
/// `error.txt` for a case that could not be planned.
fn case_complete(dir: &Path) -> bool {
    dir.join("series.csv").is_file() || dir.join("error.txt").is_file()
}

/// The ids of the manifest `m`'s cases whose folder in `out` is not complete.
fn missing_cases(out: &Path, m: &ManifestIn) -> Vec<String> {
    m.cases
        .iter()
        .map(|row| row.get("id").cloned().unwrap_or_default())
        .filter(|id| !case_complete(&out.join("cases").join(id)))
        .collect()
}

/// A case's sizing samples file ([`harness::SizingSamples::to_bytes`]): every simulator step's
/// time, part of the run, joint torques and speeds, from which its `summary.json` sizing
/// figures are recomputed.
pub const SIZING_SAMPLES: &str = "sizing_samples.f64";

fn run_case(
    sweep: &Sweep,
    case: &Case,
    out: &Path,
    stop: Option<&std::sync::atomic::AtomicBool>,
) -> Result<(), HarnessError> {
    let dir = out.join("cases").join(&case.id);
    std::fs::create_dir_all(&dir).map_err(|e| HarnessError::io(&dir, e))?;
    // A folder reused from an earlier run must not keep that run's outcome: a stale
    // error.txt would be read instead of this run's summary.
    for f in [
        "error.txt",
        "series.csv",
        "summary.json",
        "run.mcap",
        SIZING_SAMPLES,
    ] {
        match std::fs::remove_file(dir.join(f)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(HarnessError::io(&dir.join(f), e));
            }
            _ => {}
        }
    }
    write_atomic(&dir.join(CASE_JSON), case_record(sweep, case).as_bytes())?;
    write_atomic(&dir.join("case.toml"), case.scenario_text.as_bytes())?;
    let mut sc = LoadedScenario::from_str(
        &case.scenario_text,
        &format!("{} case {}", sweep.source_name, case.id),
    )?;
    sc.base_dir = sweep.base_dir.clone();
    let opts = RunOptions {
        mcap: sweep.mcap.then(|| dir.join("run.mcap")),
        summary: Some(dir.join("summary.json")),
        series_hz: Some(100.0),
        stop,
        ..RunOptions::default()
    };
    match run(&sc, &opts) {
        // Left incomplete (no series.csv): a rerun runs it again.
        Ok(outcome) if outcome.interrupted => Ok(()),
        Ok(outcome) => {
            let mut csv = String::from("t");
            for n in JOINT_NAMES {
                let _ = write!(csv, ",{n}_torque_nm");
            }
            for n in JOINT_NAMES {
                let _ = write!(csv, ",{n}_speed_rad_s");
            }
            csv.push('\n');
            for row in &outcome.series {
                let _ = write!(csv, "{}", row.t);
                for v in row.tau.iter().chain(row.qd.iter()) {
                    let _ = write!(csv, ",{v}");
                }
                csv.push('\n');
            }
            // The sizing figures' inputs at the rate they were computed (every simulator
            // step), before series.csv: a case counts as complete once series.csv is there.
            write_atomic(
                &dir.join(SIZING_SAMPLES),
                &outcome.sizing_samples.to_bytes(),
            )?;
            write_atomic(&dir.join("series.csv"), csv.as_bytes())
        }
        // A case that cannot be planned, or whose plan cannot balance, is a result of the
        // study, not an abort; a bad input (a limit, a value) stops the study.
        Err(e @ (HarnessError::Plan { .. } | HarnessError::Infeasible { .. })) => {
            write_atomic(&dir.join("error.txt"), format!("{e}\n").as_bytes())
        }
        Err(e) => Err(e),
    }
}

/// `sweep.json` in the output: the keys, the plotted joints and every case of the grid.
fn write_manifest(sweep: &Sweep, out: &Path) -> Result<(), HarnessError> {
    #[derive(serde::Serialize)]
    struct Manifest<'a> {
        name: &'a str,
        study_sha256: &'a str,
        keys: &'a [String],
        plot_joints: &'a [String],
        cases: Vec<BTreeMap<&'a str, String>>,
    }
    let cases = sweep
        .cases
        .iter()
        .map(|c| {
            let mut m = BTreeMap::new();
            m.insert("id", c.id.clone());
            for (k, v) in &c.values {
                m.insert(k.as_str(), v.clone());
            }
            m
        })
        .collect();
    let m = Manifest {
        name: &sweep.name,
        study_sha256: &sweep.id,
        keys: &sweep.keys,
        plot_joints: &sweep.plot_joints,
        cases,
    };
    let mut text = serde_json::to_string_pretty(&m).map_err(|e| HarnessError::io(out, e))?;
    text.push('\n');
    write_atomic(&out.join("sweep.json"), text.as_bytes())
}

#[derive(Debug, Deserialize)]
struct ManifestIn {
    name: String,
    /// [`Sweep::id`] (empty in a folder written before studies recorded it).
    #[serde(default)]
    study_sha256: String,
    keys: Vec<String>,
    plot_joints: Vec<String>,
    cases: Vec<BTreeMap<String, String>>,
}

fn read_manifest(dir: &Path) -> Result<ManifestIn, HarnessError> {
    let p = dir.join("sweep.json");
    let text = std::fs::read_to_string(&p)
        .map_err(|e| HarnessError::input(format!("{}: {e}", p.display())))?;
    serde_json::from_str(&text).map_err(|e| HarnessError::input(format!("{}: {e}", p.display())))
}

/// `gaitlab sweep merge`: copies the case folders of several shard outputs into `out` and
/// writes the tables and plots there. The shards must come from the same sweep file, and
/// every case is checked (its record, `case.toml`, summary and series) before anything is written. The merged folder is
/// built beside `out` and moved into place when complete: a merge that fails leaves no
/// `out` (or the one that was there). `out` must be new, empty, or an earlier merge of the
/// same study.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<String, HarnessError> {
    let first = dirs.first().ok_or_else(|| {
        HarnessError::input("gaitlab sweep merge: name at least one shard folder")
    })?;
    harness::check_folder(out)?;
    let manifest_text = std::fs::read(first.join("sweep.json"))
        .map_err(|e| HarnessError::input(format!("{}: {e}", first.join("sweep.json").display())))?;
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    for d in dirs {
        if abs(d) == abs(out) {
            return Err(HarnessError::input(format!(
                "{}: the merge's output is one of its shards: give -o a new folder",
                out.display()
            )));
        }
        let t = std::fs::read(d.join("sweep.json"))
            .map_err(|e| HarnessError::input(format!("{}: {e}", d.join("sweep.json").display())))?;
        if t != manifest_text {
            return Err(HarnessError::input(format!(
                "{}: sweep.json differs from {}: the shards are not of the same sweep",
                d.display(),
                first.display()
            )));
        }
    }
    let m = read_manifest(first)?;
    if m.study_sha256.is_empty() {
        return Err(HarnessError::input(format!(
            "{}: sweep.json has no study_sha256 (written by a gaitlab before 0.2): run the study again",
            first.join("sweep.json").display()
        )));
    }
    // The output: new, empty, or an earlier merge of this study (replaced when complete).
    let replace = match std::fs::read_dir(out).map(|mut rd| rd.next().is_none()) {
        Err(_) => false,
        Ok(true) => true,
        Ok(false) => match read_manifest(out) {
            Ok(o) if o.study_sha256 == m.study_sha256 => true,
            _ => {
                return Err(HarnessError::input(format!(
                    "{}: the folder exists and is not a merge of this study: give -o a new or empty folder",
                    out.display()
                )));
            }
        },
    };
    // Every case of every shard checked before anything is written.
    let mut sources: BTreeMap<String, PathBuf> = BTreeMap::new();
    for d in dirs {
        let cases = d.join("cases");
        let rd = std::fs::read_dir(&cases)
            .map_err(|e| HarnessError::input(format!("{}: {e}", cases.display())))?;
        let mut entries: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
        entries.sort();
        for case in entries {
            let id = case
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if !m.cases.iter().any(|row| row.get("id") == Some(&id)) {
                return Err(HarnessError::input(format!(
                    "{}: case {id} is not a case of the study \"{}\"",
                    case.display(),
                    m.name
                )));
            }
            if !case_complete(&case) {
                continue;
            }
            check_case(d, &m, &id)?;
            sources.entry(id).or_insert(case);
        }
    }
    let missing: Vec<String> = m
        .cases
        .iter()
        .filter_map(|row| row.get("id"))
        .filter(|id| !sources.contains_key(*id))
        .cloned()
        .collect();
    if !missing.is_empty() {
        return Err(HarnessError::input(format!(
            "gaitlab sweep merge: {} of {} cases of the study \"{}\" are in none of the shard folders ({}): run every shard, then merge all their folders",
            missing.len(),
            m.cases.len(),
            m.name,
            missing.join(", ")
        )));
    }
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| HarnessError::io(parent, e))?;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "merge".into());
    let temp = parent.join(format!(".{name}.{}.merge.partial", std::process::id()));
    let _ = std::fs::remove_dir_all(&temp);
    let built = (|| {
        std::fs::create_dir_all(temp.join("cases")).map_err(|e| HarnessError::io(&temp, e))?;
        write_atomic(&temp.join("sweep.json"), &manifest_text)?;
        for (id, case) in &sources {
            let target = temp.join("cases").join(id);
            std::fs::create_dir_all(&target).map_err(|e| HarnessError::io(&target, e))?;
            let rd = std::fs::read_dir(case).map_err(|e| HarnessError::io(case, e))?;
            let mut files: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).collect();
            files.sort();
            for f in files {
                let bytes = std::fs::read(&f).map_err(|e| HarnessError::io(&f, e))?;
                write_atomic(&target.join(f.file_name().unwrap_or_default()), &bytes)?;
            }
        }
        finalize(&temp)
    })();
    let report = match built {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&temp);
            return Err(e);
        }
    };
    if replace {
        std::fs::remove_dir_all(out).map_err(|e| HarnessError::io(out, e))?;
    }
    std::fs::rename(&temp, out).map_err(|e| {
        let _ = std::fs::remove_dir_all(&temp);
        HarnessError::io(out, e)
    })?;
    // The report names the folder the tables are in now.
    Ok(report.replace(&temp.display().to_string(), &out.display().to_string()))
}

struct CaseData {
    id: String,
    values: Vec<String>,
    summary: Option<Summary>,
    error: Option<String>,
    series: Vec<Vec<f64>>,
}

/// Reads a case's outcome; its 100 Hz series only when `with_series` (they are what costs
/// memory in a large study).
fn read_case(
    dir: &Path,
    id: &str,
    keys: &[String],
    row: &BTreeMap<String, String>,
    with_series: bool,
) -> Result<CaseData, HarnessError> {
    let cdir = dir.join("cases").join(id);
    let values = keys
        .iter()
        .map(|k| row.get(k).cloned().unwrap_or_default())
        .collect();
    let err_path = cdir.join("error.txt");
    if let Ok(e) = std::fs::read_to_string(&err_path) {
        return Ok(CaseData {
            id: id.into(),
            values,
            summary: None,
            error: Some(e.trim().to_string()),
            series: Vec::new(),
        });
    }
    let sp = cdir.join("summary.json");
    let text = std::fs::read_to_string(&sp).map_err(|e| {
        HarnessError::input(format!(
            "{}: {e} (case not run: merge every shard)",
            sp.display()
        ))
    })?;
    let summary: Summary = serde_json::from_str(&text)
        .map_err(|e| HarnessError::input(format!("{}: {e}", sp.display())))?;
    let series = if with_series {
        read_series(&cdir)
    } else {
        Vec::new()
    };
    let error = summary.fall_reason.clone();
    Ok(CaseData {
        id: id.into(),
        values,
        summary: Some(summary),
        error,
        series,
    })
}

/// The rows of a case's `series.csv` (t, 12 torques, 12 speeds); empty if it has none.
fn read_series(case_dir: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(case_dir.join("series.csv"))
        .unwrap_or_default()
        .lines()
        .skip(1)
        .map(|l| l.split(',').filter_map(|v| v.parse::<f64>().ok()).collect())
        .collect()
}

/// Studies of at most this many cases get a plot per case (bars, time series, torque–speed
/// points, the per-joint table of `summary.md`); a larger one gets `sizing.md` and one
/// torque–speed envelope per plotted joint, read case by case so that memory stays flat (a
/// 1000-case grid plotted case by case wrote 64 MB SVGs and held 478 MB).
pub const PLOT_CASES: usize = 12;

/// Speed bins of a large study's torque–speed envelope, over ± the largest speed.
const ENVELOPE_BINS: usize = 80;

/// `summary.md`: per joint and case, the peak torque (every step and over the moving window),
/// peak speed and peak power, a `*` where the torque went above the URDF effort limit; then
/// the cases with their outcome and time above the limits, and the cases that did not run.
fn markdown_table(name: &str, cases: &[CaseData], label: &dyn Fn(&CaseData) -> String) -> String {
    let ran: Vec<&CaseData> = cases.iter().filter(|c| c.summary.is_some()).collect();
    let window_ms = ran
        .first()
        .and_then(|c| c.summary.as_ref())
        .map_or(0.0, |s| s.peak_window_s * 1e3);
    let mode = ran
        .first()
        .and_then(|c| c.summary.as_ref())
        .map_or("", |s| s.effort_limit.as_str());
    let mut s = format!(
        "# {name}\n\nPeak torque N m (every step / over {window_ms:.0} ms) / peak speed rad/s / peak power W per joint; `*`: above the URDF effort limit (`sim.effort_limit = \"{mode}\"`: {}).\n\n| joint |",
        if mode == "report" {
            "the demanded torque is applied and shown"
        } else {
            "the torque is clipped at the limit, so a clipped joint shows the limit, not its demand"
        }
    );
    if cases.len() > PLOT_CASES {
        // One column per case is unreadable past a dozen: sizing.md has the per-joint maxima.
        s.truncate(s.rfind("\n\n| joint |").unwrap_or(s.len()));
        let _ = writeln!(
            s,
            "\n\n{} cases: the per-joint table is left out (more than {PLOT_CASES} cases); `sizing.md` gives each joint's largest demand and the case that sets it, `summary.csv` every figure.\n",
            cases.len()
        );
        return outcomes(s, cases, label);
    }
    for c in &ran {
        let _ = write!(s, " {} |", label(c));
    }
    s.push_str("\n|---|");
    for _ in &ran {
        s.push_str("---|");
    }
    s.push('\n');
    for n in JOINT_NAMES {
        let _ = write!(s, "| {n} |");
        for c in &ran {
            let j = c.summary.as_ref().map(|x| x.joints[n]).unwrap_or_default();
            let _ = write!(
                s,
                " {:.1}{} / {:.1} / {:.2} / {:.0} |",
                j.peak_torque_nm,
                if j.time_above_effort_s > 0.0 { "*" } else { "" },
                j.peak_torque_window_nm,
                j.peak_speed_rad_s,
                j.peak_power_w
            );
        }
        s.push('\n');
    }
    s.push('\n');
    outcomes(s, cases, label)
}

/// The case-by-case outcome lines of `summary.md`, after `s`.
fn outcomes(mut s: String, cases: &[CaseData], label: &dyn Fn(&CaseData) -> String) -> String {
    let ran: Vec<&CaseData> = cases.iter().filter(|c| c.summary.is_some()).collect();
    for c in &ran {
        if let Some(sm) = &c.summary {
            let _ = write!(
                s,
                "- {} ({}): {}, {}/{} steps, {:.3} m, ZMP rms error {}, margin min planned {:.4} m.",
                c.id,
                label(c),
                if sm.fell { "fell" } else { "walked" },
                sm.steps_completed,
                sm.steps_planned,
                sm.distance_m,
                sm.zmp_rms_error_m
                    .map_or_else(|| "n/a".to_string(), |v| format!("{v:.4} m")),
                sm.min_margin_planned_m
            );
            let above: Vec<String> = JOINT_NAMES
                .iter()
                .filter_map(|n| {
                    let j = &sm.joints[*n];
                    (j.time_above_effort_s > 0.0).then(|| {
                        format!(
                            "{n} {:.1} ms (worst +{:.1} N m)",
                            j.time_above_effort_s * 1e3,
                            j.worst_effort_excess_nm
                        )
                    })
                })
                .collect();
            if !above.is_empty() {
                let _ = write!(s, " Above the effort limit: {}.", above.join(", "));
            }
            s.push('\n');
        }
    }
    for c in cases.iter().filter(|c| c.summary.is_none()) {
        let _ = writeln!(
            s,
            "- {}: not simulated: {}",
            c.id,
            c.error.as_deref().unwrap_or("")
        );
    }
    s
}

/// One line of the sizing report: a figure, its largest value over the cases and the case.
struct Largest {
    value: f64,
    case: String,
}

/// `sizing.md` and `sizing.csv`: for every joint, the largest demand over all cases that ran
/// (raw and windowed peak torque, peak speed, RMS torque, peak power, torque at the peak
/// speed), which case sets it, and the URDF limits it is compared with.
fn sizing_report(
    name: &str,
    cases: &[&CaseData],
    label: &dyn Fn(&CaseData) -> String,
) -> (String, String) {
    type Pick = fn(&harness::JointSummary) -> f64;
    let figures: [(&str, &str, Pick); 7] = [
        ("peak_torque_nm", "peak torque N m", |j| j.peak_torque_nm),
        (
            "peak_torque_window_nm",
            "peak torque over the window N m",
            |j| j.peak_torque_window_nm,
        ),
        (
            "peak_torque_window_steady_nm",
            "the same in the steady steps N m",
            |j| j.peak_torque_window_steady_nm,
        ),
        ("peak_speed_rad_s", "peak speed rad/s", |j| {
            j.peak_speed_rad_s
        }),
        ("rms_torque_nm", "RMS torque N m", |j| j.rms_torque_nm),
        ("peak_power_w", "peak power W", |j| j.peak_power_w),
        ("torque_at_peak_speed_nm", "torque at peak speed N m", |j| {
            j.torque_at_peak_speed_nm
        }),
    ];
    let mut csv =
        String::from("joint,figure,value,case,case_label,urdf_effort_nm,urdf_velocity_rad_s\n");
    let mut md = format!(
        "# {name}: sizing\n\nFor each joint, the largest value of each figure over the {} simulated cases, and the case that sets it (in brackets); the torque at peak speed is that of the case with the largest peak speed. URDF limits for comparison; `*`: above the limit.\n\n| joint | URDF effort / velocity |",
        cases.len()
    );
    for (_, title, _) in &figures {
        let _ = write!(md, " {title} |");
    }
    md.push_str("\n|---|---|");
    for _ in &figures {
        md.push_str("---|");
    }
    md.push('\n');
    for n in JOINT_NAMES {
        // The limits of the robot the cases ran (the same URDF for every case of a study).
        let (effort, velocity) =
            cases
                .first()
                .and_then(|c| c.summary.as_ref())
                .map_or((0.0, 0.0), |s| {
                    (
                        s.joints[n].effort_limit_nm,
                        s.joints[n].velocity_limit_rad_s,
                    )
                });
        let _ = write!(md, "| {n} | {effort} / {velocity} |");
        for (key, _, pick) in &figures {
            // The torque at the peak speed belongs to the case with the largest peak speed.
            let rank: Pick = if *key == "torque_at_peak_speed_nm" {
                |j| j.peak_speed_rad_s
            } else {
                *pick
            };
            let best = cases
                .iter()
                .fold(None::<(f64, &CaseData)>, |acc, c| {
                    let v = c.summary.as_ref().map_or(0.0, |s| rank(&s.joints[n]));
                    match acc {
                        Some(a) if a.0 >= v => Some(a),
                        _ => Some((v, *c)),
                    }
                })
                .map(|(_, c)| Largest {
                    value: c.summary.as_ref().map_or(0.0, |s| pick(&s.joints[n])),
                    case: c.id.clone(),
                });
            let Some(best) = best else { continue };
            let case_label = cases
                .iter()
                .find(|c| c.id == best.case)
                .map(|c| label(c))
                .unwrap_or_default();
            let limit = match *key {
                "peak_torque_nm"
                | "peak_torque_window_nm"
                | "peak_torque_window_steady_nm"
                | "torque_at_peak_speed_nm" => Some(effort),
                "peak_speed_rad_s" => Some(velocity),
                _ => None,
            };
            let star = if limit.is_some_and(|l| best.value > l) {
                "*"
            } else {
                ""
            };
            let _ = write!(md, " {:.1}{star} ({}) |", best.value, case_label);
            let _ = writeln!(
                csv,
                "{n},{key},{},{},{},{},{}",
                best.value,
                best.case,
                csv_field(&case_label),
                effort,
                velocity
            );
        }
        md.push('\n');
    }
    md.push_str(&verdict_report(cases, label));
    (md, csv)
}

/// The actuators' verdicts over the cases (`[actuators]`, `docs/actuators.md`): per joint with
/// an actuator, how many cases it passes, and each limit's highest utilisation over the cases
/// with the case and the instant that set it. Empty without actuators.
fn verdict_report(cases: &[&CaseData], label: &dyn Fn(&CaseData) -> String) -> String {
    type Pick = fn(&actuator::Verdict) -> &actuator::figures::Utilisation;
    let limits: [(&str, Pick); 4] = [
        ("peak", |v| &v.peak),
        ("continuous", |v| &v.continuous),
        ("speed", |v| &v.speed),
        ("power", |v| &v.power),
    ];
    let verdict = |c: &CaseData, n: &str| {
        c.summary
            .as_ref()
            .and_then(|s| s.sizing.as_ref())
            .and_then(|z| z.joints.get(n))
            .and_then(|j| j.verdict.clone())
    };
    let mut rows = String::new();
    for n in JOINT_NAMES {
        let vs: Vec<(&CaseData, actuator::Verdict)> = cases
            .iter()
            .filter_map(|c| verdict(c, n).map(|v| (*c, v)))
            .collect();
        let Some((_, first)) = vs.first() else {
            continue;
        };
        let pass = vs.iter().filter(|(_, v)| v.pass).count();
        let _ = write!(
            rows,
            "| {n} | {} | {pass} of {} |",
            first.actuator,
            vs.len()
        );
        for (_, pick) in &limits {
            let (c, v) = vs
                .iter()
                .max_by(|a, b| pick(&a.1).ratio.total_cmp(&pick(&b.1).ratio))
                .expect("not empty");
            let u = pick(v);
            let at = u.t_s.map_or(String::new(), |t| format!(" at {t:.3} s"));
            let _ = write!(rows, " {:.2} ({}{at}) |", u.ratio, label(c));
        }
        rows.push('\n');
    }
    if rows.is_empty() {
        return String::new();
    }
    format!(
        "\n## Actuator verdicts\n\nPer joint with an actuator (`[actuators]`), the cases it passes and, for each limit, the highest utilisation (demand / limit, 1 = at the limit) over the cases, with the case and the instant that set it (`docs/actuators.md`).\n\n| joint | actuator | passes | peak | continuous | speed | power |\n|---|---|---|---|---|---|---|\n{rows}"
    )
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `summary.csv`: one row per case and joint; a case without a plan is one row with its
/// reason.
fn summary_csv(keys: &[String], cases: &[CaseData]) -> String {
    let mut csv = String::from("case");
    for k in keys {
        let _ = write!(csv, ",{k}");
    }
    csv.push_str(",joint,peak_torque_nm,peak_speed_rad_s,peak_power_w,rms_torque_nm,max_tracking_error_rad,saturations,peak_torque_window_nm,peak_speed_window_rad_s,p99_torque_nm,p99_speed_rad_s,time_above_effort_s,worst_effort_excess_nm,time_above_velocity_s,torque_at_peak_speed_nm,peak_torque_window_steady_nm,peak_speed_window_steady_rad_s,effort_limit,fell,reason\n");
    for c in cases {
        let prefix = std::iter::once(c.id.clone())
            .chain(c.values.iter().map(|v| csv_field(v)))
            .collect::<Vec<_>>()
            .join(",");
        match &c.summary {
            None => {
                let _ = writeln!(
                    csv,
                    "{prefix},,,,,,,,,,,,,,,,,,,,{}",
                    csv_field(c.error.as_deref().unwrap_or(""))
                );
            }
            Some(s) => {
                for n in JOINT_NAMES {
                    let j = &s.joints[n];
                    let _ = writeln!(
                        csv,
                        "{prefix},{n},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                        j.peak_torque_nm,
                        j.peak_speed_rad_s,
                        j.peak_power_w,
                        j.rms_torque_nm,
                        j.max_tracking_error_rad,
                        j.saturations,
                        j.peak_torque_window_nm,
                        j.peak_speed_window_rad_s,
                        j.p99_torque_nm,
                        j.p99_speed_rad_s,
                        j.time_above_effort_s,
                        j.worst_effort_excess_nm,
                        j.time_above_velocity_s,
                        j.torque_at_peak_speed_nm,
                        j.peak_torque_window_steady_nm,
                        j.peak_speed_window_steady_rad_s,
                        s.effort_limit,
                        s.fell,
                        csv_field(s.fall_reason.as_deref().unwrap_or(""))
                    );
                }
            }
        }
    }
    csv
}

/// A case's label in tables and plot legends: its grid values (`key=value`, last part of the
/// key), "(fell)" when it fell.
fn case_label(keys: &[String], c: &CaseData) -> String {
    let v = keys
        .iter()
        .zip(&c.values)
        .filter(|(_, v)| !v.is_empty())
        .map(|(k, v)| {
            format!(
                "{}={}",
                k.rsplit('.').next().unwrap_or(k),
                v.trim_matches('"')
            )
        })
        .collect::<Vec<_>>()
        .join(" ");
    if c.summary.as_ref().is_some_and(|s| s.fell) {
        format!("{v} (fell)")
    } else {
        v
    }
}

/// Writes `summary.csv` and the plots of every case under `out/cases`, in grid order; fails,
/// naming them, if a case of the manifest is missing or incomplete.
pub fn finalize(out: &Path) -> Result<String, HarnessError> {
    let m = read_manifest(out)?;
    let missing = missing_cases(out, &m);
    if !missing.is_empty() {
        return Err(HarnessError::input(format!(
            "{}: {} of {} cases are missing or incomplete ({}): run every shard, then merge their folders",
            out.display(),
            missing.len(),
            m.cases.len(),
            missing.join(", ")
        )));
    }
    let mut cases = Vec::new();
    for row in &m.cases {
        let id = row.get("id").cloned().unwrap_or_default();
        check_case(out, &m, &id)?;
        cases.push(read_case(
            out,
            &id,
            &m.keys,
            row,
            m.cases.len() <= PLOT_CASES,
        )?);
    }
    write_atomic(
        &out.join("summary.csv"),
        summary_csv(&m.keys, &cases).as_bytes(),
    )?;
    let label = |c: &CaseData| case_label(&m.keys, c);
    let ran: Vec<&CaseData> = cases.iter().filter(|c| c.summary.is_some()).collect();
    if m.cases.len() <= PLOT_CASES {
        per_case_plots(out, &m, &ran, &label)?;
    } else {
        envelope_plots(out, &m, &ran)?;
    }
    write_atomic(
        &out.join("summary.md"),
        markdown_table(&m.name, &cases, &label).as_bytes(),
    )?;
    let (sizing_md, sizing_csv) = sizing_report(&m.name, &ran, &label);
    write_atomic(&out.join("sizing.md"), sizing_md.as_bytes())?;
    write_atomic(&out.join("sizing.csv"), sizing_csv.as_bytes())?;
    let fell = ran
        .iter()
        .filter(|c| c.summary.as_ref().is_some_and(|s| s.fell))
        .count();
    Ok(format!(
        "{}: {} cases, {} simulated ({} fell), {} without a feasible plan. Wrote {}/summary.csv, sizing.md and plots.",
        m.name,
        cases.len(),
        ran.len(),
        fell,
        cases.len() - ran.len(),
        out.display()
    ))
}

/// The URDF effort and velocity limits of joint `jn`, from the first case that ran.
fn limits(ran: &[&CaseData], jn: &str) -> (f64, f64) {
    ran.first()
        .and_then(|c| c.summary.as_ref())
        .map_or((0.0, 0.0), |s| {
            let j = &s.joints[jn];
            (j.effort_limit_nm, j.velocity_limit_rad_s)
        })
}

/// The actuator's box of a torque–speed plot.
fn limit_box(e: f64, v: f64) -> Series {
    Series {
        label: format!("URDF limit {e} N m, {v} rad/s"),
        points: vec![(-v, -e), (v, -e), (v, e), (-v, e), (-v, -e)],
        dots: false,
        dashed: true,
    }
}

/// The assigned actuator's peak and continuous joint torque against speed, both directions,
/// as two closed curves (its verdict's `output_curve`, in the first case that has one; none
/// without an actuator).
fn actuator_curves(ran: &[&CaseData], jn: &str) -> Vec<Series> {
    let Some(v) = ran.iter().find_map(|c| {
        let j = c.summary.as_ref()?.sizing.as_ref()?.joints.get(jn)?;
        j.verdict.clone()
    }) else {
        return Vec::new();
    };
    let curve = |label: String, col: usize| {
        let pts: Vec<(f64, f64)> = v.output_curve.iter().map(|p| (p[0], p[col])).collect();
        // Around the four quadrants: +ω +τ, −ω +τ, −ω −τ, +ω −τ, closed at the top speed.
        let mut closed: Vec<(f64, f64)> = pts.iter().rev().copied().collect();
        closed.extend(pts.iter().map(|&(w, t)| (-w, t)));
        closed.extend(pts.iter().rev().map(|&(w, t)| (-w, -t)));
        closed.extend(pts.iter().map(|&(w, t)| (w, -t)));
        if let Some(&p) = closed.first() {
            closed.push(p);
        }
        Series {
            label,
            points: closed,
            dots: false,
            dashed: false,
        }
    };
    vec![
        curve(format!("{}: peak", v.actuator), 1),
        curve(format!("{}: continuous", v.actuator), 2),
    ]
}

/// A large study's torque–speed plot per plotted joint: over all cases, the largest and the
/// smallest torque at each speed (binned), against the URDF limits.
fn envelope_plots(out: &Path, m: &ManifestIn, ran: &[&CaseData]) -> Result<(), HarnessError> {
    for jn in &m.plot_joints {
        let Some(ji) = JOINT_NAMES.iter().position(|n| n == jn) else {
            continue;
        };
        let vmax = ran
            .iter()
            .filter_map(|c| c.summary.as_ref())
            .map(|s| s.joints[jn.as_str()].peak_speed_rad_s)
            .fold(0.0f64, f64::max)
            .max(1e-9);
        let mut hi = [f64::NEG_INFINITY; ENVELOPE_BINS];
        let mut lo = [f64::INFINITY; ENVELOPE_BINS];
        for c in ran {
            for r in read_series(&out.join("cases").join(&c.id)) {
                let (Some(&tau), Some(&qd)) = (r.get(1 + ji), r.get(1 + NUM_JOINTS + ji)) else {
                    continue;
                };
                let f = ((qd + vmax) / (2.0 * vmax) * ENVELOPE_BINS as f64).floor();
                let b = (f.max(0.0) as usize).min(ENVELOPE_BINS - 1);
                hi[b] = hi[b].max(tau);
                lo[b] = lo[b].min(tau);
            }
        }
        let centre = |b: usize| -vmax + (b as f64 + 0.5) * 2.0 * vmax / ENVELOPE_BINS as f64;
        let line = |v: &[f64; ENVELOPE_BINS]| -> Vec<(f64, f64)> {
            (0..ENVELOPE_BINS)
                .filter(|&b| v[b].is_finite())
                .map(|b| (centre(b), v[b]))
                .collect()
        };
        let (e, v) = limits(ran, jn);
        torque_speed_chart(
            out,
            format!(
                "{}: {jn} torque vs speed, envelope of {} cases (100 Hz samples)",
                m.name,
                ran.len()
            ),
            jn,
            vec![
                Series::line("largest torque at this speed", line(&hi)),
                Series::line("smallest torque at this speed", line(&lo)),
                limit_box(e, v),
            ]
            .into_iter()
            .chain(actuator_curves(ran, jn))
            .collect(),
        )?;
    }
    Ok(())
}

/// Writes `torque_speed_<jn>.svg`.
fn torque_speed_chart(
    out: &Path,
    title: String,
    jn: &str,
    series: Vec<Series>,
) -> Result<(), HarnessError> {
    let chart = Chart {
        title,
        x_label: "speed (rad/s)".into(),
        y_label: "torque (N m)".into(),
        series,
        equal_axes: false,
    };
    write_atomic(
        &out.join(format!("torque_speed_{jn}.svg")),
        chart.to_svg().as_bytes(),
    )
}

/// A small study's plots: bars per joint and case, the plotted joints' time series and
/// torque–speed operating points, case by case.
fn per_case_plots(
    out: &Path,
    m: &ManifestIn,
    ran: &[&CaseData],
    label: &dyn Fn(&CaseData) -> String,
) -> Result<(), HarnessError> {
    let categories: Vec<String> = JOINT_NAMES.iter().map(|s| s.to_string()).collect();
    for (file, title, unit, pick) in [
        (
            "peak_torque.svg",
            "Peak joint torque, every simulator step",
            "N m",
            (|j: &harness::JointSummary| j.peak_torque_nm) as fn(&harness::JointSummary) -> f64,
        ),
        (
            "peak_torque_window.svg",
            "Peak joint torque over the moving window, every simulator step (the sizing figure)",
            "N m",
            |j| j.peak_torque_window_nm,
        ),
        ("peak_speed.svg", "Peak joint speed", "rad/s", |j| {
            j.peak_speed_rad_s
        }),
        (
            "peak_speed_window.svg",
            "Peak joint speed over the moving window",
            "rad/s",
            |j| j.peak_speed_window_rad_s,
        ),
        ("peak_power.svg", "Peak joint power", "W", |j| {
            j.peak_power_w
        }),
    ] {
        let chart = BarChart {
            title: format!("{}: {title}", m.name),
            y_label: unit.into(),
            categories: categories.clone(),
            cases: ran
                .iter()
                .map(|c| {
                    (
                        label(c),
                        JOINT_NAMES
                            .iter()
                            .map(|n| {
                                pick(&c.summary.as_ref().map(|s| s.joints[*n]).unwrap_or_default())
                            })
                            .collect(),
                    )
                })
                .collect(),
        };
        write_atomic(&out.join(file), chart.to_svg().as_bytes())?;
    }
    for jn in &m.plot_joints {
        let Some(ji) = JOINT_NAMES.iter().position(|n| n == jn) else {
            continue;
        };
        for (what, col, unit) in [
            ("torque", 1 + ji, "N m"),
            ("speed", 1 + NUM_JOINTS + ji, "rad/s"),
        ] {
            let chart = Chart {
                // The series are point samples: a peak between two of them is in the bar
                // charts (every simulator step), not here.
                title: format!(
                    "{}: {jn} {what} (100 Hz point samples; peaks over every step: the bar charts)",
                    m.name
                ),
                x_label: "t (s)".into(),
                y_label: format!("{what} ({unit})"),
                series: ran
                    .iter()
                    .map(|c| {
                        Series::line(
                            label(c),
                            c.series
                                .iter()
                                .filter(|r| r.len() > col)
                                .map(|r| (r[0], r[col]))
                                .collect(),
                        )
                    })
                    .collect(),
                equal_axes: false,
            };
            write_atomic(
                &out.join(format!("timeseries_{jn}_{what}.svg")),
                chart.to_svg().as_bytes(),
            )?;
        }
        // Torque–speed operating points against the URDF limits (the actuator's box) of the
        // robot the cases ran.
        let (e, v) = limits(ran, jn);
        let mut series: Vec<Series> = ran
            .iter()
            .map(|c| Series {
                label: label(c),
                points: c
                    .series
                    .iter()
                    .filter(|r| r.len() > 1 + NUM_JOINTS + ji)
                    .map(|r| (r[1 + NUM_JOINTS + ji], r[1 + ji]))
                    .collect(),
                dots: true,
                dashed: false,
            })
            .collect();
        series.push(limit_box(e, v));
        series.extend(actuator_curves(ran, jn));
        torque_speed_chart(
            out,
            format!("{}: {jn} torque vs speed (100 Hz samples)", m.name),
            jn,
            series,
        )?;
    }
    Ok(())
}
