//! Reading a log: [`LogReader`] opens a file (or bytes), reads `lfd.run` (refusing another
//! schema version), the attached sources and `lfd.toc`, and reads messages through the sans-io
//! `IndexedReader`, seeking by sim time so only the chunks needed are read.
//!
//! A log without a summary (a crashed or cut-off run) is scanned linearly instead: every
//! complete chunk is recovered (each decompressed and CRC-checked on its own before any of its
//! records is used; the scan stops cleanly at the first record that is incomplete or bad), the
//! table of contents is rebuilt, and [`LogReader::truncated`] says `log truncated after seq N`.
//! The recovered chunks then get a chunk index of their own, so replay reads them exactly like
//! a complete log.
//!
//! Every decoded event is checked: it decodes completely, it sits on its event's channel, the
//! MCAP header agrees with the payload (log time = sim time, sequence = seq), seqs are
//! consecutive and times never decrease. Nothing here panics on any bytes: lengths are bounded
//! before anything is allocated (payloads decode under a bincode limit), and the MCAP library is called behind a guard that turns a
//! panic into [`LogError::Internal`]. This module never writes.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::ops::ControlFlow;
use std::path::Path;
use std::sync::{Mutex, PoisonError};

use lfd_core::codec;
use lfd_core::scenario::{SourceFile, Sources};
use lfd_core::{Channel, Envelope, Marker};
use mcap::records::{op, ChunkIndex, MessageHeader, MetadataIndex, Record};
use mcap::sans_io::indexed_reader::ReadOrder;
use mcap::sans_io::{
    IndexedReadEvent, IndexedReader, IndexedReaderOptions, LinearReadEvent, LinearReader,
    LinearReaderOptions, SummaryReadEvent, SummaryReader, SummaryReaderOptions,
};
use mcap::{McapError, Summary, MAGIC};

use crate::error::{LogError, Place};
use crate::meta::{
    RunMeta, Snapshot, SnapshotHead, Toc, TocSnapshot, Truncation, RUN_METADATA, TOC_METADATA,
};
use crate::writer::{ENCODING, ROLES};

/// The largest record (or uncompressed chunk) the reader accepts. A log's chunks are ~1 MiB
/// plus at most one large message (a snapshot); the bound keeps a corrupt length from
/// allocating without limit.
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// The most a decoded payload may claim for its strings and containers (bincode's decode
/// limit, in bytes of memory). Without it a corrupt length prefix (a string "of 2^40 bytes")
/// makes bincode allocate that much before it finds the payload too short: an abort, not an
/// error. A payload is at most one record ([`MAX_RECORD_BYTES`]), and no real payload claims
/// more memory than that for its contents.
pub const MAX_DECODE_BYTES: usize = MAX_RECORD_BYTES;

/// Decodes a payload read from a log: lfd's bincode configuration (the bytes are those of
/// `lfd_core::codec`) with a decode-time limit of [`MAX_DECODE_BYTES`], so a length prefix is
/// never taken at its word. Every byte must be consumed.
pub(crate) fn decode_payload<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
) -> Result<T, codec::DecodeError> {
    let type_name = std::any::type_name::<T>();
    let config = codec::config().with_limit::<MAX_DECODE_BYTES>();
    let (value, used) = bincode::serde::decode_from_slice::<T, _>(bytes, config)
        .map_err(|source| codec::DecodeError { type_name, source })?;
    if used != bytes.len() {
        return Err(codec::DecodeError {
            type_name,
            source: bincode::error::DecodeError::OtherString(format!(
                "{} trailing bytes after the value",
                bytes.len() - used
            )),
        });
    }
    Ok(value)
}

/// The name of a log read from memory, in messages.
pub const MEMORY_NAME: &str = "<memory>";

/// One chunk of the log, as its index (or the recovery scan) describes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChunkSpan {
    /// Byte offset of the chunk record (its opcode).
    pub offset: u64,
    /// Length of the whole chunk record (opcode and length prefix included).
    pub length: u64,
    pub start_time_ns: u64,
    pub end_time_ns: u64,
}

enum Source {
    Bytes(Vec<u8>),
    File(Mutex<File>),
}

/// One message as the indexed reader yields it.
pub(crate) struct Msg<'a> {
    pub channel: Channel,
    pub header: MessageHeader,
    pub data: &'a [u8],
}

/// Runs `f`, turning a panic inside the MCAP library into [`LogError::Internal`].
pub(crate) fn guarded<T>(
    file: &str,
    place: Place,
    f: impl FnOnce() -> Result<T, LogError>,
) -> Result<T, LogError> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(LogError::Internal {
                file: file.to_string(),
                place,
                message,
            })
        }
    }
}

fn io_err(file: &str, what: &str) -> impl FnOnce(std::io::Error) -> LogError {
    let file = file.to_string();
    let what = what.to_string();
    move |source| LogError::Io { file, what, source }
}

/// An open log.
pub struct LogReader {
    name: String,
    src: Source,
    len: u64,
    /// The real summary, or (after recovery) one holding the recovered chunks' indexes.
    summary: Summary,
    /// Its chunk indexes in file order.
    chunks_by_offset: Vec<ChunkIndex>,
    channels: BTreeMap<u16, Channel>,
    run: RunMeta,
    run_map: BTreeMap<String, String>,
    sources: Sources,
    toc: Toc,
    truncation: Option<Truncation>,
}

impl std::fmt::Debug for LogReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LogReader")
            .field("name", &self.name)
            .field("len", &self.len)
            .field("run", &self.run)
            .field("events", &self.toc.events)
            .field("truncation", &self.truncation)
            .finish_non_exhaustive()
    }
}

/// Checks the first bytes of a file.
fn check_magic(name: &str, head: &[u8]) -> Result<(), LogError> {
    if head == MAGIC {
        Ok(())
    } else if head.is_empty() {
        Err(LogError::corrupt(
            name,
            Place::File,
            "empty file (0 bytes): not an MCAP log",
        ))
    } else if MAGIC.starts_with(head) {
        Err(LogError::corrupt(
            name,
            Place::File,
            format!("log truncated inside its MCAP magic ({} bytes)", head.len()),
        ))
    } else {
        Err(LogError::NotMcap {
            file: name.to_string(),
        })
    }
}

/// Whether the summary indexes every chunk (else the log is scanned linearly).
fn summary_usable(s: &Summary) -> bool {
    match &s.stats {
        Some(st) => st.chunk_count as usize == s.chunk_indexes.len() && st.chunk_count > 0,
        None => !s.chunk_indexes.is_empty(),
    }
}

fn read_summary_file(file: &mut File, len: u64) -> Result<Option<Summary>, McapError> {
    // The summary reader asks for one record at a time: buffer the file, or every record of
    // the summary is a system call.
    let mut file = std::io::BufReader::with_capacity(256 * 1024, file);
    let mut r =
        SummaryReader::new_with_options(SummaryReaderOptions::default().with_file_size(len));
    while let Some(ev) = r.next_event() {
        match ev? {
            SummaryReadEvent::ReadRequest(n) => {
                let got = file.read(r.insert(n))?;
                r.notify_read(got);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = file.seek(to)?;
                r.notify_seeked(pos);
            }
        }
    }
    Ok(r.finish())
}

