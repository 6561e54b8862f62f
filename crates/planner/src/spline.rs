//! Third-order (cubic) spline interpolation on arbitrary knots (App. B, eqs. 15–18, with the
//! ERRATA corrections).
//!
//! A spline is stored as its knots `t_j`, values `f_j` and second derivatives `M_j`; on
//! `[t_j, t_{j+1}]`, with `h_j = t_{j+1} − t_j` (eq. 15 as corrected):
//!
//! `S(t) = M_j (t_{j+1} − t)³ / (6 h_j) + M_{j+1} (t − t_j)³ / (6 h_j)
//!        + (f_j − M_j h_j² / 6) (t_{j+1} − t) / h_j + (f_{j+1} − M_{j+1} h_j² / 6) (t − t_j) / h_j`.
//!
//! The `M_j` solve the tridiagonal system (16)–(17); the end rows depend on the [`End`]
//! condition. Periodic splines solve a cyclic tridiagonal system by Sherman–Morrison. Both
//! solvers are O(n). Derivation: `docs/math/spline.md`.

use smallvec::SmallVec;

/// Knot data and solver scratch: the hip's and the feet's splines have a few knots each, kept
/// inline (no allocation); a longer spline (the ground offset over a whole walk) spills to the
/// heap.
type Buf = SmallVec<[f64; 8]>;

/// End condition of a non-periodic spline.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    /// Given end slope `S'` (eq. 18 generalised: `2 M_1 + M_2 = 6 ((f_2 − f_1) / h_1 − v) / h_1`).
    Clamped(f64),
    /// `S'' = 0` at the end.
    Natural,
    /// Given end second derivative `S'' = a`.
    SecondDerivative(f64),
    /// Given end slope *and* second derivative. A cubic spline has one free end condition, so
    /// one auxiliary knot is inserted in the middle of the end interval; its value is chosen so
    /// that `S''` takes the given value (superposition of clamped splines, still O(n)). Used to
    /// join a spline C² to a stationary segment or to another spline.
    ClampedC2 {
        /// End slope `S'`.
        slope: f64,
        /// End second derivative `S''`.
        accel: f64,
    },
}

/// A cubic spline; see the module documentation for the formula.
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    t: Buf,
    f: Buf,
    m: Buf,
    periodic: bool,
}

/// Why a spline cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SplineError {
    /// Fewer knots than the end conditions need.
    #[error("a spline needs at least {needed} knots, got {got}")]
    TooFewKnots {
        /// Minimum.
        needed: usize,
        /// Given.
        got: usize,
    },
    /// Knot times not strictly increasing, or values not matching.
    #[error("knot times must be strictly increasing: t[{index}] = {t_prev} then {t_next}")]
    NotIncreasing {
        /// Index of the first offending knot.
        index: usize,
        /// Previous time, s.
        t_prev: f64,
        /// Offending time, s.
        t_next: f64,
    },
    /// Different numbers of knot times and values.
    #[error("{times} knot times but {values} values")]
    LengthMismatch {
        /// Number of times.
        times: usize,
        /// Number of values.
        values: usize,
    },
}

/// Solves `a_i x_{i−1} + b_i x_i + c_i x_{i+1} = d_i` (Thomas algorithm, O(n)); `a[0]` and
/// `c[n−1]` are ignored. The matrix must be diagonally dominant (all spline systems are).
pub fn solve_tridiagonal(a: &[f64], b: &[f64], c: &[f64], d: &[f64]) -> Vec<f64> {
    tridiagonal(a, b, c, d).into_vec()
}

fn tridiagonal(a: &[f64], b: &[f64], c: &[f64], d: &[f64]) -> Buf {
    let n = b.len();
    assert!(n > 0 && a.len() == n && c.len() == n && d.len() == n);
    let mut cp = Buf::from_elem(0.0, n);
    let mut dp = Buf::from_elem(0.0, n);
    cp[0] = c[0] / b[0];
    dp[0] = d[0] / b[0];
    for i in 1..n {
        let den = b[i] - a[i] * cp[i - 1];
        cp[i] = if i + 1 < n { c[i] / den } else { 0.0 };
        dp[i] = (d[i] - a[i] * dp[i - 1]) / den;
    }
    let mut x = dp;
    for i in (0..n - 1).rev() {
        x[i] -= cp[i] * x[i + 1];
    }
    x
}

