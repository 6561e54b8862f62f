//! Hip trajectory (section IV): the hip point is the trunk's centre of mass (ERRATA "Hip
//! height"); the trunk stays upright.
//!
//! * z_h (eq. 7): periodic spline, period T_c, H_hmin at mid double support `kT_c + T_d/2`
//!   and H_hmax at mid single support `kT_c + (T_c + T_d)/2` (the transcript's
//!   `0.5 (T_c − T_d)` is not the middle of single support; see `docs/math/hip.md`).
//! * x_h (eqs. 8–9): the periodic spline of `x_h(t) − D_s t / T_c` through the three knots of
//!   eq. (8), parameters (x_sd, x_ed). Eq. (10) as printed is not used (ERRATA item 1).
//! * y_h: the same construction in y with period 2 T_c and parameters (y_sd, y_ed): at the
//!   start / end of each single support the hip is y_sd / y_ed inside the support ankle.
//! * Start and end phases: clamped splines from / to rest that join the steady splines C².

use crate::spline::{End, Spline};

/// The hip parameters searched by eq. (12).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HipParams {
    /// x_sd: x distance from the support ankle forward to the hip at the start of single
    /// support (the hip is behind the ankle), m (eq. 8).
    pub x_sd: f64,
    /// x_ed: x distance from the support ankle back to the hip at the end of single support
    /// (the hip is ahead of the ankle), m (eq. 8).
    pub x_ed: f64,
    /// y_sd: lateral distance from the support ankle inward to the hip at the start of single
    /// support, m (lateral analogue of eq. 8).
    pub y_sd: f64,
    /// y_ed: lateral distance from the support ankle inward to the hip at the end of single
    /// support, m.
    pub y_ed: f64,
    /// y_ms (not in the paper): lateral distance from the support ankle inward to the hip at
    /// the middle of single support, a third lateral knot per step, m. `None`: the paper's
    /// family, whose lateral spline has knots only at the ends of single support
    /// ([`crate::HipFamily::LateralMidKnot`], `docs/planner.md`).
    pub y_ms: Option<f64>,
}

/// Hip trajectory data of the steady phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SteadySpec {
    /// Heel-off time of a step in which the right foot swings, s.
    pub(crate) t_ref: f64,
    /// x of the rear (right) ankle at `t_ref`, m.
    pub(crate) x_rear: f64,
    pub(crate) ds: f64,
    pub(crate) tc: f64,
    pub(crate) td: f64,
    pub(crate) h_hmax: f64,
    pub(crate) h_hmin: f64,
    /// Left and right ankle y, m.
    pub(crate) y_left: f64,
    pub(crate) y_right: f64,
}

/// The periodic hip of the steady phase (eqs. 7–9 and the lateral analogue).
#[derive(Debug, Clone)]
pub(crate) struct SteadyHip {
    spec: SteadySpec,
    gx: Spline,
    gy: Spline,
    gz: Spline,
}

/// [value, first, second derivative] per axis.
pub(crate) type Motion3 = [[f64; 3]; 3];

impl SteadyHip {
    pub(crate) fn new(spec: SteadySpec, p: &HipParams) -> SteadyHip {
        let SteadySpec {
            t_ref, ds, tc, td, ..
        } = spec;
        let v = ds / tc;
        // eq. (8) minus the drift D_s t / T_c, relative to the rear ankle at t_ref.
        let gx = Spline::periodic(
            &[t_ref, t_ref + td, t_ref + tc],
            &[p.x_ed, ds - p.x_sd - v * td, p.x_ed],
        )
        .expect("T_d < T_c checked");
        let (yl, yr) = (spec.y_left, spec.y_right);
        // Lateral knots over one period (2 T_c): the ends of each single support, and with the
        // mid-knot family its middle too.
        let mid = p.y_ms.map(|y| (0.5 * (tc + td), y));
        // At most seven knots: kept inline (the search builds one hip per candidate).
        let mut kt: smallvec::SmallVec<[f64; 8]> = smallvec::smallvec![t_ref, t_ref + td];
        let mut kf: smallvec::SmallVec<[f64; 8]> = smallvec::smallvec![yr + p.y_ed, yl - p.y_sd];
        if let Some((m, y)) = mid {
            kt.push(t_ref + m);
            kf.push(yl - y);
        }
        kt.extend([t_ref + tc, t_ref + tc + td]);
        kf.extend([yl - p.y_ed, yr + p.y_sd]);
        if let Some((m, y)) = mid {
            kt.push(t_ref + tc + m);
            kf.push(yr + y);
        }
        kt.push(t_ref + 2.0 * tc);
        kf.push(yr + p.y_ed);
        let gy = Spline::periodic(&kt, &kf).expect("T_d < T_c checked");
        let gz = Spline::periodic(
            &[
                t_ref + 0.5 * td,
                t_ref + 0.5 * (tc + td),
                t_ref + tc + 0.5 * td,
            ],
            &[spec.h_hmin, spec.h_hmax, spec.h_hmin],
        )
        .expect("T_d < T_c checked");
        SteadyHip { spec, gx, gy, gz }
    }

