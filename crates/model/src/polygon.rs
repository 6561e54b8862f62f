//! Support polygon and stability margin (App. A, Fig. 12): the convex hull of the ground
//! contact points seen from above, the signed distance from the ZMP to its boundary
//! (negative outside), and a point clamped into it. The one polygon code of the workspace:
//! the planner's margin (its search objective), the simulator's measured margin and the
//! walking controller's ZMP clamp all use it. Points are world `[x, y]`, m.

/// Convex hull of 2-D points, counter-clockwise, without collinear points (Andrew's monotone
/// chain). Fewer than three distinct points give the points themselves (a point or segment).
pub fn convex_hull(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut work = Vec::new();
    let mut hull = Vec::new();
    convex_hull_into(points, &mut work, &mut hull);
    hull
}

/// [`convex_hull`] into `hull`, with `work` as the sorting buffer (both reused: no allocation
/// once they have grown).
pub fn convex_hull_into(points: &[[f64; 2]], work: &mut Vec<[f64; 2]>, hull: &mut Vec<[f64; 2]>) {
    let p = work;
    p.clear();
    p.extend_from_slice(points);
    hull.clear();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup_by(|a, b| (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
    if p.len() < 3 {
        hull.extend_from_slice(p);
        return;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let n = p.len();
    for pass in 0..2 {
        let start = hull.len();
        for idx in 0..n {
            let pt = if pass == 0 { p[idx] } else { p[n - 1 - idx] };
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], pt) <= 1e-14
            {
                hull.pop();
            }
            hull.push(pt);
        }
        hull.pop();
    }
    if hull.len() < 3 {
        // All collinear: keep the extreme points.
        hull.clear();
        hull.extend_from_slice(&[p[0], p[n - 1]]);
    }
}

fn dist_to_segment(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (a[0] + s * dx - q[0], a[1] + s * dy - q[1]);
    (ex * ex + ey * ey).sqrt()
}

/// Stability margin d_zmp: signed distance from `q` to the boundary of the convex polygon
/// `hull` (counter-clockwise, from [`convex_hull`]); positive inside, negative outside.
/// A degenerate hull (point or segment) gives minus the distance to it.
pub fn signed_margin(q: [f64; 2], hull: &[[f64; 2]]) -> f64 {
    match hull.len() {
        0 => f64::NEG_INFINITY,
        1 => -dist_to_segment(q, hull[0], hull[0]),
        2 => -dist_to_segment(q, hull[0], hull[1]),
        n => {
            let mut inside = true;
            let mut d = f64::INFINITY;
            for i in 0..n {
                let (a, b) = (hull[i], hull[(i + 1) % n]);
                let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                let len = (ex * ex + ey * ey).sqrt();
                // Left of a CCW edge = inside.
                let side = (ex * (q[1] - a[1]) - ey * (q[0] - a[0])) / len;
                if side < 0.0 {
                    inside = false;
                }
                d = d.min(dist_to_segment(q, a, b));
            }
            if inside { d } else { -d }
        }
    }
}

/// `p` moved into the convex polygon `poly` (counter-clockwise, from [`convex_hull`]) shrunk
/// by `inset`, by clipping against each edge's inward half-plane in turn, twice (exact for a
/// point outside one edge, close enough near corners). A polygon with fewer than 3 vertices
/// leaves `p` unchanged.
pub fn clamp_into(poly: &[[f64; 2]], p: [f64; 2], inset: f64) -> [f64; 2] {
    let n = poly.len();
    if n < 3 {
        return p;
    }
    let mut q = p;
    for _ in 0..2 {
        for i in 0..n {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len = (dx * dx + dy * dy).sqrt();
            if len < 1e-9 {
                continue;
            }
            // Inward normal of a counter-clockwise edge.
            let nrm = [-dy / len, dx / len];
            let s = (q[0] - a[0]) * nrm[0] + (q[1] - a[1]) * nrm[1] - inset;
            if s < 0.0 {
                q = [q[0] - s * nrm[0], q[1] - s * nrm[1]];
            }
        }
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rectangle_margin() {
        let pts = [
            [-0.1, -0.06],
            [0.13, -0.06],
            [0.13, 0.06],
            [-0.1, 0.06],
            [0.0, 0.0],
        ];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        assert!((signed_margin([0.0, 0.0], &h) - 0.06).abs() < 1e-12);
        assert!((signed_margin([0.1, 0.0], &h) - 0.03).abs() < 1e-12);
        assert!((signed_margin([0.2, 0.0], &h) + 0.07).abs() < 1e-12);
        // outside past a corner: Euclidean distance to the corner
        assert!((signed_margin([0.16, 0.1], &h) + 0.05).abs() < 1e-12);
    }

    #[test]
    fn segment_and_point() {
        let h = convex_hull(&[[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]]);
        assert_eq!(h.len(), 2);
        assert!((signed_margin([0.5, 0.2], &h) + 0.2).abs() < 1e-12);
        assert_eq!(signed_margin([0.5, 0.0], &h), 0.0);
    }

    #[test]
    fn clamp_keeps_inside_points_and_moves_outside_ones_to_the_inset_edge() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(clamp_into(&sq, [0.5, 0.5], 0.1), [0.5, 0.5]);
        let out = clamp_into(&sq, [1.5, 0.5], 0.1);
        assert!(
            (out[0] - 0.9).abs() < 1e-12 && (out[1] - 0.5).abs() < 1e-12,
            "{out:?}"
        );
        let corner = clamp_into(&sq, [-1.0, -1.0], 0.1);
        assert!((corner[0] - 0.1).abs() < 1e-12 && (corner[1] - 0.1).abs() < 1e-12);
        assert_eq!(clamp_into(&sq[..2], [5.0, 5.0], 0.1), [5.0, 5.0]);
    }

    #[test]
    fn hull_of_points_with_an_inner_and_a_collinear_one_and_margins() {
        let pts = [
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 0.5],
            [2.0, 1.0],
            [0.0, 1.0],
            [1.0, 0.0],
        ];
        let h = convex_hull(&pts);
        assert_eq!(h, [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]);
        assert!((signed_margin([1.0, 0.3], &h) - 0.3).abs() < 1e-12);
        assert!((signed_margin([3.0, 2.0], &h) + 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(signed_margin([1.0, 0.3], &[]), f64::NEG_INFINITY);
    }
}
