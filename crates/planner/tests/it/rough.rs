//! Fig. 6: rough terrain, left foot on +0.2 rad slopes, right foot on -0.2 rad, H_ao 0.08 m.

use model::{Patch, RobotModel, Side, Terrain};
use nalgebra::Point3;
use planner::{ApexHeight, Contact, GaitParams, PivotMode, Planner};

/// A sloped patch under every foothold of the feet-together walk.
fn fig6_terrain(g: &GaitParams) -> Terrain {
    let mut patches = Vec::new();
    // Footholds: both feet at 0; step k (right when k is even) lands at (k+1) D_s, the last
    // (half) step next to the other foot at (K-1) D_s.
    let mut holds = vec![(0.0, Side::Left), (0.0, Side::Right)];
    for k in 0..g.steps {
        let x = if k + 1 == g.steps {
            (k as f64) * g.ds
        } else {
            (k + 1) as f64 * g.ds
        };
        holds.push((x, if k % 2 == 0 { Side::Right } else { Side::Left }));
    }
    for (x, side) in holds {
        let (slope, y) = match side {
            Side::Left => (0.2, 0.09),
            Side::Right => (-0.2, -0.09),
        };
        patches.push(Patch {
            x_min: x - 0.16,
            x_max: x + 0.19,
            y_min: y - 0.08,
            y_max: y + 0.08,
            z0: 0.0,
            x_ref: x,
            slope,
        });
    }
    Terrain { patches }
}

