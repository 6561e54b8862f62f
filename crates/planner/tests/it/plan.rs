//! The default (Fig. 5) plan: knots, continuity, periodicity, margin, static start, search.

use model::{RobotModel, Side, Terrain};
use planner::{
    Contact, GaitParams, HipFamily, HipHeight, PivotMode, PlanError, Planner, SearchMethod,
    WalkingPattern,
};
use std::sync::OnceLock;

fn model() -> &'static RobotModel {
    static M: OnceLock<RobotModel> = OnceLock::new();
    M.get_or_init(RobotModel::default_biped)
}

fn default_plan() -> &'static WalkingPattern {
    static P: OnceLock<WalkingPattern> = OnceLock::new();
    P.get_or_init(|| {
        Planner::plan(model(), &GaitParams::paper_fig5(), &Terrain::flat()).expect("default plan")
    })
}

#[test]
fn foot_knots_of_eqs_1_to_6() {
    let p = default_plan();
    let g = p.gait();
    // The robot's toe and heel edges are rounded by its 2 cm contact spheres: the foot turns
    // about their centres, l_an - r above the sole, which is eqs. (2)-(3) with l_an - r for
    // l_an and the edge's centre r above the ground (r = 0 gives the printed equations).
    let r = model().soles[0].edge_radius;
    assert_eq!(r, 0.02);
    let (lan, lab, laf) = (0.10, 0.10, 0.13);
    let lp = lan - r;
    for side in Side::BOTH {
        for (knots, _) in p.foot_knots(side) {
            let x0 = p.foot_motion(side, knots[0])[0][0];
            let x4 = p.foot_motion(side, knots[4])[0][0];
            let full = (x4 - x0 - 2.0 * g.ds).abs() < 1e-9;
            // A half step (from or to feet together) pushes off with q_b scaled by its length.
            let qb = -g.q_b * ((x4 - x0) / (2.0 * g.ds)).min(1.0);
            let qf = g.q_f; // heel-up and toe-up magnitudes of eqs. (2)-(3)
            let x = [
                x0,
                x0 + lp * qb.sin() + laf * (1.0 - qb.cos()),
                x0 + g.l_ao * (x4 - x0) / (2.0 * g.ds),
                x4 - lp * qf.sin() - lab * (1.0 - qf.cos()),
                x4,
            ];
            let z = [
                lan,
                r + laf * qb.sin() + lp * qb.cos(),
                g.h_ao,
                r + lab * qf.sin() + lp * qf.cos(),
                lan,
            ];
            let th = [0.0, -qb, f64::NAN, g.q_f, 0.0];
            for i in 0..5 {
                let m = p.foot_motion(side, knots[i]);
                assert!(
                    (m[0][0] - x[i]).abs() < 1e-9,
                    "{side} x knot {i}: {} vs {}",
                    m[0][0],
                    x[i]
                );
                assert!((m[1][0] - z[i]).abs() < 1e-9, "{side} z knot {i}");
                if !th[i].is_nan() {
                    assert!((m[2][0] - th[i]).abs() < 1e-9, "{side} θ knot {i}");
                }
            }
            if full {
                assert!((x[2] - x0 - g.l_ao).abs() < 1e-12);
            }
            // eqs. (4)-(6): zero velocity where the sole is flat.
            for t in [knots[0], knots[4]] {
                let m = p.foot_motion(side, t);
                for axis in m {
                    assert!(axis[1].abs() < 1e-9, "velocity {axis:?} at {t}");
                }
            }
        }
    }
}

