//! The search of eqs. (11)–(12): maximise over (x_sd, x_ed, y_sd, y_ed) the minimum stability
//! margin of the multibody ZMP over two steady steps (one period of the lateral motion).
//!
//! Ranges (eq. 11 and its lateral analogue): `0 < x_sd, x_ed < D_s / 2`,
//! `0 < y_sd, y_ed < step_width / 2`, on grids of the given resolutions. A candidate whose IK
//! fails at any sample is infeasible (not an error); if all are, the error reports the one
//! that came closest.
//!
//! * Exhaustive: every grid point (the paper's Fig. 4).
//! * Coarse-to-fine: a 7 × 7 grid in (x_sd, x_ed), then a 5 × 5 grid in (y_sd, y_ed), then a
//!   pattern search on the 3⁴ − 1 neighbours in all four parameters (the 8 axis moves first,
//!   the 72 diagonal ones when no axis move improves) with steps halving down to one grid
//!   cell; it stops at a point that no neighbour one cell away improves. It is a local
//!   method (trying only the axis moves at the coarser steps ends at a worse optimum for
//!   Fig. 5); a test checks it against the exhaustive grid. Candidates are cut as soon as their running minimum falls below the
//!   incumbent's (checked first at the incumbent's worst instant), which gives the same
//!   optimum as evaluating them fully.
//! * Both run on two threads: the candidates of each batch (a grid, a set of neighbours) are
//!   taken in turn by two workers, each with its own copy of the evaluator, cutting at the best
//!   margin either has reached, read at every stencil (so a candidate in evaluation is cut as
//!   soon as the other worker finds a better one; `rayon::join`: the second worker runs on the other thread if
//!   it is free, else finds the batch done), and merged by the sequential rule (largest margin,
//!   ties to the smaller grid index). A cut candidate is below a margin some candidate reaches,
//!   so which thread took which candidate, and when, changes only the work: the optimum and
//!   the number of candidates are those of one thread.
//! * [`HipFamily::LateralMidKnot`] refines the paper's optimum in five parameters (y_ms added)
//!   with [`tune`].

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use model::{IkError, Side};

use crate::body::{BodyState, HipSource, Kin, contact_changes};
use crate::error::ik_excess;
use crate::foot::{FootState, FootTrajectory};
use crate::hip::{HipParams, SteadyHip, SteadySpec};
use crate::params::{HipFamily, SearchMethod, SearchParams};
use crate::zmp::{LinkFrame, zmp_from_frames};
use model::polygon::{convex_hull, signed_margin};

/// An infeasible candidate's first failure.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Failure {
    pub(crate) params: HipParams,
    pub(crate) t: f64,
    pub(crate) leg: Side,
    pub(crate) excess: f64,
    pub(crate) source: IkError,
}

/// When an evaluation may stop: its running minimum below the bound (the search, where a tie
/// with the incumbent can still win by grid order), or not above it (the phase tuner, which
/// takes only strict improvements: a phase whose worst instant lies outside the knots being
/// tuned ties with the incumbent at every step).
/// `BelowShared`: below the best margin the search's threads have reached so far, read at each
/// stencil, so that a candidate in evaluation is cut as soon as the other thread's find is above
/// its running minimum.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Cut<'s> {
    Below(f64),
    NotAbove(f64),
    BelowShared(&'s SharedBound),
}

impl Cut<'_> {
    fn bound(self) -> f64 {
        match self {
            Cut::Below(b) | Cut::NotAbove(b) => b,
            Cut::BelowShared(s) => s.get(),
        }
    }

    /// Whether a running minimum `min` cuts the candidate.
    fn cuts(self, min: f64) -> bool {
        match self {
            Cut::Below(b) => min < b,
            Cut::NotAbove(b) => min <= b,
            Cut::BelowShared(s) => min < s.get(),
        }
    }
}