/// Solves the cyclic system `a_i x_{i−1} + b_i x_i + c_i x_{i+1} = d_i` with indices modulo
/// n (so `a[0]` multiplies `x[n−1]` and `c[n−1]` multiplies `x[0]`), by Sherman–Morrison on
/// the tridiagonal solver: O(n). Needs n ≥ 3 (n = 2 is handled as a dense 2 × 2 system).
pub fn solve_cyclic(a: &[f64], b: &[f64], c: &[f64], d: &[f64]) -> Vec<f64> {
    cyclic(a, b, c, d).into_vec()
}

fn cyclic(a: &[f64], b: &[f64], c: &[f64], d: &[f64]) -> Buf {
    let n = b.len();
    assert!(n >= 2 && a.len() == n && c.len() == n && d.len() == n);
    if n == 2 {
        // [b0, a0 + c0; a1 + c1, b1]
        let (p, q, r, s) = (b[0], a[0] + c[0], a[1] + c[1], b[1]);
        let det = p * s - q * r;
        return Buf::from_slice(&[(d[0] * s - q * d[1]) / det, (p * d[1] - r * d[0]) / det]);
    }
    let gamma = -b[0];
    let mut bb = Buf::from_slice(b);
    bb[0] -= gamma;
    bb[n - 1] -= c[n - 1] * a[0] / gamma;
    let x = tridiagonal(a, &bb, c, d);
    let mut u = Buf::from_elem(0.0, n);
    u[0] = gamma;
    u[n - 1] = c[n - 1];
    let z = tridiagonal(a, &bb, c, &u);
    let fact = (x[0] + a[0] * x[n - 1] / gamma) / (1.0 + z[0] + a[0] * z[n - 1] / gamma);
    x.iter().zip(&z).map(|(xi, zi)| xi - fact * zi).collect()
}

fn check_knots(t: &[f64], f: &[f64], needed: usize) -> Result<(), SplineError> {
    if t.len() != f.len() {
        return Err(SplineError::LengthMismatch {
            times: t.len(),
            values: f.len(),
        });
    }
    if t.len() < needed {
        return Err(SplineError::TooFewKnots {
            needed,
            got: t.len(),
        });
    }
    for i in 1..t.len() {
        // Written so that NaN fails too.
        if t[i].partial_cmp(&t[i - 1]) != Some(std::cmp::Ordering::Greater) {
            return Err(SplineError::NotIncreasing {
                index: i,
                t_prev: t[i - 1],
                t_next: t[i],
            });
        }
    }
    Ok(())
}

/// Second derivatives of the spline with simple end conditions (no [`End::ClampedC2`]).
fn solve_simple(t: &[f64], f: &[f64], start: End, end: End) -> Buf {
    let n = t.len();
    let mut a = Buf::from_elem(0.0, n);
    let b = Buf::from_elem(2.0, n);
    let mut c = Buf::from_elem(0.0, n);
    let mut d = Buf::from_elem(0.0, n);
    for j in 1..n - 1 {
        let (h0, h1) = (t[j] - t[j - 1], t[j + 1] - t[j]);
        // eq. (17): a_j = h_{j−1} / (h_j + h_{j−1}), b_j = 1 − a_j, d_j = 6 (c_j − c_{j−1}) / (h_j + h_{j−1}).
        a[j] = h0 / (h0 + h1);
        c[j] = 1.0 - a[j];
        d[j] = 6.0 * ((f[j + 1] - f[j]) / h1 - (f[j] - f[j - 1]) / h0) / (h0 + h1);
    }
    let h1 = t[1] - t[0];
    match start {
        End::Clamped(v) => {
            // ERRATA item 2: 2 M_1 + M_2 = 6 ((f_2 − f_1)/h_1 − v) / h_1.
            c[0] = 1.0;
            d[0] = 6.0 * ((f[1] - f[0]) / h1 - v) / h1;
        }
        End::Natural => d[0] = 0.0,
        End::SecondDerivative(acc) => d[0] = 2.0 * acc,
        End::ClampedC2 { .. } => unreachable!("handled by Spline::new"),
    }
    let hn = t[n - 1] - t[n - 2];
    match end {
        End::Clamped(v) => {
            // d_n = 6 (v − (f_n − f_{n−1}) / h_{n−1}) / h_{n−1}.
            a[n - 1] = 1.0;
            d[n - 1] = 6.0 * (v - (f[n - 1] - f[n - 2]) / hn) / hn;
        }
        End::Natural => d[n - 1] = 0.0,
        End::SecondDerivative(acc) => d[n - 1] = 2.0 * acc,
        End::ClampedC2 { .. } => unreachable!("handled by Spline::new"),
    }
    tridiagonal(&a, &b, &c, &d)
}