#[test]
fn hip_knots_of_eqs_7_to_9() {
    let p = default_plan();
    let g = p.gait();
    let o = p.optimum();
    let (t_a, t_b) = p.steady_interval();
    for k in 1..g.steps - 1 {
        let t = p.step_time(k);
        assert!(t >= t_a - 1e-12 && t + g.tc <= t_b + 1e-12);
        // Feet together: in step k the swing foot leaves (k-1) D_s, the stance foot is at k D_s.
        let rear = (k as f64 - 1.0) * g.ds;
        let front = k as f64 * g.ds;
        let h = |t: f64| p.hip_motion(t);
        assert!(
            (h(t)[0][0] - (rear + o.x_ed)).abs() < 1e-9,
            "eq. 8 at kTc, step {k}"
        );
        assert!(
            (h(t + g.td)[0][0] - (front - o.x_sd)).abs() < 1e-9,
            "eq. 8 at kTc+Td"
        );
        assert!(
            (h(t + g.tc)[0][0] - (front + o.x_ed)).abs() < 1e-9,
            "eq. 8 at (k+1)Tc"
        );
        // eq. (7), with the mid-single-support knot at kTc + (Tc + Td)/2.
        assert!((h(t + 0.5 * g.td)[2][0] - g.h_hmin).abs() < 1e-9);
        assert!((h(t + 0.5 * (g.tc + g.td))[2][0] - g.h_hmax).abs() < 1e-9);
        // Lateral: the stance foot is right in odd steps (the left swings).
        let (ys, ye) = if k % 2 == 1 {
            (-0.09 + o.y_sd, -0.09 + o.y_ed)
        } else {
            (0.09 - o.y_sd, 0.09 - o.y_ed)
        };
        assert!(
            (h(t + g.td)[1][0] - ys).abs() < 1e-9,
            "y at SS start, step {k}"
        );
        if t + g.tc <= t_b + 1e-12 {
            assert!(
                (h(t + g.tc)[1][0] - ye).abs() < 1e-9,
                "y at SS end, step {k}"
            );
        }
        // eq. (9): slope and acceleration periodic.
        let (a, b) = (h(t), h(t + g.tc));
        assert!((a[0][1] - b[0][1]).abs() < 1e-9 && (a[0][2] - b[0][2]).abs() < 1e-9);
    }
}

/// Left and right limits of value, velocity, acceleration agree at `t`.
fn assert_continuous(f: impl Fn(f64) -> [[f64; 3]; 3], t: f64, what: &str) {
    let e = 1e-7;
    let (l, r) = (f(t - e), f(t + e));
    for axis in 0..3 {
        assert!(
            (l[axis][0] - r[axis][0]).abs() < 1e-5,
            "{what}: value jump at {t}"
        );
        assert!(
            (l[axis][1] - r[axis][1]).abs() < 1e-4,
            "{what}: velocity jump at {t}: {l:?} {r:?}"
        );
        assert!(
            (l[axis][2] - r[axis][2]).abs() < 1e-3,
            "{what}: acceleration jump at {t}: {l:?} {r:?}"
        );
    }
}

#[test]
fn velocity_and_acceleration_continuous_at_every_knot() {
    let p = default_plan();
    let g = p.gait();
    let mut times = vec![0.0, p.duration()];
    let (t_a, t_b) = p.steady_interval();
    times.extend([t_a, t_b]);
    for k in 0..g.steps {
        let t = p.step_time(k);
        times.extend([
            t,
            t + 0.5 * g.td,
            t + g.td,
            t + g.tm,
            t + 0.5 * (g.tc + g.td),
            t + g.tc,
            t + g.tc + g.td,
        ]);
    }
    for side in Side::BOTH {
        for (knots, _) in p.foot_knots(side) {
            times.extend(knots);
        }
    }
    for &t in &times {
        if t > 1e-6 && t < p.duration() - 1e-6 {
            assert_continuous(|t| p.hip_motion(t), t, "hip");
            for side in Side::BOTH {
                assert_continuous(|t| p.foot_motion(side, t), t, "foot");
            }
        }
    }
    // Joint velocities and accelerations (finite differences of the IK) have no jumps either:
    // compare samples 0.2 ms apart around every knot.
    for &t in &times {
        if t > 0.01 && t < p.duration() - 0.01 {
            let (a, b) = (p.sample(t - 1e-4), p.sample(t + 1e-4));
            for j in 0..12 {
                assert!(
                    (a.qd[j] - b.qd[j]).abs() < 0.05,
                    "qd[{j}] jumps at {t}: {} {}",
                    a.qd[j],
                    b.qd[j]
                );
                assert!(
                    (a.qdd[j] - b.qdd[j]).abs() < 2.0,
                    "qdd[{j}] jumps at {t}: {} {}",
                    a.qdd[j],
                    b.qdd[j]
                );
            }
        }
    }
}