#[derive(Debug)]
enum Eval {
    Feasible { margin: f64, worst: usize },
    Pruned,
    Infeasible(Failure),
}

/// Result of a search.
#[derive(Debug, Clone)]
pub(crate) struct SearchOutcome {
    pub(crate) best: Option<(HipParams, f64)>,
    /// The infeasible candidate that came closest; meaningful only when `best` is `None` (then
    /// nothing was cut, and it is the same however the threads shared the work).
    pub(crate) closest_failure: Option<Failure>,
    pub(crate) evaluations: usize,
}

/// One instant of the window: the feet do not depend on the hip, so they are computed once.
#[derive(Clone)]
struct Instant {
    t: f64,
    feet: [FootState; 2],
}

/// A margin evaluation: instants (t − h, t, t + h) and the support polygon at t.
#[derive(Clone)]
struct Stencil {
    idx: [usize; 3],
    hull: Vec<[f64; 2]>,
    z_ref: f64,
}

/// Evaluates candidates over a window; the hip-independent parts (feet, support polygons)
/// are computed once, the link frames once per candidate and instant.
#[derive(Clone)]
pub(crate) struct Evaluator<'a> {
    kin: &'a Kin<'a>,
    spec: SteadySpec,
    dt: f64,
    instants: Vec<Instant>,
    /// Contact-change stencils first, then the regular grid in time order.
    stencils: Vec<Stencil>,
    poses: Vec<nalgebra::Isometry3<f64>>,
    frames: Vec<Vec<LinkFrame>>,
    stamp: Vec<u64>,
    generation: u64,
    /// The stencils that cut the last pruned candidates, the latest first (no repeats).
    killers: [Option<usize>; KILLERS],
    /// [`Evaluator::window_margin`]: the worst stencil of the last candidate evaluated in full
    /// (in a tuner, the incumbent's, or a near miss's).
    last_full_worst: Option<usize>,
}

/// How many recent cutting stencils an evaluator tries first: a candidate is usually cut by
/// one of the few instants where its neighbours' margins were smallest.
const KILLERS: usize = 4;

impl std::fmt::Debug for Evaluator<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Evaluator")
            .field("dt", &self.dt)
            .field("stencils", &self.stencils.len())
            .finish()
    }
}

impl<'a> Evaluator<'a> {
    /// Window `[t0, t0 + len]` sampled every `dt` (rounded to a whole number of samples), plus
    /// every contact change in it ([`contact_changes`]).
    pub(crate) fn new(
        kin: &'a Kin<'a>,
        feet: &'a [FootTrajectory; 2],
        spec: SteadySpec,
        t0: f64,
        len: f64,
        dt: f64,
    ) -> Self {
        let n = ((len / dt).round() as usize).max(4);
        let dt = len / n as f64;
        let critical = contact_changes(kin, feet, t0, t0 + len);
        let mut instants: Vec<Instant> = Vec::new();
        let push = |instants: &mut Vec<Instant>, t: f64| {
            instants.push(Instant {
                t,
                feet: [feet[0].eval(t), feet[1].eval(t)],
            });
            instants.len() - 1
        };
        let mut idx = Vec::new();
        for &c in &critical {
            let a = push(&mut instants, c - dt);
            let b = push(&mut instants, c);
            let e = push(&mut instants, c + dt);
            idx.push([a, b, e]);
        }
        let g0 = instants.len();
        for k in 0..n + 2 {
            push(&mut instants, t0 + (k as f64 - 1.0) * dt);
        }
        for i in 0..n {
            idx.push([g0 + i, g0 + i + 1, g0 + i + 2]);
        }
        let mut pts = Vec::with_capacity(8);
        let stencils = idx
            .into_iter()
            .map(|idx| {
                let b = BodyState {
                    hip: [[0.0; 3]; 3],
                    feet: instants[idx[1]].feet,
                };
                let (z_ref, _) = kin.contact_points(&b, &mut pts);
                Stencil {
                    idx,
                    hull: convex_hull(&pts),
                    z_ref,
                }
            })
            .collect();
        let m = instants.len();
        Evaluator {
            kin,
            spec,
            dt,
            instants,
            stencils,
            poses: Vec::with_capacity(kin.model.links.len()),
            frames: (0..m).map(|_| Vec::new()).collect(),
            stamp: vec![0; m],
            generation: 0,
            killers: [None; KILLERS],
            last_full_worst: None,
        }
    }