impl Spline {
    /// Spline through `(t[j], f[j])` with the given end conditions. Needs ≥ 2 knots.
    pub fn new(t: &[f64], f: &[f64], start: End, end: End) -> Result<Spline, SplineError> {
        check_knots(t, f, 2)?;
        let c2_start = matches!(start, End::ClampedC2 { .. });
        let c2_end = matches!(end, End::ClampedC2 { .. });
        if !c2_start && !c2_end {
            let m = solve_simple(t, f, start, end);
            return Ok(Spline {
                t: Buf::from_slice(t),
                f: Buf::from_slice(f),
                m,
                periodic: false,
            });
        }
        // Insert auxiliary knots in the middle of the end intervals; their values u are the
        // unknowns that make S'' match. S'' at the ends is affine in u: superpose.
        let mut tt = Buf::from_slice(t);
        let mut ff = Buf::from_slice(f);
        let mut aux: SmallVec<[usize; 2]> = SmallVec::new();
        if c2_end {
            let n = tt.len();
            let tm = 0.5 * (tt[n - 2] + tt[n - 1]);
            let fm = 0.5 * (ff[n - 2] + ff[n - 1]);
            tt.insert(n - 1, tm);
            ff.insert(n - 1, fm);
            aux.push(n - 1);
        }
        if c2_start {
            let tm = 0.5 * (tt[0] + tt[1]);
            let fm = 0.5 * (ff[0] + ff[1]);
            tt.insert(1, tm);
            ff.insert(1, fm);
            for a in &mut aux {
                *a += 1;
            }
            aux.insert(0, 1);
        }
        let simple = |e: End| match e {
            End::ClampedC2 { slope, .. } => End::Clamped(slope),
            other => other,
        };
        let (s0, s1) = (simple(start), simple(end));
        let n = tt.len();
        // Targets: the second derivative at each C² end.
        let mut targets: SmallVec<[(usize, f64); 2]> = SmallVec::new();
        if let End::ClampedC2 { accel, .. } = start {
            targets.push((0usize, accel));
        }
        if let End::ClampedC2 { accel, .. } = end {
            targets.push((n - 1, accel));
        }
        let base = solve_simple(&tt, &ff, s0, s1);
        // Influence of a unit change of each auxiliary value (zero slopes, zero data elsewhere).
        let zero_end = |e: End| match e {
            End::Clamped(_) => End::Clamped(0.0),
            End::SecondDerivative(_) | End::Natural => End::Natural,
            End::ClampedC2 { .. } => End::Clamped(0.0),
        };
        let infl: SmallVec<[Buf; 2]> = aux
            .iter()
            .map(|&k| {
                let mut e = Buf::from_elem(0.0, n);
                e[k] = 1.0;
                solve_simple(&tt, &e, zero_end(s0), zero_end(s1))
            })
            .collect();
        // Solve for the corrections du (1 or 2 unknowns).
        let du: [f64; 2] = if aux.len() == 1 {
            let (row, acc) = targets[0];
            [(acc - base[row]) / infl[0][row], 0.0]
        } else {
            let (r0, a0) = targets[0];
            let (r1, a1) = targets[1];
            let (p, q, r, s) = (infl[0][r0], infl[1][r0], infl[0][r1], infl[1][r1]);
            let (e0, e1) = (a0 - base[r0], a1 - base[r1]);
            let det = p * s - q * r;
            [(e0 * s - q * e1) / det, (p * e1 - r * e0) / det]
        };
        let mut m = base;
        for (k, &idx) in aux.iter().enumerate() {
            ff[idx] += du[k];
            for (mj, ij) in m.iter_mut().zip(&infl[k]) {
                *mj += du[k] * ij;
            }
        }
        Ok(Spline {
            t: tt,
            f: ff,
            m,
            periodic: false,
        })
    }

