//! Unit tests of the log: round trip, the pinned write options, the snapshot and flush policy,
//! the table of contents, replay from snapshots, recovery of truncated logs at every chunk
//! boundary (exact expectations through mcap's own chunk reader), corrupt and foreign bytes,
//! schema versions, determinism.

use std::collections::BTreeMap;
use std::sync::OnceLock;

use lfd_core::{reduce, Channel, Envelope, Event, Marker, Model, State, SCHEMA_VERSION};
use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

use crate::meta::TOC_METADATA;
use crate::testkit::{self, Run, Shape};
use crate::*;

struct Fixture {
    model: Model,
    events: Vec<Envelope>,
    /// State after each event (index = seq).
    states: Vec<Vec<u8>>,
    bytes: Vec<u8>,
    toc: Toc,
}

fn record(model: &Model, events: &[Envelope], run: &RunMeta) -> (Vec<u8>, Toc) {
    let mut rec = Recorder::in_memory("test.mcap", &model.sources, run).unwrap();
    let mut state = State::initial(model);
    for env in events {
        reduce(model, &mut state, env).unwrap();
        rec.record(env, &state).unwrap();
    }
    let toc = rec.toc().clone();
    (rec.finish().unwrap().into_inner(), toc)
}

fn fixture(shape: Shape) -> Fixture {
    let model = testkit::model();
    let events = Run::all(&model, shape);
    let mut state = State::initial(&model);
    let mut states = Vec::with_capacity(events.len());
    for env in &events {
        reduce(&model, &mut state, env).unwrap();
        states.push(state.to_bytes());
    }
    let (bytes, toc) = record(&model, &events, &RunMeta::of_model(&model));
    Fixture {
        model,
        events,
        states,
        bytes,
        toc,
    }
}

fn small() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| fixture(Shape::SMALL))
}

fn tiny() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| fixture(Shape::TINY))
}

/// The test sources as a log returns them: the scenario named relative to itself
/// (`Sources::named`), not by the path it was given.
fn sources_as_logged() -> lfd_core::Sources {
    let mut s = testkit::sources();
    s.scenario.path = "log-test.toml".into();
    s
}

fn all_events(r: &LogReader) -> Result<Vec<Envelope>, LogError> {
    r.events_from(0)?.collect()
}

#[test]
fn generator_is_valid_and_spans_many_chunks() {
    let f = small();
    assert!(f.events.len() > 15_000, "{} events", f.events.len());
    let summary = mcap::Summary::read(&f.bytes).unwrap().unwrap();
    assert!(
        summary.chunk_indexes.len() >= 10,
        "{} chunks",
        summary.chunk_indexes.len()
    );
    assert!(f.toc.snapshots.len() >= 10);
}

#[test]
fn round_trip() {
    let f = small();
    let r = LogReader::from_bytes(f.bytes.clone()).unwrap();
    assert_eq!(all_events(&r).unwrap(), f.events);
    assert_eq!(r.run_meta(), &RunMeta::of_model(&f.model));
    assert_eq!(r.sources(), sources_as_logged());
    assert_eq!(r.toc(), &f.toc);
    assert!(r.truncated().is_none());
    r.check_integrity().unwrap();
    let s = Shape::SMALL;
    assert_eq!(r.toc().count_like(Marker::Pik(1)), s.piks as usize);
    assert_eq!(r.toc().count_like(Marker::Segment(1)), s.piks as usize - 1);
    assert_eq!(r.toc().count_like(Marker::Skill(1)), s.attempts as usize);
    assert_eq!(r.toc().count_like(Marker::Attempt(1)), s.attempts as usize);
    for m in &r.toc().markers {
        let env = &f.events[m.seq as usize];
        assert!(m.marker.is_hit_by(env), "{:?} at seq {}", m.marker, m.seq);
        assert_eq!(m.sim_time_ns, env.sim_time_ns);
    }
    // From the middle, too.
    let mid = f.events.len() as u64 / 2 + 7;
    let tail: Vec<Envelope> = r
        .events_from(mid)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(tail, f.events[mid as usize..]);
}