    /// Link frames of instant `j` for the current candidate.
    fn frames_at(&mut self, hip: &impl HipSource, j: usize) -> Result<(), Failure> {
        if self.stamp[j] == self.generation {
            return Ok(());
        }
        let inst = &self.instants[j];
        let b = BodyState {
            hip: hip.hip_at(inst.t),
            feet: inst.feet,
        };
        let t = inst.t;
        self.kin
            .frames(&b, &mut self.poses, &mut self.frames[j])
            .map_err(|(leg, e)| Failure {
                params: HipParams::default(),
                t,
                leg,
                excess: ik_excess(&e),
                source: e,
            })?;
        self.stamp[j] = self.generation;
        Ok(())
    }

    /// Margin of stencil `s` for the current candidate.
    fn stencil_margin(&mut self, hip: &impl HipSource, s: usize) -> Result<f64, Failure> {
        let idx = self.stencils[s].idx;
        for j in idx {
            self.frames_at(hip, j)?;
        }
        let st = &self.stencils[s];
        let zmp = zmp_from_frames(
            self.kin.model,
            &self.frames[idx[0]],
            &self.frames[idx[1]],
            &self.frames[idx[2]],
            self.dt,
            st.z_ref,
        );
        Ok(signed_margin([zmp.x, zmp.y], &st.hull))
    }

    fn evaluate(&mut self, p: &HipParams, cut: Cut<'_>, check_first: Option<usize>) -> Eval {
        let hip = SteadyHip::new(self.spec, p);
        match self.evaluate_hip(&hip, cut, check_first, KILLERS) {
            Eval::Infeasible(mut f) => {
                f.params = *p;
                Eval::Infeasible(f)
            }
            e => e,
        }
    }

    /// Margin of `hip` over the window, cut by `cut`; `check_first` and the `recent` latest
    /// cutting stencils are evaluated first.
    fn evaluate_hip(
        &mut self,
        hip: &impl HipSource,
        cut: Cut<'_>,
        check_first: Option<usize>,
        recent: usize,
    ) -> Eval {
        self.generation += 1;
        let mut min = f64::INFINITY;
        let mut worst = 0;
        // The incumbent's worst instant first, then the ones that cut the last candidates
        // (latest first), then the contact changes, then the grid. For a feasible candidate
        // the order changes only how soon it is cut, not the result: it is cut iff its minimum
        // is below the bound (or, with `Cut::NotAbove`, not above it). For an infeasible one
        // it decides which failure is met first; the callers use that only where the order is
        // fixed (see `window_margin`; the search reports a failure only when nothing was
        // feasible, so nothing was cut and no instant is remembered). Measured on the default plan (callgrind):
        // one remembered killer 53.8 M instructions in the search, two 51.7 M, four 43.9 M,
        // six to sixteen 43.3–43.5 M.
        let mut first = [None; KILLERS + 1];
        first[0] = check_first;
        for (slot, k) in first[1..]
            .iter_mut()
            .zip(&self.killers[..recent.min(KILLERS)])
        {
            *slot = k.filter(|&k| Some(k) != check_first);
        }
        let tried_first = |s: usize| first.contains(&Some(s));
        let order = first
            .into_iter()
            .flatten()
            .chain((0..self.stencils.len()).filter(|&s| !tried_first(s)));
        for s in order {
            let m = match self.stencil_margin(hip, s) {
                Ok(m) => m,
                Err(f) => return Eval::Infeasible(f),
            };
            if m < min {
                min = m;
                worst = s;
            }
            if cut.cuts(min) {
                // Move to the front (dropping the oldest if `s` is new).
                let at = self
                    .killers
                    .iter()
                    .position(|&k| k == Some(s))
                    .unwrap_or(KILLERS - 1);
                self.killers.copy_within(0..at, 1);
                self.killers[0] = Some(s);
                return Eval::Pruned;
            }
        }
        Eval::Feasible { margin: min, worst }
    }

