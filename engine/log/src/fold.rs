//! The one fold of a log (issue 25): [`fold`] reads a log's events over a [`FoldSpan`] —
//! from seq 0 or from a snapshot, up to an event, a time or the end — and for each one checks
//! it follows the last (seq +1, time never back), folds it with `lfd_core::reduce`, maps a
//! rejection to [`LogError::Reduce`] naming the file, and hands it with the State after it to
//! the caller. Every reader of a log that folds goes through it: the replay cursor
//! ([`crate::replay_until`]), [`fold_all`] and [`try_fold_all`] (analyze, export),
//! [`crate::verify_snapshots`] (`replay --verify`), resume's re-recording
//! ([`crate::Recorder::rewrite_from`]) and the tests. Chunks are read (and their CRCs checked)
//! by the reader; this module owns the order of folding and the checks between events, and
//! never writes or decides anything about a run.

use std::ops::ControlFlow;

use lfd_core::{reduce, Channel, Envelope, Model, State};

use crate::error::{LogError, Place};
use crate::meta::{hex, Snapshot, TocSnapshot};
use crate::reader::{
    decode_event_from, decode_snapshot, snapshot_head, Continuity, LogReader, Msg, Span,
};

/// Where a fold starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FoldFrom {
    /// Seq 0, from the model's initial State.
    Start,
    /// The State of this snapshot (listed in the table of contents); the fold goes on from
    /// the event after it, and reads only the chunks from the snapshot's on.
    Snapshot(TocSnapshot),
}

/// Where a fold stops (the event named is folded).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FoldUntil {
    /// The last event of the log; the fold checks it read every event the log lists.
    End,
    /// This event; its time, when known, bounds the chunks read.
    Event { seq: u64, sim_time_ns: Option<u64> },
    /// The last event with `sim_time_ns ≤` this.
    Time(u64),
}

/// The events a fold reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FoldSpan {
    pub from: FoldFrom,
    pub until: FoldUntil,
    /// Hand every snapshot after the start to the caller too ([`Step::Snapshot`]).
    pub snapshots: bool,
}

impl FoldSpan {
    /// Every event, from seq 0 to the end.
    pub fn all() -> FoldSpan {
        FoldSpan {
            from: FoldFrom::Start,
            until: FoldUntil::End,
            snapshots: false,
        }
    }
}

/// What the fold hands its caller, in log order.
#[derive(Debug)]
pub enum Step<'a> {
    /// An event and the State after it.
    Event(&'a Envelope, &'a State),
    /// A snapshot (with [`FoldSpan::snapshots`]) and the State folded up to the event it
    /// follows.
    Snapshot(&'a Snapshot, &'a State),
}

/// What a fold folded.
#[derive(Debug, Clone, PartialEq)]
pub struct Folded {
    /// The State after `last`.
    pub state: State,
    /// The last event folded into `state` (or the snapshot's own event, when nothing after it
    /// was folded; None only for a time before the first event).
    pub last: Option<Envelope>,
    /// The seq folding started from: the snapshot's `after_seq + 1`, or 0.
    pub folded_from_seq: u64,
    /// Events folded by `reduce` (not counting those the snapshot covers).
    pub events_folded: u64,
}

/// Refuses a model that is not the log's own (its digest differs from `lfd.run`'s).
pub(crate) fn check_model(reader: &LogReader, model: &Model) -> Result<(), LogError> {
    let have = hex(&model.digest);
    let want = &reader.run_meta().model_digest_hex;
    // A version-1 log's digest hashed the scenario's path as typed (`Sources::digest_v1`).
    let v1 = reader.run_meta().schema_version == 1 && &hex(&model.sources.digest_v1()) == want;
    if &have != want && !v1 {
        return Err(LogError::Usage {
            file: reader.name().to_string(),
            place: Place::Metadata(crate::meta::RUN_METADATA.into()),
            what: format!(
                "the model's digest {have} differs from the log's {want}: compile the model from \
                 the log's own sources"
            ),
        });
    }
    Ok(())
}

