//! Wing planform (chord distribution `c(r)`) and its blade-element discretisation.
//!
//! # Span coordinates
//! `r` is the distance along the span axis from the wing joint (rotation centre, m). The
//! wing itself covers `r ∈ [r₀, r₀ + R]`, with `r₀` the root offset (distance from the joint to
//! the wing root) and `R` the wing length. The non-dimensional moments of area follow
//! Ellington (1984) and the seed (§3.2), measured from the wing root:
//!
//! ```text
//! S = ∫ c ds,     r̂ₖᵏ = (1 / (S Rᵏ)) ∫ c(s) sᵏ ds,    s = r − r₀ ∈ [0, R]
//! ```
//!
//! so `r̂₂²` ("r̂₂²(S)" in the seed) is the normalised second moment of area.
//!
//! # Shapes
//! * [`ChordShape::Beta`]: Ellington's beta-distribution planform
//!   `c(s) = (S/R) · ŝ^(p−1) (1−ŝ)^(q−1) / B(p, q)`, `ŝ = s/R`, which has
//!   `r̂₁ = p/(p+q)` and `r̂₂² = p(p+1)/((p+q)(p+q+1))`. [`Planform::beta_matched`] picks
//!   `p, q` for a requested `r̂₂²`, using Ellington's insect-wing correlation
//!   `r̂₂ = 0.929 r̂₁^0.732` for the missing second condition.
//! * [`ChordShape::Table`]: piecewise-linear `(s, c)` rows from a measured outline.
//!
//! # Defaults
//! * Fly ([`Planform::fly`]): `R = 3.0 mm`, `r̂₂² = 0.40` (seed §3.2), area `S = 2.665 mm²`.
//!   The seed (§4.1) gives no wing area; it follows from its wing-mass relation
//!   `m_w = L_w · A_w · ρ_cuticle · h_w` with `L_w = 3.0 mm`, `ρ_cuticle = 1200 kg/m³
//!   = 1.2·10⁻⁶ kg/mm³` (printed as "kg·mm⁻²", a misprint), `h_w = 5.4·10⁻⁴` and "a single wing
//!   weighs 0.28 % of the fly's mass" (`m_fly = 1.85·10⁻⁶ kg`):
//!   `A_w = 0.0028 · 1.85·10⁻⁶ / (3.0 · 1.2·10⁻⁶ · 5.4·10⁻⁴) mm² = 2.665 mm²`
//!   ([`fly_wing_area_from_mass_relation_m2`]).
//! * Robot ([`Planform::robot`]): `R = 230 mm`, `r̂₂² = 0.35` (seed §3.2). The seed gives no robot
//!   wing area; the default keeps the fly's aspect ratio `R²/S` (area scaled by
//!   `(230/3)²`, 0.01566 m²). Use a measured table for a real wing.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors in a planform definition.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanformError {
    /// A table row holds a NaN or infinite value.
    #[error("planform table row {row}: {column} = {value} is not a finite number")]
    NotFinite {
        /// Row index (0-based).
        row: usize,
        /// `"r"` or `"chord"`.
        column: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Span positions must increase strictly from row to row.
    #[error(
        "planform table row {row}: r = {value} m is not greater than the previous row's r = {previous} m (r must increase strictly)"
    )]
    NotIncreasing {
        /// Row index (0-based).
        row: usize,
        /// This row's r (m).
        value: f64,
        /// Previous row's r (m).
        previous: f64,
    },
    /// A chord is negative.
    #[error("planform table row {row}: chord = {value} m is negative")]
    NegativeChord {
        /// Row index (0-based).
        row: usize,
        /// The chord (m).
        value: f64,
    },
    /// A table row has a negative span position.
    #[error(
        "planform table row {row}: r = {value} m is negative (r is measured from the wing root, ≥ 0)"
    )]
    NegativeRadius {
        /// Row index (0-based).
        row: usize,
        /// The span position (m).
        value: f64,
    },
    /// Fewer than two rows, or zero total area.
    #[error("planform table: {reason}")]
    Degenerate {
        /// What is wrong.
        reason: String,
    },
    /// The number of blade elements is outside `1..=MAX_BLADE_ELEMENTS`.
    #[error("n_elements = {value} must be in 1..={max} blade elements per wing")]
    ElementCount {
        /// The number asked for.
        value: usize,
        /// Largest accepted ([`MAX_BLADE_ELEMENTS`]).
        max: usize,
    },
    /// A scalar parameter is out of range.
    #[error("planform parameter {name} = {value} is out of range ({limit})")]
    Parameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// The allowed range.
        limit: &'static str,
    },
}

