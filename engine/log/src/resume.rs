//! Resuming a crashed run's log (`simulate --resume`, DESIGN §5): [`inspect`] reads what a
//! killed run left (the run's metadata, its sources and every complete chunk) and picks the
//! point to go on from; [`Resume::begin`] re-records the log's events up to that point into a
//! temporary file next to the log (a recorder fed the same events writes the same bytes) and
//! returns the State to continue from with a [`ResumeSink`] that checks every re-simulated
//! event the killed run had already written, then [`ResumeSink::finish`] renames the finished
//! file over the log. This module owns the choice of the continuation point and the safety of
//! the user's file (the log is only ever replaced by a complete log, by a rename); it never
//! decides anything about the run: the caller drives `lfd_sim::run` from the returned State.
//!
//! The continuation point. Every snapshot sits at a batch boundary the run can go on from
//! (`lfd_sim::pipeline::check_batch` enforces the two rules this needs): a snapshot after an
//! `AttemptStarted` ends its batch, so the run goes on from that snapshot's own State; a
//! snapshot after the first event of a new second is after the first event of a batch, so
//! the run goes on from the state just before that event (folded from seq 0 while the prefix
//! is re-recorded) and re-simulates the event, whose State must then equal the snapshot,
//! byte for byte. A log without a usable snapshot restarts from seq 0 with its own sources.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use lfd_core::codec;
use lfd_core::scenario::Sources;
use lfd_core::types::NS_PER_S;
use lfd_core::{Envelope, Event, Model, State};
use mcap::records::{op, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::MAGIC;

use crate::error::{LogError, Place};
use crate::meta::{RunMeta, Truncation, RUN_METADATA};
use crate::reader::{guarded, LogReader};
use crate::sources::{fill_roles, named_roles, RoleMismatch};
use crate::writer::{Recorded, Recorder};

/// Appended to the log's file name for the file a resume writes before it is renamed over
/// the log (`run.mcap` → `run.mcap.resume-tmp`, in the same folder so the rename is atomic).
pub const TEMP_SUFFIX: &str = ".resume-tmp";

/// Why a log cannot be resumed, or a resume failed. The log itself is never changed by a
/// failed resume.
#[derive(Debug, thiserror::Error)]
pub enum ResumeError {
    #[error(transparent)]
    Log(#[from] LogError),
    /// The file ends before its header, `lfd.run` and sources were all written.
    #[error(
        "{file}: the run was killed before its log held its sources ({len} bytes: {why}); there \
         is nothing to resume: run `simulate` again"
    )]
    NoSources { file: String, len: u64, why: String },
    /// The log has its summary (it was closed), but its run did not finish.
    #[error(
        "{file}: the log is closed (it has its summary) but its run stopped at seq {last_seq} \
         ({last_event}) without RunFinished: the run failed rather than crashed, and resuming \
         it would fail the same way"
    )]
    ClosedUnfinished {
        file: String,
        last_seq: u64,
        last_event: &'static str,
    },
    /// This build would write another run than the log's (another engine, seed or model).
    #[error(
        "{file}: the log's run is {log}, this build would write {this}: a resumed log must \
         come from one engine and one model; run `simulate` again with this build"
    )]
    RunMismatch {
        file: String,
        log: String,
        this: String,
    },
    /// A re-simulated event differs from the one the killed run wrote.
    #[error(
        "{file}: resuming diverged from the killed run at seq {seq}: {what} (a determinism bug: \
         the run depends on something its State does not hold); {file} is unchanged"
    )]
    Diverged {
        file: String,
        seq: u64,
        what: String,
    },
    /// The re-simulated State at a snapshot differs from the snapshot.
    #[error(
        "{file}: the state after seq {after_seq} {how} differs from the log's snapshot (bincode \
         bytes differ first at byte {first_diff_byte}; a determinism bug); {file} is unchanged"
    )]
    SnapshotDiffers {
        file: String,
        after_seq: u64,
        how: &'static str,
        first_diff_byte: u64,
    },
}

/// Where the continuation starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// No usable snapshot: from the initial state, seq 0, with the log's own sources.
    Initial,
    /// From the snapshot after `after_seq` (an `AttemptStarted`, the end of its batch): the
    /// run goes on from the snapshot's State.
    Snapshot { after_seq: u64, sim_time_ns: u64 },
    /// From the state before the snapshot's event (the first event of a new second opens its
    /// batch): the run goes on from the state after `after_seq - 1` and re-simulates the
    /// event, whose State is checked against the snapshot.
    BeforeSnapshot { after_seq: u64, sim_time_ns: u64 },
}