/// Folds the events of `span` with the log's `model`, handing each (and, if asked, each
/// snapshot) to `on`, which may stop the fold (`Break`) or fail it (its error is returned; a
/// log error is returned as `E` too). Returns the State after the last event folded.
pub fn fold<E: From<LogError>>(
    reader: &LogReader,
    model: &Model,
    span: FoldSpan,
    mut on: impl FnMut(Step<'_>) -> Result<ControlFlow<()>, E>,
) -> Result<Folded, E> {
    check_model(reader, model)?;
    let toc = reader.toc();
    let until = match span.until {
        FoldUntil::End => FoldUntil::Event {
            seq: toc.last_seq.unwrap_or(0),
            sim_time_ns: Some(toc.last_time_ns),
        },
        other => other,
    };
    let upper = match until {
        FoldUntil::Event { sim_time_ns, .. } => sim_time_ns,
        FoldUntil::Time(t) => Some(t),
        FoldUntil::End => None,
    };
    // From a snapshot, first only the chunks from its own on (the writer starts a chunk with
    // every snapshot); if that misses the snapshot or the event it follows, from its time on.
    let scans = match span.from {
        FoldFrom::Snapshot(s) => vec![
            Span::from_snapshot(s.sim_time_ns, upper),
            Span::between(s.sim_time_ns, upper),
        ],
        FoldFrom::Start => vec![Span::between(0, upper)],
    };
    let mut failed = None;
    for scan in scans {
        let mut pass = Pass::new(reader, model, span, until);
        let r = reader.scan(scan, |m| pass.message(m, scan.prune, &mut on, &mut failed));
        r?;
        if let Some(e) = failed {
            return Err(e);
        }
        let retry =
            scan.prune && (pass.missed_snapshot || pass.state.is_none() || pass.last.is_none());
        if !retry {
            return Ok(pass.finish(span)?);
        }
    }
    Err(missing_snapshot(reader, span).into())
}

fn missing_snapshot(reader: &LogReader, span: FoldSpan) -> LogError {
    let base = match span.from {
        FoldFrom::Snapshot(s) => s.after_seq,
        FoldFrom::Start => 0,
    };
    LogError::corrupt(
        reader.name(),
        Place::Seq(base),
        "the table of contents lists this snapshot but the log does not hold it",
    )
}

/// One scan of a fold.
struct Pass<'r> {
    reader: &'r LogReader,
    model: &'r Model,
    /// The snapshot's `after_seq` (None: from seq 0).
    base: Option<u64>,
    until: FoldUntil,
    snapshots: bool,
    state: Option<State>,
    last: Option<Envelope>,
    folded: u64,
    cont: Continuity,
    dec: crate::compact::Decoder,
    /// A pruned scan met an event after the snapshot before the snapshot itself.
    missed_snapshot: bool,
    /// The caller stopped the fold (so it need not reach its target).
    stopped: bool,
}

