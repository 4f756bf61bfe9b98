//! Fuzz target: the log reader on arbitrary bytes. Opens them with `LogReader::from_bytes`
//! (summary path or the linear recovery of a truncated log), and when that succeeds compiles
//! the model from the log's own sources and replays whatever was recovered: every event from
//! seq 0, a fold of the whole log, every snapshot checked, a replay to every marker of the
//! table of contents, the integrity check. Any outcome but a panic, a hang or an unbounded
//! allocation is fine: this target only asks that bad bytes give an error.

#![no_main]

use lfd_core::{Marker, Model};
use lfd_log::{fold_all, replay_until, verify_snapshots, LogReader};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(reader) = LogReader::from_bytes(data.to_vec()) else {
        return;
    };
    let _ = reader.check_integrity();
    for e in reader.events_from(0).into_iter().flatten() {
        if e.is_err() {
            break;
        }
    }
    let Ok(model) = Model::compile(&reader.sources(), None) else {
        return;
    };
    let _ = fold_all(&reader, &model, |_, _| {});
    let _ = verify_snapshots(&reader, &model);
    let mut markers: Vec<Marker> = reader.toc().markers.iter().map(|m| m.marker).collect();
    markers.truncate(16);
    markers.extend([
        Marker::End,
        Marker::Seq(0),
        Marker::TimeNs(reader.toc().last_time_ns / 2),
    ]);
    for s in reader.snapshots().iter().take(4) {
        markers.push(Marker::Seq(s.after_seq));
        let _ = reader.read_snapshot(s.after_seq);
    }
    for m in markers {
        let _ = replay_until(&reader, &model, m);
    }
});
