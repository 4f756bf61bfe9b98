//! The whole-file integrity check of `replay --verify` ([`LogReader::check_integrity`]): every
//! chunk's CRC, the data section's and the summary's, reading the log once from its start. It
//! only reads.

use std::io::{Read, Seek, SeekFrom};
use std::sync::PoisonError;

use mcap::records::op;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::MAGIC;

use super::decode::{guarded, io_err};
use super::open::{LogReader, Source};
use super::records::{chunk_records, feed_linear};
use crate::error::{LogError, Place};

impl LogReader {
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
                        LogError::corrupt(&self.name, Place::Chunk(pos), chunk_damage(&e))
                    })?;
                }
                pos += 9 + body.len() as u64;
            }
            Ok(())
        })
    }
}

/// What a chunk that fails to decode says: a damaged compressed body fails in the decompressor
/// before its CRC can be checked, and the decompressor's own words name no damage.
pub(super) fn chunk_damage(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Io(_) => format!(
            "its compressed data is corrupt (the stream does not decode: {e}); the log is damaged from here on"
        ),
        other => other.to_string(),
    }
}
