//! The study's plots: peaks, envelopes of large studies, torque–speed charts with the
//! actuators' limits.

use super::*;

/// The URDF effort and velocity limits of joint `jn`, from the first case that ran.
pub(super) fn limits(ran: &[&CaseData], jn: &str) -> (f64, f64) {
    ran.first()
        .and_then(|c| c.summary.as_ref())
        .map_or((0.0, 0.0), |s| {
            let j = &s.joints[jn];
            (j.effort_limit_nm, j.velocity_limit_rad_s)
        })
}

/// The actuator's box of a torque–speed plot.
pub(super) fn limit_box(e: f64, v: f64) -> Series {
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
pub(super) fn actuator_curves(ran: &[&CaseData], jn: &str) -> Vec<Series> {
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
pub(super) fn envelope_plots(
    out: &Path,
    m: &ManifestIn,
    ran: &[&CaseData],
) -> Result<(), HarnessError> {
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
pub(super) fn torque_speed_chart(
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
pub(super) fn per_case_plots(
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