/// Most blade elements per wing accepted by [`Planform::blade_elements`]. The loads converge
/// long before (50 elements agree with 1000 to ~1e-4); the bound keeps a typo from allocating
/// gigabytes or running for hours.
pub const MAX_BLADE_ELEMENTS: usize = 10_000;

/// Fly mass of the seed, Drosophila hydei average (§4.1), kg.
pub const FLY_MASS_KG: f64 = 1.85e-6;
/// Fly wing length of the seed (§3.2, §4.1), m.
pub const FLY_WING_LENGTH_M: f64 = 3.0e-3;
/// Fly `r̂₂²` of the seed (§3.2).
pub const FLY_R2_SQ: f64 = 0.40;
/// RoboFly wing length (§3.2), m.
pub const ROBOT_WING_LENGTH_M: f64 = 0.230;
/// RoboFly `r̂₂²` (§3.2; a notch at the base lowers it).
pub const ROBOT_R2_SQ: f64 = 0.35;

/// Fly wing area from the seed's wing-mass relation (§4.1), m²; see the module docs.
pub fn fly_wing_area_from_mass_relation_m2() -> f64 {
    let wing_mass_kg = 0.0028 * FLY_MASS_KG;
    let length_mm = FLY_WING_LENGTH_M * 1e3;
    let rho_kg_mm3 = 1200.0 * 1e-9;
    let h = 5.4e-4;
    let area_mm2 = wing_mass_kg / (length_mm * rho_kg_mm3 * h);
    area_mm2 * 1e-6
}

/// The chord distribution along the span, `s` from the wing root.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ChordShape {
    /// Beta-distribution planform with exponents `p, q > 0` scaled to the planform's area.
    Beta {
        /// Exponent `p` (root side).
        p: f64,
        /// Exponent `q` (tip side).
        q: f64,
    },
    /// Piecewise-linear rows `(s, c)`: span position from the root (m) and chord (m).
    Table(Vec<(f64, f64)>),
}

/// A wing planform.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Planform {
    /// Wing length `R`, root to tip (m).
    pub length_m: f64,
    /// Root offset `r₀`: distance from the joint (rotation axis) to the wing root (m).
    pub root_offset_m: f64,
    /// Wing area `S` of one wing (m²).
    pub area_m2: f64,
    /// Chord distribution.
    pub shape: ChordShape,
}

/// One blade element (spanwise strip).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BladeElement {
    /// Distance of the element centre from the joint along the span (m).
    pub radius_m: f64,
    /// Mean chord over the element (m).
    pub chord_m: f64,
    /// Spanwise width `Δr` (m).
    pub width_m: f64,
}

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, n = 9; relative error ~1e-15).
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

fn ln_beta(p: f64, q: f64) -> f64 {
    ln_gamma(p) + ln_gamma(q) - ln_gamma(p + q)
}

