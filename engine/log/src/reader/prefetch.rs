//! Reading messages by sim time through the sans-io `IndexedReader` ([`Pump`]: only the chunks
//! a [`Span`] needs are read and decompressed), and the prefetch of [`LogReader::scan`]: with
//! more than one core the chunks are read and decompressed on a second thread and handed over,
//! in order, as batches of copied messages, so the folding thread only folds. The order and the
//! results are the same either way. It owns the reading order; it checks no payload.

use std::ops::ControlFlow;

use std::collections::BTreeMap;

use lfd_core::Channel;
use mcap::records::{ChunkIndex, MessageHeader};
use mcap::sans_io::indexed_reader::ReadOrder;
use mcap::sans_io::{IndexedReadEvent, IndexedReader, IndexedReaderOptions};
use mcap::Summary;

use super::chunk::{check_chunk, plain_index};
use super::decode::{guarded, Msg, MAX_RECORD_BYTES};
use super::open::LogReader;
use crate::error::{LogError, Place};

/// Messages copied out of the reader's chunk buffers, handed from the reading thread to the
/// folding thread.
#[derive(Default)]
struct PrefetchBatch {
    data: Vec<u8>,
    items: Vec<(Channel, MessageHeader, usize, usize)>,
}

impl PrefetchBatch {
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

/// Pulls messages out of an [`IndexedReader`], doing its reads: each chunk is read whole and
/// checked ([`check_chunk`]: its header against its index, its CRC) before the library sees
/// its records, which it is handed uncompressed ([`plain_index`]).
pub(crate) struct Pump {
    ir: IndexedReader,
    /// The chunks the reader may ask for, by the data offset of their [`plain_index`].
    chunks: BTreeMap<u64, ChunkIndex>,
    buf: Vec<u8>,
    /// A compressed chunk's records after decompression.
    plain: Vec<u8>,
    /// Where the chunk inserted last starts (the place of an error in its messages).
    last_chunk: Place,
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
        let by_offset = &reader.chunks_by_offset;
        let chosen = if prune {
            // File order is time order: the chunks from the first that starts at `lower`.
            let from = by_offset.partition_point(|c| c.message_start_time < lower);
            let to = upper.map_or(by_offset.len(), |u| {
                by_offset.partition_point(|c| c.message_start_time <= u)
            });
            &by_offset[from..to.max(from)]
        } else {
            &by_offset[..]
        };
        let index_err = |e: mcap::McapError| {
            LogError::corrupt(&reader.name, Place::Summary, format!("chunk index: {e}"))
        };
        let mut chunks = BTreeMap::new();
        let mut plain = Vec::with_capacity(chosen.len());
        for c in chosen {
            let p = plain_index(c);
            chunks.insert(p.compressed_data_offset().map_err(index_err)?, c.clone());
            plain.push(p);
        }
        let summary = Summary {
            chunk_indexes: plain,
            ..Summary::default()
        };
        let ir = IndexedReader::new_with_options(&summary, opts).map_err(index_err)?;
        Ok(Pump {
            ir,
            chunks,
            buf: Vec::new(),
            plain: Vec::new(),
            last_chunk: Place::File,
        })
    }

    /// Feeds `on_msg` until it returns `Some` (which is returned) or the messages end.
    pub fn next<T>(
        &mut self,
        reader: &LogReader,
        mut on_msg: impl FnMut(Msg<'_>) -> Result<Option<T>, LogError>,
    ) -> Result<Option<T>, LogError> {
        loop {
            let offset = match self.ir.next_event() {
                None => return Ok(None),
                Some(Err(e)) => {
                    return Err(LogError::corrupt(
                        &reader.name,
                        self.last_chunk.clone(),
                        e.to_string(),
                    ))
                }
                Some(Ok(IndexedReadEvent::ReadChunkRequest { offset, .. })) => offset,
                Some(Ok(IndexedReadEvent::Message { header, data })) => {
                    let Some(channel) = reader.channels.get(&header.channel_id).copied() else {
                        return Err(LogError::corrupt(
                            &reader.name,
                            self.last_chunk.clone(),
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
            self.insert_chunk(reader, offset)?;
        }
    }

    /// Reads, checks and hands over the chunk the reader asked for.
    fn insert_chunk(&mut self, reader: &LogReader, offset: u64) -> Result<(), LogError> {
        let Some(c) = self.chunks.get(&offset) else {
            return Err(LogError::corrupt(
                &reader.name,
                Place::Byte(offset),
                "the reader asked for a chunk the index does not list",
            ));
        };
        let length = usize::try_from(c.chunk_length)
            .ok()
            .filter(|n| *n <= MAX_RECORD_BYTES.saturating_mul(2))
            .ok_or_else(|| {
                LogError::corrupt(
                    &reader.name,
                    Place::Chunk(c.chunk_start_offset),
                    format!("the index says the chunk is {} bytes long", c.chunk_length),
                )
            })?;
        self.last_chunk = Place::Chunk(c.chunk_start_offset);
        let (ir, plain) = (&mut self.ir, &mut self.plain);
        reader.with_range(c.chunk_start_offset, length, &mut self.buf, |record| {
            let records = check_chunk(&reader.name, &reader.toc, c, record, plain)?;
            ir.insert_chunk_record_data(offset, records).map_err(|e| {
                LogError::corrupt(
                    &reader.name,
                    Place::Chunk(c.chunk_start_offset),
                    e.to_string(),
                )
            })
        })?
    }
}

impl LogReader {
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
            let (tx, rx) = mpsc::sync_channel::<Result<PrefetchBatch, LogError>>(2);
            let (recycle_tx, recycle_rx) = mpsc::channel::<PrefetchBatch>();
            scope.spawn(move || {
                let produced = guarded(&self.name, Place::File, || {
                    let mut pump = Pump::new(self, span)?;
                    let mut batch = PrefetchBatch::default();
                    loop {
                        let more = pump.next(self, |m| {
                            batch.push(&m);
                            let full = batch.items.len() >= BATCH_MESSAGES
                                || batch.data.len() >= BATCH_BYTES;
                            Ok(full.then_some(()))
                        });
                        // The messages before a damaged chunk go first: a fold that ends
                        // before it must not see its error.
                        let more = match more {
                            Err(e) => {
                                if !batch.items.is_empty() && tx.send(Ok(batch)).is_err() {
                                    return Ok(());
                                }
                                return Err(e);
                            }
                            Ok(more) => more,
                        };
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
}
