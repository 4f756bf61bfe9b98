//! Writing a log: [`write_options`] (the one place the MCAP options are chosen),
//! [`LogWriter`] (records: `lfd.run`, the sources as attachments, one schema and channel per
//! [`Channel`], events, snapshots, `lfd.toc`) and [`Recorder`] (the policy: when to snapshot
//! and when to flush, decided from the events alone so a resumed run writes the same bytes).
//! It never decides anything about the run itself and never reads a log.
//!
//! The bytes are a function of the events: chunks are compressed with zstd one by one on the
//! writer thread (schema version 4; `compression_threads(0)`: worker threads would change the
//! compressed bytes), the header's library string carries no version, all times are sim time,
//! attachments have time 0.

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Cursor, Seek, Write};
use std::path::Path;

use lfd_core::codec::BINCODE_CONFIG_NAME;
use lfd_core::scenario::{SourceFile, Sources};
use lfd_core::types::NS_PER_S;
use lfd_core::{Channel, Envelope, Event, State, SCHEMA_VERSION};
use mcap::records::{MessageHeader, Metadata};

use crate::compact::Compactor;
use crate::error::{LogError, Place};
use crate::meta::{RunMeta, Toc, RUN_METADATA, TOC_METADATA};
use crate::syncer::Syncer;

/// Target uncompressed size of a chunk.
pub const CHUNK_SIZE_BYTES: u64 = 1024 * 1024;
/// The header's library string (the mcap default embeds the crate version).
pub const LIBRARY: &str = "lfd-log";
/// Message and schema encoding of every channel.
pub const ENCODING: &str = "bincode";
/// LZ4 level of [`write_options_lz4`], named so it cannot drift with the library (below 3 is
/// LZ4's fast mode).
pub const COMPRESSION_LEVEL: u32 = 1;
/// zstd level of every log's chunks (zstd's own default), named so it cannot drift with the
/// library.
pub const ZSTD_LEVEL: i32 = 1;

/// The source roles, in [`Sources::files`] order; `lfd.run` maps `source.<role>` to the path.
pub(crate) const ROLES: [&str; 5] = ["scenario", "database", "robot", "skills", "demo_csv"];

/// The MCAP write options of every log (DESIGN §4). Schema version 4 (issue 25): chunks are
/// zstd-compressed, one at a time on the writer thread, and the 1 kHz channels are predicted
/// ([`crate::compact`]), which is what makes them compress (version 3 stored them uncompressed:
/// its mask of repeated pieces had already taken what LZ4 found, and LZ4 cost half the writer
/// thread). No message indexes: every reader here, and the official ones, find a chunk's
/// messages by reading the chunk, which holds them in time order; the indexes were 16 bytes a
/// message outside the compressed chunks, 2.6 MiB of the default run's log.
pub fn write_options() -> mcap::WriteOptions {
    mcap::WriteOptions::new()
        .profile("")
        .library(LIBRARY)
        .use_chunks(true)
        .chunk_size(Some(CHUNK_SIZE_BYTES))
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(ZSTD_LEVEL as u32)
        .compression_threads(0)
        .disable_seeking(false)
        .emit_statistics(true)
        .emit_summary_offsets(true)
        .emit_message_indexes(false)
        .emit_chunk_indexes(true)
        .emit_attachment_indexes(true)
        .emit_metadata_indexes(true)
        .repeat_channels(true)
        .repeat_schemas(true)
        .calculate_chunk_crcs(true)
        .calculate_data_section_crc(true)
        .calculate_summary_section_crc(true)
        .calculate_attachment_crcs(true)
}

/// [`write_options`] with LZ4 chunks and message indexes: the exports (`export --foxglove`),
/// which others' tools open and may seek by message, and the comparison of
/// `tools/bench/report.sh` (`examples/raw_write.rs`).
pub fn write_options_lz4() -> mcap::WriteOptions {
    write_options()
        .compression(Some(mcap::Compression::Lz4))
        .compression_level(COMPRESSION_LEVEL)
        .emit_message_indexes(true)
}

