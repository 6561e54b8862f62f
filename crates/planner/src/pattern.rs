//! The planner entry point and the planned walking pattern: hip and foot trajectories, joint
//! angles / velocities / accelerations, planned ZMP and stability margin at any time.

use model::{RobotModel, Side, Terrain};
use nalgebra::{Isometry3, Vector3};

use crate::body::{BodyState, Kin, SoleSpheres, body_at, contact_changes};
use crate::error::PlanError;
use crate::foot::{Contact, FootState, FootTrajectory};
use crate::hip::{HipParams, HipTrajectory};
use crate::params::{GaitParams, HipHeight, Stance};
use crate::phases::{Phase, PhaseShape, Timeline};
use crate::search::{Cut, Evaluator, search, tune};
use crate::zmp::{LinkFrame, link_frames, zmp_from_frames};
use model::polygon::{convex_hull, convex_hull_into, signed_margin};

/// Which feet bear weight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Support {
    /// Both feet touch the ground (flat or pivoting).
    Double,
    /// Only the left foot.
    Left,
    /// Only the right foot.
    Right,
    /// Neither (never planned; reported for completeness).
    Flight,
}

/// One foot at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootSample {
    /// Ankle centre (foot frame origin) in the world, m.
    pub ankle: Vector3<f64>,
    /// θ_a: foot angle, paper sign (positive toe up), rad; the URDF pitch is −θ_a.
    pub theta_a: f64,
    /// Foot link frame in the world.
    pub world_from_foot: Isometry3<f64>,
    /// Which part of the sole touches the ground.
    pub contact: Contact,
}

/// The pattern at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct PatternSample {
    /// Time, s.
    pub t: f64,
    /// Start, steady or end phase.
    pub phase: Phase,
    /// Feet bearing weight.
    pub support: Support,
    /// Step index (0-based; 0 before the first step, K−1 after the last).
    pub step: usize,
    /// The paper's hip point: the trunk's centre of mass, m.
    pub hip: Vector3<f64>,
    /// Trunk link frame (upright).
    pub world_from_trunk: Isometry3<f64>,
    /// Feet, indexed by [`Side::index`].
    pub feet: [FootSample; 2],
    /// Joint angles in [`model::JOINT_NAMES`] order, rad.
    pub q: [f64; 12],
    /// Joint velocities, rad/s (central differences of the IK, h = 1 ms; zero at rest).
    pub qd: [f64; 12],
    /// Joint accelerations, rad/s².
    pub qdd: [f64; 12],
    /// Planned multibody ZMP (eqs. 13–14 corrected) on the plane of the contact points, m.
    pub zmp: Vector3<f64>,
    /// Stability margin d_zmp: signed distance from the ZMP to the support polygon boundary
    /// (negative outside), m.
    pub margin: f64,
    /// Support polygon: convex hull of the contact points, counter-clockwise, (x, y) in m.
    pub support_polygon: Vec<[f64; 2]>,
}

/// The walking pattern generator.
#[derive(Debug, Clone, Copy, Default)]
pub struct Planner;

/// The deepest point a pivoting sole edge is planned below its foothold
/// ([`WalkingPattern::pivot_dig`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PivotDig {
    /// Planned instant, s.
    pub t: f64,
    /// The foot.
    pub side: Side,
    /// `true`: the toe edge during toe-off; `false`: the heel edge during heel strike.
    pub toe: bool,
    /// Depth of the edge's centre below its resting place along the foothold normal, m
    /// (above [`PIVOT_DIG_ROUNDING`]).
    pub depth: f64,
}

/// Depths of a pivoting edge up to this count as none, m: the rounding of the rigid rotation
/// the fixed pivot computes (it keeps the edge in place exactly).
pub const PIVOT_DIG_ROUNDING: f64 = 1e-12;

/// A planned walk. Sample it at any time or iterate it at a rate.
#[derive(Debug, Clone)]
pub struct WalkingPattern {
    model: RobotModel,
    terrain: Terrain,
    timeline: Timeline,
    pub(crate) feet: [FootTrajectory; 2],
    hip: HipTrajectory,
    optimum: HipParams,
    h_hmax: f64,
    h_hmin: f64,
    steady_margin: f64,
    min_margin: f64,
    min_margin_t: f64,
    evaluations: usize,
    /// The model's sole spheres, computed once for [`WalkingPattern::sample_into`].
    spheres: [SoleSpheres; 2],
    /// Tells this plan (and its clones) from every other in a [`SampleScratch`].
    id: u64,
}

