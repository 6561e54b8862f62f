//! The three phases of a walk (section IV): start from standing still, steady steps, end back
//! to standing still; footholds, step times and the hip's start / end splines.
//!
//! Step k (0-based) starts at `t_k = stand_time + k T_c` with the heel-off of its swing foot:
//! the right foot in even steps, the left in odd ones (the paper's Fig. 2 timing: right heel-off
//! at kT_c, the left foot the same delayed by T_c). The walk lasts `2 stand_time + K T_c`.
//!
//! * [`Stance::FeetTogether`]: both ankles at x = 0. Step 0 is a half step of the right foot to
//!   D_s; steps 1 … K−2 are steady (the foot goes from (k−1) D_s to (k+1) D_s); step K−1 is a
//!   half step that brings the feet together at (K−1) D_s.
//! * [`Stance::FeetApart`]: right ankle at 0, left at D_s; every step is steady (k D_s to
//!   (k+2) D_s) and the walk ends with the feet D_s apart.

use model::{RobotModel, Side, Terrain};

use crate::foot::{FootParams, FootTrajectory, Foothold, Sole, Swing};
use crate::hip::{HipParams, HipTrajectory, PhaseKnots, SteadyHip, SteadySpec};
use crate::params::{GaitParams, Stance};

/// Which phase of the walk an instant belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// From standing still to the steady gait.
    Start,
    /// The periodic steady gait (eqs. 8–9).
    Steady,
    /// From the steady gait back to standing still.
    End,
}

/// Free knot values of the start and end hip splines (the paper leaves them open), tuned
/// for the largest margin of each phase after the steady search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PhaseShape {
    /// Offset of the start rest x from its default, m.
    pub(crate) start_rest_dx: f64,
    /// Hip x relative to the stance ankle at each single-support start of the start phase, m.
    pub(crate) start_ss_x: f64,
    /// Hip y inside the stance ankle at each single-support start of the start phase, m.
    pub(crate) start_ss_y: f64,
    /// Hip x relative to the stance ankle at each single-support start of the end phase, m.
    pub(crate) end_ss_x: f64,
    /// Hip y inside the stance ankle at each single-support start of the end phase, m.
    pub(crate) end_ss_y: f64,
    /// Hip y inside the stance ankle at each single-support end of the end phase, m.
    pub(crate) end_se_y: f64,
    /// Offset of the end rest x from its default, m.
    pub(crate) end_rest_dx: f64,
    /// Hip y inside the stance ankle at each mid single support of the end phase, m (only the
    /// mid-knot family, [`HipParams::y_ms`], has this knot).
    pub(crate) end_ms_y: f64,
}

impl PhaseShape {
    /// Starting values: over the stance ankle and half of y_sd inside it when starting, the
    /// steady eq. (8) values when ending.
    pub(crate) fn initial(p: &HipParams) -> Self {
        PhaseShape {
            start_rest_dx: 0.0,
            start_ss_x: 0.0,
            start_ss_y: 0.5 * p.y_sd,
            end_ss_x: -p.x_sd,
            end_ss_y: p.y_sd,
            end_se_y: p.y_sd,
            end_rest_dx: 0.0,
            end_ms_y: p.y_ms.unwrap_or(0.0),
        }
    }

    /// The start-phase values as a vector (for the tuner).
    pub(crate) fn start_vec(&self) -> [f64; 3] {
        [self.start_rest_dx, self.start_ss_x, self.start_ss_y]
    }

    /// The end-phase values as a vector.
    pub(crate) fn end_vec(&self) -> [f64; 4] {
        [
            self.end_ss_x,
            self.end_ss_y,
            self.end_se_y,
            self.end_rest_dx,
        ]
    }

    pub(crate) fn with_start(mut self, v: &[f64]) -> Self {
        self.start_rest_dx = v[0];
        self.start_ss_x = v[1];
        self.start_ss_y = v[2];
        self
    }

    /// The end-phase values of the mid-knot family (the four of [`PhaseShape::end_vec`] and
    /// `end_ms_y`).
    pub(crate) fn end_vec_mid_knot(&self) -> [f64; 5] {
        let v = self.end_vec();
        [v[0], v[1], v[2], v[3], self.end_ms_y]
    }

    /// Sets the end-phase values from [`PhaseShape::end_vec`] or
    /// [`PhaseShape::end_vec_mid_knot`].
    pub(crate) fn with_end(mut self, v: &[f64]) -> Self {
        self.end_ss_x = v[0];
        self.end_ss_y = v[1];
        self.end_se_y = v[2];
        self.end_rest_dx = v[3];
        if let Some(&y) = v.get(4) {
            self.end_ms_y = y;
        }
        self
    }
}

