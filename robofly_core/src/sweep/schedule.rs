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
    /// The sensor's zero `[from, to)` (rig time, ns): the second half of the rest in the park
    /// pose that opens a baseline segment ([`SweepConfig::tare_s`]); `None` without one.
    pub zero_ns: Option<(i64, i64)>,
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

/// Bracket the maneuver conditions with repeats of the baseline: `conditions[0]` (the
/// global wingbeat) is repeated after every `block` maneuver conditions and after the last
/// one, so that every block of at most `block` maneuver conditions lies between two baseline
/// measurements (for the drift correction, [`crate::analysis::drift`]). The repeats are named
/// `global#1`, `global#2`, …; `block = 0` leaves the list as it is. A function of the sweep
/// definition alone, like the rest of the timeline.
pub fn bracket_with_baselines(conditions: Vec<Condition>, block: usize) -> Vec<Condition> {
    if block == 0 || conditions.len() < 2 || conditions[0].maneuver.is_some() {
        return conditions;
    }
    let base = conditions[0].clone();
    let repeat = |k: usize| Condition {
        name: format!("{}#{k}", base.name),
        notes: vec![format!(
            "repeat {k} of the baseline: closes drift block {k} (every {block} maneuver \
             conditions)"
        )],
        ..base.clone()
    };
    let mut out = Vec::with_capacity(conditions.len() + conditions.len() / block + 1);
    let mut in_block = 0;
    let mut repeats = 0;
    for c in conditions {
        let maneuver = c.maneuver.is_some();
        out.push(c);
        if maneuver {
            in_block += 1;
            if in_block == block {
                repeats += 1;
                out.push(repeat(repeats));
                in_block = 0;
            }
        }
    }
    if in_block > 0 {
        out.push(repeat(repeats + 1));
    }
    out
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
        let rest_s = cfg.rest_before(c);
        let duration_s = rest_s + cfg.blend_s + cfg.wingbeats as f64 * period_s + cfg.blend_out_s;
        let points = (duration_s * cfg.control_rate_hz).round() as i64 + 1;
        let end_ns = start_ns + (points - 1) * dt_ns;
        let window_ns = (
            start_ns + ns(rest_s + cfg.blend_s + cfg.discard as f64 * period_s),
            start_ns + ns(rest_s + cfg.blend_s + cfg.wingbeats as f64 * period_s),
        );
        let zero_ns = (rest_s > 0.0).then(|| (start_ns + ns(0.5 * rest_s), start_ns + ns(rest_s)));
        out.push(Scheduled {
            index,
            name: c.name.clone(),
            start_ns,
            end_ns,
            window_ns,
            zero_ns,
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
    fn baseline_repeats_bracket_every_block() {
        let cfg = SweepConfig {
            maneuvers: vec!["fz_up".into(), "mz".into(), "fx_back".into()],
            fractions: vec![0.5, 1.0],
            ..SweepConfig::default()
        };
        let conds = cfg.conditions(RigLimits::default()).expect("conditions");
        assert_eq!(conds.len(), 7);
        let names = |c: &[Condition]| c.iter().map(|c| c.name.clone()).collect::<Vec<_>>();
        assert_eq!(
            names(&bracket_with_baselines(conds.clone(), 0)),
            names(&conds)
        );
        let b = bracket_with_baselines(conds.clone(), 4);
        assert_eq!(
            names(&b),
            [
                "global",
                "fz_up@0.50",
                "fz_up@1.00",
                "mz@0.50",
                "mz@1.00",
                "global#1",
                "fx_back@0.50",
                "fx_back@1.00",
                "global#2"
            ]
        );
        // A block that fills up exactly is closed once, not twice.
        let b3 = bracket_with_baselines(conds.clone(), 3);
        assert_eq!(b3.len(), 7 + 2);
        assert_eq!(b3.last().map(|c| c.name.as_str()), Some("global#2"));
        // One block for everything: the baseline before and after.
        let b1 = bracket_with_baselines(conds.clone(), 100);
        assert_eq!(names(&b1)[7], "global#1");
        assert_eq!(b1.len(), 8);
        for c in b.iter().filter(|c| c.maneuver.is_none()) {
            assert_eq!(c.wingbeat, conds[0].wingbeat);
        }
        // Deterministic: the timeline of the bracketed list is a function of the definition.
        assert_eq!(schedule(&cfg, &b, 0.26), schedule(&cfg, &b, 0.26));
    }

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
