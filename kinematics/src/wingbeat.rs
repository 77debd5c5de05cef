//! The piecewise-Legendre wingbeat: per wing and per angle a downstroke and an upstroke
//! coefficient vector, the downstroke fraction `down_up` and the wingbeat frequency.
//!
//! # Time domain
//! A wingbeat starts at the start of the downstroke. With `d = down_up` and the normalised
//! time `τ = frac(t·f) ∈ [0, 1)`, the downstroke `τ ∈ [0, d)` maps to `x = 2τ/d − 1` and the
//! upstroke `τ ∈ [d, 1)` to `x = 2(τ − d)/(1 − d) − 1`; the angle is `Σ aₙ Pₙ(x)` in radians.
//! Time derivatives follow by the chain rule: `dᵏ/dtᵏ = (dx/dt)ᵏ dᵏ/dxᵏ` with
//! `dx/dt = 2f/d` (down) or `2f/(1−d)` (up). The seed's §6.1 factor `(t_wb/t_down)ᵏ` is the same
//! scaling up to the constant `(2/t_wb)ᵏ` it leaves out.
//!
//! # Angles and signs
//! `stroke` is φ (positive: tip behind, dorsal side), `deviation` θ (positive: tip above the
//! stroke plane), `rotation` η (the leading-edge chord direction measured from −x of the stroke
//! plane towards −z; ≈ 126° in the downstroke, ≈ 45° in the upstroke for the global wingbeat).
//! The seed's table coefficients give these geometric angles for *either* wing directly; the
//! left wing is the mirror image of the right through the body's symmetry plane (see
//! [`crate::frames`]).

use serde::{Deserialize, Serialize};

use crate::legendre::series_with_derivatives;

/// Number of values in a [`Derivs`]: the angle and its first four time derivatives.
pub const N_DERIVS: usize = 5;

/// An angle and its first four time derivatives: `[rad, rad/s, rad/s², rad/s³, rad/s⁴]`.
pub type Derivs = [f64; N_DERIVS];

/// Left or right wing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Wing {
    /// The left wing (negative body y).
    Left,
    /// The right wing (positive body y).
    Right,
}

impl Wing {
    /// Both wings, left first.
    pub const BOTH: [Wing; 2] = [Wing::Left, Wing::Right];
    /// `"left"` or `"right"`.
    pub fn name(self) -> &'static str {
        match self {
            Wing::Left => "left",
            Wing::Right => "right",
        }
    }
    /// The other wing.
    pub fn other(self) -> Wing {
        match self {
            Wing::Left => Wing::Right,
            Wing::Right => Wing::Left,
        }
    }
}

/// One of the three wing kinematic angles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Angle {
    /// Stroke angle φ.
    Stroke,
    /// Deviation angle θ.
    Deviation,
    /// Rotation (pitch) angle η.
    Rotation,
}

impl Angle {
    /// All three, in the order φ, θ, η.
    pub const ALL: [Angle; 3] = [Angle::Stroke, Angle::Deviation, Angle::Rotation];
    /// `"stroke"`, `"deviation"` or `"rotation"`.
    pub fn name(self) -> &'static str {
        match self {
            Angle::Stroke => "stroke",
            Angle::Deviation => "deviation",
            Angle::Rotation => "rotation",
        }
    }
    /// Greek symbol used by the seed: `φ`, `θ`, `η`.
    pub fn symbol(self) -> &'static str {
        match self {
            Angle::Stroke => "φ",
            Angle::Deviation => "θ",
            Angle::Rotation => "η",
        }
    }
    /// The seed's default polynomial order (φ 10, θ 12, η 14).
    pub fn seed_order(self) -> usize {
        match self {
            Angle::Stroke => 10,
            Angle::Deviation => 12,
            Angle::Rotation => 14,
        }
    }
}

/// Down- or upstroke half of a wingbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum Stroke {
    /// The downstroke (first part of the wingbeat, fraction `down_up`).
    Down,
    /// The upstroke.
    Up,
}

impl Stroke {
    /// `"down"` or `"up"`.
    pub fn name(self) -> &'static str {
        match self {
            Stroke::Down => "down",
            Stroke::Up => "up",
        }
    }
}

/// A value per angle (φ, θ, η).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerAngle<T> {
    /// Stroke angle φ.
    pub stroke: T,
    /// Deviation angle θ.
    pub deviation: T,
    /// Rotation angle η.
    pub rotation: T,
}