impl Start {
    /// The last event copied from the killed run's log (None: nothing is copied).
    pub fn copied_through(&self) -> Option<u64> {
        match *self {
            Start::Initial => None,
            Start::Snapshot { after_seq, .. } => Some(after_seq),
            Start::BeforeSnapshot { after_seq, .. } => after_seq.checked_sub(1),
        }
    }
}

impl std::fmt::Display for Start {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let secs = |t: u64| t as f64 / NS_PER_S as f64;
        match *self {
            Start::Initial => f.write_str("from seq 0 (the log has no usable snapshot)"),
            Start::Snapshot {
                after_seq,
                sim_time_ns,
            } => write!(
                f,
                "from the snapshot after seq {after_seq} (t = {:.3} s)",
                secs(sim_time_ns)
            ),
            Start::BeforeSnapshot {
                after_seq,
                sim_time_ns,
            } => write!(
                f,
                "from the snapshot after seq {after_seq} (t = {:.3} s; its batch re-simulated \
                 from seq {after_seq})",
                secs(sim_time_ns)
            ),
        }
    }
}

/// What [`inspect`] found.
#[derive(Debug)]
pub enum Inspection {
    /// The log is complete and its run finished: nothing to do (the file is not touched).
    Complete {
        events: u64,
        run: Box<RunMeta>,
        sources: Box<Sources>,
    },
    /// A truncated log: [`Resume::begin`] continues it.
    Truncated(Box<Resume>),
}

/// A truncated log and the point its run goes on from.
#[derive(Debug)]
pub struct Resume {
    path: PathBuf,
    name: String,
    run: RunMeta,
    sources: Sources,
    /// None when the log holds no complete chunk (only its header and sources).
    reader: Option<LogReader>,
    start: Start,
    len_bytes: u64,
}

fn io(file: &str, what: &str) -> impl FnOnce(std::io::Error) -> ResumeError {
    let io = LogError::io(file, what);
    move |source| ResumeError::Log(io(source))
}

/// Reads what the log at `path` holds and decides how to go on.
pub fn inspect(path: &Path) -> Result<Inspection, ResumeError> {
    let name = path.display().to_string();
    match LogReader::open(path) {
        Ok(reader) => {
            if reader.truncated().is_none() {
                return complete(reader);
            }
            let start = choose_start(&reader)?;
            Ok(Inspection::Truncated(Box::new(Resume {
                path: path.to_path_buf(),
                name,
                run: reader.run_meta().clone(),
                sources: reader.sources(),
                len_bytes: reader.len_bytes(),
                reader: Some(reader),
                start,
            })))
        }
        Err(open_error) => {
            let bytes = std::fs::read(path).map_err(io(&name, "cannot read the log"))?;
            let head = guarded(&name, Place::File, || Ok(scan_head(&bytes)))?;
            if head.complete_chunk {
                // Chunks are there but the reader refused the log: damage, not a crash.
                return Err(open_error.into());
            }
            let len = bytes.len() as u64;
            let no_sources = |why: String| ResumeError::NoSources {
                file: name.clone(),
                len,
                why,
            };
            let Some(run_map) = head.run_map else {
                return Err(no_sources(
                    head.stop
                        .unwrap_or_else(|| "no `lfd.run` metadata".to_string()),
                ));
            };
            let run = RunMeta::from_map(&name, &run_map)?;
            let sources = head_sources(&run_map, head.files).map_err(no_sources)?;
            Ok(Inspection::Truncated(Box::new(Resume {
                path: path.to_path_buf(),
                name,
                run,
                sources,
                reader: None,
                start: Start::Initial,
                len_bytes: len,
            })))
        }
    }
}

/// A log with its summary: complete when its last event is `RunFinished`.
fn complete(reader: LogReader) -> Result<Inspection, ResumeError> {
    let last_seq = reader.toc().last_seq.unwrap_or(0);
    let last = reader
        .events_from(last_seq)?
        .next()
        .transpose()?
        .ok_or_else(|| {
            LogError::corrupt(
                reader.name(),
                Place::Seq(last_seq),
                "the table of contents ends at this seq but the log does not hold it",
            )
        })?;
    if matches!(last.event, Event::RunFinished(_)) {
        Ok(Inspection::Complete {
            events: reader.toc().events,
            run: Box::new(reader.run_meta().clone()),
            sources: Box::new(reader.sources()),
        })
    } else {
        Err(ResumeError::ClosedUnfinished {
            file: reader.name().to_string(),
            last_seq,
            last_event: last.event.name(),
        })
    }
}

