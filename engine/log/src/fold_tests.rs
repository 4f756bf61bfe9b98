//! Tests of the one fold ([`crate::fold`]): from a snapshot it reaches the State a fold from
//! seq 0 reaches; the caller can stop it or fail it; it hands over every snapshot when asked;
//! and a fold that must reach the end says so when the log's messages stop short.

use std::ops::ControlFlow;
use std::sync::OnceLock;

use lfd_core::Model;

use crate::testkit::{self, Shape};
use crate::*;

fn log() -> &'static (Model, Vec<u8>) {
    static L: OnceLock<(Model, Vec<u8>)> = OnceLock::new();
    L.get_or_init(|| {
        let model = testkit::model();
        let bytes = testkit::recorded(&model, Shape::SMALL);
        (model, bytes)
    })
}

/// A fold from seq 0 to `until`.
fn fold_to(r: &LogReader, model: &Model, until: FoldUntil) -> Result<Folded, LogError> {
    let span = FoldSpan {
        until,
        ..FoldSpan::all()
    };
    fold(r, model, span, go)
}

fn go(_: Step<'_>) -> Result<ControlFlow<()>, LogError> {
    Ok(ControlFlow::Continue(()))
}

#[test]
fn from_a_snapshot_the_fold_reaches_the_state_folded_from_seq_0() {
    let (model, bytes) = log();
    let r = LogReader::from_bytes(bytes.clone()).unwrap();
    let snaps = r.snapshots().to_vec();
    assert!(snaps.len() > 3);
    let s = snaps[snaps.len() / 2];
    let seq = s.after_seq + 500;
    let until = FoldUntil::Event {
        seq,
        sim_time_ns: None,
    };
    let from_zero = fold_to(&r, model, until).unwrap();
    let span = FoldSpan {
        from: FoldFrom::Snapshot(s),
        until,
        snapshots: false,
    };
    let from_snap = fold(&r, model, span, go).unwrap();
    assert_eq!(from_snap.state.to_bytes(), from_zero.state.to_bytes());
    assert_eq!(from_snap.last.as_ref().map(|e| e.seq), Some(seq));
    assert_eq!(from_snap.folded_from_seq, s.after_seq + 1);
    assert_eq!(from_snap.events_folded, 500);
    assert_eq!(from_zero.events_folded, seq + 1);
}

#[test]
fn the_caller_stops_or_fails_the_fold_and_sees_every_snapshot() {
    let (model, bytes) = log();
    let r = LogReader::from_bytes(bytes.clone()).unwrap();
    let mut n = 0u64;
    let stopped = fold(&r, model, FoldSpan::all(), |step| {
        n += u64::from(matches!(step, Step::Event(..)));
        Ok::<_, LogError>(if n == 100 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        })
    })
    .unwrap();
    assert_eq!(stopped.last.map(|e| e.seq), Some(99));
    #[derive(Debug)]
    enum Mine {
        Log,
        At(u64),
    }
    impl From<LogError> for Mine {
        fn from(_: LogError) -> Mine {
            Mine::Log
        }
    }
    let failed = try_fold_all(&r, model, |env, _| {
        if env.seq == 7 {
            return Err(Mine::At(env.seq));
        }
        Ok(())
    });
    assert!(matches!(failed, Err(Mine::At(7))), "{failed:?}");
    let mut snapshots = 0;
    let span = FoldSpan {
        snapshots: true,
        ..FoldSpan::all()
    };
    fold(&r, model, span, |step| {
        if let Step::Snapshot(snap, state) = step {
            assert_eq!(snap.state.to_bytes(), state.to_bytes());
            snapshots += 1;
        }
        Ok::<_, LogError>(ControlFlow::Continue(()))
    })
    .unwrap();
    assert_eq!(snapshots, r.snapshots().len());
}

#[test]
fn a_fold_to_the_end_of_a_log_whose_messages_stop_short_fails() {
    let (model, bytes) = log();
    let r = LogReader::from_bytes(bytes.clone()).unwrap();
    let last = r.toc().last_seq.unwrap();
    // A target the table of contents has but the messages do not reach.
    let until = FoldUntil::Event {
        seq: last + 1,
        sim_time_ns: None,
    };
    let e = fold_to(&r, model, until).unwrap_err();
    assert!(
        e.to_string()
            .contains(&format!("the log's messages end before seq {}", last + 1)),
        "{e}"
    );
}