/// Whether an attachment record body is long enough for `mcap::parse_record` (which slices it
/// without checking).
fn attachment_body_ok(body: &[u8]) -> bool {
    let mut at: usize = 16; // log_time, create_time
    for _ in 0..2 {
        let Some(b) = body.get(at..at + 4) else {
            return false;
        };
        let n = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
        at = match at.checked_add(4 + n) {
            Some(a) => a,
            None => return false,
        };
    }
    // data length (8), data, crc (4)
    let Some(b) = body.get(at..at + 8) else {
        return false;
    };
    let data_len = u64::from_le_bytes(b.try_into().unwrap_or([0xff; 8]));
    let after = at + 8;
    body.len() >= after + 4 && data_len <= (body.len() - after - 4) as u64
}

/// Parses an attachment record body into (name, data).
fn parse_attachment(body: &[u8]) -> Result<(String, Vec<u8>), String> {
    if !attachment_body_ok(body) {
        return Err("attachment record too short for its fields".into());
    }
    match mcap::parse_record(op::ATTACHMENT, body) {
        Ok(Record::Attachment { header, data, .. }) => Ok((header.name, data.into_owned())),
        Ok(_) => Err("not an attachment record".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// Puts the bytes `[offset, offset + n)` of `bytes` (bounded by its end) into a sans-io reader.
fn feed_linear(reader: &mut LinearReader, bytes: &[u8], fed: &mut usize, n: usize) {
    let k = n.min(bytes.len() - *fed);
    reader.insert(k).copy_from_slice(&bytes[*fed..*fed + k]);
    reader.notify_read(k);
    *fed += k;
}

/// Whether `records` is whole records end to end (opcode, u64 length, body). The MCAP
/// library's linear reader takes an uncompressed chunk's inner lengths at their word and
/// overflows its count of the bytes left (a panic in debug builds, a read past the chunk in
/// release builds): such a chunk is refused before the library sees it.
fn records_tile(records: &[u8]) -> bool {
    let mut at = 0usize;
    while at < records.len() {
        let Some(head) = records.get(at..at + 9) else {
            return false;
        };
        let len = u64::from_le_bytes([
            head[1], head[2], head[3], head[4], head[5], head[6], head[7], head[8],
        ]);
        match usize::try_from(len)
            .ok()
            .and_then(|n| at.checked_add(9)?.checked_add(n))
        {
            Some(end) if end <= records.len() => at = end,
            _ => return false,
        }
    }
    true
}

/// Opcodes of the records a summary section may hold.
const SUMMARY_OPCODES: [u8; 7] = [
    op::SCHEMA,
    op::CHANNEL,
    op::CHUNK_INDEX,
    op::ATTACHMENT_INDEX,
    op::STATISTICS,
    op::METADATA_INDEX,
    op::SUMMARY_OFFSET,
];

/// The footer record (opcode, length, summary start, summary offset start, CRC) and the magic.
const FOOTER_TAIL_BYTES: usize = 9 + 20 + 8;

/// Where the footer says the summary section starts (None: no footer, or no summary).
fn footer_summary_start(tail: &[u8]) -> Option<u64> {
    let t = tail.get(tail.len().checked_sub(FOOTER_TAIL_BYTES)?..)?;
    if t[0] != op::FOOTER || t[1..9] != 20u64.to_le_bytes() || t[29..] != *MAGIC {
        return None;
    }
    let start = u64::from_le_bytes(t[9..17].try_into().ok()?);
    (start != 0).then_some(start)
}

/// Checks, before the MCAP library parses it, that the summary section the footer points at
/// (`section`, from byte `start` up to the footer `tail`) is whole records of the kinds a
/// summary holds, and that it matches the footer's summary CRC. A corrupt footer can point into
/// the data section, where the library's summary reader would parse chunks (see
/// [`records_tile`]); a flipped byte inside a summary record otherwise reaches the user only as
/// the library's "Record parse failed", or not at all when it lands in a number.
fn check_summary_section(start: u64, section: &[u8], tail: &[u8]) -> Result<(), String> {
    check_summary_records(start, section)?;
    // The footer's CRC covers the summary section and the footer up to the CRC field.
    let want = u32::from_le_bytes([tail[25], tail[26], tail[27], tail[28]]);
    if want != 0 {
        let mut h = crc32fast::Hasher::new();
        h.update(section);
        h.update(&tail[..25]);
        let got = h.finalize();
        if got != want {
            return Err(format!(
                "the summary section (bytes {start}–{}) fails its CRC (the footer says \
                 {want:08X}, the bytes give {got:08X}): its index of chunks, channels and \
                 metadata is corrupt",
                start + section.len() as u64
            ));
        }
    }
    Ok(())
}

/// The record walk of [`check_summary_section`].
fn check_summary_records(start: u64, section: &[u8]) -> Result<(), String> {
    let mut at = 0usize;
    while at < section.len() {
        let Some(head) = section.get(at..at + 9) else {
            return Err(format!(
                "the summary section (from byte {start}) ends inside a record header at byte {}",
                start + at as u64
            ));
        };
        if !SUMMARY_OPCODES.contains(&head[0]) {
            return Err(format!(
                "the footer puts the summary section at byte {start}, but byte {} starts a \
                 record of opcode {:#04x}, which a summary section does not hold",
                start + at as u64,
                head[0]
            ));
        }
        let len = u64::from_le_bytes([
            head[1], head[2], head[3], head[4], head[5], head[6], head[7], head[8],
        ]);
        match usize::try_from(len)
            .ok()
            .and_then(|n| at.checked_add(9)?.checked_add(n))
        {
            Some(end) if end <= section.len() => at = end,
            _ => {
                return Err(format!(
                    "the summary record at byte {} claims {len} bytes, past the footer",
                    start + at as u64
                ))
            }
        }
    }
    Ok(())
}

/// [`check_summary_section`] on a log in memory. Ok when there is no footer or no summary
/// (the summary reader then says so itself).
fn check_summary_bytes(bytes: &[u8]) -> Result<(), String> {
    let Some(start) = footer_summary_start(bytes) else {
        return Ok(());
    };
    let footer_at = bytes.len() - FOOTER_TAIL_BYTES;
    let Some(section) = usize::try_from(start)
        .ok()
        .filter(|s| *s >= MAGIC.len() && *s <= footer_at)
        .map(|s| &bytes[s..footer_at])
    else {
        return Err(format!(
            "the footer puts the summary section at byte {start}, outside the file's {} bytes \
             of records",
            footer_at
        ));
    };
    check_summary_section(start, section, &bytes[footer_at..])
}

/// [`check_summary_section`] on a log file of `len` bytes.
fn check_summary_file(file: &mut File, len: u64) -> Result<(), String> {
    let Some(footer_at) = len.checked_sub(FOOTER_TAIL_BYTES as u64) else {
        return Ok(());
    };
    let mut tail = [0u8; FOOTER_TAIL_BYTES];
    if file
        .seek(SeekFrom::Start(footer_at))
        .and_then(|_| file.read_exact(&mut tail))
        .is_err()
    {
        return Ok(()); // the summary reader reports the read error
    }
    let Some(start) = footer_summary_start(&tail) else {
        return Ok(());
    };
    if start < MAGIC.len() as u64
        || start > footer_at
        || footer_at - start > MAX_RECORD_BYTES as u64
    {
        return Err(format!(
            "the footer puts the summary section at byte {start}, outside the file's {footer_at} \
             bytes of records (or more than {MAX_RECORD_BYTES} bytes before the footer)"
        ));
    }
    let mut section = vec![0u8; (footer_at - start) as usize];
    if file
        .seek(SeekFrom::Start(start))
        .and_then(|_| file.read_exact(&mut section))
        .is_err()
    {
        return Ok(());
    }
    check_summary_section(start, &section, &tail)
}

/// Decompresses one chunk record (`body` as the outer scan yields it) and returns its inner
/// records, after the CRC of the whole uncompressed chunk was checked.
pub(crate) fn chunk_records(body: &[u8]) -> Result<Vec<(u8, Vec<u8>)>, McapError> {
    if let Ok(Record::Chunk { header, data }) = mcap::parse_record(op::CHUNK, body) {
        if header.compression.is_empty() && !records_tile(&data) {
            return Err(McapError::UnexpectedEoc);
        }
    }
    let mut framed = Vec::with_capacity(9 + body.len());
    framed.push(op::CHUNK);
    framed.extend_from_slice(&(body.len() as u64).to_le_bytes());
    framed.extend_from_slice(body);
    let mut lr = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(MAX_RECORD_BYTES),
    );
    let mut fed = 0;
    let mut out = Vec::new();
    while let Some(ev) = lr.next_event() {
        match ev? {
            LinearReadEvent::ReadRequest(n) => feed_linear(&mut lr, &framed, &mut fed, n),
            LinearReadEvent::Record { opcode, data } => out.push((opcode, data.to_vec())),
        }
    }
    Ok(out)
}

/// Checks that consecutive events follow each other.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Continuity {
    pub next_seq: Option<u64>,
    pub last_time_ns: u64,
}

impl Continuity {
    pub fn new() -> Continuity {
        Continuity {
            next_seq: None,
            last_time_ns: 0,
        }
    }

    pub fn starting_at(seq: u64, time_ns: u64) -> Continuity {
        Continuity {
            next_seq: Some(seq),
            last_time_ns: time_ns,
        }
    }

    pub fn check(&mut self, file: &str, env: &Envelope) -> Result<(), LogError> {
        if let Some(expected) = self.next_seq {
            if env.seq != expected {
                return Err(LogError::corrupt(
                    file,
                    Place::Seq(env.seq),
                    format!(
                        "events out of order: expected seq {expected}, found seq {}",
                        env.seq
                    ),
                ));
            }
            if env.sim_time_ns < self.last_time_ns {
                return Err(LogError::corrupt(
                    file,
                    Place::Seq(env.seq),
                    format!(
                        "sim time goes back from {} ns to {} ns",
                        self.last_time_ns, env.sim_time_ns
                    ),
                ));
            }
        }
        self.next_seq = Some(env.seq.saturating_add(1));
        self.last_time_ns = env.sim_time_ns;
        Ok(())
    }
}

/// Decodes an event message and checks it against its MCAP header and channel.
pub(crate) fn decode_event(file: &str, m: &Msg<'_>) -> Result<Envelope, LogError> {
    let env: Envelope = decode_payload(m.data).map_err(|e| {
        LogError::corrupt(
            file,
            Place::Message {
                topic: m.channel.topic().into(),
                log_time_ns: m.header.log_time,
            },
            e.to_string(),
        )
    })?;
    let bad = |what: String| LogError::corrupt(file, Place::Seq(env.seq), what);
    if env.event.channel() != m.channel {
        return Err(bad(format!(
            "{} on channel {}, expected {}",
            env.event.name(),
            m.channel.topic(),
            env.event.channel().topic()
        )));
    }
    if m.header.log_time != env.sim_time_ns || m.header.publish_time != env.sim_time_ns {
        return Err(bad(format!(
            "MCAP log time {} ns / publish time {} ns differ from the event's sim time {} ns",
            m.header.log_time, m.header.publish_time, env.sim_time_ns
        )));
    }
    if m.header.sequence != env.seq as u32 {
        return Err(bad(format!(
            "MCAP sequence {} differs from the event's seq (mod 2^32: {})",
            m.header.sequence, env.seq as u32
        )));
    }
    Ok(env)
}

/// Decodes the head of a snapshot message and checks it against its MCAP header.
pub(crate) fn snapshot_head(file: &str, m: &Msg<'_>) -> Result<SnapshotHead, LogError> {
    let place = || Place::Message {
        topic: m.channel.topic().into(),
        log_time_ns: m.header.log_time,
    };
    let head = SnapshotHead::decode(m.data)
        .ok_or_else(|| LogError::corrupt(file, place(), "snapshot too short for its header"))?;
    if head.sim_time_ns != m.header.log_time || m.header.sequence != head.after_seq as u32 {
        return Err(LogError::corrupt(
            file,
            place(),
            format!(
                "snapshot after seq {} at {} ns disagrees with its MCAP header (sequence {}, log time {} ns)",
                head.after_seq, head.sim_time_ns, m.header.sequence, m.header.log_time
            ),
        ));
    }
    Ok(head)
}

/// Messages copied out of the reader's chunk buffers, handed from the reading thread to the
/// folding thread.
#[derive(Default)]
struct Batch {
    data: Vec<u8>,
    items: Vec<(Channel, MessageHeader, usize, usize)>,
}

impl Batch {
    fn push(&mut self, m: &Msg<'_>) {
        let start = self.data.len();
        self.data.extend_from_slice(m.data);
        self.items
            .push((m.channel, m.header, start, self.data.len()));
    }
}

/// Which messages a scan reads: `lower ≤ log_time ≤ upper`, in file order. With `prune`, only
/// the chunks that start at or after `lower` are read: a seek from a snapshot, which the
/// writer puts first in its chunk, need not decompress the chunk before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Span {
    pub lower: u64,
    pub upper: Option<u64>,
    pub prune: bool,
}