/// The schema record's data of a channel: the Rust type, the schema version, the encoding.
pub fn schema_text(channel: Channel) -> String {
    format!(
        "{} (events of channel {}), lfd SCHEMA_VERSION {SCHEMA_VERSION}, serde + bincode 2.0.1, \
         config {BINCODE_CONFIG_NAME}{}",
        channel.schema_name(),
        channel.topic(),
        match channel {
            Channel::ExecCommand | Channel::WorldStep | Channel::SensorWrench => {
                "; each message is a tag byte (0 whole, 2 predicted), seq and sim_time_ns (u64 \
                 LE), then the event's bincode bytes (0) or their residuals against a linear \
                 prediction from the channel's two previous messages, by byte plane (2): \
                 lfd_log::compact"
            }
            Channel::Snapshot => {
                "; a snapshot is after_seq and sim_time_ns (u64 LE), the count of demonstration \
                 frames it holds (u32 LE), then the State with no demonstration frames: they are \
                 the /demo/frame events of the same log"
            }
            _ => "",
        }
    )
}

fn media_type(path: &str) -> &'static str {
    if path.ends_with(".toml") {
        "application/toml"
    } else {
        "text/plain"
    }
}

/// `(role, name, file)` of every source, in attachment order. The name is the one the digest
/// uses ([`Sources::named`]: relative to the scenario's folder), so a log names its sources
/// the same way however the scenario's path was typed.
pub(crate) fn source_roles(sources: &Sources) -> Vec<(&'static str, &str, &SourceFile)> {
    ROLES
        .iter()
        .zip(sources.named())
        .map(|(role, (name, f))| (*role, name, f))
        .collect()
}

fn channel_index(channel: Channel) -> usize {
    Channel::ALL.iter().position(|c| *c == channel).unwrap_or(0)
}

/// How a [`LogWriter`] runs the MCAP writer (and its chunk compression).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Threading {
    /// On the caller's thread.
    Inline,
    /// On a writer thread fed in order through a bounded queue: the same calls in the same
    /// order, so the same bytes; compression leaves the simulation's thread. A flush waits
    /// until everything before it is written, so the crash guarantee is unchanged.
    Background,
}

/// Messages queued for the writer thread, in order: (header, seq, payload). Events travel as
/// values and are encoded on the writer thread (bincode is ≈ 7% of the simulation thread
/// otherwise); snapshots travel encoded (a State is ~100 kB and borrowed).
#[derive(Default)]
struct Batch {
    data: Vec<u8>,
    events: Vec<Envelope>,
    msgs: Vec<(MessageHeader, u64, Payload)>,
}

/// Where a queued message's payload is.
#[derive(Clone, Copy)]
enum Payload {
    /// `data[start..end]`, already encoded.
    Bytes(usize, usize),
    /// `events[i]`, to encode.
    Event(usize),
}

/// Batches are handed over at this many messages or bytes. Small batches keep the two threads
/// in step: at 512 the writer thread idled after every flush until the first batch came.
const BATCH_MESSAGES: usize = 64;
const BATCH_BYTES: usize = 256 * 1024;
/// Batches in flight (backpressure beyond that: ≤ 1 k events and a few snapshots in memory).
const QUEUE_BATCHES: usize = 16;

enum Cmd {
    Batch(Batch),
    /// Close the open chunk and flush the output.
    Flush,
    /// Answer on `ack` once everything before is done.
    Sync,
    Finish(BTreeMap<String, String>),
}

struct Background<W> {
    tx: std::sync::mpsc::SyncSender<Cmd>,
    ack: std::sync::mpsc::Receiver<()>,
    recycle: std::sync::mpsc::Receiver<Batch>,
    handle: std::thread::JoinHandle<Result<Option<W>, LogError>>,
    batch: Batch,
}