    /// Minimum margin of one candidate over the window (no pruning).
    pub(crate) fn min_margin(&mut self, p: &HipParams) -> Result<f64, Failure> {
        match self.evaluate(p, Cut::Below(f64::NEG_INFINITY), None) {
            Eval::Feasible { margin, .. } => Ok(margin),
            Eval::Infeasible(f) => Err(f),
            Eval::Pruned => unreachable!("no bound"),
        }
    }
}

/// Grid of one parameter: `res, 2 res, …` strictly inside `(0, upper)`.
fn grid(upper: f64, res: f64) -> Vec<f64> {
    let mut v = Vec::new();
    let mut i = 1;
    while (i as f64) * res < upper - 1e-12 {
        v.push(i as f64 * res);
        i += 1;
    }
    v
}

struct State {
    visited: std::collections::HashSet<[usize; 4]>,
    best: Option<(HipParams, f64, usize, [usize; 4])>,
    closest: Option<Failure>,
    evals: usize,
}

/// The best margin reached so far by either thread of a batch (the batch's starting bound
/// at first): only ever a margin some candidate reaches, so a candidate cut below it is never
/// the optimum, whichever thread reached it and when.
#[derive(Debug)]
pub(crate) struct SharedBound(AtomicU64);

impl SharedBound {
    fn new(bound: f64) -> Self {
        SharedBound(AtomicU64::new(bound.to_bits()))
    }

    fn get(&self) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }

    /// Raises the bound to `margin` if that is higher; whether it did.
    fn raise(&self, margin: f64) -> bool {
        let mut cur = self.0.load(Ordering::Relaxed);
        while margin > f64::from_bits(cur) {
            match self.0.compare_exchange_weak(
                cur,
                margin.to_bits(),
                Ordering::Relaxed,
                Ordering::Relaxed,
            ) {
                Ok(_) => return true,
                Err(now) => cur = now,
            }
        }
        false
    }
}

/// One worker's share of a batch: takes the next candidate not yet taken until none is left,
/// cutting each at the shared bound (alone, it evaluates them all in order, each cut at the
/// best margin before it). Returns (index in `params`, result) of those it took.
fn evaluate_shared(
    ev: &mut Evaluator<'_>,
    params: &[HipParams],
    next: &AtomicUsize,
    bound: &SharedBound,
    mut first: Option<usize>,
) -> Vec<(usize, Eval)> {
    let mut out = Vec::new();
    loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        let Some(p) = params.get(i) else {
            return out;
        };
        let e = ev.evaluate(p, Cut::BelowShared(bound), first);
        if let Eval::Feasible { margin, worst } = e
            && bound.raise(margin)
        {
            first = Some(worst);
        }
        out.push((i, e));
    }
}

/// The search's evaluators: this thread's, and a copy for the second thread of every batch.
struct Pool<'e, 'a> {
    ev: &'e mut Evaluator<'a>,
    second: Option<&'e mut Evaluator<'a>>,
}

