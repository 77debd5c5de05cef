//! Continuous-time linear filters, discretised exactly for an input that varies linearly
//! across each step (first-order hold), so they are accurate for any step length: a rig loop
//! at 1 ms sees the same 200 Hz mount resonance as a 10 µs loop, only sampled more coarsely.
//! The discretisation is cached per step length.

use nalgebra::Matrix4;
use serde::{Deserialize, Serialize};

/// A unit-DC-gain second-order system `x'' + 2ζω x' + ω² x = ω² u`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct SecondOrder {
    omega: f64,
    zeta: f64,
    x: f64,
    v: f64,
    u_prev: f64,
    /// (dt bits, rows x and v of exp(M dt) for the augmented state [x, v, u, u']).
    #[serde(skip)]
    cache: Option<(u64, [[f64; 4]; 2])>,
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
            cache: None,
        }
    }

    fn transition(&mut self, dt: f64) -> [[f64; 4]; 2] {
        if let Some((bits, e)) = self.cache
            && bits == dt.to_bits()
        {
            return e;
        }
        let w2 = self.omega * self.omega;
        let c = 2.0 * self.zeta * self.omega;
        #[rustfmt::skip]
        let m = Matrix4::new(
            0.0, 1.0, 0.0, 0.0,
            -w2, -c,  w2,  0.0,
            0.0, 0.0, 0.0, 1.0,
            0.0, 0.0, 0.0, 0.0,
        ) * dt;
        let e = m.exp();
        let rows = [
            [e[(0, 0)], e[(0, 1)], e[(0, 2)], e[(0, 3)]],
            [e[(1, 0)], e[(1, 1)], e[(1, 2)], e[(1, 3)]],
        ];
        self.cache = Some((dt.to_bits(), rows));
        rows
    }

    /// Advance by `dt` (s) to input `u` (linear in between); returns the output.
    pub(crate) fn step(&mut self, u: f64, dt: f64) -> f64 {
        let e = self.transition(dt);
        let slope = (u - self.u_prev) / dt;
        let y = [self.x, self.v, self.u_prev, slope];
        let dot = |r: &[f64; 4]| r[0] * y[0] + r[1] * y[1] + r[2] * y[2] + r[3] * y[3];
        self.x = dot(&e[0]);
        self.v = dot(&e[1]);
        self.u_prev = u;
        self.x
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

    /// Advance by `dt` (s) to input `u` (linear in between); returns the output.
    pub(crate) fn step(&mut self, u: f64, dt: f64) -> f64 {
        let wh = self.omega * dt;
        let one_minus_e = -(-wh).exp_m1();
        let slope = (u - self.u_prev) / dt;
        self.x = (1.0 - one_minus_e) * self.x
            + one_minus_e * self.u_prev
            + slope * (dt - one_minus_e / self.omega);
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

    /// Exact for a step input at any step length: compare with the analytic step response.
    #[test]
    fn second_order_exact_at_coarse_steps() {
        let (fnat, zeta) = (200.0, 0.05);
        let w = 2.0 * std::f64::consts::PI * fnat;
        let wd = w * (1.0f64 - zeta * zeta).sqrt();
        for dt in [1e-3, 3e-4, 1e-5] {
            // Input 1 from t = 0⁺ on, output at rest at 0.
            let mut f = SecondOrder::at_rest(fnat, zeta, 0.0);
            f.u_prev = 1.0;
            for k in 1..=20 {
                let t = k as f64 * dt;
                let x = f.step(1.0, dt);
                let exact =
                    1.0 - (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin());
                assert!((x - exact).abs() < 1e-9, "dt {dt} t {t}: {x} vs {exact}");
            }
        }
    }

    #[test]
    fn first_order_exact_at_coarse_steps() {
        let mut f = FirstOrder::at_rest(50.0, 0.0);
        f.u_prev = 1.0;
        let w = 2.0 * std::f64::consts::PI * 50.0;
        for k in 1..=10 {
            let t = k as f64 * 2e-3;
            let x = f.step(1.0, 2e-3);
            assert!((x - (1.0 - (-w * t).exp())).abs() < 1e-12);
        }
    }
}