#[test]
fn file_round_trip_and_truncated_file() {
    let f = tiny();
    let dir = std::env::temp_dir().join(format!("lfd-log-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.mcap");
    let mut rec = Recorder::create(&path, &f.model.sources, &RunMeta::of_model(&f.model)).unwrap();
    let mut state = State::initial(&f.model);
    for env in &f.events {
        reduce(&f.model, &mut state, env).unwrap();
        rec.record(env, &state).unwrap();
    }
    rec.finish_file().unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        f.bytes,
        "file and memory logs differ"
    );
    let r = LogReader::open(&path).unwrap();
    assert_eq!(all_events(&r).unwrap(), f.events);
    r.check_integrity().unwrap();
    let end = replay_until(&r, &f.model, Marker::End).unwrap();
    assert_eq!(end.state.to_bytes(), *f.states.last().unwrap());
    // A cut-off file goes through the recovery scan.
    let cut = path.with_extension("cut.mcap");
    std::fs::write(&cut, &f.bytes[..f.bytes.len() * 2 / 3]).unwrap();
    let r = LogReader::open(&cut).unwrap();
    let t = r.truncated().unwrap();
    assert!(
        t.message
            .starts_with(&format!("log truncated after seq {}", t.last_seq)),
        "{t}"
    );
    assert_eq!(all_events(&r).unwrap(), f.events[..=t.last_seq as usize]);
    let missing = LogReader::open(&dir.join("nope.mcap")).unwrap_err();
    assert!(
        missing.to_string().starts_with(&format!(
            "{}: cannot open the log",
            dir.join("nope.mcap").display()
        )),
        "{missing}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn write_options_and_layout_are_pinned() {
    let f = tiny();
    let summary = mcap::Summary::read(&f.bytes).unwrap().unwrap();
    // Header: the fixed library string, no version.
    let mut lin = mcap::read::LinearReader::new(&f.bytes).unwrap();
    match lin.next().unwrap().unwrap() {
        mcap::records::Record::Header(h) => assert_eq!(h.library, "lfd-log"),
        other => panic!("first record {other:?}"),
    }
    // lfd.run precedes every chunk: the first records are metadata and attachments.
    let first: Vec<u8> = mcap::read::LinearReader::new(&f.bytes)
        .unwrap()
        .take(7)
        .map(|r| match r.unwrap() {
            mcap::records::Record::Header(_) => mcap::records::op::HEADER,
            mcap::records::Record::Metadata(_) => mcap::records::op::METADATA,
            mcap::records::Record::Attachment { .. } => mcap::records::op::ATTACHMENT,
            mcap::records::Record::Chunk { .. } => mcap::records::op::CHUNK,
            _ => 0,
        })
        .collect();
    use mcap::records::op;
    assert_eq!(
        first,
        [
            op::HEADER,
            op::METADATA,
            op::ATTACHMENT,
            op::ATTACHMENT,
            op::ATTACHMENT,
            op::ATTACHMENT,
            op::CHUNK
        ]
    );
    // Every chunk is zstd-compressed (schema version 4), without message indexes (the
    // readers read the chunk), and holds messages (no empty chunk).
    for c in &summary.chunk_indexes {
        assert_eq!(c.compression, "zstd");
        assert!(
            c.message_index_offsets.is_empty(),
            "chunk at {} has message indexes",
            c.chunk_start_offset
        );
        assert!(c.message_end_time >= c.message_start_time);
        assert!(c.uncompressed_size <= crate::writer::CHUNK_SIZE_BYTES + 64 * 1024);
    }
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(
        stats.message_count,
        f.toc.events + f.toc.snapshots.len() as u64
    );
    // One channel per Channel::ALL, in that order, each with its own schema.
    let mut ids: Vec<u16> = summary.channels.keys().copied().collect();
    ids.sort_unstable();
    let topics: Vec<String> = ids
        .iter()
        .map(|i| summary.channels[i].topic.clone())
        .collect();
    let expected: Vec<String> = Channel::ALL.iter().map(|c| c.topic().to_string()).collect();
    assert_eq!(topics, expected);
    for id in &ids {
        let ch = &summary.channels[id];
        let c = Channel::from_topic(&ch.topic).unwrap();
        let schema = ch.schema.as_ref().unwrap();
        assert_eq!(schema.name, c.schema_name());
        assert_eq!(schema.encoding, "bincode");
        assert_eq!(ch.message_encoding, "bincode");
        let text = std::str::from_utf8(&schema.data).unwrap();
        assert!(
            text.contains(&format!("SCHEMA_VERSION {SCHEMA_VERSION}")) && text.contains(c.topic()),
            "{text}"
        );
    }
    assert_eq!(summary.schemas.len(), Channel::ALL.len());
    // Attachments: the sources, time 0, media types.
    let names: Vec<(String, String, u64)> = summary
        .attachment_indexes
        .iter()
        .map(|a| {
            (
                a.name.clone(),
                a.media_type.clone(),
                a.log_time + a.create_time,
            )
        })
        .collect();
    assert_eq!(
        names,
        [
            // The scenario by its name relative to itself, not `scenarios/log-test.toml` as
            // it was given: the log does not depend on how the path was typed.
            (
                "log-test.toml".to_string(),
                "application/toml".to_string(),
                0
            ),
            ("objects.toml".into(), "application/toml".into(), 0),
            ("robots/arm.urdf".into(), "text/plain".into(), 0),
            ("skills".into(), "text/plain".into(), 0),
        ]
    );
    let meta: Vec<&str> = summary
        .metadata_indexes
        .iter()
        .map(|m| m.name.as_str())
        .collect();
    assert_eq!(meta, ["lfd.run", TOC_METADATA]);
    // Message headers: log = publish = sim time, sequence = seq.
    let mut n = 0;
    let mut dec = crate::compact::Decoder::new(lfd_core::SCHEMA_VERSION);
    for m in mcap::MessageStream::new(&f.bytes).unwrap() {
        let m = m.unwrap();
        assert_eq!(m.log_time, m.publish_time);
        if m.channel.topic != "/snapshot" {
            let ch = Channel::from_topic(&m.channel.topic).unwrap();
            let crate::compact::Decoded::Event(env) = dec.decode(ch, m.sequence, &m.data).unwrap()
            else {
                panic!("unanchored delta in a read from the start");
            };
            assert_eq!((m.sequence as u64, m.log_time), (env.seq, env.sim_time_ns));
            assert_eq!(m.channel.topic, env.event.channel().topic());
            n += 1;
        }
    }
    assert_eq!(n, f.events.len());
}

#[test]
fn snapshot_and_flush_policy() {
    let f = small();
    let mut expected = Vec::new();
    let mut second = 0;
    for env in &f.events {
        let s = env.sim_time_ns / 1_000_000_000;
        if matches!(env.event, Event::AttemptStarted(_)) || s > second {
            expected.push(TocSnapshot {
                after_seq: env.seq,
                sim_time_ns: env.sim_time_ns,
            });
            second = s;
        }
    }
    assert_eq!(f.toc.snapshots, expected);
    assert_eq!(
        f.toc.snapshots[0].sim_time_ns / 1_000_000_000,
        1,
        "first snapshot at the first event ≥ 1 s"
    );
    let summary = mcap::Summary::read(&f.bytes).unwrap().unwrap();
    for c in &summary.chunk_indexes {
        let span = c.message_end_time / 1_000_000_000 - c.message_start_time / 1_000_000_000;
        assert!(span <= 1, "a chunk spans {span} whole seconds: {c:?}");
    }
    for env in &f.events {
        if matches!(env.event, Event::AttemptEvaluated(_)) {
            let next = &f.events[env.seq as usize + 1];
            let closed = summary
                .chunk_indexes
                .iter()
                .any(|c| c.message_end_time == env.sim_time_ns)
                && summary
                    .chunk_indexes
                    .iter()
                    .any(|c| c.message_start_time == next.sim_time_ns);
            assert!(
                closed,
                "no chunk boundary after the AttemptEvaluated at seq {}",
                env.seq
            );
        }
    }
    // Every snapshot is the first message of its chunk.
    let mut chunks = summary.chunk_indexes.clone();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    let firsts: Vec<(String, u64)> = chunks
        .iter()
        .map(|c| {
            let m = summary
                .stream_chunk(&f.bytes, c)
                .unwrap()
                .next()
                .unwrap()
                .unwrap();
            (m.channel.topic.clone(), m.log_time)
        })
        .collect();
    for s in &f.toc.snapshots {
        assert!(
            firsts.contains(&("/snapshot".to_string(), s.sim_time_ns)),
            "the snapshot after seq {} does not start a chunk",
            s.after_seq
        );
    }
    // A pruned scan from a snapshot reads exactly the messages from it on.
    let r = LogReader::from_bytes(f.bytes.clone()).unwrap();
    for s in f.toc.snapshots.iter().skip(2).take(3) {
        let read = |span| {
            let mut v = Vec::new();
            r.scan_direct(span, |m| {
                v.push((m.channel, m.header.log_time, m.header.sequence));
                Ok(std::ops::ControlFlow::Continue(()))
            })
            .unwrap();
            v
        };
        let pruned = read(crate::reader::Span::from_snapshot(s.sim_time_ns, None));
        let all = read(crate::reader::Span::between(s.sim_time_ns, None));
        let at = all
            .iter()
            .position(|m| m.0 == Channel::Snapshot && m.2 == s.after_seq as u32)
            .unwrap();
        assert_eq!(pruned, all[at..]);
    }
    // The snapshot, its frames put back from the events, is the folded State.
    let s0 = f.toc.snapshots[3];
    let snap = r.read_snapshot(s0.after_seq).unwrap();
    assert!(!snap.state.demo.frames.is_empty());
    assert_eq!(snap.state.to_bytes(), f.states[s0.after_seq as usize]);
}

fn check_replay(f: &Fixture, r: &LogReader, marker: Marker, target: u64) {
    let got = replay_until(r, &f.model, marker).unwrap();
    assert_eq!(got.state.to_bytes(), f.states[target as usize], "{marker}");
    assert_eq!(
        got.last.as_ref(),
        Some(&f.events[target as usize]),
        "{marker}"
    );
    let snap = r.toc().snapshot_for_seq(target);
    assert_eq!(
        got.folded_from_seq,
        snap.map_or(0, |s| s.after_seq + 1),
        "{marker}"
    );
    assert_eq!(
        got.events_folded,
        target + 1 - got.folded_from_seq,
        "{marker}"
    );
    match marker {
        Marker::TimeNs(_) | Marker::End => assert_eq!(got.hit, None),
        _ => assert_eq!(got.hit.as_ref(), Some(&f.events[target as usize])),
    }
}

#[test]
fn replay_from_snapshots_equals_folding_from_zero() {
    let f = small();
    let r = LogReader::from_bytes(f.bytes.clone()).unwrap();
    for m in r.toc().markers.clone() {
        check_replay(f, &r, m.marker, m.seq);
    }
    let last = f.events.len() as u64 - 1;
    check_replay(f, &r, Marker::End, last);
    for seq in [0, 1, 5, 1000, 4321, last / 2, last - 1, last] {
        check_replay(f, &r, Marker::Seq(seq), seq);
    }
    // Exactly at snapshots and right after them.
    for s in r.toc().snapshots.clone().iter().take(4) {
        check_replay(f, &r, Marker::Seq(s.after_seq), s.after_seq);
        check_replay(f, &r, Marker::Seq(s.after_seq + 1), s.after_seq + 1);
    }
    for t_ns in [
        0,
        1,
        999_999_999,
        1_000_000_000,
        2_500_000_000,
        5_123_456_789,
        f.events.last().unwrap().sim_time_ns,
    ] {
        let target = f
            .events
            .iter()
            .filter(|e| e.sim_time_ns <= t_ns)
            .map(|e| e.seq)
            .max()
            .unwrap();
        check_replay(f, &r, Marker::TimeNs(t_ns), target);
    }
    // Past the last event, a time is not in the log (as a seq past the end is not).
    let last_ns = f.events.last().unwrap().sim_time_ns;
    for t_ns in [last_ns + 1, u64::MAX / 2, u64::MAX] {
        let err = replay_until(&r, &f.model, Marker::TimeNs(t_ns)).unwrap_err();
        assert_eq!(err.exit_code(), 1, "{err}");
        assert!(
            err.to_string()
                .ends_with(&format!("the log ends at t {:.3} s", last_ns as f64 / 1e9)),
            "{err}"
        );
    }
    assert_eq!(
        verify_snapshots(&r, &f.model).unwrap() as usize,
        f.toc.snapshots.len()
    );
    let mut n = 0u64;
    let end = fold_all(&r, &f.model, |env, state| {
        assert_eq!(state.last_seq, Some(env.seq));
        n += 1;
    })
    .unwrap();
    assert_eq!(n as usize, f.events.len());
    assert_eq!(end.to_bytes(), *f.states.last().unwrap());
}

#[test]
fn markers_not_in_the_log() {
    let f = small();
    let r = LogReader::from_bytes_named("run.mcap", f.bytes.clone()).unwrap();
    let e = replay_until(&r, &f.model, Marker::Pik(9)).unwrap_err();
    assert!(matches!(e, LogError::MarkerNotFound { .. }));
    assert_eq!(e.exit_code(), 1);
    assert_eq!(e.to_string(), "no PIK 9 in run.mcap: the log has 4 PIKs");
    let e = replay_until(&r, &f.model, Marker::Segment(4)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "no segment 4 in run.mcap: the log has 3 segments"
    );
    let e = replay_until(&r, &f.model, Marker::Attempt(6)).unwrap_err();
    assert_eq!(
        e.to_string(),
        "no attempt 6 in run.mcap: the log has 5 evaluated attempts"
    );
    let e = replay_until(&r, &f.model, Marker::Seq(f.events.len() as u64)).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!(
            "no seq {} in run.mcap: the log ends at seq {}",
            f.events.len(),
            f.events.len() - 1
        )
    );
    assert!(matches!(
        r.events_from(u64::MAX),
        Err(LogError::MarkerNotFound { .. })
    ));
}

