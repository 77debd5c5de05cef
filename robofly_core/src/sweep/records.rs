//! The condition records of a bag: one `condition/NNN` metadata record per complete condition
//! ([`ConditionRecord`], written by the run and read by resume, merge and report), and the
//! checks a resume makes against them.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::Context as _;

use robofly_io::record::BagWriter;

use crate::analysis::WindowSpan;

use super::config;
use super::plan::{SweepPlan, files};

/// The `condition/NNN` record of a complete condition: written by the run once the
/// condition's samples are in the bag ([`ConditionRecord::to_metadata`]), read back by resume,
/// merge and report ([`condition_records`]). One type for both ends, so the keys are written
/// and read in one place.
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionRecord {
    /// Condition index in the sweep (the record's name is `condition/NNN`).
    pub index: usize,
    /// Condition name (empty in a hand-written record without one).
    pub name: String,
    /// The segment: its first and last setpoint (rig time, ns). A hand-written record without
    /// them stands for its window.
    pub segment_ns: (i64, i64),
    /// The averaging window (rig time, ns).
    pub window_ns: (i64, i64),
    /// The sensor's zero at rest in the park pose (rig time, ns), if the segment took one.
    pub zero_ns: Option<(i64, i64)>,
    /// The condition's simulator seed (`None`: not recorded).
    pub seed: Option<u64>,
    /// The robot frequency it ran at (Hz; `None`: not recorded).
    pub robot_frequency_hz: Option<f64>,
    /// F/T samples the rig sent for it (`None`: not recorded).
    pub samples: Option<u64>,
    /// The condition's notes, `; `-separated.
    pub notes: String,
}

impl ConditionRecord {
    /// The metadata record name of condition `index`.
    pub fn record_name(index: usize) -> String {
        format!("condition/{index:03}")
    }

    /// The condition index of a metadata record's name, if it is a condition record.
    pub fn index_of(record: &str) -> Option<usize> {
        record.strip_prefix("condition/")?.parse().ok()
    }

    /// The record's string map, as the bag stores it.
    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        let mut meta = BTreeMap::new();
        let mut put = |k: &str, v: String| {
            meta.insert(k.to_string(), v);
        };
        put("name", self.name.clone());
        put("index", self.index.to_string());
        put("start_ns", self.segment_ns.0.to_string());
        put("end_ns", self.segment_ns.1.to_string());
        put("average_from_ns", self.window_ns.0.to_string());
        put("average_to_ns", self.window_ns.1.to_string());
        if let Some((from, to)) = self.zero_ns {
            put("zero_from_ns", from.to_string());
            put("zero_to_ns", to.to_string());
        }
        if let Some(seed) = self.seed {
            put("seed", seed.to_string());
        }
        if let Some(f) = self.robot_frequency_hz {
            put("robot_frequency_hz", f.to_string());
        }
        if let Some(n) = self.samples {
            put("samples", n.to_string());
        }
        put("notes", self.notes.clone());
        meta
    }

    /// Parse the record `name` with its string map (`where_` names the bag in errors); `None`
    /// when `name` is not a condition record. The averaging window is required.
    pub fn from_metadata(
        name: &str,
        entries: &BTreeMap<String, String>,
        where_: &Path,
    ) -> Option<anyhow::Result<Self>> {
        let index = Self::index_of(name)?;
        let parse = |k: &str| entries.get(k).and_then(|v| v.parse::<i64>().ok());
        let need = |k: &str| {
            parse(k).with_context(|| format!("{}: record {name} lacks {k}", where_.display()))
        };
        Some((|| {
            let window_ns = (need("average_from_ns")?, need("average_to_ns")?);
            Ok(ConditionRecord {
                index,
                name: entries.get("name").cloned().unwrap_or_default(),
                segment_ns: (
                    parse("start_ns").unwrap_or(window_ns.0),
                    parse("end_ns").unwrap_or(window_ns.1),
                ),
                window_ns,
                zero_ns: parse("zero_from_ns").zip(parse("zero_to_ns")),
                seed: entries.get("seed").and_then(|v| v.parse().ok()),
                robot_frequency_hz: entries
                    .get("robot_frequency_hz")
                    .and_then(|v| v.parse().ok()),
                samples: entries.get("samples").and_then(|v| v.parse().ok()),
                notes: entries.get("notes").cloned().unwrap_or_default(),
            })
        })())
    }
}

/// Every condition record of a bag folder with the index of the bag file it is in (of a
/// condition recorded twice, the later record).
pub fn condition_records(
    bag_dir: &Path,
) -> anyhow::Result<BTreeMap<usize, (usize, ConditionRecord)>> {
    let reader = robofly_io::record::BagReader::open(bag_dir)?;
    let mut out = BTreeMap::new();
    for m in reader.metadata()? {
        if let Some(r) = ConditionRecord::from_metadata(&m.name, &m.entries, bag_dir) {
            let r = r?;
            out.insert(r.index, (m.file_index, r));
        }
    }
    Ok(out)
}

