//! Foot trajectories x_a(t), z_a(t), θ_a(t) (section III, eqs. 1–6) with exact geometry on
//! sloped footholds.
//!
//! One swing of a foot starts with heel-off at `t0 = kT_c` and ends flat at `(k+1)T_c + T_d`.
//! Knots (eqs. 1–3, level ground): `kT_c` flat on the start foothold; `kT_c + T_d` toe-off at
//! angle q_b about the toe edge; `kT_c + T_m` apex (start + L_ao, H_ao); `(k+1)T_c` heel strike
//! at angle q_f about the heel edge; `(k+1)T_c + T_d` flat on the end foothold. On a slope q_g
//! the flat poses lie on the plane (θ_a = q_g) and the pivot poses are the rigid rotations of
//! the flat foot about its toe / heel edge by q_b / q_f, which reduce to eqs. (2)–(3) on level
//! ground. θ_a is positive toe-up (the figures' sign); the URDF pitch is −θ_a.

use crate::params::{ApexHeight, FootAngle, FootEnds, PivotMode};
use crate::spline::{End, Spline};

/// Which part of a foot touches the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// Whole sole on the ground.
    Flat,
    /// Pivoting on the heel edge (heel strike to flat).
    Heel,
    /// Pivoting on the toe edge (heel-off to toe-off).
    Toe,
    /// Swinging.
    Air,
}

/// Rotation of a sagittal vector (x, z) by the paper's foot angle θ (toe up).
pub(crate) fn rot(theta: f64, p: [f64; 2]) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [p[0] * c - p[1] * s, p[0] * s + p[1] * c]
}

/// Sole dimensions in the paper's terms (Fig. 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Sole {
    /// l_an, m: ankle height above the lowest point of the sole.
    pub(crate) l_an: f64,
    /// l_ab, m: ankle to the heel edge along x.
    pub(crate) l_ab: f64,
    /// l_af, m: ankle to the toe edge along x.
    pub(crate) l_af: f64,
    /// Radius of the rounded toe and heel edges, m (the contact spheres; 0 for a sharp edge).
    pub(crate) edge_radius: f64,
}

impl Sole {
    /// The toe pivot in the foot frame (x, z): the centre of the toe edge's rounding. A foot
    /// turning about it keeps its toe touching the ground at the same depth; turning about the
    /// lowest point instead would push a sphere of radius r into the ground by
    /// r (1 − cos θ), 9 mm at q_b = −1 rad for r = 2 cm. For r = 0 it is the paper's edge.
    pub(crate) fn toe(&self) -> [f64; 2] {
        [self.l_af, -(self.l_an - self.edge_radius)]
    }
    /// The heel pivot in the foot frame (x, z), as [`Sole::toe`].
    pub(crate) fn heel(&self) -> [f64; 2] {
        [-self.l_ab, -(self.l_an - self.edge_radius)]
    }
}

/// A foothold: where a foot stands flat, and the ground plane under it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Foothold {
    /// Ankle x, m (kD_s in eq. 2).
    pub(crate) x: f64,
    /// Ankle y (constant per foot), m.
    pub(crate) y: f64,
    /// Ground height h_g at the ankle's x, m (eq. 3).
    pub(crate) ground_z: f64,
    /// Ground angle q_g, rad (eq. 1; positive rises toward +x).
    pub(crate) slope: f64,
}

impl Foothold {
    /// Ankle (x, z) of the foot lying flat on the ground plane with the ankle at `self.x`.
    pub(crate) fn flat_ankle(&self, sole: &Sole) -> [f64; 2] {
        let q = self.slope;
        // Sole centre below the ankle along the foot normal; it lies on the plane.
        let xs = self.x + sole.l_an * q.sin();
        let zs = self.ground_z + q.tan() * (xs - self.x);
        [self.x, zs + sole.l_an * q.cos()]
    }
}

