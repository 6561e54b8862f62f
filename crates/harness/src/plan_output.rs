//! `gaitlab plan`: the walking pattern as CSV and as SVG plots in the manner of the paper's
//! Fig. 5(b)–(e).

use std::fmt::Write as _;
use std::path::Path;

use model::{JOINT_NAMES, Side};
use planner::{PatternSample, WalkingPattern};

use crate::error::HarnessError;
use crate::output::write_atomic;
use crate::plot::{Chart, Series};
use crate::resolve::resolve;
use crate::run::plan;
use crate::scenario::LoadedScenario;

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
        title: "ZMP and stability margin (Fig. 5e)".into(),
        x_label: "t (s)".into(),
        y_label: "m".into(),
        series: vec![
            series("zmp x", &|s| s.zmp.x),
            series("hip x", &|s| s.hip.x),
            series("margin", &|s| s.margin),
        ],
        equal_axes: false,
    };
    // Ground view: ZMP path over the support polygons (stable region), like Fig. 12.
    let mut ground = vec![Series {
        label: "zmp".into(),
        points: samples.iter().map(|s| (s.zmp.x, s.zmp.y)).collect(),
        dots: false,
        dashed: false,
    }];
    let mut poly_pts = Vec::new();
    for s in samples.iter().step_by(10) {
        for v in s.support_polygon.iter() {
            poly_pts.push((v[0], v[1]));
        }
    }
    ground.push(Series {
        label: "support polygon vertices".into(),
        points: poly_pts,
        dots: true,
        dashed: false,
    });
    let ground = Chart {
        title: "ZMP in the stable region (top view)".into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        series: ground,
        equal_axes: true,
    };
    vec![
        ("foot_angle.svg", foot_angle.to_svg()),
        ("foot_x.svg", foot_x.to_svg()),
        ("foot_hip_z.svg", foot_z.to_svg()),
        ("zmp_margin.svg", zmp.to_svg()),
        ("zmp_top_view.svg", ground.to_svg()),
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
    let r = resolve(sc)?;
    let pattern = plan(sc, &r)?;
    write_atomic(csv, pattern_csv(&pattern, rate_hz).as_bytes())?;
    if let Some(dir) = plot_dir {
        for (name, svg) in pattern_plots(&pattern) {
            write_atomic(&dir.join(name), svg.as_bytes())?;
        }
    }
    let h = pattern.optimum();
    Ok(format!(
        "{}: {} steps, {:.2} s; hip parameters x_sd {:.4} m, x_ed {:.4} m, y_sd {:.4} m, y_ed {:.4} m; minimum stability margin {:.4} m; peak swing height {:.4} m. Wrote {}{}.",
        r.name,
        pattern.steps(),
        pattern.duration(),
        h.x_sd,
        h.x_ed,
        h.y_sd,
        h.y_ed,
        pattern.min_margin(),
        pattern.peak_swing_height(),
        csv.display(),
        plot_dir
            .map(|d| format!(" and plots in {}", d.display()))
            .unwrap_or_default()
    ))
}