/// Source of [`WalkingPattern`]'s `id`s.
static NEXT_PATTERN_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Reusable buffers of [`WalkingPattern::sample_into`] (sampling without allocation once they
/// have grown), and the last sample's three bodies: a sample at `t` takes the bodies at
/// `t − H, t, t + H`, and the next tick's (`t + 1 ms`) often asks for two of them at the same
/// instant to the bit, which are then reused instead of solved again (the same numbers: a body
/// is a function of its instant alone).
#[derive(Debug, Default)]
pub struct SampleScratch {
    poses: Vec<Isometry3<f64>>,
    bodies: [SampledBody; 3],
    /// The pattern the cached bodies belong to.
    pattern: Option<u64>,
    pts: Vec<[f64; 2]>,
    hull_work: Vec<[f64; 2]>,
}

/// One body of a sample: its instant (bits of the unclamped time) and state (`None` =
/// empty), joint angles and link frames.
#[derive(Debug, Clone, Default)]
struct SampledBody {
    at: Option<(u64, BodyState)>,
    q: [f64; 12],
    frames: Vec<LinkFrame>,
}

/// Sample step of the start / end knot tuning, s (contact changes are sampled exactly).
const TUNE_DT: f64 = 0.03;

/// Step halvings of the start / end knot tuning.
const TUNE_LEVELS: usize = 4;

/// How much larger than the end phase's smallest margin in motion its rest margin must be
/// before the tuner trades motion margin for it, m. The end phase's tuning maximises
/// min(margin in motion, rest margin − `REST_LEAD`): without the rest term the last single
/// support alone set the objective and the walk ended with the ZMP 0.11 m ahead of the ankles,
/// 20 mm from the toes (issue 13); with it the robot comes to rest with its mass centre near
/// the middle of the feet (a rest margin of at least the motion margin plus 80 mm where the
/// feet allow it).
const REST_LEAD: f64 = 0.08;

/// Finite-difference step of joint velocities / accelerations and of the sampled ZMP, s.
const H: f64 = 1e-3;

fn check(name: &'static str, value: f64, ok: bool, reason: &'static str) -> Result<(), PlanError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(PlanError::InvalidParams {
            name,
            value,
            reason,
        })
    }
}

/// Largest |q_b| and |q_f| the planner takes, rad: at π/2 the sole would stand vertical and the
/// pivot geometry of eqs. (2)–(3) degenerates. The scenario layer checks keys against it.
pub const MAX_FOOT_ANGLE_RAD: f64 = 1.5;

/// Fewest steps a walk can have from `stance`: from feet together a half step, a steady step
/// and a closing half step; from feet apart one steady step.
pub fn min_steps(stance: Stance) -> usize {
    match stance {
        Stance::FeetTogether => 3,
        Stance::FeetApart => 1,
    }
}

fn validate(g: &GaitParams) -> Result<(), PlanError> {
    let min_steps = min_steps(g.start_stance);
    check(
        "steps",
        g.steps as f64,
        g.steps >= min_steps,
        "at least 3 steps from feet together (half, steady, half), 1 from feet apart",
    )?;
    check("ds", g.ds, g.ds > 0.0, "must be positive")?;
    check("tc", g.tc, g.tc > 0.0, "must be positive")?;
    check("td", g.td, g.td > 0.0 && g.td < g.tc, "0 < T_d < T_c")?;
    check("tm", g.tm, g.tm > g.td && g.tm < g.tc, "T_d < T_m < T_c")?;
    check("h_hmin", g.h_hmin, g.h_hmin > 0.0, "must be positive")?;
    check("h_hmax", g.h_hmax, g.h_hmax >= g.h_hmin, "H_hmax ≥ H_hmin")?;
    check(
        "step_width",
        g.step_width,
        g.step_width > 0.0,
        "must be positive",
    )?;
    check(
        "stand_time",
        g.stand_time,
        g.stand_time > g.td,
        "must exceed T_d",
    )?;
    check(
        "margin_dt",
        g.margin_dt,
        g.margin_dt > 0.0 && g.margin_dt <= 0.05,
        "0 < dt ≤ 0.05 s",
    )?;
    check(
        "search.dt",
        g.search.dt,
        g.search.dt > 0.0 && g.search.dt <= 0.1,
        "0 < dt ≤ 0.1 s",
    )?;
    check(
        "q_b",
        g.q_b,
        g.q_b.abs() < MAX_FOOT_ANGLE_RAD,
        "|q_b| < 1.5 rad",
    )?;
    check(
        "q_f",
        g.q_f,
        g.q_f.abs() < MAX_FOOT_ANGLE_RAD,
        "|q_f| < 1.5 rad",
    )?;
    for (n, v) in [
        ("search.resolution_x", g.search.resolution_x),
        ("search.resolution_y", g.search.resolution_y),
    ] {
        check(n, v, v > 0.0, "must be positive")?;
    }
    Ok(())
}