impl Span {
    pub fn between(lower: u64, upper: Option<u64>) -> Span {
        Span {
            lower,
            upper,
            prune: false,
        }
    }

    /// From the snapshot taken at `t_ns` (the first message of its chunk).
    pub fn from_snapshot(t_ns: u64, upper: Option<u64>) -> Span {
        Span {
            lower: t_ns,
            upper,
            prune: true,
        }
    }
}

/// Pulls messages out of an [`IndexedReader`], doing its reads.
pub(crate) struct Pump {
    ir: IndexedReader,
    buf: Vec<u8>,
    /// Data offset of the chunk inserted last (for error places).
    chunk_data_at: u64,
}

impl Pump {
    /// Messages with `lower ≤ log_time ≤ upper`, in file order (= seq order).
    pub fn new(reader: &LogReader, span: Span) -> Result<Pump, LogError> {
        let Span {
            lower,
            upper,
            prune,
        } = span;
        let mut opts = IndexedReaderOptions::new()
            .with_order(ReadOrder::File)
            .starting_at(lower)
            .with_record_length_limit(MAX_RECORD_BYTES);
        if let Some(u) = upper {
            opts = opts.ending_at(u);
        }
        let pruned;
        let summary = if prune {
            // File order is time order: the chunks from the first that starts at `lower`.
            let by_offset = &reader.chunks_by_offset;
            let from = by_offset.partition_point(|c| c.message_start_time < lower);
            let to = upper.map_or(by_offset.len(), |u| {
                by_offset.partition_point(|c| c.message_start_time <= u)
            });
            pruned = Summary {
                chunk_indexes: by_offset[from..to.max(from)].to_vec(),
                ..Summary::default()
            };
            &pruned
        } else {
            &reader.summary
        };
        let ir = IndexedReader::new_with_options(summary, opts).map_err(|e| {
            LogError::corrupt(&reader.name, Place::Summary, format!("chunk index: {e}"))
        })?;
        Ok(Pump {
            ir,
            buf: Vec::new(),
            chunk_data_at: 0,
        })
    }