enum Sink<W: Write + Seek> {
    // Boxed: the mcap writer is ~1.2 kB, the handle of the thread ~0.1 kB.
    Inline(Box<mcap::Writer<W>>),
    Background(Background<W>),
}

fn write_error(file: &str, what: String) -> impl FnOnce(mcap::McapError) -> LogError {
    let file = file.to_string();
    move |source| LogError::Write { file, what, source }
}

fn what_of(channel_is_snapshot: bool, seq: u64) -> String {
    if channel_is_snapshot {
        format!("the snapshot after seq {seq}")
    } else {
        format!("event seq {seq}")
    }
}

/// Writes `lfd.toc`, the summary and the footer, flushes, returns the output.
fn finish_mcap<W: Write + Seek>(
    name: &str,
    mut mcap: mcap::Writer<W>,
    toc: BTreeMap<String, String>,
) -> Result<W, LogError> {
    mcap.write_metadata(&Metadata {
        name: TOC_METADATA.into(),
        metadata: toc,
    })
    .map_err(write_error(name, "metadata lfd.toc".into()))?;
    // Explicitly: `Drop` would swallow the error.
    mcap.finish()
        .map_err(write_error(name, "the summary".into()))?;
    let mut out = mcap.into_inner();
    out.flush().map_err(|source| LogError::Io {
        file: name.to_string(),
        what: "flushing the log".into(),
        source,
    })?;
    Ok(out)
}

/// The writer thread: performs the queued calls in order. It stops at the first failure
/// and returns it; the [`LogWriter`] then reports it at its next call.
fn writer_thread<W: Write + Seek>(
    name: String,
    snapshot_channel: u16,
    mut mcap: mcap::Writer<W>,
    rx: std::sync::mpsc::Receiver<Cmd>,
    ack: std::sync::mpsc::SyncSender<()>,
    recycle: std::sync::mpsc::Sender<Batch>,
) -> Result<Option<W>, LogError> {
    let mut buf = Vec::new();
    let mut compactor = Compactor::default();
    for cmd in rx {
        match cmd {
            Cmd::Batch(mut b) => {
                for (header, seq, payload) in &b.msgs {
                    let bytes = match *payload {
                        Payload::Bytes(start, end) => {
                            // Only snapshots travel encoded: the next tick messages are whole.
                            compactor.reset();
                            &b.data[start..end]
                        }
                        Payload::Event(i) => {
                            compactor.encode(&b.events[i], &mut buf);
                            &buf[..]
                        }
                    };
                    // The error's text only on an error (formatting it per message cost the
                    // writer thread 1%).
                    if let Err(e) = mcap.write_to_known_channel(header, bytes) {
                        let what = what_of(header.channel_id == snapshot_channel, *seq);
                        return Err(write_error(&name, what)(e));
                    }
                }
                b.data.clear();
                b.events.clear();
                b.msgs.clear();
                let _ = recycle.send(b);
            }
            Cmd::Flush => mcap.flush().map_err(write_error(&name, "a chunk".into()))?,
            Cmd::Sync => {
                if ack.send(()).is_err() {
                    return Ok(None);
                }
            }
            Cmd::Finish(toc) => return finish_mcap(&name, mcap, toc).map(Some),
        }
    }
    // The LogWriter was dropped without finish: the mcap writer's Drop closes the file.
    Ok(None)
}

/// Writes the records of one log. Use [`Recorder`] to get the snapshot and flush policy.
pub struct LogWriter<W: Write + Seek + Send + 'static> {
    name: String,
    /// MCAP channel id per entry of [`Channel::ALL`].
    channel_ids: [u16; Channel::ALL.len()],
    buf: Vec<u8>,
    /// The compact encoding's memory of the inline sink (the writer thread has its own).
    compactor: Compactor,
    /// None after the writer thread failed.
    sink: Option<Sink<W>>,
}

