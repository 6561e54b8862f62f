//! Prints the figures quoted in `docs/planner.md`:
//! `cargo run --release -p planner --example numbers`.

use model::{Patch, RobotModel, Side, Terrain};
use planner::{GaitParams, HipHeight, PivotMode, Planner, WalkingPattern};

/// Lowest point of any sole sphere of a foot on or near the ground, over a 1 kHz sampling, m.
fn lowest_sphere(model: &RobotModel, p: &WalkingPattern) -> f64 {
    let foot = &model.links[model.feet[0]];
    let mut lo = f64::INFINITY;
    for s in p.iter(1000.0) {
        for f in &s.feet {
            for c in &foot.contacts {
                let z = (f.world_from_foot * nalgebra::Point3::from(c.center)).z - c.radius;
                if f.contact != planner::Contact::Air || z < 0.005 {
                    lo = lo.min(z);
                }
            }
        }
    }
    lo
}

fn describe(name: &str, p: &WalkingPattern) {
    let o = p.optimum();
    let (toe, heel) = p.pivot_drift();
    println!(
        "{name}: x_sd {:.3} x_ed {:.3} y_sd {:.3} y_ed {:.3} m; steady margin {:.4} m; whole-walk min margin {:.4} m at t = {:.3} s; peak swing height {:.4} m; pivot drift toe {:.2} mm heel {:.2} mm; {} search candidates",
        o.x_sd,
        o.x_ed,
        o.y_sd,
        o.y_ed,
        p.steady_margin(),
        p.min_margin(),
        p.min_margin_time(),
        p.peak_swing_height(),
        toe * 1e3,
        heel * 1e3,
        p.search_evaluations()
    );
}

/// Fig. 6: a sloped patch under every foothold (left +0.2 rad, right −0.2 rad).
fn fig6_terrain(g: &GaitParams) -> Terrain {
    let mut holds = vec![(0.0, Side::Left), (0.0, Side::Right)];
    for k in 0..g.steps {
        let x = if k + 1 == g.steps {
            k as f64 * g.ds
        } else {
            (k + 1) as f64 * g.ds
        };
        holds.push((x, if k % 2 == 0 { Side::Right } else { Side::Left }));
    }
    let patches = holds
        .into_iter()
        .map(|(x, side)| {
            let (slope, y) = match side {
                Side::Left => (0.2, 0.09),
                Side::Right => (-0.2, -0.09),
            };
            Patch {
                x_min: x - 0.16,
                x_max: x + 0.19,
                y_min: y - 0.08,
                y_max: y + 0.08,
                z0: 0.0,
                x_ref: x,
                slope,
            }
        })
        .collect();
    Terrain { patches }
}

fn main() {
    let model = RobotModel::default_biped();
    let flat = Terrain::flat();
    let g = GaitParams::paper_fig5();
    let p = Planner::plan(&model, &g, &flat).expect("Fig. 5 plan");
    describe("Fig. 5 level ground (default, splined pivot)", &p);
    let mut gf = g.clone();
    gf.pivot = PivotMode::FixedPivot;
    let pf = Planner::plan(&model, &gf, &flat).expect("fixed pivot");
    describe("Fig. 5 level ground, fixed pivot", &pf);
    println!(
        "lowest sole-sphere point (penetration if negative): splined {:.2} mm, fixed pivot {:.2} mm",
        lowest_sphere(&model, &p) * 1e3,
        lowest_sphere(&model, &pf) * 1e3
    );
    let mut ge = g.clone();
    ge.search.method = planner::SearchMethod::Exhaustive;
    describe(
        "Fig. 5, exhaustive 5 mm grid",
        &Planner::plan(&model, &ge, &flat).expect("exhaustive"),
    );
    let mut ga = g.clone();
    ga.start_stance = planner::Stance::FeetApart;
    match Planner::plan(&model, &ga, &flat) {
        Ok(p) => describe("Fig. 5 from feet apart", &p),
        Err(e) => println!("Fig. 5 from feet apart: {e}"),
    }
    let mut g6 = g.clone();
    g6.h_ao = 0.08;
    let t6 = fig6_terrain(&g6);
    // H_ao = 0.08 m read as an ankle height (below the 0.10 m standing ankle; the scenario
    // layer refuses it): reported, not required to plan.
    for pivot in [PivotMode::Splined, PivotMode::FixedPivot] {
        g6.pivot = pivot;
        match Planner::plan(&model, &g6, &t6) {
            Ok(p) => describe(&format!("Fig. 6 rough terrain, ankle apex, {pivot:?}"), &p),
            Err(e) => println!("Fig. 6 rough terrain, ankle apex, {pivot:?}: {e}"),
        }
    }
    g6.apex = planner::ApexHeight::SoleClearance;
    for pivot in [PivotMode::Splined, PivotMode::FixedPivot] {
        g6.pivot = pivot;
        match Planner::plan(&model, &g6, &t6) {
            Ok(p) => describe(&format!("Fig. 6, H_ao as sole clearance, {pivot:?}"), &p),
            Err(e) => println!("Fig. 6, H_ao as sole clearance, {pivot:?}: {e}"),
        }
    }
    let pz = Planner::plan(&model, &g6, &t6).expect("Fig. 6 fixed pivot, sole clearance");
    let zx: Vec<String> = [2.87, 2.88, 2.89]
        .iter()
        .map(|&t| format!("t = {t}: {:.3} m", pz.sample(t).zmp.x))
        .collect();
    println!(
        "  its ZMP x across the toe-off at 2.88 s: {}",
        zx.join(", ")
    );
    g6.search.method = planner::SearchMethod::Exhaustive;
    describe(
        "Fig. 6, H_ao as sole clearance, FixedPivot, exhaustive 5 mm grid",
        &Planner::plan(&model, &g6, &t6).expect("Fig. 6 exhaustive"),
    );
    for q_b in [-0.2, 0.0, -1.0] {
        let mut ga = g.clone();
        ga.q_b = q_b;
        ga.hip_height = HipHeight::Auto {
            min_h_hmax: 0.70,
            max_h_hmax: 0.95,
            resolution: 0.004,
        };
        match Planner::plan(&model, &ga, &flat) {
            Ok(p) => println!(
                "hip height auto, q_b = {q_b}: H_hmax/H_hmin {:.3}/{:.3} m, min margin {:.4} m",
                p.hip_heights().0,
                p.hip_heights().1,
                p.min_margin()
            ),
            Err(e) => println!("hip height auto, q_b = {q_b}: {e}"),
        }
        for h in [0.83, 0.80, 0.77] {
            let mut gh = g.clone();
            gh.q_b = q_b;
            gh.h_hmax = h;
            gh.h_hmin = h - 0.01;
            match Planner::plan(&model, &gh, &flat) {
                Ok(p) => println!(
                    "  q_b = {q_b}, H_hmax {h}: min margin {:.4} m",
                    p.min_margin()
                ),
                Err(e) => println!("  q_b = {q_b}, H_hmax {h}: {e}"),
            }
        }
    }
}