/// Foot parameters shared by all swings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FootParams {
    pub(crate) tc: f64,
    pub(crate) td: f64,
    pub(crate) tm: f64,
    pub(crate) q_b: f64,
    pub(crate) q_f: f64,
    /// L_ao of a full step (2 D_s long).
    pub(crate) l_ao: f64,
    pub(crate) full_stride: f64,
    pub(crate) h_ao: f64,
    pub(crate) apex: ApexHeight,
    pub(crate) pivot: PivotMode,
    pub(crate) foot_angle: FootAngle,
    pub(crate) ends: FootEnds,
    pub(crate) sole: Sole,
}

/// Sagittal state of a foot: ankle (x, z) and θ_a with their first two derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FootState {
    /// [x, ẋ, ẍ] of the ankle.
    pub(crate) x: [f64; 3],
    /// [z, ż, z̈] of the ankle.
    pub(crate) z: [f64; 3],
    /// [θ, θ̇, θ̈], paper sign.
    pub(crate) theta: [f64; 3],
    /// Ankle y, m.
    pub(crate) y: f64,
    /// Contact state.
    pub(crate) contact: Contact,
    /// Ground angle under the foot (start foothold until landing, then end foothold).
    pub(crate) ground_slope: f64,
}

/// One swing: splines of x_a, z_a, θ_a between two footholds.
#[derive(Debug, Clone)]
pub(crate) struct Swing {
    /// Heel-off time kT_c, s.
    pub(crate) t0: f64,
    pub(crate) from: Foothold,
    pub(crate) to: Foothold,
    /// Knot times of eqs. (1)–(3).
    pub(crate) knots: [f64; 5],
    /// Knot values (x, z, θ) at the five knots; θ at the apex is not a constraint (NaN).
    pub(crate) values: [[f64; 3]; 5],
    x: Spline,
    z: Spline,
    theta: Spline,
    pivot: PivotMode,
    sole: Sole,
    toe0: [f64; 2],
    heel4: [f64; 2],
}

fn rigid_about(pivot: [f64; 2], lever: [f64; 2], th: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    // ankle = pivot − R(θ) lever; d/dt R(θ) p = θ̇ R'(θ) p, R'(θ) p = R(θ + π/2) p, R'' = −R.
    let r = rot(th[0], lever);
    let r1 = rot(th[0] + std::f64::consts::FRAC_PI_2, lever);
    let x = [
        pivot[0] - r[0],
        -th[1] * r1[0],
        -(th[2] * r1[0] - th[1] * th[1] * r[0]),
    ];
    let z = [
        pivot[1] - r[1],
        -th[1] * r1[1],
        -(th[2] * r1[1] - th[1] * th[1] * r[1]),
    ];
    (x, z)
}