/// Starts the planner's threads (rayon's global pool, one per CPU) now instead of at the first
/// plan: on a machine where a new thread can wait milliseconds for a CPU (`docs/performance.md`,
/// *The machine*), a program that plans soon after it starts calls this first. Harmless if the
/// pool is already running.
pub fn warm_threads() {
    // An error means the pool exists already, or its threads cannot be started now; in the
    // second case rayon tries again at the first plan, as it would without this call.
    let _ = rayon::ThreadPoolBuilder::new().build_global();
}

impl Planner {
    /// Plans the walk: foot trajectories, the search of eq. (12) for the hip parameters, the
    /// start / steady / end hip trajectory, and a check of the IK and the margin over the
    /// whole walk (`margin_dt` grid and every instant just after a contact is lost or just before one is gained).
    pub fn plan(
        model: &RobotModel,
        gait: &GaitParams,
        terrain: &Terrain,
    ) -> Result<WalkingPattern, PlanError> {
        validate(gait)?;
        // The whole plan runs on a thread of rayon's pool, so that its parallel halves
        // (`rayon::join`) go to an idle thread already running, or run in turn on this one;
        // none waits for a thread to be started ([`warm_threads`]).
        rayon::scope(|_| Self::plan_validated(model, gait, terrain))
    }

    fn plan_validated(
        model: &RobotModel,
        gait: &GaitParams,
        terrain: &Terrain,
    ) -> Result<WalkingPattern, PlanError> {
        match gait.hip_height {
            HipHeight::Fixed => plan_at(model, gait, terrain, gait.h_hmax, gait.h_hmin),
            HipHeight::Auto {
                min_h_hmax,
                max_h_hmax,
                resolution,
            } => {
                check(
                    "hip_height.resolution",
                    resolution,
                    resolution > 0.0,
                    "must be positive",
                )?;
                check(
                    "hip_height.max_h_hmax",
                    max_h_hmax,
                    max_h_hmax >= min_h_hmax,
                    "max_h_hmax ≥ min_h_hmax",
                )?;
                let diff = gait.h_hmax - gait.h_hmin;
                // Feasible = kinematically feasible everywhere and a positive margin everywhere.
                let at = |h: f64| {
                    plan_at(model, gait, terrain, h, h - diff).and_then(|p| {
                        if p.min_margin > 0.0 {
                            Ok(p)
                        } else {
                            Err(PlanError::Unstable {
                                h_hmax: h,
                                min_margin_m: p.min_margin,
                                t: p.min_margin_t,
                            })
                        }
                    })
                };
                // Walk down from the top in 2 cm steps to a feasible height, then bisect the
                // bracket (feasible below, infeasible above).
                let coarse = 0.02f64.max(resolution);
                let mut hi = max_h_hmax;
                let mut h = max_h_hmax;
                let mut last_err;
                loop {
                    match at(h) {
                        Ok(p) if h == max_h_hmax => return Ok(p),
                        Ok(p) => {
                            let mut best = p;
                            let mut lo = h;
                            while hi - lo > resolution {
                                let mid = 0.5 * (hi + lo);
                                match at(mid) {
                                    Ok(p) => {
                                        best = p;
                                        lo = mid;
                                    }
                                    Err(_) => hi = mid,
                                }
                            }
                            return Ok(best);
                        }
                        Err(e) => last_err = e,
                    }
                    if h <= min_h_hmax + 1e-12 {
                        return Err(PlanError::NoFeasibleHipHeight {
                            lowest_h_hmax: h,
                            source: Box::new(last_err),
                        });
                    }
                    hi = h;
                    h = (h - coarse).max(min_h_hmax);
                }
            }
        }
    }
}