/// Regularised incomplete beta `I_x(p, q)` by its continued fraction (Lentz).
fn inc_beta(x: f64, p: f64, q: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    if x > (p + 1.0) / (p + q + 2.0) {
        return 1.0 - inc_beta(1.0 - x, q, p);
    }
    let front = (p * x.ln() + q * (1.0 - x).ln() - ln_beta(p, q)).exp() / p;
    let tiny = 1e-300;
    let mut f = 1.0;
    let mut c = 1.0;
    let mut d = 0.0;
    for i in 0..400 {
        let m = (i / 2) as f64;
        let num = if i == 0 {
            1.0
        } else if i % 2 == 0 {
            m * (q - m) * x / ((p + 2.0 * m - 1.0) * (p + 2.0 * m))
        } else {
            -((p + m) * (p + q + m) * x) / ((p + 2.0 * m) * (p + 2.0 * m + 1.0))
        };
        d = 1.0 + num * d;
        if d.abs() < tiny {
            d = tiny;
        }
        d = 1.0 / d;
        c = 1.0 + num / c;
        if c.abs() < tiny {
            c = tiny;
        }
        let cd = c * d;
        f *= cd;
        if (1.0 - cd).abs() < 1e-15 {
            break;
        }
    }
    front * (f - 1.0)
}

impl Planform {
    /// A beta-distribution planform of length `length_m` (m), area `area_m2` (m²) and
    /// normalised second moment `r2_sq` (`r̂₂²`), no root offset. `p, q` from
    /// `r̂₁ = (r̂₂/0.929)^(1/0.732)` (Ellington) and the beta moments.
    pub fn beta_matched(length_m: f64, area_m2: f64, r2_sq: f64) -> Result<Self, PlanformError> {
        check_positive("length_m", length_m)?;
        check_positive("area_m2", area_m2)?;
        if !(r2_sq.is_finite() && r2_sq > 0.0 && r2_sq < 1.0) {
            return Err(PlanformError::Parameter {
                name: "r2_sq",
                value: r2_sq,
                limit: "0 < r̂₂² < 1",
            });
        }
        let r1 = (r2_sq.sqrt() / 0.929).powf(1.0 / 0.732);
        // r̂₂² = m (p+1)/(p+q+1) with m = r̂₁ = p/(p+q), n = p+q.
        let denom = r2_sq - r1 * r1;
        let n = (r1 - r2_sq) / denom;
        if !(denom > 0.0 && n.is_finite() && n > 0.0) {
            return Err(PlanformError::Parameter {
                name: "r2_sq",
                value: r2_sq,
                limit: "r̂₁² < r̂₂² < r̂₁ with Ellington's r̂₁(r̂₂); roughly 0.2–0.6",
            });
        }
        let p = r1 * n;
        let q = n - p;
        Ok(Planform {
            length_m,
            root_offset_m: 0.0,
            area_m2,
            shape: ChordShape::Beta { p, q },
        })
    }

    /// The seed's fly wing: 3.0 mm, 2.665 mm², `r̂₂² = 0.40` (see module docs).
    pub fn fly() -> Self {
        Planform::beta_matched(
            FLY_WING_LENGTH_M,
            fly_wing_area_from_mass_relation_m2(),
            FLY_R2_SQ,
        )
        .expect("the fly defaults are valid")
    }

    /// The RoboFly wing: 230 mm, `r̂₂² = 0.35`, area at the fly's aspect ratio (assumption).
    pub fn robot() -> Self {
        let s = ROBOT_WING_LENGTH_M / FLY_WING_LENGTH_M;
        Planform::beta_matched(
            ROBOT_WING_LENGTH_M,
            fly_wing_area_from_mass_relation_m2() * s * s,
            ROBOT_R2_SQ,
        )
        .expect("the robot defaults are valid")
    }