    /// Periodic spline through `(t[j], f[j])`, period `t[n−1] − t[0]`; `f[n−1]` must equal
    /// `f[0]` (the last knot closes the period). Slope and second derivative are periodic
    /// (eq. 9 for the hip). Needs ≥ 3 knots (2 distinct in a period).
    pub fn periodic(t: &[f64], f: &[f64]) -> Result<Spline, SplineError> {
        check_knots(t, f, 3)?;
        let n = t.len() - 1; // unknowns M_0 .. M_{n−1}, M_n = M_0
        let mut a = Buf::from_elem(0.0, n);
        let mut b = Buf::from_elem(2.0, n);
        let mut c = Buf::from_elem(0.0, n);
        let mut d = Buf::from_elem(0.0, n);
        for j in 0..n {
            let (h0, fp) = if j == 0 {
                (t[n] - t[n - 1], f[n - 1])
            } else {
                (t[j] - t[j - 1], f[j - 1])
            };
            let h1 = t[j + 1] - t[j];
            let fnext = f[j + 1];
            a[j] = h0 / (h0 + h1);
            c[j] = 1.0 - a[j];
            b[j] = 2.0;
            d[j] = 6.0 * ((fnext - f[j]) / h1 - (f[j] - fp) / h0) / (h0 + h1);
        }
        let mut m = cyclic(&a, &b, &c, &d);
        m.push(m[0]);
        let mut ff = Buf::from_slice(f);
        ff[n] = f[0];
        Ok(Spline {
            t: Buf::from_slice(t),
            f: ff,
            m,
            periodic: true,
        })
    }

    /// First knot time, s.
    pub fn t_start(&self) -> f64 {
        self.t[0]
    }

    /// Last knot time, s.
    pub fn t_end(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// Knot times (including auxiliary knots of [`End::ClampedC2`]).
    pub fn knots(&self) -> &[f64] {
        &self.t
    }

    /// Second derivatives `M_j` at the knots.
    pub fn second_derivatives(&self) -> &[f64] {
        &self.m
    }

    /// Value, first and second derivative at `t`. Outside the knots a periodic spline wraps;
    /// other splines extend their end cubic.
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let n = self.t.len();
        let mut t = t;
        if self.periodic {
            t = self.t[0] + wrap(t - self.t[0], self.t[n - 1] - self.t[0]);
        }
        let j = self.t[1..n - 1].partition_point(|&x| x <= t);
        self.eval_piece(j, t)
    }

    /// Value, slope and second derivative of the cubic of interval `j` at `t`.
    fn eval_piece(&self, j: usize, t: f64) -> [f64; 3] {
        let (t0, t1) = (self.t[j], self.t[j + 1]);
        let h = t1 - t0;
        let (m0, m1, f0, f1) = (self.m[j], self.m[j + 1], self.f[j], self.f[j + 1]);
        let (u, v) = (t1 - t, t - t0);
        let s = m0 * u * u * u / (6.0 * h)
            + m1 * v * v * v / (6.0 * h)
            + (f0 - m0 * h * h / 6.0) * u / h
            + (f1 - m1 * h * h / 6.0) * v / h;
        let ds =
            -m0 * u * u / (2.0 * h) + m1 * v * v / (2.0 * h) + (f1 - f0) / h - (m1 - m0) * h / 6.0;
        let dds = (m0 * u + m1 * v) / h;
        [s, ds, dds]
    }

    /// Value at `t`.
    pub fn value(&self, t: f64) -> f64 {
        self.eval(t)[0]
    }
}

