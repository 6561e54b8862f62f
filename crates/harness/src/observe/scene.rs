//! The log's static 3-D scene, drawn once at sim time 0 as point clouds that both Foxglove's
//! 3-D panel and Rerun's 3-D view draw (`sensor_msgs/msg/PointCloud2`; Rerun 0.41 draws no
//! marker or scene-update message from an MCAP, docs/logging.md): the ground under the walk,
//! the planned footholds and the planned paths of the trunk's and the whole body's mass
//! centres.

use model::{RobotModel, Side, Terrain};
use nalgebra::Point3;
use planner::{Contact, WalkingPattern};

use crate::log::Topic;

/// Spacing of the terrain's grid of points, m.
const TERRAIN_STEP: f64 = 0.025;
/// Margin of the terrain grid around the footholds, m.
const TERRAIN_MARGIN: f64 = 0.4;
/// Spacing of the points on a foothold's outline, m.
const OUTLINE_STEP: f64 = 0.01;
/// Rate of the sampled plan, Hz.
const PLAN_RATE: f64 = 100.0;
/// Rate of the trunk path's points, Hz.
const PATH_RATE: f64 = 50.0;

/// The scene of a run: (topic, points in `world`, m) for `/viz/terrain`, `/viz/footholds`,
/// `/viz/trunk_path` and `/viz/com_path`.
pub(crate) fn scene(
    model: &RobotModel,
    pattern: &WalkingPattern,
    terrain: &Terrain,
) -> Vec<(Topic, Vec<[f64; 3]>)> {
    // Footholds: each foot's frame when its whole sole first rests on the ground in a stance.
    let mut holds = Vec::new();
    let mut flat_before = [false; 2];
    for s in pattern.iter(PLAN_RATE) {
        for side in Side::BOTH {
            let k = side.index();
            let flat = s.feet[k].contact == Contact::Flat;
            if flat && !flat_before[k] {
                holds.push((side, s.feet[k].world_from_foot));
            }
            flat_before[k] = flat;
        }
    }
    let mut outlines = Vec::new();
    for (side, pose) in &holds {
        let g = &model.soles[side.index()];
        let (x0, x1) = (-g.l_ab, g.l_af);
        let (y0, y1) = (g.y_center - g.half_width, g.y_center + g.half_width);
        let corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)];
        for w in corners.windows(2) {
            let ((ax, ay), (bx, by)) = (w[0], w[1]);
            let n = (((bx - ax).hypot(by - ay)) / OUTLINE_STEP).ceil().max(1.0) as usize;
            for i in 0..n {
                let u = i as f64 / n as f64;
                let p = pose * Point3::new(ax + u * (bx - ax), ay + u * (by - ay), -g.l_an);
                outlines.push([p.x, p.y, p.z]);
            }
        }
    }
    // The ground: a grid over the footholds' extent and a margin, on the terrain's surface.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (_, pose) in &holds {
        let t = pose.translation.vector;
        lo = [lo[0].min(t.x), lo[1].min(t.y)];
        hi = [hi[0].max(t.x), hi[1].max(t.y)];
    }
    let mut ground = Vec::new();
    if lo[0].is_finite() {
        let nx = ((hi[0] - lo[0] + 2.0 * TERRAIN_MARGIN) / TERRAIN_STEP).ceil() as usize;
        let ny = ((hi[1] - lo[1] + 2.0 * TERRAIN_MARGIN) / TERRAIN_STEP).ceil() as usize;
        for i in 0..=nx {
            for j in 0..=ny {
                let x = lo[0] - TERRAIN_MARGIN + i as f64 * TERRAIN_STEP;
                let y = lo[1] - TERRAIN_MARGIN + j as f64 * TERRAIN_STEP;
                ground.push([x, y, terrain.height(x, y)]);
            }
        }
    }
    let (mut path, mut com_path) = (Vec::new(), Vec::new());
    for s in pattern.iter(PATH_RATE) {
        path.push([s.hip.x, s.hip.y, s.hip.z]);
        let c = model.center_of_mass(&model.forward_kinematics(&s.world_from_trunk, &s.q));
        com_path.push([c.x, c.y, c.z]);
    }
    vec![
        (Topic::VizTerrain, ground),
        (Topic::VizFootholds, outlines),
        (Topic::VizTrunkPath, path),
        (Topic::VizComPath, com_path),
    ]
}