    /// Feeds `on_msg` until it returns `Some` (which is returned) or the messages end.
    pub fn next<T>(
        &mut self,
        reader: &LogReader,
        mut on_msg: impl FnMut(Msg<'_>) -> Result<Option<T>, LogError>,
    ) -> Result<Option<T>, LogError> {
        loop {
            let (offset, length) = match self.ir.next_event() {
                None => return Ok(None),
                Some(Err(e)) => {
                    return Err(LogError::corrupt(
                        &reader.name,
                        reader.chunk_place(self.chunk_data_at),
                        e.to_string(),
                    ))
                }
                Some(Ok(IndexedReadEvent::ReadChunkRequest { offset, length })) => (offset, length),
                Some(Ok(IndexedReadEvent::Message { header, data })) => {
                    let Some(channel) = reader.channels.get(&header.channel_id).copied() else {
                        return Err(LogError::corrupt(
                            &reader.name,
                            reader.chunk_place(self.chunk_data_at),
                            format!(
                                "a message on channel id {}, which the log does not define",
                                header.channel_id
                            ),
                        ));
                    };
                    match on_msg(Msg {
                        channel,
                        header,
                        data,
                    })? {
                        Some(t) => return Ok(Some(t)),
                        None => continue,
                    }
                }
            };
            self.chunk_data_at = offset;
            let ir = &mut self.ir;
            let inserted = reader.with_range(offset, length, &mut self.buf, |bytes| {
                ir.insert_chunk_record_data(offset, bytes)
            })?;
            inserted.map_err(|e| {
                LogError::corrupt(&reader.name, reader.chunk_place(offset), e.to_string())
            })?;
        }
    }
}

impl LogReader {
    /// Opens a log file. Reads only its summary, metadata and attachments (and, for a log
    /// without a summary, scans it once to recover its complete chunks).
    pub fn open(path: &Path) -> Result<LogReader, LogError> {
        let name = path.display().to_string();
        guarded(&name.clone(), Place::File, move || {
            let mut file = File::open(path).map_err(io_err(&name, "cannot open the log"))?;
            let len = file
                .metadata()
                .map_err(io_err(&name, "cannot read the file's size"))?
                .len();
            let mut head = Vec::with_capacity(8);
            (&mut file)
                .take(8)
                .read_to_end(&mut head)
                .map_err(io_err(&name, "cannot read the log"))?;
            check_magic(&name, &head)?;
            let tail_is_magic = len >= 16 && {
                let mut tail = [0u8; 8];
                file.seek(SeekFrom::End(-8))
                    .and_then(|_| file.read_exact(&mut tail))
                    .map_err(io_err(&name, "cannot read the log"))?;
                tail == MAGIC
            };
            let summary = match check_summary_file(&mut file, len) {
                Ok(()) => read_summary_file(&mut file, len).map_err(|e| e.to_string()),
                Err(why) => Err(why),
            };
            match summary {
                Ok(Some(summary)) if summary_usable(&summary) => {
                    LogReader::with_summary(name, Source::File(Mutex::new(file)), len, summary)
                }
                Err(e) if tail_is_magic => Err(LogError::corrupt(
                    &name,
                    Place::Summary,
                    format!("the file ends like a complete log but its summary is unreadable: {e}"),
                )),
                _ => {
                    let mut bytes = Vec::with_capacity((len as usize).min(1 << 30));
                    file.seek(SeekFrom::Start(0))
                        .and_then(|_| file.read_to_end(&mut bytes))
                        .map_err(io_err(&name, "cannot read the log"))?;
                    LogReader::recover(name, bytes)
                }
            }
        })
    }

    /// Reads a log from memory (named [`MEMORY_NAME`] in messages).
    pub fn from_bytes(bytes: Vec<u8>) -> Result<LogReader, LogError> {
        LogReader::from_bytes_named(MEMORY_NAME, bytes)
    }

    /// Reads a log from memory, naming it `name` in messages.
    pub fn from_bytes_named(name: &str, bytes: Vec<u8>) -> Result<LogReader, LogError> {
        let name = name.to_string();
        guarded(&name.clone(), Place::File, move || {
            check_magic(&name, &bytes[..bytes.len().min(8)])?;
            let len = bytes.len() as u64;
            let tail_is_magic = bytes.len() >= 16 && bytes.ends_with(MAGIC);
            let summary = match check_summary_bytes(&bytes) {
                Ok(()) => Summary::read(&bytes).map_err(|e| e.to_string()),
                Err(why) => Err(why),
            };
            match summary {
                Ok(Some(summary)) if summary_usable(&summary) => {
                    LogReader::with_summary(name, Source::Bytes(bytes), len, summary)
                }
                Err(e) if tail_is_magic => Err(LogError::corrupt(
                    &name,
                    Place::Summary,
                    format!("the file ends like a complete log but its summary is unreadable: {e}"),
                )),
                _ => LogReader::recover(name, bytes),
            }
        })
    }

    fn with_range<R>(
        &self,
        offset: u64,
        length: usize,
        buf: &mut Vec<u8>,
        f: impl FnOnce(&[u8]) -> R,
    ) -> Result<R, LogError> {
        let end = offset
            .checked_add(length as u64)
            .filter(|e| *e <= self.len)
            .ok_or_else(|| {
                LogError::corrupt(
                    &self.name,
                    Place::Byte(offset),
                    format!(
                        "{length} bytes from byte {offset} run past the end of the file ({} bytes)",
                        self.len
                    ),
                )
            })?;
        match &self.src {
            Source::Bytes(b) => Ok(f(&b[offset as usize..end as usize])),
            Source::File(m) => {
                let mut file = m.lock().unwrap_or_else(PoisonError::into_inner);
                buf.clear();
                buf.resize(length, 0);
                file.seek(SeekFrom::Start(offset))
                    .and_then(|_| file.read_exact(buf))
                    .map_err(io_err(&self.name, "cannot read the log"))?;
                Ok(f(buf))
            }
        }
    }

    fn chunk_place(&self, data_offset: u64) -> Place {
        self.summary
            .chunk_indexes
            .iter()
            .find(|c| c.compressed_data_offset().ok() == Some(data_offset))
            .map_or(Place::Byte(data_offset), |c| {
                Place::Chunk(c.chunk_start_offset)
            })
    }