    /// Trunk-COM motion at `t` (z without the ground offset).
    pub(crate) fn eval(&self, t: f64) -> Motion3 {
        let s = &self.spec;
        let v = s.ds / s.tc;
        let mut x = self.gx.eval(t);
        x[0] += s.x_rear + v * (t - s.t_ref);
        x[1] += v;
        [x, self.gy.eval(t), self.gz.eval(t)]
    }

    /// The x spline's second derivatives at its knots t_ref, t_ref + T_d (ERRATA item 1).
    #[cfg(test)]
    pub(crate) fn x_second_derivatives(&self) -> [f64; 2] {
        let m = self.gx.second_derivatives();
        [m[0], m[1]]
    }
}

/// Knots of one start or end spline of one axis: rest value at the outer end, rule knots
/// inside; the inner end joins the steady spline.
#[derive(Debug, Clone, Default)]
pub(crate) struct PhaseKnots {
    pub(crate) t: Vec<f64>,
    pub(crate) f: Vec<f64>,
}

/// The hip over the whole walk: start spline, steady periodic spline, end spline, plus a
/// ground-height offset on z.
#[derive(Debug, Clone)]
pub(crate) struct HipTrajectory {
    pub(crate) steady: SteadyHip,
    pub(crate) t_a: f64,
    pub(crate) t_b: f64,
    start: [Spline; 3],
    end: [Spline; 3],
    ground: Spline,
}

fn join(s: [f64; 3]) -> End {
    End::ClampedC2 {
        slope: s[1],
        accel: s[2],
    }
}

const REST: End = End::ClampedC2 {
    slope: 0.0,
    accel: 0.0,
};

/// Start splines per axis: from rest at the first knot through `knots` to the steady hip at
/// `t_a`, joined C².
fn start_splines(steady: &SteadyHip, t_a: f64, knots: &[PhaseKnots; 3]) -> [Spline; 3] {
    let pa = steady.eval(t_a);
    std::array::from_fn(|axis| {
        let k = &knots[axis];
        let mut t = k.t.clone();
        let mut f = k.f.clone();
        t.push(t_a);
        f.push(pa[axis][0]);
        Spline::new(&t, &f, REST, join(pa[axis])).expect("start knots increasing")
    })
}

/// End splines per axis: from the steady hip at `t_b`, joined C², through `knots` to rest.
fn end_splines(steady: &SteadyHip, t_b: f64, knots: &[PhaseKnots; 3]) -> [Spline; 3] {
    let pb = steady.eval(t_b);
    std::array::from_fn(|axis| {
        let k = &knots[axis];
        let mut t = vec![t_b];
        let mut f = vec![pb[axis][0]];
        t.extend(&k.t);
        f.extend(&k.f);
        Spline::new(&t, &f, join(pb[axis]), REST).expect("end knots increasing")
    })
}

impl HipTrajectory {
    /// `start[axis]`: knots from t = 0 (rest) up to but excluding `t_a`; `end[axis]`: knots
    /// after `t_b` up to the final rest. `ground`: (t, height) knots of the z offset.
    pub(crate) fn new(
        steady: SteadyHip,
        t_a: f64,
        t_b: f64,
        start: [PhaseKnots; 3],
        end: [PhaseKnots; 3],
        ground: &PhaseKnots,
    ) -> HipTrajectory {
        let ground = if ground.t.len() >= 2 {
            Spline::new(&ground.t, &ground.f, REST, REST).expect("ground knots increasing")
        } else {
            Spline::new(&[0.0, 1.0], &[0.0, 0.0], REST, REST).expect("two knots")
        };
        let start = start_splines(&steady, t_a, &start);
        let end = end_splines(&steady, t_b, &end);
        HipTrajectory {
            steady,
            t_a,
            t_b,
            start,
            end,
            ground,
        }
    }

    /// The steady hip the trajectory joins.
    pub(crate) fn steady(&self) -> &SteadyHip {
        &self.steady
    }

    /// This trajectory with other start knots (the same splines as [`HipTrajectory::new`]
    /// would build from them).
    pub(crate) fn with_start(&self, start: &[PhaseKnots; 3]) -> HipTrajectory {
        HipTrajectory {
            start: start_splines(&self.steady, self.t_a, start),
            ..self.clone()
        }
    }

    /// This trajectory with other end knots.
    pub(crate) fn with_end(&self, end: &[PhaseKnots; 3]) -> HipTrajectory {
        HipTrajectory {
            end: end_splines(&self.steady, self.t_b, end),
            ..self.clone()
        }
    }

