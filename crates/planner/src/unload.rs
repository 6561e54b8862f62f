//! How the planned load is shared among the touching sole spheres when the ground is compliant,
//! and how much load a planned lift-off takes away at once.
//!
//! The paper's ZMP (eqs. 13–14) fixes only the resultant of the ground reaction. On rigid ground
//! its split among the touching points is undetermined; on a compliant ground under a robot that
//! keeps its planned shape (stiff joint servos) it is not: the robot is one rigid body on springs,
//! the sole points sink along a plane, δ_i = d + a·x_i + b·y_i, each carries f_i = k·max(0, δ_i),
//! and the plane is the one whose forces have the planned resultant at the planned ZMP. With
//! equal springs that field depends on the geometry alone, not on k.
//!
//! A sphere that leaves the ground while its field force is f takes f away within the few
//! milliseconds it needs to rise out of its sinkage: the remaining points must take over its load
//! at once, which needs the body to tilt, and a rigid body on a compliant sole answers with its
//! rocking mode. [`WalkingPattern::liftoff_loads`] reports that load for every planned lift-off
//! (`docs/planner.md`, *Unloading at lift-off*).

use model::Side;
use model::polygon::{convex_hull, signed_margin};

use crate::body::Kin;
use crate::foot::Contact;
use crate::pattern::WalkingPattern;

/// One planned lift-off: sole spheres of one foot that stop touching the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftoffLoad {
    /// Instant of the change, s (the planner's contact change, to 1 µs).
    pub t: f64,
    /// The foot whose spheres leave.
    pub side: Side,
    /// Its contact just before and just after: `Flat → Toe` is a heel-off, `Toe → Air` a
    /// toe-off, `Flat → Air` a flat lift-off.
    pub before: Contact,
    /// See `before`.
    pub after: Contact,
    /// Share of the vertical ground reaction the leaving spheres carry just before they leave,
    /// in the quasi-static field of equal springs (module doc), in [0, 1]; `None` if the planned
    /// ZMP is then outside the touching points' hull (no compressive field exists).
    pub share: Option<f64>,
}

/// Time before a contact change at which the leaving spheres still touch, s.
const BEFORE: f64 = 1e-5;

/// Shares of the unit vertical load that equal unilateral springs at `points` carry under a rigid
/// plate whose resultant acts at `zmp` (module doc): f_i = max(0, d + a·x_i + b·y_i), Σ f_i = 1,
/// Σ f_i·(p_i − zmp) = 0. `None` when `zmp` lies outside the points' convex hull.
///
/// The plane (d, a, b) minimises the convex Φ(c) = ½ Σ max(0, φ_i·c)² − c₀ with
/// φ_i = (1, x_i − z_x, y_i − z_y), whose gradient is the force and moment residual; Newton's
/// method on the active set with a backtracking line search finds it.
pub fn field_shares(points: &[[f64; 2]], zmp: [f64; 2]) -> Option<Vec<f64>> {
    if points.is_empty() || signed_margin(zmp, &convex_hull(points)) < -1e-9 {
        return None;
    }
    let phi: Vec<[f64; 3]> = points
        .iter()
        .map(|p| [1.0, p[0] - zmp[0], p[1] - zmp[1]])
        .collect();
    let dot = |a: &[f64; 3], c: &[f64; 3]| a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
    let value = |c: &[f64; 3]| {
        phi.iter()
            .map(|p| 0.5 * dot(p, c).max(0.0).powi(2))
            .sum::<f64>()
            - c[0]
    };
    let scale: f64 = phi.iter().map(|p| p[1] * p[1] + p[2] * p[2]).sum::<f64>() + 1.0;
    let mut c = [1.0 / points.len() as f64, 0.0, 0.0];
    for _ in 0..100 {
        let mut g = [-1.0, 0.0, 0.0];
        let mut h = [[0.0; 3]; 3];
        for p in &phi {
            let f = dot(p, &c);
            if f > 0.0 {
                for i in 0..3 {
                    g[i] += f * p[i];
                    for j in 0..3 {
                        h[i][j] += p[i] * p[j];
                    }
                }
            }
        }
        if g.iter().map(|x| x * x).sum::<f64>().sqrt() < 1e-13 {
            break;
        }
        // Points on a line (a pivoting foot alone) leave the plane's slope across the line
        // free: a small regularisation picks the level one.
        for (i, row) in h.iter_mut().enumerate() {
            row[i] += 1e-12 * scale;
        }
        let step = solve3(h, [-g[0], -g[1], -g[2]])?;
        let (v0, slope) = (value(&c), g[0] * step[0] + g[1] * step[1] + g[2] * step[2]);
        let mut s = 1.0;
        loop {
            let trial = [c[0] + s * step[0], c[1] + s * step[1], c[2] + s * step[2]];
            if value(&trial) <= v0 + 1e-4 * s * slope || s < 1e-12 {
                c = trial;
                break;
            }
            s *= 0.5;
        }
    }
    let f: Vec<f64> = phi.iter().map(|p| dot(p, &c).max(0.0)).collect();
    let sum: f64 = f.iter().sum();
    (sum > 0.0).then(|| f.iter().map(|x| x / sum).collect())
}

