//! `gaitlab plan`: the walking pattern as CSV and as SVG plots in the manner of the paper's
//! Fig. 5(b)–(e).

use std::fmt::Write as _;
use std::path::Path;

use model::{JOINT_NAMES, Side};
use nalgebra::Point3;
use planner::{Contact, PatternSample, WalkingPattern};

use crate::error::HarnessError;
use crate::output::write_atomic;
use crate::plot::{Chart, Series};
use crate::run::plan;
use scenario::LoadedScenario;
use scenario::resolve;

/// The CSV header: `t, phase, hip_{x,y,z}, {l,r}_ankle_{x,y,z,theta_a}`, the 12 joint names,
/// `zmp_x, zmp_y, margin`. Hip = the trunk's mass centre; θ_a in the paper's sign.
pub fn csv_header() -> String {
    let mut h = String::from("t,phase,hip_x,hip_y,hip_z");
    // The foot angle θ_a (paper sign, positive toe up) is `<side>_ankle_theta_a`, not
    // `<side>_ankle_pitch`, which is the name of a joint column too.
    for s in ["l", "r"] {
        for c in ["x", "y", "z", "theta_a"] {
            let _ = write!(h, ",{s}_ankle_{c}");
        }
    }
    for n in JOINT_NAMES {
        let _ = write!(h, ",{n}");
    }
    h.push_str(",zmp_x,zmp_y,margin");
    h
}

fn csv_row(out: &mut String, s: &PatternSample) {
    let _ = write!(
        out,
        "{:.6},{},{:.9},{:.9},{:.9}",
        s.t,
        format!("{:?}", s.phase).to_lowercase(),
        s.hip.x,
        s.hip.y,
        s.hip.z
    );
    for side in Side::BOTH {
        let f = &s.feet[side.index()];
        let _ = write!(
            out,
            ",{:.9},{:.9},{:.9},{:.9}",
            f.ankle.x, f.ankle.y, f.ankle.z, f.theta_a
        );
    }
    for q in &s.q {
        let _ = write!(out, ",{q:.9}");
    }
    let _ = writeln!(out, ",{:.9},{:.9},{:.9}", s.zmp.x, s.zmp.y, s.margin);
}

/// The whole pattern as CSV text at `rate_hz`.
pub fn pattern_csv(pattern: &WalkingPattern, rate_hz: f64) -> String {
    let mut out = csv_header();
    out.push('\n');
    for s in pattern.iter(rate_hz) {
        csv_row(&mut out, &s);
    }
    out
}

/// Fig. 5(b)–(e) style plots of a pattern: (file name, SVG).
pub fn pattern_plots(pattern: &WalkingPattern) -> Vec<(&'static str, String)> {
    let samples: Vec<PatternSample> = pattern.iter(100.0).collect();
    let series = |label: &str, f: &dyn Fn(&PatternSample) -> f64| {
        Series::line(label, samples.iter().map(|s| (s.t, f(s))).collect())
    };
    let foot_angle = Chart {
        title: "Foot angle (Fig. 5b)".into(),
        x_label: "t (s)".into(),
        y_label: "theta_a (rad, positive toe up)".into(),
        series: vec![
            series("left", &|s| s.feet[0].theta_a),
            series("right", &|s| s.feet[1].theta_a),
        ],
        equal_axes: false,
    };
    let foot_x = Chart {
        title: "Ankle x (Fig. 5c)".into(),
        x_label: "t (s)".into(),
        y_label: "x_a (m)".into(),
        series: vec![
            series("left", &|s| s.feet[0].ankle.x),
            series("right", &|s| s.feet[1].ankle.x),
            series("hip x_h", &|s| s.hip.x),
        ],
        equal_axes: false,
    };
    let foot_z = Chart {
        title: "Ankle and hip height (Fig. 5d)".into(),
        x_label: "t (s)".into(),
        y_label: "z (m)".into(),
        series: vec![
            series("left ankle", &|s| s.feet[0].ankle.z),
            series("right ankle", &|s| s.feet[1].ankle.z),
            series("hip z_h", &|s| s.hip.z),
        ],
        equal_axes: false,
    };
    let zmp = Chart {
        title: "ZMP and hip, forward (Fig. 5e)".into(),
        x_label: "t (s)".into(),
        y_label: "x (m)".into(),
        series: vec![series("zmp x", &|s| s.zmp.x), series("hip x", &|s| s.hip.x)],
        equal_axes: false,
    };
    let margin = Chart {
        title: "Stability margin d_zmp (Fig. 5e)".into(),
        x_label: "t (s)".into(),
        y_label: "d_zmp (mm)".into(),
        series: vec![series("planned margin", &|s| s.margin * 1e3)],
        equal_axes: false,
    };
    // The quasi-static split (docs/planner.md, *Unloading at lift-off*) and, at each planned
    // lift-off, the share the leaving spheres carry just before.
    let shares: Vec<(f64, [f64; 2])> = samples
        .iter()
        .filter_map(|s| pattern.quasi_static_shares(s).map(|w| (s.t, w)))
        .collect();
    let share_of = |k: usize| shares.iter().map(|(t, w)| (*t, 100.0 * w[k])).collect();
    let lifts: Vec<(f64, f64)> = pattern
        .liftoff_loads()
        .iter()
        .filter_map(|l| l.share.map(|s| (l.t, 100.0 * s)))
        .collect();
    let load = Chart {
        title: "Planned load on each foot, quasi-static (rigid robot on its sole points)".into(),
        x_label: "t (s)".into(),
        y_label: "share of the weight (%)".into(),
        series: vec![
            Series::line("left foot", share_of(0)),
            Series::line("right foot", share_of(1)),
            Series {
                label: "lifted off at once".into(),
                points: lifts,
                dots: true,
                dashed: false,
            },
        ],
        equal_axes: false,
    };
    let ground = Chart {
        title: format!("Footprints and ZMP, top view, first {TOP_VIEW_STEPS} steps (Fig. 5e)"),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        series: top_view(pattern, &samples, TOP_VIEW_STEPS),
        equal_axes: true,
    };
    vec![
        ("foot_angle.svg", foot_angle.to_svg()),
        ("foot_x.svg", foot_x.to_svg()),
        ("foot_hip_z.svg", foot_z.to_svg()),
        ("zmp_x.svg", zmp.to_svg()),
        ("zmp_margin.svg", margin.to_svg()),
        ("zmp_top_view.svg", ground.to_svg()),
        ("load_split.svg", load.to_svg()),
    ]
}