fn plan_at(
    model: &RobotModel,
    gait: &GaitParams,
    terrain: &Terrain,
    h_hmax: f64,
    h_hmin: f64,
) -> Result<WalkingPattern, PlanError> {
    let timeline = Timeline::new(model, gait, terrain);
    let feet = timeline.feet();
    let kin = Kin::new(model, terrain, gait.contact_tolerance);
    // The search and the phase tuning sample coarser than the final check: keep a safety
    // margin from the joint limits and the stretched leg so the optimum stays feasible between
    // their samples.
    let kin_search = kin
        .clone()
        .with_slack((crate::body::IK_SLACK_RAD, crate::body::IK_SLACK_M));
    let spec = timeline.steady_spec(h_hmax, h_hmin);
    // Steady window: two steady steps (one lateral period). From feet together the first
    // steady step still has the half step's foot landing in it, so start one step later
    // when the steady phase is long enough.
    let steady_steps = timeline.steady.1 - timeline.steady.0;
    let t_window = if gait.start_stance == Stance::FeetTogether && steady_steps >= 3 {
        timeline.t_a + gait.tc
    } else {
        timeline.t_a
    };
    let mut ev = Evaluator::new(
        &kin_search,
        &feet,
        spec,
        t_window,
        2.0 * gait.tc,
        gait.search.dt,
    );
    let (optimum, steady_margin, evaluations) = match gait.search.fixed {
        Some(p) => {
            let m = ev.min_margin(&p).map_err(|f| PlanError::Ik {
                t: f.t,
                step: timeline.step_at(f.t),
                leg: f.leg,
                source: f.source,
            })?;
            (p, m, 1)
        }
        None => {
            let out = search(&mut ev, &gait.search, 0.5 * gait.ds, 0.5 * gait.step_width);
            match out.best {
                Some((p, m)) => (p, m, out.evaluations),
                None => {
                    return Err(match out.closest_failure {
                        Some(f) => PlanError::NoFeasibleHip {
                            best: f.params,
                            t: f.t,
                            step: timeline.step_at(f.t),
                            leg: f.leg,
                            excess_m: f.excess,
                            source: f.source,
                        },
                        None => PlanError::InvalidParams {
                            name: "search.resolution_x",
                            value: gait.search.resolution_x,
                            reason: "the search grid is empty",
                        },
                    });
                }
            }
        }
    };
    // Start and end phases: tune their free knot values for the largest margin. The two are
    // independent (each phase's knots join the steady hip at t_a or t_b and nothing else),
    // so they run on two threads; the result is the same as one after the other.
    let initial = PhaseShape::initial(&optimum);
    // Each candidate rebuilds only the splines of the phase being tuned.
    let base = timeline.hip(&optimum, h_hmax, h_hmin, &initial);
    let knots =
        |shape: &PhaseShape| timeline.hip_knots(base.steady(), &optimum, h_hmax, h_hmin, shape);
    let dt = TUNE_DT;
    let w2 = 0.5 * gait.step_width;
    let tune_start = || {
        if timeline.t_a <= 0.0 {
            return initial.start_vec();
        }
        let mut evs = Evaluator::new(&kin_search, &feet, spec, 0.0, timeline.t_a, dt);
        let bounds = [(-0.1, 0.1), (-0.5 * gait.ds, 0.5 * gait.ds), (0.0, w2)];
        tune(
            initial.start_vec(),
            [0.04, 0.04, 0.02],
            bounds,
            TUNE_LEVELS,
            |v, bound| {
                let hip = base.with_start(&knots(&initial.with_start(v)).0);
                evs.window_margin(&hip, Cut::NotAbove(bound))
            },
        )
        .0
    };
    let tune_end = || {
        let len = timeline.t_end - timeline.t_b;
        let mut eve = Evaluator::new(&kin_search, &feet, spec, timeline.t_b, len, dt);
        // The rest after the end: the pattern holds its last pose from t_end on.
        let mut rest = Evaluator::new(&kin_search, &feet, spec, timeline.t_end, 4.0 * dt, dt);
        let bounds = [
            (-0.5 * gait.ds, 0.5 * gait.ds),
            (0.0, w2),
            (0.0, w2),
            (-0.1, 0.1),
        ];
        let mut objective = |v: &[f64], bound: f64| {
            let hip = base.with_end(&knots(&initial.with_end(v)).1);
            let at_rest = rest.window_margin(&hip, Cut::Below(bound + REST_LEAD))? - REST_LEAD;
            let moving = eve.window_margin(&hip, Cut::NotAbove(bound))?;
            Some(moving.min(at_rest))
        };
        let step = [0.04, 0.02, 0.02, 0.04];
        if optimum.y_ms.is_some() {
            let (s, b) = (step, bounds);
            let step = [s[0], s[1], s[2], s[3], 0.02];
            let bounds = [b[0], b[1], b[2], b[3], (-w2, w2)];
            let v0 = initial.end_vec_mid_knot();
            tune(v0, step, bounds, TUNE_LEVELS, |v, b| objective(v, b))
                .0
                .to_vec()
        } else {
            tune(initial.end_vec(), step, bounds, TUNE_LEVELS, |v, b| {
                objective(v, b)
            })
            .0
            .to_vec()
        }
    };
    // The whole-walk check's contact changes depend on the feet only: found beside the start
    // phase's tune, while the end phase (the longer tune: 2.4–2.8 ms against 1.6–2.0 ms for the
    // start and 0.9–1.1 ms for the changes, default plan) is tuned on the other thread.
    let ((v_start, walk_changes), v_end) = rayon::join(
        || {
            let v_start = tune_start();
            (v_start, contact_changes(&kin, &feet, 0.0, timeline.t_end))
        },
        tune_end,
    );
    let shape = initial.with_start(&v_start).with_end(&v_end);
    let hip = timeline.hip(&optimum, h_hmax, h_hmin, &shape);
    let mut pattern = WalkingPattern {
        model: model.clone(),
        terrain: terrain.clone(),
        timeline,
        feet,
        hip,
        optimum,
        h_hmax,
        h_hmin,
        steady_margin,
        min_margin: f64::INFINITY,
        min_margin_t: 0.0,
        evaluations,
        spheres: Kin::sole_spheres(model),
        id: NEXT_PATTERN_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
    };
    pattern.check_whole_walk(&kin, &walk_changes)?;
    Ok(pattern)
}

