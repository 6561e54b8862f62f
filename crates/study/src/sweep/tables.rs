//! The study's tables from its case folders alone: `summary.csv`, the Markdown tables,
//! the sizing and verdict reports ([`finalize`]).

use super::*;

pub(super) struct CaseData {
    pub(crate) id: String,
    pub(crate) values: Vec<String>,
    pub(crate) summary: Option<Summary>,
    pub(crate) error: Option<String>,
    pub(crate) series: Vec<Vec<f64>>,
}

/// Reads a case's outcome; its 100 Hz series only when `with_series` (they are what costs
/// memory in a large study).
pub(super) fn read_case(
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
pub(super) fn read_series(case_dir: &Path) -> Vec<Vec<f64>> {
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
pub(super) const ENVELOPE_BINS: usize = 80;

/// `summary.md`: per joint and case, the peak torque (every step and over the moving window),
/// peak speed and peak power, a `*` where the torque went above the URDF effort limit; then
/// the cases with their outcome and time above the limits, and the cases that did not run.
pub(super) fn markdown_table(
    name: &str,
    cases: &[CaseData],
    label: &dyn Fn(&CaseData) -> String,
) -> String {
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
pub(super) fn outcomes(
    mut s: String,
    cases: &[CaseData],
    label: &dyn Fn(&CaseData) -> String,
) -> String {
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
pub(super) struct Largest {
    pub(crate) value: f64,
    pub(crate) case: String,
}

/// `sizing.md` and `sizing.csv`: for every joint, the largest demand over all cases that ran
/// (raw and windowed peak torque, peak speed, RMS torque, peak power, torque at the peak
/// speed), which case sets it, and the URDF limits it is compared with.
pub(super) fn sizing_report(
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
pub(super) fn verdict_report(cases: &[&CaseData], label: &dyn Fn(&CaseData) -> String) -> String {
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

pub(super) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `summary.csv`: one row per case and joint; a case without a plan is one row with its
/// reason.
pub(super) fn summary_csv(keys: &[String], cases: &[CaseData]) -> String {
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
pub(super) fn case_label(keys: &[String], c: &CaseData) -> String {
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