#[test]
fn a_model_of_other_sources_is_refused() {
    let f = tiny();
    let r = LogReader::from_bytes(f.bytes.clone()).unwrap();
    let mut sources = testkit::sources();
    sources.skills.text.push_str("# changed\n");
    let other = Model::compile(&sources, None).unwrap();
    let e = replay_until(&r, &other, Marker::End).unwrap_err();
    assert!(
        e.to_string()
            .contains("compile the model from the log's own sources"),
        "{e}"
    );
    assert_eq!(e.exit_code(), 2);
}

#[test]
fn same_events_give_the_same_bytes() {
    let f = small();
    let (again, _) = record(&f.model, &f.events, &RunMeta::of_model(&f.model));
    assert!(again == f.bytes, "two writes of the same events differ");
    let mut other = f.events.clone();
    let at = other
        .iter()
        .position(|e| e.seq > 12_000 && matches!(e.event, Event::WorldStepped(_)))
        .unwrap();
    let Event::WorldStepped(w) = &mut other[at].event else {
        panic!("seq {at} is not a world step")
    };
    {
        w.normal_force_n += 1e-9;
    }
    let (changed, _) = record(&f.model, &other, &RunMeta::of_model(&f.model));
    assert!(changed != f.bytes);
}

/// The seq of the last event of every chunk, from mcap's own reader.
fn last_seq_per_chunk(bytes: &[u8]) -> Vec<(mcap::records::ChunkIndex, Option<u64>)> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    let mut chunks = summary.chunk_indexes.clone();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    chunks
        .into_iter()
        .map(|c| {
            let last = summary
                .stream_chunk(bytes, &c)
                .unwrap()
                .map(|m| m.unwrap())
                .filter(|m| m.channel.topic != "/snapshot")
                // The MCAP sequence is the seq (these logs are far below 2^32 events); a chunk's
                // deltas decode only with the chunks before it.
                .map(|m| u64::from(m.sequence))
                .max();
            (c, last)
        })
        .collect()
}