impl<'r> Pass<'r> {
    fn new(reader: &'r LogReader, model: &'r Model, span: FoldSpan, until: FoldUntil) -> Pass<'r> {
        let (base, base_time) = match span.from {
            FoldFrom::Snapshot(s) => (Some(s.after_seq), s.sim_time_ns),
            FoldFrom::Start => (None, 0),
        };
        Pass {
            reader,
            model,
            base,
            until,
            snapshots: span.snapshots,
            state: base.is_none().then(|| State::initial(model)),
            last: None,
            folded: 0,
            cont: Continuity::starting_at(base.map_or(0, |b| b + 1), base_time),
            dec: reader.decoder(),
            missed_snapshot: false,
            stopped: false,
        }
    }

    fn target_seq(&self) -> Option<u64> {
        match self.until {
            FoldUntil::Event { seq, .. } => Some(seq),
            _ => None,
        }
    }

    /// One message of the scan.
    fn message<E>(
        &mut self,
        m: Msg<'_>,
        pruned: bool,
        on: &mut impl FnMut(Step<'_>) -> Result<ControlFlow<()>, E>,
        failed: &mut Option<E>,
    ) -> Result<ControlFlow<()>, LogError> {
        let name = self.reader.name();
        if m.channel == Channel::Snapshot {
            return self.snapshot(m, on, failed);
        }
        // The snapshot's own event (seq b) is written whole, so only those before it may lack
        // the message they follow.
        let Some(env) = decode_event_from(name, &m, &mut self.dec, self.base.unwrap_or(0))? else {
            return Ok(ControlFlow::Continue(()));
        };
        if let Some(b) = self.base {
            if env.seq <= b {
                if env.seq == b {
                    self.last = Some(env);
                }
                return Ok(ControlFlow::Continue(()));
            }
        }
        if let FoldUntil::Time(t) = self.until {
            if env.sim_time_ns > t {
                return Ok(ControlFlow::Break(()));
            }
        }
        if self.target_seq().is_some() && self.target_seq() == self.base {
            // The target is the snapshot's own event: nothing after it is folded.
            return Ok(ControlFlow::Break(()));
        }
        let Some(st) = self.state.as_mut() else {
            if pruned {
                self.missed_snapshot = true;
                return Ok(ControlFlow::Break(()));
            }
            return Err(LogError::corrupt(
                name,
                Place::Seq(env.seq),
                format!(
                    "the snapshot after seq {} is missing from the log",
                    self.base.unwrap_or(0)
                ),
            ));
        };
        self.cont.check(name, &env)?;
        reduce(self.model, st, &env).map_err(|source| LogError::Reduce {
            file: name.to_string(),
            source,
        })?;
        self.folded += 1;
        let flow = match on(Step::Event(&env, st)) {
            Ok(flow) => flow,
            Err(e) => {
                *failed = Some(e);
                ControlFlow::Break(())
            }
        };
        self.stopped |= flow.is_break();
        let done = self.target_seq() == Some(env.seq);
        self.last = Some(env);
        Ok(if done { ControlFlow::Break(()) } else { flow })
    }

    /// A snapshot message: the fold's starting State, or (with `snapshots`) one to hand on.
    fn snapshot<E>(
        &mut self,
        m: Msg<'_>,
        on: &mut impl FnMut(Step<'_>) -> Result<ControlFlow<()>, E>,
        failed: &mut Option<E>,
    ) -> Result<ControlFlow<()>, LogError> {
        let name = self.reader.name();
        if self.state.is_none() {
            if Some(snapshot_head(name, &m)?.after_seq) == self.base {
                self.state = Some(decode_snapshot(self.reader, &m)?.state);
                if self.target_seq().is_some()
                    && self.target_seq() == self.base
                    && self.last.is_some()
                {
                    return Ok(ControlFlow::Break(()));
                }
            }
            return Ok(ControlFlow::Continue(()));
        }
        let (true, Some(st)) = (self.snapshots, self.state.as_ref()) else {
            return Ok(ControlFlow::Continue(()));
        };
        let snap = decode_snapshot(self.reader, &m)?;
        let flow = on(Step::Snapshot(&snap, st)).unwrap_or_else(|e| {
            *failed = Some(e);
            ControlFlow::Break(())
        });
        self.stopped |= flow.is_break();
        Ok(flow)
    }

    /// The result, once the scan ended: it must have reached its target.
    fn finish(self, span: FoldSpan) -> Result<Folded, LogError> {
        let name = self.reader.name();
        let toc = self.reader.toc();
        let target = self.target_seq().filter(|_| !self.stopped);
        let Some(state) = self.state else {
            return Err(missing_snapshot(self.reader, span));
        };
        if let Some(seq) = target {
            if self.last.as_ref().map(|e| e.seq) != Some(seq) {
                let read = self.cont.next_seq.unwrap_or(0);
                return Err(LogError::corrupt(
                    name,
                    Place::Seq(read),
                    format!(
                        "the log's messages end before seq {read}; the fold was to reach seq \
                         {seq} (its table of contents counts {} events)",
                        toc.events
                    ),
                ));
            }
        }
        if state.last_seq != self.last.as_ref().map(|e| e.seq) {
            return Err(LogError::corrupt(
                name,
                Place::Seq(self.base.unwrap_or(0)),
                format!(
                    "the snapshot holds the state after seq {:?}",
                    state.last_seq
                ),
            ));
        }
        Ok(Folded {
            state,
            last: self.last,
            folded_from_seq: self.base.map_or(0, |b| b + 1),
            events_folded: self.folded,
        })
    }
}

/// Folds every event from seq 0, calling `f` with each event and the state after it; returns
/// the final state.
pub fn fold_all(
    reader: &LogReader,
    model: &Model,
    mut f: impl FnMut(&Envelope, &State),
) -> Result<State, LogError> {
    try_fold_all(reader, model, |env, state| {
        f(env, state);
        Ok::<(), LogError>(())
    })
}

/// [`fold_all`] with a callback that can fail: the fold stops at the first error `f` returns,
/// which is returned (a log error is returned as `E` too).
pub fn try_fold_all<E: From<LogError>>(
    reader: &LogReader,
    model: &Model,
    mut f: impl FnMut(&Envelope, &State) -> Result<(), E>,
) -> Result<State, E> {
    let folded = fold(reader, model, FoldSpan::all(), |step| match step {
        Step::Event(env, state) => f(env, state).map(|()| ControlFlow::Continue(())),
        Step::Snapshot(..) => Ok(ControlFlow::Continue(())),
    })?;
    Ok(folded.state)
}