#[test]
fn steady_phase_is_periodic() {
    let p = default_plan();
    let g = p.gait();
    let (t_a, t_b) = p.steady_interval();
    // The half step 0 lands at t_a and is flat at t_a + T_d; samples difference the IK over
    // ±1 ms: start 2 ms after that.
    let mut t = t_a + g.td + 2e-3;
    while t + 2.0 * g.tc <= t_b - 2e-3 {
        let (a, b) = (p.sample(t), p.sample(t + 2.0 * g.tc));
        assert!((b.hip.x - a.hip.x - 2.0 * g.ds).abs() < 1e-9);
        assert!((b.hip.y - a.hip.y).abs() < 1e-9 && (b.hip.z - a.hip.z).abs() < 1e-9);
        for j in 0..12 {
            assert!((a.q[j] - b.q[j]).abs() < 1e-9, "q[{j}] at {t}");
            assert!(
                (a.qd[j] - b.qd[j]).abs() < 1e-5,
                "qd[{j}] at {t}: {} {}",
                a.qd[j],
                b.qd[j]
            );
        }
        assert!((b.zmp.x - a.zmp.x - 2.0 * g.ds).abs() < 1e-7 && (b.zmp.y - a.zmp.y).abs() < 1e-7);
        let c = p.hip_motion(t + g.tc);
        let d = p.hip_motion(t);
        assert!((c[0][0] - d[0][0] - g.ds).abs() < 1e-9 && (c[2][0] - d[2][0]).abs() < 1e-9);
        t += 0.0371;
    }
}

#[test]
fn default_margin_positive_everywhere() {
    let p = default_plan();
    assert!(
        p.min_margin() > 0.0,
        "min margin {} at {}",
        p.min_margin(),
        p.min_margin_time()
    );
    assert!(p.steady_margin() > 0.0);
    // Independently: every 5 ms sample of the pattern (ZMP from 1 ms differences).
    let mut worst = f64::INFINITY;
    for s in p.iter(200.0) {
        worst = worst.min(s.margin);
        assert!(s.margin > 0.0, "margin {} at t = {}", s.margin, s.t);
        assert!(s.support_polygon.len() >= 3);
    }
    println!(
        "default plan: optimum {:?}, steady margin {:.4} m, whole-walk min {:.4} m at {:.3} s, 5 ms samples min {:.4} m",
        p.optimum(),
        p.steady_margin(),
        p.min_margin(),
        p.min_margin_time(),
        worst
    );
}

/// The smallest margin of the pattern sampled at `rate_hz`.
fn scanned_minimum(p: &WalkingPattern, rate_hz: f64) -> (f64, f64) {
    p.iter(rate_hz)
        .map(|s| (s.margin, s.t))
        .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a })
}

#[test]
fn the_reported_minimum_margin_is_the_one_a_dense_scan_finds() {
    // After each heel strike the margin dips until the front toe comes down and the polygon
    // grows; the dip's bottom is the instant just before the toe's contact. The search and the
    // whole-walk check sample it exactly (as they do the lift-offs): without it they reported
    // 27.16 mm on a 10 ms grid while a 0.5 ms scan found 26.03 mm at t = 1.9345 s, and the
    // search optimised a minimum that was not the walk's.
    let p = default_plan();
    let (worst, t) = scanned_minimum(p, 2000.0);
    println!(
        "reported {:.5} m at {:.4} s, 0.5 ms scan {worst:.5} m at {t:.4} s",
        p.min_margin(),
        p.min_margin_time()
    );
    assert!(
        (p.min_margin() - worst).abs() < 2e-4,
        "reported {} m, scan {worst} m at {t} s",
        p.min_margin()
    );
}