/// Solves the 3 × 3 system `a·x = b` by Cramer's rule; `None` if it is singular.
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-300 || !d.is_finite() {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for i in 0..3 {
            m[i][k] = b[i];
        }
        *xk = det(m) / d;
    }
    Some(x)
}

impl WalkingPattern {
    /// The touching spheres' lowest points at `t` (x, y) and the contact mask; the points
    /// come in `Kin::touching`'s order, side by side and sphere by sphere, i.e. the order of
    /// the mask's set bits.
    fn touching_points(&self, kin: &Kin<'_>, t: f64) -> (Vec<[f64; 2]>, u32) {
        let feet = self.body(t).feet;
        let mut pts = Vec::new();
        let mask = kin.touching(&feet, |_, p| pts.push([p[0], p[1]]));
        (pts, mask)
    }

    /// Each foot's share (left, right) of the vertical ground reaction at the planned sample
    /// `s` in the quasi-static field of equal springs at the touching sole spheres (module
    /// doc), or `None` when the planned ZMP is outside their hull.
    pub fn quasi_static_shares(&self, s: &crate::PatternSample) -> Option<[f64; 2]> {
        let (pts, mask) = self.touching_points(&self.kin(), s.t);
        let f = field_shares(&pts, [s.zmp.x, s.zmp.y])?;
        let mut out = [0.0; 2];
        for (bit, fi) in set_bits(mask).zip(f) {
            out[bit as usize / 4] += fi;
        }
        Some(out)
    }

    /// Every planned lift-off of sole spheres in the walk, with the share of the load the
    /// leaving spheres carry just before (module doc). Landings are not listed: an arriving
    /// sphere starts from zero force.
    pub fn liftoff_loads(&self) -> Vec<LiftoffLoad> {
        let kin = self.kin();
        let changes = crate::body::contact_changes(&kin, &self.feet, 0.0, self.duration());
        let mut out = Vec::new();
        for tc in changes {
            let (pts, before) = self.touching_points(&kin, tc - BEFORE);
            let after = kin.touching(&self.body(tc + BEFORE).feet, |_, _| {});
            let leaving = before & !after;
            if leaving == 0 {
                continue;
            }
            let z = self.sample(tc - BEFORE).zmp;
            let f = field_shares(&pts, [z.x, z.y]);
            for side in Side::BOTH {
                let bits = leaving & (0xf << (4 * side.index()));
                if bits == 0 {
                    continue;
                }
                let share = f.as_ref().map(|f| {
                    set_bits(before)
                        .zip(f)
                        .filter(|(k, _)| bits & (1 << k) != 0)
                        .map(|(_, fi)| fi)
                        .sum()
                });
                let [cb, ca] = [before, after].map(|m| kin.classify(m)[side.index()]);
                out.push(LiftoffLoad {
                    t: tc,
                    side,
                    before: cb,
                    after: ca,
                    share,
                });
            }
        }
        out
    }
}

/// The indices of the set bits of a contact mask (bit 4 side + sphere), lowest first.
fn set_bits(mask: u32) -> impl Iterator<Item = u32> {
    (0..32).filter(move |k| mask & (1 << k) != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: [[f64; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];

    #[test]
    fn a_centred_load_is_shared_equally() {
        let f = field_shares(&SQUARE, [0.5, 0.5]).unwrap();
        for fi in f {
            assert!((fi - 0.25).abs() < 1e-12, "{fi}");
        }
    }

    #[test]
    fn a_plate_on_four_corners_is_the_linear_field_inside_its_kern() {
        // Four corners of a unit square, load at x = 0.6: the plane f = d + a·x carries
        // 0.5 on each column pair: rows at x = 0 and 1 carry 0.4 and 0.6.
        let f = field_shares(&SQUARE, [0.6, 0.5]).unwrap();
        assert!((f[0] + f[2] - 0.4).abs() < 1e-12 && (f[1] + f[3] - 0.6).abs() < 1e-12);
    }

    #[test]
    fn past_its_kern_the_far_points_lift_and_the_rest_balance_the_load() {
        // Three points on a line at x = 0, 1, 2 (a thin plate): a load at x = 1.8 leaves the
        // linear field (which would pull at x = 0) and is carried by x = 1 and 2 alone, or by
        // a triangle field over them; the resultant stays at 1.8 and no force pulls.
        let pts = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
        let f = field_shares(&pts, [1.8, 0.0]).unwrap();
        assert!(f.iter().all(|&x| x >= 0.0));
        assert!(f[0] < 1e-12, "{f:?}");
        let sum: f64 = f.iter().sum();
        let x: f64 = f.iter().zip(&pts).map(|(fi, p)| fi * p[0]).sum();
        assert!((sum - 1.0).abs() < 1e-12 && (x - 1.8).abs() < 1e-9, "{f:?}");
    }

    #[test]
    fn a_load_outside_the_points_has_no_compressive_field() {
        assert!(field_shares(&SQUARE, [1.2, 0.5]).is_none());
        assert!(field_shares(&[], [0.0, 0.0]).is_none());
    }
}