    /// Trunk-COM position, velocity and acceleration at `t` (constant outside the walk).
    pub(crate) fn eval(&self, t: f64) -> Motion3 {
        let t_start = self.start[0].t_start();
        let t_final = self.end[0].t_end();
        let tt = t.clamp(t_start, t_final);
        let mut m = if tt < self.t_a {
            [
                self.start[0].eval(tt),
                self.start[1].eval(tt),
                self.start[2].eval(tt),
            ]
        } else if tt <= self.t_b {
            self.steady.eval(tt)
        } else {
            [
                self.end[0].eval(tt),
                self.end[1].eval(tt),
                self.end[2].eval(tt),
            ]
        };
        let g = self
            .ground
            .eval(tt.clamp(self.ground.t_start(), self.ground.t_end()));
        for k in 0..3 {
            m[2][k] += g[k];
        }
        if t != tt {
            for axis in &mut m {
                axis[1] = 0.0;
                axis[2] = 0.0;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> SteadySpec {
        SteadySpec {
            t_ref: 0.9,
            x_rear: 0.0,
            ds: 0.5,
            tc: 0.9,
            td: 0.18,
            h_hmax: 0.83,
            h_hmin: 0.82,
            y_left: 0.09,
            y_right: -0.09,
        }
    }

    #[test]
    fn errata_closed_form_second_derivatives() {
        let p = HipParams {
            x_sd: 0.10,
            x_ed: 0.12,
            y_sd: 0.03,
            y_ed: 0.03,
            y_ms: None,
        };
        let h = SteadyHip::new(spec(), &p);
        let (ds, tc, td) = (0.5, 0.9, 0.18);
        let m0 = -6.0 / tc * ((p.x_sd + p.x_ed) / (tc - td) - (ds - p.x_sd - p.x_ed) / td);
        let m = h.x_second_derivatives();
        assert!((m[0] - m0).abs() < 1e-9, "{} vs {m0}", m[0]);
        assert!((m[1] + m0).abs() < 1e-9);
    }

    #[test]
    fn a_mid_knot_on_the_paper_spline_is_the_paper_spline() {
        // The mid-knot family contains the paper's: a knot placed where the paper's spline
        // already passes gives the same periodic C² cubic (uniqueness of the interpolant).
        let s = spec();
        let mut p = HipParams {
            x_sd: 0.16,
            x_ed: 0.185,
            y_sd: 0.06,
            y_ed: 0.065,
            y_ms: None,
        };
        let paper = SteadyHip::new(s, &p);
        let y_mid = paper.eval(s.t_ref + 0.5 * (s.tc + s.td))[1][0];
        p.y_ms = Some(s.y_left - y_mid);
        let knot = SteadyHip::new(s, &p);
        for i in 0..400 {
            let t = s.t_ref + i as f64 * 2.0 * s.tc / 400.0;
            let (a, b) = (paper.eval(t)[1], knot.eval(t)[1]);
            for k in 0..3 {
                assert!(
                    (a[k] - b[k]).abs() < 1e-9,
                    "t {t} order {k}: {a:?} vs {b:?}"
                );
            }
        }
        // And another value changes it.
        p.y_ms = Some(s.y_left - y_mid + 0.01);
        let other = SteadyHip::new(s, &p);
        let t = s.t_ref + 0.5 * (s.tc + s.td);
        assert!((other.eval(t)[1][0] - (y_mid - 0.01)).abs() < 1e-12);
    }

    #[test]
    fn steady_knots_eqs_7_to_9() {
        let p = HipParams {
            x_sd: 0.08,
            x_ed: 0.11,
            y_sd: 0.02,
            y_ed: 0.035,
            y_ms: None,
        };
        let s = spec();
        let h = SteadyHip::new(s, &p);
        for k in 0..4 {
            let t = s.t_ref + k as f64 * s.tc;
            let xk = s.x_rear + k as f64 * s.ds;
            // eq. (8)
            assert!((h.eval(t)[0][0] - (xk + p.x_ed)).abs() < 1e-9);
            assert!((h.eval(t + s.td)[0][0] - (xk + s.ds - p.x_sd)).abs() < 1e-9);
            // eq. (9): periodic slope and acceleration
            let a = h.eval(t);
            let b = h.eval(t + s.tc);
            assert!((a[0][1] - b[0][1]).abs() < 1e-9 && (a[0][2] - b[0][2]).abs() < 1e-9);
            // eq. (7)
            assert!((h.eval(t + 0.5 * s.td)[2][0] - 0.82).abs() < 1e-9);
            assert!((h.eval(t + 0.5 * (s.tc + s.td))[2][0] - 0.83).abs() < 1e-9);
            // lateral: over the left foot in even steps, the right in odd ones
            let (ys, ye) = if k % 2 == 0 {
                (s.y_left - p.y_sd, s.y_left - p.y_ed)
            } else {
                (s.y_right + p.y_sd, s.y_right + p.y_ed)
            };
            assert!((h.eval(t + s.td)[1][0] - ys).abs() < 1e-9);
            assert!((h.eval(t + s.tc)[1][0] - ye).abs() < 1e-9);
        }
    }
}