impl<W: Write + Seek + Send + 'static> std::fmt::Debug for LogWriter<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mode = match self.sink {
            Some(Sink::Inline(_)) => Some(Threading::Inline),
            Some(Sink::Background(_)) => Some(Threading::Background),
            None => None,
        };
        f.debug_struct("LogWriter")
            .field("name", &self.name)
            .field("threading", &mode)
            .finish_non_exhaustive()
    }
}

impl LogWriter<BufWriter<File>> {
    /// Creates (or replaces) the log file at `path` (writing on a background thread).
    pub fn create(path: &Path, sources: &Sources, run: &RunMeta) -> Result<Self, LogError> {
        let name = path.display().to_string();
        let file = File::create(path).map_err(|source| LogError::Io {
            file: name.clone(),
            what: "cannot create the log".into(),
            source,
        })?;
        let out = BufWriter::with_capacity(1 << 20, file);
        LogWriter::new(out, &name, sources, run, Threading::Background)
    }
}

impl LogWriter<Cursor<Vec<u8>>> {
    /// A log in memory (writing on a background thread); `name` is used in error messages.
    pub fn in_memory(name: &str, sources: &Sources, run: &RunMeta) -> Result<Self, LogError> {
        LogWriter::new(
            Cursor::new(Vec::new()),
            name,
            sources,
            run,
            Threading::Background,
        )
    }
}

