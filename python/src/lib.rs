//! `gaitlab._gaitlab`: the Rust side of gaitlab's Python package. Each function takes a
//! scenario (the built-in default, a file, TOML text or a dict as JSON) with `KEY=VALUE`
//! overrides, does the work with the GIL released, and returns the column names, the data as
//! little-endian f64 bytes (row-major) and the summary as JSON; `pysrc/gaitlab/__init__.py`
//! turns them into numpy arrays and dicts. Errors are `gaitlab.GaitlabError` with the CLI's
//! message.

use std::path::Path;

use harness::{HarnessError, LoadedScenario, RunOptions};
use model::JOINT_NAMES;
use planner::Support;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

pyo3::create_exception!(
    _gaitlab,
    GaitlabError,
    pyo3::exceptions::PyException,
    "A gaitlab error: bad input (the message names the file, the key and the allowed range), a plan that cannot be walked, or an output that cannot be written."
);

fn err(e: HarnessError) -> PyErr {
    GaitlabError::new_err(e.to_string())
}

/// The scenario `kind` names: `"default"`, `"path"` (value: a file), `"text"` (value: TOML)
/// or `"json"` (value: a JSON object, a scenario as a dict), with the overrides applied.
fn scenario(kind: &str, value: &str, sets: &[String]) -> Result<LoadedScenario, HarnessError> {
    let sc = match kind {
        "default" => LoadedScenario::builtin_default(),
        "path" => LoadedScenario::from_file(Path::new(value))?,
        "text" => LoadedScenario::from_str(value, "<TOML text from Python>")?,
        "json" => {
            let v: serde_json::Value = serde_json::from_str(value)
                .map_err(|e| HarnessError::input(format!("<dict from Python>: {e}")))?;
            let t = toml::Value::try_from(v).map_err(|e| {
                HarnessError::input(format!(
                    "<dict from Python>: not a scenario table ({e}; None has no TOML value)"
                ))
            })?;
            let text = toml::to_string(&t)
                .map_err(|e| HarnessError::input(format!("<dict from Python>: {e}")))?;
            LoadedScenario::from_str(&text, "<dict from Python>")?
        }
        other => {
            return Err(HarnessError::input(format!(
                "scenario kind {other:?}: one of default, path, text, json"
            )));
        }
    };
    Ok(sc.with_overrides(sets)?)
}

fn to_bytes(rows: &[Vec<f64>]) -> Vec<u8> {
    rows.iter()
        .flat_map(|r| r.iter().flat_map(|v| v.to_le_bytes()))
        .collect()
}

fn joint_columns(prefix: &str) -> impl Iterator<Item = String> + '_ {
    JOINT_NAMES.iter().map(move |j| format!("{prefix}{j}"))
}

type Table = (Vec<String>, Vec<Vec<f64>>, String);

fn plan_table(kind: &str, value: &str, sets: &[String], rate: f64) -> Result<Table, HarnessError> {
    if !(rate.is_finite() && (1.0..=100_000.0).contains(&rate)) {
        return Err(HarnessError::input(format!(
            "rate = {rate}: allowed 1 to 100000 Hz"
        )));
    }
    let sc = scenario(kind, value, sets)?;
    let r = harness::resolve(&sc)?;
    let p = harness::plan(&sc, &r)?;
    let mut cols: Vec<String> = ["t", "hip_x", "hip_y", "hip_z"].map(String::from).to_vec();
    for s in ["l", "r"] {
        for c in ["x", "y", "z", "theta_a"] {
            cols.push(format!("{s}_ankle_{c}"));
        }
    }
    cols.extend(joint_columns("q_"));
    cols.extend(joint_columns("qd_"));
    cols.extend(["zmp_x", "zmp_y", "margin", "support", "step"].map(String::from));
    let rows: Vec<Vec<f64>> = p
        .iter(rate)
        .map(|s| {
            let mut row = vec![s.t, s.hip.x, s.hip.y, s.hip.z];
            for f in &s.feet {
                row.extend([f.ankle.x, f.ankle.y, f.ankle.z, f.theta_a]);
            }
            row.extend(s.q);
            row.extend(s.qd);
            let support = match s.support {
                Support::Double => 0.0,
                Support::Left => 1.0,
                Support::Right => 2.0,
                Support::Flight => 3.0,
            };
            row.extend([s.zmp.x, s.zmp.y, s.margin, support, s.step as f64]);
            row
        })
        .collect();
    let (h_hmax, h_hmin) = p.hip_heights();
    let hip = p.optimum();
    let summary = serde_json::json!({
        "scenario": sc.name(),
        "duration_s": p.duration(),
        "steps": p.steps(),
        "min_margin_m": p.min_margin(),
        "min_margin_t_s": p.min_margin_time(),
        "steady_margin_m": p.steady_margin(),
        "h_hmax_m": h_hmax,
        "h_hmin_m": h_hmin,
        "x_sd_m": hip.x_sd,
        "x_ed_m": hip.x_ed,
        "y_sd_m": hip.y_sd,
        "y_ed_m": hip.y_ed,
        "rate_hz": rate,
    });
    Ok((cols, rows, summary.to_string()))
}