    fn read_metadata(&self, idx: &MetadataIndex) -> Result<BTreeMap<String, String>, LogError> {
        let place = || Place::Metadata(idx.name.clone());
        let length = usize::try_from(idx.length)
            .unwrap_or(usize::MAX)
            .min(MAX_RECORD_BYTES);
        let local = MetadataIndex {
            offset: 0,
            length: length as u64,
            name: idx.name.clone(),
        };
        let m = self
            .with_range(idx.offset, length, &mut Vec::new(), |bytes| {
                mcap::read::metadata(bytes, &local)
            })?
            .map_err(|e| LogError::corrupt(&self.name, place(), e.to_string()))?;
        if m.name != idx.name {
            return Err(LogError::corrupt(
                &self.name,
                place(),
                format!(
                    "the index names `{}` but the record is `{}`",
                    idx.name, m.name
                ),
            ));
        }
        Ok(m.metadata)
    }

    fn with_summary(
        name: String,
        src: Source,
        len: u64,
        summary: Summary,
    ) -> Result<LogReader, LogError> {
        let runs: Vec<&MetadataIndex> = summary
            .metadata_indexes
            .iter()
            .filter(|m| m.name == RUN_METADATA)
            .collect();
        let [run_idx] = runs.as_slice() else {
            return Err(LogError::corrupt(
                &name,
                Place::Summary,
                format!(
                    "not an lfd log: {} `lfd.run` metadata records (expected 1)",
                    runs.len()
                ),
            ));
        };
        let run_idx = (*run_idx).clone();
        let toc_idx = summary
            .metadata_indexes
            .iter()
            .find(|m| m.name == TOC_METADATA)
            .cloned();
        let mut atts = summary.attachment_indexes.clone();
        atts.sort_by_key(|a| a.offset);
        let mut chunks_by_offset = summary.chunk_indexes.clone();
        chunks_by_offset.sort_by_key(|c| c.chunk_start_offset);
        let mut reader = LogReader {
            name,
            src,
            len,
            summary,
            chunks_by_offset,
            channels: BTreeMap::new(),
            run: RunMeta {
                schema_version: 0,
                engine_version: String::new(),
                seed: 0,
                scenario_name: String::new(),
                model_digest_hex: String::new(),
                bincode_config: String::new(),
            },
            run_map: BTreeMap::new(),
            sources: empty_sources(),
            toc: Toc::default(),
            truncation: None,
        };
        reader.run_map = reader.read_metadata(&run_idx)?;
        reader.run = RunMeta::from_map(&reader.name, &reader.run_map)?;
        let mut channels = BTreeMap::new();
        let mut ids: Vec<u16> = reader.summary.channels.keys().copied().collect();
        ids.sort_unstable();
        for id in ids {
            let ch = &reader.summary.channels[&id];
            let Some(c) = Channel::from_topic(&ch.topic) else {
                return Err(LogError::corrupt(
                    &reader.name,
                    Place::Summary,
                    format!(
                        "channel {id} has topic `{}`, which is not an lfd channel",
                        ch.topic
                    ),
                ));
            };
            if ch.message_encoding != ENCODING {
                return Err(LogError::corrupt(
                    &reader.name,
                    Place::Summary,
                    format!(
                        "channel {} has message encoding `{}`, expected `{ENCODING}`",
                        ch.topic, ch.message_encoding
                    ),
                ));
            }
            channels.insert(id, c);
        }
        reader.channels = channels;
        let mut files = Vec::new();
        for a in &atts {
            let length = usize::try_from(a.length)
                .unwrap_or(usize::MAX)
                .min(MAX_RECORD_BYTES);
            let parsed = reader.with_range(a.offset, length, &mut Vec::new(), |bytes| {
                if bytes.len() < 9 || bytes[0] != op::ATTACHMENT {
                    return Err("the index does not point at an attachment record".to_string());
                }
                parse_attachment(&bytes[9..])
            })?;
            let file = parsed.map_err(|e| {
                LogError::corrupt(&reader.name, Place::Attachment(a.name.clone()), e)
            })?;
            files.push(file);
        }
        reader.sources = assemble_sources(&reader.name, &reader.run_map, files)?;
        match toc_idx {
            Some(idx) => {
                let map = reader.read_metadata(&idx)?;
                reader.toc = Toc::from_map(&reader.name, &map)?;
                if let Some(st) = &reader.summary.stats {
                    let counted = reader.toc.events + reader.toc.snapshots.len() as u64;
                    if st.message_count != counted {
                        return Err(LogError::corrupt(
                            &reader.name,
                            Place::Metadata(TOC_METADATA.into()),
                            format!(
                                "the summary counts {} messages, the table of contents {} events and {} snapshots",
                                st.message_count,
                                reader.toc.events,
                                reader.toc.snapshots.len()
                            ),
                        ));
                    }
                }
            }
            None => reader.toc = reader.rebuild_toc()?,
        }
        if reader.toc.events == 0 {
            return Err(LogError::corrupt(
                &reader.name,
                Place::File,
                "the log has no events",
            ));
        }
        Ok(reader)
    }