impl Swing {
    /// Builds the swing that lifts the heel at `t0` and lies flat on `to` at `t0 + T_c + T_d`.
    pub(crate) fn new(p: &FootParams, t0: f64, from: Foothold, to: Foothold) -> Swing {
        let sole = p.sole;
        let a0 = from.flat_ankle(&sole);
        let a4 = to.flat_ankle(&sole);
        // A half step (from or to feet together) has its stride, its apex x (below) and its
        // toe-off angle scaled by its length: a push-off from standstill needs no full q_b,
        // and at q_b = −1 rad the full angle would swing the first foot through the ankle
        // roll / hip yaw singularity (docs/planner.md, "Half steps").
        let scale = ((to.x - from.x) / p.full_stride).clamp(0.0, 1.0);
        let th0 = from.slope;
        let th1 = from.slope + p.q_b * scale;
        let th3 = to.slope + p.q_f;
        let th4 = to.slope;
        let toe0 = {
            let r = rot(th0, sole.toe());
            [a0[0] + r[0], a0[1] + r[1]]
        };
        let heel4 = {
            let r = rot(th4, sole.heel());
            [a4[0] + r[0], a4[1] + r[1]]
        };
        let a1 = {
            let r = rot(th1, sole.toe());
            [toe0[0] - r[0], toe0[1] - r[1]]
        };
        let a3 = {
            let r = rot(th3, sole.heel());
            [heel4[0] - r[0], heel4[1] - r[1]]
        };
        let lift = match p.apex {
            ApexHeight::Ankle => p.h_ao,
            ApexHeight::SoleClearance => sole.l_an + p.h_ao,
        };
        let apex = [
            from.x + p.l_ao * scale,
            from.ground_z.max(to.ground_z) + lift,
        ];
        let knots = [t0, t0 + p.td, t0 + p.tm, t0 + p.tc, t0 + p.tc + p.td];
        let values = [
            [a0[0], a0[1], th0],
            [a1[0], a1[1], th1],
            [apex[0], apex[1], f64::NAN],
            [a3[0], a3[1], th3],
            [a4[0], a4[1], th4],
        ];
        let end = match p.ends {
            FootEnds::Clamped => End::Clamped(0.0),
            FootEnds::ClampedC2 => End::ClampedC2 {
                slope: 0.0,
                accel: 0.0,
            },
        };
        let theta = match p.foot_angle {
            FootAngle::Paper => Spline::new(
                &[knots[0], knots[1], knots[3], knots[4]],
                &[th0, th1, th3, th4],
                end,
                end,
            ),
            FootAngle::ApexKnot => {
                let f = (knots[2] - knots[1]) / (knots[3] - knots[1]);
                Spline::new(
                    &knots,
                    &[th0, th1, th1 + f * (th3 - th1), th3, th4],
                    end,
                    end,
                )
            }
        }
        .expect("foot knots are increasing (checked by the planner)");
        let (x, z) = match p.pivot {
            PivotMode::Splined => {
                let xs: Vec<f64> = values.iter().map(|v| v[0]).collect();
                let zs: Vec<f64> = values.iter().map(|v| v[1]).collect();
                (
                    Spline::new(&knots, &xs, end, end).expect("increasing knots"),
                    Spline::new(&knots, &zs, end, end).expect("increasing knots"),
                )
            }
            PivotMode::FixedPivot => {
                // The swing part joins the rigid pivot motions C¹ at toe-off and heel strike.
                let (x1, z1) = rigid_about(toe0, sole.toe(), theta.eval(knots[1]));
                let (x3, z3) = rigid_about(heel4, sole.heel(), theta.eval(knots[3]));
                let tt = [knots[1], knots[2], knots[3]];
                let xs = [a1[0], apex[0], a3[0]];
                let zs = [a1[1], apex[1], a3[1]];
                let c1 = |s: [f64; 3]| End::Clamped(s[1]);
                (
                    Spline::new(&tt, &xs, c1(x1), c1(x3)).expect("increasing knots"),
                    Spline::new(&tt, &zs, c1(z1), c1(z3)).expect("increasing knots"),
                )
            }
        };
        Swing {
            t0,
            from,
            to,
            knots,
            values,
            x,
            z,
            theta,
            pivot: p.pivot,
            sole,
            toe0,
            heel4,
        }
    }

    /// Time the foot lies flat again, s.
    pub(crate) fn t_end(&self) -> f64 {
        self.knots[4]
    }

    /// State at `t` in `[t0, t_end]`.
    pub(crate) fn eval(&self, t: f64) -> FootState {
        let th = self.theta.eval(t);
        let k = &self.knots;
        let (x, z) = match self.pivot {
            PivotMode::FixedPivot if t <= k[1] => rigid_about(self.toe0, self.sole.toe(), th),
            PivotMode::FixedPivot if t >= k[3] => rigid_about(self.heel4, self.sole.heel(), th),
            _ => (self.x.eval(t), self.z.eval(t)),
        };
        let contact = self.contact(t);
        let ground_slope = if t < k[3] {
            self.from.slope
        } else {
            self.to.slope
        };
        FootState {
            x,
            z,
            theta: th,
            y: self.from.y,
            contact,
            ground_slope,
        }
    }

    /// The planned contact `eval(t).contact`: flat until heel-off, on the toe until toe-off, in
    /// the air, on the heel from heel strike, flat from the foot's landing.
    fn contact(&self, t: f64) -> Contact {
        let k = &self.knots;
        if t <= k[0] {
            Contact::Flat
        } else if t <= k[1] {
            Contact::Toe
        } else if t < k[3] {
            Contact::Air
        } else if t < k[4] {
            Contact::Heel
        } else {
            Contact::Flat
        }
    }