impl State {
    /// Evaluates the points not seen before, shared between the two threads as each becomes
    /// free, and takes the best with ties to the smaller grid index. The outcome does not
    /// depend on the sharing: the best of a batch is its largest margin, and a candidate cut by
    /// the shared bound is below a margin that some candidate reaches.
    fn run(&mut self, pool: &mut Pool<'_, '_>, axes: &[Vec<f64>; 4], points: &[[usize; 4]]) {
        // A point seen before needs no second look: the bound only rises.
        let fresh: Vec<[usize; 4]> = points
            .iter()
            .copied()
            .filter(|idx| self.visited.insert(*idx))
            .collect();
        self.evals += fresh.len();
        let params: Vec<HipParams> = fresh
            .iter()
            .map(|idx| HipParams {
                x_sd: axes[0][idx[0]],
                x_ed: axes[1][idx[1]],
                y_sd: axes[2][idx[2]],
                y_ed: axes[3][idx[3]],
                y_ms: None,
            })
            .collect();
        let (bound, first) = match &self.best {
            Some((_, m, w, _)) => (*m, Some(*w)),
            None => (f64::NEG_INFINITY, None),
        };
        let Pool { ev, second } = pool;
        // Both threads take the batch's candidates in turn (the other thread if it is free to
        // join in time, else this one alone; one worker without a second evaluator), each with
        // its own evaluator, cutting at the best margin either has reached.
        let next = AtomicUsize::new(0);
        let shared = SharedBound::new(bound);
        let mut evals = match second {
            Some(ev2) if params.len() >= 2 => {
                let (mut mine, theirs) = rayon::join(
                    || evaluate_shared(ev, &params, &next, &shared, first),
                    || evaluate_shared(ev2, &params, &next, &shared, first),
                );
                mine.extend(theirs);
                mine
            }
            _ => evaluate_shared(ev, &params, &next, &shared, first),
        };
        evals.sort_unstable_by_key(|(i, _)| *i);
        let evals = evals.into_iter().map(|(_, e)| e);
        for ((idx, p), e) in fresh.into_iter().zip(params).zip(evals) {
            self.record(idx, p, e);
        }
    }

    fn record(&mut self, idx: [usize; 4], p: HipParams, e: Eval) {
        match e {
            Eval::Feasible { margin, worst } => {
                let better = match &self.best {
                    None => true,
                    Some((_, m, _, bi)) => margin > *m || (margin == *m && idx < *bi),
                };
                if better {
                    self.best = Some((p, margin, worst, idx));
                }
            }
            Eval::Pruned => {}
            Eval::Infeasible(f) => {
                if self.closest.as_ref().is_none_or(|c| f.excess < c.excess) {
                    self.closest = Some(f);
                }
            }
        }
    }
}

/// Candidates per batch of the exhaustive grid.
const EXHAUSTIVE_BATCH: usize = 4096;

/// Runs the search of eq. (12) on the evaluator's window, each batch shared by two workers
/// that run on two threads when the second is free (the second with a copy of the evaluator);
/// the result is the one a single thread gives.
pub(crate) fn search(
    ev: &mut Evaluator<'_>,
    sp: &SearchParams,
    x_upper: f64,
    y_upper: f64,
) -> SearchOutcome {
    let mut copy = ev.clone();
    let mut pool = Pool {
        ev,
        second: Some(&mut copy),
    };
    search_on(&mut pool, sp, x_upper, y_upper)
}