    /// The linear-scan fallback of a log without a (usable) summary.
    fn recover(name: String, bytes: Vec<u8>) -> Result<LogReader, LogError> {
        let mut lr = LinearReader::new_with_options(
            LinearReaderOptions::default()
                .with_emit_chunks(true)
                .with_record_length_limit(bytes.len())
                .with_validate_data_section_crc(true),
        );
        let mut fed = 0usize;
        let mut pos = MAGIC.len() as u64;
        let mut run: Option<BTreeMap<String, String>> = None;
        let mut files: Vec<(String, Vec<u8>)> = Vec::new();
        let mut channels: BTreeMap<u16, Channel> = BTreeMap::new();
        let mut chunks: Vec<ChunkIndex> = Vec::new();
        let mut toc = Toc::default();
        let mut cont = Continuity::new();
        let mut stop: Option<(u64, String)> = None;
        let mut data_end = false;
        loop {
            let (opcode, body) = match lr.next_event() {
                None => break,
                Some(Err(e)) => {
                    // The length limit is the file's size: a record longer than what is left
                    // is a cut-off record, and saying so is clearer than "exceeds limit".
                    let why = match e {
                        McapError::RecordTooLarge { opcode, len } => format!(
                            "the record there (opcode {opcode:#04x}) claims {len} bytes, but the \
                             file ends {} bytes after its header",
                            (bytes.len() as u64).saturating_sub(pos + 9)
                        ),
                        e => e.to_string(),
                    };
                    stop = Some((pos, why));
                    break;
                }
                Some(Ok(LinearReadEvent::ReadRequest(n))) => {
                    feed_linear(&mut lr, &bytes, &mut fed, n);
                    continue;
                }
                Some(Ok(LinearReadEvent::Record { opcode, data })) => (opcode, data),
            };
            let at = pos;
            pos += 9 + body.len() as u64;
            match opcode {
                op::METADATA => {
                    let m = match mcap::parse_record(op::METADATA, body) {
                        Ok(Record::Metadata(m)) => m,
                        Ok(_) => {
                            stop = Some((at, "metadata record of another type".into()));
                            break;
                        }
                        Err(e) => {
                            stop = Some((at, format!("metadata record: {e}")));
                            break;
                        }
                    };
                    if m.name == RUN_METADATA {
                        if run.is_some() {
                            return Err(LogError::corrupt(
                                &name,
                                Place::Byte(at),
                                "a second `lfd.run` metadata record",
                            ));
                        }
                        // The version is checked before any event is decoded.
                        RunMeta::from_map(&name, &m.metadata)?;
                        run = Some(m.metadata);
                    }
                }
                op::ATTACHMENT => match parse_attachment(body) {
                    Ok(f) => files.push(f),
                    Err(e) => {
                        stop = Some((at, format!("attachment record: {e}")));
                        break;
                    }
                },
                op::CHUNK => {
                    if run.is_none() {
                        return Err(LogError::corrupt(
                            &name,
                            Place::Chunk(at),
                            "not an lfd log: a chunk comes before the `lfd.run` metadata",
                        ));
                    }
                    let header = match mcap::parse_record(op::CHUNK, body) {
                        Ok(Record::Chunk { header, .. }) => header,
                        Ok(_) => {
                            stop = Some((at, "chunk record of another type".into()));
                            break;
                        }
                        Err(e) => {
                            stop = Some((at, format!("chunk header: {e}")));
                            break;
                        }
                    };
                    let records = match chunk_records(body) {
                        Ok(r) => r,
                        Err(e) => {
                            stop = Some((at, format!("chunk: {e}")));
                            break;
                        }
                    };
                    let mut times: Option<(u64, u64)> = None;
                    for (rop, rdata) in &records {
                        match *rop {
                            op::CHANNEL => {
                                let Ok(Record::Channel(c)) = mcap::parse_record(op::CHANNEL, rdata)
                                else {
                                    return Err(LogError::corrupt(
                                        &name,
                                        Place::Chunk(at),
                                        "a channel record that does not parse",
                                    ));
                                };
                                let Some(ch) = Channel::from_topic(&c.topic) else {
                                    return Err(LogError::corrupt(
                                        &name,
                                        Place::Chunk(at),
                                        format!(
                                            "channel topic `{}` is not an lfd channel",
                                            c.topic
                                        ),
                                    ));
                                };
                                channels.insert(c.id, ch);
                            }
                            op::MESSAGE => {
                                let Ok(Record::Message { header, data }) =
                                    mcap::parse_record(op::MESSAGE, rdata)
                                else {
                                    return Err(LogError::corrupt(
                                        &name,
                                        Place::Chunk(at),
                                        "a message record that does not parse",
                                    ));
                                };
                                let Some(channel) = channels.get(&header.channel_id).copied()
                                else {
                                    return Err(LogError::corrupt(&name, Place::Chunk(at), format!("a message on channel id {}, which no channel record defines", header.channel_id)));
                                };
                                times = Some(match times {
                                    None => (header.log_time, header.log_time),
                                    Some((a, b)) => {
                                        (a.min(header.log_time), b.max(header.log_time))
                                    }
                                });
                                let m = Msg {
                                    channel,
                                    header,
                                    data: &data[..],
                                };
                                if channel == Channel::Snapshot {
                                    let h = snapshot_head(&name, &m)?;
                                    check_snapshot_follows(&name, &toc, &h)?;
                                    toc.note_snapshot(h.after_seq, h.sim_time_ns);
                                } else {
                                    let env = decode_event(&name, &m)?;
                                    cont.check(&name, &env)?;
                                    if toc.last_seq.is_none() && env.seq != 0 {
                                        return Err(LogError::corrupt(
                                            &name,
                                            Place::Seq(env.seq),
                                            "the first event is not seq 0",
                                        ));
                                    }
                                    toc.note_event(&env);
                                }
                            }
                            _ => {}
                        }
                    }
                    let (start, end) = times.unwrap_or((0, 0));
                    if times.is_some()
                        && (start, end) != (header.message_start_time, header.message_end_time)
                    {
                        return Err(LogError::corrupt(
                            &name,
                            Place::Chunk(at),
                            format!(
                                "chunk header says messages from {} to {} ns, its messages run from {start} to {end} ns",
                                header.message_start_time, header.message_end_time
                            ),
                        ));
                    }
                    chunks.push(ChunkIndex {
                        message_start_time: start,
                        message_end_time: end,
                        chunk_start_offset: at,
                        chunk_length: 9 + body.len() as u64,
                        message_index_offsets: BTreeMap::new(),
                        message_index_length: 0,
                        compression: header.compression,
                        compressed_size: header.compressed_size,
                        uncompressed_size: header.uncompressed_size,
                    });
                }
                op::MESSAGE => {
                    return Err(LogError::corrupt(
                        &name,
                        Place::Byte(at),
                        "a message outside any chunk",
                    ));
                }
                op::DATA_END => {
                    data_end = true;
                    break;
                }
                _ => {}
            }
        }
        let stop_text = |what: &str| match &stop {
            Some((at, why)) => format!("{what}; the scan stopped at byte {at}: {why}"),
            None => what.to_string(),
        };
        let Some(run_map) = run else {
            return Err(LogError::corrupt(
                &name,
                Place::File,
                stop_text("not an lfd log (or truncated before its header): no `lfd.run` metadata"),
            ));
        };
        let run = RunMeta::from_map(&name, &run_map)?;
        let Some(last_seq) = toc.last_seq else {
            return Err(LogError::corrupt(
                &name,
                Place::File,
                stop_text("log truncated before its first complete chunk: no events to read"),
            ));
        };
        let truncation = (!data_end).then(|| Truncation {
            last_seq,
            message: format!(
                "log truncated after seq {last_seq} ({} complete chunks recovered, {} bytes of {}; {})",
                chunks.len(),
                chunks.last().map_or(0, |c| c.chunk_start_offset + c.chunk_length),
                bytes.len(),
                match &stop {
                    Some((at, why)) => format!("the scan stopped at byte {at}: {why}"),
                    None => "the file ends before its data end record".to_string(),
                }
            ),
        });
        let sources = assemble_sources(&name, &run_map, files)?;
        let len = bytes.len() as u64;
        Ok(LogReader {
            name,
            src: Source::Bytes(bytes),
            len,
            chunks_by_offset: chunks.clone(),
            summary: Summary {
                chunk_indexes: chunks,
                ..Summary::default()
            },
            channels,
            run,
            run_map,
            sources,
            toc,
            truncation,
        })
    }

    /// Rebuilds the table of contents by reading every message (a log without `lfd.toc`).
    fn rebuild_toc(&self) -> Result<Toc, LogError> {
        let mut toc = Toc::default();
        let mut cont = Continuity::starting_at(0, 0);
        self.scan(Span::between(0, None), |m| {
            if m.channel == Channel::Snapshot {
                let h = snapshot_head(&self.name, &m)?;
                check_snapshot_follows(&self.name, &toc, &h)?;
                toc.note_snapshot(h.after_seq, h.sim_time_ns);
            } else {
                let env = decode_event(&self.name, &m)?;
                cont.check(&self.name, &env)?;
                toc.note_event(&env);
            }
            Ok(ControlFlow::Continue(()))
        })?;
        Ok(toc)
    }