fn run_table(
    kind: &str,
    value: &str,
    sets: &[String],
    duration: Option<f64>,
    log: Option<&str>,
) -> Result<Table, HarnessError> {
    let sc = scenario(kind, value, sets)?;
    let r = harness::resolve(&sc)?;
    let opts = RunOptions {
        mcap: log.map(Into::into),
        duration,
        // Every simulator step: the rate the summary's figures are computed at.
        series_hz: Some(1.0 / r.sim.dt),
        ..RunOptions::default()
    };
    let o = harness::run(&sc, &opts)?;
    let mut cols: Vec<String> = vec!["t".into()];
    cols.extend(joint_columns("q_"));
    cols.extend(joint_columns("q_planned_"));
    cols.extend(joint_columns("qd_"));
    cols.extend(joint_columns("tau_"));
    cols.extend(
        [
            "zmp_x",
            "zmp_y",
            "zmp_planned_x",
            "zmp_planned_y",
            "margin",
            "margin_planned",
        ]
        .map(String::from),
    );
    for s in ["l", "r"] {
        for c in ["fx", "fy", "fz", "mx", "my", "mz"] {
            cols.push(format!("{s}_foot_{c}"));
        }
    }
    let rows: Vec<Vec<f64>> = o
        .series
        .iter()
        .map(|s| {
            let mut row = vec![s.t];
            row.extend(s.q);
            row.extend(s.q_planned);
            row.extend(s.qd);
            row.extend(s.tau);
            row.extend(s.zmp);
            row.extend(s.zmp_planned);
            row.extend([s.margin, s.margin_planned]);
            row.extend(s.foot_wrench[0]);
            row.extend(s.foot_wrench[1]);
            row
        })
        .collect();
    let summary = serde_json::to_string(&o.summary)
        .map_err(|e| HarnessError::input(format!("summary: {e}")))?;
    Ok((cols, rows, summary))
}

/// The walking pattern at `rate` Hz: (columns, f64 bytes, plan summary as JSON).
#[pyfunction]
#[pyo3(signature = (kind, value, sets, rate))]
fn plan<'py>(
    py: Python<'py>,
    kind: &str,
    value: &str,
    sets: Vec<String>,
    rate: f64,
) -> PyResult<(Vec<String>, Bound<'py, PyBytes>, String)> {
    let (cols, rows, summary) = py
        .allow_threads(|| plan_table(kind, value, &sets, rate))
        .map_err(err)?;
    Ok((cols, PyBytes::new(py, &to_bytes(&rows)), summary))
}

/// A simulated run, every simulator step: (columns, f64 bytes, `summary.json` as JSON).
#[pyfunction]
#[pyo3(signature = (kind, value, sets, duration=None, log=None))]
fn run<'py>(
    py: Python<'py>,
    kind: &str,
    value: &str,
    sets: Vec<String>,
    duration: Option<f64>,
    log: Option<String>,
) -> PyResult<(Vec<String>, Bound<'py, PyBytes>, String)> {
    let (cols, rows, summary) = py
        .allow_threads(|| run_table(kind, value, &sets, duration, log.as_deref()))
        .map_err(err)?;
    Ok((cols, PyBytes::new(py, &to_bytes(&rows)), summary))
}

/// A sweep file run into `out` (resumable, as `gaitlab sweep`): the report line.
#[pyfunction]
#[pyo3(signature = (file, out, jobs))]
fn sweep(py: Python<'_>, file: &str, out: &str, jobs: usize) -> PyResult<String> {
    py.allow_threads(|| {
        let s = study::Sweep::from_file(Path::new(file))?;
        harness::check_folder(Path::new(out))?;
        study::run_sweep(
            &s,
            Path::new(out),
            &study::SweepOptions {
                jobs: jobs.max(1),
                shard: None,
                progress: None,
                stop: None,
            },
        )
    })
    .map_err(err)
}

/// The 12 joints, in the order of every array's columns.
#[pyfunction]
fn joint_names() -> Vec<&'static str> {
    JOINT_NAMES.to_vec()
}

/// The built-in default scenario (the paper's Fig. 5) as commented TOML.
#[pyfunction]
fn default_scenario() -> &'static str {
    harness::DEFAULT_SCENARIO_TOML
}

#[pymodule]
fn _gaitlab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("GaitlabError", m.py().get_type::<GaitlabError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(joint_names, m)?)?;
    m.add_function(wrap_pyfunction!(default_scenario, m)?)?;
    Ok(())
}
