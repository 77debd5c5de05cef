//! The deterministic timeline of a sweep: every condition's segment start (rig time), its
//! averaging window and its random seed are functions of the sweep definition alone — never
//! of when messages arrive — so a run, a rerun, a resumed run and a shard of a run agree
//! sample for sample.

use super::config::{Condition, SweepConfig};

/// Rig time of the first segment's first setpoint (ns).
pub const FIRST_START_NS: i64 = 1_000_000_000;
/// Rig time between the end of one segment and the start of the next (ns).
pub const GAP_NS: i64 = 1_000_000_000;

/// One condition on the timeline.
#[derive(Debug, Clone, PartialEq)]
pub struct Scheduled {
    /// Index of the condition in the sweep (also the segment index).
    pub index: usize,
    /// Condition name.
    pub name: String,
    /// Rig time of the first setpoint (ns).
    pub start_ns: i64,
    /// Rig time of the last setpoint (ns).
    pub end_ns: i64,
    /// Averaging window `[from, to)` (rig time, ns): the kept wingbeats.
    pub window_ns: (i64, i64),
    /// Seed of the segment's random streams.
    pub seed: u64,
    /// Length of the segment (s of robot time).
    pub duration_s: f64,
}

/// SplitMix64 (Steele, Lea & Flood 2014): a bijective mixer, so distinct condition indices
/// give distinct, well-spread seeds.
pub fn mix_seed(seed: u64, index: u64) -> u64 {
    let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15u64.wrapping_mul(index.wrapping_add(1)));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Lay the conditions out on the rig's timeline at `robot_frequency_hz` (Hz).
pub fn schedule(
    cfg: &SweepConfig,
    conditions: &[Condition],
    robot_frequency_hz: f64,
) -> Vec<Scheduled> {
    let dt_ns = (1e9 / cfg.control_rate_hz).round() as i64;
    let period_s = 1.0 / robot_frequency_hz;
    let ns = |s: f64| (s * 1e9).round() as i64;
    let mut start_ns = FIRST_START_NS;
    let mut out = Vec::with_capacity(conditions.len());
    for (index, c) in conditions.iter().enumerate() {
        let duration_s = cfg.blend_s + cfg.wingbeats as f64 * period_s + cfg.blend_out_s;
        let points = (duration_s * cfg.control_rate_hz).round() as i64 + 1;
        let end_ns = start_ns + (points - 1) * dt_ns;
        let window_ns = (
            start_ns + ns(cfg.blend_s + cfg.discard as f64 * period_s),
            start_ns + ns(cfg.blend_s + cfg.wingbeats as f64 * period_s),
        );
        out.push(Scheduled {
            index,
            name: c.name.clone(),
            start_ns,
            end_ns,
            window_ns,
            seed: mix_seed(cfg.seed, index as u64),
            duration_s,
        });
        // The next segment starts on the control grid, a gap after this one.
        start_ns = end_ns + GAP_NS.div_euclid(dt_ns) * dt_ns;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinematics::maneuver::RigLimits;

    #[test]
    fn the_timeline_depends_on_the_sweep_only_and_segments_do_not_overlap() {
        let cfg = SweepConfig {
            maneuvers: vec!["fz_up".into()],
            ..SweepConfig::default()
        };
        let conds = cfg.conditions(RigLimits::default()).expect("conditions");
        let a = schedule(&cfg, &conds, 0.26);
        let b = schedule(&cfg, &conds, 0.26);
        assert_eq!(a, b);
        assert_eq!(a.len(), conds.len());
        for w in a.windows(2) {
            assert!(w[1].start_ns >= w[0].end_ns + GAP_NS);
            assert_ne!(w[0].seed, w[1].seed);
        }
        for s in &a {
            // The window holds exactly the kept wingbeats.
            let kept = (cfg.wingbeats - cfg.discard) as f64 / 0.26;
            assert!(((s.window_ns.1 - s.window_ns.0) as f64 * 1e-9 - kept).abs() < 1e-9);
            assert!(s.window_ns.0 > s.start_ns && s.window_ns.1 < s.end_ns);
        }
        // Another seed moves every segment's random stream, nothing else.
        let other = schedule(
            &SweepConfig {
                seed: 2,
                ..cfg.clone()
            },
            &conds,
            0.26,
        );
        for (x, y) in a.iter().zip(&other) {
            assert_eq!((x.start_ns, x.window_ns), (y.start_ns, y.window_ns));
            assert_ne!(x.seed, y.seed);
        }
    }
}