fn check_truncated(f: &Fixture, cut: usize, expected: Option<u64>) {
    let res = LogReader::from_bytes_named("cut.mcap", f.bytes[..cut].to_vec());
    let Some(expected) = expected else {
        let e = res.unwrap_err();
        assert!(e.to_string().starts_with("cut.mcap: "), "{e}");
        return;
    };
    let r = res.unwrap_or_else(|e| panic!("cut at {cut}: {e}"));
    let t = r
        .truncated()
        .unwrap_or_else(|| panic!("cut at {cut}: no truncation notice"));
    assert_eq!(t.last_seq, expected, "cut at {cut}: {t}");
    assert!(
        t.message
            .starts_with(&format!("log truncated after seq {expected} (")),
        "{t}"
    );
    assert_eq!(
        all_events(&r).unwrap(),
        f.events[..=expected as usize],
        "cut at {cut}"
    );
    let end = replay_until(&r, &f.model, Marker::End).unwrap();
    assert_eq!(end.state.to_bytes(), f.states[expected as usize]);
    assert_eq!(
        verify_snapshots(&r, &f.model).unwrap() as usize,
        r.toc().snapshots.len()
    );
    let n = f
        .toc
        .snapshots
        .iter()
        // A snapshot opens the chunk after its event's: the one after the last recovered
        // event is lost with that chunk.
        .filter(|s| s.after_seq < expected)
        .count();
    assert_eq!(r.toc().snapshots, f.toc.snapshots[..n]);
    let n = f.toc.markers.iter().filter(|m| m.seq <= expected).count();
    assert_eq!(r.toc().markers, f.toc.markers[..n]);
    if let Some(m) = f.toc.markers.iter().find(|m| m.seq > expected) {
        let e = replay_until(&r, &f.model, m.marker).unwrap_err();
        assert!(
            matches!(e, LogError::MarkerNotFound { .. })
                && e.to_string().contains("but it is truncated after seq"),
            "{e}"
        );
    }
}