#[test]
fn the_lateral_mid_knot_family_keeps_30_mm_over_the_whole_walk() {
    // The paper's family tops out below 30 mm on the Fig. 5 gait: its lateral spline, with
    // knots only at the ends of single support, lets the ZMP overshoot the stance ankle at mid
    // single support (docs/planner.md). One more lateral knot there lifts the whole walk.
    let mut g = GaitParams::paper_fig5();
    g.search.family = HipFamily::LateralMidKnot;
    let p = Planner::plan(model(), &g, &Terrain::flat()).expect("mid-knot plan");
    let (worst, t) = scanned_minimum(&p, 1000.0);
    let (paper, _) = scanned_minimum(default_plan(), 1000.0);
    println!(
        "mid knot {:?}: whole-walk min {worst:.5} m at {t:.3} s (paper family {paper:.5} m)",
        p.optimum()
    );
    assert!(p.optimum().y_ms.is_some() && default_plan().optimum().y_ms.is_none());
    assert!(worst >= 0.030, "{worst} m at {t} s");
    assert!(worst > paper + 0.005, "{worst} vs {paper}");
    for t in [0.0, p.duration()] {
        let m = p.sample(t).margin;
        assert!(m >= 0.080, "rest margin {m} m at t = {t} s");
    }
}

#[test]
fn the_walk_starts_and_ends_at_rest_over_the_middle_of_the_feet() {
    // At rest the ZMP is the mass centre's projection; both rest postures keep it well inside
    // the feet (level ground: at least 80 mm from every edge of the two soles' polygon). The end
    // once stopped 20 mm from the toes: its tuning saw only the last single support (issue 13).
    let p = default_plan();
    for t in [0.0, p.duration(), p.duration() + 1.0] {
        let s = p.sample(t);
        assert!(s.margin >= 0.08, "rest margin {} at t = {t}", s.margin);
    }
    let end = p.sample(p.duration());
    let feet_x = 0.5
        * (end.feet[0].world_from_foot.translation.x + end.feet[1].world_from_foot.translation.x);
    println!(
        "rest margins: start {:.4} m, end {:.4} m; end ZMP {:.4} m ahead of the ankles",
        p.sample(0.0).margin,
        end.margin,
        end.zmp.x - feet_x
    );
}

#[test]
fn standing_start_is_static_and_zmp_is_com_projection() {
    let p = default_plan();
    let s = p.sample(0.0);
    assert!(s.qd.iter().chain(&s.qdd).all(|v| *v == 0.0));
    let poses = model().forward_kinematics(&s.world_from_trunk, &s.q);
    let com = model().center_of_mass(&poses);
    assert!(
        (s.zmp.x - com.x).abs() < 1e-12 && (s.zmp.y - com.y).abs() < 1e-12,
        "{:?} vs {com:?}",
        s.zmp
    );
    assert!(s.feet.iter().all(|f| f.contact == Contact::Flat));
    // FK of the joint angles puts the feet where planned.
    for side in Side::BOTH {
        let foot = poses[model().feet[side.index()]];
        let want = s.feet[side.index()].world_from_foot;
        assert!((foot.translation.vector - want.translation.vector).norm() < 1e-9);
    }
    assert!(p.sample(-1.0) == s);
    let n = p.iter(1000.0).count();
    assert_eq!(n, (p.duration() * 1000.0).round() as usize + 1);
}

