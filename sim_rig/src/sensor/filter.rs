//! Continuous-time linear filters integrated with the trapezoidal rule (A-stable for any step).

use serde::{Deserialize, Serialize};

/// A unit-DC-gain second-order system `x'' + 2ζω x' + ω² x = ω² u`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct SecondOrder {
    omega: f64,
    zeta: f64,
    x: f64,
    v: f64,
    u_prev: f64,
}

impl SecondOrder {
    /// At rest at input `u` (x = u, x' = 0).
    pub(crate) fn at_rest(natural_frequency_hz: f64, damping_ratio: f64, u: f64) -> Self {
        SecondOrder {
            omega: 2.0 * std::f64::consts::PI * natural_frequency_hz,
            zeta: damping_ratio,
            x: u,
            v: 0.0,
            u_prev: u,
        }
    }

    /// Advance by `dt` (s) to input `u`; returns the output.
    pub(crate) fn step(&mut self, u: f64, dt: f64) -> f64 {
        let w2 = self.omega * self.omega;
        let c = 2.0 * self.zeta * self.omega;
        let h = 0.5 * dt;
        // (I − hA) y₁ = (I + hA) y₀ + h B (u₀ + u₁), A = [[0, 1], [−ω², −c]], B = [0, ω²].
        let r0 = self.x + h * self.v;
        let r1 = self.v + h * (-w2 * self.x - c * self.v) + h * w2 * (self.u_prev + u);
        // M = [[1, −h], [hω², 1 + hc]]
        let det = 1.0 + h * c + h * h * w2;
        let x = ((1.0 + h * c) * r0 + h * r1) / det;
        let v = (r1 - h * w2 * r0) / det;
        self.x = x;
        self.v = v;
        self.u_prev = u;
        x
    }
}

/// A unit-DC-gain first-order low-pass `x' = ω_c (u − x)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct FirstOrder {
    omega: f64,
    x: f64,
    u_prev: f64,
}

impl FirstOrder {
    /// At rest at input `u`.
    pub(crate) fn at_rest(cutoff_hz: f64, u: f64) -> Self {
        FirstOrder {
            omega: 2.0 * std::f64::consts::PI * cutoff_hz,
            x: u,
            u_prev: u,
        }
    }

    /// Advance by `dt` (s) to input `u`; returns the output.
    pub(crate) fn step(&mut self, u: f64, dt: f64) -> f64 {
        let a = 0.5 * self.omega * dt;
        self.x = ((1.0 - a) * self.x + a * (self.u_prev + u)) / (1.0 + a);
        self.u_prev = u;
        self.x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gain<F: FnMut(f64, f64) -> f64>(mut f: F, freq: f64, dt: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * freq;
        let n_settle = (2.0 / dt) as usize;
        let n = (20.0 / freq / dt) as usize;
        let (mut s, mut c) = (0.0, 0.0);
        for k in 0..n_settle + n {
            let t = k as f64 * dt;
            let y = f(t, (w * t).sin());
            if k >= n_settle {
                s += y * (w * t).sin();
                c += y * (w * t).cos();
            }
        }
        2.0 * (s * s + c * c).sqrt() / n as f64
    }

    #[test]
    fn second_order_resonance_peak_and_dc() {
        let dt = 1e-5;
        let mut f = SecondOrder::at_rest(100.0, 0.05, 0.0);
        let g = gain(|_, u| f.step(u, dt), 100.0, dt);
        assert!((g - 10.0).abs() < 0.2, "peak gain {g} vs 1/(2ζ) = 10");
        let mut f = SecondOrder::at_rest(100.0, 0.7, 3.0);
        for _ in 0..10 {
            assert!((f.step(3.0, 1e-3) - 3.0).abs() < 1e-12);
        }
    }

    #[test]
    fn first_order_corner() {
        let dt = 1e-5;
        let mut f = FirstOrder::at_rest(50.0, 0.0);
        let g = gain(|_, u| f.step(u, dt), 50.0, dt);
        assert!((g - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01, "{g}");
    }
}
