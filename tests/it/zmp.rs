//! The planner's ZMP (eqs. 13–14) against an independent computation from the model's forward
//! kinematics of the planned joint angles and trunk pose (finite differences of link centres).

use model::RobotModel;
use planner::{GaitParams, Planner};

const G: f64 = 9.81;

/// ZMP of the point masses only (no angular-momentum terms), from FK at t − h, t, t + h.
fn point_mass_zmp(m: &RobotModel, pattern: &planner::WalkingPattern, t: f64, h: f64) -> (f64, f64) {
    let coms = |t: f64| {
        let s = pattern.sample(t);
        let poses = m.forward_kinematics(&s.world_from_trunk, &s.q);
        (0..m.links.len())
            .map(|i| m.link_com_world(i, &poses))
            .collect::<Vec<_>>()
    };
    let (a, b, c) = (coms(t - h), coms(t), coms(t + h));
    let (mut nx, mut ny, mut den) = (0.0, 0.0, 0.0);
    for i in 0..m.links.len() {
        let acc = (c[i] - 2.0 * b[i] + a[i]) / (h * h);
        let mass = m.links[i].mass;
        let w = mass * (acc.z + G);
        nx += w * b[i].x - mass * acc.x * b[i].z;
        ny += w * b[i].y - mass * acc.y * b[i].z;
        den += w;
    }
    (nx / den, ny / den)
}

#[test]
fn planned_zmp_agrees_with_fk_point_masses() {
    let m = RobotModel::default_biped();
    let p = Planner::plan(&m, &GaitParams::for_model(&m), &model::Terrain::flat()).unwrap();
    let mut worst: f64 = 0.0;
    let mut t = 0.05;
    while t < p.duration() - 0.05 {
        let s = p.sample(t);
        let (x, y) = point_mass_zmp(&m, &p, t, 1e-3);
        let d = ((s.zmp.x - x).powi(2) + (s.zmp.y - y).powi(2)).sqrt();
        if d > worst {
            worst = d;
            eprintln!(
                "t {t:.2}: planner ({:.4}, {:.4}) fk ({x:.4}, {y:.4}) diff {d:.4}",
                s.zmp.x, s.zmp.y
            );
        }
        t += 0.05;
    }
    // The angular-momentum terms of the light limbs move the ZMP by millimetres only.
    assert!(worst < 0.01, "worst difference {worst} m");
}

#[test]
fn plan_csv_columns_are_unique_and_documented() {
    let header = harness::csv_header();
    let cols: Vec<&str> = header.split(',').collect();
    assert_eq!(cols.len(), 5 + 8 + 12 + 3);
    let mut sorted = cols.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), cols.len(), "duplicate column in {header}");
    assert_eq!(&cols[..5], &["t", "phase", "hip_x", "hip_y", "hip_z"]);
    assert_eq!(&cols[13..25], &model::JOINT_NAMES);
    let m = RobotModel::default_biped();
    let p = Planner::plan(&m, &GaitParams::for_model(&m), &model::Terrain::flat()).unwrap();
    let csv = harness::pattern_csv(&p, 100.0);
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 1 + (p.duration() * 100.0).floor() as usize + 1);
    assert!(rows[1..].iter().all(|r| r.split(',').count() == cols.len()));
}

/// The planner's quasi-static load split (`planner::WalkingPattern::quasi_static_shares`: the
/// robot as one rigid body on equal springs at the touching sole spheres) against the contact
/// forces the simulator computes with its own law (Hertz spheres, eq. 20) on the open-loop start
/// of the default walk: both feet flat while the planned ZMP moves over the left foot, until the
/// right heel starts to rise at 0.9 s (the plan counts it as touching until it is 1 mm up, at
/// 0.959 s; the simulated heel unloads as it rises out of its 2 mm sinkage).
#[test]
fn the_planned_load_split_is_the_simulated_one_while_both_feet_are_flat() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("load-split");
    std::fs::create_dir_all(&dir).unwrap();
    let sc = harness::LoadedScenario::from_str(
        "[control]\nstabilizer = false\n[sim]\nduration = 0.9\n",
        "split.toml",
    )
    .unwrap();
    let log = dir.join("run.mcap");
    let opts = harness::RunOptions {
        mcap: Some(log.clone()),
        summary: Some(dir.join("summary.json")),
        ..harness::RunOptions::default()
    };
    harness::run(&sc, &opts).unwrap();
    let r = harness::resolve(&sc).unwrap();
    let p = Planner::plan(&r.model, &r.gait, &r.terrain).unwrap();
    let steps = gaitlab_tests::read_steps(
        &std::fs::read(&log).unwrap(),
        harness::log::DEFAULT_EPOCH_OFFSET_NS,
    );
    let mut worst = (0.0_f64, 0.0);
    let mut right_at_end = (0.0, 0.0);
    for s in steps.iter().filter(|s| s.t >= 0.1) {
        let fz = [s.force[0].z, s.force[1].z];
        let measured = fz[1] / (fz[0] + fz[1]);
        let planned = p.quasi_static_shares(&p.sample(s.t)).unwrap()[1];
        if (measured - planned).abs() > worst.0 {
            worst = ((measured - planned).abs(), s.t);
        }
        right_at_end = (planned, measured);
    }
    println!(
        "right foot's share at 0.9 s: planned {:.3}, simulated {:.3}; largest difference {:.4} at {:.3} s",
        right_at_end.0, right_at_end.1, worst.0, worst.1
    );
    // The ZMP moves the right foot's share from 0.5 to about a third.
    assert!(right_at_end.1 < 0.36, "{right_at_end:?}");
    assert!(worst.0 < 0.02, "{worst:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