#[test]
fn q_b_minus_one_lifts_the_heel() {
    // The whole walk with q_b = -1 is out of this URDF's ankle-roll / hip-yaw limits at the
    // first toe-off (see docs/planner.md), so check the planned foot with the limits off:
    // search a fixed hip (no IK-limited search) is still limited, hence foot motion only.
    let mut g = GaitParams::paper_fig5();
    g.q_b = -1.0;
    match Planner::plan(model(), &g, &Terrain::flat()) {
        Ok(p) => check_heel_up(&p),
        Err(e) => {
            // Fall back on a plan with the fig. 5 toe-off for the hip and IK, and the foot
            // trajectories of q_b = -1 sampled directly.
            println!("q_b = -1.0 whole plan infeasible: {e}");
            let feet = planner::foot_trajectories(model(), &g, &Terrain::flat());
            let side = Side::Left; // step 1 swings the left foot
            let t = g.stand_time + g.tc + g.td; // its toe-off
            let [x, z, th] = feet.motion(side, t);
            let (heel, toe) = heel_and_toe(x[0], z[0], th[0]);
            assert!((th[0] + 1.0).abs() < 1e-9);
            assert!(heel > 0.19, "heel at {heel}");
            assert!(toe.abs() < 0.01, "toe at {toe}");
        }
    }
}

/// Heel and toe heights of a sole pitched by the paper's θ_a with the ankle at (x, z).
fn heel_and_toe(_x: f64, z: f64, th: f64) -> (f64, f64) {
    let lift = |px: f64, pz: f64| px * th.sin() + pz * th.cos();
    (z + lift(-0.10, -0.10), z + lift(0.13, -0.10))
}

fn check_heel_up(p: &WalkingPattern) {
    let g = p.gait();
    let t = p.step_time(1) + g.td;
    let [x, z, th] = p.foot_motion(Side::Left, t);
    let (heel, toe) = heel_and_toe(x[0], z[0], th[0]);
    assert!((th[0] + 1.0).abs() < 1e-9);
    assert!(heel > 0.19 && toe.abs() < 0.01, "heel {heel} toe {toe}");
}

#[test]
fn refined_search_reaches_the_exhaustive_optimum() {
    // The default 5 mm grid: 49 × 49 × 17 × 17 candidates exhaustively (a few seconds in
    // release thanks to the cuts), against the default coarse-to-fine plan.
    let mut g = GaitParams::paper_fig5();
    g.search.method = SearchMethod::Exhaustive;
    let ex = Planner::plan(model(), &g, &Terrain::flat()).expect("exhaustive");
    let cf = default_plan();
    println!(
        "exhaustive {:?} {:.5} ({} candidates) vs coarse-to-fine {:?} {:.5} ({} candidates)",
        ex.optimum(),
        ex.steady_margin(),
        ex.search_evaluations(),
        cf.optimum(),
        cf.steady_margin(),
        cf.search_evaluations()
    );
    assert_eq!(ex.optimum(), cf.optimum());
    assert!((ex.steady_margin() - cf.steady_margin()).abs() < 1e-12);
    assert_eq!(ex.search_evaluations(), 49 * 49 * 17 * 17);
    assert!(cf.search_evaluations() * 100 < ex.search_evaluations());
}

#[test]
fn infeasible_hip_height_names_step_leg_and_excess() {
    let mut g = GaitParams::paper_fig5();
    g.h_hmax = 0.95;
    g.h_hmin = 0.94;
    match Planner::plan(model(), &g, &Terrain::flat()) {
        Err(PlanError::NoFeasibleHip {
            excess_m, step, t, ..
        }) => {
            assert!(excess_m > 0.0);
            assert!(step >= 1 && t > 0.0);
        }
        other => panic!("expected NoFeasibleHip, got {other:?}"),
    }
    // A fixed infeasible candidate is an IK error naming time, step and leg.
    let mut g = GaitParams::paper_fig5();
    g.h_hmax = 0.90;
    g.h_hmin = 0.89;
    g.search.fixed = Some(planner::HipParams {
        x_sd: 0.02,
        x_ed: 0.02,
        y_sd: 0.05,
        y_ed: 0.05,
        y_ms: None,
    });
    match Planner::plan(model(), &g, &Terrain::flat()) {
        Err(e @ PlanError::Ik { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains("step") && msg.contains("leg"), "{msg}");
        }
        other => panic!("expected Ik error, got {other:?}"),
    }
}