    /// A planform from table rows `(s, c)`: span position from the wing root (m, strictly
    /// increasing, first row at `s = 0` is not required: chord is zero outside the table) and
    /// chord (m, ≥ 0). Wing length is the last row's `s`; area is the trapezoid integral.
    pub fn from_table(rows: &[(f64, f64)], root_offset_m: f64) -> Result<Self, PlanformError> {
        if !(root_offset_m.is_finite() && root_offset_m >= 0.0) {
            return Err(PlanformError::Parameter {
                name: "root_offset_m",
                value: root_offset_m,
                limit: "finite and ≥ 0",
            });
        }
        if rows.len() < 2 {
            return Err(PlanformError::Degenerate {
                reason: format!("needs at least 2 rows, got {}", rows.len()),
            });
        }
        for (i, &(r, c)) in rows.iter().enumerate() {
            if !r.is_finite() {
                return Err(PlanformError::NotFinite {
                    row: i,
                    column: "r",
                    value: r,
                });
            }
            if !c.is_finite() {
                return Err(PlanformError::NotFinite {
                    row: i,
                    column: "chord",
                    value: c,
                });
            }
            if r < 0.0 {
                return Err(PlanformError::NegativeRadius { row: i, value: r });
            }
            if c < 0.0 {
                return Err(PlanformError::NegativeChord { row: i, value: c });
            }
            if i > 0 && r <= rows[i - 1].0 {
                return Err(PlanformError::NotIncreasing {
                    row: i,
                    value: r,
                    previous: rows[i - 1].0,
                });
            }
        }
        let area: f64 = rows
            .windows(2)
            .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
            .sum();
        if area <= 0.0 {
            return Err(PlanformError::Degenerate {
                reason: "all chords are zero (zero area)".into(),
            });
        }
        Ok(Planform {
            length_m: rows[rows.len() - 1].0,
            root_offset_m,
            area_m2: area,
            shape: ChordShape::Table(rows.to_vec()),
        })
    }

    /// The same planform with a root offset `r₀` (m).
    pub fn with_root_offset(mut self, root_offset_m: f64) -> Self {
        self.root_offset_m = root_offset_m;
        self
    }

    /// The same shape scaled uniformly (span and chord) to wing length `length_m` (m).
    pub fn scaled_to_length(mut self, length_m: f64) -> Self {
        let k = length_m / self.length_m;
        self.length_m = length_m;
        self.root_offset_m *= k;
        self.area_m2 *= k * k;
        if let ChordShape::Table(rows) = &mut self.shape {
            for r in rows.iter_mut() {
                r.0 *= k;
                r.1 *= k;
            }
        }
        self
    }

    /// Chord at span position `s` from the wing root (m); zero outside `[0, R]`.
    pub fn chord_at(&self, s: f64) -> f64 {
        match &self.shape {
            ChordShape::Beta { p, q } => {
                let x = s / self.length_m;
                if !(0.0..=1.0).contains(&x) {
                    return 0.0;
                }
                let lnb = ln_beta(*p, *q);
                let v = ((p - 1.0) * x.ln() + (q - 1.0) * (1.0 - x).ln() - lnb).exp();
                if v.is_finite() {
                    self.area_m2 / self.length_m * v
                } else {
                    0.0
                }
            }
            ChordShape::Table(rows) => table_chord(rows, s),
        }
    }

    /// Area between `s = 0` and `s` (m²).
    fn cumulative_area(&self, s: f64) -> f64 {
        match &self.shape {
            ChordShape::Beta { p, q } => {
                self.area_m2 * inc_beta((s / self.length_m).clamp(0.0, 1.0), *p, *q)
            }
            ChordShape::Table(rows) => {
                let mut a = 0.0;
                for w in rows.windows(2) {
                    let (s0, c0) = w[0];
                    let (s1, c1) = w[1];
                    if s <= s0 {
                        break;
                    }
                    let e = s.min(s1);
                    let ce = c0 + (c1 - c0) * (e - s0) / (s1 - s0);
                    a += 0.5 * (c0 + ce) * (e - s0);
                }
                a
            }
        }
    }