/// One planned swing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepPlan {
    pub(crate) side: Side,
    pub(crate) t0: f64,
    pub(crate) from: Foothold,
    pub(crate) to: Foothold,
}

/// Step times, footholds and phase boundaries.
#[derive(Debug, Clone)]
pub(crate) struct Timeline {
    pub(crate) gait: GaitParams,
    pub(crate) steps: Vec<StepPlan>,
    pub(crate) start_hold: [Foothold; 2],
    pub(crate) end_hold: [Foothold; 2],
    /// First steady step, and one past the last.
    pub(crate) steady: (usize, usize),
    pub(crate) t_a: f64,
    pub(crate) t_b: f64,
    pub(crate) t_end: f64,
    pub(crate) sole: Sole,
    pub(crate) foot: FootParams,
    /// Right-swing step time and rear ankle x of the steady formula.
    pub(crate) t_ref: f64,
    pub(crate) x_rear_ref: f64,
}

fn hold(terrain: &Terrain, x: f64, y: f64) -> Foothold {
    let s = terrain.surface(x, y);
    Foothold {
        x,
        y,
        ground_z: s.z,
        slope: s.slope,
    }
}

impl Timeline {
    pub(crate) fn new(model: &RobotModel, g: &GaitParams, terrain: &Terrain) -> Timeline {
        let sg = model.soles[Side::Right.index()];
        let sole = Sole {
            l_an: sg.l_an,
            l_ab: sg.l_ab,
            l_af: sg.l_af,
            edge_radius: sg.edge_radius,
        };
        let y = |s: Side| match s {
            Side::Left => 0.5 * g.step_width,
            Side::Right => -0.5 * g.step_width,
        };
        let k_total = g.steps;
        let (x0, steady) = match g.start_stance {
            Stance::FeetTogether => ([0.0, 0.0], (1, k_total - 1)),
            Stance::FeetApart => ([g.ds, 0.0], (0, k_total)),
        };
        let start_hold = [
            hold(terrain, x0[0], y(Side::Left)),
            hold(terrain, x0[1], y(Side::Right)),
        ];
        let mut cur = start_hold;
        let mut steps = Vec::with_capacity(k_total);
        for k in 0..k_total {
            let side = if k % 2 == 0 { Side::Right } else { Side::Left };
            let kk = k as f64;
            let to_x = match g.start_stance {
                Stance::FeetTogether if k + 1 == k_total => cur[side.other().index()].x,
                Stance::FeetTogether => (kk + 1.0) * g.ds,
                Stance::FeetApart => (kk + 2.0) * g.ds,
            };
            let from = cur[side.index()];
            let to = hold(terrain, to_x, y(side));
            steps.push(StepPlan {
                side,
                t0: g.stand_time + kk * g.tc,
                from,
                to,
            });
            cur[side.index()] = to;
        }
        let t_k = |k: usize| g.stand_time + k as f64 * g.tc;
        let foot = FootParams {
            tc: g.tc,
            td: g.td,
            tm: g.tm,
            q_b: g.q_b,
            q_f: g.q_f,
            l_ao: g.l_ao,
            full_stride: 2.0 * g.ds,
            h_ao: g.h_ao,
            apex: g.apex,
            pivot: g.pivot,
            foot_angle: g.foot_angle,
            ends: g.foot_ends,
            sole,
        };
        let x_rear_ref = match g.start_stance {
            Stance::FeetTogether => -g.ds,
            Stance::FeetApart => 0.0,
        };
        Timeline {
            gait: g.clone(),
            steps,
            start_hold,
            end_hold: cur,
            steady,
            t_a: t_k(steady.0),
            t_b: t_k(steady.1),
            t_end: 2.0 * g.stand_time + k_total as f64 * g.tc,
            sole,
            foot,
            t_ref: t_k(0),
            x_rear_ref,
        }
    }

    /// Foot trajectories of both feet, indexed by [`Side::index`].
    pub(crate) fn feet(&self) -> [FootTrajectory; 2] {
        let mk = |side: Side| {
            let swings = self
                .steps
                .iter()
                .filter(|s| s.side == side)
                .map(|s| Swing::new(&self.foot, s.t0, s.from, s.to))
                .collect();
            FootTrajectory::new(self.start_hold[side.index()], swings, self.sole)
        };
        [mk(Side::Left), mk(Side::Right)]
    }

