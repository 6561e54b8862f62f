//! The study file and its grid: a base scenario, the axes over its keys, every case's
//! scenario, the study's identity.

use super::*;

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

pub(super) fn set_dotted(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
) -> Result<(), String> {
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
pub(super) fn merge_table(base: &mut toml::Table, over: &toml::Table) {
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
pub(super) type BaseLoader<'a> = dyn Fn(&Path) -> Result<(String, PathBuf), String> + 'a;

/// The paper's three actuator studies (Figs. 7–9), embedded at build time.
pub const BUILTIN_STUDIES: [(&str, &str); 3] = [
    (
        "fig7_foot_clearance",
        include_str!("../../../../scenarios/sweeps/fig7_foot_clearance.toml"),
    ),
    (
        "fig8_hip_height",
        include_str!("../../../../scenarios/sweeps/fig8_hip_height.toml"),
    ),
    (
        "fig9_foot_angle",
        include_str!("../../../../scenarios/sweeps/fig9_foot_angle.toml"),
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
pub(super) fn axis_values(src: &str, i: usize, a: &Axis) -> Result<Vec<toml::Value>, HarnessError> {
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
pub(super) fn round_12(v: f64, start: f64, stop: f64) -> f64 {
    let mag = start.abs().max(stop.abs());
    if mag == 0.0 || !v.is_finite() {
        return v;
    }
    let scale = 10f64.powi(11 - mag.log10().floor() as i32);
    (v * scale).round() / scale
}

/// Case `index` of the grid (the last axis varies fastest): the base scenario with the
/// case's axis values set, checked like a scenario file.
pub(super) fn grid_case(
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
pub(super) fn study_id(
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
pub(super) fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The swept keys as table columns, in order of first appearance.
pub(super) fn column_keys(cases: &[Case]) -> Vec<String> {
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