impl<W: Write + Seek + Send + 'static> LogWriter<W> {
    /// Starts a log on `out`: header, `lfd.run`, the sources, then the schemas and channels in
    /// [`Channel::ALL`] order (metadata and attachments first: they close the open chunk, and
    /// registering channels opens one, which would leave a chunk without messages).
    pub fn new(
        out: W,
        name: &str,
        sources: &Sources,
        run: &RunMeta,
        threading: Threading,
    ) -> Result<Self, LogError> {
        let werr = |what: &str| write_error(name, what.to_string());
        let mut mcap = write_options()
            .create(out)
            .map_err(werr("the MCAP header"))?;
        let mut map = run.to_map();
        for (role, name, _) in source_roles(sources) {
            map.insert(format!("source.{role}"), name.to_string());
        }
        mcap.write_metadata(&Metadata {
            name: RUN_METADATA.into(),
            metadata: map,
        })
        .map_err(werr("metadata lfd.run"))?;
        for (_, name, f) in source_roles(sources) {
            mcap.attach(&mcap::Attachment {
                log_time: 0,
                create_time: 0,
                name: name.to_string(),
                media_type: media_type(name).into(),
                data: Cow::Borrowed(f.text.as_bytes()),
            })
            .map_err(werr(&format!("attachment {name}")))?;
        }
        // Put the header, `lfd.run` and the sources on disk now (no chunk is open, so this
        // writes no record and changes no byte): a run killed at any later point leaves a log
        // that names its run and holds its sources, which is all `simulate --resume` needs to
        // restart it even before its first chunk is complete.
        mcap.flush().map_err(werr("the log's header and sources"))?;
        let mut channel_ids = [0u16; Channel::ALL.len()];
        for (i, ch) in Channel::ALL.into_iter().enumerate() {
            let schema = mcap
                .add_schema(ch.schema_name(), ENCODING, schema_text(ch).as_bytes())
                .map_err(werr(&format!("the schema of {}", ch.topic())))?;
            channel_ids[i] = mcap
                .add_channel(schema, ch.topic(), ENCODING, &BTreeMap::new())
                .map_err(werr(&format!("channel {}", ch.topic())))?;
        }
        let sink = match threading {
            Threading::Inline => Sink::Inline(Box::new(mcap)),
            Threading::Background => {
                let (tx, rx) = std::sync::mpsc::sync_channel(QUEUE_BATCHES);
                let (ack_tx, ack) = std::sync::mpsc::sync_channel(1);
                let (recycle_tx, recycle) = std::sync::mpsc::channel();
                let thread_name = name.to_string();
                let snapshot_channel = channel_ids[channel_index(Channel::Snapshot)];
                let handle = std::thread::Builder::new()
                    .name("lfd-log-writer".into())
                    .spawn(move || {
                        writer_thread(thread_name, snapshot_channel, mcap, rx, ack_tx, recycle_tx)
                    })
                    .map_err(|source| LogError::Io {
                        file: name.to_string(),
                        what: "cannot start the log writer thread".into(),
                        source,
                    })?;
                Sink::Background(Background {
                    tx,
                    ack,
                    recycle,
                    handle,
                    batch: Batch::default(),
                })
            }
        };
        Ok(LogWriter {
            name: name.to_string(),
            channel_ids,
            buf: Vec::with_capacity(4096),
            compactor: Compactor::default(),
            sink: Some(sink),
        })
    }

    /// The name used in error messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The writer thread stopped early: its error (or its panic).
    fn thread_failure(name: &str, bg: Background<W>) -> LogError {
        drop(bg.tx);
        match bg.handle.join() {
            Ok(Err(e)) => e,
            Ok(Ok(_)) => LogError::Internal {
                file: name.to_string(),
                place: Place::File,
                message: "the log writer thread stopped early".into(),
            },
            Err(_) => LogError::Internal {
                file: name.to_string(),
                place: Place::File,
                message: "the log writer thread panicked".into(),
            },
        }
    }

    fn failed(&self) -> LogError {
        LogError::Internal {
            file: self.name.clone(),
            place: Place::File,
            message: "the log writer failed earlier".into(),
        }
    }

    /// Sends the open batch to the writer thread.
    fn send_batch(&mut self) -> Result<(), LogError> {
        let Some(Sink::Background(bg)) = &mut self.sink else {
            return Ok(());
        };
        if bg.batch.msgs.is_empty() {
            return Ok(());
        }
        let next = bg.recycle.try_recv().unwrap_or_default();
        let batch = std::mem::replace(&mut bg.batch, next);
        if bg.tx.send(Cmd::Batch(batch)).is_ok() {
            return Ok(());
        }
        self.take_failure()
    }

    /// Takes a dead background sink and returns its failure.
    fn take_failure(&mut self) -> Result<(), LogError> {
        match self.sink.take() {
            Some(Sink::Background(bg)) => Err(LogWriter::thread_failure(&self.name, bg)),
            Some(inline) => {
                self.sink = Some(inline);
                Ok(())
            }
            None => Err(self.failed()),
        }
    }

    fn header(&self, channel: Channel, seq: u64, sim_time_ns: u64) -> MessageHeader {
        MessageHeader {
            channel_id: self.channel_ids[channel_index(channel)],
            sequence: seq as u32,
            log_time: sim_time_ns,
            publish_time: sim_time_ns,
        }
    }

    /// Queues a message for the writer thread; hands the batch over when it is full.
    fn queue(
        &mut self,
        header: MessageHeader,
        seq: u64,
        payload: impl FnOnce(&mut Batch) -> Payload,
    ) -> Result<(), LogError> {
        let Some(Sink::Background(bg)) = self.sink.as_mut() else {
            return Err(self.failed());
        };
        let p = payload(&mut bg.batch);
        bg.batch.msgs.push((header, seq, p));
        if bg.batch.msgs.len() >= BATCH_MESSAGES || bg.batch.data.len() >= BATCH_BYTES {
            self.send_batch()?;
        }
        Ok(())
    }

    fn write_message(
        &mut self,
        channel: Channel,
        seq: u64,
        sim_time_ns: u64,
    ) -> Result<(), LogError> {
        let header = self.header(channel, seq, sim_time_ns);
        match self.sink.as_mut() {
            None => Err(self.failed()),
            Some(Sink::Inline(mcap)) => {
                mcap.write_to_known_channel(&header, &self.buf)
                    .map_err(write_error(
                        &self.name,
                        what_of(channel == Channel::Snapshot, seq),
                    ))
            }
            Some(Sink::Background(_)) => {
                let buf = std::mem::take(&mut self.buf);
                let r = self.queue(header, seq, |b| {
                    let start = b.data.len();
                    b.data.extend_from_slice(&buf);
                    Payload::Bytes(start, b.data.len())
                });
                self.buf = buf;
                r
            }
        }
    }

    /// Appends an event: the bincode bytes of the whole envelope on the event's channel (on
    /// `/exec/command` and `/world/step` the compact encoding of [`crate::compact`]), log_time = publish_time = sim_time_ns, sequence = seq (truncated to u32; the payload
    /// holds the full seq). With [`Threading::Background`] the writer thread encodes it (the
    /// same bytes: the same function of the same value).
    pub fn append(&mut self, env: &Envelope) -> Result<(), LogError> {
        if let Some(Sink::Background(_)) = self.sink {
            let header = self.header(env.event.channel(), env.seq, env.sim_time_ns);
            return self.queue(header, env.seq, |b| {
                b.events.push(env.clone());
                Payload::Event(b.events.len() - 1)
            });
        }
        self.compactor.encode(env, &mut self.buf);
        self.write_message(env.event.channel(), env.seq, env.sim_time_ns)
    }

    /// Writes a snapshot of `state`, the state after event `after_seq` at `sim_time_ns`.
    pub fn write_snapshot(
        &mut self,
        after_seq: u64,
        sim_time_ns: u64,
        state: &State,
    ) -> Result<(), LogError> {
        crate::snapshot::encode(after_seq, sim_time_ns, state, &mut self.buf);
        self.compactor.reset();
        self.write_message(Channel::Snapshot, after_seq, sim_time_ns)
    }

    /// Closes the open chunk (with its message indexes) and flushes the output. With
    /// [`Threading::Background`] the writer thread does so in order, and this call does not
    /// wait for it (waiting cost the simulation thread 20% of its time at one flush per
    /// second): a crash loses the open chunk and what is still queued (at most
    /// `QUEUE_BATCHES + 2` batches of `BATCH_MESSAGES` = 1,152 messages, ≈ 0.4 s of sim time
    /// and milliseconds of work). [`LogWriter::sync`] waits.
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.send_batch()?;
        match self.sink.as_mut() {
            None => Err(self.failed()),
            Some(Sink::Inline(mcap)) => mcap
                .flush()
                .map_err(write_error(&self.name, "a chunk".into())),
            Some(Sink::Background(bg)) => {
                if bg.tx.send(Cmd::Flush).is_err() {
                    return self.take_failure();
                }
                Ok(())
            }
        }
    }

    /// Waits until everything queued so far is written (every chunk closed by a
    /// [`LogWriter::flush`] before this call is in the output), and reports a failure of the
    /// writer thread.
    pub fn sync(&mut self) -> Result<(), LogError> {
        self.send_batch()?;
        match self.sink.as_mut() {
            None => Err(self.failed()),
            Some(Sink::Inline(_)) => Ok(()),
            Some(Sink::Background(bg)) => {
                if bg.tx.send(Cmd::Sync).is_err() || bg.ack.recv().is_err() {
                    return self.take_failure();
                }
                Ok(())
            }
        }
    }

    /// Writes `lfd.toc`, then the summary and footer (explicitly: `Drop` would swallow the
    /// error), flushes and returns the output.
    pub fn finish(mut self, toc: &Toc) -> Result<W, LogError> {
        self.send_batch()?;
        let name = self.name.clone();
        match self.sink.take() {
            None => Err(self.failed()),
            Some(Sink::Inline(mcap)) => finish_mcap(&name, *mcap, toc.to_map()),
            Some(Sink::Background(bg)) => {
                if bg.tx.send(Cmd::Finish(toc.to_map())).is_err() {
                    return Err(LogWriter::thread_failure(&name, bg));
                }
                drop(bg.tx);
                match bg.handle.join() {
                    Ok(Ok(Some(out))) => Ok(out),
                    Ok(Err(e)) => Err(e),
                    Ok(Ok(None)) | Err(_) => Err(LogError::Internal {
                        file: name,
                        place: Place::File,
                        message: "the log writer thread stopped before finishing".into(),
                    }),
                }
            }
        }
    }
}

