//! lfd-log: the only code that touches MCAP or files. It owns the log format (DESIGN §4):
//! the writer with its pinned options, the snapshot and flush policy ([`Recorder`]), the
//! reader (summary path through the sans-io `IndexedReader`, linear recovery of a truncated
//! log), the table of contents, and the replay cursor ([`replay_until`]). It folds events with
//! `lfd_core::reduce` but never decides anything about a run.

pub mod compact;
pub mod error;
pub mod fold;
mod layout;
mod legacy;
pub mod meta;
mod predict;
pub mod reader;
pub mod replay;
pub mod resume;
mod snapshot;
pub mod sources;
mod syncer;
pub mod writer;

#[cfg(test)]
mod crc_tests;
#[cfg(test)]
mod damage_tests;
#[cfg(test)]
mod fold_tests;
#[cfg(test)]
mod roundtrip_tests;
/// The synthetic run the log is tested with (lfd-log's unit tests; lfd-tests with the
/// `testkit` feature). Not part of the log's API.
#[cfg(any(test, feature = "testkit"))]
pub mod testkit;
#[cfg(test)]
mod tests;

pub use error::{LogError, Place};
pub use fold::{fold, fold_all, try_fold_all, FoldFrom, FoldSpan, FoldUntil, Folded, Step};
pub use meta::{RunMeta, Snapshot, Toc, TocMarker, TocSnapshot, Truncation};
pub use reader::{ChunkSpan, Events, LogReader};
pub use replay::{replay_until, verify_snapshots, Replayed};
pub use sources::{load_sources, read_capped, SourceError, MAX_DEMO_ROWS, MAX_SOURCE_BYTES};
pub use writer::{write_options, write_options_lz4, LogWriter, Recorded, Recorder, Threading};
