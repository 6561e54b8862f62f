//! Support polygon (convex hull of the touching points seen from above) and the signed
//! distance of a point to it, on caller-owned buffers.

use nalgebra::Vector2;

fn cross(o: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
}

/// Convex hull of `pts` (reordered in place) into `hull`, counter-clockwise, without
/// repeating the first vertex (Andrew's monotone chain). Collinear points are dropped.
/// Allocation-free when `hull` has capacity for `2·pts.len()` points.
pub(crate) fn convex_hull(pts: &mut [Vector2<f64>], hull: &mut Vec<Vector2<f64>>) {
    hull.clear();
    if pts.is_empty() {
        return;
    }
    pts.sort_unstable_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    for p in pts.iter() {
        while hull.len() >= 2 && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(*p);
    }
    let lower = hull.len() + 1;
    for p in pts.iter().rev().skip(1) {
        while hull.len() >= lower && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(*p);
    }
    if hull.len() > 1 {
        hull.pop();
    }
    // Identical points collapse to one.
    if hull.len() == 2 && (hull[0] - hull[1]).norm() == 0.0 {
        hull.pop();
    }
}

fn segment_distance(p: &Vector2<f64>, a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + t * ab)).norm()
}

/// Signed distance from `p` to the boundary of the convex polygon `hull` (counter-clockwise):
/// positive inside, negative outside. `None` for an empty polygon.
pub(crate) fn signed_distance(hull: &[Vector2<f64>], p: &Vector2<f64>) -> Option<f64> {
    match hull.len() {
        0 => None,
        1 => Some(-(p - hull[0]).norm()),
        2 => Some(-segment_distance(p, &hull[0], &hull[1])),
        n => {
            let mut inside = true;
            let mut d_in = f64::INFINITY;
            let mut d_out = f64::INFINITY;
            for i in 0..n {
                let a = &hull[i];
                let b = &hull[(i + 1) % n];
                let e = b - a;
                let s = cross(a, b, p) / e.norm();
                if s < 0.0 {
                    inside = false;
                }
                d_in = d_in.min(s);
                d_out = d_out.min(segment_distance(p, a, b));
            }
            Some(if inside { d_in } else { -d_out })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_and_margin_of_a_rectangle() {
        let mut pts = vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(2.0, 0.0),
            Vector2::new(1.0, 0.5),
            Vector2::new(2.0, 1.0),
            Vector2::new(0.0, 1.0),
        ];
        let mut hull = Vec::with_capacity(10);
        convex_hull(&mut pts, &mut hull);
        assert_eq!(hull.len(), 4);
        let d = signed_distance(&hull, &Vector2::new(1.0, 0.3)).unwrap();
        assert!((d - 0.3).abs() < 1e-12);
        let d = signed_distance(&hull, &Vector2::new(3.0, 2.0)).unwrap();
        assert!((d + 2f64.sqrt()).abs() < 1e-12);
        let d = signed_distance(&hull, &Vector2::new(1.0, -0.5)).unwrap();
        assert!((d + 0.5).abs() < 1e-12);
        assert!(signed_distance(&[], &Vector2::zeros()).is_none());
    }
}