    /// Runs `f` on every message with `lower ≤ log_time ≤ upper`, in file order, until it
    /// breaks. With more than one core the chunks are read and decompressed on a second
    /// thread while `f` runs (a pipeline: the order and the results are the same, only the
    /// decompression leaves the folding thread).
    pub(crate) fn scan(
        &self,
        span: Span,
        f: impl FnMut(Msg<'_>) -> Result<ControlFlow<()>, LogError>,
    ) -> Result<(), LogError> {
        if std::thread::available_parallelism().map_or(1, |n| n.get()) > 1 {
            self.scan_pipelined(span, f)
        } else {
            self.scan_direct(span, f)
        }
    }

    /// [`LogReader::scan`] on the calling thread.
    pub(crate) fn scan_direct(
        &self,
        span: Span,
        mut f: impl FnMut(Msg<'_>) -> Result<ControlFlow<()>, LogError>,
    ) -> Result<(), LogError> {
        guarded(&self.name, Place::File, || {
            let mut pump = Pump::new(self, span)?;
            pump.next(self, |m| Ok(f(m)?.break_value()))?;
            Ok(())
        })
    }

    /// [`LogReader::scan`] with the reading on a second thread, handing over batches of
    /// copied messages (in order) through a bounded channel.
    pub(crate) fn scan_pipelined(
        &self,
        span: Span,
        mut f: impl FnMut(Msg<'_>) -> Result<ControlFlow<()>, LogError>,
    ) -> Result<(), LogError> {
        use std::sync::mpsc;
        const BATCH_MESSAGES: usize = 2048;
        const BATCH_BYTES: usize = 1 << 20;
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::sync_channel::<Result<Batch, LogError>>(2);
            let (recycle_tx, recycle_rx) = mpsc::channel::<Batch>();
            scope.spawn(move || {
                let produced = guarded(&self.name, Place::File, || {
                    let mut pump = Pump::new(self, span)?;
                    let mut batch = Batch::default();
                    loop {
                        let more = pump.next(self, |m| {
                            batch.push(&m);
                            let full = batch.items.len() >= BATCH_MESSAGES
                                || batch.data.len() >= BATCH_BYTES;
                            Ok(full.then_some(()))
                        })?;
                        if !batch.items.is_empty() {
                            let next = recycle_rx.try_recv().unwrap_or_default();
                            if tx.send(Ok(std::mem::replace(&mut batch, next))).is_err() {
                                return Ok(()); // the consumer stopped
                            }
                        }
                        if more.is_none() {
                            return Ok(());
                        }
                    }
                });
                if let Err(e) = produced {
                    let _ = tx.send(Err(e));
                }
            });
            for piece in rx {
                let mut batch = piece?;
                for &(channel, header, start, end) in &batch.items {
                    let m = Msg {
                        channel,
                        header,
                        data: &batch.data[start..end],
                    };
                    if f(m)?.is_break() {
                        return Ok(());
                    }
                }
                batch.items.clear();
                batch.data.clear();
                let _ = recycle_tx.send(batch);
            }
            Ok(())
        })
    }

    /// The name used in messages (the path as given, or [`MEMORY_NAME`]).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The `lfd.run` metadata.
    pub fn run_meta(&self) -> &RunMeta {
        &self.run
    }

    /// The model's sources, from the attachments.
    pub fn sources(&self) -> Sources {
        self.sources.clone()
    }

    /// The table of contents (`lfd.toc`, or rebuilt by scanning).
    pub fn toc(&self) -> &Toc {
        &self.toc
    }

    /// Every snapshot (seq and time), in order.
    pub fn snapshots(&self) -> &[TocSnapshot] {
        &self.toc.snapshots
    }

    /// `Some` when the log had no summary and was recovered up to its last complete chunk.
    pub fn truncated(&self) -> Option<&Truncation> {
        self.truncation.as_ref()
    }

    /// The log's size in bytes.
    pub fn len_bytes(&self) -> u64 {
        self.len
    }

    /// The chunks, in file order (recovered ones for a truncated log).
    pub fn chunks(&self) -> Vec<ChunkSpan> {
        let mut v: Vec<ChunkSpan> = self
            .summary
            .chunk_indexes
            .iter()
            .map(|c| ChunkSpan {
                offset: c.chunk_start_offset,
                length: c.chunk_length,
                start_time_ns: c.message_start_time,
                end_time_ns: c.message_end_time,
            })
            .collect();
        v.sort_by_key(|c| c.offset);
        v
    }

    /// The events from seq `from` to the end, decoded, in seq order. Reading starts at the
    /// last known point (snapshot or marker) before `from`, so only the chunks from there on
    /// are read.
    pub fn events_from(&self, from: u64) -> Result<Events<'_>, LogError> {
        let last = self.toc.last_seq.unwrap_or(0);
        if from > last {
            return Err(LogError::MarkerNotFound {
                file: self.name.clone(),
                marker: Marker::Seq(from),
                have: self.have_text(&Marker::Seq(from)),
            });
        }
        let lower = self.toc.time_lower_bound(from);
        let pump = guarded(&self.name, Place::File, || {
            Pump::new(self, Span::between(lower, None))
        })?;
        Ok(Events {
            reader: self,
            pump,
            from,
            cont: Continuity::new(),
            done: false,
        })
    }

    /// Reads the snapshot taken after event `after_seq`.
    pub fn read_snapshot(&self, after_seq: u64) -> Result<Snapshot, LogError> {
        let Some(entry) = self
            .toc
            .snapshots
            .iter()
            .find(|s| s.after_seq == after_seq)
            .copied()
        else {
            return Err(LogError::corrupt(
                &self.name,
                Place::Seq(after_seq),
                format!("no snapshot after seq {after_seq} in the table of contents"),
            ));
        };
        let t = entry.sim_time_ns;
        // The writer starts a chunk with every snapshot; else read from its time on.
        for span in [Span::from_snapshot(t, Some(t)), Span::between(t, Some(t))] {
            let mut found = None;
            self.scan(span, |m| {
                if m.channel == Channel::Snapshot
                    && snapshot_head(&self.name, &m)?.after_seq == after_seq
                {
                    found = Some(decode_snapshot(&self.name, &m)?);
                    return Ok(ControlFlow::Break(()));
                }
                Ok(ControlFlow::Continue(()))
            })?;
            if let Some(s) = found {
                return Ok(s);
            }
        }
        Err(LogError::corrupt(
            &self.name,
            Place::Seq(after_seq),
            "the table of contents lists this snapshot but the log does not hold it",
        ))
    }

    /// What the log has of a marker's kind, for [`LogError::MarkerNotFound`].
    pub(crate) fn have_text(&self, marker: &Marker) -> String {
        let plural = |n: usize, one: &str, many: &str| match n {
            0 => format!("the log has no {many}"),
            1 => format!("the log has 1 {one}"),
            n => format!("the log has {n} {many}"),
        };
        let n = self.toc.count_like(*marker);
        let mut s = match marker {
            Marker::Pik(_) => plural(n, "PIK", "PIKs"),
            Marker::Segment(_) => plural(n, "segment", "segments"),
            Marker::Skill(_) => plural(n, "skill", "skills"),
            Marker::Attempt(_) => plural(n, "evaluated attempt", "evaluated attempts"),
            Marker::Seq(_) | Marker::End => {
                format!("the log ends at seq {}", self.toc.last_seq.unwrap_or(0))
            }
            Marker::TimeNs(_) => "the log has no event at or before that time".to_string(),
        };
        if let Some(t) = &self.truncation {
            s.push_str(&format!(" ({})", t.message));
        }
        s
    }

