//! One chunk as every indexed read uses it (issue 25): [`check_chunk`] takes the whole
//! chunk record, checks its header against the chunk index that led to it, decompresses its
//! records (LZ4 or zstd logs) and checks their CRC before a single message of it is handed on.
//! The indexed reader of the MCAP library checks no CRC, so before this a flipped bit inside a
//! float decoded and the altered history replayed without a word; now every path that reads
//! chunks through [`super::prefetch::Pump`] (replay, analyze, export, resume, the table of
//! contents rebuild, the prefetch thread) refuses a damaged chunk, naming its byte offset and
//! what still reads. The library is handed the checked, uncompressed records under an index
//! that says so ([`plain_index`]), so nothing is decompressed twice. It reads no file itself
//! and decodes no payload.

use std::io::Read as _;

use mcap::records::{op, ChunkIndex};

use super::decode::MAX_RECORD_BYTES;
use crate::error::{LogError, Place};
use crate::meta::Toc;

/// The chunk index the indexed reader is given for `c`: the same chunk as if it were stored
/// uncompressed, because it is handed the records after [`check_chunk`] decompressed
/// and checked them.
pub(super) fn plain_index(c: &ChunkIndex) -> ChunkIndex {
    ChunkIndex {
        compression: String::new(),
        compressed_size: c.uncompressed_size,
        ..c.clone()
    }
}

/// The fixed part of a chunk record before its compression string: opcode, record length,
/// message start and end time, uncompressed size, uncompressed CRC, the string's length.
const HEAD_BYTES: usize = 1 + 8 + 8 + 8 + 8 + 4 + 4;

/// The header fields of a chunk record, as the record itself states them.
struct Head<'a> {
    start_ns: u64,
    end_ns: u64,
    uncompressed_size: u64,
    crc: u32,
    compression: &'a str,
    data: &'a [u8],
}

fn le_u64(b: &[u8], at: usize) -> u64 {
    let mut w = [0u8; 8];
    w.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(w)
}

fn le_u32(b: &[u8], at: usize) -> u32 {
    let mut w = [0u8; 4];
    w.copy_from_slice(&b[at..at + 4]);
    u32::from_le_bytes(w)
}

/// Parses a whole chunk record (opcode and length included), bounds checked.
fn parse_head(record: &[u8]) -> Result<Head<'_>, String> {
    if record.len() < HEAD_BYTES || record[0] != op::CHUNK {
        return Err("the chunk index does not point at a chunk record".into());
    }
    if le_u64(record, 1) != (record.len() - 9) as u64 {
        return Err(format!(
            "the record's length field says {} bytes, its chunk index {}",
            le_u64(record, 1),
            record.len() - 9
        ));
    }
    let name_len = le_u32(record, HEAD_BYTES - 4) as usize;
    let name_end = HEAD_BYTES
        .checked_add(name_len)
        .filter(|e| e + 8 <= record.len())
        .ok_or("the chunk's compression name runs past the record")?;
    let compression = std::str::from_utf8(&record[HEAD_BYTES..name_end])
        .map_err(|_| "the chunk's compression name is not UTF-8")?;
    let data_len = le_u64(record, name_end);
    let data = &record[name_end + 8..];
    if data_len != data.len() as u64 {
        return Err(format!(
            "the chunk says {data_len} bytes of data, its record holds {}",
            data.len()
        ));
    }
    Ok(Head {
        start_ns: le_u64(record, 9),
        end_ns: le_u64(record, 17),
        uncompressed_size: le_u64(record, 25),
        crc: le_u32(record, 33),
        compression,
        data,
    })
}

/// Checks the record's own header against the index that led to it (a flipped bit in either
/// would otherwise make the library read the chunk by the wrong sizes or times).
fn check_against_index(head: &Head<'_>, c: &ChunkIndex) -> Result<(), String> {
    let same = head.start_ns == c.message_start_time
        && head.end_ns == c.message_end_time
        && head.uncompressed_size == c.uncompressed_size
        && head.compression == c.compression
        && head.data.len() as u64 == c.compressed_size;
    if same {
        return Ok(());
    }
    Err(format!(
        "the chunk's header (messages {}–{} ns, {} bytes `{}` of {} uncompressed) disagrees with \
         the summary's index of it ({}–{} ns, {} bytes `{}` of {})",
        head.start_ns,
        head.end_ns,
        head.data.len(),
        head.compression,
        head.uncompressed_size,
        c.message_start_time,
        c.message_end_time,
        c.compressed_size,
        c.compression,
        c.uncompressed_size
    ))
}

