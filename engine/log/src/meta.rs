//! What a log says about itself besides its events: the `lfd.run` metadata ([`RunMeta`]), the
//! `lfd.toc` table of contents ([`Toc`]), the `/snapshot` payload ([`Snapshot`]) and the notice
//! of a truncated log ([`Truncation`]). This module owns their encodings (string maps and
//! bincode) and their validation; it never reads or writes files.
//!
//! `lfd.toc` is a string map (MCAP metadata) with these keys, all numbers in decimal:
//! - `format` = `lfd.toc/1`
//! - `events` = how many events the log holds (seq 0 ..= `last_seq`)
//! - `last_seq` = the last event's seq, or `none` for a log without events
//! - `last_time_ns` = the last event's `sim_time_ns`
//! - `markers` = `kind index seq time_ns` entries separated by `;`, in seq order, where kind is
//!   `pik`, `segment`, `skill` or `attempt` (e.g. `pik 1 812 2000000000;pik 2 930 2100000000`)
//! - `snapshots` = `after_seq time_ns` entries separated by `;`, in seq order

use std::collections::BTreeMap;

use lfd_core::codec::BINCODE_CONFIG_NAME;
use lfd_core::event::READABLE_SCHEMA_VERSIONS;
use lfd_core::{Envelope, Marker, Model, State, ENGINE_VERSION, SCHEMA_VERSION};
use serde::{Deserialize, Serialize};

use crate::error::{LogError, Place};

/// Name of the run metadata record.
pub const RUN_METADATA: &str = "lfd.run";
/// Name of the table-of-contents metadata record.
pub const TOC_METADATA: &str = "lfd.toc";
/// Value of the `format` key of `lfd.toc`.
pub const TOC_FORMAT: &str = "lfd.toc/1";

/// The `lfd.run` metadata: what run the log holds and how its payloads are encoded.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunMeta {
    pub schema_version: u32,
    pub engine_version: String,
    pub seed: u64,
    pub scenario_name: String,
    /// SHA-256 of the model's sources, lower-case hex (64 characters).
    pub model_digest_hex: String,
    /// The bincode configuration of every payload ([`BINCODE_CONFIG_NAME`]).
    pub bincode_config: String,
    /// The coach of a coached run (schema version 7): the record's keys that start with
    /// [`COACH_KEY`] (`coach` = the `--coach` spec as given; a script coach adds its script's
    /// text and every recording it names), so `simulate --resume` goes on with the same coach.
    /// Empty for a run without a coach, whose record is as before.
    pub coach: BTreeMap<String, String>,
}

/// The prefix of the coach's keys in `lfd.run`.
pub const COACH_KEY: &str = "coach";

impl RunMeta {
    /// The run metadata of a run of `model` by this build.
    pub fn of_model(model: &Model) -> RunMeta {
        RunMeta {
            schema_version: SCHEMA_VERSION,
            engine_version: ENGINE_VERSION.to_string(),
            seed: model.seed,
            scenario_name: model.spec.name.clone(),
            model_digest_hex: hex(&model.digest),
            bincode_config: BINCODE_CONFIG_NAME.to_string(),
            coach: BTreeMap::new(),
        }
    }

    /// The string map of the metadata record.
    pub fn to_map(&self) -> BTreeMap<String, String> {
        let mut m = BTreeMap::new();
        m.insert("schema_version".into(), self.schema_version.to_string());
        m.insert("engine_version".into(), self.engine_version.clone());
        m.insert("seed".into(), self.seed.to_string());
        m.insert("scenario_name".into(), self.scenario_name.clone());
        m.insert("model_digest".into(), self.model_digest_hex.clone());
        m.insert("bincode_config".into(), self.bincode_config.clone());
        for (k, v) in &self.coach {
            m.insert(k.clone(), v.clone());
        }
        m
    }