impl<W: Write + Seek + Send + 'static> Drop for LogWriter<W> {
    /// Dropped without [`LogWriter::finish`] (an error path): the writer thread writes what
    /// was queued and the mcap writer closes the file as its own `Drop` does; wait for it, so
    /// no thread is left writing the file.
    fn drop(&mut self) {
        if let Some(Sink::Background(mut bg)) = self.sink.take() {
            let batch = std::mem::take(&mut bg.batch);
            if !batch.msgs.is_empty() {
                let _ = bg.tx.send(Cmd::Batch(batch));
            }
            drop(bg.tx);
            let _ = bg.handle.join();
        }
    }
}

/// What [`Recorder::record`] wrote besides the event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Recorded {
    pub snapshot: bool,
    pub flushed: bool,
}

/// Owns a [`LogWriter`] and applies THE POLICY, from the events alone:
/// - a snapshot after every `AttemptStarted`, and after the first event of every new whole
///   second of sim time (the first at the first event with `sim_time_ns ≥ 1 s`);
/// - a flush (chunk closed) before every snapshot (so each snapshot is the first message of
///   its chunk and a seek from it reads nothing before it), after the first event of every
///   new whole second and after every `AttemptEvaluated`: a crash loses at most the open
///   chunk (≤ 1 s of sim time) and the writer thread's queue ([`LogWriter::flush`]).
///
/// It records the table of contents and writes it at [`Recorder::finish`].
pub struct Recorder<W: Write + Seek + Send + 'static> {
    writer: LogWriter<W>,
    toc: Toc,
    /// Whole second of sim time of the last snapshot (0 before the first).
    snapshot_second: u64,
    /// Whole second of sim time of the last flush (0 before the first).
    flush_second: u64,
    /// Syncs a log file to disk in the background at every flush (files only).
    syncer: Option<Syncer>,
}