/// Decompresses a chunk's data into `out` (exactly `size` bytes expected).
fn decompress(
    compression: &str,
    data: &[u8],
    size: usize,
    out: &mut Vec<u8>,
) -> Result<(), String> {
    out.clear();
    out.reserve(size);
    match compression {
        "zstd" => {
            let dec = zstd::stream::read::Decoder::with_buffer(data)
                .map_err(|e| format!("its zstd data does not decode ({e})"))?;
            // One byte more than expected, so a longer stream is seen, not cut.
            dec.take(size as u64 + 1)
                .read_to_end(out)
                .map_err(|e| format!("its zstd data does not decode ({e})"))?;
        }
        "lz4" => {
            let dec = lz4::Decoder::new(data)
                .map_err(|e| format!("its LZ4 data does not decode ({e})"))?;
            dec.take(size as u64 + 1)
                .read_to_end(out)
                .map_err(|e| format!("its LZ4 data does not decode ({e})"))?;
        }
        other => return Err(format!("unknown chunk compression `{other}`")),
    }
    if out.len() != size {
        return Err(format!(
            "its data decompresses to {} bytes, the chunk says {size}",
            out.len()
        ));
    }
    Ok(())
}

/// What a reader can still do when the chunk at `offset`, whose messages start at
/// `start_ns`, is damaged: the chunks before it are intact, and a replay to a point before
/// it reads only those.
pub(crate) fn damage_advice(name: &str, toc: &Toc, start_ns: u64) -> String {
    let before = toc
        .markers
        .iter()
        .rev()
        .find(|m| m.sim_time_ns < start_ns)
        .map(|m| m.marker);
    let t_ms = start_ns.saturating_sub(1) / 1_000_000;
    match (before, start_ns) {
        (_, 0) => "no event before it can be read; the log must be re-made (`replay --verify` on \
                   a copy from before the damage, or `simulate` again)"
            .to_string(),
        (Some(m), _) => format!(
            "the chunks before it are intact: `replay {name} --until {m}` (the last marker before \
             it) or `--until t {}.{:03}` still replays from them",
            t_ms / 1000,
            t_ms % 1000
        ),
        (None, _) => format!(
            "the chunks before it are intact: `replay {name} --until t {}.{:03}` still replays \
             from them",
            t_ms / 1000,
            t_ms % 1000
        ),
    }
}

/// Checks the whole chunk `record` (the bytes at `c.chunk_start_offset`, `c.chunk_length`
/// long) and returns its uncompressed records: `record`'s own data when the chunk is not
/// compressed, else `plain` filled by decompressing it. Every failure is
/// [`LogError::Corrupt`] at [`Place::Chunk`], saying what still reads.
pub(super) fn check_chunk<'a>(
    name: &str,
    toc: &Toc,
    c: &ChunkIndex,
    record: &'a [u8],
    plain: &'a mut Vec<u8>,
) -> Result<&'a [u8], LogError> {
    let fail = |why: String| {
        LogError::corrupt(
            name,
            Place::Chunk(c.chunk_start_offset),
            format!(
                "{why}: the chunk is damaged; {}",
                damage_advice(name, toc, c.message_start_time)
            ),
        )
    };
    let head = parse_head(record).map_err(fail)?;
    check_against_index(&head, c).map_err(fail)?;
    let size = usize::try_from(head.uncompressed_size)
            .ok()
            .filter(|s| *s <= MAX_RECORD_BYTES)
            .ok_or_else(|| {
                fail(format!(
                    "it claims {} uncompressed bytes, more than the {MAX_RECORD_BYTES} a chunk may have",
                    head.uncompressed_size
                ))
            })?;
    let records: &'a [u8] = if head.compression.is_empty() {
        head.data
    } else {
        decompress(head.compression, head.data, size, plain).map_err(fail)?;
        &plain[..]
    };
    if records.len() != size {
        return Err(fail(format!(
            "it holds {} bytes, its header says {size}",
            records.len()
        )));
    }
    // A CRC of 0 means "not computed" (MCAP); every lfd writer computes it.
    if head.crc != 0 {
        let got = crc32fast::hash(records);
        if got != head.crc {
            return Err(fail(format!(
                "Chunk CRC failed (expected {:08X}, got {got:08X})",
                head.crc
            )));
        }
    }
    Ok(records)
}