    /// Reads the metadata record. The schema version is checked first: a log of another
    /// version fails with a message naming both, whatever else it holds.
    pub fn from_map(file: &str, map: &BTreeMap<String, String>) -> Result<RunMeta, LogError> {
        let place = || Place::Metadata(RUN_METADATA.into());
        let get = |key: &str| {
            map.get(key)
                .ok_or_else(|| LogError::corrupt(file, place(), format!("no `{key}` key")))
        };
        let number = |key: &str| -> Result<u64, LogError> {
            let v = get(key)?;
            v.parse::<u64>().map_err(|_| {
                LogError::corrupt(
                    file,
                    place(),
                    format!("`{key}` = `{v}` is not a whole number"),
                )
            })
        };
        let version = number("schema_version")?;
        let readable = READABLE_SCHEMA_VERSIONS
            .iter()
            .any(|v| u64::from(*v) == version);
        if !readable {
            return Err(LogError::SchemaVersion {
                file: file.to_string(),
                found: u32::try_from(version).unwrap_or(u32::MAX),
                expected: SCHEMA_VERSION,
            });
        }
        let bincode_config = get("bincode_config")?.clone();
        if bincode_config != BINCODE_CONFIG_NAME {
            return Err(LogError::corrupt(
                file,
                place(),
                format!(
                    "payloads encoded with bincode config `{bincode_config}`, this build reads \
                     `{BINCODE_CONFIG_NAME}`"
                ),
            ));
        }
        let digest = get("model_digest")?.clone();
        if digest.len() != 64 || !digest.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(LogError::corrupt(
                file,
                place(),
                format!("`model_digest` = `{digest}` is not 64 hex digits"),
            ));
        }
        Ok(RunMeta {
            schema_version: version as u32,
            engine_version: get("engine_version")?.clone(),
            seed: number("seed")?,
            scenario_name: get("scenario_name")?.clone(),
            model_digest_hex: digest,
            bincode_config,
            coach: map
                .iter()
                .filter(|(k, _)| k.starts_with(COACH_KEY))
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect(),
        })
    }
}

/// Lower-case hex of bytes.
pub fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        s.push(DIGITS[(b >> 4) as usize] as char);
        s.push(DIGITS[(b & 15) as usize] as char);
    }
    s
}

/// A snapshot: the full State after the event `after_seq` (its encoding: [`crate::snapshot`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub after_seq: u64,
    pub sim_time_ns: u64,
    pub state: State,
}

/// The first two fields of a [`Snapshot`], decoded without the State.
#[derive(Deserialize)]
pub(crate) struct SnapshotHead {
    pub after_seq: u64,
    pub sim_time_ns: u64,
}

impl SnapshotHead {
    /// Decodes the head of snapshot bytes.
    pub fn decode(bytes: &[u8]) -> Option<SnapshotHead> {
        bincode::serde::decode_from_slice::<SnapshotHead, _>(bytes, lfd_core::codec::config())
            .ok()
            .map(|(h, _)| h)
    }
}

/// An indexed marker of the table of contents and the event that is it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TocMarker {
    /// `Pik`, `Segment`, `Skill` or `Attempt`.
    pub marker: Marker,
    pub seq: u64,
    pub sim_time_ns: u64,
}

/// A snapshot of the table of contents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TocSnapshot {
    pub after_seq: u64,
    pub sim_time_ns: u64,
}

/// The table of contents: every indexed marker and every snapshot, in seq order.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Toc {
    /// Number of events (seq 0 ..= `last_seq`).
    pub events: u64,
    pub last_seq: Option<u64>,
    pub last_time_ns: u64,
    pub markers: Vec<TocMarker>,
    pub snapshots: Vec<TocSnapshot>,
}

fn marker_kind(m: &Marker) -> Option<(&'static str, u32)> {
    match *m {
        Marker::Pik(n) => Some(("pik", n)),
        Marker::Segment(n) => Some(("segment", n)),
        Marker::Skill(n) => Some(("skill", n)),
        Marker::Attempt(n) => Some(("attempt", n)),
        Marker::TimeNs(_) | Marker::Seq(_) | Marker::End => None,
    }
}

fn same_kind(a: &Marker, b: &Marker) -> bool {
    std::mem::discriminant(a) == std::mem::discriminant(b)
}

