//! Tests of issue 25's first item: every read checks the CRC of every chunk it uses — the
//! indexed reads (direct and prefetched), the snapshot read, the replay cursor, the folds,
//! resume's rewrite and the recovery scan — and a damaged chunk is an error naming its byte
//! offset and what still reads, while a read that ends before it is unharmed.

use std::ops::ControlFlow;
use std::sync::OnceLock;

use lfd_core::{Envelope, Marker, Model};

use crate::reader::Span;
use crate::testkit::{self, Shape};
use crate::*;

struct Damaged {
    model: Model,
    intact: Vec<u8>,
    /// `intact` with one bit flipped in the middle of chunk `chunk`.
    bytes: Vec<u8>,
    chunk: ChunkSpan,
}

/// A log of many chunks with one bit flipped in the middle of a chunk past its first third.
fn damaged() -> &'static Damaged {
    static D: OnceLock<Damaged> = OnceLock::new();
    D.get_or_init(|| {
        let model = testkit::model();
        let intact = testkit::recorded(&model, Shape::SMALL);
        let chunks = LogReader::from_bytes(intact.clone()).unwrap().chunks();
        assert!(chunks.len() >= 6, "{} chunks", chunks.len());
        let chunk = chunks[chunks.len() / 3];
        let mut bytes = intact.clone();
        bytes[(chunk.offset + chunk.length / 2) as usize] ^= 0x04;
        Damaged {
            model,
            intact,
            bytes,
            chunk,
        }
    })
}

/// A time inside the damaged chunk (at its end a snapshot of the next chunk may stand in for it).
fn inside(d: &Damaged) -> Marker {
    assert!(d.chunk.end_time_ns > d.chunk.start_time_ns);
    Marker::TimeNs((d.chunk.start_time_ns + d.chunk.end_time_ns) / 2)
}

fn reader(bytes: &[u8]) -> LogReader {
    LogReader::from_bytes_named("run.mcap", bytes.to_vec()).expect("the summary is intact")
}

/// The error names the file, the chunk's offset, the CRC (or, when the flip breaks the zstd
/// frame before the CRC can be computed, the decompression), and what still reads.
fn assert_refused<T>(what: &str, got: Result<T, LogError>) {
    let d = damaged();
    let Err(e) = got else {
        panic!("{what}: the damaged chunk was read without an error");
    };
    assert_eq!(e.exit_code(), 2, "{what}: {e}");
    let s = e.to_string();
    let at = format!("run.mcap: chunk at byte {}: ", d.chunk.offset);
    assert!(
        s.starts_with(&format!("{at}Chunk CRC failed (expected "))
            || s.starts_with(&format!("{at}its zstd data does not decode")),
        "{what}: {s}"
    );
    assert!(
        s.contains("the chunks before it are intact: `replay run.mcap --until "),
        "{what}: {s}"
    );
}

#[test]
fn every_indexed_read_refuses_a_damaged_chunk() {
    let d = damaged();
    let r = reader(&d.bytes);
    assert_refused(
        "events_from",
        r.events_from(0).unwrap().collect::<Result<Vec<_>, _>>(),
    );
    assert_refused("fold_all", fold_all(&r, &d.model, |_, _| {}));
    assert_refused("verify_snapshots", verify_snapshots(&r, &d.model));
    // A replay to the end reads only the chunks from the last snapshot on; one into the
    // damaged chunk reads it.
    let through = inside(d);
    assert_refused("replay_until", replay_until(&r, &d.model, through));
    let all = Span::between(0, None);
    assert_refused(
        "scan_direct",
        r.scan_direct(all, |_| Ok(ControlFlow::Continue(()))),
    );
    assert_refused(
        "scan_pipelined",
        r.scan_pipelined(all, |_| Ok(ControlFlow::Continue(()))),
    );
    let mut rec = Recorder::in_memory("out.mcap", &r.sources(), r.run_meta()).unwrap();
    assert_refused("rewrite_from", rec.rewrite_from(&r, &d.model, None));
    // The snapshot that starts the damaged chunk (or the next one after it).
    let snap = r
        .snapshots()
        .iter()
        .find(|s| s.sim_time_ns >= d.chunk.start_time_ns && s.sim_time_ns <= d.chunk.end_time_ns)
        .copied();
    if let Some(s) = snap {
        assert_refused("read_snapshot", r.read_snapshot(s.after_seq));
    }
}