    /// Step index at time `t` (0 before the first step, K−1 after the last).
    pub(crate) fn step_at(&self, t: f64) -> usize {
        let g = &self.gait;
        let mut k = ((t - g.stand_time) / g.tc).floor();
        // Step k + 1 starts at t_{k+1} = stand_time + (k + 1) T_c, the instant the foot plan
        // starts it; the division can round that instant below its integer ((8.1 − 0.9) / 0.9 =
        // 7.999…), which numbered the support change at t_9 = 8.1 s as step 7.
        if g.stand_time + (k + 1.0) * g.tc <= t {
            k += 1.0;
        }
        if k < 0.0 {
            0
        } else {
            (k as usize).min(g.steps - 1)
        }
    }

    /// Phase at time `t`.
    pub(crate) fn phase_at(&self, t: f64) -> Phase {
        if t < self.t_a {
            Phase::Start
        } else if t <= self.t_b {
            Phase::Steady
        } else {
            Phase::End
        }
    }

    pub(crate) fn steady_spec(&self, h_hmax: f64, h_hmin: f64) -> SteadySpec {
        let g = &self.gait;
        SteadySpec {
            t_ref: self.t_ref,
            x_rear: self.x_rear_ref,
            ds: g.ds,
            tc: g.tc,
            td: g.td,
            h_hmax,
            h_hmin,
            y_left: 0.5 * g.step_width,
            y_right: -0.5 * g.step_width,
        }
    }

    /// The whole-walk hip trajectory for the given hip parameters, heights and start / end
    /// knot values.
    pub(crate) fn hip(
        &self,
        p: &HipParams,
        h_hmax: f64,
        h_hmin: f64,
        shape: &PhaseShape,
    ) -> HipTrajectory {
        let steady = SteadyHip::new(self.steady_spec(h_hmax, h_hmin), p);
        let (start, end, ground) = self.hip_knots(&steady, p, h_hmax, h_hmin, shape);
        HipTrajectory::new(steady, self.t_a, self.t_b, start, end, &ground)
    }