/// Refuse to resume a run folder whose recorded conditions are not where the sweep definition
/// now puts them (a folder written before `drift_block` existed reads as drift_block = 8).
pub(super) fn check_records_match(
    bag_dir: &Path,
    records: &BTreeMap<usize, (usize, ConditionRecord)>,
    plan: &SweepPlan,
) -> anyhow::Result<()> {
    for (i, (_, r)) in records {
        if r.name.is_empty() {
            continue;
        }
        let planned = plan.schedule.get(*i);
        if planned.map(|s| &s.name) != Some(&r.name) {
            anyhow::bail!(
                "{}: record {} is condition `{}`, but the sweep definition puts {} there; \
                 the folder was written with another layout of the sweep (before drift_block \
                 existed, set drift_block = 0 in its {})",
                bag_dir.display(),
                ConditionRecord::record_name(*i),
                r.name,
                planned.map_or("nothing".into(), |s| format!("`{}`", s.name)),
                files::SWEEP
            );
        }
    }
    Ok(())
}

/// The complete conditions of a bag folder: `condition/NNN` records.
pub fn complete_conditions(bag_dir: &Path) -> anyhow::Result<BTreeMap<usize, WindowSpan>> {
    Ok(condition_records(bag_dir)?
        .into_iter()
        .map(|(i, (file_index, r))| {
            (
                i,
                WindowSpan {
                    file_index,
                    window_ns: r.window_ns,
                    segment_ns: r.segment_ns,
                    zero_ns: r.zero_ns,
                },
            )
        })
        .collect())
}

/// Repair a bag folder a kill left unfinished, open it for appending (a new file), and list
/// its complete conditions. Their records must name the plan's robot frequency (a folder
/// whose conditions ran at another one — a run from before 0.26 Hz became the default — is
/// refused, never analysed with one ratio for two frequencies) and sit where the plan puts
/// them.
pub(super) fn open_for_resume(
    bag_dir: &Path,
    plan: &SweepPlan,
) -> anyhow::Result<(BagWriter, Vec<usize>)> {
    let robot_frequency_hz = plan.robot_frequency_hz;
    let report = robofly_io::record::repair_bag(bag_dir)
        .with_context(|| format!("repairing {}", bag_dir.display()))?;
    if report.changed() {
        progress!("{report}");
    }
    // The folder's definition and rig must be those that ran (the bag readable now).
    if let Some(run_dir) = bag_dir.parent() {
        super::seal::check(run_dir, &[])?;
    }
    let records = condition_records(bag_dir)?;
    for (i, (_, r)) in &records {
        if let Some(f) = r.robot_frequency_hz
            && f != robot_frequency_hz
        {
            anyhow::bail!(
                "{}: {} ran at {f} Hz, but the run folder's sweep.toml now gives \
                 {robot_frequency_hz} Hz (the default is {} Hz; add robot_frequency_hz = {f} to \
                 its sweep.toml to resume at the recorded frequency)",
                bag_dir.display(),
                ConditionRecord::record_name(*i),
                config::DEFAULT_ROBOT_FREQUENCY_HZ
            );
        }
    }
    check_records_match(bag_dir, &records, plan)?;
    let done = records.into_keys().collect();
    Ok((BagWriter::append(bag_dir)?, done))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_round_trips_through_its_metadata() {
        let r = ConditionRecord {
            index: 7,
            name: "mz@0.50".into(),
            segment_ns: (1_000, 9_000),
            window_ns: (3_000, 8_000),
            zero_ns: Some((1_500, 2_000)),
            seed: Some(42),
            robot_frequency_hz: Some(0.26),
            samples: Some(8001),
            notes: "a; b".into(),
        };
        let meta = r.to_metadata();
        assert_eq!(ConditionRecord::record_name(7), "condition/007");
        let back = ConditionRecord::from_metadata("condition/007", &meta, Path::new("bag"))
            .expect("a condition record")
            .expect("complete");
        assert_eq!(back, r);
        assert!(ConditionRecord::from_metadata("robofly.run", &meta, Path::new("bag")).is_none());
    }

    #[test]
    fn a_hand_written_record_stands_for_its_window_and_needs_one() {
        let mut meta = BTreeMap::from([
            ("average_from_ns".to_string(), "10".to_string()),
            ("average_to_ns".to_string(), "20".to_string()),
        ]);
        let r = ConditionRecord::from_metadata("condition/002", &meta, Path::new("bag"))
            .expect("a condition record")
            .expect("complete");
        assert_eq!(
            (r.index, r.segment_ns, r.window_ns),
            (2, (10, 20), (10, 20))
        );
        assert_eq!((r.seed, r.robot_frequency_hz), (None, None));
        meta.remove("average_to_ns");
        let err = ConditionRecord::from_metadata("condition/002", &meta, Path::new("x/bag"))
            .expect("a condition record")
            .expect_err("no window");
        assert_eq!(
            err.to_string(),
            "x/bag: record condition/002 lacks average_to_ns"
        );
    }
}
