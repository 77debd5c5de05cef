//! Legendre polynomials `Pₙ(x)` on `[-1, 1]` and their derivatives with respect to `x`.
//!
//! Values use Bonnet's recurrence `(n+1)Pₙ₊₁ = (2n+1)xPₙ − nPₙ₋₁` (seed §6.1); the k-th
//! derivative uses `P⁽ᵏ⁾ₙ₊₁ = (2n+1)P⁽ᵏ⁻¹⁾ₙ + P⁽ᵏ⁾ₙ₋₁`, which follows from differentiating
//! `P'ₙ₊₁ − P'ₙ₋₁ = (2n+1)Pₙ` k−1 times. Both are stable for orders well beyond 20 on `[-1, 1]`.

/// Highest derivative order supported by [`basis_with_derivatives`].
pub const MAX_DERIVATIVE: usize = 4;

/// Values `P⁽ᵏ⁾ₙ(x)` for `n = 0..=order` and `k = 0..=max_deriv`.
///
/// Returns a vector of `max_deriv + 1` rows, each of length `order + 1`: `out[k][n] = dᵏPₙ/dxᵏ (x)`.
/// `max_deriv` is any non-negative integer (the recurrence holds for all k).
pub fn basis_with_derivatives(order: usize, max_deriv: usize, x: f64) -> Vec<Vec<f64>> {
    let mut out = vec![vec![0.0; order + 1]; max_deriv + 1];
    fill_basis(order, max_deriv, x, &mut out);
    out
}

/// Allocation-free form of [`basis_with_derivatives`]: `out` must have at least
/// `max_deriv + 1` rows of at least `order + 1` entries; only those entries are written.
pub fn fill_basis(order: usize, max_deriv: usize, x: f64, out: &mut [Vec<f64>]) {
    // k = 0: Bonnet.
    {
        let p = &mut out[0];
        p[0] = 1.0;
        if order >= 1 {
            p[1] = x;
        }
        for n in 1..order {
            let nf = n as f64;
            p[n + 1] = ((2.0 * nf + 1.0) * x * p[n] - nf * p[n - 1]) / (nf + 1.0);
        }
    }
    for k in 1..=max_deriv {
        let (lower, upper) = out.split_at_mut(k);
        let prev = &lower[k - 1];
        let cur = &mut upper[0];
        cur[0] = 0.0;
        if order >= 1 {
            cur[1] = prev[0];
        }
        for n in 1..order {
            cur[n + 1] = (2.0 * n as f64 + 1.0) * prev[n] + cur[n - 1];
        }
    }
}