/// The last snapshot the run can go on from (see the module docs), or [`Start::Initial`].
fn choose_start(reader: &LogReader) -> Result<Start, ResumeError> {
    for snap in reader.snapshots().iter().rev() {
        let s = snap.after_seq;
        let mut events = reader.events_from(s.saturating_sub(1))?;
        let first = events.next().transpose()?;
        let (prev, at) = if s == 0 {
            (None, first)
        } else {
            (first, events.next().transpose()?)
        };
        let Some(at) = at.filter(|e| e.seq == s) else {
            continue;
        };
        if matches!(at.event, Event::AttemptStarted(_)) {
            return Ok(Start::Snapshot {
                after_seq: s,
                sim_time_ns: snap.sim_time_ns,
            });
        }
        let opens_second =
            prev.is_some_and(|p| p.sim_time_ns / NS_PER_S < at.sim_time_ns / NS_PER_S);
        if opens_second {
            return Ok(Start::BeforeSnapshot {
                after_seq: s,
                sim_time_ns: snap.sim_time_ns,
            });
        }
        // A snapshot this build's recorder would not have taken here: not a known batch
        // boundary, so try the one before.
    }
    Ok(Start::Initial)
}

/// The records before the first chunk: `lfd.run` and the attachments.
#[derive(Default)]
struct Head {
    run_map: Option<BTreeMap<String, String>>,
    files: Vec<(String, Vec<u8>)>,
    /// A whole chunk record follows them.
    complete_chunk: bool,
    /// Why the scan stopped before a chunk.
    stop: Option<String>,
}

fn scan_head(bytes: &[u8]) -> Head {
    let mut head = Head::default();
    if !bytes.starts_with(MAGIC) {
        head.stop = Some("the file does not start with a complete MCAP magic".into());
        return head;
    }
    let mut lr = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_record_length_limit(bytes.len()),
    );
    let mut fed = 0usize;
    while let Some(ev) = lr.next_event() {
        match ev {
            Err(e) => {
                head.stop = Some(e.to_string());
                break;
            }
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let k = n.min(bytes.len() - fed);
                if k == 0 {
                    head.stop = Some("the file ends inside a record".into());
                    break;
                }
                lr.insert(k).copy_from_slice(&bytes[fed..fed + k]);
                lr.notify_read(k);
                fed += k;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => match opcode {
                op::METADATA => {
                    if let Ok(Record::Metadata(m)) = mcap::parse_record(op::METADATA, data) {
                        if m.name == RUN_METADATA && head.run_map.is_none() {
                            head.run_map = Some(m.metadata);
                        }
                    }
                }
                op::ATTACHMENT => match mcap::parse_record(op::ATTACHMENT, data) {
                    Ok(Record::Attachment { header, data, .. }) => {
                        head.files.push((header.name, data.into_owned()));
                    }
                    _ => {
                        head.stop = Some("an attachment record that does not parse".into());
                        break;
                    }
                },
                op::CHUNK => {
                    head.complete_chunk = true;
                    break;
                }
                _ => {}
            },
        }
    }
    head
}

/// The sources `lfd.run` names, from the attachments a killed run wrote (in the writer's role
/// order; [`crate::sources::fill_roles`]).
fn head_sources(
    run_map: &BTreeMap<String, String>,
    files: Vec<(String, Vec<u8>)>,
) -> Result<Sources, String> {
    let roles = named_roles(run_map);
    if roles.len() < 4 {
        return Err(format!(
            "`lfd.run` names {} source files, a log names at least 4",
            roles.len()
        ));
    }
    if files.len() < roles.len() {
        return Err(format!(
            "{} of the {} source files were written",
            files.len(),
            roles.len()
        ));
    }
    fill_roles(roles, files).map_err(|e| match e {
        RoleMismatch::OtherFile { role, path, name } => {
            format!("`lfd.run` names `{path}` as the {role} source, the attachment is `{name}`")
        }
        RoleMismatch::NotUtf8 { name } => format!("attachment `{name}`: not UTF-8"),
    })
}

/// First differing byte of two byte strings (their common length when one is a prefix).
fn first_diff(a: &[u8], b: &[u8]) -> u64 {
    a.iter()
        .zip(b)
        .position(|(x, y)| x != y)
        .unwrap_or(a.len().min(b.len())) as u64
}

impl Resume {
    /// The log's `lfd.run` metadata (seed, scenario name, engine, model digest).
    pub fn run_meta(&self) -> &RunMeta {
        &self.run
    }