impl WalkingPattern {
    pub(crate) fn body(&self, t: f64) -> BodyState {
        body_at(&self.hip, &self.feet, t.clamp(0.0, self.duration()))
    }

    fn ik_error(&self, t: f64, leg: Side, e: model::IkError) -> PlanError {
        PlanError::Ik {
            t,
            step: self.timeline.step_at(t),
            leg,
            source: e,
        }
    }

    /// IK and margin on the `margin_dt` grid plus the contact changes `changes` (those of
    /// [`contact_changes`] over the whole walk).
    ///
    /// The grid is scanned in two halves (`rayon::join`: on two threads when the second is
    /// free); the result is the one a single scan gives: the first IK failure in time, the
    /// smallest margin and the earliest instant of it (each half keeps its earliest minimum,
    /// and the first half wins a tie).
    fn check_whole_walk(&mut self, kin: &Kin<'_>, changes: &[f64]) -> Result<(), PlanError> {
        let t_end = self.duration();
        let dt = self.timeline.gait.margin_dt;
        let n = (t_end / dt).ceil() as usize;
        let dt = t_end / n as f64;
        let split = n / 2;
        let this = &*self;
        let (first, second) = rayon::join(
            || this.scan_margins(kin, 0, split, dt),
            || this.scan_margins(kin, split + 1, n, dt),
        );
        let (a, b) = (first?, second?);
        let (mut min, mut tmin) = if b.0 < a.0 { b } else { a };
        let mut poses = Vec::new();
        let mut pts = Vec::new();
        for &tc in changes {
            let mut fr: [Vec<LinkFrame>; 3] = Default::default();
            let mut bc = None;
            for (k, t) in [tc - dt, tc, tc + dt].into_iter().enumerate() {
                let b = self.frames_at(kin, t, &mut poses, &mut fr[k])?;
                if k == 1 {
                    bc = Some(b);
                }
            }
            let (z_ref, _) = kin.contact_points(&bc.expect("sampled"), &mut pts);
            let zmp = zmp_from_frames(&self.model, &fr[0], &fr[1], &fr[2], dt, z_ref);
            let m = signed_margin([zmp.x, zmp.y], &convex_hull(&pts));
            if m < min {
                min = m;
                tmin = tc;
            }
        }
        self.min_margin = min;
        self.min_margin_t = tmin;
        Ok(())
    }

    /// The body at `t` (clamped to the walk), its IK and the link frames of its pose in `out`.
    fn frames_at(
        &self,
        kin: &Kin<'_>,
        t: f64,
        poses: &mut Vec<Isometry3<f64>>,
        out: &mut Vec<LinkFrame>,
    ) -> Result<BodyState, PlanError> {
        let b = self.body(t);
        kin.frames(&b, poses, out)
            .map_err(|(leg, e)| self.ik_error(t.clamp(0.0, self.duration()), leg, e))?;
        Ok(b)
    }