impl Toc {
    /// Notes an event (in seq order): its marker if it is one, and the end of the log.
    pub fn note_event(&mut self, env: &Envelope) {
        if let Some(marker) = Marker::of_event(env) {
            self.markers.push(TocMarker {
                marker,
                seq: env.seq,
                sim_time_ns: env.sim_time_ns,
            });
        }
        self.events += 1;
        self.last_seq = Some(env.seq);
        self.last_time_ns = env.sim_time_ns;
    }

    /// Notes a snapshot.
    pub fn note_snapshot(&mut self, after_seq: u64, sim_time_ns: u64) {
        self.snapshots.push(TocSnapshot {
            after_seq,
            sim_time_ns,
        });
    }

    /// The entry of an indexed marker (`PIK n`, `segment n`, `skill n`, `attempt n`).
    pub fn find(&self, marker: Marker) -> Option<&TocMarker> {
        self.markers.iter().find(|m| m.marker == marker)
    }

    /// How many markers of `marker`'s kind the log has.
    pub fn count_like(&self, marker: Marker) -> usize {
        self.markers
            .iter()
            .filter(|m| same_kind(&m.marker, &marker))
            .count()
    }

    /// The last snapshot taken at or before event `seq`.
    pub fn snapshot_for_seq(&self, seq: u64) -> Option<&TocSnapshot> {
        let n = self.snapshots.partition_point(|s| s.after_seq <= seq);
        n.checked_sub(1).map(|i| &self.snapshots[i])
    }

    /// The last snapshot taken at or before sim time `t_ns`.
    pub fn snapshot_for_time(&self, t_ns: u64) -> Option<&TocSnapshot> {
        let n = self.snapshots.partition_point(|s| s.sim_time_ns <= t_ns);
        n.checked_sub(1).map(|i| &self.snapshots[i])
    }

    /// A lower bound of the sim time of event `seq`: the time of the last known point (snapshot
    /// or marker) at or before it. Seeking there reads only the chunks from that point on.
    pub fn time_lower_bound(&self, seq: u64) -> u64 {
        let snap = self.snapshot_for_seq(seq).map_or(0, |s| s.sim_time_ns);
        let n = self.markers.partition_point(|m| m.seq <= seq);
        let mark = n.checked_sub(1).map_or(0, |i| self.markers[i].sim_time_ns);
        snap.max(mark)
    }

    /// The string map of the `lfd.toc` metadata record (format in the module docs).
    pub fn to_map(&self) -> BTreeMap<String, String> {
        use std::fmt::Write as _;
        let mut markers = String::new();
        for m in &self.markers {
            if let Some((kind, n)) = marker_kind(&m.marker) {
                if !markers.is_empty() {
                    markers.push(';');
                }
                let _ = write!(markers, "{kind} {n} {} {}", m.seq, m.sim_time_ns);
            }
        }
        let mut snaps = String::new();
        for s in &self.snapshots {
            if !snaps.is_empty() {
                snaps.push(';');
            }
            let _ = write!(snaps, "{} {}", s.after_seq, s.sim_time_ns);
        }
        let mut m = BTreeMap::new();
        m.insert("format".into(), TOC_FORMAT.into());
        m.insert("events".into(), self.events.to_string());
        m.insert(
            "last_seq".into(),
            self.last_seq
                .map_or_else(|| "none".to_string(), |s| s.to_string()),
        );
        m.insert("last_time_ns".into(), self.last_time_ns.to_string());
        m.insert("markers".into(), markers);
        m.insert("snapshots".into(), snaps);
        m
    }