/// `Σₙ cₙ P⁽ᵏ⁾ₙ(x)` for `k = 0..=max_deriv`, written into `out[k]` (derivatives with respect to `x`).
///
/// Uses a stack buffer for orders up to 31 and derivatives up to 4, the heap otherwise.
pub fn series_with_derivatives(coeffs: &[f64], max_deriv: usize, x: f64, out: &mut [f64]) {
    if coeffs.is_empty() {
        out[..=max_deriv].iter_mut().for_each(|v| *v = 0.0);
        return;
    }
    let order = coeffs.len() - 1;
    const N: usize = 32;
    if order < N && max_deriv <= MAX_DERIVATIVE {
        // prev/cur rolling rows on the stack.
        let mut prev = [0.0f64; N];
        let mut cur = [0.0f64; N];
        prev[0] = 1.0;
        if order >= 1 {
            prev[1] = x;
        }
        for n in 1..order {
            let nf = n as f64;
            prev[n + 1] = ((2.0 * nf + 1.0) * x * prev[n] - nf * prev[n - 1]) / (nf + 1.0);
        }
        out[0] = dot(coeffs, &prev[..=order]);
        for slot in out.iter_mut().take(max_deriv + 1).skip(1) {
            cur[0] = 0.0;
            if order >= 1 {
                cur[1] = prev[0];
            }
            for n in 1..order {
                cur[n + 1] = (2.0 * n as f64 + 1.0) * prev[n] + cur[n - 1];
            }
            *slot = dot(coeffs, &cur[..=order]);
            std::mem::swap(&mut prev, &mut cur);
        }
    } else {
        let b = basis_with_derivatives(order, max_deriv, x);
        for (k, row) in b.iter().enumerate() {
            out[k] = dot(coeffs, row);
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `P⁽ᵏ⁾ₙ(±1)` in closed form: `P⁽ᵏ⁾ₙ(1) = Π_{j<k} (n(n+1) − j(j+1)) / (2ʲ⁺¹ (j+1))`,
/// and `P⁽ᵏ⁾ₙ(−1) = (−1)ⁿ⁺ᵏ P⁽ᵏ⁾ₙ(1)`. Used for boundary rows and as a test oracle.
pub fn endpoint_derivative(n: usize, k: usize, at_plus_one: bool) -> f64 {
    let nn = (n * (n + 1)) as f64;
    let mut v = 1.0;
    for j in 0..k {
        let jj = (j * (j + 1)) as f64;
        v *= (nn - jj) / (2.0 * (j as f64 + 1.0));
    }
    if at_plus_one || (n + k) % 2 == 0 {
        v
    } else {
        -v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    #[test]
    fn low_orders_match_closed_forms() {
        let x = 0.37;
        let b = basis_with_derivatives(4, 4, x);
        assert_relative_eq!(b[0][2], 0.5 * (3.0 * x * x - 1.0), epsilon = 1e-15);
        assert_relative_eq!(b[0][3], 0.5 * (5.0 * x.powi(3) - 3.0 * x), epsilon = 1e-15);
        assert_relative_eq!(b[1][3], 0.5 * (15.0 * x * x - 3.0), epsilon = 1e-14);
        assert_relative_eq!(b[2][3], 15.0 * x, epsilon = 1e-14);
        assert_relative_eq!(b[3][3], 15.0, epsilon = 1e-14);
        assert_relative_eq!(b[4][3], 0.0, epsilon = 1e-14);
        assert_relative_eq!(b[4][4], 105.0, epsilon = 1e-12);
    }

    #[test]
    fn endpoints_match_closed_form_to_order_30() {
        for n in 0..=30 {
            let bp = basis_with_derivatives(30, 4, 1.0);
            let bm = basis_with_derivatives(30, 4, -1.0);
            for k in 0..=4 {
                let ep = endpoint_derivative(n, k, true);
                let em = endpoint_derivative(n, k, false);
                assert_relative_eq!(bp[k][n], ep, max_relative = 1e-11, epsilon = 1e-9);
                assert_relative_eq!(bm[k][n], em, max_relative = 1e-11, epsilon = 1e-9);
            }
        }
        // P'_n(1) = n(n+1)/2
        assert_relative_eq!(endpoint_derivative(14, 1, true), 105.0);
    }

    #[test]
    fn orthogonality_order_24() {
        // Gauss–Legendre-free check: ∫ P_m P_n dx = 2/(2n+1) δ_mn by fine midpoint rule.
        let n_pts = 20000;
        let order = 24;
        let mut gram = vec![vec![0.0; order + 1]; order + 1];
        for i in 0..n_pts {
            let x = -1.0 + (i as f64 + 0.5) * 2.0 / n_pts as f64;
            let b = basis_with_derivatives(order, 0, x);
            for (m, row) in gram.iter_mut().enumerate() {
                for (n, g) in row.iter_mut().enumerate() {
                    *g += b[0][m] * b[0][n] * 2.0 / n_pts as f64;
                }
            }
        }
        for (m, row) in gram.iter().enumerate() {
            for (n, g) in row.iter().enumerate() {
                let expect = if m == n {
                    2.0 / (2.0 * n as f64 + 1.0)
                } else {
                    0.0
                };
                assert!((g - expect).abs() < 2e-4, "m={m} n={n} {g}");
            }
        }
    }

    proptest! {
        #[test]
        fn derivatives_match_finite_differences(x in -0.95f64..0.95, order in 0usize..22) {
            let h = 1e-5;
            // Two derivatives more than compared: the central difference's own error is
            // h²/6 · f‴ of the differenced function, and it is allowed for (near a zero of
            // the derivative compared, a bound relative to that derivative alone fails the
            // exact value: P₁₅⁗(0.8799) = −8.25 while P₁₅⁽⁶⁾ there is ≈ 4e8).
            let b0 = basis_with_derivatives(order, 6, x);
            let bp = basis_with_derivatives(order, 6, x + h);
            let bm = basis_with_derivatives(order, 6, x - h);
            for k in 0..4 {
                for n in 0..=order {
                    let fd = (bp[k][n] - bm[k][n]) / (2.0 * h);
                    let truncation = h * h / 6.0 * b0[k + 3][n].abs();
                    let rounding = 1e-15 * (1.0 + b0[k][n].abs()) / h;
                    let tol = 1e-6 * (1.0 + b0[k + 1][n].abs()) + 2.0 * (truncation + rounding);
                    prop_assert!((fd - b0[k + 1][n]).abs() < tol,
                        "k={} n={} fd={} exact={} tol={}", k, n, fd, b0[k + 1][n], tol);
                }
            }
        }

        #[test]
        fn series_equals_basis_dot(coeffs in proptest::collection::vec(-1.0f64..1.0, 1..36), x in -1.0f64..1.0) {
            let mut s = [0.0; 5];
            series_with_derivatives(&coeffs, 4, x, &mut s);
            let b = basis_with_derivatives(coeffs.len() - 1, 4, x);
            for k in 0..=4 {
                let d: f64 = coeffs.iter().zip(&b[k]).map(|(c, p)| c * p).sum();
                prop_assert!((d - s[k]).abs() <= 1e-9 * (1.0 + d.abs()));
            }
        }
    }
}