impl<W: Write + Seek + Send + 'static> std::fmt::Debug for Recorder<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("writer", &self.writer)
            .field("events", &self.toc.events)
            .finish_non_exhaustive()
    }
}

impl Recorder<BufWriter<File>> {
    /// A recorder writing the log file at `path`.
    pub fn create(path: &Path, sources: &Sources, run: &RunMeta) -> Result<Self, LogError> {
        let mut recorder = Recorder::new(LogWriter::create(path, sources, run)?);
        recorder.syncer = Syncer::spawn(path);
        Ok(recorder)
    }

    /// [`Recorder::finish`], then the file is flushed and synced to disk (the background
    /// syncs of the run left only its last chunks to sync; an error they met is this call's).
    pub fn finish_file(mut self) -> Result<(), LogError> {
        let name = self.writer.name.clone();
        let io = |what: &str| LogError::io(&name, what);
        let syncer = self.syncer.take();
        let buffered = self.finish()?;
        let file = buffered
            .into_inner()
            .map_err(|e| io("flushing the log")(e.into_error()))?;
        if let Some(e) = syncer.and_then(Syncer::finish) {
            return Err(io("syncing the log to disk")(e));
        }
        file.sync_all().map_err(io("syncing the log to disk"))
    }
}

impl Recorder<Cursor<Vec<u8>>> {
    /// A recorder writing to memory (`name` for messages); [`Recorder::finish`] returns the
    /// cursor, `into_inner()` the bytes.
    pub fn in_memory(name: &str, sources: &Sources, run: &RunMeta) -> Result<Self, LogError> {
        Ok(Recorder::new(LogWriter::in_memory(name, sources, run)?))
    }
}