    /// Margins at the grid instants `c dt` for `c` in `c0..=c1`: (smallest, its earliest
    /// instant). Each instant's ZMP takes the link frames one grid step before and after it.
    fn scan_margins(
        &self,
        kin: &Kin<'_>,
        c0: usize,
        c1: usize,
        dt: f64,
    ) -> Result<(f64, f64), PlanError> {
        let mut frames: [Vec<LinkFrame>; 3] = Default::default();
        let mut poses = Vec::new();
        let mut pts = Vec::new();
        let mut bodies: [Option<BodyState>; 3] = [None; 3];
        let (mut min, mut tmin) = (f64::INFINITY, 0.0);
        // Sample i sits in slot i mod 3; instant c needs samples c − 1, c, c + 1.
        let slot = |i: isize| i.rem_euclid(3) as usize;
        for i in (c0 as isize - 1)..=(c1 as isize + 1) {
            let b = self.frames_at(kin, i as f64 * dt, &mut poses, &mut frames[slot(i)])?;
            bodies[slot(i)] = Some(b);
            let c = i - 1;
            if c >= c0 as isize {
                let bc = bodies[slot(c)].expect("sampled");
                let (z_ref, _) = kin.contact_points(&bc, &mut pts);
                let zmp = zmp_from_frames(
                    &self.model,
                    &frames[slot(c - 1)],
                    &frames[slot(c)],
                    &frames[slot(c + 1)],
                    dt,
                    z_ref,
                );
                let m = signed_margin([zmp.x, zmp.y], &convex_hull(&pts));
                if m < min {
                    min = m;
                    tmin = c as f64 * dt;
                }
            }
        }
        Ok((min, tmin))
    }

    /// The robot the pattern was planned for.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Total duration, s (`2 stand_time + K T_c`).
    pub fn duration(&self) -> f64 {
        self.timeline.t_end
    }

    /// Number of steps K.
    pub fn steps(&self) -> usize {
        self.timeline.gait.steps
    }

    /// The gait parameters the pattern was planned with.
    pub fn gait(&self) -> &GaitParams {
        &self.timeline.gait
    }

    /// The hip parameters chosen by the search (eq. 12).
    pub fn optimum(&self) -> HipParams {
        self.optimum
    }

    /// The hip heights used (H_hmax, H_hmin), m: the given ones, or those chosen by
    /// [`HipHeight::Auto`].
    pub fn hip_heights(&self) -> (f64, f64) {
        (self.h_hmax, self.h_hmin)
    }

    /// Minimum stability margin over the steady window of the search, m.
    pub fn steady_margin(&self) -> f64 {
        self.steady_margin
    }

    /// Minimum stability margin over the whole walk (all phases, `margin_dt` grid), m.
    pub fn min_margin(&self) -> f64 {
        self.min_margin
    }

    /// Time of [`WalkingPattern::min_margin`], s.
    pub fn min_margin_time(&self) -> f64 {
        self.min_margin_t
    }

    /// Number of candidates the search evaluated.
    pub fn search_evaluations(&self) -> usize {
        self.evaluations
    }

    /// Start and end of the steady phase, s.
    pub fn steady_interval(&self) -> (f64, f64) {
        (self.timeline.t_a, self.timeline.t_b)
    }

    /// Heel-off time of step k, s.
    pub fn step_time(&self, k: usize) -> f64 {
        self.timeline.steps[k].t0
    }

