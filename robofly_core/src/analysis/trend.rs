//! A straight line through a maneuver's steps: the trend of an increment against the step's
//! strength, with its statistics.
//!
//! Ordinary least squares `y = a + b·x` over the `n` finite points; `R²` is the share of the
//! variance of `y` the line explains; the 95 % interval of the slope is `b ± t·s_b` with
//! `s_b = √(SSE/(n−2) / Sxx)` and `t` the 97.5 % quantile of Student's t-distribution with
//! `n − 2` degrees of freedom ([`t_975`]), that of the intercept `a ± t·s_a` with
//! `s_a = s_b·√(Σx²/n)`. Two points give a line without an interval (`n − 2 = 0`).

use serde::Serialize;

/// The straight-line fit of one series against the step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrendFit {
    /// Points fitted (finite ones).
    pub n: usize,
    /// Slope `b` (units of y per unit of x).
    pub slope: f64,
    /// Intercept `a` (y at x = 0).
    pub intercept: f64,
    /// Coefficient of determination (1 for a perfect line; `None` for a constant y).
    pub r2: Option<f64>,
    /// Half-width of the slope's 95 % interval (`None` with fewer than three points).
    pub slope_ci95: Option<f64>,
    /// Half-width of the intercept's 95 % interval (`None` with fewer than three points).
    pub intercept_ci95: Option<f64>,
}

/// The least-squares line through the finite points of `pts` (`(x, y)`); `None` with fewer
/// than two of them or with every x the same.
pub fn fit(pts: &[(f64, f64)]) -> Option<TrendFit> {
    let p: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let n = p.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let mx = p.iter().map(|q| q.0).sum::<f64>() / nf;
    let my = p.iter().map(|q| q.1).sum::<f64>() / nf;
    let sxx: f64 = p.iter().map(|q| (q.0 - mx).powi(2)).sum();
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let syy: f64 = p.iter().map(|q| (q.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let sse: f64 = p
        .iter()
        .map(|q| (q.1 - intercept - slope * q.0).powi(2))
        .sum();
    let r2 = (syy > 0.0).then(|| (1.0 - sse / syy).clamp(0.0, 1.0));
    let (slope_ci95, intercept_ci95) = if n > 2 {
        let t = t_975(n - 2);
        let sb = (sse / (nf - 2.0) / sxx).sqrt();
        let sum_x2: f64 = p.iter().map(|q| q.0 * q.0).sum();
        (Some(t * sb), Some(t * sb * (sum_x2 / nf).sqrt()))
    } else {
        (None, None)
    };
    Some(TrendFit {
        n,
        slope,
        intercept,
        r2,
        slope_ci95,
        intercept_ci95,
    })
}

/// The 97.5 % quantile of Student's t-distribution with `df ≥ 1` degrees of freedom (the
/// factor of a two-sided 95 % interval). Exact to the printed digits of the standard tables for
/// `df ≤ 30`; above, the Cornish–Fisher expansion in `1/df` about the normal quantile
/// (Abramowitz & Stegun 26.7.5), whose error is below 10⁻⁵ there.
pub fn t_975(df: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706_2, 4.302_7, 3.182_4, 2.776_4, 2.570_6, 2.446_9, 2.364_6, 2.306_0, 2.262_2, 2.228_1,
        2.201_0, 2.178_8, 2.160_4, 2.144_8, 2.131_4, 2.119_9, 2.109_8, 2.100_9, 2.093_0, 2.086_0,
        2.079_6, 2.073_9, 2.068_7, 2.063_9, 2.059_5, 2.055_5, 2.051_8, 2.048_4, 2.045_2, 2.042_3,
    ];
    if df == 0 {
        return f64::INFINITY;
    }
    if let Some(t) = TABLE.get(df - 1) {
        return *t;
    }
    let z: f64 = 1.959_963_984_540_054;
    let v = df as f64;
    let (z3, z5, z7) = (z.powi(3), z.powi(5), z.powi(7));
    z + (z3 + z) / (4.0 * v)
        + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * v * v)
        + (3.0 * z7 + 19.0 * z5 + 17.0 * z3 - 15.0 * z) / (384.0 * v * v * v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_with_known_scatter_gives_the_textbook_numbers() {
        // y = 1 + 2x exactly: slope 2, intercept 1, R² 1, intervals 0.
        let exact: Vec<(f64, f64)> = (0..5)
            .map(|i| (i as f64 * 0.25, 1.0 + 0.5 * i as f64))
            .collect();
        let f = fit(&exact).expect("fit");
        assert_eq!(f.n, 5);
        assert!((f.slope - 2.0).abs() < 1e-12 && (f.intercept - 1.0).abs() < 1e-12);
        assert!((f.r2.expect("r2") - 1.0).abs() < 1e-12);
        assert!(f.slope_ci95.expect("ci") < 1e-12);
        // x = 0..4, y = 0, 1, 1, 3, 5 (hand-computed: Sxx 10, Sxy 12, slope 1.2, intercept
        // −0.4, SSE 1.6, SST 16, R² 0.9, s_b = √(1.6/3/10), t(3) = 3.1824).
        let pts = [(0.0, 0.0), (1.0, 1.0), (2.0, 1.0), (3.0, 3.0), (4.0, 5.0)];
        let f = fit(&pts).expect("fit");
        assert!((f.slope - 1.2).abs() < 1e-12);
        assert!((f.intercept + 0.4).abs() < 1e-12);
        assert!((f.r2.expect("r2") - 0.9).abs() < 1e-12);
        let sb = (1.6_f64 / 3.0 / 10.0).sqrt();
        assert!((f.slope_ci95.expect("ci") - 3.1824 * sb).abs() < 1e-12);
        let sa = sb * (30.0_f64 / 5.0).sqrt();
        assert!((f.intercept_ci95.expect("ci") - 3.1824 * sa).abs() < 1e-12);
        // Non-finite points are left out; two points: a line without an interval.
        let two = fit(&[(0.0, 1.0), (f64::NAN, 3.0), (1.0, 2.0)]).expect("fit");
        assert_eq!((two.n, two.slope_ci95), (2, None));
        assert!(fit(&[(1.0, 1.0), (1.0, 2.0)]).is_none());
        assert!(fit(&[(1.0, 1.0)]).is_none());
    }

    #[test]
    fn the_t_quantile_meets_the_normal_one_and_is_continuous_past_the_table() {
        assert!((t_975(3) - 3.1824).abs() < 1e-4);
        // df 30 from the expansion against the table's 2.0423.
        let z = 1.959_963_984_540_054_f64;
        let v = 30.0;
        let e = z
            + (z.powi(3) + z) / (4.0 * v)
            + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * v * v)
            + (3.0 * z.powi(7) + 19.0 * z.powi(5) + 17.0 * z.powi(3) - 15.0 * z)
                / (384.0 * v * v * v);
        assert!((e - 2.0423).abs() < 1e-4, "{e}");
        assert!((t_975(40) - 2.0211).abs() < 1e-4);
        assert!((t_975(120) - 1.9799).abs() < 1e-4);
        assert!((t_975(100_000) - z).abs() < 1e-4);
        for df in 1..200 {
            assert!(t_975(df) > t_975(df + 1));
        }
    }
}