#[test]
fn truncation_at_every_chunk_boundary_and_inside_chunks() {
    let f = small();
    let chunks = last_seq_per_chunk(&f.bytes);
    let mut prev: Option<u64> = None;
    for (c, last) in &chunks {
        let start = c.chunk_start_offset as usize;
        let end = (c.chunk_start_offset + c.chunk_length) as usize;
        let after_indexes = end + c.message_index_length as usize;
        check_truncated(f, start, prev); // boundary before the chunk
        check_truncated(f, start + 1, prev);
        check_truncated(f, start + (end - start) / 2, prev); // inside it
        check_truncated(f, end - 1, prev);
        check_truncated(f, end, *last); // right after the chunk record
        check_truncated(f, after_indexes, *last); // after its message indexes
        prev = last.or(prev);
    }
    // Everything up to the data end: all events, still without a summary.
    let data_end = f.bytes.len() - 8 - 1 - 8 - 20;
    let summary = mcap::Summary::read(&f.bytes).unwrap().unwrap();
    let stats_at = summary
        .chunk_indexes
        .iter()
        .map(|c| c.chunk_start_offset + c.chunk_length)
        .max()
        .unwrap() as usize;
    assert!(stats_at < data_end);
    check_truncated(f, stats_at + 5, prev);
}

