//! Running a study's cases: shards, threads, the case folders and their records, the
//! manifest, resuming.

use super::*;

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
pub(super) const CASE_JSON: &str = "case.json";

/// What [`CASE_JSON`] holds.
#[derive(Debug, serde::Serialize, Deserialize)]
pub(super) struct CaseRecord {
    /// [`Sweep::id`].
    pub(crate) study_sha256: String,
    /// `c0000`, …
    pub(crate) id: String,
    /// Index in the full grid.
    pub(crate) index: usize,
    /// The grid point: (column, value as text) per swept key.
    pub(crate) values: Vec<(String, String)>,
    /// SHA-256 of `case.toml`.
    pub(crate) scenario_sha256: String,
}

/// The text of a case's [`CASE_JSON`].
pub(super) fn case_record(sweep: &Sweep, case: &Case) -> String {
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
pub(super) fn check_study_folder(sweep: &Sweep, out: &Path) -> Result<(), HarnessError> {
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
pub(super) fn short(h: &str) -> &str {
    &h[..h.len().min(12)]
}

pub(super) fn read_case_record(dir: &Path) -> Result<CaseRecord, HarnessError> {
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
pub(super) fn check_case(out: &Path, m: &ManifestIn, id: &str) -> Result<(), HarnessError> {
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
        .map_err(|e| {
            bad(format!(
                "summary.json is not a run summary of this build ({e}): it was written by another gaitlab version or edited; remove the case folder to run the case again"
            ))
        })?;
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
pub(super) fn case_complete(dir: &Path) -> bool {
    dir.join("series.csv").is_file() || dir.join("error.txt").is_file()
}

/// The ids of the manifest `m`'s cases whose folder in `out` is not complete.
pub(super) fn missing_cases(out: &Path, m: &ManifestIn) -> Vec<String> {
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

pub(super) fn run_case(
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
pub(super) fn write_manifest(sweep: &Sweep, out: &Path) -> Result<(), HarnessError> {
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
pub(super) struct ManifestIn {
    pub(crate) name: String,
    /// [`Sweep::id`] (empty in a folder written before studies recorded it).
    #[serde(default)]
    pub(crate) study_sha256: String,
    pub(crate) keys: Vec<String>,
    pub(crate) plot_joints: Vec<String>,
    pub(crate) cases: Vec<BTreeMap<String, String>>,
}

pub(super) fn read_manifest(dir: &Path) -> Result<ManifestIn, HarnessError> {
    let p = dir.join("sweep.json");
    let text = std::fs::read_to_string(&p)
        .map_err(|e| HarnessError::input(format!("{}: {e}", p.display())))?;
    serde_json::from_str(&text).map_err(|e| HarnessError::input(format!("{}: {e}", p.display())))
}