/// Steps drawn in the top view: enough to see the start and the steady gait, few enough that a
/// foot is a readable outline (about 90 px for a 0.23 m sole).
const TOP_VIEW_STEPS: usize = 4;

/// The top view's series: every footprint (the sole outline each time a foot is flat on the
/// ground, from the model's sole geometry) and the planned ZMP, up to the end of step `steps`.
fn top_view(pattern: &WalkingPattern, samples: &[PatternSample], steps: usize) -> Vec<Series> {
    let model = pattern.model();
    // The rear heel lifts while the front foot still rolls onto its sole, so the foot of step
    // k is flat just after the heel-off of step k + 1: the view of steps 0..steps ends at the
    // heel-off of step `steps + 1`.
    let t_end = if steps + 1 < pattern.steps() {
        pattern.step_time(steps + 1)
    } else {
        pattern.duration()
    };
    let shown = || samples.iter().take_while(|s| s.t <= t_end);
    let mut outlines = Vec::new();
    for side in [Side::Left, Side::Right] {
        let sole = &model.soles[side.index()];
        let mut was_flat = false;
        for s in shown() {
            let foot = &s.feet[side.index()];
            let flat = foot.contact == Contact::Flat;
            if flat && !was_flat {
                let (x0, x1) = (-sole.l_ab, sole.l_af);
                let (y0, y1) = (
                    sole.y_center - sole.half_width,
                    sole.y_center + sole.half_width,
                );
                for (x, y) in [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)] {
                    let p = foot.world_from_foot * Point3::new(x, y, -sole.l_an);
                    outlines.push((p.x, p.y));
                }
                outlines.push((f64::NAN, f64::NAN));
            }
            was_flat = flat;
        }
    }
    vec![
        Series {
            label: "footprints (sole outlines)".into(),
            points: outlines,
            dots: false,
            dashed: false,
        },
        Series::line("planned ZMP", shown().map(|s| (s.zmp.x, s.zmp.y)).collect()),
    ]
}