    /// The knots of [`Timeline::hip`]'s start and end splines and of its ground offset, for
    /// the given steady hip (the phase tuners rebuild only the phase they tune,
    /// [`HipTrajectory::with_start`], [`HipTrajectory::with_end`]).
    pub(crate) fn hip_knots(
        &self,
        steady: &SteadyHip,
        p: &HipParams,
        h_hmax: f64,
        h_hmin: f64,
        shape: &PhaseShape,
    ) -> ([PhaseKnots; 3], [PhaseKnots; 3], PhaseKnots) {
        let g = &self.gait;
        let (t_a, t_b, t_end) = (self.t_a, self.t_b, self.t_end);
        let sole = &self.sole;
        // Start / end rest x: behind (ahead of) the steady join point by a third of the
        // distance a constant speed would cover (plus the shape's offset), inside the stance
        // polygon.
        let x_range = |h: &[Foothold; 2]| {
            let lo = h[0].x.min(h[1].x) - sole.l_ab + 0.03;
            let hi = h[0].x.max(h[1].x) + sole.l_af - 0.03;
            (lo, hi)
        };
        let pa = steady.eval(t_a)[0];
        // Feet apart: both legs must reach the rest posture, so it starts between the ankles.
        let apart = g.start_stance == Stance::FeetApart;
        let mid = |h: &[Foothold; 2]| 0.5 * (h[0].x + h[1].x);
        let (lo, hi) = x_range(&self.start_hold);
        let x0 = if apart {
            mid(&self.start_hold)
        } else {
            pa[0] - pa[1] * t_a / 3.0
        };
        let x_rest0 = (x0 + shape.start_rest_dx).clamp(lo, hi);
        let (lo, hi) = x_range(&self.end_hold);
        // The walk comes to rest with the hip over the middle of the final feet (the tuner
        // moves it by `end_rest_dx`). Extrapolating the steady speed instead, as at the start,
        // put it at the polygon's front clamp (0.1 m ahead of the ankles on level ground),
        // beyond the tuner's reach (issue 13).
        let x1 = mid(&self.end_hold);
        let x_rest1 = (x1 + shape.end_rest_dx).clamp(lo, hi);
        let y_mid = |h: &[Foothold; 2]| 0.5 * (h[0].y + h[1].y);
        let inside = |side: Side, d: f64| match side {
            Side::Left => 0.5 * g.step_width - d,
            Side::Right => -0.5 * g.step_width + d,
        };
        let mut start: [PhaseKnots; 3] = Default::default();
        let mut end: [PhaseKnots; 3] = Default::default();
        start[0].t.push(0.0);
        start[0].f.push(x_rest0);
        start[1].t.push(0.0);
        start[1].f.push(y_mid(&self.start_hold));
        start[2].t.push(0.0);
        start[2].f.push(h_hmin);
        let push = |k: &mut PhaseKnots, t: f64, f: f64, lo: f64, hi: f64| {
            if t > lo + 1e-9 && t < hi - 1e-9 {
                k.t.push(t);
                k.f.push(f);
            }
        };
        let stance_x = |k: usize, side: Side| {
            // Where `side` stands during step k.
            let mut x = self.start_hold[side.index()].x;
            for s in &self.steps[..k] {
                if s.side == side {
                    x = s.to.x;
                }
            }
            x
        };
        for (k, s) in self.steps.iter().enumerate() {
            let stance = s.side.other();
            let t0 = s.t0;
            // Mid single support: the lateral knot of the mid-knot family (the steady y_ms).
            let t_ms = t0 + 0.5 * (g.tc + g.td);
            let zz = [
                (t0 + 0.5 * g.td, h_hmin),
                (t0 + 0.5 * (g.tc + g.td), h_hmax),
            ];
            if k < self.steady.0 {
                // Start of a single support of the start phase (eq. 8 / its lateral analogue
                // with the start shape's values).
                push(
                    &mut start[0],
                    t0 + g.td,
                    stance_x(k, stance) + shape.start_ss_x,
                    0.0,
                    t_a,
                );
                push(
                    &mut start[1],
                    t0 + g.td,
                    inside(stance, shape.start_ss_y),
                    0.0,
                    t_a,
                );
                if k > 0 {
                    push(&mut start[1], t0, inside(s.side, p.y_ed), 0.0, t_a);
                }
                if let Some(y_ms) = p.y_ms {
                    push(&mut start[1], t_ms, inside(stance, y_ms), 0.0, t_a);
                }
                for (t, f) in zz {
                    push(&mut start[2], t, f, 0.0, t_a);
                }
            }
            if k >= self.steady.1 {
                push(
                    &mut end[0],
                    t0 + g.td,
                    stance_x(k, stance) + shape.end_ss_x,
                    t_b,
                    t_end,
                );
                push(
                    &mut end[1],
                    t0 + g.td,
                    inside(stance, shape.end_ss_y),
                    t_b,
                    t_end,
                );
                if p.y_ms.is_some() {
                    push(
                        &mut end[1],
                        t_ms,
                        inside(stance, shape.end_ms_y),
                        t_b,
                        t_end,
                    );
                }
                push(
                    &mut end[1],
                    t0 + g.tc,
                    inside(stance, shape.end_se_y),
                    t_b,
                    t_end,
                );
                for (t, f) in zz {
                    push(&mut end[2], t, f, t_b, t_end);
                }
            }
        }
        let t_last = g.stand_time + g.steps as f64 * g.tc;
        push(&mut end[2], t_last + 0.5 * g.td, h_hmin, t_b, t_end);
        end[0].t.push(t_end);
        end[0].f.push(x_rest1);
        end[1].t.push(t_end);
        end[1].f.push(y_mid(&self.end_hold));
        end[2].t.push(t_end);
        end[2].f.push(h_hmin);
        // Ground offset of z: the stance ground at mid single support.
        let mut ground = PhaseKnots::default();
        ground.t.push(0.0);
        ground
            .f
            .push(0.5 * (self.start_hold[0].ground_z + self.start_hold[1].ground_z));
        for s in &self.steps {
            ground.t.push(s.t0 + 0.5 * (g.tc + g.td));
            ground.f.push(self.stance_ground(s));
        }
        ground.t.push(t_end);
        ground
            .f
            .push(0.5 * (self.end_hold[0].ground_z + self.end_hold[1].ground_z));
        (start, end, ground)
    }

    fn stance_ground(&self, s: &StepPlan) -> f64 {
        // The stance foot's foothold at the time of step s: the last landing before s.t0.
        let other = s.side.other();
        let mut h = self.start_hold[other.index()];
        for p in &self.steps {
            if p.side == other && p.t0 < s.t0 {
                h = p.to;
            }
        }
        h.ground_z
    }
}