/// `d.rem_euclid(p)` for a period `p > 0`, to the bit, without the remainder's software
/// division where it is not needed: in the first period it is `d` itself, in the second
/// `d − p` (exact: Sterbenz's lemma), which is what the exact remainder gives there. The
/// search's windows lie in the first two periods of the steady hip.
fn wrap(d: f64, p: f64) -> f64 {
    if (0.0..p).contains(&d) {
        d
    } else if (p..2.0 * p).contains(&d) {
        d - p
    } else {
        d.rem_euclid(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn knots_from(gaps: &[f64]) -> Vec<f64> {
        let mut t = vec![0.3];
        for g in gaps {
            let last = *t.last().unwrap();
            t.push(last + g);
        }
        t
    }

    proptest! {
        /// The periodic wrap is `rem_euclid` to the bit, in and beyond its two fast periods.
        #[test]
        fn wrap_is_rem_euclid(d in -5.0f64..5.0, p in 0.1f64..2.0, k in 0usize..4) {
            // Also exactly on the period's multiples.
            let d = if k == 0 { (d / p).round() * p } else { d };
            prop_assert_eq!(wrap(d, p).to_bits(), d.rem_euclid(p).to_bits());
        }
    }

    /// Both cubics meeting at every interior knot agree in value, slope and curvature there.
    fn c2_at_knots(s: &Spline, tol: f64) {
        for j in 1..s.knots().len() - 1 {
            let tk = s.knots()[j];
            let l = s.eval_piece(j - 1, tk);
            let r = s.eval_piece(j, tk);
            let scale = 1.0 + l[0].abs().max(l[1].abs()).max(l[2].abs());
            for k in 0..3 {
                assert!(
                    (l[k] - r[k]).abs() < tol * scale,
                    "derivative {k} jumps at {tk}: {l:?} {r:?}"
                );
            }
        }
    }

    #[test]
    fn reproduces_a_cubic_exactly() {
        // A cubic is its own clamped spline.
        let p = |t: f64| 1.0 - 2.0 * t + 0.5 * t * t + 0.7 * t * t * t;
        let dp = |t: f64| -2.0 + t + 2.1 * t * t;
        let ddp = |t: f64| 1.0 + 4.2 * t;
        let t = [0.0, 0.3, 1.1, 1.5, 2.4];
        let f: Vec<f64> = t.iter().map(|&x| p(x)).collect();
        let s = Spline::new(&t, &f, End::Clamped(dp(0.0)), End::Clamped(dp(2.4))).unwrap();
        let c2 = Spline::new(
            &t,
            &f,
            End::ClampedC2 {
                slope: dp(0.0),
                accel: ddp(0.0),
            },
            End::ClampedC2 {
                slope: dp(2.4),
                accel: ddp(2.4),
            },
        )
        .unwrap();
        for i in 0..=50 {
            let x = 2.4 * i as f64 / 50.0;
            for sp in [&s, &c2] {
                let [v, d, dd] = sp.eval(x);
                assert!((v - p(x)).abs() < 1e-10, "{x}: {v} vs {}", p(x));
                assert!((d - dp(x)).abs() < 1e-9);
                assert!((dd - ddp(x)).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn clamped_zero_slope_matches_errata_first_row() {
        // ERRATA item 2: 2 M1 + M2 = 6 (f2 − f1) / h1².
        let t = [0.0, 0.4, 1.0];
        let f = [0.0, 1.0, 0.5];
        let s = Spline::new(&t, &f, End::Clamped(0.0), End::Clamped(0.0)).unwrap();
        let m = s.second_derivatives();
        assert!((2.0 * m[0] + m[1] - 6.0 * (f[1] - f[0]) / 0.16).abs() < 1e-12);
        assert!((m[1] + 2.0 * m[2] + 6.0 * (f[2] - f[1]) / 0.36).abs() < 1e-12);
        assert!(s.eval(0.0)[1].abs() < 1e-12 && s.eval(1.0)[1].abs() < 1e-12);
    }

    #[test]
    fn natural_ends_have_zero_curvature() {
        let t = [0.0, 1.0, 2.5, 3.0];
        let f = [1.0, -1.0, 2.0, 0.0];
        let s = Spline::new(&t, &f, End::Natural, End::SecondDerivative(3.0)).unwrap();
        assert!(s.eval(0.0)[2].abs() < 1e-12);
        assert!((s.eval(3.0)[2] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn two_knot_c2_both_ends() {
        let s = Spline::new(
            &[0.0, 1.0],
            &[0.0, 1.0],
            End::ClampedC2 {
                slope: 0.0,
                accel: 0.0,
            },
            End::ClampedC2 {
                slope: 0.5,
                accel: -0.2,
            },
        )
        .unwrap();
        let a = s.eval(0.0);
        let b = s.eval(1.0);
        assert!(a[0].abs() < 1e-12 && a[1].abs() < 1e-12 && a[2].abs() < 1e-12);
        assert!((b[0] - 1.0).abs() < 1e-12 && (b[1] - 0.5).abs() < 1e-12);
        assert!((b[2] + 0.2).abs() < 1e-12);
        c2_at_knots(&s, 1e-6);
    }

    #[test]
    fn cyclic_solver_matches_dense() {
        let n = 6;
        let a: Vec<f64> = (0..n).map(|i| 0.3 + 0.05 * i as f64).collect();
        let c: Vec<f64> = (0..n).map(|i| 0.6 - 0.04 * i as f64).collect();
        let b = vec![2.0; n];
        let d: Vec<f64> = (0..n).map(|i| (i as f64 * 1.3).sin()).collect();
        let x = solve_cyclic(&a, &b, &c, &d);
        for i in 0..n {
            let lhs = a[i] * x[(i + n - 1) % n] + b[i] * x[i] + c[i] * x[(i + 1) % n];
            assert!((lhs - d[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn periodic_is_periodic() {
        let t = [0.0, 0.18, 0.9];
        let f = [0.1, -0.2, 0.1];
        let s = Spline::periodic(&t, &f).unwrap();
        let a = s.eval(0.0);
        let b = s.eval(0.9 - 1e-12);
        assert!((a[1] - b[1]).abs() < 1e-9 && (a[2] - b[2]).abs() < 1e-9);
        let c = s.eval(0.9 + 0.3);
        let d = s.eval(0.3);
        assert!((c[0] - d[0]).abs() < 1e-12);
        c2_at_knots(&s, 1e-6);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]
        #[test]
        fn through_knots_and_c2(gaps in proptest::collection::vec(0.05f64..2.0, 2..9),
                                 vals in proptest::collection::vec(-3.0f64..3.0, 10),
                                 v0 in -1.0f64..1.0, a1 in -1.0f64..1.0, kind in 0usize..4) {
            let t = knots_from(&gaps);
            let f: Vec<f64> = vals[..t.len()].to_vec();
            let (e0, e1) = match kind {
                0 => (End::Clamped(v0), End::Clamped(-v0)),
                1 => (End::Natural, End::Natural),
                2 => (End::ClampedC2 { slope: v0, accel: a1 }, End::Clamped(0.0)),
                _ => (End::ClampedC2 { slope: v0, accel: a1 }, End::ClampedC2 { slope: 0.0, accel: 0.0 }),
            };
            let s = Spline::new(&t, &f, e0, e1).unwrap();
            for (tk, fk) in t.iter().zip(&f) {
                prop_assert!((s.value(*tk) - fk).abs() < 1e-9);
            }
            if let End::ClampedC2 { slope, accel } = e0 {
                let x = s.eval(t[0]);
                prop_assert!((x[1] - slope).abs() < 1e-8 && (x[2] - accel).abs() < 1e-7);
            }
            if let End::Clamped(v) = e0 {
                prop_assert!((s.eval(t[0])[1] - v).abs() < 1e-9);
            }
            c2_at_knots(&s, 1e-6);
            // periodic on the same knots
            let mut fp = f.clone();
            let n = fp.len();
            fp[n - 1] = fp[0];
            let p = Spline::periodic(&t, &fp).unwrap();
            for (tk, fk) in t.iter().zip(&fp) {
                prop_assert!((p.value(*tk) - fk).abs() < 1e-9);
            }
            let a = p.eval(t[0]);
            let b = p.eval(t[n - 1] - 1e-13);
            prop_assert!((a[1] - b[1]).abs() < 1e-6 && (a[2] - b[2]).abs() < 1e-6);
            c2_at_knots(&p, 1e-6);
        }
    }
}