#[test]
fn bad_bytes_give_clear_errors() {
    let e =
        LogReader::from_bytes_named("x.mcap", b"PK\x03\x04 this is a zip".to_vec()).unwrap_err();
    assert_eq!(e.to_string(), "x.mcap: not an MCAP file (bad magic)");
    let e = LogReader::from_bytes_named("x.mcap", Vec::new()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "x.mcap: empty file (0 bytes): not an MCAP log"
    );
    let e = LogReader::from_bytes_named("x.mcap", mcap::MAGIC[..5].to_vec()).unwrap_err();
    assert!(
        e.to_string().contains("truncated inside its MCAP magic"),
        "{e}"
    );
    // An MCAP file that is not an lfd log.
    let mut other = Vec::new();
    {
        let mut w = mcap::Writer::new(std::io::Cursor::new(&mut other)).unwrap();
        let ch = w
            .add_channel(0, "/chatter", "json", &BTreeMap::new())
            .unwrap();
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch,
                sequence: 0,
                log_time: 0,
                publish_time: 0,
            },
            b"{}",
        )
        .unwrap();
        w.finish().unwrap();
    }
    let e = LogReader::from_bytes_named("x.mcap", other.clone()).unwrap_err();
    assert!(
        e.to_string().starts_with("x.mcap: ") && e.to_string().contains("not an lfd log"),
        "{e}"
    );
    let e = LogReader::from_bytes_named("x.mcap", other[..other.len() - 30].to_vec()).unwrap_err();
    assert!(
        e.to_string().starts_with("x.mcap: ") && e.to_string().contains("lfd.run"),
        "{e}"
    );
    // A complete log whose summary is damaged.
    let f = tiny();
    let mut b = f.bytes.clone();
    let n = b.len();
    b[n - 8 - 20 - 9 + 1 + 8 + 2] ^= 0x40; // summary_start in the footer
    let e = LogReader::from_bytes_named("x.mcap", b).unwrap_err();
    assert!(
        matches!(
            e,
            LogError::Corrupt {
                place: Place::Summary,
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn another_schema_version_names_both_versions() {
    let f = tiny();
    let mut run = RunMeta::of_model(&f.model);
    run.schema_version = SCHEMA_VERSION + 1;
    let (bytes, _) = record(&f.model, &f.events, &run);
    let want = format!(
        "old.mcap: log schema version {}, this build reads {SCHEMA_VERSION}",
        SCHEMA_VERSION + 1
    );
    let e = LogReader::from_bytes_named("old.mcap", bytes.clone()).unwrap_err();
    assert_eq!(e.to_string(), want);
    // Also when the log is truncated (the recovery scan checks it before any event).
    let e = LogReader::from_bytes_named("old.mcap", bytes[..bytes.len() / 2].to_vec()).unwrap_err();
    assert_eq!(e.to_string(), want);
}

#[test]
fn toc_text_round_trip_and_validation() {
    let f = small();
    let map = f.toc.to_map();
    assert_eq!(Toc::from_map("t", &map).unwrap(), f.toc);
    assert!(map["markers"].starts_with("pik 1 "), "{}", map["markers"]);
    let broken = |key: &str, value: &str| {
        let mut m = map.clone();
        m.insert(key.into(), value.into());
        Toc::from_map("t", &m).unwrap_err().to_string()
    };
    assert!(broken("format", "lfd.toc/9").contains("lfd.toc/9"));
    assert!(broken("markers", "pik 2 5 0").contains("expected index 1"));
    assert!(broken("markers", "pik 1 9999999999 0").contains("past the log's end"));
    assert!(broken("snapshots", "5 100;4 200").contains("not after the previous"));
    assert!(broken("events", "x").contains("not a whole number"));
    assert!(broken("last_seq", "none").contains("events but the last seq"));
}

#[test]
fn recorder_refuses_misuse() {
    let f = tiny();
    let mut rec =
        Recorder::in_memory("m.mcap", &f.model.sources, &RunMeta::of_model(&f.model)).unwrap();
    let mut state = State::initial(&f.model);
    reduce(&f.model, &mut state, &f.events[0]).unwrap();
    let e = rec.record(&f.events[1], &state).unwrap_err();
    assert!(e.to_string().contains("expected seq 0"), "{e}");
    let e = rec
        .record(&f.events[0], &State::initial(&f.model))
        .unwrap_err();
    assert!(e.to_string().contains("not after this event"), "{e}");
    rec.record(&f.events[0], &state).unwrap();
}

/// Flips or truncations of a small log: each reads (with or without a truncation notice) or
/// fails with a clear error — never a panic, never an internal error, and whatever reads is a
/// prefix of the real events.
/// 1,000 seeded random byte flips and truncations of a small log, one in 50 read from a file:
/// each reads (complete, or with a truncation notice) or fails with a clear error naming the
/// file — never a panic. Whatever reads is the real events (or a prefix of them).
#[test]
fn a_thousand_seeded_corruptions_never_panic() {
    let f = tiny();
    let dir = std::env::temp_dir().join(format!("lfd-log-corrupt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let (mut complete, mut truncated, mut failed) = (0, 0, 0);
    for case in 0..1000u32 {
        let mut b = f.bytes.clone();
        let kind = rng.next_u32() % 3; // 0: flips, 1: truncation, 2: both
        if kind != 1 {
            for _ in 0..1 + rng.next_u32() % 4 {
                let at = (rng.next_u64() % b.len() as u64) as usize;
                b[at] ^= 1 << (rng.next_u32() % 8);
            }
        }
        if kind != 0 {
            let cut = (rng.next_u64() % (b.len() as u64 + 1)) as usize;
            b.truncate(cut);
        }
        let via_file = case % 50 == 0;
        let path = dir.join(format!("case{case}.mcap"));
        if via_file {
            std::fs::write(&path, &b).unwrap();
        }
        let name = if via_file {
            path.display().to_string()
        } else {
            "case.mcap".to_string()
        };
        let outcome = std::panic::catch_unwind(|| -> Result<(Vec<Envelope>, bool), LogError> {
            let r = if via_file {
                LogReader::open(&path)?
            } else {
                LogReader::from_bytes_named("case.mcap", b)?
            };
            let got = all_events(&r)?;
            replay_until(&r, &f.model, Marker::End)?;
            r.check_integrity()?;
            Ok((got, r.truncated().is_some()))
        });
        match outcome {
            Err(_) => panic!("case {case}: the reader panicked"),
            Ok(Ok((got, is_truncated))) => {
                assert!(
                    got.len() <= f.events.len() && got[..] == f.events[..got.len()],
                    "case {case}: events differ from the real ones"
                );
                if is_truncated {
                    truncated += 1;
                } else {
                    assert_eq!(got.len(), f.events.len(), "case {case}");
                    complete += 1;
                }
            }
            Ok(Err(e)) => {
                let s = e.to_string();
                assert!(!matches!(e, LogError::Internal { .. }), "case {case}: {s}");
                assert!(
                    s.starts_with(&format!("{name}: ")) || s.starts_with("no "),
                    "case {case}: {s}"
                );
                failed += 1;
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        truncated > 100 && failed > 100,
        "complete {complete}, truncated {truncated}, failed {failed}"
    );
}

#[test]
fn resuming_a_truncated_log_ends_in_the_same_bytes() {
    let f = small();
    let cut = LogReader::from_bytes(f.bytes[..f.bytes.len() * 3 / 5].to_vec()).unwrap();
    let resume_at = cut.snapshots().last().unwrap().after_seq;
    assert!(resume_at < cut.truncated().unwrap().last_seq);
    let model = Model::compile(&cut.sources(), Some(cut.run_meta().seed)).unwrap();
    let mut rec = Recorder::in_memory("test.mcap", &cut.sources(), cut.run_meta()).unwrap();
    let mut state = rec.rewrite_from(&cut, &model, Some(resume_at)).unwrap();
    assert_eq!(state.to_bytes(), f.states[resume_at as usize]);
    assert_eq!(
        state.to_bytes(),
        cut.read_snapshot(resume_at).unwrap().state.to_bytes()
    );
    for env in &f.events[resume_at as usize + 1..] {
        reduce(&model, &mut state, env).unwrap();
        rec.record(env, &state).unwrap();
    }
    assert!(
        rec.finish().unwrap().into_inner() == f.bytes,
        "the resumed log differs"
    );
}

#[test]
fn pipelined_and_direct_scans_agree() {
    let f = small();
    let r = LogReader::from_bytes(f.bytes.clone()).unwrap();
    let collect = |pipelined: bool, stop_after: usize, fail_at: Option<usize>| {
        let mut seen = Vec::new();
        let body = |m: crate::reader::Msg<'_>| {
            if fail_at == Some(seen.len()) {
                return Err(LogError::corrupt(
                    "t",
                    Place::File,
                    format!("stop at {}", seen.len()),
                ));
            }
            seen.push((
                m.channel,
                m.header.log_time,
                m.header.sequence,
                m.data.len(),
            ));
            Ok(if seen.len() >= stop_after {
                std::ops::ControlFlow::Break(())
            } else {
                std::ops::ControlFlow::Continue(())
            })
        };
        let res = if pipelined {
            r.scan_pipelined(
                crate::reader::Span::between(1_000_000_000, Some(7_000_000_000)),
                body,
            )
        } else {
            r.scan_direct(
                crate::reader::Span::between(1_000_000_000, Some(7_000_000_000)),
                body,
            )
        };
        (res.map_err(|e| e.to_string()), seen)
    };
    let all = collect(false, usize::MAX, None);
    assert!(all.1.len() > 10_000);
    assert_eq!(collect(true, usize::MAX, None), all);
    assert!(all
        .1
        .iter()
        .all(|m| (1_000_000_000..=7_000_000_000).contains(&m.1)));
    let some = collect(true, 5000, None);
    assert_eq!(some.1, all.1[..5000]);
    assert_eq!(collect(false, 5000, None), some);
    let failed = collect(true, usize::MAX, Some(4321));
    assert_eq!(failed.0, Err("t: stop at 4321".to_string()));
    assert_eq!(failed, collect(false, usize::MAX, Some(4321)));
}

#[test]
fn inline_and_background_writers_write_the_same_bytes() {
    let f = small();
    let out = std::io::Cursor::new(Vec::new());
    let run = RunMeta::of_model(&f.model);
    let w = LogWriter::new(
        out,
        "inline.mcap",
        &f.model.sources,
        &run,
        writer::Threading::Inline,
    )
    .unwrap();
    let mut rec = Recorder::new(w);
    let mut state = State::initial(&f.model);
    for env in &f.events {
        reduce(&f.model, &mut state, env).unwrap();
        rec.record(env, &state).unwrap();
    }
    assert!(
        rec.finish().unwrap().into_inner() == f.bytes,
        "inline and background logs differ"
    );
}

/// An output that fails once `limit` bytes are written (a full disk).
struct FullDisk {
    inner: std::io::Cursor<Vec<u8>>,
    limit: u64,
}

impl std::io::Write for FullDisk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.inner.position() + buf.len() as u64 > self.limit {
            return Err(std::io::Error::other("no space left on device"));
        }
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for FullDisk {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

#[test]
fn a_failing_output_is_an_error_in_both_modes() {
    let f = tiny();
    let run = RunMeta::of_model(&f.model);
    for threading in [writer::Threading::Inline, writer::Threading::Background] {
        for limit in [
            100,
            5_000,
            f.bytes.len() as u64 / 2,
            f.bytes.len() as u64 - 100,
        ] {
            let out = FullDisk {
                inner: std::io::Cursor::new(Vec::new()),
                limit,
            };
            let outcome = (|| -> Result<(), LogError> {
                let mut rec = Recorder::new(LogWriter::new(
                    out,
                    "full.mcap",
                    &f.model.sources,
                    &run,
                    threading,
                )?);
                let mut state = State::initial(&f.model);
                for env in &f.events {
                    reduce(&f.model, &mut state, env).unwrap();
                    rec.record(env, &state)?;
                }
                rec.finish().map(|_| ())
            })();
            let e = outcome.expect_err("a full disk must fail");
            let s = e.to_string();
            assert!(
                s.starts_with("full.mcap: writing ") || s.starts_with("full.mcap: flushing"),
                "{threading:?} {limit}: {s}"
            );
        }
    }
}

#[test]
fn a_recorder_dropped_without_finish_leaves_a_readable_log() {
    let f = tiny();
    let dir = std::env::temp_dir().join(format!("lfd-log-drop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("dropped.mcap");
    let half = f.events.len() / 2;
    {
        let mut rec =
            Recorder::create(&path, &f.model.sources, &RunMeta::of_model(&f.model)).unwrap();
        let mut state = State::initial(&f.model);
        for env in &f.events[..half] {
            reduce(&f.model, &mut state, env).unwrap();
            rec.record(env, &state).unwrap();
        }
        // Dropped here, as on an error path: the mcap writer's Drop writes a summary but
        // no `lfd.toc`.
    }
    let r = LogReader::open(&path).unwrap();
    assert!(r.truncated().is_none());
    assert_eq!(all_events(&r).unwrap(), f.events[..half]);
    let n = f
        .toc
        .markers
        .iter()
        .filter(|m| (m.seq as usize) < half)
        .count();
    assert_eq!(
        r.toc().markers,
        f.toc.markers[..n],
        "the rebuilt table of contents differs"
    );
    let n = f
        .toc
        .snapshots
        .iter()
        .filter(|s| (s.after_seq as usize) < half)
        .count();
    assert_eq!(r.toc().snapshots, f.toc.snapshots[..n]);
    let end = replay_until(&r, &f.model, Marker::End).unwrap();
    assert_eq!(end.state.to_bytes(), f.states[half - 1]);
    std::fs::remove_dir_all(&dir).unwrap();
}