    /// Highest ankle height over all swings, above the higher foothold of each swing, m
    /// (the spline's maximum, not H_ao; sampled at 2000 points per swing).
    pub fn peak_swing_height(&self) -> f64 {
        self.feet
            .iter()
            .flat_map(|f| f.swings.iter())
            .map(|s| s.peak_height())
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Largest drift of the toe edge during toe-off and of the heel edge during heel strike
    /// over all swings, m (zero with [`crate::PivotMode::FixedPivot`]).
    pub fn pivot_drift(&self) -> (f64, f64) {
        let mut d = (0.0f64, 0.0f64);
        for s in self.feet.iter().flat_map(|f| f.swings.iter()) {
            let (a, b) = s.pivot_drift();
            d = (d.0.max(a), d.1.max(b));
        }
        d
    }

    /// The deepest a pivoting edge of either foot is planned below its foothold
    /// ([`PivotDig`]; equal depths within 1 nm go to the earlier swing). `None` when no edge
    /// goes deeper than [`PIVOT_DIG_ROUNDING`] (the fixed pivot) or without swings. The paper's
    /// splined pivot (x_a, z_a and θ_a independent splines through eqs. 1–3) presses the toe in
    /// between heel-off and toe-off and the heel between heel strike and flat; a robot that
    /// follows the plan stiffly is pushed up by the ground there (`docs/planner.md`, *Pivot
    /// dig*).
    pub fn pivot_dig(&self) -> Option<PivotDig> {
        let mut swings: Vec<(Side, &crate::foot::Swing)> = Side::BOTH
            .into_iter()
            .flat_map(|side| {
                self.feet[side.index()]
                    .swings
                    .iter()
                    .map(move |s| (side, s))
            })
            .collect();
        swings.sort_by(|a, b| a.1.t0.total_cmp(&b.1.t0));
        let mut best: Option<PivotDig> = None;
        for (side, s) in swings {
            let (depth, t, toe) = s.pivot_dig();
            let floor = best.as_ref().map_or(PIVOT_DIG_ROUNDING, |b| b.depth + 1e-9);
            if depth > floor {
                best = Some(PivotDig {
                    t,
                    side,
                    toe,
                    depth,
                });
            }
        }
        best
    }

    /// Knot times and values (x, z, θ_a; θ_a NaN at the apex) of every swing of a foot
    /// (eqs. 1–3), for checks and plots.
    pub fn foot_knots(&self, side: Side) -> Vec<([f64; 5], [[f64; 3]; 5])> {
        self.feet[side.index()]
            .swings
            .iter()
            .map(|s| (s.knots, s.values))
            .collect()
    }

    /// Hip (trunk-COM) position, velocity and acceleration, per axis `[x, y, z][value, d, dd]`.
    pub fn hip_motion(&self, t: f64) -> [[f64; 3]; 3] {
        self.hip.eval(t)
    }

    /// Foot `[x, z, θ_a]` each with `[value, d, dd]`.
    pub fn foot_motion(&self, side: Side, t: f64) -> [[f64; 3]; 3] {
        let f = self.feet[side.index()].eval(t);
        [f.x, f.z, f.theta]
    }

    /// The two feet at `t` (clamped to the pattern), without the joints, the hip or the ZMP:
    /// what [`WalkingPattern::sample`] reports in `feet`, at a fraction of its cost.
    pub fn feet_at(&self, t: f64) -> [FootSample; 2] {
        let t = t.clamp(0.0, self.duration());
        let feet = [self.feet[0].eval(t), self.feet[1].eval(t)];
        Self::foot_samples(&feet, self.kin().contacts(&feet))
    }

    fn foot_samples(feet: &[FootState; 2], contacts: [Contact; 2]) -> [FootSample; 2] {
        [0, 1].map(|i| {
            let f = &feet[i];
            FootSample {
                ankle: Vector3::new(f.x[0], f.y, f.z[0]),
                theta_a: f.theta[0],
                world_from_foot: Kin::world_from_foot(f),
                contact: contacts[i],
            }
        })
    }

    /// The pattern at time `t` (clamped to `[0, duration]`). Joint angles come from the
    /// limited IK, which [`Planner::plan`] checked on the `margin_dt` grid; between grid
    /// points a limit violation falls back to the unlimited IK (and NaN if out of reach).
    pub fn sample(&self, t: f64) -> PatternSample {
        self.sample_with(t, &mut SampleScratch::default(), Vec::new())
    }

    /// [`WalkingPattern::sample`] into `out`, reusing `scratch` and `out`'s support polygon:
    /// no allocation once the buffers have grown (the harness's per-tick path).
    pub fn sample_into(&self, t: f64, scratch: &mut SampleScratch, out: &mut PatternSample) {
        let polygon = std::mem::take(&mut out.support_polygon);
        *out = self.sample_with(t, scratch, polygon);
    }

    pub(crate) fn kin(&self) -> Kin<'_> {
        Kin::with_spheres(
            &self.model,
            &self.terrain,
            self.timeline.gait.contact_tolerance,
            &self.spheres,
        )
    }