#[test]
fn feet_lie_flat_on_every_slope() {
    let model = RobotModel::default_biped();
    let mut g = GaitParams::paper_fig5();
    // The paper's H_ao = 0.08 m, read as the sole's clearance as in
    // scenarios/rough_terrain.toml: an ankle 8 cm up would leave the 10 cm ankle height below
    // the toe-off ankle, and the stretched rear leg out of reach.
    g.h_ao = 0.08;
    g.apex = ApexHeight::SoleClearance;
    let terrain = fig6_terrain(&g);
    // The paper's independent splines let the rear toe drift off its slope before toe-off
    // (a few mm); the fixed pivot holds it still. On this terrain, read as the shipped
    // scenario reads it, the splined plan keeps its margin (16 mm) and the fixed pivot's
    // C¹ joins cost it (-15 mm; also `gaitlab plan scenarios/rough_terrain.toml --set
    // gait.pivot=fixed`); so the scenario keeps the paper's splines.
    let splined = Planner::plan(&model, &g, &terrain).expect("rough terrain plan, splined");
    let (toe, heel) = splined.pivot_drift();
    println!(
        "rough terrain, splined pivot: optimum {:?}, steady margin {:.4} m, whole-walk min {:.4} m, drift {toe:.4} / {heel:.4} m",
        splined.optimum(),
        splined.steady_margin(),
        splined.min_margin(),
    );
    assert!(
        splined.min_margin() > 0.0,
        "rough-terrain margin {}",
        splined.min_margin()
    );
    assert!(toe > 1e-3 && heel > 1e-3, "splined drift {toe} {heel}");
    g.pivot = PivotMode::FixedPivot;
    let p = Planner::plan(&model, &g, &terrain).expect("rough terrain plan, fixed pivot");
    let (toe, heel) = p.pivot_drift();
    assert!(toe < 1e-9 && heel < 1e-9, "fixed-pivot drift {toe} {heel}");
    let sole = &model.links[model.feet[0]].contacts;
    let mut checked = 0;
    for side in Side::BOTH {
        for (knots, values) in p.foot_knots(side) {
            for i in [0usize, 4] {
                let s = p.sample(knots[i]);
                let f = &s.feet[side.index()];
                let want = if side == Side::Left { 0.2 } else { -0.2 };
                assert!(
                    (f.theta_a - want).abs() < 1e-9,
                    "θ_a {} on slope {want}",
                    f.theta_a
                );
                assert!((values[i][2] - want).abs() < 1e-12);
                // Every sole corner (sphere centre − r along the surface normal) on the plane.
                for c in sole {
                    let centre = f.world_from_foot * Point3::from(c.center);
                    let n = nalgebra::Vector3::new(-want.sin(), 0.0, want.cos());
                    let touch = centre - n * c.radius;
                    let ground = terrain.height(touch.x, touch.y);
                    assert!(
                        (touch.z - ground).abs() < 1e-9,
                        "corner {} above ground by {}",
                        c.name,
                        touch.z - ground
                    );
                }
                assert_eq!(f.contact, Contact::Flat);
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 2 * g.steps);
    println!(
        "rough terrain, fixed pivot: optimum {:?}, steady margin {:.4} m, whole-walk min {:.4} m at {:.3} s, peak swing {:.4} m",
        p.optimum(),
        p.steady_margin(),
        p.min_margin(),
        p.min_margin_time(),
        p.peak_swing_height()
    );
}

/// Penetration of the deepest sole sphere of `side`'s foot at `t` as the simulator measures one
/// (`docs/contact.md`: r − (c_z − z_s)·n_z, the surface under the sphere's centre); `None` if
/// the plan has the foot in the air.
fn deepest_sphere(
    p: &planner::WalkingPattern,
    model: &RobotModel,
    terrain: &Terrain,
    t: f64,
    side: Side,
) -> Option<f64> {
    let foot = &p.feet_at(t)[side.index()];
    (foot.contact != Contact::Air).then(|| {
        model.links[model.feet[side.index()]]
            .contacts
            .iter()
            .map(|c| {
                let w = foot.world_from_foot * Point3::from(c.center);
                let s = terrain.surface(w.x, w.y);
                c.radius - (w.z - s.z) * s.normal.z
            })
            .fold(f64::NEG_INFINITY, f64::max)
    })
}

#[test]
fn the_reported_pivot_dig_is_the_deepest_supported_sole_point() {
    // The paper's splined pivot presses the toe and heel into the ground between the knots.
    // `pivot_dig` (the edge's normal distance below its resting place, in the foot's sagittal
    // plane) must agree with the contact law's own penetration of the planned sole spheres:
    // at its instant and foot, and as the deepest of a 2 kHz scan of every supported foot, on
    // level ground and on the Fig. 6 slopes; the fixed pivot reports none.
    let model = RobotModel::default_biped();
    let fig5 = GaitParams::paper_fig5();
    let mut fig6 = fig5.clone();
    fig6.h_ao = 0.08;
    fig6.apex = ApexHeight::SoleClearance;
    let rough = fig6_terrain(&fig6);
    for (name, g, terrain) in [
        ("level", fig5.clone(), Terrain::flat()),
        ("fig6", fig6, rough),
    ] {
        for pivot in [PivotMode::Splined, PivotMode::FixedPivot] {
            let mut g = g.clone();
            g.pivot = pivot;
            let p = Planner::plan(&model, &g, &terrain).expect("plans");
            let mut scan = f64::NEG_INFINITY;
            for t in p.sample_times(2000.0) {
                for side in Side::BOTH {
                    scan = scan.max(deepest_sphere(&p, &model, &terrain, t, side).unwrap_or(scan));
                }
            }
            let dig = p.pivot_dig();
            println!(
                "{name} {pivot:?}: pivot_dig {dig:?}, 2 kHz sphere scan {:.4} mm",
                scan * 1e3
            );
            match (pivot, dig) {
                (PivotMode::Splined, Some(d)) => {
                    let at = deepest_sphere(&p, &model, &terrain, d.t, d.side)
                        .expect("the dig's foot is on the ground");
                    assert!(
                        (at - d.depth).abs() < 1e-9,
                        "{name}: {at} at the dig's instant vs {}",
                        d.depth
                    );
                    // The scan samples coarser than pivot_dig (0.5 ms against 0.18 ms): it may
                    // only find less, by the depth's change over a sample.
                    assert!(
                        scan <= d.depth + 1e-9 && scan > d.depth - 2e-5,
                        "{name}: scan {scan} vs {}",
                        d.depth
                    );
                    assert!(d.depth > 1e-3, "{name}: splined dig {}", d.depth);
                }
                (PivotMode::FixedPivot, None) => assert!(scan < 1e-9, "{name}: fixed scan {scan}"),
                (_, d) => panic!("{name} {pivot:?}: unexpected pivot_dig {d:?}"),
            }
        }
    }
}
