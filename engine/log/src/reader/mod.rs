//! Reading a log: [`LogReader`] opens a file (or bytes), reads `lfd.run` (refusing another
//! schema version), the attached sources and `lfd.toc`, and reads messages through the sans-io
//! `IndexedReader`, seeking by sim time so only the chunks needed are read. A log without a
//! summary (a crashed or cut-off run) is recovered by a linear scan instead, and
//! [`LogReader::truncated`] says `log truncated after seq N`.
//!
//! Every decoded event is checked: it decodes completely, it sits on its event's channel, the
//! MCAP header agrees with the payload (log time = sim time, sequence = seq), seqs are
//! consecutive and times never decrease. Every chunk is checked before any of its messages is
//! used, on every path: its CRC, and its header against its index (the [`chunk`] check of an
//! indexed read; the recovery scan's own). Nothing here panics on any bytes: lengths are bounded
//! before anything is allocated (payloads decode under a bincode limit), and the MCAP library is
//! called behind a guard that turns a panic into [`LogError::Internal`](crate::LogError). This
//! module never writes.
//!
//! The folder, by what each part owns:
//! - [`open`]: the open reader, through the summary;
//! - [`summary`]: the magic, and the summary section's records and CRC, checked before use;
//! - [`recovery`]: the linear scan of a log without a usable summary;
//! - [`records`]: raw MCAP records, bounded before the library sees them;
//! - [`chunk`]: one chunk of an indexed read, its header and CRC checked before use;
//! - [`decode`]: the checks every message passes, and the panic guard;
//! - [`prefetch`]: reading by sim time, and the second thread that reads ahead;
//! - [`index`]: the chunk list, the rebuilt table of contents, what a log has of a marker;
//! - [`events`]: the events from a seq on, and the snapshot after one;
//! - [`integrity`]: every CRC of the file (`replay --verify`).

mod chunk;
mod decode;
mod events;
mod index;
mod integrity;
mod open;
mod prefetch;
mod records;
mod recovery;
mod summary;

pub use decode::{MAX_DECODE_BYTES, MAX_RECORD_BYTES};
pub use events::Events;
pub use index::ChunkSpan;
pub use open::{LogReader, MEMORY_NAME};

pub(crate) use decode::{
    decode_event_from, decode_payload, decode_snapshot, guarded, snapshot_head, Continuity, Msg,
};
pub(crate) use prefetch::Span;
