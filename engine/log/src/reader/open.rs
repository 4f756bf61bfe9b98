//! Opening a log ([`LogReader`]): from a file or bytes, through the summary when it indexes
//! every chunk ([`super::summary`] checks it first), else by the linear recovery scan
//! ([`super::recovery`]). Through the summary it reads `lfd.run` (refusing another schema
//! version), the channels, the attached sources and `lfd.toc` (or rebuilds it: [`super::index`]).
//! It owns the open reader and its byte source; it never writes.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;
use std::sync::{Mutex, PoisonError};

use lfd_core::scenario::Sources;
use lfd_core::{Channel, Model};
use mcap::records::{op, ChunkIndex, MetadataIndex};
use mcap::{Summary, MAGIC};

use super::decode::{guarded, io_err, MAX_RECORD_BYTES};
use super::records::parse_attachment;
use super::summary::{
    check_magic, check_summary_bytes, check_summary_file, read_summary_file, summary_usable,
};
use crate::error::{LogError, Place};
use crate::meta::{RunMeta, Toc, TocSnapshot, Truncation, RUN_METADATA, TOC_METADATA};
use crate::sources::{assemble_sources, empty_sources};
use crate::writer::ENCODING;

/// The name of a log read from memory, in messages.
pub const MEMORY_NAME: &str = "<memory>";

pub(super) enum Source {
    Bytes(Vec<u8>),
    File(Mutex<File>),
}

/// An open log.
pub struct LogReader {
    pub(super) name: String,
    pub(super) src: Source,
    pub(super) len: u64,
    /// The real summary, or (after recovery) one holding the recovered chunks' indexes.
    pub(super) summary: Summary,
    /// Its chunk indexes in file order.
    pub(super) chunks_by_offset: Vec<ChunkIndex>,
    pub(super) channels: BTreeMap<u16, Channel>,
    pub(super) run: RunMeta,
    pub(super) run_map: BTreeMap<String, String>,
    pub(super) sources: Sources,
    pub(super) toc: Toc,
    pub(super) truncation: Option<Truncation>,
    /// The demonstration's frames, read from the events once a snapshot needs them.
    pub(super) demo_frames: std::sync::OnceLock<Vec<lfd_core::state::DemoFrame>>,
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
                    super::recovery::recover(name, bytes)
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
                _ => super::recovery::recover(name, bytes),
            }
        })
    }

    pub(super) fn with_range<R>(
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

    /// Opens through a summary that indexes every chunk: `lfd.run`, the channels, the sources,
    /// the table of contents, in that order (the first that fails is reported).
    fn with_summary(
        name: String,
        src: Source,
        len: u64,
        summary: Summary,
    ) -> Result<LogReader, LogError> {
        let run_idx = run_index(&name, &summary)?;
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
                coach: BTreeMap::new(),
            },
            run_map: BTreeMap::new(),
            sources: empty_sources(),
            toc: Toc::default(),
            truncation: None,
            demo_frames: std::sync::OnceLock::new(),
        };
        reader.run_map = reader.read_metadata(&run_idx)?;
        reader.run = RunMeta::from_map(&reader.name, &reader.run_map)?;
        reader.channels = summary_channels(&reader.name, &reader.summary)?;
        let files = reader.read_attachments(&atts)?;
        reader.sources = assemble_sources(&reader.name, &reader.run_map, files)?;
        reader.toc = match toc_idx {
            Some(idx) => reader.read_toc(&idx)?,
            None => reader.rebuild_toc()?,
        };
        if reader.toc.events == 0 {
            return Err(LogError::corrupt(
                &reader.name,
                Place::File,
                "the log has no events",
            ));
        }
        Ok(reader)
    }

    /// The attachments the summary indexes (in file order), as (name, data).
    fn read_attachments(
        &self,
        atts: &[mcap::records::AttachmentIndex],
    ) -> Result<Vec<(String, Vec<u8>)>, LogError> {
        let mut files = Vec::new();
        for a in atts {
            let length = usize::try_from(a.length)
                .unwrap_or(usize::MAX)
                .min(MAX_RECORD_BYTES);
            let parsed = self.with_range(a.offset, length, &mut Vec::new(), |bytes| {
                if bytes.len() < 9 || bytes[0] != op::ATTACHMENT {
                    return Err("the index does not point at an attachment record".to_string());
                }
                parse_attachment(&bytes[9..])
            })?;
            let file = parsed
                .map_err(|e| LogError::corrupt(&self.name, Place::Attachment(a.name.clone()), e))?;
            files.push(file);
        }
        Ok(files)
    }

    /// `lfd.toc`, checked against the summary's message count.
    fn read_toc(&self, idx: &MetadataIndex) -> Result<Toc, LogError> {
        let map = self.read_metadata(idx)?;
        let toc = Toc::from_map(&self.name, &map)?;
        if let Some(st) = &self.summary.stats {
            let counted = toc.events + toc.snapshots.len() as u64;
            if st.message_count != counted {
                return Err(LogError::corrupt(
                    &self.name,
                    Place::Metadata(TOC_METADATA.into()),
                    format!(
                        "the summary counts {} messages, the table of contents {} events and {} snapshots",
                        st.message_count,
                        toc.events,
                        toc.snapshots.len()
                    ),
                ));
            }
        }
        Ok(toc)
    }
    /// The name used in messages (the path as given, or [`MEMORY_NAME`]).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The `lfd.run` metadata.
    /// A decoder of this log's event messages (by its schema version), for one read in file
    /// order.
    pub(crate) fn decoder(&self) -> crate::compact::Decoder {
        crate::compact::Decoder::new(self.run.schema_version)
    }

    pub fn run_meta(&self) -> &RunMeta {
        &self.run
    }

    /// The model's sources, from the attachments.
    pub fn sources(&self) -> Sources {
        self.sources.clone()
    }

    /// The model compiled from the log's own attachments with the log's seed: the one model
    /// every reader of a log (replay, analyze, export) folds it with.
    pub fn compile_model(&self) -> Result<Model, LogError> {
        Model::compile(&self.sources, Some(self.run.seed)).map_err(|e| LogError::Model {
            file: self.name.clone(),
            error: Box::new(e),
        })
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

    /// How many chunks the log has (after recovery: the complete chunks recovered).
    pub fn chunk_count(&self) -> usize {
        self.chunks_by_offset.len()
    }

    /// The log's size in bytes.
    pub fn len_bytes(&self) -> u64 {
        self.len
    }
}