fn search_on(
    pool: &mut Pool<'_, '_>,
    sp: &SearchParams,
    x_upper: f64,
    y_upper: f64,
) -> SearchOutcome {
    let axes = [
        grid(x_upper, sp.resolution_x),
        grid(x_upper, sp.resolution_x),
        grid(y_upper, sp.resolution_y),
        grid(y_upper, sp.resolution_y),
    ];
    let mut st = State {
        visited: Default::default(),
        best: None,
        closest: None,
        evals: 0,
    };
    if axes.iter().any(|a| a.is_empty()) {
        return SearchOutcome {
            best: None,
            closest_failure: None,
            evaluations: 0,
        };
    }
    let len = [axes[0].len(), axes[1].len(), axes[2].len(), axes[3].len()];
    match sp.method {
        SearchMethod::Exhaustive => {
            let mut batch = Vec::with_capacity(EXHAUSTIVE_BATCH);
            for a in 0..len[0] {
                for b in 0..len[1] {
                    for c in 0..len[2] {
                        for d in 0..len[3] {
                            batch.push([a, b, c, d]);
                            if batch.len() == EXHAUSTIVE_BATCH {
                                st.run(pool, &axes, &batch);
                                batch.clear();
                            }
                        }
                    }
                }
            }
            st.run(pool, &axes, &batch);
        }
        SearchMethod::CoarseToFine => {
            let coarse = |n: usize, k: usize| -> Vec<usize> {
                let mut v: Vec<usize> = (0..k)
                    .map(|j| ((n as f64) * (j as f64 + 1.0) / (k as f64 + 1.0)) as usize)
                    .map(|i| i.min(n - 1))
                    .collect();
                v.dedup();
                v
            };
            let cx = coarse(len[0], 7);
            let cy = coarse(len[2], 5);
            let mid = [len[0] / 2, len[1] / 2, len[2] / 2, len[3] / 2];
            let pts: Vec<[usize; 4]> = cx
                .iter()
                .flat_map(|&a| cx.iter().map(move |&b| [a, b, mid[2], mid[3]]))
                .collect();
            st.run(pool, &axes, &pts);
            let bx = st
                .best
                .as_ref()
                .map_or([mid[0], mid[1]], |b| [b.3[0], b.3[1]]);
            let pts: Vec<[usize; 4]> = cy
                .iter()
                .flat_map(|&c| cy.iter().map(move |&d| [bx[0], bx[1], c, d]))
                .collect();
            st.run(pool, &axes, &pts);
            if st.best.is_none() {
                // Nothing feasible on the coarse grids: try a 4-D grid of 9 × 9 × 5 × 5.
                let (gx, gy) = (coarse(len[0], 9), coarse(len[2], 5));
                let mut pts = Vec::new();
                for &a in &gx {
                    for &b in &gx {
                        for &c in &gy {
                            for &d in &gy {
                                pts.push([a, b, c, d]);
                            }
                        }
                    }
                }
                st.run(pool, &axes, &pts);
            }
            let pow2_below = |n: usize| {
                let mut s = 1;
                while s * 2 <= n.max(1) {
                    s *= 2;
                }
                s
            };
            let mut step = [
                pow2_below(len[0] / 8),
                pow2_below(len[0] / 8),
                pow2_below(len[2] / 6),
                pow2_below(len[2] / 6),
            ];
            // Neighbour offsets: the 8 along the axes first, then the 72 diagonal ones, which
            // are only tried when no axis move improves.
            let codes: Vec<[isize; 4]> = (0..81usize)
                .filter(|&c| c != 40)
                .map(|c| [0, 1, 2, 3].map(|k| ((c / 3usize.pow(k)) % 3) as isize - 1))
                .collect();
            let (axis_moves, diagonal_moves): (Vec<[isize; 4]>, Vec<[isize; 4]>) = codes
                .into_iter()
                .partition(|d| d.iter().filter(|&&x| x != 0).count() == 1);
            while let Some(centre) = st.best.as_ref().map(|b| b.3) {
                let mut moved = false;
                for moves in [&axis_moves, &diagonal_moves] {
                    let pts: Vec<[usize; 4]> = moves
                        .iter()
                        .filter_map(|d| {
                            let mut idx = [0usize; 4];
                            for k in 0..4 {
                                let v = centre[k] as isize + d[k] * step[k] as isize;
                                if v < 0 || v >= len[k] as isize {
                                    return None;
                                }
                                idx[k] = v as usize;
                            }
                            Some(idx)
                        })
                        .collect();
                    st.run(pool, &axes, &pts);
                    if st.best.as_ref().map(|b| b.3) != Some(centre) {
                        moved = true;
                        break;
                    }
                }
                if !moved {
                    if step.iter().all(|&s| s == 1) {
                        break;
                    }
                    for s in &mut step {
                        *s = (*s / 2).max(1);
                    }
                }
            }
        }
    }
    let mut best = st.best.map(|b| (b.0, b.1));
    if sp.family == HipFamily::LateralMidKnot
        && let Some((p, m)) = best
    {
        let (p, m, n) = refine_mid_knot(pool.ev, sp, p, m, x_upper, y_upper);
        best = Some((p, m));
        st.evals += n;
    }
    SearchOutcome {
        best,
        closest_failure: st.closest,
        evaluations: st.evals,
    }
}