    /// The log's own sources (its attachments): the model to continue with.
    pub fn sources(&self) -> &Sources {
        &self.sources
    }

    /// Where the continuation starts.
    pub fn start(&self) -> Start {
        self.start
    }

    /// The reader's notice (`log truncated after seq N …`); None when the log holds no
    /// complete chunk.
    pub fn truncation(&self) -> Option<&Truncation> {
        self.reader.as_ref().and_then(|r| r.truncated())
    }

    /// The last event the killed run left complete on disk (None: no complete chunk).
    pub fn recovered_last_seq(&self) -> Option<u64> {
        self.reader.as_ref().and_then(|r| r.toc().last_seq)
    }

    /// The size of the killed run's log.
    pub fn len_bytes(&self) -> u64 {
        self.len_bytes
    }

    /// The file the resumed log is written to before it replaces the log.
    pub fn temp_path(&self) -> PathBuf {
        let mut name = self
            .path
            .file_name()
            .map(|n| n.to_os_string())
            .unwrap_or_default();
        name.push(TEMP_SUFFIX);
        self.path.with_file_name(name)
    }

    /// Starts the resumed log: checks that `model` (compiled from [`Resume::sources`] with the
    /// log's seed) writes the log's run, re-records the killed run's events up to the
    /// continuation point into [`Resume::temp_path`], and returns the State to go on from.
    pub fn begin(self, model: &Model) -> Result<Continuation, ResumeError> {
        // The coach is the log's own: the continuation is asked by it (`lfd_tools::coach`).
        let this = RunMeta {
            coach: self.run.coach.clone(),
            ..RunMeta::of_model(model)
        };
        if this != self.run {
            let show = |m: &RunMeta| {
                format!(
                    "engine {} seed {} scenario `{}` model digest {}",
                    m.engine_version, m.seed, m.scenario_name, m.model_digest_hex
                )
            };
            return Err(ResumeError::RunMismatch {
                file: self.name,
                log: show(&self.run),
                this: show(&this),
            });
        }
        let tmp = self.temp_path();
        let recorder = Recorder::create(&tmp, &self.sources, &self.run)?;
        let mut sink = ResumeSink {
            recorder: Some(recorder),
            path: self.path.clone(),
            name: self.name.clone(),
            tmp,
            expected: Vec::new(),
            next: 0,
            snapshot_check: None,
            start: self.start,
            copied: 0,
            checked: 0,
            killed_last_seq: self.recovered_last_seq(),
            done: false,
        };
        let Some(reader) = self.reader else {
            return Ok(Continuation {
                state: State::initial(model),
                sink,
            });
        };
        let mut state = State::initial(model);
        if let Some(upto) = self.start.copied_through() {
            state = sink.recorder()?.rewrite_from(&reader, model, Some(upto))?;
            sink.copied = upto + 1;
        }
        match self.start {
            Start::Initial => {}
            Start::Snapshot { after_seq, .. } => {
                // Go on from the snapshot's own State (so everything the continuation needs
                // must be in it), after checking it is the folded one.
                let snap = reader.read_snapshot(after_seq)?.state;
                let (a, b) = (state.to_bytes(), snap.to_bytes());
                if a != b {
                    return Err(ResumeError::SnapshotDiffers {
                        file: self.name,
                        after_seq,
                        how: "folded from seq 0",
                        first_diff_byte: first_diff(&a, &b),
                    });
                }
                state = snap;
            }
            Start::BeforeSnapshot { after_seq, .. } => {
                let snap = reader.read_snapshot(after_seq)?.state;
                sink.snapshot_check = Some((after_seq, snap.to_bytes()));
            }
        }
        let from = sink.copied;
        if reader.toc().last_seq.is_some_and(|last| from <= last) {
            for env in reader.events_from(from)? {
                sink.expected.push(env?);
            }
        }
        Ok(Continuation { state, sink })
    }
}

/// The State to go on from and the sink of the continuation.
#[derive(Debug)]
pub struct Continuation {
    /// At a batch boundary: drive `lfd_sim::run` from it.
    pub state: State,
    pub sink: ResumeSink,
}