    /// Checks every CRC of the file (each chunk, the data section, the summary), reading it
    /// whole. A recovered (truncated) log was checked chunk by chunk when it was opened.
    pub fn check_integrity(&self) -> Result<(), LogError> {
        if self.truncation.is_some() {
            return Ok(());
        }
        guarded(&self.name, Place::File, || {
            let mut lr = LinearReader::new_with_options(
                LinearReaderOptions::default()
                    .with_emit_chunks(true)
                    .with_record_length_limit(usize::try_from(self.len).unwrap_or(usize::MAX))
                    .with_validate_data_section_crc(true)
                    .with_validate_summary_section_crc(true)
                    .with_check_finishes_after_end_magic(true),
            );
            let mut fed = 0usize;
            let mut file = match &self.src {
                Source::Bytes(_) => None,
                Source::File(m) => {
                    let mut f = m.lock().unwrap_or_else(PoisonError::into_inner);
                    f.seek(SeekFrom::Start(0))
                        .map_err(io_err(&self.name, "cannot read the log"))?;
                    Some(f)
                }
            };
            let mut pos = MAGIC.len() as u64;
            while let Some(ev) = lr.next_event() {
                let (opcode, body) = match ev {
                    Err(e) => {
                        return Err(LogError::corrupt(
                            &self.name,
                            Place::Byte(pos),
                            e.to_string(),
                        ))
                    }
                    Ok(LinearReadEvent::ReadRequest(n)) => {
                        match (&self.src, file.as_mut()) {
                            (Source::Bytes(b), _) => feed_linear(&mut lr, b, &mut fed, n),
                            (_, Some(f)) => {
                                let got = f
                                    .read(lr.insert(n))
                                    .map_err(io_err(&self.name, "cannot read the log"))?;
                                lr.notify_read(got);
                            }
                            (_, None) => lr.notify_read(0),
                        }
                        continue;
                    }
                    Ok(LinearReadEvent::Record { opcode, data }) => (opcode, data),
                };
                if opcode == op::CHUNK {
                    chunk_records(body).map_err(|e| {
                        LogError::corrupt(&self.name, Place::Chunk(pos), e.to_string())
                    })?;
                }
                pos += 9 + body.len() as u64;
            }
            Ok(())
        })
    }
}

/// A snapshot must directly follow the event it was taken after.
fn check_snapshot_follows(file: &str, toc: &Toc, h: &SnapshotHead) -> Result<(), LogError> {
    if toc.last_seq != Some(h.after_seq) || toc.last_time_ns != h.sim_time_ns {
        return Err(LogError::corrupt(
            file,
            Place::Seq(h.after_seq),
            format!(
                "a snapshot after seq {} at {} ns follows event {:?} at {} ns",
                h.after_seq, h.sim_time_ns, toc.last_seq, toc.last_time_ns
            ),
        ));
    }
    Ok(())
}

/// Decodes a whole snapshot message.
pub(crate) fn decode_snapshot(file: &str, m: &Msg<'_>) -> Result<Snapshot, LogError> {
    let head = snapshot_head(file, m)?;
    let snap: Snapshot = decode_payload(m.data).map_err(|e| {
        LogError::corrupt(file, Place::Seq(head.after_seq), format!("snapshot: {e}"))
    })?;
    if snap.state.last_seq != Some(snap.after_seq) || snap.state.sim_time_ns != snap.sim_time_ns {
        return Err(LogError::corrupt(
            file,
            Place::Seq(snap.after_seq),
            format!(
                "the snapshot after seq {} holds the state after seq {:?} at {} ns",
                snap.after_seq, snap.state.last_seq, snap.state.sim_time_ns
            ),
        ));
    }
    Ok(snap)
}

fn empty_sources() -> Sources {
    let f = || SourceFile {
        path: String::new(),
        text: String::new(),
    };
    Sources {
        scenario: f(),
        database: f(),
        robot: f(),
        skills: f(),
        demo_csv: None,
    }
}

/// Matches the attachments (in file order) to the source roles `lfd.run` names.
fn assemble_sources(
    file: &str,
    run_map: &BTreeMap<String, String>,
    files: Vec<(String, Vec<u8>)>,
) -> Result<Sources, LogError> {
    let roles: Vec<(&str, &String)> = ROLES
        .iter()
        .filter_map(|r| run_map.get(&format!("source.{r}")).map(|p| (*r, p)))
        .collect();
    if roles.len() != files.len() || roles.len() < 4 {
        return Err(LogError::corrupt(
            file,
            Place::Metadata(RUN_METADATA.into()),
            format!(
                "`lfd.run` names {} source files, the log attaches {}",
                roles.len(),
                files.len()
            ),
        ));
    }
    let mut out = empty_sources();
    for ((role, path), (name, data)) in roles.into_iter().zip(files) {
        if *path != name {
            return Err(LogError::corrupt(
                file,
                Place::Attachment(name),
                format!("`lfd.run` names `{path}` as the {role} source here"),
            ));
        }
        let text = String::from_utf8(data).map_err(|_| {
            LogError::corrupt(file, Place::Attachment(name.clone()), "not UTF-8 text")
        })?;
        let sf = SourceFile { path: name, text };
        match role {
            "scenario" => out.scenario = sf,
            "database" => out.database = sf,
            "robot" => out.robot = sf,
            "skills" => out.skills = sf,
            _ => out.demo_csv = Some(sf),
        }
    }
    Ok(out)
}

/// The events of a log from a seq on (see [`LogReader::events_from`]).
pub struct Events<'r> {
    reader: &'r LogReader,
    pump: Pump,
    from: u64,
    cont: Continuity,
    done: bool,
}

impl std::fmt::Debug for Events<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Events")
            .field("from", &self.from)
            .field("next", &self.cont.next_seq)
            .finish()
    }
}

impl Iterator for Events<'_> {
    type Item = Result<Envelope, LogError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let reader = self.reader;
        let from = self.from;
        let cont = &mut self.cont;
        let pump = &mut self.pump;
        let got = guarded(&reader.name, Place::File, || {
            pump.next(reader, |m| {
                if m.channel == Channel::Snapshot {
                    return Ok(None);
                }
                let env = decode_event(&reader.name, &m)?;
                if env.seq < from {
                    return Ok(None);
                }
                if cont.next_seq.is_none() && env.seq != from {
                    return Err(LogError::corrupt(
                        &reader.name,
                        Place::Seq(env.seq),
                        format!(
                            "reading from seq {from}, the first event found is seq {}",
                            env.seq
                        ),
                    ));
                }
                cont.check(&reader.name, &env)?;
                Ok(Some(env))
            })
        });
        match got {
            Ok(Some(env)) => Some(Ok(env)),
            Ok(None) => {
                self.done = true;
                let last = reader.toc.last_seq.unwrap_or(0);
                let next = self.cont.next_seq.unwrap_or(from);
                (next <= last).then(|| {
                    Err(LogError::corrupt(
                        &reader.name,
                        Place::Seq(next),
                        format!("the log's messages end before seq {next}; its table of contents says seq {last}"),
                    ))
                })
            }
            Err(e) => {
                self.done = true;
                Some(Err(e))
            }
        }
    }
}