impl<T> PerAngle<T> {
    /// The value for `a`.
    pub fn get(&self, a: Angle) -> &T {
        match a {
            Angle::Stroke => &self.stroke,
            Angle::Deviation => &self.deviation,
            Angle::Rotation => &self.rotation,
        }
    }
    /// The value for `a`, mutably.
    pub fn get_mut(&mut self, a: Angle) -> &mut T {
        match a {
            Angle::Stroke => &mut self.stroke,
            Angle::Deviation => &mut self.deviation,
            Angle::Rotation => &mut self.rotation,
        }
    }
    /// Build from a function of the angle.
    pub fn from_fn(mut f: impl FnMut(Angle) -> T) -> Self {
        PerAngle {
            stroke: f(Angle::Stroke),
            deviation: f(Angle::Deviation),
            rotation: f(Angle::Rotation),
        }
    }
    /// Apply `f` to each value.
    pub fn map<U>(&self, mut f: impl FnMut(Angle, &T) -> U) -> PerAngle<U> {
        PerAngle {
            stroke: f(Angle::Stroke, &self.stroke),
            deviation: f(Angle::Deviation, &self.deviation),
            rotation: f(Angle::Rotation, &self.rotation),
        }
    }
}

/// A value per wing.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerWing<T> {
    /// Left wing.
    pub left: T,
    /// Right wing.
    pub right: T,
}

impl<T> PerWing<T> {
    /// The value for `w`.
    pub fn get(&self, w: Wing) -> &T {
        match w {
            Wing::Left => &self.left,
            Wing::Right => &self.right,
        }
    }
    /// The value for `w`, mutably.
    pub fn get_mut(&mut self, w: Wing) -> &mut T {
        match w {
            Wing::Left => &mut self.left,
            Wing::Right => &mut self.right,
        }
    }
    /// Build from a function of the wing.
    pub fn from_fn(mut f: impl FnMut(Wing) -> T) -> Self {
        PerWing {
            left: f(Wing::Left),
            right: f(Wing::Right),
        }
    }
}

/// Legendre coefficients of one angle over one wingbeat (radians).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrokeCoeffs {
    /// Downstroke coefficients `a₀ … a_N` (rad).
    pub down: Vec<f64>,
    /// Upstroke coefficients `a₀ … a_N` (rad).
    pub up: Vec<f64>,
}

impl StrokeCoeffs {
    /// The coefficients of stroke `s`.
    pub fn get(&self, s: Stroke) -> &[f64] {
        match s {
            Stroke::Down => &self.down,
            Stroke::Up => &self.up,
        }
    }
    /// The coefficients of stroke `s`, mutably.
    pub fn get_mut(&mut self, s: Stroke) -> &mut Vec<f64> {
        match s {
            Stroke::Down => &mut self.down,
            Stroke::Up => &mut self.up,
        }
    }
}

/// Coefficients of the three angles of one wing.
pub type WingCoeffs = PerAngle<StrokeCoeffs>;

/// The three angles of one wing with their time derivatives, at one instant.
pub type WingState = PerAngle<Derivs>;

/// A full wingbeat: both wings, three angles each, down- and upstroke coefficient vectors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wingbeat {
    /// Per wing, per angle, the Legendre coefficients (rad).
    pub wings: PerWing<WingCoeffs>,
    /// Fraction of the wingbeat spent in the downstroke, in (0, 1).
    pub down_up: f64,
    /// Wingbeat frequency (Hz).
    pub frequency_hz: f64,
}

/// Jump across a stroke boundary of one angle: `upstroke-side − downstroke-side` values of the
/// angle and its 1st–4th time derivatives (rad/sᵏ).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundaryJump {
    /// Which wing.
    pub wing: Wing,
    /// Which angle.
    pub angle: Angle,
    /// Jump at supination (end of downstroke → start of upstroke).
    pub mid: Derivs,
    /// Jump at pronation (end of upstroke → start of the next downstroke).
    pub wrap: Derivs,
}