/// Levels of halving steps of the five-parameter refinement (4, 2, 1, 1/2 grid cells).
const MID_KNOT_LEVELS: usize = 4;

/// [`HipFamily::LateralMidKnot`]: from the paper's optimum `p` (margin `m`), with y_ms started
/// where the paper's spline already passes at mid single support, all five parameters refined
/// by [`tune`]. Never worse than `p`: the start point is the paper's hip, unchanged. Returns
/// the optimum, its margin and the number of candidates evaluated.
fn refine_mid_knot(
    ev: &mut Evaluator<'_>,
    sp: &SearchParams,
    p: HipParams,
    m: f64,
    x_upper: f64,
    y_upper: f64,
) -> (HipParams, f64, usize) {
    let spec = ev.spec;
    let paper = SteadyHip::new(spec, &p);
    // Mid single support over the left foot: t_ref + (T_c + T_d)/2.
    let y_mid = paper.eval(spec.t_ref + 0.5 * (spec.tc + spec.td))[1][0];
    let start = [p.x_sd, p.x_ed, p.y_sd, p.y_ed, spec.y_left - y_mid];
    let (rx, ry) = (sp.resolution_x, sp.resolution_y);
    let step = [4.0 * rx, 4.0 * rx, 4.0 * ry, 4.0 * ry, 4.0 * ry];
    let (bx, by) = ((rx, x_upper - rx), (ry, y_upper - ry));
    // y_ms may be negative (the hip outside the ankle's line at mid single support), which is
    // where the paper's spline can pass.
    let bm = (-(y_upper - ry), y_upper - ry);
    let params = |v: &[f64; 5]| HipParams {
        x_sd: v[0],
        x_ed: v[1],
        y_sd: v[2],
        y_ed: v[3],
        y_ms: Some(v[4]),
    };
    let mut evals = 0;
    let (v, best) = tune(
        start,
        step,
        [bx, bx, by, by, bm],
        MID_KNOT_LEVELS,
        |v, bound| {
            evals += 1;
            ev.window_margin(&SteadyHip::new(spec, &params(v)), Cut::NotAbove(bound))
        },
    );
    match best {
        Some(b) if b > m => (params(&v), b, evals),
        _ => (p, m, evals),
    }
}

/// Coordinate sweeps per step size in [`tune`].
const MAX_PASSES: usize = 2;

/// Tunes free knot values `v` (each with its initial step, kept inside `bounds`) by
/// coordinate search with halving steps, maximising `objective` (the minimum margin of a
/// phase; `None` = cut: only a strict improvement is taken, so an objective may stop as soon
/// as a candidate cannot be one, and a `Some` need not be above the bound). Returns the best
/// values and objective.
pub(crate) fn tune<const N: usize>(
    mut v: [f64; N],
    mut step: [f64; N],
    bounds: [(f64, f64); N],
    levels: usize,
    mut objective: impl FnMut(&[f64; N], f64) -> Option<f64>,
) -> ([f64; N], Option<f64>) {
    let mut best = objective(&v, f64::NEG_INFINITY);
    for _ in 0..levels {
        let mut improved = true;
        let mut passes = 0;
        while improved && passes < MAX_PASSES {
            improved = false;
            passes += 1;
            for i in 0..N {
                for sgn in [1.0, -1.0] {
                    let mut c = v;
                    c[i] = (c[i] + sgn * step[i]).clamp(bounds[i].0, bounds[i].1);
                    if c[i] == v[i] {
                        continue;
                    }
                    let bound = best.unwrap_or(f64::NEG_INFINITY);
                    if let Some(m) = objective(&c, bound)
                        && best.is_none_or(|b| m > b)
                    {
                        best = Some(m);
                        v = c;
                        improved = true;
                    }
                }
            }
        }
        for s in &mut step {
            *s *= 0.5;
        }
    }
    (v, best)
}