/// Records the continuation into the temporary file, checking every event the killed run had
/// already written (and the snapshot State the continuation re-simulates). Dropped without
/// [`ResumeSink::finish`] (a failed run), it removes the temporary file; the log is unchanged.
#[derive(Debug)]
pub struct ResumeSink {
    recorder: Option<Recorder<BufWriter<File>>>,
    path: PathBuf,
    name: String,
    tmp: PathBuf,
    /// The killed run's events after the continuation point, and the next one to check.
    expected: Vec<Envelope>,
    next: usize,
    /// `(after_seq, bincode bytes)` of the snapshot a [`Start::BeforeSnapshot`] re-simulates.
    snapshot_check: Option<(u64, Vec<u8>)>,
    start: Start,
    copied: u64,
    checked: u64,
    killed_last_seq: Option<u64>,
    done: bool,
}

/// What a finished resume did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Resumed {
    pub start: Start,
    /// Events copied from the killed run's log (seq 0 ..).
    pub copied_events: u64,
    /// Re-simulated events that the killed run had written too, each equal to it.
    pub checked_events: u64,
    /// Events of the finished log.
    pub events: u64,
    /// The last complete event the killed run had left (None: no complete chunk).
    pub killed_last_seq: Option<u64>,
}

impl ResumeSink {
    fn recorder(&mut self) -> Result<&mut Recorder<BufWriter<File>>, ResumeError> {
        let name = &self.name;
        self.recorder.as_mut().ok_or_else(|| {
            LogError::Internal {
                file: name.clone(),
                place: Place::File,
                message: "the resumed log's recorder is gone".into(),
            }
            .into()
        })
    }

    /// Records one event of the continuation (`state_after`: the State after it).
    pub fn record(&mut self, env: &Envelope, state_after: &State) -> Result<Recorded, ResumeError> {
        if let Some(exp) = self.expected.get(self.next) {
            let (fresh, old) = (codec::encode(env), codec::encode(exp));
            if exp.seq != env.seq || fresh != old {
                return Err(ResumeError::Diverged {
                    file: self.name.clone(),
                    seq: env.seq,
                    what: format!(
                        "re-simulated {} (seq {}), the log has {} (seq {}); bincode bytes differ \
                         first at byte {}",
                        env.event.name(),
                        env.seq,
                        exp.event.name(),
                        exp.seq,
                        first_diff(&fresh, &old)
                    ),
                });
            }
            self.next += 1;
            self.checked += 1;
        }
        if let Some((after_seq, bytes)) = &self.snapshot_check {
            if *after_seq == env.seq {
                let now = state_after.to_bytes();
                if now != *bytes {
                    return Err(ResumeError::SnapshotDiffers {
                        file: self.name.clone(),
                        after_seq: *after_seq,
                        how: "re-simulated",
                        first_diff_byte: first_diff(&now, bytes),
                    });
                }
                self.snapshot_check = None;
            }
        }
        Ok(self.recorder()?.record(env, state_after)?)
    }

    /// Waits until every chunk closed so far is in the resumed log ([`Recorder::sync`]).
    pub fn sync(&mut self) -> Result<(), ResumeError> {
        Ok(self.recorder()?.sync()?)
    }

    /// Closes the resumed log (summary, sync) and renames it over the log.
    pub fn finish(mut self) -> Result<Resumed, ResumeError> {
        if let Some(exp) = self.expected.get(self.next) {
            return Err(ResumeError::Diverged {
                file: self.name.clone(),
                seq: exp.seq,
                what: format!(
                    "the resumed run ended before it, the log has {} there",
                    exp.event.name()
                ),
            });
        }
        if let Some((after_seq, _)) = &self.snapshot_check {
            return Err(ResumeError::Diverged {
                file: self.name.clone(),
                seq: *after_seq,
                what: "the resumed run ended before the snapshot it re-simulates".into(),
            });
        }
        let Some(rec) = self.recorder.take() else {
            return Err(LogError::Internal {
                file: self.name.clone(),
                place: Place::File,
                message: "the resumed log's recorder is gone".into(),
            }
            .into());
        };
        let events = rec.toc().events;
        rec.finish_file()?;
        std::fs::rename(&self.tmp, &self.path).map_err(io(
            &self.name,
            &format!("cannot move the resumed log {} over it", self.tmp.display()),
        ))?;
        self.done = true;
        // Make the rename itself durable. Best effort: some file systems cannot sync a folder,
        // and the log is complete and in place either way.
        if let Some(dir) = self.path.parent() {
            let dir = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            };
            let _ = File::open(dir).and_then(|d| d.sync_all());
        }
        Ok(Resumed {
            start: self.start,
            copied_events: self.copied,
            checked_events: self.checked,
            events,
            killed_last_seq: self.killed_last_seq,
        })
    }
}

impl Drop for ResumeSink {
    fn drop(&mut self) {
        if !self.done {
            drop(self.recorder.take());
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