#[test]
fn hip_height_auto_picks_the_highest_stable_height() {
    let mut g = GaitParams::paper_fig5();
    g.hip_height = HipHeight::Auto {
        min_h_hmax: 0.75,
        max_h_hmax: 0.95,
        resolution: 0.004,
    };
    let auto = Planner::plan(model(), &g, &Terrain::flat()).expect("auto hip height");
    let (hmax, hmin) = auto.hip_heights();
    println!(
        "q_b = -0.2: auto picks {hmax:.4}/{hmin:.4}, min margin {:.4}",
        auto.min_margin()
    );
    assert!((hmax - hmin - 0.01).abs() < 1e-12);
    assert!(hmax >= 0.83 - 1e-9 && auto.min_margin() > 0.0);
    // The top of the range is not (else auto would return it): the scan went down.
    let mut top = g.clone();
    top.hip_height = HipHeight::Fixed;
    top.h_hmax = 0.95;
    top.h_hmin = 0.94;
    let r = Planner::plan(model(), &top, &Terrain::flat());
    assert!(r.as_ref().map_or(true, |p| p.min_margin() <= 0.0));
    // The flat toe-off: report what auto does.
    g.q_b = 0.0;
    g.hip_height = HipHeight::Auto {
        min_h_hmax: 0.70,
        max_h_hmax: 0.95,
        resolution: 0.004,
    };
    match Planner::plan(model(), &g, &Terrain::flat()) {
        Ok(p) => println!(
            "q_b = 0: auto picks {:?}, min margin {:.4}",
            p.hip_heights(),
            p.min_margin()
        ),
        Err(e) => println!("q_b = 0: {e}"),
    }
}

#[test]
fn pivot_drift_and_fixed_pivot_option() {
    let p = default_plan();
    let (toe, heel) = p.pivot_drift();
    println!(
        "splined pivot drift: toe {:.2} mm, heel {:.2} mm; peak swing height {:.4} m",
        toe * 1e3,
        heel * 1e3,
        p.peak_swing_height()
    );
    assert!(toe > 1e-3 && heel > 1e-3);
    assert!(p.peak_swing_height() > p.gait().h_ao);
    let mut g = GaitParams::paper_fig5();
    g.pivot = PivotMode::FixedPivot;
    let f = Planner::plan(model(), &g, &Terrain::flat()).expect("fixed pivot plan");
    let (toe, heel) = f.pivot_drift();
    assert!(toe < 1e-9 && heel < 1e-9, "{toe} {heel}");
    println!(
        "fixed pivot: optimum {:?}, min margin {:.4}",
        f.optimum(),
        f.min_margin()
    );
}

#[test]
fn planning_is_deterministic() {
    let a = default_plan();
    let b = Planner::plan(model(), &GaitParams::paper_fig5(), &Terrain::flat()).expect("plan");
    assert_eq!(a.optimum(), b.optimum());
    assert_eq!(a.min_margin().to_bits(), b.min_margin().to_bits());
    for (sa, sb) in a.iter(50.0).zip(b.iter(50.0)) {
        assert_eq!(sa, sb);
    }
}

