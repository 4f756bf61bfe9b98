//! The linear recovery of a log without a (usable) summary — a crashed or cut-off run: every
//! complete chunk is recovered (each decompressed and CRC-checked on its own before any of its
//! records is used; a whole chunk that fails is damage, an error naming it, not the end of
//! the log), the scan stops cleanly at the first record that is incomplete or bad, the
//! table of contents is rebuilt on the way, and the truncation says `log truncated after seq
//! N`. The recovered chunks get a chunk index of their own, so replay then reads them exactly
//! like a complete log. A record that is whole but wrong (an event out of order, a chunk whose
//! header disagrees with its messages) is an error, not a place to stop. It only reads.

use std::collections::BTreeMap;

use lfd_core::{Channel, Envelope};
use mcap::records::{op, ChunkIndex, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::{McapError, Summary, MAGIC};

use super::decode::{check_snapshot_follows, decode_event, snapshot_head, Continuity, Msg};
use super::integrity::chunk_damage;
use super::open::{LogReader, Source};
use super::records::{chunk_records, feed_linear, parse_attachment};
use crate::compact::Decoder;
use crate::error::{LogError, Place};
use crate::meta::{RunMeta, Toc, Truncation, RUN_METADATA};
use crate::sources::assemble_sources;

/// What one record does to the scan.
enum Step {
    /// Go on with the next record.
    Next,
    /// The data end record: the data section is complete.
    DataEnd,
    /// Stop here (the record is incomplete or does not parse): the log is truncated before it.
    Stop(String),
}

/// Reads a log without a usable summary by scanning it from its start.
pub(super) fn recover(name: String, bytes: Vec<u8>) -> Result<LogReader, LogError> {
    let mut lr = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_record_length_limit(bytes.len())
            .with_validate_data_section_crc(true),
    );
    let mut fed = 0usize;
    let mut pos = MAGIC.len() as u64;
    let mut scan = Recovery::new(&name);
    let mut stop: Option<(u64, String)> = None;
    let mut data_end = false;
    loop {
        let (opcode, body) = match lr.next_event() {
            None => break,
            Some(Err(e)) => {
                stop = Some((pos, scan_error(e, bytes.len() as u64, pos)));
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
        match scan.record(at, opcode, body)? {
            Step::Next => {}
            Step::DataEnd => {
                data_end = true;
                break;
            }
            Step::Stop(why) => {
                stop = Some((at, why));
                break;
            }
        }
    }
    scan.finish(bytes, stop, data_end)
}

/// The text of an error of the linear reader at byte `pos`. The length limit is the file's
/// size: a record longer than what is left is a cut-off record, and saying so is clearer than
/// "exceeds limit".
fn scan_error(e: McapError, file_len: u64, pos: u64) -> String {
    match e {
        McapError::RecordTooLarge { opcode, len } => format!(
            "the record there (opcode {opcode:#04x}) claims {len} bytes, but the file ends {} \
             bytes after its header",
            file_len.saturating_sub(pos + 9)
        ),
        e => e.to_string(),
    }
}

/// What the scan has recovered so far.
struct Recovery<'n> {
    name: &'n str,
    run: Option<BTreeMap<String, String>>,
    files: Vec<(String, Vec<u8>)>,
    channels: BTreeMap<u16, Channel>,
    chunks: Vec<ChunkIndex>,
    toc: Toc,
    cont: Continuity,
    /// By `lfd.run`'s schema version (read before any chunk).
    dec: Decoder,
}

impl<'n> Recovery<'n> {
    fn new(name: &'n str) -> Recovery<'n> {
        Recovery {
            name,
            run: None,
            files: Vec::new(),
            channels: BTreeMap::new(),
            chunks: Vec::new(),
            toc: Toc::default(),
            cont: Continuity::new(),
            dec: Decoder::new(lfd_core::SCHEMA_VERSION),
        }
    }

    fn corrupt(&self, place: Place, what: impl Into<String>) -> LogError {
        LogError::corrupt(self.name, place, what)
    }

    /// One top-level record at byte `at`.
    fn record(&mut self, at: u64, opcode: u8, body: &[u8]) -> Result<Step, LogError> {
        match opcode {
            op::METADATA => self.metadata(at, body),
            op::ATTACHMENT => Ok(match parse_attachment(body) {
                Ok(f) => {
                    self.files.push(f);
                    Step::Next
                }
                Err(e) => Step::Stop(format!("attachment record: {e}")),
            }),
            op::CHUNK => self.chunk(at, body),
            op::MESSAGE => Err(self.corrupt(Place::Byte(at), "a message outside any chunk")),
            op::DATA_END => Ok(Step::DataEnd),
            _ => Ok(Step::Next),
        }
    }

    /// A metadata record: `lfd.run` (once, its schema version checked before any event is
    /// decoded); other metadata is skipped.
    fn metadata(&mut self, at: u64, body: &[u8]) -> Result<Step, LogError> {
        let m = match mcap::parse_record(op::METADATA, body) {
            Ok(Record::Metadata(m)) => m,
            Ok(_) => return Ok(Step::Stop("metadata record of another type".into())),
            Err(e) => return Ok(Step::Stop(format!("metadata record: {e}"))),
        };
        if m.name == RUN_METADATA {
            if self.run.is_some() {
                return Err(self.corrupt(Place::Byte(at), "a second `lfd.run` metadata record"));
            }
            let run = RunMeta::from_map(self.name, &m.metadata)?;
            self.dec = Decoder::new(run.schema_version);
            self.run = Some(m.metadata);
        }
        Ok(Step::Next)
    }

    /// A chunk record: its inner records are read (after its CRC), its messages noted, and its
    /// header's time range checked against them; then it gets a chunk index.
    fn chunk(&mut self, at: u64, body: &[u8]) -> Result<Step, LogError> {
        if self.run.is_none() {
            return Err(self.corrupt(
                Place::Chunk(at),
                "not an lfd log: a chunk comes before the `lfd.run` metadata",
            ));
        }
        let header = match mcap::parse_record(op::CHUNK, body) {
            Ok(Record::Chunk { header, .. }) => header,
            Ok(_) => return Ok(Step::Stop("chunk record of another type".into())),
            Err(e) => return Ok(Step::Stop(format!("chunk header: {e}"))),
        };
        // The record is whole (a cut-off chunk ends the scan before this): if its contents
        // fail, the log is damaged here, not truncated, and reading on would hide it.
        let records = chunk_records(body).map_err(|e| self.damaged(at, &e))?;
        let mut times: Option<(u64, u64)> = None;
        for (rop, rdata) in &records {
            match *rop {
                op::CHANNEL => self.channel(at, rdata)?,
                op::MESSAGE => self.message(at, rdata, &mut times)?,
                _ => {}
            }
        }
        let (start, end) = times.unwrap_or((0, 0));
        if times.is_some() && (start, end) != (header.message_start_time, header.message_end_time) {
            return Err(self.corrupt(
                Place::Chunk(at),
                format!(
                    "chunk header says messages from {} to {} ns, its messages run from {start} to {end} ns",
                    header.message_start_time, header.message_end_time
                ),
            ));
        }
        self.chunks.push(ChunkIndex {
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
        Ok(Step::Next)
    }

    /// The error of a whole chunk at `at` whose contents fail (its CRC, its decompression),
    /// saying how the complete chunks before it can still be read.
    fn damaged(&self, at: u64, e: &McapError) -> LogError {
        let through = match self.toc.last_seq {
            Some(s) => format!("the {} chunks before it hold seq 0–{s}", self.chunks.len()),
            None => "no chunk before it holds an event".to_string(),
        };
        self.corrupt(
            Place::Chunk(at),
            format!(
                "{}: the log has no summary and this chunk is damaged, not cut off; {through}: \
                 a copy of the log cut at byte {at} (`head -c {at}`) reads as a truncated log \
                 up to them, and `simulate --resume` on the copy completes its run",
                chunk_damage(e),
            ),
        )
    }

    /// A channel record inside the chunk at `at`.
    fn channel(&mut self, at: u64, rdata: &[u8]) -> Result<(), LogError> {
        let Ok(Record::Channel(c)) = mcap::parse_record(op::CHANNEL, rdata) else {
            return Err(self.corrupt(Place::Chunk(at), "a channel record that does not parse"));
        };
        let Some(ch) = Channel::from_topic(&c.topic) else {
            return Err(self.corrupt(
                Place::Chunk(at),
                format!("channel topic `{}` is not an lfd channel", c.topic),
            ));
        };
        self.channels.insert(c.id, ch);
        Ok(())
    }

    /// A message record inside the chunk at `at`: its time joins the chunk's range `times`, and
    /// the snapshot or event is checked and noted in the table of contents.
    fn message(
        &mut self,
        at: u64,
        rdata: &[u8],
        times: &mut Option<(u64, u64)>,
    ) -> Result<(), LogError> {
        let Ok(Record::Message { header, data }) = mcap::parse_record(op::MESSAGE, rdata) else {
            return Err(self.corrupt(Place::Chunk(at), "a message record that does not parse"));
        };
        let Some(channel) = self.channels.get(&header.channel_id).copied() else {
            return Err(self.corrupt(
                Place::Chunk(at),
                format!(
                    "a message on channel id {}, which no channel record defines",
                    header.channel_id
                ),
            ));
        };
        *times = Some(match *times {
            None => (header.log_time, header.log_time),
            Some((a, b)) => (a.min(header.log_time), b.max(header.log_time)),
        });
        let m = Msg {
            channel,
            header,
            data: &data[..],
        };
        if channel == Channel::Snapshot {
            let h = snapshot_head(self.name, &m)?;
            check_snapshot_follows(self.name, &self.toc, &h)?;
            self.toc.note_snapshot(h.after_seq, h.sim_time_ns);
        } else {
            let env = decode_event(self.name, &m, &mut self.dec)?;
            self.event(&env)?;
        }
        Ok(())
    }

    /// An event, in order, the first of them seq 0.
    fn event(&mut self, env: &Envelope) -> Result<(), LogError> {
        self.cont.check(self.name, env)?;
        if self.toc.last_seq.is_none() && env.seq != 0 {
            return Err(self.corrupt(Place::Seq(env.seq), "the first event is not seq 0"));
        }
        self.toc.note_event(env);
        Ok(())
    }

    /// The reader over what was recovered, with its truncation unless the data section ended
    /// with its data end record.
    fn finish(
        self,
        bytes: Vec<u8>,
        stop: Option<(u64, String)>,
        data_end: bool,
    ) -> Result<LogReader, LogError> {
        let name = self.name.to_string();
        let stop_text = |what: &str| match &stop {
            Some((at, why)) => format!("{what}; the scan stopped at byte {at}: {why}"),
            None => what.to_string(),
        };
        let Some(run_map) = self.run else {
            return Err(LogError::corrupt(
                &name,
                Place::File,
                stop_text("not an lfd log (or truncated before its header): no `lfd.run` metadata"),
            ));
        };
        let run = RunMeta::from_map(&name, &run_map)?;
        let Some(last_seq) = self.toc.last_seq else {
            return Err(LogError::corrupt(
                &name,
                Place::File,
                stop_text("log truncated before its first complete chunk: no events to read"),
            ));
        };
        let chunks = self.chunks;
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
        let sources = assemble_sources(&name, &run_map, self.files)?;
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
            channels: self.channels,
            run,
            run_map,
            sources,
            toc: self.toc,
            truncation,
            demo_frames: std::sync::OnceLock::new(),
        })
    }
}
