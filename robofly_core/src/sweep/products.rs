//! What the shards of `robofly sweep --jobs` hand the merge: each shard analyses the windows
//! of its own conditions right after recording them (statistics, tracking, phase-binned
//! traces and, on the built-in rig, the truth terms by replay — the part of a report that
//! reads every sample) and writes the [`super::WindowPass`] into its folder; the merge then
//! only combines them: it reads no sample again and replays nothing. The results are those of
//! the pass over the merged bag bit for bit (the same windows, the same code, the numbers
//! stored in CBOR exactly).
//!
//! The file carries the SHA-256 of its content and of every bag file the products were
//! computed from. A shard's products are used only if their content matches its digest, the
//! bag files they were computed from are there unchanged (names, sizes and SHA-256) and they
//! cover the conditions the merged bag records with the same windows; otherwise the merge
//! analyses the recording itself and says why in its log.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{WindowPass, WindowStats, decompose};
use crate::analysis::WindowSpan;
use crate::analysis::tracking::{Tracking, TrackingError};
use crate::report::{Binned, TraceError};

/// File of a run folder that holds its window products.
pub const FILE: &str = "window_products.cbor";

/// Version of the file's layout (2: sealed with digests).
const FORMAT: u32 = 2;

/// What the file holds: the CBOR of the [`WindowProducts`] and its SHA-256.
#[derive(Debug, Serialize, Deserialize)]
struct Sealed {
    /// The layout version (2 for this one; an older one is re-analysed from the bag).
    format: u32,
    /// SHA-256 (hex) of `content`.
    content_sha256: String,
    /// The CBOR of the products (a byte string).
    content: ciborium::Value,
}

/// SHA-256 of `bytes`, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex_of(ring::digest::digest(&ring::digest::SHA256, bytes).as_ref())
}

fn hex_of(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 (hex) of a file, read in pieces (the digest the run folder's seal and the window
/// products record).
pub fn file_sha256(path: &Path) -> anyhow::Result<String> {
    use std::io::Read as _;
    let mut f =
        std::fs::File::open(path).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let mut ctx = ring::digest::Context::new(&ring::digest::SHA256);
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f
            .read(&mut buf)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        if n == 0 {
            break;
        }
        ctx.update(&buf[..n]);
    }
    Ok(hex_of(ctx.finish().as_ref()))
}

/// One folder's window products.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WindowProducts {
    /// The layout version (2 for this one; an older one is re-analysed from the bag).
    pub format: u32,
    /// The bag files they come from: name, size (bytes) and SHA-256 (hex).
    pub bag_files: Vec<(String, u64, String)>,
    /// The analysed conditions (index) and their windows (rig time, ns), in the pass's order.
    pub conditions: Vec<(usize, (i64, i64))>,
    /// The pass.
    pub pass: WindowPass,
}

/// Names, sizes and SHA-256 of the bag files of `bag_dir`.
fn bag_files(bag_dir: &Path) -> anyhow::Result<Vec<(String, u64, String)>> {
    let reader = robofly_io::record::BagReader::open(bag_dir)?;
    reader
        .files()
        .iter()
        .map(|f| {
            let name = f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let size = std::fs::metadata(f)
                .map_err(|e| anyhow::anyhow!("{}: {e}", f.display()))?
                .len();
            Ok((name, size, file_sha256(f)?))
        })
        .collect()
}

impl WindowProducts {
    /// The products of `pass` over the conditions `recorded` of the bag in `bag_dir`.
    pub fn new(
        bag_dir: &Path,
        recorded: &[(usize, WindowSpan)],
        pass: WindowPass,
    ) -> anyhow::Result<Self> {
        Ok(WindowProducts {
            format: FORMAT,
            bag_files: bag_files(bag_dir)?,
            conditions: recorded.iter().map(|(i, r)| (*i, r.window_ns)).collect(),
            pass,
        })
    }

    /// Write them into `dir` ([`FILE`]), sealed with the digest of their content.
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        let mut content = Vec::new();
        ciborium::into_writer(self, &mut content)
            .map_err(|e| anyhow::anyhow!("encoding {}: {e}", FILE))?;
        let sealed = Sealed {
            format: FORMAT,
            content_sha256: sha256_hex(&content),
            content: ciborium::Value::Bytes(content),
        };
        let mut bytes = Vec::new();
        ciborium::into_writer(&sealed, &mut bytes)
            .map_err(|e| anyhow::anyhow!("encoding {}: {e}", FILE))?;
        Ok(robofly_io::files::write_atomic(
            &dir.join(FILE),
            &bytes,
            false,
        )?)
    }

    /// The products in `dir`, if it has any that fit its bag; `Ok(Err(why))` if it has none
    /// or they do not fit (damaged, the bag changed since, another layout), `why` naming the
    /// file and the check that failed.
    pub fn read(dir: &Path) -> anyhow::Result<Result<Self, String>> {
        let path = dir.join(FILE);
        let unfit = |why: String| Ok(Err(format!("{}: {why}", path.display())));
        let bytes = match std::fs::read(&path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return unfit("none".into()),
            Err(e) => anyhow::bail!("{}: {e}", path.display()),
        };
        let sealed = match ciborium::from_reader::<Sealed, _>(bytes.as_slice()) {
            Ok(s) if s.format == FORMAT => s,
            Ok(s) => return unfit(format!("layout {} (this version reads {FORMAT})", s.format)),
            Err(e) => return unfit(format!("does not decode ({e})")),
        };
        let ciborium::Value::Bytes(content) = sealed.content else {
            return unfit("its content is not a byte string".into());
        };
        let computed = sha256_hex(&content);
        if computed != sealed.content_sha256 {
            return unfit(format!(
                "the content fails its SHA-256 (recorded {}, computed {computed})",
                sealed.content_sha256
            ));
        }
        let p = match ciborium::from_reader::<WindowProducts, _>(content.as_slice()) {
            Ok(p) => p,
            Err(e) => return unfit(format!("the content does not decode ({e})")),
        };
        let n = p.conditions.len();
        let whole = [
            p.pass.stats.len(),
            p.pass.tracking.len(),
            p.pass.binned.len(),
            p.pass.replays.len(),
        ]
        .iter()
        .all(|len| *len == n);
        if !whole {
            return unfit("not one product per condition".into());
        }
        let now = bag_files(&dir.join(super::files::BAG))?;
        if now != p.bag_files {
            let what = now
                .iter()
                .find(|f| !p.bag_files.contains(f))
                .map_or("a bag file is gone".to_string(), |(name, size, sha)| {
                    format!("bag file {name} ({size} bytes, SHA-256 {sha}) is not the one they were computed from")
                });
            return unfit(what);
        }
        Ok(Ok(p))
    }
}