    /// The ankle height `eval(t).z[0]`, without the rest of the state.
    fn height(&self, t: f64) -> f64 {
        let k = &self.knots;
        match self.pivot {
            PivotMode::FixedPivot if t <= k[1] || t >= k[3] => self.eval(t).z[0],
            _ => self.z.eval(t)[0],
        }
    }

    /// Sagittal (x, z) position at `t` of the sole point `lever` (foot frame, from the ankle):
    /// the toe or heel edge's sphere centre.
    fn edge_at(&self, t: f64, lever: [f64; 2]) -> [f64; 2] {
        let s = self.eval(t);
        let r = rot(s.theta[0], lever);
        [s.x[0] + r[0], s.z[0] + r[1]]
    }

    /// Largest distance the toe edge moves from its flat position during toe-off, and the
    /// heel edge from its final position during heel strike, m (sampled at 1000 points).
    pub(crate) fn pivot_drift(&self) -> (f64, f64) {
        let edge = |t, lever| self.edge_at(t, lever);
        let k = self.knots;
        let n = 1000;
        let (mut toe, mut heel) = (0.0f64, 0.0f64);
        for i in 0..=n {
            let f = i as f64 / n as f64;
            let p = edge(k[0] + f * (k[1] - k[0]), self.sole.toe());
            toe = toe.max(((p[0] - self.toe0[0]).powi(2) + (p[1] - self.toe0[1]).powi(2)).sqrt());
            let q = edge(k[3] + f * (k[4] - k[3]), self.sole.heel());
            heel =
                heel.max(((q[0] - self.heel4[0]).powi(2) + (q[1] - self.heel4[1]).powi(2)).sqrt());
        }
        (toe, heel)
    }

    /// Deepest the pivoting edge is planned below its foothold plane: the toe edge from
    /// heel-off to toe-off (kT_c to kT_c + T_d, eqs. 1–3), the heel edge from heel strike to
    /// flat ((k+1)T_c to (k+1)T_c + T_d). Returns (depth m, time s, `true` for the toe), sampled
    /// at 1001 instants per pivot; the depth is the edge sphere centre's distance below its
    /// resting place along the normal of the foothold's ground angle q_g (eq. 1): 0 up to
    /// rounding with [`PivotMode::FixedPivot`], positive where the paper's independent splines
    /// press the edge in.
    pub(crate) fn pivot_dig(&self) -> (f64, f64, bool) {
        let k = self.knots;
        let n = 1000;
        let mut best = (f64::NEG_INFINITY, k[0], true);
        for (rest, lever, slope, t0, t1, toe) in [
            (
                self.toe0,
                self.sole.toe(),
                self.from.slope,
                k[0],
                k[1],
                true,
            ),
            (
                self.heel4,
                self.sole.heel(),
                self.to.slope,
                k[3],
                k[4],
                false,
            ),
        ] {
            // Upward unit normal of a foothold whose ground angle q_g = `slope` rises toward +x.
            let normal = [-slope.sin(), slope.cos()];
            for i in 0..=n {
                let t = t0 + (t1 - t0) * i as f64 / n as f64;
                let edge = self.edge_at(t, lever);
                let depth = normal[0] * (rest[0] - edge[0]) + normal[1] * (rest[1] - edge[1]);
                if depth > best.0 {
                    best = (depth, t, toe);
                }
            }
        }
        best
    }

    /// Highest ankle height during the swing above the higher foothold ground, m (sampled).
    pub(crate) fn peak_height(&self) -> f64 {
        let k = self.knots;
        let n = 2000;
        let mut best = f64::NEG_INFINITY;
        for i in 0..=n {
            let t = k[0] + (k[4] - k[0]) * i as f64 / n as f64;
            best = best.max(self.height(t));
        }
        best - self.from.ground_z.max(self.to.ground_z)
    }
}

/// The whole trajectory of one foot: an initial foothold and its swings in time order.
#[derive(Debug, Clone)]
pub(crate) struct FootTrajectory {
    pub(crate) start: Foothold,
    pub(crate) swings: Vec<Swing>,
    sole: Sole,
}