impl Wingbeat {
    /// A minimal test wingbeat (same for both wings, frequency 1 Hz): φ linear in each stroke,
    /// from `amp` to `−amp` in the downstroke and back in the upstroke (continuous in value,
    /// not in rate); θ = 0; η constant per stroke, 0.7π in the downstroke and 0.3π in the
    /// upstroke (a jump at each reversal). For doc examples and tests of the machinery only —
    /// it is not periodically smooth; φ(0) = `amp`.
    pub fn sinusoidal(amp: f64, down_up: f64) -> Self {
        // φ: down  = amp·(−x) mapped so that φ(−1) = amp, φ(1) = −amp; up = amp·x.
        let phi = StrokeCoeffs {
            down: vec![0.0, -amp],
            up: vec![0.0, amp],
        };
        let theta = StrokeCoeffs {
            down: vec![0.0],
            up: vec![0.0],
        };
        let eta = StrokeCoeffs {
            down: vec![std::f64::consts::FRAC_PI_2 * 1.4],
            up: vec![std::f64::consts::FRAC_PI_2 * 0.6],
        };
        let w = PerAngle {
            stroke: phi,
            deviation: theta,
            rotation: eta,
        };
        Wingbeat {
            wings: PerWing {
                left: w.clone(),
                right: w,
            },
            down_up,
            frequency_hz: 1.0,
        }
    }

    /// Wingbeat period (s).
    pub fn period_s(&self) -> f64 {
        1.0 / self.frequency_hz
    }

    /// The coefficients of `wing`, `angle`.
    pub fn coeffs(&self, wing: Wing, angle: Angle) -> &StrokeCoeffs {
        self.wings.get(wing).get(angle)
    }

    /// Map a time `t_s` (s, any value: the wingbeat repeats) to the stroke, the Legendre
    /// coordinate `x ∈ [-1, 1)` and `dx/dt` (1/s).
    pub fn domain(&self, t_s: f64) -> (Stroke, f64, f64) {
        let tau = (t_s * self.frequency_hz).rem_euclid(1.0);
        let d = self.down_up;
        if tau < d {
            (
                Stroke::Down,
                2.0 * tau / d - 1.0,
                2.0 * self.frequency_hz / d,
            )
        } else {
            (
                Stroke::Up,
                2.0 * (tau - d) / (1.0 - d) - 1.0,
                2.0 * self.frequency_hz / (1.0 - d),
            )
        }
    }

    /// Evaluate one angle and its first four time derivatives at time `t_s` (s).
    pub fn angle(&self, wing: Wing, angle: Angle, t_s: f64) -> Derivs {
        let (stroke, x, dxdt) = self.domain(t_s);
        eval_piece(self.coeffs(wing, angle).get(stroke), x, dxdt)
    }

    /// Evaluate one stroke piece at Legendre coordinate `x` (may be ±1 exactly).
    pub fn angle_in_stroke(&self, wing: Wing, angle: Angle, stroke: Stroke, x: f64) -> Derivs {
        let dxdt = match stroke {
            Stroke::Down => 2.0 * self.frequency_hz / self.down_up,
            Stroke::Up => 2.0 * self.frequency_hz / (1.0 - self.down_up),
        };
        eval_piece(self.coeffs(wing, angle).get(stroke), x, dxdt)
    }

    /// All three angles of `wing` with derivatives at `t_s` (s).
    pub fn wing_state(&self, wing: Wing, t_s: f64) -> WingState {
        let (stroke, x, dxdt) = self.domain(t_s);
        let c = self.wings.get(wing);
        PerAngle::from_fn(|a| eval_piece(c.get(a).get(stroke), x, dxdt))
    }

    /// Sample both wings on a uniform grid of `n` points over one wingbeat,
    /// `tᵢ = i/(n·f)` for `i = 0..n`. Returns `(t_s, left, right)` per sample.
    pub fn sample(&self, n: usize) -> Vec<(f64, WingState, WingState)> {
        (0..n)
            .map(|i| {
                let t = i as f64 / (n as f64 * self.frequency_hz);
                (
                    t,
                    self.wing_state(Wing::Left, t),
                    self.wing_state(Wing::Right, t),
                )
            })
            .collect()
    }

