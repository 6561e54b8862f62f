//! A small in-place dense LU solver (partial pivoting) on caller-owned buffers, for the per-step contact-space system (no allocation).

/// LU factorisation with partial pivoting of the row-major `n × n` matrix `a`, in place;
/// `piv[k]` records the row swapped with row `k`. Returns `false` on a zero pivot.
pub(crate) fn lu_factor(a: &mut [f64], piv: &mut [usize], n: usize) -> bool {
    let a = &mut a[..n * n];
    for col in 0..n {
        let mut p = col;
        let mut best = a[col * n + col].abs();
        for r in col + 1..n {
            let v = a[r * n + col].abs();
            if v > best {
                best = v;
                p = r;
            }
        }
        if best.is_nan() || best <= 1e-300 {
            return false;
        }
        piv[col] = p;
        if p != col {
            let (top, bottom) = a.split_at_mut(p * n);
            top[col * n..col * n + n].swap_with_slice(&mut bottom[..n]);
        }
        let (upper, lower) = a.split_at_mut((col + 1) * n);
        let prow = &upper[col * n + col..col * n + n];
        let d = prow[0];
        for row in lower.chunks_exact_mut(n) {
            let f = row[col] / d;
            row[col] = f;
            if f != 0.0 {
                for (x, q) in row[col + 1..].iter_mut().zip(&prow[1..]) {
                    *x -= f * q;
                }
            }
        }
    }
    true
}

/// Solves with the factors of [`lu_factor`]: `b` (length `n`) becomes `x`.
pub(crate) fn lu_solve(a: &[f64], piv: &[usize], b: &mut [f64], n: usize) {
    for (k, &p) in piv[..n].iter().enumerate() {
        b.swap(k, p);
    }
    for r in 1..n {
        let row = &a[r * n..r * n + r];
        let s: f64 = row.iter().zip(&b[..r]).map(|(x, y)| x * y).sum();
        b[r] -= s;
    }
    for r in (0..n).rev() {
        let row = &a[r * n..r * n + n];
        let s: f64 = row[r + 1..]
            .iter()
            .zip(&b[r + 1..n])
            .map(|(x, y)| x * y)
            .sum();
        b[r] = (b[r] - s) / row[r];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_pivoting_system() {
        // Needs a row swap (zero leading pivot).
        let a0 = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let x = [1.0, -2.0, 3.0];
        let mut a = a0.clone();
        let mut piv = [0usize; 3];
        assert!(lu_factor(&mut a, &mut piv, 3));
        let mut b: Vec<f64> = (0..3)
            .map(|r| (0..3).map(|c| a0[r * 3 + c] * x[c]).sum())
            .collect();
        lu_solve(&a, &piv, &mut b, 3);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-12);
        }
        let mut s = vec![1.0, 2.0, 2.0, 4.0];
        assert!(!lu_factor(&mut s, &mut piv, 2));
    }
}
