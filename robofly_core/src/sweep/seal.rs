//! A run folder is sealed: the SHA-256 of the `sweep.toml` and `rig.toml` that ran are
//! recorded in the bag (the metadata record [`RECORD`], beside the files themselves as the
//! attachments `config/sweep.toml` and `config/run.toml`). Resume, merge and `robofly report`
//! compare the folder's files with them and refuse a difference by name: a file edited after
//! the run would otherwise be trusted — a report claiming the edited definition over the
//! original numbers, a resume mixing two experiments in one results.csv.

use std::collections::BTreeMap;
use std::path::Path;

use super::plan::files;
use super::products::{file_sha256, sha256_hex};
use robofly_io::record::{BagReader, BagWriter};

/// Name of the metadata record holding the digests.
pub const RECORD: &str = "robofly.seal";

/// The folder files sealed, with the attachment that holds each one's content.
const SEALED: [(&str, &str); 2] = [
    (files::SWEEP, "config/sweep.toml"),
    (files::RIG, "config/run.toml"),
];

/// The key of a file's digest in [`RECORD`].
fn key(file: &str) -> String {
    format!("{file}.sha256")
}

/// Record the digests of the folder's `sweep.toml` and `rig.toml` in `bag`.
pub(super) fn write(dir: &Path, bag: &mut BagWriter) -> anyhow::Result<()> {
    let mut entries = BTreeMap::new();
    for (file, _) in SEALED {
        entries.insert(key(file), file_sha256(&dir.join(file))?);
    }
    bag.write_metadata(RECORD, entries)?;
    Ok(())
}

/// A sealed file of a run folder that differs from the one that ran.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unsealed {
    /// The folder's file.
    pub file: String,
    /// Its SHA-256 now.
    pub now: String,
    /// The SHA-256 of the file that ran.
    pub ran: String,
}

/// The sealed files of the run folder `dir` (its bag `dir/bag`) that differ from those that
/// ran, by the bag's [`RECORD`] (or, in a bag written before it existed, by its attachments).
/// A bag with neither has nothing to compare with: empty.
pub fn differences(dir: &Path) -> anyhow::Result<Vec<Unsealed>> {
    let reader = BagReader::open(dir.join(files::BAG))?;
    let sealed = reader.metadata()?.into_iter().find(|m| m.name == RECORD);
    let attachments = if sealed.is_none() {
        reader.attachments()?
    } else {
        Vec::new()
    };
    let mut out = Vec::new();
    for (file, attachment) in SEALED {
        let ran = match &sealed {
            Some(m) => m.entries.get(&key(file)).cloned(),
            None => attachments
                .iter()
                .find(|a| a.name == attachment)
                .map(|a| sha256_hex(&a.data)),
        };
        let Some(ran) = ran else { continue };
        let now = file_sha256(&dir.join(file))?;
        if now != ran {
            out.push(Unsealed {
                file: file.to_string(),
                now,
                ran,
            });
        }
    }
    Ok(out)
}

/// Refuse the run folder `dir` if a sealed file differs from the one that ran (the files in
/// `allowed` excepted: `robofly report --reanalyse-with` replaces the rig on purpose).
pub fn check(dir: &Path, allowed: &[&str]) -> anyhow::Result<()> {
    let diff: Vec<Unsealed> = differences(dir)?
        .into_iter()
        .filter(|d| !allowed.contains(&d.file.as_str()))
        .collect();
    if diff.is_empty() {
        return Ok(());
    }
    let what: Vec<String> = diff
        .iter()
        .map(|d| {
            format!(
                "{} is not the file that ran (SHA-256 now {}, recorded in the bag as {})",
                dir.join(&d.file).display(),
                &d.now[..16],
                &d.ran[..d.ran.len().min(16)]
            )
        })
        .collect();
    anyhow::bail!(
        "{}: a run folder's files are those of its run; restore the original (the bag holds it \
         as an attachment), or analyse the recording with another rig model explicitly: \
         `robofly report {} --reanalyse-with FILE`",
        what.join("; "),
        dir.display()
    )
}