    /// Jumps in value and 1st–4th time derivatives at both stroke boundaries, for every wing
    /// and angle.
    pub fn continuity(&self) -> Vec<BoundaryJump> {
        let mut out = Vec::with_capacity(6);
        for wing in Wing::BOTH {
            for angle in Angle::ALL {
                let down_end = self.angle_in_stroke(wing, angle, Stroke::Down, 1.0);
                let up_start = self.angle_in_stroke(wing, angle, Stroke::Up, -1.0);
                let up_end = self.angle_in_stroke(wing, angle, Stroke::Up, 1.0);
                let down_start = self.angle_in_stroke(wing, angle, Stroke::Down, -1.0);
                let mut mid = [0.0; N_DERIVS];
                let mut wrap = [0.0; N_DERIVS];
                for k in 0..N_DERIVS {
                    mid[k] = up_start[k] - down_end[k];
                    wrap[k] = down_start[k] - up_end[k];
                }
                out.push(BoundaryJump {
                    wing,
                    angle,
                    mid,
                    wrap,
                });
            }
        }
        out
    }

    /// The largest absolute jump of derivative order `k` (0 = value) over all wings, angles and
    /// both boundaries (rad/sᵏ).
    pub fn max_jump(&self, k: usize) -> f64 {
        self.continuity()
            .iter()
            .map(|j| j.mid[k].abs().max(j.wrap[k].abs()))
            .fold(0.0, f64::max)
    }

    /// The same wingbeat with left and right wings swapped.
    pub fn swapped(&self) -> Wingbeat {
        Wingbeat {
            wings: PerWing {
                left: self.wings.right.clone(),
                right: self.wings.left.clone(),
            },
            ..self.clone()
        }
    }
}

/// Evaluate `Σ aₙ Pₙ(x)` and its time derivatives given `dx/dt`.
fn eval_piece(coeffs: &[f64], x: f64, dxdt: f64) -> Derivs {
    let mut d = [0.0; N_DERIVS];
    series_with_derivatives(coeffs, N_DERIVS - 1, x, &mut d);
    let mut s = 1.0;
    for v in d.iter_mut() {
        *v *= s;
        s *= dxdt;
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn unknown_keys_are_refused_at_every_level() {
        let wb = Wingbeat::sinusoidal(1.0, 0.6);
        let json = serde_json::to_value(&wb).expect("json");
        let back: Wingbeat = serde_json::from_value(json.clone()).expect("round trip");
        assert_eq!(back, wb);
        for path in [
            &[][..],
            &["wings"][..],
            &["wings", "left"][..],
            &["wings", "left", "stroke"][..],
        ] {
            let mut v = json.clone();
            let mut node = &mut v;
            for k in path {
                node = &mut node[*k];
            }
            node["bogus"] = serde_json::json!(1);
            let e = serde_json::from_value::<Wingbeat>(v).expect_err("unknown key");
            assert!(e.to_string().contains("bogus"), "{path:?}: {e}");
        }
    }

    #[test]
    fn domain_map_and_chain_rule() {
        let mut wb = Wingbeat::sinusoidal(1.0, 0.6);
        wb.frequency_hz = 2.0;
        // φ_down = -x => dφ/dt = -(2f/d) = -6.666...
        let s = wb.wing_state(Wing::Right, 0.01);
        assert_relative_eq!(s.stroke[1], -2.0 * 2.0 / 0.6, epsilon = 1e-12);
        // Upstroke, φ_up = x => dφ/dt = 2f/(1-d) = 10
        let s = wb.wing_state(Wing::Right, 0.4);
        assert_relative_eq!(s.stroke[1], 10.0, epsilon = 1e-12);
        // Periodic in t.
        let a = wb.angle(Wing::Left, Angle::Stroke, 0.123);
        let b = wb.angle(Wing::Left, Angle::Stroke, 0.123 + 3.0 / wb.frequency_hz);
        assert_relative_eq!(a[0], b[0], epsilon = 1e-9);
    }

    #[test]
    fn continuity_reports_eta_jump() {
        let wb = Wingbeat::sinusoidal(1.0, 0.5);
        // φ continuous in value at both boundaries, η jumps by 0.8·π/2 (up − down) mid.
        assert!(wb.max_jump(0) > 1.0);
        let j = wb
            .continuity()
            .into_iter()
            .find(|j| j.angle == Angle::Rotation)
            .unwrap();
        assert_relative_eq!(
            j.mid[0],
            -0.8 * std::f64::consts::FRAC_PI_2,
            epsilon = 1e-12
        );
        let j = wb
            .continuity()
            .into_iter()
            .find(|j| j.angle == Angle::Stroke)
            .unwrap();
        assert_relative_eq!(j.mid[0], 0.0, epsilon = 1e-12);
        assert_relative_eq!(j.wrap[0], 0.0, epsilon = 1e-12);
    }
}
