//! Walking parameters (section III–V of the paper) and planner options.

use crate::hip::HipParams;

/// How the hip (trunk-COM) height is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HipHeight {
    /// Use [`GaitParams::h_hmax`] / [`GaitParams::h_hmin`] as given.
    Fixed,
    /// Keep `h_hmax − h_hmin` and pick the highest `H_hmax` in `[min_h_hmax, max_h_hmax]`
    /// for which the plan is feasible (IK within reach and limits everywhere) and stable
    /// (margin positive everywhere): a 2 cm scan
    /// down from `max_h_hmax`, then bisection to `resolution`. The paper lowers the hip for a
    /// flat toe-off `q_b = 0` (Fig. 9).
    Auto {
        /// Lowest `H_hmax` tried, m.
        min_h_hmax: f64,
        /// Highest `H_hmax` tried, m.
        max_h_hmax: f64,
        /// Bisection stops when the bracket is narrower than this, m.
        resolution: f64,
    },
}

/// What H_ao measures (eq. 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ApexHeight {
    /// The paper's eq. (3): the ankle's height at the apex, above the higher foothold's ground.
    Ankle,
    /// The sole's clearance at the apex: the ankle is `l_an + H_ao` above the higher foothold's
    /// ground. Use it when H_ao is small (Fig. 6's 0.08 m is below the toe-off ankle height, so
    /// read as an ankle height the swing dips and the sole passes below the ground).
    SoleClearance,
}

/// Stance at the start (standing still) and at the end of the walk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stance {
    /// Both ankles at x = 0, side by side; the first and last steps are half steps (D_s).
    FeetTogether,
    /// Right ankle at x = 0, left ankle at x = D_s (the steady double-support stance); every
    /// step is a full step.
    FeetApart,
}

/// How the ankle moves while the foot pivots on its toe (toe-off) or heel (heel strike).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PivotMode {
    /// The paper: x_a, z_a and θ_a are independent splines through the knots of eqs. (1)–(3);
    /// the pivot edge drifts a little between the knots (reported by the pattern).
    Splined,
    /// The ankle is the rigid rotation of the foot about its fixed toe / heel edge while it
    /// pivots (θ_a still the spline of eq. 1); the swing spline through the toe-off, apex and
    /// heel-strike knots joins it with matching velocity (C¹: the acceleration jumps at
    /// toe-off and heel strike; a C² join needs large curvature and shakes the ZMP).
    FixedPivot,
}

/// Knots of the foot angle θ_a(t) (eq. 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FootAngle {
    /// The paper's four knots: 0 at heel-off, q_b at toe-off, q_f at heel strike, 0 flat.
    /// The spline overshoots both pivot angles by about 70 % of q_b: at q_b = −1 rad it
    /// turns the swing foot on to −1.71 rad (98°, past vertical) 0.17 s after toe-off and
    /// back through 1.9 rad in 0.55 s.
    Paper,
    /// A fifth knot at the apex time T_m, on the straight line from q_b at toe-off to q_f at
    /// heel strike: the swing foot turns steadily from its toe-off to its heel-strike angle
    /// (at q_b = −1 rad the minimum is −1.17 rad, 55 ms after toe-off). For large toe-off
    /// angles, with [`PivotMode::FixedPivot`] (`docs/planner.md`, *Large toe-off angles*).
    ApexKnot,
}

/// End condition of the foot splines where they meet the stationary foot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FootEnds {
    /// The paper's eqs. (4)–(6): zero end velocity only (the acceleration jumps there).
    Clamped,
    /// Zero end velocity and zero end acceleration ([`crate::End::ClampedC2`]): C² also where
    /// the foot starts and stops moving.
    ClampedC2,
}

/// How the optimum of eq. (12) is searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SearchMethod {
    /// The paper's exhaustive grid over (x_sd, x_ed, y_sd, y_ed) at the given resolutions.
    Exhaustive,
    /// Coarse grids refined around the best point down to the resolutions.
    CoarseToFine,
}

/// The family of steady hip motions the search chooses from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HipFamily {
    /// The paper's: two sagittal (x_sd, x_ed) and two lateral (y_sd, y_ed) parameters, the
    /// lateral spline with knots only at the ends of single support (eqs. 8–9, 11–12).
    Paper,
    /// Not in the paper: the paper's four parameters plus a lateral knot at the middle of each
    /// single support, y_ms ([`crate::HipParams::y_ms`]). The four-parameter optimum is found
    /// first, then all five are refined together by a coordinate search.
    LateralMidKnot,
}

/// Parameters of the search of eqs. (11)–(12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchParams {
    /// Search method. Default [`SearchMethod::CoarseToFine`].
    pub method: SearchMethod,
    /// Hip family. Default [`HipFamily::Paper`].
    pub family: HipFamily,
    /// Grid resolution of x_sd and x_ed, m. Default 0.005.
    pub resolution_x: f64,
    /// Grid resolution of y_sd and y_ed, m. Default 0.005.
    pub resolution_y: f64,
    /// Time step of the ZMP samples over the steady window (two steps), s. Default 0.02
    /// (the instants where a sole sphere leaves the ground are sampled in addition).
    pub dt: f64,
    /// Skip the search and use these hip parameters.
    pub fixed: Option<HipParams>,
}

impl Default for SearchParams {
    fn default() -> Self {
        SearchParams {
            method: SearchMethod::CoarseToFine,
            family: HipFamily::Paper,
            resolution_x: 0.005,
            resolution_y: 0.005,
            dt: 0.02,
            fixed: None,
        }
    }
}

