//! Schema versions 3 (issue 18) and 4 (issue 25) change the bytes of the log, not the events;
//! version 5 (issue 24) adds the camera's heading, which an older log reads as None; version 6
//! (issue 27) appends the granular contents' events and State fields, which an older log never
//! has; version 7 (issue 28) appends the coach's event and the State's `coach`, which an older
//! log never has. The golden v2–v6 logs' events, recorded by this build (zstd chunks, predicted
//! tick channels, snapshots without the demonstration's frames), read back bit for bit and fold to
//! the same State; a seek to any seq of such a log (from its snapshot, whose frames come back
//! from the events, through the predicted messages) gives the State of the fold from seq 0; and
//! the log takes far fewer bytes than version 3's.

use lfd_core::{codec, Envelope, Marker, Model, State, SCHEMA_VERSION};
use lfd_log::{fold_all, replay_until, verify_snapshots, LogReader, Recorder};

fn golden(version: u32) -> LogReader {
    let path = lfd_tests::repo_root().join(format!("golden/logs/v{version}-cucumber_short.mcap"));
    LogReader::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The events of `reader` as bincode bytes (the encoding of versions 1 and 2).
fn event_bytes(reader: &LogReader) -> Vec<Vec<u8>> {
    let events: Vec<Envelope> = reader.events_from(0).unwrap().map(|e| e.unwrap()).collect();
    events.iter().map(codec::encode).collect()
}

/// An older log re-recorded by this build (the current schema version), and the model of both.
fn as_current(old: &LogReader) -> (Model, LogReader, State) {
    let model = Model::compile(&old.sources(), Some(old.run_meta().seed)).unwrap();
    let mut run = old.run_meta().clone();
    run.schema_version = SCHEMA_VERSION;
    let mut rec = Recorder::in_memory("current.mcap", &old.sources(), &run).unwrap();
    let end = rec.rewrite_from(old, &model, None).unwrap();
    let bytes = rec.finish().unwrap().into_inner();
    (
        model,
        LogReader::from_bytes_named("current.mcap", bytes).unwrap(),
        end,
    )
}

#[test]
fn older_logs_recorded_as_current_hold_the_same_events_and_fold_to_the_same_state() {
    assert_eq!(SCHEMA_VERSION, 7);
    for version in [2, 3, 4, 5, 6] {
        let old = golden(version);
        assert_eq!(old.run_meta().schema_version, version);
        let (model, new, end_written) = as_current(&old);
        assert_eq!(new.run_meta().schema_version, SCHEMA_VERSION);
        let (a, b) = (event_bytes(&old), event_bytes(&new));
        assert!(
            a.len() > 1000,
            "the golden v{version} log has {} events",
            a.len()
        );
        assert_eq!(a.len(), b.len());
        if let Some(i) = (0..a.len()).find(|&i| a[i] != b[i]) {
            panic!("v{version}: event seq {i} differs after the round trip through this version");
        }
        let snapshots = verify_snapshots(&new, &model).unwrap();
        assert_eq!(snapshots, verify_snapshots(&old, &model).unwrap());
        let end_old = fold_all(&old, &model, |_, _| {}).unwrap();
        let end_new = fold_all(&new, &model, |_, _| {}).unwrap();
        assert_eq!(end_new.to_bytes(), end_old.to_bytes());
        assert_eq!(end_written.to_bytes(), end_old.to_bytes());
    }
}

/// Every seek lands on the folded State: at every snapshot's event and the one after it, at
/// every marker, and at a stride of seqs in between (each from its nearest snapshot, so most
/// reads begin among deltas whose previous message lies before the read).
#[test]
fn a_seek_into_a_current_log_equals_the_fold_from_seq_0() {
    let (model, log, _) = as_current(&golden(3));
    let mut folded: Vec<Vec<u8>> = Vec::new();
    fold_all(&log, &model, |_, st| folded.push(st.to_bytes())).unwrap();
    let toc = log.toc();
    let mut seqs: Vec<u64> = (0..folded.len() as u64).step_by(13).collect();
    for s in &toc.snapshots {
        seqs.extend([s.after_seq, s.after_seq + 1]);
    }
    seqs.extend(toc.markers.iter().map(|m| m.seq));
    seqs.retain(|s| (*s as usize) < folded.len());
    assert!(
        toc.snapshots.len() >= 3 && seqs.len() > 100,
        "{} seeks",
        seqs.len()
    );
    for seq in seqs {
        let r = replay_until(&log, &model, Marker::Seq(seq)).unwrap();
        assert!(
            r.state.to_bytes() == folded[seq as usize],
            "seq {seq}: the seek differs from the fold"
        );
    }
}

/// The point of version 4 (and 5): the same events in under 40% of version 3's bytes (the short golden
/// run is mostly demonstration: its snapshots, which held the frames, shrink the most).
#[test]
fn the_same_events_take_far_fewer_bytes_than_in_v3() {
    let old = golden(3);
    let (_, new, _) = as_current(&old);
    let payload = |r: &LogReader, topic: &str| -> usize {
        r.message_bytes_by_topic()
            .unwrap()
            .into_iter()
            .find(|(t, _)| t == topic)
            .map_or(0, |(_, b)| b)
    };
    let (a, b) = (old.len_bytes(), new.len_bytes());
    assert!(b * 10 < a * 4, "{b} bytes in v4 against {a} in v3");
    let (a, b) = (payload(&old, "/snapshot"), payload(&new, "/snapshot"));
    assert!(
        b > 0 && b * 5 < a,
        "/snapshot: {b} bytes in v4 against {a} in v3"
    );
}
