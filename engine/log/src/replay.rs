//! The replay cursor: [`replay_until`] finds a marker's seq in the table of contents, starts
//! from the last snapshot at or before it and folds forward with `lfd_core::reduce`, reading
//! only the chunks from that snapshot on (the cost depends on the distance to the snapshot,
//! not on the log's length), through the one fold ([`crate::fold`]); and [`verify_snapshots`]
//! for `replay --verify`. It never writes and never decides.

use std::ops::ControlFlow;

use lfd_core::{Envelope, Marker, Model, State};

use crate::error::{LogError, Place};
use crate::fold::{check_model, fold, FoldFrom, FoldSpan, FoldUntil, Folded, Step};
use crate::reader::LogReader;

/// The state at a marker.
#[derive(Debug, Clone, PartialEq)]
pub struct Replayed {
    /// The state after `last`.
    pub state: State,
    /// The last event folded into `state` (None only for `t` before the first event).
    pub last: Option<Envelope>,
    /// The event the marker names (`PIK n` → its `PikDetected`, `seq n` → event n); None for
    /// `t` and `end`, which name a point rather than an event.
    pub hit: Option<Envelope>,
    /// The seq folding started from: the snapshot's `after_seq + 1`, or 0 without a snapshot.
    pub folded_from_seq: u64,
    /// Events folded by `reduce` (not counting those the snapshot covers).
    pub events_folded: u64,
}

/// "the log ends at t 28.637 s" (and the truncation notice, for a recovered log).
fn ends_at_text(reader: &LogReader) -> String {
    let toc = reader.toc();
    let mut s = match toc.last_seq {
        Some(_) => format!(
            "the log ends at t {:.3} s",
            toc.last_time_ns as f64 / lfd_core::types::NS_PER_S as f64
        ),
        None => "the log has no events".to_string(),
    };
    if let Some(t) = reader.truncated() {
        s.push_str(&format!(" ({})", t.message));
    }
    s
}

enum Target {
    /// Up to and including this seq (its time when the toc knows it).
    Seq { seq: u64, time_ns: Option<u64> },
    /// Up to the last event with `sim_time_ns ≤` this.
    Time(u64),
}

/// Reconstructs the state at `marker`: after `PIK n`'s, `segment n`'s, `skill n`'s
/// (`SkillStarted`) or `attempt n`'s (`AttemptEvaluated`) event, after the last event with
/// `sim_time_ns ≤ t`, after event `seq n`, or after the last event. A marker the log does
/// not hold is [`LogError::MarkerNotFound`].
pub fn replay_until(
    reader: &LogReader,
    model: &Model,
    marker: Marker,
) -> Result<Replayed, LogError> {
    check_model(reader, model)?;
    let name = reader.name();
    let toc = reader.toc();
    let not_found = || LogError::MarkerNotFound {
        file: name.to_string(),
        marker,
        have: reader.have_text(&marker),
    };
    let last_seq = toc.last_seq.unwrap_or(0);
    let target = match marker {
        Marker::Pik(_) | Marker::Segment(_) | Marker::Skill(_) | Marker::Attempt(_) => {
            let m = toc.find(marker).ok_or_else(not_found)?;
            Target::Seq {
                seq: m.seq,
                time_ns: Some(m.sim_time_ns),
            }
        }
        Marker::Seq(n) if n <= last_seq => Target::Seq {
            seq: n,
            time_ns: None,
        },
        Marker::Seq(_) => return Err(not_found()),
        Marker::End => Target::Seq {
            seq: last_seq,
            time_ns: Some(toc.last_time_ns),
        },
        // Past the last event, `t` names no point of the run: like `seq` past the end, it is
        // not in the log (exit 1), not the end state.
        Marker::TimeNs(t) if t > toc.last_time_ns || toc.last_seq.is_none() => {
            return Err(LogError::MarkerNotFound {
                file: name.to_string(),
                marker,
                have: ends_at_text(reader),
            })
        }
        Marker::TimeNs(t) => Target::Time(t),
    };
    let snap = match target {
        Target::Seq { seq, .. } => toc.snapshot_for_seq(seq),
        Target::Time(t) => toc.snapshot_for_time(t),
    }
    .copied();
    let span = FoldSpan {
        from: snap.map_or(FoldFrom::Start, FoldFrom::Snapshot),
        until: match target {
            Target::Seq { seq, time_ns } => FoldUntil::Event {
                seq,
                sim_time_ns: time_ns,
            },
            Target::Time(t) => FoldUntil::Time(t),
        },
        snapshots: false,
    };
    let Folded {
        state,
        last,
        folded_from_seq,
        events_folded,
    } = fold::<LogError>(reader, model, span, |_| Ok(ControlFlow::Continue(())))?;
    if let (
        Some(env),
        Marker::Pik(_) | Marker::Segment(_) | Marker::Skill(_) | Marker::Attempt(_),
    ) = (&last, marker)
    {
        if !marker.is_hit_by(env) {
            return Err(LogError::corrupt(
                name,
                Place::Seq(env.seq),
                format!(
                    "the table of contents says {marker} is seq {}, but that event is {}",
                    env.seq,
                    env.event.name()
                ),
            ));
        }
    }
    let hit = last.clone().filter(|e| marker.is_hit_by(e));
    Ok(Replayed {
        state,
        last,
        hit,
        folded_from_seq,
        events_folded,
    })
}

/// Checks that every snapshot equals the state folded from seq 0 (bincode bytes); returns how
/// many were checked. The first that differs is [`LogError::SnapshotMismatch`].
pub fn verify_snapshots(reader: &LogReader, model: &Model) -> Result<u32, LogError> {
    let name = reader.name();
    let mut checked = 0u32;
    let span = FoldSpan {
        snapshots: true,
        ..FoldSpan::all()
    };
    fold(reader, model, span, |step| {
        let Step::Snapshot(snap, state) = step else {
            return Ok(ControlFlow::Continue(()));
        };
        if state.last_seq != Some(snap.after_seq) {
            return Err(LogError::corrupt(
                name,
                Place::Seq(snap.after_seq),
                format!(
                    "a snapshot after seq {} follows event {:?}",
                    snap.after_seq, state.last_seq
                ),
            ));
        }
        let a = snap.state.to_bytes();
        let b = state.to_bytes();
        if a != b {
            let first = a
                .iter()
                .zip(&b)
                .position(|(x, y)| x != y)
                .unwrap_or(a.len().min(b.len()));
            return Err(LogError::SnapshotMismatch {
                file: name.to_string(),
                after_seq: snap.after_seq,
                first_diff_byte: first as u64,
                snapshot_len: a.len() as u64,
                folded_len: b.len() as u64,
            });
        }
        checked += 1;
        Ok(ControlFlow::Continue(()))
    })?;
    let listed = reader.toc().snapshots.len();
    if checked as usize != listed {
        return Err(LogError::corrupt(
            name,
            Place::File,
            format!("the log holds {checked} snapshots, its table of contents lists {listed}"),
        ));
    }
    Ok(checked)
}
