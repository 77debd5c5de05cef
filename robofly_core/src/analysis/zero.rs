//! The sensor's zero, taken as the lab does: at rest in the park pose before each block of
//! conditions and after the last one.
//!
//! A strain-gauge transducer reads its loads against an offset it had at power-up, which
//! then wanders with its temperature. The seed's operators tared the sensor before and after
//! a run; a sweep does the same in the recording: every baseline segment (the global wingbeat
//! that opens each drift block, and its repeat after the last block) starts with the wings
//! held at rest in the park pose (`tare_s`), and the mean reading over the second half of the
//! hold is a **zero**. It goes into the bag with the condition's record (`zero_from_ns`,
//! `zero_to_ns`), so `robofly report` finds it again. The zero is the reading at rest with the
//! wings' static load at the park pose taken off like everywhere else (`static_load =
//! "model"`), so what is left is the sensor's own offset; with `static_load = "none"` it also
//! holds the static load at the park pose, as a hardware tare there would.
//!
//! Applied: a condition whose averaging window is centred at rig time `t` between the zeros
//! `z_j` (at `t_j`) and `z_{j+1}` has
//!
//! ```text
//! z(t) = z_j + (z_{j+1} − z_j)·(t − t_j)/(t_{j+1} − t_j)
//! ```
//!
//! subtracted from its mean: an offset that drifts linearly in time between two zeros is
//! removed exactly (the mean of a linear drift over a window is its value at the window's
//! middle). Before the first zero the first is used, after the last one the last (marked:
//! an open end, e.g. an interrupted run). A zero whose samples are flagged (saturated, held)
//! is not used. The baseline's repeats then remove what drift is left relative to the first
//! baseline ([`super::drift`]), which with the zero applied is the drift of the loads, not of
//! the sensor.

/// One zero: where it was taken and what it read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZeroPoint {
    /// Rig time the zero belongs to: the middle of its samples (s).
    pub t_s: f64,
    /// Mean reading at rest (sensor frame, N and N·m), static load taken off as for any window.
    pub mean: [f64; 6],
}

/// The zero at rig time `t_s`: interpolated between the zeros around it (`zeros` in time
/// order); held at the first before it and at the last after it (`open = true` after the
/// last). `None` without any zero.
pub fn zero_at(zeros: &[ZeroPoint], t_s: f64) -> Option<([f64; 6], bool)> {
    let after = zeros.partition_point(|z| z.t_s <= t_s);
    match (after.checked_sub(1).map(|i| zeros[i]), zeros.get(after)) {
        (Some(a), Some(b)) => {
            let w = (t_s - a.t_s) / (b.t_s - a.t_s);
            Some((
                std::array::from_fn(|i| a.mean[i] + (b.mean[i] - a.mean[i]) * w),
                false,
            ))
        }
        (Some(a), None) => Some((a.mean, true)),
        (None, Some(b)) => Some((b.mean, false)),
        (None, None) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_linear_offset_is_removed_exactly_between_zeros_and_held_outside() {
        // An offset a + b·t on every axis, zeroed at t = 10 s and 70 s.
        let off = |t: f64| -> [f64; 6] { std::array::from_fn(|i| 0.5 * i as f64 + 0.01 * t) };
        let zeros = [
            ZeroPoint {
                t_s: 10.0,
                mean: off(10.0),
            },
            ZeroPoint {
                t_s: 70.0,
                mean: off(70.0),
            },
        ];
        for t in [10.0, 25.0, 40.0, 69.9, 70.0] {
            let (z, open) = zero_at(&zeros, t).expect("zero");
            assert!(!open || t >= 70.0);
            for (i, (a, b)) in z.iter().zip(off(t)).enumerate() {
                assert!((a - b).abs() < 1e-12, "t {t} axis {i}");
            }
        }
        assert_eq!(zero_at(&zeros, 5.0), Some((off(10.0), false)));
        assert_eq!(zero_at(&zeros, 80.0), Some((off(70.0), true)));
        assert_eq!(zero_at(&[], 1.0), None);
        // One zero: held everywhere.
        assert_eq!(zero_at(&zeros[..1], 50.0), Some((off(10.0), true)));
    }
}