/// `gaitlab plan`: plans, writes the CSV (and plots), returns a report for stdout.
pub fn plan_to_files(
    sc: &LoadedScenario,
    csv: &Path,
    plot_dir: Option<&Path>,
    rate_hz: f64,
) -> Result<String, HarnessError> {
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 100_000.0) {
        return Err(HarnessError::input(format!(
            "--rate {rate_hz}: allowed (0, 100000] Hz"
        )));
    }
    crate::output::check_target(csv)?;
    if let Some(dir) = plot_dir {
        crate::output::check_folder(dir)?;
    }
    let r = resolve(sc)?;
    let pattern = plan(sc, &r)?;
    let rows = (pattern.duration() * rate_hz).floor() + 1.0;
    if rows > r.limits.max_steps {
        return Err(HarnessError::input(format!(
            "{}: --rate {rate_hz} Hz over the plan's {:.2} s is {rows:.3e} CSV rows, beyond limits.max_steps = {:e}: lower --rate or raise limits.max_steps in the scenario's [limits] table",
            sc.source_name,
            pattern.duration(),
            r.limits.max_steps
        )));
    }
    write_atomic(csv, pattern_csv(&pattern, rate_hz).as_bytes())?;
    if let Some(dir) = plot_dir {
        for (name, svg) in pattern_plots(&pattern) {
            write_atomic(&dir.join(name), svg.as_bytes())?;
        }
    }
    let h = pattern.optimum();
    Ok(format!(
        "{}: {} steps, {:.2} s; hip parameters x_sd {:.4} m, x_ed {:.4} m, y_sd {:.4} m, y_ed {:.4} m{}; minimum stability margin {:.4} m; peak swing height {:.4} m{}{}. Wrote {}{}.",
        r.name,
        pattern.steps(),
        pattern.duration(),
        h.x_sd,
        h.x_ed,
        h.y_sd,
        h.y_ed,
        h.y_ms
            .map(|y| format!(", y_ms {y:.4} m"))
            .unwrap_or_default(),
        pattern.min_margin(),
        pattern.peak_swing_height(),
        largest_liftoff(&pattern),
        deepest_pivot_dig(&pattern),
        csv.display(),
        plot_dir
            .map(|d| format!(" and plots in {}", d.display()))
            .unwrap_or_default()
    ))
}

/// "; largest load lifted at once …" for the plan line: the planned lift-off whose leaving
/// spheres carry the largest share of the weight (`docs/planner.md`, *Unloading at lift-off*).
fn largest_liftoff(pattern: &WalkingPattern) -> String {
    pattern
        .liftoff_loads()
        .iter()
        .filter_map(|l| l.share.map(|s| (s, l)))
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(s, l)| {
            let p = crate::PlannedLiftoff::from(l);
            format!(
                "; largest load lifted off at once {:.1} % of the weight ({} {} at {:.3} s)",
                100.0 * s,
                p.foot,
                p.kind,
                p.t_s
            )
        })
        .unwrap_or_default()
}

/// "; pivoting edge planned … into the ground …" for the plan line, when the plan presses a
/// pivoting toe or heel into its foothold by more than 0.05 mm (`docs/planner.md`, *Pivot
/// dig*).
fn deepest_pivot_dig(pattern: &WalkingPattern) -> String {
    match pattern.pivot_dig().map(crate::PlannedPivotDig::from) {
        Some(d) if d.depth_m > 5e-5 => format!(
            "; pivoting edge planned {:.2} mm into the ground ({} {} at {:.3} s)",
            d.depth_m * 1e3,
            d.foot,
            d.edge,
            d.t_s
        ),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_top_view_draws_each_footprint_once_and_the_margin_in_mm() {
        let sc = LoadedScenario::builtin_default();
        let pattern = plan(&sc, &resolve(&sc).unwrap()).unwrap();
        let samples: Vec<PatternSample> = pattern.iter(100.0).collect();
        let series = top_view(&pattern, &samples, TOP_VIEW_STEPS);
        let outlines = &series[0].points;
        // Both feet at rest, then one new footprint per step: 2 + 4 outlines of 5 points each,
        // every one closed by a pen-up.
        assert_eq!(
            outlines.iter().filter(|p| p.0.is_nan()).count(),
            2 + TOP_VIEW_STEPS
        );
        assert_eq!(outlines.len(), (2 + TOP_VIEW_STEPS) * 6);
        // The view ends with step 4: the last ZMP lies before the 5th footprint's x.
        let zmp_x_max = series[1]
            .points
            .iter()
            .map(|p| p.0)
            .fold(f64::MIN, f64::max);
        assert!(zmp_x_max < 2.5, "{zmp_x_max}");
        let plots = pattern_plots(&pattern);
        let margin = &plots.iter().find(|p| p.0 == "zmp_margin.svg").unwrap().1;
        assert!(margin.contains("d_zmp (mm)"));
        // The load split: one dot per planned lift-off (two per step: heel-off and toe-off).
        let load = &plots.iter().find(|p| p.0 == "load_split.svg").unwrap().1;
        assert!(load.contains("share of the weight (%)") && load.contains("lifted off at once"));
        assert_eq!(
            load.matches("<circle").count(),
            pattern.liftoff_loads().len(),
            "one dot per lift-off"
        );
    }
}