/// Everything that defines a walk (paper symbols, SI units, paper sign for foot angles:
/// positive = toe up; the URDF foot pitch is −θ_a).
#[derive(Debug, Clone, PartialEq)]
pub struct GaitParams {
    /// K: number of steps (swings), ≥ 3. Default 10.
    pub steps: usize,
    /// D_s: step length, m (eq. 2). Default 0.5.
    pub ds: f64,
    /// T_c: step period, s. Default 0.9.
    pub tc: f64,
    /// T_d: double-support interval, s (eq. 1). Default 0.18 (20 % of T_c).
    pub td: f64,
    /// T_m: time of the swing apex after the heel-off time kT_c, s (eqs. 2–3). Default 0.36:
    /// the apex at L_ao = 0.25 m is a quarter of the 1 m swing, reached a quarter of the way
    /// through the 0.72 s swing (T_d + 0.25 (T_c − T_d)), so the swing speed is nearly even.
    pub tm: f64,
    /// q_b: foot angle at toe-off relative to the ground, rad; negative = heel up (eq. 1).
    /// Default −0.2.
    pub q_b: f64,
    /// q_f: foot angle at heel strike relative to the ground, rad; positive = toe up (eq. 1).
    /// Default 0.2.
    pub q_f: f64,
    /// L_ao: x of the swing apex from the start foothold, m (eq. 2). Default 0.25. Half steps
    /// scale it by their length over 2 D_s.
    pub l_ao: f64,
    /// H_ao: ankle height at the swing apex above the higher of the two footholds' ground, m
    /// (eq. 3; absolute on level ground). Default 0.16.
    pub h_ao: f64,
    /// What `h_ao` measures. Default [`ApexHeight::Ankle`] (eq. 3).
    pub apex: ApexHeight,
    /// H_hmax: trunk-COM height at mid single support, m (eq. 7). Default 0.83.
    pub h_hmax: f64,
    /// H_hmin: trunk-COM height at mid double support, m (eq. 7). Default 0.82.
    pub h_hmin: f64,
    /// Lateral distance between the ankles, m; each foot's y is constant at ±step_width/2.
    /// Default 0.18, the hip spacing of the shipped biped (see [`GaitParams::for_model`]).
    pub step_width: f64,
    /// Fixed or automatic hip height. Default [`HipHeight::Fixed`].
    pub hip_height: HipHeight,
    /// Search of (x_sd, x_ed, y_sd, y_ed).
    pub search: SearchParams,
    /// Stance at start and end. Default [`Stance::FeetTogether`].
    pub start_stance: Stance,
    /// Duration of the standing double support before the first heel-off and after the last
    /// landing (the start and end weight shifts), s; ≥ T_d. Default 0.9.
    pub stand_time: f64,
    /// Ankle motion while pivoting. Default [`PivotMode::Splined`] (the paper; C² everywhere;
    /// the toe drifts 6.6 mm and the heel 4.0 mm for the Fig. 5 parameters, see
    /// `docs/planner.md`). [`PivotMode::FixedPivot`] removes the drift.
    pub pivot: PivotMode,
    /// Knots of θ_a. Default [`FootAngle::Paper`].
    pub foot_angle: FootAngle,
    /// Foot spline end conditions. Default [`FootEnds::ClampedC2`].
    pub foot_ends: FootEnds,
    /// A sole contact sphere counts as touching the ground (a support-polygon point) when its
    /// lowest point is at most this far above the ground, m. Default 0.001.
    pub contact_tolerance: f64,
    /// Time step of the ZMP / margin evaluation over the whole walk (for
    /// [`crate::WalkingPattern::min_margin`]), s. Default 0.01.
    pub margin_dt: f64,
}

impl GaitParams {
    /// Duration of the plan these parameters give, s: the stand at each end and K step
    /// periods (`WalkingPattern::duration` of the plan, known before planning).
    pub fn planned_duration(&self) -> f64 {
        2.0 * self.stand_time + self.steps as f64 * self.tc
    }

    /// The paper's Fig. 5: level ground, D_s 0.5 m, T_c 0.9 s, T_d 0.18 s, q_b −0.2, q_f 0.2,
    /// L_ao 0.25 m, H_ao 0.16 m, H_hmax/H_hmin 0.83/0.82 m, 10 steps, T_m 0.36 s.
    pub fn paper_fig5() -> Self {
        GaitParams {
            steps: 10,
            ds: 0.5,
            tc: 0.9,
            td: 0.18,
            tm: 0.36,
            q_b: -0.2,
            q_f: 0.2,
            l_ao: 0.25,
            h_ao: 0.16,
            apex: ApexHeight::Ankle,
            h_hmax: 0.83,
            h_hmin: 0.82,
            step_width: 0.18,
            hip_height: HipHeight::Fixed,
            search: SearchParams::default(),
            start_stance: Stance::FeetTogether,
            stand_time: 0.9,
            pivot: PivotMode::Splined,
            foot_angle: FootAngle::Paper,
            contact_tolerance: 1e-3,
            foot_ends: FootEnds::ClampedC2,
            margin_dt: 0.01,
        }
    }

    /// [`GaitParams::paper_fig5`] with the step width set to the model's hip spacing.
    pub fn for_model(model: &model::RobotModel) -> Self {
        let mut g = Self::paper_fig5();
        g.step_width = (model.legs[0].hip_offset.y - model.legs[1].hip_offset.y).abs();
        g
    }
}

impl Default for GaitParams {
    fn default() -> Self {
        Self::paper_fig5()
    }
}