    /// Normalised k-th moment of area about the wing root, `r̂ₖ = (∫c sᵏ ds / (S Rᵏ))^(1/k)`
    /// (numerical quadrature for tables; closed form for the beta shape).
    pub fn r_hat(&self, k: u32) -> f64 {
        let kk = k as f64;
        let m = match &self.shape {
            ChordShape::Beta { p, q } => (ln_beta(p + kk, *q) - ln_beta(*p, *q)).exp(),
            ChordShape::Table(rows) => {
                // Exact for piecewise-linear c: integrate c(s) sᵏ on each segment by Gauss–
                // Legendre with 8 points (exact for polynomial degree ≤ 15).
                let mut acc = 0.0;
                for w in rows.windows(2) {
                    acc += gauss8(w[0].0, w[1].0, |s| table_chord(rows, s) * s.powi(k as i32));
                }
                acc / (self.area_m2 * self.length_m.powi(k as i32))
            }
        };
        m.powf(1.0 / kk)
    }

    /// `r̂₂²`, the normalised second moment of area.
    pub fn r2_sq(&self) -> f64 {
        self.r_hat(2).powi(2)
    }

    /// `n` equal-width blade elements over the wing, element chord = mean chord over the
    /// element (so `Σ c Δr = S` exactly), element radius = element centre measured from the
    /// joint (`r₀ + s`).
    ///
    /// `n` must lie in `1..=`[`MAX_BLADE_ELEMENTS`] ([`PlanformError::ElementCount`]).
    pub fn blade_elements(&self, n: usize) -> Result<Vec<BladeElement>, PlanformError> {
        if !(1..=MAX_BLADE_ELEMENTS).contains(&n) {
            return Err(PlanformError::ElementCount {
                value: n,
                max: MAX_BLADE_ELEMENTS,
            });
        }
        let ds = self.length_m / n as f64;
        let mut prev = 0.0;
        Ok((0..n)
            .map(|i| {
                let s1 = ds * (i + 1) as f64;
                let a1 = self.cumulative_area(s1);
                let chord = (a1 - prev) / ds;
                prev = a1;
                BladeElement {
                    radius_m: self.root_offset_m + ds * (i as f64 + 0.5),
                    chord_m: chord,
                    width_m: ds,
                }
            })
            .collect())
    }
}

fn check_positive(name: &'static str, v: f64) -> Result<(), PlanformError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(PlanformError::Parameter {
            name,
            value: v,
            limit: "finite and > 0",
        })
    }
}

fn table_chord(rows: &[(f64, f64)], s: f64) -> f64 {
    let (first, last) = (rows[0], rows[rows.len() - 1]);
    if s < first.0 || s > last.0 {
        return 0.0;
    }
    let i = rows.partition_point(|r| r.0 <= s).clamp(1, rows.len() - 1);
    let (s0, c0) = rows[i - 1];
    let (s1, c1) = rows[i];
    c0 + (c1 - c0) * (s - s0) / (s1 - s0)
}