impl Evaluator<'_> {
    /// Minimum margin of a whole-walk hip over the window; `None` if cut by `cut`. An
    /// infeasible hip scores `−1 − excess` (below any feasible margin), so that a tuner
    /// started from an infeasible point climbs toward feasibility.
    ///
    /// The score depends on which failing instant is met first, and it is compared only while
    /// the bound is itself an infeasible score (≤ −1): then the instants are taken in their
    /// fixed order (contact changes, then the grid), so the score depends on the candidate
    /// alone, not on what this evaluator saw before (for the search's evaluator, which
    /// [`refine_mid_knot`] reuses, that depends on the threads). Above it, an infeasible
    /// candidate is cut whatever it scores, and the last full evaluation's worst instant and
    /// the four latest cutting ones go first.
    pub(crate) fn window_margin(&mut self, hip: &impl HipSource, cut: Cut<'_>) -> Option<f64> {
        let bound = cut.bound();
        let (check_first, recent) = if bound > -1.0 {
            (self.last_full_worst, KILLERS)
        } else {
            (None, 0)
        };
        match self.evaluate_hip(hip, cut, check_first, recent) {
            Eval::Feasible { margin, worst } => {
                self.last_full_worst = Some(worst);
                Some(margin)
            }
            Eval::Pruned => None,
            Eval::Infeasible(f) => {
                let score = -1.0 - f.excess.min(10.0);
                (score >= bound).then_some(score)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::GaitParams;
    use crate::phases::Timeline;
    use model::{RobotModel, Terrain};

    /// The two-thread search returns what one thread returns: the same optimum to the bit, the
    /// same margin and the same number of candidates, for both methods.
    #[test]
    fn two_threads_give_the_one_thread_optimum() {
        let model = RobotModel::default_biped();
        let terrain = Terrain::flat();
        let mut gait = GaitParams::paper_fig5();
        let timeline = Timeline::new(&model, &gait, &terrain);
        let feet = timeline.feet();
        let kin = Kin::new(&model, &terrain, gait.contact_tolerance)
            .with_slack((crate::body::IK_SLACK_RAD, crate::body::IK_SLACK_M));
        let spec = timeline.steady_spec(gait.h_hmax, gait.h_hmin);
        let t0 = timeline.t_a + gait.tc;
        let ev = Evaluator::new(&kin, &feet, spec, t0, 2.0 * gait.tc, gait.search.dt);
        for (method, res) in [
            (SearchMethod::CoarseToFine, 0.005),
            (SearchMethod::Exhaustive, 0.02),
        ] {
            gait.search.method = method;
            gait.search.resolution_x = res;
            gait.search.resolution_y = res;
            let (x_up, y_up) = (0.5 * gait.ds, 0.5 * gait.step_width);
            let mut one = ev.clone();
            let mut pool = Pool {
                ev: &mut one,
                second: None,
            };
            let a = search_on(&mut pool, &gait.search, x_up, y_up);
            let mut two = ev.clone();
            let b = search(&mut two, &gait.search, x_up, y_up);
            let (pa, ma) = a.best.expect("one thread finds a hip");
            let (pb, mb) = b.best.expect("two threads find a hip");
            assert_eq!(pa, pb, "{method:?}");
            assert_eq!(ma.to_bits(), mb.to_bits(), "{method:?}");
            assert_eq!(a.evaluations, b.evaluations, "{method:?}");
            assert!(a.evaluations > 40, "{method:?}: {}", a.evaluations);
        }
    }
}