    /// Reads and validates the `lfd.toc` record: entries in seq order, marker indices
    /// consecutive per kind, times never decreasing, everything inside the log.
    pub fn from_map(file: &str, map: &BTreeMap<String, String>) -> Result<Toc, LogError> {
        let bad =
            |what: String| LogError::corrupt(file, Place::Metadata(TOC_METADATA.into()), what);
        let get = |key: &str| map.get(key).ok_or_else(|| bad(format!("no `{key}` key")));
        let num = |key: &str, v: &str| -> Result<u64, LogError> {
            v.parse::<u64>()
                .map_err(|_| bad(format!("`{key}`: `{v}` is not a whole number")))
        };
        let format = get("format")?;
        if format != TOC_FORMAT {
            return Err(bad(format!(
                "format `{format}`, this build reads `{TOC_FORMAT}`"
            )));
        }
        let events = num("events", get("events")?)?;
        let last_seq = match get("last_seq")?.as_str() {
            "none" => None,
            v => Some(num("last_seq", v)?),
        };
        let last_time_ns = num("last_time_ns", get("last_time_ns")?)?;
        if last_seq == Some(u64::MAX) || events != last_seq.map_or(0, |s| s + 1) {
            return Err(bad(format!(
                "{events} events but the last seq is {last_seq:?}"
            )));
        }
        let end = last_seq.unwrap_or(0);
        let mut toc = Toc {
            events,
            last_seq,
            last_time_ns,
            ..Toc::default()
        };
        let entries = |key: &str| -> Result<Vec<&str>, LogError> {
            Ok(get(key)?.split(';').filter(|e| !e.is_empty()).collect())
        };
        // Markers seen per kind (pik, segment, skill, attempt): indices must be consecutive.
        let mut counts = [0u64; 4];
        for (i, e) in entries("markers")?.into_iter().enumerate() {
            let Some([kind, n, seq, t]) = fields::<4>(e) else {
                return Err(bad(format!(
                    "marker entry {i}: expected `kind index seq time_ns`"
                )));
            };
            let n = u32::try_from(num("markers", n)?)
                .map_err(|_| bad(format!("marker entry {i}: index too large")))?;
            let (marker, k) = match kind {
                "pik" => (Marker::Pik(n), 0),
                "segment" => (Marker::Segment(n), 1),
                "skill" => (Marker::Skill(n), 2),
                "attempt" => (Marker::Attempt(n), 3),
                other => return Err(bad(format!("marker entry {i}: unknown kind `{other}`"))),
            };
            let entry = TocMarker {
                marker,
                seq: num("markers", seq)?,
                sim_time_ns: num("markers", t)?,
            };
            counts[k] += 1;
            if u64::from(n) != counts[k] {
                return Err(bad(format!(
                    "marker entry {i}: {marker}, expected index {}",
                    counts[k]
                )));
            }
            if let Some(prev) = toc.markers.last() {
                if entry.seq <= prev.seq || entry.sim_time_ns < prev.sim_time_ns {
                    return Err(bad(format!(
                        "marker entry {i} ({marker}) is not after the previous one"
                    )));
                }
            }
            if last_seq.is_none() || entry.seq > end || entry.sim_time_ns > last_time_ns {
                return Err(bad(format!(
                    "marker entry {i} ({marker}) is past the log's end"
                )));
            }
            toc.markers.push(entry);
        }
        for (i, e) in entries("snapshots")?.into_iter().enumerate() {
            let Some([seq, t]) = fields::<2>(e) else {
                return Err(bad(format!(
                    "snapshot entry {i}: expected `after_seq time_ns`"
                )));
            };
            let entry = TocSnapshot {
                after_seq: num("snapshots", seq)?,
                sim_time_ns: num("snapshots", t)?,
            };
            if let Some(prev) = toc.snapshots.last() {
                if entry.after_seq <= prev.after_seq || entry.sim_time_ns < prev.sim_time_ns {
                    return Err(bad(format!(
                        "snapshot entry {i} is not after the previous one"
                    )));
                }
            }
            if last_seq.is_none() || entry.after_seq > end || entry.sim_time_ns > last_time_ns {
                return Err(bad(format!(
                    "snapshot entry {i} (after seq {}) is past the log's end",
                    entry.after_seq
                )));
            }
            toc.snapshots.push(entry);
        }
        Ok(toc)
    }
}

/// Exactly `N` space-separated fields.
fn fields<const N: usize>(entry: &str) -> Option<[&str; N]> {
    let mut out = [""; N];
    let mut it = entry.split(' ');
    for slot in &mut out {
        *slot = it.next()?;
    }
    it.next().is_none().then_some(out)
}

/// The notice of a log that ends without its summary (a crashed or cut-off run).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Truncation {
    /// The last event of the last complete chunk.
    pub last_seq: u64,
    /// `log truncated after seq N (…why the scan stopped…)`.
    pub message: String,
}

impl std::fmt::Display for Truncation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}