fn gauss8(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    const X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
    let mut acc = 0.0;
    for (x, w) in X.iter().zip(W) {
        acc += w * (f(m - h * x) + f(m + h * x));
    }
    acc * h
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn fly_area_from_mass_relation() {
        assert_relative_eq!(
            fly_wing_area_from_mass_relation_m2(),
            2.665e-6,
            max_relative = 1e-3
        );
    }

    #[test]
    fn beta_matches_area_and_r2() {
        for (pf, r2) in [(Planform::fly(), 0.40), (Planform::robot(), 0.35)] {
            assert_relative_eq!(pf.r2_sq(), r2, epsilon = 1e-10);
            let el = pf.blade_elements(50).unwrap();
            let area: f64 = el.iter().map(|e| e.chord_m * e.width_m).sum();
            assert_relative_eq!(area, pf.area_m2, max_relative = 1e-9);
            let m2: f64 = el
                .iter()
                .map(|e| e.chord_m * e.width_m * e.radius_m.powi(2))
                .sum();
            assert_relative_eq!(
                m2 / (pf.area_m2 * pf.length_m.powi(2)),
                r2,
                max_relative = 2e-3
            );
            // Ellington's correlation holds for r̂₁.
            assert_relative_eq!(pf.r_hat(2), 0.929 * pf.r_hat(1).powf(0.732), epsilon = 1e-9);
        }
    }

    #[test]
    fn chord_integrates_to_area() {
        let pf = Planform::fly();
        let n = 20000;
        let ds = pf.length_m / n as f64;
        let a: f64 = (0..n)
            .map(|i| pf.chord_at((i as f64 + 0.5) * ds) * ds)
            .sum();
        assert_relative_eq!(a, pf.area_m2, max_relative = 1e-3);
        assert_relative_eq!(
            pf.cumulative_area(pf.length_m),
            pf.area_m2,
            max_relative = 1e-12
        );
    }

    #[test]
    fn table_rectangle() {
        let pf = Planform::from_table(&[(0.0, 1.0), (2.0, 1.0)], 0.5).unwrap();
        assert_relative_eq!(pf.area_m2, 2.0);
        assert_relative_eq!(pf.r2_sq(), 1.0 / 3.0, epsilon = 1e-12);
        let el = pf.blade_elements(4).unwrap();
        assert_relative_eq!(el[0].radius_m, 0.75);
        assert_relative_eq!(el[3].chord_m, 1.0, epsilon = 1e-12);
        // Triangle c = s: r̂₂² = ∫s³/(S R²) = (R⁴/4)/((R²/2) R²) = 1/2.
        let tri = Planform::from_table(&[(0.0, 0.0), (1.0, 1.0)], 0.0).unwrap();
        assert_relative_eq!(tri.r2_sq(), 0.5, epsilon = 1e-12);
        let scaled = tri.clone().scaled_to_length(3.0);
        assert_relative_eq!(scaled.area_m2, 4.5);
        assert_relative_eq!(scaled.r2_sq(), 0.5, epsilon = 1e-12);
    }

    #[test]
    fn table_errors_name_the_row() {
        let e = Planform::from_table(&[(0.0, 1.0), (1.0, 1.0), (0.5, 1.0)], 0.0).unwrap_err();
        assert_eq!(
            e,
            PlanformError::NotIncreasing {
                row: 2,
                value: 0.5,
                previous: 1.0
            }
        );
        assert!(e.to_string().contains("row 2"));
        let e = Planform::from_table(&[(0.0, 1.0), (1.0, -0.1)], 0.0).unwrap_err();
        assert_eq!(
            e,
            PlanformError::NegativeChord {
                row: 1,
                value: -0.1
            }
        );
        let e = Planform::from_table(&[(0.0, 1.0), (f64::NAN, 1.0)], 0.0).unwrap_err();
        assert!(matches!(
            e,
            PlanformError::NotFinite {
                row: 1,
                column: "r",
                ..
            }
        ));
        let e = Planform::from_table(&[(0.0, 1.0), (1.0, f64::INFINITY)], 0.0).unwrap_err();
        assert!(matches!(
            e,
            PlanformError::NotFinite {
                row: 1,
                column: "chord",
                ..
            }
        ));
        assert!(Planform::from_table(&[(0.0, 1.0)], 0.0).is_err());
        assert!(Planform::from_table(&[(0.0, 0.0), (1.0, 0.0)], 0.0).is_err());
        assert!(Planform::beta_matched(1.0, 1.0, 0.95).is_err());
        assert!(Planform::beta_matched(-1.0, 1.0, 0.4).is_err());
        assert!(Planform::fly().blade_elements(0).is_err());
        let e = Planform::fly()
            .blade_elements(1_000_000_000)
            .expect_err("1e9 elements");
        assert_eq!(
            e,
            PlanformError::ElementCount {
                value: 1_000_000_000,
                max: MAX_BLADE_ELEMENTS
            }
        );
        assert!(e.to_string().contains("n_elements = 1000000000"), "{e}");
        assert_eq!(
            Planform::fly()
                .blade_elements(MAX_BLADE_ELEMENTS)
                .expect("the maximum is accepted")
                .len(),
            MAX_BLADE_ELEMENTS
        );
    }
}