/// One condition's share of a pass.
type Products = (
    (i64, i64),
    WindowStats,
    Result<Tracking, TrackingError>,
    Result<Binned, TraceError>,
    Option<decompose::Replayed>,
);

/// The products of several folders, by condition.
#[derive(Debug, Default)]
pub struct Precomputed {
    by_condition: BTreeMap<usize, Products>,
    samples: usize,
}

impl Precomputed {
    /// The products of every folder of `dirs`, or `Err(why)` if one of them has none that
    /// fit.
    pub fn read_all(dirs: &[PathBuf]) -> anyhow::Result<Result<Self, String>> {
        let mut all = Precomputed::default();
        for d in dirs {
            let p = match WindowProducts::read(d)? {
                Ok(p) => p,
                Err(why) => return Ok(Err(why)),
            };
            all.samples += p.pass.samples;
            let pass = p.pass;
            let items = p
                .conditions
                .into_iter()
                .zip(pass.stats)
                .zip(pass.tracking)
                .zip(pass.binned)
                .zip(pass.replays);
            for (((((i, w), s), t), b), r) in items {
                if all.by_condition.insert(i, (w, s, t, b, r)).is_some() {
                    return Ok(Err(format!(
                        "{}: condition {i} has products in two shards",
                        d.join(FILE).display()
                    )));
                }
            }
        }
        Ok(Ok(all))
    }

    /// The pass over the conditions `recorded`, if these products hold each of them with the
    /// same window.
    pub fn for_recording(&self, recorded: &[(usize, WindowSpan)]) -> Option<WindowPass> {
        let mut pass = WindowPass {
            stats: Vec::with_capacity(recorded.len()),
            tracking: Vec::with_capacity(recorded.len()),
            binned: Vec::with_capacity(recorded.len()),
            replays: Vec::with_capacity(recorded.len()),
            samples: self.samples,
        };
        for (i, rec) in recorded {
            let (w, s, t, b, r) = self.by_condition.get(i)?;
            if *w != rec.window_ns {
                return None;
            }
            pass.stats.push(*s);
            pass.tracking.push(t.clone());
            pass.binned.push(b.clone());
            pass.replays.push(r.clone());
        }
        Some(pass)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A folder with a finished bag and the (empty) products of it.
    fn folder() -> tempfile::TempDir {
        let tmp = tempfile::tempdir().unwrap();
        let mut bag =
            robofly_io::record::BagWriter::create(tmp.path().join(super::super::files::BAG))
                .unwrap();
        bag.add_topic::<robofly_io::wire::Clock>("/clock", "")
            .unwrap();
        bag.write("/clock", 5, &robofly_io::wire::Clock::default())
            .unwrap();
        bag.finish().unwrap();
        let pass = WindowPass {
            stats: Vec::new(),
            tracking: Vec::new(),
            binned: Vec::new(),
            replays: Vec::new(),
            samples: 7,
        };
        WindowProducts::new(&tmp.path().join(super::super::files::BAG), &[], pass)
            .unwrap()
            .write(tmp.path())
            .unwrap();
        tmp
    }

    #[test]
    fn products_read_back_while_they_and_their_bag_are_intact() {
        let tmp = folder();
        let p = WindowProducts::read(tmp.path()).unwrap().unwrap();
        assert_eq!(p.pass.samples, 7);
        assert_eq!(p.bag_files.len(), 1);
        assert_eq!(p.bag_files[0].2.len(), 64, "a SHA-256 per bag file");
    }

    #[test]
    fn a_flipped_bit_in_the_products_fails_their_digest_by_name() {
        let tmp = folder();
        let path = tmp.path().join(FILE);
        let mut b = std::fs::read(&path).unwrap();
        // The `samples` count (7) near the end of the content.
        let at = b.iter().rposition(|&x| x == 7).unwrap();
        b[at] ^= 0x01;
        std::fs::write(&path, b).unwrap();
        let why = WindowProducts::read(tmp.path()).unwrap().unwrap_err();
        assert!(
            why.contains(FILE) && why.contains("fails its SHA-256"),
            "{why}"
        );
        let all = Precomputed::read_all(&[tmp.path().to_path_buf()]).unwrap();
        assert!(all.is_err());
    }

    #[test]
    fn products_of_another_bag_are_refused_by_name() {
        let tmp = folder();
        let file = tmp.path().join(super::super::files::BAG).join("bag_0.mcap");
        let mut b = std::fs::read(&file).unwrap();
        // Same name and size, one bit different.
        let mid = b.len() / 2;
        b[mid] ^= 0x01;
        std::fs::write(&file, b).unwrap();
        let why = WindowProducts::read(tmp.path()).unwrap().unwrap_err();
        assert!(
            why.contains("bag_0.mcap") && why.contains("not the one they were computed from"),
            "{why}"
        );
    }
}