    fn sample_with(
        &self,
        t: f64,
        sc: &mut SampleScratch,
        mut polygon: Vec<[f64; 2]>,
    ) -> PatternSample {
        let t = t.clamp(0.0, self.duration());
        let kin = self.kin();
        let at_rest = t <= 0.0 || t >= self.duration();
        let hs = if at_rest {
            [t, t, t]
        } else {
            [t - H, t, t + H]
        };
        // The cached bodies whose instant is one of `hs` to the bit move to their new place;
        // the others are solved into the buffers left over.
        if sc.pattern != Some(self.id) {
            sc.pattern = Some(self.id);
            sc.bodies.iter_mut().for_each(|b| b.at = None);
        }
        let mut old = std::mem::take(&mut sc.bodies).map(Some);
        let mut new: [Option<SampledBody>; 3] = [None, None, None];
        for (k, h) in hs.iter().enumerate() {
            let hit = old.iter().position(|o| {
                o.as_ref()
                    .is_some_and(|o| o.at.is_some_and(|(t, _)| t == h.to_bits()))
            });
            if let Some(i) = hit {
                new[k] = old[i].take();
            }
        }
        let n_links = self.model.links.len();
        for (k, h) in hs.iter().enumerate() {
            if new[k].is_some() {
                continue;
            }
            let mut e = old.iter_mut().find_map(Option::take).unwrap_or_default();
            let b = self.body(*h);
            e.q = kin.ik(&b).unwrap_or_else(|_| self.unlimited_ik(&kin, &b));
            let wt = kin.world_from_trunk(&b);
            sc.poses.resize(n_links, wt);
            self.model.forward_kinematics_into(&wt, &e.q, &mut sc.poses);
            link_frames(&self.model, &sc.poses, &mut e.frames);
            e.at = Some((h.to_bits(), b));
            new[k] = Some(e);
        }
        sc.bodies = new.map(|e| e.expect("every body sampled"));
        let qs = [0, 1, 2].map(|k| sc.bodies[k].q);
        let b = sc.bodies[1].at.expect("sampled").1;
        let mut qd = [0.0; 12];
        let mut qdd = [0.0; 12];
        if !at_rest {
            for j in 0..12 {
                qd[j] = (qs[2][j] - qs[0][j]) / (2.0 * H);
                qdd[j] = (qs[2][j] - 2.0 * qs[1][j] + qs[0][j]) / (H * H);
            }
        }
        let (z_ref, contacts) = kin.contact_points(&b, &mut sc.pts);
        let zmp = zmp_from_frames(
            &self.model,
            &sc.bodies[0].frames,
            &sc.bodies[1].frames,
            &sc.bodies[2].frames,
            H,
            z_ref,
        );
        convex_hull_into(&sc.pts, &mut sc.hull_work, &mut polygon);
        let margin = signed_margin([zmp.x, zmp.y], &polygon);
        let feet = Self::foot_samples(&b.feet, contacts);
        let touching = |i: usize| feet[i].contact != Contact::Air;
        let support = match (touching(0), touching(1)) {
            (true, true) => Support::Double,
            (true, false) => Support::Left,
            (false, true) => Support::Right,
            (false, false) => Support::Flight,
        };
        PatternSample {
            t,
            phase: self.timeline.phase_at(t),
            support,
            step: self.timeline.step_at(t),
            hip: Vector3::new(b.hip[0][0], b.hip[1][0], b.hip[2][0]),
            world_from_trunk: kin.world_from_trunk(&b),
            feet,
            q: qs[1],
            qd,
            qdd,
            zmp,
            margin,
            support_polygon: polygon,
        }
    }

    fn unlimited_ik(&self, kin: &Kin<'_>, b: &BodyState) -> [f64; 12] {
        let trunk_inv = kin.world_from_trunk(b).inverse();
        let mut q = [f64::NAN; 12];
        for side in Side::BOTH {
            let tf = trunk_inv * Kin::world_from_foot(&b.feet[side.index()]);
            if let Ok(qs) = self.model.leg_ik_unlimited(side, &tf) {
                q[side.index() * 6..side.index() * 6 + 6].copy_from_slice(&qs);
            }
        }
        q
    }

    /// Samples at `rate_hz` from t = 0 to the end (inclusive when it falls on the grid).
    pub fn iter(&self, rate_hz: f64) -> impl Iterator<Item = PatternSample> + '_ {
        let mut scratch = SampleScratch::default();
        self.sample_times(rate_hz)
            .map(move |t| self.sample_with(t, &mut scratch, Vec::new()))
    }

    /// The instants of [`WalkingPattern::iter`]: `0, 1 / rate_hz, …` up to the duration.
    pub fn sample_times(&self, rate_hz: f64) -> impl Iterator<Item = f64> + use<> {
        let n = (self.duration() * rate_hz + 1e-9).floor() as usize;
        (0..=n).map(move |i| i as f64 / rate_hz)
    }

    /// Samples at the default 1 kHz.
    pub fn iter_1khz(&self) -> impl Iterator<Item = PatternSample> + '_ {
        self.iter(1000.0)
    }
}

/// The foot trajectories of a walk alone (eqs. 1–6), without hip search or IK: for plots and
/// for checking foot parameters the whole-body plan cannot reach.
#[derive(Debug, Clone)]
pub struct FootPlan {
    feet: [FootTrajectory; 2],
}

impl FootPlan {
    /// Foot `[x, z, θ_a]` each with `[value, d, dd]` at `t`.
    pub fn motion(&self, side: Side, t: f64) -> [[f64; 3]; 3] {
        let f = self.feet[side.index()].eval(t);
        [f.x, f.z, f.theta]
    }
}

/// Foot trajectories of the walk `gait` on `terrain` (parameters are not validated).
pub fn foot_trajectories(model: &RobotModel, gait: &GaitParams, terrain: &Terrain) -> FootPlan {
    FootPlan {
        feet: Timeline::new(model, gait, terrain).feet(),
    }
}