/// The one `lfd.run` metadata record the summary indexes.
fn run_index(name: &str, summary: &Summary) -> Result<MetadataIndex, LogError> {
    let runs: Vec<&MetadataIndex> = summary
        .metadata_indexes
        .iter()
        .filter(|m| m.name == RUN_METADATA)
        .collect();
    let [run_idx] = runs.as_slice() else {
        return Err(LogError::corrupt(
            name,
            Place::Summary,
            format!(
                "not an lfd log: {} `lfd.run` metadata records (expected 1)",
                runs.len()
            ),
        ));
    };
    Ok((*run_idx).clone())
}

/// The summary's channels, each an lfd channel with lfd's message encoding.
fn summary_channels(name: &str, summary: &Summary) -> Result<BTreeMap<u16, Channel>, LogError> {
    let mut channels = BTreeMap::new();
    let mut ids: Vec<u16> = summary.channels.keys().copied().collect();
    ids.sort_unstable();
    for id in ids {
        let ch = &summary.channels[&id];
        let Some(c) = Channel::from_topic(&ch.topic) else {
            return Err(LogError::corrupt(
                name,
                Place::Summary,
                format!(
                    "channel {id} has topic `{}`, which is not an lfd channel",
                    ch.topic
                ),
            ));
        };
        if ch.message_encoding != ENCODING {
            return Err(LogError::corrupt(
                name,
                Place::Summary,
                format!(
                    "channel {} has message encoding `{}`, expected `{ENCODING}`",
                    ch.topic, ch.message_encoding
                ),
            ));
        }
        channels.insert(id, c);
    }
    Ok(channels)
}