impl FootTrajectory {
    pub(crate) fn new(start: Foothold, swings: Vec<Swing>, sole: Sole) -> Self {
        FootTrajectory {
            start,
            swings,
            sole,
        }
    }

    fn stationary(&self, f: &Foothold) -> FootState {
        let a = f.flat_ankle(&self.sole);
        FootState {
            x: [a[0], 0.0, 0.0],
            z: [a[1], 0.0, 0.0],
            theta: [f.slope, 0.0, 0.0],
            y: f.y,
            contact: Contact::Flat,
            ground_slope: f.slope,
        }
    }

    /// `eval(t).contact`, without evaluating the splines.
    pub(crate) fn contact_at(&self, t: f64) -> Contact {
        for s in &self.swings {
            if t < s.t0 {
                break;
            }
            if t <= s.t_end() {
                return s.contact(t);
            }
        }
        Contact::Flat
    }

    /// State at any time (stationary outside the swings).
    pub(crate) fn eval(&self, t: f64) -> FootState {
        let mut hold = &self.start;
        for s in &self.swings {
            if t < s.t0 {
                break;
            }
            if t <= s.t_end() {
                return s.eval(t);
            }
            hold = &s.to;
        }
        self.stationary(hold)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn fig5_params(pivot: PivotMode, ends: FootEnds) -> FootParams {
        FootParams {
            tc: 0.9,
            td: 0.18,
            tm: 0.36,
            q_b: -0.2,
            q_f: 0.2,
            l_ao: 0.25,
            full_stride: 1.0,
            h_ao: 0.16,
            apex: ApexHeight::Ankle,
            pivot,
            foot_angle: FootAngle::Paper,
            ends,
            sole: Sole {
                l_an: 0.10,
                l_ab: 0.10,
                l_af: 0.13,
                edge_radius: 0.0,
            },
        }
    }

    fn level(x: f64) -> Foothold {
        Foothold {
            x,
            y: -0.09,
            ground_z: 0.0,
            slope: 0.0,
        }
    }

    #[test]
    fn level_knots_are_eqs_1_to_3() {
        for ends in [FootEnds::Clamped, FootEnds::ClampedC2] {
            for pivot in [PivotMode::Splined, PivotMode::FixedPivot] {
                let p = fig5_params(pivot, ends);
                let k = 2.0;
                let ds = 0.5;
                let s = Swing::new(&p, k * 0.9, level(k * ds), level((k + 2.0) * ds));
                let (lan, lab, laf) = (0.10, 0.10, 0.13);
                let (qb, qf) = (0.2f64, 0.2f64); // magnitudes in the paper's eq. (2)-(3) form
                let x = [
                    k * ds,
                    k * ds + lan * qb.sin() + laf * (1.0 - qb.cos()),
                    k * ds + 0.25,
                    (k + 2.0) * ds - lan * qf.sin() - lab * (1.0 - qf.cos()),
                    (k + 2.0) * ds,
                ];
                let z = [
                    lan,
                    laf * qb.sin() + lan * qb.cos(),
                    0.16,
                    lab * qf.sin() + lan * qf.cos(),
                    lan,
                ];
                let th = [0.0, -0.2, f64::NAN, 0.2, 0.0];
                for i in 0..5 {
                    let st = s.eval(s.knots[i]);
                    assert!((st.x[0] - x[i]).abs() < 1e-9, "{pivot:?} x knot {i}");
                    assert!((st.z[0] - z[i]).abs() < 1e-9, "{pivot:?} z knot {i}");
                    if !th[i].is_nan() {
                        assert!((st.theta[0] - th[i]).abs() < 1e-9);
                    }
                }
                // eqs. (4)–(6): zero velocity where the foot is flat.
                for t in [s.knots[0], s.knots[4]] {
                    let st = s.eval(t);
                    assert!(st.x[1].abs() < 1e-9 && st.z[1].abs() < 1e-9);
                    assert!(st.theta[1].abs() < 1e-9);
                    if ends == FootEnds::ClampedC2 {
                        assert!(st.x[2].abs() < 1e-7 && st.z[2].abs() < 1e-7);
                        assert!(st.theta[2].abs() < 1e-7);
                    }
                }
            }
        }
    }

    #[test]
    fn q_b_minus_one_lifts_the_heel() {
        let mut p = fig5_params(PivotMode::Splined, FootEnds::ClampedC2);
        p.q_b = -1.0;
        let s = Swing::new(&p, 0.0, level(0.0), level(1.0));
        let st = s.eval(p.td);
        let heel = rot(st.theta[0], p.sole.heel());
        let toe = rot(st.theta[0], p.sole.toe());
        let heel_z = st.z[0] + heel[1];
        let toe_z = st.z[0] + toe[1];
        assert!(heel_z > 0.18, "heel at {heel_z}");
        assert!(toe_z.abs() < 1e-9, "toe at {toe_z}");
    }

    #[test]
    fn a_rounded_toe_turns_about_its_centre_and_stays_on_the_ground() {
        let mut p = fig5_params(PivotMode::FixedPivot, FootEnds::ClampedC2);
        p.q_b = -1.0;
        p.sole.edge_radius = 0.02;
        let s = Swing::new(&p, 0.0, level(0.0), level(1.0));
        for i in 0..=100 {
            let t = p.td * f64::from(i) / 100.0;
            let st = s.eval(t);
            // The toe sphere's centre, and its lowest point r below it.
            let c = rot(st.theta[0], p.sole.toe());
            let lowest = st.z[0] + c[1] - p.sole.edge_radius;
            assert!(
                lowest.abs() < 1e-12,
                "toe sphere {lowest} m off the ground at {t}"
            );
        }
        assert!((s.eval(p.td).theta[0] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_apex_knot_stops_the_foot_angle_overshooting_at_a_large_toe_off() {
        let mut p = fig5_params(PivotMode::Splined, FootEnds::ClampedC2);
        p.q_b = -1.0;
        let lowest = |p: &FootParams| {
            let s = Swing::new(p, 0.0, level(0.0), level(1.0));
            (0..=1000)
                .map(|i| s.eval((p.tc + p.td) * f64::from(i) / 1000.0).theta[0])
                .fold(f64::INFINITY, f64::min)
        };
        let paper = lowest(&p);
        p.foot_angle = FootAngle::ApexKnot;
        let apex = lowest(&p);
        // Eq. (1)'s four knots swing the foot 0.7 rad past q_b (98° toe down); the apex knot
        // keeps it within 0.2 rad of q_b.
        assert!(paper < -1.6, "paper {paper}");
        assert!(apex > -1.2, "apex knot {apex}");
    }

    #[test]
    fn a_half_step_pushes_off_with_half_the_toe_off_angle() {
        let mut p = fig5_params(PivotMode::Splined, FootEnds::ClampedC2);
        p.q_b = -1.0;
        let half = Swing::new(&p, 0.0, level(0.0), level(0.5));
        assert!((half.eval(p.td).theta[0] + 0.5).abs() < 1e-12);
        let full = Swing::new(&p, 0.0, level(0.0), level(1.0));
        assert!((full.eval(p.td).theta[0] + 1.0).abs() < 1e-12);
    }

    #[test]
    fn sole_clearance_apex() {
        let mut p = fig5_params(PivotMode::Splined, FootEnds::ClampedC2);
        p.apex = ApexHeight::SoleClearance;
        p.h_ao = 0.08;
        let s = Swing::new(&p, 0.0, level(0.0), level(1.0));
        assert!((s.eval(p.tm).z[0] - 0.18).abs() < 1e-12);
        // The spline overshoots its apex knot a little (the peak is not H_ao).
        let peak = s.peak_height();
        assert!((0.18..0.21).contains(&peak), "peak {peak}");
    }

    #[test]
    fn fixed_pivot_keeps_the_edges_still() {
        let p = fig5_params(PivotMode::FixedPivot, FootEnds::ClampedC2);
        let s = Swing::new(&p, 0.0, level(0.0), level(1.0));
        let (toe, heel) = s.pivot_drift();
        assert!(toe < 1e-12 && heel < 1e-12, "{toe} {heel}");
    }
}