#[test]
fn a_read_that_ends_before_the_damage_is_unharmed() {
    let d = damaged();
    let (r, ok) = (reader(&d.bytes), reader(&d.intact));
    let t_ns = d.chunk.start_time_ns - 1;
    for m in [
        Marker::TimeNs(t_ns),
        Marker::TimeNs(t_ns / 2),
        Marker::Seq(3),
    ] {
        let got = replay_until(&r, &d.model, m).expect("before the damage");
        let want = replay_until(&ok, &d.model, m).unwrap();
        assert_eq!(got.state.to_bytes(), want.state.to_bytes(), "{m}");
        assert_eq!(got.last, want.last, "{m}");
    }
    // The prefetching fold hands over every message before the damaged chunk before the
    // error: the fold up to the last event before it sees all of them.
    let want: Vec<Envelope> = ok
        .events_from(0)
        .unwrap()
        .map(Result::unwrap)
        .take_while(|e| e.sim_time_ns < d.chunk.start_time_ns)
        .collect();
    let mut seen = 0usize;
    let got = try_fold_all(&r, &d.model, |env, _| {
        if let Some(w) = want.get(seen) {
            assert_eq!(env, w);
        }
        seen += 1;
        Ok::<(), LogError>(())
    });
    assert_refused("try_fold_all", got);
    assert!(
        seen >= want.len(),
        "{seen} of {} events before the damage",
        want.len()
    );
}

#[test]
fn a_chunk_header_that_disagrees_with_its_index_is_refused() {
    let d = damaged();
    let mut bytes = d.intact.clone();
    // The chunk record's message start time (after opcode and length).
    bytes[d.chunk.offset as usize + 9] ^= 0x01;
    let through = inside(d);
    let Err(e) = replay_until(&reader(&bytes), &d.model, through) else {
        panic!("a chunk whose header disagrees with its index was read");
    };
    let s = e.to_string();
    assert!(
        s.starts_with(&format!(
            "run.mcap: chunk at byte {}: the chunk's header",
            d.chunk.offset
        )),
        "{s}"
    );
    assert!(s.contains("disagrees with the summary's index"), "{s}");
}

#[test]
fn the_recovery_scan_refuses_a_whole_damaged_chunk() {
    let d = damaged();
    // No summary: the log as a crash leaves it, cut after the chunk after the damaged one.
    let r = reader(&d.intact);
    let next = r
        .chunks()
        .into_iter()
        .find(|c| c.offset > d.chunk.offset)
        .unwrap();
    let cut = (next.offset + next.length) as usize;
    let intact_cut = LogReader::from_bytes(d.intact[..cut].to_vec()).expect("recovers");
    assert!(intact_cut.truncated().is_some());
    let Err(e) = LogReader::from_bytes_named("run.mcap", d.bytes[..cut].to_vec()) else {
        panic!("damage read as a truncation");
    };
    assert_eq!(e.exit_code(), 2);
    let s = e.to_string();
    assert!(
        s.starts_with(&format!("run.mcap: chunk at byte {}: ", d.chunk.offset)),
        "{s}"
    );
    assert!(s.contains("damaged, not cut off"), "{s}");
    // Its advice works: the copy cut at the damaged chunk reads as a truncated log.
    let head = LogReader::from_bytes(d.bytes[..d.chunk.offset as usize].to_vec()).expect("cut");
    assert!(head.truncated().is_some());
    assert!(head.toc().last_time_ns <= d.chunk.start_time_ns);
}