/// A reused scratch keeps the last sample's bodies and reuses those at the same instant to the
/// bit: the samples must be exactly those of a fresh scratch, at the 1 kHz ticks (where the
/// reuse happens), at rest before the start and after the end, backwards in time, when one
/// scratch alternates between two plans (the cache must not hand one plan's bodies to the other)
/// and between a plan and its clone (which may).
#[test]
fn a_reused_sample_scratch_gives_the_samples_of_a_fresh_one() {
    let a = default_plan();
    let mut g = GaitParams::paper_fig5();
    g.h_ao = 0.1;
    let b = Planner::plan(model(), &g, &Terrain::flat()).expect("plan");
    let fresh = |p: &WalkingPattern, t: f64| format!("{:?}", p.sample(t));
    let mut scratch = planner::SampleScratch::default();
    let mut out = a.sample(0.0);
    let mut into = |p: &WalkingPattern, t: f64| {
        p.sample_into(t, &mut scratch, &mut out);
        format!("{out:?}")
    };
    let mut times: Vec<f64> = (0..400).map(|n| 2.0 + n as f64 * 1e-3).collect();
    times.extend([
        -0.5,
        0.0,
        0.0,
        1e-3,
        2e-3,
        a.duration(),
        a.duration() + 1.0,
        3.0,
        2.999,
    ]);
    for &t in &times {
        assert_eq!(into(a, t), fresh(a, t), "t = {t}");
    }
    for (n, &t) in times.iter().enumerate() {
        let p = if n % 2 == 0 { a } else { &b };
        assert_eq!(into(p, t), fresh(p, t), "alternating, t = {t}");
    }
    // A clone is the same plan: it may take over the bodies of the original's last sample.
    let c = a.clone();
    for (n, &t) in times.iter().enumerate() {
        let p = if n % 2 == 0 { a } else { &c };
        assert_eq!(into(p, t), fresh(a, t), "original and clone, t = {t}");
    }
}

/// The quasi-static field of the default plan (`docs/planner.md`, *Unloading at lift-off*):
/// standing on both feet it carries the planned ZMP, and the paper's pattern lifts heels and
/// toes that still carry a large share of the weight.
#[test]
fn the_default_plan_lifts_loaded_heels_and_toes() {
    let p = default_plan();
    // Standing still at t = 0, mass centre 16.7 mm behind the ankles, feet side by side: each
    // foot carries half.
    let s = p.quasi_static_shares(&p.sample(0.0)).unwrap();
    assert!(
        (s[0] - 0.5).abs() < 1e-3 && (s[1] - 0.5).abs() < 1e-3,
        "{s:?}"
    );
    let lifts = p.liftoff_loads();
    for l in &lifts {
        println!(
            "{:7.3} s {:?} {:?} -> {:?}: {:?}",
            l.t, l.side, l.before, l.after, l.share
        );
    }
    // Two lift-offs per step (heel-off, toe-off) of each of the 10 steps and the stop.
    let heel_offs: Vec<_> = lifts
        .iter()
        .filter(|l| l.before == Contact::Flat && l.after == Contact::Toe)
        .collect();
    let toe_offs: Vec<_> = lifts
        .iter()
        .filter(|l| l.before == Contact::Toe && l.after == Contact::Air)
        .collect();
    assert!(heel_offs.len() >= 10 && toe_offs.len() >= 10, "{lifts:?}");
    for l in &lifts {
        let s = l
            .share
            .expect("the planned ZMP is inside the touching points");
        assert!((0.0..=1.0).contains(&s), "{l:?}");
    }
    // The first heel-off lifts about 30 % of the weight, the steady ones about a quarter, the
    // steady toe-offs about a sixth.
    let share = |l: &&planner::LiftoffLoad| l.share.unwrap();
    assert!(share(&heel_offs[0]) > 0.25, "{:?}", heel_offs[0]);
    let steady = |v: &Vec<&planner::LiftoffLoad>| -> Vec<f64> {
        v.iter()
            .filter(|l| (2.5..8.0).contains(&l.t))
            .map(|l| l.share.unwrap())
            .collect()
    };
    assert!(steady(&heel_offs).iter().all(|&s| s > 0.2), "{heel_offs:?}");
    assert!(steady(&toe_offs).iter().all(|&s| s > 0.1), "{toe_offs:?}");
}