impl<W: Write + Seek + Send + 'static> Recorder<W> {
    pub fn new(writer: LogWriter<W>) -> Self {
        Recorder {
            writer,
            toc: Toc::default(),
            snapshot_second: 0,
            flush_second: 0,
            syncer: None,
        }
    }

    /// The table of contents so far.
    pub fn toc(&self) -> &Toc {
        &self.toc
    }

    /// Appends `env`; `state_after` is the state after reducing it (snapshots are taken of it).
    #[inline(never)] // Its own entry in a profile (tools/bench/profile_tick.sh); a few calls a tick.
    pub fn record(&mut self, env: &Envelope, state_after: &State) -> Result<Recorded, LogError> {
        let usage = |what: String| LogError::Usage {
            file: self.writer.name.clone(),
            place: Place::Seq(env.seq),
            what,
        };
        if env.seq != self.toc.events {
            return Err(usage(format!(
                "events must be recorded in order: expected seq {}",
                self.toc.events
            )));
        }
        if self.toc.last_seq.is_some() && env.sim_time_ns < self.toc.last_time_ns {
            return Err(usage(format!(
                "sim time went back from {} ns to {} ns",
                self.toc.last_time_ns, env.sim_time_ns
            )));
        }
        if state_after.last_seq != Some(env.seq) || state_after.sim_time_ns != env.sim_time_ns {
            return Err(usage(format!(
                "the state passed is after seq {:?} at {} ns, not after this event",
                state_after.last_seq, state_after.sim_time_ns
            )));
        }
        self.writer.append(env)?;
        self.toc.note_event(env);
        let second = env.sim_time_ns / NS_PER_S;
        let mut done = Recorded::default();
        let snapshot =
            matches!(env.event, Event::AttemptStarted(_)) || second > self.snapshot_second;
        // A snapshot starts its own chunk (the chunk is closed first), so a seek from it reads
        // no chunk before it.
        if snapshot || matches!(env.event, Event::AttemptEvaluated(_)) || second > self.flush_second
        {
            self.writer.flush()?;
            self.flush_second = second;
            done.flushed = true;
            if let Some(s) = &self.syncer {
                s.poke();
            }
        }
        if snapshot {
            self.writer
                .write_snapshot(env.seq, env.sim_time_ns, state_after)?;
            self.toc.note_snapshot(env.seq, env.sim_time_ns);
            self.snapshot_second = second;
            done.snapshot = true;
        }
        Ok(done)
    }

    /// Records the events of `reader` from seq 0 through `upto` (inclusive; `None`: all),
    /// folding each with `reduce`, and returns the state after the last one. The first step of
    /// resuming a truncated log: a recorder fed the same events writes the same bytes, so
    /// continuing from here ends in the bytes of an uninterrupted run.
    pub fn rewrite_from(
        &mut self,
        reader: &crate::LogReader,
        model: &lfd_core::Model,
        upto: Option<u64>,
    ) -> Result<State, LogError> {
        use crate::fold::{fold, FoldFrom, FoldSpan, FoldUntil, Step};
        let span = FoldSpan {
            from: FoldFrom::Start,
            until: upto.map_or(FoldUntil::End, |seq| FoldUntil::Event {
                seq,
                sim_time_ns: None,
            }),
            snapshots: false,
        };
        let folded = fold(reader, model, span, |step| {
            if let Step::Event(env, state) = step {
                self.record(env, state)?;
            }
            Ok::<_, LogError>(std::ops::ControlFlow::Continue(()))
        })?;
        Ok(folded.state)
    }

    /// Waits until every chunk closed so far is in the output ([`LogWriter::sync`]).
    pub fn sync(&mut self) -> Result<(), LogError> {
        self.writer.sync()
    }

    /// Writes `lfd.toc`, the summary and the footer; returns the output.
    pub fn finish(self) -> Result<W, LogError> {
        let Recorder { writer, toc, .. } = self;
        writer.finish(&toc)
    }
}
